"""Sensors and state estimators: the sensor models against their datasheet
definitions, the Kalman algebra against scipy's discrete Riccati solution,
the EKF's impact reset against the impact map, the estimate's error
against the noise, and seeded runs on both engines."""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from conftest import discwalker_cli, message_lines
from discwalker.app.experiment import Experiment
from discwalker.closedloop import layout as L
from discwalker.closedloop.loop import ClosedLoop, load_estimator, load_trig
from discwalker.closedloop.sampling import Sampling
from discwalker.closedloop.sensing import ESTIMATOR_INFO, Estimator, Sensing, parse_sensing
from discwalker.control import _estimator as E
from discwalker.control import _sensors as S
from discwalker.description import load_params, parse_params, to_toml
from discwalker.description.sensors import (
    Accelerometer,
    Contacts,
    Encoders,
    Gyro,
    SensorSuite,
)
from discwalker.dynamics.codegen import load_kernels
from discwalker.errors import InputError
from discwalker.gait.orbit import nominal_velocity
from discwalker.impact.plastic import impact_map, relabel_matrix

RATE = 1000.0


@functools.cache
def orbit():
    e = Experiment.from_values({"from_orbit": True})
    m = e.model()
    g = e.gait(m)
    c = e.controller(m, g)
    return e, m, g, c, e.initial_state(m, g)


def loop_with(suite, estimator="ekf", seed=1):
    e, m, _, c, _ = orbit()
    sens = Sensing(suite, Estimator.parse(estimator), seed)
    return ClosedLoop(m, c.blocks(), checks=e.checks(), sampling=Sampling(RATE, sensing=sens))


@functools.cache
def rigid_walk(suite, estimator="ekf", seed=1, steps=3):
    return loop_with(suite, estimator, seed).simulate(orbit()[4], steps=steps)


def scaled_suite(scale: float) -> SensorSuite:
    """The preset's parts with every noise, bias and resolution scaled by
    ``scale`` (0: exact), ideal contact signal."""
    counts = 2**32 if scale == 0 else int(min(2**32, 4096 / scale))
    return SensorSuite(
        Encoders(counts),
        Gyro(2.44e-4 * scale, bias=1.7e-3 * scale, bias_walk=2e-5 * scale),
        Accelerometer(1.72e-3 * scale),
    )


# ---------------------------------------------------------------- sensor models


def suite_block(suite, robot=None):
    m = robot or orbit()[1]
    return Sensing(suite).sensor_block(m, RATE)


def test_motor_side_encoders_multiply_the_resolution_by_the_gear_and_backlash_is_a_play():
    m = orbit()[1]
    sens = Sensing(SensorSuite(Encoders(4096, backlash=0.01)))
    steps = sens.encoder_steps(m)
    gears = [m.params.motors[c].gear_ratio for c in m.coordinates[:-1]]  # 4 and 30
    assert np.allclose(steps, 2 * np.pi / (4096 * np.array(gears)))
    joint = Sensing(SensorSuite(Encoders(4096, motor_side=False))).encoder_steps(m)
    assert np.allclose(joint, 2 * np.pi / 4096)
    b = suite_block(SensorSuite(Encoders(4096, backlash=0.01)))
    R = relabel_matrix(m)
    n = m.n
    x = np.zeros(2 * n)
    reads = []
    path = np.r_[np.linspace(0, 0.05, 26), np.linspace(0.05, 0.0, 26)]
    for k, a in enumerate(path):
        x[1] = a  # the hip joint q_r (leg a stands: the physical joint)
        S.sense(b, x, R, k == 0)
        reads.append(b[S.SN_ENC + 1])
    reads = np.array(reads)
    step = steps[1]
    assert np.allclose(reads / step, np.round(reads / step), atol=1e-9)  # on the grid
    # going up the reading lags by half the play, coming down it leads by it
    assert reads[25] == pytest.approx(0.05 - 0.005, abs=step)
    assert reads[-1] == pytest.approx(0.005, abs=step)
    assert np.all(np.diff(reads[:26]) >= 0) and np.all(np.diff(reads[26:]) <= 0)


def test_gyro_noise_bias_and_filter_follow_the_datasheet_definitions():
    nd, bw = 2.44e-4, 116.0
    b = suite_block(SensorSuite(gyro=Gyro(nd, bias=0.01, bandwidth=bw)))
    m = orbit()[1]
    R = relabel_matrix(m)
    x = np.zeros(2 * m.n)
    x[m.n + 2] = 0.5  # dq_N: leg a's rate while it stands
    S.seed_noise(7)
    out = np.empty(40000)
    for k in range(out.size):
        S.sense(b, x, R, k == 0)
        out[k] = b[S.SN_GYRO]
    a = np.exp(-2 * np.pi * bw / RATE)
    # white noise of density ND averaged over a period, then the low-pass
    expect = nd * np.sqrt(RATE / 2) * np.sqrt((1 - a) / (1 + a))
    assert np.std(out) == pytest.approx(expect, rel=0.03)
    assert np.mean(out) == pytest.approx(0.5 + 0.01, abs=3 * expect / np.sqrt(out.size / 10))
    # a unit step of the rate reaches 1 - a^k after k samples (first-order low-pass)
    b = suite_block(SensorSuite(gyro=Gyro(0.0, bandwidth=bw)))
    x[m.n + 2] = 0.0
    S.sense(b, x, R, True)
    x[m.n + 2] = 1.0
    seq = []
    for _ in range(5):
        S.sense(b, x, R, False)
        seq.append(b[S.SN_GYRO])
    assert np.allclose(seq, 1 - a ** np.arange(1, 6))


def test_accelerometer_reads_gravity_tilt_at_rest_and_the_body_acceleration_in_motion():
    m = orbit()[1]
    R = relabel_matrix(m)
    g = m.params.environment.gravity
    b = suite_block(SensorSuite(accelerometer=Accelerometer(0.0, range=50.0)))
    x = np.zeros(2 * m.n)
    x[2] = 0.2  # leg a at 0.2 rad from the vertical
    b[S.SN_V_IMU : S.SN_V_IMU + 2] = (0.3, -0.1)
    S.sense(b, x, R, True)
    S.sense(b, x, R, False)  # the hip at constant velocity: gravity only
    af, au = b[S.SN_ACC], b[S.SN_ACC + 1]
    assert (af, au) == pytest.approx((-g * np.sin(0.2), g * np.cos(0.2)), abs=1e-12)
    assert E.gravity_tilt(af, au) == pytest.approx(0.2, abs=1e-12)
    # the hip's velocity changes by dv over a period: (dv / T + g) in the body axes
    b[S.SN_V_IMU : S.SN_V_IMU + 2] = (0.3 + 2e-3, -0.1 - 1e-3)
    S.sense(b, x, R, False)
    fx, fz = 2.0, -1.0 + g
    c, s = np.cos(0.2), np.sin(0.2)
    assert b[S.SN_ACC] == pytest.approx(fx * c - fz * s, abs=1e-9)
    assert b[S.SN_ACC + 1] == pytest.approx(fx * s + fz * c, abs=1e-9)
    # a touchdown's velocity jump over one period saturates the reading
    b[S.SN_V_IMU : S.SN_V_IMU + 2] = (0.0, 0.5)
    S.sense(b, x, R, False)
    assert np.max(np.abs(b[S.SN_ACC : S.SN_ACC + 2])) == 50.0


def test_contact_switch_threshold_and_delay():
    m = orbit()[1]
    R = relabel_matrix(m)
    b = suite_block(SensorSuite(contact=Contacts(threshold=5.0, delay=0.003)))
    x = np.zeros(2 * m.n)
    forces = [0, 0, 4, 6, 20, 20, 20, 20, 20, 20]
    seen = []
    for k, f in enumerate(forces):
        b[S.SN_FN + 1] = f
        S.sense(b, x, R, k == 0)
        seen.append(b[S.SN_CONTACT + 1])
    # closes at the first force above 5 N (sample 3), reported 3 samples later
    assert seen == [0] * 6 + [1] * 4


# ------------------------------------------------------------- Kalman algebra


def test_kalman_gain_of_a_linear_system_is_the_discrete_riccati_solution():
    """The EKF's own predict and sequential scalar updates on a linear system
    (two coordinates with white accelerations and a gyro bias, encoders on
    both, a gyro on the second, a fused angle) converge to the steady-state
    Kalman filter that ``scipy.linalg.solve_discrete_are`` gives."""
    n, T = 2, 0.02
    ne = 2 * n + 1
    A = np.zeros((ne, ne))
    A[:n, n : 2 * n] = np.eye(n)
    PHI = np.empty((ne, ne))
    E.transition(A, T, PHI, np.empty((ne, ne)))
    assert np.allclose(PHI, scipy.linalg.expm(A * T))  # A^2 = 0: exact
    Q = np.empty((ne, ne))
    E.white_acceleration_noise(Q, n, 3.0, 1e-4, T)
    H = np.zeros((4, ne))
    H[0, 0] = H[1, 1] = 1.0
    H[2, n + 1] = H[2, ne - 1] = 1.0  # gyro: rate + bias
    H[3, 0] = H[3, 1] = 1.0  # a fused angle of both
    r = np.array([1e-6, 4e-6, 1e-4, 1e-3])
    P = np.eye(ne)
    x = np.zeros(ne)
    ph = np.empty(ne)
    tmp = np.empty((ne, ne))
    for _ in range(3000):
        E.predict_covariance(P, PHI, Q, tmp)
        prior = P.copy()
        for i in range(4):
            E.scalar_update(x, P, H[i].copy(), 0.0, r[i], 0.0, ph)
    X = scipy.linalg.solve_discrete_are(PHI.T, H.T, Q, np.diag(r))
    assert np.allclose(prior, X, rtol=1e-8, atol=1e-14)
    K = X @ H.T @ np.linalg.inv(H @ X @ H.T + np.diag(r))
    # the sequential updates' gain: the correction of a unit innovation
    Kseq = np.empty((ne, 4))
    for j in range(4):
        xs, Ps = np.zeros(ne), prior.copy()
        z = np.eye(4)[j]
        for i in range(4):
            E.scalar_update(xs, Ps, H[i].copy(), z[i] - H[i] @ xs, r[i], 0.0, ph)
        Kseq[:, j] = xs
    assert np.allclose(Kseq, K, rtol=1e-8, atol=1e-12)


def test_mechanical_covariance_prediction_is_the_dense_one():
    """The EKF's structured ``PHI P PHI^T + Q`` (``PHI = I + T A`` with A's
    rows of a mechanical system) equals the dense product."""
    n, T = 3, 1e-3
    ne = 2 * n + 2
    rng = np.random.default_rng(5)
    A = np.zeros((ne, ne))
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n, : 2 * n] = rng.normal(size=(n, 2 * n)) * 30
    G = rng.normal(size=(ne, ne))
    P0 = G @ G.T
    Q = np.empty((ne, ne))
    E.white_acceleration_noise(Q, n, 2.0, 1e-3, T)
    PHI = np.eye(ne) + T * A
    dense = PHI @ P0 @ PHI.T + Q
    P = P0.copy()
    E.predict_covariance_mechanical(P, A[n : 2 * n, : 2 * n], T, n, 2.0, 1e-3, np.empty((ne, ne)))
    assert np.allclose(P, dense, rtol=1e-12, atol=1e-12)
    # a cyclic coordinate (the disc's: its angle and speed enter no
    # acceleration) is left out of the sums: the same result
    A[n : 2 * n, [0, n]] = 0.0
    PHI = np.eye(ne) + T * A
    dense = PHI @ P0 @ PHI.T + Q
    for cyclic in (-1, 0):
        P = P0.copy()
        E.predict_covariance_mechanical(
            P, A[n : 2 * n, : 2 * n], T, n, 2.0, 1e-3, np.empty((ne, ne)), cyclic
        )
        assert np.allclose(P, dense, rtol=1e-12, atol=1e-12), cyclic
        assert np.array_equal(P, P.T)
    P = P0.copy()
    E.predict_covariance_linear(P, A, T, Q, np.empty((ne, ne)))
    assert np.allclose(P, dense, rtol=1e-12, atol=1e-12)
    # the unit-row update is the general one
    x1, x2, P1, P2 = np.zeros(ne), np.zeros(ne), P0.copy(), P0.copy()
    h = np.zeros(ne)
    h[2 * n] = h[2 * n + 1] = 1.0
    E.scalar_update(x1, P1, h, 0.3, 0.5, 0.0, np.empty(ne))
    E.scalar_update_rows(x2, P2, 2 * n, 2 * n + 1, 0.3, 0.5, 0.0, np.empty(ne))
    assert np.allclose(x1, x2, rtol=1e-13) and np.allclose(P1, P2, rtol=1e-12, atol=1e-13)


def test_the_process_noise_is_q_acc_start_until_the_first_touchdown_then_q_acc():
    """The compiled prediction (``ekf_predict``) of the same block before the
    first touchdown and after one differs only by the noise's intensity: the
    covariances differ by ``(q_acc - q_acc_start) [[T^3/3, T^2/2], [T^2/2,
    T]]`` on each coordinate's (angle, speed) pair, by hand, and the estimates
    not at all; the defaults: 5e-4 (at most ``q_acc``) without a gyro,
    ``q_acc`` with one (no schedule)."""
    _, m, _, _, x0 = orbit()
    est = load_estimator(m)
    n = m.n
    ne = 2 * n + 2
    lay = E.estimator_layout(n)
    q_acc, q_start = 0.02, 3e-4
    sens = Sensing(SensorSuite(Encoders(4096)), Estimator(q_acc=q_acc, q_acc_start=q_start))
    blk = sens.estimator_block(m, RATE, 0.006)
    est.estimator_start(blk, x0)
    rng = np.random.default_rng(11)
    G = rng.normal(size=(ne, ne)) * 1e-3
    blk[lay.slice("P")] = (G @ G.T + 1e-6 * np.eye(ne)).ravel()
    u, arm = np.array([1.5, -3.0]), np.zeros(n - 1)
    out = {}
    for td in (0, 1, 4):
        b = blk.copy()
        b[lay["touchdowns"]] = td
        est.ekf_predict(b, m.p, u, arm, False)
        out[td] = b
    T = 1.0 / RATE
    dQ = np.zeros((ne, ne))
    for i in range(n):
        dQ[i, i] = T**3 / 3
        dQ[i, n + i] = dQ[n + i, i] = T**2 / 2
        dQ[n + i, n + i] = T
    P0, P1 = (out[k][lay.slice("P")].reshape(ne, ne) for k in (0, 1))
    assert np.allclose(P1 - P0, (q_acc - q_start) * dQ, rtol=1e-9, atol=1e-20)
    assert np.array_equal(P1, out[4][lay.slice("P")].reshape(ne, ne))
    assert np.array_equal(out[0][lay.slice("xhat")], out[1][lay.slice("xhat")])
    tilt_only = SensorSuite(Encoders(4096))
    with_gyro = m.params.sensors
    assert Estimator().start_noise(tilt_only) == 5e-4
    assert Estimator().start_noise(with_gyro) == Estimator().process_noise(with_gyro) == 1.0
    assert Estimator(q_acc=0.5).start_noise(tilt_only) == 5e-4
    assert Estimator(q_acc=1e-4).start_noise(tilt_only) == 1e-4  # never above q_acc
    b = Sensing(with_gyro).estimator_block(m, RATE, 0.006)
    assert b[lay["q_start"]] == b[lay["q_acc"]] == 1.0


def test_a_standing_start_walks_with_a_1e_2_tilt_output_where_constant_noise_falls():
    """The paper's start from rest on the rigid engine with the encoders, the
    switches and a tilt output of 1e-2 rad noise (no gyro): with the process
    noise constant at q_acc = 0.01 (the setting before q_acc_start; seeds 0
    and 1) the robot falls back in step 0, its slow first step creeping over
    the vertical; with the default q_acc_start (5e-4 until the first
    touchdown) the same seeds walk (3 steps: past the creep, two impacts)."""
    from discwalker.app.estimation import RATE as rate
    from discwalker.app.estimation import STARTS, TILT_SUITE, _walk

    base = {"controller": "paper", **STARTS["rest"], "engine": "rigid", "control_rate": rate}
    for seed in (0, 1):
        sensors = f"{TILT_SUITE},tilt.noise=0.01,seed={seed}"
        old = _walk({**base, "estimator": "ekf,q_acc_start=0.01", "sensors": sensors}, 3)
        new = _walk({**base, "estimator": "ekf", "sensors": sensors}, 3)
        assert not old["walks"] and "falls backwards" in old["reason"], (seed, old)
        assert old["reason"].endswith("in step 0"), (seed, old)
        assert new["walks"], (seed, new)


def test_the_gate_rejects_an_outlier_and_leaves_the_estimate_alone():
    x, P = np.zeros(2), np.eye(2) * 1e-2
    h = np.array([1.0, 0.0])
    assert not E.scalar_update(x, P, h, 10.0, 1e-2, 25.0, np.empty(2))
    assert np.all(x == 0) and np.all(P == np.eye(2) * 1e-2)
    assert E.scalar_update(x, P, h, 0.1, 1e-2, 25.0, np.empty(2))
    assert x[0] == pytest.approx(0.05)


@pytest.mark.parametrize("robot", ["compass_disc", "torso_disc"])
def test_kernels_that_share_their_sines_equal_the_generated_ones_to_the_last_bit(robot):
    """The EKF's prediction and the rigid engine's sensors evaluate the
    ``*_t`` variants of the generated kernels (closedloop/trig.py): the same
    arithmetic on a table of sines and cosines, so the same bits as the
    kernels on random states, and no sine left in them."""
    from discwalker.closedloop.trig import TRIG_KERNELS

    e = Experiment.from_values({"robot": robot})
    m = e.model()
    kern, trig = load_kernels(m.structure), load_trig(m)
    n = m.n
    rng = np.random.default_rng(11)
    tr = np.empty(trig.NTRIG)
    slot = E.estimator_layout(n).slice("trig")
    assert 0 < trig.NTRIG <= slot.stop - slot.start
    for _ in range(50):
        q, dq = rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)
        trig.trig_values(q, tr)
        for name in TRIG_KERNELS:
            shape = {
                "mass_matrix": (n, n),
                "bias": (n,),
                "point_jacobians": (kern.NPOINTS, 2, n),
                "point_jdot_dq": (kern.NPOINTS, 2),
                "com_kinematics": (2, n + 1),
            }[name]
            a, b = np.full(shape, np.nan), np.full(shape, np.nan)
            with_dq = name in ("bias", "point_jdot_dq", "com_kinematics")
            args = (q, dq) if with_dq else (q,)
            getattr(kern, name)(*args, m.p, a)
            getattr(trig, name + "_t")(*args, tr, m.p, b)
            assert np.array_equal(a, b), (name, a - b)
    src = Path(trig.__file__).read_text()
    body = src[src.index("def mass_matrix_t") :]
    assert "math.sin(" not in body and "math.cos(" not in body


# -------------------------------------------------------------- impact reset


@functools.cache
def pre_impact():
    """The nominal orbit's state just before impact (on the guard)."""
    _, m, g, _, _ = orbit()
    Q, DQ = nominal_velocity(m, g, [g.q_minus])
    return Q[0], DQ[0]


def estimator_block(timed: bool):
    e, m, _, c, _ = orbit()
    sens = Sensing(SensorSuite(Encoders(4096)), Estimator(timed_reset=timed))
    return sens.estimator_block(m, RATE, 0.006)


def test_impact_jacobian_is_the_impact_maps_with_the_relabeling():
    m = orbit()[1]
    est = load_estimator(m)
    q, dq = pre_impact()
    n = m.n
    R = relabel_matrix(m)
    arm = np.zeros(n - 1)
    ne = 2 * n + 2
    xp, J = np.empty(ne), np.empty((ne, ne))
    est.impact_map_jacobian(q, dq, m.p, arm, R, xp, J)
    imp = impact_map(m, q, dq)
    assert np.allclose(xp[:n], imp.q, atol=1e-13) and np.allclose(xp[n : 2 * n], imp.dq, atol=1e-12)
    x = np.r_[q, dq]
    fd = np.empty((2 * n, 2 * n))
    for j in range(2 * n):
        h = 1e-6
        a, b = x.copy(), x.copy()
        a[j] += h
        b[j] -= h
        ia, ib = impact_map(m, a[:n], a[n:]), impact_map(m, b[:n], b[n:])
        fd[:, j] = (np.r_[ia.q, ia.dq] - np.r_[ib.q, ib.dq]) / (2 * h)
    assert np.allclose(J[: 2 * n, : 2 * n], fd, rtol=1e-6, atol=1e-7)
    # the gyro's bias and filter state go through unchanged
    assert np.array_equal(J[2 * n :, 2 * n :], np.eye(2)) and not np.any(J[2 * n :, : 2 * n])
    assert not np.any(J[: 2 * n, 2 * n :])


def test_untimed_reset_is_the_impact_map_applied_to_the_estimate():
    """The reset at the detection instant: ``x+ = Delta(x-)`` exactly and
    ``P+ = J P- J^T + E[tau^2] v v^T + diag(0, imp_var, 0)``."""
    _, m, _, _, _ = orbit()
    est = load_estimator(m)
    n = m.n
    ne = 2 * n + 2
    lay = E.estimator_layout(n)
    blk = estimator_block(False)
    q, dq = pre_impact()
    q = q + np.array([1e-3, -2e-3, 1.5e-3])  # an estimate off the guard
    xm = np.r_[q, dq + 0.05, 2e-3, 0.7]  # with a bias and a filter state
    rng = np.random.default_rng(3)
    G = rng.normal(size=(ne, ne)) * 1e-3
    Pm = G @ G.T + 1e-6 * np.eye(ne)
    blk[lay.slice("xhat")] = xm
    blk[lay.slice("P")] = Pm.ravel()
    R = relabel_matrix(m)
    urel = np.linalg.inv(R).T[: n - 1, : n - 1]
    u = np.array([1.5, -3.0])
    arm = np.zeros(n - 1)
    assert est.impact_reset(blk, m.p, arm, R, u, urel)
    imp = impact_map(m, q, xm[n : 2 * n])
    xp = blk[lay.slice("xhat")]
    assert np.allclose(xp[:n], imp.q, atol=1e-13)
    assert np.allclose(xp[n : 2 * n], imp.dq, atol=1e-12)
    assert xp[-1] == xm[-1] and xp[-2] == xm[-2]
    J = np.zeros((ne, ne))
    est.impact_map_jacobian(q, xm[n : 2 * n], m.p, arm, R, np.empty(ne), J)
    fm = np.r_[xm[n : 2 * n], m.forward_dynamics(q, xm[n : 2 * n], u)]
    fp = np.r_[xp[n : 2 * n], m.forward_dynamics(xp[:n], xp[n : 2 * n], urel @ u)]
    v = np.r_[fp - J[: 2 * n, : 2 * n] @ fm, 0.0, 0.0]
    Qi = blk[lay["tau_sq"]] * np.outer(v, v)
    Qi[n : 2 * n, n : 2 * n] += blk[lay["imp_var"]] * np.eye(n)
    assert np.allclose(
        blk[lay.slice("P")].reshape(ne, ne), J @ Pm @ J.T + Qi, rtol=1e-9, atol=1e-15
    )


def test_timed_reset_is_the_impact_map_at_the_estimates_guard_crossing():
    """The default reset: an estimate that flowed ``tau`` past its guard is
    rewound to it, mapped by the impact and flowed on ``tau``; its Jacobian
    (the saltation matrix) is the reset's own, by finite differences."""
    _, m, _, _, _ = orbit()
    est = load_estimator(m)
    n = m.n
    ne = 2 * n + 2
    lay = E.estimator_layout(n)
    qg, dqg = pre_impact()
    u = np.array([1.5, -3.0])
    R = relabel_matrix(m)
    urel = np.linalg.inv(R).T[: n - 1, : n - 1]
    arm = np.zeros(n - 1)
    tau = 4e-4
    xg = np.r_[qg, dqg]

    def flow(x, uu, dt, steps=50):  # RK4, fine steps: the reference flow
        h = dt / steps
        for _ in range(steps):
            f = lambda y: np.r_[y[n:], m.forward_dynamics(y[:n], y[n:], uu)]  # noqa: E731
            k1 = f(x)
            k2 = f(x + h / 2 * k1)
            k3 = f(x + h / 2 * k2)
            k4 = f(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    xm = flow(xg, u, tau)  # the estimate tau after its guard crossing

    def reset(x):
        blk = estimator_block(True)
        blk[lay.slice("xhat")] = np.r_[x, 0.0, 0.0]
        blk[lay.slice("P")] = (1e-6 * np.eye(ne)).ravel()
        assert est.impact_reset(blk, m.p, arm, R, u, urel)
        return blk[lay.slice("xhat")][: 2 * n].copy(), blk[lay.slice("A")].reshape(ne, ne).copy()

    xp, J = reset(xm)
    imp = impact_map(m, qg, dqg)
    expect = flow(np.r_[imp.q, imp.dq], urel @ u, tau)
    # Heun's rewind and flow: second order in tau (tau^3 |f''| ~ 1e-8)
    assert np.allclose(xp, expect, atol=1e-7)
    fd = np.empty((2 * n, 2 * n))
    for j in range(2 * n):
        h = 1e-6
        a, b = xm.copy(), xm.copy()
        a[j] += h
        b[j] -= h
        fd[:, j] = (reset(a)[0] - reset(b)[0]) / (2 * h)
    # the saltation matrix is the reset's Jacobian to first order in tau
    assert np.allclose(J[: 2 * n, : 2 * n], fd, rtol=2e-2, atol=2e-2 * np.max(np.abs(fd)))
    assert not np.allclose(J[: 2 * n, : 2 * n], reset_jacobian_untimed(xm), atol=1e-3)


def reset_jacobian_untimed(x):
    m = orbit()[1]
    est = load_estimator(m)
    n = m.n
    J = np.zeros((2 * n + 2, 2 * n + 2))
    R = relabel_matrix(m)
    est.impact_map_jacobian(x[:n], x[n:], m.p, np.zeros(n - 1), R, np.empty(2 * n + 2), J)
    return J[: 2 * n, : 2 * n]


# ------------------------------------------------------------------- walks


def test_estimation_error_shrinks_to_the_exact_state_as_the_noise_vanishes():
    rms = {}
    for scale in (1.0, 0.1, 0.01, 0.0):
        tr = rigid_walk(scaled_suite(scale))
        assert tr.status.ok, (scale, tr.status)
        rms[scale] = np.array(tr.estimation_summary()["rms"])
    n = orbit()[1].n
    for a, b in ((1.0, 0.1), (0.1, 0.01)):
        assert np.all(rms[b] < rms[a]), (a, b, rms[a], rms[b])
    assert np.all(rms[0.01] < 0.1 * rms[1.0]), (rms[0.01], rms[1.0])
    # exact sensors: the estimate is the state, up to the model's own
    # approximations (the Taylor prediction, the accelerometer read at the
    # period's middle, the impact's rewind) that the bias state, whose prior is
    # wide (0.02 rad/s), takes up: observed 4.6e-5 rad, 9e-5 rad/s
    assert np.all(rms[0.0][:n] < 1e-4) and np.all(rms[0.0][n:] < 3e-4), rms[0.0]


def test_ordinary_parts_walk_with_every_estimator_and_the_ekf_is_the_most_accurate():
    suite = orbit()[1].params.sensors
    out = {}
    for kind in ("ekf", "complementary", "difference"):
        tr = rigid_walk(suite, kind)
        out[kind] = (tr.status.ok, np.array(tr.estimation_summary()["rms"]))
    assert out["ekf"][0] and out["complementary"][0]
    ekf = out["ekf"][1]
    # the tilt to better than 1e-3 rad; every coordinate better than the others'
    assert ekf[2] < 1e-3, ekf
    assert np.all(ekf <= out["complementary"][1] * 1.05), out


def test_seeded_runs_repeat_bit_for_bit_and_the_seed_matters():
    suite = orbit()[1].params.sensors
    x0 = orbit()[4]
    a = loop_with(suite, seed=3).simulate(x0, steps=2)
    b = loop_with(suite, seed=3).simulate(x0, steps=2)
    c = loop_with(suite, seed=4).simulate(x0, steps=2)
    for k in ("t", "q", "dq", "u", "estimation_error"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert not np.array_equal(a.estimation_error, c.estimation_error[: len(a.t)])


def test_mujoco_walk_with_sensors_and_ekf_is_seeded_and_estimates_the_tilt():
    from discwalker.closedloop.mujoco_engine import simulate_mujoco

    suite = orbit()[1].params.sensors
    x0 = orbit()[4]
    a = simulate_mujoco(loop_with(suite, seed=5), x0, steps=3)
    b = simulate_mujoco(loop_with(suite, seed=5), x0, steps=3)
    assert a.status.ok, a.status
    assert np.array_equal(a.q, b.q) and np.array_equal(a.estimation_error, b.estimation_error)
    rms = np.array(a.estimation_summary()["rms"])
    assert rms[2] < 2e-3, rms  # q_N
    assert all(s.estimation_rms is not None for s in a.steps)


# ------------------------------------------------------------- description


def test_sensor_section_round_trips_and_bad_fields_are_refused_with_one_line():
    p = load_params("compass_disc")
    assert p.sensors.encoders.counts == 4096 and p.sensors.gyro.bandwidth == 116.0
    assert parse_params(to_toml(p)) == p
    text = to_toml(p)
    cases = {
        "counts = 4096.0": ("counts = 3.5", "sensors.encoders.counts"),
        "noise_density = 0.000244": ("noise_density = -1.0", "sensors.gyro.noise_density"),
        'imu_body = "leg_a"': ('imu_body = "torso"', "no [torso]"),
        "threshold = 5.0": ("threshold = 5.0, wobble = 1.0", "sensors.contact.wobble"),
    }
    for old, (new, needle) in cases.items():
        assert old in text, old
        with pytest.raises(InputError, match=needle.replace("[", r"\[").replace("]", r"\]")) as ei:
            parse_params(text.replace(old, new, 1), "bad.toml")
        assert "\n" not in str(ei.value)


def test_sensors_option_parses_changes_and_refuses_bad_specs():
    p = load_params("compass_disc")
    s = parse_sensing(
        "robot,gyro.noise_density=1e-3,encoders.counts=1024,tilt.noise=0.01,seed=7", p
    )
    assert s.seed == 7 and s.suite.gyro.noise_density == 1e-3 and s.suite.encoders.counts == 1024
    assert s.suite.tilt.noise == 0.01 and s.suite.gyro.bias == p.sensors.gyro.bias
    assert parse_sensing("robot,accelerometer=none", p).suite.accelerometer is None
    for spec, needle in (
        ("robot,gyro.wobble=1", "unknown field"),
        ("robot,magnetometer.x=1", "unknown part"),
        ("robot,encoders.counts=10.5", "integer"),
        ("robot,seed=-1", "seed"),
        ("robot,gyro.bandwidth=0", "sensors.gyro.bandwidth"),
    ):
        with pytest.raises(InputError, match=needle):
            parse_sensing(spec, p)
    for spec, needle in (
        ("ekf,q_acc_start=0", "q_acc_start = 0.0: must be a number > 0 [rad^2/s^3]"),
        ("ekf,q_acc_start=nan", "q_acc_start = nan: must be a number > 0"),
        ("ekf,q_acc_start=fast", "q_acc_start = 'fast'"),
    ):
        with pytest.raises(InputError, match=re.escape(needle)) as err:
            Estimator.parse(spec)
        assert len(str(err.value).splitlines()) == 1
    assert Estimator.parse("ekf,q_acc_start=2e-4").q_acc_start == 2e-4
    with pytest.raises(InputError, match="no \\[sensors\\]"):
        parse_sensing("robot", load_params("compass_gait"))
    with pytest.raises(InputError, match="needs an absolute angle"):
        Sensing(SensorSuite(Encoders(4096)), Estimator("difference")).check(orbit()[1], RATE)


def cli(*args):
    return discwalker_cli(*args, timeout=600)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--sensors", "robot"], "acts only with --control-rate"),
        (["--control-rate", "1000", "--estimator", "ekf"], "acts only with --sensors"),
        (["--control-rate", "1000", "--sensors", "robot,gyro.x=1"], "unknown field"),
        (["--control-rate", "1000", "--sensors", "robot", "--estimator", "kalman"], "allowed"),
        (
            ["--control-rate", "1000", "--sensors", "robot", "--estimator", "ekf,q_acc_start=-1"],
            "q_acc_start = -1.0: must be a number > 0",
        ),
        (["--control-rate", "1000", "--sensors", "robot", "--noise", "imu=0.001"], "give one"),
    ],
)
def test_cli_bad_sensor_input_exits_2_with_one_line(args, needle):
    r = cli("simulate", "--from-orbit", "--steps", "1", *args)
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and len(message_lines(r.stderr)) == 1, r.stderr


def test_cli_walk_writes_the_estimation_error(tmp_path):
    r = cli(
        "simulate", "--from-orbit", "--steps", "2", "--control-rate", "1000",
        "--sensors", "robot,seed=2", "--out", str(tmp_path),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    est = summary["estimation"]
    assert est["coordinates"] == ["q_d", "q_r", "q_N", "dq_d", "dq_r", "dq_N"]
    assert all(v > 0 for v in est["rms"]) and est["rms"][2] < 1e-3
    rows = json.loads((tmp_path / "steps.json").read_text())
    assert len(rows[0]["estimation_rms"]) == 6
    assert (tmp_path / "estimation.png").exists()
    # the manifest records every estimator setting as the run resolved it
    man = json.loads((tmp_path / "manifest.json").read_text())
    control = man["resolved"]["applied"]["control"]
    assert control["estimator"] == "ekf"
    settings = control["estimator_settings"]
    assert settings["q_acc"] == settings["q_acc_start"] == 1.0  # a gyro: no schedule
    assert set(settings) == {"kind", *ESTIMATOR_INFO}
    z = np.load(tmp_path / "trajectory.npz")
    assert z["estimation_error"].shape == (len(z["t"]), 6)
    assert int(L.HEADER["estimator"]) > 0


def test_robot_format_lists_every_sensor_field():
    from discwalker.description.sensors import SENSOR_INFO

    text = (Path(__file__).parents[1] / "docs" / "robot-format.md").read_text()
    for part, fields in SENSOR_INFO.items():
        assert f"`[sensors.{part}]`" in text, part
        for f, (unit, _) in fields.items():
            assert f"| `{f}` | {unit} |" in text, (part, f)


def test_a_bouncing_late_switch_detects_each_touchdown_once():
    """Contact switches 3 ms late that chatter for 4 ms after each change:
    the estimator detects every touchdown once (the lockout and the arming on
    the estimate ignore the chatter and the trailing foot) and walks."""
    suite = orbit()[1].params.sensors.replace({"contact.delay": 0.003, "contact.bounce": 0.004})
    loop = loop_with(suite, seed=2)
    tr = loop.simulate(orbit()[4], steps=4)
    assert tr.status.ok, tr.status
    # the detections: the estimator block's touchdown count, from a fresh run
    from discwalker.sim.hybrid import simulate as simulate_hybrid

    system = loop.hybrid_system(0.0, orbit()[4][:3])
    simulate_hybrid(system, orbit()[4], max_events=4, rtol=1e-9, atol=1e-9, record=False)
    oe = int(system.data[L.HEADER["estimator"]])
    lay = E.estimator_layout(3)
    # the run ends at the 4th impact, 3 ms before its switch reports it
    assert system.data[oe + lay["touchdowns"]] == 3


def test_an_imu_on_the_torso_estimates_a_torso_robot():
    e = Experiment.from_values({"robot": "torso_disc", "from_orbit": True})
    m = e.model()
    g = e.gait(m)
    c = e.controller(m, g)
    spec = "encoders.counts=4096,gyro.noise_density=2.44e-4,accelerometer.noise_density=1.72e-3"
    sens = parse_sensing(spec + ",contact.threshold=5,seed=1", m.params)
    assert sens.suite.body_for(True) == "torso"
    rows = sens.imu_rows(m)
    assert np.array_equal(rows[0], rows[1])  # the torso: the same body in both labels
    loop = ClosedLoop(m, c.blocks(), checks=e.checks(), sampling=Sampling(RATE, sensing=sens))
    tr = loop.simulate(e.initial_state(m, g), steps=3)
    assert tr.status.ok, tr.status
    rms = np.array(tr.estimation_summary()["rms"])
    assert rms[m.index("q_N")] < 1e-3, rms


def test_the_stored_estimator_study_is_what_the_code_computes():
    """One stored walk of docs/estimation.json recomputed (about a second):
    the EKF's RMS errors with the ordinary parts, paper's controller from the
    orbit, rigid engine, seed 0."""
    from discwalker.app.estimation import RATE, _walk

    stored = json.loads((Path(__file__).parents[1] / "docs" / "estimation.json").read_text())
    st = stored["rigid"]
    r = next(
        r
        for r in st["results"]
        if (r["estimator"], r["controller"], r["start"]) == ("ekf", "paper", "orbit")
    )
    values = {"estimator": "ekf", "controller": "paper", "from_orbit": True}
    fresh = _walk(
        {**values, "engine": "rigid", "control_rate": RATE, "sensors": "robot,seed=0"},
        st["steps"],
    )
    assert fresh["walks"] and r["ordinary"]["share"] == 1.0
    assert np.allclose(fresh["rms"], r["ordinary"]["rms"], rtol=1e-9, atol=0)
