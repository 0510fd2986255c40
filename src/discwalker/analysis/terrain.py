"""How big a single step up or down, or a single tilt, a closed loop survives
from its orbit.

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

A *tilt* (:func:`tilt_limit`) is one slope change ``s`` [rad] of the foothold
struck at the end of step ``at_step`` (``s > 0``: steeper downhill, like
``Robot.slope``; :meth:`Terrain.with_slope_changes`), the walk going on on
the tilted ground: down (``s > 0``) or up.  The same bisection finds the
largest surviving ``|s|``; its *recovery* is the number of steps after the
tilt until the walk settles on a periodic walk of the tilted ground
(:func:`discwalker.analysis.metrics.converged_at`), not the old orbit.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..closedloop.terrain import Profile, Terrain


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


@dataclass(frozen=True)
class TiltLimit:
    """The largest single tilt ``angle`` [rad] (signed: down > 0, up < 0) the
    loop survives, the smallest failing one ``failing`` and the ``reason`` it
    fails, to ``resolution`` [rad]; ``recovery_steps`` after the tilt until
    the walk settles on the tilted ground (``None``: not within the walk)."""

    direction: str
    angle: float
    failing: float | None
    reason: str
    resolution: float
    recovery_steps: int | None

    def to_dict(self) -> dict:
        """JSON-ready dict of the fields."""
        return asdict(self)


def _walk(loop, x0, dh, at_step, steps, edge=None, simulate=None):
    if edge is None:
        ground = Terrain.single(dh, at_step)
    else:
        ground = Profile.step(edge, dh)
    lp = loop.with_terrain(ground)
    if simulate is not None:  # another engine (MuJoCo)
        return simulate(lp, x0, steps)
    return lp.simulate(x0, steps=steps, record=False)


def edge_position(loop, x0, at_step: int, fraction: float) -> float:
    """Where a real step's edge goes [m along the ground line from the first
    stance foot]: ``fraction`` of the nominal step length ahead of step
    ``at_step``'s stance foot (``at_step`` nominal steps from the start on
    flat ground: the swing foot of step ``at_step`` crosses it on its way to
    the landing at ``at_step + 1`` steps)."""
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"edge fraction {fraction!r}: in (0, 1) of a step")
    tr = loop.with_terrain(None).simulate(x0, steps=at_step + 1, record=False)
    xs = np.cumsum([s.step_length for s in tr.steps])
    stance = xs[at_step - 1] if at_step >= 1 else 0.0
    return float(stance + fraction * tr.steps[at_step].step_length)


def tilt_terrain(angle: float, at_step: int = 1) -> Terrain:
    """One slope change ``angle`` [rad] of the foothold ending step ``at_step``
    (no height change), the ground staying tilted for the rest of the walk."""
    changes = np.zeros(at_step + 1)
    changes[at_step] = angle
    return Terrain.with_slope_changes(np.zeros(at_step + 1), changes)


def _tilt_walk(loop, x0, angle, at_step, steps):
    return loop.with_terrain(tilt_terrain(angle, at_step)).simulate(x0, steps=steps, record=False)


def _bisect(survives, x_max: float, resolution: float, what: str):
    """``(ok, bad, reason)``: the largest surviving size ``ok`` and the
    smallest failing ``bad`` (``None``: none up to ``x_max``), doubling from
    ``resolution`` (and ``x_max`` itself last), then bisecting to
    ``resolution``; ``survives(x)`` gives ``(ok, reason)``; ``what``: the
    size's name in the reason of no failure."""
    ok, bad, reason = 0.0, None, f"survives every {what} tried"
    x = resolution
    while x <= x_max * (1 + 1e-12):
        good, why = survives(x)
        if not good:
            bad, reason = x, why
            break
        ok = x
        x *= 2
    if bad is None and ok < x_max:  # the doubling stepped over x_max: try x_max itself
        good, why = survives(x_max)
        if good:
            ok = x_max
        else:
            bad, reason = x_max, why
    if bad is not None:
        while bad - ok > resolution:
            mid = 0.5 * (ok + bad)
            good, why = survives(mid)
            if good:
                ok = mid
            else:
                bad, reason = mid, why
    return ok, bad, reason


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


def _limit(walk, sign, span, resolution, what, recovery):
    """Bisect the largest disturbance ``walk(sign * size)`` survives (sizes up
    to ``span``); returns ``(largest survived, smallest failing or None, its
    reason, recovery(walk at the largest) or None)``, signed."""

    def survives(v):
        st = walk(sign * v).status
        return st.ok, st.reason

    ok, bad, reason = _bisect(survives, span, resolution, what)
    rec = recovery(walk(sign * ok)) if ok > 0 else None
    return sign * ok, None if bad is None else sign * bad, reason, rec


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
    edge: float | None = None,
    simulate=None,
) -> StepLimit:
    """The largest single step up (``direction = "up"``) or down the closed
    loop ``loop`` survives from ``x0`` (see the module docstring).  ``edge``:
    a real step (a vertical edge of a terrain
    :class:`~discwalker.closedloop.terrain.Profile`) at that fraction of the
    nominal step ahead of step ``at_step``'s stance foot
    (:func:`edge_position`), where the feet meet it: the swing foot must
    clear the riser going up and the trailing foot the upper level going
    down; ``None``: the foothold model (one height for the whole landing).
    ``simulate(loop, x0, steps)``: the walks on another engine (MuJoCo, which
    takes the ground as geometry only); ``None``: the rigid closed loop."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction {direction!r}: 'up' or 'down'")
    xe = None if edge is None else edge_position(loop, x0, at_step, edge)
    ok, bad, reason, rec = _limit(
        lambda h: _walk(loop, x0, h, at_step, steps, xe, simulate),
        1.0 if direction == "up" else -1.0,
        h_max,
        resolution,
        "height",
        lambda tr: recovery_steps(tr, at_step, tol),
    )
    return StepLimit(direction, ok, bad, reason, resolution, rec)


def tilt_limit(
    loop,
    x0,
    direction: str,
    *,
    at_step: int = 1,
    steps: int = 30,
    s_max: float = 0.4,
    resolution: float = 2.5e-4,
) -> TiltLimit:
    """The largest single tilt down (``direction = "down"``: steeper downhill)
    or up the closed loop ``loop`` survives from ``x0`` (see the module
    docstring)."""
    from .metrics import converged_at

    if direction not in ("up", "down"):
        raise ValueError(f"direction {direction!r}: 'up' or 'down'")

    def recovery(tr):
        k = converged_at(tr, loop.plant)
        return None if k is None else max(k - at_step, 1)

    ok, bad, reason, rec = _limit(
        lambda s: _tilt_walk(loop, x0, s, at_step, steps),
        1.0 if direction == "down" else -1.0,
        s_max,
        resolution,
        "tilt",
        recovery,
    )
    return TiltLimit(direction, ok, bad, reason, resolution, rec)
