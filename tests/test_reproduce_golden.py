"""``discwalker reproduce`` gives the same key figures as before the refactor.

Golden copy: ``tests/data/reproduce_golden.json`` (its ``_source`` says where
it came from: commit 9d3e478, ``discwalker reproduce``).  Tolerance: 1e-10
relative to ``max(1, |golden|)``, i.e. 1e-10 absolute for the small figures
(eigenvalues, residual shape errors, disc speeds) and 1e-10 relative for the
large ones (torques).

How far that is honestly reproducible (measured on the development machine,
December 2026): bit for bit across processes, fresh compile caches and
numba's CPU target (``NUMBA_CPU_NAME=generic``), so 1e-10 holds with margin.
It does *not* hold across BLAS builds: the gait design (an SLSQP optimizer,
``gait/design.py``) stops up to ~5e-5 away in period and 2 N m in peak torque
under another OpenBLAS kernel (``OPENBLAS_CORETYPE=Prescott`` or
``Sandybridge``) or OpenBLAS's single-thread path (``OPENBLAS_NUM_THREADS=1``;
2, 4 and 16 threads agree), and every later figure follows the gait.  The
test therefore states that condition in its failure message rather than
widening the tolerance to hide it.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

GOLDEN = Path(__file__).parent / "data" / "reproduce_golden.json"
TOL = 1e-10

CONDITION = (
    "(the golden figures hold bit for bit on x86-64 with scipy-openblas's Haswell/SkylakeX "
    "kernels and more than one BLAS thread; another BLAS kernel or OPENBLAS_NUM_THREADS=1 "
    "moves the gait design by ~1e-5 and everything after it; see the module docstring)"
)


def differences(golden, got, path=""):
    """Paths where ``got`` differs from ``golden`` by more than TOL * max(1, |golden|)."""
    if isinstance(golden, dict):
        for k, v in golden.items():
            if not k.startswith("_"):
                yield from differences(
                    v, got.get(k) if isinstance(got, dict) else None, f"{path}/{k}"
                )
    elif isinstance(golden, list):
        if not isinstance(got, list) or len(got) != len(golden):
            yield f"{path}: {got!r} instead of {golden!r}"
            return
        for i, (a, b) in enumerate(zip(golden, got, strict=True)):
            yield from differences(a, b, f"{path}[{i}]")
    elif isinstance(golden, bool) or isinstance(golden, int) or golden is None:
        if got != golden:
            yield f"{path}: {got!r} instead of {golden!r}"
    elif not isinstance(got, float) or abs(got - golden) > TOL * max(1.0, abs(golden)):
        yield f"{path}: {got!r} instead of {golden!r}"


def test_differences_finds_what_it_must():
    g = {"a": 1.0, "b": [2, 3.0], "c": {"d": 1e-12}, "_note": "ignored"}
    assert list(differences(g, {"a": 1.0 + 5e-11, "b": [2, 3.0], "c": {"d": 5e-11}})) == []
    got = {"a": 1.0 + 2e-10, "b": [3, 3.0], "c": {"d": None}}
    assert list(differences(g, got)) == [
        f"/a: {1.0 + 2e-10!r} instead of 1.0",
        "/b[0]: 3 instead of 2",
        "/c/d: None instead of 1e-12",
    ]


@pytest.mark.slow
def test_reproduce_gives_the_golden_key_figures(reproduction):
    _, summary = reproduction
    golden = json.loads(GOLDEN.read_text())
    assert set(golden["runs"]) == set(summary["runs"])
    bad = list(differences(golden, summary))
    assert not bad, "\n".join(["reproduce differs from the golden copy " + CONDITION, *bad])
