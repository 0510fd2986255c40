"""The scripts in examples/ run as a user would run them, and say what they claim."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(name: str) -> str:
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=600
    )
    assert res.returncode == 0, res.stderr
    return res.stdout


@pytest.mark.slow
def test_walk_from_rest_converges_to_the_nominal_period():
    out = run("walk_from_rest.py")
    k, last, nominal = re.search(
        r"converged at step (\d+), last period ([\d.]+) s \(nominal ([\d.]+) s\)", out
    ).groups()
    assert int(k) <= 4 and abs(float(last) - float(nominal)) < 1e-3


@pytest.mark.slow
def test_poincare_example_numeric_equals_closed_form():
    out = run("poincare_eigenvalues.py")
    num = re.search(r"numeric\s*: \[(.*?)\]", out, re.S).group(1)
    cf = re.search(r"closed form : \[(.*?)\]", out, re.S).group(1)
    # equal to the 6 printed decimals (numerically: a round-off eigenvalue
    # prints as "0." or "-0." depending on the LAPACK build)
    a, b = (np.array([float(v) for v in x.split()]) for x in (num, cf))
    assert a.shape == b.shape and np.abs(a - b).max() <= 1.5e-6, (num, cf)


def test_passive_example_is_stable():
    out = run("passive_compass_gait.py")
    rho = float(re.search(r"spectral_radius=([\d.]+)", out).group(1))
    assert 0 < rho < 1


@pytest.mark.slow
def test_model_error_example_regulation_brings_the_disc_to_rest():
    out = run("model_error_robustness.py")
    speeds = [float(v) for v in re.findall(r"last mean disc speed ([-+\d.]+) rad/s", out)]
    assert len(speeds) == 2 and abs(speeds[0]) > 0.1 and abs(speeds[1]) < 1e-3
