"""``discwalker terrain-limits``: the largest single step (or tilt) up and down
a controller survives."""

from __future__ import annotations

from ..errors import InputError
from ._common import add_options, experiment, print_json

#: default bisection resolutions: of a step [m], of a tilt [rad]
RESOLUTION = {"step": 2.5e-4, "tilt": 2.5e-4}
#: the finest resolution taken [m or rad]: 0.1 mm on 0.1 m is 10 bisections, 1e-6 17
MIN_RESOLUTION = 1e-6
#: the largest step [m] (a leg's length is about 1 m) or tilt [rad] tried
MAX_TOP = {"step": 1.0, "tilt": 1.5}


def register(sub) -> None:
    """Add ``terrain-limits`` to the subcommand parsers ``sub``."""
    p = sub.add_parser(
        "terrain-limits",
        help="the largest single step (or, --tilt, slope change) up and down the controller "
        "survives from its orbit",
    )
    add_options(p, ("robot", "gait", "controller", "plant"))
    p.add_argument(
        "--ideal-ground",
        dest="ideal_ground",
        action="store_true",
        default=None,
        help="pinned, bilateral stance foot (no friction-cone, no normal-force checks)",
    )
    p.add_argument(
        "--friction-guard",
        dest="friction_guard",
        action="store_true",
        default=None,
        help="the start-up rule's friction scale on every step (paper controller)",
    )
    p.add_argument(
        "--tilt",
        action="store_true",
        help="one slope change of the foothold at the end of step 1 (the ground stays "
        "tilted) instead of a step: limits in rad, down = steeper downhill",
    )
    p.add_argument("--steps", type=int, default=30, help="steps each walk must complete")
    p.add_argument(
        "--resolution",
        type=float,
        default=None,
        help="bisection resolution [m], with --tilt [rad] (default 2.5e-4)",
    )
    p.add_argument(
        "--max-height", type=float, default=None, help="largest height tried [m] (default 0.1)"
    )
    p.add_argument(
        "--engine",
        dest="engine",
        choices=("rigid", "mujoco"),
        default=None,
        help="simulation engine of the walks (mujoco: with --edge, the ground as geometry)",
    )
    p.add_argument(
        "--contact-damping",
        dest="contact_damping",
        type=float,
        default=None,
        help="with --engine mujoco: damping ratio of the foot-ground contact (default 1; 2: "
        "the foot does not rebound after a hard landing; docs/gaits.md)",
    )
    p.add_argument(
        "--edge",
        type=float,
        default=None,
        help="a real step (ground as geometry, its feet meet the edge): the edge at this "
        "fraction (0-1) of the step ahead of step 1's stance foot (default: the foothold model, "
        "one height per landing)",
    )
    p.add_argument(
        "--max-tilt", type=float, default=None, help="with --tilt: largest tilt [rad] (default 0.4)"
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    """Carry out ``terrain-limits``."""
    kind = "tilt" if args.tilt else "step"
    res = RESOLUTION[kind] if args.resolution is None else args.resolution
    if args.tilt and args.max_height is not None:
        raise InputError("terrain-limits: --max-height is for steps; with --tilt give --max-tilt")
    if not args.tilt and args.max_tilt is not None:
        raise InputError("terrain-limits: --max-tilt needs --tilt (a step's bound is --max-height)")
    top, flag = (
        (0.4 if args.max_tilt is None else args.max_tilt, "--max-tilt")
        if args.tilt
        else (0.1 if args.max_height is None else args.max_height, "--max-height")
    )
    if not (res > 0 and top > res and args.steps >= 3):
        raise InputError(
            f"terrain-limits: --resolution = {res:g}, {flag} = {top:g}, --steps = {args.steps}: "
            f"need --resolution > 0, {flag} > --resolution, --steps >= 3"
        )
    unit = "rad" if args.tilt else "m"
    if res < MIN_RESOLUTION:
        raise InputError(
            f"--resolution {res:g} {unit}: must be >= {MIN_RESOLUTION:g} {unit} (finer than the "
            "integrator resolves a foothold; the bisection would not end)"
        )
    if not (top <= MAX_TOP[kind] and args.steps <= 10_000):
        raise InputError(
            f"terrain-limits: {flag} {top:g} {unit}, --steps {args.steps}: at most "
            f"{MAX_TOP[kind]:g} {unit} and 10000 steps"
        )
    from ..app.terrain import terrain_limits, tilt_limits

    if args.tilt:
        d = tilt_limits(experiment(args), steps=args.steps, resolution=res, s_max=top)
    else:
        if args.edge is not None and not 0 < args.edge < 1:
            raise InputError(f"--edge {args.edge:g}: a fraction of the step in (0, 1)")
        d = terrain_limits(
            experiment(args), steps=args.steps, resolution=res, h_max=top, edge=args.edge
        )
    if args.json:
        print_json(d)
        return 0
    if args.tilt:
        print(
            f"{d['controller']} controller on {d['robot']}: one slope change of the foothold at "
            f"the end of step 1, the ground staying tilted, {d['steps']} steps (resolution "
            f"{d['resolution']:.3g} rad)"
        )
    else:
        where = (
            "one foothold at the end of step 1"
            if "edge" not in d
            else f"one step edge {d['edge']:g} of a step ahead of step 1's stance foot"
        ) + (f" ({d['engine']})" if "engine" in d else "")
        if d.get("contact_damping") is not None:
            where += f", contact damping ratio {d['contact_damping']:g}"
        if d.get("landing", "tangent") != "tangent":
            where += f", landing rule {d['landing']}"
        print(
            f"{d['controller']} controller on {d['robot']}: {where}, "
            f"then flat ground, {d['steps']} steps (resolution {d['resolution'] * 1000:.3g} mm)"
        )
    print(
        "  (a bisection bracket: survival need not be monotone near a limit, so a larger "
        "value may walk again; docs/terrain.md)"
    )
    for k in ("up", "down"):
        s = d[k]
        rec = "not within the walk" if s["recovery_steps"] is None else f"{s['recovery_steps']}"
        if args.tilt:
            size, failing = f"{abs(s['angle']):.5g} rad", s["failing"]
            fail = (
                ""
                if failing is None
                else f"; first failure found at {abs(failing):.5g} rad: {s['reason']}"
            )
            settled = (
                "not settled within the walk"
                if s["recovery_steps"] is None
                else f"settled on the tilted ground after {rec} step(s)"
            )
            print(f"  tilt {k:4s}: survives {size}, {settled}{fail}")
            continue
        fail = (
            ""
            if s["failing"] is None
            else (f"; first failure found at {abs(s['failing']) * 1000:.3g} mm: {s['reason']}")
        )
        print(
            f"  step {k:4s}: survives {abs(s['height']) * 1000:.3g} mm, back on the orbit "
            f"after {rec} step(s){fail}"
        )
    return 0
