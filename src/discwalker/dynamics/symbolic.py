"""Symbolic (sympy) derivation of a walker's swing-phase dynamics.

sympy is imported here and in :mod:`.codegen` (to print the generated code),
nowhere else.  From the *structure* of a robot (torso or not, disc on the hip
or on the torso) it builds, with every physical parameter kept as a symbol:

* the positions of the named points (feet, hip, disc, centres of mass) of the
  chain pinned at the stance foot, x forward and z up;
* the absolute angle of every body as a linear map of ``q``;
* the Lagrangian quantities: ``D(q)`` from ``T = 1/2 sum(m |v|^2 + I w^2)``,
  ``C(q, dq)`` from the Christoffel symbols of ``D`` (so ``dD/dt - 2C`` is
  skew-symmetric), ``G(q) = dV/dq`` with ``V = g sum(m z)``;
* the derivatives that the impact map, the controller and the closed-form
  linearization need (``dG/dq``, ``dD/dq_k``, point Jacobians, their
  derivatives).

Conventions (fixed; see ``docs/robot-format.md``): every body angle is a
rotation about +y, measured from the world vertical, so a leg at angle
``theta`` points from its foot to the hip along ``(sin theta, cos theta)``.
``q = (q_d, q_r, q_t, q_N)`` (absent entries dropped) with
``theta_stance = q_N``, ``theta_swing = q_N - q_r``,
``theta_torso = q_N - q_t`` and the disc at ``theta_mount + q_d``.

With knees (``q = (q_d, q_r, q_t, q_ks, q_kw, q_N)``) ``q_N`` is the stance
shank's angle, ``theta_stance_thigh = q_N - q_ks``, ``theta_swing_thigh =
theta_stance_thigh - q_r``, ``theta_swing_shank = theta_swing_thigh + q_kw``
and the torso and a hip disc are measured from the stance thigh: every
relative coordinate is one joint of the chain, so ``B = [I; 0]`` still holds.
The named points ``stance_leg_com``/``swing_leg_com`` are then the centres of
mass of the whole legs; a straight-legged walker has no knees and its
``stance_knee``/``swing_knee`` points are the constant (0, 0) (never drawn).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from ..description.params import PARAM_NAMES
from .structure import POINT_NAMES, Structure


@dataclass
class SymbolicModel:
    """Every expression the code generator needs, in terms of ``q``, ``dq``, ``p``."""

    structure: Structure
    q: list  # sympy symbols, coordinate order
    dq: list
    p: dict  # name -> symbol
    points: dict  # name -> 2x1 Matrix (x, z)
    angles: sp.Matrix  # absolute angle of each body (rows: structure.bodies)
    angle_map: sp.Matrix  # constant matrix A with angles = A q
    D: sp.Matrix
    C: sp.Matrix
    G: sp.Matrix
    kinetic: sp.Expr
    potential: sp.Expr


def _vec(terms) -> sp.Matrix:
    """``sum s c u(theta)`` over the ``(c, theta, s)`` terms, ``u = (sin, cos)``,
    ``s = +-1``: added in order, a negative term subtracted (the expression
    trees, so the generated code, are those of the plain vector sums)."""
    v = sp.zeros(2, 1)
    for c, th, s in terms:
        w = c * sp.Matrix([sp.sin(th), sp.cos(th)])
        v = v + w if s > 0 else v - w
    return v


def _up(c, th):
    return [(c, th, 1)]


def _down(c, th):
    return [(c, th, -1)]


def _mass_matrix_of_terms(bodies, q) -> sp.Matrix:
    """``D = sum m J^T J + I a^T a`` in closed form, with no simplification.

    Every centre of mass is a sum of rotating terms ``r = sum_k c_k u(th_k)``
    with ``th_k`` linear in ``q`` (``a_k = d th_k / dq`` constant), so
    ``J^T J = sum_kl c_k c_l cos(th_k - th_l) a_k^T a_l``: the form trigsimp
    reaches, built directly (sympy's trigsimp on the expanded products of a
    five-link chain took 150 s of the 230 s of RABBIT's first use; on
    ``rabbit_disc`` the generated module is the same text either way).
    """
    n = len(q)
    D = sp.zeros(n, n)
    for mass, terms, inertia, th in bodies:
        rows = [(s * c, t, [sp.diff(t, qi) for qi in q]) for c, t, s in terms]
        for ck, tk, ak in rows:
            for cl, tl, al in rows:
                w = mass * ck * cl * sp.cos(tk - tl)
                for i in range(n):
                    if ak[i] != 0:
                        for j in range(n):
                            if al[j] != 0:
                                D[i, j] += w * ak[i] * al[j]
        a = [sp.diff(th, qi) for qi in q]
        for i in range(n):
            for j in range(n):
                D[i, j] += inertia * a[i] * a[j]
    return D.applyfunc(sp.expand)


@functools.cache
def derive(structure: Structure) -> SymbolicModel:
    """Derive the swing-phase dynamics of ``structure`` symbolically.

    Once per structure and process (2 to 6 s of sympy each time: an export
    needs it twice, the C code and the total mass, and a study exports one
    controller after another): the returned model is shared, so its
    matrices are read, never modified in place.

    Positions are built as sums of rotating terms ``c u(theta)`` (see
    :func:`_vec`).  A kneed walker's ``D`` comes from them in closed form
    (:func:`_mass_matrix_of_terms`); a straight-legged walker's from the
    point Jacobians simplified by trigsimp (a few seconds), as it always has,
    so its generated code stays the same text.
    """
    names = structure.coordinates
    q = [sp.Symbol(n, real=True) for n in names]
    dq = [sp.Symbol("d" + n, real=True) for n in names]
    Q = dict(zip(names, q, strict=True))
    p = {k: sp.Symbol(k, real=True) for k in PARAM_NAMES}
    L, m, c, Il = p["leg_length"], p["leg_mass"], p["leg_com"], p["leg_inertia"]

    if structure.knees:
        Lt, mt, ct, It = (p[f"thigh_{k}"] for k in ("length", "mass", "com", "inertia"))
        Ls, ms, cs, Is = (p[f"shank_{k}"] for k in ("length", "mass", "com", "inertia"))
        th_sh = Q["q_N"]
        th_st = th_sh - Q["q_ks"]
        th_sw = th_st - Q["q_r"]
        th_ss = th_sw + Q["q_kw"]
        knee_st = _up(Ls, th_sh)
        hip = knee_st + _up(Lt, th_st)
        knee_sw = hip + _down(Lt, th_sw)
        r_sh, r_st = _up(cs, th_sh), knee_st + _up(ct, th_st)
        r_sw, r_ss = hip + _down(Lt - ct, th_sw), knee_sw + _down(Ls - cs, th_ss)
        pts = {
            "stance_foot": sp.Matrix([0, 0]),
            "swing_foot": _vec(knee_sw + _down(Ls, th_ss)),
            "hip": _vec(hip),
            "stance_leg_com": (ms * _vec(r_sh) + mt * _vec(r_st)) / (ms + mt),
            "swing_leg_com": (ms * _vec(r_ss) + mt * _vec(r_sw)) / (ms + mt),
            "stance_knee": _vec(knee_st),
            "swing_knee": _vec(knee_sw),
        }
        bodies = [
            (ms, r_sh, Is, th_sh),
            (mt, r_st, It, th_st),
            (mt, r_sw, It, th_sw),
            (ms, r_ss, Is, th_ss),
            (p["hip_mass"], hip, 0, th_st),
        ]
        angle_of = {
            "stance_shank": th_sh,
            "stance_thigh": th_st,
            "swing_thigh": th_sw,
            "swing_shank": th_ss,
        }
    else:
        th_st = Q["q_N"]
        th_sw = Q["q_N"] - Q["q_r"]
        hip = _up(L, th_st)
        stance_com, swing_com = _up(c, th_st), hip + _down(L - c, th_sw)
        pts = {
            "stance_foot": sp.Matrix([0, 0]),
            "swing_foot": _vec(hip + _down(L, th_sw)),
            "hip": _vec(hip),
            "stance_leg_com": _vec(stance_com),
            "swing_leg_com": _vec(swing_com),
            # no knees: constant placeholders, so that the other points'
            # generated code (common subexpressions) is what it was before
            "stance_knee": sp.Matrix([0, 0]),
            "swing_knee": sp.Matrix([0, 0]),
        }
        # bodies: (mass, com position as rotating terms, inertia, absolute angle)
        bodies = [
            (m, stance_com, Il, th_st),
            (m, swing_com, Il, th_sw),
            (p["hip_mass"], hip, 0, th_st),
        ]
        angle_of = {"swing_leg": th_sw, "stance_leg": th_st}
    th_t = th_st - Q["q_t"] if structure.torso else None
    if structure.torso:
        torso = hip + _up(p["torso_com"], th_t)
        pts["torso_com"] = _vec(torso)
        bodies.append((p["torso_mass"], torso, p["torso_inertia"], th_t))
        angle_of["torso"] = th_t
    else:
        pts["torso_com"] = _vec(hip)
    if structure.disc:
        if structure.disc == "hip":
            centre, th_mount = hip, th_st
        else:
            centre, th_mount = hip + _up(p["disc_distance"], th_t), th_t
        th_d = th_mount + Q["q_d"]
        pts["disc"] = _vec(centre)
        bodies.append((p["disc_mass"], centre, p["disc_inertia"], th_d))
        angle_of["disc"] = th_d
    else:
        pts["disc"] = _vec(hip)
    mtot = sum(b[0] for b in bodies)
    pts["com"] = sum((b[0] * _vec(b[1]) for b in bodies), sp.zeros(2, 1)) / mtot

    n = len(q)
    qv = sp.Matrix(q)
    dqv = sp.Matrix(dq)
    if structure.knees:
        D = _mass_matrix_of_terms(bodies, q)
    else:
        D = sp.zeros(n, n)
        for mass, terms, inertia, th in bodies:
            J = _vec(terms).jacobian(qv)
            a = sp.Matrix([[sp.diff(th, qi) for qi in q]])
            D += mass * (J.T * J) + inertia * (a.T * a)
        D = D.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))
    potential = p["gravity"] * sum(b[0] * _vec(b[1])[1] for b in bodies)
    G = sp.Matrix([sp.diff(potential, qi) for qi in q])
    # Christoffel symbols of the first kind: C_kj = sum_i c_ijk dq_i
    dD = [D.diff(qi) for qi in q]
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                sp.Rational(1, 2) * (dD[i][k, j] + dD[j][k, i] - dD[k][i, j]) * dq[i]
                for i in range(n)
            )
    kinetic = (dqv.T * D * dqv)[0, 0] / 2
    angles = sp.Matrix([angle_of[b] for b in structure.bodies])
    angle_map = angles.jacobian(qv)
    return SymbolicModel(
        structure=structure,
        q=q,
        dq=dq,
        p=p,
        points={k: pts[k] for k in POINT_NAMES},
        angles=angles,
        angle_map=angle_map,
        D=D,
        C=C,
        G=G,
        kinetic=kinetic,
        potential=potential,
    )
