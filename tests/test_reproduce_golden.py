"""``discwalker reproduce`` gives the same key figures as the recorded run.

Golden copy: ``tests/data/reproduce_golden.json`` (its ``_source`` says where
it came from).  Tolerance: 1e-10 relative to ``max(1, |golden|)``, i.e. 1e-10
absolute for the small figures (eigenvalues, residual shape errors, disc
speeds) and 1e-10 relative for the large ones (torques).

How far that is honestly reproducible: everything after the gait design is
this project's compiled code (no BLAS in the loop), bit for bit across
processes, fresh compile caches and numba's CPU target; the Poincare analysis
adds LAPACK round-off (1e-15).  The design itself (SLSQP) is not: its stopping
point moves with the BLAS build's rounding (7.5e-6 in period between an Intel
and an AMD machine, more with one BLAS thread) and every later figure follows
it.  The reproduction therefore runs on the shipped reference gait
(``app/gait_cache.py``, "Reference gaits"; a fresh design is compared with it
in ``tests/test_gait_cache.py``), and the figures hold to 1e-10 on any
machine.  ``--no-cache`` would redesign and is not what this test runs.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

GOLDEN = Path(__file__).parent / "data" / "reproduce_golden.json"
TOL = 1e-10

CONDITION = (
    "(on the shipped reference gait of compass_disc: a difference here is a change of the code "
    "after the design, or of the reference gait itself; see the module docstring)"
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
    # the paper's runs (ideal actuators); the same runs with the motors beside them
    ideal = {k for k in summary["runs"] if not k.endswith("_motors")}
    assert set(golden["runs"]) == ideal
    assert {f"{k}_motors" for k in ideal} == set(summary["runs"]) - ideal
    assert all(summary["runs"][k]["actuators"] == "ideal" for k in ideal)
    bad = list(differences(golden, summary))
    assert not bad, "\n".join(["reproduce differs from the golden copy " + CONDITION, *bad])


@pytest.mark.slow
def test_reproduce_runs_and_reports(reproduce_command):
    """The command (``discwalker reproduce --no-animation``): exit 0, the
    summary's walks, the printed report and the files it names."""
    out, s, res = reproduce_command
    a = s["runs"]["a_exact_model"]
    assert a["ok"] and a["steps"] == 50 and a["converged_at_step"] <= 4
    assert all(r["ok"] for r in s["runs"].values())
    assert abs(s["runs"]["c_errors_with_disc_regulation"]["final_mean_disc_speed"]) < 1e-6
    assert s["poincare"]["spectral_radius"] < 1
    assert "Poincare eigenvalues" in res.stdout and str(out) in res.stdout
    for f in ("gait.png", "a_exact_model/states.png", "claims.md", "manifest.json"):
        assert (out / f).exists()
