"""How big a single step up or down a closed loop survives from its orbit.

A walk starts on the orbit (``x0``, just after an impact), meets one
foothold ``dh`` [m] above (``dh > 0``) or below the previous one at the end
of step ``at_step``, then flat ground; it *survives* when it completes
``steps`` steps with every check of the closed loop passing (whatever ends a
``simulate`` walk ends it here).  The largest surviving height is found by
bisection between a surviving and a failing height, to ``resolution`` [m];
the *recovery* is the number of steps after the disturbance until the
pre-impact state (``q_d`` left out: the disc angle drifts) is back within
``tol`` of the orbit's.  Survival need not be monotone in ``dh``: the
bisection returns the edge of the surviving interval that contains 0 as
seen from the bracketing grid.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..closedloop.terrain import Terrain


@dataclass(frozen=True)
class StepLimit:
    """The largest single step ``height`` [m] (signed: up > 0, down < 0) the loop
    survives, the smallest failing one ``failing`` and the ``reason`` it
    fails, to ``resolution`` [m]; ``recovery_steps`` after the largest
    surviving step (``None``: not within the walk)."""

    direction: str
    height: float
    failing: float | None
    reason: str
    resolution: float
    recovery_steps: int | None

    def to_dict(self) -> dict:
        """JSON-ready dict of the fields."""
        return asdict(self)


def _walk(loop, x0, dh, at_step, steps):
    return loop.with_terrain(Terrain.single(dh, at_step)).simulate(x0, steps=steps, record=False)


def recovery_steps(tr, at_step: int, tol: float) -> int | None:
    """Steps after ``at_step`` until ``x_minus`` (without ``q_d``) is within
    ``tol`` of step 0's and stays there."""
    if not tr.status.ok or len(tr.steps) <= at_step + 1:
        return None
    ref = tr.steps[0].x_minus[1:]
    err = np.array([np.linalg.norm(s.x_minus[1:] - ref) for s in tr.steps])
    bad = np.nonzero(err[at_step + 1 :] >= tol)[0]
    if bad.size == 0:
        return 1
    k = int(bad[-1]) + 2
    return k if at_step + k < len(tr.steps) else None


def step_limit(
    loop,
    x0,
    direction: str,
    *,
    at_step: int = 1,
    steps: int = 30,
    h_max: float = 0.1,
    resolution: float = 2.5e-4,
    tol: float = 1e-4,
) -> StepLimit:
    """The largest single step up (``direction = "up"``) or down the closed
    loop ``loop`` survives from ``x0`` (see the module docstring)."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction {direction!r}: 'up' or 'down'")
    sign = 1.0 if direction == "up" else -1.0
    ok, bad, reason = 0.0, None, "survives every height tried"
    # bracket: double from the resolution up to h_max
    h = resolution
    while h <= h_max * (1 + 1e-12):
        tr = _walk(loop, x0, sign * h, at_step, steps)
        if not tr.status.ok:
            bad, reason = h, tr.status.reason
            break
        ok = h
        h *= 2
    if bad is not None:
        while bad - ok > resolution:
            mid = 0.5 * (ok + bad)
            tr = _walk(loop, x0, sign * mid, at_step, steps)
            if tr.status.ok:
                ok = mid
            else:
                bad, reason = mid, tr.status.reason
    rec = None
    if ok > 0:
        rec = recovery_steps(_walk(loop, x0, sign * ok, at_step, steps), at_step, tol)
    return StepLimit(
        direction,
        sign * ok,
        None if bad is None else sign * bad,
        reason,
        resolution,
        rec,
    )
