"""Gait design: impact invariance, the momentum reference, the orbit evaluator
against the robot's own dynamics, the diagnostics against a simulated step,
disc speed, errors."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy.integrate import quad

import discwalker as dw
from conftest import designed, robot
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.gait import _kernels as K
from discwalker.gait.constraints import BAND_RAMP, DEFAULT_CLEARANCE, DEFAULT_SCUFF_BAND, END_RAMP
from discwalker.gait.design import design_gait, nominal_velocity
from discwalker.gait.gait import Gait
from discwalker.gait.orbit import gait_orbit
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
    if mean_disc_speed == 0.0:  # the default: the session's design (conftest)
        return designed(name, deg)
    return design_gait(robot(name), step_angle=np.radians(deg), mean_disc_speed=mean_disc_speed)


@functools.cache
def nominal_run(name, deg, mean_disc_speed=0.0):
    """Three closed-loop steps of the paper's controller from the nominal
    state just after impact (the compiled loop integrates the robot's own
    forward dynamics: independent of the design's inverse dynamics)."""
    r, g = robot(name), gait(name, deg, mean_disc_speed)
    loop = ClosedLoop(r, PaperController(r, g).blocks())
    Q, DQ = nominal_velocity(r, g, [g.q_plus])
    tr = loop.simulate(np.r_[Q[0], DQ[0]], steps=3, rtol=1e-11, atol=1e-11)
    assert tr.status.ok
    return tr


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
    # V > 0 all along, its continuations beyond the step included
    assert g.V(np.linspace(g.q_plus - 0.3, g.q_minus + 0.3, 400))[0].min() > 0


@pytest.mark.parametrize("name,deg", [("compass_disc", 12), ("torso_disc", 10)])
def test_momentum_reference_integrates_k2_over_V(name, deg):
    # independent adaptive quadrature (scipy.integrate.quad) of k2(0, q) / V(q);
    # beyond the step S integrates along the design's analytic continuation of
    # h and V (the tracked references land along their tangent instead: the
    # landing rule of docs/gait-design.md), so that is the continuation used here
    r, g = robot(name), gait(name, deg)

    def k2_over_V(x):
        q = np.zeros(r.n)
        q[r.shape_slice] = g.shape_ref(x, analytic=True)[0][0]
        q[-1] = x
        return -r.G_N(q) / g.V(x, analytic=True)[0][0]

    for x in np.linspace(g.q_plus - 0.2, g.q_minus + 0.2, 9):
        val, err = quad(k2_over_V, g.q_plus, x, epsabs=1e-12, epsrel=1e-12, limit=200)
        # to 1e-10 relative to the momentum scale (S reaches 40 kg m^2/s and
        # k2 / V 4e4 where the continuation's V is small, torso_disc: 1e-10
        # absolute is there at the double's rounding of the Chebyshev sums)
        scale = max(1.0, abs(g.sigma_plus), abs(val))
        assert abs(g.S(x)[0][0] - g.sigma_plus - val) < 1e-10 * scale
        assert abs(g.S(x)[1][0] - k2_over_V(x)) < 1e-10 * max(1.0, abs(k2_over_V(x)))


def test_momentum_periodicity_matches_the_impact():
    r, g = robot("compass_disc"), gait("compass_disc", 12)
    Qm, DQm = nominal_velocity(r, g, [g.q_minus])
    W = delta_omega(r, Qm[0])
    om = r.omega(Qm[0], DQm[0])
    # S(q-) - S(q+) = sigma- - sigma+ = -(Delta_omega omega-)_0 + sigma-
    assert abs((g.S(g.q_minus)[0][0] - g.S(g.q_plus)[0][0]) - (om[0] - (W @ om)[0])) < 1e-10


@pytest.mark.parametrize("target", [0.0, 5.0, -1.0])
def test_requested_mean_disc_speed_is_met_in_closed_loop(target):
    """Forward, none, backward (-1 rad/s: its design takes 4.5 s of CPU, -3
    rad/s 23 s)."""
    tr = nominal_run("compass_disc", 12, target)
    for s in tr.steps:
        assert abs(s.mean_disc_speed - target) < 1e-7


@pytest.mark.parametrize("name,deg", [("compass_disc", 12), ("torso_disc", 10)])
def test_orbit_obeys_the_equations_of_motion(name, deg):
    # the evaluator's (q, dq, ddq, u, grf, ...) against the Robot's own methods:
    # sigma_N = D_N dq = S, forward dynamics with u gives back ddq, F = m (a_com + g)
    r, g = robot(name), gait(name, deg)
    qs = np.linspace(g.q_plus - 0.1, g.q_minus + 0.1, 17)  # continuations included
    both = [gait_orbit(r, g, qs, compiled=c) for c in (True, False)]
    for o in both:
        for i in range(qs.size):
            q, dq, ddq = o.q[i], o.dq[i], o.ddq[i]
            assert abs(r.momentum(q, dq) - o.S[i]) < 1e-12
            np.testing.assert_allclose(r.forward_dynamics(q, dq, o.u[i]), ddq, rtol=0, atol=1e-9)
            np.testing.assert_allclose(r.ground_reaction(q, dq, ddq), o.grf[i], rtol=1e-12)
            sw = r.point("swing_foot", q)
            tan, nrm = r.ground_frame()
            assert abs(sw @ nrm - o.swing_height[i]) < 1e-14
            assert abs(sw @ tan - o.swing_ahead[i]) < 1e-14
            assert abs(r.disc_speed(q, dq) - o.disc_speed[i]) < 1e-11
    # its two implementations (batch kernels, per-point loop) agree to round-off
    a, b = both
    for k in ("q", "dq", "ddq", "u", "grf", "swing_height", "swing_ahead", "disc_speed"):
        x, y = getattr(a, k), getattr(b, k)
        assert np.abs(x - y).max() <= 1e-14 * np.abs(y).max(), k


def test_simulated_motion_stays_on_the_nominal_orbit():
    # started on the orbit, the closed loop (forward dynamics) follows it: at each
    # sample, the whole state equals the orbit's at that q_N, the disc angle
    # (the disc reference h_d) included
    r, g = robot("compass_disc"), gait("compass_disc", 12)
    tr = nominal_run("compass_disc", 12)
    first = tr.step_index == 0
    Q, DQ = nominal_velocity(r, g, tr.q[first, -1])
    np.testing.assert_allclose(tr.q[first], Q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(tr.dq[first], DQ, rtol=0, atol=1e-10 * np.abs(DQ).max())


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
    # continuity at the ends of the step: shape C2, V C1, S C2.  The change of
    # each derivative across an end (2e) is what a smooth function changes over
    # 2e on one side (about |f'| 2e: 3e-10 to 3e-6 here), not a jump: a
    # discontinuity of 1e-6 or more of any of them fails (the earlier bound,
    # 1e-5 or 1e-4 absolute, let a jump 1e4 times that through)
    e = 1e-9

    def across(f, q0):
        jump, smooth = abs(f(q0 + e) - f(q0 - e)), abs(f(q0 - e) - f(q0 - 3 * e))
        return jump <= 2 * smooth + 1e-10 * (1 + abs(f(q0))), (jump, smooth)

    for q0 in (g.q_plus, g.q_minus):
        for k in range(3):
            ok, why = across(lambda x, k=k: g.shape_ref(x)[k][0, 0], q0)
            assert ok, ("shape", k, q0, why)
            ok, why = across(lambda x, k=k: g.S(x)[k][0], q0)
            assert ok, ("S", k, q0, why)
        for k in range(2):
            ok, why = across(lambda x, k=k: g.V(x)[k][0], q0)
            assert ok, ("V", k, q0, why)


def test_gait_file_round_trips(tmp_path):
    g = gait("torso_disc", 10)
    p = g.save(tmp_path / "g.json")
    g2 = Gait.load(p)
    np.testing.assert_array_equal(g.pack(), g2.pack())
    assert g2.info["period"] == g.period


def test_design_reports_what_it_promises():
    # the diagnostics against a simulated step and the robot's kinematics
    r, g = robot("compass_disc"), gait("compass_disc", 12)
    i = g.info
    s = nominal_run("compass_disc", 12).steps[0]
    # the simulator's guard (the swing foot reaching the ground) ends the step at q_N^-
    assert abs(s.x_minus[r.n - 1] - g.q_minus) < 1e-9
    # step length: distance between the feet in the nominal end configuration
    # (the stance foot is the origin); the period and the horizontal walking
    # speed: from the simulated step's duration
    Qm, _ = nominal_velocity(r, g, [g.q_minus])
    foot = r.point("swing_foot", Qm[0])
    assert abs(np.linalg.norm(foot) - i["step_length"]) < 1e-12
    assert abs(s.step_length - i["step_length"]) < 1e-9
    assert abs(s.period - g.period) < 1e-9
    assert abs(foot[0] / s.period - i["speed"]) < 1e-9
    # friction (largest at the impact), lift-off and the torques (largest at the
    # ends of the step, on both grids) as monitored by the closed loop
    env = r.params.environment
    assert s.required_friction <= env.friction
    assert abs(s.required_friction - i["required_friction"]) < 1e-8
    assert s.liftoff_velocity > 0
    assert abs(s.liftoff_velocity - i["trailing_liftoff_velocity"]) < 1e-9
    np.testing.assert_allclose(s.max_torque, i["max_torque"], rtol=1e-9)
    assert s.min_normal_force > 0 and i["min_normal_force"] > 0
    # the clearance along the simulated swing, where the full clearance is due
    # (outside the midstance band and its ramp, before the ramp down to the landing)
    tr = nominal_run("compass_disc", 12)
    L, band = r.params.leg.length, DEFAULT_SCUFF_BAND * r.params.leg.length
    d = np.abs(tr.swing_ahead[tr.step_index == 0])
    due = (d >= (1 + BAND_RAMP) * band) & (d <= (1 - END_RAMP) * np.linalg.norm(foot))
    assert due.sum() > 10
    assert tr.swing_height[tr.step_index == 0][due].min() >= DEFAULT_CLEARANCE * L - 1e-9
    assert i["min_clearance"] >= DEFAULT_CLEARANCE * L - 1e-9


def test_uphill_request_fails_with_the_gravity_impulse_message():
    """11.5 deg uphill with 5 deg steps: the stance leg leans 6.5 to 16.5 deg
    back from the vertical (the hip behind the stance foot all step), so the
    net gravity impulse is negative.  At 12 deg steps the message is the
    same, after 41 s of CPU of multi-start instead of 7."""
    r = robot("compass_disc").with_params(slope=-0.2)
    with pytest.raises(dw.DesignError, match="net gravity impulse over the step is negative"):
        design_gait(r, step_angle=np.radians(5))


def test_bad_requests_are_input_errors():
    with pytest.raises(dw.InputError, match="step angle"):
        design_gait(robot("compass_disc"), step_angle=np.radians(60))
    with pytest.raises(dw.InputError, match="has no disc"):
        design_gait(robot("compass_gait"), step_angle=0.2)


def test_design_keeps_a_robot_within_its_declared_torque_limits():
    # examples/my_walker.toml declares [limits] torque = {q_d = 45, q_r = 25}
    # [N m]: the design constrains the orbit's torques by them (this design
    # raised AttributeError before: the limits are named by coordinate)
    from pathlib import Path

    r = dw.load_robot(Path(__file__).parents[1] / "examples" / "my_walker.toml")
    g = design_gait(r, step_angle=np.radians(12))
    lim = r.params.limits.torque
    names = r.params.actuated_coordinates
    peak = g.info["max_torque"]
    for k, v in lim.items():
        assert peak[names.index(k)] <= v * (1 + 1e-6), (k, peak, v)
