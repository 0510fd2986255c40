"""Walks with a push: a horizontal hip impulse in the middle of a step.

A push is a horizontal impulse ``P`` [N s] on the hip at mid-step: with the
stance foot pinned the velocities jump by ``D(q)^-1 J_hip(q)^T (P, 0)``.
"""

from __future__ import annotations

import numpy as np

from ..closedloop.loop import ClosedLoop
from ..closedloop.simulate import concatenate
from ..closedloop.trajectory import Trajectory


def push_velocity(robot, q, dq, impulse: float) -> np.ndarray:
    """Post-push velocities for a horizontal hip impulse ``impulse`` [N s]."""
    J = robot.point_jacobian("hip", q)
    return dq + np.linalg.solve(robot.mass_matrix(q), J.T @ np.array([impulse, 0.0]))


def run_with_push(
    loop: ClosedLoop,
    x0,
    steps: int,
    push: float | None,
    push_step: int = 2,
    rtol: float = 1e-9,
    record: bool = True,
) -> Trajectory:
    """Simulate ``steps`` steps; with ``push``, apply it half-way (in time)
    through step ``push_step`` (0-based), resuming the controller state."""
    kw = dict(rtol=rtol, atol=rtol, record=record)
    if push is None or push_step >= steps:
        return loop.simulate(x0, steps=steps, **kw)
    a = loop.simulate(x0, steps=push_step, **kw)
    if not a.status.ok:
        return a
    T = a.steps[-1].period
    t0 = a.steps[-1].t_impact
    b = loop.simulate(a.x_final, steps=1, t0=t0, t_end=t0 + T / 2, state=a.controller_state, **kw)
    if not b.status.ok or b.n_steps:
        return concatenate([a, b])
    r = loop.plant
    x = b.x_final.copy()
    x[r.n :] = push_velocity(r, x[: r.n], x[r.n :], push)
    c = loop.simulate(x, steps=steps - push_step, t0=b.status.t, state=b.controller_state, **kw)
    return concatenate([a, b, c])
