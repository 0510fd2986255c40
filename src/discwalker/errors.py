"""Exceptions of discwalker.

Every error a user can cause derives from :class:`DiscwalkerError`; the CLI
prints its message on one line and exits with :attr:`DiscwalkerError.exit_code`.

* :class:`InputError` (exit code 2): bad input -- a malformed robot file, an
  unknown option value, an argument out of range.  The message names the
  field or argument, the value given and what is allowed.
* :class:`DesignError` (exit code 2): a gait request that has no solution;
  the message names the condition that fails and what would help.

A robot that falls, slips or exceeds a limit is not an exception: the
simulation reports it in its status (``Trajectory.status``) and the CLI exits
with code 1 after writing the results.
"""

from __future__ import annotations


class DiscwalkerError(Exception):
    """Base class of every error discwalker raises on purpose."""

    exit_code = 2


class InputError(DiscwalkerError, ValueError):
    """Bad user input: names the field/argument, the value and what is allowed."""

    exit_code = 2


class DesignError(DiscwalkerError):
    """No gait satisfies the request; the message says which condition fails."""

    exit_code = 2


def read_input_file(path, what: str, fmt: str) -> str:
    """The text of a user's ``what`` file (robot, gait, experiment) in format
    ``fmt`` (TOML, JSON); an unreadable or binary file is an :class:`InputError`.
    A UTF-8 byte-order mark (as some Windows editors write) is dropped."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text ({fmt}) {what} file") from None
