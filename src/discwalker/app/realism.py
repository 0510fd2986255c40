"""The realism study: what of the paper's claim survives sampled control,
sensors, latency and motors (rigid engine).

For each controller (paper, paper + disc regulation, HZD, time-indexed) and
each start (the paper's rest start, the nominal orbit) it finds, by walking
``steps`` steps on ``compass_disc``:

* the lowest control rate (of :data:`RATES`) at which the walk still
  completes, with exact sensors;
* the largest IMU noise (:data:`IMU_LEVELS`), the coarsest encoder
  (:data:`ENCODER_LEVELS`) and the longest latency (:data:`DELAYS`) at
  1 kHz at which every seed walks (each level: ``seeds`` seeds; the share
  that walk is recorded per level);
* the peak and mean disc speed with and without the motor model.

:func:`realism` returns a plain dict (``--json``-ready) and
:func:`write_markdown` writes docs/realism.md from it.
"""

from __future__ import annotations

import numpy as np

from .experiment import Experiment

RATES = (2000.0, 1000.0, 500.0, 250.0, 100.0, 50.0, 25.0)
IMU_LEVELS = (1e-5, 3e-5, 1e-4, 3e-4, 1e-3)
ENCODER_LEVELS = (65536, 16384, 4096, 1024, 256)
DELAYS = (0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2)
BASE_RATE = 1000.0

CONTROLLERS = {
    "paper": {"controller": "paper"},
    "paper + disc regulation": {"controller": "paper", "regulate_disc": True},
    "hzd": {"controller": "hzd"},
    "time": {"controller": "time"},
}
STARTS = {"rest": {"from_rest": "-10,-20"}, "orbit": {"from_orbit": True}}


def _walks(values: dict, steps: int):
    from ..errors import InputError

    e = Experiment.from_values(values)
    m = e.model()
    g = e.gait(m)
    c = e.controller(m, g)
    try:
        loop = e.closed_loop(m, c)
    except InputError:
        return False, None
    tr = loop.simulate(e.initial_state(m, g), steps=steps, record=False)
    return tr.n_steps == steps and tr.status.ok, tr


def realism(steps: int = 100, seeds: int = 3, log=lambda *a: None) -> dict:
    """The study (module docstring) as a dict."""
    out: dict = {"steps": steps, "seeds": seeds, "base_rate": BASE_RATE, "results": {}}
    for cname, cvals in CONTROLLERS.items():
        for sname, svals in STARTS.items():
            base = {**cvals, **svals}
            key = f"{cname}, from {sname}"
            r: dict = {}
            r["continuous_walks"] = _walks(base, steps)[0]
            lowest = None
            for rate in RATES:
                if _walks({**base, "control_rate": rate}, steps)[0]:
                    lowest = rate
                else:
                    break
            r["lowest_rate"] = lowest

            def sweep(levels, make):
                shares = {}
                best = None
                for lev in levels:
                    n_ok = sum(_walks(make(lev, s), steps)[0] for s in range(seeds))
                    shares[str(lev)] = n_ok / seeds
                    if n_ok == seeds:
                        best = lev
                    else:
                        break
                return best, shares

            r["largest_imu_noise"], r["imu_share"] = sweep(
                IMU_LEVELS,
                lambda lev, s, base=base: {
                    **base,
                    "control_rate": BASE_RATE,
                    "noise": f"imu={lev},seed={s}",
                },
            )
            r["coarsest_encoder"], r["encoder_share"] = sweep(
                ENCODER_LEVELS,
                lambda lev, s, base=base: {
                    **base,
                    "control_rate": BASE_RATE,
                    "noise": f"encoders={lev},seed={s}",
                },
            )
            r["longest_delay"], r["delay_share"] = sweep(
                DELAYS, lambda lev, s, base=base: {**base, "control_rate": BASE_RATE, "delay": lev}
            )
            for motors in (False, True):
                ok, tr = _walks({**base, "motors": motors}, steps)
                tag = "with_motors" if motors else "without_motors"
                if tr is not None and tr.n_steps:
                    r[tag] = {
                        "walks": ok,
                        "steps": tr.n_steps,
                        "status": tr.status.reason,
                        "peak_disc_speed": float(max(s.max_disc_speed for s in tr.steps)),
                        "mean_disc_speed_last": float(tr.steps[-1].mean_disc_speed),
                        "mean_abs_disc_speed": float(
                            np.mean([abs(s.mean_disc_speed) for s in tr.steps])
                        ),
                    }
                else:
                    r[tag] = {
                        "walks": ok,
                        "steps": 0,
                        "status": None if tr is None else tr.status.reason,
                    }
            out["results"][key] = r
            log(f"{key}: {r}")
    return out


#: the answer, written from the numbers of the committed run (docs/realism.md)
ANSWER = """\
**Does the paper's claim survive?**  Partly.  In the rigid model the paper's
controller (with or without disc-speed regulation) survives sampling down to
{paper_rate:g} Hz (25 Hz fails), a measurement-to-torque latency of {paper_delay:g} s
at 1 kHz (50 ms fails), encoders of {paper_enc} counts per revolution (1024
fails) and IMU noise of {paper_imu:g} rad (3e-4 fails for every seed), both from
rest and from the orbit: the continuous-time idealization is not what makes it
walk.  Velocity estimation is the weak point: the filtered differences
(50 Hz) turn IMU noise of 1e-3 rad into ~0.6 rad/s of dq_N noise at 1 kHz, and the
time-indexed baseline falls at the first impact with any estimator (the
estimate lags the impact's velocity jump), while HZD from the orbit tolerates
3e-4 rad and 1024 counts.  The claim that fails is the start from rest with
realistic motors: from rest the paper's law asks the disc for a peak of
{rest_peak:.0f} rad/s and ~38 N m; with the compass_disc motor model (disc
motor: 110 rad/s no-load, 24 N m stall) the robot falls backwards in its first
step, with and without regulation.  From the orbit the motors change nothing
that matters (peak disc speed {orbit_peak:.0f} rad/s, below the no-load speed).
"""


def answer(study: dict) -> str:
    r = study["results"]
    p, o = r["paper, from rest"], r["paper, from orbit"]
    return ANSWER.format(
        paper_rate=p["lowest_rate"],
        paper_delay=p["longest_delay"],
        paper_enc=p["coarsest_encoder"],
        paper_imu=p["largest_imu_noise"],
        rest_peak=p["without_motors"]["peak_disc_speed"],
        orbit_peak=o["with_motors"].get("peak_disc_speed", float("nan")),
    )


def write_markdown(study: dict, path) -> None:
    """docs/realism.md from :func:`realism`'s dict."""
    from pathlib import Path

    res = study["results"]
    lines = [
        "# Does the paper's claim survive a real robot? (rigid engine)",
        "",
        "Generated by `python -m discwalker.app.realism` (compass_disc, paper's gains; "
        f"a run walks when it completes {study['steps']} steps; noise, encoder and "
        f"latency levels at {study['base_rate']:g} Hz with {study['seeds']} seeds per level, "
        "a level counts when every seed walks; sweeps stop at the first failing level).",
        "",
        "| controller, start | continuous | lowest rate [Hz] | largest IMU std [rad] "
        "| coarsest encoder [counts/rev] | longest latency [s] | peak / mean abs disc speed "
        "[rad/s] without motors | with motors |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def fmt_m(d):
        if not d.get("steps"):
            return f"falls at once ({d.get('status')})"
        s = f"{d['peak_disc_speed']:.0f} / {d['mean_abs_disc_speed']:.2f}"
        if not d["walks"]:
            s += f", falls after {d['steps']} steps ({d['status']})"
        return s

    for k, r in res.items():
        lines.append(
            f"| {k} | {'walks' if r['continuous_walks'] else 'falls'} | {r['lowest_rate']} "
            f"| {r['largest_imu_noise']} | {r['coarsest_encoder']} | {r['longest_delay']} "
            f"| {fmt_m(r['without_motors'])} | {fmt_m(r['with_motors'])} |"
        )
    lines += ["", "Share of seeds that walk, per level:", ""]
    for k, r in res.items():
        lines.append(
            f"* {k}: IMU {r['imu_share']}; encoders {r['encoder_share']}; "
            f"latency {r['delay_share']}"
        )
    lines += ["", answer(study)]
    Path(path).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    import json
    import sys
    from pathlib import Path

    study = realism(steps=int(sys.argv[1]) if len(sys.argv) > 1 else 100)
    write_markdown(study, "docs/realism.md")
    Path("docs/realism.json").write_text(json.dumps(study, indent=1) + "\n")
