"""``discwalker engines`` (also ``discwalker compare --engines``): the rigid
model and MuJoCo side by side, per step, and the contact-stiffness study.

Its own subcommand because it takes what ``compare`` (the claims table over
controllers and scenarios) excludes: one controller, one start, the sampled
control options; ``compare --engines`` runs it with ``compare``'s options
and the paper's start.
"""

from __future__ import annotations

from ..errors import InputError
from ._common import add_force, add_options, experiment, out_dir, print_json, reporting


def register(sub) -> None:
    """Add ``engines`` to the subcommand parsers ``sub``."""
    c = sub.add_parser(
        "engines",
        help="rigid model vs MuJoCo per step (default: the paper's start at rest)",
    )
    add_options(
        c,
        ("robot", "gait", "controller", "plant", "run", "control"),
        exclude=("engine", "push", "push_phase", "terrain"),
    )
    add_engine_flags(c)
    c.set_defaults(func=run)


def add_engine_flags(c) -> None:
    """The flags shared with ``compare --engines``."""
    c.add_argument(
        "--stiffness",
        action="store_true",
        help="also the contact-stiffness study (MuJoCo's orbit vs the rigid one as the "
        "contact time constant solref[0] shrinks)",
    )
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.add_argument("--out", help="directory for engines.json/.md and the figures")
    if not any(a.dest == "force" for a in c._actions):
        add_force(c)


def run(args) -> int:
    """Carry out ``engines``; exit 1 when an engine's walk failed."""
    import time

    from ..app.engines import BOTH
    from ..closedloop.mujoco_engine import require_mujoco

    t0 = time.time()
    require_mujoco("discwalker engines")
    exp = experiment(args, engines=BOTH)
    if exp["terrain"] is not None or exp["push"] is not None:
        raise InputError("engines: --terrain and --push are not compared (flat ground, no push)")
    with out_dir(args.out, args.force):
        return _run(args, exp, t0)


def _run(args, exp, t0) -> int:
    import json
    from pathlib import Path

    from ..app.engines import (
        comparison_text,
        engine_comparison,
        stiffness_study,
        stiffness_text,
    )
    from ..app.manifest import json_default, retire_manifest, write_manifest
    from ..files import write_text
    from ..progress import notice

    notice("walking both engines ...")
    result = {"comparison": engine_comparison(exp.given(), steps=exp["steps"])}
    if args.stiffness:
        notice("contact-stiffness study ...")
        vals = {k: v for k, v in exp.given().items() if k not in ("from_rest", "from_orbit")}
        result["stiffness"] = stiffness_study(vals, log=notice)
    with reporting(args.out, "comparison"):
        if args.json:
            print_json(result)
        else:
            print(comparison_text(result["comparison"]))
            if "stiffness" in result:
                print()
                print(stiffness_text(result["stiffness"]))
        if args.out:
            from ..viz.engines import comparison_figure, stiffness_figure

            out = Path(args.out)
            old = retire_manifest(out) if args.force else []
            files = [out / "engines.json", out / "engines.md"]
            write_text(files[0], json.dumps(result, indent=1, default=json_default) + "\n")
            text = comparison_text(result["comparison"])
            if "stiffness" in result:
                text += "\n\n" + stiffness_text(result["stiffness"])
            write_text(files[1], text + "\n")
            files += comparison_figure(result["comparison"], out / "engines")
            if "stiffness" in result:
                files += stiffness_figure(result["stiffness"], out / "stiffness")
            files.append(
                write_manifest(
                    out,
                    argv=args.argv,
                    inputs=exp.given(),
                    resolved={"options": exp.to_dict()},
                    started=t0,
                    files=files,
                    previous=old,
                )
            )
            if not args.json:
                print(f"wrote {', '.join(str(f) for f in files)}")
        c = result["comparison"]
        return 0 if c["rigid"]["status"]["ok"] and c["mujoco"]["status"]["ok"] else 1
