"""The paper's controller and the baselines: the paper's claims, as tests.

Thresholds are the issue's acceptance criteria; the robot is ``compass_disc``
with the paper's gains beta0 = 4.5, gamma = 0.35 (paper, sec. 5).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import designed, robot
from discwalker.analysis.metrics import converged_at, walk_metrics
from discwalker.closedloop import layout as L
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control import _kernels as CK
from discwalker.control.controllers import HZDController, PaperController, TimeController
from discwalker.control.plant_errors import apply_plant_error, error_factors, sign_combinations
from discwalker.errors import InputError
from discwalker.gait.design import nominal_velocity

REST = np.r_[0.0, np.radians(-20), np.radians(-10), 0.0, 0.0, 0.0]  # paper, sec. 5


@functools.cache
def gait():
    return designed("compass_disc", 12)


def on_orbit():
    r, g = robot("compass_disc"), gait()
    Q, DQ = nominal_velocity(r, g, [g.q_plus])
    return np.r_[Q[0], DQ[0]]


def paper_loop(plant=None, **kw):
    r = robot("compass_disc")
    return ClosedLoop(plant or r, PaperController(r, gait(), **kw).blocks())


def test_nominal_orbit_is_kept_for_50_steps():
    tr = paper_loop().simulate(on_orbit(), steps=50, rtol=1e-11, atol=1e-11)
    assert tr.status.ok and tr.n_steps == 50
    assert np.abs(tr.y).max() < 1e-8  # h_r, dh_r, b, c along the whole walk
    assert max(abs(s.period - gait().period) for s in tr.steps) < 1e-8


def test_from_rest_converges_within_five_steps_and_keeps_walking():
    r, g = robot("compass_disc"), gait()
    tr = paper_loop().simulate(REST, steps=50, rtol=1e-10, atol=1e-10)
    assert tr.status.ok and tr.n_steps == 50
    # the paper's start is outside W (h_r != 0) and far from Z (b, c != 0)
    assert abs(tr.y[0, 0]) > 0.05 and abs(tr.y[0, 3]) > 0.5
    k = converged_at(tr, r)
    assert k is not None and k <= 4  # settled after at most 5 steps (steps 0..4)
    # ... on the designed orbit: from step 4 on, the paper's y = (h_r, dh_r, b, c) is small
    for s in tr.steps[4:]:
        y = s.y_minus
        assert np.all(np.abs(y[:2]) < 1e-3) and abs(y[3]) < 1e-3
        assert abs(y[2]) < 1e-3 * g.info["S_range"]


def test_every_sign_combination_of_10_percent_errors_walks_and_settles():
    r, g = robot("compass_disc"), gait()
    specs = sign_combinations(r, 0.10)
    assert len(specs) == 32  # 3 masses and 2 inertias
    for spec in specs:
        plant = apply_plant_error(r, spec)
        for reg in (False, True):
            tr = paper_loop(plant, regulate_disc=reg).simulate(
                REST, steps=50, rtol=1e-9, atol=1e-9, record=False
            )
            assert tr.status.ok and tr.n_steps == 50, (spec, tr.status)
            last = [s.period for s in tr.steps[-5:]]
            assert np.ptp(last) < 1e-6  # settled on a periodic orbit
            # the perturbed plant settles on a nearby orbit: observed (December
            # 2026) at most 3.43% off the nominal period over the 32 sign
            # combinations, with or without the disc regulation
            assert abs(last[-1] / g.period - 1) < 0.04, (spec, last[-1], g.period)
            if reg:
                assert abs(tr.steps[-1].mean_disc_speed) < 1e-6, spec


def test_disc_regulation_drives_the_mean_disc_speed_to_its_target():
    r = robot("compass_disc")
    plant = apply_plant_error(r, "masses=+10%,inertias=-10%")
    off = paper_loop(plant).simulate(on_orbit(), steps=30, record=False)
    on = paper_loop(plant, regulate_disc=True, disc_speed_target=3.0).simulate(
        on_orbit(), steps=30, record=False
    )
    assert abs(off.steps[-1].mean_disc_speed) > 0.3  # a model error biases the disc
    assert abs(on.steps[-1].mean_disc_speed - 3.0) < 1e-6
    # the offset converged too
    assert abs(on.steps[-1].sigma_offset - on.steps[-2].sigma_offset) < 1e-8


def test_paper_law_uses_neither_the_disc_angle_nor_time():
    # same walk (impact times, pre-impact coordinates, torques) with the disc
    # angle shifted by 123.4 rad and the clock by 1000 s; the adaptive steps
    # differ (the error norm sees |q_d|), so compare the step records
    a = paper_loop().simulate(REST, steps=4, rtol=1e-12, atol=1e-12)
    x = REST.copy()
    x[0] += 123.4
    b = paper_loop().simulate(x, steps=4, t0=1000.0, rtol=1e-12, atol=1e-12)
    for sa, sb in zip(a.steps, b.steps, strict=True):
        assert abs((sb.t_impact - 1000.0) - sa.t_impact) < 1e-8
        np.testing.assert_allclose(sb.y_minus, sa.y_minus, atol=1e-7)
        np.testing.assert_allclose(sb.max_torque, sa.max_torque, rtol=1e-6)


def test_hzd_baseline_spends_effort_on_the_disc_angle():
    r, g = robot("compass_disc"), gait()
    loop = ClosedLoop(r, HZDController(r, g).blocks())
    x = on_orbit()
    a = loop.simulate(x, steps=3)
    x2 = x.copy()
    x2[0] += 0.5
    b = loop.simulate(x2, steps=3)
    assert a.status.ok and np.abs(a.y).max() < 1e-6  # on its orbit (rtol 1e-9)
    # same state but the disc angle: the HZD law pushes the disc back
    # (about Kp * 0.5 rad * the disc's inertia), the paper's law does not react
    assert abs(b.u[0, 0] - a.u[0, 0]) > 1.0
    pa = paper_loop().simulate(x, steps=1)
    pb = paper_loop().simulate(x2, steps=1)
    assert abs(pb.u[0, 0] - pa.u[0, 0]) < 1e-9
    assert abs(b.y[0, 2] - 0.5) < 1e-12  # the disc-angle output sees the offset


def test_time_baseline_drifts_the_disc_under_model_errors_paper_does_not():
    r, g = robot("compass_disc"), gait()
    plant = apply_plant_error(r, "masses=+10%,inertias=-10%")
    tb = ClosedLoop(plant, TimeController(r, g).blocks()).simulate(
        on_orbit(), steps=30, record=False
    )
    pb = paper_loop(plant).simulate(on_orbit(), steps=30, record=False)
    mt, mp = walk_metrics(tb, plant), walk_metrics(pb, plant)
    assert abs(mt["disc_speed_drift_per_step"]) > 0.1  # rad/s per step, growing without bound
    assert abs(mp["disc_speed_drift_per_step"]) < 1e-6


def test_torque_limits_fail_the_run_or_saturate_visibly():
    r, g = robot("compass_disc"), gait()
    lim = r.params.with_params()
    from dataclasses import replace

    from discwalker.description.params import Limits
    from discwalker.dynamics.robot import Robot

    limited = Robot(replace(lim, limits=Limits({"q_d": 20.0, "q_r": 20.0})))
    ctrl = PaperController(limited, g)
    hard = ClosedLoop(limited, ctrl.blocks()).simulate(REST, steps=10)
    assert not hard.status.ok and hard.status.code == L.FAILURES["torque_limit"][0]
    assert "torque" in hard.status.reason
    soft = ClosedLoop(limited, ctrl.blocks(), saturate=True).simulate(REST, steps=10)
    assert soft.saturated.any() and np.abs(soft.u).max() <= 20.0 + 1e-9
    assert soft.steps[0].saturated_time > 0


def test_singular_decoupling_is_a_status_not_a_crash():
    # LgLf h is invertible iff the last row's disc pivot D_{N,d} is non-zero
    D = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.0, 0.5, 2.0]])
    code = CK._finish(D, np.zeros(3), np.zeros(3), np.zeros(2), 0)
    assert code == CK.CODE_DECOUPLING and "decoupling" in L.CODES[code]


def test_plant_error_specs():
    r = robot("compass_disc")
    f = error_factors(r, "masses=+10%,disc_inertia=-5%")
    assert f["leg_mass"] == pytest.approx(1.1) and f["disc_inertia"] == pytest.approx(0.95)
    a = error_factors(r, "random=10%,seed=3")
    b = error_factors(r, "random=10%,seed=3")
    assert a == b and all(0.9 <= v <= 1.1 for v in a.values())
    with pytest.raises(InputError, match=r"plant error 'wings=\+3%': unknown parameter 'wings'"):
        error_factors(r, "wings=+3%")


def test_control_law_vn_makes_c_decay_at_beta0_between_impacts():
    # eq. (ControlLaw_vn) with the c coordinate of eq. (NewCoordinates_c):
    # dc/dt = -beta0 c exactly during a step (here the first step from rest)
    tr = paper_loop().simulate(REST, steps=1, rtol=1e-12, atol=1e-12)
    t1 = tr.steps[0].t_impact
    inside = tr.t < t1 - 1e-9
    c = tr.y[inside, 3]
    np.testing.assert_allclose(c, c[0] * np.exp(-4.5 * tr.t[inside]), rtol=1e-6, atol=1e-12)


def test_torso_robot_recovers_with_gains_scaled_to_its_momentum():
    # the 35 kg torso walker needs a smaller gamma than the paper's (docs/gains.md)
    r = robot("torso_disc")
    g = designed("torso_disc", 10)
    ctrl = PaperController(r, g, gamma=0.01, kp=np.diag([300.0, 200.0]), kv=40.0)
    Q, DQ = nominal_velocity(r, g, [g.q_plus])
    x = np.r_[Q[0], DQ[0]]
    x[r.n + 1] += 0.3  # a swing-leg velocity kick
    tr = ClosedLoop(r, ctrl.blocks()).simulate(x, steps=30)
    assert tr.status.ok and np.abs(tr.steps[-1].y_minus).max() < 1e-6
