"""Figures of walks and basins as a user meets them: ``walk_figures`` on a
bare Trajectory and its Robot (no app objects), the transient readable in
``states``, the per-step disc speed scaled to the walk after the first step,
titles that fit, and a basin map with a discrete colour bar and failures
coloured by reason."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.colors import BoundaryNorm, to_hex
from PIL import Image

from conftest import designed, robot
from discwalker.closedloop.loop import ClosedLoop
from discwalker.closedloop.trajectory import WalkStatus
from discwalker.control.controllers import PaperController
from discwalker.errors import InputError
from discwalker.viz import figures
from discwalker.viz.figures import basin_figure, walk_figures
from discwalker.viz.style import plt

STEPS = 7


@pytest.fixture(scope="module")
def from_rest():
    """compass_disc from the paper's start from rest (a 3-step transient, the
    first step's mean disc speed about -80 rad/s, later ones near 0)."""
    r = robot("compass_disc")
    g = designed("compass_disc", 12)
    loop = ClosedLoop(r, PaperController(r, g, beta0=4.5, gamma=0.35).blocks())
    x0 = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]
    tr = loop.simulate(x0, steps=STEPS)
    assert tr.status.ok and tr.n_steps == STEPS
    return r, g, tr


@pytest.fixture(scope="module")
def figs(from_rest):
    r, g, tr = from_rest
    out = walk_figures(tr, r, gait=g)
    yield out
    for f in out.values():
        plt.close(f)


def test_walk_figures_take_a_bare_trajectory_and_robot(from_rest, tmp_path):
    """No WalkRun, no gait: the documented library call writes the three
    figures (PNG and SVG) and returns their paths."""
    r, _, tr = from_rest
    files = walk_figures(tr, r, tmp_path)
    names = sorted(p.name for p in files)
    assert names == sorted(
        f"{n}.{e}" for n in ("states", "motion", "effort") for e in ("png", "svg")
    )
    for p in files:
        assert p.exists() and p.stat().st_size > 5_000
    with Image.open(tmp_path / "states.png") as im:
        w, h = im.size
        assert h > w  # three rows: the first steps and the per-step panel
        assert np.asarray(im.convert("L"), dtype=float).std() > 5
    with Image.open(tmp_path / "effort.png") as im:
        assert im.size[0] > im.size[1]


def test_without_out_the_figures_come_back(figs):
    assert set(figs) == {"states", "motion", "effort"}
    assert all(isinstance(f, plt.Figure) for f in figs.values())


def test_not_a_trajectory_is_refused(from_rest):
    r, g, tr = from_rest
    run = type("WalkRun", (), {"trajectory": tr, "plant": r})()
    with pytest.raises(InputError, match="traj has no 't'.*Trajectory"):
        walk_figures(run, r)
    with pytest.raises(InputError, match="robot"):
        walk_figures(tr, g)


def test_states_show_the_first_steps_and_every_impact_on_a_log_scale(from_rest, figs):
    r, g, tr = from_rest
    fig = figs["states"]
    series, per_step = fig.axes[:4], fig.axes[4]
    t5 = tr.steps[figures.FIRST_STEPS - 1].t_impact
    for a in series:
        assert a.get_xlim() == pytest.approx((tr.t[0], t5))
    assert per_step.get_yscale() == "log"
    lines = {ln.get_label(): ln for ln in per_step.get_lines()}
    b = lines["b / S range [-]"]
    expect = np.abs([s.y_minus[2] for s in tr.steps]) / g.s_range
    np.testing.assert_allclose(b.get_ydata(), np.maximum(expect, 1e-16))
    np.testing.assert_array_equal(b.get_xdata(), np.arange(STEPS))  # steps from 0
    # the paper's threshold is drawn, and the transient crosses it
    assert any(np.allclose(ln.get_ydata(), figures.PAPER_THRESHOLD) for ln in lines.values())
    assert expect[0] > figures.PAPER_THRESHOLD > expect[-1]


def test_states_without_a_gait_keep_b_in_its_unit(from_rest):
    r, _, tr = from_rest
    fig = walk_figures(tr, r)["states"]
    labels = [ln.get_label() for ln in fig.axes[4].get_lines()]
    assert "b [kg m^2/s]" in labels
    plt.close("all")


def test_per_step_disc_speed_is_scaled_to_the_steps_after_the_first(from_rest, figs):
    """The first step from rest (about -80 rad/s) does not set the scale: the
    later steps fill the panel, the first is marked at the edge with its
    value, the last value is written."""
    _, _, tr = from_rest
    w = np.array([s.mean_disc_speed for s in tr.steps])
    assert w[0] < -20 and np.abs(w[1:]).max() < 5
    a = figs["effort"].axes[3]
    lo, hi = a.get_ylim()
    assert lo > w[0] and lo <= w[1:].min() and hi >= max(w[1:].max(), 0.0)
    assert hi - lo < 0.2 * abs(w[0])
    texts = [t.get_text() for t in a.texts]
    assert any(t.startswith(f"step 0: {w[0]:.3g} rad/s (off scale)") for t in texts)
    assert any(t == f"last: {w[-1]:.3g} rad/s" for t in texts)


def test_friction_panel_labels_the_robots_mu_on_its_line_without_a_legend(from_rest, figs):
    r, _, _ = from_rest
    a = figs["effort"].axes[2]
    assert a.get_legend() is None
    mu = r.params.environment.friction
    assert any(t.get_text() == f"robot's mu = {mu:g}" for t in a.texts)
    assert a.get_ylim()[1] > mu


def test_a_long_failure_title_is_wrapped_inside_the_figure(from_rest):
    r, g, tr = from_rest
    failed = dataclasses.replace(
        tr,
        status=WalkStatus(
            ok=False,
            reason="fall: q_N stopped advancing (the robot falls backwards)",
            t=0.001382,
            step=0,
            code=34,
        ),
    )
    figs = walk_figures(failed, r, gait=g)
    for fig in figs.values():
        title = fig._suptitle
        assert "falls backwards" in title.get_text().replace("\n", " ")
        assert "\n" in title.get_text()
        fig.canvas.draw()
        box = title.get_window_extent(fig.canvas.get_renderer())
        page = fig.bbox
        assert box.x0 >= page.x0 and box.x1 <= page.x1 and box.y1 <= page.y1
    plt.close("all")


# ---- basin -----------------------------------------------------------------------


def basin_rows():
    """A 21 x 41 rest-start grid: invalid starts, slips, torque-limit
    failures, falls, converged runs (steps 3..6) and runs still walking."""
    xs, ys = np.linspace(-20, 0, 21), np.linspace(-45, -5, 41)
    rows = []
    for iy, y in enumerate(ys):
        for ix, x in enumerate(xs):
            row = {"ix": ix, "iy": iy, "code": None}
            if y > 2 * x + 5:
                row["status"] = "invalid"
            elif y < -35 + 0.3 * x:
                row.update(status="failed", code=32 if x < -10 else 36)
            elif y < -30:
                row.update(status="failed", code=34)
            elif x > -1:
                row["status"] = "walking"
            else:
                row.update(status="converged", converged_at=int(2 + (abs(y + 20) + abs(x + 8)) / 6))
            rows.append(row)
    return rows, (xs, ys)


def test_basin_map_has_a_discrete_colour_bar_and_failures_by_reason(tmp_path):
    rows, axes = basin_rows()
    fig = basin_figure(rows, axes, ("q_N_deg", "q_r_deg"), mode="rest", steps=20)
    conv = sorted({r["converged_at"] for r in rows if r["status"] == "converged"})
    assert conv == [2, 3, 4, 5]
    main, cbar = fig.axes[0], fig.axes[1]
    # the colour bar: one band per step count, integer tick labels, the steps
    # numbered from 0 as everywhere (docs/conventions.md)
    mappable = main.images[1]
    assert isinstance(mappable.norm, BoundaryNorm)
    np.testing.assert_allclose(mappable.norm.boundaries, [1.5, 2.5, 3.5, 4.5, 5.5])
    assert mappable.cmap.N == 4
    labels = [t.get_text() for t in cbar.get_yticklabels()]
    assert labels == ["2", "3", "4", "5"] and "0: the first" in cbar.get_ylabel()
    # converged shades are green, far from every failure colour (loses contact was
    # a cyan next to the converged teal)
    from matplotlib.colors import to_rgb

    from discwalker.viz.figures import FAILURE_CLASSES, WALKING

    others = [to_rgb(c) for _, _, c in FAILURE_CLASSES] + [to_rgb(WALKING[1])]
    shades = mappable.cmap(np.arange(mappable.cmap.N))[:, :3]
    gap = min(np.linalg.norm(np.subtract(a, b)) for a in shades for b in others)
    assert gap > 0.25, gap
    # the key: the classes present, with their counts, and the paper's start
    legend = fig.legends[0]
    keys = [t.get_text() for t in legend.get_texts()]
    count = {s: sum(r["status"] == s for r in rows) for s in ("invalid", "walking")}
    slips = sum(r["code"] == 32 for r in rows)
    torque = sum(r["code"] == 36 for r in rows)
    falls = sum(r["code"] == 34 for r in rows)
    assert keys == [
        f"invalid start ({count['invalid']})",
        f"walking, not converged ({count['walking']})",
        f"failed: slips ({slips})",
        f"failed: torque limit ({torque})",
        f"failed: falls ({falls})",
        "paper's start",
    ]
    colors = {
        t.get_text().split(" (")[0]: to_hex(h.get_facecolor())
        for t, h in zip(legend.get_texts()[:-1], legend.legend_handles[:-1], strict=True)
    }
    assert len(set(colors.values())) == len(colors)  # slip, torque limit, fall: distinct
    # nothing in the figure names a colour that is not there
    every_text = " ".join(t.get_text() for t in fig.findobj(plt.Text))
    assert "orange" not in every_text and "grey" not in every_text
    # the drawn classes are where the rows say
    cat = main.images[0].get_array()
    r0 = next(r for r in rows if r["code"] == 36)
    r1 = next(r for r in rows if r["code"] == 32)
    assert cat[r0["iy"], r0["ix"]] != cat[r1["iy"], r1["ix"]]
    plt.close(fig)
    files = basin_figure(
        rows, axes, ("q_N_deg", "q_r_deg"), tmp_path / "basin", mode="rest", steps=20
    )
    assert [p.suffix for p in files] == [".png", ".svg"]
    with Image.open(files[0]) as im:
        assert im.size[0] > 600 and im.size[1] > 500


def test_basin_cells_are_centred_on_the_grid_values():
    rows, (xs, ys) = basin_rows()
    fig = basin_figure(rows, (xs, ys), ("q_N_deg", "q_r_deg"), mode="rest", steps=20)
    x0, x1, y0, y1 = fig.axes[0].images[0].get_extent()
    assert (x0, x1) == pytest.approx((-20.5, 0.5)) and (y0, y1) == pytest.approx((-45.5, -4.5))
    plt.close(fig)


def test_basin_in_y_mode_has_no_star_and_one_converged_colour():
    xs, ys = np.linspace(-0.2, 0.2, 5), np.linspace(-1, 1, 4)
    rows = [
        {"ix": i, "iy": j, "status": "converged", "converged_at": 2}
        for j in range(len(ys))
        for i in range(len(xs))
    ]
    rows[0] = {"ix": 0, "iy": 0, "status": "failed", "code": 99, "converged_at": None}
    fig = basin_figure(rows, (xs, ys), ("h_r", "c"), mode="y", steps=10)
    keys = [t.get_text() for t in fig.legends[0].get_texts()]
    # one step count: a key entry (a colour bar with one tick said nothing)
    assert keys == ["converged at step 2 (19)", "failed: other (1)"] and len(fig.axes) == 1
    assert fig.axes[0].get_xlabel() == "h_r [rad]" and fig.axes[0].get_ylabel() == "c [rad/s]"
    plt.close(fig)


def test_per_step_scale_keeps_a_first_step_that_is_not_far_off():
    lo, hi, out = figures._robust_limits([-1.2, -1.0, -0.9, -0.9])
    assert out == [] and lo < -1.2 and hi >= 0.0
    lo, hi, out = figures._robust_limits([-100.0, -3.8, -1.26, -0.87])
    assert out == [0] and -5 < lo < -3.8 and hi >= 0.0
