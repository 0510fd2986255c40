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
