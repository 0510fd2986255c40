"""Figure workers (``viz/workers.py``): processes forked before a walk
is simulated that draw its figures.  They must give what drawing in-process
gives, in order, raise a job's error in the caller, survive a lost worker,
and step aside where forking is not safe.  Each check runs in a fresh
interpreter, as the command does (a test process may hold other threads,
where the workers rightly refuse to fork)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from PIL import Image

from discwalker.viz import workers as figure_workers


def fresh(code: str, **env) -> dict:
    """Run ``code`` in a new interpreter; it prints one JSON line."""
    res = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env={**os.environ, "DISCWALKER_QUIET": "1", **env},
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


needs_fork = pytest.mark.skipif(
    not sys.platform.startswith("linux") or len(os.sched_getaffinity(0)) < 2,
    reason="figure workers run on Linux with two or more CPUs",
)


@needs_fork
def test_workers_answer_in_order_raise_a_jobs_error_and_outlive_a_lost_worker():
    d = fresh(
        """
        import json, os, signal
        from discwalker.viz.workers import FigureWorkers
        out = {}
        with FigureWorkers(2) as w:
            out["workers"] = len(w.conns)
            # three jobs on two workers: the third waits for a free one
            out["roots"] = w.map("math:sqrt", [(4.0,), (9.0,), (16.0,)])
            try:
                w.map("math:sqrt", [(-1.0,)])
            except ValueError as exc:
                out["error"] = str(exc)
            os.kill(w._pid, signal.SIGKILL)  # the first worker dies
            out["after_loss"] = w.map("math:sqrt", [(25.0,), (36.0,)])
            out["left"] = len(w.conns)
        print(json.dumps(out))
        """
    )
    assert d["workers"] == 2 and d["roots"] == [2.0, 3.0, 4.0]
    assert d["error"] == "math domain error"
    # the job sent to the dead worker was done here; the workers were closed
    assert d["after_loss"] == [5.0, 6.0] and d["left"] == 0


def test_without_workers_the_same_calls_run_in_the_caller(monkeypatch):
    assert figure_workers.FigureWorkers(0).map("math:sqrt", [(4.0,)]) == [2.0]
    monkeypatch.setenv("DISCWALKER_FIGURE_WORKERS", "0")
    assert not figure_workers.available()
    with figure_workers.FigureWorkers(3) as w:
        assert not w and w.map("math:hypot", [(3.0, 4.0)]) == [5.0]


@needs_fork
def test_figures_drawn_by_workers_equal_those_drawn_in_the_caller(tmp_path):
    """The same walk's figures from three workers and from the caller: the
    same files, pixel for pixel; matplotlib is imported only by the workers."""
    d = fresh(
        f"""
        import json, sys
        import numpy as np
        from discwalker.viz.workers import FigureWorkers
        workers = FigureWorkers(3)
        import discwalker as dw
        from discwalker.closedloop.loop import ClosedLoop
        from discwalker.control.controllers import PaperController
        from discwalker.viz.walk_plot import write_walk_figures
        r = dw.load_robot("compass_disc")
        g = dw.design_gait(r, step_angle=np.radians(12))  # the shipped paper's gait
        loop = ClosedLoop(r, PaperController(r, g, beta0=4.5, gamma=0.35).blocks())
        tr = loop.simulate(np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0], steps=3)
        with workers:
            a = write_walk_figures(tr, r, {str(tmp_path / "a")!r}, gait=g, workers=workers)
        parent_has_mpl = "matplotlib" in sys.modules
        b = write_walk_figures(tr, r, {str(tmp_path / "b")!r}, gait=g)
        print(json.dumps({{"a": [str(p) for p in a], "b": [str(p) for p in b],
                           "mpl": parent_has_mpl}}))
        """
    )
    assert not d["mpl"]
    names = [os.path.basename(p) for p in d["a"]]
    assert names == [os.path.basename(p) for p in d["b"]]
    assert names == [f"{n}.{e}" for n in ("states", "motion", "effort") for e in ("png", "svg")]
    for pa, pb in zip(d["a"], d["b"], strict=True):
        if pa.endswith(".png"):
            ia, ib = np.asarray(Image.open(pa)), np.asarray(Image.open(pb))
            assert ia.shape == ib.shape and np.array_equal(ia, ib), pa
        else:  # (ids and the date differ between any two SVGs of a figure)
            sa, sb = open(pa).read(), open(pb).read()
            for tag in ("<text", "<path", "<g "):
                assert sa.count(tag) == sb.count(tag) > 0, (pa, tag)
