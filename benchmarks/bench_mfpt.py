"""Issue 13 / 26 benchmark: the Byl-Tedrake MFPT chain of the paper's
controller on compass_disc, its one-step simulations in compiled batches
(``closedloop/batch.py``, threads) against one Python-driven walk at a time
(``analysis.mfpt.one_step``, the path of issue 13).

* the docs' mesh (``docs/terrain.md``: 5 vertices per axis of (b, c) x 11
  height nodes, footholds N(0, (9 mm)^2), 1.5 % of the leg): the chain
  (every one-step simulation and threshold bisection, the eigen-solve) on 2
  threads; target < 10 s;
* the 10^4-cell mesh: 23^2 vertices x 20 height nodes = 10,580 states x 20
  next heights = 211,600 one-step simulations (plus the bisections),
  footholds N(0, (6 mm)^2), 2 threads, measured; target < 120 s;
* side by side in this process on a reduced mesh (5^2 x 20): the batched
  path's throughput against one walk at a time (a ratio, valid on a loaded
  machine), 2 threads against 1, and against the batches as they were before
  (``--old``: every walk integrated on its own, crawling through the law's
  jumps: ``batch.SHARED`` and ``batch.SWITCHING`` off), with both MFPTs;
* side by side on the reduced mesh, 1 thread: the chain's Python side on
  arrays (``analysis.mfpt.VECTORIZED``, :data:`batch.CHUNK` = 512 walks a
  compiled call) against its loops as they were (state by state, landing
  by landing, 64 walks a call): wall and CPU time, the time outside the
  compiled batches (``one_steps``) and the rows, equal bit for bit.

    python benchmarks/bench_mfpt.py           # docs mesh, ratios, and the 10^4-cell mesh
    python benchmarks/bench_mfpt.py --quick   # without the 10^4-cell mesh
    python benchmarks/bench_mfpt.py --old     # also the 10^4-cell mesh the old way
    python benchmarks/bench_mfpt.py --full    # the 10^4-cell mesh only
    python benchmarks/bench_mfpt.py --full --loops   # and with the Python loops as before

The machine's load average is printed with the numbers: the absolute times
mean something only on a quiet machine.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time

import numpy as np

from _common import report
from discwalker.analysis.mfpt import AxesChart, Mesh, chain_mfpt, chain_rows, one_step
from discwalker.app.experiment import Experiment
from discwalker.app.mfpt import _setup, mfpt_study, transitions

#: the docs' mesh and roughness (docs/terrain.md, make_terrain.py)
DOCS_N, DOCS_SAMPLES, DOCS_STD = 5, 11, 0.009
#: the 10^4-cell mesh: 23^2 x 20 heights = 10,580 states, 20 next heights each
FULL_N, SAMPLES, STD = 23, 20, 0.006
REDUCED_N = 5
TARGET_DOCS_S = 10.0
TARGET_FULL_S = 120.0


@contextlib.contextmanager
def old_batches():
    """The batches as they were before (each walk its own integration, no
    switching surfaces)."""
    from discwalker.closedloop import batch

    saved = batch.SHARED, batch.SWITCHING
    batch.SHARED = batch.SWITCHING = False
    try:
        yield
    finally:
        batch.SHARED, batch.SWITCHING = saved


@contextlib.contextmanager
def python_loops():
    """The chain's Python side as it was: state by state, landing by landing
    (``mfpt.VECTORIZED`` off), 64 walks a compiled call."""
    from discwalker.analysis import mfpt
    from discwalker.closedloop import batch

    saved = mfpt.VECTORIZED, batch.CHUNK
    mfpt.VECTORIZED, batch.CHUNK = False, 64
    try:
        yield
    finally:
        mfpt.VECTORIZED, batch.CHUNK = saved


def timed_batches(func):
    """``(result, wall, cpu, wall inside one_steps)`` of ``func()``."""
    from discwalker.closedloop import batch

    inner = [0.0]
    orig = batch.one_steps

    def one_steps(*a, **k):
        t0 = time.perf_counter()
        try:
            return orig(*a, **k)
        finally:
            inner[0] += time.perf_counter() - t0

    batch.one_steps = one_steps
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        out = func()
        return out, time.perf_counter() - t0, time.process_time() - c0, inner[0]
    finally:
        batch.one_steps = orig


def _box(walker, std):
    d = mfpt_study(walker, std, mesh=3, samples=2, trials=20, cap=200)["mesh"]
    return tuple((float(a), float(b)) for a, b in d["box"]), d["axes"]


def _docs_and_reduced(walker, loop, chart, box6, ax6, rows, out):
    """The docs' mesh (2 threads) and the reduced mesh's side-by-side rows."""
    # the docs' mesh: the whole chain, 2 threads
    box, axes = _box(walker, DOCS_STD)
    ax = (np.array(axes["centre"]), np.array(axes["M"]))
    docs = Mesh(DOCS_N, box, DOCS_STD, DOCS_SAMPLES)
    transitions(walker, Mesh(3, box, DOCS_STD, 3), 2, loop, chart, ax)  # warm the compiled code
    t0 = time.perf_counter()
    r = transitions(walker, docs, 2, loop, chart, ax)
    ch = chain_mfpt(r, docs.cells, docs.start(np.zeros(2), 0.0))
    td = time.perf_counter() - t0
    rows.append(
        (
            f"docs' mesh {DOCS_N}^2 x {DOCS_SAMPLES} ({docs.cells} states), chain, 2 threads",
            f"{td:7.2f} s (MFPT {ch.mfpt_steps:.4g} steps; target < {TARGET_DOCS_S:.0f} s: "
            f"{'MET' if td < TARGET_DOCS_S else 'NOT MET'})",
        )
    )
    out["docs_s"] = td
    # side by side on a reduced mesh: batched (1, 2 threads) against one walk at a time
    small = Mesh(REDUCED_N, box6, STD, SAMPLES)
    t0 = time.perf_counter()
    transitions(walker, small, 1, loop, chart, ax6)
    t1 = time.perf_counter() - t0
    t0 = time.perf_counter()
    transitions(walker, small, 2, loop, chart, ax6)
    t2 = time.perf_counter() - t0
    start6 = small.start(np.zeros(2), 0.0)
    m_new = chain_mfpt(transitions(walker, small, 1, loop, chart, ax6), small.cells, start6)
    with old_batches():
        t0 = time.perf_counter()
        r_old = transitions(walker, small, 1, loop, chart, ax6)
        to = time.perf_counter() - t0
    m_old = chain_mfpt(r_old, small.cells, start6)
    # the Python side on arrays against its loops as they were, 1 thread each
    run = lambda: transitions(walker, small, 1, loop, chart, ax6)  # noqa: E731
    with python_loops():
        r_loops, wl, cl, il = timed_batches(run)
    r_arr, wa, ca, ia = timed_batches(run)
    rows += [
        (
            "reduced mesh, Python loops as before: wall, CPU, outside one_steps",
            f"{wl:7.2f} s, {cl:7.2f} s, {wl - il:6.2f} s",
        ),
        (
            "reduced mesh, Python side on arrays: wall, CPU, outside one_steps",
            f"{wa:7.2f} s, {ca:7.2f} s, {wa - ia:6.2f} s",
        ),
        (
            "arrays against loops (wall, CPU, outside one_steps)",
            f"{wl / wa:7.2f}x, {cl / ca:.2f}x, {(wl - il) / max(wa - ia, 1e-9):.1f}x; "
            f"rows {'equal bit for bit' if r_arr == r_loops else 'DIFFER'}",
        ),
    ]
    out.update(loops_s=wl, arrays_s=wa, loops_py_s=wl - il, arrays_py_s=wa - ia)
    ac = AxesChart(chart, *ax6)
    t0 = time.perf_counter()
    chain_rows(small, range(small.cells), ac.state, lambda x, d: one_step(loop, ac, x, d))
    tw = time.perf_counter() - t0
    rows += [
        (f"reduced mesh {small.cells} x {SAMPLES}, one walk at a time", f"{tw:7.2f} s"),
        (f"reduced mesh {small.cells} x {SAMPLES}, old batches, 1 thread", f"{to:7.2f} s"),
        (f"reduced mesh {small.cells} x {SAMPLES}, batched, 1 thread", f"{t1:7.2f} s"),
        (f"reduced mesh {small.cells} x {SAMPLES}, batched, 2 threads", f"{t2:7.2f} s"),
        ("batched (1 thread) against one walk at a time", f"{tw / t1:7.2f}x"),
        ("batched against the old batches (1 thread each)", f"{to / t1:7.2f}x"),
        (
            "reduced mesh MFPT: batched, old batches",
            f"{m_new.mfpt_steps:.6g}, {m_old.mfpt_steps:.6g} steps "
            f"({(m_new.mfpt_steps / m_old.mfpt_steps - 1) * 100:+.3f} %)",
        ),
        ("2 threads against 1", f"{t1 / t2:7.2f}x"),
    ]
    out.update(walk_s=tw, old_s=to, batch1_s=t1, batch2_s=t2)
    out.update(mfpt_small=m_new.mfpt_steps, mfpt_small_old=m_old.mfpt_steps)


def main(
    full: bool = True, old: bool = False, only_full: bool = False, loops: bool = False
) -> dict:
    walker = Experiment.from_values({})
    _, _, loop, chart, _ = _setup(walker)
    load = os.getloadavg()
    rows = [("load average (1, 5, 15 min) at start", ", ".join(f"{v:.1f}" for v in load))]
    out = {"load": load}
    box6, axes6 = _box(walker, STD)
    ax6 = (np.array(axes6["centre"]), np.array(axes6["M"]))
    if not only_full:
        _docs_and_reduced(walker, loop, chart, box6, ax6, rows, out)
    else:  # warm the compiled code and the chart's landings at the 20 heights
        transitions(walker, Mesh(2, box6, STD, SAMPLES), 2, loop, chart, ax6)
    if full:
        big = Mesh(FULL_N, box6, STD, SAMPLES)
        start = big.start(np.zeros(2), 0.0)

        def run():
            r = transitions(walker, big, 2, loop, chart, ax6)
            return r, chain_mfpt(r, big.cells, start)

        (r_full, ch), tf, cf, inner = timed_batches(run)
        rows.append(
            (
                f"10^4-cell mesh {FULL_N}^2 x {SAMPLES} = {big.cells} states x {SAMPLES}, "
                "2 threads, MEASURED",
                f"{tf:7.1f} s wall, {cf:6.1f} s CPU, {tf - inner:5.1f} s outside one_steps "
                f"(MFPT {ch.mfpt_steps:.6g}; target < {TARGET_FULL_S:.0f} s: "
                f"{'MET' if tf < TARGET_FULL_S else 'NOT MET'}; load now "
                f"{os.getloadavg()[0]:.1f})",
            )
        )
        if loops:
            with python_loops():
                (r_loops, chl), tl, cl, il = timed_batches(run)
            rows.append(
                (
                    "10^4-cell mesh, the Python loops as before, 2 threads, MEASURED",
                    f"{tl:7.1f} s wall, {cl:6.1f} s CPU, {tl - il:5.1f} s outside one_steps "
                    f"(MFPT {chl.mfpt_steps:.6g}; arrays {tl / tf:.2f}x wall, {cl / cf:.2f}x "
                    f"CPU; load now {os.getloadavg()[0]:.1f}; rows "
                    f"{'equal bit for bit' if r_loops == r_full else 'DIFFER'})",
                )
            )
            out.update(full_loops_s=tl, full_loops_cpu_s=cl)
        out["full_cpu_s"] = cf
        out["full_s"] = tf
        if old:
            with old_batches():
                t0 = time.perf_counter()
                r = transitions(walker, big, 2, loop, chart, ax6)
                cho = chain_mfpt(r, big.cells, big.start(np.zeros(2), 0.0))
                tfo = time.perf_counter() - t0
            rows.append(
                (
                    "10^4-cell mesh, the old batches, 2 threads, MEASURED",
                    f"{tfo:7.1f} s (MFPT {cho.mfpt_steps:.6g}; batched {ch.mfpt_steps:.6g}; "
                    f"{tfo / tf:.2f}x)",
                )
            )
            out["full_old_s"] = tfo
    rows.append(("load average at the end", ", ".join(f"{v:.1f}" for v in os.getloadavg())))
    report("MFPT chain of the paper's controller (compiled batches of one-step walks)", rows)
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    main(
        full="--quick" not in args,
        old="--old" in args,
        only_full="--full" in args,
        loops="--loops" in args,
    )
