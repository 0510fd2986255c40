"""Passive walking: compass gait limit cycle, Garcia et al.'s simplest walker,
the guard, and the validity checks of the walking simulator."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import discwalker as dw
from conftest import robot
from discwalker.analysis.passive import find_passive_cycle
from discwalker.closedloop.loop import Checks, ClosedLoop

# Garcia, Chatterjee, Ruina, Coleman (1998), J. Biomech. Eng. 120(2): slope 0.009
GARCIA_SLOPE = 0.009
GARCIA_LONG = (0.20031090049483, -0.19983247291764)  # stable
GARCIA_SHORT_THETA = 0.19393736960624  # unstable
GARCIA_PERIOD = 3.8825
GARCIA_EIG_MODULUS = 0.589  # |-0.1901 +- 0.5576i| (REFERENCES.md: test loosely)


@functools.cache
def compass_cycle():
    return find_passive_cycle(robot("compass_gait"))


def garcia_guess(theta, dtheta):
    """Post-impact state from Garcia's (theta, dtheta): q_N = gamma - theta,
    dq_N = -dtheta, q_r = -phi = -2 theta, dq_r = -dphi = dq_N (1 - cos 2 theta)."""
    qN = GARCIA_SLOPE - theta
    return np.array([-2 * theta, qN, -dtheta * (1 - np.cos(2 * theta)), -dtheta])


@functools.cache
def simplest(beta, theta, dtheta):
    r = dw.load_robot("simplest_walker").with_params(leg_mass=beta)
    return find_passive_cycle(r, guess=garcia_guess(theta, dtheta))


def test_compass_gait_has_a_stable_period_one_cycle():
    c = compass_cycle()
    assert c.fixed_point.residual <= 1e-10
    assert c.stable and c.fixed_point.spectral_radius < 0.7
    assert c.fixed_point.jacobian.rel_change < 1e-5  # FD Jacobian converged in h
    # post-impact: stance foot ahead (q_N < 0), trailing foot on the ground behind
    q = c.x_plus[:2]
    assert q[1] < 0 and abs(q[0] - 2 * (q[1] - 0.0525)) < 1e-12
    assert 0.3 < c.step_length < 0.8 and 0.5 < c.period < 1.0


def test_compass_gait_walks_onto_its_limit_cycle_from_a_perturbation():
    c = compass_cycle()
    r = robot("compass_gait")
    loop = ClosedLoop(r, checks=Checks(friction=False))
    x0 = c.x_plus.copy()
    x0[2:] *= [1.2, 0.95]  # perturb the speeds
    tr = loop.simulate(x0, steps=60, rtol=1e-11, atol=1e-11, record=False)
    assert tr.status.ok and tr.n_steps == 60
    err = [np.abs(s.x_plus - c.x_plus).max() for s in tr.steps]
    assert err[-1] < 1e-8 < err[0]
    assert abs(tr.steps[-1].period - c.period) < 1e-8


@pytest.mark.parametrize("beta", [1e-3, 1e-4, 1e-5])
def test_simplest_walker_matches_garcia(beta):
    c = simplest(beta, *GARCIA_LONG)
    theta = GARCIA_SLOPE - c.x_plus[1]
    dtheta = -c.x_plus[3]
    # first-order convergence in the foot mass: error ~ 0.15 beta (measured 1.5e-3 at 1e-2)
    assert abs(theta - GARCIA_LONG[0]) < 0.2 * beta
    assert abs(dtheta - GARCIA_LONG[1]) < 0.1 * beta
    assert abs(c.period - GARCIA_PERIOD) < 1e-3 + 2 * beta
    assert c.stable


def test_simplest_walker_error_shrinks_with_foot_mass():
    errs = [
        abs(GARCIA_SLOPE - simplest(b, *GARCIA_LONG).x_plus[1] - GARCIA_LONG[0])
        for b in (1e-3, 1e-4, 1e-5)
    ]
    assert errs[0] > 5 * errs[1] > 25 * errs[2]
    mods = np.abs(simplest(1e-5, *GARCIA_LONG).eigenvalues)
    assert abs(mods[0] - GARCIA_EIG_MODULUS) < 0.01 and abs(mods[1] - GARCIA_EIG_MODULUS) < 0.01
    assert mods[2] < 1e-3  # the swing leg's own mode vanishes with its mass


def test_simplest_walker_short_gait_is_found_and_unstable():
    c = simplest(1e-5, GARCIA_SHORT_THETA, -0.2039)
    assert abs(GARCIA_SLOPE - c.x_plus[1] - GARCIA_SHORT_THETA) < 1e-5
    assert not c.stable


def test_guard_ignores_double_support_start_and_post_impact_and_scuffing():
    c = compass_cycle()
    loop = ClosedLoop(robot("compass_gait"), checks=Checks(friction=False))
    tr = loop.simulate(c.x_plus, steps=20, rtol=1e-10, atol=1e-10)
    # the start is a double-support configuration (both feet on the ground)
    assert abs(tr.swing_height[0]) < 1e-12
    periods = np.array([s.period for s in tr.steps])
    assert np.all(np.abs(periods - c.period) < 1e-6)  # no spurious early events
    # the swing foot does dip under the ground near midstance (scuffing, ignored)
    assert tr.swing_height.min() < -1e-4
    assert all(s.step_length > 0.3 for s in tr.steps)


def test_trajectory_series_are_consistent_with_the_robot():
    c = compass_cycle()
    r = robot("compass_gait")
    tr = ClosedLoop(r, checks=Checks(friction=False)).simulate(c.x_plus, steps=3)
    k = len(tr.t) // 3
    q, dq = tr.q[k], tr.dq[k]
    ddq = r.forward_dynamics(q, dq, np.zeros(1))
    np.testing.assert_allclose(tr.grf[k], r.ground_reaction(q, dq, ddq), rtol=1e-10)
    assert np.all(tr.grf[:, 1] > 0)
    # the world stance foot advances by one step length per step
    steps = np.unique(tr.stance_x)
    np.testing.assert_allclose(
        np.diff(steps), [s.step_length * np.cos(r.slope) for s in tr.steps], rtol=1e-9
    )
    req = max(s.required_friction for s in tr.steps)
    assert 0.05 < req < 0.5


def test_low_friction_is_reported_as_a_slip_with_time_and_step():
    c = compass_cycle()
    r = robot("compass_gait").with_params(friction=0.05)
    tr = ClosedLoop(r).simulate(c.x_plus, steps=10)
    assert not tr.status.ok
    assert "slip" in tr.status.reason and tr.status.code in (22, 32)
    assert "in step" in tr.status.message and tr.status.t >= 0


def test_level_ground_passive_walker_falls_and_says_so():
    c = compass_cycle()
    r = robot("compass_gait").with_params(slope=0.0)
    tr = ClosedLoop(r, checks=Checks(friction=False)).simulate(c.x_plus, steps=200)
    assert not tr.status.ok and "fall" in tr.status.reason
    assert tr.status.step == tr.n_steps  # it failed in the step after the last impact
