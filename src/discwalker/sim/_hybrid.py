"""Compiled hybrid-system loop: flow, guard, reset (knows nothing of walkers).

A hybrid system is five first-class functions (``numba.cfunc``) sharing one
flat ``data`` array (``data[0]`` holds its length):

==========  ===============================================================
flow        ``void(t, x*, dx*, data*)``: ``dx = f(t, x)``
guard       ``float64(t, x*, data*)``: an event is a crossing of the guard
            from ``> 0`` to ``<= 0`` (downward)
armed       ``float64(t, x*, data*)``: the crossing counts only where
            ``armed > 0`` (e.g. "the swing foot is ahead of the stance foot")
reset       ``int64(t, x-*, x+*, data*, info*)``: jump map; writes ``x+`` and
            ``info`` (impulse ...), may update ``data``; returns 0 or a
            failure code
monitor     ``int64(t, x*, data*, out*, stats*, first)``: called at every
            accepted point; writes the recorded outputs ``out`` and updates the
            per-event statistics ``stats`` (``first`` = 1 at the first point
            after a reset); returns 0 or a failure code that stops the run
sample      ``float64(t, x*, data*)``: the *time event* (optional): called
            when the integration reaches the sample time ``t_next`` exactly
            (no step crosses it); may update ``data`` (e.g. the torques a
            sampled controller holds until its next sample) and returns the
            next sample time (``inf``: no more samples); it must not change
            what the guard reads (the guard is not re-evaluated after it)
switch      ``float64(t, x*, data*)``: where the flow is not smooth
            (optional): a change of its sign marks a surface across which
            the flow or its low derivatives jump (a law's branch); the
            integration does not step across it blindly (below)
==========  ===============================================================

With no sample time (``t_next = inf``) the loop takes exactly the steps it
takes without the time event.  After a sample the flow may have changed
discontinuously, so the derivative at the sample point is re-evaluated (the
step size is kept; the error control rejects it if the new flow needs less).
A sample time that coincides with the end of a step that also crosses the
guard is taken after the guard event (the state event is located first).
A step cut short by the next sample (shorter than the step DOP853 proposes)
is first tried with the 5th-order Cash-Karp pair of :mod:`._cashkarp`
(5 new evaluations instead of 12, the same tolerance by its own error
estimate); it is kept unless its error estimate fails or the guard changes
sign in it, and DOP853's step-size proposal is left as it was.

Events are located on the DOP853 dense output by Brent's method to
``4 eps |t|``, so the event time is as accurate as the solution itself, not
limited to the output grid.

A step across a jump of the flow is never accurate: the error control
rejects it, shrinks the step onto the jump and crawls through it (a jump in
the accelerations costs dozens of rejected steps: the error of a step across
it scales with ``h``, not ``h^8``).  With a ``switch`` function a trial step
whose end has the other sign is cut, by the secant of the switch's values,
to end :data:`SWITCH_SHORT` of the way short of the surface; that step is
smooth, its interpolant continued a little past its end
(:data:`SWITCH_REACH`) locates the surface by Brent's method, and the
integration goes on from the interpolant's point just past it (the state is
continuous there, only the flow changes: the flow is evaluated anew) with the
step size tried before the cut.  Where the cut step ends further short (the
secant misjudged: the switch's value past the surface is the other branch's),
its interpolant continued by up to a step says where the surface is, and the
next step is aimed to end :data:`SWITCH_SHORT` of the way short of that.  A
switch that keeps its sign changes nothing: the steps are those without one,
bit for bit.

Length: about 600 lines: one integration loop (DOP853 steps, the time
event's Cash-Karp steps, Brent's event location, the switching surfaces'
cut and crossing) that every simulation of the package runs through, kept
in one module so that the batches of :mod:`discwalker.sim._batch` take the
same steps by calling the same functions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._cashkarp import N_CK, ck_error, ck_step
from ._dop853 import (
    ERROR_EXPONENT,
    MAX_FACTOR,
    MIN_FACTOR,
    N_STAGES,
    N_STAGES_EXT,
    SAFETY,
    dense_coefficients,
    dense_eval,
    error_norm,
    rk_step,
    select_initial_step,
)
from ._pointers import address

# run status codes (mirrored in hybrid.py)
ST_T_END = 0
ST_MAX_EVENTS = 1
ST_MONITOR = 2
ST_RESET = 3
ST_NONFINITE = 4
ST_STEP_TOO_SMALL = 5
ST_POINTS_FULL = 6
ST_MAX_STEPS = 7

EPS = np.finfo(np.float64).eps


@njit(cache=True, nogil=True, error_model="numpy")
def _g_at(guard, t, t_old, h, F, y_old, ybuf, data):
    dense_eval(F, y_old, (t - t_old) / h, ybuf)
    return guard(t, address(ybuf, 0), address(data, 0))


@njit(cache=True, nogil=True, error_model="numpy")
def locate_event(guard, t_old, h, F, y_old, g_old, g_new, data, ybuf):
    """Brent's method (scipy's ``brentq``) for the guard on the interpolant."""
    return locate_root(guard, t_old, t_old + h, g_old, g_new, t_old, h, F, y_old, data, ybuf)


@njit(cache=True, nogil=True, error_model="numpy")
def locate_root(fun, a, b, fa, fb, t_old, h, F, y_old, data, ybuf):
    """Brent's method (scipy's ``brentq``) for ``fun(t, x(t))`` on ``[a, b]``,
    ``x(t)`` the interpolant ``F`` of the step ``[t_old, t_old + h]`` (``a``,
    ``b`` may lie past its end: the interpolant continued)."""
    xpre = a
    xcur = b
    fpre = fa
    fcur = fb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    for _ in range(200):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (4 * EPS + 4 * EPS * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = _g_at(fun, xcur, t_old, h, F, y_old, ybuf, data)
    return xcur


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _record(monitor, t, x, data, out_row, stats, first, T, X, OUT, npts, record):
    code = monitor(
        t, address(x, 0), address(data, 0), address(out_row, 0), address(stats, 0), first
    )
    if record:
        T[npts] = t
        X[npts, :] = x
        OUT[npts, :] = out_row
        npts += 1
    return code, npts


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _error_control(K, h, y, ynew, rtol, atol, h_abs, rejected):
    """The verdict on a trial step of size ``h_abs`` (stages ``K``, end
    ``ynew``): ``(accepted, h_abs)``, the size to go on with (accepted: the
    next step's, never larger after a rejection; rejected: the retry's)."""
    err = error_norm(K, h, y, ynew, rtol, atol)
    if not np.isfinite(err):
        err = 1e10
    if err < 1.0:
        if err == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        return True, h_abs * factor
    return False, h_abs * max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT)


@njit(cache=True, nogil=True, error_model="numpy")
def advance(flow, t, y, f, h_abs, t_end, max_step, rtol, atol, K, data, ynew, ytmp):
    """One *accepted* DOP853 step from ``(t, y)`` (scipy's ``_step_impl``).

    Returns ``(ok, t_new, h, h_abs_next)``; ``ok`` is false when the step size
    fell below ``10 ulp(t)``.  ``ynew`` and ``K`` hold the new state and stages.
    """
    min_step = 10 * abs(np.nextafter(t, np.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    rejected = False
    while True:
        if h_abs < min_step:
            return False, t, 0.0, h_abs
        t_new = t + h_abs
        if t_new > t_end:
            t_new = t_end
        h = t_new - t
        h_abs = abs(h)
        rk_step(flow, t, y, f, h, K, data, ynew, ytmp)
        ok, h_abs = _error_control(K, h, y, ynew, rtol, atol, h_abs, rejected)
        if ok:
            return True, t_new, h, h_abs
        rejected = True


#: a step that would cross a switching surface is cut to end this fraction
#: of its way to the surface short of it (the surface is then located on its
#: interpolant continued past its end, :data:`SWITCH_REACH`)
SWITCH_SHORT = 1e-2
#: how far past a cut step's end [fraction of the step] its interpolant is
#: continued to find the surface (beyond: no crossing yet, stepping goes on)
SWITCH_REACH = 5e-2


@njit(cache=True, nogil=True, error_model="numpy")
def advance_switch(
    flow, switch, sw_old, t, y, f, h_abs, t_end, max_step, rtol, atol, K, data, ynew, ytmp
):
    """:func:`advance` that stops short of a switching surface: a trial step
    whose end has ``switch`` of the other sign than ``sw_old`` (the value at
    ``(t, y)``) is not tried for its error but cut, by the secant of the
    switch's two values, to end :data:`SWITCH_SHORT` of the way short of the
    surface (where the flow is smooth), and tried again.  Without a sign
    change it is :func:`advance` operation for operation (the same bits).

    Returns ``(ok, t_new, h, h_abs_next, cut, h_free)``: ``cut``, the step
    was cut (the surface is just ahead); ``h_free``, the step size tried
    before the first cut (to go on with past the surface)."""
    min_step = 10 * abs(np.nextafter(t, np.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    rejected = False
    cut = False
    h_free = h_abs
    while True:
        if h_abs < min_step:
            return False, t, 0.0, h_abs, cut, h_free
        t_new = t + h_abs
        if t_new > t_end:
            t_new = t_end
        h = t_new - t
        h_abs = abs(h)
        rk_step(flow, t, y, f, h, K, data, ynew, ytmp)
        sw_new = switch(t + h, address(ynew, 0), address(data, 0))  # rk_step's last stage
        if (sw_old > 0.0) != (sw_new > 0.0) and np.isfinite(sw_new) and np.isfinite(sw_old):
            frac = sw_old / (sw_old - sw_new)
            if frac > 1.0:
                frac = 1.0
            h_cut = h_abs * frac * (1.0 - SWITCH_SHORT)
            if h_cut >= 4 * min_step:
                if not cut:
                    h_free = h_abs
                cut = True
                h_abs = h_cut
                continue
        ok, h_abs = _error_control(K, h, y, ynew, rtol, atol, h_abs, rejected)
        if ok:
            return True, t_new, h, h_abs, cut, h_free
        rejected = True


@njit(cache=True, nogil=True, error_model="numpy")
def cross_switch(switch, t, h, F, y, sw_end, t_stop, data, ybuf):
    """After a cut step ``[t, t + h]``: ``(tc, t_hint)``.  ``tc``, the first
    point past the switching surface on the step's interpolant ``F``
    continued (at most :data:`SWITCH_REACH` of the step, not past
    ``t_stop``), its state in ``ybuf``; ``-inf`` where the surface is not
    there.  Then ``t_hint``: where the interpolant continued further (up to
    one step) meets it, to aim the next step at (``-inf``: not within a step)."""
    t_end = t + h
    sw_prev = sw_end
    t_prev = t_end
    for k in range(3):
        reach = SWITCH_REACH if k == 0 else (0.25 if k == 1 else 1.0)
        t_far = min(t_end + reach * h, t_stop)
        if not t_far > t_prev:
            return -np.inf, -np.inf
        dense_eval(F, y, (t_far - t) / h, ybuf)
        sw_far = switch(t_far, address(ybuf, 0), address(data, 0))
        if not np.isfinite(sw_far):
            return -np.inf, -np.inf
        if (sw_far > 0.0) != (sw_end > 0.0):
            break
        if k == 2:
            return -np.inf, -np.inf
        sw_prev = sw_far
        t_prev = t_far
    tc = locate_root(switch, t_prev, t_far, sw_prev, sw_far, t, h, F, y, data, ybuf)
    if k > 0:
        return -np.inf, tc
    step = 4 * EPS * abs(tc) + 1e-300
    for _ in range(60):  # onto the far side, ulps at a time
        if tc > t_far:
            tc = t_far
        dense_eval(F, y, (tc - t) / h, ybuf)
        if (switch(tc, address(ybuf, 0), address(data, 0)) > 0.0) != (sw_end > 0.0):
            return tc, tc
        if tc == t_far:
            return -np.inf, -np.inf
        tc += step
        step *= 2.0
    return -np.inf, -np.inf


#: :func:`step_failure`'s verdict for a step the run goes on from
GO_ON = -1


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def step_failure(accepted, f, ynew):
    """The status that ends a run after :func:`advance_switch`, or
    :data:`GO_ON`: no step could be taken (``ST_NONFINITE`` where the flow or
    the trial state is not finite, else ``ST_STEP_TOO_SMALL``), or the
    accepted step ends on a state that is not finite."""
    n = ynew.shape[0]
    if not accepted:
        status = ST_STEP_TOO_SMALL
        for i in range(n):
            if not (np.isfinite(f[i]) and np.isfinite(ynew[i])):
                status = ST_NONFINITE
        return status
    for i in range(n):
        if not np.isfinite(ynew[i]):
            return ST_NONFINITE
    return GO_ON


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def near_switch(cut, aimed, h_resume, h_free):
    """After an accepted step: ``(near, h_resume)``.  ``near``, a switching
    surface is just ahead (the step was cut, or aimed at it); ``h_resume``, the
    step size to go on with past it (the size tried before the first cut of
    the approach; 0 once away from it)."""
    near = cut or aimed
    if cut and not h_resume > 0.0:
        h_resume = h_free
    elif not near:
        h_resume = 0.0
    return near, h_resume


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def step_on(
    flow, switch, t_new, tc, y, ynew, xcut, f, K, data, near, sw_end, t_hint, h_abs, h_resume
):
    """Move a run to the end of an accepted step with no event on it: past the
    switching surface (``tc > t_new``: to ``tc`` on the interpolant, state
    ``xcut``, with the step size tried before the cut) or to ``t_new`` (the
    stages' last row is the flow there; a surface a little further on, at
    ``t_hint``, is aimed at).  ``y`` and ``f`` become the new state and flow.
    Returns ``(t, sw_old, h_abs, h_resume, aimed)``."""
    if tc > t_new:
        y[:] = xcut
        flow(tc, address(y, 0), address(f, 0), address(data, 0))
        return tc, switch(tc, address(y, 0), address(data, 0)), h_resume, 0.0, False
    t = t_new
    y[:] = ynew
    for i in range(y.shape[0]):
        f[i] = K[N_STAGES, i]
    aimed = False
    if near:
        sw_old = sw_end
        if t_hint > t:  # the surface a little further on: the next step stops short of it
            h_abs = min(h_abs, (t_hint - t) * (1.0 - SWITCH_SHORT))
            aimed = True
    else:
        sw_old = switch(t, address(y, 0), address(data, 0))
    return t, sw_old, h_abs, h_resume, aimed


@njit(cache=True, nogil=True, error_model="numpy")
def run_hybrid(
    flow,
    guard,
    armed,
    reset,
    monitor,
    x0,
    t0,
    t_end,
    max_events,
    data,
    rtol,
    atol,
    max_step,
    h_init,
    record,
    max_solver_steps,
    T,
    X,
    OUT,
    EV_T,
    EV_XM,
    EV_XP,
    EV_INFO,
    EV_STATS,
    EV_OUT,
    stats,
    x_final,
    first0,
    sample,
    t_next,
    switch,
):
    """Integrate from ``(t0, x0)`` until ``t_end``, ``max_events`` events or a stop.

    ``T/X/OUT`` receive the accepted points when ``record`` is true (their
    length is the capacity; a full buffer ends the call with
    ``ST_POINTS_FULL`` so the caller can resume from ``x_final``).  Event
    buffers ``EV_*`` must hold ``max_events`` rows (``EV_OUT`` gets the
    monitor's outputs at the pre-event point).  ``stats`` is the running
    per-event statistics row (copied into ``EV_STATS`` at each event, then
    re-initialized by the monitor's ``first`` flag).  ``first0`` is 1 for a
    fresh start and 0 when resuming a run (the statistics then carry on).

    At most ``max_solver_steps`` accepted steps are taken (then
    ``ST_MAX_STEPS``).  Returns ``(status, code, n_points, n_events, t, h,
    steps)``; ``x_final`` holds the state at ``t``, ``h`` the step size to
    resume with and ``steps`` the number of accepted steps taken.

    ``sample`` and ``t_next``: the time event (module docstring); the next
    sample time after the call is returned last, to resume with.

    ``switch``: where the flow is not smooth (module docstring); a function
    that never changes sign (``no_switch``) leaves every step as it was.
    """
    n = x0.shape[0]
    cap = T.shape[0]
    K = np.empty((N_STAGES_EXT, n))
    KC = np.empty((N_CK, n))
    F = np.empty((7, n))
    y = x0.copy()
    ynew = np.empty(n)
    ytmp = np.empty(n)
    ybuf = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    xplus = np.empty(n)
    xcut = np.empty(n)
    info = np.empty(EV_INFO.shape[1])
    out_row = np.empty(OUT.shape[1])
    t = t0
    npts = 0
    nev = 0
    code = 0
    status = ST_T_END

    if t_next <= t:
        t_next = sample(t, address(y, 0), address(data, 0))  # a sample at the start
    flow(t, address(y, 0), address(f, 0), address(data, 0))
    code, npts = _record(monitor, t, y, data, out_row, stats, first0, T, X, OUT, npts, record)
    if code != 0:
        x_final[:] = y
        return ST_MONITOR, code, npts, nev, t, h_init, 0, t_next
    g_old = guard(t, address(y, 0), address(data, 0))
    sw_old = switch(t, address(y, 0), address(data, 0))
    aimed = False
    h_resume = 0.0  # the step size tried before the first cut towards a surface
    if h_init > 0:
        h_abs = h_init
    else:
        h_abs = select_initial_step(flow, t, y, f, t_end, max_step, rtol, atol, data, ytmp, f1)
    steps = 0
    while True:
        if t >= t_end:
            status = ST_T_END
            break
        if steps >= max_solver_steps:
            status = ST_MAX_STEPS
            break
        if record and npts + 3 > cap:
            status = ST_POINTS_FULL
            break
        t_stop = t_end if t_next >= t_end else t_next
        short = False
        if t_stop == t_next and t_next - t <= h_abs and t_next - t <= max_step:
            # a step cut by the next sample: try the cheaper 5th-order pair
            # (module _cashkarp); kept only if it meets the tolerance and the
            # guard keeps its sign (events are located on DOP853 steps)
            h = t_next - t
            ck_step(flow, t, y, f, h, KC, data, ynew, ytmp)
            ok = ck_error(KC, h, y, ynew, rtol, atol) < 1.0
            for i in range(n):
                if not np.isfinite(ynew[i]):
                    ok = False
            if ok:
                t_new = t_next
                g_new = guard(t_new, address(ynew, 0), address(data, 0))
                short = not (g_old > 0.0 and g_new <= 0.0)
        if short:
            # ---- accepted, ending at the sample: the time event ----
            steps += 1
            y[:] = ynew
            t = t_next
            t_next = sample(t, address(y, 0), address(data, 0))
            flow(t, address(y, 0), address(f, 0), address(data, 0))
            g_old = g_new  # the guard at this (t, x), not changed by the sample
            sw_old = switch(t, address(y, 0), address(data, 0))
            code, npts = _record(monitor, t, y, data, out_row, stats, 0, T, X, OUT, npts, record)
            if code != 0:
                status = ST_MONITOR
                break
            continue
        accepted, t_new, h, h_abs, cut, h_free = advance_switch(
            flow, switch, sw_old, t, y, f, h_abs, t_stop, max_step, rtol, atol, K, data, ynew, ytmp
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
        if near:
            # the switching surface just ahead: across it on the interpolant
            dense_coefficients(flow, t, h, y, ynew, K[N_STAGES], K, data, F, ytmp)
            sw_end = switch(t_new, address(ynew, 0), address(data, 0))
            tc, t_hint = cross_switch(switch, t, h, F, y, sw_end, t_stop, data, xcut)
        if tc > t_new:
            g_new = guard(tc, address(xcut, 0), address(data, 0))
        else:
            g_new = guard(t_new, address(ynew, 0), address(data, 0))
        fired = False
        if g_old > 0.0 and g_new <= 0.0:
            if tc > t_new:
                te = locate_root(guard, t, tc, g_old, g_new, t, h, F, y, data, ybuf)
            else:
                dense_coefficients(flow, t, h, y, ynew, K[N_STAGES], K, data, F, ytmp)
                te = locate_event(guard, t, h, F, y, g_old, g_new, data, ybuf)
            dense_eval(F, y, (te - t) / h, ybuf)
            if armed(te, address(ybuf, 0), address(data, 0)) > 0.0:
                fired = True
        if not fired:
            crossed = tc > t_new
            t, sw_old, h_abs, h_resume, aimed = step_on(
                flow, switch, t_new, tc, y, ynew, xcut, f, K, data, near, sw_end, t_hint, h_abs,
                h_resume,
            )  # fmt: skip
            g_old = g_new
            if not crossed and t >= t_next:
                # ---- time event: the sample at exactly t_next ----
                t = t_next
                t_next = sample(t, address(y, 0), address(data, 0))
                flow(
                    t, address(y, 0), address(f, 0), address(data, 0)
                )  # g_old is still the guard here
            code, npts = _record(monitor, t, y, data, out_row, stats, 0, T, X, OUT, npts, record)
            if code != 0:
                status = ST_MONITOR
                break
            continue
        # ---- event at te with pre-event state ybuf ----
        t = te
        code, npts = _record(monitor, t, ybuf, data, out_row, stats, 0, T, X, OUT, npts, record)
        if code != 0:
            y[:] = ybuf
            status = ST_MONITOR
            break
        code = reset(t, address(ybuf, 0), address(xplus, 0), address(data, 0), address(info, 0))
        EV_T[nev] = t
        EV_XM[nev, :] = ybuf
        EV_XP[nev, :] = xplus
        EV_INFO[nev, :] = info
        EV_STATS[nev, :] = stats
        EV_OUT[nev, :] = out_row
        nev += 1
        if code != 0:
            y[:] = ybuf
            status = ST_RESET
            break
        y[:] = xplus
        flow(t, address(y, 0), address(f, 0), address(data, 0))
        h_abs = select_initial_step(flow, t, y, f, t_end, max_step, rtol, atol, data, ytmp, f1)
        code, npts = _record(monitor, t, y, data, out_row, stats, 1, T, X, OUT, npts, record)
        if code != 0:
            status = ST_MONITOR
            break
        g_old = guard(t, address(y, 0), address(data, 0))
        sw_old = switch(t, address(y, 0), address(data, 0))
        if nev >= max_events:
            status = ST_MAX_EVENTS
            break
    x_final[:] = y
    return status, code, npts, nev, t, h_abs, steps, t_next


@njit(cache=True, nogil=True, error_model="numpy")
def integrate_plain(flow, x0, t0, t_end, data, rtol, atol, max_step, T, X):
    """Plain DOP853 integration recording accepted steps (no events); for tests.

    Returns the number of recorded points (``T``/``X`` capacity bounded).
    """
    n = x0.shape[0]
    K = np.empty((N_STAGES_EXT, n))
    y = x0.copy()
    ynew = np.empty(n)
    ytmp = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    t = t0
    flow(t, address(y, 0), address(f, 0), address(data, 0))
    h_abs = select_initial_step(flow, t, y, f, t_end, max_step, rtol, atol, data, ytmp, f1)
    T[0] = t
    X[0, :] = y
    npts = 1
    while t < t_end and npts < T.shape[0]:
        ok, t_new, h, h_abs = advance(
            flow, t, y, f, h_abs, t_end, max_step, rtol, atol, K, data, ynew, ytmp
        )
        if not ok:
            return -npts
        t = t_new
        y[:] = ynew
        for i in range(n):
            f[i] = K[N_STAGES, i]
        T[npts] = t
        X[npts, :] = y
        npts += 1
    return npts
