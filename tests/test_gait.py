"""Gait design: impact invariance, the momentum reference, disc speed, errors."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy.integrate import quad

import discwalker as dw
from conftest import robot
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.gait import _kernels as K
from discwalker.gait.design import design_gait, nominal_velocity
from discwalker.gait.gait import Gait
from discwalker.impact import delta_omega, impact_map

CASES = [
    ("compass_disc", 10),
    ("compass_disc", 12),
    ("compass_disc", 15),
    ("torso_disc", 10),
    ("torso_disc", 13),
]


@functools.cache
def gait(name, deg, mean_disc_speed=0.0):
    return design_gait(robot(name), step_angle=np.radians(deg), mean_disc_speed=mean_disc_speed)


@pytest.mark.parametrize("name,deg", CASES)
def test_gait_is_impact_invariant(name, deg):
    r, g = robot(name), gait(name, deg)
    Qm, DQm = nominal_velocity(r, g, [g.q_minus])
    Qp, DQp = nominal_velocity(r, g, [g.q_plus])
    imp = impact_map(r, Qm[0], DQm[0])
    # all but the cyclic disc angle: configuration, speeds and the momentum
    np.testing.assert_allclose(imp.q[1:], Qp[0, 1:], atol=1e-12)
    np.testing.assert_allclose(imp.dq, DQp[0], atol=1e-10)
    assert abs(r.momentum(imp.q, imp.dq) - g.S(g.q_plus)[0][0]) < 1e-10
    # the swing foot is on the ground at both ends; V > 0 all along
    assert abs(r.swing_foot_height(Qm[0])) < 1e-12 and r.swing_foot_ahead(Qm[0]) > 0
    assert g.V(np.linspace(g.q_plus - 0.3, g.q_minus + 0.3, 400))[0].min() > 0


@pytest.mark.parametrize("name,deg", [("compass_disc", 12), ("torso_disc", 10)])
def test_momentum_reference_integrates_k2_over_V(name, deg):
    # independent adaptive quadrature (scipy.integrate.quad) of k2(0, q) / V(q)
    r, g = robot(name), gait(name, deg)

    def k2_over_V(x):
        q = np.zeros(r.n)
        q[r.shape_slice] = g.shape_ref(x)[0][0]
        q[-1] = x
        return -r.G_N(q) / g.V(x)[0][0]

    for x in np.linspace(g.q_plus - 0.2, g.q_minus + 0.2, 9):
        val, err = quad(k2_over_V, g.q_plus, x, epsabs=1e-12, epsrel=1e-12, limit=200)
        assert abs(g.S(x)[0][0] - g.sigma_plus - val) < 1e-10
        assert abs(g.S(x)[1][0] - k2_over_V(x)) < 1e-10


def test_momentum_periodicity_matches_the_impact():
    r, g = robot("compass_disc"), gait("compass_disc", 12)
    Qm, DQm = nominal_velocity(r, g, [g.q_minus])
    W = delta_omega(r, Qm[0])
    om = r.omega(Qm[0], DQm[0])
    # S(q-) - S(q+) = sigma- - sigma+ = -(Delta_omega omega-)_0 + sigma-
    assert abs((g.S(g.q_minus)[0][0] - g.S(g.q_plus)[0][0]) - (om[0] - (W @ om)[0])) < 1e-10


@pytest.mark.parametrize("target", [0.0, 5.0, -3.0])
def test_requested_mean_disc_speed_is_met_in_closed_loop(target):
    r = robot("compass_disc")
    g = gait("compass_disc", 12, target)
    loop = ClosedLoop(r, PaperController(r, g).blocks())
    Q, DQ = nominal_velocity(r, g, [g.q_plus])
    tr = loop.simulate(np.r_[Q[0], DQ[0]], steps=3, rtol=1e-11, atol=1e-11)
    assert tr.status.ok
    for s in tr.steps:
        assert abs(s.mean_disc_speed - target) < 1e-7


def test_compiled_and_numpy_evaluations_agree_and_extensions_are_smooth():
    g = gait("compass_disc", 12)
    blk = g.pack()
    h, dh, ddh = np.zeros(1), np.zeros(1), np.zeros(1)
    for x in np.linspace(g.q_plus - 0.5, g.q_minus + 0.5, 101):
        K.shape_eval(blk, 0, x, h, dh, ddh)
        hn, dhn, ddhn = g.shape_ref(x)
        np.testing.assert_allclose(
            [h[0], dh[0], ddh[0]], [hn[0, 0], dhn[0, 0], ddhn[0, 0]], rtol=1e-12, atol=1e-12
        )
        v, dv = K.speed_at(blk, 0, x)
        vn, dvn = g.V(x)
        np.testing.assert_allclose([v, dv], [vn[0], dvn[0]], rtol=1e-12, atol=1e-12)
        S = K.momentum_ref(blk, 0, x, 0.0)
        np.testing.assert_allclose(S, [g.S(x)[k][0] for k in range(3)], rtol=1e-11, atol=1e-11)
    # continuity at the ends of the step: shape C2, V C1, S C2
    e = 1e-9
    for q0 in (g.q_plus, g.q_minus):
        a, b = g.shape_ref(q0 - e), g.shape_ref(q0 + e)
        for k in range(3):
            assert abs(a[k][0, 0] - b[k][0, 0]) < 1e-5
        assert abs(g.V(q0 - e)[1][0] - g.V(q0 + e)[1][0]) < 1e-5
        for k in range(3):
            assert abs(g.S(q0 - e)[k][0] - g.S(q0 + e)[k][0]) < 1e-4


def test_gait_file_round_trips(tmp_path):
    g = gait("torso_disc", 10)
    p = g.save(tmp_path / "g.json")
    g2 = Gait.load(p)
    np.testing.assert_array_equal(g.pack(), g2.pack())
    assert g2.info["period"] == g.period


def test_design_reports_what_it_promises():
    r, g = robot("compass_disc"), gait("compass_disc", 12)
    i = g.info
    assert i["min_clearance"] >= 0.005 * r.params.leg.length - 1e-9
    assert i["required_friction"] <= r.params.environment.friction
    assert i["min_normal_force"] > 0 and i["trailing_liftoff_velocity"] > 0
    assert abs(i["step_length"] - 2 * 0.6 * np.sin(np.radians(12))) < 1e-12
    assert abs(i["speed"] - i["step_length"] / g.period) < 1e-12


def test_uphill_request_fails_with_the_gravity_impulse_message():
    r = robot("compass_disc").with_params(slope=-0.2)
    with pytest.raises(dw.DesignError, match="net gravity impulse over the step is negative"):
        design_gait(r, step_angle=np.radians(12))


def test_bad_requests_are_input_errors():
    with pytest.raises(dw.InputError, match="step angle"):
        design_gait(robot("compass_disc"), step_angle=np.radians(60))
    with pytest.raises(dw.InputError, match="has no disc"):
        design_gait(robot("compass_gait"), step_angle=0.2)
