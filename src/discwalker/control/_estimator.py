"""Compiled state estimators of the sampled controller: the generic parts.

Three estimators turn the readings of the sensor suite
(:func:`discwalker.control._sensors.sense`) into the state ``(q, dq)`` the
law sees, once per sample:

* ``difference`` (:data:`KIND_DIFFERENCE`, the baseline): the joint angles
  from the encoders, the absolute angle from the fused tilt output (or the
  complementary filter's angle when there is none), every velocity a
  filtered backward difference of its angle (the estimator of the ``noise``
  option, :func:`~discwalker.control._sensors.estimate_velocity`);
* ``complementary`` (:data:`KIND_COMPLEMENTARY`): the IMU body's angle from
  the complementary filter :func:`complementary` of the gyro and the
  accelerometer's gravity direction (or the tilt output), its rate from the
  gyro, the joints' velocities filtered differences;
* ``ekf`` (:data:`KIND_EKF`): an extended Kalman filter on the swing-phase
  dynamics with the commanded torques, the impact map as its reset at the
  contact switch (``closedloop/_estimator.tmpl``, per robot structure; its
  derivation is in ``docs/estimation.md``).  Its linear algebra is here:
  :func:`predict_covariance_mechanical`, :func:`scalar_update`,
  :func:`white_acceleration_noise` (and the general
  :func:`predict_covariance_linear`, :func:`transition`,
  :func:`predict_covariance`, which the tests compare it with), tested on a
  linear system against ``scipy.linalg.solve_discrete_are``.

The estimator's block (:func:`estimator_layout`, one per sampled closed loop
with a sensor suite) holds its settings, its state and its workspace; its
per-sample update is ``estimator_update`` of the generated module.
"""

from __future__ import annotations

import math

from numba import njit

from ..dynamics.codegen import Layout
from ..dynamics.structure import POINT_NAMES

KIND_DIFFERENCE = 0
KIND_COMPLEMENTARY = 1
KIND_EKF = 2
#: estimator name -> kind code
ESTIMATOR_KINDS = {
    "difference": KIND_DIFFERENCE,
    "complementary": KIND_COMPLEMENTARY,
    "ekf": KIND_EKF,
}


def estimator_layout(nq: int) -> Layout:
    """The estimator block of a robot with ``nq`` coordinates (``ne = 2 nq + 2``
    states for the EKF: ``(q, dq, b, y)``, ``b`` the gyro's bias and ``y`` its
    low-pass filter's output without the bias, so that the gyro's reading
    ``y + b`` is a linear measurement and its filter's memory, noise included,
    is a state).

    Settings (packed by :meth:`discwalker.closedloop.sensing.Sensing.estimator_block`):
    ``kind``, ``period`` [s], the difference's pole ``alpha``, the
    complementary filter's ``cf_alpha``, the EKF's process noise ``q_acc``
    [rad^2/s^3] (white acceleration), ``q_start`` [rad^2/s^3] its value from
    the start to the first detected touchdown (:func:`process_noise_now`),
    ``q_bias`` [rad^2/s^3]
    (the gyro bias's random walk), the measurement variances ``r_enc`` (per joint),
    ``r_gyro``, the gyro filter's pole ``gyro_pole`` and input noise
    ``gyro_in_var`` [rad^2/s^2 per sample], ``r_acc``,
    ``r_tilt`` and ``r_height`` [m^2] (the foot's height at a touchdown), the
    impact's ``imp_var`` [rad^2/s^2] (velocity model error), ``tau_mean`` and
    ``tau_sq`` (mean and mean square of the detection lag [s, s^2]),
    ``tau_max`` [s] (the longest rewind to the estimate's guard), ``timed``
    (1: the reset at the estimate's own guard crossing), the
    innovation ``gate`` (squared, in standard deviations), the flags
    ``use_*``, ``min_ahead`` [m] (arming of the touchdown), ``lockout_n``
    [samples] between two touchdowns, ``blank_n`` [samples] without the
    accelerometer after one, ``jac_every`` [samples] between two evaluations
    of ``df/dx``, ``gravity``, the IMU body's rows
    ``imu_row`` (label 0, then label 1) and the prior variances ``p0``.
    State: ``label_hat`` (the estimator's labels: 0 leg a stands), ``since``
    (samples since the last touchdown), ``theta_cf`` [rad], ``qm_prev``,
    ``dq_hat``, ``xhat`` (``ne``), ``P`` (``ne x ne``), ``err`` (estimate
    minus true state, ``2 nq``, in the plant's labels), ``fresh`` (1 when
    ``err`` is new since the monitor last read it), ``touchdowns`` and
    ``rejected`` (counts of detected touchdowns and gated measurements).
    Workspace: the rest (``trig``: the sines and cosines of the coordinates
    that the prediction's kernels share, :mod:`discwalker.closedloop.trig`;
    ``d_plant``, ``h_plant``: the rigid plant's mass matrix and bias at the
    true state of this sample, kept by its sensors for the sample's memo).
    """
    n = nq
    nu = n - 1
    ne = 2 * n + 2
    npts = len(POINT_NAMES)
    return Layout(
        "estimator block",
        [
            "kind",
            "period",
            "alpha",
            "cf_alpha",
            "q_acc",
            "q_bias",
            "q_start",
            ("r_enc", nu),
            "r_gyro",
            "gyro_pole",
            "gyro_in_var",
            "r_acc",
            "r_tilt",
            "r_height",
            "imp_var",
            "tau_mean",
            "tau_sq",
            "tau_max",
            "timed",
            "gate",
            "use_enc",
            "use_gyro",
            "use_acc",
            "use_tilt",
            "use_contact",
            "use_height",
            "min_ahead",
            "lockout_n",
            "blank_n",
            "jac_every",
            "gravity",
            ("imu_row", 2 * n),
            ("p0", ne),
            # state
            "label_hat",
            "since",
            "theta_cf",
            ("qm_prev", n),
            ("dq_hat", n),
            ("xhat", ne),
            ("P", ne * ne),
            ("err", 2 * n),
            "fresh",
            "touchdowns",
            "rejected",
            # workspace
            ("A", ne * ne),
            ("PHI", ne * ne),
            ("T1", ne * ne),
            ("T2", ne * ne),
            ("x0", ne),
            ("k1", 2 * n),
            ("k2", 2 * n),
            ("xt", 2 * n),
            ("hrow", ne),
            ("hacc", 2 * ne),
            ("zacc", 2),
            ("ph", ne),
            ("qe", n),
            ("D", n * n),
            ("HB", n),
            ("U", nu),
            ("PTS", 2 * npts),
            ("JP", 2 * npts * n),
            ("JD", 2 * npts),
            ("KI", (n + 4) * (n + 4)),
            ("KR", (n + 4) * (2 * n + 1)),
            ("trig", 4 * n * n),
            ("d_plant", n * n),
            ("h_plant", n),
        ],
    )


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def process_noise_now(q_acc, q_start, touchdowns):
    """The EKF's white-acceleration intensity [rad^2/s^3] for the next period:
    ``q_start`` until the first detected touchdown (``touchdowns == 0``: a
    start from rest or on the orbit, before any impact), ``q_acc`` from it
    on.  Measured (docs/estimation.md): what the rigid model misses in MuJoCo
    (its soft contact) lasts the whole stance, not a window around the
    impact, while the slow standing start from rest, which creeps over the
    vertical with a margin of 0.02 rad/s, needs the model trusted more."""
    if touchdowns > 0.0:
        return q_acc
    return q_start


@njit(cache=True, nogil=True, error_model="numpy")
def transition(A, T, PHI, tmp):
    """``PHI = I + T A + (T^2 / 2) A^2``: the transition matrix of ``dx/dt = A x``
    over ``T`` to second order (``tmp``: workspace of ``A``'s shape)."""
    ne = A.shape[0]
    for i in range(ne):
        for j in range(ne):
            s = 0.0
            for k in range(ne):
                s += A[i, k] * A[k, j]
            tmp[i, j] = s
    for i in range(ne):
        for j in range(ne):
            PHI[i, j] = T * A[i, j] + 0.5 * T * T * tmp[i, j]
        PHI[i, i] += 1.0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def predict_covariance_mechanical(P, Av, T, n, q_acc, q_bias, tmp, cyclic=-1):
    """``P <- PHI P PHI^T + Q`` with ``PHI = I + T A`` for the EKF's ``A`` of a
    mechanical system and its noise ``Q`` (:func:`white_acceleration_noise`):
    the state ``(q, dq, z)`` (``n``, ``n`` and the rest: states without
    dynamics, the gyro's bias first), ``dq/dt = dq`` and ``d(dq)/dt`` of rows
    ``Av`` (``n x 2 n``: ``d ddq / d(q, dq)``), so ``PHI`` changes only the
    rows of ``q`` and ``dq`` (:func:`predict_covariance_linear`'s result at a
    fraction of its operations; the tests compare them).  ``cyclic >= 0``: the
    coordinate whose angle and speed enter no acceleration (the balanced
    disc's: ``Av``'s columns ``cyclic`` and ``n + cyclic`` are zero), left out
    of the sums (only exact zeros are).

    ``P`` is symmetric, so ``W = (PHI P)^T = P PHI^T`` and ``(PHI P PHI^T)^T =
    PHI W``: both products combine whole rows (contiguous, vectorized), and
    each entry is the same sum in the same order as the textbook's ``(PHI P)
    PHI^T``; the result is symmetrized by the mean of its two triangles.
    ``tmp``: workspace of ``P``'s shape (``W``)."""
    ne = P.shape[0]
    m = 2 * n
    skip = n + cyclic if cyclic >= 0 else -1  # the cyclic speed's column
    # W[j, i] = (PHI P)[i, j], row j from row j of P
    for j in range(ne):
        for i in range(n):
            tmp[j, i] = P[j, i] + T * P[j, n + i]
        for i in range(n):
            s = 0.0
            for k in range(m):
                if k != cyclic and k != skip:
                    s += Av[i, k] * P[j, k]
            tmp[j, n + i] = P[j, n + i] + T * s
        for i in range(m, ne):
            tmp[j, i] = P[j, i]
    # P <- PHI W = (PHI P PHI^T)^T, row by row
    for i in range(n):
        for j in range(ne):
            P[i, j] = tmp[i, j] + T * tmp[n + i, j]
    for i in range(n):
        for j in range(ne):
            P[n + i, j] = 0.0
        for k in range(m):
            if k != cyclic and k != skip:
                a = Av[i, k]
                for j in range(ne):
                    P[n + i, j] += a * tmp[k, j]
        for j in range(ne):
            P[n + i, j] = tmp[n + i, j] + T * P[n + i, j]
    for i in range(m, ne):
        for j in range(ne):
            P[i, j] = tmp[i, j]
    for i in range(ne):
        for j in range(i + 1, ne):
            v = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = v
            P[j, i] = v
    for i in range(n):
        P[i, i] += q_acc * T**3 / 3.0
        P[i, n + i] += q_acc * T**2 / 2.0
        P[n + i, i] += q_acc * T**2 / 2.0
        P[n + i, n + i] += q_acc * T
    if m < ne:
        P[m, m] += q_bias * T


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def rank_one_downdate(x, P, ph, innovation, S):
    """The update of a scalar measurement of innovation variance ``S`` and
    ``ph = P h``: ``x <- x + ph innovation / S`` and ``P <- P - ph ph^T / S``
    on the upper triangle, mirrored.  (The divisions, one per entry, are most
    of an update's time; a gain ``K = ph / S`` first would save them but
    round differently, and a walk's records then move by far more than the
    round-off: the sampled closed loop amplifies it, docs/estimation.md.)"""
    ne = x.shape[0]
    for i in range(ne):
        x[i] += ph[i] * innovation / S
    for i in range(ne):
        c = ph[i]
        for j in range(ne):
            P[i, j] = P[i, j] - c * ph[j] / S


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def scalar_update_rows(x, P, i0, i1, innovation, r, gate, ph):
    """:func:`scalar_update` for ``h = e_i0`` (``i1 < 0``) or ``h = e_i0 + e_i1``
    (an encoder, or the gyro's filter state plus its bias) without the
    product ``P h``: its columns (``ph``: workspace).  Returns False when
    gated."""
    ne = x.shape[0]
    if i1 >= 0:
        S = r + P[i0, i0] + 2.0 * P[i0, i1] + P[i1, i1]
    else:
        S = r + P[i0, i0]
    if not S > 0.0:
        return False
    if gate > 0.0 and innovation * innovation > gate * S:
        return False
    for i in range(ne):
        ph[i] = P[i, i0] + (P[i, i1] if i1 >= 0 else 0.0)
    rank_one_downdate(x, P, ph, innovation, S)
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def predict_covariance_linear(P, A, T, Q, tmp):
    """``P <- PHI P PHI^T + Q`` with ``PHI = I + T A`` (the transition to first
    order in ``T``), as ``P + T (A P + P A^T) + T^2 A P A^T + Q`` skipping
    ``A``'s zeros (``tmp``: workspace of ``P``'s shape).  The EKF's: its ``A``
    is mostly zeros (``dq/dt = dq``, constant bias)."""
    ne = P.shape[0]
    for i in range(ne):
        for j in range(ne):
            tmp[i, j] = 0.0
        for k in range(ne):
            a = A[i, k]
            if a != 0.0:
                for j in range(ne):
                    tmp[i, j] += a * P[k, j]
    # P += T (tmp + tmp^T) + T^2 tmp A^T + Q, symmetric
    for i in range(ne):
        for j in range(i, ne):
            s = 0.0
            for k in range(ne):
                a = A[j, k]
                if a != 0.0:
                    s += tmp[i, k] * a
            v = P[i, j] + T * (tmp[i, j] + tmp[j, i]) + T * T * s + Q[i, j]
            P[i, j] = v
            P[j, i] = v


@njit(cache=True, nogil=True, error_model="numpy")
def predict_covariance(P, PHI, Q, tmp):
    """``P <- PHI P PHI^T + Q`` (``tmp``: workspace of ``P``'s shape)."""
    ne = P.shape[0]
    for i in range(ne):
        for j in range(ne):
            s = 0.0
            for k in range(ne):
                s += PHI[i, k] * P[k, j]
            tmp[i, j] = s
    for i in range(ne):
        for j in range(i, ne):
            s = Q[i, j]
            for k in range(ne):
                s += tmp[i, k] * PHI[j, k]
            P[i, j] = s
            P[j, i] = s


@njit(cache=True, nogil=True, error_model="numpy")
def white_acceleration_noise(Q, n, q_acc, q_bias, T):
    """The process noise of white accelerations of intensity ``q_acc`` on each
    of the ``n`` coordinates of ``x = (q, dq)`` held over ``T`` (the discrete
    white-noise-acceleration model: ``q_acc [[T^3/3, T^2/2], [T^2/2, T]]`` per
    coordinate), and a random walk of intensity ``q_bias`` on the state after
    them (the gyro's bias, ``2 n``), into ``Q`` (``ne x ne``, zeroed first)."""
    ne = Q.shape[0]
    for i in range(ne):
        for j in range(ne):
            Q[i, j] = 0.0
    for i in range(n):
        Q[i, i] = q_acc * T**3 / 3.0
        Q[i, n + i] = q_acc * T**2 / 2.0
        Q[n + i, i] = q_acc * T**2 / 2.0
        Q[n + i, n + i] = q_acc * T
    Q[2 * n, 2 * n] = q_bias * T


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def scalar_update(x, P, h, innovation, r, gate, ph):
    """The Kalman update by one scalar measurement ``z = h . x + v``,
    ``v ~ N(0, r)``, of innovation ``z - h . x`` (the caller's: a nonlinear
    measurement passes ``z - h(x0) - H (x - x0)``): ``S = h P h^T + r``,
    ``K = P h / S``, ``x <- x + K innovation``, ``P <- P - K h P`` (kept
    symmetric: :func:`rank_one_downdate`; the product ``P h`` skips ``h``'s
    zeros).  Measurements with independent noise, processed one by one, give
    the batch update's result.  ``gate > 0``: an innovation with
    ``innovation^2 > gate S`` is rejected (returns False, nothing changed).
    ``ph``: workspace of ``x``'s length."""
    ne = x.shape[0]
    for i in range(ne):
        s = 0.0
        for j in range(ne):
            if h[j] != 0.0:  # h is sparse: a few of the state's entries
                s += P[i, j] * h[j]
        ph[i] = s
    S = r
    for i in range(ne):
        S += h[i] * ph[i]
    if not S > 0.0:
        return False
    if gate > 0.0 and innovation * innovation > gate * S:
        return False
    rank_one_downdate(x, P, ph, innovation, S)
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def complementary(theta, rate, reference, alpha, T):
    """One step of the complementary filter of an angle: integrate the
    ``rate`` [rad/s] and pull towards the absolute ``reference`` [rad],
    ``theta <- alpha (theta + T rate) + (1 - alpha) reference``, ``alpha =
    tau / (tau + T)`` with ``tau = 1 / (2 pi f_c)``: a high-pass of the
    integrated rate and a low-pass of the reference, both of corner ``f_c``,
    whose sum passes the angle unchanged."""
    return alpha * (theta + T * rate) + (1.0 - alpha) * reference


def complementary_alpha(crossover: float, period: float) -> float:
    """``alpha = tau / (tau + T)``, ``tau = 1 / (2 pi f_c)`` (:func:`complementary`)."""
    tau = 1.0 / (2.0 * math.pi * crossover)
    return tau / (tau + period)


@njit(cache=True, nogil=True, error_model="numpy")
def gravity_tilt(af, au):
    """The body's angle from the world vertical that the accelerometer's
    gravity direction gives: at rest it reads ``(-g sin th, g cos th)`` in the
    body's (forward, up) axes, so ``th = atan2(-a_f, a_u)`` (wrong by the
    body's own acceleration whenever it accelerates)."""
    return math.atan2(-af, au)


@njit(cache=True, nogil=True, error_model="numpy")
def estimation_stats(err, fresh, st, o_sq, o_max, o_n, first):
    """Accumulate the estimation error ``err`` (``2 n``) of a new sample
    (``fresh``) into the per-step statistics ``st`` (sums of squares at
    ``o_sq``, largest absolute values at ``o_max``, the count at ``o_n``);
    ``first``: the first point of a step (zeroed first)."""
    m = err.shape[0]
    if first:
        for i in range(m):
            st[o_sq + i] = 0.0
            st[o_max + i] = 0.0
        st[o_n] = 0.0
    if fresh:
        for i in range(m):
            v = err[i]
            st[o_sq + i] += v * v
            if abs(v) > st[o_max + i]:
                st[o_max + i] = abs(v)
        st[o_n] += 1.0
