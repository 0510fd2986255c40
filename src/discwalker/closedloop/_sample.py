"""The sampled controller's time event (the core's SAMPLE cfunc, signature
:data:`discwalker.sim.signatures.SAMPLE`) on a walker's closed loop, kept
apart from it (``_glue.py``) so that a run without sampling never compiles it.

The real source of a generated module, like ``_glue.py``: for each robot
structure :func:`discwalker.closedloop.loop.load_sampled` replaces its
structure block by the structure's constants and explicit imports from the
generated closed-loop module (:func:`discwalker.dynamics.codegen.specialize`).
State ``x = (q, dq)``, ``q = (q_d, q_r..., q_N)``.
"""

import math

from numba import carray, cfunc, njit

from discwalker.control._sensors import estimate_velocity, measure_angles, seed_noise
from discwalker.sim import signatures as sig
from discwalker.sim._pointers import address, call_estimate

# isort: split
# <structure>: replaced, for each robot structure, by its constants, the
# generated closed-loop module's control_law, memo_clear, memo_store, accel,
# com_force, patch_slope, step_index, and the shared-trigonometry kernels
from discwalker.closedloop._reference import *  # noqa: F403

# </structure>

NX = 2 * NQ
NU = NQ - 1


@njit(cache=True, nogil=True, error_model="numpy")
def sensor_clock(data):
    """The plant's label for the sensors (0: leg a stands, as at the first
    sample; it flips at each of the plant's touchdowns) into the sensor block;
    returns it."""
    o = int(data[H_SAMPLED])
    osn = int(data[H_SENSORS])
    steps = data[int(data[H_STATE]) + ST_STEPS]
    if data[o + SM_COUNT] == 0.0:
        data[osn + SN_STEPS0] = steps
    label = int(steps - data[osn + SN_STEPS0]) % 2
    data[osn + SN_LABEL] = float(label)
    return label


@njit(cache=True, nogil=True, error_model="numpy")
def rigid_truth(t, x, data):
    """What the sensors see in the rigid engine at ``(t, x)``: the hip's world
    velocity ``J_hip dq`` (the stance foot at rest) and the normal force of
    the stance foot (the plant's ground reaction under the held torques, the
    monitor's ``m (J_com ddq + dJ_com dq) + m g`` along the stance patch's
    normal), none on the swing foot; into the sensor block.  Without motors
    the kernels share their sines and cosines at ``x`` (``trig_values``,
    :mod:`discwalker.closedloop.trig`, in the estimator block's workspace,
    which its prediction overwrites): the same values as ``accel`` and
    ``com_force`` to the last bit."""
    label = sensor_clock(data)
    osn = int(data[H_SENSORS])
    w = int(data[H_SCRATCH])
    op = int(data[H_PLANT])
    pp = data[op : op + NP]
    oe = int(data[H_ESTIMATOR])
    tr = data[oe + EK_TRIG : oe + EK_TRIG + NTRIG]
    trig_values(x[0:NQ], tr)
    J = carray(address(data, w + W_J), (NPTS, 2, NQ))  # views without the reshape helper
    point_jacobians_t(x[0:NQ], tr, pp, J)
    vx = 0.0
    vz = 0.0
    for j in range(NQ):
        vx += J[PT_HIP, 0, j] * x[NQ + j]
        vz += J[PT_HIP, 1, j] * x[NQ + j]
    data[osn + SN_V_IMU] = vx
    data[osn + SN_V_IMU + 1] = vz
    if data[osn + SN_CONTACT_ON] == 0.0:
        return
    ddq = data[w + W_DDQ : w + W_DDQ + NQ]
    if data[H_MOTORS] >= 0.0:
        accel(t, x, data)  # the plant's accelerations under the held torques
        fx, fz = com_force(x[0:NQ], x[NQ:NX], ddq, pp, data)
    else:  # held_accel and com_force, with the shared sines and cosines
        osm = int(data[H_SAMPLED])
        D = carray(address(data, w + W_D), (NQ, NQ))
        H = data[w + W_H : w + W_H + NQ]
        mass_matrix_t(x[0:NQ], tr, pp, D)
        bias_t(x[0:NQ], x[NQ:NX], tr, pp, H)
        for i in range(NQ):
            ddq[i] = -H[i]
        for i in range(NU):
            ddq[i] += data[osm + SM_U_HOLD + i]
            data[w + W_U + i] = data[osm + SM_U_HOLD + i]
        for i in range(NQ):  # kept for the sample's memo (sample)
            for j in range(NQ):
                data[oe + EK_D_PLANT + i * NQ + j] = D[i, j]
            data[oe + EK_H_PLANT + i] = H[i]
        solve_mass(D, ddq)
        CK = carray(address(data, w + W_J), (2, NQ + 1))
        com_kinematics_t(x[0:NQ], x[NQ:NX], tr, pp, CK)
        mtot = total_mass(pp)
        ax = CK[0, NQ]
        az = CK[1, NQ]
        for j in range(NQ):
            ax += CK[0, j] * ddq[j]
            az += CK[1, j] * ddq[j]
        fx, fz = mtot * ax, mtot * (az + pp[P_GRAVITY])
    s = patch_slope(data, step_index(data) - 1)
    data[osn + SN_FN + label] = fx * math.sin(s) + fz * math.cos(s)
    data[osn + SN_FN + 1 - label] = 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def sense_and_estimate(t, x, data):
    """With a sensor suite: ``_sense.py``'s ``estimate`` at ``(t, x)``
    through its address (``data[H_ESTIMATE]``, written by
    ``ClosedLoop._pack``): read the sensors, run the estimator, its estimate
    into SM_XS; returns the plant's label.  The estimator is a module of its
    own, compiled only for a run with a sensor suite."""
    return call_estimate(int(data[H_ESTIMATE]), t, address(x, 0), address(data, 0))


@njit(cache=True, nogil=True, error_model="numpy")
def sampled_control(t, x, data):
    """The body of :func:`sample` on arrays (also called by the MuJoCo
    engine at each of its control samples)."""
    o = int(data[H_SAMPLED])
    xs = data[o + SM_XS : o + SM_XS + NX]
    qm = data[o + SM_QM : o + SM_QM + NQ]
    qp = data[o + SM_QM_PREV : o + SM_QM_PREV + NQ]
    dqh = data[o + SM_DQ_HAT : o + SM_DQ_HAT + NQ]
    count = data[o + SM_COUNT]
    pending = data[o + SM_PENDING] != 0.0
    if data[H_SENSORS] >= 0.0:  # a sensor suite and a state estimator
        label = sense_and_estimate(t, x, data)
        code, sat = control_law(t, xs[0:NQ], xs[NQ:NX], data)
        if int(data[int(data[H_ESTIMATOR]) + EK_LABEL_HAT]) != label:
            # the estimator has not seen the touchdown yet: its law's torques
            # go to the same physical motors, in the plant's labels
            w = int(data[H_SCRATCH])
            for i in range(NU):
                a = 0.0
                for j in range(NU):
                    a += data[o + SM_U_RELABEL + i * NU + j] * data[w + W_U + j]
                qm[i] = a
            for i in range(NU):
                data[w + W_U + i] = qm[i]
    elif data[o + SM_NOISY] != 0.0:
        if count == 0.0:
            seed_noise(data[o + SM_SEED])
        measure_angles(x[0:NQ], data, o, qm)
        if count == 0.0:  # the start state is known: the estimator starts on it
            for i in range(NQ):
                qp[i] = qm[i]
                dqh[i] = x[NQ + i]
        else:
            if pending:  # contact signal: relabel the estimator's memory
                orl = int(data[H_RELABEL])
                for i in range(NQ):
                    a = 0.0
                    v = 0.0
                    for j in range(NQ):
                        a += data[orl + i * NQ + j] * qp[j]
                        v += data[orl + i * NQ + j] * dqh[j]
                    xs[i] = a
                    xs[NQ + i] = v
                for i in range(NQ):
                    qp[i] = xs[i]
                    dqh[i] = xs[NQ + i]
            estimate_velocity(qm, qp, dqh, data[o + SM_ALPHA], data[o + SM_PERIOD])
        for i in range(NQ):
            xs[i] = qm[i]
            xs[NQ + i] = dqh[i]
        data[o + SM_PENDING] = 0.0
        code, sat = control_law(t, xs[0:NQ], xs[NQ:NX], data)
    else:  # the law sees the state itself
        data[o + SM_PENDING] = 0.0
        code, sat = control_law(t, x[0:NQ], x[NQ:NX], data)
    w = int(data[H_SCRATCH])
    nd = int(data[o + SM_DELAY_N])
    oq = o + SM_QUEUE
    if nd == 0:  # no delay line: the command is held at once
        for i in range(NU):
            data[oq + i] = data[w + W_U + i]
            data[o + SM_U_HOLD + i] = data[w + W_U + i]
    else:
        for k in range(nd + 1):
            for i in range(NU):
                if count == 0.0:
                    data[oq + k * NU + i] = data[w + W_U + i]
                elif k < nd:
                    data[oq + k * NU + i] = data[oq + (k + 1) * NU + i]
                else:
                    data[oq + k * NU + i] = data[w + W_U + i]
        for i in range(NU):
            data[o + SM_U_HOLD + i] = data[oq + i]
    data[o + SM_CODE] = float(code)
    data[o + SM_SAT] = float(sat)
    if (
        nd == 0
        and data[o + SM_NOISY] == 0.0
        and data[H_SENSORS] < 0.0
        and int(data[H_KIND]) != KIND_PASSIVE
        and data[H_SAME_MODEL] == 1.0
        and code == 0
        and sat == 0
        and data[H_MOTORS] < 0.0
    ):
        # the law saw the exact state, its model is the plant and its torque is
        # applied now unchanged: its accelerations are the plant's at (t, x)
        memo_store(t, x, data, code, sat)
    else:
        memo_clear(data)
    data[o + SM_COUNT] = count + 1.0
    return data[o + SM_T0] + (count + 1.0) * data[o + SM_PERIOD]


@cfunc(sig.SAMPLE, cache=True, nogil=True, error_model="numpy")
def sample(t, x_, data_):
    """The sampled controller at a sample instant (the core's time event):
    measure, estimate, run the law, push the command through the delay line,
    hold its output.  Returns the next sample time."""
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    sensors = data[H_SENSORS] >= 0.0
    if sensors:
        rigid_truth(t, x, data)
    t_next = sampled_control(t, x, data)
    if data[H_MOTORS] < 0.0 and not memo_hit(t, x, data):
        # the plant's accelerations at (t, x) under the torques now held, once:
        # what the core's next evaluation of the flow (here) and the monitor's
        # ``accel`` would each compute (held_accel's arithmetic, its W_U and
        # code); with contact switches rigid_truth has D and H at this x
        o = int(data[H_SAMPLED])
        w = int(data[H_SCRATCH])
        ddq = data[w + W_DDQ : w + W_DDQ + NQ]
        for i in range(NU):
            data[w + W_U + i] = data[o + SM_U_HOLD + i]
        if sensors and data[int(data[H_SENSORS]) + SN_CONTACT_ON] != 0.0:
            oe = int(data[H_ESTIMATOR])
            D = carray(address(data, oe + EK_D_PLANT), (NQ, NQ))
            for i in range(NQ):
                ddq[i] = -data[oe + EK_H_PLANT + i]
            for i in range(NU):
                ddq[i] += data[o + SM_U_HOLD + i]
            solve_mass(D, ddq)
        else:
            held_accel(x, data, ddq)
        memo_store(t, x, data, int(data[o + SM_CODE]), int(data[o + SM_SAT]))
    return t_next
