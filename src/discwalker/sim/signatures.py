"""numba signatures of the five functions that make a hybrid system.

See :mod:`discwalker.sim._hybrid` for their meaning.  A system's functions
are ``numba.cfunc`` objects with exactly these signatures; every pointer
points to float64 arrays (``data[0]`` holds the length of ``data``).
"""

from numba import types

_P = types.CPointer(types.float64)

FLOW = types.void(types.float64, _P, _P, _P)
GUARD = types.float64(types.float64, _P, _P)
ARMED = GUARD
RESET = types.int64(types.float64, _P, _P, _P, _P)
MONITOR = types.int64(types.float64, _P, _P, _P, _P, types.int64)
SAMPLE = GUARD  # float64(t, x*, data*) -> the next sample time
SWITCH = GUARD  # float64(t, x*, data*): its sign changes where the flow is not smooth
#: not one of the five: the closed loop's control law (``closedloop/_glue.py``'s
#: ``law``), int64(t, q*, dq*, data*) -> 2 * code + saturated, called through
#: its address (:func:`discwalker.sim._pointers.call_law`)
LAW = types.int64(types.float64, _P, _P, _P)
#: not one of the five: the sampled controller's sensors and estimator
#: (``closedloop/_sense.py``'s ``estimate``), int64(t, x*, data*) -> the
#: plant's label, called through its address (``call_estimate``)
ESTIMATE = types.int64(types.float64, _P, _P)
