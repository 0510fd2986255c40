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
"""

from __future__ import annotations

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


def derive(structure: Structure) -> SymbolicModel:
    """Derive the swing-phase dynamics of ``structure`` symbolically."""
    names = structure.coordinates
    q = [sp.Symbol(n, real=True) for n in names]
    dq = [sp.Symbol("d" + n, real=True) for n in names]
    Q = dict(zip(names, q, strict=True))
    p = {k: sp.Symbol(k, real=True) for k in PARAM_NAMES}
    L, m, c, Il = p["leg_length"], p["leg_mass"], p["leg_com"], p["leg_inertia"]

    def u(th):
        return sp.Matrix([sp.sin(th), sp.cos(th)])

    th_st = Q["q_N"]
    th_sw = Q["q_N"] - Q["q_r"]
    th_t = Q["q_N"] - Q["q_t"] if structure.torso else None
    hip = L * u(th_st)
    pts = {
        "stance_foot": sp.Matrix([0, 0]),
        "swing_foot": hip - L * u(th_sw),
        "hip": hip,
        "stance_leg_com": c * u(th_st),
        "swing_leg_com": hip - (L - c) * u(th_sw),
    }
    # bodies: (mass, com position, inertia, absolute angle)
    bodies = [
        (m, pts["stance_leg_com"], Il, th_st),
        (m, pts["swing_leg_com"], Il, th_sw),
        (p["hip_mass"], hip, 0, th_st),
    ]
    angle_of = {"swing_leg": th_sw, "stance_leg": th_st}
    if structure.torso:
        pts["torso_com"] = hip + p["torso_com"] * u(th_t)
        bodies.append((p["torso_mass"], pts["torso_com"], p["torso_inertia"], th_t))
        angle_of["torso"] = th_t
    else:
        pts["torso_com"] = hip
    if structure.disc:
        if structure.disc == "hip":
            centre, th_mount = hip, th_st
        else:
            centre, th_mount = hip + p["disc_distance"] * u(th_t), th_t
        th_d = th_mount + Q["q_d"]
        pts["disc"] = centre
        bodies.append((p["disc_mass"], centre, p["disc_inertia"], th_d))
        angle_of["disc"] = th_d
    else:
        pts["disc"] = hip
    mtot = sum(b[0] for b in bodies)
    pts["com"] = sum((b[0] * b[1] for b in bodies), sp.zeros(2, 1)) / mtot

    n = len(q)
    qv = sp.Matrix(q)
    dqv = sp.Matrix(dq)
    D = sp.zeros(n, n)
    for mass, r, inertia, th in bodies:
        J = r.jacobian(qv)
        a = sp.Matrix([[sp.diff(th, qi) for qi in q]])
        D += mass * (J.T * J) + inertia * (a.T * a)
    D = D.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))
    potential = p["gravity"] * sum(b[0] * b[1][1] for b in bodies)
    G = sp.Matrix([sp.diff(potential, qi) for qi in q])
    # Christoffel symbols of the first kind: C_kj = sum_i c_ijk dq_i
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                sp.Rational(1, 2)
                * (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k]))
                * dq[i]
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
