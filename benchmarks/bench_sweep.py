"""Issue 6 benchmark: a 100 x 100 basin map of compass_disc with 20 steps per
run (10,000 simulations) on the local Dask cluster, and the throughput of 2
workers against 1 on the same sub-grid.  Targets: the map within 2 minutes on
a 2-core machine; 2 workers >= 1.7x the throughput of 1."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

from _common import report
from discwalker.app.experiment import Experiment
from discwalker.app.sweeps import run_sweep


def spec_for(n: int, ideal: bool) -> dict:
    exp = Experiment.from_values({"steps": 20, "ideal_ground": ideal})
    model = exp.model()
    gait = exp.gait(model)
    d = gait.to_dict()
    d["info"] = {k: gait.info[k] for k in ("S_range", "period")}
    return {
        "kind": "basin",
        "experiment": {k: v for k, v in exp.to_dict().items() if k != "gait"},
        "gait": d,
        "steps": 20,
        "grid": {"mode": "rest", "nx": n, "ny": n, "x": [-20.0, 0.0], "y": [-45.0, -5.0]},
    }


def timed(spec, workers) -> tuple[float, int]:
    tmp = Path(tempfile.mkdtemp(prefix="dwbench"))
    try:
        t0 = time.perf_counter()
        res = run_sweep(spec, tmp, workers=workers, progress=False)
        return time.perf_counter() - t0, len(res.rows)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main() -> dict:
    rows = []
    out = {}
    for ideal in (False, True):
        t, n = timed(spec_for(100, ideal), 2)
        label = "ideal ground (every valid start walks)" if ideal else "with friction checks"
        rows.append(
            (
                f"100x100 basin, 2 workers, {label}",
                f"{t:6.1f} s for {n} runs (target <= 120 s: {'MET' if t <= 120 else 'NOT MET'})",
            )
        )
        out[f"basin_s_{'ideal' if ideal else 'friction'}"] = t
    spec = spec_for(40, True)
    t1, n1 = timed(spec, 1)
    t2, n2 = timed(spec, 2)
    ratio = (n2 / t2) / (n1 / t1)
    rows.append(("40x40 sub-grid, 1 worker", f"{n1 / t1:7.1f} runs/s"))
    rows.append(("40x40 sub-grid, 2 workers", f"{n2 / t2:7.1f} runs/s"))
    rows.append(
        (
            "throughput ratio 2 vs 1",
            f"{ratio:7.2f}x (target >= 1.7x: {'MET' if ratio >= 1.7 else 'NOT MET'})",
        )
    )
    report("basin sweeps on a local Dask cluster (includes cluster start-up)", rows)
    out["throughput_ratio"] = ratio
    return out


if __name__ == "__main__":
    main()
