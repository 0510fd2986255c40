"""Figures of gaits, walks and analyses; every axis carries its unit."""

from __future__ import annotations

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
