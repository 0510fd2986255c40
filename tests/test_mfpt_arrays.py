"""The MFPT chain's Python side on arrays (analysis/mfpt.py, ``VECTORIZED``):
every piece equals the state-by-state code it replaced, bit for bit (the
scalar functions stay the reference: ``multilinear``, ``Mesh.state``,
``PaperController.state_from_y``, ``PaperChart.state``, and the old loops
behind ``VECTORIZED = False``)."""

from __future__ import annotations

import numpy as np
import pytest

from discwalker.analysis import mfpt as MF
from discwalker.analysis.mfpt import Mesh, chain_rows, multilinear, multilinear_many


@pytest.fixture
def one_by_one():
    """The loops as they were (``VECTORIZED`` off) inside the block."""

    class Switch:
        def __enter__(self):
            MF.VECTORIZED = False

        def __exit__(self, *exc):
            MF.VECTORIZED = True

    yield Switch()
    MF.VECTORIZED = True


def _same(a, b):
    """Equal bit for bit, the same Python types too."""
    assert a == b
    assert [type(x) for x in a] == [type(x) for x in b]


def test_multilinear_many_is_multilinear_row_by_row():
    """Random points on an uneven 3-D grid (inside, outside along one or all
    axes, on vertices and faces): the same vertices, the same weights bit for
    bit after ``multilinear``'s ``w > 0`` mask, the same ``outside`` flags."""
    rng = np.random.default_rng(11)
    nodes = (np.linspace(-1, 2, 4), np.array([0.0, 0.1, 0.35, 0.8, 1.0]), np.linspace(-3, -1, 3))
    P = np.column_stack([rng.uniform(e[0] - 0.5, e[-1] + 0.5, 400) for e in nodes])
    P[:40] = [[rng.choice(e) for e in nodes] for _ in range(40)]  # vertices
    P[40:60, 1] = nodes[1][2]  # on a face
    P[60:70] = [5.0, -7.0, 9.0]  # outside along every axis
    I, W, out = multilinear_many(nodes, P)
    assert I.shape == W.shape == (len(P), 8)
    for k, p in enumerate(P):
        i, w, o = multilinear(nodes, p)
        keep = W[k] > 0
        assert I[k][keep].tolist() == i.tolist()
        assert W[k][keep].tobytes() == w.tobytes()
        assert bool(out[k]) == o
    assert out.sum() > 100 and (~out).sum() > 100


def test_mesh_states_and_locate_many_are_state_and_locate():
    """``Mesh.states`` is ``Mesh.state`` for every cell (a regular and a
    rectilinear mesh), ``locate_many`` is ``locate`` row by row."""
    rng = np.random.default_rng(5)
    for m in (
        Mesh(4, ((0.0, 1.0), (-1.0, 1.0)), 0.003, 7),
        Mesh.rectilinear(([0.0, 0.2, 1.0], [-1.0, 0.5, 0.7, 1.0], [2.0, 3.0]), 0.002, 3),
    ):
        S = m.states(range(m.cells))
        assert [tuple(r) for r in S.tolist()] == [m.state(i) for i in range(m.cells)]
        C = np.column_stack([rng.uniform(a - 0.2, b + 0.2, 50) for a, b in m.box])
        j = rng.integers(0, m.n_dh, 50)
        Js, Ws, out = m.locate_many(C, j)
        for k in range(50):
            s, w, o = m.locate(C[k], int(j[k]))
            keep = Ws[k] > 0
            assert Js[k][keep].tolist() == s.tolist() and Ws[k][keep].tobytes() == w.tobytes()
            assert bool(out[k]) == o


def _toy(split=6, box=1.5):
    """A 2-D toy walker ``y' = A y + (d, d/3)``, failing when ``|y'| > 2``;
    no state at the highest foothold for ``y_0 > 0.5`` (a ``ValueError``)."""
    A = np.array([[0.5, 0.2], [-0.1, 0.6]])

    def step(x, d):
        v = A @ np.asarray(x) + np.array([d, d / 3])
        return None if np.max(np.abs(v)) > 2.0 else v

    def state(c, dh):
        if dh > 2.0 and c[0] > 0.5:
            raise ValueError("no landing")
        return np.array(c, dtype=float)

    m = Mesh(5, ((-box, box), (-box, box)), 1.0, 9)
    return m, lambda: chain_rows(m, range(m.cells), state, step, split)


def test_toy_chain_rows_and_entries_are_the_loops_bit_for_bit(one_by_one):
    """The 2-D toy chain (failures, bisected thresholds, landings outside the
    box, states without a landing): the rows on arrays are the loops' rows,
    entry for entry, bit for bit, with the same types; so are the chain's
    matrix entries, failure and box-exit sums (``_chain_entries``), and the
    chain's deterministic results."""
    for split in (6, 0):
        m, rows_of = _toy(split)
        new = rows_of()
        with one_by_one:
            old = rows_of()
        assert [r[0] for r in new] == [r[0] for r in old]
        for a, b in zip(new, old, strict=True):
            for x, y in zip(a[1:], b[1:], strict=True):
                _same(x, y)
        assert any(r[1] == [-1] for r in new)  # a state with no landing
        assert any(any(r[3]) for r in new)  # landings outside the box
        assert any(-1 in r[1] and len(set(r[1])) > 1 for r in new)  # thresholds
        e_new = MF._chain_entries(new, m.cells)
        e_old = MF._chain_entries_one_by_one(new, m.cells)
        for x, y in zip(e_new, e_old, strict=True):
            assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
        start = m.start((0.0, 0.0), 0.0)
        c_new = MF.chain_mfpt(new, m.cells, start)
        with one_by_one:
            c_old = MF.chain_mfpt(old, m.cells, start)
        # the eigen-solver (ARPACK) starts from a random vector: lambda_2 to round-off only
        assert c_new.from_start == c_old.from_start
        assert c_new.failure_fraction == c_old.failure_fraction
        assert c_new.failing_states == c_old.failing_states
        assert c_new.mfpt_steps == pytest.approx(c_old.mfpt_steps, rel=1e-10)


@pytest.fixture(scope="module")
def walker():
    from discwalker.analysis.mfpt import AxesChart
    from discwalker.app.experiment import Experiment
    from discwalker.app.mfpt import _setup

    _, _, loop, chart, x0 = _setup(Experiment.from_values({}))
    y0 = chart.coords(loop.simulate(x0, steps=1, record=False).steps[0].x_minus)
    return loop, chart, AxesChart(chart, y0, np.diag([0.15, 0.08]))


def test_paper_chart_states_are_state_row_by_row(walker):
    """The paper's controller: ``PaperController.states_from_y`` is
    ``state_from_y`` row by row (random ``y`` with shape errors too), and
    ``PaperChart.states`` / ``AxesChart.states`` are their ``state`` row by
    row, bit for bit; a height the reference shape never reaches gives a
    row not valid, where ``state`` raises."""
    _, chart, ax = walker
    ctrl = chart.section.ctrl
    nr = ctrl.model.n_shape
    rng = np.random.default_rng(2)
    Y = rng.normal(0, 0.05, (30, 2 * nr + 2))
    qN = chart.landing(0.004)[0]
    Q, DQ = ctrl.states_from_y(Y, qN, q_d=0.3)
    for k, y in enumerate(Y):
        q, dq = ctrl.state_from_y(y, qN, q_d=0.3)
        assert q.tobytes() == Q[k].tobytes() and dq.tobytes() == DQ[k].tobytes()
    U = rng.uniform(-1.2, 1.2, (40, 2))
    dh = rng.choice([-0.01, -0.003, 0.0, 0.004, 0.5], 40)
    for c in (chart, ax):
        C = ax.centre + U @ ax.M.T if c is chart else U  # (b, c) about the orbit, or u
        X, valid = c.states(C, dh)
        assert valid.sum() >= 20 and (~valid).sum() >= 3
        for k in range(len(C)):
            if not valid[k]:
                with pytest.raises(ValueError, match="no landing"):
                    c.state(C[k], float(dh[k]))
                assert np.isnan(X[k]).all()
                continue
            assert c.state(C[k], float(dh[k])).tobytes() == X[k].tobytes()


def test_walker_chain_rows_are_the_loops_bit_for_bit(walker, one_by_one):
    """The paper's controller on a 3 x 3 x 5 mesh (std 9 mm, compiled
    batches): the chain's rows on arrays are the state-by-state rows bit for
    bit, and the chain's matrix entries too."""
    loop, _, ax = walker
    m = Mesh(3, ((-1.0, 1.0), (-1.0, 1.0)), 0.009, 5)
    new = MF.transition_rows(loop, ax, m, range(m.cells), workers=2)
    with one_by_one:
        old = MF.transition_rows(loop, ax, m, range(m.cells), workers=2)
    assert new == old
    for a, b in zip(new, old, strict=True):
        for x, y in zip(a[1:], b[1:], strict=True):
            _same(x, y)
    assert sum(-1 in r[1] and len(set(r[1])) > 1 for r in new) >= 3  # thresholds bisected
    e_new = MF._chain_entries(new, m.cells)
    e_old = MF._chain_entries_one_by_one(old, m.cells)
    for x, y in zip(e_new, e_old, strict=True):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
