"""Simulate a :class:`~discwalker.closedloop.loop.ClosedLoop` into a :class:`Trajectory`."""

from __future__ import annotations

import numpy as np

from .. import checks
from ..interrupts import Interrupted
from ..sim.hybrid import simulate as simulate_hybrid
from . import layout as L
from .terrain import Terrain
from .trajectory import StepRecord, Trajectory, WalkStatus

#: codes that end a walk as it was asked to (the stopping step's rest)
STOP_CODES = frozenset(code for code, _ in L.STOPS.values())


def simulate(
    loop,
    x0,
    *,
    steps: int = 10,
    t_end: float | None = None,
    t0: float = 0.0,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    max_step: float = np.inf,
    record: bool = True,
    state=None,
    switching: bool = False,
) -> Trajectory:
    """Walk ``steps`` steps (or until ``t_end``) from ``x0 = (q, dq)``.

    The run never raises for a failure of the robot: a fall, a slip or a
    violated limit ends it early and is reported in ``Trajectory.status``
    with the time and the step.  ``record=False`` keeps only the per-step
    records (fast, for sweeps).  ``state``: controller state to resume from
    (``Trajectory.controller_state`` of a previous run).  Ctrl-C or SIGTERM
    raises :class:`~discwalker.interrupts.Interrupted` with the walk so far
    (status "interrupted") in ``partial``: an interrupted walk is never
    returned, so no caller can count it as a fall.  ``switching``: the
    integration steps onto the law's switching surfaces and across them
    (``ClosedLoop.hybrid_system``) instead of crawling through them.
    """
    r = loop.plant
    w = "simulate"
    x0 = checks.vector(w, f"x0 = (q, dq) for coordinates {r.coordinates}", x0, 2 * r.n)
    steps = checks.integer(w, "steps", steps, 1)
    t0 = checks.real(w, "t0", t0)
    if t_end is not None:
        t_end = checks.real(w, "t_end", t_end, t0, lo_open=True, finite=False)
    rtol = checks.real(w, "rtol", rtol, 0.0, 1.0, lo_open=True)
    atol = checks.real(w, "atol", atol, 0.0, 1.0, lo_open=True)
    max_step = checks.real(w, "max_step", max_step, 0.0, lo_open=True, finite=False)
    record = checks.flag(w, "record", record)
    switching = checks.flag(w, "switching", switching)
    system = loop.hybrid_system(t0, x0[: r.n], state, switching=switching)
    S = L.STATE
    ost = int(system.data[L.HEADER["state"]])
    t_first = t0 if state is None else float(state[S["t_start"]])
    first_index = 0 if state is None else int(state[S["steps"]])

    def trajectory(res):
        cs = system.data[ost : ost + len(S)].copy()
        return _to_trajectory(loop, res, t_first, first_index, steps, cs)

    try:
        res = simulate_hybrid(
            system,
            x0,
            t0=t0,
            t_end=np.inf if t_end is None else float(t_end),
            max_events=int(steps),
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            record=record,
        )
    except Interrupted as exc:
        raise exc.with_partial(trajectory(exc.partial)) from None
    return trajectory(res)


def _to_trajectory(loop, res, t0: float, first_index: int, steps: int, state) -> Trajectory:
    r = loop.plant
    n, nu, nr = r.n, r.n - 1, r.n_shape
    oi = L.out_layout(nu, nr)
    stats = L.stats_layout(nu)
    si, ev = stats.offsets, L.INFO.offsets  # plain lookups in the loop over steps
    max_u, y_cols = stats.slice("max_u"), oi.slice("y")
    u2_each = stats.slice("int_u2_each")
    est_sq, est_max = stats.slice("est_sq"), stats.slice("est_max")
    estimating = loop.sampling is not None and loop.sampling.sensing is not None
    ne = len(res.event_t)
    # world position of each stance foot: the next one is where the swing foot struck
    feet = np.zeros((ne + 1, 2))
    pts = np.empty((len(r.point_names()), 2))
    isw = r.point_index("swing_foot")
    points, p = r.kernels.points, r.p  # the kernel itself: x_minus is checked finite
    for k in range(ne):
        points(np.ascontiguousarray(res.x_minus[k, :n]), p, pts)
        feet[k + 1] = feet[k] + pts[isw]
    records = []
    t_prev = t0
    for k in range(ne):
        st, info = res.stats[k], res.info[k]
        records.append(
            StepRecord(
                index=first_index + k,
                t_start=t_prev,
                t_impact=float(res.event_t[k]),
                period=float(res.event_t[k] - t_prev),
                x_minus=res.x_minus[k].copy(),
                x_plus=res.x_plus[k].copy(),
                impulse=np.array([info[ev["ft"]], info[ev["fn"]]]),
                step_length=float(info[ev["step_length"]]),
                mean_disc_speed=float(info[ev["mean_disc"]]) if r.has_disc else float("nan"),
                max_torque=st[max_u].copy(),
                required_friction=float(max(st[si["max_mu"]], info[ev["mu_impact"]])),
                min_normal_force=float(st[si["min_fn"]]),
                liftoff_velocity=float(info[ev["v_trail"]]),
                int_u2=float(st[si["int_u2"]]),
                positive_work=float(st[si["int_pos_work"]]),
                abs_work=float(st[si["int_abs_work"]]),
                max_dq_d=float(st[si["max_dq_d"]]),
                max_disc_speed=float(st[si["max_disc_speed"]]),
                min_clearance=float(st[si["min_clearance"]]),
                saturated_time=float(st[si["sat_time"]]),
                limited_time=float(st[si["limited_time"]]),
                int_u2_each=st[u2_each].copy(),
                sigma_offset=float(info[ev["sigma_offset"]]),
                y_minus=res.out_minus[k, y_cols].copy(),
                terrain_height=float(info[ev["terrain"]]),
                terrain_slope=float(info[ev["terrain_slope"]]),
                **_estimation_fields(st, est_sq, est_max, si["est_n"], estimating),
                member=int(info[ev["member"]]),
            )
        )
        t_prev = float(res.event_t[k])
    s = res.status
    stopped = s.code in STOP_CODES  # a walk that ended as asked (at rest)
    if s.ok:
        reason = f"walked {ne} step(s)" if ne >= steps else f"reached t_end after {ne} step(s)"
    else:
        reason = L.CODES[s.code] if stopped else s.reason
    step = first_index + (ne if not s.ok else ne - 1)  # a stop: the stopping step's index
    detail = ""
    if not s.ok and not stopped and len(res.t):
        detail = failure_detail(loop, s.code, res.x[-1], res.out[-1], oi, step, records)
    status = WalkStatus(
        ok=s.ok or stopped, reason=reason, t=s.t, step=step, code=s.code, detail=detail
    )
    # dense series
    t = res.t
    step_index = np.searchsorted(res.event_t, t, side="left") if len(t) else np.zeros(0, int)
    # points exactly at an impact: the pre-impact copy belongs to the old step
    if len(t):
        post = np.zeros(len(t), dtype=bool)
        post[1:] = t[1:] == t[:-1]
        step_index = step_index + post
    feet_idx = np.minimum(step_index, ne)
    u = res.out[:, oi.slice("u")]
    return Trajectory(
        coordinates=r.coordinates,
        t=t,
        q=res.x[:, :n],
        dq=res.x[:, n:],
        u=u,
        grf=res.out[:, [oi["ft"], oi["fn"]]],
        saturated=res.out[:, oi["sat"]] > 0,
        y=res.out[:, y_cols],
        swing_height=res.out[:, oi["height"]],
        swing_ahead=res.out[:, oi["ahead"]],
        step_index=step_index,
        stance_x=feet[feet_idx, 0] if len(t) else np.zeros(0),
        stance_z=feet[feet_idx, 1] if len(t) else np.zeros(0),
        steps=records,
        status=status,
        x_final=res.x_final,
        controller=loop.kind,
        meta={"robot": r.name},
        controller_state=state,
        limited=res.out[:, oi["limited"]].astype(np.int64),
        dv=res.out[:, [oi["dv_shape"], oi["dv_rest"]]],
        estimation_error=res.out[:, oi.slice("est")] if estimating else None,
    )


def _estimation_fields(st, est_sq, est_max, i_n: int, estimating: bool) -> dict:
    """A step's ``estimation_rms`` and ``estimation_max`` from its statistics."""
    if not estimating:
        return {}
    count = st[i_n]
    if count <= 0:
        nan = np.full(est_sq.stop - est_sq.start, np.nan)
        return {"estimation_rms": nan, "estimation_max": nan.copy()}
    return {
        "estimation_rms": np.sqrt(st[est_sq] / count),
        "estimation_max": st[est_max].copy(),
    }


def failure_detail(loop, code: int, x, out, oi, step: int, records) -> str:
    """The culprit of a failed walk at its failing instant (the last recorded
    point ``x``, its outputs ``out``): for a torque limit the joint, the torque
    asked and the limit; for a disc-speed limit the speed and the limit; for a
    slip the friction demand ``|F_t| / F_n`` against ``mu``; for a lift-off the
    normal force; for an impact failure the impact's demand; on uneven ground
    the height (and slope) of the foothold ending the failing step."""
    r = loop.plant
    F = L.FAILURES
    lim = r.params.limits
    mu = r.params.environment.friction
    parts = []
    if code == F["torque_limit"][0]:
        names = r.coordinates[:-1]  # u acts on every coordinate but q_N
        u = out[oi.slice("u")]
        worst = None
        for j, c in enumerate(names):
            cap = lim.torque.get(c) if lim is not None else None
            if cap and (worst is None or abs(u[j]) / cap > worst[0]):
                worst = (abs(u[j]) / cap, c, u[j], cap)
        if worst is not None:
            _, c, uj, cap = worst
            parts.append(
                f"{c} asks {abs(uj):.4g} N m, limit {cap:.4g} N m (limits.torque.{c}); "
                "saturate (--saturate) clips the torques at their limits instead"
            )
    elif code == F["disc_speed_limit"][0] and r.has_disc and lim is not None:
        w = abs(x[r.n + r.index("q_d")])
        parts.append(
            f"|dq_d| = {w:.4g} rad/s, limit {lim.max_disc_speed:.4g} rad/s (limits.max_disc_speed)"
        )
    elif code == F["stance_slip"][0]:
        ft, fn = out[oi["ft"]], out[oi["fn"]]
        demand = abs(ft) / fn if fn > 0 else float("inf")
        parts.append(
            f"the stance foot needs a friction coefficient of {demand:.3f} there, more than "
            f"mu = {mu:.3g} "
            f"(F_t = {ft:.4g} N, F_n = {fn:.4g} N)"
        )
    elif code == F["stance_liftoff"][0]:
        parts.append(f"normal force F_n = {out[oi['fn']]:.4g} N")
    elif code in L.IMPACT_FAILURES and records:
        last = records[-1]
        ft, fn = last.impulse
        if code == F["impact_slip"][0] and fn > 0:
            parts.append(
                f"the impact needs a friction coefficient of {abs(ft) / fn:.3f}, more than "
                f"mu = {mu:.3g}"
            )
        else:
            parts.append(f"impact impulse P_t = {ft:.4g} N s, P_n = {fn:.4g} N s")
    ter = loop.terrain
    if not isinstance(ter, Terrain):  # a profile: the failure's own message places it
        return "; ".join(parts)
    k = step - 1 if code in L.IMPACT_FAILURES else step
    h, sl = ter.height(k), ter.slope(k)
    if h or sl:
        where = "above" if h >= 0 else "below"
        tilt = f", tilted {sl:+.4g} rad" if sl else ""
        parts.append(
            f"the foothold ending step {k} is {abs(h) * 1000:.3g} mm {where} the stance foot{tilt}"
        )
    return "; ".join(parts)


def friction_at_failure(tr) -> float | None:
    """The stance foot's friction demand ``|F_t| / F_n`` at a failed walk's
    last recorded instant (``None``: the walk succeeded, nothing was recorded,
    or the normal force was not positive)."""
    if tr.status.ok or not len(tr.t):
        return None
    ft, fn = tr.grf[-1]
    return float(abs(ft) / fn) if fn > 0 else None


def concatenate(parts: list[Trajectory]) -> Trajectory:
    """Join consecutive runs (each resumed from the previous one's final state
    and controller state) into one trajectory; the last part's status wins."""
    first = parts[0]
    cat = np.concatenate
    feet_x0 = 0.0
    feet_z0 = 0.0
    sx, sz, si = [], [], []
    idx0 = 0
    for p in parts:
        sx.append(p.stance_x + feet_x0)
        sz.append(p.stance_z + feet_z0)
        si.append(p.step_index + idx0)
        if len(p.stance_x):
            feet_x0 = float(sx[-1][-1])
            feet_z0 = float(sz[-1][-1])
        idx0 = int(si[-1][-1]) if len(si[-1]) else idx0
    return Trajectory(
        coordinates=first.coordinates,
        t=cat([p.t for p in parts]),
        q=cat([p.q for p in parts]),
        dq=cat([p.dq for p in parts]),
        u=cat([p.u for p in parts]),
        grf=cat([p.grf for p in parts]),
        saturated=cat([p.saturated for p in parts]),
        y=cat([p.y for p in parts]),
        swing_height=cat([p.swing_height for p in parts]),
        swing_ahead=cat([p.swing_ahead for p in parts]),
        step_index=cat(si),
        stance_x=cat(sx),
        stance_z=cat(sz),
        steps=[s for p in parts for s in p.steps],
        status=_joined_status(parts),
        x_final=parts[-1].x_final,
        controller=first.controller,
        meta={**first.meta, "segments": len(parts)},
        controller_state=parts[-1].controller_state,
        limited=None if any(p.limited is None for p in parts) else cat([p.limited for p in parts]),
        dv=None if any(p.dv is None for p in parts) else cat([p.dv for p in parts]),
        estimation_error=(
            None
            if any(p.estimation_error is None for p in parts)
            else cat([p.estimation_error for p in parts])
        ),
    )


def _joined_status(parts) -> WalkStatus:
    last = parts[-1].status
    if not last.ok:
        return last
    total = sum(p.n_steps for p in parts)
    return WalkStatus(ok=True, reason=f"walked {total} step(s)", t=last.t, step=last.step, code=0)
