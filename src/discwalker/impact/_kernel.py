"""The rigid plastic impact in extended (floating-base) coordinates.

Westervelt et al. (2007), sec. 3.4.2: add the stance-foot position
``p_e = (x, z)`` to ``q``.  The extended kinetic energy is
``T_e = T(q, dq) + m_tot dp_e . J_com dq + m_tot |dp_e|^2 / 2``, so

    D_e = [[D,             m_tot J_com^T],
           [m_tot J_com,   m_tot I_2   ]].

At impact the swing foot (Jacobian ``E = [J_sw, I_2]`` in extended
coordinates) stops dead (plastic, no slip, no rebound) and receives the
impulse ``F``; the stance foot leaves without interaction.  The post-impact
extended velocity and the impulse solve the linear system

    [[D_e, -E^T], [E, 0]] [dq_e^+; F] = [D_e dq_e^-; 0],

with ``dq_e^- = (dq^-, 0, 0)`` (the stance foot is at rest before impact).
``dq_e^+[n:]`` is the velocity of the *former* stance foot after impact: it
must point away from the ground for the lift-off hypothesis to hold.
"""

from __future__ import annotations

from numba import njit

from ..dynamics._linalg import solve_inplace


@njit(cache=True, nogil=True, error_model="numpy")
def plastic_impact(D, mtot, Jcom, Jsw, dq, dq_out, base_vel, impulse, K, rhs):
    """Solve the impact in the *pre-impact labels* (no relabeling).

    Inputs ``D (n, n)``, ``mtot``, ``Jcom (2, n)`` and ``Jsw (2, n)`` are
    evaluated at the impact configuration; ``dq (n)`` is the pre-impact
    velocity.  Writes ``dq_out (n)``, ``base_vel (2)`` (former stance foot,
    world x/z) and ``impulse (2)`` (on the swing foot, world x/z).  ``K``
    ``(n+4, n+4)`` and ``rhs (n+4)`` are workspace.  Returns the relative
    smallest pivot (0 if the system is singular).
    """
    n = D.shape[0]
    m = n + 2
    for i in range(n + 4):
        rhs[i] = 0.0
        for j in range(n + 4):
            K[i, j] = 0.0
    for i in range(n):
        for j in range(n):
            K[i, j] = D[i, j]
        for a in range(2):
            K[i, n + a] = mtot * Jcom[a, i]
            K[n + a, i] = mtot * Jcom[a, i]
    K[n, n] = mtot
    K[n + 1, n + 1] = mtot
    # rhs = D_e dq_e^-  (only the first n entries of dq_e^- are non-zero)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += K[i, j] * dq[j]
        rhs[i] = s
    for a in range(2):
        for j in range(n):
            K[m + a, j] = Jsw[a, j]
            K[j, m + a] = -Jsw[a, j]
        K[m + a, n + a] = 1.0
        K[n + a, m + a] = -1.0
    piv = solve_inplace(K, rhs)
    for i in range(n):
        dq_out[i] = rhs[i]
    base_vel[0] = rhs[n]
    base_vel[1] = rhs[n + 1]
    impulse[0] = rhs[m]
    impulse[1] = rhs[m + 1]
    return piv
