"""Compiled evaluation of a packed gait (shape, speed and momentum references).

A gait is packed into a flat float64 block (see :func:`discwalker.gait.gait.Gait.pack`)
so the compiled closed loop can evaluate it without Python.  The block starts
with the header :data:`GAIT_HEADER` (offsets relative to the block start
``o``; the ``*_at`` slots hold offsets of sub-blocks, also relative to ``o``):

===============  ==============================================================
``q_plus``       start of the nominal step; ``q_minus`` its end (``q_plus < q_minus``)
``n_r``          number of shape coordinates; ``deg_h``, ``deg_V`` the Bezier degrees
``shape_at``     the shape Bezier coefficients (``n_r`` rows of ``deg_h+1``)
``speed_at``     the speed Bezier coefficients (``deg_V + 1``)
``momentum_at``  the momentum reference ``S`` (piecewise Chebyshev)
``disc_ref_at``  the HZD disc reference ``h_d`` (piecewise Chebyshev) or -1
``time_ref_at``  the nominal ``q_N(tau)`` (piecewise Chebyshev) or -1
``period``       nominal period ``T``
``margin``       continuation margin ``m`` (in units of ``s``)
===============  ==============================================================

then ``tangent_margin``: the analytic margin ``m_t <= m`` of the tracked
shape and speed (:attr:`discwalker.gait.gait.Gait.tangent_margin`),
``speed_settle``: the length ``l`` (units of ``s``) over which the
tracked speed levels off past it (:data:`discwalker.gait.gait.SPEED_SETTLE`),
and last ``speed_form``: 0 when the speed coefficients are those of ``V``,
1 when they are those of ``W = V^2`` (a stopping step,
:mod:`discwalker.gait.stopping`: ``V = sqrt(W)`` falls to 0 at ``q_minus``,
``V' = W' / (2 V)``; inside ``[q_plus - m_t w, q_minus]`` only, and 0
where ``W <= 0``); ``hold_rows``: a bit mask of the shape rows that level
off past the end instead of continuing along their tangent (the swing knee
under the landing rule ``"hold-knee"``, :attr:`discwalker.gait.gait.Gait.landing`;
0: every row along its tangent), over ``hold_settle`` (units of ``s``);
``landing_at``: -1, or the offset of a block of four numbers per shape row,
``(a, l)`` past the end and ``(a, l)`` before the start (the landing rule
``"hold-pose"``, :meth:`discwalker.gait.gait.Gait.landing_rows`): outside the
tangent margin, ``d`` from its edge, the row goes on as ``h = h_e + a d +
sign(d) (h'_e - a) L (1 - exp(-|d| / L))``, ``L = l w`` (C1; its slope
settles from ``h'_e`` to ``a``; ``l = 0``: along the tangent).

Extensions outside ``[q_plus, q_minus]`` (a perturbed robot leaves the
nominal interval; the landing rule of ``docs/gait-design.md``): for ``s`` in
``[-m_t, 1 + m_t]`` the Bezier polynomials are simply continued (analytic,
so the return map stays smooth across the nominal impact points and finite
differences converge at second order); beyond, the shape continues along its
tangent there (C1, ``h'' = 0``: the swing foot keeps descending at its
nominal landing rate, so a step down lands) and the speed levels off,
``V(q) = V_e + sign(q - q_e) V'_e L (1 - exp(-|q - q_e| / L))`` with
``L = min(l w, V_e / (2 |V'_e|))`` (C1, ``V >= V_e / 2``: the controller
no longer speeds up a walker that lands late); the piecewise-Chebyshev
functions continue by their own extension pieces and then by a second-order
Taylor polynomial (C2).  The design margin ``m`` only says where those
pieces were integrated along the analytic continuation.

A piecewise-Chebyshev block (:meth:`discwalker.gait.functions.PiecewiseCheb.pack`)
is its head :data:`CHEB_HEAD` (``n_pieces``), then per piece the head
:data:`PIECE_HEAD` (``a, b, m``) and three series of ``m`` coefficients
(``f, f', f''``), the derivative series already scaled to the variable ``x``
on ``[a, b]``.

The offsets are module constants taken from these layouts, in this file,
because numba freezes globals at compile time and its cache watches only the
file of the compiled function.
"""

from __future__ import annotations

import math

from numba import njit

from ..dynamics.codegen import Layout

#: header of a packed gait (:meth:`discwalker.gait.gait.Gait.pack`)
GAIT_HEADER = Layout(
    "gait header",
    [
        "q_plus",
        "q_minus",
        "n_r",
        "deg_h",
        "deg_V",
        "shape_at",
        "speed_at",
        "momentum_at",
        "disc_ref_at",
        "time_ref_at",
        "period",
        "margin",
        "tangent_margin",
        "speed_settle",
        "speed_form",
        "hold_rows",
        "hold_settle",
        "landing_at",
    ],
)
G_Q_PLUS = GAIT_HEADER["q_plus"]
G_Q_MINUS = GAIT_HEADER["q_minus"]
G_N_R = GAIT_HEADER["n_r"]
G_DEG_H = GAIT_HEADER["deg_h"]
G_DEG_V = GAIT_HEADER["deg_V"]
G_SHAPE_AT = GAIT_HEADER["shape_at"]
G_SPEED_AT = GAIT_HEADER["speed_at"]
G_MOMENTUM_AT = GAIT_HEADER["momentum_at"]
G_DISC_REF_AT = GAIT_HEADER["disc_ref_at"]
G_TIME_REF_AT = GAIT_HEADER["time_ref_at"]
G_MARGIN = GAIT_HEADER["margin"]
G_TANGENT_MARGIN = GAIT_HEADER["tangent_margin"]
G_SPEED_SETTLE = GAIT_HEADER["speed_settle"]
G_SPEED_FORM = GAIT_HEADER["speed_form"]
G_HOLD_ROWS = GAIT_HEADER["hold_rows"]
G_HOLD_SETTLE = GAIT_HEADER["hold_settle"]
G_LANDING_AT = GAIT_HEADER["landing_at"]

#: head of a piecewise-Chebyshev block; the first piece follows it
CHEB_HEAD = Layout("piecewise-Chebyshev head", ["n_pieces"])
#: head of one piece; its coefficient series (f, f', f'', m each) follow it
PIECE_HEAD = Layout("Chebyshev piece head", ["a", "b", "m"])
CH_N_PIECES = CHEB_HEAD["n_pieces"]
CH_FIRST_PIECE = len(CHEB_HEAD)
PC_A = PIECE_HEAD["a"]
PC_B = PIECE_HEAD["b"]
PC_M = PIECE_HEAD["m"]
PC_COEF = len(PIECE_HEAD)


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
    qp = data[o + G_Q_PLUS]
    qm = data[o + G_Q_MINUS]
    nr = int(data[o + G_N_R])
    deg = int(data[o + G_DEG_H])
    oc = o + int(data[o + G_SHAPE_AT])
    w = qm - qp
    mg = data[o + G_TANGENT_MARGIN]
    s = (qN - qp) / w
    se = s
    if s < -mg:
        se = -mg
    elif s > 1.0 + mg:
        se = 1.0 + mg
    ds = (s - se) * w
    hold = int(data[o + G_HOLD_ROWS])
    la = int(data[o + G_LANDING_AT])
    for i in range(nr):
        v, d1, d2 = bezier(data, oc + i * (deg + 1), deg, se)
        d1 /= w
        d2 /= w * w
        if ds == 0.0:
            h[i] = v
            dh[i] = d1
            ddh[i] = d2
        elif ds > 0.0 and (hold >> i) & 1:  # past the end, held (landing rule "hold-knee")
            L = data[o + G_HOLD_SETTLE] * w
            e = math.exp(-ds / L)
            h[i] = v + d1 * L * (1.0 - e)
            dh[i] = d1 * e
            ddh[i] = -d1 * e / L
        elif la >= 0 and data[o + la + 4 * i + (1 if ds > 0.0 else 3)] > 0.0:  # settling
            j = o + la + 4 * i + (0 if ds > 0.0 else 2)
            a = data[j]
            L = data[j + 1] * w
            sg = 1.0 if ds > 0.0 else -1.0
            e = math.exp(-sg * ds / L)
            h[i] = v + a * ds + sg * (d1 - a) * L * (1.0 - e)
            dh[i] = a + (d1 - a) * e
            ddh[i] = -sg * (d1 - a) * e / L
        else:  # the tangent extension (landing rule)
            h[i] = v + d1 * ds
            dh[i] = d1
            ddh[i] = 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def speed_at(data, o, qN):
    """``(V(q_N), V'(q_N))``: Bezier continued over the tangent margin, then
    the settling extension (C1; the landing rule): ``V`` levels off,
    ``V' = V'_e exp(-|q_N - q_e| / L)``."""
    qp = data[o + G_Q_PLUS]
    qm = data[o + G_Q_MINUS]
    deg = int(data[o + G_DEG_V])
    oc = o + int(data[o + G_SPEED_AT])
    mg = data[o + G_TANGENT_MARGIN]
    w = qm - qp
    s = (qN - qp) / w
    if data[o + G_SPEED_FORM] != 0.0:  # W = V^2 (a stopping step)
        if s >= 1.0:
            return 0.0, 0.0
        W, W1, _ = bezier(data, oc, deg, max(s, -mg))
        if W <= 0.0:
            return 0.0, 0.0
        v = math.sqrt(W)
        if s < -mg:  # before the start: V held at its value there
            return v, 0.0
        return v, 0.5 * W1 / (w * v)
    if s < -mg or s > 1.0 + mg:
        se = -mg if s < -mg else 1.0 + mg
        v, d1, _ = bezier(data, oc, deg, se)
        d1 /= w
        L = data[o + G_SPEED_SETTLE] * w
        if abs(d1) * L > 0.5 * v:  # keeps V >= V_e / 2 > 0
            L = 0.5 * v / abs(d1)
        d = qN - (qp + se * w)
        if L <= 0.0:
            return v, 0.0
        e = math.exp(-abs(d) / L)
        sg = 1.0 if d > 0.0 else -1.0
        return v + sg * d1 * L * (1.0 - e), d1 * e
    v, d1, _ = bezier(data, oc, deg, s)
    return v, d1 / w


@njit(cache=True, nogil=True, error_model="numpy")
def _clenshaw3(data, off, m, u):
    """Clenshaw sums of the three series ``data[off : off + m]``, ``[off + m :
    off + 2 m]``, ``[off + 2 m : off + 3 m]`` at ``u``, interleaved in one loop
    (three independent recurrences: the same operations in the same order as
    three separate loops, so the same bits, about twice as fast)."""
    b1 = 0.0
    b2 = 0.0
    e1 = 0.0
    e2 = 0.0
    g1 = 0.0
    g2 = 0.0
    u2 = 2.0 * u
    for k in range(m - 1, 0, -1):
        b0 = data[off + k] + u2 * b1 - b2
        b2 = b1
        b1 = b0
        e0 = data[off + m + k] + u2 * e1 - e2
        e2 = e1
        e1 = e0
        g0 = data[off + 2 * m + k] + u2 * g1 - g2
        g2 = g1
        g1 = g0
    return (
        data[off] + u * b1 - b2,
        data[off + m] + u * e1 - e2,
        data[off + 2 * m] + u * g1 - g2,
    )


@njit(cache=True, nogil=True, error_model="numpy")
def chebpw_eval(data, o, x):
    """Piecewise Chebyshev function (block at ``o``) at ``x``: returns ``(f, f', f'')``.

    Pieces are contiguous and sorted; outside them the function continues by
    the second-order Taylor polynomial of the nearest end.
    """
    npieces = int(data[o + CH_N_PIECES])
    # locate piece
    p = o + CH_FIRST_PIECE
    first = p
    last = p
    for _k in range(npieces):
        last = p
        a = data[p + PC_A]
        b = data[p + PC_B]
        m = int(data[p + PC_M])
        c = p + PC_COEF
        if a <= x <= b:
            u = (2.0 * x - a - b) / (b - a)
            return _clenshaw3(data, c, m, u)
        p = c + 3 * m
    # outside: Taylor from the nearest end
    a0 = data[first + PC_A]
    if x < a0:
        m = int(data[first + PC_M])
        c = first + PC_COEF
        f, df, ddf = _clenshaw3(data, c, m, -1.0)
        d = x - a0
    else:
        bl = data[last + PC_B]
        m = int(data[last + PC_M])
        c = last + PC_COEF
        f, df, ddf = _clenshaw3(data, c, m, 1.0)
        d = x - bl
    return f + df * d + 0.5 * ddf * d * d, df + ddf * d, ddf


@njit(cache=True, nogil=True, error_model="numpy")
def momentum_ref(data, o, qN, offset):
    """``(S, S', S'')`` at ``q_N``; ``offset`` is added to ``S`` (the
    momentum offset that selects the disc's mean speed)."""
    f, df, ddf = chebpw_eval(data, o + int(data[o + G_MOMENTUM_AT]), qN)
    return f + offset, df, ddf


@njit(cache=True, nogil=True, error_model="numpy")
def disc_ref(data, o, qN):
    """``(h_d, h_d', h_d'')`` at ``q_N``: the HZD disc reference (needs one)."""
    return chebpw_eval(data, o + int(data[o + G_DISC_REF_AT]), qN)


@njit(cache=True, nogil=True, error_model="numpy")
def time_ref(data, o, tau):
    """``(q_N, dq_N, ddq_N)`` of the nominal step at ``tau`` after its start
    (needs a time reference)."""
    return chebpw_eval(data, o + int(data[o + G_TIME_REF_AT]), tau)
