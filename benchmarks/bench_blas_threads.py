"""OpenBLAS's idle threads (``discwalker/blas.py``): a fresh gait design with
``OPENBLAS_THREAD_TIMEOUT=4`` (what ``import discwalker`` sets) against
OpenBLAS's default (``28``: an idle thread spins for 2**28 cycles before it
sleeps), alone and two at once (two test workers or two Dask workers on a
2-core machine).

Each design runs in a fresh process (OpenBLAS reads the variable when numpy
loads it) with the robot's kernels already compiled (a warm-up run first);
the gait cache is bypassed (``gait.design.design_gait``: SLSQP anew).  The
designs must be the same to the last bit under both settings (the check
below fails otherwise).  Target: no slower alone; less CPU; faster two at once.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

from _common import report

DESIGN = r"""
import hashlib, json, sys, time
import numpy as np
import discwalker as dw
from discwalker.gait.design import design_gait
r = dw.load_robot(sys.argv[1])
t, c = time.perf_counter(), time.process_time()
g = design_gait(r, step_angle=np.radians(float(sys.argv[2])))
wall, cpu = time.perf_counter() - t, time.process_time() - c
digest = hashlib.sha256(json.dumps(g.to_dict(), sort_keys=True).encode()).hexdigest()
print(json.dumps({"wall": wall, "cpu": cpu, "digest": digest}))
"""

CASES = (("torso_disc", "13"), ("compass_disc", "12"))


def _start(timeout: str, robot: str, deg: str) -> subprocess.Popen:
    env = {**os.environ, "OPENBLAS_THREAD_TIMEOUT": timeout}
    return subprocess.Popen(
        [sys.executable, "-c", DESIGN, robot, deg], stdout=subprocess.PIPE, text=True, env=env
    )


def _results(procs) -> list[dict]:
    out = []
    for p in procs:
        stdout, _ = p.communicate()
        if p.returncode:
            raise SystemExit(f"a design failed (exit {p.returncode})")
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def main() -> None:
    for robot, deg in CASES:  # warm-up: the kernels compiled, not timed
        _results([_start("4", robot, deg)])
    rows, digests = [], {}
    for timeout in ("28", "4"):
        alone = _results([_start(timeout, *CASES[0])])[0]
        t0 = time.perf_counter()
        pair = _results([_start(timeout, robot, deg) for robot, deg in CASES])
        both = time.perf_counter() - t0
        digests[timeout] = [alone["digest"]] + [r["digest"] for r in pair]
        rows += [
            (
                f"timeout {timeout:>2}: {CASES[0][0]} alone",
                f"{alone['wall']:6.2f} s wall, {alone['cpu']:6.2f} s CPU",
            ),
            (
                f"timeout {timeout:>2}: both at once",
                f"{both:6.2f} s (the slower process, start to end); CPU "
                + ", ".join(f"{r['cpu']:.2f}" for r in pair)
                + " s",
            ),
        ]
    same = digests["28"] == digests["4"]
    rows.append(("the designs bit for bit", "the same" if same else "DIFFERENT"))
    report("OpenBLAS idle threads: OPENBLAS_THREAD_TIMEOUT 28 (default) vs 4", rows)
    if not same:
        raise SystemExit("the thread timeout changed a design's result")


if __name__ == "__main__":
    main()
