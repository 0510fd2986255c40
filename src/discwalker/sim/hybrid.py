"""Generic hybrid simulation: flow + guard + reset, compiled (no walker inside).

Build a :class:`HybridSystem` from five ``numba.cfunc`` objects (signatures in
:mod:`discwalker.sim.signatures`) and a data vector, then call
:func:`simulate`.  The result, :class:`HybridResult`, carries the accepted
points, the events and a :class:`Status` in plain English.  See
:mod:`discwalker.sim.examples` for a bouncing ball.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import cfunc

from ..errors import InputError
from ..interrupts import Interrupted, catching
from . import _hybrid as H
from .signatures import SAMPLE, SWITCH

#: status of a run stopped by Ctrl-C (SIGINT) or SIGTERM between two calls of the compiled loop
ST_INTERRUPTED = 100
#: ``Status.code`` of an interrupted run (the ``partial`` of the
#: :class:`~discwalker.interrupts.Interrupted` it raises)
INTERRUPTED = -2
#: accepted solver steps per call of the compiled loop: a Ctrl-C is seen (and
#: the results so far kept) within one such chunk; resuming is exact
CHUNK_STEPS = 20_000

STATUS_TEXT = {
    ST_INTERRUPTED: "interrupted",
    H.ST_T_END: "reached the time limit",
    H.ST_MAX_EVENTS: "completed the requested number of events",
    H.ST_MONITOR: "stopped by a validity check",
    H.ST_RESET: "the reset map failed",
    H.ST_NONFINITE: "the state became non-finite (NaN or infinity)",
    H.ST_STEP_TOO_SMALL: "the step size fell below 10 ulp: the dynamics are singular or stiff",
    H.ST_MAX_STEPS: "the maximum number of solver steps was reached; raise max_solver_steps",
}


@dataclass(frozen=True)
class HybridSystem:
    """Five compiled functions and the data vector they share.

    ``n_state``: state dimension; ``n_out``: outputs recorded per point by
    ``monitor``; ``n_info``: numbers written by ``reset`` per event;
    ``n_stats``: per-event statistics accumulated by ``monitor``.
    ``codes`` maps the monitor's/reset's failure codes to messages.
    ``sample`` (optional, signature ``SAMPLE``) is the time event called at
    ``t_sample`` and then at each time it returns (see
    :mod:`discwalker.sim._hybrid`); ``None``: no time event.
    """

    flow: object
    guard: object
    armed: object
    reset: object
    monitor: object
    n_state: int
    data: np.ndarray
    n_out: int = 1
    n_info: int = 1
    n_stats: int = 1
    codes: dict = field(default_factory=dict)
    sample: object = None
    t_sample: float = np.inf
    switch: object = None


@cfunc(SAMPLE, cache=True, nogil=True)
def no_sample(t, x_, data_):
    """The time event of a system without one: never again."""
    return np.inf


@cfunc(SWITCH, cache=True, nogil=True)
def no_switch(t, x_, data_):
    """The switching function of a system whose flow is smooth: one sign everywhere."""
    return 1.0


@dataclass(frozen=True)
class Status:
    """Why a run ended: ``ok`` (the requested work was done), a ``code``
    (0 = none, else the monitor's/reset's failure code), a ``message``, the
    time ``t`` and the event count ``events`` at which it ended."""

    ok: bool
    reason: str
    message: str
    t: float
    events: int
    code: int = 0

    def __str__(self) -> str:
        return self.message


@dataclass(frozen=True)
class HybridResult:
    """Accepted points ``t (N,)``, ``x (N, n)``, ``out (N, n_out)`` (pre- and
    post-event points both included, at the same time), and events
    ``event_t (E,)``, ``x_minus``/``x_plus (E, n)``, ``info (E, n_info)``,
    ``stats (E, n_stats)``, ``out_minus (E, n_out)`` (outputs at the pre-event
    point); ``x_final`` is the state at ``status.t``; ``solver_steps`` the
    number of accepted solver steps of the whole run."""

    t: np.ndarray
    x: np.ndarray
    out: np.ndarray
    event_t: np.ndarray
    x_minus: np.ndarray
    x_plus: np.ndarray
    info: np.ndarray
    stats: np.ndarray
    out_minus: np.ndarray
    x_final: np.ndarray
    status: Status
    solver_steps: int = 0


def simulate(
    system: HybridSystem,
    x0,
    *,
    t0: float = 0.0,
    t_end: float = np.inf,
    max_events: int = 1,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    max_step: float = np.inf,
    record: bool = True,
    capacity: int = 4096,
    max_solver_steps: int = 10_000_000,
) -> HybridResult:
    """Integrate ``system`` from ``(t0, x0)`` until ``t_end`` or ``max_events``.

    ``capacity``: initial number of recorded points per call of the compiled
    loop (the buffer doubles when full and the run resumes where it stopped);
    ``max_solver_steps``: the most accepted solver steps of the whole run.
    Returns a :class:`HybridResult`; the run never raises for a failure of
    the modelled system (it is reported in ``status``), only for bad arguments
    and for Ctrl-C or SIGTERM: :class:`~discwalker.interrupts.Interrupted`
    with the run so far in ``partial`` (a :class:`HybridResult` whose status
    says "interrupted", or the finished run if the signal came during its
    last chunk), so that an interrupted run is never taken for a finished one.
    """
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    if x0.shape != (system.n_state,):
        raise InputError(f"x0 must have shape ({system.n_state},), got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise InputError(f"x0 = {x0.tolist()} contains NaN or infinity")
    if max_events < 1:
        raise InputError(f"max_events = {max_events}: must be >= 1")
    if not (rtol > 0 and atol > 0):
        raise InputError(f"rtol = {rtol}, atol = {atol}: both must be > 0")
    if not np.isfinite(t_end) and max_events > 10_000_000:
        raise InputError("give a finite t_end or a finite max_events")
    n = system.n_state
    cap = capacity if record else 1
    chunks_t, chunks_x, chunks_o = [], [], []
    ev = {k: [] for k in ("t", "xm", "xp", "info", "stats", "out")}
    stats = np.zeros(system.n_stats)
    x = x0.copy()
    t = float(t0)
    h = 0.0
    first = 1
    steps_left = int(max_solver_steps)
    total_steps = 0
    total_events = 0
    sample = no_sample if system.sample is None else system.sample
    t_next = np.inf if system.sample is None else float(system.t_sample)
    with catching() as interrupted:
        while True:
            status, code, t, h, x, nev, steps, t_next = _chunk(
                system, x, t, t_end, max_events, total_events, rtol, atol, max_step, h,
                record, steps_left, cap, stats, first, chunks_t, chunks_x, chunks_o, ev,
                sample, t_next,
            )  # fmt: skip
            total_events += nev
            total_steps += steps
            steps_left -= steps
            first = 0
            if status == H.ST_POINTS_FULL:
                cap = min(cap * 2, 1 << 22)
            elif status == H.ST_MAX_EVENTS and total_events < max_events:
                pass
            elif status == H.ST_MAX_STEPS and steps_left > 0:
                pass  # the end of a chunk, not of the budget
            else:
                break
            if interrupted:
                status, code = ST_INTERRUPTED, INTERRUPTED
                break
    result = _result(system, n, status, code, t, x, total_events, total_steps, record,
                     chunks_t, chunks_x, chunks_o, ev)  # fmt: skip
    if interrupted:
        raise Interrupted(interrupted.signum, partial=result)
    return result


def _chunk(system, x, t, t_end, max_events, total_events, rtol, atol, max_step, h,
           record, steps_left, cap, stats, first, chunks_t, chunks_x, chunks_o, ev,
           sample, t_next):  # fmt: skip
    """One call of the compiled loop (at most :data:`CHUNK_STEPS` solver
    steps); appends its points and events.  Returns ``(status, code, t, h,
    x_final, events, steps, next sample time)``."""
    n = system.n_state
    ev_cap = int(min(max_events - total_events, 4096))
    T = np.empty(cap)
    X = np.empty((cap, n))
    O = np.empty((cap, system.n_out))
    ET = np.empty(ev_cap)
    EXM = np.empty((ev_cap, n))
    EXP = np.empty((ev_cap, n))
    EI = np.empty((ev_cap, system.n_info))
    ES = np.empty((ev_cap, system.n_stats))
    EO = np.empty((ev_cap, system.n_out))
    xf = np.empty(n)
    status, code, npts, nev, t, h, steps, t_next = H.run_hybrid(
        system.flow, system.guard, system.armed, system.reset, system.monitor,
        x, t, float(t_end), ev_cap, system.data, float(rtol), float(atol),
        float(max_step), float(h), bool(record), int(min(steps_left, CHUNK_STEPS)),
        T, X, O, ET, EXM, EXP, EI, ES, EO, stats, xf, first, sample, t_next,
        no_switch if system.switch is None else system.switch,
    )  # fmt: skip
    s0 = 0 if first else 1  # a resumed call repeats its starting point
    if record:
        chunks_t.append(T[s0:npts])
        chunks_x.append(X[s0:npts])
        chunks_o.append(O[s0:npts])
    for k, arr in zip(ev, (ET, EXM, EXP, EI, ES, EO), strict=True):
        ev[k].append(arr[:nev])
    return status, code, t, h, xf, nev, steps, t_next


def _result(system, n, status, code, t, x, total_events, total_steps, record,
            chunks_t, chunks_x, chunks_o, ev) -> HybridResult:  # fmt: skip
    cat = np.concatenate
    result_t = cat(chunks_t) if record else np.empty(0)
    result_x = cat(chunks_x) if record else np.empty((0, n))
    result_o = cat(chunks_o) if record else np.empty((0, system.n_out))
    ok = status in (H.ST_T_END, H.ST_MAX_EVENTS)
    if status in (H.ST_MONITOR, H.ST_RESET):
        reason = system.codes.get(code, f"failure code {code}")
    else:
        reason = STATUS_TEXT[status]
    st = Status(
        ok=ok,
        reason=reason,
        message=f"{reason} at t = {t:.6g} s after {total_events} event(s)",
        t=float(t),
        events=total_events,
        code=int(code),
    )
    return HybridResult(
        t=result_t,
        x=result_x,
        out=result_o,
        event_t=cat(ev["t"]),
        x_minus=cat(ev["xm"]),
        x_plus=cat(ev["xp"]),
        info=cat(ev["info"]),
        stats=cat(ev["stats"]),
        out_minus=cat(ev["out"]),
        x_final=x,
        status=st,
        solver_steps=total_steps,
    )
