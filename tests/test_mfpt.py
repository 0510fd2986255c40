"""Mean first-passage time on rough ground (analysis/mfpt.py, app/mfpt.py,
``discwalker mfpt``): the Markov chain against Monte Carlo, flat ground, bad input."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from discwalker.analysis.mfpt import Mesh, chain_mfpt
from discwalker.app.experiment import Experiment
from discwalker.app.mfpt import mfpt_study
from discwalker.errors import InputError


def test_chain_of_a_known_absorbing_walk():
    """Two transient states, each failing with probability p per step:
    lambda_2 = 1 - p, MFPT = 1/p; no failure: unbounded."""
    p = 0.05
    rows = [(0, [1, -1], [1 - p, p]), (1, [0, -1], [1 - p, p])]
    r = chain_mfpt(rows, 2, 0)
    assert r.lambda2 == pytest.approx(1 - p) and r.mfpt_steps == pytest.approx(1 / p)
    assert chain_mfpt([(0, [1], [1.0]), (1, [0], [1.0])], 2, 0).mfpt_steps == np.inf


def test_mesh_cells_and_height_rule():
    m = Mesh(4, np.linspace(-1, 1, 5), np.linspace(-1, 1, 5), 0.002)
    assert m.cells == 64
    for i in (0, 17, 63):
        assert m.index(*m.centre(i)) == i
    h, w = m.dh_samples(24)
    assert w.sum() == pytest.approx(1) and h.min() < -4 * 0.002 * 0.9


def test_markov_chain_mfpt_lies_in_the_monte_carlo_interval():
    """At 2.5 mm (MFPT about 40 steps) with a coarse mesh (5 cells per axis
    of (b, c, dh), 125 cells, 24 heights per cell) the chain's MFPT lies in
    the 95% interval of 40 seeded walks from the orbit."""
    d = mfpt_study(Experiment.from_values({}), 0.0025, mesh=5, samples=24, trials=40, cap=300)
    mc = d["monte_carlo"]
    assert mc["capped"] == 0 and mc["trials"] == 40
    assert 20 <= mc["mean"] <= 200
    lo, hi = mc["ci95"]
    assert lo <= d["mfpt_steps"] <= hi, d
    assert d["mesh_cells"] == 125 and 0 < d["lambda2"] < 1


def test_flat_ground_mfpt_of_a_stable_controller_is_unbounded():
    d = mfpt_study(Experiment.from_values({}), 0.0, mesh=3, samples=1, trials=2, cap=20)
    assert d["mfpt_steps"] is None and d["lambda2"] == 1.0


@pytest.mark.parametrize("std, mesh, match", [(-0.001, 6, ">= 0"), (0.002, 2, "too coarse")])
def test_bad_mfpt_input(std, mesh, match):
    with pytest.raises(InputError, match=match):
        mfpt_study(Experiment.from_values({}), std, mesh=mesh)


def test_mfpt_cli_bad_input_exits_2_with_one_line():
    for args in (["--terrain-std", "-1"], ["--terrain-std", "0.002", "--mesh", "1"]):
        res = subprocess.run(
            [sys.executable, "-m", "discwalker.cli", "mfpt", *args],
            capture_output=True,
            text=True,
        )
        lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
        assert res.returncode == 2 and len(lines) == 1, res.stderr
