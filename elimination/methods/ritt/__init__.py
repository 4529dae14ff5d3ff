"""The Ritt–Wu method: differential elimination by characteristic sets (python-flint based).

- :mod:`.method`    the :class:`Ritt` method object (registered as ``"ritt"``)
- :mod:`.ranking`   differential rankings, leaders, ranks
- :mod:`.reduction` pseudo-remainders, differential reduction by a chain
- :mod:`.charset`   the Ritt–Wu loop: characteristic sets of a system

The ring of jets is :class:`rpinn.elimination.ring.JetRing` (the one FLINT
ring of the engine). Nothing here imports torch; sympy is used only at the
boundary (conversion of model residuals in and canonical relations out).
"""
from __future__ import annotations

from .method import CharacteristicSet, Ritt, RittOptions, canonical_expr

__all__ = ["Ritt", "RittOptions", "CharacteristicSet", "canonical_expr"]
