"""Subcommands beyond ``robots``: each imports its heavy modules lazily."""

from __future__ import annotations

from .errors import InputError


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
    print(f"  spectral radius {cyc.fixed_point.spectral_radius:.6f}: "
          f"{'stable' if cyc.stable else 'unstable'}; Newton residual "
          f"{cyc.fixed_point.residual:.2e}")
    return 0


def register(sub) -> None:
    """Add the subcommands to the ``discwalker`` parser."""
    p = sub.add_parser("passive", help="the passive limit cycle of an unactuated walker")
    p.add_argument("--robot", required=True, help="preset name or robot TOML file")
    p.add_argument("--slope", type=float, help="override the ground slope [rad]")
    p.add_argument("--guess", help="initial post-impact state q..., dq... (comma separated)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_passive)
