"""Compiled Cash-Karp 5(4) step, for the short steps between two samples.

Between two sample instants of a sampled controller the flow is smooth but the
interval is short (1 ms at 1 kHz) against the step DOP853 would take (tens of
ms at ``rtol = 1e-9``), so every step is cut at the next sample.  A DOP853 step
costs 12 evaluations of the right-hand side whatever its length; on such a cut
step a 5th-order pair meets the same tolerance, checked by its own embedded
4th-order error estimate (on the paper's walk at 1 kHz and ``rtol = 1e-9``
the error norm is about 1e-6 of the tolerance).

Why Cash and Karp's pair and not Dormand and Prince's (scipy's ``RK45``):
after a sample the flow changes (new held torques), so a pair whose last
stage is "first same as last" (Dormand-Prince: 7 stages, the 7th at the new
point) spends that evaluation on the error estimate only and cannot reuse it.
Cash-Karp has 6 stages, none at the new point: its first stage is the flow at
the sample point, which the hybrid core evaluates after every sample anyway
(and which the closed loop's memo usually has: the law's own accelerations),
so a cut step costs 5 new evaluations instead of 6.  A 4(3) or 3(2) pair
would be cheaper still but its 3rd- or 2nd-order error estimate rejects too
many 1 ms steps at ``rtol = 1e-9`` (Bogacki-Shampine 3(2): a quarter of them).
:func:`discwalker.sim._hybrid.run_hybrid` tries this step only on steps cut by
a sample and falls back to DOP853 when its error estimate fails or the guard
changes sign in the step (events are located on DOP853's 7th-order dense
output only).

Tableau: J. R. Cash and A. H. Karp, "A variable order Runge-Kutta method for
initial value problems with rapidly varying right-hand sides", ACM TOMS 16(3),
201-222 (1990), table of the embedded 5(4) pair (also in Press et al.,
*Numerical Recipes*, sec. 16.2).  The stages are written out (no loop over a
coefficient table): this is the innermost loop of a sampled run.  The error
norm is scipy's RMS norm, as for DOP853.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._pointers import address

N_CK = 6  # stages
#: stage abscissae c_2..c_6 (c_1 = 0)
C2, C3, C4, C5, C6 = 1 / 5, 3 / 10, 3 / 5, 1.0, 7 / 8
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 3 / 10, -9 / 10, 6 / 5
A51, A52, A53, A54 = -11 / 54, 5 / 2, -70 / 27, 35 / 27
A61, A62, A63, A64, A65 = 1631 / 55296, 175 / 512, 575 / 13824, 44275 / 110592, 253 / 4096
#: 5th-order weights (b_2 = b_5 = 0)
B1, B3, B4, B6 = 37 / 378, 250 / 621, 125 / 594, 512 / 1771
#: 4th-order (embedded) weights
BS1, BS3, BS4, BS5, BS6 = 2825 / 27648, 18575 / 48384, 13525 / 55296, 277 / 14336, 1 / 4
#: error weights E = b - b* (E_2 = 0)
E1, E3, E4, E5, E6 = B1 - BS1, B3 - BS3, B4 - BS4, -BS5, B6 - BS6
#: the tableau as arrays, for the tests (the step itself uses the constants)
TABLEAU_C = np.array([0.0, C2, C3, C4, C5, C6])
TABLEAU_B = np.array([B1, 0.0, B3, B4, 0.0, B6])
TABLEAU_BS = np.array([BS1, 0.0, BS3, BS4, BS5, BS6])


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def ck_step(fun, t, y, f, h, K, data, ynew, ytmp):
    """One Cash-Karp 5 step of size ``h`` from ``(t, y)`` with ``f = f(t, y)``:
    fills the stages ``K[0:6]`` (5 new evaluations of ``fun``) and ``ynew``."""
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
        ytmp[i] = y[i] + h * (A21 * f[i])
    fun(t + C2 * h, address(ytmp, 0), address(K, 1 * n), address(data, 0))
    for i in range(n):
        ytmp[i] = y[i] + h * (A31 * K[0, i] + A32 * K[1, i])
    fun(t + C3 * h, address(ytmp, 0), address(K, 2 * n), address(data, 0))
    for i in range(n):
        ytmp[i] = y[i] + h * (A41 * K[0, i] + A42 * K[1, i] + A43 * K[2, i])
    fun(t + C4 * h, address(ytmp, 0), address(K, 3 * n), address(data, 0))
    for i in range(n):
        ytmp[i] = y[i] + h * (A51 * K[0, i] + A52 * K[1, i] + A53 * K[2, i] + A54 * K[3, i])
    fun(t + C5 * h, address(ytmp, 0), address(K, 4 * n), address(data, 0))
    for i in range(n):
        ytmp[i] = y[i] + h * (
            A61 * K[0, i] + A62 * K[1, i] + A63 * K[2, i] + A64 * K[3, i] + A65 * K[4, i]
        )
    fun(t + C6 * h, address(ytmp, 0), address(K, 5 * n), address(data, 0))
    for i in range(n):
        ynew[i] = y[i] + h * (B1 * K[0, i] + B3 * K[2, i] + B4 * K[3, i] + B6 * K[5, i])


@njit(cache=True, nogil=True, error_model="numpy")
def ck_error(K, h, y, ynew, rtol, atol):
    """scipy's RMS error norm of the step just taken (``inf`` if not finite)."""
    n = y.shape[0]
    acc = 0.0
    for i in range(n):
        sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
        e = E1 * K[0, i] + E3 * K[2, i] + E4 * K[3, i] + E5 * K[4, i] + E6 * K[5, i]
        acc += (h * e / sc) ** 2
    err = np.sqrt(acc / n)
    return err if np.isfinite(err) else np.inf
