"""One exception tree for every user-facing failure of rpinn.

Every error carries *where* it happened (file, equation, column, …), *what* is
wrong and *how to fix it*. Only the CLI turns these into an exit code and a
single line ``error: <file>: <where>: <what> — <fix>``.
This module is stdlib-only so that every part of rpinn (torch side included)
can raise and catch the same exceptions.
"""
from __future__ import annotations


class RpinnError(Exception):
    """Root of all rpinn errors meant for the user (not bugs)."""

    def __init__(self, what: str, *, file: str | None = None, where: str | None = None,
                 fix: str | None = None):
        self.what = what
        self.file = file
        self.where = where
        self.fix = fix
        super().__init__(self.one_line())

    def one_line(self) -> str:
        parts = [p for p in (self.file, self.where) if p]
        head = ": ".join(parts + [self.what])
        return f"{head} — {self.fix}" if self.fix else head

    def with_file(self, file: str) -> "RpinnError":
        """Fill in the file name if the raiser did not know it."""
        if not self.file:
            self.file = file
            self.args = (self.one_line(),)
        return self


class ModelError(RpinnError):
    """The YAML model is malformed or inconsistent."""


class StructuralError(RpinnError):
    """Structural analysis cannot proceed (e.g. no redundancy, unknown MSO)."""


class EliminationError(RpinnError):
    """An elimination method could not produce a relation."""


class BudgetExceededError(EliminationError):
    """A step ran out of its budget (seconds, prolongation order, expression size)."""


class FormatError(RpinnError):
    """An ARR bundle (JSON AST) is malformed."""


class DataError(RpinnError):
    """Measured or simulated data are unusable."""


class SimulationError(RpinnError):
    """A simulation failed (diverged, or cannot be set up)."""


class TrainingError(RpinnError):
    """Fitting failed (NaN/inf loss, divergence, bad options)."""
