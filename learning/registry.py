"""The names of the learning side's swappable parts, importable without torch (for the CLI's choices).

The registries themselves are :data:`rpinn.learning.methods.METHODS` and
:data:`rpinn.learning.derivatives.ENGINES`; a test checks that they hold exactly these names.
"""
METHOD_NAMES = ("rpinn", "state-pinn")
ENGINE_NAMES = ("taylor", "autograd")
REFINE_NAMES = ("output-error", "none")

__all__ = ["METHOD_NAMES", "ENGINE_NAMES", "REFINE_NAMES"]
