"""The two engines side by side: the rigid model and MuJoCo (``discwalker engines``).

:func:`engine_comparison` walks one experiment (default: ``compass_disc``,
the paper's gains, the paper's start at rest ``q_N = -10 deg, q_r = -20
deg``) on the rigid hybrid model and in MuJoCo, on the *same* compiled closed
loop (same gait, controller, plant; MuJoCo's loop samples it at its
``control_rate``), and returns per step for both: period, step length, mean
disc speed, peak torques, required friction, impact impulse and the trailing
foot's lift-off speed, plus the means over the last ``tail`` steps and their
relative differences.

:func:`stiffness_study` walks MuJoCo from the rigid model's orbit (just after
impact) for a series of contact time constants ``solref[0]`` (critically
damped, MuJoCo's standard form; ``solimp`` and every other parameter stated
in the result) and compares its periodic orbit (means over the last ``tail``
steps) with the rigid model's: period, step length and the post-impact
velocities.  MuJoCo's "post-impact" state is the state at the trailing foot's
lift-off (the end of the soft impact,
:attr:`~discwalker.closedloop.mujoco_engine.MujocoSamples.liftoff`), the
rigid model's is its impact map's output; both in the new labels.  MuJoCo's
time step is ``min(0.5 ms, solref[0] / 2)`` (the stiffest contact MuJoCo
resolves at a time step is ``solref[0] = 2 timestep``), the control rate
1 kHz.

Both return plain dicts (``--json`` as they are); :func:`comparison_text`
and :func:`stiffness_text` format them.
"""

from __future__ import annotations

import numpy as np

from .experiment import Experiment, mujoco_engine

#: the engines the comparison walks on: each engine's options act on its walk
BOTH = ("rigid", "mujoco")
#: the contact time constants of the stiffness study [s], softest first
TIME_CONSTANTS = (0.02, 0.01, 0.005, 0.002, 0.001, 0.0005)
#: the paper's start (q_N, q_r) [deg]
PAPER_START = "-10,-20"


def _setup(values: dict):
    """The rigid engine's scenario of the experiment ``values`` (MuJoCo runs the
    same closed loop: :class:`~discwalker.closedloop.mujoco_engine.MujocoLoop`)."""
    from .scenario import build_scenario

    return build_scenario(Experiment.from_values({**values, "engine": "rigid"}, engines=BOTH))


def _step_row(s, coords) -> dict:
    return {
        "step": s.index,
        "period": s.period,
        "step_length": s.step_length,
        "mean_disc_speed": s.mean_disc_speed,
        "max_torque": {c: float(v) for c, v in zip(coords, s.max_torque, strict=True)},
        "required_friction": s.required_friction,
        "impulse": [float(v) for v in s.impulse],
        "liftoff_velocity": s.liftoff_velocity,
    }


def _mean(rows, key, sub=None):
    vals = [r[key] if sub is None else r[key][sub] for r in rows]
    vals = [v for v in vals if v is not None and np.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def engine_comparison(values: dict | None = None, steps: int = 30, tail: int = 10, engine=None):
    """Walk the experiment ``values`` (:class:`Experiment` options; default the
    paper's start at rest) ``steps`` steps on both engines; see the module
    docstring.  ``engine``: the :class:`MujocoEngine` (default: its defaults
    at the experiment's ``control_rate`` or 1 kHz and ``contact_damping``,
    :func:`~discwalker.app.experiment.mujoco_engine`)."""
    from ..closedloop.mujoco_engine import MujocoLoop

    values = dict(values or {})
    if values.get("from_rest") is None and not values.get("from_orbit"):
        values["from_rest"] = PAPER_START
    sc = _setup(values)
    exp, gait, plant, loop, x0 = sc.experiment, sc.gait, sc.plant, sc.loop, sc.x0
    rigid = sc.simulate(steps=steps, record=False)
    if engine is None:
        engine = mujoco_engine(values)
    mj = MujocoLoop(loop, engine).simulate(x0, steps=steps, record=False)
    coords = [c for c in plant.coordinates if c != "q_N"]
    out = {
        "robot": plant.name,
        "controller": exp["controller"],
        "start": {"from_rest": values.get("from_rest"), "from_orbit": bool(exp["from_orbit"])},
        "regulate_disc": bool(exp["regulate_disc"]),
        "steps": steps,
        "tail": tail,
        "mujoco_settings": engine.as_dict(plant.params),
        "nominal": {"period": gait.period},
    }
    summary: dict = {}
    for name, tr in (("rigid", rigid), ("mujoco", mj)):
        rows = [_step_row(s, coords) for s in tr.steps]
        out[name] = {"status": tr.status.to_dict(), "n_steps": tr.n_steps, "steps": rows}
        last = rows[-tail:]
        summary[name] = {
            "period": _mean(last, "period"),
            "step_length": _mean(last, "step_length"),
            "mean_disc_speed": _mean(last, "mean_disc_speed"),
            "required_friction": _mean(last, "required_friction"),
            "liftoff_velocity": _mean(last, "liftoff_velocity"),
            **{f"max_torque_{c}": _mean(last, "max_torque", c) for c in coords},
            **{
                f"max_of_max_torque_{c}": max((r["max_torque"][c] for r in last), default=None)
                for c in coords
            },
        }
    rel = {}
    R, M = out["rigid"]["steps"], out["mujoco"]["steps"]
    for k in ("period", "step_length"):
        a, b = summary["rigid"][k], summary["mujoco"][k]
        if a and b is not None:
            per = [abs(m[k] / r[k] - 1.0) for r, m in zip(R[-tail:], M[-tail:], strict=False)]
            rel[k] = {"mean": b / a - 1.0, "worst_step": max(per) if per else None}
    summary["relative"] = rel
    out["summary"] = summary
    return out


def _f(v, fmt=".4f"):
    return "-" if v is None or not np.isfinite(v) else format(v, fmt)


def comparison_text(cmp: dict) -> str:
    """The per-step table and the summary of :func:`engine_comparison`."""
    coords = list(cmp["rigid"]["steps"][0]["max_torque"]) if cmp["rigid"]["steps"] else []
    head = ["step", "period [s] rigid", "MuJoCo", "step length [m] rigid", "MuJoCo"]
    head += ["mean disc speed [rad/s] rigid", "MuJoCo"]
    for c in coords:
        head += [f"peak u on {c} [N m] rigid", "MuJoCo"]
    head += ["required friction rigid", "MuJoCo"]
    lines = [
        f"{cmp['robot']}, {cmp['controller']} controller"
        + (" + disc-speed regulation" if cmp["regulate_disc"] else "")
        + f", start {cmp['start']}: rigid model vs MuJoCo "
        f"(control {cmp['mujoco_settings']['control_rate']:g} Hz, "
        f"solref {cmp['mujoco_settings']['mujoco']['solref']}, "
        f"solimp {cmp['mujoco_settings']['mujoco']['solimp']}, "
        f"time step {cmp['mujoco_settings']['mujoco']['timestep']:g} s)",
        f"rigid: {cmp['rigid']['status']['reason']}; MuJoCo: {cmp['mujoco']['status']['reason']}",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    R, M = cmp["rigid"]["steps"], cmp["mujoco"]["steps"]
    for k in range(max(len(R), len(M))):
        r = R[k] if k < len(R) else None
        m = M[k] if k < len(M) else None

        def pair(key, fmt, sub=None, r=r, m=m):
            def g(x):
                if x is None:
                    return "-"
                return _f(x[key] if sub is None else x[key][sub], fmt)

            return [g(r), g(m)]

        row = [str(k)] + pair("period", ".4f") + pair("step_length", ".4f")
        row += pair("mean_disc_speed", ".3f")
        for c in coords:
            row += pair("max_torque", ".2f", c)
        row += pair("required_friction", ".3f")
        lines.append("| " + " | ".join(row) + " |")
    s = cmp["summary"]
    lines += ["", f"last {cmp['tail']} steps (mean): rigid / MuJoCo"]
    for k, v in s["rigid"].items():
        lines.append(f"  {k:28s} {_f(v)} / {_f(s['mujoco'].get(k))}")
    for k, v in s["relative"].items():
        lines.append(
            f"  {k} MuJoCo vs rigid: mean {100 * v['mean']:+.2f} %, "
            f"worst step {100 * (v['worst_step'] or 0):.2f} %"
        )
    return "\n".join(lines)


def stiffness_study(
    values: dict | None = None,
    time_constants=TIME_CONSTANTS,
    steps: int = 20,
    tail: int = 5,
    dampratio: float | None = None,
    solimp=None,
    log=lambda *a: None,
) -> dict:
    """MuJoCo's periodic orbit against the rigid model's for each contact
    time constant of ``time_constants`` (module docstring), at the contact
    damping ratio ``dampratio`` (default the experiment's ``contact_damping``,
    else MuJoCo's 1)."""
    from ..closedloop.mujoco_engine import MujocoEngine, MujocoLoop
    from ..description.mjcf import MujocoSettings

    values = {"from_orbit": True, **(values or {})}
    sc = _setup(values)
    exp, plant, loop, x0 = sc.experiment, sc.plant, sc.loop, sc.x0
    if dampratio is None:
        dampratio = exp["contact_damping"] or MujocoSettings().solref[1]
    n = plant.n
    rigid = sc.simulate(steps=steps, record=False)
    coords = list(plant.coordinates)
    last = rigid.steps[-tail:]
    ref = {
        "period": float(np.mean([s.period for s in last])),
        "step_length": float(np.mean([s.step_length for s in last])),
        "post_impact_velocity": {
            c: float(np.mean([s.x_plus[n + i] for s in last])) for i, c in enumerate(coords)
        },
        "status": rigid.status.to_dict(),
    }
    rows = []
    base = MujocoSettings()
    for tc in time_constants:
        kw = {"solref": (float(tc), float(dampratio)), "timestep": min(base.timestep, tc / 2)}
        if solimp is not None:
            kw["solimp"] = tuple(solimp)
        settings = MujocoSettings(**kw)
        eng = MujocoEngine(settings=settings, control_rate=1000.0)
        ml = MujocoLoop(loop, eng)
        tr = ml.simulate(x0, steps=steps, record=False)
        row: dict = {
            "timeconst": float(tc),
            "settings": eng.as_dict(plant.params),
            "status": tr.status.to_dict(),
            "n_steps": tr.n_steps,
        }
        if tr.n_steps >= steps:
            lm = tr.steps[-tail:]
            lift = {k: (t, x) for k, t, x in ml.samples.liftoff}
            xs = [lift[s.index][1] for s in lm if s.index in lift]
            ds = [lift[s.index][0] - s.t_impact for s in lm if s.index in lift]
            row.update(
                period=float(np.mean([s.period for s in lm])),
                step_length=float(np.mean([s.step_length for s in lm])),
                post_impact_velocity={
                    c: float(np.mean([x[n + i] for x in xs])) for i, c in enumerate(coords)
                },
                double_support=float(np.mean(ds)) if ds else None,
            )
            row["error"] = {
                "period": row["period"] / ref["period"] - 1.0,
                "step_length": row["step_length"] / ref["step_length"] - 1.0,
                "post_impact_velocity": float(
                    max(
                        abs(row["post_impact_velocity"][c] - ref["post_impact_velocity"][c])
                        for c in coords
                    )
                ),
            }
        rows.append(row)
        log(f"solref[0] = {tc:g} s: {tr.status.reason}")
    return {
        "robot": plant.name,
        "controller": exp["controller"],
        "start": "the rigid model's orbit, just after impact",
        "steps": steps,
        "tail": tail,
        "dampratio": dampratio,
        "rigid": ref,
        "mujoco": rows,
    }


def stiffness_text(study: dict) -> str:
    """The table of :func:`stiffness_study`."""
    coords = list(study["rigid"]["post_impact_velocity"])
    r = study["rigid"]
    s0 = study["mujoco"][0]["settings"]["mujoco"]
    lines = [
        f"{study['robot']}, {study['controller']} controller, from {study['start']}: "
        f"means of the last {study['tail']} of {study['steps']} steps; MuJoCo: solref = "
        f"(timeconst, {study['dampratio']:g}), solimp {s0['solimp']}, {s0['integrator']}, "
        f"{s0['cone']} cone, time step min(0.5 ms, timeconst / 2), control 1 kHz",
        "",
        "| solref[0] [s] | time step [s] | period [s] | step length [m] | double support [ms] | "
        + " | ".join(f"post-impact d{c} [rad/s]" for c in coords)
        + " | period error | step length error | max post-impact speed error [rad/s] |",
        "|" + "---|" * (8 + len(coords)),
    ]
    lines.append(
        f"| rigid | - | {r['period']:.4f} | {r['step_length']:.4f} | 0 | "
        + " | ".join(f"{r['post_impact_velocity'][c]:.4f}" for c in coords)
        + " | - | - | - |"
    )
    for row in study["mujoco"]:
        ts = row["settings"]["mujoco"]["timestep"]
        if "period" not in row:
            lines.append(
                f"| {row['timeconst']:g} | {ts:g} | {row['status']['reason']} after "
                f"{row['n_steps']} steps |" + " |" * (5 + len(coords))
            )
            continue
        e = row["error"]
        ds = row["double_support"]
        lines.append(
            f"| {row['timeconst']:g} | {ts:g} | {row['period']:.4f} | {row['step_length']:.4f} | "
            f"{_f(None if ds is None else 1e3 * ds, '.1f')} | "
            + " | ".join(f"{row['post_impact_velocity'][c]:.4f}" for c in coords)
            + f" | {100 * e['period']:+.2f} % | {100 * e['step_length']:+.2f} % | "
            f"{e['post_impact_velocity']:.4f} |"
        )
    return "\n".join(lines)
