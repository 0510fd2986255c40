"""Progress notices for long work (first-time code generation and
compilation, sweeps) on stderr; silenced by ``DISCWALKER_QUIET=1``."""

from __future__ import annotations

import os
import sys


def notice(msg: str) -> None:
    """Print ``msg`` on stderr unless ``DISCWALKER_QUIET`` is set."""
    if os.environ.get("DISCWALKER_QUIET"):
        return
    print(f"discwalker: {msg}", file=sys.stderr, flush=True)
