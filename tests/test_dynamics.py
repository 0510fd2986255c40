"""Swing-phase dynamics: against Pinocchio, structural identities, conservation.

Reference: Pinocchio (https://github.com/stack-of-tasks/pinocchio, ``pin`` on
PyPI), loaded from our exported URDF; its algorithms (CRBA, RNEA) share no
code or derivation with our sympy-generated kernels.  Only the test that
compares with Pinocchio needs it (it skips alone when ``pinocchio`` cannot be
imported); the structure tests (SPD, ``D`` independent of ``q_d`` and ``q_N``,
``dD/dt - 2C`` skew, energy, momentum) need nothing but numpy and scipy.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import PRESETS, configuration, random_states, robot
from pinocchio_ref import swing_phase_errors


@pytest.mark.parametrize("name", PRESETS)
def test_against_pinocchio_mass_gravity_coriolis(name):
    pin = pytest.importorskip("pinocchio")
    r = robot(name)
    swing_foot = ("swing_foot", "q_r", -r.params.leg.length)
    worst = swing_phase_errors(pin, r, random_states(r, 200, seed=1), [swing_foot])
    assert max(worst.values()) < 1e-10, worst


@pytest.mark.parametrize("name", PRESETS)
def test_mass_matrix_spd_and_independent_of_cyclic_and_absolute_angles(name):
    r = robot(name)
    g = np.random.default_rng(2)
    for q, _ in random_states(r, 50, seed=2):
        D = r.mass_matrix(q)
        assert np.array_equal(D, D.T)
        assert np.linalg.eigvalsh(D).min() > 0
        q2 = q.copy()
        q2[-1] += g.uniform(-3, 3)
        if r.has_disc:
            q2[0] += g.uniform(-3, 3)
        np.testing.assert_array_equal(r.mass_matrix(q2), D)


@pytest.mark.parametrize("name", PRESETS)
def test_ddot_minus_2c_is_skew_symmetric(name):
    r = robot(name)
    h = 1e-6
    for q, dq in random_states(r, 30, seed=3):
        Ddot = (r.mass_matrix(q + h * dq) - r.mass_matrix(q - h * dq)) / (2 * h)
        N = Ddot - 2 * r.coriolis_matrix(q, dq)
        scale = np.abs(Ddot).max() + 1.0
        assert np.abs(N + N.T).max() / scale < 1e-8


@pytest.mark.parametrize("name", PRESETS)
def test_derivative_kernels_match_finite_differences(name):
    r = robot(name)
    h = 1e-6
    K = r.kernels
    for q, dq in random_states(r, 10, seed=4):
        dD = np.empty((r.n, r.n, r.n))
        K.mass_matrix_dq(q, r.p, dD)
        dG = r.gravity_jacobian(q)
        H = np.empty((len(r.point_names()), 2, r.n, r.n))
        K.point_hessians(q, r.p, H)
        for k in range(r.n):
            e = np.zeros(r.n)
            e[k] = h
            fd = (r.mass_matrix(q + e) - r.mass_matrix(q - e)) / (2 * h)
            assert np.abs(dD[k] - fd).max() < 1e-7 * (1 + np.abs(fd).max())
            fdg = (r.gravity_vector(q + e) - r.gravity_vector(q - e)) / (2 * h)
            assert np.abs(dG[:, k] - fdg).max() < 1e-6 * (1 + np.abs(fdg).max())
            fdj = r.point_jacobian("swing_foot", q + e) - r.point_jacobian("swing_foot", q - e)
            assert np.abs(H[1, :, :, k] - fdj / (2 * h)).max() < 1e-7
        jdot = (r.point_jacobian("com", q + h * dq) - r.point_jacobian("com", q - h * dq)) @ dq
        assert np.abs(r.point_jdot_dq("com", q, dq) - jdot / (2 * h)).max() < 1e-6


@pytest.mark.parametrize("name", PRESETS)
def test_closed_loop_kernels_equal_the_general_ones(name):
    # com_kinematics, foot_and_hip and solve_mass (the closed loop's innermost
    # calls, dynamics/codegen.py) against the kernels checked above and
    # numpy.linalg.solve: the same expressions, so equal to round-off
    r = robot(name)
    K = r.kernels
    n = r.n
    ic, isw, ih = (r.point_index(k) for k in ("com", "swing_foot", "hip"))
    J = np.empty((len(r.point_names()), 2, n))
    JD = np.empty((len(r.point_names()), 2))
    P = np.empty((len(r.point_names()), 2))
    CK = np.empty((2, n + 1))
    FH = np.empty((2, 2))
    g = np.random.default_rng(11)
    for q, dq in random_states(r, 20, seed=12):
        K.point_jacobians(q, r.p, J)
        K.point_jdot_dq(q, dq, r.p, JD)
        K.points(q, r.p, P)
        K.com_kinematics(q, dq, r.p, CK)
        K.foot_and_hip(q, r.p, FH)
        np.testing.assert_allclose(CK[:, :n], J[ic], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(CK[:, n], JD[ic], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(FH, P[[isw, ih]], rtol=1e-13, atol=1e-15)
        D = r.mass_matrix(q)
        b = g.normal(size=n)
        x = b.copy()
        det = K.solve_mass(D.copy(), x)
        ref = np.linalg.solve(D, b)
        assert np.abs(x - ref).max() <= 1e-12 * np.linalg.cond(D) * max(1.0, np.abs(ref).max())
        assert det == pytest.approx(np.linalg.det(D), rel=1e-10)
    # solve_mass reads the lower triangle only and leaves A unchanged
    D = r.mass_matrix(q)
    A = np.tril(D) + np.triu(np.full((n, n), np.nan), 1)
    x = b.copy()
    K.solve_mass(A, x)
    np.testing.assert_allclose(x, np.linalg.solve(D, b), rtol=1e-10)
    assert np.array_equal(np.tril(A), np.tril(D))


@pytest.mark.parametrize("name", ["compass_disc", "torso_disc"])
def test_disc_entry_of_gravity_is_zero(name):
    r = robot(name)
    for q, _ in random_states(r, 20, seed=5):
        assert r.gravity_vector(q)[0] == 0.0


def _passive_rhs(r, with_momentum_integral=False):
    def f(t, x):
        q, dq = x[: r.n], x[r.n : 2 * r.n]
        ddq = np.linalg.solve(r.mass_matrix(q), -r.bias(q, dq))
        out = [dq, ddq]
        if with_momentum_integral:
            out.append([-r.G_N(q)])
        return np.concatenate(out)

    return f


@pytest.mark.parametrize("name", PRESETS)
def test_passive_swing_conserves_energy(name):
    r = robot(name)
    q0 = configuration(r, q_N=0.15, q_r=0.4)
    dq0 = np.linspace(-1.0, 1.0, r.n)
    sol = solve_ivp(
        _passive_rhs(r),
        (0, 2.0),
        np.r_[q0, dq0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    T0, V0 = r.energy(q0, dq0)
    scale = abs(T0) + abs(V0)
    drift = max(
        abs(sum(r.energy(x[: r.n], x[r.n :])) - (T0 + V0)) / scale
        for x in sol.sol(np.linspace(0, 2.0, 201)).T
    )
    assert drift <= 1e-9


@pytest.mark.parametrize("name", ["compass_disc", "torso_disc", "compass_gait"])
def test_momentum_derivative_is_minus_G_N(name):
    # sigma_N(t) - sigma_N(0) must equal the integral of -G_N (paper eq. MomentumDerivative).
    r = robot(name)
    q0 = np.zeros(r.n)
    q0[r.index("q_N")] = -0.2
    q0[r.index("q_r")] = -0.4
    dq0 = np.linspace(0.5, 1.5, r.n)
    sol = solve_ivp(
        _passive_rhs(r, True),
        (0, 1.0),
        np.r_[q0, dq0, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
    )
    s0 = r.momentum(q0, dq0)
    for x in sol.y.T:
        q, dq, integral = x[: r.n], x[r.n : 2 * r.n], x[-1]
        assert abs(r.momentum(q, dq) - s0 - integral) < 1e-9 * (1 + abs(s0))


def test_second_process_neither_derives_nor_compiles(tmp_path):
    robot("compass_disc")  # make sure the cache exists
    code = textwrap.dedent(
        """
        import sys, numpy as np, discwalker as dw
        r = dw.load_robot("compass_disc")
        r.mass_matrix(np.zeros(3)); r.bias(np.zeros(3), np.ones(3))
        k = r.kernels
        print("sympy" in sys.modules, sum(k.mass_matrix.stats.cache_misses.values()),
              sum(k.mass_matrix.stats.cache_hits.values()))
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env={**os.environ}
    ).stdout.split()
    assert out == ["False", "0", "1"], out


# pytest in a subprocess where ``import pinocchio`` raises ImportError
WITHOUT_PINOCCHIO = (
    "import sys; sys.modules['pinocchio'] = None; import pytest; "
    "sys.exit(pytest.main(['-p', 'no:cacheprovider', *sys.argv[1:]]))"
)


def test_only_the_pinocchio_comparisons_skip_without_it():
    tests = Path(__file__).parent
    files = [str(tests / "test_dynamics.py"), str(tests / "test_impact.py")]

    def pytest_run(*args, block):
        cmd = (
            [sys.executable, "-c", WITHOUT_PINOCCHIO] if block else [sys.executable, "-m", "pytest"]
        )
        res = subprocess.run(
            [*cmd, "-q", *args, *files], capture_output=True, text=True, cwd=tests.parent
        )
        return res.returncode, res.stdout

    def collected(block):
        rc, out = pytest_run("--collect-only", block=block)
        assert rc == 0, out
        return {ln for ln in out.splitlines() if "::" in ln}

    # every test is collected without Pinocchio (no module-level skip) ...
    ids = collected(block=True)
    assert ids == collected(block=False) and len(ids) > 20
    # ... the two comparisons skip, and a structure test of each module passes
    k = "against_pinocchio or matches_pinocchio or involutive or spd"
    rc, out = pytest_run("-rs", "-k", k, block=True)
    n_pin = sum("against_pinocchio" in i or "matches_pinocchio" in i for i in ids)
    assert rc == 0 and f"{2 * len(PRESETS)} passed, {n_pin} skipped" in out, out


def test_the_first_use_notice_sees_numbas_cache():
    """``load_generated`` says "compiling ... (first use only)" only when numba
    has no cached code of the module: its index files are in
    ``NUMBA_CACHE_DIR`` (where ``import discwalker`` points numba), not next
    to the source (the check looked only there, so the notice was printed on
    every run)."""
    from discwalker.dynamics import codegen

    r = robot("compass_gait")
    r.mass_matrix(np.zeros(r.n))  # compiled (or loaded) and cached now
    mod = r.kernels
    directory = Path(mod.__file__).parent
    assert os.environ.get("NUMBA_CACHE_DIR")
    assert codegen._numba_cached(mod.__name__, directory)
    assert not codegen._numba_cached(mod.__name__ + "_none", directory)
