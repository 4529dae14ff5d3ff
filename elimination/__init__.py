"""rpinn.elimination: the symbolic engine (model, structure, methods, budget, bridge, canonical form), the
contract (:mod:`.arr`), simulation and FDI.

Kept free of heavy imports: import the submodule you need (e.g. ``rpinn.elimination.derive``).
"""

__all__: list[str] = []
