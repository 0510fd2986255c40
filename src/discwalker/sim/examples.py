"""Small hybrid systems that exercise the generic core: a bouncing ball.

The ball (state ``x = (z, v)``) falls under gravity ``g`` and bounces with
restitution ``e``: guard ``z`` (downward), reset ``v+ = -e v-``.  Dropped
from rest at height ``z0`` its impact times are analytic:
``t_1 = sqrt(2 z0 / g)`` and ``t_{k+1} = t_k + 2 e^k sqrt(2 g z0) / g``.
"""

from __future__ import annotations

import numpy as np
from numba import carray, cfunc

from . import signatures as sig
from .hybrid import HybridSystem

# data = [length, g, e]


@cfunc(sig.FLOW, cache=True, error_model="numpy")
def _ball_flow(t, x_, dx_, data_):
    x = carray(x_, (2,))
    dx = carray(dx_, (2,))
    dx[0] = x[1]
    dx[1] = -data_[1]


@cfunc(sig.GUARD, cache=True, error_model="numpy")
def _ball_guard(t, x_, data_):
    return x_[0]


@cfunc(sig.ARMED, cache=True, error_model="numpy")
def _ball_armed(t, x_, data_):
    return 1.0


@cfunc(sig.RESET, cache=True, error_model="numpy")
def _ball_reset(t, xm_, xp_, data_, info_):
    xp_[0] = 0.0
    xp_[1] = -data_[2] * xm_[1]
    info_[0] = xm_[1]
    return 0


@cfunc(sig.MONITOR, cache=True, error_model="numpy")
def _ball_monitor(t, x_, data_, out_, stats_, first):
    out_[0] = 0.5 * x_[1] ** 2 + data_[1] * x_[0]  # energy per unit mass
    if first:
        stats_[0] = x_[0]
    elif x_[0] > stats_[0]:
        stats_[0] = x_[0]  # apex height of the current flight
    return 0


def bouncing_ball(g: float = 9.81, e: float = 0.8) -> HybridSystem:
    """The bouncing ball as a :class:`HybridSystem` (see module docstring)."""
    return HybridSystem(
        flow=_ball_flow,
        guard=_ball_guard,
        armed=_ball_armed,
        reset=_ball_reset,
        monitor=_ball_monitor,
        n_state=2,
        data=np.array([3.0, g, e]),
    )


def bouncing_ball_impact_times(z0: float, g: float, e: float, count: int) -> np.ndarray:
    """Analytic impact times of the ball dropped from rest at ``z0``."""
    v1 = np.sqrt(2 * g * z0)
    t = [np.sqrt(2 * z0 / g)]
    for k in range(1, count):
        t.append(t[-1] + 2 * e**k * v1 / g)
    return np.array(t)
