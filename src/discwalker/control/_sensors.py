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
