"""Run every benchmark and print their tables: ``python benchmarks/run.py``.

Each benchmark times our compiled code against a plain baseline in the same
process and prints the ratio next to the issue's target.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

BENCHMARKS = [
    "bench_dynamics",
    "bench_passive",
    "bench_closed_loop",
    "bench_mujoco",
    "bench_sampled",
    "bench_estimation",
    "bench_envelope",
    "bench_size",
    "bench_rabbit",
    "bench_export",
    "bench_sweep",
    "bench_mfpt",
    "bench_cli",
    "bench_animation",
    "bench_first_use",
    "bench_blas_threads",
]

if __name__ == "__main__":
    names = sys.argv[1:] or BENCHMARKS
    for name in names:
        importlib.import_module(name).main()
