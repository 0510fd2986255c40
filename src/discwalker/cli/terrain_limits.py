"""``discwalker terrain-limits``: the largest single step up and down a controller survives."""

from __future__ import annotations

from ..errors import InputError
from ._common import add_options, experiment, print_json


def register(sub) -> None:
    """Add ``terrain-limits`` to the subcommand parsers ``sub``."""
    p = sub.add_parser(
        "terrain-limits",
        help="the largest single step up and down the controller survives from its orbit",
    )
    add_options(p, ("robot", "gait", "controller", "plant"))
    p.add_argument(
        "--ideal-ground",
        dest="ideal_ground",
        action="store_true",
        default=None,
        help="pinned, bilateral stance foot (no friction-cone, no normal-force checks)",
    )
    p.add_argument("--steps", type=int, default=30, help="steps each walk must complete")
    p.add_argument("--resolution", type=float, default=2.5e-4, help="bisection resolution [m]")
    p.add_argument("--max-height", type=float, default=0.1, help="largest height tried [m]")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    """Carry out ``terrain-limits``."""
    if not (args.resolution > 0 and args.max_height > args.resolution and args.steps >= 3):
        raise InputError(
            "terrain-limits: need --resolution > 0, --max-height > --resolution, --steps >= 3"
        )
    from ..app.terrain import terrain_limits

    d = terrain_limits(
        experiment(args), steps=args.steps, resolution=args.resolution, h_max=args.max_height
    )
    if args.json:
        print_json(d)
        return 0
    print(
        f"{d['controller']} controller on {d['robot']}: one step at the end of step 1, "
        f"then flat ground, {d['steps']} steps (resolution {d['resolution'] * 1000:.3g} mm)"
    )
    for k in ("up", "down"):
        s = d[k]
        rec = "not within the walk" if s["recovery_steps"] is None else f"{s['recovery_steps']}"
        fail = (
            ""
            if s["failing"] is None
            else (f"; {abs(s['failing']) * 1000:.3g} mm fails: {s['reason']}")
        )
        print(
            f"  step {k:4s}: survives {abs(s['height']) * 1000:.3g} mm, back on the orbit "
            f"after {rec} step(s){fail}"
        )
    return 0
