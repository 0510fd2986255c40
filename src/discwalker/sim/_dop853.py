"""Compiled Dormand-Prince 8(5,3) with its 7th-order dense output.

A numba port of scipy's ``DOP853`` (``scipy/integrate/_ivp/rk.py``): the same
Butcher tableau (:mod:`._dop853_coefficients`, copied from scipy with its
source and license), the same error norm (Hairer's combined 5th/3rd order
estimate), the same step-size controller and initial-step selection, so
that, for the same right-hand side, our steps coincide with scipy's
(checked in ``tests/test_hybrid_core.py``).

The right-hand side is a *first-class function* (a ``numba.cfunc``) of the
signature ``void(t, x*, dx*, data*)``, so this module is compiled once and
serves every system; it knows nothing of walkers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _dop853_coefficients as _c
from ._pointers import address

N_STAGES = _c.N_STAGES  # 12
N_STAGES_EXT = _c.N_STAGES_EXTENDED  # 16
INTERP_POWER = _c.INTERPOLATOR_POWER  # 7
A = np.ascontiguousarray(_c.A, dtype=np.float64)
B = np.ascontiguousarray(_c.B, dtype=np.float64)
C = np.ascontiguousarray(_c.C, dtype=np.float64)
E3 = np.ascontiguousarray(_c.E3, dtype=np.float64)
E5 = np.ascontiguousarray(_c.E5, dtype=np.float64)
DD = np.ascontiguousarray(_c.D, dtype=np.float64)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0  # -1 / (error_estimator_order + 1)


@njit(cache=True, nogil=True, error_model="numpy")
def select_initial_step(fun, t0, y0, f0, t_bound, max_step, rtol, atol, data, y1, f1):
    """Hairer-Norsett-Wanner II.4 initial step (scipy ``select_initial_step``)."""
    n = y0.shape[0]
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        y1[i] = y0[i] + h0 * f0[i]
    fun(t0 + h0, address(y1, 0), address(f1, 0), address(data, 0))
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100 * h0, h1, interval, max_step)


@njit(cache=True, nogil=True, error_model="numpy")
def rk_step(fun, t, y, f, h, K, data, ynew, ytmp):
    """One DOP853 step of size ``h``: fills ``K[0:13]`` and ``ynew``."""
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * K[j, i]
            ytmp[i] = y[i] + h * acc
        fun(t + C[s] * h, address(ytmp, 0), address(K, s * n), address(data, 0))
    for i in range(n):
        acc = 0.0
        for j in range(N_STAGES):
            acc += B[j] * K[j, i]
        ynew[i] = y[i] + h * acc
    fun(t + h, address(ynew, 0), address(K, N_STAGES * n), address(data, 0))


@njit(cache=True, nogil=True, error_model="numpy")
def error_norm(K, h, y, ynew, rtol, atol):
    """scipy's DOP853 error norm (combined 5th and 3rd order estimates)."""
    n = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
        a5 = 0.0
        a3 = 0.0
        for j in range(N_STAGES + 1):
            a5 += E5[j] * K[j, i]
            a3 += E3[j] * K[j, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    denom = e5 + 0.01 * e3
    return abs(h) * e5 / np.sqrt(denom * n)


@njit(cache=True, nogil=True, error_model="numpy")
def dense_coefficients(fun, t_old, h, y_old, y_new, f_new, K, data, F, ytmp):
    """Fill ``F (7, n)`` for the interpolant on ``[t_old, t_old + h]``
    (three extra stages, as scipy's ``_dense_output_impl``)."""
    n = y_old.shape[0]
    for s in range(N_STAGES + 1, N_STAGES_EXT):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * K[j, i]
            ytmp[i] = y_old[i] + h * acc
        fun(t_old + C[s] * h, address(ytmp, 0), address(K, s * n), address(data, 0))
    for i in range(n):
        dy = y_new[i] - y_old[i]
        F[0, i] = dy
        F[1, i] = h * K[0, i] - dy
        F[2, i] = 2.0 * dy - h * (f_new[i] + K[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(N_STAGES_EXT):
                acc += DD[r, j] * K[j, i]
            F[3 + r, i] = h * acc


@njit(cache=True, nogil=True, error_model="numpy")
def dense_eval(F, y_old, x, out):
    """Interpolant at ``x = (t - t_old) / h`` in ``[0, 1]`` into ``out``."""
    n = y_old.shape[0]
    for i in range(n):
        acc = 0.0
        for k in range(INTERP_POWER):
            acc += F[INTERP_POWER - 1 - k, i]
            if k % 2 == 0:
                acc *= x
            else:
                acc *= 1.0 - x
        out[i] = acc + y_old[i]
