"""A planned walk: ``simulate --plan FILE`` (start from standing at rest,
speed set-points per step or per time, a stop at rest in double support).

The plan file (TOML, or JSON with the same keys)::

    speeds = "0.30:0.45:0.05"   # the gait family (or step_lengths = "A:B:STEP" [m])
    by = "step"                 # set-point keys: step indices ("step") or times [s] ("time")
    start = "rest"              # "rest": standing, both feet down (the run's from_rest);
                                # "orbit": on the first member's orbit
    max_jump = 1                # members a switch may move (1: neighbours only)
    dwell = 1                   # steps on a member before the next switch
    stop_dwell = 2              # steps on the slowest member before the stopping step

    [[setpoint]]
    at = 0
    speed = 0.30                # [m/s]: the member of nearest speed (or member = K,
                                # or step_length = L for a step-length family)
    [[setpoint]]
    at = 6
    speed = 0.45
    [[setpoint]]
    at = 20
    stop = true                 # down to the slowest member, then the stopping step

The family is :func:`~discwalker.app.gaits.design_family` of the run's robot
and gait settings (cached); the first step walks the member of the first
set-point at key 0 (else the slowest), from rest with the run's start-up
rule.  The compiled loop switches members at impacts
(:mod:`discwalker.closedloop.schedule`); a stop walks down to the slowest
member, then the stopping step (:mod:`discwalker.gait.stopping`), and the walk
ends *at rest* (``WalkStatus.ok``, code ``layout.STOPS["at_rest"]``), or
after the run's ``steps``.

After the stop the robot stands in double support with its links at rest;
its disc may still spin (the momentum left at the end of the stopping step).
:func:`standing_check` says whether it can stand there (the two feet carry
the weight inside their friction cones) and how fast the disc can be braked
there: a disc torque ``tau`` on the standing robot is reacted by the two feet
(a statically indeterminate stance, solved as a linear program for the
largest ``|tau|`` with both normal forces positive and both reactions
inside their cones), the braking time is ``I |omega| / tau_brake``,
``tau_brake`` the smaller of half that largest torque and the disc motor's
stall torque.  This phase is computed, not simulated (the rigid engine has
no double-support phase).
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, read_input_file

#: standing after a stop: the least normal force of each foot, a fraction of the weight
STAND_MIN_NORMAL = 0.05

PLAN_KEYS = ("speeds", "step_lengths", "by", "start", "max_jump", "dwell", "stop_dwell", "setpoint")
SETPOINT_KEYS = ("at", "speed", "step_length", "member", "stop")


@dataclass(frozen=True)
class SetPoint:
    """``at`` a step index or a time [s]; one of ``speed`` [m/s],
    ``step_length`` [m], ``member`` (an index), or ``stop``."""

    at: float
    speed: float | None = None
    step_length: float | None = None
    member: int | None = None
    stop: bool = False


@dataclass(frozen=True)
class Plan:
    """A parsed plan file (see the module docstring)."""

    parameter: str
    values: tuple
    setpoints: tuple
    by: str = "step"
    start: str = "rest"
    max_jump: int = 1
    dwell: int = 1
    stop_dwell: int = 2
    origin: str = "<plan>"

    @classmethod
    def from_dict(cls, d: dict, origin: str = "<plan>") -> Plan:
        from ..gait.family import family_values

        if not isinstance(d, dict):
            raise InputError(f"{origin}: a plan is a table of keys ({', '.join(PLAN_KEYS)})")
        bad = [k for k in d if k not in PLAN_KEYS]
        if bad:
            raise InputError(f"{origin}: unknown key {bad[0]!r}; allowed: {', '.join(PLAN_KEYS)}")
        fam = [k for k in ("speeds", "step_lengths") if k in d]
        if len(fam) != 1:
            raise InputError(f"{origin}: give the family as speeds = 'A:B:STEP' or step_lengths")
        key = fam[0]
        values = tuple(family_values(str(d[key]), f"{origin}: {key}"))
        parameter = "speed" if key == "speeds" else "step_length"
        by = d.get("by", "step")
        if by not in ("step", "time"):
            raise InputError(f"{origin}: by = {by!r}: 'step' or 'time'")
        start = d.get("start", "rest")
        if start not in ("rest", "orbit"):
            raise InputError(f"{origin}: start = {start!r}: 'rest' or 'orbit'")
        ints = {}
        for k, dflt in (("max_jump", 1), ("dwell", 1), ("stop_dwell", 2)):
            v = d.get(k, dflt)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise InputError(f"{origin}: {k} = {v!r}: an integer >= 1")
            ints[k] = v
        raw = d.get("setpoint", [])
        if not isinstance(raw, list) or not raw:
            raise InputError(f"{origin}: no [[setpoint]] (at least one: at = 0, speed = ...)")
        sps = []
        for i, sp in enumerate(raw):
            where = f"{origin}: setpoint {i + 1}"
            if not isinstance(sp, dict):
                raise InputError(f"{where}: a table with at = ... and a target")
            bad = [k for k in sp if k not in SETPOINT_KEYS]
            if bad:
                raise InputError(
                    f"{where}: unknown key {bad[0]!r}; allowed: {', '.join(SETPOINT_KEYS)}"
                )
            at = sp.get("at")
            if not (isinstance(at, int | float) and not isinstance(at, bool) and np.isfinite(at)):
                raise InputError(f"{where}: at = {at!r}: a step index or a time [s]")
            if at < 0 or (by == "step" and float(at) != int(at)):
                raise InputError(f"{where}: at = {at!r}: a step index >= 0 (by = 'step')")
            goals = [k for k in ("speed", "step_length", "member", "stop") if k in sp]
            if len(goals) != 1 or (goals == ["stop"] and sp["stop"] is not True):
                raise InputError(
                    f"{where}: give exactly one of speed, step_length, member, stop = true"
                )
            g = goals[0]
            v = sp[g]
            if g in ("speed", "step_length") and not (
                isinstance(v, int | float) and not isinstance(v, bool) and v > 0
            ):
                raise InputError(f"{where}: {g} = {v!r}: a number > 0")
            if g == "member" and not (
                isinstance(v, int) and not isinstance(v, bool) and 0 <= v < len(values)
            ):
                raise InputError(f"{where}: member = {v!r}: 0 to {len(values) - 1}")
            sps.append(
                SetPoint(
                    float(at),
                    **({g: (float(v) if g != "member" and g != "stop" else v)}),
                )
            )
        if [s.at for s in sps] != sorted(s.at for s in sps):
            raise InputError(f"{origin}: the set-points must be in the order of their 'at'")
        return cls(parameter, values, tuple(sps), by, start, origin=origin, **ints)

    @classmethod
    def load(cls, path) -> Plan:
        path = Path(path)
        text = read_input_file(path, "plan", "TOML or JSON")
        try:
            d = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
        except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
            raise InputError(f"{path}: not a valid plan file ({exc})") from None
        return cls.from_dict(d, str(path))

    def target(self, fam, sp: SetPoint) -> int:
        """The member index (or :data:`~discwalker.closedloop.schedule.STOP`) of ``sp``."""
        from ..closedloop.schedule import STOP

        if sp.stop:
            return STOP
        if sp.member is not None:
            return int(sp.member)
        if sp.speed is not None:
            return int(np.argmin(np.abs(fam.speeds() - sp.speed)))
        if fam.parameter != "step_length":
            raise InputError(f"{self.origin}: step_length set-points need a step_lengths family")
        return fam.nearest(sp.step_length)


@dataclass
class PlannedWalk:
    """A planned walk's pieces: the ``plan``, the analysed ``family``, the
    stopping step (``stop_gait``, or ``None``), the per-set-point ``targets``
    and what the report needs (:func:`plan_report`)."""

    plan: Plan
    family: object
    stop_gait: object
    targets: tuple
    initial: int
    report: dict


def plan_scenario(exp, plan: Plan, model=None, stop_design=None):
    """``(scenario, family, stop_gait, initial, targets)`` of a planned walk:
    the :class:`~discwalker.app.scenario.Scenario` of its first member (gait,
    controller, start) whose loop switches members at impacts.
    ``stop_design``: keyword arguments of
    :func:`~discwalker.gait.stopping.stopping_gait` (``reserve``,
    ``envelope``; default: its own)."""
    from ..closedloop.schedule import STOP, Schedule
    from ..gait.stopping import REST_FRACTION, stopping_gait
    from .gaits import design_family, member_controller
    from .scenario import build_scenario

    given = {"from_rest", "from_orbit"} & exp.explicit
    if given and (plan.start == "rest") != (not exp["from_orbit"]):
        raise InputError(
            f"{', '.join(sorted(given))}: the plan {plan.origin} starts from the {plan.start} "
            "(its 'start' key); drop the option or change the plan"
        )
    if exp["engine"] != "rigid":
        raise InputError("--plan: the rigid engine only for now (--engine rigid)")
    if exp["control_rate"] is not None:
        raise InputError("--plan: continuous-time control only for now (no --control-rate)")
    model = model or exp.model()
    fam = design_family(exp, plan.parameter, plan.values, model=model)
    ctrls = [member_controller(exp, model, g) for g in fam.members]
    targets = tuple(plan.target(fam, sp) for sp in plan.setpoints)
    stop_gait = stop = None
    rest = 0.0
    if STOP in targets:
        stop_gait = stopping_gait(model, fam.members[0], **(stop_design or {}))
        stop = ctrls[0].stopping_blocks(stop_gait)
        rest = REST_FRACTION * float(stop_gait.V(stop_gait.q_plus)[0][0])
    first = [t for sp, t in zip(plan.setpoints, targets, strict=True) if sp.at == 0 and t >= 0]
    initial = first[0] if first else 0
    sch = Schedule(
        tuple(c.blocks() for c in ctrls),
        keys=tuple(sp.at for sp in plan.setpoints),
        targets=targets,
        by_time=plan.by == "time",
        initial=initial,
        stop=stop,
        max_jump=plan.max_jump,
        dwell=plan.dwell,
        stop_dwell=plan.stop_dwell,
        rest_speed=rest,
    )
    e0 = exp.replace(
        from_orbit=plan.start == "orbit",
        from_rest=exp["from_rest"] if plan.start == "rest" else None,
    )
    sc = build_scenario(
        e0, model=model, gait=fam.members[initial], controller=ctrls[initial], schedule=sch
    )
    return sc, fam, stop_gait, initial, targets


def standing_check(robot, x) -> dict:
    """The stance at the end of a stopped walk (``x = (q, dq)``, both feet on
    the ground, the links at rest): whether the two feet carry the robot's
    weight inside their friction cones, the largest disc torque they react
    (a linear program, see the module docstring), and the time to brake the
    disc's remaining speed there."""
    from scipy.optimize import linprog

    n = robot.n
    q, dq = np.asarray(x[:n], float), np.asarray(x[n:], float)
    p = robot.params
    mu = p.environment.friction
    mg = robot.total_mass * p.environment.gravity
    s = robot.slope
    # feet and centre of mass in the ground frame (tangent, normal), stance foot at 0
    cs, sn = np.cos(s), np.sin(s)
    R = np.array([[cs, -sn], [sn, cs]])
    foot = R @ robot.point("swing_foot", q)
    com = R @ robot.point("com", q)
    g = R @ np.array([0.0, -mg])  # weight in the ground frame
    # unknowns (Ft1, Fn1, Ft2, Fn2, tau): force and moment balance about the stance foot
    # F1 + F2 + g = 0;  x2 Fn2 - z2 Ft2 + (com x g) + tau_on_body = 0 (the disc's reaction)
    A_eq = np.array(
        [
            [1, 0, 1, 0, 0],
            [0, 1, 0, 1, 0],
            [0, 0, -foot[1], foot[0], -1.0],
        ]
    )
    b_eq = np.array([-g[0], -g[1], -(com[0] * g[1] - com[1] * g[0])])
    A_ub = np.array(
        [
            [1, -mu, 0, 0, 0],
            [-1, -mu, 0, 0, 0],
            [0, 0, 1, -mu, 0],
            [0, 0, -1, -mu, 0],
            [0, -1, 0, 0, 0],
            [0, 0, 0, -1, 0],
        ]
    )
    fmin = STAND_MIN_NORMAL * mg
    b_ub = np.array([0, 0, 0, 0, -fmin, -fmin])
    out = {"feet_apart": float(foot[0]), "swing_foot_height": float(robot.swing_foot_height(q))}
    tmax = []
    for sign in (1.0, -1.0):
        r = linprog(
            c=[0, 0, 0, 0, -sign],
            A_ub=A_ub,
            b_ub=b_ub,
            A_eq=A_eq,
            b_eq=b_eq,
            bounds=[(None, None)] * 5,
        )
        tmax.append(abs(r.x[4]) if r.status == 0 and sign * r.x[4] > 0 else 0.0)
    hold = linprog(
        c=[0, 0, 0, 0, 0], A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq,
        bounds=[(None, None)] * 4 + [(0.0, 0.0)],
    )  # fmt: skip
    out["can_stand"] = bool(hold.status == 0)
    out["max_disc_torque"] = float(min(tmax))
    out["link_speed"] = float(np.abs(dq[1:]).max())
    if robot.has_disc:
        w = float(robot.disc_row() @ dq)
        m = (p.motors or {}).get("q_d")
        stall = float(m.stall_torque) if m is not None else np.inf
        tb = min(0.5 * out["max_disc_torque"], stall)
        out.update(
            disc_speed=w,
            disc_momentum=float(robot.params.disc.inertia * w),
            braking_torque=float(tb),
            braking_time=float(robot.params.disc.inertia * abs(w) / tb) if tb > 0 else None,
        )
    return out


def plan_report(tr, fam, plan: Plan, targets, stop_gait, model) -> dict:
    """What a planned walk did (JSON-ready): per step its member, nominal
    and walked speed; every switch (step, from, to); the stop (at rest or
    not, the final stance: :func:`standing_check`)."""
    steps = []
    speeds = fam.speeds()
    nm = len(fam)
    for s in tr.steps:
        m = s.member
        steps.append(
            {
                "step": s.index,
                "member": m,
                "stopping_step": m == nm,
                "member_speed": float(speeds[m]) if 0 <= m < nm else None,
                "speed": float(s.step_length * np.cos(model.slope) / s.period),
                "period": s.period,
                "t_impact": s.t_impact,
                "required_friction": s.required_friction,
                "max_torque": s.max_torque.tolist(),
                "max_dq_d": s.max_dq_d,
            }
        )
    switches = [
        {"step": b["step"], "from": a["member"], "to": b["member"]}
        for a, b in zip(steps[:-1], steps[1:], strict=True)
        if a["member"] != b["member"]
    ]
    from ..closedloop.layout import STOPS

    at_rest = tr.status.code == STOPS["at_rest"][0]
    out = {
        "family": {
            "parameter": fam.parameter,
            "values": list(fam.values),
            "speeds": speeds.tolist(),
        },
        "setpoints": [
            {"at": sp.at, "target": int(t), "by": plan.by}
            for sp, t in zip(plan.setpoints, targets, strict=True)
        ],
        "start": plan.start,
        "status": tr.status.message,
        "ok": bool(tr.status.ok),
        "steps": steps,
        "switches": switches,
        "stopped_at_rest": bool(at_rest),
        "stopping_step": None if stop_gait is None else {
            k: stop_gait.info[k]
            for k in ("period", "speed_factor", "sigma_plus", "sigma_end", "end_dq_d",
                      "max_abs_dq_d", "required_friction", "max_torque", "landing_deceleration",
                      "motor_reserve", "envelope_margin", "envelope_breach")
        },
    }  # fmt: skip
    if at_rest:  # the stopping step ends without an impact: no step record of its own
        k = tr.step_index == tr.step_index.max()
        dur = float(tr.t[-1] - tr.t[k][0])
        sw = {
            "duration": dur,
            "required_friction": float(np.max(np.abs(tr.grf[k, 0]) / tr.grf[k, 1])),
            "max_torque": np.abs(tr.u[k]).max(axis=0).tolist(),
            "max_dq_d": float(np.abs(tr.dq[k, 0]).max()) if model.has_disc else None,
        }
        out["stop_walk"] = sw
        length = float(stop_gait.info["step_length"])
        steps.append(
            {
                "step": int(tr.status.step),
                "member": nm,
                "stopping_step": True,
                "member_speed": None,
                "speed": length * np.cos(model.slope) / dur,
                "period": dur,
                "t_impact": None,
                "required_friction": sw["required_friction"],
                "max_torque": sw["max_torque"],
                "max_dq_d": sw["max_dq_d"],
            }
        )
        out["stance"] = standing_check(model, tr.x_final)
    out["robot"] = model.name
    out["actuated"] = list(model.coordinates[:-1])
    return out


def plan_walk(exp, plan_path=None, model=None, stop_design=None):
    """Simulate ``exp``'s plan (``exp["plan"]``, or ``plan_path``):
    ``(scenario, trajectory, metrics, report)``, the scenario with the first
    member's gait and controller and the switching loop
    (:func:`discwalker.app.runs.run_walk` makes it a ``WalkRun``);
    ``stop_design``: as :func:`plan_scenario`'s."""
    from ..analysis.metrics import walk_metrics

    plan = Plan.load(plan_path or exp["plan"])
    model = model or exp.model()
    sc, fam, stop_gait, initial, targets = plan_scenario(exp, plan, model, stop_design)
    tr = sc.simulate()
    m = walk_metrics(tr, sc.plant, sc.gait.period)
    report = plan_report(tr, fam, plan, targets, stop_gait, model)
    return sc, tr, m, report
