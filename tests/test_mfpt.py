"""Mean first-passage time on rough ground (analysis/mfpt.py, app/mfpt.py,
``discwalker mfpt``): the Markov chain against Monte Carlo, flat ground, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import discwalker_cli
from discwalker.analysis.mfpt import Mesh, chain_mfpt, chain_rows, dh_nodes, multilinear
from discwalker.app.experiment import Experiment
from discwalker.app.mfpt import mfpt_study
from discwalker.errors import InputError


def test_chain_of_a_known_absorbing_walk():
    """Two transient states, each failing with probability p per step:
    lambda_2 = 1 - p, MFPT = 1/p; no failure: unbounded."""
    p = 0.05
    rows = [(0, [1, -1], [1 - p, p]), (1, [0, -1], [1 - p, p])]
    r = chain_mfpt(rows, 2, 0)
    assert r.lambda2 == pytest.approx(1 - p) and r.mfpt_steps == pytest.approx(1 / p)
    assert r.from_start == pytest.approx(1 / p)
    # a start that fails at once (probability 1/2), else joins the walk above
    rows3 = [*rows, (2, [0, -1], [0.5, 0.5])]
    r3 = chain_mfpt(rows3, 3, 2)
    assert r3.from_start == pytest.approx(1 + 0.5 / p) and r3.mfpt_steps == pytest.approx(1 / p)
    assert chain_mfpt([(0, [1], [1.0]), (1, [0], [1.0])], 2, 0).mfpt_steps == np.inf


def test_multilinear_weights_sum_to_one_and_reproduce_a_linear_function():
    """Tensor-product linear weights on an uneven 3-D box: non-negative, sum 1,
    reproduce any affine function (and the product x*y*z, multilinear) exactly;
    a point outside is projected onto the box and flagged."""
    rng = np.random.default_rng(3)
    nodes = (np.linspace(-1, 2, 4), np.linspace(0, 1, 6), np.linspace(-3, -1, 3))
    grid = np.stack(np.meshgrid(*nodes, indexing="ij"), axis=-1).reshape(-1, 3)
    f = 0.7 + grid @ np.array([1.5, -2.0, 0.25])
    g = grid[:, 0] * grid[:, 1] * grid[:, 2]
    for _ in range(50):
        p = [rng.uniform(e[0], e[-1]) for e in nodes]
        i, w, out = multilinear(nodes, p)
        assert not out and w.size <= 8 and np.all(w >= 0) and w.sum() == pytest.approx(1, abs=1e-14)
        assert w @ f[i] == pytest.approx(0.7 + np.dot(p, [1.5, -2.0, 0.25]), abs=1e-12)
        assert w @ g[i] == pytest.approx(p[0] * p[1] * p[2], abs=1e-12)
    i, w, out = multilinear(nodes, [5.0, 0.5, -2.0])  # outside along axis 0: onto the face
    assert out and w @ grid[i, 0] == pytest.approx(2.0) and w @ grid[i, 1] == pytest.approx(0.5)
    i, w, out = multilinear(nodes, [nodes[0][1], nodes[1][2], nodes[2][0]])  # a vertex: itself
    assert w.tolist() == [1.0] and grid[i[0]].tolist() == [nodes[0][1], nodes[1][2], -3.0]


def test_mesh_states_and_height_nodes():
    m = Mesh(3, ((0, 1), (-1, 1), (2, 3)), 0.002, 5)
    assert m.cells == 27 * 5
    for i in (0, 17, 134):
        *xs, dh = m.state(i)
        j = int(np.argmin(np.abs(m.dh_nodes()[0] - dh)))
        s, w, out = m.locate(xs, j)
        assert s.tolist() == [i] and w.tolist() == [1.0] and not out
    h, w = m.dh_nodes()
    assert w.sum() == pytest.approx(1) and h[2] == 0.0 and np.all(np.diff(h) > 0)
    h, w = dh_nodes(0.002, 24)
    assert w.sum() == pytest.approx(1) and h.min() < -4 * 0.002 * 0.9
    # the flat-ground start: a vertex at the middle height node
    st = m.start((0.5, 0.0, 2.5), 0.0)
    assert len(st) == 1 and m.state(st[0][0]) == (0.5, 0.0, 2.5, 0.0)
    # one vertex count per axis: every state is its own vertex, row-major
    a = Mesh((2, 5, 3), ((0, 1), (-1, 1), (2, 3)), 0.002, 5)
    assert a.per_axis == (2, 5, 3) and a.cells == 30 * 5
    assert [e.size for e in a.nodes()] == [2, 5, 3]
    for i in range(a.cells):
        *xs, dh = a.state(i)
        j = int(np.argmin(np.abs(a.dh_nodes()[0] - dh)))
        s, w, _ = a.locate(xs, j)
        assert s.tolist() == [i] and w.tolist() == [1.0]
    assert a.state(5 * (3 * 5 + 2) + 4)[:3] == (1.0, -1.0, 3.0)
    with pytest.raises(ValueError, match="2 vertex counts for 3 chart axes"):
        Mesh((2, 5), ((0, 1), (-1, 1), (2, 3)), 0.002, 5)


def _toy_chain(n, samples, box=2.5, band=2.5, a=0.5, std=1.0, split=6):
    """The 1-D toy walker x' = a x + d, d ~ N(0, std^2), failing when |x'| > band."""

    def step(x, d):
        v = a * x[0] + d
        return None if abs(v) > band else np.array([v])

    m = Mesh(n, ((-box, box),), std, samples)
    rows = chain_rows(m, range(m.cells), lambda c, dh: np.array(c), step, split)
    return chain_mfpt(rows, m.cells, m.start((0.0,), 0.0))


def test_toy_chain_converges_to_the_quadrature_mfpt():
    """x' = x/2 + d, d ~ N(0, 1), absorbed outside |x| <= 2.5.  Reference: the
    top eigenvalue of the integral operator on [-2.5, 2.5] by a 600-point
    Gauss-Legendre Nystrom quadrature (MFPT 38.23 steps).  The chain errs by
    about 2.7% at 9 vertices x 21 heights and 0.8% at 17 x 41 (0.2% at 33 x
    81); without the threshold split the height quadrature's error is 3% at
    17 x 41 (a threshold inside a bin moves the whole bin's probability)."""
    x, w = np.polynomial.legendre.leggauss(600)
    x, w = 2.5 * x, 2.5 * w
    K = w[None, :] * np.exp(-0.5 * (x[None, :] - 0.5 * x[:, None]) ** 2) / np.sqrt(2 * np.pi)
    ref = 1.0 / (1.0 - np.max(np.abs(np.linalg.eigvals(K))))
    assert ref == pytest.approx(38.23, abs=0.01)
    coarse, fine = _toy_chain(9, 21), _toy_chain(17, 41)
    e0, e1 = abs(coarse.mfpt_steps / ref - 1), abs(fine.mfpt_steps / ref - 1)
    assert e1 < 0.015 and e1 < 0.5 * e0, (coarse.mfpt_steps, fine.mfpt_steps, ref)
    assert abs(_toy_chain(17, 41, split=0).mfpt_steps / ref - 1) > 2 * e1
    assert fine.box_exit == 0.0 and fine.mfpt_box_exit_fails == fine.mfpt_steps
    assert fine.from_start == pytest.approx(fine.mfpt_steps, rel=0.05)


def test_landings_outside_the_box_are_counted():
    """A box narrower than the failure band: landings beyond it are projected
    (kept) and counted; counting them as failures bounds the MFPT from below."""
    r = _toy_chain(9, 21, box=1.5)
    assert 0 < r.box_exit < 1
    assert r.mfpt_box_exit_fails < r.mfpt_steps
    # the chain with exits as failures: about the toy walker absorbed at |x| > 1.5
    assert r.mfpt_box_exit_fails < _toy_chain(9, 21).mfpt_steps / 3


def test_markov_chain_mfpt_lies_in_the_monte_carlo_interval():
    """At 6 mm (1% of the leg; MFPT about 40 steps) with a coarse mesh (5
    vertices per axis of (b, c) times 11 height nodes, 275 states) the chain's
    MFPT lies in the 95% interval of 40 seeded walks from the orbit."""
    d = mfpt_study(Experiment.from_values({}), 0.006, mesh=5, samples=11, trials=40, cap=300)
    mc = d["monte_carlo"]
    assert mc["capped"] == 0 and mc["trials"] == 40
    assert 20 <= mc["mean"] <= 200
    lo, hi = mc["ci95"]
    assert lo <= d["mfpt_steps"] <= hi, d
    assert d["mesh_cells"] == 275 and 0 < d["lambda2"] < 1
    # the box: landings leaving it are rarer than falls; counted as falls they bound it below
    assert d["box_exit"] < 0.25 * (1 - d["lambda2"])
    assert d["mfpt_box_exit_fails"] <= d["mfpt_steps"]


def test_passive_compass_gait_mfpt_and_its_chart():
    """The passive walker (compass_gait from its limit cycle): the full
    pre-impact chart maps states back exactly, and its Monte Carlo walks
    fall on 0.5% rough ground and not on flat ground (its chain runs; at a
    mesh this coarse it is no estimate, see docs/terrain.md)."""
    from discwalker.analysis.mfpt import PassiveChart
    from discwalker.app.mfpt import Passive, _setup

    _, kind, loop, chart, x0 = _setup(Passive())
    assert kind == "passive" and isinstance(chart, PassiveChart)
    xm = loop.simulate(x0, steps=1, record=False).steps[0].x_minus
    z = chart.coords(xm)
    np.testing.assert_allclose(chart.state(z, 0.0), xm, atol=1e-12)
    x = chart.state(z, 0.004)  # the swing foot 4 mm up
    r = loop.plant
    assert r.swing_foot_height(x[: r.n]) == pytest.approx(0.004, abs=1e-12)
    d = mfpt_study(Passive(), 0.005, mesh=3, samples=4, trials=10, cap=100)
    assert d["controller"] == "passive" and d["mesh_cells"] == 3 * 4 * 3 * 4
    m = d["mesh"]  # its own mesh: per-axis vertices at the walks' quantiles (200 walks)
    assert m["per_axis"] == [3, 4, 3] and m["walks"] == 200 and m["simulations"] == 36 * 4 * 4
    for e, (a, b) in zip(m["nodes"], m["box"], strict=True):
        assert e[0] == a < 0.0 < b == e[-1] and np.all(np.diff(e) > 0)
    np.testing.assert_allclose(np.array(m["axes"]["M"]).T @ m["axes"]["M"], np.eye(3), atol=1e-12)
    # its chain in the 4-D chart is not converged at such meshes (docs/terrain.md): only run
    assert d["monte_carlo"]["capped"] < 10 and 0 <= d["lambda2"] <= 1
    flat = mfpt_study(Passive(), 0.0, mesh=3, samples=1, trials=2, cap=30)
    assert flat["mfpt_steps"] is None


def test_flat_ground_mfpt_of_a_stable_controller_is_unbounded():
    d = mfpt_study(Experiment.from_values({}), 0.0, mesh=3, samples=1, trials=2, cap=20)
    assert d["mfpt_steps"] is None and d["lambda2"] == 1.0


@pytest.mark.parametrize(
    "std, kw, match",
    [
        (-0.001, {}, ">= 0"),
        (float("nan"), {}, ">= 0"),
        (0.002, {"mesh": 2}, "too coarse"),
        (0.002, {"samples": 0}, "--samples >= 1"),
        (0.002, {"workers": 0}, "--workers 0"),
    ],
)
def test_bad_mfpt_input(std, kw, match):
    with pytest.raises(InputError, match=match):
        mfpt_study(Experiment.from_values({}), std, **kw)


def test_mfpt_cli_bad_input_exits_2_with_one_line():
    for args in (
        ["--terrain-std", "-1"],
        ["--terrain-std", "0.002", "--mesh", "1"],
        ["--terrain-std", "0.002", "--controller", "passive", "--kp", "3"],
    ):
        res = discwalker_cli("mfpt", *args)
        lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
        assert res.returncode == 2 and len(lines) == 1, res.stderr


def test_transitions_on_two_dask_workers_equal_the_serial_ones():
    """The chain's rows do not depend on where they are computed (each worker
    builds the walker once and reuses it across its chunks)."""
    from discwalker.app.mfpt import transitions

    exp = Experiment.from_values({})
    m = Mesh(3, ((-0.03, 0.03), (-0.02, 0.02)), 0.006, 3)
    assert transitions(exp, m, workers=2) == transitions(exp, m, workers=1)


def test_rectilinear_mesh_locates_points_and_reproduces_linear_functions():
    """Uneven per-axis vertices: every vertex is its own state, a point in a
    cell is split among that cell's vertices (found by bisection on the uneven
    nodes, checked against a brute-force search) and an affine function of
    the chart is reproduced exactly."""
    nodes = ([-1.0, -0.2, 0.0, 0.05, 2.0], [0.0, 0.9, 1.0], [-3.0, -1.0])
    m = Mesh.rectilinear(nodes, 0.002, 3)
    assert m.per_axis == (5, 3, 2) and m.box == ((-1.0, 2.0), (0.0, 1.0), (-3.0, -1.0))
    assert [e.tolist() for e in m.nodes()] == [list(e) for e in nodes]
    for i in range(m.cells):
        *xs, dh = m.state(i)
        j = int(np.argmin(np.abs(m.dh_nodes()[0] - dh)))
        s, w, _ = m.locate(xs, j)
        assert s.tolist() == [i] and w.tolist() == [1.0]
    rng = np.random.default_rng(5)
    a = np.array([1.5, -2.0, 0.25])
    for _ in range(40):
        p = np.array([rng.uniform(e[0], e[-1]) for e in nodes])
        s, w, out = m.locate(p, 1)
        pts = np.array([m.state(int(k))[:3] for k in s])
        assert not out and np.all(w >= 0) and w.sum() == pytest.approx(1, abs=1e-14)
        assert w @ (pts @ a) == pytest.approx(p @ a, abs=1e-12)
        for ax, e in enumerate(nodes):  # the cell holding p, by brute force
            k = max(k for k in range(len(e) - 1) if e[k] <= p[ax])
            assert set(pts[:, ax]) <= {e[k], e[k + 1]}
    with pytest.raises(ValueError, match="strictly increasing"):
        Mesh.rectilinear(([0.0, 0.0, 1.0], [0.0, 1.0]), 0.002, 3)
    with pytest.raises(ValueError, match="nodes span"):
        Mesh((2, 2), ((0, 1), (0, 2)), 0.002, 3, ((0.0, 1.0), (0.0, 1.0)))


def test_quantile_nodes_and_the_passive_vertex_rule():
    """Inner vertices at the states' quantiles (dense where they are dense),
    the ends the widened box around them and the orbit; too few states: even."""
    from discwalker.app.mfpt import BOX_WIDEN, passive_per_axis, quantile_nodes

    v = np.random.default_rng(1).exponential(1.0, 4000) + 0.5  # skewed, all > 0
    e = quantile_nodes(v, 9, q=0.01)
    lo, hi = 0.0, np.quantile(v, 0.99)  # the orbit's 0 is in the box
    assert e[0] == pytest.approx(lo - BOX_WIDEN * (hi - lo))
    assert e[-1] == pytest.approx(hi + BOX_WIDEN * (hi - lo))
    np.testing.assert_allclose(e[1:-1], np.quantile(v, np.linspace(0.01, 0.99, 9)[1:-1]))
    assert np.diff(e)[1] < np.diff(e)[-2]  # denser near the mode than in the tail
    even = quantile_nodes(v[:20], 9)
    np.testing.assert_allclose(np.diff(even), np.diff(even)[0])
    assert passive_per_axis(17) == (17, 8, 3) and passive_per_axis(49) == (49, 16, 3)


def test_singular_axes_of_the_passive_return_map():
    """The passive walker's mesh axes: orthonormal, the right singular vectors
    of its flat-ground return map's Jacobian, most stretched first: the map
    sends axis k to sigma_k times a unit vector (sigma_1 > 10 > 1 > sigma_3,
    the non-normality docs/terrain.md states; the eigenvalues have modulus < 1)."""
    from discwalker.analysis.mfpt import return_map_jacobian, singular_axes
    from discwalker.app.mfpt import Passive, _setup

    _, _, loop, chart, x0 = _setup(Passive())
    y0 = chart.coords(loop.simulate(x0, steps=1, record=False).steps[0].x_minus)
    centre, M, s = singular_axes(loop, chart, y0)
    J, eig, sv = return_map_jacobian(loop, chart, y0)
    np.testing.assert_allclose(centre, y0)
    np.testing.assert_allclose(M.T @ M, np.eye(3), atol=1e-12)
    assert np.all(np.diff(s) < 0) and s[0] > 10 and s[1] < 1 and s[2] < 0.01
    np.testing.assert_allclose(s, sv, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(J @ M, axis=0), s, rtol=1e-9)
    assert np.all(np.abs(eig) < 1)
