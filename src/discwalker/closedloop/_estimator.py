"""The state estimators of a sampled controller with a sensor suite
(:mod:`discwalker.control._estimator`: the filtered difference, the
complementary filter and the EKF of the swing-phase dynamics with the impact
map as its reset; derivation: docs/estimation.md).

The real source of a generated module, like ``_glue.py``: for each robot
structure :func:`discwalker.closedloop.loop.load_estimator` replaces its
structure block by the structure's constants (``NQ``, ``NPTS``, ``HAS_DISC``,
the sensor block ``SN_*`` of :data:`discwalker.control._sensors.SUITE` and
the estimator block ``EK_*`` of
:func:`discwalker.control._estimator.estimator_layout`) and explicit imports
of its generated kernels (:func:`discwalker.dynamics.codegen.specialize`).
State ``x = (q, dq)``, ``q = (q_d, q_r..., q_N)``; the EKF's state is ``(q,
dq, b, y)``, ``b`` the gyro's bias, ``y`` its low-pass filter's output.

Length: about 700 lines: the EKF's prediction, its measurements, the
touchdown's pseudo-measurement, the impact map with its Jacobian by implicit
differentiation, the reset on the estimate's guard and the per-sample update
compile as one numba module per robot structure.
"""

import math

import numpy as np
from numba import carray, njit

from discwalker.control._estimator import (
    KIND_COMPLEMENTARY,
    KIND_DIFFERENCE,
    KIND_EKF,
    complementary,
    gravity_tilt,
    predict_covariance_mechanical,
    process_noise_now,
    scalar_update,
    scalar_update_rows,
)
from discwalker.control._sensors import estimate_velocity
from discwalker.dynamics._linalg import solve_inplace
from discwalker.sim._pointers import address

# isort: split
# <structure>: replaced, for each robot structure, by its constants (NQ,
# NPTS, HAS_DISC, the sensor and estimator blocks' offsets) and its generated
# kernels (mass_matrix, bias, solve_mass, points and their Jacobians, ...)
from discwalker.closedloop._reference import *  # noqa: F403

# </structure>

NX = 2 * NQ
NU = NQ - 1
NE = NX + 2
IB = NX  # the gyro's bias
IG = NX + 1  # the gyro's filter output (without the bias)
# the disc's angle q_d (coordinate 0 with a disc) is cyclic and its speed
# enters no acceleration (a balanced disc: D constant in its row and column):
# df/dx has zero columns there, not differenced
CYCLIC = 1 if HAS_DISC else 0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def mat(e, o, rows, cols):
    """``e[o : o + rows * cols]`` as a C-ordered ``rows x cols`` view (a
    ``carray`` on its address: no reshape helper; see ``_glue.tmpl``'s
    ``block``).  It does not keep ``e`` alive: the callers hold it."""
    return carray(address(e, o), (rows, cols))


@njit(cache=True, nogil=True, error_model="numpy")
def model_accel(q, dq, u, pm, arm, D, Hb, ddq, tr):
    """The model's swing-phase accelerations under the torques ``u``
    (``D ddq + H = B u``, the motors' armature ``arm`` on D's actuated
    diagonal) into ``ddq``; ``D``, ``Hb``: workspace; ``tr``: the sines and
    cosines at ``q`` (``trig_values``, :mod:`discwalker.closedloop.trig`)."""
    mass_matrix_t(q, tr, pm, D)
    for i in range(NU):
        D[i, i] += arm[i]
    speed_accel(q, dq, u, pm, D, Hb, ddq, tr)


@njit(cache=True, nogil=True, error_model="numpy")
def speed_accel(q, dq, u, pm, D, Hb, ddq, tr):
    """:func:`model_accel` with ``D`` already holding the mass matrix at ``q``
    with the armature (``solve_mass`` only reads it) and ``tr`` the sines and
    cosines at ``q``: a change of the speeds alone (the speed columns of
    ``df/dx``)."""
    bias_t(q, dq, tr, pm, Hb)
    for i in range(NQ):
        ddq[i] = -Hb[i]
    for i in range(NU):
        ddq[i] += u[i]
    solve_mass(D, ddq)


@njit(cache=True, nogil=True, error_model="numpy")
def imu_force(q, dq, ddq, pm, row, JP, JD, tr, kinematics=True):
    """The specific force the accelerometer at the hip reads in its body's
    (forward, up) axes: the hip's acceleration ``J_hip ddq + dJ_hip/dt dq``
    (the stance foot at rest) plus ``g`` upwards, rotated by the body's angle
    ``row . q``; ``tr``: the sines and cosines at ``q``.
    ``kinematics=False``: ``JP`` already holds the Jacobians at this ``q``."""
    if kinematics:
        point_jacobians_t(q, tr, pm, JP)
    point_jdot_dq_t(q, dq, tr, pm, JD)
    ax = JD[PT_HIP, 0]
    az = JD[PT_HIP, 1] + pm[P_GRAVITY]
    th = 0.0
    for j in range(NQ):
        ax += JP[PT_HIP, 0, j] * ddq[j]
        az += JP[PT_HIP, 1, j] * ddq[j]
        th += row[j] * q[j]
    c = math.cos(th)
    s = math.sin(th)
    return ax * c - az * s, ax * s + az * c


@njit(cache=True, nogil=True, error_model="numpy")
def swing_foot_state(q, dq, pm, PTS, JP):
    """(height, ahead, normal velocity) of the swing foot relative to the
    stance foot's ground line (the model's slope)."""
    points(q, pm, PTS)
    point_jacobians(q, pm, JP)
    s = pm[P_SLOPE]
    cs = math.cos(s)
    sn = math.sin(s)
    px = PTS[PT_SWING_FOOT, 0]
    pz = PTS[PT_SWING_FOOT, 1]
    vx = 0.0
    vz = 0.0
    for j in range(NQ):
        vx += JP[PT_SWING_FOOT, 0, j] * dq[j]
        vz += JP[PT_SWING_FOOT, 1, j] * dq[j]
    return px * sn + pz * cs, px * cs - pz * sn, vx * sn + vz * cs


@njit(cache=True, nogil=True, error_model="numpy")
def impact_map_jacobian(q, dq, pm, arm, R, xp, J):
    """The rigid plastic impact with relabeling at ``(q, dq)`` and its Jacobian.

    ``x+ = (R q, R Pi(q) dq)`` with ``Pi(q) dq`` the first ``n`` entries of
    ``z`` in ``K(q) z = r(q, dq)`` (``discwalker.impact._kernel``: extended
    coordinates, ``K = [[D_e, -E^T], [E, 0]]``, ``r = (D_e (dq, 0, 0), 0, 0)``).
    By implicit differentiation ``dz/dq_k = K^-1 (dr/dq_k - dK/dq_k z)`` and
    ``dz/ddq_j = K^-1 (D_e[:, j], 0, 0)``, with ``dD/dq`` and the points'
    Hessians from the generated kernels, so

        J = [[R, 0, 0], [R dz_n/dq, R Pi, 0], [0, 0, I]]

    (the last rows: the gyro's bias and filter state, which the impact leaves
    alone).  Writes ``xp`` (``NE``, those two copied by the caller) and ``J``
    (``NE x NE``).
    Returns the smallest relative pivot (0: singular)."""
    n = NQ
    m = n + 2
    nk = n + 4
    D = np.empty((n, n))
    mass_matrix(q, pm, D)
    for i in range(NU):
        D[i, i] += arm[i]
    JP = np.empty((NPTS, 2, n))
    point_jacobians(q, pm, JP)
    HS = np.empty((NPTS, 2, n, n))
    point_hessians(q, pm, HS)
    dD = np.empty((n, n, n))
    mass_matrix_dq(q, pm, dD)
    mt = total_mass(pm)
    De = np.zeros((m, m))
    for i in range(n):
        for j in range(n):
            De[i, j] = D[i, j]
        for a in range(2):
            De[i, n + a] = mt * JP[PT_COM, a, i]
            De[n + a, i] = mt * JP[PT_COM, a, i]
    De[n, n] = mt
    De[n + 1, n + 1] = mt
    K = np.zeros((nk, nk))
    for i in range(m):
        for j in range(m):
            K[i, j] = De[i, j]
    for a in range(2):
        for j in range(n):
            K[m + a, j] = JP[PT_SWING_FOOT, a, j]
            K[j, m + a] = -JP[PT_SWING_FOOT, a, j]
        K[m + a, n + a] = 1.0
        K[n + a, m + a] = -1.0
    Kc = K.copy()
    z = np.zeros(nk)
    for i in range(m):
        for j in range(n):
            z[i] += De[i, j] * dq[j]
    piv = solve_inplace(Kc, z)
    if piv == 0.0:
        return 0.0
    rhs = np.zeros((nk, 2 * n))
    dDe = np.zeros((m, m))
    dK = np.zeros((nk, nk))
    for k in range(n):
        for i in range(m):
            for j in range(m):
                dDe[i, j] = 0.0
        for i in range(n):
            for j in range(n):
                dDe[i, j] = dD[k, i, j]
            for a in range(2):
                dDe[i, n + a] = mt * HS[PT_COM, a, i, k]
                dDe[n + a, i] = mt * HS[PT_COM, a, i, k]
        for i in range(nk):
            for j in range(nk):
                dK[i, j] = 0.0
        for i in range(m):
            for j in range(m):
                dK[i, j] = dDe[i, j]
        for a in range(2):
            for j in range(n):
                dK[m + a, j] = HS[PT_SWING_FOOT, a, j, k]
                dK[j, m + a] = -HS[PT_SWING_FOOT, a, j, k]
        for i in range(nk):
            v = 0.0
            if i < m:
                for j in range(n):
                    v += dDe[i, j] * dq[j]
            for j in range(nk):
                v -= dK[i, j] * z[j]
            rhs[i, k] = v
        for i in range(m):
            rhs[i, n + k] = De[i, k]
    Kc = K.copy()
    solve_inplace(Kc, rhs)
    for i in range(NE):
        for j in range(NE):
            J[i, j] = 0.0
    for i in range(n):
        a = 0.0
        v = 0.0
        for j in range(n):
            a += R[i, j] * q[j]
            v += R[i, j] * z[j]
            J[i, j] = R[i, j]
        xp[i] = a
        xp[n + i] = v
        for k in range(2 * n):
            s = 0.0
            for j in range(n):
                s += R[i, j] * rhs[j, k]
            J[n + i, k] = s
    J[IB, IB] = 1.0
    J[IG, IG] = 1.0
    return piv


@njit(cache=True, nogil=True, error_model="numpy")
def flow_of(x, u, pm, arm, D, Hb, out, tr):
    """``out = (dq, ddq)`` of the model at ``x`` under ``u`` (``NX`` entries);
    ``tr``: workspace, left holding the sines and cosines at ``x``'s ``q``."""
    trig_values(x[0:NQ], tr)
    model_accel(x[0:NQ], x[NQ:NX], u, pm, arm, D, Hb, out[NQ:NX], tr)
    for i in range(NQ):
        out[i] = x[NQ + i]


@njit(cache=True, nogil=True, error_model="numpy")
def heun(x, u, pm, arm, dt, D, Hb, k1, k2, out, tr):
    """``out``: ``x`` (``NX`` entries used) advanced by ``dt`` (either sign) on
    the model's flow under ``u``, one step of Heun's method (``tr``:
    workspace)."""
    flow_of(x, u, pm, arm, D, Hb, k1, tr)
    for i in range(NX):
        out[i] = x[i] + dt * k1[i]
    flow_of(out, u, pm, arm, D, Hb, k2, tr)
    for i in range(NX):
        out[i] = x[i] + 0.5 * dt * (k1[i] + k2[i])


@njit(cache=True, nogil=True, error_model="numpy")
def impact_reset(e, pm, arm, R, u, urel):
    """The EKF's reset at a detected touchdown (docs/estimation.md).

    The estimate ``x-`` flowed on past the impact; its own swing foot met the
    ground ``tau`` ago (Newton's method on the height along the rewound flow,
    ``tau <- tau + h / v_n``: height below the ground over the foot's normal
    speed; ``tau < 0``: it has yet to, ``|tau|`` at most ``tau_max``).
    With ``timed`` (the default) the reset is the impact map applied to the
    estimate *on its guard*: ``x_g = phi-(x-, -tau)`` (rewound
    along the pre-impact flow), ``x+ = phi+(Delta(x_g), tau)`` (flowed on with
    the post-impact dynamics), and its Jacobian in ``x-`` is, to first order
    in ``tau``, the saltation matrix at ``x_g``

        J = J_Delta + (f+ - J_Delta f-) grad_g^T / (grad_g^T f-),

    ``J_Delta`` the impact map's Jacobian with the relabeling
    (:func:`impact_map_jacobian`), ``f-``, ``f+`` the flows before and after,
    ``g`` the swing foot's height: ``P+ = J P- J^T + Q_impact`` with
    ``Q_impact = diag(0, imp_var, 0)`` the impact law's own model error.
    Without ``timed``: ``x+ = Delta(x-)`` at the detection instant, ``J =
    J_Delta`` and the unknown detection lag ``tau`` (uniform over a sample
    after the switch's delay) adds ``E[tau^2] v v^T``, ``v = f+ - J_Delta f-``
    (to first order ``x_true = Delta(x-) + tau v``).  ``u``: the torques in
    the old labels, ``urel``: the same physical torques in the new ones
    (``Delta_q^-T``).  Returns False where the impact map is singular."""
    x = e[EK_XHAT : EK_XHAT + NE]
    P = mat(e, EK_P, NE, NE)
    J = mat(e, EK_A, NE, NE)
    tmp = mat(e, EK_T1, NE, NE)
    Q = mat(e, EK_T2, NE, NE)
    D = mat(e, EK_D, NQ, NQ)
    Hb = e[EK_HB : EK_HB + NQ]
    k1 = e[EK_K1 : EK_K1 + NX]
    k2 = e[EK_K2 : EK_K2 + NX]
    xg = e[EK_XT : EK_XT + NX]
    xp = e[EK_X0 : EK_X0 + NE]
    up = e[EK_U : EK_U + NU]
    PTS = mat(e, EK_PTS, NPTS, 2)
    JP = carray(address(e, EK_JP), (NPTS, 2, NQ))
    tr = e[EK_TRIG : EK_TRIG + NTRIG]
    fm = np.empty(NX)
    fp = np.empty(NX)
    grad = np.zeros(NE)
    timed = e[EK_TIMED] != 0.0
    tau = 0.0
    if timed:
        # Newton on the time since the guard crossing: rewind, measure the
        # foot's height there, correct by height / normal speed
        for i in range(NX):
            xg[i] = x[i]
        for _ in range(3):
            h, _, vn = swing_foot_state(xg[0:NQ], xg[NQ:NX], pm, PTS, JP)
            if not vn < 0.0:
                break
            tau = min(max(tau + h / vn, -e[EK_TAU_MAX]), e[EK_TAU_MAX])
            heun(x, u, pm, arm, -tau, D, Hb, k1, k2, xg, tr)
    else:
        for i in range(NX):
            xg[i] = x[i]
    if impact_map_jacobian(xg[0:NQ], xg[NQ:NX], pm, arm, R, xp, J) == 0.0:
        return False
    xp[IB] = x[IB]
    xp[IG] = x[IG]
    for i in range(NU):
        a = 0.0
        for j in range(NU):
            a += urel[i, j] * u[j]
        up[i] = a
    flow_of(xg, u, pm, arm, D, Hb, fm, tr)
    flow_of(xp, up, pm, arm, D, Hb, fp, tr)
    # w = f+ - J_Delta f-  (into fp)
    for i in range(NX):
        s = 0.0
        for j in range(NX):
            s += J[i, j] * fm[j]
        fp[i] -= s
    for i in range(NE):
        for j in range(NE):
            Q[i, j] = 0.0
    for i in range(NQ):
        Q[NQ + i, NQ + i] = e[EK_IMP_VAR]
    if timed:
        # the saltation matrix: J += w grad_g^T / (grad_g^T f-), g the swing
        # foot's height at the guard point
        swing_foot_state(xg[0:NQ], xg[NQ:NX], pm, PTS, JP)
        s = pm[P_SLOPE]
        vg = 0.0
        for j in range(NQ):
            grad[j] = JP[PT_SWING_FOOT, 0, j] * math.sin(s) + JP[PT_SWING_FOOT, 1, j] * math.cos(s)
            vg += grad[j] * fm[j]
        if vg < 0.0:
            for i in range(NX):
                for j in range(NQ):
                    J[i, j] += fp[i] * grad[j] / vg
    else:
        for i in range(NX):
            for j in range(NX):
                Q[i, j] += e[EK_TAU_SQ] * fp[i] * fp[j]
    # P <- J P J^T + Q
    for i in range(NE):
        for j in range(NE):
            s = 0.0
            for k in range(NE):
                s += J[i, k] * P[k, j]
            tmp[i, j] = s
    for i in range(NE):
        for j in range(i, NE):
            s = Q[i, j]
            for k in range(NE):
                s += tmp[i, k] * J[j, k]
            P[i, j] = s
            P[j, i] = s
    if timed:
        heun(xp, up, pm, arm, tau, D, Hb, k1, k2, x, tr)
        x[IB] = xp[IB]
        x[IG] = xp[IG]
    else:
        for i in range(NE):
            x[i] = xp[i]
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def ekf_predict(e, pm, u, arm, use_acc):
    """Propagate the estimate over one period under the held torques ``u``
    and its covariance.  ``A = df/dx`` by forward differences at the last
    estimate ``x`` (but in the disc's cyclic angle and speed), refreshed
    every ``jac_every`` samples from a touchdown (it changes little over a
    few periods: a step lasts hundreds), then the
    second-order Taylor step ``x+ = x + T f + (T^2 / 2) A f`` (the bias and
    the gyro's filter constant here), ``P <- PHI P PHI^T + Q`` with ``PHI = I
    + T A`` and the white-acceleration and bias-walk noise ``Q`` (its
    intensity ``q_start`` until the first touchdown, then ``q_acc``:
    :func:`~discwalker.control._estimator.process_noise_now`).  The same
    evaluations give the accelerometer's rows ``hacc`` and its reading over
    the period, the mean of the specific force: its value at the period's
    middle, ``h(x) + hacc (x+ - x) / 2`` (``zacc``, ``use_acc``).  ``x0``
    keeps ``x+``, the point the measurements are linearized at."""
    T = e[EK_PERIOD]
    x = e[EK_XHAT : EK_XHAT + NE]
    P = mat(e, EK_P, NE, NE)
    A = mat(e, EK_A, NE, NE)
    T1 = mat(e, EK_T1, NE, NE)
    D = mat(e, EK_D, NQ, NQ)
    Hb = e[EK_HB : EK_HB + NQ]
    k1 = e[EK_K1 : EK_K1 + NX]
    k2 = e[EK_K2 : EK_K2 + NX]
    xt = e[EK_XT : EK_XT + NX]
    x0 = e[EK_X0 : EK_X0 + NE]
    hacc = e[EK_HACC : EK_HACC + 2 * NE]
    zacc = e[EK_ZACC : EK_ZACC + 2]
    JP = carray(address(e, EK_JP), (NPTS, 2, NQ))
    JD = mat(e, EK_JD, NPTS, 2)
    lab = int(e[EK_LABEL_HAT])
    row = e[EK_IMU_ROW + lab * NQ : EK_IMU_ROW + lab * NQ + NQ]
    tr = e[EK_TRIG : EK_TRIG + NTRIG]
    flow_of(x, u, pm, arm, D, Hb, k1, tr)  # tr: the sines and cosines at x
    if use_acc:
        zacc[0], zacc[1] = imu_force(x[0:NQ], x[NQ:NX], k1[NQ:NX], pm, row, JP, JD, tr)
    refresh = int(e[EK_SINCE]) % int(e[EK_JAC_EVERY]) == 0
    if refresh:
        for i in range(NE * NE):
            e[EK_A + i] = 0.0
        for i in range(2 * NE):
            hacc[i] = 0.0
        for i in range(NQ):
            A[i, NQ + i] = 1.0
    for jj in range(NX if refresh else 0):  # the speeds first: the points' Jacobians stay
        j = (jj + NQ) % NX
        if CYCLIC == 1 and (j == 0 or j == NQ):
            continue  # the disc's angle and speed
        h = 1e-6 * max(1.0, abs(x[j]))
        for i in range(NX):
            xt[i] = x[i]
        xt[j] += h
        if j < NQ:  # the angles last: tr and D leave x's q here
            trig_values(xt[0:NQ], tr)
            model_accel(xt[0:NQ], xt[NQ:NX], u, pm, arm, D, Hb, k2[NQ:NX], tr)
        else:  # D (with the armature) and tr are flow_of's at x: q is unchanged
            speed_accel(xt[0:NQ], xt[NQ:NX], u, pm, D, Hb, k2[NQ:NX], tr)
        for i in range(NQ):
            A[NQ + i, j] = (k2[NQ + i] - k1[NQ + i]) / h
        if use_acc:
            af, au = imu_force(xt[0:NQ], xt[NQ:NX], k2[NQ:NX], pm, row, JP, JD, tr, j < NQ)
            hacc[j] = (af - zacc[0]) / h
            hacc[NE + j] = (au - zacc[1]) / h
    # x+ = x + T f + (T^2 / 2) A f: A f = (ddq, A_dq-rows . f)
    for i in range(NQ):
        af_ = 0.0
        for j in range(NX):
            af_ += A[NQ + i, j] * k1[j]
        xt[i] = x[i] + T * k1[i] + 0.5 * T * T * k1[NQ + i]
        xt[NQ + i] = x[NQ + i] + T * k1[NQ + i] + 0.5 * T * T * af_
    if use_acc:
        for a in range(2):
            dz = 0.0
            for j in range(NX):
                dz += hacc[a * NE + j] * (xt[j] - x[j])
            zacc[a] += 0.5 * dz
    for i in range(NX):
        x[i] = xt[i]
    for i in range(NE):
        x0[i] = x[i]
    q = process_noise_now(e[EK_Q_ACC], e[EK_Q_START], e[EK_TOUCHDOWNS])
    predict_covariance_mechanical(
        P, A[NQ:NX, 0:NX], T, NQ, q, e[EK_Q_BIAS], T1, 0 if CYCLIC == 1 else -1
    )


@njit(cache=True, nogil=True, error_model="numpy")
def gyro_filter(e):
    """The gyro's first-order low-pass, a state of the EKF: ``y <- a y + (1 -
    a) row . dq`` with the body's rate at this sample (in the estimator's
    labels, after a reset), and ``P <- M P M^T + (1 - a)^2 s_in^2 e_y e_y^T``,
    ``M`` that linear map and ``s_in^2`` the gyro's white noise per sample at
    the filter's input (so the reading's coloured noise is modelled, not
    assumed white)."""
    x = e[EK_XHAT : EK_XHAT + NE]
    P = mat(e, EK_P, NE, NE)
    mrow = e[EK_HROW : EK_HROW + NE]
    pm_ = e[EK_PH : EK_PH + NE]
    a = e[EK_GYRO_POLE]
    lab = int(e[EK_LABEL_HAT])
    ro = EK_IMU_ROW + lab * NQ
    for j in range(NE):
        mrow[j] = 0.0
    for j in range(NQ):
        mrow[NQ + j] = (1.0 - a) * e[ro + j]
    mrow[IG] = a
    w = 0.0
    for j in range(NQ):
        w += e[ro + j] * x[NQ + j]
    x[IG] = a * x[IG] + (1.0 - a) * w
    # P <- M P M^T: only row and column IG change; pm_ = (M P)[IG, :]; M's
    # row IG is nonzero on the speeds and IG only
    for j in range(NE):
        s = 0.0
        for k in range(NQ, NX):
            if mrow[k] != 0.0:
                s += mrow[k] * P[k, j]
        pm_[j] = s + mrow[IG] * P[IG, j]
    s = 0.0
    for k in range(NQ, NX):
        if mrow[k] != 0.0:
            s += pm_[k] * mrow[k]
    s += pm_[IG] * mrow[IG]
    for j in range(NE):
        P[IG, j] = pm_[j]
        P[j, IG] = pm_[j]
    P[IG, IG] = s + (1.0 - a) ** 2 * e[EK_GYRO_IN_VAR]


@njit(cache=True, nogil=True, error_model="numpy")
def ekf_measure(e, s, qe):
    """The EKF's measurement updates at a sample (sequential scalar updates:
    encoders, tilt, gyro, accelerometer; :func:`scalar_update`): ``qe`` the
    encoder readings in the estimator's labels.  The gyro reads its filter's
    state plus the bias (:func:`gyro_filter`).  The accelerometer's mean over
    the period is read as its model at the period's middle (``zacc`` of
    :func:`ekf_predict`); for ``blank_n`` samples from a touchdown it is not
    used (the mean over the period that holds the impact holds its jump)."""
    x = e[EK_XHAT : EK_XHAT + NE]
    P = mat(e, EK_P, NE, NE)
    x0 = e[EK_X0 : EK_X0 + NE]
    h = e[EK_HROW : EK_HROW + NE]
    ph = e[EK_PH : EK_PH + NE]
    gate = e[EK_GATE]
    lab = int(e[EK_LABEL_HAT])
    ro = EK_IMU_ROW + lab * NQ
    blank = e[EK_SINCE] < e[EK_BLANK_N]
    if e[EK_USE_ENC] != 0.0:
        for i in range(NU):
            scalar_update_rows(x, P, i, -1, qe[i] - x[i], e[EK_R_ENC + i], 0.0, ph)
    if e[EK_USE_TILT] != 0.0:
        pred = 0.0
        for j in range(NE):
            h[j] = 0.0
        for j in range(NQ):
            h[j] = e[ro + j]
            pred += e[ro + j] * x[j]
        if not scalar_update(x, P, h, s[SN_TILT] - pred, e[EK_R_TILT], gate, ph):
            e[EK_REJECTED] += 1.0
    if e[EK_USE_GYRO] != 0.0:  # z = y + b
        pred = x[IB] + x[IG]
        if not scalar_update_rows(x, P, IB, IG, s[SN_GYRO] - pred, e[EK_R_GYRO], gate, ph):
            e[EK_REJECTED] += 1.0
    if e[EK_USE_ACC] != 0.0 and not blank:
        zacc = e[EK_ZACC : EK_ZACC + 2]
        for a in range(2):
            z = s[SN_ACC + a]
            if abs(z) >= 0.999 * s[SN_ACC_RANGE]:  # saturated: no information
                e[EK_REJECTED] += 1.0
                continue
            pred = zacc[a]
            for j in range(NE):
                h[j] = e[EK_HACC + a * NE + j]
                pred += h[j] * (x[j] - x0[j])
            if not scalar_update(x, P, h, z - pred, e[EK_R_ACC], gate, ph):
                e[EK_REJECTED] += 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def touchdown_height(e, pm):
    """At a detected touchdown, before the reset: the pseudo-measurement "the
    swing foot is on the ground" (flat ground: the estimator does not know
    the terrain), ``g(x) = height(q) - v_n(x) tau_mean = 0`` with variance
    ``r_height + v_n^2 Var(tau)``: the estimate flowed on ``tau`` past the
    impact, so its foot is below the ground by ``v_n tau``."""
    x = e[EK_XHAT : EK_XHAT + NE]
    P = mat(e, EK_P, NE, NE)
    h = e[EK_HROW : EK_HROW + NE]
    ph = e[EK_PH : EK_PH + NE]
    PTS = mat(e, EK_PTS, NPTS, 2)
    JP = carray(address(e, EK_JP), (NPTS, 2, NQ))
    height, _, vn = swing_foot_state(x[0:NQ], x[NQ:NX], pm, PTS, JP)
    s = pm[P_SLOPE]
    cs = math.cos(s)
    sn = math.sin(s)
    for j in range(NE):
        h[j] = 0.0
    for j in range(NQ):
        h[j] = JP[PT_SWING_FOOT, 0, j] * sn + JP[PT_SWING_FOOT, 1, j] * cs
    tm = e[EK_TAU_MEAN]
    var_tau = e[EK_TAU_SQ] - tm * tm
    r = e[EK_R_HEIGHT] + vn * vn * var_tau
    if not scalar_update(x, P, h, -(height - vn * tm), r, e[EK_GATE], ph):
        e[EK_REJECTED] += 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def estimator_start(e, x):
    """The estimator starts on the known start state ``x = (q, dq)`` (leg a
    standing), with the covariance ``diag(p0)``, a zero bias estimate and the
    gyro filter's output on the body's rate."""
    for i in range(NX):
        e[EK_XHAT + i] = x[i]
    e[EK_XHAT + IB] = 0.0
    w = 0.0
    for j in range(NQ):
        w += e[EK_IMU_ROW + j] * x[NQ + j]
    e[EK_XHAT + IG] = w
    for i in range(NE * NE):
        e[EK_P + i] = 0.0
    for i in range(NE):
        e[EK_P + i * NE + i] = e[EK_P0 + i]
    for i in range(NQ):
        e[EK_QM_PREV + i] = x[i]
        e[EK_DQ_HAT + i] = x[NQ + i]
    th = 0.0
    for j in range(NQ):
        th += e[EK_IMU_ROW + j] * x[j]
    e[EK_THETA_CF] = th
    e[EK_LABEL_HAT] = 0.0
    e[EK_SINCE] = 0.0
    e[EK_TOUCHDOWNS] = 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def relabel_memory(e, R):
    """The difference's memory (last angles, velocities) in the new labels."""
    for i in range(NQ):
        a = 0.0
        v = 0.0
        for j in range(NQ):
            a += R[i, j] * e[EK_QM_PREV + j]
            v += R[i, j] * e[EK_DQ_HAT + j]
        e[EK_XT + i] = a
        e[EK_XT + NQ + i] = v
    for i in range(NQ):
        e[EK_QM_PREV + i] = e[EK_XT + i]
        e[EK_DQ_HAT + i] = e[EK_XT + NQ + i]


@njit(cache=True, nogil=True, error_model="numpy")
def estimator_update(e, s, pm, u, R, urel, arm, pending):
    """One sample of the estimator (its whole state in its block ``e``,
    :func:`discwalker.control._estimator.estimator_layout`).

    ``s``: the sensor block with this sample's readings
    (:func:`discwalker.control._sensors.sense`); ``pm``: the model's
    parameter vector; ``u`` (``NU``): the torques applied over the last
    period, in the estimator's labels; ``R`` = ``Delta_q``; ``urel``: the
    torques' relabeling ``(Delta_q^-T)[:NU, :NU]``; ``arm``: the motors'
    armature (zeros without the motor model); ``pending``: the plant's own
    contact signal (used when there are no contact switches).

    1. EKF: predict (:func:`ekf_predict`);
    2. touchdown: the switch of the foot the estimator believes is swinging
       reads closed, ``lockout_n`` samples after the last one, with that
       foot at least ``min_ahead`` ahead in the estimate; the labels switch
       (EKF: :func:`touchdown_height`, then :func:`impact_reset`; the
       others relabel their memory);
    3. the encoders' physical joints in the estimator's labels, then the
       update of its kind.

    The estimate is ``xhat[0:NX]`` in the labels ``label_hat``.  Returns
    True at a detected touchdown."""
    kind = int(e[EK_KIND])
    T = e[EK_PERIOD]
    x = e[EK_XHAT : EK_XHAT + NE]
    lab = int(e[EK_LABEL_HAT])
    if kind == KIND_EKF:
        ekf_predict(e, pm, u, arm, e[EK_USE_ACC] != 0.0)
    # ---- touchdown
    e[EK_SINCE] += 1.0
    touched = False
    if e[EK_USE_CONTACT] != 0.0:
        if s[SN_CONTACT + 1 - lab] != 0.0 and e[EK_SINCE] >= e[EK_LOCKOUT_N]:
            PTS = mat(e, EK_PTS, NPTS, 2)
            JP = carray(address(e, EK_JP), (NPTS, 2, NQ))
            _, ahead, _ = swing_foot_state(x[0:NQ], x[NQ:NX], pm, PTS, JP)
            touched = ahead > e[EK_MIN_AHEAD]
    else:
        touched = pending
    if touched:
        e[EK_SINCE] = 0.0
        e[EK_TOUCHDOWNS] += 1.0
        if kind == KIND_EKF:
            if e[EK_USE_HEIGHT] != 0.0:
                touchdown_height(e, pm)
            impact_reset(e, pm, arm, R, u, urel)
        else:
            relabel_memory(e, R)
        lab = 1 - lab
        e[EK_LABEL_HAT] = float(lab)
    # ---- the encoders in the estimator's labels
    qe = e[EK_QE : EK_QE + NQ]
    for i in range(NU):
        if lab == 0:
            qe[i] = s[SN_ENC + i]
        else:
            a = 0.0
            for j in range(NU):
                a += R[i, j] * s[SN_ENC + j]
            qe[i] = a
    if kind == KIND_EKF:
        if e[EK_USE_GYRO] != 0.0:
            gyro_filter(e)
        ekf_measure(e, s, qe)
        return touched
    # ---- the difference and the complementary filter
    ro = EK_IMU_ROW + lab * NQ
    ref = 0.0
    if e[EK_USE_TILT] != 0.0:
        ref = s[SN_TILT]
    elif e[EK_USE_ACC] != 0.0:
        ref = gravity_tilt(s[SN_ACC], s[SN_ACC + 1])
    if e[EK_USE_GYRO] != 0.0:
        e[EK_THETA_CF] = complementary(e[EK_THETA_CF], s[SN_GYRO], ref, e[EK_CF_ALPHA], T)
    else:
        e[EK_THETA_CF] = ref
    th = e[EK_THETA_CF]
    if kind == KIND_DIFFERENCE and e[EK_USE_TILT] != 0.0:
        th = s[SN_TILT]
    # the body's angle is row . q with q_N's coefficient 1
    qn = th
    for j in range(NU):
        qn -= e[ro + j] * qe[j]
    qe[NQ - 1] = qn
    dqh = e[EK_DQ_HAT : EK_DQ_HAT + NQ]
    estimate_velocity(qe, e[EK_QM_PREV : EK_QM_PREV + NQ], dqh, e[EK_ALPHA], T)
    for i in range(NQ):
        x[i] = qe[i]
        x[NQ + i] = dqh[i]
    if kind == KIND_COMPLEMENTARY:
        w = s[SN_GYRO]
        for j in range(NU):
            w -= e[ro + j] * dqh[j]
        x[NX - 1] = w
    return touched
