"""rpinn.elimination.arr — the contract (stdlib + numpy only).

Everything that crosses from the symbolic engine to its consumers lives here:
the expression nodes of the ARR AST (:mod:`.nodes`), ``Arr``/``ArrBundle`` and their
JSON codec (:mod:`.bundle`), text and LaTeX rendering (:mod:`.render`), the error
tree (:mod:`.errors`), the data-set format (:mod:`.dataset`: one reader, one writer,
one ``DataSet``) and the one jump detector (:mod:`.jumps`). ``rpinn.learning`` and
``rpinn.elimination.fdi`` import only this package from ``rpinn.elimination``.
"""
from .bundle import FORMAT, VERSION, Arr, ArrBundle, validate_bundle
from .dataset import TIME_COLUMNS, DataSet, csv_text, load_data, read_table, sidecar, write_dataset
from .errors import (BudgetExceededError, DataError, EliminationError, FormatError, ModelError, RpinnError,
                     SimulationError, StructuralError, TrainingError)
from .jumps import MAD_TO_SIGMA, detect_jumps
from .nodes import (Node, add, const, fold, jet_text, mul, names_of, num, par, pow_, sig, signal_orders, to_text,
                    validate_expr, var)
from .render import expr_latex, latex_name, render, render_latex, render_text

__all__ = [
    "FORMAT", "VERSION", "Arr", "ArrBundle", "validate_bundle",
    "TIME_COLUMNS", "DataSet", "csv_text", "load_data", "read_table", "sidecar", "write_dataset",
    "BudgetExceededError", "DataError", "EliminationError", "FormatError", "ModelError", "RpinnError",
    "SimulationError", "StructuralError", "TrainingError",
    "MAD_TO_SIGMA", "detect_jumps",
    "Node", "add", "const", "fold", "jet_text", "mul", "names_of", "num", "par", "pow_", "sig", "signal_orders",
    "to_text", "validate_expr", "var",
    "expr_latex", "latex_name", "render", "render_latex", "render_text",
]
