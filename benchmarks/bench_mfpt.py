"""Issue 13 benchmark: the Byl-Tedrake MFPT of the paper's controller on
compass_disc (footholds N(0, (6 mm)^2), 1% of the leg) with a mesh of at
least 10^4 cells (states: vertices of (b, c) times 20 height nodes) and 20
terrain samples per cell (2 x 10^5 one-step simulations).  Target: under 10
minutes on the 2-core machine; also reported: the cost of one one-step
simulation (impact + one step, serial) and the
throughput of 2 Dask workers against 1 on the same reduced mesh.

    python benchmarks/bench_mfpt.py           # reduced mesh, 1 and 2 workers; extrapolates
    python benchmarks/bench_mfpt.py --full    # also the full mesh on 2 workers (~10 min)

Without ``--full`` the full-size time is an extrapolation from the 2-worker
throughput on the reduced mesh, and the table says so.
"""

from __future__ import annotations

import sys
import time

from _common import report
from discwalker.analysis.mfpt import Mesh
from discwalker.app.experiment import Experiment
from discwalker.app.mfpt import _setup, mfpt_study, transitions

STD = 0.006
SAMPLES = 20
#: vertices per axis of (b, c): 23^2 x 20 heights = 10,580 cells
FULL_N = 23
#: the reduced mesh timed with 1 and 2 workers: 5^2 x 20 = 500 cells, 10,000 simulations
REDUCED_N = 5
TARGET_S = 600.0


def mesh_of(n: int, box) -> Mesh:
    return Mesh(n, tuple((float(a), float(b)) for a, b in box), STD, SAMPLES)


def timed(walker, mesh, workers, loop=None, chart=None) -> tuple[float, int]:
    t0 = time.perf_counter()
    rows = transitions(walker, mesh, workers, loop, chart)
    return time.perf_counter() - t0, len(rows) * mesh.n_dh


def main(full: bool = False) -> dict:
    walker = Experiment.from_values({})
    box = mfpt_study(walker, STD, mesh=3, samples=2, trials=20, cap=200)["mesh"]["box"]
    _, _, loop, chart, _ = _setup(walker)
    small = mesh_of(REDUCED_N, box)
    timed(walker, mesh_of(3, box), 1, loop, chart)  # warm the compiled code
    t1, n1 = timed(walker, small, 1, loop, chart)
    t2, n2 = timed(walker, small, 2)
    t0 = time.perf_counter()
    from discwalker.app.sweeps import _client

    client, cluster = _client(2, None)
    client.close()
    if cluster is not None:
        cluster.close()
    start_up = time.perf_counter() - t0
    cost = t1 / n1
    ratio = (n2 / t2) / (n1 / t1)
    ratio_run = (n2 / max(t2 - start_up, 1e-9)) / (n1 / t1)
    n_full = FULL_N**2 * SAMPLES * SAMPLES
    rows = [
        ("one-step simulation (1 worker, serial)", f"{cost * 1e3:7.2f} ms"),
        (f"reduced mesh {small.cells} cells x {SAMPLES}, 1 worker", f"{t1:7.1f} s ({n1} sims)"),
        (f"reduced mesh {small.cells} cells x {SAMPLES}, 2 workers", f"{t2:7.1f} s ({n2} sims)"),
        ("throughput ratio 2 vs 1 (incl. cluster start-up)", f"{ratio:7.2f}x"),
        ("Dask cluster start-up + close (2 workers)", f"{start_up:7.1f} s"),
        ("throughput ratio 2 vs 1 (start-up subtracted)", f"{ratio_run:7.2f}x"),
    ]
    est = start_up + n_full * cost / ratio_run
    rows.append(
        (
            f"full mesh {FULL_N**2 * SAMPLES} cells x {SAMPLES} = {n_full} sims, 2 workers",
            f"{est:7.0f} s EXTRAPOLATED (start-up + sims x one-step cost / ratio; target < "
            f"{TARGET_S:.0f} s: {'MET' if est < TARGET_S else 'NOT MET'} if it scales)",
        )
    )
    rows.append(("the same, serial (1 worker)", f"{n_full * cost:7.0f} s EXTRAPOLATED"))
    out = {"one_step_ms": cost * 1e3, "ratio": ratio_run, "full_extrapolated_s": est}
    if full:
        tf, nf = timed(walker, mesh_of(FULL_N, box), 2)
        rows.append(
            (
                "full mesh, 2 workers, measured",
                f"{tf:7.0f} s ({nf} sims; target < {TARGET_S:.0f} s: "
                f"{'MET' if tf < TARGET_S else 'NOT MET'})",
            )
        )
        out["full_s"] = tf
    report("MFPT transitions of the paper's controller (Markov chain, local Dask cluster)", rows)
    return out


if __name__ == "__main__":
    main(full="--full" in sys.argv[1:])
