"""Regenerate docs/terrain.md (and docs/images/mfpt.png) from runs.

    python docs/make_terrain.py                 # the runs (minutes on 2 cores), then the page
    python docs/make_terrain.py --render        # the page and figure from docs/terrain.json only
    python docs/make_terrain.py --workers 2     # the Markov chains' one-step simulations on Dask

The runs (:func:`compute`) are ``discwalker terrain-limits`` for each
controller, the step-down of 1% of the leg, and ``discwalker mfpt`` for each
controller (and the passive compass gait) at each roughness of
:data:`ROUGHNESS`, with a mesh-refinement check (:data:`REFINE`, and
:data:`REFINE_TRIALS` walks for a tighter interval); their results go to
``docs/terrain.json``.  The page is ``docs/terrain.md.in`` with every
``{{name}}`` filled from that json (:func:`render`), so ``tests/test_docs.py``
re-renders the page from the stored json (cheap) and fails when the committed
page differs, and recomputes one Monte Carlo value to check the json is the
code's.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill, run_generator  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TEMPLATE = DOCS / "terrain.md.in"
PAGE = DOCS / "terrain.md"
RESULTS = DOCS / "terrain.json"
FIGURE = DOCS / "images" / "mfpt.png"

#: foothold-height std as a fraction of each robot's leg length
ROUGHNESS = (0.002, 0.004, 0.007, 0.01, 0.015)
CONTROLLERS = ("paper", "hzd", "time")
#: the Markov chain: vertices per chart axis, height nodes (dh states and next heights)
MESH = 5
SAMPLES = 11
#: the refinement check: (vertices per axis, height nodes), coarse to fine; the
#: first is the table's mesh; the passive walker's chart has one axis more
REFINE = ((MESH, SAMPLES), (7, 13), (9, 15))
#: the passive walker: ``--mesh N`` is N vertices on the most stretched of its
#: return map's singular axes (``app.mfpt.passive_per_axis``: 17 is 17 x 8 x 3)
#: at the walks' quantiles (``app.mfpt.passive_nodes``); its table mesh and
#: refinement (the height nodes kept: the threshold split resolves them, and
#: 49 x 16 x 3 vertices are already 285k one-step simulations)
PASSIVE_MESH = 17
REFINE_PASSIVE = ((PASSIVE_MESH, SAMPLES), (33, SAMPLES), (49, SAMPLES))
#: the walks' mean remaining steps once they have walked this many (the
#: metastable MFPT, once the start is forgotten, that ``1 / (1 - lambda_2)`` estimates)
RESIDUAL_AFTER = 10
#: Monte Carlo walks at the refinement point (the first TRIALS are the table's)
REFINE_TRIALS = 200
#: Monte Carlo: walks per point and their cap [steps]
TRIALS = 20
CAP = 100
#: terrain-limits: walk length and bisection resolution [m]
LIMIT_STEPS = 30
LIMIT_RESOLUTION = 5e-4


def _experiment(controller, **extra):
    from discwalker.app.experiment import Experiment

    return Experiment.from_values({"controller": controller, "motors": "ideal", **extra})


def _walker(controller):
    from discwalker.app.mfpt import Passive

    return Passive() if controller == "passive" else _experiment(controller)


def _leg(controller) -> float:
    from discwalker.app.mfpt import PASSIVE_ROBOT
    from discwalker.dynamics.robot import load_robot

    robot = PASSIVE_ROBOT if controller == "passive" else "compass_disc"
    return float(load_robot(robot).params.leg.length)


def step_down_run() -> dict:
    """The paper's controller on a step down of 1% of the leg at the end of
    step 1, then flat ground, with the default ground (friction checked)."""
    from discwalker.app.scenario import build_scenario
    from discwalker.closedloop import Terrain

    sc = build_scenario(_experiment("paper"), start="orbit")
    m, loop, x0 = sc.model, sc.loop, sc.x0
    dh = -0.01 * m.params.leg.length
    tr = loop.with_terrain(Terrain.single(dh, 1)).simulate(x0, steps=32, record=False)
    ref = tr.steps[0].x_minus[1:]
    return {
        "height": dh,
        "ok": bool(tr.status.ok),
        "status": tr.status.message,
        "steps": len(tr.steps),
        "friction": float(m.params.environment.friction),
        "required_friction": [float(s.required_friction) for s in tr.steps[:4]],
        "max_required_friction": float(max(s.required_friction for s in tr.steps)),
        "final_error": float(np.linalg.norm(tr.steps[-1].x_minus[1:] - ref)),
    }


def passive_map() -> dict:
    """The passive walker's flat-ground return map at its orbit, in its chain's
    chart: eigenvalues ``[re, im]`` and singular values (its non-normality)."""
    from discwalker.analysis.mfpt import return_map_jacobian
    from discwalker.app.mfpt import Passive, _setup

    _, _, loop, chart, x0 = _setup(Passive())
    y0 = chart.coords(loop.simulate(x0, steps=1, record=False).steps[0].x_minus)
    _, eig, sv = return_map_jacobian(loop, chart, y0)
    return {
        "chart": chart.names(),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
        "singular_values": [float(v) for v in sv],
    }


def residual(steps, after: int, cap: int) -> dict:
    """The walks that walked more than ``after`` steps: their number and the MFPT
    of the steps they walked after that, with its 95% interval, estimated for
    censored data (the walks that reached ``cap`` did not fall:
    :func:`discwalker.analysis.mfpt_walks.censored_mfpt`)."""
    from discwalker.analysis.mfpt_walks import censored_mfpt

    t = np.asarray(steps, dtype=float)
    keep = t > after
    r, censored = t[keep] - after, t[keep] >= cap
    if r.size < 2:
        return {"after": after, "walks": int(r.size), "mean": None, "ci95": None}
    m, (lo, hi) = censored_mfpt(r, censored)
    fin = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
    return {"after": after, "walks": int(r.size), "mean": fin(m), "ci95": [fin(lo), fin(hi)]}


def recompute_monte_carlo(res: dict, log=print) -> dict:
    """Rerun only the Monte Carlo walks of the stored runs (the chains are
    kept): the same seeds, trials and cap, so the same walks; each recomputed
    mean must be the stored one (a check of every stored Monte Carlo value),
    and the interval and the walks' steps are written in the current format
    (the censored estimator).  Returns ``res`` updated."""
    from discwalker.analysis.mfpt import monte_carlo
    from discwalker.app.mfpt import _setup

    s = res["settings"]
    for c, pts in res["mfpt"].items():
        _, _, loop, chart, x0 = _setup(_walker(c))
        for d in pts:
            log(f"Monte Carlo {c} std {d['terrain_std'] * 1000:.3g} mm ...")
            mc, _ = monte_carlo(loop, chart, x0, d["terrain_std"], s["trials"], s["cap"], 0)
            new = mc.to_dict()
            old = d["monte_carlo"]
            if (new["mean"], new["capped"]) != (old["mean"], old["capped"]):
                raise RuntimeError(f"{c} at {d['terrain_std']}: {new} vs stored {old}")
            d["monte_carlo"] = new
        f = res["refinement"].get(c)
        if f is None:
            continue
        std = f["levels"][0]["terrain_std"]
        f["levels"][0]["monte_carlo"] = next(
            d["monte_carlo"] for d in pts if d["terrain_std"] == std
        )
        log(f"Monte Carlo {c} std {std * 1000:.3g} mm, {s['refine_trials']} walks ...")
        mc, _ = monte_carlo(loop, chart, x0, std, s["refine_trials"], s["cap"], 0)
        new = mc.to_dict()
        if new["mean"] != f["monte_carlo"]["mean"]:
            raise RuntimeError(f"{c} refinement: {new['mean']} vs stored {f['monte_carlo']}")
        f["monte_carlo"] = new
        f["residual"] = residual(mc.steps, f["residual"]["after"], s["cap"])
    return res


def compute(workers: int = 1, log=print) -> dict:
    """Every run of the page (see the module docstring): a JSON-ready dict."""
    from discwalker.app.mfpt import mfpt_study
    from discwalker.app.terrain import terrain_limits

    def study(c, std, mesh, samples):
        """The chain and the Monte Carlo walks of walker ``c`` at ``std`` [m]."""
        return mfpt_study(
            _walker(c),
            std,
            mesh=mesh,
            samples=samples,
            trials=TRIALS,
            cap=CAP,
            workers=workers,
            monte_carlo_max=np.inf,
        )

    t0 = time.perf_counter()
    res = {
        "settings": {
            "roughness": list(ROUGHNESS),
            "mesh": MESH,
            "passive_mesh": PASSIVE_MESH,
            "samples": SAMPLES,
            "refine": [list(r) for r in REFINE],
            "refine_passive": [list(r) for r in REFINE_PASSIVE],
            "refine_trials": REFINE_TRIALS,
            "trials": TRIALS,
            "cap": CAP,
            "limit_steps": LIMIT_STEPS,
            "limit_resolution": LIMIT_RESOLUTION,
        },
        "legs": {c: _leg(c) for c in (*CONTROLLERS, "passive")},
    }
    log("step-down of 1% of the leg ...")
    res["step_down"] = step_down_run()
    res["limits"] = {}
    for c in CONTROLLERS:
        log(f"terrain-limits {c} ...")
        res["limits"][c] = terrain_limits(
            _experiment(c), steps=LIMIT_STEPS, resolution=LIMIT_RESOLUTION
        )
    res["mfpt"] = {}
    for c in (*CONTROLLERS, "passive"):
        res["mfpt"][c] = []
        for r in ROUGHNESS:
            std = r * res["legs"][c]
            log(f"mfpt {c} std {std * 1000:.3g} mm ...")
            d = study(c, std, PASSIVE_MESH if c == "passive" else MESH, SAMPLES)
            d["roughness"] = r
            res["mfpt"][c].append(d)
    # refinement: at the roughness where every walk fell and the mean is largest
    from discwalker.analysis.mfpt import monte_carlo
    from discwalker.app.mfpt import _setup

    res["refinement"] = {}
    for c in (*CONTROLLERS, "passive"):
        pts = [d for d in res["mfpt"][c] if d["monte_carlo"]["capped"] == 0]
        if not pts:
            continue
        d0 = max(pts, key=lambda d: d["monte_carlo"]["mean"])
        levels = [d0]
        for n, k in (REFINE_PASSIVE if c == "passive" else REFINE)[1:]:
            log(f"refined mesh {c} std {d0['terrain_std'] * 1000:.3g} mm: {n} x {k} ...")
            levels.append(study(c, d0["terrain_std"], n, k))
        _, _, loop, chart, x0 = _setup(_walker(c))
        mc, _ = monte_carlo(loop, chart, x0, d0["terrain_std"], REFINE_TRIALS, CAP, 0)
        res["refinement"][c] = {
            "roughness": d0["roughness"],
            "levels": levels,
            "monte_carlo": mc.to_dict(),
            "residual": residual(mc.steps, RESIDUAL_AFTER, CAP),
        }
    res["passive_map"] = passive_map()
    res["wall_s"] = time.perf_counter() - t0
    res["workers"] = workers
    return res


# ---- the page -------------------------------------------------------------------
def _num(x, digits=3) -> str:
    if x is None:
        return "unbounded"
    return f"{x:.{digits}g}"


def _mm(x) -> str:
    return f"{abs(x) * 1000:.3g} mm"


def _lohi(mc) -> tuple[float, float]:
    """The 95% interval of a Monte Carlo result, an unbounded end as inf."""
    lo, hi = mc["ci95"]
    return (0.0 if lo is None else lo), (np.inf if hi is None else hi)


def _ci(mc) -> str:
    lo, hi = _lohi(mc)
    return f"[{max(lo, 0):.3g}, {'unbounded' if not np.isfinite(hi) else f'{hi:.3g}'}]"


def _mc_mean(mc) -> str:
    """The walks' MFPT (censored estimate; the plain mean without caps)."""
    if mc.get("mfpt") is None and mc["capped"]:
        return f"unbounded ({mc['capped']} capped)"
    s = f"{mc.get('mfpt', mc['mean']):.3g}"
    return f"{s} ({mc['capped']} capped)" if mc["capped"] else s


def _within(chain, mc) -> bool:
    lo, hi = _lohi(mc)
    if chain is None:
        return not np.isfinite(hi)
    return lo <= chain <= hi


def _axes(per_axis) -> str:
    """A mesh's vertex counts: ``5`` (per axis) or ``17x8x3``."""
    return "x".join(str(k) for k in per_axis) if isinstance(per_axis, list) else str(per_axis)


def _passive_levels(res: dict) -> str:
    from discwalker.app.mfpt import passive_per_axis

    s = res["settings"]
    return ", ".join(
        f"{n} ({'x'.join(str(k) for k in passive_per_axis(n))}) x {k}"
        for n, k in s["refine_passive"]
    )


def passive_converged(res: dict) -> bool:
    """The passive walker's chain from the orbit on the two finest meshes, both
    inside the interval of the refinement's walks (what the walks measure)."""
    f = res["refinement"].get("passive")
    if not f:
        return False
    lo, hi = _lohi(f["monte_carlo"])
    return all(
        d["mfpt_from_orbit"] is not None and lo <= d["mfpt_from_orbit"] <= hi
        for d in f["levels"][-2:]
    )


def values_from(res: dict) -> dict:
    """The template's values from the runs' json."""
    s = res["settings"]
    v = {
        "mesh": s["mesh"],
        "samples": s["samples"],
        "refine_levels": ", ".join(f"{n} x {k}" for n, k in s["refine"]),
        "refine_passive": _passive_levels(res),
        "passive_mesh": f"{s.get('passive_mesh', s['mesh'])}",
        "passive_per_axis": _axes(res["mfpt"]["passive"][0]["mesh"]["per_axis"]),
        "passive_figure": passive_figure_text(res),
        "refine_trials": s["refine_trials"],
        "trials": s["trials"],
        "cap": s["cap"],
        "limit_steps": s["limit_steps"],
        "limit_resolution": f"{s['limit_resolution'] * 1000:.3g} mm",
        "limit_resolution_m": f"{s['limit_resolution']:g}",
        "cells_paper": res["mfpt"]["paper"][0]["mesh_cells"],
        "cells_passive": res["mfpt"]["passive"][0]["mesh_cells"],
        "sims_paper": res["mfpt"]["paper"][0]["mesh"]["simulations"],
        "sims_passive": res["mfpt"]["passive"][0]["mesh"]["simulations"],
        "leg_disc": f"{res['legs']['paper']:g} m",
        "leg_passive": f"{res['legs']['passive']:g} m",
        "wall_min": f"{res['wall_s'] / 60:.0f}",
        "wall_workers": res.get("workers", 2),
    }
    sd = res["step_down"]
    v["sd_height"] = _mm(sd["height"])
    v["sd_status"] = sd["status"]
    v["sd_mu"] = f"{sd['friction']:g}"
    v["sd_friction"] = ", ".join(f"{x:.3f}" for x in sd["required_friction"])
    v["sd_max_friction"] = f"{sd['max_required_friction']:.3f}"
    v["sd_error"] = f"{sd['final_error']:.1e}"
    rows = []
    for c, d in res["limits"].items():
        cells = [c]
        for k in ("up", "down"):
            x = d[k]
            fail = "-" if x["failing"] is None else f"{_mm(x['failing'])} ({x['reason']})"
            cells += [_mm(x["height"]), fail]
        rec = d["down"]["recovery_steps"]
        cells.append("not within the walk" if rec is None else f"{rec} steps")
        rows.append("| " + " | ".join(cells) + " |")
    v["limits_table"] = "\n".join(rows)
    rows = []
    for c, pts in res["mfpt"].items():
        for d in pts:
            mc = d["monte_carlo"]
            rows.append(
                f"| {c} | {d['roughness'] * 100:.3g}% ({_mm(d['terrain_std'])}) | "
                f"{_num(d['mfpt_steps'])} | {d['lambda2']:.5f} | {_num(d['mfpt_from_orbit'])} | "
                f"{_mc_mean(mc)} | {_ci(mc)} |"
            )
    v["mfpt_table"] = "\n".join(rows)
    rows = []
    for c, f in res["refinement"].items():
        mc, big = f["levels"][0]["monte_carlo"], f["monte_carlo"]
        std = f"{f['roughness'] * 100:.3g}%"
        for k, d in enumerate(f["levels"]):
            m = d["mesh"]
            rows.append(
                f"| {c if k == 0 else ''} | {std if k == 0 else ''} | "
                f"{_axes(m['per_axis'])} x {m['samples_per_cell']} ({d['mesh_cells']}, "
                f"{m['simulations']}) | {_num(d['mfpt_steps'])} | {_num(d['mfpt_from_orbit'])} | "
                f"{_num(d['mfpt_box_exit_fails'])} | {d['box_exit']:.1e} | "
                + (f"{_mc_mean(mc)} {_ci(mc)} | {_mc_mean(big)} {_ci(big)} |" if k == 0 else " | |")
            )
        fine = f["levels"][-2:]
        yes = lambda key, x, fine=fine: "yes" if all(_within(d[key], x) for d in fine) else "no"  # noqa: E731
        rows.append(
            f"| | | two finest within the interval of {mc['trials']} / {big['trials']} walks | "
            f"**{yes('mfpt_steps', mc)}** / **{yes('mfpt_steps', big)}** | "
            f"**{yes('mfpt_from_orbit', mc)}** / **{yes('mfpt_from_orbit', big)}** | | | | |"
        )
    v["refine_table"] = "\n".join(rows)
    v["refine_text"] = refine_text(res)
    v["conclusion"] = conclusion(res)
    return v


def refine_text(res: dict) -> str:
    """What the refinement table shows, walker by walker: sentences."""
    out = []
    for c, f in res["refinement"].items():
        if c == "passive":  # its own sentences: _passive_text
            continue
        vals = [d["mfpt_steps"] for d in f["levels"]]
        big = f["monte_carlo"]
        lo, hi = _lohi(big)
        shown = ", ".join(_num(x) for x in vals)
        if any(x is None for x in vals):
            out.append(f"{c}: the chain gives {shown} steps on the meshes above.")
            continue
        orbit = [d["mfpt_from_orbit"] for d in f["levels"]]
        spread = (max(vals[-2:]) - min(vals[-2:])) / max(big["mean"], 1e-12)
        inside = all(lo <= x <= hi for x in vals[-2:])
        inside_o = all(x is not None and lo <= x <= hi for x in orbit[-2:])
        out.append(
            f"**{c}**: the chain's MFPT {shown} steps from coarse to fine (from the orbit "
            f"{', '.join(_num(x) for x in orbit)}); the two finest differ by "
            f"{100 * spread:.0f}% of the {big['trials']}-walk mean {big['mean']:.3g} "
            f"[{lo:.3g}, {hi:.3g}]; they {'both lie' if inside else 'do not both lie'} in its "
            f"interval, and from the orbit {'both do' if inside_o else 'they do not both'}."
        )
        ex = f["levels"][-1]
        if ex["box_exit"] > 0.05:
            out.append(
                f"Its box is no bound, though: {100 * ex['box_exit']:.0f}% of its landings per "
                "step leave the box on the finest mesh (the walks' states wander in the paper's "
                "chart, which is not what this law regulates), and counted as falls they give "
                f"{_num(ex['mfpt_box_exit_fails'])} steps; the agreement rests on projecting "
                "them back onto the box."
            )
    f = res["refinement"].get("passive")
    if f:
        out.append(_passive_text(res))
    return " ".join(out)


def _passive_text(res: dict) -> str:
    """The passive walker's refinement: converged or not, and why, from the numbers."""
    f = res["refinement"]["passive"]
    lv = f["levels"]
    big = f["monte_carlo"]
    lo, hi = _lohi(big)
    orbit = [d["mfpt_from_orbit"] for d in lv]
    rate = [d["mfpt_steps"] for d in lv]
    m = lv[-1]["mesh"]
    mesh = (
        "Its mesh lies on the singular axes of its flat-ground return map "
        "(`analysis.mfpt.singular_axes`), most stretched first, with each axis's vertices at "
        "evenly spaced quantiles of the walks' states along it (`app.mfpt.passive_nodes`; "
        f"{m.get('walks', '?')} walks place it), so the cells are small where the chain's "
        "mass is and along the direction that stretches their error.  "
    )
    if passive_converged(res):
        gap = abs(orbit[-1] - orbit[-2]) / max(big["mean"], 1e-12)
        pairs = zip(rate, orbit, strict=True)
        lower = all(r is not None and o is not None and r < o for r, o in pairs)
        return (
            "**passive** (see its rows): from the orbit its chain gives "
            f"{', '.join(_num(x) for x in orbit)} steps from coarse to fine, the two finest "
            f"{100 * gap:.0f}% of the walks' mean apart and both in the {big['trials']}-walk "
            f"interval [{lo:.3g}, {hi:.3g}].  "
            + _trend(orbit)
            + mesh
            + (
                "Its MFPT once the start is forgotten ("
                + ", ".join(_num(x) for x in rate)
                + ") is lower than from the orbit: the orbit's point is safer than the "
                "chain's quasi-stationary law of states.  "
                if lower
                else ""
            )
            + _residual_text(f)
            + _passive_why(res, converged=True)
        )
    vals = [x or np.inf for x in rate]
    falling = all(b < a for a, b in zip(vals[:-1], vals[1:], strict=True))
    return (
        "The passive walker's chain is not converged at the meshes runnable here: from the "
        f"orbit it gives {', '.join(_num(x) for x in orbit)} steps from coarse to fine "
        f"({_axes(m['per_axis'])} vertices and {m['samples_per_cell']} heights are already "
        f"{lv[-1]['mesh_cells']} states and {m['simulations']} one-step simulations), its MFPT "
        + ("falls" if falling else "does not settle")
        + f" as the mesh is refined, and the two finest do not both lie in the walks' interval "
        f"[{lo:.3g}, {hi:.3g}] (box exits are no cause: see their column).  "
        + mesh
        + _passive_why(res, converged=False)
    )


def _trend(vals) -> str:
    """Whether chain values still move with the mesh: a sentence (or none)."""
    a, b, c = vals[-3:]
    if all(x is not None for x in (a, b, c)) and (a - b) * (b - c) > 0:
        way = "fall" if c < b else "rise"
        return (
            f"They still {way} as the mesh is refined (by {abs(a - b):.2g}, then "
            f"{abs(b - c):.2g} steps), so this is agreement within the walks' interval, not "
            "a settled value.  "
        )
    return ""


def _residual_text(f: dict) -> str:
    """The walks' remaining steps after ``RESIDUAL_AFTER`` against the chain's MFPT
    (``1 / (1 - lambda_2)``, the start forgotten) on the two finest meshes: a sentence."""
    r = f.get("residual")
    if not r or r["mean"] is None:
        return ""
    lo, hi = _lohi(r)
    fine = [d["mfpt_steps"] for d in f["levels"][-2:]]
    inside = all(x is not None and lo <= x <= hi for x in fine)
    return (
        f"A check of that rate from the walks alone: the {r['walks']} walks that walked more "
        f"than {r['after']} steps walked {r['mean']:.3g} [{lo:.3g}, {hi:.3g}] more on average, "
        f"and the chain's MFPT on the two finest meshes ({', '.join(_num(x) for x in fine)}) "
        + ("lies" if inside else "does not lie")
        + " in that interval.  "
    )


def _passive_why(res: dict, converged: bool) -> str:
    """Why the passive walker's chain needs its own mesh, and that both
    estimates apply the same checks: sentences."""
    lv = res["refinement"]["passive"]["levels"]
    pm = res.get("passive_map")
    out = []
    if pm:
        mods = sorted({f"{np.hypot(*e):.2g}" for e in pm["eigenvalues"]}, reverse=True)
        sv = pm["singular_values"]
        out.append(
            "Why it needs this: its flat-ground return map at the orbit "
            f"(`analysis.mfpt.return_map_jacobian`, chart `({', '.join(pm['chart'])})`) "
            f"contracts (eigenvalues of modulus {', '.join(mods)}) but is strongly "
            f"non-normal: its singular values are {', '.join(f'{v:.2g}' for v in sv)}, so "
            f"a landing's interpolation error along the first axis is stretched "
            f"{sv[0]:.0f}-fold in one step (numerical diffusion), while along the last it "
            "is erased; evenly spaced vertices on the walks' principal axes, the controlled "
            "walkers' mesh, mix these directions.  "
        )
    if not converged:
        out.append(
            ", ".join(f"{100 * d['mesh']['failing_states']:.0f}%" for d in lv)
            + " of its states (coarse to fine) fall within one step with probability 1/2 or "
            "more (for the controlled walkers on their finest meshes: "
            + ", ".join(
                f"{100 * g['levels'][-1]['mesh']['failing_states']:.0f}% for {k}"
                for k, g in res["refinement"].items()
                if k != "passive"
            )
            + ").  A finer mesh along the first two axes is the open fix.  "
        )
    out.append(
        "Both estimates apply the same failure checks: "
        "from every pre-impact state of 12 seeded walks the one-step simulation fails "
        "exactly where the walk fails and else lands on the walk's next state to 1e-8 "
        "(`tests/test_mfpt_walks.py`); a walk that fails at an impact (the passive "
        "walker's scuffing steps, the legs nearly together, where the impulse leaves "
        "the friction cone) records that impact as its last step, and is counted as "
        "falling on the step that impact closes."
    )
    return "".join(out)


def passive_figure_text(res: dict) -> str:
    """The figure's caption on the passive walker: sentences."""
    m = res["mfpt"]["passive"][0]["mesh"]
    if passive_converged(res):
        return (
            "The passive walker is drawn from its walks only: its chain values in the table "
            f"are on its table mesh ({_axes(m['per_axis'])} vertices of its own mesh), which "
            "the refinement table below shows too coarse for it."
        )
    return (
        "The passive walker is drawn from its walks only: its chain lives in a "
        f"{len(m['chart']) - 1}-dimensional chart (plus `dh`), and at the meshes runnable "
        "here it is not converged (the refinement table below), so its chain values in the "
        "table are not estimates of its MFPT."
    )


def conclusion(res: dict) -> str:
    """Paper vs HZD (and the others), from the Monte Carlo means: sentences."""
    out = []
    ratios = []
    for dp, dh in zip(res["mfpt"]["paper"], res["mfpt"]["hzd"], strict=True):
        a, b = dp["monte_carlo"], dh["monte_carlo"]
        ratios.append((dp["roughness"], a["mean"] / max(b["mean"], 1e-12), a["capped"] > 0))
    longer = all(r > 1 for _, r, _ in ratios)
    lo = min(r for _, r, _ in ratios)
    hi = max(r for _, r, _ in ratios)
    capped = any(c for _, _, c in ratios)
    out.append(
        f"**{'Yes' if longer else 'Not everywhere'}:** on every roughness measured "
        if longer
        else "**Not everywhere:** "
    )
    out[-1] += (
        f"the paper's controller walks {lo:.3g} to {hi:.3g} times as many steps as HZD on "
        "the paper's gait (Monte Carlo means"
        + (", a lower bound where the paper's walks reached the cap" if capped else "")
        + "):"
    )
    out.append(" " + "; ".join(f"{r * 100:.3g}% of the leg: {x:.3g}x" for r, x, _ in ratios) + ".")
    tr = [
        (dp["roughness"], dp["monte_carlo"]["mean"] / d["monte_carlo"]["mean"])
        for dp, d in zip(res["mfpt"]["paper"], res["mfpt"]["time"], strict=True)
        if d["monte_carlo"]["capped"] < d["monte_carlo"]["trials"]
    ]
    both = len(res["mfpt"]["time"]) - len(tr)
    out.append(
        " Against the time-indexed baseline (where not all of its walks reached the cap): "
        + "; ".join(f"{r * 100:.3g}%: {x:.3g}x" for r, x in tr)
        + (
            f"; at the {both} smoothest roughness(es) both walk to the cap and the walks "
            "cannot tell them apart."
            if both
            else "."
        )
    )
    return "".join(out)


def figure(res: dict, path: Path) -> Path:
    """MFPT against roughness (log-log): per walker the chain (line) and the
    Monte Carlo mean with its 95% interval (error bars; a triangle: capped)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"paper": "C0", "hzd": "C3", "time": "C2", "passive": "0.4"}
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    cap = res["settings"]["cap"]
    finite = [d["mfpt_steps"] for p in res["mfpt"].values() for d in p if d["mfpt_steps"]]
    top = float(f"{3 * max([cap, *finite]):.1g}")  # "unbounded" above every finite value
    for c, pts in res["mfpt"].items():
        x = np.array([d["roughness"] * 100 for d in pts])
        ch = np.array([top if d["mfpt_steps"] is None else d["mfpt_steps"] for d in pts])
        if c == "passive":  # its 4-D chain is not converged at these meshes (the page's table)
            ax.plot([], [], "o", mfc="none", color=colors[c], label="passive compass gait: walks")
        else:
            ax.plot(x, ch, "-", color=colors[c], label=f"{c} controller: chain")
            unb = np.array([d["mfpt_steps"] is None for d in pts])
            if unb.any():
                ax.plot(x[unb], ch[unb], "^", color=colors[c], ms=8)
        # the censored MFPT estimate (the plain mean without caps); no fall: its lower end
        mean = np.array(
            [
                d["monte_carlo"].get("mfpt")
                or max(d["monte_carlo"]["mean"], _lohi(d["monte_carlo"])[0])
                for d in pts
            ]
        )
        lo = np.array([max(_lohi(d["monte_carlo"])[0], 0.5) for d in pts])
        hi = np.array([min(_lohi(d["monte_carlo"])[1], 1e9) for d in pts])
        capped = np.array([d["monte_carlo"]["capped"] > 0 for d in pts])
        ax.errorbar(
            x * 1.02,
            np.maximum(mean, 0.5),
            yerr=[
                np.maximum(np.maximum(mean, 0.5) - lo, 0.0),
                np.maximum(hi - np.maximum(mean, 0.5), 0.0),
            ],
            fmt="o",
            mfc="none",
            color=colors[c],
            capsize=3,
        )
        if capped.any():
            ax.plot(x[capped] * 1.02, mean[capped], "v", color=colors[c], mfc="none", ms=8)
    ax.axhline(cap, color="0.7", lw=0.8, ls=":")
    ax.plot([], [], "^", color="k", label=f"chain unbounded (drawn at {top:g})")
    ax.plot([], [], "v", color="k", mfc="none", label=f"walks capped at {cap}: lower bound")
    ax.set_xscale("log")
    ax.set_yscale("log")
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks([r * 100 for r in res["settings"]["roughness"]])
    ax.set_xlabel("foothold-height std [% of the leg length]")
    ax.set_ylabel("MFPT [steps]")
    s = res["settings"]
    ax.set_title(
        f"chain: {s['mesh']} vertices per axis, {s['samples']} height nodes; "
        f"circles: Monte Carlo ({s['trials']} walks, 95%)",
        fontsize=8,
    )
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(True, which="both", alpha=0.2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def render(res: dict) -> str:
    """docs/terrain.md from the runs' json."""
    vals = values_from(res)
    return fill(TEMPLATE.read_text(), vals, "docs/terrain.md", required=vals)


def main(argv=None) -> None:
    args = sys.argv[1:] if argv is None else list(argv)
    if args == ["--monte-carlo"]:  # rerun only the Monte Carlo walks (recompute_monte_carlo)
        res = recompute_monte_carlo(json.loads(RESULTS.read_text()))
        RESULTS.write_text(json.dumps(res, indent=1) + "\n")
        PAGE.write_text(render(res))
        print(f"wrote {RESULTS}, {PAGE}, {figure(res, FIGURE)}", file=sys.stderr)
        return
    run_generator(
        argv,
        description=__doc__.split("\n")[0],
        results=RESULTS,
        page=PAGE,
        compute=compute,
        render=render,
        figures=lambda res: [figure(res, FIGURE)],
    )


if __name__ == "__main__":
    main()
