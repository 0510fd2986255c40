"""Regenerate the numbers of README.md, docs/paper-errata.md and docs/gains.md
(and the README's figures, docs/images/gait.png, states.png, motion.png, copied
from the reproduction).

    python docs/make_docs.py              # a few minutes; rewrites the three files
    python docs/make_docs.py --out DIR    # writes DIR/README.md, DIR/docs/... instead

Each document is written from its template (``docs/README.md.in``,
``docs/paper-errata.md.in``, ``docs/gains.md.in``): every ``{{name}}`` there
is replaced by a number (or a block of numbers) computed here by running the
code, so edit the template, never the generated file.  The computations:

* README: ``discwalker reproduce`` (its printed table and summary);
* errata: the Poincare analysis of the reproduction's closed loop (Newton
  fixed point, central-difference Jacobians), the closed form corrected and
  as printed, scipy's integration of the variational equation and finite
  differences of the impact map;
* gains: ``psi_T``, ``g_bb`` and the spectral radius of ``compass_disc`` and
  of two geometrically scaled copies (:func:`scaled_robot`), sweeps of each
  gain (:func:`discwalker.analysis.gains.gain_study`), the stability
  thresholds (root of ``spectral radius = 1``), the robustness map of
  ``discwalker gains --robustness``, and the start from rest of the large
  robot.

``tests/test_docs.py`` runs :func:`generate` into a temporary directory and
fails when a committed file differs (a stale number).  The tutorial has its
own generator, ``docs/make_tutorial.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: generated file (relative to the repository root) -> its template
TEMPLATES = {
    "README.md": DOCS / "README.md.in",
    "docs/paper-errata.md": DOCS / "paper-errata.md.in",
    "docs/gains.md": DOCS / "gains.md.in",
}
#: the reproduction's experiment (as in discwalker.app.reproduce)
BASE = {"robot": "compass_disc", "beta0": 4.5, "gamma": 0.35, "steps": 50, "motors": "ideal"}
#: the gain sweeps of docs/gains.md: values per gain (``discwalker gains``'s default)
SWEEP_POINTS = 25
#: the two scaled copies of compass_disc in docs/gains.md: (total mass [kg], leg length [m])
SCALED = ((5.0, 0.5), (10.0, 0.8))


# ---- formatting ---------------------------------------------------------------
def sci(x: float, digits: int = 2) -> str:
    """``x`` to ``digits`` significant digits: ``1.8e-3`` below 0.01 (no
    exponent padding), plain digits above (``0.0643``, ``450``)."""
    x = float(x)
    if x != 0 and abs(x) < 0.01:
        mant, exp = f"{x:.{digits - 1}e}".split("e")
        return f"{mant}e{int(exp)}"
    return f"{float(f'{x:.{digits}g}'):g}"


def signed(x: float, digits: int = 4) -> str:
    return ("+" if x > 0 else "") + sci(x, digits)


def order(x: float) -> str:
    """The power of ten just above ``|x|`` (``3e-9`` -> ``1e-8``): "agrees to ..."."""
    return f"1e{int(np.ceil(np.log10(abs(x))))}"


def matrix_lines(M, decimals: int = 7) -> list[str]:
    """Rows of ``M`` with fixed decimals, exact zeros as ``0``, columns aligned."""

    def cell(v):
        return (
            "0"
            if v == 0
            else f"{v:.{decimals}f}".replace(f"-0.{'0' * decimals}", f"0.{'0' * decimals}")
        )

    cells = [[cell(v) for v in row] for row in np.asarray(M)]
    width = max(len(c) for row in cells for c in row)
    return ["[" + " ".join(c.rjust(width) for c in row) + "]" for row in cells]


def side_by_side(left_title, left, right_title, right) -> str:
    w = max(len(s) for s in [left_title, *left]) + 4
    lines = [left_title.ljust(w) + right_title]
    lines += [a.ljust(w) + b for a, b in zip(left, right, strict=True)]
    return "\n".join(lines)


def spectrum(ev, decimals: int = 6) -> str:
    """Eigenvalues by decreasing modulus; conjugate pairs as ``a +- b i``, |.| < 1e-6 as ``~0``."""
    ev = sorted(np.asarray(ev, dtype=complex), key=lambda e: -abs(e))
    out, skip = [], False
    for i, e in enumerate(ev):
        if skip:
            skip = False
            continue
        if abs(e) < 1e-6:
            out.append("~0")
        elif abs(e.imag) > 1e-12:
            out.append(f"{e.real:.{decimals}f} +- {abs(e.imag):.{decimals}f} i")
            skip = i + 1 < len(ev) and abs(ev[i + 1] - e.conjugate()) < 1e-9
        else:
            out.append(f"{e.real:.{decimals}f}")
    return ", ".join(out)


def fill_page(template: str, values: dict, name: str) -> str:
    """:func:`_fill.fill`, every value of this page's prefix required."""
    mine = {k for k in values if k.startswith(name_prefix(name))}
    return fill(template, values, name, required=mine)


def name_prefix(name: str) -> str:
    return {"README.md": "readme_", "docs/paper-errata.md": "errata_", "docs/gains.md": "gains_"}[
        name
    ]


# ---- the robots and objects ---------------------------------------------------
def scaled_robot(base, total_mass: float, leg_length: float):
    """``base`` (compass_disc, 7.5 kg, 0.6 m legs) scaled geometrically: every
    mass by ``M / 7.5``, every length by ``L / 0.6``, every inertia by both
    (``(M / 7.5) (L / 0.6)^2``); the environment unchanged."""
    p = base.params.flat()
    m0 = 2 * p["leg_mass"] + p["hip_mass"] + p["disc_mass"]
    sm, sl = total_mass / m0, leg_length / p["leg_length"]
    return base.with_params(
        leg_mass=p["leg_mass"] * sm,
        hip_mass=p["hip_mass"] * sm,
        disc_mass=p["disc_mass"] * sm,
        leg_length=p["leg_length"] * sl,
        leg_com=p["leg_com"] * sl,
        leg_inertia=p["leg_inertia"] * sm * sl**2,
        disc_inertia=p["disc_inertia"] * sm * sl**2,
    )


#: the scaled walkers' gaits, designed once (see :func:`scaled_gait`)
SCALED_GAITS = ROOT / "docs" / "gaits"


def scaled_gait(robot, settings, total_mass: float, leg_length: float):
    """The gait of a scaled walker: kept in ``docs/gaits/`` once designed, like
    the presets' reference gaits (``discwalker.app.gait_cache``: SLSQP's
    stopping point depends on the machine's BLAS rounding, and the scaled
    walker's design can end in another local optimum on another machine), so
    this page's numbers are the same on every machine.  Delete the file to
    redesign (a changed robot or settings redesigns by itself)."""
    from discwalker.errors import InputError
    from discwalker.gait.design import design_gait
    from discwalker.gait.gait import Gait

    path = SCALED_GAITS / f"scaled_{total_mass:g}kg_{leg_length:g}m.json"
    if path.exists():
        try:
            g = Gait.load(path)
            g.check_robot(robot)
            want = json.loads(json.dumps(settings.to_dict()))
            if {k: g.to_dict()["settings"].get(k) for k in want} == want:
                return g
        except InputError:
            pass
    g = design_gait(robot, settings)
    SCALED_GAITS.mkdir(exist_ok=True)
    g.save(path)
    return g


def _objects(out: Path):
    """Experiment, model, the reproduction's gait (loaded from its gait.json) and controller."""
    from discwalker.app.experiment import Experiment
    from discwalker.gait.gait import Gait

    exp = Experiment.from_values(BASE)
    model = exp.model()
    gait = Gait.load(out / "gait.json")
    gait.check_robot(model)
    return exp, model, gait, exp.controller(model, gait)


# ---- README ---------------------------------------------------------------------
def readme_values(out: Path, summary: dict) -> dict:
    from discwalker.app.reproduce import print_summary

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print_summary(summary, out)
    lines = buf.getvalue().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("run "))
    end = next(i for i, ln in enumerate(lines) if ln.startswith("spectral radius"))
    a, b = summary["runs"]["a_exact_model"], summary["runs"]["b_parametric_errors"]
    return {
        "readme_table": "\n".join(lines[start : end + 1]),
        # converged_at_step counts steps from 0 (docs/conventions.md, "Convergence")
        "readme_converged_steps": a["converged_at_step"] + 1,
        "readme_b_slower_pct": f"{100 * b['period_error']:.0f}",
        "readme_b_disc_mean": f"{b['final_mean_disc_speed']:.2f}",
        "readme_first_use": first_use_text(),
    }


def first_use_text(d: dict | None = None) -> str:
    """The README's first-use sentence, from ``d``: docs/first_use.json
    unless given (measured by docs/make_first_use.py on the machine it names)."""
    import json

    if d is None:
        d = json.loads((ROOT / "docs" / "first_use.json").read_text())
    m = d["machine"]
    # the 1-minute load average: before the set-up, the machine's own; after
    # it, each step's own work is in it too (the tests' two workers: about 2)
    top = max(d[k][f"load_{w}"] for k in ("pip", "main_job", "tests") if k in d
              for w in ("before", "after"))  # fmt: skip
    mins = lambda s: f"{s / 60:.1f} min"  # noqa: E731
    pip, job = d["pip"], d["main_job"]
    text = (
        f"Measured on the development machine ({m['cores']} cores, {m['cpu']}, "
        f"{m['memory_gib']} GiB; load average {d['pip']['load_before']:.1f} before the "
        f"set-up, {top:.1f} at most with the steps' own work; `docs/make_first_use.py`, "
        f"`docs/first_use.json`, {d['date']}): the set-up took {pip['wall_s']:.0f} s "
        "(pip installing from this machine's package index; a fresh machine downloads "
        "about 200 MB of wheels first) "
        + f"and the main job {job['wall_s']:.0f} s wall, {job['cpu_s']:.0f} s of CPU (its "
        "first use derives the dynamics with sympy and compiles them with numba, then "
        "runs the simulations)"
    )  # fmt: skip
    if "tests" in d:
        t = d["tests"]
        if t["exit_code"] != 0:
            raise SystemExit(
                f"docs/first_use.json: the timed test command failed (exit {t['exit_code']}); "
                "fix the suite and rerun python docs/make_first_use.py --tests"
            )
        text += (
            f"; the test command (the second above, in a fresh clone of commit {d['commit']}, "
            f"its set-up included, every kernel compiled anew) {mins(t['wall_s'])} wall, "
            f"{mins(t['cpu_s'])} of CPU"
        )
    return (
        text + ".  The compiled code is cached on disk (`~/.cache/discwalker`, or "
        "`$DISCWALKER_CACHE_DIR`) afterwards: later runs skip the compilation."
    )


# ---- docs/paper-errata.md -------------------------------------------------------
def errata_values(out: Path) -> dict:
    from discwalker.analysis import closed_form as CF
    from discwalker.analysis.poincare import ControlledSection, controlled_cycle

    _, model, gait, ctrl = _objects(out)
    cyc = controlled_cycle(model, ctrl)
    cf = CF.closed_form_jacobian(model, ctrl)
    Phi, D, Pp, Dp = cf.Phi, cf.Delta, cf.Phi_printed, cf.Delta_printed
    J = cyc.y.jacobian.J
    Dn = CF.numeric_impact_linearization(ControlledSection(model, ctrl))
    var = CF.variational_transition(ctrl)
    rho = {
        "num": cyc.spectral_radius,
        "full": float(np.abs(cyc.z.eigenvalues).max()),
        "cf": float(np.abs(cf.eigenvalues()).max()),
        "pr": float(np.abs(cf.eigenvalues(printed=True)).max()),
    }
    return {
        "errata_step_angle": f"{np.degrees(gait.q_minus - model.slope):.0f}",
        "errata_beta0": f"{ctrl.beta0:g}",
        "errata_gamma": f"{ctrl.gamma:g}",
        "errata_kp": f"{float(np.asarray(ctrl.kp)):g}",
        "errata_kv": f"{float(np.asarray(ctrl.kv)):g}",
        "errata_dp_agree": order(np.abs(D[:, 1:] - Dn[:, 1:]).max()),
        "errata_g_pp_printed": sci(Pp[0, 0]),
        "errata_g_pp": sci(Phi[0, 0], 4),
        "errata_g_vp_printed": sci(Pp[1, 0]),
        "errata_g_vp": sci(Phi[1, 0], 4),
        "errata_g_bc_printed": signed(Pp[2, 3]),
        "errata_g_bc": signed(Phi[2, 3]),
        "errata_g_bp_printed": signed(Pp[2, 0]),
        "errata_g_bp": signed(Phi[2, 0]),
        "errata_g_bv_printed": signed(Pp[2, 1], 2),
        "errata_g_bv": signed(Phi[2, 1]),
        "errata_g_pv": sci(Phi[0, 1], 3),
        "errata_hr_printed": "(" + ", ".join(f"{v:g}" for v in Dp[:, 0]) + ")",
        "errata_hr": "(" + ", ".join(f"{v:.3f}" for v in D[:, 0]) + ")",
        "errata_phi": side_by_side(
            f"corrected (= scipy integration of Xi to {order(np.abs(Phi - var).max())})",
            matrix_lines(Phi),
            "as printed",
            matrix_lines(Pp),
        ),
        "errata_delta": side_by_side(
            f"corrected (= finite differences of the impact to {order(np.abs(D - Dn).max())})",
            matrix_lines(D),
            "as printed",
            matrix_lines(Dp),
        ),
        "errata_p": side_by_side(
            f"numerical (simulation, h = {sci(cyc.y.jacobian.h)})",
            matrix_lines(J, 6),
            "corrected closed form",
            matrix_lines(cf.corrected, 6),
        ),
        "errata_j_diff": sci(np.abs(J - cf.corrected).max() / np.abs(J).max()),
        "errata_ev_num": spectrum(cyc.eigenvalues),
        "errata_ev_full": spectrum(cyc.z.eigenvalues),
        "errata_ev_cf": spectrum(cf.eigenvalues()),
        "errata_ev_printed": spectrum(cf.eigenvalues(printed=True)),
        **{f"errata_rho_{k}": f"{v:.4f}" for k, v in rho.items()},
        "errata_rho_ratio": f"{rho['cf'] / rho['pr']:.1f}",
        "errata_richardson": order(richardson_error(model, ctrl, cf.corrected)),
    }


#: the last two difference steps of tests/test_closed_form.py's convergence check
RICHARDSON_STEPS = (5e-4, 2.5e-4)


def richardson_error(model, ctrl, cf) -> float:
    """Largest entry of ``(4 J(h/2) - J(h)) / 3 - cf`` relative to the largest
    entry of ``cf``, ``J(h)`` the central differences of the return map at the
    designed orbit (``y = 0``) for the steps ``RICHARDSON_STEPS``."""
    from discwalker.analysis.poincare import ControlledSection, return_map
    from discwalker.closedloop.loop import Checks, ClosedLoop

    loop = ClosedLoop(model, ctrl.blocks(), checks=Checks(friction=False, normal=False))
    P = return_map(loop, ControlledSection(model, ctrl), "y")
    n = cf.shape[0]
    J = [
        np.column_stack([(P(h * e) - P(-h * e)) / (2 * h) for e in np.eye(n)])
        for h in RICHARDSON_STEPS
    ]
    return float(np.abs((4 * J[1] - J[0]) / 3 - cf).max() / np.abs(cf).max())


# ---- docs/gains.md --------------------------------------------------------------
def _stable_range(name, values, rho, ctrl):
    """Text for the stable range of one gain sweep (the threshold a root of
    ``spectral radius - 1`` between neighbouring sweep values:
    :func:`discwalker.analysis.gains.stability_thresholds`, what ``discwalker
    gains`` prints)."""
    from discwalker.analysis.gains import stability_thresholds

    values, rho = np.asarray(values), np.asarray(rho)
    unit = {"kp": " 1/s^2", "kv": " 1/s"}.get(name, "")
    if (rho < 1).all():
        return f"{sci(values[0])} ... {sci(values[-1])} (all)"
    roots = stability_thresholds(ctrl, name, values, rho)
    if len(roots) != 1:
        raise RuntimeError(f"{name}: stable set of the sweep is not an interval: {rho}")
    thr = roots[0]["value"]
    if roots[0]["stable"] == "above":
        return f"above {sci(thr, 3)}{unit} (unstable below)"
    return f"up to {sci(thr, 3)}{unit} (unstable above)"


def gains_values(out: Path) -> dict:
    from discwalker.analysis import gains as G
    from discwalker.app.gains import (
        ROBUSTNESS_GAMMAS,
        ROBUSTNESS_LEVELS,
        ROBUSTNESS_STEPS,
        scenario_walk,
    )
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop.loop import ClosedLoop
    from discwalker.control.controllers import PaperController

    exp, model, gait, ctrl = _objects(out)
    v = {}
    # -- the scaling table: compass_disc and two scaled copies
    rows, robots = [], []
    for total, length in (SCALED[0], (None, None), SCALED[1]):
        if total is None:
            r, g, c = model, gait, ctrl
            p = model.params.flat()
            total = 2 * p["leg_mass"] + p["hip_mass"] + p["disc_mass"]
            length = p["leg_length"]
            label = f"**`compass_disc`: {total:g} kg, {length:g} m legs**"
        else:
            r = scaled_robot(model, total, length)
            g = scaled_gait(r, exp.design_settings(), total, length)
            c = PaperController(r, g, beta0=ctrl.beta0, gamma=ctrl.gamma, kp=ctrl.kp, kv=ctrl.kv)
            label = f"{total:g} kg, {length:g} m legs"
        psi = G.psi_T(c)
        gbb = float(np.exp(-c.gamma / c.beta0 * psi))
        note = " (slow)" if gbb > 0.3 else " (violent)" if gbb < 1e-3 else ""
        cells = [
            sci(psi, 3),
            sci(gbb) + note,
            sci(G.suggested_gamma(c, 0.05)),
            sci(G.spectral_radius(c), 3),
        ]
        if r is model:
            cells = [f"**{x}**" for x in cells]
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
        robots.append((r, g, c, psi, total, length))
    v["gains_scaling_table"] = "\n".join(rows)
    (_, _, _, psi0, m0, l0), (rb, gb, cb, psib, mb, lb) = robots[1], robots[2]
    v["gains_rate"] = f"{ctrl.gamma / ctrl.beta0 * psi0 / gait.period:.1f}"
    v["gains_contraction"] = f"{np.exp(ctrl.gamma / ctrl.beta0 * psi0):.0f}"
    off = 100 * abs(ctrl.gamma / G.suggested_gamma(ctrl, 0.05) - 1)
    v["gains_gamma_off_pct"] = f"{np.ceil(off):.0f}"  # "within N %": rounded up
    v["gains_big_psi_ratio"] = f"{psib / psi0:.1f}"
    v["gains_big_mass_ratio"] = f"{mb / m0:.2g}"
    v["gains_big_length_ratio"] = f"{lb / l0:.2g}"
    v["gains_big_rho"] = sci(G.spectral_radius(cb), 3)
    v["gains_big_rate"] = f"{cb.gamma / cb.beta0 * psib / gb.period:.0f}"
    x0 = exp.initial_state(rb, gb)
    v["gains_big_demand"] = f"{-cb.y(x0[: rb.n], x0[rb.n :])[-1]:.1f}"  # dq_N = 0 - c
    tr = ClosedLoop(rb, cb.blocks(), checks=exp.checks()).simulate(x0, steps=exp["steps"])
    v["gains_big_status"] = tr.status.message
    v["gains_friction"] = f"{model.params.environment.friction:g}"
    # -- the gain sweeps
    study = G.gain_study(ctrl, n=SWEEP_POINTS)
    v["gains_points"] = SWEEP_POINTS
    for name, d in study["studies"].items():
        v[f"gains_{name}_range"] = _stable_range(
            name,
            d["values"],
            d["spectral_radius"],
            ctrl,
        )
        v[f"gains_{name}_min"] = sci(np.nanmin(d["spectral_radius"]))
    gob = study["studies"]["gamma_over_beta0"]
    v["gains_gob_top"] = sci(gob["spectral_radius"][-1])
    kv = study["studies"]["kv"]
    v["gains_kv_top"] = f"{kv['values'][-1]:g}"
    v["gains_kv_top_rho"] = sci(kv["spectral_radius"][-1])
    # -- the robustness map (as discwalker gains --robustness, 8 draws per cell)
    rm = G.robustness_map(
        ctrl,
        scenario_walk(build_scenario(exp, model=model, gait=gait, controller=ctrl)),
        np.array(ROBUSTNESS_GAMMAS),
        np.array(ROBUSTNESS_LEVELS),
        draws=8,
        steps=ROBUSTNESS_STEPS,
    )
    ok = np.array(rm["success"])  # levels x gammas
    all_ok = [g for j, g in enumerate(rm["gammas"]) if np.all(ok[:, j] == 1)]
    if not all_ok or all_ok != rm["gammas"][: len(all_ok)]:
        raise RuntimeError(f"the robustness map's walking block moved; rewrite gains.md: {ok}")
    v["gains_rob_gammas"] = f"{rm['gammas'][0]:g} to {rm['gammas'][-1]:g}"
    v["gains_rob_levels"] = f"{100 * rm['levels'][0]:g} to {100 * rm['levels'][-1]:g}"
    v["gains_rob_draws"] = rm["draws"]
    v["gains_rob_steps"] = rm["steps"]
    v["gains_rob_ok"] = f"{max(all_ok):g}"
    head = "| error level | " + " | ".join(f"gamma {g:g}" for g in rm["gammas"]) + " |"
    rows = [head, "|---" * (len(rm["gammas"]) + 1) + "|"]
    for lev, row in zip(rm["levels"], ok, strict=True):
        rows.append(f"| {100 * lev:g} % | " + " | ".join(f"{x:g}" for x in row) + " |")
    v["gains_rob_table"] = "\n".join(rows)
    # the largest gamma from rest with the plain law (--startup off), no errors
    from dataclasses import replace

    top = rm["gammas"][-1]
    plain = build_scenario(exp.replace(startup="off"), model=model, gait=gait)
    tr = plain.with_parts(controller=replace(ctrl, gamma=top)).simulate(
        steps=rm["steps"], record=False
    )
    v["gains_rob_top"] = f"{top:g}"
    v["gains_rob_plain_status"] = tr.status.message
    v |= auto_gamma_values(gait, ctrl)
    return v


#: robots of the ``gamma = auto`` table of docs/gains.md (default gaits)
AUTO_ROBOTS = ("compass_disc", "torso_disc")


def auto_gamma_values(gait, ctrl) -> dict:
    """docs/gains.md's ``gamma = auto`` section: the rule, the default and the
    spectral radius there and at the paper's gamma for :data:`AUTO_ROBOTS`
    (``compass_disc`` on the reproduction's ``gait``, ``ctrl``)."""
    from dataclasses import replace

    from discwalker.analysis import gains as G
    from discwalker.app.experiment import Experiment

    v, rows = {}, []
    for name in AUTO_ROBOTS:
        exp = Experiment.from_values({"robot": name, "motors": "ideal"})
        if name == "compass_disc":
            g, c = gait, replace(ctrl, gamma=exp.gamma(gait)[0])
        else:
            m = exp.model()
            g = exp.gait(m)
            c = exp.controller(m, g)
        rule = G.rule_gamma(g, c.beta0)
        auto, source = exp.gamma(g)
        paper = replace(c, gamma=0.35)
        rows.append(
            f"| `{name}` | {sci(G.gait_psi_T(g), 3)} | {sci(rule, 3)} | "
            f"{sci(auto, 3)} ({source}) | {sci(G.spectral_radius(c), 3)} | "
            f"{sci(G.spectral_radius(paper), 3)} |"
        )
        if name == "compass_disc":
            v["gains_auto_compass_rule"] = sci(rule, 3)
            v["gains_auto_compass_off"] = f"{100 * (rule / 0.35 - 1):.1f}"
            v["gains_auto_compass_gbb"] = sci(np.exp(-0.35 / c.beta0 * G.gait_psi_T(g)), 2)
        else:
            v["gains_auto_torso_line"] = exp.gamma_line(g)
            v["gains_auto_torso_rho"] = sci(G.spectral_radius(c), 3)
            kp = G.gain_study(c, n=SWEEP_POINTS)["studies"]["kp"]
            v["gains_auto_torso_kp_range"] = _stable_range(
                "kp",
                kp["values"],
                kp["spectral_radius"],
                c,
            )
    v["gains_auto_table"] = "\n".join(rows)
    return v


# ---- driver ---------------------------------------------------------------------
def compute(reproduction=None, log=print) -> dict:
    """Every value the templates need.  ``reproduction = (out, summary)`` of a
    finished ``discwalker reproduce`` (run here, without animation, when ``None``)."""
    if reproduction is None:
        from discwalker.app.reproduce import reproduce

        out = Path(tempfile.mkdtemp(prefix="dwdocs"))
        log("running the reproduction ...")
        reproduce(out, animate=False, log=lambda *a, **k: None)
        reproduction = (out, json.loads((out / "summary.json").read_text()))
    out, summary = reproduction
    log("README numbers ...")
    values = readme_values(out, summary)
    values["_images"] = {
        "docs/images/gait.png": out / "gait.png",
        "docs/images/states.png": out / "a_exact_model" / "states.png",
        "docs/images/motion.png": out / "a_exact_model" / "motion.png",
    }
    log("errata (Poincare analysis, closed form) ...")
    values |= errata_values(out)
    log("gains (scaled robots, sweeps, robustness map) ...")
    values |= gains_values(out)
    return values


def write(root: Path, values: dict) -> list[Path]:
    """Fill every template with ``values`` and write it under ``root``
    (``root/README.md``, ``root/docs/...``); returns the files written."""
    import shutil

    files = []
    for name, template in TEMPLATES.items():
        path = Path(root) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(fill_page(template.read_text(), values, name))
        files.append(path)
    for name, src in values.get("_images", {}).items():  # the README's figures, from the run
        path = Path(root) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, path)
        files.append(path)
    return files


def generate(root: Path, reproduction=None, log=print) -> tuple[list[Path], dict]:
    """:func:`compute`, then :func:`write` under ``root``: ``(files, values)``."""
    values = compute(reproduction, log)
    return write(root, values), values


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--out", type=Path, default=ROOT, help="root to write under (default: the repo)"
    )
    args = ap.parse_args(argv)
    files, _ = generate(args.out, log=lambda m: print(m, file=sys.stderr))
    for f in files:
        print(f"wrote {f}", file=sys.stderr)


if __name__ == "__main__":
    main()
