"""One control sample of a walker in MuJoCo's loop: MuJoCo's state -> our
labels, the closed loop's own controller (``accel`` of the generated
closed-loop module, ``sampled_control`` of its sampled module), torques ->
motors, touchdown and lift-off from the contact forces, the midstance band,
per-step statistics and validity checks.

The real source of a generated module, like ``_glue.py``: for each robot
structure :func:`discwalker.closedloop.mujoco_engine.load_sample_kernels`
replaces its structure block by the structure's constants and explicit imports
from the generated closed-loop, sampled and kernel modules
(:func:`discwalker.dynamics.codegen.specialize`).  State ``x = (q, dq)``,
``q = (q_d, q_r..., q_N)``.  Data layout: :mod:`discwalker.closedloop.layout`
(read by name: ``H_*``, ``ST_*``, ``C_*``); the controller's scratch outputs
``W_U``, ``W_Y`` come from the closed-loop module; the engine's own slots are
the ``P_*``, ``E_*``, ``S_*`` and ``R_*`` constants below.

Length: about 500 lines: one numba module per robot structure, the whole
per-sample step of the MuJoCo engine.
"""

import math

from numba import njit
from numba import types as nt

from discwalker.closedloop import layout as L
from discwalker.control import _kernels as CK
from discwalker.control import _sensors as CS
from discwalker.control._estimator import estimation_stats, estimator_layout
from discwalker.control._kernels import exceeds_limits

# isort: split
# <structure>: replaced, for each robot structure, by its constants (NQ, NR,
# HAS_DISC, NPTS, NP, I_SWING, I_HIP, P_DISC_INERTIA) and W_U, W_Y, accel, disc_angle,
# hold_through_impact, sampled_control, point_jacobians, points of its
# generated modules
from discwalker.closedloop._reference import *  # noqa: F403

# </structure>

NX = 2 * NQ
NU = NQ - 1
NY = 2 * NR + 2

# ---- the closed loop's layout: the only names this kernel reads from it
# (data header H_*, controller state ST_*, checks C_*; the controller's
# outputs W_U, W_Y and accel come from the closed-loop module above)
H_PLANT = L.HEADER["plant"]
H_MODEL = L.HEADER["model"]
H_KIND = L.HEADER["kind"]
H_CTRL = L.HEADER["ctrl"]
H_STATE = L.HEADER["state"]
H_CHECKS = L.HEADER["checks"]
H_LIMITS = L.HEADER["limits"]
H_SCRATCH = L.HEADER["scratch"]
H_SAMPLED = L.HEADER["sampled"]  # >= 0: the sampled block (rate, delay, sensors)
H_SENSORS = L.HEADER["sensors"]  # >= 0: a sensor suite (its true inputs come from here)
H_ESTIMATOR = L.HEADER["estimator"]  # >= 0: its state estimator (errors recorded)
SN_V_IMU = CS.SUITE["v_imu"]
SN_FN = CS.SUITE["fn"]
EK_ERR = estimator_layout(NQ)["err"]
EK_FRESH = estimator_layout(NQ)["fresh"]
H_DISCROW = L.HEADER["disc_row"]
ST_SIGMA_OFFSET = CK.STATE["sigma_offset"]
ST_T_START = CK.STATE["t_start"]
ST_DISC_START = CK.STATE["disc_start"]
ST_STEPS = CK.STATE["steps"]
ST_LAST_MEAN_DISC = CK.STATE["last_mean_disc"]
C_MIN_AHEAD = L.CHECKS["min_ahead"]
C_SCUFF_BAND = L.CHECKS["scuff_band"]
C_HIP_MIN = L.CHECKS["hip_min"]
C_MIN_DQN = L.CHECKS["min_dq_N"]
C_MAX_STEP_TIME = L.CHECKS["max_step_time"]
C_CHECK_LIMITS = L.CHECKS["check_limits"]
KIND_PAPER = L.KIND_PAPER
# failure codes of the rigid closed loop's monitor (messages: layout.CODES)
FAIL_HIP_LOW = L.FAILURES["hip_low"][0]
FAIL_BACKWARDS = L.FAILURES["backwards"][0]
FAIL_NO_IMPACT = L.FAILURES["no_impact"][0]
FAIL_TORQUE_LIMIT = L.FAILURES["torque_limit"][0]
FAIL_DISC_SPEED_LIMIT = L.FAILURES["disc_speed_limit"][0]
# disc-speed regulation slots of the controller block (control._kernels)
REG_ON = CK.K_REG_ON
REG_GAIN = CK.K_REG_GAIN
REG_TARGET = CK.K_REG_TARGET

# ---- engine parameters (array ``ep``) ----
P_H = 0  # control period [s]
P_SLIP = 1  # [m] the stance foot may slide this far from where it landed
P_LIFTOFF_TIME = 2  # [s] the stance foot may be off the ground this long
P_FN_MIN = 3  # [N] contact force below which |F_t|/F_n is not counted
P_FOOT_A = 4  # geom id of leg_a's foot
P_FOOT_B = 5
P_ELLIPTIC = 6  # 1.0 elliptic cone, 0.0 pyramidal
P_SX = 7  # qpos address of slide x (= dof address)
P_SZ = 8
P_BAND_RULE = 9  # 1.0: the midstance band rule is on
P_IMPACT_TIME = 10  # [s] q_N's rate is not judged this long after a touchdown, before lift-off
EP_LEN = 11

# ---- engine state (array ``es``) ----
E_LABEL = 0  # 0: leg_a is the stance leg, 1: leg_b
E_LIFTED = 1  # the swing foot has left the ground since the last touchdown
E_FILTERED = 2  # the swing foot's contact is switched off (midstance band)
E_OFF_SINCE = 3  # time the stance foot lost contact (-1: in contact)
E_LAND = 4  # tangential position where the stance foot landed [m]
E_STEP_LENGTH = 5  # at the last touchdown [m]
E_VTRAIL = 6  # normal velocity of the trailing foot at its lift-off [m/s]
E_IMP_T = 7  # impulse of the striking foot over double support [N s]
E_IMP_N = 8
E_FIRST = 9  # 1.0 until the first sample is done
E_ROWS = 10  # rows recorded so far
E_SAT = 11  # saturated at the last sample
E_IMPACT = 12  # 1.0 from a touchdown until the trailing foot's lift-off (the soft impact)
E_X_MINUS = 13  # state at the last sample before the touchdown (old labels)
E_X_PLUS = E_X_MINUS + NX  # state at the touchdown sample (new labels)
E_Y_MINUS = E_X_PLUS + NX
E_INFO = E_Y_MINUS + NY  # [mean disc speed, sigma offset, duration] of the finished step
E_STATS_DONE = E_INFO + 3  # statistics of the finished step (S_* layout)
# ---- per-step statistics (offset E_STATS) ----
S_MAX_U = 0
S_MAX_MU = NU
S_MIN_FN = NU + 1
S_MAX_DQD = NU + 2
S_MAX_DISC = NU + 3
S_INT_U2 = NU + 4
S_POS_WORK = NU + 5
S_ABS_WORK = NU + 6
S_MIN_CLEAR = NU + 7
S_SAT_TIME = NU + 8
S_INT_U2_EACH = NU + 9  # int u_i^2 dt per input (NU entries: the copper losses)
S_EST_SQ = 2 * NU + 9  # the estimator's error: sums of squares, largest, count
S_EST_MAX = S_EST_SQ + NX
S_EST_N = S_EST_MAX + NX
S_LEN = S_EST_N + 1
E_STATS = E_STATS_DONE + S_LEN
E_XPREV = E_STATS + S_LEN  # state of the previous sample
E_UPREV = E_XPREV + NX
E_YPREV = E_UPREV + NU
E_LEN = E_YPREV + NY

# ---- recorded row (array ``rec``, one row per sample, two at a touchdown) ----
R_T = 0
R_X = 1
R_U = R_X + NX
R_FT = R_U + NU
R_FN = R_FT + 1
R_SAT = R_FN + 1
R_Y = R_SAT + 1
R_HEIGHT = R_Y + NY
R_AHEAD = R_HEIGHT + 1
R_STEP = R_AHEAD + 1
R_SX = R_STEP + 1
R_SZ = R_SX + 1
R_SW_FT = R_SZ + 1  # ground reaction on the swing foot (tangential, normal) [N]
R_SW_FN = R_SW_FT + 1
R_FILTERED = R_SW_FN + 1  # 1.0: the swing foot's contact was off (midstance band)
R_EST = R_FILTERED + 1  # the state estimator's error at this sample (NaN without one)
R_LEN = R_EST + NX

# ---- the engine's workspace (array ``ws``): parameters, state, scratch ----
WS_EP = 0
WS_ES = WS_EP + EP_LEN
WS_TN = WS_ES + E_LEN  # ground tangent (x, z) and normal (x, z)
WS_X = WS_TN + 4  # measured state in our labels
WS_F = WS_X + NX  # ground reaction per foot (F_t, F_n, contacts), leg_a's first
WS_P = WS_F + 6
WS_J = WS_P + 2 * NPTS
WS_FEET = WS_J + 2 * NPTS * NQ  # stance foot (x, z, vx, vz), swing foot (x, z, vx, vz)
WS_LEN = WS_FEET + 8

# events returned with the code
EV_NONE = 0
EV_TOUCHDOWN = 1
EV_LIFTOFF = 2

# failure codes of this engine (messages: discwalker.closedloop.mujoco_engine.CODES)
FAIL_SLIP = 41
FAIL_LIFTOFF = 42
FAIL_NONFINITE = 43


@njit(cache=True, nogil=True, error_model="numpy")
def foot_forces(ncon, cgeom, cframe, cadr, cfric, efc, ep, tn, F):
    """Ground reaction on each foot, ``F[f] = (F_t, F_n, contacts)`` in the
    slope frame (``tn = (tan_x, tan_z, nrm_x, nrm_z)``), from MuJoCo's
    contacts (``mj_contactForce``'s decoding, elliptic or pyramidal)."""
    for f in range(2):
        F[f, 0] = 0.0
        F[f, 1] = 0.0
        F[f, 2] = 0.0
    ga = int(ep[P_FOOT_A])
    gb = int(ep[P_FOOT_B])
    for i in range(ncon):
        g0 = cgeom[i, 0]
        g1 = cgeom[i, 1]
        # the contact force acts on geom2, along the frame's rows
        # (normal from geom1 to geom2, tangent 1, tangent 2)
        if g0 == ga or g1 == ga:
            f = 0
            sign = 1.0 if g1 == ga else -1.0
        elif g0 == gb or g1 == gb:
            f = 1
            sign = 1.0 if g1 == gb else -1.0
        else:
            continue
        a = cadr[i]
        if a < 0:
            continue
        if ep[P_ELLIPTIC] != 0.0:
            f0 = efc[a]
            f1 = efc[a + 1]
            f2 = efc[a + 2]
        else:
            f0 = efc[a] + efc[a + 1] + efc[a + 2] + efc[a + 3]
            f1 = (efc[a] - efc[a + 1]) * cfric[i, 0]
            f2 = (efc[a + 2] - efc[a + 3]) * cfric[i, 1]
        fx = sign * (f0 * cframe[i, 0] + f1 * cframe[i, 3] + f2 * cframe[i, 6])
        fz = sign * (f0 * cframe[i, 2] + f1 * cframe[i, 5] + f2 * cframe[i, 8])
        F[f, 0] += fx * tn[0] + fz * tn[1]
        F[f, 1] += fx * tn[2] + fz * tn[3]
        F[f, 2] += 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def measure(qpos, qvel, qadr, R, label, x):
    """``x = (R_label q_mj, R_label dq_mj)``: the hinges in our labels."""
    for i in range(NQ):
        a = 0.0
        v = 0.0
        for j in range(NQ):
            a += R[label, i, j] * qpos[qadr[j]]
            v += R[label, i, j] * qvel[qadr[j]]
        x[i] = a
        x[NQ + i] = v


@njit(cache=True, nogil=True, error_model="numpy")
def step_bookkeeping(t, q, data):
    """What the rigid closed loop's reset does to the controller's step state
    at an impact, without the impact: mean disc speed of the finished step,
    disc-speed regulation of the momentum offset, new step clock and disc
    reference, step count.  Returns (mean disc speed, duration)."""
    ost = int(data[H_STATE])
    duration = t - data[ost + ST_T_START]
    mean_disc = 0.0
    if HAS_DISC and duration > 0.0:
        mean_disc = (disc_angle(q, data) - data[ost + ST_DISC_START]) / duration
    oex = int(data[H_CTRL])  # the regulation slots are fixed offsets of the block
    if int(data[H_KIND]) == KIND_PAPER and HAS_DISC and data[oex + REG_ON] != 0.0:
        om = int(data[H_MODEL])
        data[ost + ST_SIGMA_OFFSET] -= (
            data[oex + REG_GAIN] * data[om + P_DISC_INERTIA] * (mean_disc - data[oex + REG_TARGET])
        )
    data[ost + ST_T_START] = t
    data[ost + ST_DISC_START] = disc_angle(q, data)  # absolute: the same in both labels
    data[ost + ST_STEPS] += 1.0
    data[ost + ST_LAST_MEAN_DISC] = mean_disc
    return mean_disc, duration


@njit(cache=True, nogil=True, error_model="numpy")
def _feet(x, data, ep, qpos, qvel, label, tn, P, J, out):
    """World positions and velocities of the stance and swing feet
    ``out = (sx, sz, svx, svz, wx, wz, wvx, wvz)`` and the swing foot's
    (height, ahead) relative to the stance foot, from our kinematics and
    leg_a's foot (the floating base)."""
    op = int(data[H_PLANT])
    pp = data[op : op + NP]
    q = x[0:NQ]
    points(q, pp, P)
    point_jacobians(q, pp, J)
    rx = P[I_SWING, 0]
    rz = P[I_SWING, 1]
    vx = 0.0
    vz = 0.0
    for j in range(NQ):
        vx += J[I_SWING, 0, j] * x[NQ + j]
        vz += J[I_SWING, 1, j] * x[NQ + j]
    ax = qpos[int(ep[P_SX])]
    az = qpos[int(ep[P_SZ])]
    avx = qvel[int(ep[P_SX])]
    avz = qvel[int(ep[P_SZ])]
    if label == 0:  # leg_a stands: the swing foot is leg_b's
        out[0] = ax
        out[1] = az
        out[2] = avx
        out[3] = avz
        out[4] = ax + rx
        out[5] = az + rz
        out[6] = avx + vx
        out[7] = avz + vz
    else:
        out[0] = ax - rx
        out[1] = az - rz
        out[2] = avx - vx
        out[3] = avz - vz
        out[4] = ax
        out[5] = az
        out[6] = avx
        out[7] = avz
    return rx * tn[2] + rz * tn[3], rx * tn[0] + rz * tn[1]


@njit(cache=True, nogil=True, error_model="numpy")
def sensor_truth(x, data, F, feet, J):
    """What the sensor suite sees in MuJoCo: the hip's world velocity (the
    stance foot's own velocity, sliding included, plus ``J_hip dq``) and the
    normal force on each foot from MuJoCo's contacts (``F[f, 1]``, foot a
    first), into the sensor block."""
    osn = int(data[H_SENSORS])
    vx = feet[2]
    vz = feet[3]
    for j in range(NQ):
        vx += J[I_HIP, 0, j] * x[NQ + j]
        vz += J[I_HIP, 1, j] * x[NQ + j]
    data[osn + SN_V_IMU] = vx
    data[osn + SN_V_IMU + 1] = vz
    data[osn + SN_FN] = F[0, 1]
    data[osn + SN_FN + 1] = F[1, 1]


@njit(cache=True, nogil=True, error_model="numpy")
def _reset_stats(es):
    o = E_STATS
    for i in range(S_LEN):
        es[o + i] = 0.0
    es[o + S_MIN_FN] = math.inf
    es[o + S_MIN_CLEAR] = math.inf


@njit(cache=True, nogil=True, error_model="numpy")
def _write_row(rec, k, t, x, u, F, st, sat, y, height, ahead, step, feet, filtered, data):
    rec[k, R_T] = t
    oe = int(data[H_ESTIMATOR])
    for i in range(NX):
        rec[k, R_EST + i] = data[oe + EK_ERR + i] if oe >= 0 else math.nan
    for i in range(NX):
        rec[k, R_X + i] = x[i]
    for i in range(NU):
        rec[k, R_U + i] = u[i]
    rec[k, R_FT] = F[st, 0]
    rec[k, R_FN] = F[st, 1]
    rec[k, R_SAT] = sat
    for i in range(NY):
        rec[k, R_Y + i] = y[i]
    rec[k, R_HEIGHT] = height
    rec[k, R_AHEAD] = ahead
    rec[k, R_STEP] = step
    rec[k, R_SX] = feet[0]
    rec[k, R_SZ] = feet[1]
    rec[k, R_SW_FT] = F[1 - st, 0]
    rec[k, R_SW_FN] = F[1 - st, 1]
    rec[k, R_FILTERED] = filtered


def _array(dtype, ndim, layout="C"):
    return nt.Array(dtype, ndim, layout)


#: :func:`sample`'s argument types, compiled once: MuJoCo's contact fields
#: (``cgeom``, ``cframe``, ``cadr``, ``cfric``) are strided views of its
#: contact structs ('A'), but numpy marks a view of one contact (or none)
#: contiguous, which alone would compile the whole sample a second time
SAMPLE_SIGNATURE = (
    nt.float64,  # t
    *(_array(nt.float64, 1),) * 3,  # qpos, qvel, ctrl
    _array(nt.int32, 1),  # contype
    nt.int64,  # ncon
    _array(nt.int32, 2, "A"),  # cgeom
    _array(nt.float64, 2, "A"),  # cframe
    _array(nt.int32, 1, "A"),  # cadr
    _array(nt.float64, 2, "A"),  # cfric
    _array(nt.float64, 1),  # efc
    _array(nt.int64, 1),  # qadr
    _array(nt.float64, 3),  # R
    *(_array(nt.float64, 1),) * 2,  # data, ws
    _array(nt.float64, 2),  # rec
    nt.boolean,  # record
)


@njit(SAMPLE_SIGNATURE, cache=True, nogil=True, error_model="numpy")
def sample(
    t,
    qpos,
    qvel,
    ctrl,
    contype,
    ncon,
    cgeom,
    cframe,
    cadr,
    cfric,
    efc,
    qadr,
    R,
    data,
    ws,
    rec,
    record,
):
    """One control sample at time ``t`` (see the module header).  Returns
    ``(event, code)``; ``ctrl`` gets the motor torques to hold until the next
    sample, ``contype`` the swing foot's contact switch.  ``ws``: the engine's
    parameters, state and workspace (``WS_*`` blocks)."""
    ep = ws[WS_EP : WS_EP + EP_LEN]
    es = ws[WS_ES : WS_ES + E_LEN]
    tn = ws[WS_TN : WS_TN + 4]
    x = ws[WS_X : WS_X + NX]
    F = ws[WS_F : WS_F + 6].reshape((2, 3))
    P = ws[WS_P : WS_P + 2 * NPTS].reshape((NPTS, 2))
    J = ws[WS_J : WS_J + 2 * NPTS * NQ].reshape((NPTS, 2, NQ))
    feet = ws[WS_FEET : WS_FEET + 8]
    label = int(es[E_LABEL])
    event = EV_NONE
    foot_forces(ncon, cgeom, cframe, cadr, cfric, efc, ep, tn, F)
    measure(qpos, qvel, qadr, R, label, x)
    for i in range(NX):
        if not math.isfinite(x[i]):
            return event, FAIL_NONFINITE
    height, ahead = _feet(x, data, ep, qpos, qvel, label, tn, P, J, feet)
    sw = 1 - label  # row of F for the swing foot (0 = leg_a's foot)
    st = label
    oc = int(data[H_CHECKS])
    ost = int(data[H_STATE])
    w = int(data[H_SCRATCH])
    k = int(es[E_ROWS])
    if es[E_FIRST] != 0.0:
        _reset_stats(es)
        es[E_LAND] = feet[0] * tn[0] + feet[1] * tn[1]
        # a swing foot resting on the ground line (a start at rest in double
        # support) has not lifted off yet, with or without a contact force
        es[E_LIFTED] = 0.0 if F[sw, 2] > 0.0 or height <= 1e-9 else 1.0
    # ---- touchdown of the swing foot: the first sample that sees its contact
    if F[sw, 2] > 0.0 and F[sw, 1] > 0.0 and ahead > data[oc + C_MIN_AHEAD] and es[E_FIRST] == 0.0:
        event = EV_TOUCHDOWN
        for i in range(NX):
            es[E_X_MINUS + i] = es[E_XPREV + i]
        for i in range(NY):
            es[E_Y_MINUS + i] = es[E_YPREV + i]
        if record:
            _write_row(
                rec,
                k,
                t,
                x,
                es[E_UPREV : E_UPREV + NU],
                F,
                st,
                es[E_SAT],
                es[E_YPREV : E_YPREV + NY],
                height,
                ahead,
                data[ost + ST_STEPS],
                feet,
                es[E_FILTERED],
                data,
            )
            k += 1
        es[E_STEP_LENGTH] = (feet[4] - feet[0]) * tn[0] + (feet[5] - feet[1]) * tn[1]
        mean_disc, duration = step_bookkeeping(t, x[0:NQ], data)
        es[E_INFO] = mean_disc
        es[E_INFO + 1] = data[ost + ST_SIGMA_OFFSET]
        es[E_INFO + 2] = duration
        for i in range(S_LEN):
            es[E_STATS_DONE + i] = es[E_STATS + i]
        _reset_stats(es)
        label = 1 - label
        es[E_LABEL] = label
        sw, st = st, sw
        if data[H_SAMPLED] >= 0.0:  # the controller's contact signal, as in the rigid reset
            hold_through_impact(data)
        es[E_LIFTED] = 0.0
        es[E_IMPACT] = 1.0
        es[E_IMP_T] = 0.0
        es[E_IMP_N] = 0.0
        es[E_OFF_SINCE] = -1.0
        measure(qpos, qvel, qadr, R, label, x)
        height, ahead = _feet(x, data, ep, qpos, qvel, label, tn, P, J, feet)
        es[E_LAND] = feet[0] * tn[0] + feet[1] * tn[1]
        for i in range(NX):
            es[E_X_PLUS + i] = x[i]
    # ---- lift-off of the trailing (swing) foot: no contact, above the ground line
    elif es[E_LIFTED] == 0.0 and F[sw, 2] == 0.0 and height > 0.0:
        es[E_LIFTED] = 1.0
        es[E_IMPACT] = 0.0
        es[E_VTRAIL] = feet[6] * tn[2] + feet[7] * tn[3]
        event = EV_LIFTOFF
    if es[E_LIFTED] == 0.0:
        es[E_IMP_T] += F[st, 0] * ep[P_H]
        es[E_IMP_N] += F[st, 1] * ep[P_H]
    # ---- midstance band: the swing foot's contact is off inside it after lift-off
    band = data[oc + C_SCUFF_BAND]
    gsw = int(ep[P_FOOT_A]) if sw == 0 else int(ep[P_FOOT_B])
    gst = int(ep[P_FOOT_A]) if st == 0 else int(ep[P_FOOT_B])
    off = ep[P_BAND_RULE] != 0.0 and es[E_LIFTED] != 0.0 and abs(ahead) < band
    contype[gsw] = 0 if off else 1
    contype[gst] = 1
    es[E_FILTERED] = 1.0 if off else 0.0
    # ---- the controller on the measured state, torques to the motors
    if data[H_SAMPLED] >= 0.0:  # sensors, estimator, law, delay line: the rigid engine's
        if data[H_SENSORS] >= 0.0:
            sensor_truth(x, data, F, feet, J)
        sampled_control(t, x, data)
        oe = int(data[H_ESTIMATOR])
        if oe >= 0:
            estimation_stats(
                data[oe + EK_ERR : oe + EK_ERR + NX],
                True,
                es[E_STATS:],
                S_EST_SQ,
                S_EST_MAX,
                S_EST_N,
                False,
            )
            data[oe + EK_FRESH] = 0.0
    code, sat = accel(t, x, data)
    u = data[w + W_U : w + W_U + NU]
    y = data[w + W_Y : w + W_Y + NY]
    for j in range(NU):
        s = 0.0
        for i in range(NU):
            s += R[label, i, j] * u[i]
        ctrl[j] = s
    # ---- per-step statistics (zero-order hold: u constant over the period)
    h = ep[P_H]
    o = E_STATS
    ft = F[st, 0]
    fn = F[st, 1]
    u2 = 0.0
    pos = 0.0
    absw = 0.0
    for i in range(NU):
        es[o + S_MAX_U + i] = max(es[o + S_MAX_U + i], abs(u[i]))
        u2 += u[i] * u[i]
        pw = u[i] * x[NQ + i]
        if pw > 0.0:
            pos += pw
        absw += abs(pw)
    if fn > ep[P_FN_MIN]:
        es[o + S_MAX_MU] = max(es[o + S_MAX_MU], abs(ft) / fn)
    es[o + S_MIN_FN] = min(es[o + S_MIN_FN], fn)
    if HAS_DISC:
        wd = 0.0
        od = int(data[H_DISCROW])
        for i in range(NQ):
            wd += data[od + i] * x[NQ + i]
        es[o + S_MAX_DQD] = max(es[o + S_MAX_DQD], abs(x[NQ]))
        es[o + S_MAX_DISC] = max(es[o + S_MAX_DISC], abs(wd))
    es[o + S_INT_U2] += h * u2
    for i in range(NU):
        es[o + S_INT_U2_EACH + i] += h * u[i] * u[i]
    es[o + S_POS_WORK] += h * pos
    es[o + S_ABS_WORK] += h * absw
    if abs(ahead) > band and es[E_LIFTED] != 0.0:
        es[o + S_MIN_CLEAR] = min(es[o + S_MIN_CLEAR], height)
    if sat:
        es[o + S_SAT_TIME] += h
    es[E_SAT] = sat
    for i in range(NX):
        es[E_XPREV + i] = x[i]
    for i in range(NU):
        es[E_UPREV + i] = u[i]
    for i in range(NY):
        es[E_YPREV + i] = y[i]
    if record:
        _write_row(
            rec,
            k,
            t,
            x,
            u,
            F,
            st,
            sat,
            y,
            height,
            ahead,
            data[ost + ST_STEPS],
            feet,
            es[E_FILTERED],
            data,
        )
        k += 1
    es[E_ROWS] = k
    es[E_FIRST] = 0.0
    # ---- validity checks
    if code != 0:
        return event, code
    hip_h = (feet[0] + P[I_HIP, 0]) * tn[2] + (feet[1] + P[I_HIP, 1]) * tn[3]
    if hip_h < data[oc + C_HIP_MIN]:
        return event, FAIL_HIP_LOW
    # q_N's rate is the stance leg's after the impact: not judged in the middle
    # of the soft impact (mujoco_engine's docstring, Failures), for less than P_IMPACT_TIME
    impacting = es[E_IMPACT] != 0.0 and t - data[ost + ST_T_START] < ep[P_IMPACT_TIME]
    if x[NX - 1] < data[oc + C_MIN_DQN] and not impacting:
        return event, FAIL_BACKWARDS
    if t - data[ost + ST_T_START] > data[oc + C_MAX_STEP_TIME]:
        return event, FAIL_NO_IMPACT
    if data[oc + C_CHECK_LIMITS] != 0.0:
        lim = exceeds_limits(u, x[NQ:NX], data, int(data[H_LIMITS]), HAS_DISC)
        if lim == 1:
            return event, FAIL_TORQUE_LIMIT
        if lim == 2:
            return event, FAIL_DISC_SPEED_LIMIT
    if abs(feet[0] * tn[0] + feet[1] * tn[1] - es[E_LAND]) > ep[P_SLIP]:
        return event, FAIL_SLIP
    if F[st, 2] == 0.0:
        if es[E_OFF_SINCE] < 0.0:
            es[E_OFF_SINCE] = t
        elif t - es[E_OFF_SINCE] > ep[P_LIFTOFF_TIME]:
            return event, FAIL_LIFTOFF
    else:
        es[E_OFF_SINCE] = -1.0
    return event, 0
