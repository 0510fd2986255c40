"""Regenerate docs/gaits.md (and its figures and animation) from runs.

    python docs/make_gaits.py             # the runs (about 15 min on 2 loaded cores), then the page
    python docs/make_gaits.py --render    # the page and figures from docs/gaits.json only
    python docs/make_gaits.py --limits    # the terrain limits only (into gaits.json), then the page
    python docs/make_gaits.py --mfpt-design  # the MFPT design only (into gaits.json), then the page
    python docs/make_gaits.py --family-plan  # the family, switches and planned walk only (the
                                             # parts with the motors), then the page and figures

The runs (:func:`compute`): the gait family of ``compass_disc`` at
:data:`SPEEDS` (``discwalker gaits``: every member's analysis and every
neighbouring transition, both ways), the planned walk of :data:`PLAN` from
standing to a stop (``discwalker simulate --plan``; its animation), and the
MFPT design at :data:`MFPT_STD` against the effort-optimal gait (``discwalker
design --objective mfpt``).  The planned walk runs with the preset's motor
model (:data:`PLAN_MOTORS`), with the stopping step designed as the code does
and as :data:`STOP_DESIGNS` compares; every other run on ideal actuators.
Their results go to ``docs/gaits.json``; the page is ``docs/gaits.md.in``
with every ``{{name}}`` filled from it (:func:`render`), so
``tests/test_gaits_doc.py`` re-renders the page from the stored json and
recomputes some of it from the code.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill, run_generator  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TEMPLATE = DOCS / "gaits.md.in"
PAGE = DOCS / "gaits.md"
RESULTS = DOCS / "gaits.json"
IMAGES = DOCS / "images"
FAMILY_FIG = IMAGES / "gaits_family.png"
PLAN_FIG = IMAGES / "gaits_plan.png"
ANIMATION = IMAGES / "gaits_plan"  # .gif

#: the family's walking speeds [m/s] (shipped reference gaits: app.record_gaits.FAMILY_SPEEDS)
SPEEDS = "0.30:0.45:0.05"
#: the planned walk: from standing, up to the fastest member, back down, and stop
PLAN = """\
speeds = "0.30:0.45:0.05"
by = "step"
start = "rest"
[[setpoint]]
at = 0
speed = 0.30
[[setpoint]]
at = 8
speed = 0.45
[[setpoint]]
at = 18
speed = 0.30
[[setpoint]]
at = 26
stop = true
"""
#: the MFPT design: footholds N(0, std^2) [m] (1.5 % of the 0.6 m leg: docs/terrain.md's
#: roughest, where the paper's gait falls within about 9 steps), the search's budget
#: and the Monte Carlo check
MFPT_STD = 0.009
GAIN_EVALUATIONS = 16
GAIT_EVALUATIONS = 48
MC_TRIALS = 200
MC_CAP = 500


#: the page's runs on the paper's ideal actuators (the family, the switches, the
#: MFPT design, the terrain limits)
IDEAL = {"motors": "ideal"}
#: the planned walk with the preset's motor model (docs/motors.md), as the robot walks it
PLAN_MOTORS = {"motors": "model"}
#: the stopping step's designs compared on the page's plan with the motor model
#: (``gait.stopping.stopping_gait``'s keywords; None: its default)
STOP_DESIGNS = (
    ("the stall torques as bare torque bounds (the design before)", {"envelope": False}),
    ("the motors' envelopes, no reserve", {"reserve": 0.0}),
    ("the motors' envelopes, 5 % of stall in reserve", {"reserve": 0.05}),
    ("the motors' envelopes, the default reserve", None),
    ("the motors' envelopes, 15 % of stall in reserve", {"reserve": 0.15}),
)


def compute(workers: int = 2, log=print) -> dict:
    """Every run of the page (see the module docstring): a JSON-ready dict."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.manifest import json_default

    exp = Experiment.from_values(dict(IDEAL))
    out = {
        "settings": {
            "speeds": SPEEDS,
            "plan": PLAN,
            "mfpt_std": MFPT_STD,
            "gain_evaluations": GAIN_EVALUATIONS,
            "gait_evaluations": GAIT_EVALUATIONS,
            "mc_trials": MC_TRIALS,
            "mc_cap": MC_CAP,
        },  # fmt: skip
        **compute_family_plan(log),
        "mfpt_design": compute_mfpt_design(log, workers, exp),
    }
    log("the terrain limits ...")
    out["limits"] = compute_limits(log)
    return json.loads(json.dumps(out, default=json_default))


def _plan_limits(tr) -> dict:
    """The constrained law's limits that bound, by step (``{step: names}``)."""
    import numpy as np

    from discwalker.control.envelope import limit_names

    if tr.limited is None:
        return {}
    out = {}
    for k in np.unique(tr.step_index):
        bits = int(np.bitwise_or.reduce(tr.limited[tr.step_index == k].astype(np.int64)))
        if bits:
            out[str(int(k))] = limit_names(bits)
    return out


def compute_family_plan(log=print) -> dict:
    """The family and its transitions (ideal actuators, the motors' use
    measured against the robot file's), the robot file's motors, and the
    planned walk with the motor model, its animation and the stopping-step
    designs of :data:`STOP_DESIGNS` walked on the same plan (JSON-ready)."""
    import tempfile
    from dataclasses import asdict

    import numpy as np

    from discwalker.app.experiment import Experiment
    from discwalker.app.gaits import design_family, family_table
    from discwalker.app.manifest import json_default
    from discwalker.app.plan import plan_walk
    from discwalker.app.runs import run_walk
    from discwalker.app.transitions import family_transitions
    from discwalker.errors import DesignError
    from discwalker.gait.family import family_values
    from discwalker.viz.animation import animate

    exp = Experiment.from_values(dict(IDEAL))
    model = exp.model()
    log("the gait family ...")
    fam = design_family(exp, "speed", family_values(SPEEDS, "speeds"), model=model)
    trans = family_transitions(exp, fam, model=model)
    mexp = Experiment.from_values(dict(PLAN_MOTORS))
    n = model.n
    designs = []
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "plan.toml"
        p.write_text(PLAN)
        log("the planned walk (motor model) ...")
        run = run_walk(mexp.replace(plan=str(p), steps=60), model=model)
        for label, kw in STOP_DESIGNS:
            log(f"the plan with the stopping step of {label} ...")
            row = {"label": label, "design": kw}
            try:
                _, tr, _, rep = plan_walk(mexp.replace(plan=str(p), steps=60), model=model,
                                          stop_design=kw)  # fmt: skip
            except DesignError as exc:
                designs.append({**row, "error": str(exc)})
                continue
            last = tr.step_index == tr.step_index.max()
            designs.append({
                **row,
                "stopping_step": rep["stopping_step"],
                "status": tr.status.message,
                "stopped_at_rest": rep["stopped_at_rest"],
                "link_speed_end": float(np.abs(tr.x_final[n + 1:]).max()),
                "disc_speed_end": float(tr.x_final[n]),
                "limits_on_stop": _plan_limits(tr).get(str(int(tr.step_index.max())), []),
                "stop_duration": float(tr.t[-1] - tr.t[last][0]),
            })  # fmt: skip
    animate(run.plant, run.trajectory, ANIMATION, formats=("gif",), progress=False)
    out = {
        "family": {"table": family_table(fam), "file": fam.to_dict()},
        "transitions": trans,
        "motors": {k: asdict(m) for k, m in (model.params.motors or {}).items()},
        "plan": run.plan,
        "plan_actuators": run.actuators,
        "plan_status": run.trajectory.status.to_dict(),
        "plan_limits": _plan_limits(run.trajectory),
        "stop_designs": designs,
    }
    return json.loads(json.dumps(out, default=json_default))


def compute_mfpt_design(log=print, workers: int = 2, exp=None) -> dict:
    """``design --objective mfpt`` of the page (JSON-ready)."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.manifest import json_default
    from discwalker.app.mfpt_design import mfpt_design

    exp = exp or Experiment.from_values(dict(IDEAL))
    log("the MFPT design (minutes) ...")
    md = mfpt_design(
        exp, MFPT_STD, trials=MC_TRIALS, cap=MC_CAP, workers=workers,
        gain_evaluations=GAIN_EVALUATIONS, gait_evaluations=GAIT_EVALUATIONS, log=log,
    )  # fmt: skip
    return json.loads(json.dumps(md, default=json_default))


#: rabbit_disc's options of the terrain limits: the friction guard; with the
#: landing rule hold-knee (the swing knee slows to a stop past the end of the
#: step); and a gait designed for 60 mm of swing-foot clearance (design's
#: ``clearance``, 7.5 % of the 0.8 m leg; the default is 0.5 %)
GUARD = {"friction_guard": True}
HOLD = {**GUARD, "landing": "hold-knee"}
CLEAR = {**HOLD, "clearance": 0.06}
#: the landing rule ``hold-pose`` (the swing leg keeps its angle of attack past
#: the end of the step), with the robot's motors, on the default gait and the
#: 60 mm-clearance one
POSE = {**GUARD, "landing": "hold-pose", "motors": "model"}
POSE_CLEAR = {**POSE, "clearance": 0.06}
#: ... and a gait with 90 mm of clearance: on real steps the trailing foot must
#: clear the upper level it leaves (60 mm: it scuffs from about 100 mm down)
POSE_CLEAR9 = {**POSE, "clearance": 0.09}
#: hold-knee with a faster speed law: ``beta0`` = 18 /s (4 x the paper's 4.5),
#: ``gamma`` by the scaling rule (``gamma = beta0 ln(20) / psi_T``, so
#: ``gamma / beta0`` and the momentum term of ``c`` are unchanged)
FAST = {**HOLD, "beta0": 18.0}
#: MuJoCo's foot-ground contact overdamped (``contact_damping``, solref's
#: dampratio 2; the engine's default 1 rebounds after a hard landing)
DAMP = {"contact_damping": 2.0}
#: the robot file's motors (torque-speed lines, current limits; the law
#: realizes its commands within them, docs/motors.md) instead of IDEAL's
MOTORS = {"motors": "model"}
#: the terrain limits (``terrain-limits``): robot, options, edge (None: the
#: foothold model; MuJoCo takes the ground as geometry only), engine; each
#: walk 15 steps, bisection to 1 mm
LIMITS = (
    ("compass_disc", {}, None, "rigid"),
    ("compass_disc", {}, 0.5, "rigid"),
    ("compass_disc", {}, 0.75, "rigid"),
    ("compass_disc", {}, 0.75, "mujoco"),
    ("rabbit_disc", {}, None, "rigid"),
    *(("rabbit_disc", o, e, "rigid") for o in (GUARD, HOLD, CLEAR) for e in (None, 0.5, 0.75)),
    *(("rabbit_disc", o, e, "mujoco") for o in (GUARD, HOLD, CLEAR) for e in (0.5, 0.75)),
    *(("rabbit_disc", FAST, e, "rigid") for e in (None, 0.5, 0.75)),
    *(("rabbit_disc", FAST, e, "mujoco") for e in (0.5, 0.75)),
    *(("rabbit_disc", {**o, **DAMP}, e, "mujoco") for o in (HOLD, CLEAR) for e in (0.5, 0.75)),
    *(
        ("rabbit_disc", {**o, **MOTORS}, e, "rigid")
        for o in (HOLD, CLEAR)
        for e in (None, 0.5, 0.75)
    ),
    ("rabbit_disc", {**HOLD, **MOTORS}, 0.5, "mujoco"),
    *(
        ("rabbit_disc", {**o, **MOTORS, **DAMP}, e, "mujoco")
        for o in (HOLD, CLEAR)
        for e in (0.5, 0.75)
    ),
    *(("rabbit_disc", o, e, "rigid") for o in (POSE, POSE_CLEAR) for e in (None, 0.5, 0.75)),
    # real steps only: on footholds a walk of this gait 164 mm down (bisecting
    # between 128 and 200 mm) stalls the integrator in step 3 (t = 3.03 s)
    *(("rabbit_disc", POSE_CLEAR9, e, "rigid") for e in (0.5, 0.75)),
    *(
        ("rabbit_disc", {**o, **DAMP}, e, "mujoco")
        for o in (POSE, POSE_CLEAR, POSE_CLEAR9)
        for e in (0.5, 0.75)
    ),
)
#: the step down (footholds) of the cause: the guard's walk fails at 15 mm
CAUSE_STEP = -0.015
LIMIT_STEPS, LIMIT_RESOLUTION, LIMIT_MAX = 15, 0.001, 0.2
#: the MuJoCo step down of the bounce (edge at 0.5 of a step): the first
#: failure found of the hold-knee row, 16.5 mm
BOUNCE_STEP, BOUNCE_EDGE = -0.0165, 0.5
#: the samples after the touchdown in which the bounce is looked for [s]
BOUNCE_WINDOW = 0.05
#: Monte Carlo on tiles against footholds (compass_disc): std [m], tile width [m], walks, cap
TILES = (0.006, 0.05, 20, 100)
#: compass_disc gaits asked for more swing-foot clearance [m] (the default: 0.5 % of the leg)
CLEARANCES = (0.004, 0.006, 0.012)


def clearance_tries() -> list[dict]:
    """Designs of compass_disc (12 deg) asking the :data:`CLEARANCES`: each
    its swing foot's least clearance and peak height, or why it failed."""
    import numpy as np

    from discwalker.app.experiment import Experiment
    from discwalker.errors import DesignError

    out = []
    for c in CLEARANCES:
        exp = Experiment.from_values({**IDEAL, "clearance": c})
        try:
            g = exp.gait(exp.model())
        except DesignError as exc:
            out.append({"clearance": c, "ok": False, "reason": str(exc)})
            continue
        h = np.array(g.info["series"]["clearance"])
        out.append({"clearance": c, "ok": True, "min_clearance": g.info["min_clearance"],
                    "peak": float(h.max())})  # fmt: skip
    return out


def landing_cause() -> dict:
    """Why rabbit_disc (friction guard, rigid) falls backwards after a step
    down of :data:`CAUSE_STEP` (footholds) along the tangent, and the same
    step with the swing knee held: the landing impact's pre-impact swing knee
    ``q_kw`` and post-impact ``dq_N``, the orbit's, the same impact with only
    ``q_kw`` set back to its designed value, and how long the guard bound in
    the landing step [s]."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.terrain import Terrain
    from discwalker.impact.plastic import impact_map

    out = {"step": CAUSE_STEP}
    for landing in ("tangent", "hold-knee"):
        exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", **GUARD,
                                      "landing": landing})  # fmt: skip
        sc = build_scenario(exp, start="orbit")
        tr = sc.loop.with_terrain(Terrain.single(CAUSE_STEP, 1)).simulate(sc.x0, steps=15)
        kw, qn = sc.plant.index("q_kw"), sc.plant.index("q_N")
        n = sc.plant.n
        orbit, land = tr.steps[0], tr.steps[1]
        x = land.x_minus.copy()
        x[kw] = orbit.x_minus[kw]
        reset = impact_map(sc.plant, x[:n], x[n:])
        out[landing] = {
            "status": tr.status.to_dict(),
            "orbit_kw": float(orbit.x_minus[kw]),
            "orbit_dqN_plus": float(orbit.x_plus[n + qn]),
            "kw_minus": float(land.x_minus[kw]),
            "qN_minus": float(land.x_minus[qn]),
            "dqN_minus": float(land.x_minus[n + qn]),
            "dqN_plus": float(land.x_plus[n + qn]),
            "dqN_plus_designed_knee": float(reset.dq[qn]),
            "guard_time_landing_step": float(land.limited_time),
            "q_minus": float(sc.gait.q_minus),
        }
    return out


def mujoco_bounce(rows: list) -> dict:
    """Why rabbit_disc (guard, hold-knee) slips in MuJoCo after a step down of
    :data:`BOUNCE_STEP` (a real step, edge :data:`BOUNCE_EDGE`), with the
    paper's ``beta0`` and with :data:`FAST`'s: at the landing touchdown
    ``q_N^+`` (the gait's ``q_N^+``), the momentum error ``b = sigma_N -
    S(q_N)`` and the speed error ``c``; in the :data:`BOUNCE_WINDOW` after it
    the time the new stance foot is off the ground (no contact force), how
    far it moves along the ground meanwhile, the least ``dq_N`` and the
    largest ``|b|`` then, the largest disc torque; the stance foot's travel
    over the whole landing step and over the flat step before it (rolling:
    the sphere foot's centre moves with the shin's angle)."""
    import numpy as np

    from discwalker.analysis.terrain import edge_position
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.terrain import Profile

    out = {"step": BOUNCE_STEP, "edge": BOUNCE_EDGE}
    for name, opts in (("paper", HOLD), ("fast", FAST), ("damped", {**HOLD, **DAMP})):
        exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", "engine": "mujoco",
                                      **opts})  # fmt: skip
        sc = build_scenario(exp, start="orbit")
        x = edge_position(sc.loop, sc.x0, 1, BOUNCE_EDGE)
        ex = sc.experiment
        tr = ex.simulate(sc.loop.with_terrain(Profile.step(x, BOUNCE_STEP)), sc.x0, steps=15)
        qn, n = sc.plant.index("q_N"), sc.plant.n
        nr = len(tr.y[0]) // 2 - 1  # y = (h_r, dh_r, b, c)
        land = tr.steps[1]
        k = np.flatnonzero(tr.step_index == 2)
        i0 = k[0]
        w = k[tr.t[k] <= tr.t[i0] + BOUNCE_WINDOW]
        off = w[tr.grf[w, 1] <= 0.0]
        k1 = np.flatnonzero(tr.step_index == 1)  # the orbit's touchdown, on flat ground
        w1 = k1[tr.t[k1] <= tr.t[k1[0]] + BOUNCE_WINDOW]
        dt = float(np.median(np.diff(tr.t[k[:50]])))
        travel = [float(np.ptp(tr.stance_x[tr.step_index == j])) for j in (1, 2)]
        sx = tr.stance_x
        slide = float(sx[off[-1] + 1] - sx[off[0] - 1]) if len(off) else 0.0
        out[name] = {
            "beta0": float(ex["beta0"]),
            "status": tr.status.to_dict(),
            "qN_plus": float(land.x_plus[qn]),
            "q_plus": float(sc.gait.q_plus),
            "dqN_plus": float(land.x_plus[n + qn]),
            "b_plus": float(tr.y[i0, 2 * nr]),
            "dS_plus": float(sc.gait.momentum(np.atleast_1d(land.x_plus[qn]), 1)[0]),
            "dS_q_plus": float(sc.gait.momentum(np.atleast_1d(sc.gait.q_plus), 1)[0]),
            # sigma_N = b + S(q_N) at the touchdown sample, and S at the gait's q_N^+
            "sigma_plus": float(
                tr.y[i0, 2 * nr] + sc.gait.momentum(np.atleast_1d(land.x_plus[qn]))[0]
            ),
            "S_q_plus": float(sc.gait.momentum(np.atleast_1d(sc.gait.q_plus))[0]),
            "c_plus": float(tr.y[i0, 2 * nr + 1]),
            "off_time": len(off) * dt,
            "off_time_flat": int(np.count_nonzero(tr.grf[w1, 1] <= 0.0)) * dt,
            "off_slide": slide,
            "min_dqN": float(tr.dq[w, qn].min()),
            "max_abs_b": float(np.abs(tr.y[w, 2 * nr]).max()),
            "max_disc_torque": float(np.abs(tr.u[w, 0]).max()),
            "travel_flat": travel[0],
            "travel_landing": travel[1] if len(k) else float("nan"),
        }
    # the faster law's first failure found (its row, edge BOUNCE_EDGE): the
    # speed the law tracks, w = V + (gamma / beta0) S' b = dq_N - c
    exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", "engine": "mujoco", **FAST})
    sc = build_scenario(exp, start="orbit")
    d = terrain_row(rows, FAST, "mujoco", BOUNCE_EDGE)
    h = d["down"]["failing"]
    x = edge_position(sc.loop, sc.x0, 1, BOUNCE_EDGE)
    tr = sc.experiment.simulate(sc.loop.with_terrain(Profile.step(x, h)), sc.x0, steps=15)
    qn = sc.plant.index("q_N")
    nr = len(tr.y[0]) // 2 - 1
    k = np.flatnonzero(tr.step_index == 2)
    w = tr.dq[k, qn] - tr.y[k, 2 * nr + 1]
    out["fast_failure"] = {
        "height": h,
        "status": tr.status.to_dict(),
        "dqN_plus": float(tr.steps[1].x_plus[sc.plant.n + qn]),
        "max_b": float(tr.y[k, 2 * nr].max()),
        "min_w": float(w.min()),
        "step_time": float(tr.t[k[-1]] - tr.t[k[0]]),
        "w_negative_time": float(np.median(np.diff(tr.t[k]))) * int(np.count_nonzero(w < 0)),
    }
    return out


def terrain_row(rows: list, opts: dict, engine: str, edge) -> dict:
    """rabbit_disc's row of the terrain limits with ``opts`` (landing, beta0;
    the default clearance) on ``engine`` at ``edge`` (None: footholds)."""
    return next(
        r
        for r in rows
        if r["robot"] == "rabbit_disc"
        and r.get("engine", "rigid") == engine
        and r.get("edge") == edge
        and bool(r.get("friction_guard")) == bool(opts.get("friction_guard"))
        and r.get("landing", "tangent") == opts.get("landing", "tangent")
        and r.get("beta0") == opts.get("beta0")
        and r.get("contact_damping") == opts.get("contact_damping")
        and r.get("motors") == opts.get("motors")
        and r.get("clearance") == opts.get("clearance")
    )


def motors_cause(rows: list) -> dict:
    """rabbit_disc (guard, hold-knee, footholds, rigid) at the smallest
    failing step down of its ideal-actuator row, on ideal actuators and
    within the robot's motors: status, and per step the period, step length,
    the largest |u| of each actuator and the friction the stance foot
    needed."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.terrain import Terrain

    h = terrain_row(rows, HOLD, "rigid", None)["down"]["failing"]
    out = {"height": h}
    for name, opts in (("ideal", HOLD), ("model", {**HOLD, **MOTORS})):
        exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", **opts})
        sc = build_scenario(exp, start="orbit")
        tr = sc.loop.with_terrain(Terrain.single(h, 1)).simulate(sc.x0, steps=LIMIT_STEPS)
        out[name] = {
            "status": tr.status.to_dict(),
            "periods": [float(s.period) for s in tr.steps[:4]],
            "step_lengths": [float(s.step_length) for s in tr.steps[:4]],
            "max_torque": [[float(u) for u in s.max_torque] for s in tr.steps[:4]],
            "friction": [float(s.required_friction) for s in tr.steps[:4]],
            "actuators": [c for c in sc.plant.coordinates if c != "q_N"],
        }
    motors = exp.model().params.motors
    out["stall"] = {k: float(m.stall_torque) for k, m in motors.items()}
    return out


#: the issue's goal: a step down of 15 % of rabbit_disc's 0.8 m leg
GOAL_STEP = -0.12


def goal_step() -> dict:
    """rabbit_disc (guard, the robot's motors, rigid) at a foothold
    :data:`GOAL_STEP` lower, landing ``hold-knee`` (``"knee"``) and
    ``hold-pose`` (``"pose"``): each walk's status, its landing impact (its
    ``q_N^-``, swing knee, step length, ``q_N^+`` and ``dq_N^+``) and the
    swing thigh's turn in the world at the end of the tangent margin; the
    orbit's impact."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.terrain import Terrain

    out = {"height": GOAL_STEP}
    for key, opts in (("knee", {**HOLD, **MOTORS}), ("pose", POSE)):
        exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", **opts})
        sc = build_scenario(exp, start="orbit")
        tr = sc.loop.with_terrain(Terrain.single(GOAL_STEP, 1)).simulate(sc.x0, steps=LIMIT_STEPS)
        qn, kw = sc.plant.index("q_N"), sc.plant.index("q_kw")

        def impact(s, qn=qn, kw=kw, n=sc.plant.n):
            return {
                "qN_minus": float(s.x_minus[qn]),
                "kw_minus": float(s.x_minus[kw]),
                "step_length": float(s.step_length),
                "qN_plus": float(s.x_plus[qn]),
                "dqN_plus": float(s.x_plus[n + qn]),
            }

        g = sc.gait
        h, dh, _ = g.shape_ref(g.q_minus + g.tangent_margin * g.width)
        r, ks = g.coordinates.index("q_r") - 1, g.coordinates.index("q_ks") - 1
        out[key] = {
            "status": tr.status.to_dict(),
            "landing": impact(tr.steps[1]),
            # the swing thigh's turn in the world, theta = q_N - q_ks - q_r, at the
            # end of the tangent margin [rad per rad of q_N] (> 0: it retracts)
            "thigh_rate": float(1.0 - dh[0, ks] - dh[0, r]),
        }
        out["orbit"] = impact(tr.steps[0])
        out["hip_min"] = 0.5 * exp.model().params.leg.length  # Checks.hip_min's default
    out["status"], out["landing"] = out["knee"]["status"], out["knee"]["landing"]
    return out


#: the ``hold-pose`` rows walked at every size (5 mm apart, to LIMIT_MAX): the
#: bisection assumes that a walk that survives a step survives every smaller
#: one, which MuJoCo's walks do not always do
SWEEP_MM = 5
SWEEPS = (
    (POSE, None, "rigid"),
    (POSE_CLEAR, 0.5, "rigid"),
    (POSE_CLEAR, 0.75, "rigid"),
    ({**POSE_CLEAR, **DAMP}, 0.5, "mujoco"),
    ({**POSE_CLEAR, **DAMP}, 0.75, "mujoco"),
    (POSE_CLEAR9, 0.5, "rigid"),
    (POSE_CLEAR9, 0.75, "rigid"),
    ({**POSE_CLEAR9, **DAMP}, 0.5, "mujoco"),
    ({**POSE_CLEAR9, **DAMP}, 0.75, "mujoco"),
    ({**POSE_CLEAR9}, 0.75, "mujoco"),
)


def pose_sweeps() -> list:
    """rabbit_disc's walks of :data:`SWEEPS` at every :data:`SWEEP_MM` mm
    down: the sizes that fail, the first failure's reason."""
    from discwalker.analysis.terrain import edge_position
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.terrain import Profile, Terrain

    out = []
    for opts, edge, engine in SWEEPS:
        exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", "engine": engine, **opts})
        sc = build_scenario(exp, start="orbit")
        xe = None if edge is None else edge_position(sc.loop, sc.x0, 1, edge)
        fails, first = [], None
        for mm in range(SWEEP_MM, round(1000 * LIMIT_MAX) + 1, SWEEP_MM):
            h = -mm / 1000
            lp = sc.loop.with_terrain(Terrain.single(h, 1) if xe is None else Profile.step(xe, h))
            tr = exp.simulate(lp, sc.x0, steps=LIMIT_STEPS, record=False)
            if not tr.status.ok:
                fails.append(mm)
                first = first or tr.status.message
        out.append({"clearance": opts.get("clearance"), "edge": edge, "engine": engine,
                    "contact_damping": opts.get("contact_damping"), "fails": fails,
                    "first": first})  # fmt: skip
    return out


def hold_failure(rows: list) -> dict:
    """rabbit_disc's walk (friction guard, hold-knee, footholds, rigid) at
    its row's smallest failing step down: where the walk fails (the landing
    or a later step)."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.terrain import Terrain

    d = next(r for r in rows if r["robot"] == "rabbit_disc" and r.get("landing") == "hold-knee"
             and r.get("clearance") is None and r.get("beta0") is None
             and r.get("motors") is None and "edge" not in r)  # fmt: skip
    h = d["down"]["failing"]
    sc = build_scenario(Experiment.from_values({**IDEAL, "robot": "rabbit_disc", **HOLD}),
                        start="orbit")  # fmt: skip
    tr = sc.loop.with_terrain(Terrain.single(h, 1)).simulate(sc.x0, steps=LIMIT_STEPS)
    return {
        "height": h,
        "status": tr.status.to_dict(),
        "periods": [float(s.period) for s in tr.steps],
        "nominal_period": float(sc.gait.period),
        # the momentum error b = sigma_N - S(q_N) at each step's end, the step lengths
        "b_minus": [float(s.y_minus[2 * sc.gait.n_shape]) for s in tr.steps],
        "step_lengths": [float(s.step_length) for s in tr.steps],
    }


def compute_limits(log=print) -> dict:
    """The terrain limits of :data:`LIMITS`, rabbit_disc's flat walk in
    MuJoCo, and the Monte Carlo on tiles of :data:`TILES`."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.mfpt import mfpt_study, tiles_study
    from discwalker.app.scenario import build_scenario
    from discwalker.app.terrain import terrain_limits

    rows = []
    for robot, opts, edge, engine in LIMITS:
        log(f"terrain limits of {robot} {opts} edge {edge} {engine} ...")
        exp = Experiment.from_values({**IDEAL, "robot": robot, "engine": engine, **opts})
        d = terrain_limits(exp, steps=LIMIT_STEPS, resolution=LIMIT_RESOLUTION, h_max=LIMIT_MAX,
                           edge=edge)  # fmt: skip
        d["leg"] = exp.model().params.leg.length
        d["clearance"] = opts.get("clearance")
        d["beta0"] = opts.get("beta0")
        d["motors"] = opts.get("motors")
        rows.append(d)
    exp = Experiment.from_values({**IDEAL, "robot": "rabbit_disc", "engine": "mujoco"})
    sc = build_scenario(exp, start="orbit")
    flat = sc.simulate(steps=10, record=False)
    std, width, trials, cap = TILES
    w = Experiment.from_values(dict(IDEAL))
    feet = mfpt_study(w, std, mesh=3, samples=3, trials=trials, cap=cap)["monte_carlo"]
    tiles = tiles_study(w, std, width, trials, cap)
    return {
        "rows": rows,
        "landing_cause": landing_cause(),
        "hold_failure": hold_failure(rows),
        "mujoco_bounce": mujoco_bounce(rows),
        "motors_cause": motors_cause(rows),
        "goal_step": goal_step(),
        "pose_sweeps": pose_sweeps(),
        "clearance_tries": clearance_tries(),
        "rabbit_mujoco_flat": flat.status.to_dict(),
        "tiles": {"footholds": feet, "tiles": tiles, "std": std, "width": width},
    }


def _g(v, d=3):
    return f"{v:.{d}g}"


def _ranges(ks) -> str:
    """``[0, 10, 11, 12]`` -> ``"0, 10-12"``."""
    ks, out = sorted(ks), []
    for k in ks:
        if out and k == out[-1][1] + 1:
            out[-1][1] = k
        else:
            out.append([k, k])
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in out)


def values_from(res: dict) -> dict:
    """The page's ``{{name}}`` values from the stored runs."""
    from discwalker.gait.family import GaitFamily

    fam = GaitFamily.from_dict(res["family"]["file"], "docs/gaits.json")
    a = fam.analysis
    rows = ["| member | speed [m/s] | period [s] | CoT (+ work) | CoT (abs work) | effort "
            "[N^2 m^2 s] | friction need | spectral radius | peak torques q_d, q_r [N m] | "
            "peak disc speed [rad/s] | gamma |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for k, m in enumerate(a):
        rows.append(
            f"| {k} | {m['speed']:.3f} | {m['period']:.4f} | {m['cot_positive']:.3f} | "
            f"{m['cot_abs']:.3f} | {m['effort']:.3f} | {m['required_friction']:.3f} | "
            f"{m['spectral_radius']:.3f} | "
            + ", ".join(f"{t:.2f}" for t in m["peak_torque"])
            + f" | {m['max_abs_disc_speed']:.1f} | {m['gains']['gamma']:.3g} |"
        )
    tr = res["transitions"]
    trow = ["| from | to | converged in [steps] | peak friction | disc motor: torque, speed "
            "(of stall, no-load) | closed form's error on the switched step | y at the switch "
            "(h_r, dh_r, b, c) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    cf_err = []
    for p in tr["pairs"]:
        mu = p.get("motor_use", {}).get("q_d", {})
        cf = p["switched_step"]["closed_form"]
        cf_err.append(cf["rel_error_linear"])
        y = ", ".join(f"{v:.3g}" for v in p["y_at_switch"])
        trow.append(
            f"| {p['from']} | {p['to']} | {p['converged_in']} | {p['peak_friction']:.3f} | "
            f"{100 * mu.get('torque', float('nan')):.0f} %, "
            f"{100 * mu.get('speed', float('nan')):.0f} % | {100 * cf['rel_error_linear']:.1f} % | "
            f"{y} |"
        )
    plan = res["plan"]
    sw = ", ".join(f"{w['from']} -> {w['to']} at step {w['step']}" for w in plan["switches"])
    stance = plan.get("stance") or {}
    stop = plan.get("stopping_step") or {}
    walk = plan.get("stop_walk") or {}
    md = res["mfpt_design"]
    b, o = md["effort_optimal"], md["mfpt_optimal"]

    def mc(e):
        m = e["monte_carlo"]
        return f"{m['mean']:.3g} [{m['ci95'][0]:.3g}, {m['ci95'][1]:.3g}]"

    mrow = ["| gait | chain MFPT [steps] | chain, from the orbit | Monte Carlo mean [95 % "
            "interval] | effort [N^2 m^2 s] | CoT (+ work) | speed [m/s] | friction need | "
            "gamma | beta0 |", "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for e in (b, o):
        mrow.append(
            f"| {e['label']} | {e['mfpt_steps']:.3g} | {e['mfpt_from_orbit']:.3g} | {mc(e)} | "
            f"{e['effort']:.3g} | {e['cot_positive']:.3f} | {e['speed']:.3f} | "
            f"{e['required_friction']:.3f} | {e['gains']['gamma']:.3g} | "
            f"{e['gains']['beta0']:.3g} |"
        )
    lo_o, hi_b = o["monte_carlo"]["ci95"][0], b["monte_carlo"]["ci95"][1]
    st = res["settings"]
    from discwalker.app.plan import STAND_MIN_NORMAL
    from discwalker.control.envelope import DEFAULT_DISC_MARGIN
    from discwalker.gait.constraints import DEFAULT_CLEARANCE
    from discwalker.gait.stopping import MOTOR_RESERVE, REST_FRACTION

    # the robot file's motors as run (the members' recorded robot_params are
    # the shipped reference gaits', which the motors do not key)
    mot = res["motors"]["q_d"]
    srow = ["| stopping step | designed: peak disc speed, at the end [rad/s] | period [s] | "
            "friction need | the motors' envelopes (no reserve) | the plan with the motor model | "
            "links at the end [rad/s] | the law's limits on the stopping step |",
            "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    before = None
    for d in res["stop_designs"]:
        if "error" in d:
            srow.append(f"| {d['label']} | - | - | - | - | no design: {d['error']} | - | - |")
            continue
        sd = d["stopping_step"]
        inside = (
            sd["envelope_breach"]
            if sd["envelope_breach"]
            else f"inside (margin {100 * sd['envelope_margin']:.1f} % of stall)"
        )
        if d["design"] == {"envelope": False}:
            before = d
        srow.append(
            f"| {d['label']} | {sd['max_abs_dq_d']:.0f}, {sd['end_dq_d']:.0f} | "
            f"{sd['period']:.3f} | {sd['required_friction']:.3f} | {inside} | {d['status']} | "
            f"{d['link_speed_end']:.2g} | {', '.join(d['limits_on_stop']) or 'none'} |"
        )
    plim = res["plan_limits"]
    by_names: dict = {}
    for k, names in plim.items():
        by_names.setdefault(", ".join(names), []).append(int(k))

    def members_of(ks):
        sp = sorted({plan["steps"][k]["member_speed"] for k in ks} - {None})
        return ", ".join(f"{v:g}" for v in sp) + " m/s"

    plan_limits = "; ".join(
        f"`{names}` on step{'s' if len(ks) > 1 else ''} {_ranges(ks)} (member {members_of(ks)})"
        for names, ks in by_names.items()
    )
    stop_step = str(len(plan["steps"]) - 1)
    res_ok, res_fail = [], []
    for d in res["stop_designs"]:
        kw = d["design"] or {"reserve": MOTOR_RESERVE}
        if "reserve" in kw:
            (res_ok if d.get("stopped_at_rest") else res_fail).append(100 * kw["reserve"])
    cs = []
    for p, m in zip(tr["pairs"], [fam.members[p["b"]] for p in tr["pairs"]], strict=True):
        cs.append(100 * abs(p["y_at_switch"][-1]) / float(m.V(m.q_plus)[0][0]))
    return {
        "disc_stall": f"{mot['stall_torque']:g}",
        "disc_no_load": f"{mot['no_load_speed']:g}",
        "motor_reserve_pct": f"{100 * MOTOR_RESERVE:g}",
        "plan_actuators": "the motor model"
        if res["plan_actuators"] == "model"
        else "ideal actuators",  # fmt: skip
        "reserves_ok": ", ".join(f"{v:g}" for v in sorted(res_ok)) or "none",
        "reserves_fail": ", ".join(f"{v:g}" for v in sorted(res_fail)) or "none",
        "disc_range": f"{(1 - DEFAULT_DISC_MARGIN) * mot['no_load_speed']:g}",
        "plan_limits": plan_limits or "none",
        "plan_stop_limits": ", ".join(plim.get(stop_step, [])) or "none",
        "stop_designs_table": "\n".join(srow),
        "before_breach": before["stopping_step"]["envelope_breach"] if before else "-",
        "before_status": before["status"] if before else "-",
        "before_links": _g(before["link_speed_end"], 2) if before else "-",
        "before_disc_end": _g(before["disc_speed_end"]) if before else "-",
        "c_pct_min": f"{min(cs):.2g}",
        "c_pct_max": f"{max(cs):.2g}",
        "rest_fraction": f"{REST_FRACTION:g}",
        "stand_fmin_pct": f"{100 * STAND_MIN_NORMAL:g}",
        "default_clearance_pct": f"{100 * DEFAULT_CLEARANCE:g}",
        "speeds": st["speeds"],
        "n_members": len(fam),
        "family_table": "\n".join(rows),
        "transitions_table": "\n".join(trow),
        "transition_steps": tr["steps_after_switch"],
        "worst_convergence": tr["worst_convergence"],
        "all_ok": "every switch converged, with every check on"
        if tr["all_ok"]
        else "NOT every switch converged (see the table)",  # fmt: skip
        "cf_err_min": f"{100 * min(cf_err):.1f}",
        "cf_err_max": f"{100 * max(cf_err):.1f}",
        "plan_file": st["plan"].rstrip(),
        "plan_status": res["plan_status"]["message"],
        "plan_steps": len(plan["steps"]),
        "plan_switches": sw,
        "stop_period": _g(stop.get("period", float("nan"))),
        "stop_duration": _g(walk.get("duration", float("nan"))),
        "stop_friction": f"{walk.get('required_friction', float('nan')):.3f}",
        "stop_torque": ", ".join(f"{t:.3g}" for t in walk.get("max_torque", [])),
        "stop_dq_d": _g(walk.get("max_dq_d", float("nan"))),
        "stop_sigma_end": _g(stop.get("sigma_end", float("nan"))),
        "stop_sigma_plus": _g(stop.get("sigma_plus", float("nan"))),
        "stance_link_speed": _g(stance.get("link_speed", float("nan")), 2),
        "stance_foot": _g(stance.get("swing_foot_height", float("nan")), 2),
        "stance_can_stand": "yes" if stance.get("can_stand") else "no",
        "stance_disc_speed": _g(stance.get("disc_speed", float("nan"))),
        "stance_max_torque": _g(stance.get("max_disc_torque", float("nan"))),
        "stance_braking_torque": _g(stance.get("braking_torque", float("nan"))),
        "stance_braking_time": _g(stance.get("braking_time", float("nan"))),
        "mfpt_std_mm": f"{1000 * md['terrain_std']:g}",
        "mfpt_table": "\n".join(mrow),
        "mfpt_gain": f"{md['mfpt_gain']:.3g}",
        "mc_gain": f"{md['monte_carlo_gain']:.3g}",
        "effort_price": f"{100 * md['effort_price']:+.1f}",
        "cot_price": f"{100 * md['cot_price']:+.1f}",
        "mc_trials": st["mc_trials"],
        "mc_cap": st["mc_cap"],
        "mc_separated": "do not overlap" if lo_o > hi_b else "overlap",
        "evaluations": sum(s["evaluations"] for s in md["search"]["stages"]),
        "gait_changed": "the gait and the gains"
        if md["search"]["gait_changed"]
        else "the gains only (no gait candidate did better)",  # fmt: skip
    }


def limits_values(res: dict) -> dict:
    """The ground-as-geometry section's values (``res["limits"]``)."""
    lim = res["limits"]
    rows = [
        "| robot | controller | ground | engine | largest step up | fails at (why) | "
        "largest step down | fails at (why) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    goal = {}
    for d in lim["rows"]:
        ground = "footholds" if "edge" not in d else f"edge at {d['edge']:g} of a step"
        ctrl = "paper" + (" + friction guard" if d.get("friction_guard") else "")
        if d.get("landing", "tangent") != "tangent":
            ctrl += f", landing {d['landing']}"
        if d.get("clearance") is not None:
            ctrl += f", gait with {1000 * d['clearance']:g} mm clearance"
        if d.get("beta0") is not None:
            ctrl += f", beta0 = {d['beta0']:g}"
        if d.get("contact_damping") is not None:
            ctrl += f", contact damping ratio {d['contact_damping']:g}"
        if d.get("motors") == "model":
            ctrl += ", the robot's motors"

        def cell(k, d=d):
            s = d[k]
            pct = 100 * abs(s["height"]) / d["leg"]
            fail = (
                "-"
                if s["failing"] is None
                else f"{1000 * abs(s['failing']):.3g} mm ({s['reason']})"
            )
            return f"{1000 * abs(s['height']):.3g} mm ({pct:.2g} % of the leg)", fail

        up, upf = cell("up")
        dn, dnf = cell("down")
        rows.append(
            f"| {d['robot']} | {ctrl} | {ground} | {d.get('engine', 'rigid')} | {up} | {upf} | "
            f"{dn} | {dnf} |"
        )
        if d["robot"] == "rabbit_disc" and d.get("friction_guard"):
            eng = d.get("engine", "rigid")
            for k in ("up", "down"):
                for g in ("edge" if "edge" in d else "footholds",):
                    pct = 100 * abs(d[k]["height"]) / d["leg"]
                    key = (eng, g, k)
                    if pct > goal.get(key, (0.0, ""))[0]:
                        goal[key] = (pct, ctrl.replace("paper + friction guard", "guard"))
    t = lim["tiles"]

    def mc(m):
        return f"{m['mean']:.3g} [{m['ci95'][0]:.3g}, {m['ci95'][1]:.3g}]"

    tries = lim["clearance_tries"]
    failed = [f"{1000 * c['clearance']:g}" for c in tries if not c["ok"]]
    fine = [
        f"{1000 * c['clearance']:g} mm (peak {1000 * c['peak']:.3g} mm)" for c in tries if c["ok"]
    ]
    clr = (
        f"designs asking {', '.join(failed)} mm of clearance away from midstance fail"
        if failed
        else "every clearance asked was designed"
    ) + (f"; designed: {', '.join(fine)}" if fine else "")
    return {
        "clearance_tries": clr,
        "limits_table": "\n".join(rows),
        "limit_steps": LIMIT_STEPS,
        "sweep_mm": SWEEP_MM,
        **goal_values(goal),
        "goal_verdict": goal_verdict(goal),
        **pose9_up(lim["rows"]),
        "pose_sweeps": sweep_values(lim["pose_sweeps"]),
        **cause_values(lim["landing_cause"]),
        **bounce_values(lim["mujoco_bounce"], lim["rows"]),
        **motors_values(lim["motors_cause"], lim["rows"]),
        **goal_step_values(lim["goal_step"]),
        "hold_fail_mm": f"{-1000 * lim['hold_failure']['height']:.3g}",
        "hold_fail_status": lim["hold_failure"]["status"]["message"],
        "hold_fail_periods": ", ".join(f"{t:.3g}" for t in lim["hold_failure"]["periods"]),
        "hold_fail_b": ", ".join(f"{b:.3g}" for b in lim["hold_failure"]["b_minus"][1:]),
        "hold_fail_len": f"{lim['hold_failure']['step_lengths'][-1]:.3g}",
        "hold_fail_len0": f"{lim['hold_failure']['step_lengths'][0]:.3g}",
        "nominal_period": f"{lim['hold_failure']['nominal_period']:.3g}",
        "rabbit_mujoco_flat": lim["rabbit_mujoco_flat"]["message"],
        "tiles_std_mm": f"{1000 * t['std']:g}",
        "tiles_width_mm": f"{1000 * t['width']:g}",
        "tiles_feet": mc(t["footholds"]),
        "tiles_tiles": mc(t["tiles"]),
        "tiles_trials": t["tiles"]["trials"],
    }


#: the issue's goal [% of the leg] and where it is judged (engine, ground)
GOAL_PCT = {"up": 5.0, "down": 15.0}
GOAL_GROUNDS = {
    "rigid footholds": ("rigid", "footholds"),
    "rigid real steps": ("rigid", "edge"),
    "MuJoCo (real steps)": ("mujoco", "edge"),
}


def pose9_up(rows: list) -> dict:
    """The step up of the 90 mm-clearance gait under ``hold-pose`` (rigid,
    edge at :data:`BOUNCE_EDGE`): its percentage of the leg and why it fails;
    the rule's settling length (``gait.POSE_SETTLE``)."""
    from discwalker.gait.gait import POSE_SETTLE

    d = terrain_row(rows, POSE_CLEAR9, "rigid", BOUNCE_EDGE)
    return {
        "pose_settle": f"{POSE_SETTLE:g}",
        "pose9_up": f"{100 * abs(d['up']['height']) / d['leg']:.2g} %",
        "pose9_up_why": d["up"]["reason"],
    }


def goal_verdict(goal: dict) -> str:
    """Where the best rows reach the goal's step up and step down."""
    out = []
    for k, need in GOAL_PCT.items():
        yes = [n for n, (e, g) in GOAL_GROUNDS.items() if goal.get((e, g, k), (0.0,))[0] >= need]
        no = [n for n in GOAL_GROUNDS if n not in yes]
        s = f"{need:g} % {k} is reached on " + (", ".join(yes) if yes else "none")
        if no:
            s += f", **not on {' nor '.join(no)}**"
        out.append(s)
    return "; ".join(out)


def sweep_values(sweeps: list) -> str:
    """One line per :func:`pose_sweeps` walk set: its ground, the sizes that
    walk every :data:`SWEEP_MM` mm from the first, the first failure."""
    out = []
    for w in sweeps:
        ground = "footholds" if w["edge"] is None else f"edge at {w['edge']:g} of a step"
        how = ("default gait" if w["clearance"] is None
               else f"gait with {1000 * w['clearance']:g} mm clearance")  # fmt: skip
        if w["contact_damping"] is not None:
            how += f", contact damping ratio {w['contact_damping']:g}"
        elif w["engine"] == "mujoco":
            how += ", MuJoCo's default contact"
        w["label"] = f"{ground} ({how})"
        f = w["fails"]
        if not f:
            got = f"every size walks, to {1000 * LIMIT_MAX:g} mm"
        else:
            got = f'every size walks to {f[0] - SWEEP_MM} mm; {f[0]} mm: "{w["first"]}"'
            if len(f) < f[-1] // SWEEP_MM - f[0] // SWEEP_MM + 1:
                got += f" (failing sizes: {', '.join(str(x) for x in f)} mm)"
        out.append(f"- {w['engine']}, {ground}, {how}: {got}")
    goal = round(-1000 * GOAL_STEP)
    reach = {"rigid": [], "mujoco": []}
    for w in sweeps:
        first = w["fails"][0] if w["fails"] else None
        reach[w["engine"]].append((first is None or first > goal, w["label"]))
    parts = []
    for eng, name in (("rigid", "the rigid engine"), ("mujoco", "MuJoCo")):
        yes = [w for ok, w in reach[eng] if ok]
        no = [w for ok, w in reach[eng] if not ok]
        s = f"on {name} on {'; '.join(yes)}" if yes else f"on {name} on none"
        if no:
            s += f"; not on {'; '.join(no)}"
        parts.append(s)
    out.append(
        f"\nJudged by these walks, every step down to the goal's {goal} mm walks "
        + ". And ".join(parts)
        + "."
    )
    return "\n".join(out)


def goal_values(goal: dict) -> dict:
    """``rabbit_{engine}_{ground}_{up|down}``: the best percentage of the leg
    over rabbit_disc's rows with the friction guard, and its settings."""
    out = {}
    for (eng, g, k), (pct, how) in goal.items():
        out[f"rabbit_{eng}_{g}_{k}"] = f"{pct:.2g} % ({how})"
    return out


def goal_step_values(g: dict) -> dict:
    """The walk at the goal's step down (:func:`goal_step`)."""
    o, la = g["orbit"], g["landing"]
    return {
        "goal_mm": f"{-1000 * g['height']:g}",
        "goal_status": g["status"]["message"],
        "goal_qn_minus": f"{la['qN_minus']:.3g}",
        "goal_qn_minus0": f"{o['qN_minus']:.3g}",
        "goal_kw": f"{la['kw_minus']:.3g}",
        "goal_kw0": f"{o['kw_minus']:.3g}",
        "goal_len": f"{la['step_length']:.3g}",
        "goal_len0": f"{o['step_length']:.3g}",
        "goal_qn_plus": f"{la['qN_plus']:.3g}",
        "goal_qn_plus0": f"{o['qN_plus']:.3g}",
        "goal_hip_min": f"{g['hip_min']:g}",
        "goal_thigh_rate": f"{g['knee']['thigh_rate']:.2g}",
        "goal_pose_status": g["pose"]["status"]["message"],
        "goal_pose_len": f"{g['pose']['landing']['step_length']:.3g}",
        "goal_pose_qn_minus": f"{g['pose']['landing']['qN_minus']:.3g}",
        "goal_pose_qn_plus": f"{g['pose']['landing']['qN_plus']:.3g}",
        "goal_pose_kw": f"{g['pose']['landing']['kw_minus']:.3g}",
        "goal_pose_dqn_plus": f"{g['pose']['landing']['dqN_plus']:.3g}",
        "goal_dqn_plus0": f"{o['dqN_plus']:.3g}",
    }


def motors_values(c: dict, rows: list) -> dict:
    """The motors' cause (:func:`motors_cause`) and the best step downs within
    the robot's motors."""

    def pct(opts, engine, edge):
        d = terrain_row(rows, opts, engine, edge)
        return f"{100 * abs(d['down']['height']) / d['leg']:.2g} %"

    i, m = c["ideal"], c["model"]
    k = len(i["periods"]) - 1  # the ideal walk's last step: the one after the landing
    return {
        "mc_mm": f"{-1000 * c['height']:.3g}",
        "mc_actuators": ", ".join(i["actuators"]),
        "mc_stall": ", ".join(f"{c['stall'][a]:g}" for a in i["actuators"]),
        "mc_ideal_peaks": ", ".join(f"{u:.0f}" for u in i["max_torque"][k]),
        "mc_ideal_T": f"{i['periods'][k]:.3g}",
        "mc_ideal_len": f"{i['step_lengths'][k]:.3g}",
        "mc_T0": f"{i['periods'][0]:.3g}",
        "mc_len0": f"{i['step_lengths'][0]:.3g}",
        "mc_ideal_mu": f"{i['friction'][k]:.3g}",
        "mc_ideal_status": i["status"]["message"],
        "mc_model_peaks": ", ".join(f"{u:.0f}" for u in m["max_torque"][k]),
        "mc_model_T": f"{m['periods'][k]:.3g}",
        "mc_model_len": f"{m['step_lengths'][k]:.3g}",
        "mc_model_mu": f"{m['friction'][k]:.3g}",
        "mc_model_status": m["status"]["message"],
        "rabbit_rigid_motors_footholds_down": pct({**HOLD, **MOTORS}, "rigid", None),
        "rabbit_rigid_motors_edge_down": pct({**CLEAR, **MOTORS}, "rigid", BOUNCE_EDGE),
        "rabbit_mujoco_motors_damped_down": pct({**HOLD, **MOTORS, **DAMP}, "mujoco", BOUNCE_EDGE),
        "rabbit_mujoco_motors_down": pct({**HOLD, **MOTORS}, "mujoco", BOUNCE_EDGE),
    }


def bounce_values(c: dict, rows: list) -> dict:
    """The MuJoCo bounce's numbers (:func:`mujoco_bounce`) and the step-down
    limits of the rows it compares (MuJoCo, edge :data:`BOUNCE_EDGE`)."""

    def pct(opts, engine, edge):
        d = terrain_row(rows, opts, engine, edge)
        return f"{100 * abs(d['down']['height']) / d['leg']:.2g} %", d["down"]["reason"]

    out = {
        "bounce_mm": f"{-1000 * c['step']:g}",
        "bounce_edge": f"{c['edge']:g}",
        "bounce_window_ms": f"{1000 * BOUNCE_WINDOW:g}",
        "rabbit_mujoco_hold_down": pct(HOLD, "mujoco", BOUNCE_EDGE)[0],
        "rabbit_mujoco_fast_down": pct(FAST, "mujoco", BOUNCE_EDGE)[0],
        "rabbit_mujoco_fast_down_why": pct(FAST, "mujoco", BOUNCE_EDGE)[1],
        "rabbit_rigid_hold_footholds_down": pct(HOLD, "rigid", None)[0],
        "rabbit_rigid_fast_footholds_down": pct(FAST, "rigid", None)[0],
        "rabbit_mujoco_damped_down": pct({**HOLD, **DAMP}, "mujoco", BOUNCE_EDGE)[0],
        "rabbit_mujoco_damped_why": pct({**HOLD, **DAMP}, "mujoco", BOUNCE_EDGE)[1],
        "rabbit_mujoco_damped_clear_down": pct({**CLEAR, **DAMP}, "mujoco", BOUNCE_EDGE)[0],
        "rabbit_rigid_clear_edge_down": pct(CLEAR, "rigid", BOUNCE_EDGE)[0],
        "rabbit_rigid_hold_edge_down": pct(HOLD, "rigid", BOUNCE_EDGE)[0],
        "damp_ratio": f"{DAMP['contact_damping']:g}",
        "fast_ratio": f"{c['fast']['beta0'] / c['paper']['beta0']:g}",
    }
    for name, key in (("bounce", "paper"), ("fast", "fast"), ("damped", "damped")):
        v = c[key]
        out.update({
            f"{name}_status": v["status"]["message"],
            f"{name}_beta0": f"{v['beta0']:g}",
            f"{name}_b": f"{v['b_plus']:.3g}",
            f"{name}_c": f"{v['c_plus']:.3g}",
            f"{name}_off_ms": f"{1000 * v['off_time']:.0f}",
            f"{name}_off_slide": f"{1000 * v['off_slide']:.2g}",
            f"{name}_min_dqn": f"{v['min_dqN']:.3g}",
            f"{name}_max_b": f"{v['max_abs_b']:.3g}",
            f"{name}_torque": f"{v['max_disc_torque']:.3g}",
            f"{name}_travel": f"{1000 * v['travel_landing']:.3g}",
        })  # fmt: skip
    f = c["fast_failure"]
    out.update({
        "fast_fail_mm": f"{-1000 * f['height']:.3g}",
        "fast_fail_dqn": f"{f['dqN_plus']:.3g}",
        "fast_fail_b": f"{f['max_b']:.3g}",
        "fast_fail_w": f"{f['min_w']:.3g}",
        "fast_fail_wt": f"{f['w_negative_time']:.3g}",
        "fast_fail_t": f"{f['step_time']:.3g}",
        "fast_fail_status": f["status"]["message"],
    })  # fmt: skip
    p = c["paper"]
    out.update({
        "bounce_qn": f"{p['qN_plus']:.3f}",
        "bounce_qplus": f"{p['q_plus']:.3f}",
        "bounce_ds": f"{p['dS_plus']:.3g}",
        "bounce_ds_qplus": f"{p['dS_q_plus']:.3g}",
        "bounce_sigma": f"{p['sigma_plus']:.3g}",
        "bounce_sigma0": f"{p['S_q_plus']:.3g}",
        "bounce_travel_flat": f"{1000 * p['travel_flat']:.3g}",
        "bounce_off_flat_ms": f"{1000 * p['off_time_flat']:.0f}",
    })  # fmt: skip
    return out


def cause_values(c: dict) -> dict:
    """The landing cause's numbers (:func:`landing_cause`)."""
    t, h = c["tangent"], c["hold-knee"]
    return {
        "cause_step_mm": f"{-1000 * c['step']:g}",
        "cause_orbit_kw": f"{t['orbit_kw']:.3g}",
        "cause_orbit_dqn": f"{t['orbit_dqN_plus']:.3f}",
        "cause_kw": f"{t['kw_minus']:.3f}",
        "cause_qn": f"{t['qN_minus']:.3f}",
        "cause_qminus": f"{t['q_minus']:.3f}",
        "cause_dqn_minus": f"{t['dqN_minus']:.3f}",
        "cause_dqn": f"{t['dqN_plus']:.3f}",
        "cause_dqn_knee": f"{t['dqN_plus_designed_knee']:.3f}",
        "cause_guard": f"{t['guard_time_landing_step']:.3g}",
        "cause_status": t["status"]["message"],
        "hold_kw": f"{h['kw_minus']:.3f}",
        "hold_dqn": f"{h['dqN_plus']:.3f}",
        "hold_status": h["status"]["message"],
    }


def render(res: dict) -> str:
    """docs/gaits.md from the runs' json."""
    vals = {**values_from(res), **limits_values(res)}
    return fill(TEMPLATE.read_text(), vals, "docs/gaits.md", required=vals)


def figures(res: dict) -> list:
    """The family and plan figures from the stored runs."""
    from discwalker.gait.family import GaitFamily
    from discwalker.viz.gaits import family_figure, plan_figure

    fam = GaitFamily.from_dict(res["family"]["file"], "docs/gaits.json")
    out = family_figure(fam, FAMILY_FIG.with_suffix(""), formats=("png",))
    out += plan_figure(res["plan"], PLAN_FIG.with_suffix(""), formats=("png",))
    return [p for p in out if p.suffix == ".png"]


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--limits" in argv:  # only the terrain limits, into the stored runs
        res = json.loads(RESULTS.read_text())
        res["limits"] = json.loads(json.dumps(compute_limits(lambda m: print(m, file=sys.stderr))))
        RESULTS.write_text(json.dumps(res, indent=1) + "\n")
        argv = ["--render"]
    if "--family-plan" in argv:  # only the family, switches and plan, into the stored runs
        res = json.loads(RESULTS.read_text())
        res.update(compute_family_plan(lambda m: print(m, file=sys.stderr)))
        RESULTS.write_text(json.dumps(res, indent=1) + "\n")
        argv = ["--render"]
    if "--mfpt-design" in argv:  # only the MFPT design, into the stored runs
        res = json.loads(RESULTS.read_text())
        res["mfpt_design"] = compute_mfpt_design(lambda m: print(m, file=sys.stderr))
        RESULTS.write_text(json.dumps(res, indent=1) + "\n")
        argv = ["--render"]
    run_generator(
        argv,
        description=__doc__.split("\n")[0],
        results=RESULTS,
        page=PAGE,
        compute=compute,
        render=render,
        figures=figures,
    )


if __name__ == "__main__":
    main()
