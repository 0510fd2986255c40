"""The Monte Carlo side of the MFPT study (:mod:`discwalker.analysis.mfpt`):
walks from the orbit on seeded rough ground.

**Monte Carlo.**  ``trials`` walks from the orbit on seeded terrain
(``seed = base + trial``) until a failure or ``cap`` steps; the mean of the
first-passage times (the number of the step on which a walk fails, counting
from 1, as the chain counts its transitions) and its 95% interval (normal
approximation of the mean; capped walks count as their cap, so the mean is
a lower bound when any is capped).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..closedloop.terrain import Terrain


@dataclass(frozen=True)
class MonteCarloResult:
    """``steps`` of each trial: the number of the step on which it fails,
    counting from 1 (Byl and Tedrake's first-passage time, the chain's
    absorption count); ``cap`` for a walk that completed ``cap`` steps."""

    steps: np.ndarray
    cap: int
    capped: int

    @property
    def mean(self) -> float:
        return float(np.mean(self.steps))

    @property
    def ci95(self) -> tuple[float, float]:
        n = self.steps.size
        if n < 2:
            return -np.inf, np.inf
        half = 1.959963984540054 * float(np.std(self.steps, ddof=1)) / np.sqrt(n)
        return self.mean - half, self.mean + half

    def to_dict(self) -> dict:
        """JSON-ready ``mean``, ``ci95`` (two numbers), ``trials``, ``capped``."""
        lo, hi = self.ci95
        return {
            "mean": self.mean,
            "ci95": [float(lo), float(hi)],
            "trials": int(self.steps.size),
            "capped": int(self.capped),
        }


def monte_carlo(loop, chart, x0, std: float, trials: int, cap: int, seed: int = 0):
    """``trials`` walks from ``x0`` on N(0, std^2) footholds (seed ``seed +
    trial``) until a failure or ``cap`` steps.  Returns the result and the
    pre-impact chart coordinates of every completed step (for the mesh box)."""
    steps = np.zeros(trials)
    capped = 0
    states = []
    for k in range(trials):
        tr = loop.with_terrain(Terrain.normal(std, seed + k, cap)).simulate(
            x0, steps=cap, record=False
        )
        steps[k] = len(tr.steps) if tr.status.ok else tr.status.step + 1
        capped += int(tr.status.ok)
        states.extend(chart.coords(s.x_minus) for s in tr.steps)
    dims = len(chart.names())
    return MonteCarloResult(steps, cap, capped), np.array(states).reshape(-1, dims)
