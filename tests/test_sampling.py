"""Sampled-data control: zero-order hold on the core's time event, latency,
sensors (encoders, IMU, velocity estimator), the leg switch at the first
sample after touchdown, and the command-line options."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from conftest import discwalker_cli
from discwalker.app.experiment import Experiment
from discwalker.closedloop.loop import ClosedLoop
from discwalker.closedloop.sampling import Noise, Sampling
from discwalker.control import _sensors as S
from discwalker.errors import InputError


@functools.cache
def setup(**vals):
    e = Experiment.from_values({"from_rest": "-10,-20", **vals})
    m = e.model()
    g = e.gait(m)
    c = e.controller(m, g)
    return e, m, g, c, e.initial_state(m, g)


@functools.cache
def walk(rate=None, steps=30, delay=0.0, noise=None):
    e, m, g, c, x0 = setup()
    samp = (
        None
        if rate is None
        else Sampling(rate, delay, None if noise is None else Noise.parse(noise))
    )
    return ClosedLoop(m, c.blocks(), checks=e.checks(), sampling=samp).simulate(x0, steps=steps)


def pre_impact(tr):
    return np.array([s.x_minus for s in tr.steps])


def test_sampled_walk_at_1khz_matches_the_continuous_one():
    cont, samp = walk(None), walk(1000.0)
    assert cont.status.ok and samp.status.ok and len(samp.steps) == 30
    err = np.abs(pre_impact(samp)[-1] - pre_impact(cont)[-1])
    # configuration (q_r, q_N) within 1e-3 after 30 steps; the velocities and
    # the disc's neutral angle differ by the ZOH's O(u T / 2 J) (see docs)
    assert err[1] < 1e-3 and err[2] < 1e-3, err
    assert err[5] < 5e-3, err  # dq_N
    # Why the velocities cannot be within 1e-3 at 1 kHz: to first order a
    # zero-order hold is the continuous law delayed by half a period, so the
    # sampled walk lags the continuous one by T/2 and its pre-impact state is
    # x - (T/2) dx/dt.  The error is there from the first steps on and does
    # not grow (no bug accumulating at the impacts or the relabeling at
    # the first sample after touchdown): observed at 1 kHz dq_r -0.0187 vs
    # -(T/2) ddq_r = -0.0185, dq_d 0.42 vs 0.32, dq_N -0.0025 vs -0.0033 rad/s.
    m = setup()[1]
    n = m.n
    st = cont.steps[-1]
    i = int(np.flatnonzero(cont.t == st.t_impact)[0])  # the pre-impact point
    ddq = m.forward_dynamics(st.x_minus[:n], st.x_minus[n:], cont.u[i])
    lag = -0.5e-3 * np.r_[st.x_minus[n:], ddq]
    signed = pre_impact(samp)[-1] - pre_impact(cont)[-1]
    assert signed[4] == pytest.approx(lag[4], rel=0.1)  # dq_r
    for j in (1, 3, 5):  # q_r, dq_d, dq_N: sign and size of the half-period lag
        assert 0.6 < signed[j] / lag[j] < 1.5, (j, signed[j], lag[j])
    fifth = np.abs(pre_impact(samp)[4] - pre_impact(cont)[4])
    assert np.all(err[3:] < 1.1 * fifth[3:]), (err, fifth)  # no growth from step 5 to 30
    periods = [s.period for s in samp.steps[-10:]]
    periods_c = [s.period for s in cont.steps[-10:]]
    assert np.allclose(periods, periods_c, rtol=3e-3)  # observed 1.0-1.8e-3


def test_sampled_walk_converges_to_the_continuous_one_at_first_order():
    cont = pre_impact(walk(None, steps=10))[-1]
    rates = [1000.0, 2000.0, 4000.0, 8000.0]
    errs = np.array([np.abs(pre_impact(walk(r, steps=10))[-1] - cont) for r in rates])
    # observed order per coordinate (q_r, q_N, dq_d, dq_r, dq_N): ZOH is first
    # order, error ~ C T with C (per 1 ms) about 4e-4 (q_r), 2e-4 (q_N),
    # 0.42 (dq_d), 0.019 (dq_r), 0.0025 rad/s (dq_N) after 10 or 30 steps:
    # within 1e-3 for every velocity would take ~20 kHz (dq_r) and ~400 kHz (dq_d)
    for j in (1, 2, 3, 4, 5):
        order = np.polyfit(np.log(1 / np.array(rates)), np.log(errs[:, j]), 1)[0]
        assert 0.8 < order < 1.2, (j, order, errs[:, j])


def test_delay_rounds_to_samples_and_slows_nothing_down_at_zero():
    assert Sampling(1000.0, 0.0024).delay_samples == 2
    d0 = walk(1000.0, steps=5)
    d2 = walk(1000.0, steps=5, delay=0.002)
    assert d2.status.ok
    assert not np.allclose(pre_impact(d0), pre_impact(d2))


def test_noisy_walk_is_seeded_and_walks_with_good_sensors():
    a = walk(1000.0, steps=10, noise="encoders=4096,imu=0.0001,seed=3")
    b = walk.__wrapped__(1000.0, steps=10, noise="encoders=4096,imu=0.0001,seed=3")
    c = walk(1000.0, steps=10, noise="encoders=4096,imu=0.0001,seed=4")
    assert np.array_equal(pre_impact(a), pre_impact(b))
    assert not np.array_equal(pre_impact(a), pre_impact(c))
    # good sensors: most seeds walk.  Not every one: from rest on mu = 0.8 the
    # first steps ask for a friction ratio up to 0.78 without noise, and an
    # encoder count flipped by a 1e-5 change of the designed gait (another
    # BLAS build) decides whether a borderline seed slips (seed 3 walks on one
    # development machine and slips in step 2 on another)
    walked = [
        walk(1000.0, steps=10, noise=f"encoders=4096,imu=0.0001,seed={k}").status.ok
        for k in range(1, 9)
    ]
    assert sum(walked) >= 6, walked


def test_encoder_quantization_step_and_imu_statistics():
    step = Noise(encoders=4096).encoder_step
    assert step == pytest.approx(2 * np.pi / 4096)
    x = np.linspace(-1, 1, 10001)
    qz = np.array([S.quantize(v, step) for v in x])
    assert np.max(np.abs(qz - x)) <= step / 2 + 1e-15
    assert np.allclose(np.round(qz / step), qz / step, atol=1e-9)
    assert len(np.unique(np.round(qz / step))) == pytest.approx(2 / step, abs=2)
    # IMU: std and bias over many samples
    lay = S.SENSORS
    data = np.zeros(len(lay))
    data[lay["imu_std"]] = 0.002
    data[lay["imu_bias"]] = 0.001
    S.seed_noise(7)
    q = np.array([0.3, -0.2, 0.1])
    qm = np.empty(3)
    draws = np.empty(20000)
    for k in range(draws.size):
        S.measure_angles(q, data, 0, qm)
        draws[k] = qm[2] - q[2]
    assert draws.mean() == pytest.approx(0.001, abs=4 * 0.002 / np.sqrt(draws.size))
    assert draws.std() == pytest.approx(0.002, rel=0.03)
    assert qm[0] == q[0] and qm[1] == q[1]  # no encoders: exact joint angles


def test_velocity_estimator_bandwidth_is_its_cutoff():
    T, fc = 1e-3, 50.0
    a = S.estimator_pole(fc, T)
    # simulate the estimator on sines and measure the gain vs the true derivative
    for f, expected in ((1.0, 1.0), (fc, 1 / np.sqrt(2)), (4 * fc, None)):
        t = np.arange(4000) * T
        q = np.sin(2 * np.pi * f * t)
        qp = np.array([q[0]])
        dq = np.array([2 * np.pi * f])
        out = np.empty(t.size)
        for k in range(t.size):
            S.estimate_velocity(np.array([q[k]]), qp, dq, a, T)
            out[k] = dq[0]
        gain = np.max(np.abs(out[2000:])) / (2 * np.pi * f)
        assert gain == pytest.approx(S.estimator_gain(f, fc, T), rel=0.02)
        if expected is not None:
            assert gain == pytest.approx(expected, rel=0.05)
        else:
            assert gain < 0.3


def test_bad_sampling_settings_are_refused():
    with pytest.raises(InputError, match="unknown key 'foo'"):
        Noise.parse("foo=1")
    with pytest.raises(InputError, match="imu"):
        Noise.parse("imu=-0.1")
    with pytest.raises(InputError, match="samples per nominal step"):
        Sampling(5.0).check(0.7)
    with pytest.raises(InputError, match="delay"):
        Sampling(100.0, 1.0).check(0.7)


def cli(*args):
    return discwalker_cli(*args)


def _torque_changes(out):
    """The times at which a walk's recorded torque changes (between two
    points at distinct times), and the walk's impact times."""
    z = np.load(out / "trajectory.npz")
    t, u = z["t"], z["u"]
    step = np.diff(t) > 0
    changed = step & np.any(u[1:] != u[:-1], axis=1)
    impacts = t[1:][np.diff(t) == 0]
    return t[1:][changed], impacts, t


def test_cli_sampled_walk_holds_its_torques_between_samples(tmp_path):
    """Through the command line: the sampled walk's torques change only at
    the sample instants k / 1000 s (zero-order hold; the held torques are
    relabeled at an impact) and its --json records the rate it ran at; the
    continuous walk's torques change between any two points."""
    # the paper's ideal actuators: a motor's torque bound moves with its speed,
    # so a held command can be clipped between samples (docs/motors.md)
    base = ("simulate", "--from-rest=-10,-20", "--steps", "3", "--no-figures", "--json",
            "--motors", "ideal")  # fmt: skip
    res = cli(*base, "--control-rate", "1000", "--delay", "0.001",
              "--noise", "encoders=4096,imu=0.0001,seed=1", "--out", tmp_path / "s")  # fmt: skip
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["status"]["ok"] and d["applied"]["control"]["rate_hz"] == 1000.0
    changes, impacts, t = _torque_changes(tmp_path / "s")
    k = np.round(changes * 1000.0)
    on_sample = np.abs(changes - k / 1000.0) < 1e-9
    at_impact = np.isin(changes, impacts)
    assert np.all(on_sample | at_impact), changes[~(on_sample | at_impact)][:5]
    assert on_sample.sum() > 0.9 * t[-1] * 1000.0  # a new command at (nearly) every sample
    res = cli(*base, "--out", tmp_path / "c")
    assert res.returncode == 0 and json.loads(res.stdout)["applied"]["control"] == "continuous"
    changes, _, t = _torque_changes(tmp_path / "c")
    k = np.round(changes * 1000.0)
    assert np.mean(np.abs(changes - k / 1000.0) < 1e-9) < 0.05 and changes.size > 0.8 * t.size


@pytest.mark.parametrize(
    "args, needle",
    [
        (("--control-rate", "5"), "--control-rate = 5 Hz: must be >="),
        (("--control-rate", "1000", "--noise", "imu=-1"), "--noise: imu = "),
        (("--control-rate", "1000", "--noise", "gyro=1"), "--noise: unknown key 'gyro'"),
        (("--control-rate", "1000", "--delay", "2"), "--delay = 2 s: must be between 0"),
        (
            (
                "--delay",
                "0.01",
            ),
            "--delay = 0.01 acts only with --control-rate",
        ),
    ],
)
def test_cli_bad_sampling_input_exits_2_with_one_line(args, needle):
    res = cli("simulate", "--steps", "2", *args)
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert needle in lines[0], lines[0]


def test_the_flow_between_samples_is_the_plant_under_the_held_torques():
    """The sampled flow's lean path (``_glue.py``, ``held_accel``: no memo,
    no law) equals the plant's own dynamics under the held torques,
    ``D^-1 (B u - C dq - G)``, and what ``accel`` (the memo's and the
    monitor's path) computes, bit for bit."""
    import ctypes

    e, m, g, c, x0 = setup()
    loop = ClosedLoop(m, c.blocks(), checks=e.checks(), sampling=Sampling(1000.0))
    hs = loop.hybrid_system(0.0)
    data = hs.data.copy()
    mod = loop.loop
    rng = np.random.default_rng(12)
    osm = int(data[mod.H_SAMPLED])
    ptr = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))  # noqa: E731
    for _ in range(5):
        x = x0 + rng.normal(0.0, 0.1, x0.size)
        u = rng.normal(0.0, 2.0, m.n - 1)
        data[osm + mod.SM_U_HOLD : osm + mod.SM_U_HOLD + m.n - 1] = u
        dx = np.empty_like(x)
        hs.flow.ctypes(0.3, ptr(x), ptr(dx), ptr(data))
        q, dq = x[: m.n], x[m.n :]
        rhs = np.r_[u, 0.0] - m.coriolis_matrix(q, dq) @ dq - m.gravity_vector(q)
        np.testing.assert_allclose(dx[m.n :], np.linalg.solve(m.mass_matrix(q), rhs), atol=1e-10)
        np.testing.assert_array_equal(dx[: m.n], dq)
        d2 = data.copy()
        mod.accel(0.3, x, d2)
        w = int(d2[mod.H_SCRATCH]) + mod.W_DDQ
        np.testing.assert_array_equal(dx[m.n :], d2[w : w + m.n])
