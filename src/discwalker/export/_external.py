"""The sampled controller's body when the controller is external: a C
function called through its address (the exported library on the host, or
the robot end of its UDP link: ``c/host/dw_host.c``), in place of the closed
loop's own law.  The MuJoCo kernel calls :func:`sampled_control`; the rigid
engine's time event is :func:`sample`.

The real source of a generated module, like ``closedloop/_sample.py``: for
each robot structure :func:`discwalker.export.inloop.load_external` replaces
its structure block by the structure's constants and explicit imports from
the generated closed-loop module (:func:`discwalker.dynamics.codegen.specialize`).
State ``x = (q, dq)``, ``q = (q_d, q_r..., q_N)``.
"""

from numba import carray, cfunc, njit

from discwalker.control._estimator import KIND_EKF
from discwalker.export._pointers import call_sample
from discwalker.sim import signatures as sig
from discwalker.sim._pointers import address

# isort: split
# <structure>: replaced, for each robot structure, by its constants and the
# generated closed-loop module's memo_clear, and the sampled module's
# sense_and_estimate and rigid_truth (the sensor suite)
from discwalker.closedloop._reference import *  # noqa: F403

# </structure>

NX = 2 * NQ
NU = NQ - 1
NY = 2 * NR + 2
NE = NX + 2  # the EKF's state (q, dq, b, y)

# ---- the external block: the last XB_LEN slots of the data vector
XB_FN = 0  # the function's address
XB_HOST = 1  # its first argument (the harness's state)
XB_CODE = 2  # its last return code
# what it reads: the joints' angles and the IMU's pitch (joint order), or with a
# sensor suite its readings: the encoders (NU), gyro, accelerometer (2), tilt
XB_ANGLES = 3
XB_TAU = XB_ANGLES + NU + 4  # the motors' torques it returns (joint order)
XB_Y = XB_TAU + NU  # the law's outputs it returns
XB_XHAT = XB_Y + NY  # with the EKF: its estimate (NE, its labels) ...
XB_EST_LABEL = XB_XHAT + NE  # ... and its labels
# with the EKF, against the loop's own (Python) EKF on the same readings and
# torques: the largest difference of each of the estimates' NE entries over
# the samples whose labels agree, their count, and the samples whose labels differ
XB_DIFF = XB_EST_LABEL + 1
XB_DIFF_N = XB_DIFF + NE
XB_LABEL_DIFF = XB_DIFF_N + 1
XB_LEN = XB_LABEL_DIFF + 1


@njit(cache=True, nogil=True, error_model="numpy")
def read_suite(t, x, data, e):
    """With a sensor suite: the loop's sensors read (seeded) and its own
    estimator run on them (``sense_and_estimate``: the Python estimate the
    external one is compared with), the readings into the external block.
    Returns (the plant's label, the contact bits: the switches, or without
    them the plant's touchdown signal on both bits)."""
    o = int(data[H_SAMPLED])
    pending = data[o + SM_PENDING] != 0.0
    label = sense_and_estimate(t, x, data)
    osn = int(data[H_SENSORS])
    for i in range(NU):
        data[e + XB_ANGLES + i] = data[osn + SN_ENC + i]
    data[e + XB_ANGLES + NU] = data[osn + SN_GYRO]
    data[e + XB_ANGLES + NU + 1] = data[osn + SN_ACC]
    data[e + XB_ANGLES + NU + 2] = data[osn + SN_ACC + 1]
    data[e + XB_ANGLES + NU + 3] = data[osn + SN_TILT]
    if data[osn + SN_CONTACT_ON] != 0.0:
        contact = int(data[osn + SN_CONTACT]) + 2 * int(data[osn + SN_CONTACT + 1])
    else:
        contact = 3 if pending else 0
    return label, contact


@njit(cache=True, nogil=True, error_model="numpy")
def compare_estimates(data, e):
    """The external EKF's estimate against the loop's own (same labels)."""
    oe = int(data[H_ESTIMATOR])
    if int(data[oe + EK_KIND]) != KIND_EKF:
        return
    if int(data[e + XB_EST_LABEL]) != int(data[oe + EK_LABEL_HAT]):
        data[e + XB_LABEL_DIFF] += 1.0
        return
    for i in range(NE):
        d = abs(data[e + XB_XHAT + i] - data[oe + EK_XHAT + i])
        if d > data[e + XB_DIFF + i]:
            data[e + XB_DIFF + i] = d
    data[e + XB_DIFF_N] += 1.0


@njit(cache=True, nogil=True, error_model="numpy")
def sampled_control(t, x, data):
    """At a sample: the robot's joints from the state (leg A's labels: the
    state itself while leg A stands, ``Delta_q x`` while leg B does, the
    stance leg counted by the steps), the stance foot's contact switch, the
    external controller, its torques back to the labels (``u = A^T tau``,
    ``A = Delta_q[:n-1, :n-1]``, its own inverse) and held.  With a sensor
    suite (:func:`read_suite`) the controller reads its readings instead.
    Returns the next sample time."""
    o = int(data[H_SAMPLED])
    e = int(data[H_SIZE]) - XB_LEN
    orl = int(data[H_RELABEL])
    sensors = data[H_SENSORS] >= 0.0
    if sensors:
        label, contact = read_suite(t, x, data, e)
    else:
        label = int(data[int(data[H_STATE]) + ST_STEPS]) % 2
        contact = 1 << label
        for i in range(NQ):
            a = x[i]
            if label == 1:
                a = 0.0
                for j in range(NQ):
                    a += data[orl + i * NQ + j] * x[j]
            data[e + XB_ANGLES + i] = a
    code = call_sample(
        int(data[e + XB_FN]),
        int(data[e + XB_HOST]),
        t,
        address(data, e + XB_ANGLES),
        contact,
        address(data, e + XB_TAU),
        address(data, e + XB_Y),
    )
    if sensors:
        compare_estimates(data, e)
    w = int(data[H_SCRATCH])
    for i in range(NU):
        u = data[e + XB_TAU + i]
        if label == 1:
            u = 0.0
            for j in range(NU):
                u += data[orl + j * NQ + i] * data[e + XB_TAU + j]
        data[w + W_U + i] = u
        data[o + SM_U_HOLD + i] = u
        data[o + SM_QUEUE + i] = u
    for i in range(NY):
        data[w + W_Y + i] = data[e + XB_Y + i]
    data[e + XB_CODE] = float(code)
    data[o + SM_CODE] = float(code)
    data[o + SM_SAT] = 0.0
    data[o + SM_PENDING] = 0.0
    memo_clear(data)
    count = data[o + SM_COUNT]
    data[o + SM_COUNT] = count + 1.0
    return data[o + SM_T0] + (count + 1.0) * data[o + SM_PERIOD]


@cfunc(sig.SAMPLE, cache=True, nogil=True, error_model="numpy")
def sample(t, x_, data_):
    """The rigid engine's time event: :func:`sampled_control` on the arrays."""
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    if data[H_SENSORS] >= 0.0:
        rigid_truth(t, x, data)
    return sampled_control(t, x, data)
