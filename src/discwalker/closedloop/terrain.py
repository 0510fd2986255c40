"""Uneven ground: one foothold height per step.

A :class:`Terrain` is a list of heights ``h[k]`` [m]: the foothold that ends
step ``k`` lies ``h[k]`` above the stance foot of step ``k``, measured along
the normal of the ground line (the robot's slope; vertical on level ground).
Each height is relative to the previous foothold, so the walker never needs
its world position; past the last height the ground is flat (``h = 0``).
Each foothold patch is parallel to the ground line, so the stance foot's
ground reaction and the impact see the same normal as on flat ground; only
where the swing foot meets the ground changes (the guard of
``closedloop/_glue.tmpl`` is ``height - h[k]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import layout as L


@dataclass(frozen=True, eq=False)
class Terrain:
    """Foothold heights [m], ``heights[k]`` ending step ``k`` (see module docstring)."""

    heights: np.ndarray

    def __post_init__(self):
        h = np.asarray(self.heights, dtype=np.float64).ravel()
        if not np.all(np.isfinite(h)):
            raise InputError("terrain: every foothold height must be a finite number [m]")
        object.__setattr__(self, "heights", h)

    @classmethod
    def flat(cls) -> Terrain:
        return cls(np.zeros(0))

    @classmethod
    def normal(cls, std: float, seed: int, steps: int) -> Terrain:
        """``steps`` heights drawn from N(0, std^2) [m] with ``numpy.random.default_rng(seed)``."""
        if not (np.isfinite(std) and std >= 0):
            raise InputError(f"terrain std = {std!r}: must be a number >= 0 [m]")
        rng = np.random.default_rng(seed)
        return cls(std * rng.standard_normal(int(steps)))

    @classmethod
    def single(cls, height: float, step: int = 0) -> Terrain:
        """One step up (``height > 0``) or down at the end of step ``step``, then flat."""
        h = np.zeros(step + 1)
        h[step] = height
        return cls(h)

    def height(self, k: int) -> float:
        """Height of the foothold ending step ``k`` [m]."""
        return float(self.heights[k]) if 0 <= k < self.heights.size else 0.0

    def block(self) -> np.ndarray:
        """The terrain block of the data vector (:func:`layout.terrain_layout`);
        empty on flat ground."""
        n = self.heights.size
        if n == 0:
            return np.zeros(0)
        lay = L.terrain_layout(n)
        b = np.zeros(len(lay))
        b[lay["count"]] = n
        b[lay.slice("height")] = self.heights
        return b
