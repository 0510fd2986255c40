"""Uneven ground: foothold heights per step (closedloop/terrain.py, the guard
``height - h[k]`` of ``_glue.py``), the ``terrain`` option and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from discwalker.app.experiment import Experiment, parse_terrain
from discwalker.app.scenario import build_scenario
from discwalker.closedloop import Terrain
from discwalker.errors import InputError


@pytest.fixture(scope="module")
def walk():
    sc = build_scenario(Experiment.from_values({"from_orbit": True, "motors": "ideal"}))
    return sc.model, sc.loop, sc.x0


def test_zero_heights_are_bit_identical_to_flat_ground(walk):
    _, loop, x0 = walk
    flat = loop.simulate(x0, steps=3, record=False)
    zero = loop.with_terrain(Terrain(np.zeros(3))).simulate(x0, steps=3, record=False)
    assert [s.t_impact for s in flat.steps] == [s.t_impact for s in zero.steps]
    for a, b in zip(flat.steps, zero.steps, strict=True):
        assert np.array_equal(a.x_minus, b.x_minus) and np.array_equal(a.x_plus, b.x_plus)
        assert b.terrain_height == 0.0


def test_a_step_up_lands_on_the_higher_foothold(walk):
    m, loop, x0 = walk
    dh = 0.003
    tr = loop.with_terrain(Terrain.single(dh, 1)).simulate(x0, steps=4)
    assert tr.status.ok, tr.status
    assert [s.terrain_height for s in tr.steps] == [0.0, dh, 0.0, 0.0]
    # the swing foot struck the foothold: its height above the stance ground line
    s = m.slope
    foot = m.point("swing_foot", tr.steps[1].x_minus[: m.n])
    assert foot[0] * np.sin(s) + foot[1] * np.cos(s) == pytest.approx(dh, abs=1e-9)
    assert tr.steps[1].period < tr.steps[0].period  # lands early


def test_terrain_spec_normal_law_is_seeded():
    a = parse_terrain("std=0.005,seed=3", 100)
    b = parse_terrain("std=0.005, seed=3", 100)
    assert np.array_equal(a.heights, b.heights) and a.heights.size == 100
    assert 0.003 < a.heights.std() < 0.007
    assert not np.any(parse_terrain("std=0,seed=1", 5).heights)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("std=-0.001", ">= 0"),
        ("std=abc", "number"),
        ("height=3", "expected"),
        ("seed=2", "std="),
    ],
)
def test_bad_terrain_specs(spec, match):
    with pytest.raises(InputError, match=match):
        parse_terrain(spec, 10)


def test_bad_terrain_files(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("0.001\nnope\n")
    with pytest.raises(InputError, match="line 2.*not a number"):
        parse_terrain(f"file={bad}", 2)
    short = tmp_path / "short.txt"
    short.write_text("# heights [m]\n0.001\n-0.002\n")
    assert parse_terrain(f"file={short}", 2).heights.tolist() == [0.001, -0.002]
    # shorter than the walk: flat past its end (the Terrain docstring, docs/terrain.md)
    t = parse_terrain(f"file={short}", 5)
    assert t.heights.tolist() == [0.001, -0.002] and t.height(4) == 0.0
    binary = tmp_path / "binary.dat"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(InputError, match="not a text file"):
        parse_terrain(f"file={binary}", 2)
    with pytest.raises(InputError, match="cannot read"):
        parse_terrain(f"file={tmp_path / 'missing.txt'}", 5)
    with pytest.raises(InputError, match="terrain"):
        Experiment.from_values({"terrain": f"file={bad}", "steps": 2})


def test_simulate_bad_terrain_exits_2_with_one_line(tmp_path):
    from test_cli import cli, one_line_error

    bad = tmp_path / "bad.txt"
    bad.write_text("0.001\n0.0x\n")
    for spec in (f"file={bad}", "std=-1"):
        res = cli("simulate", "--terrain", spec)
        assert one_line_error(res), res.stderr


def test_reference_extension_keeps_the_swing_foot_descending(walk):
    """The landing rule (docs/gait-design.md): past q_N^- the shape continues
    along its tangent, so the foot keeps going down; inside the step and over
    the tangent margin the references are the design's."""
    m, loop, _ = walk
    exp = Experiment.from_values({})
    g = exp.gait(m)
    qs = np.linspace(g.q_minus, g.q_minus + np.radians(8), 81)
    h = g.shape_ref(qs)[0][:, 0]
    heights = []
    for qN, hr in zip(qs, h, strict=True):
        q = np.zeros(m.n)
        q[m.index("q_N")] = qN
        q[m.shape_slice] = hr
        heights.append(m.swing_foot_height(q))
    assert np.all(np.diff(heights) < 0)
    inside = np.r_[
        np.linspace(g.q_plus - 0.999 * g.tangent_margin * g.width, g.q_plus, 7),
        np.linspace(g.q_plus, g.q_minus, 31),
        np.linspace(g.q_minus, g.q_minus + 0.999 * g.tangent_margin * g.width, 7),
    ]
    for a, b in zip(g.shape_ref(inside), g.shape_ref(inside, analytic=True), strict=True):
        assert np.array_equal(a, b)
    for a, b in zip(g.V(inside), g.V(inside, analytic=True), strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("ideal_ground", [False, True])
def test_paper_controller_recovers_from_a_step_down_of_one_percent_of_the_leg(ideal_ground):
    """A step down of 1% of the leg (6 mm), then flat ground: the paper's
    controller lands, re-converges to the orbit and walks 30 more steps, on
    the default ground (Coulomb friction mu = 0.8, every ground check on)
    and on the paper's pinned foot.  Before the speed reference levelled off
    past the step (docs/gait-design.md) the landing step slipped with mu = 0.8."""
    # the paper's ideal actuators, as docs/terrain.md
    values = {"from_orbit": True, "ideal_ground": ideal_ground, "motors": "ideal"}
    sc = build_scenario(Experiment.from_values(values))
    m, loop, x0 = sc.model, sc.loop, sc.x0
    dh = -0.01 * m.params.leg.length
    tr = loop.with_terrain(Terrain.single(dh, 1)).simulate(x0, steps=32, record=False)
    assert tr.status.ok, tr.status
    assert tr.steps[1].terrain_height == dh
    assert tr.steps[1].period > tr.steps[0].period  # it landed late, below
    ref = tr.steps[0].x_minus[1:]  # q_d drifts with the disc; the rest is periodic
    assert np.linalg.norm(tr.steps[-1].x_minus[1:] - ref) < 1e-6
    if not ideal_ground:
        mu = m.params.environment.friction
        assert max(s.required_friction for s in tr.steps) < mu


def test_tracked_speed_levels_off_past_the_step(walk):
    """Landing rule for V (gait.SPEED_SETTLE): C1 at the tangent margin, V'
    decays, V stays within V_e +- |V'_e| L; the numpy twin equals the
    compiled speed_at."""
    from discwalker.gait._kernels import speed_at

    m, _, _ = walk
    g = Experiment.from_values({}).gait(m)
    w, mt = g.width, g.tangent_margin
    data = g.pack()
    for qe, side in ((g.q_minus + mt * w, 1.0), (g.q_plus - mt * w, -1.0)):
        ve, dve = (a[0] for a in g.V(qe))
        q = qe + side * np.linspace(0.0, 0.3, 61)
        v, dv = g.V(q)
        assert v[0] == pytest.approx(ve) and dv[0] == pytest.approx(dve)
        assert np.all(np.abs(dv[1:]) <= np.abs(dv[:-1]))
        assert np.abs(dv[-1]) < 1e-3 * abs(dve)
        assert np.all(v >= 0.5 * ve) and np.all(np.abs(v - ve) <= abs(dve) * 0.02 * w + 1e-15)
        for qi, vi, dvi in zip(q, v, dv, strict=True):
            vc, dvc = speed_at(data, 0, qi)
            assert vc == pytest.approx(vi, rel=1e-13) and dvc == pytest.approx(dvi, rel=1e-12)
        # finite differences of the numpy twin
        h = 1e-7
        fd = (g.V(q[1:] + h)[0] - g.V(q[1:] - h)[0]) / (2 * h)
        assert np.allclose(fd, dv[1:], rtol=1e-6, atol=1e-9)


def test_step_limit_brackets_the_largest_surviving_step(walk):
    """Bisection of analysis/terrain.py: the surviving height walks, the failing one fails."""
    from discwalker.analysis.terrain import step_limit

    _, loop, x0 = walk
    lim = step_limit(loop, x0, "up", steps=8, h_max=0.016, resolution=1e-3)
    assert lim.height > 0 and lim.failing is not None
    assert abs(lim.failing - lim.height) <= 1e-3 + 1e-12
    ok = loop.with_terrain(Terrain.single(lim.height, 1)).simulate(x0, steps=8, record=False)
    bad = loop.with_terrain(Terrain.single(lim.failing, 1)).simulate(x0, steps=8, record=False)
    assert ok.status.ok and not bad.status.ok and lim.reason == bad.status.reason


def test_the_bisection_tries_its_bound_when_the_doubling_steps_over_it():
    # sizes survive below 0.083; the doubling from 0.002 reaches 0.064, then
    # 0.128 > x_max = 0.1: the bound itself is tried, so the limit is found
    # (it used to stop at 0.064, "survives every height tried")
    from discwalker.analysis.terrain import _bisect

    ok, bad, reason = _bisect(lambda x: (x < 0.083, "fails"), 0.1, 0.002, "height")
    assert bad is not None and ok < 0.083 <= bad and bad - ok <= 0.002 and reason == "fails"
    ok, bad, reason = _bisect(lambda x: (True, ""), 0.1, 0.002, "height")
    assert (ok, bad) == (0.1, None) and reason == "survives every height tried"
