"""The two MFPT estimates apply the same failure checks: a one-step
simulation of the chain (analysis/mfpt.one_step) from a walk's pre-impact
state fails exactly where the walk does, and the Monte Carlo count of a walk
that fails at an impact (analysis/mfpt_walks)."""

from __future__ import annotations

import numpy as np
import pytest

from discwalker.analysis.mfpt import monte_carlo, one_step
from discwalker.app.mfpt import Passive, _setup
from discwalker.closedloop.layout import FAILURES, IMPACT_FAILURES
from discwalker.closedloop.terrain import Terrain

STD = 0.004  # 0.4% of the compass gait's 1 m leg (docs/terrain.md's refinement point)


@pytest.fixture(scope="module")
def passive():
    _, _, loop, chart, x0 = _setup(Passive())
    return loop, chart, x0


def _walk(loop, x0, seed, cap=100):
    ter = Terrain.normal(STD, seed, cap)
    return ter.heights, loop.with_terrain(ter).simulate(x0, steps=cap, record=False)


def test_a_walk_that_fails_at_a_scuffing_impact(passive):
    """Seed 6: the passive walker's fourth impact strikes with the legs nearly
    together (a scuff onto a foothold about level with the stance foot) and
    the impulse leaves the friction cone.  The walk records that impact as its
    last step (status.step is already the next index); the one-step simulation
    from the state before it fails there too, and from the step before that
    reproduces the walk's next pre-impact state."""
    loop, chart, x0 = passive
    h, tr = _walk(loop, x0, 6)
    assert tr.status.code == FAILURES["impact_slip"][0] and tr.status.code in IMPACT_FAILURES
    assert tr.status.step == 4 and len(tr.steps) == 4
    last = tr.steps[-1]
    assert last.x_minus[0] < 0.05  # q_r: the legs nearly together
    mu = loop.plant.params.environment.friction
    assert abs(last.impulse[0]) > mu * last.impulse[1]
    xs = [s.x_minus for s in tr.steps]
    assert one_step(loop, chart, xs[2], float(h[3])) is None
    np.testing.assert_allclose(
        one_step(loop, chart, xs[1], float(h[2])), chart.coords(xs[2]), atol=1e-8
    )
    # the Monte Carlo count: it fell on step 4 (the step its failed impact closes)
    mc, _ = monte_carlo(loop, chart, x0, STD, trials=1, cap=100, seed=6)
    assert mc.steps.tolist() == [4.0]


def test_one_step_fails_exactly_where_the_walks_fail(passive):
    """Every step of 12 seeded walks (impact and stance failures among them):
    the one-step simulation from step j's pre-impact state onto foothold j+1
    fails iff the walk fails on step j+1, and else lands on the walk's state."""
    loop, chart, x0 = passive
    codes, checked = set(), 0
    for seed in range(12):
        h, tr = _walk(loop, x0, seed)
        xs = [s.x_minus for s in tr.steps]
        st = tr.status
        # index of the step that failed: the one its failed impact closes, or the one in progress
        bad = None if st.ok else (st.step - 1 if st.code in IMPACT_FAILURES else st.step)
        codes.add(st.code)
        last = min(len(xs), len(h)) - 2 if bad is None else bad - 1
        for j in range(last + 1):
            z = one_step(loop, chart, xs[j], float(h[j + 1]))
            checked += 1
            if j + 1 == bad:
                assert z is None, (seed, j)
            else:
                np.testing.assert_allclose(z, chart.coords(xs[j + 1]), atol=1e-8)
    assert checked > 100 and codes & IMPACT_FAILURES and codes - IMPACT_FAILURES - {0}


def test_the_passive_return_map_is_strongly_non_normal(passive):
    """The chain's flat-ground return map at the orbit (one-step simulations in
    the chart (q_r, dq_r, dq_N)) has the eigenvalues the passive-cycle search
    found by its own Newton Jacobian (analysis/passive.py), but singular
    values spread over four decades: the map stretches one direction ~30x
    in one step and is nearly blind to another (docs/terrain.md)."""
    from discwalker.analysis.mfpt import return_map_jacobian
    from discwalker.analysis.passive import find_passive_cycle

    loop, chart, x0 = passive
    y0 = chart.coords(loop.simulate(x0, steps=1, record=False).steps[0].x_minus)
    _, eig, sv = return_map_jacobian(loop, chart, y0)
    ref = find_passive_cycle(loop.plant).eigenvalues
    np.testing.assert_allclose(np.sort(np.abs(eig)), np.sort(np.abs(ref)), rtol=1e-4)
    assert np.max(np.abs(eig)) < 0.6 and sv[0] > 20 and sv[-1] < 0.01


def test_the_censored_mfpt_estimator_is_the_mle_with_garwoods_interval():
    """``censored_mfpt``: falls / steps walked; without censoring the plain mean;
    the interval is scipy's chi-square quantiles (Garwood), asymmetric, and
    covers the true mean of seeded geometric first passages about 95% of the
    time, censored at a cap or not (the z = 1.96 interval it replaced had no
    upper end when every walk was capped, and a symmetric one otherwise)."""
    import numpy as np
    from scipy.stats import chi2

    from discwalker.analysis.mfpt_walks import censored_mfpt

    m, (lo, hi) = censored_mfpt([3, 5, 10], [False, False, False])
    assert m == 6.0 and lo < m < hi and hi - m > m - lo  # skewed like the counts
    assert lo == 2 * 18 / chi2.ppf(0.975, 8) and hi == 2 * 18 / chi2.ppf(0.025, 6)
    m, (lo, hi) = censored_mfpt([3, 100, 100], [False, True, True])
    assert m == 203.0 and np.isfinite(hi)
    m, (lo, hi) = censored_mfpt([100, 100], [True, True])
    assert m == np.inf and hi == np.inf and lo == 2 * 200 / chi2.ppf(0.975, 2)
    rng = np.random.default_rng(7)
    p, cap, n, runs = 1 / 25, 40, 30, 400
    hit = 0
    for _ in range(runs):
        t = rng.geometric(p, n).astype(float)
        c = t > cap
        t[c] = cap
        _, (lo, hi) = censored_mfpt(t, c)
        hit += lo <= 1 / p <= hi
    assert 0.92 <= hit / runs <= 0.98, hit / runs


def test_the_compiled_batch_is_the_one_step_simulation(passive):
    """closedloop/batch.one_steps runs the chain's one-step simulations in one
    compiled call: on the states and next footholds of 12 seeded walks (stance
    and impact failures among them) it fails exactly where one_step fails and
    lands on the same chart point (the same data, integration and event
    location: to round-off), on 1 thread and on 2."""
    from discwalker.analysis.mfpt import batch_steps

    loop, chart, x0 = passive
    X, D = [], []
    for seed in range(12):
        h, tr = _walk(loop, x0, seed)
        for j in range(min(len(tr.steps), len(h) - 1)):
            X.append(tr.steps[j].x_minus)
            D.append(float(h[j + 1]))
    X, D = np.array(X), np.array(D)
    ref = [one_step(loop, chart, x, d) for x, d in zip(X, D, strict=True)]
    for workers in (1, 2):
        got = batch_steps(loop, chart, workers)(X, D)
        assert [g is None for g in got] == [r is None for r in ref]
        for g, r in zip(got, ref, strict=True):
            if r is not None:
                np.testing.assert_allclose(g, r, rtol=0, atol=1e-12)
    assert sum(r is None for r in ref) >= 3 and len(ref) > 100


def test_the_batched_chain_rows_are_the_walk_by_walk_rows():
    """The paper's controller on a 3 x 3 x 5 mesh (std 9 mm): the chain's rows
    from compiled batches (every landing, then every bisection round of every
    failure threshold, each one batch) equal those of one walk at a time."""
    from discwalker.analysis.mfpt import AxesChart, Mesh, chain_rows, transition_rows
    from discwalker.app.experiment import Experiment

    _, _, loop, chart, x0 = _setup(Experiment.from_values({}))
    flat = loop.simulate(x0, steps=1, record=False)
    y0 = chart.coords(flat.steps[0].x_minus)
    ax = AxesChart(chart, y0, np.diag([0.15, 0.08]))
    m = Mesh(3, ((-1.0, 1.0), (-1.0, 1.0)), 0.009, 5)
    new = transition_rows(loop, ax, m, range(m.cells), workers=2)
    old = chain_rows(m, range(m.cells), ax.state, lambda x, d: one_step(loop, ax, x, d))
    assert [r[0] for r in new] == [r[0] for r in old]
    for a, b in zip(new, old, strict=True):
        assert a[1] == b[1] and a[3] == b[3]
        np.testing.assert_allclose(a[2], b[2], rtol=0, atol=1e-12)
    # thresholds were bisected: rows where some next heights land and some fail
    assert sum(-1 in r[1] and len(set(r[1])) > 1 for r in new) >= 3


# shared=False below runs sim._batch.run_batch, no command's path: it hands the
# cfunc no_sample to run_hybrid, which numba types as a first-class function
# and, when it compiles it (a cold cache), notes as experimental
@pytest.mark.filterwarnings("ignore:First-class function type feature is experimental")
def test_the_switching_walks_are_the_old_walks_to_their_tolerance():
    """The chain's one-step walks step onto the law's switching surfaces
    (``batch.SWITCHING``: the shape's tangent margins, the envelope's start and
    end) instead of crawling through the jumps of the commanded accelerations.
    On the states of a 3 x 3 mesh x 5 next heights of the paper's controller
    (std 9 mm): the same walks fail, and the landings agree with a reference
    of the old integration at a tolerance 100 times tighter (1e-11, which no
    switching code touches) as closely as the old integration's own at the
    chain's 1e-9: to a few 1e-6 of the coordinates, far below a mesh cell."""
    from discwalker.analysis.mfpt import AxesChart, Mesh
    from discwalker.app.experiment import Experiment
    from discwalker.closedloop.batch import RTOL, one_steps

    _, _, loop, chart, x0 = _setup(Experiment.from_values({}))
    y0 = chart.coords(loop.simulate(x0, steps=1, record=False).steps[0].x_minus)
    ax = AxesChart(chart, y0, np.diag([0.15, 0.08]))
    m = Mesh(3, ((-1.0, 1.0), (-1.0, 1.0)), 0.009, 5)
    nxt, _ = m.dh_nodes()
    X, D = [], []
    for i in range(m.cells):
        *xs, dh = m.state(i)
        try:
            x = ax.state(xs, dh)
        except ValueError:
            continue
        X += [x] * nxt.size
        D += list(nxt)
    X, D = np.array(X), np.array(D)
    assert RTOL == 1e-9
    ref, ok_ref, _ = one_steps(loop, X, D, switching=False, rtol=1e-11, atol=1e-11)
    old, ok_old, _ = one_steps(loop, X, D, switching=False)
    new, ok_new, _ = one_steps(loop, X, D, switching=True, workers=2)
    assert (ok_new == ok_ref).all() and (ok_old == ok_ref).all()
    assert 0 < ok_ref.sum() < len(X)  # some fail, some land
    e_old = np.abs(old[ok_ref] - ref[ok_ref]).max(axis=1)
    e_new = np.abs(new[ok_ref] - ref[ok_ref]).max(axis=1)
    print(
        f"landing error against 1e-11: old max {e_old.max():.2e} median {np.median(e_old):.2e}, "
        f"switching max {e_new.max():.2e} median {np.median(e_new):.2e}"
    )
    assert e_new.max() < 1e-5 and np.median(e_new) <= np.median(e_old)
    assert e_new.max() <= 2 * e_old.max()
    # a state's next heights share one integration (batch.SHARED, the default
    # above): the same walks as one integration each, bit for bit
    sep, ok_sep, code_sep = one_steps(loop, X, D, switching=True, shared=False)
    _, _, code_new = one_steps(loop, X, D, switching=True)
    np.testing.assert_array_equal(new, sep)
    assert (ok_sep == ok_new).all() and (code_sep == code_new).all()


def test_the_batch_calls_the_integrator_without_literal_arguments():
    """numba compiles a jitted call with a literal int or bool argument as a
    specialization of its own: ``run_batch``'s ``run_hybrid(..., 1, ...,
    False, ...)`` compiled a second integrator (11 s of CPU) next to the one
    a walk from Python uses.  Read from the source, so that a warm compile
    cache cannot hide it."""
    import ast
    import inspect

    from discwalker.sim import _batch

    calls = [
        n
        for n in ast.walk(ast.parse(inspect.getsource(_batch)))
        if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "run_hybrid"
    ]
    assert calls
    for c in calls:
        literal = [
            a for a in c.args if isinstance(a, ast.Constant) and type(a.value) in (int, bool)
        ]
        assert not literal, ast.unparse(literal[0])
