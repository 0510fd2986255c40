"""Many runs of one hybrid system to their first event, in one compiled call
(the MFPT chain's one-step walks, :mod:`discwalker.closedloop.batch`): the
integration of :func:`discwalker.sim._hybrid.run_hybrid`, without a Python
call per run."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._hybrid import run_hybrid
from ._pointers import address


@njit(cache=True, nogil=True, error_model="numpy")
def run_batch(
    flow,
    guard,
    armed,
    reset,
    monitor,
    sample,
    switch,
    X0,
    template,
    mod_idx,
    mod_val,
    pre_reset,
    dot_idx,
    dot_row,
    t0,
    t_end,
    rtol,
    atol,
    max_step,
    max_solver_steps,
    n_out,
    n_info,
    n_stats,
    XM,
    STATUS,
    CODE,
):
    """Many independent runs of one hybrid system to its first event, without
    recording: run ``i`` starts from ``X0[i]`` on a fresh copy of
    ``template`` with ``data[mod_idx[j]] = mod_val[i, j]``; with
    ``pre_reset`` the reset map is applied to ``X0[i]`` first (its code and
    info ignored: the run starts just after that event) and the
    modifications are written again (the reset may have changed those slots),
    then ``data[dot_idx] = dot_row . x`` when ``dot_idx >= 0`` (a slot that
    depends on the post-event state).  Writes the pre-event state of the run's
    event to ``XM[i]`` (NaN without one), its status (``ST_*``; ``ST_MAX_EVENTS``:
    the event was reached and its reset succeeded) to ``STATUS[i]`` and the
    failure code to ``CODE[i]``.  The same integration as :func:`run_hybrid`
    with ``max_events = 1`` and no time event (``sample`` is never called),
    ``switch`` the system's switching function (``no_switch``: none)."""
    N, n = X0.shape
    T = np.empty(1)
    X = np.empty((1, n))
    OUT = np.empty((1, n_out))
    EV_T = np.empty(1)
    EV_XM = np.empty((1, n))
    EV_XP = np.empty((1, n))
    EV_INFO = np.empty((1, n_info))
    EV_STATS = np.empty((1, n_stats))
    EV_OUT = np.empty((1, n_out))
    stats = np.empty(n_stats)
    xf = np.empty(n)
    xp = np.empty(n)
    info = np.empty(n_info)
    x = np.empty(n)
    m = mod_idx.shape[0]
    for i in range(N):
        data = template.copy()
        for j in range(m):
            data[mod_idx[j]] = mod_val[i, j]
        for k in range(n):
            x[k] = X0[i, k]
        if pre_reset:
            reset(t0, address(x, 0), address(xp, 0), address(data, 0), address(info, 0))
            for j in range(m):
                data[mod_idx[j]] = mod_val[i, j]
            for k in range(n):
                x[k] = xp[k]
            if dot_idx >= 0:
                s = 0.0
                for k in range(dot_row.shape[0]):
                    s += dot_row[k] * x[k]
                data[dot_idx] = s
        status, code, npts, nev, t, h, steps, tn = run_hybrid(
            flow, guard, armed, reset, monitor, x, t0, t_end, 1, data, rtol, atol, max_step,
            0.0, False, max_solver_steps, T, X, OUT, EV_T, EV_XM, EV_XP, EV_INFO, EV_STATS,
            EV_OUT, stats, xf, 1, sample, np.inf, switch,
        )  # fmt: skip
        STATUS[i] = status
        CODE[i] = code
        for k in range(n):
            XM[i, k] = EV_XM[0, k] if nev >= 1 else np.nan
