"""``discwalker reproduce``: the paper's simulations (the main job)."""

from __future__ import annotations

from ._common import add_force, check_out_dir


def register(sub) -> None:
    """Add ``reproduce`` to the subcommand parsers ``sub``."""
    rp = sub.add_parser("reproduce", help="reproduce the paper's simulations (the main job)")
    rp.add_argument("--out", default="results/reproduce", help="output directory")
    rp.add_argument("--no-animation", action="store_true", help="skip the animation")
    add_force(rp)
    rp.set_defaults(func=run)


def run(args) -> int:
    """Carry out ``reproduce``; exit code 1 when a run failed."""
    from ..app.reproduce import print_summary, reproduce

    check_out_dir(args.out, args.force)
    summary = reproduce(
        args.out,
        animate=not args.no_animation,
        log=lambda m: print(m, flush=True),
        argv=args.argv,
    )
    print_summary(summary, args.out)
    return 0 if all(r["ok"] for r in summary["runs"].values()) else 1
