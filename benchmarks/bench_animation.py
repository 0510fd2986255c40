"""Issue benchmark: the animation of the reproduction's 50-step walk
(compass_disc, the paper's gains, from rest at q_N = -10, q_r = -20 deg,
35 s walked), ``discwalker.viz.animation.animate`` writing MP4 + GIF + HTML
at its defaults (25 fps, real time, every frame: about 870), vs the old
approach in the same run: a matplotlib figure redrawn per frame and saved by
``FuncAnimation`` + ``PillowWriter`` (the old ``animate`` wrote its GIF so,
capped at 300 frames, i.e. 8.6 fps for this walk).  Target: < 5 s for ours.
"""

from __future__ import annotations

import math
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

import discwalker as dw
from _common import report
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.gait.design import design_gait
from discwalker.viz import animation
from discwalker.viz.animation import animate, frames, playback

STEPS = 50
TARGET = 5.0
REPEAT = 3
OLD_MAX_FRAMES = 300


def walk():
    r = dw.load_robot("compass_disc")
    g = design_gait(r, step_angle=np.radians(12))
    loop = ClosedLoop(r, PaperController(r, g, beta0=4.5, gamma=0.35).blocks())
    x0 = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]  # the paper's start from rest
    tr = loop.simulate(x0, steps=STEPS)
    if tr.n_steps != STEPS:
        raise RuntimeError(f"the walk took {tr.n_steps} steps ({tr.status})")
    return r, tr


def old_gif(robot, traj, path: Path, max_frames: int = OLD_MAX_FRAMES) -> int:
    """The old writer: one matplotlib figure (axes in metres, legs, disc and
    its marker, the label), every artist updated and the figure redrawn per
    frame, saved by ``PillowWriter``; returns the number of frames."""
    from matplotlib import animation as mpl_animation

    from discwalker.viz.style import COLORS, RC, plt

    f = frames(robot, traj, fps=20, max_frames=max_frames)
    cam = f["camera"]
    aspect = (cam["z_high"] - cam["z_low"]) / (2.0 * cam["half_width"])
    with plt.rc_context(RC):
        fig, ax = plt.subplots(figsize=(5.6, float(np.clip(5.6 * aspect + 0.5, 2.4, 7.2))), dpi=80)
        fig.subplots_adjust(left=0.09, right=0.98, bottom=0.12, top=0.9)
        ax.set_aspect("equal", adjustable="box")
        ax.set(xlabel="x [m]", ylabel="z [m]", title=robot.name)
        x0, z0 = f["ground_origin"]
        lo, hi = f["hip"][0, 0] - 5, f["hip"][-1, 0] + 5
        tan = math.tan(f["slope"])
        ax.plot([lo, hi], [z0 - tan * (lo - x0), z0 - tan * (hi - x0)], color="#444444")
        (stance,) = ax.plot([], [], color=COLORS[0], lw=3)
        (swing,) = ax.plot([], [], color=COLORS[1], lw=3)
        disc = plt.Circle((0, 0), f["disc_radius"], facecolor=COLORS[3], edgecolor="k")
        ax.add_patch(disc)
        (marker,) = ax.plot([], [], color="k", lw=2)
        text = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", family="monospace")

    def update(k):
        sf, wf, hp = f["stance_foot"][k], f["swing_foot"][k], f["hip"][k]
        stance.set_data([sf[0], hp[0]], [sf[1], hp[1]])
        swing.set_data([hp[0], wf[0]], [hp[1], wf[1]])
        c, m = f["disc"][k], f["disc_marker"][k]
        disc.center = (float(c[0]), float(c[1]))
        marker.set_data([c[0], m[0]], [c[1], m[1]])
        text.set_text(f"step {f['step'][k]}   t = {f['t'][k]:.3f} s")
        cz = z0 - tan * (hp[0] - x0)
        ax.set_xlim(hp[0] - cam["half_width"], hp[0] + cam["half_width"])
        ax.set_ylim(cz + cam["z_low"], cz + cam["z_high"])
        return []

    anim = mpl_animation.FuncAnimation(fig, update, frames=f["n_frames"], repeat=False)
    anim.save(path, writer=mpl_animation.PillowWriter(fps=f["fps"]))
    plt.close(fig)
    return f["n_frames"]


def _children_cpu() -> float:
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def main() -> dict:
    r, tr = walk()  # not timed
    out = Path(tempfile.mkdtemp(prefix="bench_animation_"))
    animate(r, tr, out / "warm", formats=("gif", "mp4", "html"), progress=False)  # fonts, imports

    best = cpu = float("inf")
    for _ in range(REPEAT):
        t0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
        files = animate(r, tr, out / "animation", progress=False)
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0 + _children_cpu() - k0)
    sizes = {p.suffix[1:]: p.stat().st_size for p in files}
    n = frames(r, tr)["n_frames"]
    parts = {}
    for fmt in ("mp4", "gif", "html"):
        t0 = time.perf_counter()
        animate(r, tr, out / f"only_{fmt}", formats=(fmt,), progress=False)
        parts[fmt] = time.perf_counter() - t0

    t0 = time.perf_counter()
    n_old = old_gif(r, tr, out / "old.gif")
    t_old = time.perf_counter() - t0
    old_size = (out / "old.gif").stat().st_size

    met = "MET" if best < TARGET else "NOT MET"
    mb = 1e-6
    report(
        f"animation of {STEPS} steps of compass_disc ({tr.t[-1]:.1f} s walked)",
        [
            ("discwalker animate (mp4 + gif + html)", f"{best:6.2f} s (< {TARGET:g} s: {met})"),
            ("  CPU time, python + ffmpeg", f"{cpu:6.2f} s (the wall time is lower on 2+ cores)"),
            ("  what it writes", playback(tr)),
            ("  mp4 / gif / html alone", " / ".join(f"{parts[k]:.2f} s" for k in parts)),
            (
                "  sizes mp4 / gif / html",
                f"{sizes['mp4'] * mb:.2f} / {sizes['gif'] * mb:.2f} / {sizes['html'] * mb:.2f} MB",
            ),
            ("  per frame (all formats)", f"{1e3 * best / n:6.2f} ms"),
            (
                f"old: matplotlib + PillowWriter, {n_old} frames",
                f"{t_old:6.2f} s, gif {old_size * mb:.2f} MB, {1e3 * t_old / n_old:.1f} ms/frame",
            ),
            ("  old, at our frame count (extrapolated)", f"{t_old / n_old * n:6.2f} s"),
            ("GIF settings", f"<= {animation.GIF_MAX_FPS:g} fps, {animation.GIF_SCALE:g} x size"),
        ],
    )
    return {
        "t_ours": best,
        "cpu_ours": cpu,
        "t_old": t_old,
        "sizes": sizes,
        "old_gif": old_size,
        "frames": n,
    }


if __name__ == "__main__":
    main()
