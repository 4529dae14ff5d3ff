"""Differential-algebra machinery for the Ritt–Wu method (python-flint based).

- :mod:`.ring`      jets and coefficients as variables of one exact polynomial ring
- :mod:`.ranking`   differential rankings, leaders, ranks
- :mod:`.reduction` pseudo-remainders, differential reduction by a chain
- :mod:`.charset`   the Ritt–Wu loop: characteristic sets of a system

Nothing here imports torch; sympy is used only at the boundary (conversion of
model residuals in and canonical relations out).
"""
