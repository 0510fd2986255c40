"""Compiled evaluation of a packed gait (shape, speed and momentum references).

A gait is packed into a flat float64 block (see :func:`discwalker.gait.gait.Gait.pack`)
so the compiled closed loop can evaluate it without Python.  Layout, relative
to the block start ``o``:

====  ==============================================================
o+0   ``q_plus``;  o+1 ``q_minus`` (nominal step, ``q_plus < q_minus``)
o+2   ``n_r`` (number of shape coordinates); o+3 ``deg_h``; o+4 ``deg_V``
o+5   offset of the shape Bezier coefficients (``n_r`` rows of ``deg_h+1``)
o+6   offset of the speed Bezier coefficients (``deg_V + 1``)
o+7   offset of the momentum reference ``S`` (piecewise Chebyshev)
o+8   offset of the HZD disc reference ``h_d`` (piecewise Chebyshev) or -1
o+9   offset of the nominal ``q_N(tau)`` (piecewise Chebyshev) or -1
o+10  nominal period ``T``
o+11  continuation margin ``m`` (in units of ``s``)
====  ==============================================================

Extensions outside ``[q_plus, q_minus]`` (a perturbed robot leaves the
nominal interval): for ``s`` in ``[-m, 1 + m]`` the Bezier polynomials are
simply continued (analytic, so the return map stays smooth across the
nominal impact points and finite differences converge at second order);
beyond, the shape continues by its second-order Taylor polynomial at the
margin (C2), the speed by ``V(q) = V_e exp(V'_e / V_e (q - q_e))`` (C1 and
positive), the piecewise-Chebyshev functions by their own extension pieces
and then by a second-order Taylor polynomial (C2).

A piecewise-Chebyshev block is ``[npieces, then per piece: a, b, m,
f (m coefficients), f' (m), f'' (m)]``, with the derivative series already
scaled to the variable ``x`` on ``[a, b]``.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def _bernstein_diff_sum(data, off, deg, order, s):
    """``sum_k Delta^order c_k B_{k, deg-order}(s)`` (finite differences of the
    control points; ``order`` in 0, 1, 2)."""
    n = deg - order
    if n < 0:
        return 0.0
    one = 1.0 - s
    binom = 1.0
    acc = 0.0
    for k in range(n + 1):
        if order == 0:
            c = data[off + k]
        elif order == 1:
            c = data[off + k + 1] - data[off + k]
        else:
            c = data[off + k + 2] - 2.0 * data[off + k + 1] + data[off + k]
        acc += c * binom * s**k * one ** (n - k)
        binom = binom * (n - k) / (k + 1)
    return acc


@njit(cache=True, nogil=True, error_model="numpy")
def bezier(data, off, deg, s):
    """Bezier polynomial with control points ``data[off:off+deg+1]`` at ``s``:
    returns ``(B, dB/ds, d2B/ds2)``."""
    v = _bernstein_diff_sum(data, off, deg, 0, s)
    d1 = deg * _bernstein_diff_sum(data, off, deg, 1, s)
    d2 = deg * (deg - 1) * _bernstein_diff_sum(data, off, deg, 2, s)
    return v, d1, d2


@njit(cache=True, nogil=True, error_model="numpy")
def shape_eval(data, o, qN, h, dh, ddh):
    """``h_r_ref(q_N)`` and its first two q_N-derivatives into ``h, dh, ddh``."""
    qp = data[o]
    qm = data[o + 1]
    nr = int(data[o + 2])
    deg = int(data[o + 3])
    oc = o + int(data[o + 5])
    w = qm - qp
    mg = data[o + 11]
    s = (qN - qp) / w
    se = s
    if s < -mg:
        se = -mg
    elif s > 1.0 + mg:
        se = 1.0 + mg
    ds = (s - se) * w
    for i in range(nr):
        v, d1, d2 = bezier(data, oc + i * (deg + 1), deg, se)
        d1 /= w
        d2 /= w * w
        h[i] = v + d1 * ds + 0.5 * d2 * ds * ds
        dh[i] = d1 + d2 * ds
        ddh[i] = d2


@njit(cache=True, nogil=True, error_model="numpy")
def speed_at(data, o, qN):
    """``(V(q_N), V'(q_N))``: Bezier continued over the margin, then the
    positive exponential extension."""
    qp = data[o]
    qm = data[o + 1]
    deg = int(data[o + 4])
    oc = o + int(data[o + 6])
    mg = data[o + 11]
    w = qm - qp
    s = (qN - qp) / w
    if s < -mg or s > 1.0 + mg:
        se = -mg if s < -mg else 1.0 + mg
        v, d1, _ = bezier(data, oc, deg, se)
        d1 /= w
        r = d1 / v
        e = v * math.exp(r * (qN - (qp + se * w)))
        return e, r * e
    v, d1, _ = bezier(data, oc, deg, s)
    return v, d1 / w


@njit(cache=True, nogil=True, error_model="numpy")
def _clenshaw(data, off, m, u):
    b1 = 0.0
    b2 = 0.0
    for k in range(m - 1, 0, -1):
        b0 = data[off + k] + 2.0 * u * b1 - b2
        b2 = b1
        b1 = b0
    return data[off] + u * b1 - b2


@njit(cache=True, nogil=True, error_model="numpy")
def chebpw_eval(data, o, x):
    """Piecewise Chebyshev function at ``x``: returns ``(f, f', f'')``.

    Pieces are contiguous and sorted; outside them the function continues by
    the second-order Taylor polynomial of the nearest end.
    """
    npieces = int(data[o])
    # locate piece
    p = o + 1
    first = p
    last = p
    for _k in range(npieces):
        last = p
        a = data[p]
        b = data[p + 1]
        m = int(data[p + 2])
        if a <= x <= b:
            u = (2.0 * x - a - b) / (b - a)
            f = _clenshaw(data, p + 3, m, u)
            df = _clenshaw(data, p + 3 + m, m, u)
            ddf = _clenshaw(data, p + 3 + 2 * m, m, u)
            return f, df, ddf
        p += 3 + 3 * m
    # outside: Taylor from the nearest end
    a0 = data[first]
    if x < a0:
        m = int(data[first + 2])
        f = _clenshaw(data, first + 3, m, -1.0)
        df = _clenshaw(data, first + 3 + m, m, -1.0)
        ddf = _clenshaw(data, first + 3 + 2 * m, m, -1.0)
        d = x - a0
    else:
        bl = data[last + 1]
        m = int(data[last + 2])
        f = _clenshaw(data, last + 3, m, 1.0)
        df = _clenshaw(data, last + 3 + m, m, 1.0)
        ddf = _clenshaw(data, last + 3 + 2 * m, m, 1.0)
        d = x - bl
    return f + df * d + 0.5 * ddf * d * d, df + ddf * d, ddf


@njit(cache=True, nogil=True, error_model="numpy")
def momentum_ref(data, o, qN, offset):
    """``(S, S', S'')`` at ``q_N``; ``offset`` is added to ``S`` (the
    momentum offset that selects the disc's mean speed)."""
    f, df, ddf = chebpw_eval(data, o + int(data[o + 7]), qN)
    return f + offset, df, ddf
