"""Figures of gaits, walks and analyses; every axis carries its unit.

Length: about 570 lines, one function per figure the application writes
(design, walk states, motion and effort, basin, gains, robustness) and the
axis helpers they share; each figure is short.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import COLORS, RC, figure, plt, save, sparse_ticks
from .walk_plot import WalkPlot, walk_plot, write_walk_figures


def design_figure(gait, stem):
    """One page on a designed gait: shape, V, S, disc speed, torques, clearance
    against q_N.  Writes ``stem.png``/``.svg``; returns the paths."""
    s = gait.info["series"]
    qN = np.degrees(s["q_N"])
    fig, ax = figure(
        2,
        3,
        f"gait of {gait.robot_name}: step angle "
        f"{gait.info['step_angle_deg']:.3g} deg, period {gait.period:.3f} s, "
        f"speed {gait.info['speed']:.3f} m/s",
    )
    names = gait.shape_coordinates
    h = np.degrees(np.array(s["h_r"]))
    for j, n in enumerate(names):
        ax[0, 0].plot(qN, h[:, j], color=COLORS[j], label=n)
    ax[0, 0].set(xlabel="q_N [deg]", ylabel="h_r_ref [deg]", title="shape")
    ax[0, 0].legend()
    ax[0, 1].plot(qN, s["V"], color=COLORS[0])
    ax[0, 1].set(xlabel="q_N [deg]", ylabel="V [rad/s]", title="speed reference")
    ax[0, 2].plot(qN, s["S"], color=COLORS[0])
    ax[0, 2].set(xlabel="q_N [deg]", ylabel="S [kg m^2/s]", title="momentum reference")
    ax[1, 0].plot(qN, s["disc_speed"], color=COLORS[1])
    ax[1, 0].axhline(gait.mean_disc_speed, color="k", lw=0.8, ls="--", label="time mean")
    ax[1, 0].set(xlabel="q_N [deg]", ylabel="disc speed [rad/s]", title="disc (absolute)")
    ax[1, 0].legend()
    u = np.array(s["u"])
    for j, n in enumerate([c for c in gait.coordinates if c != "q_N"]):
        ax[1, 1].plot(qN, u[:, j], color=COLORS[j], label=f"u on {n}")
    ax[1, 1].set(xlabel="q_N [deg]", ylabel="torque [N m]", title="nominal torques")
    ax[1, 1].legend()
    ax[1, 2].plot(qN, 1e3 * np.array(s["clearance"]), color=COLORS[2])
    ax[1, 2].axhline(0, color="k", lw=0.8)
    ax[1, 2].set(xlabel="q_N [deg]", ylabel="swing foot height [mm]", title="clearance")
    return save(fig, stem)


Y_LABELS = {
    "paper": ("h_r [rad]", "dh_r/dt [rad/s]", "b [kg m^2/s]", "c [rad/s]"),
    "hzd": ("q_r error [rad]", "dq_r error [rad/s]", "q_d error [rad]", "dq_d error [rad/s]"),
    "time": ("q_r error [rad]", "dq_r error [rad/s]", "q_N error [rad]", "dq_N error [rad/s]"),
}
Y_NAMES = {
    "paper": ("h_r [rad]", "dh_r [rad/s]", "b / S range [-]", "c [rad/s]"),
    "hzd": ("q_r error [rad]", "dq_r error [rad/s]", "q_d error [rad]", "dq_d error [rad/s]"),
    "time": ("q_r error [rad]", "dq_r error [rad/s]", "q_N error [rad]", "dq_N error [rad/s]"),
}
#: The first steps shown in detail in ``states`` (the transient from rest).
FIRST_STEPS = 5
#: The paper's convergence threshold on |h_r|, |dh_r|, |c| and |b| / S range.
PAPER_THRESHOLD = 1e-3


def _wrapped(title: str, width_in: float, fontsize: float = 11.0) -> str:
    """``title`` broken between words into as few lines as fit a figure
    ``width_in`` inches wide (measured with the figure font, 5 % margins),
    the lines about equally long, so that long failure messages are not
    clipped."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextToPath

    measure = TextToPath().get_text_width_height_descent
    prop = FontProperties(size=fontsize)
    words = title.split()
    # a line's width is the sum of its words' and spaces' (each measured once:
    # the kerning across a space is far below the 5 % margins)
    sizes = {w: measure(w, prop, ismath=False)[0] for w in set(words)}
    space = measure("a a", prop, ismath=False)[0] - 2 * measure("a", prop, ismath=False)[0]

    def width(text):
        parts = text.split(" ")
        return sum(sizes[w] for w in parts) + space * (len(parts) - 1)

    def greedy(room):
        lines: list[str] = []
        for word in words:
            if lines and width(f"{lines[-1]} {word}") <= room:
                lines[-1] = f"{lines[-1]} {word}"
            else:
                lines.append(word)
        return lines

    room = 0.9 * width_in * 72.0  # points
    lines = greedy(room)
    if len(lines) > 1:  # balance: the narrowest room that needs no more lines
        lo, hi = room / len(lines), room
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if len(greedy(mid)) > len(lines) else (lo, mid)
        lines = greedy(hi)
    return "\n".join(lines)


def _broken(w, *cols):
    """Copies of the series with NaN between pre- and post-impact points, so
    lines are not drawn across the jumps of the impact map."""
    t = w.t
    jump = np.nonzero(t[1:] == t[:-1])[0] + 1
    return [np.insert(np.asarray(c, dtype=float), jump, np.nan) for c in cols]


def _shade_impacts(ax, w, t_max=None):
    for t in w.t_impact:
        if t_max is None or t <= t_max:
            ax.axvline(t, color="0.75", lw=0.5, zorder=0)


def _robust_limits(values, include_zero=True):
    """y-limits of a per-step series that leave out a first step far outside
    the others (the transient from rest: more than the others' span beyond
    them); returns ``(lo, hi, indices outside the limits)``."""
    v = np.asarray(values, dtype=float)
    rest = v[1:] if v.size >= 3 else v
    lo, hi = float(np.min(rest)), float(np.max(rest))
    if include_zero:
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    span = max(hi - lo, 1e-12)
    if v.size >= 3 and lo - span <= v[0] <= hi + span:
        lo, hi = min(lo, float(v[0])), max(hi, float(v[0]))
    pad = 0.08 * (hi - lo) if hi > lo else max(1e-3, 0.1 * abs(hi))
    lo, hi = lo - pad, hi + pad
    outside = [i for i, x in enumerate(v) if not lo <= x <= hi]
    return lo, hi, outside


def walk_figures(
    traj,
    robot,
    out=None,
    *,
    gait=None,
    s_range: float | None = None,
    title: str | None = None,
    workers=None,
    formats=("png", "svg"),
):
    """Figures of a controlled walk (like the paper's, and more).

    ``traj``: a :class:`~discwalker.closedloop.trajectory.Trajectory` (its
    ``controller`` names the coordinates drawn); ``robot``: the plant it was
    simulated with (a :class:`~discwalker.dynamics.robot.Robot`); ``gait``
    (optional): the nominal :class:`~discwalker.gait.gait.Gait`, which adds
    the references ``V(q_N)`` and ``S(q_N)`` to ``motion`` and gives
    ``s_range`` (the range of ``S`` [kg m^2/s], the scale of the paper's
    threshold on ``b``; may be given alone).

    * ``states``: the controller's coordinates (for the paper's law
      ``h_r, dh_r, b, c``) during the first :data:`FIRST_STEPS` steps, and
      below, their size at every impact on a log scale with the paper's
      threshold (1e-3; ``|b| / S range`` for ``b``), so the transient and the
      whole walk are both readable; (not drawn for a passive walk);
    * ``motion``: ``q_N``, ``dq_N`` against time, the phase portrait
      ``(q_N, dq_N)`` (with ``V(q_N)``), ``sigma_N`` (against ``S(q_N)``);
    * ``effort``: disc speed, torques (saturation shaded), the friction the
      ground must supply (with the robot's coefficient), and the mean disc
      speed per step, scaled to the steps after the first (a first step far
      off the scale is marked at the edge with its value), its last value
      labelled.

    ``out`` (a directory): writes ``states``, ``motion``, ``effort`` as PNG
    and SVG (or the given ``formats``) there and returns the paths (drawn by ``workers``, a
    :class:`~discwalker.viz.workers.FigureWorkers`, where given: one
    figure per process).  ``out=None``: returns the matplotlib figures
    ``{"states": fig, "motion": fig, "effort": fig}`` (for a notebook).
    ``title``: the figures' title (default: robot, controller and how the
    walk ended; long titles are wrapped).
    """
    if out is not None:
        return write_walk_figures(
            traj,
            robot,
            out,
            gait=gait,
            s_range=s_range,
            title=title,
            workers=workers,
            formats=formats,
        )
    w = walk_plot(traj, robot, gait=gait, s_range=s_range, title=title)
    return {name: walk_figure(w, name) for name in w.names}


def walk_figure(w: WalkPlot, name: str):
    """One figure of a walk (``states``, ``motion`` or ``effort``)."""
    draw = {
        "states": _states_figure,
        "motion": _motion_figure,
        "effort": _effort_figure,
        "estimation": _estimation_figure,
    }[name]
    with plt.rc_context(RC):
        return draw(w)


def save_walk_figure(w: WalkPlot, name: str, out: Path, formats=("png", "svg")) -> list[Path]:
    """Draw one figure of a walk and write it to ``out/name.png`` and ``.svg``
    (or the given ``formats``)."""
    return save(walk_figure(w, name), Path(out) / name, formats)


def _states_figure(w):
    t, kind, nr = w.t, w.kind, w.n_shape
    fig = _new_figure(w.title, size=(6.8, 7.2))
    gs = fig.add_gridspec(3, 2, height_ratios=(1.0, 1.0, 1.15))
    axes = [fig.add_subplot(gs[i, j]) for i in range(2) for j in range(2)]
    sparse_ticks(axes)
    n_first = min(FIRST_STEPS, w.n_steps)
    t_first = float(w.t_impact[n_first - 1]) if w.n_steps > FIRST_STEPS else float(t[-1])
    keep = t <= t_first
    for k, (a, lab) in enumerate(zip(axes, Y_LABELS[kind], strict=True)):
        cols = range(k * nr, (k + 1) * nr) if k < 2 else [2 * nr + k - 2]
        for j, c in enumerate(cols):
            a.plot(t[keep], w.y[keep, c], color=COLORS[j])
        _shade_impacts(a, w, t_first)
        a.set(xlabel="t [s]", ylabel=lab)
        if t_first > float(t[0]):  # equal ends: a singular axis (matplotlib warns)
            a.set_xlim(float(t[0]), t_first)
    span = "the whole walk" if w.n_steps <= FIRST_STEPS else f"the first {n_first} steps"
    axes[0].set_title(f"{span} (grey: impacts)", loc="left", fontsize=9)
    a = fig.add_subplot(gs[2, :])
    sparse_ticks([a])
    if w.n_steps:
        Y = np.abs(w.y_minus)
        steps = np.arange(w.n_steps)  # 0-based, as everywhere (docs/conventions.md)
        names = Y_NAMES[kind]
        comps = [Y[:, :nr].max(axis=1), Y[:, nr : 2 * nr].max(axis=1), Y[:, 2 * nr], Y[:, -1]]
        if kind == "paper" and w.s_range:
            comps[2] = comps[2] / w.s_range
        elif kind == "paper":
            names = names[:2] + ("b [kg m^2/s]",) + names[3:]
        for j, (v, n) in enumerate(zip(comps, names, strict=True)):
            a.semilogy(steps, np.maximum(v, 1e-16), "o-", ms=3, lw=1.0, color=COLORS[j], label=n)
        if kind == "paper":
            a.axhline(PAPER_THRESHOLD, color="k", lw=0.8, ls="--")
            a.annotate(
                "paper's threshold",
                xy=(1.0, PAPER_THRESHOLD),
                xycoords=("axes fraction", "data"),
                xytext=(-4, 3),
                textcoords="offset points",
                ha="right",
                va="bottom",
                fontsize=7,
            )
        a.set_ylim(bottom=max(1e-16, a.get_ylim()[0]))
        a.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    else:
        a.text(0.5, 0.5, "no completed step", ha="center", va="center", transform=a.transAxes)
    a.set(
        xlabel="step (0: the first)", ylabel="|value| at impact", title="every step, at its impact"
    )
    return fig


def _estimation_figure(w):
    """The state estimator's error against the true state: the angles' and
    the velocities' errors over the walk, and per step their RMS (solid) and
    largest absolute value (dashed)."""
    t, E = w.t, w.est_err
    n = E.shape[1] // 2
    names = list(w.coordinates) or [f"q{i}" for i in range(n)]
    fig, ax = figure(2, 2, None, size=(6.8, 5.2))
    _suptitle(fig, w.title)
    for j in range(n):
        ax[0, 0].plot(t, E[:, j], color=COLORS[j % len(COLORS)], lw=0.7, label=names[j])
        ax[0, 1].plot(t, E[:, n + j], color=COLORS[j % len(COLORS)], lw=0.7, label="d" + names[j])
    ax[0, 0].set(xlabel="t [s]", ylabel="estimate - true [rad]", title="angles")
    ax[0, 1].set(xlabel="t [s]", ylabel="estimate - true [rad/s]", title="velocities")
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].legend(fontsize=7)
    steps = np.arange(1, len(w.est_rms) + 1)
    for k, (a, unit) in enumerate(((ax[1, 0], "rad"), (ax[1, 1], "rad/s"))):
        if len(steps):
            for j in range(n):
                c = COLORS[j % len(COLORS)]
                a.semilogy(steps, np.maximum(w.est_rms[:, k * n + j], 1e-12), "-", color=c, lw=1)
                a.semilogy(steps, np.maximum(w.est_max[:, k * n + j], 1e-12), "--", color=c, lw=0.8)
        a.set(xlabel="step", ylabel=f"per step [{unit}]", title="RMS (solid), largest (dashed)")
    _shade_impacts(ax[0, 0], w)
    _shade_impacts(ax[0, 1], w)
    return fig


def _step_pieces(w):
    """``[(k, slice), ...]``: the dense series cut at the impacts (each impact
    instant is twice in the series, pre- and post-impact), step ``k`` from 0;
    the lone post-impact point after a walk's last impact is left out."""
    t = w.t
    jump = np.nonzero(t[1:] == t[:-1])[0] + 1
    bounds = [0, *jump.tolist(), len(t)]
    pairs = zip(bounds[:-1], bounds[1:], strict=True)
    return [(k, slice(a, b)) for k, (a, b) in enumerate(pairs) if b - a > 1]


def _per_step_panel(a, w, values, ylabel):
    """``values`` against the time since each step began, one line per step,
    coloured from the first (light) to the last (dark): over many steps a
    time plot is a sawtooth; overlaid, the steps show how the walk settles."""
    pieces = _step_pieces(w)
    last = max(len(pieces) - 1, 1)
    cmap = plt.get_cmap("viridis_r")
    for k, sl in pieces:
        tt = w.t[sl] - w.t[sl][0]
        label = f"step {k}" if k in (0, len(pieces) - 1) else None
        a.plot(tt, values[sl], color=cmap(0.15 + 0.85 * k / last), lw=0.9, label=label)
    a.set(xlabel="time since the step began [s]", ylabel=ylabel)
    if pieces:
        a.legend(fontsize=7)


def _motion_figure(w):
    qN, dqN = w.q_N, w.dq_N
    fig, ax = figure(2, 2, None, size=(6.8, 5.2))
    _suptitle(fig, w.title)
    _per_step_panel(ax[0, 0], w, np.degrees(qN), "q_N [deg]")
    ax[0, 0].set_title("each step (0: the first)", loc="left", fontsize=9)
    _per_step_panel(ax[0, 1], w, dqN, "dq_N [rad/s]")
    bq, bdq, bsig = _broken(w, qN, dqN, w.sigma)
    ax[1, 0].plot(np.degrees(bq), bdq, color=COLORS[0], lw=0.8, label="walk")
    ax[1, 1].plot(np.degrees(bq), bsig, color=COLORS[0], lw=0.8, label="sigma_N (plant)")
    if w.q_ref is not None:
        qs = np.degrees(w.q_ref)
        ax[1, 0].plot(qs, w.V_ref, color=COLORS[1], lw=1.6, label="V(q_N)")
        ax[1, 1].plot(qs, w.S_ref, color=COLORS[1], lw=1.6, label="S(q_N)")
        if w.sigma_offset:
            ax[1, 1].plot(
                qs,
                w.S_ref + w.sigma_offset,
                color=COLORS[3],
                lw=1.0,
                ls="--",
                label="S + final offset",
            )
    ax[1, 0].set(xlabel="q_N [deg]", ylabel="dq_N [rad/s]", title="phase portrait")
    ax[1, 0].legend()
    ax[1, 1].set(xlabel="q_N [deg]", ylabel="momentum [kg m^2/s]", title="sigma_N vs S")
    ax[1, 1].legend()
    return fig


def _effort_figure(w):
    t = w.t
    fig, ax = figure(2, 2, None, size=(6.8, 5.2))
    _suptitle(fig, w.title)
    wd = w.disc_speed if w.disc_speed is not None else np.zeros_like(t)
    ax[0, 0].plot(t, wd, color=COLORS[1], label="absolute")
    if w.dq_d is not None:
        ax[0, 0].plot(t, w.dq_d, color=COLORS[5], lw=0.7, label="relative dq_d")
    ax[0, 0].set(xlabel="t [s]", ylabel="disc speed [rad/s]")
    ax[0, 0].legend()
    for j, c in enumerate(w.u_names):
        ax[0, 1].plot(t, w.u[:, j], color=COLORS[j], label=f"u on {c}")
    if w.saturated.any():
        ax[0, 1].fill_between(
            t,
            0,
            1,
            where=w.saturated,
            color="0.6",
            alpha=0.3,
            transform=ax[0, 1].get_xaxis_transform(),
            label="saturated",
        )
    ax[0, 1].set(xlabel="t [s]", ylabel="torque [N m]")
    ax[0, 1].legend()
    a = ax[1, 0]
    mu = np.abs(w.grf[:, 0]) / np.maximum(w.grf[:, 1], 1e-9)
    robot_mu = w.friction
    a.plot(t, mu, color=COLORS[2])
    a.axhline(robot_mu, color="k", ls="--", lw=0.8)
    top = max(1.15 * robot_mu, float(np.percentile(mu, 99.5)) * 1.05 if mu.size else 0.0)
    a.set_ylim(0.0, top)
    a.annotate(  # a label on the line, not a legend over it
        f"robot's mu = {robot_mu:g}",
        xy=(1.0, robot_mu),
        xycoords=("axes fraction", "data"),
        xytext=(-3, 2),
        textcoords="offset points",
        ha="right",
        va="bottom",
        fontsize=7,
        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1},
    )
    a.set(xlabel="t [s]", ylabel="|F_t| / F_n [-]", title="friction needed")
    a = ax[1, 1]
    a.set(xlabel="step (0: the first)", ylabel="mean disc speed [rad/s]", title="per step")
    if w.n_steps:
        k = np.arange(w.n_steps)  # 0-based, as everywhere (docs/conventions.md)
        v = w.mean_disc_speed
        lo, hi, clipped = _robust_limits(v)
        a.plot(k, np.clip(v, lo, hi), "o-", ms=3, color=COLORS[1], label="mean disc speed")
        a.set_ylim(lo, hi)
        a.axhline(0.0, color="0.5", lw=0.6)
        for i in clipped:
            edge = hi if v[i] > hi else lo
            a.plot([k[i]], [edge], "^" if v[i] > hi else "v", ms=7, color=COLORS[1], clip_on=False)
            a.annotate(
                f"step {k[i]}: {v[i]:.3g} rad/s (off scale)",
                xy=(k[i], edge),
                xytext=(8, 3 if v[i] < lo else -3),
                textcoords="offset points",
                fontsize=7,
                va="bottom" if v[i] < lo else "top",
            )
        a.annotate(
            f"last: {v[-1]:.3g} rad/s",
            xy=(k[-1], float(np.clip(v[-1], lo, hi))),
            xytext=(-4, 6 if v[-1] <= 0.5 * (lo + hi) else -12),
            textcoords="offset points",
            ha="right",
            fontsize=7,
        )
    else:
        a.text(0.5, 0.5, "no completed step", ha="center", va="center", transform=a.transAxes)
    return fig


def _new_figure(title, size):
    """An empty styled figure (constrained layout) with a wrapped title."""
    with plt.rc_context(RC):
        fig = plt.figure(figsize=size, layout="constrained")
    _suptitle(fig, title)
    return fig


def _suptitle(fig, title):
    if title:
        fig.suptitle(_wrapped(title, fig.get_figwidth()), fontsize=11)


#: Failure classes of the basin map: name, failure codes
#: (:data:`discwalker.closedloop.layout.CODES`), colour.
FAILURE_CLASSES = (
    ("failed: slips", (22, 32), "#8c564b"),
    ("failed: torque limit", (36,), "#6a4c93"),
    ("failed: falls", (33, 34, 35), "#3b3b3b"),
    ("failed: loses contact", (21, 23, 31), "#17becf"),
    ("failed: disc speed limit", (37,), "#d1495b"),
    ("failed: singular", (11, 12, 24), "#c7519c"),
    ("failed: other", (), "#9a9a9a"),
)
INVALID = ("invalid start", "#e6e6e6")
#: a converged cell when all converged at one step (else shades of green by step)
CONVERGED = "#2ca02c"
WALKING = ("walking, not converged", "#e8a33d")


def _failure_class(row) -> int:
    """Index in :data:`FAILURE_CLASSES` of a failed run's row."""
    code = row.get("code")
    for i, (_, codes, _) in enumerate(FAILURE_CLASSES):
        if code in codes:
            return i
    return len(FAILURE_CLASSES) - 1


def _cell_edges(values) -> list[float]:
    """``[first, last]`` edges of cells centred on the grid ``values``."""
    v = np.asarray(values, dtype=float)
    half = 0.5 * (v[-1] - v[0]) / (len(v) - 1) if len(v) > 1 else 0.5
    return [float(v[0] - half), float(v[-1] + half)]


def basin_figure(rows, axes, axis_names, stem=None, *, mode: str, steps: int, title=None):
    """Map of a basin sweep: the step at which each run converged (a discrete
    colour bar, one colour per step count), runs still walking but not
    converged, failures coloured by their reason (slip, torque limit, fall,
    lost contact, disc speed limit, singular, other: :data:`FAILURE_CLASSES`)
    and invalid starts; the key lists only the classes present, with their
    counts; the paper's start is marked when ``mode = "rest"``.

    ``rows``: one dict per run with ``ix``, ``iy``, ``status`` (``converged``,
    ``walking``, ``failed`` or ``invalid``), ``converged_at`` (0-based step)
    and, for failures, ``code``; ``axes = (xs, ys)`` the grid values (cell
    centres), ``axis_names`` their names; ``mode`` ``"rest"`` or ``"y"``;
    ``steps`` the steps per run; ``title`` replaces the basin's title (the
    push-recovery map of :mod:`discwalker.app.pushes`).  ``stem``: writes
    ``stem.png``/``.svg`` and returns the paths; ``None``: returns the
    matplotlib figure.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    xs, ys = axes
    conv = np.full((len(ys), len(xs)), np.nan)
    cat = np.full((len(ys), len(xs)), np.nan)
    classes = [INVALID, WALKING] + [(n, c) for n, _, c in FAILURE_CLASSES]
    counts = dict.fromkeys(range(len(classes)), 0)
    n_conv = 0
    for r in rows:
        i, j = r["iy"], r["ix"]
        if r["status"] == "converged":
            conv[i, j] = r["converged_at"]  # 0-based, as everywhere
            n_conv += 1
            continue
        c = {"invalid": 0, "walking": 1}.get(r["status"])
        if c is None:
            c = 2 + _failure_class(r)
        cat[i, j] = c
        counts[c] += 1
    xname, yname = axis_names
    units = {
        "q_N_deg": "q_N [deg]",
        "q_r_deg": "q_r [deg]",
        "h_r": "h_r [rad]",
        "dh_r": "dh_r [rad/s]",
        "b": "b [kg m^2/s]",
        "c": "c [rad/s]",
        "phase": "phase of the step at the push [-]",
        "impulse": "horizontal hip impulse [N s] (+: forward)",
    }
    with plt.rc_context(RC):
        fig, ax = figure(1, 1, None, size=(6.6, 5.6))
        _suptitle(fig, title or f"basin of attraction ({mode} starts, {steps} steps)")
        a = ax[0, 0]
        a.grid(False)
        ext = _cell_edges(xs) + _cell_edges(ys)
        a.imshow(
            cat,
            origin="lower",
            extent=ext,
            aspect="auto",
            interpolation="nearest",
            cmap=ListedColormap([c for _, c in classes]),
            norm=BoundaryNorm(np.arange(len(classes) + 1) - 0.5, len(classes)),
        )
        handles = []
        if n_conv:
            lo, hi = int(np.nanmin(conv)), int(np.nanmax(conv))
            n = hi - lo + 1
            # greens: no failure class is green (a converged cell never looks like one)
            shades = plt.get_cmap("Greens")(np.linspace(0.35, 0.95, n)) if n > 1 else [CONVERGED]
            norm = BoundaryNorm(np.arange(lo, hi + 2) - 0.5, n)
            im = a.imshow(
                conv,
                origin="lower",
                extent=ext,
                aspect="auto",
                interpolation="nearest",
                cmap=ListedColormap(shades),
                norm=norm,
            )
            if n == 1:  # one step count: a key entry, not a colour bar with one tick
                handles.append(
                    Patch(
                        facecolor=CONVERGED,
                        edgecolor="0.4",
                        label=f"converged at step {lo} ({n_conv})",
                    )
                )
            else:
                label = f"converged at step (0: the first; {n_conv} runs)"
                cb = fig.colorbar(im, ax=a, label=label)
                if n <= 12:
                    cb.set_ticks(np.arange(lo, hi + 1))
                else:
                    cb.locator = MaxNLocator(nbins=10, integer=True)
                    cb.update_ticks()
                cb.minorticks_off()
                cb.ax.tick_params(which="minor", length=0)
        for c, (name, color) in enumerate(classes):
            if counts[c]:
                handles.append(
                    Patch(facecolor=color, edgecolor="0.4", label=f"{name} ({counts[c]})")
                )
        if mode == "rest":
            x_lo, x_hi = sorted(ext[:2])
            y_lo, y_hi = sorted(ext[2:])
            if x_lo <= -10 <= x_hi and y_lo <= -20 <= y_hi:
                (star,) = a.plot([-10], [-20], "r*", ms=12, mec="k", mew=0.6, ls="none")
                star.set_label("paper's start")
                handles.append(star)
        a.set(xlabel=units.get(xname, xname), ylabel=units.get(yname, yname))
        if handles:
            fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
    if stem is None:
        return fig
    return save(fig, stem)


def gains_figure(study, stem):
    """Spectral radius of the closed-form Poincare map against each gain."""
    labels = {
        "gamma_over_beta0": "gamma / beta0 [1/(kg^2 m^4 s)]",
        "beta0": "beta0 [1/s] (gamma/beta0 fixed)",
        "kp": "Kp [1/s^2]",
        "kv": "Kv [1/s]",
    }
    base = study["base"]
    mark = {
        "gamma_over_beta0": base["gamma"] / base["beta0"],
        "beta0": base["beta0"],
        "kp": base["kp"],
        "kv": base["kv"],
    }
    # where the run's gains came from (the study's gamma_source: Experiment.gamma)
    source = {
        "given": "the given gains",
        "scaling rule": "the default gains, gamma by the scaling rule",
        "paper": "the paper's gains",
    }.get(study.get("gamma_source"), "the run's gains")
    fig, ax = figure(
        2,
        2,
        f"spectral radius of the Poincare map ({source}: {study['base_spectral_radius']:.3f})",
    )
    for a, (name, d) in zip(ax.ravel(), study["studies"].items(), strict=True):
        a.semilogx(d["values"], d["spectral_radius"], "o-", ms=3, color=COLORS[0])
        a.axhline(1.0, color=COLORS[1], lw=0.8, ls="--", label="unit circle")
        a.axvline(mark[name], color="k", lw=0.8, ls=":", label=source.replace("the ", "", 1))
        roots = [r["value"] for r in study.get("thresholds", {}).get(name, [])]
        if roots:
            a.plot(roots, [1.0] * len(roots), "x", color="k", ms=6, label="threshold")
        a.set(xlabel=labels[name], ylabel="spectral radius [-]")
        a.legend()
    return save(fig, stem)


def robustness_figure(rmap, stem):
    """Share of random plant-error draws that keep walking, gamma x error level."""
    fig, ax = figure(
        1,
        1,
        f"walking from rest for {rmap['steps']} steps ({rmap['draws']} seeded draws per cell)",
        size=(6.0, 4.2),
    )
    a = ax[0, 0]
    g, lv = np.array(rmap["gammas"]), 100 * np.array(rmap["levels"])
    im = a.pcolormesh(
        np.arange(len(g) + 1) - 0.5,
        np.arange(len(lv) + 1) - 0.5,
        np.array(rmap["success"]),
        cmap="RdYlGn",
        vmin=0,
        vmax=1,
    )
    a.set_xticks(range(len(g)), [f"{v:.3g}" for v in g])
    a.set_yticks(range(len(lv)), [f"{v:.0f}" for v in lv])
    a.set(
        xlabel="gamma [1/(kg^2 m^4 s^2)] (beta0 = 4.5 1/s)", ylabel="parametric error level [+- %]"
    )
    fig.colorbar(im, ax=a, label="fraction walking")
    return save(fig, stem)
