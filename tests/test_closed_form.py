"""The paper's closed-form linearization against independent computations.

References: the numerical Jacobian of the full nonlinear return map
(compiled hybrid simulation, finite differences with a step-convergence
check), scipy's integration of the paper's variational equation
dy/dq_N = Xi y, and finite differences of the real impact map.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.optimize import linear_sum_assignment

from conftest import designed, robot
from discwalker.analysis import closed_form as CF
from discwalker.analysis.poincare import (
    ControlledSection,
    controlled_cycle,
    poincare_report,
    return_map,
)
from discwalker.closedloop.loop import Checks, ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.impact import delta_omega, delta_omega_derivative


@functools.cache
def ctrl():
    r = robot("compass_disc")
    return PaperController(r, designed("compass_disc", 12))  # paper's gains


@functools.cache
def numeric():
    return controlled_cycle(robot("compass_disc"), ctrl())


#: difference steps, halving: central differences of a smooth return map
#: converge as h^2 (each halving divides J(h) - J(h/2) by 4) down to about
#: 1e-5, below which the integrator's error (rtol 1e-12) / h takes over
STEPS = (2e-3, 1e-3, 5e-4, 2.5e-4)


def paired(a, b):
    """Largest distance between two complex spectra, eigenvalue to nearest
    partner (an optimal one-to-one pairing, so no eigenvalue is used twice)."""
    cost = np.abs(np.subtract.outer(a, b))
    i, j = linear_sum_assignment(cost)
    return cost[i, j].max()


def assert_closed_form_is_the_limit_of_finite_differences(
    plant, controller, z, cf, spectral_gain=20.0
):
    """Central-difference Jacobians of the return map at the fixed point ``z``
    for the halving steps ``STEPS``: they converge at second order, their
    Richardson extrapolation lands on the closed form ``cf`` at least 20 times
    closer than the finest difference does, and so do the full complex spectra
    (``spectral_gain`` times closer: lower it where the spectrum's error
    reaches the integrator's floor, and the Bauer-Fike bound of the
    extrapolated matrix's error holds)."""
    loop = ClosedLoop(plant, controller.blocks(), checks=Checks(friction=False, normal=False))
    P = return_map(loop, ControlledSection(plant, controller), "y")
    n = len(z)

    def J(h):
        return np.column_stack([(P(z + h * e) - P(z - h * e)) / (2 * h) for e in np.eye(n)])

    Js = [J(h) for h in STEPS]
    scale = np.abs(cf).max()
    diff = np.array([np.abs(a - b).max() for a, b in zip(Js, Js[1:], strict=False)]) / scale
    # second order: each halving divides the difference by 4
    np.testing.assert_allclose(diff[:-1] / diff[1:], 4.0, rtol=0.1)
    # the leading error term removed (Richardson), J is the closed form to far
    # better than the h^2 error of J(h) itself, (4/3) diff
    richardson = (4 * Js[-1] - Js[-2]) / 3
    assert np.abs(richardson - cf).max() / scale < 0.05 * diff[-1]
    # the full spectra (complex, paired) converge the same way
    ev = np.linalg.eigvals(cf)
    err = np.array([paired(np.linalg.eigvals(Jh), ev) for Jh in Js])
    assert np.all(err[1:] < err[:-1] / 3)
    rich = paired(np.linalg.eigvals(richardson), ev)
    assert rich < err[-1] / spectral_gain
    # Bauer-Fike: |d lambda| <= cond(V) ||richardson - cf||_2 (cf diagonalizable)
    _, V = np.linalg.eig(cf)
    assert rich <= np.linalg.cond(V) * np.linalg.norm(richardson - cf, 2)


def test_numeric_and_corrected_closed_form_jacobians_agree_entry_by_entry():
    c = ctrl()
    cyc = numeric()
    assert cyc.y.residual <= 1e-10  # Newton on the return map
    np.testing.assert_array_equal(cyc.y.z, 0)  # plant = model: the designed orbit
    cf = CF.closed_form_jacobian(c.model, c).corrected
    assert_closed_form_is_the_limit_of_finite_differences(c.model, c, cyc.y.z, cf)
    assert np.all(np.abs(cyc.eigenvalues) < 1.0)
    # the full-state chart gives the same spectrum (similar maps), within the
    # step-convergence estimates of the two Jacobians (h = 1e-5 and 2.5e-6)
    bound = 10 * (cyc.y.jacobian.rel_change + cyc.z.jacobian.rel_change)
    bound *= max(np.abs(cyc.y.jacobian.J).max(), np.abs(cyc.z.jacobian.J).max())
    assert paired(cyc.z.eigenvalues, cyc.eigenvalues) < bound


def test_corrected_transition_matches_the_variational_equation():
    c = ctrl()
    Phi, T, _ = CF.flow_transition(c)
    np.testing.assert_allclose(Phi, CF.variational_transition(c), atol=1e-10)
    assert abs(T - c.gait.period) < 1e-10  # zeta at the end of the step is the period
    # the explicit g formulas (with alpha = (Kv +- sqrt(Kv^2 - 4 Kp)) / 2) equal expm
    g = CF.scalar_entries(c)
    np.testing.assert_allclose(
        [
            g["g_pp"],
            g["g_pv"],
            g["g_vp"],
            g["g_vv"],
            g["g_bp"],
            g["g_bv"],
            g["g_bb"],
            g["g_bc"],
            g["g_cc"],
        ],
        [
            Phi[0, 0],
            Phi[0, 1],
            Phi[1, 0],
            Phi[1, 1],
            Phi[2, 0],
            Phi[2, 1],
            Phi[2, 2],
            Phi[2, 3],
            Phi[3, 3],
        ],
        rtol=1e-9,
        atol=1e-13,
    )


def test_printed_entries_are_wrong_in_the_documented_ways():
    c = ctrl()
    Phi, _, _ = CF.flow_transition(c)
    Pp, _, _ = CF.flow_transition(c, printed=True)
    # unaffected by the typos: g_bb and g_cc
    assert abs(Pp[2, 2] - Phi[2, 2]) < 1e-14 and abs(Pp[3, 3] - Phi[3, 3]) < 1e-14
    # g_bc: the printed sign is wrong
    assert abs(Pp[2, 3] + Phi[2, 3]) < 1e-14 and abs(Phi[2, 3]) > 1e-3
    # alpha without 1/2: the printed g_pp is the corrected one for doubled roots
    assert abs(Pp[0, 0] - Phi[0, 0]) > 0.5 * abs(Phi[0, 0])
    # g_bp printed with the wrong combination of exponentials and sign
    assert np.sign(Pp[2, 0]) != np.sign(Phi[2, 0])


def test_impact_linearization_matches_finite_differences_of_the_impact():
    c = ctrl()
    sec = ControlledSection(c.model, c)
    Dn = CF.numeric_impact_linearization(sec)
    D = CF.impact_linearization(c)
    assert np.abs(D - Dn).max() < 1e-6 * np.abs(Dn).max()
    # the printed Delta_p keeps only the velocity part: its h_r column is wrong
    Dp = CF.impact_linearization(c, printed=True)
    assert abs(Dp[0, 0] - Dn[0, 0]) > 0.1 and np.abs(Dp[:, 1:] - Dn[:, 1:]).max() < 1e-6


def test_derivative_of_delta_omega_matches_finite_differences():
    r = robot("compass_disc")
    g = np.random.default_rng(5)
    for _ in range(5):
        q = np.array([g.uniform(-1, 1), 2 * 0.2, 0.2]) + np.r_[0, g.normal(0, 0.05, 2)]
        om = g.normal(0, 1, 3)
        A = delta_omega_derivative(r, q, om)
        h = 1e-6
        FD = np.column_stack(
            [
                (delta_omega(r, q + h * e) @ om - delta_omega(r, q - h * e) @ om) / (2 * h)
                for e in np.eye(3)
            ]
        )
        assert np.abs(A - FD).max() < 1e-7 * (1 + np.abs(FD).max())


def test_passive_eigenvalues_agree_on_both_sections():
    rep = poincare_report(robot("compass_gait"))
    a = np.array(rep["eigenvalues_numeric"])
    b = np.array(rep["eigenvalues_full_state"])
    assert np.abs(a - b).max() < 1e-6 and rep["spectral_radius"] < 1


def test_vector_shape_torso_robot_closed_form_matches_numeric():
    # q_r = (q_r, q_t): Kp, Kv matrices, the shape block of Phi by expm
    r = robot("torso_disc")
    c = PaperController(r, designed("torso_disc", 10), gamma=0.01)
    cyc = controlled_cycle(r, c)
    cf = CF.closed_form_jacobian(r, c).corrected
    assert cf.shape == (6, 6) and cyc.spectral_radius < 1
    # its spectrum spans 1e-2 to 1e-14: extrapolated, its error meets the
    # integrator's floor (about 3e-10 on one machine, against 5e-10 for the
    # finest difference), so only "closer than the finest" is asserted there
    assert_closed_form_is_the_limit_of_finite_differences(r, c, cyc.y.z, cf, spectral_gain=1.0)
