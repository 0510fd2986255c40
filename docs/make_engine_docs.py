"""Regenerate docs/mujoco.md, docs/sampled-control.md and docs/realism.md from
their stored runs.

    python docs/make_engine_docs.py --run   # rerun the walks into docs/engines.json (~1-2 min)
    python docs/make_engine_docs.py         # only fill the templates from the stored json

Each document is written from its template (``docs/mujoco.md.in``,
``docs/sampled-control.md.in``) by replacing every ``{{name}}`` with a value
computed here from ``docs/engines.json`` (the runs: the engine comparison of
the paper's controller with and without disc-speed regulation, the
contact-stiffness study, the walk without the midstance band rule, the
sampled rigid walks at 1 to 8 kHz) or from the code's defaults
(:class:`MujocoSettings`, :class:`MujocoEngine`, the checks);
docs/realism.md is written from docs/realism.json
(``python -m discwalker.app.realism`` reruns that study; ``discwalker realism``
prints it as a table) and docs/estimation.json (the sensors and estimators:
``python -m discwalker.app.estimation``).
``tests/test_docs.py`` fills the templates from the stored json and fails
when a committed file differs (a stale number), and checks that the stored
json's walks are what the code computes now (a slow test).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TEMPLATES = {
    "docs/mujoco.md": DOCS / "mujoco.md.in",
    "docs/sampled-control.md": DOCS / "sampled-control.md.in",
}
RUNS = DOCS / "engines.json"
#: the sampled rigid walks: steps and rates of the convergence fit
SAMPLED_STEPS = 30
FIT_STEPS = 10
FIT_RATES = (1000.0, 2000.0, 4000.0, 8000.0)
#: the stiffer constraint impedance of the second stiffness study (MuJoCo's solimp)
STIFF_SOLIMP = (0.99, 0.999, 0.0005, 0.5, 2.0)
#: the walk without the midstance band rule
NO_BAND_STEPS = 30


# ---- the runs -----------------------------------------------------------------
def _sampled_runs() -> dict:
    from discwalker.app.experiment import Experiment
    from discwalker.closedloop.loop import ClosedLoop
    from discwalker.closedloop.sampling import Sampling

    e = Experiment.from_values({"from_rest": "-10,-20", "motors": "ideal"})
    m = e.model()
    g = e.gait(m)
    c = e.controller(m, g)
    x0 = e.initial_state(m, g)

    def walk(rate, steps):
        s = None if rate is None else Sampling(rate)
        return ClosedLoop(m, c.blocks(), checks=e.checks(), sampling=s).simulate(
            x0, steps=steps, record=False
        )

    def xm(tr):
        return np.array([s.x_minus for s in tr.steps])

    cont, samp = walk(None, SAMPLED_STEPS), walk(1000.0, SAMPLED_STEPS)
    err = np.abs(xm(samp)[-1] - xm(cont)[-1])
    per = max(
        abs(a.period / b.period - 1)
        for a, b in zip(samp.steps[-10:], cont.steps[-10:], strict=True)
    )
    c10 = xm(walk(None, FIT_STEPS))[-1]
    errs = np.array([np.abs(xm(walk(r, FIT_STEPS))[-1] - c10) for r in FIT_RATES])
    orders = {
        name: float(np.polyfit(np.log(1 / np.array(FIT_RATES)), np.log(errs[:, j]), 1)[0])
        for j, name in enumerate([*m.coordinates, *(f"d{c}" for c in m.coordinates)])
        if j != 0  # q_d: the disc's neutral angle (module text)
    }
    names = [*m.coordinates, *(f"d{c}" for c in m.coordinates)]
    return {
        "steps": SAMPLED_STEPS,
        "both_walk": bool(cont.status.ok and samp.status.ok),
        "error_1khz": dict(zip(names, map(float, err), strict=True)),
        "worst_period_error_1khz": float(per),
        "fit_steps": FIT_STEPS,
        "fit_rates": list(FIT_RATES),
        "orders": orders,
    }


def _no_band_run() -> dict:
    from discwalker.app.engines import _setup
    from discwalker.closedloop.mujoco_engine import MujocoEngine, MujocoLoop

    sc = _setup({"from_rest": "-10,-20", **IDEAL})
    tr = MujocoLoop(sc.loop, MujocoEngine(band_filter=False)).simulate(
        sc.x0, steps=NO_BAND_STEPS, record=False
    )
    return {
        "status": tr.status.to_dict(),
        "n_steps": tr.n_steps,
        "step_lengths": [s.step_length for s in tr.steps],
    }


#: the actuators of every run here: the paper's
IDEAL = {"motors": "ideal"}


def run_all(log=print) -> dict:
    """Every walk the two documents quote (module docstring)."""
    from discwalker.app.engines import engine_comparison, stiffness_study

    # the paper's ideal actuators (the motors' walks: docs/motors.md)
    log("engine comparison, paper ...")
    paper = engine_comparison(IDEAL, steps=30)
    log("engine comparison, paper + disc-speed regulation ...")
    reg = engine_comparison({**IDEAL, "regulate_disc": True}, steps=30)
    log("contact-stiffness study ...")
    stiff = stiffness_study(IDEAL)
    stiff_imp = stiffness_study(IDEAL, solimp=STIFF_SOLIMP)
    log("without the midstance band rule ...")
    noband = _no_band_run()
    log("sampled rigid walks ...")
    sampled = _sampled_runs()
    return {"paper": paper, "regulated": reg, "stiffness": stiff, "stiffness_solimp": stiff_imp,
            "no_band": noband, "sampled": sampled}  # fmt: skip


#: the disc motor of docs/realism.json's runs with motors: compass_disc's first
#: (its present, faster one starts from rest: docs/motors.md)
STUDY_DISC_MOTOR = {"no_load_speed": 110.0, "stall_torque": 24.0}
#: the section of docs/realism.md on MuJoCo's touchdown spike (values of :func:`values`)
SPIKE = """\
## MuJoCo: the touchdown spike and the disc drift

From the paper's start ({{cmp_steps}} steps, `discwalker engines`, details in
[mujoco.md](mujoco.md)): at each touchdown the controller samples the
velocities in the middle of MuJoCo's soft impact and the disc torque jumps
for one sample from the rigid model's {{spike_rigid}} N m to
{{spike_lo}}-{{spike_hi}} N m; the disc then ends each step a little slower,
a mean disc speed of {{drift_mean}} rad/s ({{drift_per_step}} rad of disc
angle per step, steady).  Disc-speed regulation (`--regulate-disc`) brings
the mean disc speed to {{reg_mean}} rad/s (worst step {{reg_worst}} rad/s)
with the period unchanged (within {{reg_period_worst}} of the rigid
model's)."""


# ---- formatting -----------------------------------------------------------------
def _pct(x: float, digits: int = 2) -> str:
    return f"{100 * x:.{digits}f} %"


def _sci(x: float) -> str:
    return f"{x:.1e}"


def values(runs: dict) -> dict:
    """The ``{{name}}`` values of both templates."""
    from discwalker.app.engines import comparison_text, stiffness_text
    from discwalker.closedloop.loop import Checks
    from discwalker.closedloop.mujoco_engine import MujocoEngine
    from discwalker.closedloop.sampling import DEFAULT_CUTOFF, MIN_SAMPLES_PER_STEP
    from discwalker.control._sensors import estimator_pole
    from discwalker.description import MujocoSettings, load_params

    v: dict = {}
    ms, me = MujocoSettings(), MujocoEngine()
    p = load_params("compass_disc")
    leg = p.leg.length
    ck = Checks()
    v["mj_timestep_ms"] = f"{1e3 * ms.timestep:g}"
    v["mj_substeps"] = str(me.substeps)
    v["mj_integrator"] = ms.integrator
    v["mj_solref"] = f"({ms.solref[0]:g} s, {ms.solref[1]:g})"
    v["mj_solref_ms"] = f"{1e3 * ms.solref[0]:g}"
    v["mj_solimp"] = "(" + ", ".join(f"{x:g}" for x in ms.solimp[:2]) + f", {ms.solimp[2]:g} m, "
    v["mj_solimp"] += ", ".join(f"{x:g}" for x in ms.solimp[3:]) + ")"
    v["mj_cone"] = ms.cone
    v["mj_foot_mm"] = f"{1e3 * ms.radius(p):.3g}"
    v["mj_friction"] = f"{p.environment.friction:g}"
    v["mj_rate"] = f"{me.control_rate:g}"
    v["mj_slip_mm"] = f"{1e3 * me.slip:g}"
    v["mj_liftoff_ms"] = f"{1e3 * me.liftoff_time:g}"
    v["mj_impact_ms"] = f"{1e3 * me.impact_time:g}"
    from discwalker.closedloop import layout as L
    from discwalker.dynamics.robot import load_robot

    cb = ck.block(load_robot("compass_disc"), saturating=False)
    v["mj_band_pct"] = f"{100 * cb[L.CHECKS['scuff_band']] / leg:g}"
    v["mj_ahead_pct"] = f"{100 * cb[L.CHECKS['min_ahead']] / leg:g}"

    P, R = runs["paper"], runs["regulated"]
    sp, sr = P["summary"], R["summary"]
    v["cmp_steps"] = str(P["steps"])
    v["cmp_tail"] = str(P["tail"])
    v["cmp_status"] = (
        f"rigid: {P['rigid']['status']['reason']}; MuJoCo: {P['mujoco']['status']['reason']}"
    )
    v["cmp_table"] = comparison_text(P)
    tail_m = P["mujoco"]["steps"][-P["tail"] :]
    v["cmp_period_rigid"] = f"{sp['rigid']['period']:.4f}"
    v["cmp_period_mj"] = f"{sp['mujoco']['period']:.4f}"
    v["cmp_period_worst"] = _pct(sp["relative"]["period"]["worst_step"])
    v["cmp_length_worst"] = _pct(sp["relative"]["step_length"]["worst_step"])
    v["spike_rigid"] = f"{sp['rigid']['max_of_max_torque_q_d']:.1f}"
    peaks = [r["max_torque"]["q_d"] for r in tail_m]
    v["spike_lo"] = f"{min(peaks):.1f}"
    v["spike_hi"] = f"{max(peaks):.1f}"
    v["drift_mean"] = f"{sp['mujoco']['mean_disc_speed']:+.2f}"
    v["drift_per_step"] = f"{sp['mujoco']['mean_disc_speed'] * sp['mujoco']['period']:+.2f}"
    rm = [r["mean_disc_speed"] for r in R["mujoco"]["steps"][-R["tail"] :]]
    v["reg_mean"] = f"{np.mean(rm):+.3f}"
    v["reg_worst"] = f"{max(abs(x) for x in rm):.3f}"
    v["reg_period_worst"] = _pct(sr["relative"]["period"]["worst_step"])
    v["reg_status"] = R["mujoco"]["status"]["reason"]
    st = runs["stiffness"]
    v["stiff_table"] = stiffness_text(st)
    v["stiff_imp_table"] = stiffness_text(runs["stiffness_solimp"])
    v["stiff_imp"] = ", ".join(
        f"{x:g}" for x in runs["stiffness_solimp"]["mujoco"][0]["settings"]["mujoco"]["solimp"]
    )
    ok = [r for r in st["mujoco"] if "period" in r]
    v["stiff_soft"] = f"{ok[0]['timeconst'] * 1e3:g}"
    v["stiff_hard"] = f"{ok[-1]['timeconst'] * 1e3:g}"
    v["stiff_per_soft"] = _pct(abs(ok[0]["error"]["period"]))
    v["stiff_per_hard"] = _pct(abs(ok[-1]["error"]["period"]))
    v["stiff_v_soft"] = f"{ok[0]['error']['post_impact_velocity']:.2f}"
    v["stiff_v_hard"] = f"{ok[-1]['error']['post_impact_velocity']:.2f}"
    last = ok[-1]["post_impact_velocity"]
    ref = st["rigid"]["post_impact_velocity"]
    v["stiff_v_coord"] = "d" + max(ref, key=lambda c: abs(last[c] - ref[c]))
    v["stiff_len_worst"] = _pct(max(abs(r["error"]["step_length"]) for r in ok))
    failed = [r for r in st["mujoco"] if "period" not in r]
    v["stiff_failed"] = (
        "every time constant walks"
        if not failed
        else "; ".join(
            f"solref[0] = {r['timeconst'] * 1e3:g} ms: {r['status']['reason']} in step "
            f"{r['status']['step']}"
            for r in failed
        )
    )
    nb = runs["no_band"]
    sl = nb["step_lengths"]
    v["noband_steps"] = str(nb["n_steps"])
    v["noband_reason"] = nb["status"]["reason"]
    v["noband_length_mm"] = f"{1e3 * float(np.median(sl)):.0f}" if sl else "-"

    S = runs["sampled"]
    e = S["error_1khz"]
    v["s_steps"] = str(S["steps"])
    v["s_q_err"] = _sci(max(e["q_r"], e["q_N"]))
    v["s_period_err"] = _pct(S["worst_period_error_1khz"], 2)
    v["s_dqr_err"] = _sci(e["dq_r"])
    v["s_dqd_err"] = f"{e['dq_d']:.2g}"
    v["s_fit_rates"] = ", ".join(f"{r / 1e3:g}" for r in S["fit_rates"])
    v["s_fit_steps"] = str(S["fit_steps"])
    o = S["orders"].values()
    v["s_order_lo"] = f"{min(o):.2f}"
    v["s_order_hi"] = f"{max(o):.2f}"
    v["s_min_samples"] = str(MIN_SAMPLES_PER_STEP)
    v["s_cutoff"] = f"{DEFAULT_CUTOFF:g}"
    T = 1e-3
    a = estimator_pole(DEFAULT_CUTOFF, T)
    v["s_lag_ms"] = f"{1e3 * (a * T / (1 - a) + T / 2):.1f}"
    return v


def generate(root: Path, runs: dict | None = None, figures: bool = True) -> list[Path]:
    """Write the documents under ``root`` from ``runs`` (default: the stored
    json), and the figures docs/images/engines.png and stiffness.png."""
    from discwalker.app.realism import markdown

    runs = runs if runs is not None else json.loads(RUNS.read_text())
    vals = values(runs)
    out = []
    for name, tpl in TEMPLATES.items():
        p = Path(root) / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(fill(tpl.read_text(), vals, name))
        out.append(p)
    if figures:
        from discwalker.viz.engines import comparison_figure, realism_figure, stiffness_figure

        img = Path(root) / "docs" / "images"
        for png, svg in (
            comparison_figure(runs["paper"], img / "engines"),
            stiffness_figure(runs["stiffness"], img / "stiffness"),
            realism_figure(json.loads((DOCS / "realism.json").read_text()), img / "realism"),
        ):
            svg.unlink()  # the documents show the PNG
            out.append(png)
    studies = json.loads((DOCS / "realism.json").read_text())
    p = Path(root) / "docs" / "realism.md"
    # the motor of the stored study: compass_disc's first disc motor (the
    # preset's present one, and the start within it, are docs/motors.md's)
    motor = studies.get("disc_motor", STUDY_DISC_MOTOR)
    text = markdown(studies, motor, fill(SPIKE, vals, "docs/realism.md"))
    est = DOCS / "estimation.json"  # python -m discwalker.app.estimation
    if est.exists():
        from discwalker.app.estimation import markdown as estimation_markdown

        text += "\n" + estimation_markdown(json.loads(est.read_text()))
    p.write_text(text)
    out.append(p)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", action="store_true", help="rerun the walks into docs/engines.json")
    ap.add_argument("--out", default=str(ROOT), help="root directory to write into")
    a = ap.parse_args(argv)
    runs = None
    if a.run:
        from discwalker.app.manifest import json_default

        runs = run_all()
        RUNS.write_text(json.dumps(runs, indent=1, default=json_default) + "\n")
    for p in generate(Path(a.out), runs):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
