"""The commands' default ``gamma = auto``: docs/gains.md's scaling rule.

What must hold: ``auto`` is the rule ``gamma = beta0 ln(20) / psi_T`` of the
robot's gait (``psi_T`` of the gait equal to the closed form's), except the
paper's 0.35 / 4.5 where that is within 10 % of the rule (``compass_disc``:
exactly 0.35, so its runs are unchanged); a number overrides it; bad values
exit 2 with one line; ``simulate --robot torso_disc`` from its default rest
posture on real ground, with nothing but defaults, walks 50 steps and
converges (the paper's 0.35 does not even leave rest on ideal ground:
docs/start-up.md), printing and reporting the gamma it used.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from conftest import discwalker_cli
from discwalker.analysis import gains as G
from discwalker.app.experiment import AUTO, OPTION_BY_NAME, Experiment, check_values
from discwalker.errors import InputError


def cli(*args):
    return discwalker_cli(*args, timeout=900)


def objects(robot, **values):
    exp = Experiment.from_values({"robot": robot, **values})
    model = exp.model()
    gait = exp.gait(model)
    return exp, model, gait


def test_the_default_is_auto_and_a_number_or_auto_is_accepted():
    assert OPTION_BY_NAME["gamma"].default == AUTO
    assert check_values({"gamma": "auto"}, "f.toml") == {"gamma": AUTO}
    assert check_values({"gamma": " AUTO "}, "f.toml") == {"gamma": AUTO}
    assert check_values({"gamma": 1}, "f.toml") == {"gamma": 1.0}
    with pytest.raises(InputError, match=r"'gamma' = 'fast': expected 'auto' or a number"):
        check_values({"gamma": "fast"}, "f.toml")


def test_compass_disc_keeps_the_papers_gamma_exactly():
    exp, model, gait = objects("compass_disc")
    rule = G.rule_gamma(gait, 4.5)
    # the rule is 5.8 % above the paper's value (docs/gains.md), inside the 10 % band
    assert 0.35 < rule < 0.35 * 1.1
    assert exp.gamma(gait) == (0.35, "paper")
    assert exp.controller(model, gait).gamma == 0.35  # bit for bit: reproduce is unchanged
    # beta0 = 9 keeps the paper's ratio gamma / beta0
    assert Experiment.from_values({"beta0": 9.0}).gamma(gait) == (0.7, "paper")
    assert exp.gamma_line(gait).startswith("gamma = 0.35 (the paper's, within 10 %")


def test_torso_disc_gets_the_rule_and_a_number_overrides_it():
    exp, model, gait = objects("torso_disc")
    ctrl = exp.controller(model, gait)
    # the gait's psi_T is the closed form's (independent computation: Chebyshev
    # antiderivative in analysis/closed_form against Gauss-Legendre here)
    assert G.gait_psi_T(gait) == pytest.approx(G.psi_T(ctrl), rel=1e-10)
    assert ctrl.gamma == pytest.approx(G.suggested_gamma(ctrl, 0.05), rel=1e-10)
    assert ctrl.gamma == pytest.approx(4.5 * np.log(20.0) / G.psi_T(ctrl), rel=1e-12)
    assert exp.gamma(gait)[1] == "scaling rule"
    assert 3e-4 < ctrl.gamma < 2e-3  # about 0.000593 (reference gait): 1/590 of the paper's
    assert exp.gamma_line(gait) == f"gamma = {ctrl.gamma:.3g} (scaling rule, docs/gains.md)"
    # the default contracts b by 20x per step on the closed form's orbit
    assert np.exp(-ctrl.gamma / ctrl.beta0 * G.psi_T(ctrl)) == pytest.approx(0.05, rel=1e-9)
    given = Experiment.from_values({"robot": "torso_disc", "gamma": 0.01})
    assert given.controller(model, gait).gamma == 0.01
    assert given.gamma(gait) == (0.01, "given")
    # the shape gains need no scaling: the paper's Kp, Kv give a stable orbit here
    assert G.spectral_radius(ctrl) < 0.5
    assert G.spectral_radius(replace(ctrl, kp=0.1 * ctrl.kp)) < 1


def test_simulate_torso_disc_with_every_default_walks_and_converges():
    res = cli("simulate", "--robot", "torso_disc", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["status"]["ok"] and len(d["steps"]) == 50
    assert d["gains"]["gamma_source"] == "scaling rule"
    assert d["gains"]["gamma"] == pytest.approx(0.000593, rel=0.01)  # the reference gait's rule
    n_r = (len(d["steps"][-1]["y_minus"]) - 2) // 2  # y = (h_r, dh_r, b, c)
    y = np.array(d["steps"][-1]["y_minus"])
    assert np.abs(y[:n_r]).max() < 1e-3 and abs(y[-1]) < 1e-3
    assert d["metrics"]["converged_at"] is not None
    # the start-up rule kept the friction demand under the preset's 0.8
    assert max(s["required_friction"] for s in d["steps"]) < 0.8


def test_an_explicit_gamma_overrides_on_the_command_line(tmp_path):
    out = tmp_path / "r"
    res = cli("simulate", "--robot", "torso_disc", "--gamma", "0.002", "--steps", "1", "--out", out)
    assert res.returncode == 0, res.stderr
    assert "gamma = 0.002 (given)" in res.stdout.splitlines()
    m = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert m["resolved"]["gains"]["gamma"] == 0.002
    assert m["resolved"]["gains"]["gamma_source"] == "given"


def test_a_bad_gamma_is_one_line_and_exit_2():
    res = cli("simulate", "--gamma", "fast")
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr
    assert "--gamma" in lines[0] and "expected 'auto' or a number, got 'fast'" in lines[0]
