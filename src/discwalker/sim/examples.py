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

# named slots of the ball's packed vectors
D_SIZE = 0  # data: its own length (the core's convention)
D_G = 1  # data: gravity [m/s^2]
D_E = 2  # data: restitution [-]
D_LEN = 3
O_ENERGY = 0  # out: energy per unit mass [m^2/s^2]
I_V_MINUS = 0  # info: impact velocity [m/s]
S_APEX = 0  # stats: apex height of the current flight [m]
X_Z, X_V = 0, 1  # state: height [m], velocity [m/s]


@cfunc(sig.FLOW, cache=True, error_model="numpy")
def _ball_flow(t, x_, dx_, data_):
    x = carray(x_, (2,))
    dx = carray(dx_, (2,))
    dx[X_Z] = x[X_V]
    dx[X_V] = -data_[D_G]


@cfunc(sig.GUARD, cache=True, error_model="numpy")
def _ball_guard(t, x_, data_):
    return x_[X_Z]


@cfunc(sig.ARMED, cache=True, error_model="numpy")
def _ball_armed(t, x_, data_):
    return 1.0


@cfunc(sig.RESET, cache=True, error_model="numpy")
def _ball_reset(t, xm_, xp_, data_, info_):
    xp_[X_Z] = 0.0
    xp_[X_V] = -data_[D_E] * xm_[X_V]
    info_[I_V_MINUS] = xm_[X_V]
    return 0


@cfunc(sig.MONITOR, cache=True, error_model="numpy")
def _ball_monitor(t, x_, data_, out_, stats_, first):
    out_[O_ENERGY] = 0.5 * x_[X_V] ** 2 + data_[D_G] * x_[X_Z]
    if first:
        stats_[S_APEX] = x_[X_Z]
    elif x_[X_Z] > stats_[S_APEX]:
        stats_[S_APEX] = x_[X_Z]
    return 0


def _ball_data(g: float, e: float) -> np.ndarray:
    data = np.zeros(D_LEN)
    data[D_SIZE] = D_LEN
    data[D_G] = g
    data[D_E] = e
    return data


def bouncing_ball(g: float = 9.81, e: float = 0.8) -> HybridSystem:
    """The bouncing ball as a :class:`HybridSystem` (see module docstring)."""
    return HybridSystem(
        flow=_ball_flow,
        guard=_ball_guard,
        armed=_ball_armed,
        reset=_ball_reset,
        monitor=_ball_monitor,
        n_state=2,
        data=_ball_data(g, e),
    )


def bouncing_ball_impact_times(z0: float, g: float, e: float, count: int) -> np.ndarray:
    """Analytic impact times of the ball dropped from rest at ``z0``."""
    v1 = np.sqrt(2 * g * z0)
    t = [np.sqrt(2 * z0 / g)]
    for k in range(1, count):
        t.append(t[-1] + 2 * e**k * v1 / g)
    return np.array(t)


# ---- a sampled-data system: the time event ----
# x' = u with u = -k x(t_j) held from sample t_j = j T to the next; exact
# samples x(t_j) = (1 - k T)^j x(0).  data: size, k, period, held u, samples.
Z_SIZE, Z_K, Z_T, Z_U, Z_COUNT, Z_LEN = 0, 1, 2, 3, 4, 5


@cfunc(sig.FLOW, cache=True, error_model="numpy")
def _zoh_flow(t, x_, dx_, data_):
    dx_[0] = data_[Z_U]


@cfunc(sig.GUARD, cache=True, error_model="numpy")
def _zoh_guard(t, x_, data_):
    return 1.0  # no state event


@cfunc(sig.RESET, cache=True, error_model="numpy")
def _zoh_reset(t, xm_, xp_, data_, info_):
    xp_[0] = xm_[0]
    return 0


@cfunc(sig.MONITOR, cache=True, error_model="numpy")
def _zoh_monitor(t, x_, data_, out_, stats_, first):
    out_[0] = data_[Z_U]
    return 0


@cfunc(sig.SAMPLE, cache=True, error_model="numpy")
def _zoh_sample(t, x_, data_):
    data_[Z_U] = -data_[Z_K] * x_[0]
    data_[Z_COUNT] += 1.0
    return t + data_[Z_T]


def sampled_integrator(k: float = 2.0, period: float = 0.1, t0: float = 0.0) -> HybridSystem:
    """``x' = u``, ``u = -k x(t_j)`` held between samples ``t_j = t0 + j T``
    (the time event of the core); ``x(t_j) = (1 - k T)^j x(t0)`` exactly."""
    data = np.zeros(Z_LEN)
    data[Z_SIZE] = Z_LEN
    data[Z_K] = k
    data[Z_T] = period
    return HybridSystem(
        flow=_zoh_flow,
        guard=_zoh_guard,
        armed=_ball_armed,
        reset=_zoh_reset,
        monitor=_zoh_monitor,
        n_state=1,
        data=data,
        sample=_zoh_sample,
        t_sample=t0,
    )
