"""Raw ``float64*`` pointers into arrays, for calling the hybrid system's
first-class functions (``numba.cfunc``) from the compiled loop.

A call ``fun(t, x.ctypes, dx.ctypes, data.ctypes)`` builds one
``ArrayCTypes`` object per argument (and ``K[s].ctypes`` a row view first):
about 10 ns each, with the reference counting of the array they keep alive.
A Cash-Karp step of the sampled loop makes 15 of them (measured: 227 ns of
bookkeeping around 5 trivial calls against 90 ns with raw pointers), which
is as much as the plant's own evaluations.  :func:`address` is the pointer
alone: ``address(a, k)`` is ``&a.flat[k]`` of a C-contiguous array, valid
while ``a`` is alive (the callers hold every array for the whole call).
numba has no public pointer arithmetic, hence this four-line intrinsic.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def address(typingctx, arr, offset):
    """``float64*`` to element ``offset`` of the C-contiguous float64 array ``arr``."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and arr.layout == "C"):
        return None
    if not isinstance(offset, types.Integer):
        return None
    sig = types.CPointer(types.float64)(arr, offset)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.gep(ary.data, [args[1]])

    return sig, codegen


def _indirect_call(context, builder, args, nptr):
    """``(*args[0])(args[1], args[2], ..., args[1 + nptr])``: an int64
    function of a double and ``nptr`` double pointers at an integer address."""
    dp = ir.DoubleType().as_pointer()
    fnty = ir.FunctionType(ir.IntType(64), [ir.DoubleType(), *[dp] * nptr])
    f = builder.inttoptr(args[0], fnty.as_pointer())
    return builder.call(f, list(args[1:]))


@intrinsic
def call_law(typingctx, fn, t, q, dq, data):
    """``(*fn)(t, q, dq, data)`` for ``fn`` the address (an integer) of a
    cfunc of signature :data:`discwalker.sim.signatures.LAW`; returns its
    int64.  The closed loop calls its control law this way
    (``closedloop/_glue.py``: ``control_law``), so that the law's code is
    compiled into one cfunc instead of into every function that calls it:
    numba links a callee's machine code into each caller it finalizes."""
    if not isinstance(fn, types.Integer):
        return None
    P = types.CPointer(types.float64)
    return types.int64(fn, types.float64, P, P, P), (
        lambda context, builder, signature, args: _indirect_call(context, builder, args, 3)
    )


@intrinsic
def call_estimate(typingctx, fn, t, x, data):
    """``(*fn)(t, x, data)`` for ``fn`` the address of a cfunc of signature
    :data:`discwalker.sim.signatures.ESTIMATE` (the sampled controller's
    sensors and estimator, ``closedloop/_sense.py``'s ``estimate``, called by
    ``_sample.py``'s ``sense_and_estimate``; the reason as for :func:`call_law`)."""
    if not isinstance(fn, types.Integer):
        return None
    P = types.CPointer(types.float64)
    return types.int64(fn, types.float64, P, P), (
        lambda context, builder, signature, args: _indirect_call(context, builder, args, 2)
    )
