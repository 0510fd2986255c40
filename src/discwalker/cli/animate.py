"""``discwalker animate DIR``: animate a saved run (GIF, MP4, HTML player)."""

from __future__ import annotations


def register(sub) -> None:
    """Add ``animate`` to the subcommand parsers ``sub``."""
    an = sub.add_parser("animate", help="animate a saved run (GIF, MP4, HTML player)")
    an.add_argument("result_dir", help="directory written by 'simulate --out'")
    an.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    an.add_argument("--max-frames", type=int, default=300, help="at most this many frames")
    an.set_defaults(func=run)


def run(args) -> int:
    """Carry out ``animate``."""
    from pathlib import Path

    from ..app.runs import load_result
    from ..viz.animation import animate

    robot, tr = load_result(args.result_dir)
    files = animate(
        robot, tr, Path(args.result_dir) / "animation", fps=args.fps, max_frames=args.max_frames
    )
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0
