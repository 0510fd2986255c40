"""Helpers shared by the subcommand modules: argument parsing and printing."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys

from ..errors import InputError


class Parser(argparse.ArgumentParser):
    """argparse that reports bad usage as one line (exit code 2) and keeps a
    table of its ``--long`` options (``options``: name with ``_`` -> action),
    so experiment files can be checked against a subcommand's options."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.options: dict[str, argparse.Action] = {}

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        longs = [s for s in action.option_strings if s.startswith("--")]
        if longs and action.dest != "help":
            self.options[longs[0][2:].replace("-", "_")] = action
        return action

    def error(self, message: str):  # noqa: D401 - argparse API
        raise InputError(f"{self.prog}: {message} (see '{self.prog} --help')")


def print_json(obj) -> None:
    """Write ``obj`` as indented JSON on stdout (numpy values converted)."""
    from ..app.manifest import json_default

    json.dump(obj, sys.stdout, indent=2, sort_keys=False, default=json_default)
    sys.stdout.write("\n")


def floats(text: str, what: str, count: int | None = None) -> list[float]:
    """Numbers separated by commas or spaces in the value ``text`` of option ``what``."""
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise InputError(f"{what} = {text!r}: expected numbers separated by commas") from None
    if count is not None and len(vals) != count:
        raise InputError(f"{what} = {text!r}: expected {count} numbers, got {len(vals)}")
    return vals


def value_range(text, what) -> list[float]:
    """``A,B`` with finite ``A < B`` from the value ``text`` of option ``what``."""
    v = floats(text, what, 2)
    if not (all(math.isfinite(x) and abs(x) < 1e6 for x in v) and v[0] < v[1]):
        raise InputError(
            f"{what} {text!r}: give two finite numbers A,B with A < B "
            f"(write {what}=A,B when A is negative)"
        )
    return [v[0], v[1]]


def add_options(parser, groups, exclude=()) -> None:
    """Add the experiment options (:data:`discwalker.app.experiment.OPTIONS`) of
    ``groups``, but not those named in ``exclude``, to ``parser``."""
    from ..app.experiment import OPTIONS

    for o in OPTIONS:
        # every command that walks a controller chooses its actuators
        walks = o.name == "motors" and "controller" in groups
        if (o.group not in groups and not walks) or o.name in exclude:
            continue
        # where it acts: given elsewhere it is refused (app.experiment.check_applicable)
        scope = f" [acts on: {o.scope()}]" if o.scope() else ""
        if o.type is bool:
            parser.add_argument(
                o.flag,
                dest=o.name,
                action="store_true",
                default=None,
                help=f"{o.help}{scope}".replace("%", "%%"),
            )
        else:
            parser.add_argument(
                o.flag,
                dest=o.name,
                type=o.arg_type,
                default=None,
                choices=o.allowed(),
                help=f"{o.help} (default {o.default}){scope}".replace("%", "%%"),
            )


def values_from_args(args) -> dict:
    """The experiment options given on the command line (``None`` = not given)."""
    from ..app.experiment import OPTIONS

    return {
        o.name: getattr(args, o.name) for o in OPTIONS if getattr(args, o.name, None) is not None
    }


def experiment(args, engines=None):
    """The :class:`~discwalker.app.experiment.Experiment` of the parsed ``args``
    (``engines``: the engines the command walks on, default its ``engine``)."""
    from ..app.experiment import Experiment

    origin = getattr(args, "origin", "command line")
    return Experiment.from_values(values_from_args(args), origin, engines=engines)


def add_force(parser) -> None:
    """The ``--force`` option of subcommands that write a result directory."""
    parser.add_argument(
        "--force", action="store_true", help="overwrite the --out directory if it holds a run"
    )


def add_yes(parser) -> None:
    """The ``--yes`` option of studies that may take hours (:mod:`discwalker.app.budget`)."""
    parser.add_argument(
        "--yes",
        action="store_true",
        help="start even when the study is estimated to take more than an hour",
    )


def check_out_dir(path, force: bool, resume: bool | None = None) -> None:
    """Refuse to write into an existing non-empty ``--out`` directory (a
    previous run would be silently overwritten or mixed with this one) unless
    ``force``; ``resume`` is ``None`` for commands that cannot resume, else
    whether ``--resume`` was given (a resumed sweep writes into its directory)."""
    from pathlib import Path

    from ..files import is_bookkeeping

    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"--out {path}: is a file, not a directory; choose another path")
    if force or resume or not p.is_dir() or all(is_bookkeeping(f) for f in p.iterdir()):
        return
    hint = "--resume to continue it, " if resume is False else ""
    raise InputError(
        f"--out {path}: the directory already holds files (a previous run?); use "
        f"{hint}--force to overwrite it, or choose another directory"
    )


@contextlib.contextmanager
def out_dir(path, force: bool, resume: bool | None = None):
    """``with out_dir(args.out, args.force):`` the ``--out`` directory, locked
    for this run (:class:`~discwalker.files.OutputLock`: a second run on it is
    refused with one line naming the holder) and checked (:func:`check_out_dir`)."""
    from pathlib import Path

    from ..files import OutputLock

    if path is None:
        yield None
        return
    with OutputLock(path, what=f"--out {path}"):
        check_out_dir(path, force, resume)
        yield Path(path)


def reporting(out, what: str):
    """``with reporting(args.out, "map"):`` the printing and writing of a
    finished result (:class:`~discwalker.interrupts.deferred`): a Ctrl-C or
    SIGTERM meanwhile is said and obeyed once the result is whole (exit
    130/143), so the result is never printed or written in part."""
    from ..interrupts import deferred

    where = f" and written to {out}" if out else ""
    return deferred(
        f"the {what} is complete; finishing it first",
        kept=f"the {what} was complete: printed{where}",
    )
