"""Regenerate docs/motors.md from runs.

    python docs/make_motors.py              # the runs (many minutes on 2 cores), then the page
    python docs/make_motors.py --render     # the page from docs/motors.json only

The runs (:func:`compute`, :mod:`discwalker.app.motors`): every preset with a
disc from rest within its motors (the constrained law,
:mod:`discwalker.control.envelope`) on the rigid engine and in MuJoCo, the
same starts with ideal actuators (what the start asks), ``compass_disc`` with
its first disc motor (110 rad/s no-load) from the paper's posture and from a
smaller lean, ``rabbit`` from its orbit, ``rabbit_disc`` from the
straight-knee stance it does not start from (:func:`straight_knee_start`),
and a long walk on rough ground with
sensor noise and sampled control without and with disc-speed regulation;
their results go to ``docs/motors.json``.  The page is ``docs/motors.md.in``
with every ``{{name}}`` filled from that json and the presets' motor tables
(:func:`render`); ``tests/test_motors_doc.py`` re-renders it from the stored
json and recomputes one start to check the json is the code's.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill, run_generator  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TEMPLATE = DOCS / "motors.md.in"
PAGE = DOCS / "motors.md"
RESULTS = DOCS / "motors.json"

#: the starts from rest: (key, experiment values)
STARTS = (
    ("compass_disc", {"robot": "compass_disc", "from_rest": "-10,-20"}),
    ("torso_disc", {"robot": "torso_disc"}),
    ("rabbit_disc", {"robot": "rabbit_disc"}),
)
ENGINES = ("rigid", "mujoco")
#: steps of every start
STEPS = 30
#: compass_disc's first disc motor (joint side): no-load [rad/s], stall [N m]
FIRST_MOTOR = (110.0, 24.0)
#: the smaller lean of the first motor's second start [deg]: q_N, q_r
SMALL_LEAN = "-4,-8"
#: the long walk: steps and options (rough ground, sensors, 1 kHz control)
MOMENTUM_STEPS = 1000
MOMENTUM = {
    "robot": "compass_disc",
    "from_orbit": True,
    "terrain": "std=0.002,seed=1",
    "control_rate": 1000.0,
    "noise": "encoders=4096,imu=0.0001,cutoff=50,seed=3",
}


def first_motor_robot(tmp: Path) -> str:
    """A robot file: compass_disc with its first disc motor."""
    import dataclasses

    from discwalker.description.loader import load_params, to_toml
    from discwalker.description.params import Motor

    p = load_params("compass_disc")
    mot = dict(p.motors)
    w0, stall = FIRST_MOTOR
    mot["q_d"] = Motor(no_load_speed=w0, stall_torque=stall, gear_ratio=4.0, rotor_inertia=1.2e-4)
    f = tmp / "compass_disc_first_motor.toml"
    f.write_text(to_toml(dataclasses.replace(p, motors=mot)))
    return str(f)


#: rabbit_disc's old default rest posture (straight knees): q_N, q_r [deg]
STRAIGHT_KNEES = "-10,-20"
#: the window [s] in which that start's trailing foot is watched
STRAIGHT_WINDOW = 0.3
#: steps of rabbit_disc's MuJoCo walk from its orbit
ORBIT_STEPS = 10


def straight_knee_start(log=print) -> dict:
    """Why ``rabbit_disc`` does not start from the straight-knee stance at
    -10 deg (its old default, :data:`STRAIGHT_KNEES`): its gait's step start
    and knees, the trailing foot's height in the reference posture at -10
    deg, the rigid walk's lowest trailing foot and least stance normal force
    over the first :data:`STRAIGHT_WINDOW` s, and MuJoCo's walk (status, the
    trailing foot's largest normal force over the weight); and the MuJoCo
    walk from the orbit: ``dq_N`` at the first touchdown sample and one
    sample later (the soft impact, ``MujocoEngine.impact_time``)."""
    import numpy as np

    from discwalker.app.experiment import Experiment, gait_rest_posture, reference_foot_gap
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.mujoco_engine import MujocoEngine, MujocoLoop

    log("rabbit_disc from the straight-knee stance, rigid and MuJoCo ...")
    exp = Experiment.from_values({"robot": "rabbit_disc", "from_rest": STRAIGHT_KNEES, "steps": 1})
    sc = build_scenario(exp)
    model, gait = sc.model, sc.gait
    tr = sc.simulate()
    w = tr.t < STRAIGHT_WINDOW
    k = int(np.argmin(tr.swing_height[w]))
    mj = MujocoLoop(sc.loop, MujocoEngine())
    tm = mj.simulate(sc.x0, steps=1)
    weight = sc.plant.total_mass * sc.plant.params.environment.gravity
    ideal = build_scenario(exp.replace(motors="ideal"))
    ti = MujocoLoop(ideal.loop, MujocoEngine()).simulate(ideal.x0, steps=1)
    q_plus = gait_rest_posture(model, gait)
    orbit = build_scenario(Experiment.from_values({"robot": "rabbit_disc"}), start="orbit")
    to = MujocoLoop(orbit.loop, MujocoEngine()).simulate(orbit.x0, steps=ORBIT_STEPS)
    i = np.flatnonzero(to.t == to.steps[0].t_impact)[-1]  # the touchdown sample, new labels
    return {
        "q_plus_deg": float(np.degrees(gait.q_plus)),
        "knees": [float(q_plus[model.index(c)]) for c in ("q_ks", "q_kw")],
        "reference_gap": float(reference_foot_gap(model, gait, np.radians(-10.0))),
        "rigid_status": tr.status.message,
        "rigid_min_height": float(tr.swing_height[w][k]),
        "rigid_min_t": float(tr.t[w][k]),
        "rigid_min_normal": float(tr.grf[w, 1].min()),
        "mujoco_status": tm.status.message,
        "mujoco_trailing_peak": float(mj.samples.swing_grf[:, 1].max() / weight),
        "mujoco_ideal_status": ti.status.message,
        "orbit_status": to.status.message,
        "touchdown_dq_N": float(to.dq[i, -1]),
        "next_dq_N": float(to.dq[i + 1, -1]),
    }


def compute(workers: int = 1, log=print) -> dict:
    """Every run of the page (see the module docstring)."""
    from discwalker.app.motors import momentum_case, start_case

    res: dict = {"starts": {}, "ideal": {}}
    for key, values in STARTS:
        for engine in ENGINES:
            log(f"{key} from rest within its motors, {engine} ...")
            res["starts"][f"{key}/{engine}"] = start_case({**values, "engine": engine}, STEPS)
        log(f"{key} from rest, ideal actuators ...")
        res["ideal"][key] = start_case({**values, "motors": "ideal"}, STEPS)
    with tempfile.TemporaryDirectory() as tmp:
        robot = first_motor_robot(Path(tmp))
        log("compass_disc with its first disc motor ...")
        res["first_motor"] = start_case({"robot": robot, "from_rest": "-10,-20"}, STEPS)
        res["first_motor_small_lean"] = start_case({"robot": robot, "from_rest": SMALL_LEAN}, STEPS)
    for k in ("first_motor", "first_motor_small_lean"):
        res[k]["values"]["robot"] = "compass_disc with its first disc motor"
    log("rabbit from its orbit within its motors ...")
    res["rabbit_orbit"] = start_case(
        {"robot": "rabbit", "controller": "hzd", "from_orbit": True}, STEPS
    )
    res["rabbit_straight_knees"] = straight_knee_start(log)
    for reg in (False, True):
        log(f"{MOMENTUM_STEPS} steps on rough ground, regulation {reg} ...")
        res[f"momentum_{'reg' if reg else 'plain'}"] = momentum_case(
            {**MOMENTUM, "regulate_disc": reg}, MOMENTUM_STEPS
        )
    return res


def _f(x, fmt="{:.3g}"):
    return "-" if x is None else fmt.format(x)


def motor_table() -> str:
    """The presets' motors (from the robot files)."""
    from discwalker.description import preset_names
    from discwalker.description.loader import load_params

    lines = [
        "| robot | coordinate | no-load [rad/s] | stall [N m] | gear | rotor [kg m^2] | "
        "K_t [N m/A] | R [ohm] | supply [V] | peak power [W] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in preset_names():
        p = load_params(name)
        for c, m in (p.motors or {}).items():
            lines.append(
                f"| {name} | `{c}` | {m.no_load_speed:g} | {m.stall_torque:g} | "
                f"{m.gear_ratio:g} | {m.rotor_inertia:g} | {_f(m.torque_constant, '{:g}')} | "
                f"{_f(m.winding_resistance, '{:g}')} | {_f(m.supply_voltage, '{:.0f}')} | "
                f"{m.stall_torque * m.no_load_speed / 4:.0f} |"
            )
    return "\n".join(lines)


def _start_row(label: str, d: dict) -> str:
    stall = d["stall_torque"]
    tq = ", ".join(
        f"`{c}` {d['peak_torque'][c]:.0f}/{stall[c]:g}" for c in d["peak_torque"] if c in stall
    )
    conv = d["converged_at"] if d["engine"] == "rigid" else d["settled_at"]
    if d["engine"] == "mujoco":
        limits = "(not recorded by the MuJoCo engine)"
    else:
        limits = ", ".join(d.get("limits_bound") or []) or "none"
    return (
        f"| {label} | {d['status']} | {_f(conv, '{}')} | {_f(d['first_period'], '{:.2f}')} | "
        f"{_f(d.get('peak_disc_speed_first_step'), '{:.0f}')} / "
        f"{_f(d.get('peak_disc_speed_last_step'), '{:.0f}')} / {_f(d.get('disc_range'), '{:.0f}')}"
        f" | {_f(d.get('peak_disc_torque_first_step'), '{:.1f}')} / "
        f"{_f(d.get('peak_disc_torque_last_step'), '{:.1f}')} | {tq} | "
        f"{limits} | {_f(d['final_period'], '{:.4f}')} ({d['nominal_period']:.4f}) |"
    )


def start_table(res: dict) -> str:
    lines = [
        "| robot, engine | status | steps to converge | first step [s] | peak disc speed, "
        "first / last step / range [rad/s] | peak disc torque, first / last step [N m] | "
        "peak torque / stall [N m] | limits that bound | last period (the gait's) [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for key, _ in STARTS:
        for engine in ENGINES:
            lines.append(_start_row(f"`{key}`, {engine}", res["starts"][f"{key}/{engine}"]))
    return "\n".join(lines)


def ideal_table(res: dict) -> str:
    lines = [
        "| robot | status | peak disc speed, first step (last) [rad/s] | peak disc torque, "
        "first step (last) [N m] | the preset's disc motor: no-load, stall |",
        "|---|---|---|---|---|",
    ]
    for key, _ in STARTS:
        d = res["ideal"][key]
        m = res["starts"][f"{key}/rigid"]
        lines.append(
            f"| `{key}` | {d['status']} | {d['peak_disc_speed_first_step']:.0f} "
            f"({d['peak_disc_speed_last_step']:.0f}) | {d['peak_disc_torque_first_step']:.1f} "
            f"({d['peak_disc_torque_last_step']:.1f}) | {m['no_load_speed']['q_d']:g} rad/s, "
            f"{m['stall_torque']['q_d']:g} N m |"
        )
    return "\n".join(lines)


def cost_table(res: dict) -> str:
    lines = [
        "| robot, engine | mass [kg] | cost of transport, last step: mechanical | electrical | "
        "the walk of 30 steps from rest: mechanical | electrical |",
        "|---|---|---|---|---|---|",
    ]
    rows = [(f"`{k}`, {e}", res["starts"][f"{k}/{e}"]) for k, _ in STARTS for e in ENGINES]
    rows.append(("`rabbit` (HZD), rigid, from the orbit", res["rabbit_orbit"]))
    for label, d in rows:
        lines.append(
            f"| {label} | {d['mass']:.1f} | {_f(d['last_cost_of_transport'], '{:.2f}')} | "
            f"{_f(d['last_cost_of_transport_electrical'], '{:.2f}')} | "
            f"{_f(d['cost_of_transport'], '{:.2f}')} | "
            f"{_f(d['cost_of_transport_electrical'], '{:.2f}')} |"
        )
    return "\n".join(lines)


def anchor_table() -> str:
    from discwalker.app.motors import COT_ANCHORS

    lines = ["| walker | cost of transport | source |", "|---|---|---|"]
    lines += [f"| {w} | {c:g} | {s} |" for w, c, s in COT_ANCHORS]
    return "\n".join(lines)


def momentum_row(label: str, d: dict) -> str:
    return (
        f"| {label} | {d['status']} | {d.get('peak_disc_speed', 0):.1f} (step "
        f"{d.get('worst_step')}) | {d['disc_range']:.0f} | {100 * d.get('margin', 0):.0f} % | "
        f"{_f(d.get('final_mean_disc_speed'), '{:.3g}')} | "
        f"{_f(d.get('mean_abs_disc_speed'), '{:.3g}')} |"
    )


def _power(robot: str) -> float:
    """[kW] the disc motor's peak mechanical power, stall x no-load / 4."""
    from discwalker.description.loader import load_params

    m = load_params(robot).motors["q_d"]
    return m.stall_torque * m.no_load_speed / 4000.0


def values(res: dict) -> dict:
    """Every ``{{key}}`` of the template."""
    from discwalker.app.motors import SETTLE_TOL
    from discwalker.control.envelope import (
        DEFAULT_ADVANCE_RATE,
        DEFAULT_DISC_MARGIN,
        DEFAULT_DISC_RATE,
    )

    fm, fs = res["first_motor"], res["first_motor_small_lean"]
    cr, ci = res["starts"]["compass_disc/rigid"], res["ideal"]["compass_disc"]
    mp, mr = res["momentum_plain"], res["momentum_reg"]
    return {
        "motor_table": motor_table(),
        "start_table": start_table(res),
        "ideal_table": ideal_table(res),
        "cost_table": cost_table(res),
        "anchor_table": anchor_table(),
        "momentum_table": "\n".join(
            [
                "| regulation | status | worst disc speed [rad/s] | range [rad/s] | margin "
                "| last step's mean disc speed [rad/s] | mean abs of the steps' means "
                "[rad/s] |",
                "|---|---|---|---|---|---|---|",
                momentum_row("off", mp),
                momentum_row("on (`--regulate-disc`)", mr),
            ]
        ),
        "steps": f"{STEPS}",
        "settle": f"{100 * SETTLE_TOL:g}",
        "disc_margin": f"{100 * DEFAULT_DISC_MARGIN:g}",
        "disc_rate": f"{DEFAULT_DISC_RATE:g}",
        "advance_rate": f"{DEFAULT_ADVANCE_RATE:g}",
        "first_w0": f"{FIRST_MOTOR[0]:g}",
        "first_stall": f"{FIRST_MOTOR[1]:g}",
        "first_status": fm["status"],
        "first_peak": _f(fm.get("peak_disc_speed_dense"), "{:.0f}"),
        "small_lean": SMALL_LEAN,
        "small_status": fs["status"],
        "small_conv": _f(fs["converged_at"], "{}"),
        "small_peak": _f(fs.get("peak_disc_speed"), "{:.0f}"),
        "compass_peak": f"{cr['peak_disc_speed']:.0f}",
        "compass_ideal_peak": f"{ci['peak_disc_speed_first_step']:.0f}",
        "compass_ideal_torque": f"{ci['peak_disc_torque_first_step']:.0f}",
        "compass_first": f"{cr['first_period']:.2f}",
        "compass_ideal_first": f"{ci['first_period']:.2f}",
        "rabbit_status": res["rabbit_orbit"]["status"],
        **straight_values(res["rabbit_straight_knees"]),
        "torso_power": f"{_power('torso_disc'):.0f}",
        "rabbit_power": f"{_power('rabbit_disc'):.0f}",
        "momentum_steps": f"{MOMENTUM_STEPS}",
        "momentum_options": ", ".join(f"`{k} = {v}`" for k, v in MOMENTUM.items()),
    }


def straight_values(d: dict) -> dict:
    """The ``{{rd_*}}`` values of :func:`straight_knee_start`'s runs."""
    return {
        "rd_straight": STRAIGHT_KNEES,
        "rd_qplus": f"{d['q_plus_deg']:.3g}",
        "rd_knees": ", ".join(f"{k:.2f}" for k in d["knees"]),
        "rd_gap": f"{-1e3 * d['reference_gap']:.0f}",
        "rd_rigid_status": d["rigid_status"],
        "rd_rigid_min": f"{-1e3 * d['rigid_min_height']:.0f}",
        "rd_rigid_t": f"{d['rigid_min_t']:.2f}",
        "rd_rigid_fn": f"{d['rigid_min_normal']:.0f}",
        "rd_window": f"{STRAIGHT_WINDOW:g}",
        "rd_mj_status": d["mujoco_status"],
        "rd_mj_peak": f"{d['mujoco_trailing_peak']:.1f}",
        "rd_mj_ideal_status": d["mujoco_ideal_status"],
        "rd_orbit_status": d["orbit_status"],
        "rd_td_dqN": f"{d['touchdown_dq_N']:.2f}",
        "rd_next_dqN": f"{d['next_dq_N']:.2f}",
    }


def render(res: dict) -> str:
    """The page from the runs."""
    return fill(TEMPLATE.read_text(), values(res), "docs/motors.md")


def main(argv=None) -> None:
    run_generator(
        argv,
        description=__doc__.split("\n")[0],
        results=RESULTS,
        page=PAGE,
        compute=compute,
        render=render,
        figures=lambda res: [],
    )


if __name__ == "__main__":
    main()
