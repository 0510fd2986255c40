"""The sampled controller's sensors and state estimator (the ESTIMATE cfunc,
signature :data:`discwalker.sim.signatures.ESTIMATE`), kept apart from the
sampled controller (``_sample.py``) so that a sampled run without a sensor
suite (every MuJoCo walk samples its controller) never compiles the
estimators of ``_estimator.py``.

The real source of a generated module, like ``_glue.py``: for each robot
structure :func:`discwalker.closedloop.loop.load_sensing` replaces its
structure block by the structure's constants and explicit imports from the
generated sampled-controller and estimator modules
(:func:`discwalker.dynamics.codegen.specialize`).  State ``x = (q, dq)``,
``q = (q_d, q_r..., q_N)``.
"""

from numba import carray, cfunc

from discwalker.control._sensors import seed_noise, sense
from discwalker.sim import signatures as sig
from discwalker.sim._pointers import address

# isort: split
# <structure>: replaced, for each robot structure, by its constants, the
# generated sampled-controller module's sensor_clock and the estimators'
# estimator_start and estimator_update
from discwalker.closedloop._reference import *  # noqa: F403

# </structure>

NX = 2 * NQ
NU = NQ - 1


@cfunc(sig.ESTIMATE, cache=True, nogil=True, error_model="numpy")
def estimate(t, x_, data_):
    """With a sensor suite (discwalker.closedloop.sensing): read the sensors
    (the engine has written the true hip velocity and foot forces), run the
    estimator, put its estimate into SM_XS (in the estimator's labels) and
    its error against the true state ``x`` (in the plant's labels) into the
    estimator block.  The estimator starts on the known start state.
    Returns the plant's label.  A cfunc called through its address
    (``_sample.py``'s ``sense_and_estimate``), for the reason ``_glue.py``'s
    ``law`` is: the estimator is compiled once, not into each function that
    calls it; and only for a run with a sensor suite."""
    data = carray(data_, (int(data_[H_SIZE]),))
    x = carray(x_, (NX,))
    o = int(data[H_SAMPLED])
    osn = int(data[H_SENSORS])
    oe = int(data[H_ESTIMATOR])
    s = data[osn : osn + SN_LEN]
    e = data[oe : oe + EK_LEN]
    first = data[o + SM_COUNT] == 0.0
    if first:
        seed_noise(s[SN_SEED])
    label = sensor_clock(data)
    orl = int(data[H_RELABEL])
    R = carray(address(data, orl), (NQ, NQ))  # views without the reshape helper
    U = carray(address(data, o + SM_U_RELABEL), (NU, NU))
    sense(s, x, R, first)
    if first:
        estimator_start(e, x)
    else:
        lab = int(e[EK_LABEL_HAT])
        ua = data[o + SM_QM : o + SM_QM + NU]  # the held torques in the estimator's labels
        for i in range(NU):
            if lab == label:
                ua[i] = data[o + SM_U_HOLD + i]
            else:
                a = 0.0
                for j in range(NU):
                    a += U[i, j] * data[o + SM_U_HOLD + j]
                ua[i] = a
        arm = data[o + SM_QM_PREV : o + SM_QM_PREV + NU]
        omo = int(data[H_MOTORS])
        for i in range(NU):
            arm[i] = data[omo + MO_ARMATURE + i] if omo >= 0 else 0.0
        om = int(data[H_MODEL])
        pending = data[o + SM_PENDING] != 0.0
        estimator_update(e, s, data[om : om + NP], ua, R, U, arm, pending)
    xs = data[o + SM_XS : o + SM_XS + NX]
    lab = int(e[EK_LABEL_HAT])
    for i in range(NX):
        xs[i] = e[EK_XHAT + i]
    for i in range(NQ):
        a = xs[i]
        v = xs[NQ + i]
        if lab != label:
            a = 0.0
            v = 0.0
            for j in range(NQ):
                a += R[i, j] * xs[j]
                v += R[i, j] * xs[NQ + j]
        e[EK_ERR + i] = a - x[i]
        e[EK_ERR + NQ + i] = v - x[NQ + i]
    e[EK_FRESH] = 1.0
    data[o + SM_PENDING] = 0.0
    return label
