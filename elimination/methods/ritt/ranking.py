"""Differential rankings over the jets of a :class:`~.ring.JetRing`.

A ranking is given by blocks ``b1 >> b2 >> …`` of variable names; inside a
block the ranking is *orderly* (higher derivative order first, then the
position in the block), between blocks it is an *elimination* ranking: every
derivative of a variable of ``b1`` is above every derivative of ``b2``. This is
the convention of Boulier's BLAD / DifferentialAlgebra, so results are
comparable with it. Both axioms of a ranking hold: ``u < u'``, and
``u < v => u' < v'``.

References
----------
J. F. Ritt, *Differential Algebra*, AMS, 1950, ch. I (rankings, leaders).
F. Boulier, D. Lazard, F. Ollivier, M. Petitot, "Computing representations for
radicals of finitely generated differential ideals", AAECC 20 (2009) 73–121.
"""
from __future__ import annotations

from dataclasses import dataclass

from ...ring import JetRing


@dataclass
class Ranking:
    """Block-elimination ranking, orderly within blocks.

    Parameters
    ----------
    ring : JetRing
    blocks : sequence of sequences of str
        Highest block first; every signal of the ring must appear exactly once.
    """

    ring: JetRing
    blocks: tuple[tuple[str, ...], ...]

    def __post_init__(self):
        self.blocks = tuple(tuple(b) for b in self.blocks if b)
        seen: dict[str, tuple[int, int]] = {}
        nb = len(self.blocks)
        for bi, block in enumerate(self.blocks):
            for pi, name in enumerate(block):
                if name in seen:
                    raise ValueError(f"{name} appears twice in the ranking")
                seen[name] = (nb - bi, len(block) - pi)
        missing = set(self.ring.signals) - set(seen)
        if missing:
            raise ValueError(f"ranking misses {sorted(missing)}")
        self.position = seen
        # key of every jet variable; larger key = higher rank
        self.keys: list[tuple[int, int, int]] = []
        for v in self.ring.jet_of[: self.ring.n_jets]:
            b, p = seen[v.name]
            self.keys.append((b, v.order, p))
        #: jet indices from highest to lowest rank
        self.descending = sorted(range(self.ring.n_jets), key=lambda i: self.keys[i], reverse=True)
        self.block_of = {name: bi for bi, block in enumerate(self.blocks) for name in block}

    def key(self, index: int) -> tuple[int, int, int]:
        return self.keys[index]

    def leader(self, f) -> int | None:
        """Index of the highest-ranked jet in ``f`` (``None`` when ``f`` has no jet)."""
        degs = f.degrees()
        for i in self.descending:
            if degs[i]:
                return i
        return None

    def rank(self, f) -> tuple:
        """``(key(leader), degree in leader)``; jet-free polynomials rank lowest."""
        degs = f.degrees()
        for i in self.descending:
            if degs[i]:
                return (self.keys[i], degs[i])
        return ((-1, -1, -1), 0)
