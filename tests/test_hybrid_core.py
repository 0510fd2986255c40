"""The generic hybrid core on systems with known answers (no walker inside)."""

from __future__ import annotations

import numpy as np
import pytest
from numba import carray, cfunc
from scipy.integrate import solve_ivp

from discwalker.sim import _hybrid
from discwalker.sim import signatures as sig
from discwalker.sim.examples import bouncing_ball, bouncing_ball_impact_times
from discwalker.sim.hybrid import simulate


def test_bouncing_ball_event_times_match_the_analytic_ones():
    g, e, z0 = 9.81, 0.8, 1.0
    res = simulate(bouncing_ball(g, e), [z0, 0.0], max_events=12, rtol=1e-10, atol=1e-12)
    assert res.status.ok and res.status.events == 12
    exact = bouncing_ball_impact_times(z0, g, e, 12)
    assert np.max(np.abs(res.event_t - exact)) < 1e-12
    # the reset is the analytic one: v+ = -e v-
    np.testing.assert_allclose(res.x_plus[:, 1], -e * res.x_minus[:, 1], rtol=1e-15)
    # impact speeds: e^k sqrt(2 g z0)
    v = np.sqrt(2 * g * z0) * e ** np.arange(12)
    np.testing.assert_allclose(res.x_minus[:, 1], -v, rtol=1e-11)


def test_event_time_is_located_to_the_solver_tolerance_not_the_grid():
    # Huge steps (the flow is exactly quadratic, DOP853 integrates it exactly):
    # the event time must still be exact to rounding, and independent of max_step.
    ball = bouncing_ball(9.81, 0.8)
    exact = bouncing_ball_impact_times(1.0, 9.81, 0.8, 3)
    for max_step in (np.inf, 0.3, 0.01):
        res = simulate(ball, [1.0, 0.0], max_events=3, rtol=1e-6, atol=1e-6, max_step=max_step)
        assert np.max(np.abs(res.event_t - exact)) < 1e-13


def test_the_guard_needs_a_downward_crossing_from_positive():
    # Starting exactly on the guard (z = 0, moving up) must not fire at t = 0:
    # the one event is the landing at 2 v0 / g, coming down at the launch speed.
    res = simulate(bouncing_ball(), [0.0, 3.0], max_events=1, rtol=1e-10, atol=1e-12)
    assert res.status.ok and len(res.event_t) == 1
    assert abs(res.event_t[0] - 6 / 9.81) < 1e-12
    assert abs(res.x_minus[0, 1] + 3.0) < 1e-12


def test_non_finite_state_is_reported_not_raised():
    ball = bouncing_ball(np.inf, 0.8)
    res = simulate(ball, [1.0, 0.0], max_events=2, rtol=1e-8, atol=1e-8)
    assert not res.status.ok and "non-finite" in res.status.reason


def test_time_limit_and_buffer_growth_keep_every_point():
    ball = bouncing_ball(9.81, 0.9)
    res = simulate(
        ball,
        [1.0, 0.0],
        max_events=10_000,
        t_end=5.0,
        rtol=1e-10,
        atol=1e-12,
        max_step=1e-3,
        capacity=64,
    )
    assert res.status.ok and res.status.t == 5.0
    assert len(res.t) > 5000 and np.all(np.diff(res.t) >= 0)


def test_solver_step_budget_is_a_total_over_resumed_calls():
    # A tiny point buffer makes the compiled loop stop and resume many times;
    # the step count and the step budget must both span the whole run.
    ball = bouncing_ball(9.81, 0.9)
    kw = dict(max_events=10_000, t_end=3.0, rtol=1e-10, atol=1e-12, max_step=1e-3)
    once = simulate(ball, [1.0, 0.0], capacity=1 << 16, **kw)
    resumed = simulate(ball, [1.0, 0.0], capacity=16, **kw)
    assert once.status.ok and resumed.status.ok
    # every accepted step records one point, an event two (pre and post), the start one
    n = once.solver_steps
    assert n == len(once.t) - 1 - once.status.events and n > 2000
    assert resumed.solver_steps == n
    np.testing.assert_array_equal(resumed.t, once.t)
    budget = n // 2
    cut = simulate(ball, [1.0, 0.0], capacity=16, max_solver_steps=budget, **kw)
    assert not cut.status.ok and "maximum number of solver steps" in cut.status.reason
    assert cut.solver_steps == budget == len(cut.t) - 1 - cut.status.events
    assert cut.status.t < 3.0


def test_cash_karp_tableau_has_orders_5_and_4():
    # the order conditions (Butcher 2008, sec. 31) of the 5th-order weights up
    # to order 5 and of the embedded 4th-order weights up to order 4: a typo
    # in one coefficient of _cashkarp breaks one of them
    from discwalker.sim import _cashkarp as ck

    c = ck.TABLEAU_C
    A = np.zeros((6, 6))
    rows = [
        [ck.A21],
        [ck.A31, ck.A32],
        [ck.A41, ck.A42, ck.A43],
        [ck.A51, ck.A52, ck.A53, ck.A54],
        [ck.A61, ck.A62, ck.A63, ck.A64, ck.A65],
    ]
    for i, r in enumerate(rows, start=1):
        A[i, : len(r)] = r
    np.testing.assert_allclose(A.sum(axis=1), c, atol=1e-15)
    Ac = A @ c
    conditions = [  # (sum, exact, order)
        (lambda b: b.sum(), 1.0, 1),
        (lambda b: b @ c, 1 / 2, 2),
        (lambda b: b @ c**2, 1 / 3, 3),
        (lambda b: b @ Ac, 1 / 6, 3),
        (lambda b: b @ c**3, 1 / 4, 4),
        (lambda b: b @ (c * Ac), 1 / 8, 4),
        (lambda b: b @ (A @ c**2), 1 / 12, 4),
        (lambda b: b @ (A @ Ac), 1 / 24, 4),
        (lambda b: b @ c**4, 1 / 5, 5),
        (lambda b: b @ (c**2 * Ac), 1 / 10, 5),
        (lambda b: b @ (c * (A @ c**2)), 1 / 15, 5),
        (lambda b: b @ (c * (A @ Ac)), 1 / 30, 5),
        (lambda b: b @ Ac**2, 1 / 20, 5),
        (lambda b: b @ (A @ c**3), 1 / 20, 5),
        (lambda b: b @ (A @ (c * Ac)), 1 / 40, 5),
        (lambda b: b @ (A @ (A @ c**2)), 1 / 60, 5),
        (lambda b: b @ (A @ (A @ Ac)), 1 / 120, 5),
    ]
    for f, exact, order in conditions:
        assert f(ck.TABLEAU_B) == pytest.approx(exact, abs=1e-14)
        if order <= 4:
            assert f(ck.TABLEAU_BS) == pytest.approx(exact, abs=1e-14)
    # the embedded pair differs (else there is no error estimate)
    assert abs(conditions[8][0](ck.TABLEAU_BS) - 1 / 5) > 1e-4


def test_dop853_coefficients_are_scipys():
    # we own a copy of the tableau; it must be scipy's to the bit
    ref = pytest.importorskip("scipy.integrate._ivp.dop853_coefficients")
    from discwalker.sim import _dop853_coefficients as ours

    for name in ("A", "B", "C", "D", "E3", "E5"):
        a, b = getattr(ours, name), getattr(ref, name)
        assert a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64)), name
    assert (ours.N_STAGES, ours.N_STAGES_EXTENDED, ours.INTERPOLATOR_POWER) == (
        ref.N_STAGES,
        ref.N_STAGES_EXTENDED,
        ref.INTERPOLATOR_POWER,
    )


@cfunc(sig.FLOW)
def _pendulum(t, x_, dx_, data_):
    x = carray(x_, (2,))
    dx = carray(dx_, (2,))
    dx[0] = x[1]
    dx[1] = -np.sin(x[0]) - 0.1 * x[1]


def test_dop853_port_takes_the_same_steps_as_scipy():
    # scipy's DOP853 (Hairer's controller) is the reference implementation we ported.
    # Step sizes agree to ~1e-7 only: the error estimate cancels ~10 digits, so
    # rounding differences (numba's vs numpy's sin, summation order) show there.
    x0 = np.array([2.5, 0.0])
    sol = solve_ivp(
        lambda t, x: [x[1], -np.sin(x[0]) - 0.1 * x[1]],
        (0, 10),
        x0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-10,
    )
    T = np.empty(10_000)
    X = np.empty((10_000, 2))
    n = _hybrid.integrate_plain(
        _pendulum, x0, 0.0, 10.0, np.array([1.0]), 1e-10, 1e-10, np.inf, T, X
    )
    assert n == sol.t.size
    np.testing.assert_allclose(T[:n], sol.t, rtol=1e-6)
    np.testing.assert_allclose(X[:n], sol.y.T, rtol=1e-8, atol=1e-8)


def test_time_event_samples_exactly_and_holds_the_input_between():
    from discwalker.sim.examples import Z_COUNT, sampled_integrator

    k, T = 2.0, 0.1
    system = sampled_integrator(k, T)
    res = simulate(system, [1.0], t_end=1.0, max_events=10, capacity=8)  # buffer regrows
    grid = np.arange(11) * T
    # every sample instant is an accepted point (hit exactly, to rounding of j T)
    for tj in grid:
        assert np.min(np.abs(res.t - tj)) < 1e-14
    for j, tj in enumerate(grid):
        i = int(np.argmin(np.abs(res.t - tj)))
        assert res.x[i, 0] == pytest.approx((1 - k * T) ** j, rel=1e-12, abs=1e-14)
    # zero-order hold: the input is constant between samples
    assert np.all(
        np.isin(np.round(res.out[:, 0], 12), np.round(-k * (1 - k * T) ** np.arange(11), 12))
    )
    assert system.data[Z_COUNT] == 11  # t = 0, 0.1, ..., 1.0
    # no sample: the core runs the continuous loop unchanged
    ball = simulate(bouncing_ball(), [1.0, 0.0], max_events=3)
    assert ball.status.ok


@cfunc(sig.SAMPLE)
def _every_ms(t, x_, data_):
    """A time event that changes nothing, every millisecond."""
    return t + 1e-3


def test_steps_cut_by_samples_keep_the_tolerance_and_the_exact_event_times():
    # A do-nothing sample every 1 ms cuts every step of the bouncing ball: the
    # cut steps are Cash-Karp 5 steps (module _cashkarp), one per sample,
    # and the solution and the impacts are still the analytic ones (events
    # are located on DOP853 steps).
    from dataclasses import replace

    g, e = 9.81, 0.8
    ball = replace(bouncing_ball(g, e), sample=_every_ms, t_sample=0.0)
    res = simulate(ball, [1.0, 0.0], max_events=3, rtol=1e-10, atol=1e-12)
    exact = bouncing_ball_impact_times(1.0, g, e, 3)
    assert res.status.ok
    assert np.max(np.abs(res.event_t - exact)) < 1e-12
    v = np.sqrt(2 * g) * e ** np.arange(3)
    np.testing.assert_allclose(res.x_minus[:, 1], -v, rtol=1e-11)
    # about one accepted step per sample interval (plus the event steps)
    n_samples = res.status.t / 1e-3
    assert n_samples <= res.solver_steps <= n_samples + 20, (res.solver_steps, n_samples)
    # the nonlinear, damped pendulum: the cut steps agree with plain DOP853 to the tolerance
    pend = replace(
        bouncing_ball(g, e), flow=_pendulum, sample=_every_ms, t_sample=0.0
    )  # its guard (z <= 0 downward) fires at the first zero of the angle
    x0 = np.array([2.5, 0.0])
    res = simulate(pend, x0, t_end=0.5, max_events=1, rtol=1e-10, atol=1e-10)
    T = np.empty(10_000)
    X = np.empty((10_000, 2))
    n = _hybrid.integrate_plain(
        _pendulum, x0, 0.0, 0.5, np.array([1.0]), 1e-12, 1e-12, np.inf, T, X
    )
    assert res.t[-1] == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(res.x[-1], X[n - 1], rtol=1e-8, atol=1e-8)
    assert res.solver_steps >= 500


# a jump in the acceleration across a surface: x'' = 1 below x = 1, -2 above
_A_BELOW, _A_ABOVE, _X_JUMP = 1.0, -2.0, 1.0


@cfunc(sig.FLOW, error_model="numpy")
def _jump_flow(t, x_, dx_, data_):
    dx_[0] = x_[1]
    dx_[1] = _A_BELOW if x_[0] < _X_JUMP else _A_ABOVE


@cfunc(sig.GUARD, error_model="numpy")
def _never(t, x_, data_):
    return 1.0


@cfunc(sig.RESET, error_model="numpy")
def _no_reset(t, xm_, xp_, data_, info_):
    return 0


@cfunc(sig.MONITOR, error_model="numpy")
def _no_monitor(t, x_, data_, out_, stats_, first):
    return 0


@cfunc(sig.SWITCH, error_model="numpy")
def _jump_switch(t, x_, data_):
    return _X_JUMP - x_[0]


@cfunc(sig.SWITCH, error_model="numpy")
def _positive(t, x_, data_):
    return 2.0 + x_[0] * x_[0]


def _jump_system(switch):
    from discwalker.sim.hybrid import HybridSystem

    data = np.array([1.0])
    return HybridSystem(_jump_flow, _never, _never, _no_reset, _no_monitor, 2, data, switch=switch)


def test_a_switching_function_steps_across_a_jump_of_the_flow_instead_of_crawling():
    """x'' = 1 until x = 1 (t1 = sqrt 2, v1 = sqrt 2), then -2: the exact
    state 0.5 s later is (1 + v1 / 2 - 1 / 4, v1 - 1).  Without a switching
    function the error control shrinks the steps onto the jump (the error of
    a step across it scales with h, not h^8) and crawls through it; with one
    (sign change at x = 1) the step is cut short of the surface, the surface
    located on its interpolant and the integration goes on past it: as
    accurate, in a fraction of the steps (each piece is a quadratic that
    DOP853 integrates exactly).  A switch that keeps its sign changes no step."""
    t_end = np.sqrt(2.0) + 0.5
    exact = np.array([1.0 + np.sqrt(2.0) / 2 - 0.25, np.sqrt(2.0) - 1.0])
    runs = {}
    for name, sw in (("none", None), ("switch", _jump_switch), ("positive", _positive)):
        res = simulate(_jump_system(sw), [0.0, 0.0], t_end=t_end, rtol=1e-9, atol=1e-9)
        assert res.status.ok and res.status.reason == "reached the time limit"
        runs[name] = res
    err = {k: np.max(np.abs(r.x_final - exact)) for k, r in runs.items()}
    steps = {k: r.solver_steps for k, r in runs.items()}
    assert err["switch"] < 1e-12 and err["none"] < 1e-7
    assert steps["none"] >= 20 and steps["switch"] * 3 <= steps["none"], steps
    # the state just past the surface is on the far side: t1 to rounding
    t = runs["switch"].t
    x = runs["switch"].x[:, 0]
    k = np.argmax(x >= _X_JUMP)
    assert abs(t[k] - np.sqrt(2.0)) < 1e-12 and x[k - 1] < _X_JUMP
    # a switch that never changes sign: the same steps, bit for bit
    np.testing.assert_array_equal(runs["positive"].t, runs["none"].t)
    np.testing.assert_array_equal(runs["positive"].x, runs["none"].x)
