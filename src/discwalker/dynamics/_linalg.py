"""Small dense linear algebra for compiled hot loops.

numba's ``np.linalg.solve`` allocates and calls LAPACK, which costs more than
the whole right-hand side of a 3-link walker.  These kernels solve the tiny
systems (n <= 8) of the dynamics, the controller and the impact map in place,
by Gaussian elimination with partial pivoting.  They are checked against
``numpy.linalg.solve`` in ``tests/test_linalg.py``.  (The flow's mass-matrix
solve is generated per robot, written out for its size:
``solve_mass`` in :mod:`discwalker.dynamics.codegen`.)
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def solve_inplace(A, b):
    """Solve ``A x = b`` in place: ``b`` becomes ``x`` and ``A`` is destroyed.

    ``b`` may be 1-D (one right-hand side) or 2-D (columns).  Returns the
    smallest absolute pivot relative to the largest entry of ``A`` (0 when
    singular), so callers can report an ill-conditioned system instead of
    producing garbage.
    """
    n = A.shape[0]
    scale = 0.0
    for i in range(n):
        for j in range(n):
            v = abs(A[i, j])
            if v > scale:
                scale = v
    if scale == 0.0:
        return 0.0
    min_pivot = np.inf
    two_d = b.ndim == 2
    for k in range(n):
        piv = k
        best = abs(A[k, k])
        for i in range(k + 1, n):
            v = abs(A[i, k])
            if v > best:
                best = v
                piv = i
        if best < min_pivot:
            min_pivot = best
        if best == 0.0:
            return 0.0
        if piv != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[piv, j]
                A[piv, j] = tmp
            if two_d:
                for j in range(b.shape[1]):
                    tmp = b[k, j]
                    b[k, j] = b[piv, j]
                    b[piv, j] = tmp
            else:
                tmp = b[k]
                b[k] = b[piv]
                b[piv] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                if two_d:
                    for j in range(b.shape[1]):
                        b[i, j] -= f * b[k, j]
                else:
                    b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        inv = 1.0 / A[k, k]
        if two_d:
            for j in range(b.shape[1]):
                s = b[k, j]
                for i in range(k + 1, n):
                    s -= A[k, i] * b[i, j]
                b[k, j] = s * inv
        else:
            s = b[k]
            for i in range(k + 1, n):
                s -= A[k, i] * b[i]
            b[k] = s * inv
    return min_pivot / scale
