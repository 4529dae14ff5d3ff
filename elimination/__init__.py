"""rpinn.elimination: model loading, structural analysis, elimination methods, ARR AST, simulation, data, FDI.

Kept free of heavy imports: import the submodule you need (e.g. rpinn.elimination.derive).
"""
