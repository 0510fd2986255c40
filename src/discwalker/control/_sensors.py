"""Compiled sensors and velocity estimator of the sampled controller.

What a sampled controller sees at a sample instead of the state ``(q, dq)``:

* the joint angles ``q[0:n-1]`` (relative coordinates: disc, legs, torso),
  read by encoders of ``counts`` per revolution: rounded to the nearest
  multiple of ``2 pi / counts`` (``counts = 0``: exact);
* the absolute angle ``q_N`` from an IMU: ``q_N + bias + std * w`` with ``w``
  standard normal white noise, one draw per sample;
* no velocity: ``dq`` is *estimated* by filtered finite differences, a
  first-order low-pass of cut-off ``f_c`` on the backward difference,
  ``dq_k = a dq_{k-1} + (1 - a) (qm_k - qm_{k-1}) / T`` with
  ``a = exp(-2 pi f_c T)``: a discrete pole at ``a``, -3 dB bandwidth
  ``f_c`` (for ``f_c << 1/T``) and a lag of about ``1 / (2 pi f_c) + T/2``.

The block these functions read (offset ``os`` in the closed loop's data vector)
is :data:`SENSORS`, named here next to the code that reads it; the random
draws come from numba's generator, seeded at the first sample
(:func:`seed_noise`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..dynamics.codegen import Layout

#: sensor settings (in the sampled block of the closed loop)
SENSORS = Layout(
    "sensors block",
    [
        "noisy",  # 1: sensors + estimator; 0: the exact state at the sample
        "enc_step",  # [rad] encoder resolution 2 pi / counts (0: exact)
        "imu_std",  # [rad] IMU white-noise standard deviation
        "imu_bias",  # [rad] IMU bias
        "seed",
        "alpha",  # estimator pole a = exp(-2 pi f_c T)
        "period",  # [s] sample period T
    ],
)
SE_NOISY = SENSORS["noisy"]
SE_ENC_STEP = SENSORS["enc_step"]
SE_IMU_STD = SENSORS["imu_std"]
SE_IMU_BIAS = SENSORS["imu_bias"]
SE_SEED = SENSORS["seed"]
SE_ALPHA = SENSORS["alpha"]
SE_PERIOD = SENSORS["period"]


def estimator_pole(cutoff: float, period: float) -> float:
    """``a = exp(-2 pi f_c T)`` of the filtered difference (module docstring)."""
    return math.exp(-2.0 * math.pi * cutoff * period)


@njit(cache=True, nogil=True)
def seed_noise(seed):
    np.random.seed(int(seed))


@njit(cache=True, nogil=True, error_model="numpy")
def quantize(angle, step):
    """An encoder reading: ``angle`` to the nearest multiple of ``step`` (0: exact)."""
    if step <= 0.0:
        return angle
    return step * math.floor(angle / step + 0.5)


@njit(cache=True, nogil=True, error_model="numpy")
def measure_angles(q, data, os, qm):
    """Encoder readings of ``q[0:n-1]`` and the IMU's ``q_N`` into ``qm``."""
    n = q.shape[0]
    step = data[os + SE_ENC_STEP]
    for i in range(n - 1):
        qm[i] = quantize(q[i], step)
    qm[n - 1] = q[n - 1] + data[os + SE_IMU_BIAS]
    std = data[os + SE_IMU_STD]
    if std > 0.0:
        qm[n - 1] += std * np.random.standard_normal()


@njit(cache=True, nogil=True, error_model="numpy")
def estimate_velocity(qm, qm_prev, dq_hat, alpha, period):
    """One step of the filtered difference: updates ``dq_hat`` and ``qm_prev``."""
    for i in range(qm.shape[0]):
        d = (qm[i] - qm_prev[i]) / period
        dq_hat[i] = alpha * dq_hat[i] + (1.0 - alpha) * d
        qm_prev[i] = qm[i]


def estimator_gain(freq: float, cutoff: float, period: float) -> float:
    """The estimator's exact gain at ``freq`` [Hz] relative to the true
    derivative (1 at low frequency): ``|H(e^{iwT})| / w`` of
    ``H(z) = (1 - a) (1 - z^-1) / (T (1 - a z^-1))``."""
    a = estimator_pole(cutoff, period)
    z = np.exp(1j * 2 * np.pi * freq * period)
    H = (1 - a) * (1 - 1 / z) / (period * (1 - a / z))
    return float(abs(H) / (2 * np.pi * freq))


# ---------------------------------------------------------------------------
# The sensor suite (description.sensors): encoders, gyro, accelerometer, a
# fused tilt output and the foot contact switches, read at each sample from
# the true state.  Physical quantities: the encoders read the physical joints
# (the MJCF hinges: q_phys = R^label q, R = Delta_q, label 0 while leg a
# stands), the IMU sits at the hip on one body, the switches sit under the
# feet a and b.  The block is fixed-size (up to NU_MAX actuated joints), so
# this generic code reads it by constant offsets.

#: the most actuated joints a robot has (disc, hip, torso, two knees) and
#: the most coordinates
NU_MAX = 6
NQ_MAX = NU_MAX + 1
#: the longest contact delay [samples] the switch's shift register holds
MAX_CONTACT_DELAY = 50

SUITE = Layout(
    "sensor suite block",
    [
        # ---- settings (closedloop.sensing.SensorModels.block)
        "period",  # [s] sample period T
        "seed",
        "enc_on",  # 1: encoders quantize; 0: exact joint angles
        ("enc_step", NU_MAX),  # [rad] joint-side resolution 2 pi / (counts N) per joint
        ("backlash", NU_MAX),  # [rad] play width at the joint
        "gyro_on",
        "gyro_std",  # [rad/s] white noise per sample at the filter's input, ND sqrt(fs / 2)
        "gyro_pole",  # exp(-2 pi f_bw T)
        "gyro_bias0",  # [rad/s]
        "gyro_walk",  # [rad/s] bias random-walk step per sample, K sqrt(T)
        "gyro_range",  # [rad/s]
        "acc_on",
        "acc_std",  # [m/s^2] white noise per sample and axis, ND sqrt(fs / 2)
        "acc_range",  # [m/s^2]
        "gravity",  # [m/s^2]
        "tilt_on",
        "tilt_std",  # [rad]
        "tilt_bias",  # [rad]
        "contact_on",
        "threshold",  # [N]
        "contact_delay_n",  # [samples]
        "bounce_n",  # [samples]
        ("imu_row", 2 * NQ_MAX),  # IMU body angle = row . q: label 0, then label 1
        # ---- state
        "steps0",  # the plant's step count at the first sample (its label is 0 there)
        "label",  # the plant's label at the last sample: 0 leg a stands, 1 leg b
        "gyro_filt",  # [rad/s] the gyro's low-pass state
        "gyro_bias",  # [rad/s] the gyro's bias now
        ("v_prev", 2),  # [m/s] the IMU point's world velocity at the last sample
        ("play", NU_MAX),  # [rad] the motor-side angles / N (backlash play operator)
        ("sw_raw", 2),  # the switches' last raw state (foot a, foot b)
        ("sw_bounce", 2),  # samples of chatter left
        ("sw_reg", 2),  # shift registers of the readings (bit k: k samples ago)
        # ---- the true quantities the engine gives at the sample
        ("v_imu", 2),  # [m/s] world velocity of the IMU point (the hip)
        ("fn", 2),  # [N] normal force on foot a, foot b
        # ---- the readings at the last sample
        ("enc", NU_MAX),  # [rad] the physical joints as read (joint side)
        "gyro",  # [rad/s]
        ("acc", 2),  # [m/s^2] (forward, up) axes of the IMU body
        "tilt",  # [rad]
        ("contact", 2),  # 1: the switch reads closed (foot a, foot b)
    ],
)
_S = SUITE.offsets
SN_PERIOD = _S["period"]
SN_SEED = _S["seed"]
SN_ENC_ON = _S["enc_on"]
SN_ENC_STEP = _S["enc_step"]
SN_BACKLASH = _S["backlash"]
SN_GYRO_ON = _S["gyro_on"]
SN_GYRO_STD = _S["gyro_std"]
SN_GYRO_POLE = _S["gyro_pole"]
SN_GYRO_BIAS0 = _S["gyro_bias0"]
SN_GYRO_WALK = _S["gyro_walk"]
SN_GYRO_RANGE = _S["gyro_range"]
SN_ACC_ON = _S["acc_on"]
SN_ACC_STD = _S["acc_std"]
SN_ACC_RANGE = _S["acc_range"]
SN_GRAVITY = _S["gravity"]
SN_TILT_ON = _S["tilt_on"]
SN_TILT_STD = _S["tilt_std"]
SN_TILT_BIAS = _S["tilt_bias"]
SN_CONTACT_ON = _S["contact_on"]
SN_THRESHOLD = _S["threshold"]
SN_CONTACT_DELAY_N = _S["contact_delay_n"]
SN_BOUNCE_N = _S["bounce_n"]
SN_IMU_ROW = _S["imu_row"]
SN_STEPS0 = _S["steps0"]
SN_LABEL = _S["label"]
SN_GYRO_FILT = _S["gyro_filt"]
SN_GYRO_BIAS = _S["gyro_bias"]
SN_V_PREV = _S["v_prev"]
SN_PLAY = _S["play"]
SN_SW_RAW = _S["sw_raw"]
SN_SW_BOUNCE = _S["sw_bounce"]
SN_SW_REG = _S["sw_reg"]
SN_V_IMU = _S["v_imu"]
SN_FN = _S["fn"]
SN_ENC = _S["enc"]
SN_GYRO = _S["gyro"]
SN_ACC = _S["acc"]
SN_TILT = _S["tilt"]
SN_CONTACT = _S["contact"]


@njit(cache=True, nogil=True, error_model="numpy")
def clip(v, lim):
    """``v`` saturated at ``+-lim``."""
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit(cache=True, nogil=True, error_model="numpy")
def imu_angle(row, label, q):
    """The IMU body's absolute angle ``row_label . q`` [rad] (``row``: the
    block's ``imu_row``, label 0 then label 1)."""
    n = q.shape[0]
    o = label * NQ_MAX
    s = 0.0
    for i in range(n):
        s += row[o + i] * q[i]
    return s


@njit(cache=True, nogil=True, error_model="numpy")
def sense(s, x, relabel, first):
    """Read every sensor of the suite block ``s`` (:data:`SUITE`) at a sample.

    ``x = (q, dq)`` is the plant's true state in its current labels and
    ``s[SN_LABEL]`` its label (0: leg a stands); ``relabel`` is ``Delta_q``
    (n x n); the engine has written the true ``v_imu`` and ``fn``.  Writes
    the readings ``enc``, ``gyro``, ``acc``, ``tilt`` and ``contact``;
    ``first``: the first sample (the filters start on the true values).

    * encoders: the physical joint ``i`` (``q_phys = Delta_q^label q``) through
      a play of width ``backlash`` (the motor side follows the joint once the
      play is taken up: ``y <- clip(y, q - b/2, q + b/2)``), rounded to the
      joint-side resolution ``2 pi / (counts N)``;
    * gyro: the body rate ``row . dq`` plus white noise through a first-order
      low-pass (pole ``exp(-2 pi f_bw T)``), plus the bias (a random walk of
      ``K sqrt(T)`` per sample), saturated;
    * accelerometer: the mean specific force of the IMU point over the last
      period, ``(v(t_k) - v(t_k-1)) / T + (0, g)`` (what an ideal decimation
      filter gives: it contains the body's own acceleration and, in the
      sample after a touchdown, the velocity jump), in the body's axes
      ``e_f = (cos th, -sin th)``, ``e_u = (sin th, cos th)``, plus white
      noise, saturated;
    * tilt: ``th + bias + std w``;
    * contact switch of foot ``f``: closed when ``fn[f] > threshold``, random
      for ``bounce_n`` samples after each change, reported ``contact_delay_n``
      samples late.

    White noise per sample from a noise density ``ND``: ``ND sqrt(fs / 2)``
    (the variance of white noise of one-sided density ``ND^2`` averaged over
    one period ``T = 1 / fs``).
    """
    n = x.shape[0] // 2
    nu = n - 1
    label = int(s[SN_LABEL])
    # ---- encoders on the physical joints
    for i in range(nu):
        a = 0.0
        if label == 0:
            a = x[i]
        else:
            for j in range(n):
                a += relabel[i, j] * x[j]
        half = 0.5 * s[SN_BACKLASH + i]
        if first:
            s[SN_PLAY + i] = a
        elif s[SN_PLAY + i] < a - half:
            s[SN_PLAY + i] = a - half
        elif s[SN_PLAY + i] > a + half:
            s[SN_PLAY + i] = a + half
        y = s[SN_PLAY + i]
        s[SN_ENC + i] = quantize(y, s[SN_ENC_STEP + i]) if s[SN_ENC_ON] != 0.0 else y
    # ---- the IMU body
    th = imu_angle(s[SN_IMU_ROW : SN_IMU_ROW + 2 * NQ_MAX], label, x[0:n])
    om = imu_angle(s[SN_IMU_ROW : SN_IMU_ROW + 2 * NQ_MAX], label, x[n : 2 * n])
    if s[SN_GYRO_ON] != 0.0:
        if first:
            s[SN_GYRO_FILT] = om
            s[SN_GYRO_BIAS] = s[SN_GYRO_BIAS0]
        w = 0.0
        if s[SN_GYRO_STD] > 0.0:
            w = s[SN_GYRO_STD] * np.random.standard_normal()
        a = s[SN_GYRO_POLE]
        s[SN_GYRO_FILT] = a * s[SN_GYRO_FILT] + (1.0 - a) * (om + w)
        s[SN_GYRO] = clip(s[SN_GYRO_FILT] + s[SN_GYRO_BIAS], s[SN_GYRO_RANGE])
        if s[SN_GYRO_WALK] > 0.0:
            s[SN_GYRO_BIAS] += s[SN_GYRO_WALK] * np.random.standard_normal()
    if s[SN_ACC_ON] != 0.0:
        if first:
            s[SN_V_PREV] = s[SN_V_IMU]
            s[SN_V_PREV + 1] = s[SN_V_IMU + 1]
        T = s[SN_PERIOD]
        fx = (s[SN_V_IMU] - s[SN_V_PREV]) / T
        fz = (s[SN_V_IMU + 1] - s[SN_V_PREV + 1]) / T + s[SN_GRAVITY]
        s[SN_V_PREV] = s[SN_V_IMU]
        s[SN_V_PREV + 1] = s[SN_V_IMU + 1]
        c = math.cos(th)
        sn = math.sin(th)
        af = fx * c - fz * sn
        au = fx * sn + fz * c
        if s[SN_ACC_STD] > 0.0:
            af += s[SN_ACC_STD] * np.random.standard_normal()
            au += s[SN_ACC_STD] * np.random.standard_normal()
        s[SN_ACC] = clip(af, s[SN_ACC_RANGE])
        s[SN_ACC + 1] = clip(au, s[SN_ACC_RANGE])
    if s[SN_TILT_ON] != 0.0:
        v = th + s[SN_TILT_BIAS]
        if s[SN_TILT_STD] > 0.0:
            v += s[SN_TILT_STD] * np.random.standard_normal()
        s[SN_TILT] = v
    # ---- contact switches (foot a, foot b)
    if s[SN_CONTACT_ON] != 0.0:
        d = int(s[SN_CONTACT_DELAY_N])
        for f in range(2):
            raw = 1.0 if s[SN_FN + f] > s[SN_THRESHOLD] else 0.0
            if first:
                s[SN_SW_RAW + f] = raw
                s[SN_SW_BOUNCE + f] = 0.0
                s[SN_SW_REG + f] = raw * (2.0 ** (d + 1) - 1.0)  # as if for ever
            elif raw != s[SN_SW_RAW + f]:
                s[SN_SW_RAW + f] = raw
                s[SN_SW_BOUNCE + f] = s[SN_BOUNCE_N]
            reading = raw
            if s[SN_SW_BOUNCE + f] > 0.0:
                s[SN_SW_BOUNCE + f] -= 1.0
                reading = 1.0 if np.random.random() < 0.5 else 0.0
            # the register's bits in an integer (its float holds a small
            # integer exactly): the last d + 1 readings, the newest in bit 0
            if not first:
                reg = 2 * int(s[SN_SW_REG + f]) + int(reading)
                s[SN_SW_REG + f] = float(reg & ((1 << (d + 1)) - 1))
            s[SN_CONTACT + f] = float((int(s[SN_SW_REG + f]) >> d) & 1)
