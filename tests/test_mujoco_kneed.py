"""The kneed robot with a torso and a disc, ``rabbit_disc``, in MuJoCo.

Two causes kept it from walking there (issue 23), each tested here:

* **The start.**  Its old default start at rest (the symmetric stance at
  ``q_N`` = -10 deg, knees straight) lies before its gait's step, which
  begins at ``q_N^+`` = -4.84 deg with both knees bent 0.25 rad; the law
  drives the shape to the reference there (continued along its tangent),
  whose trailing foot is 121 mm under the ground.  The rigid engine, which
  on flat ground does not check a foot behind the stance foot, lets the
  trailing foot pass under the ground; MuJoCo's ground holds it, it takes
  the robot's weight and the stance foot leaves the ground.  The default
  start is now the gait's post-impact posture at rest
  (:func:`discwalker.app.experiment.gait_rest_posture`).
* **The soft impact.**  At the touchdown sample the new stance leg still
  turns backwards with the striking leg's velocity (``dq_N < 0``); one
  sample later, at the trailing foot's lift-off, it turns forwards.  The
  "q_N runs backwards" check waits for the end of the soft impact
  (``MujocoEngine.impact_time``); judged at the touchdown sample, as
  before, the walk from the orbit fails at its first touchdown.

The walk from rest within the motors (20 steps, settled) is
tests/test_motor_starts.py's.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from discwalker.app.experiment import Experiment, gait_rest_posture, reference_foot_gap
from discwalker.app.scenario import build_scenario
from discwalker.closedloop.mujoco_engine import MujocoEngine, MujocoLoop


@functools.cache
def scenario(**values):
    return build_scenario(Experiment.from_values({"robot": "rabbit_disc", **values}))


def test_default_rest_is_the_gaits_post_impact_posture():
    exp = Experiment.from_values({"robot": "rabbit_disc"})
    model = exp.model()
    gait = exp.gait(model)
    x0 = exp.initial_state(model, gait)
    q = x0[: model.n]
    assert not x0[model.n :].any()  # at rest
    assert np.array_equal(q, gait_rest_posture(model, gait))
    assert q[model.index("q_N")] == gait.q_plus
    assert np.degrees(gait.q_plus) == pytest.approx(-4.84, abs=0.01)
    assert abs(model.swing_foot_height(q)) < 1e-12  # both feet down
    shape = [model.index(c) for c in model.coordinates[model.shape_slice]]
    assert np.allclose(q[shape], gait.shape_ref(np.array([gait.q_plus]))[0][0], atol=1e-12)
    kn = model.params.knees
    for c in ("q_ks", "q_kw"):  # bent, inside the knee's range
        assert 0.2 < q[model.index(c)] < kn.max_angle and q[model.index(c)] > kn.min_angle
    # the old default, -10 deg with straight knees: the reference there has the
    # trailing foot 121 mm under the ground
    assert reference_foot_gap(model, gait, np.radians(-10.0)) == pytest.approx(-0.1206, abs=1e-3)
    assert reference_foot_gap(model, gait, gait.q_plus) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("robot", ["compass_disc", "torso_disc"])
def test_straight_legged_defaults_are_unchanged(robot):
    """Their references at -10 deg lift the trailing foot: the symmetric
    stance stays their default (the paper's -10, -20 deg)."""
    exp = Experiment.from_values({"robot": robot})
    model = exp.model()
    gait = exp.gait(model)
    q = exp.initial_state(model, gait)[: model.n]
    assert np.degrees(q[model.index("q_N")]) == pytest.approx(-10.0, abs=1e-12)
    assert np.degrees(q[model.index("q_r")]) == pytest.approx(-20.0, abs=1e-12)
    assert reference_foot_gap(model, gait, np.radians(-10.0)) > 0.005


@pytest.mark.slow
def test_the_straight_knee_start_puts_the_trailing_foot_into_the_ground(capsys):
    """The old default, given explicitly: a warning says why; on the rigid
    engine the trailing foot passes under the ground while the stance foot
    keeps its load; in MuJoCo the trailing foot takes the weight and the
    stance foot leaves the ground within 0.1 s."""
    sc = scenario(from_rest="-10,-20", steps=1)
    assert "trailing foot 121 mm below the ground" in capsys.readouterr().err
    q = sc.x0[: sc.model.n]
    assert q[sc.model.index("q_ks")] == q[sc.model.index("q_kw")] == 0.0
    tr = sc.simulate()  # rigid
    early = tr.t < 0.2
    assert tr.swing_height[early].min() < -0.015  # 22 mm at 0.21 s
    assert tr.grf[early, 1].min() > 0.5 * sc.plant.total_mass * 9.81
    mj = MujocoLoop(sc.loop, MujocoEngine())
    tm = mj.simulate(sc.x0, steps=1)
    assert tm.status.code == 42 and tm.status.t < 0.1, tm.status.message
    weight = sc.plant.total_mass * sc.plant.params.environment.gravity
    assert mj.samples.swing_grf[:, 1].max() > weight  # the trailing foot carries it


@pytest.mark.slow
def test_mujoco_walks_from_the_orbit_through_its_soft_impacts():
    sc = scenario(from_orbit=True, engine="mujoco")
    mj = MujocoLoop(sc.loop, MujocoEngine())
    tr = mj.simulate(sc.x0, steps=6)
    assert tr.status.ok and tr.n_steps == 6, tr.status.message
    for s in tr.steps[:-1]:
        k = np.flatnonzero(tr.t == s.t_impact)  # two rows: old labels, then new
        assert len(k) == 2
        assert tr.dq[k[1], -1] < -0.05  # the touchdown sample: still turning back
        assert tr.dq[k[1] + 1, -1] > 0.15  # one sample later: forwards
    lifted = [x[-1] for _, _, x in mj.samples.liftoff]
    assert min(lifted) > 0.15
    assert all(t - tr.steps[k].t_impact <= 0.0011 for k, t, _ in mj.samples.liftoff)
    # the same walk with q_N judged at the touchdown sample falls at once
    strict = MujocoLoop(sc.loop, MujocoEngine(impact_time=0.0)).simulate(sc.x0, steps=6)
    assert strict.status.code == 34 and strict.status.step == 1, strict.status.message
