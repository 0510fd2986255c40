"""What a user waits for: warm timings of the tour's commands (issue 14).

Each command runs twice in a temporary directory (the first run fills the
caches: compiled kernels, the designed gait and its figure); the second is
timed, next to the baseline of the same command with ``--no-cache`` (the
gait designed anew, as every command did before the gait cache).  Targets:
design of a cached gait < 1 s, simulate 50 steps with figures < 2 s,
poincare < 2 s, compare < 5 s, gains < 15 s.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from _common import report

COMMANDS = {
    "design": (["design", "--out", "{d}/g.json", "--force"], 1.0),
    "simulate 50 steps + figures": (
        ["simulate", "--steps", "50", "--out", "{d}/w", "--force"],
        2.0,
    ),
    "poincare": (["poincare"], 2.0),
    "compare": (["compare"], 5.0),
    "gains": (["gains", "--out", "{d}/gains", "--force"], 15.0),
}


def _time(args, d) -> float:
    argv = [sys.executable, "-m", "discwalker.cli", *(a.format(d=d) for a in args)]
    t0 = time.perf_counter()
    subprocess.run(
        argv, check=True, capture_output=True, env={**os.environ, "DISCWALKER_QUIET": "1"}
    )
    return time.perf_counter() - t0


def main():
    rows = []
    out = {}
    with tempfile.TemporaryDirectory() as d:
        for name, (args, target) in COMMANDS.items():
            _time(args, d)  # warm the caches
            warm = _time(args, d)
            base = _time([*args, "--no-cache"], d)
            out[name] = warm
            ok = "MET" if warm < target else "NOT MET"
            rows.append(
                (
                    name,
                    f"{warm:6.2f} s (no gait cache {base:6.2f} s; target < {target:g} s: {ok})",
                )
            )
    report("warm CLI commands (the README tour)", rows)
    return out


if __name__ == "__main__":
    main()
