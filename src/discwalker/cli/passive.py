"""``discwalker passive``: the passive limit cycle of an unactuated walker."""

from __future__ import annotations

from ._common import floats, print_json


def register(sub) -> None:
    """Add ``passive`` to the subcommand parsers ``sub``."""
    p = sub.add_parser("passive", help="the passive limit cycle of an unactuated walker")
    p.add_argument("--robot", required=True, help="preset name or robot TOML file")
    p.add_argument("--slope", type=float, help="override the ground slope [deg]")
    p.add_argument("--guess", help="initial post-impact state q..., dq... (comma separated)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    """Carry out ``passive``."""
    import numpy as np

    from ..analysis.passive import find_passive_cycle
    from ..dynamics.robot import load_robot

    r = load_robot(args.robot)
    if args.slope is not None:
        r = r.with_params(slope=float(np.radians(args.slope)))
    guess = None
    if args.guess is not None:
        guess = np.array(floats(args.guess, "--guess", 2 * r.n))
    cyc = find_passive_cycle(r, guess=guess)
    d = cyc.to_dict(r.coordinates)
    if args.json:
        print_json(d)
        return 0
    print(f"passive limit cycle of {r.name} on slope {np.degrees(r.slope):.4g} deg")
    q, dq = d["fixed_point"]["q"], d["fixed_point"]["dq"]
    for c, a, b in zip(r.coordinates, q, dq, strict=True):
        print(
            f"  {c:5s} = {np.degrees(a):+.6f} deg    d{c} = {np.degrees(b):+.6f} deg/s"
            "   (just after impact)"
        )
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
