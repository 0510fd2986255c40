"""Figures of gaits, walks and analyses; every axis carries its unit."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import COLORS, figure, save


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
    names = [c for c in gait.coordinates if c not in ("q_d", "q_N")]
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


def _broken(tr, *cols):
    """Copies of the series with NaN between pre- and post-impact points, so
    lines are not drawn across the jumps of the impact map."""
    t = tr.t
    jump = np.nonzero(t[1:] == t[:-1])[0] + 1
    return [np.insert(np.asarray(c, dtype=float), jump, np.nan) for c in cols]


def _shade_impacts(ax, tr):
    for s in tr.steps:
        ax.axvline(s.t_impact, color="0.75", lw=0.5, zorder=0)


def walk_figures(run, out, title=None):
    """Figures of a controlled walk (like the paper's, and more):

    ``states``: the controller's coordinates against time (for the paper's law
    ``h_r, dh_r, b, c``); ``motion``: ``q_N``, ``dq_N`` against time, the phase
    portrait ``(q_N, dq_N)`` with ``V(q_N)``, ``sigma_N`` against ``S(q_N)``;
    ``effort``: disc speed, torques (saturation shaded) and the friction the
    ground must supply.  Returns the written paths."""
    tr, r, g = run.trajectory, run.plant, run.gait
    kind = run.experiment["controller"]
    title = title or f"{r.name}, {kind} controller: {tr.status.message}"
    t = tr.t
    nr = r.n_shape
    files = []
    fig, ax = figure(2, 2, title)
    labels = Y_LABELS[kind]
    for k, (a, lab) in enumerate(zip(ax.ravel(), labels, strict=True)):
        cols = range(k * nr, (k + 1) * nr) if k < 2 else [2 * nr + k - 2]
        for j, c in enumerate(cols):
            a.plot(t, tr.y[:, c], color=COLORS[j])
        _shade_impacts(a, tr)
        a.set(xlabel="t [s]", ylabel=lab)
    files += save(fig, Path(out) / "states")

    qN, dqN = tr.q[:, -1], tr.dq[:, -1]
    sigma = np.array([r.momentum(q, dq) for q, dq in zip(tr.q, tr.dq, strict=True)])
    fig, ax = figure(2, 2, title)
    ax[0, 0].plot(t, np.degrees(qN), color=COLORS[0])
    ax[0, 0].set(xlabel="t [s]", ylabel="q_N [deg]")
    ax[0, 1].plot(t, dqN, color=COLORS[0], label="dq_N")
    ax[0, 1].plot(t, g.V(qN)[0], color=COLORS[1], lw=0.8, ls="--", label="V(q_N)")
    ax[0, 1].set(xlabel="t [s]", ylabel="dq_N [rad/s]")
    ax[0, 1].legend()
    qs = np.linspace(g.q_plus, g.q_minus, 200)
    bq, bdq, bsig = _broken(tr, qN, dqN, sigma)
    ax[1, 0].plot(np.degrees(bq), bdq, color=COLORS[0], lw=0.8, label="walk")
    ax[1, 0].plot(np.degrees(qs), g.V(qs)[0], color=COLORS[1], lw=1.6, label="V(q_N)")
    ax[1, 0].set(xlabel="q_N [deg]", ylabel="dq_N [rad/s]", title="phase portrait")
    ax[1, 0].legend()
    ax[1, 1].plot(np.degrees(bq), bsig, color=COLORS[0], lw=0.8, label="sigma_N (plant)")
    ax[1, 1].plot(np.degrees(qs), g.S(qs)[0], color=COLORS[1], lw=1.6, label="S(q_N)")
    final_offset = tr.steps[-1].sigma_offset if tr.steps else 0.0
    if final_offset:
        ax[1, 1].plot(
            np.degrees(qs),
            g.S(qs)[0] + final_offset,
            color=COLORS[3],
            lw=1.0,
            ls="--",
            label="S + final offset",
        )
    ax[1, 1].set(xlabel="q_N [deg]", ylabel="momentum [kg m^2/s]", title="sigma_N vs S")
    ax[1, 1].legend()
    files += save(fig, Path(out) / "motion")

    fig, ax = figure(2, 2, title)
    wd = tr.dq @ r.disc_row() if r.has_disc else np.zeros_like(t)
    ax[0, 0].plot(t, wd, color=COLORS[1], label="absolute")
    if r.has_disc:
        ax[0, 0].plot(t, tr.dq[:, 0], color=COLORS[5], lw=0.7, label="relative dq_d")
    ax[0, 0].set(xlabel="t [s]", ylabel="disc speed [rad/s]")
    ax[0, 0].legend()
    for j, c in enumerate(r.coordinates[:-1]):
        ax[0, 1].plot(t, tr.u[:, j], color=COLORS[j], label=f"u on {c}")
    if tr.saturated.any():
        ax[0, 1].fill_between(
            t,
            0,
            1,
            where=tr.saturated,
            color="0.6",
            alpha=0.3,
            transform=ax[0, 1].get_xaxis_transform(),
            label="saturated",
        )
    ax[0, 1].set(xlabel="t [s]", ylabel="torque [N m]")
    ax[0, 1].legend()
    mu = np.abs(tr.grf[:, 0]) / np.maximum(tr.grf[:, 1], 1e-9)
    ax[1, 0].plot(t, mu, color=COLORS[2])
    ax[1, 0].axhline(r.params.environment.friction, color="k", ls="--", lw=0.8, label="robot's mu")
    ax[1, 0].set(xlabel="t [s]", ylabel="|F_t| / F_n [-]", title="friction needed")
    ax[1, 0].legend()
    k = np.arange(1, tr.n_steps + 1)
    ax[1, 1].plot(
        k,
        [s.mean_disc_speed for s in tr.steps],
        "o-",
        ms=3,
        color=COLORS[1],
        label="mean disc speed",
    )
    ax[1, 1].set(xlabel="step", ylabel="mean disc speed [rad/s]", title="per step")
    files += save(fig, Path(out) / "effort")
    return files


def basin_figure(rows, axes, axis_names, stem, *, mode: str, steps: int):
    """Map of a basin sweep: steps to converge (colour), failures and invalid
    starts (grey shades), the paper's start marked when it lies on the map.

    ``rows``: one dict per run with ``ix``, ``iy``, ``status`` and
    ``converged_at``; ``axes = (xs, ys)`` the grid values, ``axis_names`` their
    names; ``mode`` ``"rest"`` or ``"y"``; ``steps`` the steps per run."""
    from matplotlib.colors import ListedColormap

    xs, ys = axes
    conv = np.full((len(ys), len(xs)), np.nan)
    cat = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        if r["status"] == "converged":
            conv[r["iy"], r["ix"]] = r["converged_at"] + 1
        elif r["status"] == "walking":
            cat[r["iy"], r["ix"]] = 2
        elif r["status"] == "failed":
            cat[r["iy"], r["ix"]] = 1
        else:
            cat[r["iy"], r["ix"]] = 0
    xname, yname = axis_names
    units = {
        "q_N_deg": "q_N [deg]",
        "q_r_deg": "q_r [deg]",
        "h_r": "h_r [rad]",
        "dh_r": "dh_r [rad/s]",
        "b": "b [kg m^2/s]",
        "c": "c [rad/s]",
    }
    fig, ax = figure(
        1,
        1,
        f"basin of attraction ({mode} starts, {steps} steps)",
        size=(6.4, 4.8),
    )
    a = ax[0, 0]
    ext = [xs[0], xs[-1], ys[0], ys[-1]]
    a.imshow(
        cat,
        origin="lower",
        extent=ext,
        aspect="auto",
        interpolation="nearest",
        cmap=ListedColormap(["#f0f0f0", "#9a9a9a", "#e8a33d"]),
        vmin=0,
        vmax=2,
    )
    im = a.imshow(
        conv, origin="lower", extent=ext, aspect="auto", interpolation="nearest", cmap="viridis_r"
    )
    fig.colorbar(im, ax=a, label="steps to converge")
    if mode == "rest":
        a.plot([-10], [-20], "r*", ms=12, label="paper's start")
        a.legend(loc="upper left")
    a.set(xlabel=units.get(xname, xname), ylabel=units.get(yname, yname))
    a.text(
        0.99,
        0.01,
        "light grey: invalid start, dark grey: failed, orange: walking, not converged",
        transform=a.transAxes,
        ha="right",
        va="bottom",
        fontsize=7,
    )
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
    fig, ax = figure(
        2,
        2,
        f"spectral radius of the Poincare map (paper's gains: {study['base_spectral_radius']:.3f})",
    )
    for a, (name, d) in zip(ax.ravel(), study["studies"].items(), strict=True):
        a.semilogx(d["values"], d["spectral_radius"], "o-", ms=3, color=COLORS[0])
        a.axhline(1.0, color=COLORS[1], lw=0.8, ls="--", label="unit circle")
        a.axvline(mark[name], color="k", lw=0.8, ls=":", label="paper / default")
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
