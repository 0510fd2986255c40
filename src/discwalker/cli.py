"""The ``discwalker`` command line.

Exit codes: 0 success; 1 the run finished but the robot failed (fell,
slipped, exceeded a limit), results still written; 2 bad input (one line on
stderr saying what is wrong and what to do); 130 interrupted.

Heavy modules (numba kernels, matplotlib, dask) are imported inside the
subcommands so that ``discwalker robots`` starts fast.
"""

from __future__ import annotations

import argparse
import json
import sys

from .errors import DiscwalkerError, InputError


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad usage as one line and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise InputError(f"{self.prog}: {message} (see '{self.prog} --help')")


def _print_json(obj) -> None:
    from .manifest import json_default

    json.dump(obj, sys.stdout, indent=2, sort_keys=False, default=json_default)
    sys.stdout.write("\n")


# ---------------------------------------------------------------- robots
def _cmd_robots(args) -> int:
    from .description import PARAM_INFO, load_params, preset_names, to_urdf

    if args.action is None:
        for name in preset_names():
            p = load_params(name)
            print(f"{name:18s} {p.topology:22s} {p.description}")
        return 0
    if args.target is None:
        raise InputError(f"discwalker robots {args.action}: give a preset name or a robot file")
    params = load_params(args.target)
    if args.action == "urdf":
        sys.stdout.write(to_urdf(params))
        return 0
    flat = params.flat()
    rows = {
        k: {"value": flat[k], "unit": PARAM_INFO[k][0], "description": PARAM_INFO[k][1]}
        for k in params.present_params()
    }
    limits = params.limits.as_dict() if params.limits else None
    if args.json:
        _print_json(
            {
                "name": params.name,
                "source": params.source,
                "structure": params.topology,
                "coordinates": list(params.coordinates),
                "params": rows,
                "limits": limits,
                "total_mass": params.total_mass,
            }
        )
        return 0
    print(f"{params.name}: {params.description}")
    print(f"source:      {params.source}")
    print(f"structure:   {params.topology}")
    print(f"coordinates: q = ({', '.join(params.coordinates)})")
    for k, r in rows.items():
        print(f"  {k:15s} = {r['value']:<12.6g} {r['unit']:7s} {r['description']}")
    print(f"  {'total_mass':15s} = {params.total_mass:<12.6g} {'kg':7s} sum of all masses")
    if limits:
        for k, v in limits["torque"].items():
            print(f"  limit |u_{k}| <= {v:g} N m")
        if "max_disc_speed" in limits:
            print(f"  limit |dq_d| <= {limits['max_disc_speed']:g} rad/s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``discwalker`` command."""
    p = _Parser(
        prog="discwalker",
        description="Planar bipeds with an inertial disc: describe, design, control, "
        "simulate, analyse.",
    )
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    r = sub.add_parser("robots", help="list presets; show a robot's parameters; print its URDF")
    r.add_argument("action", nargs="?", choices=["show", "urdf"], help="what to do")
    r.add_argument("target", nargs="?", help="preset name or robot TOML file")
    r.add_argument("--json", action="store_true", help="machine-readable output")
    r.set_defaults(func=_cmd_robots)

    _register_more(sub)
    return p


def _register_more(sub) -> None:
    """Subcommands defined in other modules (added as they are built)."""
    from . import commands

    commands.register(sub)


def main(argv=None) -> int:
    """Entry point of the ``discwalker`` command; returns the exit code."""
    from . import manifest

    manifest.CURRENT_ARGV[:] = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if getattr(args, "func", None) is None:
            parser.print_help()
            return 0
        return int(args.func(args) or 0)
    except DiscwalkerError as exc:
        msg = " ".join(str(exc).split("\n"))
        print(f"discwalker: error: {msg}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:  # an output or input path that cannot be used
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(
            f"discwalker: error: cannot use{where}: {exc.strerror or exc}; choose another path",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        print("discwalker: interrupted; results computed so far are kept", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
