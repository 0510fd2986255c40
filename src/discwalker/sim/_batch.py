"""Many runs of one hybrid system to their first event, in one compiled call
(the MFPT chain's one-step walks, :mod:`discwalker.closedloop.batch`): the
integration of :func:`discwalker.sim._hybrid.run_hybrid`, without a Python
call per run."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._dop853 import N_STAGES, N_STAGES_EXT, dense_coefficients, dense_eval, select_initial_step
from ._hybrid import (
    GO_ON,
    ST_MAX_EVENTS,
    ST_MAX_STEPS,
    ST_MONITOR,
    ST_RESET,
    ST_T_END,
    advance_switch,
    cross_switch,
    locate_event,
    locate_root,
    near_switch,
    run_hybrid,
    step_failure,
    step_on,
)
from ._pointers import address


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _start(reset, t0, x0, template, mod_idx, mod_row, pre_reset, dot_idx, dot_row, x, xp, info):
    """A run's ``data`` (a fresh copy of ``template``, ``data[mod_idx] =
    mod_row``) and its start in ``x``: ``x0``, or with ``pre_reset`` the
    reset of ``x0`` (the slots set again after it, and ``data[dot_idx]`` the
    product ``dot_row . x`` where ``dot_idx >= 0``)."""
    data = template.copy()
    for j in range(mod_idx.shape[0]):
        data[mod_idx[j]] = mod_row[j]
    for k in range(x.shape[0]):
        x[k] = x0[k]
    if pre_reset:
        reset(t0, address(x, 0), address(xp, 0), address(data, 0), address(info, 0))
        for j in range(mod_idx.shape[0]):
            data[mod_idx[j]] = mod_row[j]
        for k in range(x.shape[0]):
            x[k] = xp[k]
        if dot_idx >= 0:
            s = 0.0
            for k in range(dot_row.shape[0]):
                s += dot_row[k] * x[k]
            data[dot_idx] = s
    return data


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
    for i in range(N):
        data = _start(
            reset, t0, X0[i], template, mod_idx, mod_val[i], pre_reset, dot_idx, dot_row, x, xp,
            info,
        )  # fmt: skip
        # np.int64(1), np.False_: not the literals 1 and False, which would
        # compile run_hybrid a second time (numba specializes a jitted call
        # on literal arguments) where a walk from Python compiled it already
        status, code, npts, nev, t, h, steps, tn = run_hybrid(
            flow, guard, armed, reset, monitor, x, t0, t_end, np.int64(1), data, rtol, atol,
            max_step, 0.0, np.False_, max_solver_steps, T, X, OUT, EV_T, EV_XM, EV_XP, EV_INFO,
            EV_STATS, EV_OUT, stats, xf, np.int64(1), sample, np.inf, switch,
        )  # fmt: skip
        STATUS[i] = status
        CODE[i] = code
        for k in range(n):
            XM[i, k] = EV_XM[0, k] if nev >= 1 else np.nan


@njit(cache=True, nogil=True, error_model="numpy")
def run_group(
    flow,
    guard,
    armed,
    reset,
    monitor,
    switch,
    x0,
    data,
    slot,
    values,
    t0,
    rtol,
    atol,
    max_solver_steps,
    n_out,
    n_info,
    n_stats,
    XM,
    STATUS,
    CODE,
):
    """Runs ``j`` from one state ``x0`` that differ only in ``data[slot] =
    values[j]``, a slot that only ``guard`` and ``reset`` read (the foothold
    height of a one-step walk): until its event each run takes the same
    steps, so one integration serves them all.  The steps are
    :func:`~discwalker.sim._hybrid.run_hybrid`'s with ``max_events = 1``, no
    time event and no recording (its cut and crossing of switching surfaces
    included); each run's guard is followed along them, its event located on
    the step's interpolant as there, and at it the run's own checks (the
    monitor at the pre-event point, the reset on a copy of ``data``, the
    monitor after it) give its status, as :func:`run_batch` writes it: so the
    same ``XM``, ``STATUS``, ``CODE`` as one run each, bit for bit.  ``data``
    is the state after any pre-event reset (the caller's); it is used as
    workspace."""
    n = x0.shape[0]
    M = values.shape[0]
    K = np.empty((N_STAGES_EXT, n))
    F = np.empty((7, n))
    y = x0.copy()
    ynew = np.empty(n)
    ytmp = np.empty(n)
    ybuf = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    xplus = np.empty(n)
    xcut = np.empty(n)
    info = np.empty(n_info)
    out_row = np.empty(n_out)
    stats = np.zeros(n_stats)
    work = np.empty_like(data)
    g_old = np.empty(M)
    done = np.zeros(M, dtype=np.bool_)
    for j in range(M):
        STATUS[j] = ST_T_END
        CODE[j] = 0
        for k in range(n):
            XM[j, k] = np.nan
    keep = data[slot]
    t = t0
    t_end = np.inf
    flow(t, address(y, 0), address(f, 0), address(data, 0))
    code = monitor(t, address(y, 0), address(data, 0), address(out_row, 0), address(stats, 0), 1)
    if code != 0:
        for j in range(M):
            STATUS[j] = ST_MONITOR
            CODE[j] = code
        return
    for j in range(M):
        data[slot] = values[j]
        g_old[j] = guard(t, address(y, 0), address(data, 0))
    data[slot] = keep
    sw_old = switch(t, address(y, 0), address(data, 0))
    aimed = False
    h_resume = 0.0
    h_abs = select_initial_step(flow, t, y, f, t_end, np.inf, rtol, atol, data, ytmp, f1)
    steps = 0
    left = M
    status = ST_T_END
    while left > 0:
        if steps >= max_solver_steps:
            status = ST_MAX_STEPS
            break
        accepted, t_new, h, h_abs, cut, h_free = advance_switch(
            flow, switch, sw_old, t, y, f, h_abs, t_end, np.inf, rtol, atol, K, data, ynew, ytmp
        )  # fmt: skip
        if accepted:
            steps += 1
        stop = step_failure(accepted, f, ynew)
        if stop != GO_ON:
            status = stop
            break
        tc = -np.inf
        t_hint = -np.inf
        near, h_resume = near_switch(cut, aimed, h_resume, h_free)
        aimed = False
        sw_end = 0.0
        have_F = False
        if near:
            dense_coefficients(flow, t, h, y, ynew, K[N_STAGES], K, data, F, ytmp)
            have_F = True
            sw_end = switch(t_new, address(ynew, 0), address(data, 0))
            tc, t_hint = cross_switch(switch, t, h, F, y, sw_end, t_end, data, xcut)
        crossed = tc > t_new
        # ---- each run's guard on this step: its event, or the step goes on
        for j in range(M):
            if done[j]:
                continue
            data[slot] = values[j]
            if crossed:
                g_new = guard(tc, address(xcut, 0), address(data, 0))
            else:
                g_new = guard(t_new, address(ynew, 0), address(data, 0))
            fired = False
            te = 0.0
            if g_old[j] > 0.0 and g_new <= 0.0:
                if crossed:
                    te = locate_root(guard, t, tc, g_old[j], g_new, t, h, F, y, data, ybuf)
                else:
                    if not have_F:
                        dense_coefficients(flow, t, h, y, ynew, K[N_STAGES], K, data, F, ytmp)
                        have_F = True
                    te = locate_event(guard, t, h, F, y, g_old[j], g_new, data, ybuf)
                dense_eval(F, y, (te - t) / h, ybuf)
                if armed(te, address(ybuf, 0), address(data, 0)) > 0.0:
                    fired = True
            g_old[j] = g_new
            if not fired:
                continue
            # ---- run j's event at te, pre-event state ybuf: its own checks
            done[j] = True
            left -= 1
            for k in range(data.shape[0]):
                work[k] = data[k]
            c = monitor(
                te, address(ybuf, 0), address(work, 0), address(out_row, 0), address(stats, 0), 0
            )
            if c != 0:
                STATUS[j] = ST_MONITOR
                CODE[j] = c
                continue
            c = reset(te, address(ybuf, 0), address(xplus, 0), address(work, 0), address(info, 0))
            for k in range(n):
                XM[j, k] = ybuf[k]
            if c != 0:
                STATUS[j] = ST_RESET
                CODE[j] = c
                continue
            flow(te, address(xplus, 0), address(f1, 0), address(work, 0))
            c = monitor(
                te, address(xplus, 0), address(work, 0), address(out_row, 0), address(stats, 0), 1
            )
            STATUS[j] = ST_MONITOR if c != 0 else ST_MAX_EVENTS
            CODE[j] = c
        data[slot] = keep
        if left == 0:
            break
        # ---- the step goes on for the runs still walking
        t, sw_old, h_abs, h_resume, aimed = step_on(
            flow, switch, t_new, tc, y, ynew, xcut, f, K, data, near, sw_end, t_hint, h_abs,
            h_resume,
        )  # fmt: skip
        code = monitor(
            t, address(y, 0), address(data, 0), address(out_row, 0), address(stats, 0), 0
        )
        if code != 0:
            status = ST_MONITOR
            break
    for j in range(M):
        if not done[j]:
            STATUS[j] = status
            CODE[j] = code if status == ST_MONITOR else 0


@njit(cache=True, nogil=True, error_model="numpy")
def run_batch_grouped(
    flow,
    guard,
    armed,
    reset,
    monitor,
    switch,
    X0,
    template,
    mod_idx,
    mod_val,
    vary,
    starts,
    dot_idx,
    dot_row,
    t0,
    rtol,
    atol,
    max_solver_steps,
    n_out,
    n_info,
    n_stats,
    XM,
    STATUS,
    CODE,
):
    """:func:`run_batch` (``pre_reset`` on, no time event) for runs in groups:
    the rows ``starts[g] .. starts[g + 1] - 1`` share ``X0`` and every
    modification but column ``vary`` (a slot only ``guard`` and ``reset``
    read), and each group is one :func:`run_group`: the same results as
    :func:`run_batch`, bit for bit, for about one run's integration a group."""
    n = X0.shape[1]
    xp = np.empty(n)
    info = np.empty(n_info)
    x = np.empty(n)
    for g in range(starts.shape[0] - 1):
        a = starts[g]
        b = starts[g + 1]
        data = _start(
            reset, t0, X0[a], template, mod_idx, mod_val[a], True, dot_idx, dot_row, x, xp, info
        )  # fmt: skip
        values = mod_val[a:b, vary].copy()
        run_group(
            flow, guard, armed, reset, monitor, switch, x, data, mod_idx[vary], values, t0,
            rtol, atol, max_solver_steps, n_out, n_info, n_stats, XM[a:b], STATUS[a:b],
            CODE[a:b],
        )  # fmt: skip
