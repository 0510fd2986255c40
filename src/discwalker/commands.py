"""Subcommands beyond ``robots``: each imports its heavy modules lazily."""

from __future__ import annotations

from .errors import InputError, read_input_file


def _floats(text: str, what: str, count: int | None = None) -> list[float]:
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise InputError(f"{what} = {text!r}: expected numbers separated by commas") from None
    if count is not None and len(vals) != count:
        raise InputError(f"{what} = {text!r}: expected {count} numbers, got {len(vals)}")
    return vals


def _load_robot(name_or_path, slope=None):
    from .dynamics.robot import load_robot

    r = load_robot(name_or_path)
    if slope is not None:
        r = r.with_params(slope=slope)
    return r


# ------------------------------------------------------------------ passive
def _cmd_passive(args) -> int:
    import numpy as np

    from .analysis.passive import find_passive_cycle
    from .cli import _print_json

    r = _load_robot(args.robot, args.slope)
    guess = None
    if args.guess is not None:
        guess = np.array(_floats(args.guess, "--guess", 2 * r.n))
    cyc = find_passive_cycle(r, guess=guess)
    d = cyc.to_dict(r.coordinates)
    if args.json:
        _print_json(d)
        return 0
    print(f"passive limit cycle of {r.name} on slope {r.slope:g} rad")
    q, dq = d["fixed_point"]["q"], d["fixed_point"]["dq"]
    for c, a, b in zip(r.coordinates, q, dq, strict=True):
        print(f"  {c:5s} = {a:+.10f} rad    d{c} = {b:+.10f} rad/s   (just after impact)")
    print(f"  period      = {cyc.period:.10f} s")
    print(f"  step length = {cyc.step_length:.10f} m   speed = {cyc.speed:.6f} m/s")
    ev = ", ".join(f"{e.real:+.6f}{e.imag:+.6f}j" for e in cyc.eigenvalues)
    print(f"  eigenvalues = {ev}")
    print(
        f"  spectral radius {cyc.fixed_point.spectral_radius:.6f}: "
        f"{'stable' if cyc.stable else 'unstable'}; Newton residual "
        f"{cyc.fixed_point.residual:.2e}"
    )
    return 0


# ------------------------------------------------------------------ design
DESIGN_KEYS = (
    "q_plus",
    "q_minus",
    "sigma_plus",
    "period",
    "step_length",
    "speed",
    "mean_disc_speed",
    "max_torque",
    "min_clearance",
    "required_friction",
    "min_normal_force",
    "max_abs_disc_speed",
    "S_range",
    "speed_ratio_at_impact",
    "trailing_liftoff_velocity",
    "step_angle_deg",
)


def gait_summary_from_dict(d: dict) -> dict:
    """Headline numbers of a gait stored as a dict (its robot and references)."""
    return {
        "robot": d["robot"],
        "robot_params": d["robot_params"],
        "q_plus": d["q_plus"],
        "q_minus": d["q_minus"],
        "period": d["period"],
        "sigma_plus": d["sigma_plus"],
    }


def gait_summary(gait) -> dict:
    """The headline numbers of a gait (keys of ``design --json``)."""
    return {k: gait.info[k] for k in DESIGN_KEYS}


def _cmd_design(args) -> int:
    import time
    from pathlib import Path

    from .cli import _print_json
    from .experiment import Experiment, values_from_args
    from .manifest import write_manifest
    from .viz.figures import design_figure

    t0 = time.time()
    if not args.out.endswith(".json"):
        raise InputError(
            f"--out {args.out!r}: the gait file must end in .json (its figure "
            "and manifest go next to it)"
        )
    exp = Experiment.from_values(values_from_args(args))
    model = exp.model()
    gait = exp.gait(model)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    gait.save(out)
    figs = design_figure(gait, out.with_suffix(""))
    man = write_manifest(
        out.parent,
        inputs=exp.given(),
        resolved={
            "options": exp.to_dict(),
            "robot": model.params.to_dict(),
            "gait": gait_summary(gait),
        },
        started=t0,
        files=[out, *figs],
        name=f"{out.stem}.manifest.json",
    )
    summary = {
        **gait_summary(gait),
        "gait_file": str(out),
        "figure": [str(f) for f in figs],
        "manifest": str(man),
    }
    if args.json:
        _print_json(summary)
        return 0
    print(f"gait of {model.name}: q_N from {gait.q_plus:+.4f} to {gait.q_minus:+.4f} rad")
    for k in DESIGN_KEYS[2:]:
        print(f"  {k:26s} {summary[k]}")
    print(f"wrote {out}, {', '.join(str(f) for f in figs)} and {man}")
    return 0


# ------------------------------------------------------------------ simulate
def _walk_json(run) -> dict:
    from .runs import step_rows

    return {
        "status": run.trajectory.status.to_dict(),
        "controller": run.experiment["controller"],
        "metrics": run.metrics,
        "steps": step_rows(run.trajectory),
    }


def _cmd_simulate(args) -> int:
    import time
    from pathlib import Path

    from .cli import _print_json
    from .experiment import Experiment, values_from_args
    from .manifest import write_manifest
    from .runs import run_walk, write_walk

    t0 = time.time()
    exp = Experiment.from_values(values_from_args(args))
    run = run_walk(exp)
    tr = run.trajectory
    files = []
    if args.out:
        out = Path(args.out)
        files = write_walk(run, out, figures=not args.no_figures, animation=args.animate)
        files.append(run.gait.save(out / "gait.json"))
        files.append(
            write_manifest(
                out,
                inputs=exp.given(),
                resolved={
                    "options": exp.to_dict(),
                    "robot": run.model.params.to_dict(),
                    "plant": run.plant.params.to_dict(),
                    "gait": gait_summary(run.gait),
                },
                started=t0,
                status=tr.status.to_dict(),
                files=files,
            )
        )
    if args.json:
        _print_json(_walk_json(run))
    else:
        m = run.metrics
        print(f"{run.plant.name}, {exp['controller']} controller: {tr.status.message}")
        for k in (
            "steps",
            "steps_to_converge",
            "paper_converged_at",
            "final_period",
            "peak_torque",
            "required_friction",
            "final_mean_disc_speed",
            "disc_speed_drift_per_step",
            "cost_of_transport",
        ):
            if k in m:
                print(f"  {k:27s} {m[k]}")
        if files:
            print(f"wrote {len(files)} files in {args.out}")
    return 0 if tr.status.ok else 1


# ------------------------------------------------------------------ compare / reproduce
def _cmd_compare(args) -> int:
    import time
    from pathlib import Path

    from .compare import claims_table
    from .experiment import Experiment, values_from_args

    t0 = time.time()
    exp = Experiment.from_values(values_from_args(args))
    table = claims_table(exp, steps=exp["steps"])
    print(table.markdown())
    if args.out:
        from .manifest import write_manifest

        files = table.write(Path(args.out))
        files.append(
            write_manifest(
                args.out,
                inputs=exp.given(),
                resolved={"options": exp.to_dict()},
                started=t0,
                files=files,
            )
        )
        print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def _cmd_reproduce(args) -> int:
    from .reproduce import print_summary, reproduce

    summary = reproduce(args.out, animate=not args.no_animation, log=lambda m: print(m, flush=True))
    print_summary(summary, args.out)
    return 0 if all(r["ok"] for r in summary["runs"].values()) else 1


# ------------------------------------------------------------------ poincare
def _cmd_poincare(args) -> int:
    from .analysis.poincare import poincare_report
    from .cli import _print_json
    from .experiment import Experiment, values_from_args

    exp = Experiment.from_values(values_from_args(args))
    model = exp.model()
    plant = exp.plant(model)
    ctrl = None
    if model.has_disc:
        if exp["controller"] != "paper":
            raise InputError(
                "poincare analyses the paper's controller (--controller paper) or passive "
                "robots; the baselines' return maps are not in the paper's coordinates"
            )
        ctrl = exp.controller(model, exp.gait(model))
    rep = poincare_report(plant, ctrl)
    if args.json:
        _print_json(rep)
        return 0
    print(
        f"Poincare return map of {plant.name} ({rep['kind']}), section "
        f"{rep['fixed_point']['section']}"
    )
    for k in (
        "eigenvalues_numeric",
        "eigenvalues_full_state",
        "eigenvalues_closed_form",
        "eigenvalues_as_printed",
    ):
        if rep.get(k) is not None:
            ev = ", ".join(f"{a:+.6f}{b:+.6f}j" for a, b in rep[k])
            print(f"  {k:24s} {ev}")
    if "closed_form_max_rel_diff" in rep:
        print(
            f"  numeric vs closed form: max entry difference {rep['closed_form_max_rel_diff']:.2e}"
            " of the largest entry"
        )
    print(
        f"  spectral radius {rep['spectral_radius']:.6f}: "
        f"{'stable' if rep['spectral_radius'] < 1 else 'unstable'}"
    )
    return 0


# ------------------------------------------------------------------ sweeps
def _range(text, what):
    import math

    v = _floats(text, what, 2)
    if not (all(math.isfinite(x) and abs(x) < 1e6 for x in v) and v[0] < v[1]):
        raise InputError(
            f"{what} {text!r}: give two finite numbers A,B with A < B "
            f"(write {what}=A,B when A is negative)"
        )
    return [v[0], v[1]]


def _sweep_spec(args, kind: str) -> dict:
    from .experiment import Experiment, values_from_args

    exp = Experiment.from_values(values_from_args(args))
    if exp["controller"] != "paper" and kind == "basin" and args.mode == "y":
        raise InputError("--mode y perturbs the paper's coordinates: use --controller paper")
    model = exp.model()
    gait = exp.gait(model)
    spec = {
        "kind": kind,
        "experiment": {k: v for k, v in exp.to_dict().items() if k != "gait"},
        "gait": gait.to_dict(),
        "steps": int(exp["steps"]),
    }
    spec["gait"]["info"] = {"S_range": gait.s_range, "period": gait.period}
    if args.chunk is not None and args.chunk < 1:
        raise InputError(f"--chunk {args.chunk}: must be >= 1")
    if kind == "basin":
        try:
            nx, ny = (int(v) for v in args.grid.lower().split("x"))
        except ValueError:
            raise InputError(f"--grid {args.grid!r}: expected NxM, e.g. 21x21") from None
        if nx < 1 or ny < 1:
            raise InputError(f"--grid {args.grid!r}: N and M must be >= 1")
        if nx * ny > 10_000_000:
            raise InputError(f"--grid {args.grid!r}: at most 10,000,000 runs per sweep")
        if args.mode == "rest":
            x = _range(args.x_range, "--x-range") if args.x_range else [-20.0, 0.0]
            y = _range(args.y_range, "--y-range") if args.y_range else [-45.0, -5.0]
            spec["grid"] = {"mode": "rest", "nx": nx, "ny": ny, "x": x, "y": y}
        else:
            comps = [c.strip() for c in args.components.split(",")]
            if len(comps) != 2 or comps[0] == comps[1]:
                raise InputError(
                    f"--components {args.components!r}: give two different ones of h_r, dh_r, b, c"
                )
            sr = gait.s_range
            default = {"h_r": [-0.2, 0.2], "dh_r": [-2.0, 2.0], "b": [-sr, sr], "c": [-1.0, 1.0]}
            for c in comps:
                if c not in default:
                    raise InputError(f"--components: {c!r} is not one of h_r, dh_r, b, c")
            x = _range(args.x_range, "--x-range") if args.x_range else default[comps[0]]
            y = _range(args.y_range, "--y-range") if args.y_range else default[comps[1]]
            spec["grid"] = {"mode": "y", "components": comps, "nx": nx, "ny": ny, "x": x, "y": y}
    else:
        if not 1 <= args.samples <= 10_000_000:
            raise InputError(f"--samples {args.samples}: must be between 1 and 10,000,000")
        if args.seed < 0:
            raise InputError(f"--seed {args.seed}: must be >= 0")
        if not 0 < args.level < 1:
            raise InputError(f"--level {args.level}: must be in (0, 1) (0.1 = +-10 %)")
        exp.initial_state(model, gait)  # a bad start fails here, not in the workers
        spec.update(samples=int(args.samples), level=float(args.level), seed=int(args.seed))
    return spec


def _cmd_sweep(args, kind: str) -> int:
    import time
    from pathlib import Path

    from .analysis.sweeps import export, run_sweep, summarize
    from .cli import _print_json
    from .manifest import write_manifest

    t0 = time.time()
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be >= 1")
    spec = _sweep_spec(args, kind)
    out = Path(args.out)
    res = run_sweep(
        spec,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        chunk=args.chunk,
        progress=not args.quiet,
    )
    files = export(res)
    if kind == "basin":
        from .viz.figures import basin_figure

        files += basin_figure(res, out / "basin")
    summary = summarize(res)
    files.append(
        write_manifest(
            out,
            inputs={k: v for k, v in vars(args).items() if k != "func"},
            resolved={
                "spec": {k: v for k, v in spec.items() if k != "gait"},
                "gait": gait_summary_from_dict(spec["gait"]),
            },
            seed=spec.get("seed"),
            started=t0,
            status=summary,
            files=files,
        )
    )
    if args.json:
        _print_json(summary)
    else:
        c = summary["counts"]
        print(
            f"{kind}: {summary['runs']} runs ({summary['computed_now']} computed now) in "
            f"{summary['wall_time_s']:.1f} s: {c['converged']} converged, {c['walking']} "
            f"walking, {c['failed']} failed, {c['invalid']} invalid starts"
        )
        for reason, n in sorted(summary["failure_reasons"].items(), key=lambda kv: -kv[1]):
            print(f"  {n:6d} x {reason}")
        print(f"  success rate {summary['success_rate']:.3f}")
        for key in (
            "converged_at",
            "final_period",
            "final_mean_disc_speed",
            "max_torque",
            "required_friction",
        ):
            if key in summary:
                st = summary[key]
                print(
                    f"  {key:22s} mean {st['mean']:.5g}  std {st['std']:.3g}  "
                    f"min {st['min']:.5g}  max {st['max']:.5g}"
                )
        print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


# ------------------------------------------------------------------ gains
def _cmd_gains(args) -> int:
    import json
    import time
    from pathlib import Path

    import numpy as np

    from .analysis.gains import gain_study, robustness_map, suggested_gamma
    from .cli import _print_json
    from .experiment import Experiment, values_from_args
    from .manifest import write_manifest
    from .viz.figures import gains_figure, robustness_figure

    t0 = time.time()
    exp = Experiment.from_values(values_from_args(args))
    if exp["controller"] != "paper":
        raise InputError("gain studies are for the paper's controller (--controller paper)")
    if args.points < 2:
        raise InputError(f"--points {args.points}: must be >= 2")
    if args.draws < 1:
        raise InputError(f"--draws {args.draws}: must be >= 1")
    model = exp.model()
    gait = exp.gait(model)
    ctrl = exp.controller(model, gait)
    study = gain_study(ctrl, n=args.points)
    study["suggested_gamma_5pct"] = suggested_gamma(ctrl, 0.05)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = gains_figure(study, out / "gains")
    if args.robustness:
        gammas = np.array([0.05, 0.1, 0.2, 0.35, 0.7, 1.4, 2.8])
        levels = np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.3])
        study["robustness"] = robustness_map(exp, gait, gammas, levels, draws=args.draws)
        files += robustness_figure(study["robustness"], out / "robustness")
    p = out / "gains.json"
    p.write_text(json.dumps(study, indent=1))
    files.append(p)
    p = out / "gains.csv"
    with p.open("w") as f:
        f.write("gain,value,spectral_radius\n")
        for name, d in study["studies"].items():
            for v, rho in zip(d["values"], d["spectral_radius"], strict=True):
                f.write(f"{name},{v:.6g},{rho:.6g}\n")
    files.append(p)
    files.append(
        write_manifest(
            out, inputs=exp.given(), resolved={"options": exp.to_dict()}, started=t0, files=files
        )
    )
    if args.json:
        _print_json(study)
        return 0
    print(f"psi_T = int S'^2 dt over a step = {study['psi_T']:.4g} (kg m^2/s)^2 s")
    print(f"spectral radius at the given gains: {study['base_spectral_radius']:.4f}")
    print(
        f"gamma for a 20x per-step momentum contraction at beta0 = {ctrl.beta0:g}: "
        f"{study['suggested_gamma_5pct']:.4g}"
    )
    for name, d in study["studies"].items():
        rho = np.array(d["spectral_radius"])
        stable = np.array(d["values"])[rho < 1]
        rng = f"{stable.min():.3g} .. {stable.max():.3g}" if stable.size else "none"
        print(f"  {name:17s} stable for {rng} (min radius {np.nanmin(rho):.3f})")
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


# ------------------------------------------------------------------ run / animate
RUNNABLE = ("simulate", "design", "poincare", "compare", "basin", "montecarlo", "gains", "passive")
PATH_KEYS = ("robot", "gait", "out")


def experiment_argv(path) -> list[str]:
    """The command line equivalent to an experiment file (see docs/tutorial.md).

    The file holds ``command = "simulate"`` (or another subcommand) and any of
    that subcommand's options under their CLI names with ``_`` for ``-``;
    relative paths (``robot``, ``gait``, ``out``) are relative to the file.
    """
    import tomllib
    from pathlib import Path

    path = Path(path)
    try:
        data = tomllib.loads(read_input_file(path, "experiment", "TOML"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    command = data.pop("command", "simulate")
    if command not in RUNNABLE:
        raise InputError(f"{path}: command = {command!r}; allowed: {', '.join(RUNNABLE)}")
    argv = [command]
    actions = _subcommand_actions(command)
    for key, val in data.items():
        if isinstance(val, dict):
            raise InputError(
                f"{path}: tables are not used in experiment files ([{key}]); "
                "write every option at the top level"
            )
        act = actions.get(key)
        if act is None:
            raise InputError(
                f"{path}: unknown key {key!r} for command {command!r}; allowed: "
                f"{', '.join(sorted(actions))}"
            )
        if (act.nargs == 0) != isinstance(val, bool):
            want = "true or false" if act.nargs == 0 else "a value, not true/false"
            raise InputError(f"{path}: key {key!r} = {val!r}: expected {want}")
        if key in PATH_KEYS and isinstance(val, str):
            cand = path.parent / val
            if key != "robot" or cand.suffix == ".toml":
                val = str(cand.resolve()) if (cand.exists() or key == "out") else val
        flag = "--" + key.replace("_", "-")
        if isinstance(val, bool):
            if val:
                argv.append(flag)
        elif isinstance(val, list):
            argv.append(f"{flag}={','.join(str(v) for v in val)}")
        else:
            argv.append(f"{flag}={val}")  # '=' keeps values like -10,-20 from parsing as flags
    return argv


def _subcommand_actions(command: str) -> dict:
    """``{option name with _: argparse action}`` of a subcommand's flags."""
    import argparse

    from .cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {
        a.option_strings[0][2:].replace("-", "_"): a
        for a in sub.choices[command]._actions
        if a.option_strings and a.option_strings[0].startswith("--") and a.dest != "help"
    }


def _cmd_run(args) -> int:
    from .cli import main

    return main(experiment_argv(args.file))


def _cmd_animate(args) -> int:
    from pathlib import Path

    from .runs import load_result
    from .viz.animation import animate

    robot, tr = load_result(args.result_dir)
    files = animate(
        robot, tr, Path(args.result_dir) / "animation", fps=args.fps, max_frames=args.max_frames
    )
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def register(sub) -> None:
    """Add the subcommands to the ``discwalker`` parser."""
    from .experiment import add_options

    d = sub.add_parser("design", help="design an impact-invariant gait (h_r_ref, V, S)")
    add_options(d, ("robot", "gait"))
    d.add_argument(
        "--out",
        default="gait.json",
        help="gait file to write (default gait.json; the figure goes next to it)",
    )
    d.add_argument("--json", action="store_true", help="machine-readable output")
    d.set_defaults(func=_cmd_design)

    s = sub.add_parser("simulate", help="simulate a controlled walk")
    add_options(s, ("robot", "gait", "controller", "plant", "run"))
    s.add_argument("--out", help="result directory (trajectory, steps, figures, manifest)")
    s.add_argument("--animate", action="store_true", help="also write the animation")
    s.add_argument("--no-figures", action="store_true", help="skip the figures")
    s.add_argument("--json", action="store_true", help="machine-readable output")
    s.set_defaults(func=_cmd_simulate)

    pc = sub.add_parser("poincare", help="fixed point and eigenvalues of the return map")
    add_options(
        pc,
        ("robot", "gait", "controller", "plant"),
        exclude=("regulate_disc", "regulation_gain", "disc_target", "saturate"),
    )
    pc.add_argument("--json", action="store_true", help="machine-readable output")
    pc.set_defaults(func=_cmd_poincare)

    for kind in ("basin", "montecarlo"):
        h = (
            "basin of attraction: a grid of initial conditions"
            if kind == "basin"
            else "Monte Carlo robustness to parametric errors"
        )
        b = sub.add_parser(kind, help=h)
        add_options(
            b,
            ("robot", "gait", "controller", "run"),
            exclude=("push",) if kind == "montecarlo" else ("push", "from_rest", "from_orbit"),
        )
        if kind == "basin":
            b.add_argument("--grid", default="21x21", help="NxM grid (default 21x21)")
            b.add_argument(
                "--mode",
                choices=["rest", "y"],
                default="rest",
                help="rest: start at rest at (q_N, q_r) [deg]; y: perturb the fixed "
                "point in two components of y = (h_r, dh_r, b, c)",
            )
            b.add_argument("--components", default="h_r,b", help="for --mode y (default h_r,b)")
            b.add_argument("--x-range", help="first axis range 'A,B'")
            b.add_argument("--y-range", help="second axis range 'A,B'")
        else:
            b.add_argument("--samples", type=int, default=32, help="number of draws")
            b.add_argument(
                "--level",
                type=float,
                default=0.1,
                help="each mass and inertia scaled by U(1 - level, 1 + level)",
            )
            b.add_argument("--seed", type=int, default=0, help="seed of the first draw")
        b.add_argument("--workers", type=int, help="local Dask worker processes (default: cores)")
        b.add_argument("--scheduler", help="address of an existing Dask scheduler")
        b.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
        b.add_argument("--chunk", type=int, help="runs per Dask task")
        b.add_argument("--out", required=True, help="result directory (sweep.sqlite, ...)")
        b.add_argument("--quiet", action="store_true", help="no progress bar")
        b.add_argument("--json", action="store_true", help="machine-readable summary")
        b.set_defaults(func=lambda a, k=kind: _cmd_sweep(a, k))

    gn = sub.add_parser("gains", help="gain studies: spectral radius vs gains; robustness map")
    add_options(
        gn, ("robot", "gait", "controller", "run"), exclude=("controller", "from_orbit", "push")
    )
    gn.add_argument("--points", type=int, default=25, help="values per gain (default 25)")
    gn.add_argument(
        "--robustness",
        action="store_true",
        help="also the map of gamma against the parametric error level",
    )
    gn.add_argument("--draws", type=int, default=8, help="random draws per robustness cell")
    gn.add_argument("--out", default="gains", help="output directory")
    gn.add_argument("--json", action="store_true", help="machine-readable output")
    gn.set_defaults(func=_cmd_gains)

    rn = sub.add_parser("run", help="run an experiment file (TOML)")
    rn.add_argument("file", help="experiment TOML file: command = ... and options")
    rn.set_defaults(func=_cmd_run)

    an = sub.add_parser("animate", help="animate a saved run (GIF, MP4, HTML player)")
    an.add_argument("result_dir", help="directory written by 'simulate --out'")
    an.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    an.add_argument("--max-frames", type=int, default=300, help="at most this many frames")
    an.set_defaults(func=_cmd_animate)

    c = sub.add_parser("compare", help="the claims table: paper vs HZD vs time-indexed")
    add_options(
        c,
        ("robot", "gait", "controller", "run"),
        exclude=("controller", "from_rest", "from_orbit", "push", "regulate_disc"),
    )
    c.add_argument("--out", help="directory for claims.md/.csv/.json")
    c.set_defaults(func=_cmd_compare)

    rp = sub.add_parser("reproduce", help="reproduce the paper's simulations (the main job)")
    rp.add_argument("--out", default="results/reproduce", help="output directory")
    rp.add_argument("--no-animation", action="store_true", help="skip the animation")
    rp.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("passive", help="the passive limit cycle of an unactuated walker")
    p.add_argument("--robot", required=True, help="preset name or robot TOML file")
    p.add_argument("--slope", type=float, help="override the ground slope [rad]")
    p.add_argument("--guess", help="initial post-impact state q..., dq... (comma separated)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_passive)
