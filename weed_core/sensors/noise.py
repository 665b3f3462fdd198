"""One source of randomness per run, drawn in batches for speed.

Every random number of a run comes from one ``numpy.random.Generator`` seeded per run, pulled
in fixed-size blocks: the sequence a run consumes depends only on the seed and on the order of
the calls, so the same mission, config and seed give bit-identical runs. A scalar
``Generator.normal()`` costs about a microsecond; popping a pre-drawn float costs a tenth.
"""

from __future__ import annotations

import numpy as np

_BLOCK = 4096


class Noise:
    """Standard normal and uniform draws from one seeded generator; ``enabled=False`` gives 0."""

    def __init__(self, seed: int, enabled: bool = True) -> None:
        self.rng = np.random.default_rng(seed)
        self.enabled = enabled
        # One list for the life of the run, refilled in place, so hot loops may keep its
        # bound ``pop`` (and check its length) instead of calling a method per draw.
        self.normals: list[float] = []
        self.pop = self.normals.pop
        self._uniform: list[float] = []

    def refill(self) -> None:
        """Put a fresh block of normals *under* the remaining ones (those stay next in line)."""
        self.normals[:0] = self.rng.standard_normal(_BLOCK).tolist()

    def buffer(self, need: int) -> list[float]:
        """Return the pre-drawn normals with at least ``need`` left; the caller pops them.

        Hot loops pop from this list directly instead of calling :meth:`normal` per draw (the
        order of draws, and so the run, is the same either way).
        """
        if len(self.normals) < need:
            self.refill()
        return self.normals

    def normal(self) -> float:
        """Return one standard normal draw (0.0 when noise is off)."""
        if not self.enabled:
            return 0.0
        if not self.normals:
            self.refill()
        return self.pop()

    def uniform(self) -> float:
        """Return one uniform draw in [0, 1), also when noise is off (it drives behaviour)."""
        if not self._uniform:
            self._uniform = self.rng.random(_BLOCK).tolist()
        return self._uniform.pop()
