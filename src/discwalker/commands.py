"""Subcommands beyond ``robots``: each imports its heavy modules lazily."""

from __future__ import annotations


def register(sub) -> None:
    """Add the subcommands to the ``discwalker`` parser."""
