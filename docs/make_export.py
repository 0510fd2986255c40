"""Regenerate docs/export.md from runs.

    python docs/make_export.py            # the runs (a few minutes on 2 cores), then the page
    python docs/make_export.py --render   # the page from docs/export.json only
    python docs/make_export.py --part ekf,arm,constrained_arm   # those runs again, the rest kept

The runs (:func:`compute`) check the exported controller of ``compass_disc``
(and ``rabbit_disc``) the way ``tests/test_export.py`` does, with the same
functions (:mod:`discwalker.export.verify`): the law against the compiled
Python law at seeded states, the walks with the library in the sampled loop
of both engines, the Cortex-M4F build under QEMU (sizes, instructions per
call), software in the loop over UDP (lockstep, lost and late packets, and
paced at the control rate in wall time), and the host benchmark
(``benchmarks/bench_export.py``); their results go to ``docs/export.json``.
The page is ``docs/export.md.in`` with every ``{{name}}`` filled
(:func:`render`); the packet format is the comment of ``dw_udp.h`` itself.
``tests/test_export.py`` re-renders the page from the json and fails when
the committed page differs, and recomputes the Cortex-M4F's numbers (exact
under QEMU's instruction count, for the same toolchain).
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill, run_generator  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TEMPLATE = DOCS / "export.md.in"
PAGE = DOCS / "export.md"
RESULTS = DOCS / "export.json"
UDP_HEADER = ROOT / "src" / "discwalker" / "export" / "c" / "dw_udp.h"
#: the clock of the rate figures [Hz] (an STM32F4's)
CLOCK = 168e6


def setup(robot="compass_disc", controller="paper", **options):
    from discwalker.app.experiment import Experiment

    exp = Experiment.from_values({"robot": robot, "controller": controller, **options})
    m = exp.model()
    g = exp.gait(m)
    return exp, m, g, exp.controller(m, g)


def tool_versions() -> dict:
    def first(cmd):
        try:
            out = subprocess.run(cmd, capture_output=True, text=True).stdout
        except FileNotFoundError:
            return None
        return out.splitlines()[0] if out else None

    from discwalker.export.host import compiler

    return {
        "cc": first([compiler(), "--version"]),
        "arm-none-eabi-gcc": first(["arm-none-eabi-gcc", "--version"]),
        "qemu-system-arm": first(["qemu-system-arm", "--version"]),
    }


#: the sensor suite of the EKF's runs: the robot file's [sensors] (compass_disc),
#: or for a robot without one the same parts at compass_disc's figures
EKF_SUITE = {
    "compass_disc": "robot",
    "rabbit_disc": "encoders.counts=4096,gyro.noise_density=2.44e-4,gyro.bias=1.7e-3,"
    "gyro.bias_walk=2e-5,gyro.bandwidth=116,accelerometer.noise_density=1.72e-3,"
    "contact.threshold=5",
}


def suite(robot: str, m, extra: str = ""):
    """The :class:`~discwalker.closedloop.sensing.Sensing` of :data:`EKF_SUITE` with the EKF."""
    from discwalker.closedloop.sensing import parse_sensing

    return parse_sensing(EKF_SUITE[robot] + extra, m.params, "ekf")


def arm_numbers(robot: str, envelope=None, ekf: bool = False) -> dict:
    """The Cortex-M4F run of ``robot``'s paper controller (and the host float
    build's, which it must equal); ``envelope``: its constrained law's;
    ``ekf``: exported with the EKF on :data:`EKF_SUITE`."""
    from discwalker.export import export_controller
    from discwalker.export.arm import run_arm, run_host_float, vectors

    _, m, _, c = setup(robot)
    e = export_controller(c, envelope=envelope, sensing=suite(robot, m) if ekf else None)
    v = vectors(m, c, e)
    arm, host = run_arm(e, v), run_host_float(e, v)
    return {
        "equal": bool(
            np.array_equal(arm.step_torques, host.step_torques)
            and np.array_equal(arm.law_torques, host.law_torques)
        ),
        "samples": len(arm.step_torques),
        "touchdowns": arm.touchdowns,
        "code_bytes": arm.code_bytes,
        "table_bytes": arm.table_bytes,
        "libm_bytes": arm.libm,
        "sizes": {k: list(v) for k, v in arm.sizes.items()},
        "step_mean": float(arm.step_instructions.mean()),
        "step_max": float(arm.step_instructions.max()),
        "law_mean": float(arm.law_instructions.mean()),
        "law_max": float(arm.law_instructions.max()),
        "instructions_per_tick": arm.instructions_per_tick,
    }


def constrained_numbers(log=print) -> dict:
    """The constrained law of compass_disc (the motor model, as ``--motors
    model`` exports it), checked as tests/test_export.py does: its stage
    alone on the compiled Python law's inputs (every law, 2,000 states), the
    whole law against the compiled one, the rigid walk with it in the loop,
    and the Cortex-M4F run."""
    from discwalker.control.envelope import LIMIT_BITS
    from discwalker.export import export_controller
    from discwalker.export.host import build_host
    from discwalker.export.verify import (
        binding_states,
        in_loop,
        motor_envelope,
        pre_impact_difference,
        python_envelope,
        python_law,
    )

    env = motor_envelope()
    out = {"stage": {}}
    log("the constrained law's stage")
    for ctrl in ("paper", "hzd", "time"):
        _, m, g, c = setup("compass_disc", ctrl)
        lib = build_host(export_controller(c, envelope=env))
        t, q, dq = binding_states(m, g, 2_000)
        (D, dh, a0, u0), (bits_py, a_py, u_py) = python_envelope(m, c, t, q, dq, env.friction)
        bits, a, u = lib.envelope(q, dq, D, dh, a0, u0)
        out["stage"][ctrl] = {
            "states": len(t),
            "exact": all(np.array_equal(x, y) for x, y in ((bits, bits_py), (u, u_py), (a, a_py))),
            "none": int(np.sum(bits == 0)),
            **{k: int(np.sum(bits & b != 0)) for k, b in LIMIT_BITS.items()},
        }
    log("the constrained law, whole")
    _, m, g, c = setup("compass_disc", "paper")
    lib = build_host(export_controller(c, envelope=env))
    t, q, dq = binding_states(m, g, 2_000, seed=3)
    codes_py, u_py, bits = python_law(
        m, c, t, q, dq, 0.01, 0.02, motors=True, startup=env.friction, limited=True
    )
    codes, u, _ = lib.law(q, dq, t, 0.01, 0.02)
    err = (np.abs(u - u_py) / np.maximum(1.0, np.abs(u_py))).max(axis=1)
    smooth = (bits & ~LIMIT_BITS["friction"]) == 0
    _, uf, _ = build_host(export_controller(c, envelope=env), "float").law(q, dq, t, 0.01, 0.02)
    float_other = {}
    for ctrl in ("hzd", "time"):  # the float program on the other laws' rows
        _, m2, g2, c2 = setup("compass_disc", ctrl)
        t2, q2, dq2 = binding_states(m2, g2, 1_000, seed=5)
        _, u2 = python_law(m2, c2, t2, q2, dq2, 0.01, 0.02, motors=True, startup=env.friction)
        _, uf2, _ = build_host(export_controller(c2, envelope=env), "float").law(
            q2, dq2, t2, 0.01, 0.02
        )
        float_other[ctrl] = float((np.abs(uf2 - u2) / np.maximum(1.0, np.abs(u2))).max())
    out["law"] = {
        "float_other": float_other,
        "states": len(t),
        "codes_equal": bool(np.array_equal(codes, codes_py)),
        "smooth": int(smooth.sum()),
        "smooth_max": float(err[smooth].max()),
        "max": float(err.max()),
        "float": float((np.abs(uf - u_py) / np.maximum(1.0, np.abs(u_py))).max()),
    }
    log("the constrained law in the loop")
    exp, m, g, c = setup("compass_disc", "paper")
    py, ext = in_loop(exp, m, g, c, "rigid", 4, envelope=env)
    out["loop"] = {
        "steps": len(ext.steps),
        "ok": bool(py.status.ok and ext.status.ok),
        "max": float(pre_impact_difference(py, ext).max()),
        "motor_share": float(np.mean(np.asarray(py.limited).astype(int) & 1 != 0)),
    }
    exp, m, g, c = setup("compass_disc", "time")
    py, ext = in_loop(exp, m, g, c, "mujoco", 4, envelope=env)
    u, dq = np.asarray(py.u), np.asarray(py.dq)
    mo = m.params.motors["q_d"]
    line = mo.stall_torque * np.minimum(1.0, 1.0 - np.sign(u[:, 0]) * dq[:, 0] / mo.no_load_speed)
    out["mujoco"] = {
        "steps": len(ext.steps),
        "ok": bool(py.status.ok and ext.status.ok),
        "max": float(pre_impact_difference(py, ext).max()),
        "disc_line_share": float(np.mean(np.abs(np.abs(u[:, 0]) - line) < 1e-6)),
    }
    log("the constrained law on the Cortex-M4F")
    out["arm"] = arm_numbers("compass_disc", env)
    return out


def ekf_numbers(log=print) -> dict:
    """The EKF in the library, checked as tests/test_export.py does: the
    rigid loop with the exported controller and EKF (double, float) and the
    loop's compiled EKF beside it on the same readings; the walk against the
    Python walk with its EKF (the robot's encoders, and exact joint angles);
    the Cortex-M4F runs of compass_disc and rabbit_disc with the EKF."""
    from discwalker.export.verify import in_loop, pre_impact_difference

    exp, m, g, c = setup("compass_disc", "paper", from_orbit=True)
    out = {}
    for name, extra, precision, steps, engine in (
        ("double", ",seed=1", "double", 3, "rigid"),
        ("float", ",seed=1", "float", 3, "rigid"),
        ("exact_angles", ",encoders=none,seed=1", "double", 5, "rigid"),
        ("mujoco", ",seed=1", "double", 3, "mujoco"),
    ):
        log(f"the EKF in the loop: {name}")
        py, walk, ext = in_loop(
            exp, m, g, c, engine, steps, sensing=suite("compass_disc", m, extra),
            external=True, precision=precision,
        )  # fmt: skip
        est = ext.estimates()
        out[name] = {
            **est,
            "steps": len(walk.steps),
            "ok": bool(py.status.ok and walk.status.ok),
            "walk_max": float(pre_impact_difference(py, walk).max()),
            "own": [float(v) for v in np.abs(walk.estimation_error).max(axis=0)],
        }
    log("the EKF on the Cortex-M4F")
    out["arm"] = {r: arm_numbers(r, ekf=True) for r in ("compass_disc", "rabbit_disc")}
    return out


#: the parts of the json ``--part`` recomputes alone (the others kept)
PARTS = {
    "ekf": lambda log: {"ekf": ekf_numbers(log)},
    "arm": lambda log: {"arm": {r: arm_numbers(r) for r in ("compass_disc", "rabbit_disc")}},
    "constrained": lambda log: {"constrained": constrained_numbers(log)},
}


def compute(workers: int = 1, log=print) -> dict:
    """Every run of the page (module docstring)."""
    from discwalker.export import export_controller
    from discwalker.export.sil import inprocess_walk, sil_walk
    from discwalker.export.verify import in_loop, law_errors, pre_impact_difference

    t0 = time.time()
    res = {
        "machine": {
            "cpus": os.cpu_count(),
            "load": [round(x, 1) for x in os.getloadavg()],
            "python": platform.python_version(),
        },
        "tools": tool_versions(),
    }
    log("the law at seeded states")
    res["law"] = {}
    for ctrl in ("paper", "hzd", "time"):
        res["law"][ctrl] = law_errors(*setup("compass_disc", ctrl)[1:])
    res["law"]["rabbit"] = law_errors(*setup("rabbit_disc", "paper")[1:], count=2_000, seed=1)

    log("in the loop")
    loops = {}
    for name, ctrl, engine, steps, opts in (
        ("rigid_paper", "paper", "rigid", 10, {}),
        ("rigid_hzd", "hzd", "rigid", 10, {}),
        ("rigid_paper_reg", "paper", "rigid", 10, {"regulate_disc": True}),
        ("mujoco_paper_reg", "paper", "mujoco", 5, {"regulate_disc": True}),
        ("mujoco_time", "time", "mujoco", 5, {}),
        ("rigid_counts", "paper", "rigid", 10, {"mode": "counts"}),
    ):
        mode = opts.pop("mode", "angles")
        exp, m, g, c = setup("compass_disc", ctrl, from_orbit=True, **opts)
        py, ext = in_loop(exp, m, g, c, engine, steps, mode)
        d = pre_impact_difference(py, ext)
        loops[name] = {
            "steps": len(ext.steps),
            "ok": bool(py.status.ok and ext.status.ok),
            "max": float(d.max()),
            "last": float(d[-1]),
            "config_max": float(
                np.abs(
                    np.array([s.x_minus[1:3] for s in py.steps])
                    - np.array([s.x_minus[1:3] for s in ext.steps])
                ).max()
            ),
        }
    # MuJoCo's own sensitivity: the Python controller from a start moved by 1e-14
    from discwalker.closedloop.loop import ClosedLoop
    from discwalker.closedloop.mujoco_engine import MujocoEngine, simulate_mujoco
    from discwalker.closedloop.sampling import Noise, Sampling

    exp, m, g, c = setup("compass_disc", "paper", from_orbit=True)
    loop = ClosedLoop(
        m, c.blocks(), checks=exp.checks(), sampling=Sampling(1000.0, noise=Noise(cutoff=50.0))
    )
    x0 = exp.initial_state(m, g)
    x1 = x0.copy()
    x1[m.n - 1] *= 1 + 1e-14
    eng = MujocoEngine(control_rate=1000.0)
    a = simulate_mujoco(loop, x0, steps=10, engine=eng)
    b = simulate_mujoco(loop, x1, steps=10, engine=eng)
    sens = pre_impact_difference(a, b)
    loops["mujoco_sensitivity"] = {"step5": float(sens[4]), "step10": float(sens[9])}
    res["loop"] = loops

    log("Cortex-M4F under QEMU")
    res["arm"] = {r: arm_numbers(r) for r in ("compass_disc", "rabbit_disc")}

    res["constrained"] = constrained_numbers(log)
    res["ekf"] = ekf_numbers(log)

    log("software in the loop")
    e = export_controller(c)
    base = ClosedLoop(m, c.blocks(), checks=exp.checks(), sampling=Sampling(1000.0))
    sil = {}
    for name, engine, latency in (("rigid0", "rigid", 0), ("mujoco1", "mujoco", 1)):
        ref = inprocess_walk(e, base, x0, steps=5, engine=engine, latency=latency)
        run = sil_walk(e, base, x0, steps=5, engine=engine, latency=latency, timeout=5.0)
        sil[name] = {
            "equal": all(
                np.array_equal(p.x_minus, q.x_minus)
                for p, q in zip(ref.steps, run.trajectory.steps, strict=True)
            )
            and len(ref.steps) == len(run.trajectory.steps),
            "robot": run.robot,
            "controller": run.controller,
            "wall": run.wall,
        }
    run = sil_walk(
        e, base, x0, steps=5, engine="rigid", timeout=0.02, drop_every=50,
        controller_args=("--late-every", "77", "--late-us", "30000"),
    )  # fmt: skip
    sil["loss"] = {
        "ok": run.trajectory.status.ok,
        "steps": len(run.trajectory.steps),
        "robot": run.robot,
        "controller": run.controller,
    }
    ref = inprocess_walk(e, base, x0, steps=10, engine="mujoco", latency=1)
    run = sil_walk(e, base, x0, steps=10, engine="mujoco", latency=1, timeout=0.9e-3, pace=1e-3)
    d = pre_impact_difference(ref, run.trajectory) if run.trajectory.status.ok else [np.nan]
    sil["paced"] = {
        "ok": run.trajectory.status.ok,
        "steps": len(run.trajectory.steps),
        "robot": run.robot,
        "controller": run.controller,
        "wall": run.wall,
        "t_end": float(run.trajectory.status.t),
        "max_difference": float(np.max(d)),
        "load": [round(x, 1) for x in os.getloadavg()],
    }
    res["sil"] = sil

    log("host benchmark")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_export

    res["bench"] = {r: bench_export.measure(r) for r in ("compass_disc", "rabbit_disc")}
    res["bench"]["load"] = [round(x, 1) for x in os.getloadavg()]
    res["wall_s"] = round(time.time() - t0, 1)
    return res


def _sci(x: float, digits: int = 1) -> str:
    return f"{x:.{digits}e}"


def _rtt_line(robot: dict) -> str:
    labels = ("< 50 us", "50-100 us", "100-200 us", "200-500 us", "0.5-1 ms", ">= 1 ms")
    return ", ".join(f"{lab}: {n}" for lab, n in zip(labels, robot["rtt_counts"], strict=True))


def packet_format() -> str:
    """The packet table of dw_udp.h's comment, as a code block."""
    text = UDP_HEADER.read_text()
    m = re.search(r"sensor packet \(robot.*?stop packet[^\n]*\n", text, re.S)
    lines = [ln[3:] if ln.startswith(" * ") else ln.lstrip(" *") for ln in m.group(0).splitlines()]
    return "```\n" + "\n".join(lines) + "\n```"


def values_from(res: dict) -> dict:
    law, loop, arm, sil, bench = res["law"], res["loop"], res["arm"], res["sil"], res["bench"]
    v = {"tools_cc": res["tools"]["cc"], "tools_arm": res["tools"]["arm-none-eabi-gcc"]}
    v["tools_qemu"] = res["tools"]["qemu-system-arm"]
    for k in ("paper", "hzd", "time", "rabbit"):
        v[f"law_{k}_double"] = _sci(law[k]["double"])
        v[f"law_{k}_float"] = _sci(law[k]["float"])
        v[f"law_{k}_states"] = f"{law[k]['states']:,}"
    v["law_rabbit_max_u"] = f"{law['rabbit']['max_abs_u']:,.0f}"
    codes = all(law[k]["double_codes_equal"] and law[k]["float_codes_equal"] for k in law)
    v["law_codes"] = "the same codes (all 0)" if codes else "NOT the same codes"
    for k, d in loop.items():
        for f, x in d.items():
            v[f"loop_{k}_{f}"] = _sci(x) if isinstance(x, float) else str(x)
    for r, a in arm.items():
        p = "arm_" + r.split("_")[0]
        v[p + "_equal"] = "bit for bit" if a["equal"] else "NOT equal"
        v[p + "_code"] = f"{a['code_bytes']:,}"
        v[p + "_tables"] = f"{a['table_bytes']:,}"
        v[p + "_libm"] = f"{a['libm_bytes']:,}"
        v[p + "_step_mean"] = f"{a['step_mean']:,.0f}"
        v[p + "_step_max"] = f"{a['step_max']:,.0f}"
        v[p + "_law_mean"] = f"{a['law_mean']:,.0f}"
        v[p + "_law_max"] = f"{a['law_max']:,.0f}"
        v[p + "_rate"] = f"{CLOCK / a['step_max'] / 1e3:.1f}"
        v[p + "_samples"] = f"{a['samples']:,}"
        v[p + "_touchdowns"] = str(a["touchdowns"])
    v["arm_ratio"] = f"{arm['compass_disc']['instructions_per_tick']:g}"
    con = res["constrained"]
    a = con["arm"]
    v["arm_con_equal"] = "bit for bit" if a["equal"] else "NOT equal"
    for k, f in (("code", "code_bytes"), ("tables", "table_bytes"), ("libm", "libm_bytes")):
        v[f"arm_con_{k}"] = f"{a[f]:,}"
    for k in ("step_mean", "step_max", "law_mean", "law_max"):
        v[f"arm_con_{k}"] = f"{a[k]:,.0f}"
    v["arm_con_rate"] = f"{CLOCK / a['step_max'] / 1e3:.1f}"
    v["arm_con_law_rate"] = f"{CLOCK / a['law_max'] / 1e3:.1f}"
    st = con["stage"]
    v["con_stage_exact"] = (
        "bit for bit" if all(d["exact"] for d in st.values()) else "NOT bit for bit"
    )
    v["con_stage_states"] = f"{st['paper']['states']:,}"
    for k in ("none", "motor", "friction", "disc_speed", "advance"):
        v[f"con_stage_{k}"] = ", ".join(f"{st[c][k]:,}" for c in ("paper", "hzd", "time"))
    law_c = con["law"]
    v["con_law_states"] = f"{law_c['states']:,}"
    v["con_law_codes"] = "the same codes" if law_c["codes_equal"] else "NOT the same codes"
    v["con_law_smooth"] = f"{law_c['smooth']:,}"
    v["con_law_smooth_max"] = _sci(law_c["smooth_max"])
    v["con_law_max"] = _sci(law_c["max"])
    v["con_law_float"] = _sci(law_c["float"])
    v["con_law_float_hzd"] = _sci(law_c["float_other"]["hzd"])
    v["con_law_float_time"] = _sci(law_c["float_other"]["time"])
    lp = con["loop"]
    v["con_loop_steps"] = str(lp["steps"])
    v["con_loop_ok"] = "both walk" if lp["ok"] else "NOT both walk"
    v["con_loop_max"] = _sci(lp["max"])
    v["con_loop_share"] = f"{100 * lp['motor_share']:.0f}"
    mj = con["mujoco"]
    v["con_mujoco_steps"] = str(mj["steps"])
    v["con_mujoco_ok"] = "both walk" if mj["ok"] else "NOT both walk"
    v["con_mujoco_max"] = _sci(mj["max"])
    v["con_mujoco_share"] = f"{100 * mj['disc_line_share']:.0f}"
    for k in ("rigid0", "mujoco1"):
        s = sil[k]
        v[f"sil_{k}_equal"] = "bit for bit" if s["equal"] else "NOT the same"
        v[f"sil_{k}_packets"] = f"{s['robot']['answered']:,}"
        v[f"sil_{k}_rtt"] = f"{s['robot']['rtt_mean_s'] * 1e6:.0f}"
        v[f"sil_{k}_rtt_max"] = f"{s['robot']['rtt_max_s'] * 1e3:.1f}"
    loss = sil["loss"]
    v["loss_ok"] = f"walked {loss['steps']} steps" if loss["ok"] else "FELL"
    for side in ("robot", "controller"):
        for f, x in loss[side].items():
            if isinstance(x, int):
                v[f"loss_{side}_{f}"] = str(x)
    paced = sil["paced"]
    v["paced_ok"] = f"walked {paced['steps']} steps" if paced["ok"] else "did not walk"
    v["paced_wall"] = f"{paced['wall']:.1f}"
    v["paced_t"] = f"{paced['t_end']:.2f}"
    v["paced_answered"] = f"{paced['robot']['answered']:,}"
    v["paced_lost"] = str(paced["robot"]["lost"])
    v["paced_late"] = str(paced["robot"]["late"])
    v["paced_rtt"] = f"{paced['robot']['rtt_mean_s'] * 1e6:.0f}"
    v["paced_rtt_max"] = f"{paced['robot']['rtt_max_s'] * 1e3:.2f}"
    v["paced_hist"] = _rtt_line(paced["robot"])
    v["paced_note"] = (
        ""
        if paced["robot"]["lost"] == 0
        else " (each lost answer held the sample before's torques: the walk departs from "
        "the in-process one, and goes on)"
    )
    v["paced_diff"] = (
        "the same as the in-process walk's, bit for bit"
        if paced["max_difference"] == 0.0
        else f"within {_sci(paced['max_difference'])} of the in-process walk's"
    )
    v["paced_load"] = ", ".join(str(x) for x in paced["load"])
    ek = res["ekf"]
    for k in ("double", "float", "exact_angles", "mujoco"):
        d = ek[k]
        v[f"ekf_{k}_x"] = _sci(d["x"])
        v[f"ekf_{k}_gyro"] = _sci(d["gyro"])
        v[f"ekf_{k}_samples"] = f"{d['samples']:,}"
        v[f"ekf_{k}_labels"] = (
            "at every sample"
            if d["label_differs"] == 0
            else (f"except at {d['label_differs']} samples")
        )
        v[f"ekf_{k}_steps"] = str(d["steps"])
        v[f"ekf_{k}_walk"] = _sci(d["walk_max"])
        v[f"ekf_{k}_ok"] = "both walk" if d["ok"] else "NOT both walk"
    nx = len(ek["float"]["own"])
    each, own = np.array(ek["float"]["each"][:nx]), np.array(ek["float"]["own"])
    v["ekf_float_share"] = f"{100 * np.max(each / own):.1f}"
    v["ekf_double_rest"] = _sci(max(ek["double"]["each"][i] for i in range(nx) if i != nx // 2))
    for r, a in ek["arm"].items():
        p = "arm_ekf_" + r.split("_")[0]
        v[p + "_equal"] = "bit for bit" if a["equal"] else "NOT equal"
        v[p + "_code"] = f"{a['code_bytes']:,}"
        v[p + "_ekf"] = f"{a['sizes']['dw_ekf.o'][0]:,}"
        v[p + "_tables"] = f"{a['table_bytes']:,}"
        v[p + "_step_mean"] = f"{a['step_mean']:,.0f}"
        v[p + "_step_max"] = f"{a['step_max']:,.0f}"
        v[p + "_rate"] = f"{CLOCK / a['step_max'] / 1e3:.1f}"
        v[p + "_touchdowns"] = str(a["touchdowns"])
    v["bench_compass_c"] = f"{bench['compass_disc']['c_ns']:.0f}"
    v["bench_compass_py"] = f"{bench['compass_disc']['python_ns']:.0f}"
    v["bench_rabbit_c"] = f"{bench['rabbit_disc']['c_ns']:.0f}"
    v["bench_rabbit_py"] = f"{bench['rabbit_disc']['python_ns']:.0f}"
    v["bench_load"] = ", ".join(str(x) for x in bench["load"])
    v["machine_cpus"] = str(res["machine"]["cpus"])
    v["packet_format"] = packet_format()
    v["wall_s"] = f"{res['wall_s']:.0f}"
    return v


def render(res: dict) -> str:
    """docs/export.md from the runs' json."""
    vals = values_from(res)
    return fill(TEMPLATE.read_text(), vals, "docs/export.md")


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--part"]:  # recompute some parts of the json, keep the others
        import json

        res = json.loads(RESULTS.read_text())
        log = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
        for name in argv[1].split(","):
            if name == "constrained_arm":
                res["constrained"]["arm"] = arm_numbers("compass_disc", motor_envelope())
            else:
                res.update(PARTS[name](log))
        res["tools"] = tool_versions()
        RESULTS.write_text(json.dumps(res, indent=1) + "\n")
        PAGE.write_text(render(res))
        print(f"wrote {PAGE} (parts {argv[1]} rerun)", file=sys.stderr)
        return
    run_generator(
        argv,
        description=__doc__.split("\n")[0],
        results=RESULTS,
        page=PAGE,
        compute=compute,
        render=render,
        figures=lambda res: [],
    )


def motor_envelope():
    from discwalker.export.verify import motor_envelope as env

    return env()


if __name__ == "__main__":
    main()
