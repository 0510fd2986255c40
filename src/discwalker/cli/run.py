"""``discwalker run FILE``: run an experiment file (TOML) as its command line."""

from __future__ import annotations

from ..errors import InputError, read_input_file

RUNNABLE = ("simulate", "design", "poincare", "compare", "basin", "montecarlo", "gains", "passive")
PATH_KEYS = ("robot", "gait", "out")


def register(sub) -> None:
    """Add ``run`` to the subcommand parsers ``sub``."""
    rn = sub.add_parser("run", help="run an experiment file (TOML)")
    rn.add_argument("file", help="experiment TOML file: command = ... and options")
    rn.set_defaults(func=run)


def experiment_argv(path, subparsers) -> list[str]:
    """The command line equivalent to an experiment file (see docs/tutorial.md).

    The file holds ``command = "simulate"`` (or another subcommand: required)
    and any of that subcommand's options under their CLI names with ``_`` for
    ``-``; relative paths (a ``robot`` file ending in ``.toml``, ``gait``,
    ``out``) are relative to the file's folder.  Every key and value is
    checked here, so errors name the file and the key.
    ``subparsers``: ``{command: Parser}`` (their ``options`` tables say what
    each command takes).
    """
    import tomllib
    from pathlib import Path

    path = Path(path)
    try:
        data = tomllib.loads(read_input_file(path, "experiment", "TOML"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    if not data:
        raise InputError(
            f"{path}: the experiment file is empty; it needs at least command = "
            f'"simulate" (or one of {", ".join(RUNNABLE)})'
        )
    if "command" not in data:
        raise InputError(f"{path}: missing key 'command'; allowed: {', '.join(RUNNABLE)}")
    command = data.pop("command")
    if command not in RUNNABLE:
        raise InputError(f"{path}: command = {command!r}; allowed: {', '.join(RUNNABLE)}")
    argv = [command]
    actions = subparsers[command].options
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
        if act.nargs != 0 and not isinstance(val, list):
            try:
                if act.type is not None:
                    act.type(str(val))
            except (TypeError, ValueError):
                want = getattr(act.type, "__name__", "a value")
                raise InputError(f"{path}: key {key!r} = {val!r}: expected {want}") from None
            if act.choices and val not in act.choices:
                raise InputError(
                    f"{path}: key {key!r} = {val!r}: allowed {', '.join(map(str, act.choices))}"
                )
        if key in PATH_KEYS and isinstance(val, str):
            if key != "robot" or val.endswith(".toml"):  # else a preset name
                val = str((path.parent / val).resolve())
        flag = "--" + key.replace("_", "-")
        if isinstance(val, bool):
            if val:
                argv.append(flag)
        elif isinstance(val, list):
            argv.append(f"{flag}={','.join(str(v) for v in val)}")
        else:
            argv.append(f"{flag}={val}")  # '=' keeps values like -10,-20 from parsing as flags
    return argv


def run(args) -> int:
    """Carry out ``run``: the experiment file's command line, dispatched by the
    entry point that parsed ``args`` (``args.main``, ``args.parsers``)."""
    return args.main(experiment_argv(args.file, args.parsers), origin=str(args.file))
