"""The estimator study: what each state estimator lets each controller walk
with, on real sensors, on both engines (docs/realism.md, "Sensors and
estimators").

For each estimator (:data:`ESTIMATORS`), controller (:data:`CONTROLLERS`) and
start (the nominal orbit, the paper's rest start) it walks ``steps`` steps of
``compass_disc`` at 1 kHz with the robot file's sensors (the ordinary parts:
12-bit magnetic encoders on the motor side, a BMI088-class gyro and
accelerometer, foot switches at 5 N; ``description/presets/compass_disc.toml``)
and finds, one sensor at a time with the others at those figures:

* the largest gyro noise density, gyro bias and accelerometer noise density
  (:data:`SWEEPS`) and the coarsest encoder at which every seed walks;
* the largest noise of a fused tilt output that walks with the encoders and
  no gyro or accelerometer (the ``imu`` of ``--noise``: the tilt estimate of
  an attitude chip), for the estimators that can use one.

Each level: ``seeds`` seeds (a level counts when every seed walks; the share
is recorded); a sweep stops at its first failing level.  A combination whose
controller does not walk with the exact state at 1 kHz is recorded as such
and not swept.  The walks of one combination run in order (a sweep stops
early); the combinations run on a local Dask cluster of ``workers``
processes (:func:`discwalker.app.sweeps._client`).  The wall time is stored.

``python -m discwalker.app.estimation --engine rigid|mujoco [--workers N]``
writes docs/estimation.json (``{engine: study}``); ``--rerun SWEEP
--estimators ekf`` runs only that sweep of those estimators again in the
stored study (:func:`rerun`: for a change that can move nothing else; the
page says so); ``python
docs/make_engine_docs.py`` then appends the tables to docs/realism.md
(:func:`markdown`; tests/test_docs.py checks the page against the json).
"""

from __future__ import annotations

import time

import numpy as np

ESTIMATORS = ("ekf", "complementary", "difference")
CONTROLLERS = ("paper", "hzd", "time")
STARTS = {"orbit": {"from_orbit": True}, "rest": {"from_rest": "-10,-20"}}
RATE = 1000.0
#: sweep -> (the sensor field, its unit, levels from the ordinary part's figure up)
SWEEPS = {
    "gyro_noise": ("gyro.noise_density", "rad/s/sqrt(Hz)", (2.44e-4, 1e-3, 4e-3, 1.6e-2)),
    "gyro_bias": ("gyro.bias", "rad/s", (1.7e-3, 1e-2, 3e-2, 0.1, 0.3)),
    "acc_noise": ("accelerometer.noise_density", "m/s^2/sqrt(Hz)", (1.72e-3, 7e-3, 2.8e-2, 0.11)),
    "encoders": ("encoders.counts", "counts/rev (motor side)", (4096, 1024, 256, 64)),
    "tilt": ("tilt.noise", "rad (tilt output, no gyro or accelerometer)", (1e-3, 3e-3, 1e-2, 3e-2)),
}
#: the suite of the tilt sweep: the encoders, the switches and a tilt output
TILT_SUITE = "robot,gyro=none,accelerometer=none"


def _walk(values: dict, steps: int) -> dict:
    """One walk: whether it completes ``steps`` steps, why not, and the
    estimator's RMS error per coordinate."""
    from ..errors import InputError
    from .experiment import Experiment
    from .scenario import build_scenario

    try:
        tr = build_scenario(Experiment.from_values(values)).simulate(steps=steps, record=False)
    except InputError as err:
        return {"walks": False, "reason": f"refused: {err}", "steps": 0}
    ok = tr.status.ok and tr.n_steps == steps
    est = tr.estimation_summary()
    return {
        "walks": ok,
        "steps": tr.n_steps,
        "reason": None if ok else f"{tr.status.reason} in step {tr.status.step}",
        "rms": None if est is None else est["rms"],
    }


def combination(estimator: str, controller: str, start: str, engine: str, steps: int, seeds: int):
    """The sweeps of one (estimator, controller, start) on ``engine`` (module
    docstring) as a dict."""
    base = {
        "controller": controller,
        **STARTS[start],
        "engine": engine,
        "control_rate": RATE,
    }
    out: dict = {"estimator": estimator, "controller": controller, "start": start}
    exact = _walk(base, steps)
    out["exact_state"] = exact
    if not exact["walks"]:
        return out
    runs = {"estimator": estimator, **base}
    ordinary = [_walk({**runs, "sensors": f"robot,seed={s}"}, steps) for s in range(seeds)]
    out["ordinary"] = {
        "share": sum(r["walks"] for r in ordinary) / seeds,
        "rms": ordinary[0]["rms"],
        "reason": next((r["reason"] for r in ordinary if not r["walks"]), None),
    }
    for name in SWEEPS:
        if name == "tilt" and estimator == "complementary":
            continue  # it needs a gyro
        out[name], rms_at = sweep(name, runs, steps, seeds)
        if rms_at:
            out.setdefault("rms_at", {}).update(rms_at)
    return out


def sweep(name: str, runs: dict, steps: int, seeds: int):
    """One sweep of :data:`SWEEPS` for the experiment values ``runs``: (its
    record, the RMS errors of seed 0 at each level where every seed walks)."""
    fld, _, levels = SWEEPS[name]
    prefix = TILT_SUITE if name == "tilt" else "robot"
    shares: dict = {}
    rms_at: dict = {}
    best = None
    fail = None
    for lev in levels:
        res = [
            _walk({**runs, "sensors": f"{prefix},{fld}={lev:g},seed={s}"}, steps)
            for s in range(seeds)
        ]
        n_ok = sum(r["walks"] for r in res)
        shares[f"{lev:g}"] = n_ok / seeds
        if n_ok == seeds:
            best = lev
            rms_at[f"{name}={lev:g}"] = res[0]["rms"]
        else:
            fail = {"level": lev, "reason": next(r["reason"] for r in res if not r["walks"])}
            break
    return {"largest": best, "shares": shares, "failure": fail}, rms_at


def _rerun_one(r: dict, name: str, engine: str, steps: int, seeds: int) -> dict:
    runs = {
        "estimator": r["estimator"],
        "controller": r["controller"],
        **STARTS[r["start"]],
        "engine": engine,
        "control_rate": RATE,
    }
    rec, rms_at = sweep(name, runs, steps, seeds)
    out = {**r, name: rec}
    kept = {k: v for k, v in r.get("rms_at", {}).items() if not k.startswith(f"{name}=")}
    if kept or rms_at:
        out["rms_at"] = {**kept, **rms_at}
    return out


def rerun(st: dict, name: str, estimators, workers: int = 1, log=print) -> dict:
    """The stored study ``st`` of one engine with the sweep ``name`` of the
    ``estimators``' combinations run again (the rest kept: a change that can
    only move that sweep, e.g. an EKF setting that acts without a gyro on the
    tilt sweep), the rerun noted in ``st["reruns"]``."""
    if name not in SWEEPS:
        raise ValueError(f"sweep {name!r}: allowed: {', '.join(SWEEPS)}")
    t0 = time.time()
    todo = [
        i
        for i, r in enumerate(st["results"])
        if r["estimator"] in estimators and r["exact_state"]["walks"] and name in r
    ]
    args = [(st["results"][i], name, st["engine"], st["steps"], st["seeds"]) for i in todo]
    if workers > 1:
        from .sweeps import _client

        client, cluster = _client(workers, None)
        try:
            futs = [client.submit(_rerun_one, *a, pure=False) for a in args]
            fresh = [f.result() for f in futs]
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        fresh = []
        for a in args:
            fresh.append(_rerun_one(*a))
            log(f"{a[0]['estimator']}, {a[0]['controller']}, {a[0]['start']}: {fresh[-1][name]}")
    results = list(st["results"])
    for i, r in zip(todo, fresh, strict=True):
        results[i] = r
    note = {
        "sweep": name,
        "estimators": list(estimators),
        "combinations": len(todo),
        "workers": workers,
        "wall_s": round(time.time() - t0, 1),
    }
    return {**st, "results": results, "reruns": [*st.get("reruns", []), note]}


def study(engine: str = "rigid", steps: int = 100, seeds: int = 3, workers: int = 1, log=print):
    """The whole study on ``engine`` (module docstring) as a JSON-ready dict."""
    t0 = time.time()
    combos = [(e, c, s) for e in ESTIMATORS for c in CONTROLLERS for s in STARTS]
    if workers > 1:
        from .sweeps import _client

        client, cluster = _client(workers, None)
        try:
            futs = [
                client.submit(combination, *k, engine, steps, seeds, pure=False) for k in combos
            ]
            results = [f.result() for f in futs]
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        results = []
        for k in combos:
            results.append(combination(*k, engine, steps, seeds))
            log(f"{k}: {results[-1]}")
    return {
        "engine": engine,
        "steps": steps,
        "seeds": seeds,
        "rate": RATE,
        "workers": workers,
        "wall_s": round(time.time() - t0, 1),
        "sweeps": {
            k: {"field": f, "unit": u, "levels": list(v)} for k, (f, u, v) in SWEEPS.items()
        },
        "results": results,
    }


ENGINE_NAMES = {"rigid": "rigid model", "mujoco": "MuJoCo"}


def _cell(r: dict, name: str) -> str:
    d = r.get(name)
    if d is None:
        return "-"
    if d["largest"] is None:
        return "none"
    if d["failure"] is None:
        return f">= {d['largest']:g}"
    return f"{d['largest']:g}"


def _rms(r: dict) -> str:
    o = r.get("ordinary")
    if o is None:
        return "-"
    rms = o["rms"]
    walks = "walks" if o["share"] == 1 else f"{o['share']:.2g} walk"
    if not rms:
        return walks
    return f"{walks}; {rms[2]:.1e} / {rms[5]:.1e}"


def _table(st: dict) -> list[str]:
    sw = st["sweeps"]
    head = (
        "| estimator, controller, start | ordinary parts: walks; q_N / dq_N RMS [rad, rad/s] "
        f"| gyro noise [{sw['gyro_noise']['unit']}] | gyro bias [{sw['gyro_bias']['unit']}] "
        f"| accelerometer noise [{sw['acc_noise']['unit']}] | coarsest encoder "
        f"[{sw['encoders']['unit']}] | tilt output [{sw['tilt']['unit']}] |"
    )
    lines = [head, "|---|---|---|---|---|---|---|"]
    for r in st["results"]:
        key = f"{r['estimator']}, {r['controller']}, from {r['start']}"
        if not r["exact_state"]["walks"]:
            lines.append(
                f"| {key} | falls with the exact state ({r['exact_state']['reason']}) "
                "| - | - | - | - | - |"
            )
            continue
        lines.append(
            f"| {key} | {_rms(r)} | {_cell(r, 'gyro_noise')} | {_cell(r, 'gyro_bias')} "
            f"| {_cell(r, 'acc_noise')} | {_cell(r, 'encoders')} | {_cell(r, 'tilt')} |"
        )
    return lines


def _failures(st: dict) -> list[str]:
    out = []
    for r in st["results"]:
        if not r["exact_state"]["walks"]:
            continue
        parts = []
        for name in SWEEPS:
            d = r.get(name)
            if d is None:
                continue
            shares = ", ".join(f"{k}: {v:.2g}" for k, v in d["shares"].items())
            why = f" (first failure: {d['failure']['reason']})" if d["failure"] else ""
            parts.append(f"{name} {shares}{why}")
        key = f"{r['estimator']}, {r['controller']}, from {r['start']}"
        out.append(f"* {key}: " + "; ".join(parts))
    return out


def answer(studies: dict) -> str:
    """The paragraph on the issue's goal, every number from ``studies``."""
    parts = []
    for eng, st in studies.items():
        res = {(r["estimator"], r["controller"], r["start"]): r for r in st["results"]}
        bits = []
        for start in STARTS:
            r = res.get(("ekf", "paper", start))
            if r is None or not r["exact_state"]["walks"]:
                continue
            o = r.get("ordinary", {})
            ok = o.get("share") == 1
            rms = o.get("rms") or [float("nan")] * 6
            tilt = r.get("tilt", {})
            t_best = tilt.get("largest")
            t_ok = t_best is not None and t_best >= 1e-2
            at_least = "at least " if t_ok and tilt.get("failure") is None else ""
            d = res.get(("difference", "paper", start), {}).get("tilt", {})
            d_best = d.get("largest")
            diff = (
                f"; the filtered difference on the same sensors: {d_best:g} rad"
                if d_best is not None
                else "; the filtered difference on the same sensors falls at every level "
                f"tried (from {st['sweeps']['tilt']['levels'][0]:g} rad)"
            )
            bits.append(
                f"from the {start} the paper's controller with the EKF "
                + (
                    f"walks with the ordinary parts (tilt RMS {rms[2]:.1e} rad)"
                    if ok
                    else f"does not walk with the ordinary parts ({o.get('reason')})"
                )
                + ", and "
                + (
                    f"walks with a tilt output of {at_least}{t_best:g} rad noise (encoders, "
                    "no gyro or accelerometer)"
                    if t_ok
                    else "does not walk with a tilt output of 1e-2 rad noise"
                    + (f" (largest: {t_best:g} rad)" if t_best is not None else "")
                )
                + diff
            )
        parts.append(f"**{ENGINE_NAMES[eng]}**: " + "; ".join(bits) + ".")
    return " ".join(parts)


def markdown(studies: dict) -> str:
    """The section of docs/realism.md from ``{engine: study(...)}``."""
    lines = ["## Sensors and estimators", ""]
    lines += [
        "Generated by `python -m discwalker.app.estimation --engine ENGINE` (compass_disc at "
        "1 kHz with the sensors of its robot file, the ordinary parts: 12-bit magnetic "
        "encoders on the motor side, a BMI088-class gyro and accelerometer, foot switches at "
        "5 N; docs/estimation.md).  One sensor at a time is degraded from that figure, the "
        "others kept; a level counts when every seed walks; a sweep stops at its first "
        "failing level ('>=': every level tried walked; 'none': the ordinary figure already "
        "fails).  'tilt output': the encoders, the switches and a fused tilt output of that "
        "noise, no gyro or accelerometer (the complementary filter needs a gyro).",
        "",
    ]
    for eng, st in studies.items():
        lines += [
            f"### {ENGINE_NAMES[eng]}",
            "",
            f"{st['steps']} steps, {st['seeds']} seeds per level; {len(st['results'])} "
            f"combinations on {st['workers']} worker processes in {st['wall_s']:.0f} s"
            + "".join(
                f"; the {n['sweep']} sweep of {', '.join(n['estimators'])} "
                f"({n['combinations']} combinations) run again on {n['workers']} worker "
                f"process{'es' if n['workers'] != 1 else ''} in {n['wall_s']:.0f} s"
                for n in st.get("reruns", [])
            )
            + ".",
            "",
            *_table(st),
            "",
            "Share of seeds that walk, per level:",
            "",
            *_failures(st),
            "",
        ]
    lines += [f"**The goal.**  {answer(studies)}", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    """The generator (module docstring)."""
    import argparse
    import json
    from pathlib import Path

    ap = argparse.ArgumentParser(prog="python -m discwalker.app.estimation")
    ap.add_argument("--engine", choices=("rigid", "mujoco"), default="rigid")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--docs", default="docs", help="directory of estimation.json")
    ap.add_argument(
        "--rerun",
        metavar="SWEEP",
        choices=tuple(SWEEPS),
        help="run only this sweep again in the stored study (the rest kept; with --estimators)",
    )
    ap.add_argument(
        "--estimators",
        default=",".join(ESTIMATORS),
        help="with --rerun: the estimators whose sweep runs again (comma-separated)",
    )
    a = ap.parse_args(argv)
    pj = Path(a.docs) / "estimation.json"
    studies = json.loads(pj.read_text()) if pj.exists() else {}
    if a.rerun is not None:
        ests = [e for e in a.estimators.split(",") if e]
        bad = [e for e in ests if e not in ESTIMATORS]
        if bad or a.engine not in studies:
            ap.error(
                f"--estimators {a.estimators!r}: allowed: {', '.join(ESTIMATORS)}"
                if bad
                else f"--rerun: no stored {a.engine} study in {pj}"
            )
        studies[a.engine] = rerun(studies[a.engine], a.rerun, ests, a.workers)
    else:
        studies[a.engine] = study(a.engine, a.steps, a.seeds, a.workers)
    studies = {k: studies[k] for k in ("rigid", "mujoco") if k in studies}
    pj.write_text(json.dumps(studies, indent=1, default=_default) + "\n")
    print(f"wrote {pj}; now run `python docs/make_engine_docs.py` (writes docs/realism.md)")
    return 0


def _default(o):
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o))


if __name__ == "__main__":
    raise SystemExit(main())
