"""Gait design and the paper's controller on the kneed walker with a disc
(``rabbit_disc``: four shape coordinates ``q_r, q_t, q_ks, q_kw``).

One gait is designed per module (through the gait cache, so a second run
reuses it); every test reads it.  The checks are geometric identities of
the end configuration, the impact-invariance conditions checked against the
impact map itself (:func:`discwalker.impact.plastic.impact_map`), the knee
limits and the clearance on a grid independent of the optimizer's, and the
closed loop's own outputs ``y = (h_r, dh_r, b, c)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import robot
from discwalker.analysis import closed_form as CF
from discwalker.analysis.gains import suggested_gamma
from discwalker.analysis.poincare import ControlledSection
from discwalker.app.gait_cache import cached_gait
from discwalker.cli import main
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.errors import DesignError, InputError
from discwalker.gait.constraints import KNEED_CLEARANCE, check_design, constraint_message
from discwalker.gait.design import DesignSettings, nominal_velocity
from discwalker.gait.parametrization import end_configuration, knee_chord
from discwalker.gait.problem import DesignProblem
from discwalker.impact.plastic import impact_map

SETTINGS = DesignSettings(step_angle=np.radians(12))


@pytest.fixture(scope="module")
def gait():
    return cached_gait(robot("rabbit_disc"), SETTINGS)


@pytest.fixture(scope="module")
def ctrl(gait):
    c = PaperController(robot("rabbit_disc"), gait)
    # docs/gains.md: gamma for a 20x per-step momentum contraction
    return dataclasses.replace(c, gamma=suggested_gamma(c))


@pytest.mark.parametrize("knee", [0.0, 0.25, 0.6])
def test_end_configuration_has_both_feet_down_and_symmetric_chords(knee):
    r = robot("rabbit_disc")
    a = np.radians(14)
    q = end_configuration(r, a, np.radians(5), knee)
    hip, foot = r.point("hip", q), r.point("swing_foot", q)
    d, _ = knee_chord(r, knee)
    assert abs(r.swing_foot_height(q)) < 1e-12
    # the hip is midway between the feet and a chord d from each (law of cosines)
    np.testing.assert_allclose(hip[0], foot[0] / 2, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(hip), d, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(hip - foot), d, atol=1e-12)
    np.testing.assert_allclose(foot[0], 2 * d * np.sin(a), atol=1e-12)
    ang = r.absolute_angles(q)
    assert abs(ang["torso"] - np.radians(5)) < 1e-12
    assert q[r.index("q_ks")] == q[r.index("q_kw")] == knee


def test_design_is_impact_invariant_and_respects_knees_and_clearance(gait):
    r = robot("rabbit_disc")
    # impact invariance: the impact map of the end state is the start state
    Q, DQ = nominal_velocity(r, gait, [gait.q_minus, gait.q_plus])
    imp = impact_map(r, Q[0], DQ[0])
    rs = r.shape_slice
    np.testing.assert_allclose(imp.q[rs], Q[1][rs], atol=1e-9)
    np.testing.assert_allclose(imp.q[-1], Q[1][-1], atol=1e-12)
    np.testing.assert_allclose(imp.dq[1:], DQ[1][1:], rtol=1e-6, atol=1e-8)
    # the knees stay inside their limits on a grid finer than the optimizer's
    qs = np.linspace(gait.q_plus, gait.q_minus, 1001)
    h = gait.shape_ref(qs)[0]
    names = r.coordinates[rs]
    knees = h[:, [names.index("q_ks"), names.index("q_kw")]]
    assert knees.min() >= -1e-6 and knees.max() <= 2.5
    # the swing knee bends to clear the ground (well beyond its impact flexion)
    assert knees[:, 1].max() > 0.25 + 0.2
    info = gait.info
    assert info["min_clearance"] >= KNEED_CLEARANCE * 0.8 * (1 - 1e-6)
    assert info["required_friction"] < 0.95 * 0.8 and info["min_normal_force"] > 0
    # a step of the chords' length, a walking speed
    assert info["step_length"] == pytest.approx(2 * knee_chord(r, 0.25)[0] * np.sin(np.radians(12)))
    assert 0.2 < info["speed"] < 1.0


def test_knee_limits_that_exclude_the_gait_are_named():
    r = robot("rabbit_disc")
    # the knee at impact outside the limits: one line, exit 2, before any design
    bad = dataclasses.replace(SETTINGS, knee_angle=np.radians(-5))
    with pytest.raises(InputError, match=r"knee angle = -5 deg at impact: outside the knee limits"):
        DesignProblem(r, bad)
    # limits that forbid the swing knee's bend: the failure message blames the knees
    narrow = r.with_params()
    p = dataclasses.replace(
        narrow.params, knees=dataclasses.replace(narrow.params.knees, max_angle=0.3)
    )
    from discwalker.dynamics.robot import Robot

    prob = DesignProblem(Robot(p), SETTINGS)
    z = prob.par.initial()
    msg = constraint_message(prob, z, None)
    assert "the knees leave their limits" in msg and "\n" not in msg
    # and the design check raises it as the design's error (exit 2 on the command line)
    with pytest.raises(DesignError, match="the knees leave their limits") as err:
        check_design(prob, z, None)
    assert err.value.exit_code == 2


def test_cli_knee_angle_outside_the_limits_exits_2_with_one_line(capsys):
    argv = ["design", "--robot", "rabbit_disc", "--knee-angle", "-5", "--out", "/dev/null.json"]
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "knee angle = -5 deg" in err


def test_paper_controller_with_scaled_gamma_brings_a_kick_back_to_the_orbit(gait, ctrl):
    r = robot("rabbit_disc")
    assert ctrl.gamma < 0.35 / 100  # docs/gains.md: "more than 100 times smaller"
    Q, DQ = nominal_velocity(r, gait, [gait.q_plus])
    x = np.r_[Q[0], DQ[0]]
    x[r.n + r.index("q_kw")] += 0.3  # a swing-knee velocity kick
    x[r.n + r.index("q_N")] *= 1.05  # and 5 % more forward speed
    tr = ClosedLoop(r, ctrl.blocks()).simulate(x, steps=20)
    assert tr.status.ok and tr.n_steps == 20
    y = tr.steps[-1].y_minus
    nr = r.n_shape
    assert np.abs(y[:nr]).max() < 1e-3 and abs(y[2 * nr + 1]) < 1e-3


def test_closed_form_with_four_shape_coordinates_matches_its_references(ctrl):
    # the impact part, with the kneed guard (the swing foot's height stays 0),
    # against central differences of the real impact map ...
    sec = ControlledSection(ctrl.model, ctrl)
    Dn = CF.numeric_impact_linearization(sec)
    D = CF.impact_linearization(ctrl)
    assert D.shape == (10, 10)
    assert np.abs(D - Dn).max() < 1e-6 * np.abs(Dn).max()
    # ... the flow part against scipy's integration of the variational equation
    Phi, _, _ = CF.flow_transition(ctrl)
    np.testing.assert_allclose(Phi, CF.variational_transition(ctrl), atol=1e-9)
    # and the orbit is stable (the numeric return map: `discwalker poincare`)
    cf = CF.closed_form_jacobian(ctrl.model, ctrl).corrected
    assert np.abs(np.linalg.eigvals(cf)).max() < 1


# ---- rabbit: no disc, the zero dynamics fix the speed (classic HZD) --------
@pytest.fixture(scope="module")
def hzd_gait():
    return cached_gait(robot("rabbit"), SETTINGS)


def test_zero_dynamics_design_is_impact_invariant_and_consistent(hzd_gait):
    r, g = robot("rabbit"), hzd_gait
    assert g.disc_reference is None
    Q, DQ = nominal_velocity(r, g, [g.q_minus, g.q_plus])
    imp = impact_map(r, Q[0], DQ[0])
    np.testing.assert_allclose(imp.q, Q[1], atol=1e-9)
    # the stored V is a fit of the zero dynamics' speed (ZD_SPEED_FIT_TOL)
    np.testing.assert_allclose(imp.dq, DQ[1], rtol=2e-4, atol=2e-4)
    # along the orbit the unactuated row holds: sigma_N' = k_2 (finite differences)
    qs = np.linspace(g.q_plus + 0.01, g.q_minus - 0.01, 5)
    for qN in qs:
        e = 1e-5
        (q0, q1), (dq0, dq1) = nominal_velocity(r, g, [qN - e, qN + e])
        dsig = (r.momentum(q1, dq1) - r.momentum(q0, dq0)) / (2 * e)
        (q,), (dq,) = nominal_velocity(r, g, [qN])
        k2 = -r.G_N(q)
        assert abs(dsig * dq[-1] - k2) < 1e-3 * abs(r.total_mass * 9.81 * 0.8)
    info = g.info
    assert info["min_clearance"] >= KNEED_CLEARANCE * 0.8 * (1 - 1e-6)
    assert 0.1 < info["speed"] < 1.5


def test_hzd_walks_rabbit_without_a_disc_50_steps_from_its_orbit(hzd_gait):
    from discwalker.control.controllers import HZDController

    r = robot("rabbit")
    Q, DQ = nominal_velocity(r, hzd_gait, [hzd_gait.q_plus])
    tr = ClosedLoop(r, HZDController(r, hzd_gait).blocks()).simulate(np.r_[Q[0], DQ[0]], steps=50)
    assert tr.status.ok and tr.n_steps == 50
    nr = r.n_shape
    assert np.abs(tr.steps[-1].y_minus[:nr]).max() < 1e-3
    assert abs(tr.steps[-1].period - hzd_gait.period) < 1e-2 * hzd_gait.period


# ---- rabbit_disc from rest on real ground (issue 15's "what must hold") ----
def test_rabbit_disc_walks_50_steps_from_rest_and_converges(gait):
    """``discwalker simulate --robot rabbit_disc`` as it starts by default: at
    rest in its gait's post-impact posture (both feet down, knees bent; not
    the straight-knee stance at -10 deg, whose reference drives the trailing
    foot into the ground: tests/test_mujoco_kneed.py), gamma = auto
    (docs/gains.md's scaling rule), real ground (friction 0.8), the
    friction-aware start-up rule (docs/start-up.md).  From the straight-knee
    stance at -10 deg the plain law's stance foot slips at t = 0."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.runs import run_walk

    exp = Experiment.from_values({"robot": "rabbit_disc", "steps": 50})
    model = exp.model()
    x0 = exp.initial_state(model, gait)
    assert abs(model.swing_foot_height(x0[: model.n])) < 1e-12  # both feet down
    assert not x0[model.n :].any()  # at rest
    run = run_walk(exp, gait=gait, model=model, record=False)
    tr = run.trajectory
    assert run.controller.gamma == pytest.approx(suggested_gamma(run.controller), rel=1e-12)
    assert tr.status.ok and tr.n_steps == 50, tr.status.message
    nr = model.n_shape
    y = tr.steps[-1].y_minus
    assert np.abs(y[:nr]).max() < 1e-3 and abs(y[2 * nr + 1]) < 1e-3
    mu = model.params.environment.friction
    assert mu == 0.8  # the preset's
    # the start-up rule keeps the demand under mu (1 - margin), margin 0.1
    assert run.metrics["required_friction"] <= 0.9 * mu + 1e-9
    # the plain law from the straight-knee stance at -10 deg slips at once
    straight = exp.replace(startup="off", steps=1, from_rest="-10,-20")
    off = run_walk(straight, gait=gait, model=model, record=False)
    assert not off.trajectory.status.ok and "slips" in off.trajectory.status.message


def test_cli_reproduce_on_rabbit_disc_writes_its_own_report(tmp_path, capsys):
    """``discwalker reproduce --robot rabbit_disc`` (3 steps, the reduced
    claims table of --quick): the compass report's files, the robot's own
    gains and start, the Poincare analysis numeric and in closed form."""
    from discwalker.app.reproduce import default_out

    assert default_out("rabbit_disc") == "results/reproduce_rabbit_disc"
    assert default_out("compass_disc") == "results/reproduce"
    out = tmp_path / "repro"
    argv = ["reproduce", "--robot", "rabbit_disc", "--steps", "3", "--quick", "--no-animation"]
    code = main([*argv, "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0 and "on rabbit_disc" in printed
    import json

    s = json.loads((out / "summary.json").read_text())
    assert s["robot"]["robot"]["name"] == "rabbit_disc"
    assert s["gains"]["gamma"] < 0.35 / 100  # gamma = auto, not the paper's 0.35
    paper = {"a_exact_model", "b_parametric_errors", "c_errors_with_disc_regulation"}
    # the paper's runs (ideal actuators), and the same with the robot's motors
    assert set(s["runs"]) == paper | {f"{k}_motors" for k in paper}
    assert all(s["runs"][k]["ok"] and s["runs"][k]["steps"] == 3 for k in paper)
    assert all(s["runs"][f"{k}_motors"]["actuators"] == "model" for k in paper)
    assert "from_rest" not in s["runs"]["a_exact_model"]["options"]  # its own rest posture
    p = s["poincare"]
    num = sorted(abs(complex(*e)) for e in p["eigenvalues_numeric"])
    cf = sorted(abs(complex(*e)) for e in p["eigenvalues_closed_form"])
    assert p["spectral_radius"] < 1
    assert abs(num[-1] - cf[-1]) < 1e-4 * num[-1]
    assert {r["scenario"] for r in s["claims"]} == {"rest", "push"}
    for f in ("gait.png", "a_exact_model/states.png", "claims.md", "manifest.json"):
        assert (out / f).exists()


def test_rabbit_doc_holds_the_numbers_of_the_gaits(gait, hzd_gait):
    """docs/rabbit.md is docs/make_rabbit.py's rendering of its template with
    the gaits' numbers (the same cached designs as this module's fixtures)."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("make_rabbit", root / "docs" / "make_rabbit.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    values = mod.compute(log=lambda m: None)
    # the doc reads the gaits this module checks
    assert values["rd_period"] == f"{gait.period:.3f}"
    assert values["r_period"] == f"{hzd_gait.period:.3f}"
    assert (root / mod.TARGET).read_text() == mod.render(values), (
        "stale numbers in docs/rabbit.md: edit docs/rabbit.md.in, then run "
        "`python docs/make_rabbit.py`"
    )


@pytest.mark.parametrize(
    "extra,needle",
    [(["--robot", "nosuch"], "robot 'nosuch'"), (["--steps", "0"], "'steps' = 0")],
)
def test_cli_reproduce_bad_robot_or_steps_exits_2_with_one_line(tmp_path, capsys, extra, needle):
    code = main(["reproduce", "--robot", "rabbit_disc", *extra, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and needle in err
