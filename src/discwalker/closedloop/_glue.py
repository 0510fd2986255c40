"""The closed-loop hybrid system of a walker: flow, guard, armed, reset and
monitor as numba cfuncs (signatures: :mod:`discwalker.sim.signatures`).

This is the real source of a generated module: for each robot structure,
:func:`discwalker.closedloop.loop.load_loop` copies it with its structure
block (below) replaced by the structure's constants and explicit imports of
its generated kernels (:func:`discwalker.dynamics.codegen.specialize`), and
numba compiles and caches that copy.  It is not imported itself; for readers
and linters, the block names a reference structure
(:mod:`discwalker.closedloop._reference`).  The sampled controller's time event
is in ``_sample.py`` (compiled only when a run samples the controller).

State ``x = (q, dq)``, ``q = (q_d, q_r..., q_N)`` in the paper's order (the
generated copy's header names the structure's coordinates).  Every offset into
a packed vector is a named constant: the loop's layouts
(:mod:`discwalker.closedloop.layout`, ``H_*``, ``W_*``, ...), the parameters
``P_*`` and points ``PT_*`` of the generated kernels, the controller block
``K_*`` of :mod:`discwalker.control._kernels`.

Length: about 750 lines: the whole hybrid system (flow, guard, armed, reset,
monitor) and the control law with its constrained realization (the motors'
envelope, the friction cone: :func:`within_envelope`) compile as one numba
module per robot structure.
"""

import math

from numba import carray, cfunc, njit

from discwalker.control._estimator import estimation_stats
from discwalker.control._kernels import (
    K_REG_GAIN,
    K_REG_ON,
    K_REG_TARGET,
    exceeds_limits,
    law_map,
    saturate,
)
from discwalker.control._qp import QP_OK, solve_qp
from discwalker.gait._kernels import G_Q_MINUS, G_Q_PLUS, G_TANGENT_MARGIN, speed_at
from discwalker.impact._kernel import plastic_impact
from discwalker.sim import signatures as sig
from discwalker.sim._pointers import address, call_law

# isort: split
# <structure>: replaced, for each robot structure, by its constants (NQ, NR,
# RS, HAS_DISC, NP, NPTS and the layouts' offsets), its generated kernels and
# dispatch_law, the registered controllers' laws by kind code
# (discwalker.control.registry.laws_source)
from discwalker.closedloop._reference import *  # noqa: F403

# </structure>

NX = 2 * NQ
NU = NQ - 1


@njit(cache=True, nogil=True, error_model="numpy")
def block(data, o, rows, cols):
    """``data[o : o + rows * cols]`` as a C-ordered ``rows x cols`` view: what
    ``.reshape((rows, cols))`` gives, without numba's out-of-line reshape
    helper (about 20 ns a call, several calls per evaluation of the flow).
    A ``carray`` on the block's address, so numba types it C-contiguous: an
    ``as_strided`` view is typed of any layout, and the generated kernels
    that fill it (``out[:] = 0.0``, element stores) ran twice as slowly on
    it (``com_force``: 75 against 38 ns).  The view does not keep ``data``
    alive: every caller holds ``data`` for the whole call."""
    return carray(address(data, o), (rows, cols))


@njit(cache=True, nogil=True, error_model="numpy")
def add_armature(D, data):
    """The motors' reflected rotor inertias on the actuated diagonal of D."""
    omo = int(data[H_MOTORS])
    if omo >= 0:
        for i in range(NU):
            D[i, i] += data[omo + MO_ARMATURE + i]


@njit(cache=True, nogil=True, error_model="numpy")
def motor_clip(u, dq, data):
    """Clip u to the motors' envelopes at the joint speeds dq: the torque-speed
    line -stall (1 + w / w0) <= u <= stall (1 - w / w0) and the drive's
    current limit |u| <= stall.  Returns 1 if clipped."""
    omo = int(data[H_MOTORS])
    clipped = 0
    for i in range(NU):
        stall = data[omo + MO_STALL + i]
        r = dq[i] / data[omo + MO_NO_LOAD + i]
        hi = min(stall * (1.0 - r), stall)
        lo = max(-stall * (1.0 + r), -stall)
        if u[i] > hi:
            u[i] = hi
            clipped = 1
        elif u[i] < lo:
            u[i] = lo
            clipped = 1
    return clipped


@njit(cache=True, nogil=True, error_model="numpy")
def com_force(q, dq, ddq, pm, data):
    """Total force on the robot ``m (J_com ddq + dJ_com dq) + m g`` [N] in
    world axes (x, z) for the model ``pm``; the centre of mass's Jacobian
    goes to scratch W_J."""
    w = int(data[H_SCRATCH])
    CK = block(data, w + W_J, 2, NQ + 1)
    com_kinematics(q, dq, pm, CK)
    mtot = total_mass(pm)
    ax = CK[0, NQ]
    az = CK[1, NQ]
    for j in range(NQ):
        ax += CK[0, j] * ddq[j]
        az += CK[1, j] * ddq[j]
    return mtot * ax, mtot * (az + pm[P_GRAVITY])


@njit(cache=True, nogil=True, error_model="numpy")
def model_reaction(q, dq, ddq, pm, data):
    """Stance-foot ground reaction (tangential, normal) [N] that the model
    ``pm`` predicts for the accelerations ``ddq``: ``m (J_com ddq + dJ_com dq)
    + m g`` in the ground frame."""
    fx, fz = com_force(q, dq, ddq, pm, data)
    s = pm[P_SLOPE]
    cs = math.cos(s)
    sn = math.sin(s)
    return fx * cs - fz * sn, fx * sn + fz * cs


#: the bits of the limits (discwalker.control.envelope.LIMIT_BITS)
BIT_MOTOR = 1
BIT_TORQUE = 2
BIT_NORMAL = 4
BIT_FRICTION = 8
BIT_DISC = 16
BIT_ADVANCE = 32
BIT_RELAXED = 64
#: a row of the program counts as met within this [rad/s^2] (rows are scaled
#: to unit norm in the commanded accelerations); each is tightened by twice
#: it, so the realized torques stay strictly inside the motors' lines
QP_TOL = 1e-9


#: add_row's one signature: called with each limit's tag, a constant, numba
#: would otherwise compile one version per tag (Literal[int] arguments)
ADD_ROW = "int64(float64[:, ::1], float64[::1], float64[::1], int64, float64[::1], float64, int64)"


@njit(ADD_ROW, cache=True, nogil=True, error_model="numpy")
def add_row(A, b, bit, m, a, rhs, tag):
    """Append the row ``a . delta <= rhs`` scaled to unit norm (a row with no
    dependence on ``delta`` is left out: the law cannot change it)."""
    nrm = 0.0
    for k in range(NU):
        nrm += a[k] * a[k]
    nrm = math.sqrt(nrm)
    if nrm == 0.0:
        return m
    for k in range(NU):
        A[m, k] = a[k] / nrm
    b[m] = rhs / nrm - 2.0 * QP_TOL
    bit[m] = tag
    return m + 1


@njit(cache=True, nogil=True, error_model="numpy")
def keep_rows(A, b, bit, m, tags):
    """Keep only the rows whose bit is in ``tags`` (in order); returns their count."""
    k = 0
    for i in range(m):
        if int(bit[i]) & tags:
            for j in range(NU):
                A[k, j] = A[i, j]
            b[k] = b[i]
            bit[k] = bit[i]
            k += 1
    return k


@njit(cache=True, nogil=True, error_model="numpy")
def within_envelope(q, dq, D, pm, data, oen, kind, ddq, u, hb):
    """The constrained law (discwalker.control.envelope): the law's ``ddq``,
    ``u`` on entry; on return those of ``v = v_law + delta``, the ``delta``
    closest to 0 (the shape first) that the motors' torque-speed lines at
    ``dq``, the torque limits, the disc-speed range and (during the start-up's
    steps) the friction cone and least normal force of the envelope block at
    ``oen`` allow.  Returns the bits of the limits that bound (0: nothing was
    changed, the law's numbers pass through bit for bit)."""
    w = int(data[H_SCRATCH])
    ost = int(data[H_STATE])
    friction = data[ost + ST_STEPS] < data[oen + EN_FRICTION_STEPS]
    mu = data[oen + EN_MU]
    fmin = data[oen + EN_MIN_NORMAL]
    wmax = data[oen + EN_DISC_MAX]
    rate = data[oen + EN_DISC_RATE]
    arate = data[oen + EN_ADVANCE_RATE]
    # ---- the law's own numbers first: nothing changes when they fit; their
    # least slack, each a fraction of its limit, to W_MARGIN (its sign is
    # what the switching function reads: the program's start and end)
    need = False
    margin = math.inf
    for i in range(NU):
        stall = data[oen + EN_STALL + i]
        if stall < math.inf:
            r = dq[i] / data[oen + EN_NO_LOAD + i]
            hi = min(stall * (1.0 - r), stall)
            lo = max(-stall * (1.0 + r), -stall)
            if u[i] > hi or u[i] < lo:
                need = True
            margin = min(margin, (hi - u[i]) / stall, (u[i] - lo) / stall)
        tq = data[oen + EN_TORQUE + i]
        if abs(u[i]) > tq:
            need = True
        if tq < math.inf:
            margin = min(margin, (tq - abs(u[i])) / tq)
    if HAS_DISC and wmax < math.inf:
        if ddq[0] > rate * (wmax - dq[0]) or ddq[0] < -rate * (wmax + dq[0]):
            need = True
        if rate > 0.0 and wmax > 0.0:
            scale = rate * wmax
            margin = min(
                margin,
                (rate * (wmax - dq[0]) - ddq[0]) / scale,
                (ddq[0] + rate * (wmax + dq[0])) / scale,
            )
    ft = 0.0
    fn = 0.0
    if friction:
        ft, fn = model_reaction(q, dq, ddq, pm, data)  # leaves J_com in scratch W_J
        if not (abs(ft) <= mu * fn and fn >= fmin):
            need = True
        weight = total_mass(pm) * abs(pm[P_GRAVITY])
        if weight > 0.0:
            margin = min(margin, (mu * fn - abs(ft)) / weight, (fn - fmin) / weight)
    data[w + W_MARGIN] = margin
    if not need:
        return 0
    # ---- the affine map v -> (ddq, u) and the program's rows in delta
    Lm = block(data, w + W_LMAP, NQ, NU)
    law_map(kind, q, D, data, int(data[H_GAIT]), RS, NR, hb, Lm)
    Um = block(data, w + W_UMAP, NU, NU)
    for i in range(NU):
        for k in range(NU):
            s = 0.0
            for j in range(NQ):
                s += D[i, j] * Lm[j, k]
            Um[i, k] = s
    A = block(data, w + W_QA, NCON, NU)
    bq = data[w + W_QB : w + W_QB + NCON]
    bit = data[w + W_QBIT : w + W_QBIT + NCON]
    row = data[w + W_QC : w + W_QC + NU]  # scratch for one row
    m = 0
    for i in range(NU):
        stall = data[oen + EN_STALL + i]
        if stall < math.inf:
            r = dq[i] / data[oen + EN_NO_LOAD + i]
            hi = min(stall * (1.0 - r), stall)
            lo = max(-stall * (1.0 + r), -stall)
            m = add_row(A, bq, bit, m, Um[i], hi - u[i], BIT_MOTOR)
            for k in range(NU):
                row[k] = -Um[i, k]
            m = add_row(A, bq, bit, m, row, u[i] - lo, BIT_MOTOR)
        tq = data[oen + EN_TORQUE + i]
        if tq < math.inf:
            m = add_row(A, bq, bit, m, Um[i], tq - u[i], BIT_TORQUE)
            for k in range(NU):
                row[k] = -Um[i, k]
            m = add_row(A, bq, bit, m, row, tq + u[i], BIT_TORQUE)
    if friction:
        CK = block(data, w + W_J, 2, NQ + 1)
        mt = total_mass(pm)
        cs = math.cos(pm[P_SLOPE])
        sn = math.sin(pm[P_SLOPE])
        gt = data[w + W_QX : w + W_QX + NU]  # scratch: d F_t / d delta
        gn = data[w + W_QP : w + W_QP + NU]  # and d F_n / d delta
        for k in range(NU):
            ax = 0.0
            az = 0.0
            for j in range(NQ):
                ax += CK[0, j] * Lm[j, k]
                az += CK[1, j] * Lm[j, k]
            gt[k] = mt * (ax * cs - az * sn)
            gn[k] = mt * (ax * sn + az * cs)
        for k in range(NU):
            row[k] = gt[k] - mu * gn[k]
        m = add_row(A, bq, bit, m, row, mu * fn - ft, BIT_FRICTION)
        for k in range(NU):
            row[k] = -gt[k] - mu * gn[k]
        m = add_row(A, bq, bit, m, row, mu * fn + ft, BIT_FRICTION)
        for k in range(NU):
            row[k] = -gn[k]
        m = add_row(A, bq, bit, m, row, fn - fmin, BIT_NORMAL)
    if HAS_DISC and wmax < math.inf:
        m = add_row(A, bq, bit, m, Lm[0], rate * (wmax - dq[0]) - ddq[0], BIT_DISC)
        for k in range(NU):
            row[k] = -Lm[0, k]
        m = add_row(A, bq, bit, m, row, ddq[0] + rate * (wmax + dq[0]), BIT_DISC)
    # q_N's advance is a row of the program, not a limit that calls for it: where
    # nothing else binds the law's own deceleration is left alone
    for k in range(NU):
        row[k] = -Lm[NQ - 1, k]
    m = add_row(A, bq, bit, m, row, ddq[NQ - 1] + arate * dq[NQ - 1], BIT_ADVANCE)
    # ---- the program: the shape first (weight 1), the rest (weight eps)
    x = data[w + W_QX : w + W_QX + NU]
    p = data[w + W_QP : w + W_QP + NU]
    c = data[w + W_QC : w + W_QC + NU]
    for k in range(NU):
        p[k] = 1.0 if k < NR else data[oen + EN_EPS]
        c[k] = 0.0
    act = data[w + W_QACT : w + W_QACT + NCON]
    lam = data[w + W_QLAM : w + W_QLAM + NCON]
    qw = data[w + W_QW : w + W_QW + NU * NU + 4 * NU + 2 * NCON]
    status, _ = solve_qp(p, c, A, bq, m, x, act, lam, qw, QP_TOL)
    relaxed = 0
    # where the rows exclude each other they give way in order: q_N's advance,
    # then the ground's cone and the disc's range, then the normal force
    keep = BIT_MOTOR | BIT_TORQUE | BIT_NORMAL | BIT_FRICTION | BIT_DISC
    for _ in range(3):
        if status == QP_OK:
            break
        relaxed = BIT_RELAXED
        m = keep_rows(A, bq, bit, m, keep)
        status, _ = solve_qp(p, c, A, bq, m, x, act, lam, qw, QP_TOL)
        keep = BIT_MOTOR | BIT_TORQUE | (BIT_NORMAL if keep & BIT_FRICTION else 0)
    if status != QP_OK:
        return BIT_RELAXED  # the law as it is; the plant's motors clip it
    # ---- the second stage: the rest alone, closest to the law's, the shape kept
    if NU > NR:
        lo = -math.inf
        hi = math.inf
        for i in range(m):
            a2 = A[i, NR]
            rest = bq[i]
            for k in range(NR):
                rest -= A[i, k] * x[k]
            if a2 > 1e-12:
                hi = min(hi, rest / a2)
            elif a2 < -1e-12:
                lo = max(lo, rest / a2)
        if lo <= hi:
            x[NR] = min(max(0.0, lo), hi)
    # ---- realize it
    for j in range(NQ):
        s = 0.0
        for k in range(NU):
            s += Lm[j, k] * x[k]
        ddq[j] += s
    for i in range(NU):
        s = 0.0
        for k in range(NU):
            s += Um[i, k] * x[k]
        u[i] += s
    bits = relaxed
    for i in range(m):
        s = -bq[i]
        for k in range(NU):
            s += A[i, k] * x[k]
        if s > -1e-6:
            bits |= int(bit[i])
    dvs = 0.0
    dvr = 0.0
    for k in range(NU):
        if k < NR:
            dvs = max(dvs, abs(x[k]))
        else:
            dvr = max(dvr, abs(x[k]))
    data[w + W_DV] = dvs
    data[w + W_DV + 1] = dvr
    return bits


@njit(cache=True, nogil=True, error_model="numpy")
def passive_inputs(data, w):
    """No controller: zero inputs and outputs in the scratch at ``w``."""
    for i in range(NU):
        data[w + W_U + i] = 0.0
    for i in range(2 * NR + 2):
        data[w + W_Y + i] = 0.0


@cfunc(sig.LAW, cache=True, nogil=True, error_model="numpy")
def law(t, q_, dq_, data_):
    """The controller at ``(t, q, dq)`` (what it sees): inputs into scratch
    W_U, its outputs into W_Y, the model's accelerations into W_DDQ.

    Returns ``2 * code + saturated``.  The controller sees the *model*
    parameters.  With an ``envelope`` block the law's commands are realized
    within its limits (:func:`within_envelope`); the bits of the limits that
    bound go to scratch W_LIMITED (0: the law's own numbers), the changes of
    the commanded accelerations to W_DV.

    A cfunc, called through its address (:func:`control_law`): numba links
    a callee's machine code into every function it finalizes, so the law
    (the registered laws, the constrained realization: most of this
    module's code) called directly from the flow, the monitor, the switch,
    :func:`accel` and the sampled and MuJoCo modules was optimized and
    compiled into each of them: about 2 s of CPU each, on a cold cache.
    """
    data = carray(data_, (int(data_[H_SIZE]),))
    q = carray(q_, (NQ,))
    dq = carray(dq_, (NQ,))
    w = int(data[H_SCRATCH])
    data[w + W_LIMITED] = 0.0
    data[w + W_DV] = 0.0
    data[w + W_DV + 1] = 0.0
    data[w + W_MARGIN] = math.inf
    kind = int(data[H_KIND])
    if kind == KIND_PASSIVE:
        passive_inputs(data, w)
        return 0
    D = block(data, w + W_D, NQ, NQ)
    H = data[w + W_H : w + W_H + NQ]
    G = data[w + W_G : w + W_G + NQ]
    hb = data[w + W_HB : w + W_HB + 3 * NR]
    ddq = data[w + W_DDQ : w + W_DDQ + NQ]
    u = data[w + W_U : w + W_U + NU]
    y = data[w + W_Y : w + W_Y + 2 * NR + 2]
    code = 0
    om = int(data[H_MODEL])
    pm = data[om : om + NP]
    mass_matrix(q, pm, D)
    add_armature(D, data)
    bias(q, dq, pm, H)
    gravity_vector(q, pm, G)
    og = int(data[H_GAIT])
    oc = int(data[H_CTRL])
    ost = int(data[H_STATE])
    # the registered controllers' laws by kind (control/registry.py)
    code = dispatch_law(kind, t, q, dq, D, H, G[NQ - 1], data, og, oc, ost, RS, ddq, u, y, hb)
    oen = int(data[H_ENVELOPE])
    if code == 0 and oen >= 0:
        data[w + W_LIMITED] = within_envelope(q, dq, D, pm, data, oen, kind, ddq, u, hb)
    sat = saturate(u, data, int(data[H_LIMITS]))
    return 2 * code + sat


@njit(cache=True, nogil=True, error_model="numpy")
def control_law(t, q, dq, data):
    """:func:`law` at ``(t, q, dq)`` through its address (``data[H_LAW]``,
    written by ``ClosedLoop._pack``); returns (code, saturated).  ``q``,
    ``dq`` C-contiguous."""
    r = call_law(int(data[H_LAW]), t, address(q, 0), address(dq, 0), address(data, 0))
    return r >> 1, r & 1


@njit(cache=True, nogil=True, error_model="numpy")
def accel(t, x, data):
    """Closed-loop accelerations into scratch W_DDQ and inputs into W_U.

    Returns (code, saturated).  The controller sees the *model* parameters,
    the accelerations come from the *plant*.  In sampled mode (a ``sampled``
    block) the inputs are the torques held since the last sample.
    """
    q = x[0:NQ]
    dq = x[NQ:NX]
    w = int(data[H_SCRATCH])
    D = block(data, w + W_D, NQ, NQ)
    H = data[w + W_H : w + W_H + NQ]
    ddq = data[w + W_DDQ : w + W_DDQ + NQ]
    u = data[w + W_U : w + W_U + NU]
    op = int(data[H_PLANT])
    pp = data[op : op + NP]
    osm = int(data[H_SAMPLED])
    motors = data[H_MOTORS] >= 0.0
    code = 0
    sat = 0
    if osm >= 0:
        for i in range(NU):
            u[i] = data[osm + SM_U_HOLD + i]
        code = int(data[osm + SM_CODE])
        sat = int(data[osm + SM_SAT])
        if not motors:
            held_accel(x, data, ddq)
            return code, sat
    elif int(data[H_KIND]) == KIND_PASSIVE:
        passive_inputs(data, w)
    else:
        code, sat = control_law(t, q, dq, data)
        if data[H_SAME_MODEL] == 1.0 and sat == 0 and code == 0 and not motors:
            return code, sat
    if motors and motor_clip(u, dq, data):
        sat = 1
    mass_matrix(q, pp, D)
    if motors:
        add_armature(D, data)
    bias(q, dq, pp, H)
    for i in range(NQ):
        ddq[i] = -H[i]
    for i in range(NU):
        ddq[i] += u[i]
    solve_mass(D, ddq)
    return code, sat


@njit(cache=True, nogil=True, error_model="numpy")
def memo_store(t, x, data, code, sat):
    """Key the scratch's W_DDQ, W_U, W_Y (and ``code``, ``sat``) to ``(t, x)``."""
    m = int(data[H_SCRATCH]) + W_MEMO
    data[m + MEMO_T] = t
    for i in range(NX):
        data[m + MEMO_X + i] = x[i]
    data[m + MEMO_CODE] = code
    data[m + MEMO_SAT] = sat


@njit(cache=True, nogil=True, error_model="numpy")
def memo_clear(data):
    """Forget the memo (the data it was computed from changed)."""
    data[int(data[H_SCRATCH]) + W_MEMO + MEMO_T] = math.nan


@njit(cache=True, nogil=True, error_model="numpy")
def accel_memo(t, x, data):
    """:func:`accel` with a one-entry memo keyed on ``(t, x)``: the hybrid core
    calls the monitor at the point of the flow's last evaluation (the step's
    last stage, or the re-evaluation after a reset or a sample), so the
    monitor reuses it.  Whatever changes the data the flow reads (reset,
    sample) calls :func:`memo_clear`; a fresh data vector starts cleared
    (``ClosedLoop._pack``)."""
    m = int(data[H_SCRATCH]) + W_MEMO
    if memo_hit(t, x, data):
        return int(data[m + MEMO_CODE]), int(data[m + MEMO_SAT])
    code, sat = accel(t, x, data)
    memo_store(t, x, data, code, sat)
    return code, sat


@njit(cache=True, nogil=True, error_model="numpy")
def memo_hit(t, x, data):
    """Whether the memo holds ``(t, x)``."""
    m = int(data[H_SCRATCH]) + W_MEMO
    if data[m + MEMO_T] != t:
        return False
    for i in range(NX):
        if data[m + MEMO_X + i] != x[i]:
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def held_accel(x, data, ddq):
    """The plant's accelerations under the torques a sampled controller
    holds, into ``ddq`` (:func:`accel`'s sampled branch without motors calls
    it), reading only the plant, the held torques and the scratch's W_D, W_H
    as workspace (no memo, no W_U, W_DDQ: the law's own outputs stay there).  It is the flow
    at the stages of a step between two samples, where the memo never hits:
    about 40 of its 105 ns are saved (``benchmarks/bench_sampled.py``)."""
    w = int(data[H_SCRATCH])
    D = block(data, w + W_D, NQ, NQ)
    H = data[w + W_H : w + W_H + NQ]
    op = int(data[H_PLANT])
    pp = data[op : op + NP]
    osm = int(data[H_SAMPLED])
    mass_matrix(x[0:NQ], pp, D)
    bias(x[0:NQ], x[NQ:NX], pp, H)
    for i in range(NQ):
        ddq[i] = -H[i]
    for i in range(NU):
        ddq[i] += data[osm + SM_U_HOLD + i]
    solve_mass(D, ddq)


@cfunc(sig.FLOW, cache=True, nogil=True, error_model="numpy")
def flow(t, x_, dx_, data_):
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    dx = carray(dx_, (NX,))
    if data[H_SAMPLED] >= 0.0 and data[H_MOTORS] < 0.0 and not memo_hit(t, x, data):
        held_accel(x, data, dx[NQ:NX])
        for i in range(NQ):
            dx[i] = x[NQ + i]
        return
    accel_memo(t, x, data)
    w = int(data[H_SCRATCH]) + W_DDQ
    for i in range(NQ):
        dx[i] = x[NQ + i]
        dx[NQ + i] = data[w + i]


@njit(cache=True, nogil=True, error_model="numpy")
def patch_slope(data, k):
    """Slope [rad] of the foothold patch that ends step ``k``: the plant's
    ground line plus the terrain's ``slope[k]`` (layout.terrain_layout, at
    ``TR_HEIGHT + count``; the ground line itself for ``k < 0`` or without
    terrain, the last patch's past the last foothold)."""
    s = data[int(data[H_PLANT]) + P_SLOPE]
    opf = int(data[H_PROFILE])
    if opf >= 0:  # a profile: the segment under the stance foot (k - 1: the stance patch)
        _, sl = profile_at(data, opf, data[opf + PF_STANCE_X])
        return s + math.atan(sl)
    o = int(data[H_TERRAIN])
    if o < 0 or k < 0:
        return s
    n = int(data[o + TR_COUNT])
    if n == 0:
        return s
    return s + data[o + TR_HEIGHT + n + min(k, n - 1)]


#: a probe this far ahead of the landing point [m] finds a riser the foot
#: struck, and a rise above the foot by more than RISER_TOL [m] is one
RISER_PROBE = 1e-3
RISER_TOL = 1e-4
#: the swing foot this far below the profile [m] outside the midstance band scuffs
SCUFF_TOL = 1e-6


@njit(cache=True, nogil=True, error_model="numpy")
def profile_at(data, op, x):
    """``(height, slope)`` of the terrain profile (block at ``op``,
    layout.profile_layout) at ``x`` [m]: the last segment starting at or
    before ``x`` (binary search)."""
    n = int(data[op + PF_COUNT])
    ox = op + PF_X0
    lo = 0
    hi = n - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if data[ox + mid] <= x:
            lo = mid
        else:
            hi = mid - 1
    sl = data[ox + 2 * n + lo]
    if lo == 0:
        return data[ox + n], sl
    return data[ox + n + lo] + sl * (x - data[ox + lo]), sl


@njit(cache=True, nogil=True, error_model="numpy")
def profile_gap(x, data, op):
    """``(gap, X, Z)``: the swing foot's height above the terrain profile
    [m], and its position ``(X, Z)`` on the profile's axes (along the robot's
    ground line from the first stance foot, along its normal)."""
    h, a = swing_foot(x, data, data[int(data[H_PLANT]) + P_SLOPE])
    X = data[op + PF_STANCE_X] + a
    Z = data[op + PF_STANCE_Z] + h
    z, _ = profile_at(data, op, X)
    return Z - z, X, Z


@njit(cache=True, nogil=True, error_model="numpy")
def step_index(data):
    return int(data[int(data[H_STATE]) + ST_STEPS])


@njit(cache=True, nogil=True, error_model="numpy")
def swing_foot(x, data, s):
    """(height above the ground line of slope ``s`` through the stance foot,
    distance ahead along it) of the swing foot."""
    return swing_foot_cs(x, data, math.cos(s), math.sin(s))


@njit(cache=True, nogil=True, error_model="numpy")
def swing_foot_cs(x, data, cs, sn):
    """:func:`swing_foot` given ``cos s`` and ``sin s``; the swing foot's
    and the hip's positions go to scratch W_PTS (rows 0 and 1)."""
    w = int(data[H_SCRATCH])
    P = block(data, w + W_PTS, 2, 2)
    op = int(data[H_PLANT])
    foot_and_hip(x[0:NQ], data[op : op + NP], P)
    px = P[0, 0]
    pz = P[0, 1]
    return px * sn + pz * cs, px * cs - pz * sn


@njit(cache=True, nogil=True, error_model="numpy")
def foothold(data):
    """Height [m] of the foothold that ends the current step above the stance
    foot's ground line (terrain block, layout.terrain_layout; 0 without one or
    past its last foothold)."""
    o = int(data[H_TERRAIN])
    if o < 0:
        return 0.0
    k = step_index(data)
    if k >= int(data[o + TR_COUNT]):
        return 0.0
    return data[o + TR_HEIGHT + k]


@cfunc(sig.GUARD, cache=True, nogil=True, error_model="numpy")
def guard(t, x_, data_):
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    opf = int(data[H_PROFILE])
    if opf >= 0:
        g, _, _ = profile_gap(x, data, opf)
        return g
    h, _ = swing_foot(x, data, patch_slope(data, step_index(data)))
    return h - foothold(data)


@cfunc(sig.ARMED, cache=True, nogil=True, error_model="numpy")
def armed(t, x_, data_):
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    s = patch_slope(data, step_index(data) - 1)
    if data[H_PROFILE] >= 0.0:
        s = data[int(data[H_PLANT]) + P_SLOPE]  # ahead along the ground line, as the guard
    _, a = swing_foot(x, data, s)
    return a - data[int(data[H_CHECKS]) + C_MIN_AHEAD]


@cfunc(sig.SWITCH, cache=True, nogil=True, error_model="numpy")
def switch(t, x_, data_):
    """Where the flow jumps (:mod:`discwalker.sim._hybrid`).  The shape
    reference ``h_r_ref`` of the paper's and the HZD law, evaluated at the
    measured ``q_N``, leaves its Bezier at ``s = -margin`` and ``s = 1 +
    margin`` (``s = (q_N - q_N^+) / (q_N^- - q_N^+)``, the tangent margin of
    :func:`discwalker.gait._kernels.shape_eval`) for the tangent extension,
    whose second derivative is 0: the commanded accelerations jump there.
    ``(s + margin) (1 + margin - s)``: positive between the two, negative
    outside.  Times, with an envelope block (continuous control), the law's
    least slack in its limits (scratch W_MARGIN, :func:`within_envelope`):
    where the program starts or ends, the commands jump (its q_N-advance row
    binds at once, or stops binding).  The law there is the memo's: the
    integrator asks at the point of a step's last stage.  Other laws: 1 (no
    surface)."""
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    kind = int(data[H_KIND])
    og = int(data[H_GAIT])
    if og < 0 or (kind != KIND_PAPER and kind != KIND_HZD):
        return 1.0
    qp = data[og + G_Q_PLUS]
    mg = data[og + G_TANGENT_MARGIN]
    s = (x[NQ - 1] - qp) / (data[og + G_Q_MINUS] - qp)
    sw = (s + mg) * (1.0 + mg - s)
    if data[H_ENVELOPE] >= 0.0 and data[H_SAMPLED] < 0.0:
        accel_memo(t, x, data)
        m = data[int(data[H_SCRATCH]) + W_MARGIN]
        if m < math.inf:
            sw *= m
    return sw


@njit(cache=True, nogil=True, error_model="numpy")
def disc_angle(q, data):
    o = int(data[H_DISC_ROW])
    s = 0.0
    for i in range(NQ):
        s += data[o + i] * q[i]
    return s


@njit(cache=True, nogil=True, error_model="numpy")
def hold_through_impact(data):
    """At a touchdown in sampled mode: the actuators hold their commands
    through the impact (same physical torques, new labels: the held and the
    queued commands are mapped by ``SM_U_RELABEL``), and the controller
    relabels at its next sample (``SM_PENDING``).  Also used by the MuJoCo
    engine at its label switch."""
    osm = int(data[H_SAMPLED])
    w = int(data[H_SCRATCH])
    data[osm + SM_PENDING] = 1.0
    nq_ = int(data[osm + SM_DELAY_N]) + 1
    for k in range(nq_ + 1):
        o = osm + SM_U_HOLD if k == nq_ else osm + SM_QUEUE + k * NU
        ut = data[w + W_U : w + W_U + NU]  # scratch for the transform
        for i in range(NU):
            a = 0.0
            for j in range(NU):
                a += data[osm + SM_U_RELABEL + i * NU + j] * data[o + j]
            ut[i] = a
        for i in range(NU):
            data[o + i] = ut[i]


@njit(cache=True, nogil=True, error_model="numpy")
def schedule_switch(t, data):
    """At an impact of a walk with a schedule (layout.schedule_layout; after
    the step count moved to the next step): choose the member the next step
    walks and point the loop's gait and gains blocks at it.  The target is
    the last set-point whose key (a step index, or a time [s]) the next step
    or ``t`` has reached; the member moves towards it by at most ``max_jump``
    once ``dwell`` steps were walked on it; a stop target (-1) walks down to
    the slowest member, ``stop_dwell`` steps there, then the stopping step.
    The momentum offset and the step clock carry over (the offset is relative
    to each member's own ``S``).  Returns the member of the step that just
    ended (-1 without a schedule)."""
    o = int(data[H_SCHEDULE])
    if o < 0:
        return -1
    ns = int(data[o + SC_N_SLOTS])
    npt = int(data[o + SC_N_POINTS])
    ga = o + SC_GAIT_AT
    ca = ga + ns
    ka = ca + ns
    ta = ka + npt
    cur = int(data[o + SC_CURRENT])
    stop = ns - 1
    data[o + SC_SINCE] += 1.0
    if cur == stop:
        return cur
    key = t if data[o + SC_BY_TIME] != 0.0 else data[int(data[H_STATE]) + ST_STEPS]
    target = cur
    for i in range(npt):
        if data[ka + i] <= key:
            target = int(data[ta + i])
    jump = int(data[o + SC_MAX_JUMP])
    since = data[o + SC_SINCE]
    new = cur
    if target < 0:  # stop: down to the slowest member, then the stopping step
        if cur == 0:
            if data[ga + stop] >= 0.0 and since >= data[o + SC_STOP_DWELL]:
                new = stop
        elif since >= data[o + SC_DWELL]:
            new = max(0, cur - jump)
    elif target != cur and since >= data[o + SC_DWELL]:
        d = target - cur
        if d > jump:
            d = jump
        elif d < -jump:
            d = -jump
        new = cur + d
    if new != cur:
        data[o + SC_CURRENT] = new
        data[o + SC_SINCE] = 0.0
        data[H_GAIT] = data[ga + new]
        data[H_CTRL] = data[ca + new]
    return cur


#: the links' speeds at rest: at most this many times the rest speed
REST_SLACK = 2.0


@njit(cache=True, nogil=True, error_model="numpy")
def at_rest(q, dq, data):
    """Whether the stopping step is over: the schedule's current member is
    its stopping step, that step's speed reference at ``q_N`` is below the
    rest speed (discwalker.gait.stopping), and the links are at rest too
    (every joint speed but the disc's at most REST_SLACK times the rest
    speed: a reference at rest that the robot did not follow is no stop)."""
    o = int(data[H_SCHEDULE])
    if o < 0 or int(data[o + SC_CURRENT]) != int(data[o + SC_N_SLOTS]) - 1:
        return False
    rest = data[o + SC_REST_SPEED]
    v, _ = speed_at(data, int(data[H_GAIT]), q[NQ - 1])
    if v > rest:
        return False
    for i in range(1 if HAS_DISC else 0, NQ):
        if abs(dq[i]) > REST_SLACK * rest:
            return False
    return True


@cfunc(sig.RESET, cache=True, nogil=True, error_model="numpy")
def reset(t, xm_, xp_, data_, info_):
    data = carray(data_, (int(data_[H_SIZE]),))
    xm = carray(xm_, (NX,))
    xp = carray(xp_, (NX,))
    info = carray(info_, (I_LEN,))
    memo_clear(data)
    q = xm[0:NQ]
    dq = xm[NQ:NX]
    w = int(data[H_SCRATCH])
    D = data[w + W_D : w + W_D + NQ * NQ].reshape((NQ, NQ))
    J = data[w + W_J : w + W_J + 2 * NPTS * NQ].reshape((NPTS, 2, NQ))
    K = data[w + W_K : w + W_K + (NQ + 4) * (NQ + 4)].reshape((NQ + 4, NQ + 4))
    r = data[w + W_R : w + W_R + NQ + 4]
    dqp = data[w + W_DQP : w + W_DQP + NQ]
    base_vel = data[w + W_BASE_VEL : w + W_BASE_VEL + 2]
    impulse = data[w + W_IMPULSE : w + W_IMPULSE + 2]
    op = int(data[H_PLANT])
    pp = data[op : op + NP]
    oc = int(data[H_CHECKS])
    ost = int(data[H_STATE])
    mass_matrix(q, pp, D)
    add_armature(D, data)
    point_jacobians(q, pp, J)
    mtot = total_mass(pp)
    piv = plastic_impact(D, mtot, J[PT_COM], J[PT_SWING_FOOT], dq, dqp, base_vel, impulse, K, r)
    # the impulse's cone in the struck patch's frame, the trailing foot's
    # lift-off along the normal of the patch it leaves
    k = step_index(data)
    s = patch_slope(data, k)
    s0 = patch_slope(data, k - 1)
    opf = int(data[H_PROFILE])
    riser = False
    land_dh = 0.0
    if opf >= 0:  # the landing point on the profile: its segment's frame, a riser struck?
        _, Xl, Zl = profile_gap(xm, data, opf)
        _, sl = profile_at(data, opf, Xl)
        s = pp[P_SLOPE] + math.atan(sl)
        z_probe, _ = profile_at(data, opf, Xl + RISER_PROBE)
        riser = z_probe - Zl > RISER_TOL
        land_dh = Zl - data[opf + PF_STANCE_Z]
        data[opf + PF_STANCE_X] = Xl
        data[opf + PF_STANCE_Z] = Zl
    cs = math.cos(s)
    sn = math.sin(s)
    ft = impulse[0] * cs - impulse[1] * sn
    fn = impulse[0] * sn + impulse[1] * cs
    vtrail = base_vel[0] * math.sin(s0) + base_vel[1] * math.cos(s0)
    orl = int(data[H_RELABEL])
    for i in range(NQ):
        a = 0.0
        v = 0.0
        for j in range(NQ):
            a += data[orl + i * NQ + j] * q[j]
            v += data[orl + i * NQ + j] * dqp[j]
        xp[i] = a
        xp[NQ + i] = v
    _, ahead = swing_foot(xm, data, s0)
    dh = foothold(data) if opf < 0 else land_dh
    duration = t - data[ost + ST_T_START]
    mean_disc = 0.0
    if HAS_DISC and duration > 0.0:
        mean_disc = (disc_angle(q, data) - data[ost + ST_DISC_START]) / duration
    # disc-speed regulation: shift the momentum offset (paper, conclusions)
    octl = int(data[H_CTRL])
    if int(data[H_KIND]) == KIND_PAPER and data[octl + K_REG_ON] != 0.0 and HAS_DISC:
        om = int(data[H_MODEL])
        data[ost + ST_SIGMA_OFFSET] -= (
            data[octl + K_REG_GAIN]
            * data[om + P_DISC_INERTIA]
            * (mean_disc - data[octl + K_REG_TARGET])
        )
    if int(data[H_SAMPLED]) >= 0:
        hold_through_impact(data)
    data[ost + ST_T_START] = t
    data[ost + ST_DISC_START] = disc_angle(xp[0:NQ], data)
    data[ost + ST_STEPS] += 1.0
    data[ost + ST_LAST_MEAN_DISC] = mean_disc
    member = schedule_switch(t, data)
    info[I_MEMBER] = member
    info[I_FT] = ft
    info[I_FN] = fn
    info[I_V_TRAIL] = vtrail
    info[I_MU_IMPACT] = abs(ft) / fn if fn > 0.0 else math.inf
    info[I_STEP_LENGTH] = ahead
    info[I_MEAN_DISC] = mean_disc
    info[I_SIGMA_OFFSET] = data[ost + ST_SIGMA_OFFSET]
    info[I_DURATION] = duration
    info[I_PIVOT] = piv
    info[I_TERRAIN] = dh
    info[I_TERRAIN_SLOPE] = s - pp[P_SLOPE]
    if piv < 1e-14:
        return FAIL_IMPACT_SINGULAR
    if riser:
        return FAIL_RISER
    if fn <= 0.0:
        return FAIL_IMPULSE_INWARD
    if data[oc + C_CHECK_FRICTION] != 0.0 and abs(ft) > data[oc + C_FRICTION] * fn:
        return FAIL_IMPACT_SLIP
    if vtrail < -data[oc + C_LIFTOFF_TOL]:
        return FAIL_NO_LIFTOFF
    osc = int(data[H_SCHEDULE])
    if osc >= 0 and member == int(data[osc + SC_N_SLOTS]) - 1:
        return STOP_LANDED  # the stopping step landed before its rest speed
    return 0


@cfunc(sig.MONITOR, cache=True, nogil=True, error_model="numpy")
def monitor(t, x_, data_, out_, stats_, first):
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    code, sat = accel_memo(t, x, data)
    q = x[0:NQ]
    dq = x[NQ:NX]
    w = int(data[H_SCRATCH])
    ddq = data[w + W_DDQ : w + W_DDQ + NQ]
    u = data[w + W_U : w + W_U + NU]
    y = data[w + W_Y : w + W_Y + 2 * NR + 2]
    op = int(data[H_PLANT])
    pp = data[op : op + NP]
    oc = int(data[H_CHECKS])
    ost = int(data[H_STATE])
    fx, fz = com_force(q, dq, ddq, pp, data)
    s = patch_slope(data, step_index(data) - 1)  # the stance foot's patch
    cs = math.cos(s)
    sn = math.sin(s)
    ft = fx * cs - fz * sn
    fn = fx * sn + fz * cs
    height, ahead = swing_foot_cs(x, data, cs, sn)
    P = block(data, w + W_PTS, 2, 2)
    hip_h = P[1, 0] * sn + P[1, 1] * cs
    # ---- outputs ----
    out = carray(out_, (O_LEN,))
    for i in range(NU):
        out[O_U + i] = u[i]
    out[O_FT] = ft
    out[O_FN] = fn
    out[O_SAT] = sat
    out[O_HEIGHT] = height
    out[O_AHEAD] = ahead
    for i in range(2 * NR + 2):
        out[O_Y + i] = y[i]
    out[O_LIMITED] = data[w + W_LIMITED]
    out[O_DV_SHAPE] = data[w + W_DV]
    out[O_DV_REST] = data[w + W_DV + 1]
    # ---- per-step statistics ----
    st = carray(stats_, (S_LEN,))
    oe = int(data[H_ESTIMATOR])  # a state estimator's error at the last sample
    for i in range(NX):
        out[O_EST + i] = data[oe + EK_ERR + i] if oe >= 0 else math.nan
    fresh = oe >= 0 and data[oe + EK_FRESH] != 0.0
    estimation_stats(out[O_EST : O_EST + NX], fresh, st, S_EST_SQ, S_EST_MAX, S_EST_N, first)
    if oe >= 0:
        data[oe + EK_FRESH] = 0.0
    mu = abs(ft) / fn if fn > 0.0 else math.inf
    u2 = 0.0
    pos = 0.0
    absw = 0.0
    for i in range(NU):
        u2 += u[i] * u[i]
        pw = u[i] * dq[i]
        if pw > 0.0:
            pos += pw
        absw += abs(pw)
    wd = 0.0
    o = int(data[H_DISC_ROW])
    for i in range(NQ):
        wd += data[o + i] * dq[i]
    dqd = abs(dq[0]) if HAS_DISC else 0.0
    band = data[oc + C_SCUFF_BAND]
    clr = height if abs(ahead) > band else math.inf
    if first:
        for i in range(NU):
            st[S_MAX_U + i] = abs(u[i])
        st[S_MAX_MU] = mu
        st[S_MIN_FN] = fn
        st[S_MAX_DQ_D] = dqd
        st[S_MAX_DISC_SPEED] = abs(wd)
        st[S_INT_U2] = 0.0
        st[S_INT_POS_WORK] = 0.0
        st[S_MIN_CLEARANCE] = math.inf
        st[S_SAT_TIME] = 0.0
        st[S_INT_ABS_WORK] = 0.0
        st[S_LIMITED_TIME] = 0.0
        for i in range(NU):
            st[S_INT_U2_EACH + i] = 0.0
    else:
        dt = t - st[S_T_PREV]
        for i in range(NU):
            st[S_MAX_U + i] = max(st[S_MAX_U + i], abs(u[i]))
        st[S_MAX_MU] = max(st[S_MAX_MU], mu)
        st[S_MIN_FN] = min(st[S_MIN_FN], fn)
        st[S_MAX_DQ_D] = max(st[S_MAX_DQ_D], dqd)
        st[S_MAX_DISC_SPEED] = max(st[S_MAX_DISC_SPEED], abs(wd))
        st[S_INT_U2] += 0.5 * dt * (u2 + st[S_U2_PREV])
        st[S_INT_POS_WORK] += 0.5 * dt * (pos + st[S_POS_PREV])
        st[S_INT_ABS_WORK] += 0.5 * dt * (absw + st[S_ABS_PREV])
        if sat:
            st[S_SAT_TIME] += dt
        if data[w + W_LIMITED] != 0.0:
            st[S_LIMITED_TIME] += dt
        for i in range(NU):
            st[S_INT_U2_EACH + i] += 0.5 * dt * (u[i] * u[i] + st[S_U2_EACH_PREV + i])
    st[S_T_PREV] = t
    st[S_U2_PREV] = u2
    st[S_POS_PREV] = pos
    st[S_ABS_PREV] = absw
    for i in range(NU):
        st[S_U2_EACH_PREV + i] = u[i] * u[i]
    if clr < st[S_MIN_CLEARANCE]:
        st[S_MIN_CLEARANCE] = clr
    # ---- validity checks ----
    out[O_CODE] = 0.0
    if code != 0:
        return code
    if data[oc + C_CHECK_NORMAL] != 0.0 and fn <= 0.0:
        return FAIL_STANCE_LIFTOFF
    if data[oc + C_CHECK_FRICTION] != 0.0 and abs(ft) > data[oc + C_FRICTION] * fn:
        return FAIL_STANCE_SLIP
    if hip_h < data[oc + C_HIP_MIN]:
        return FAIL_HIP_LOW
    if dq[NQ - 1] < data[oc + C_MIN_DQ_N]:
        return FAIL_BACKWARDS
    if t - data[ost + ST_T_START] > data[oc + C_MAX_STEP_TIME]:
        return FAIL_NO_IMPACT
    if data[oc + C_CHECK_LIMITS] != 0.0:
        lim = exceeds_limits(u, dq, data, int(data[H_LIMITS]), HAS_DISC)
        if lim == 1:
            return FAIL_TORQUE_LIMIT
        if lim == 2:
            return FAIL_DISC_SPEED_LIMIT
    opf = int(data[H_PROFILE])
    if opf >= 0 and abs(ahead) > band:
        g, _, _ = profile_gap(x, data, opf)
        if g < -SCUFF_TOL:
            return FAIL_SCUFF
    if at_rest(q, dq, data):
        return STOP_AT_REST
    return 0
