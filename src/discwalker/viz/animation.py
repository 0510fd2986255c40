"""Animations of a simulated walk: GIF, MP4 (when ffmpeg exists) and an HTML player.

:func:`frames` resamples a :class:`~discwalker.closedloop.trajectory.Trajectory` at
uniform times and returns the world ``(x, z)`` [m] of the drawn points per
frame; :func:`animate` draws them with matplotlib (GIF through Pillow, MP4
through ffmpeg) and writes a self-contained HTML file (inline JavaScript on a
``<canvas>``, no external resources) with play/pause, a frame slider and the
step/time label.

Conventions: world x forward, z up; the first stance foot of the trajectory
sits at ``(traj.stance_x[0], traj.stance_z[0])`` and the ground is the line
through it with slope ``robot.slope`` (positive = downhill in +x).  A frame
shows the *last* dense sample at or before its time (no interpolation, so an
impact is never smeared).  The camera follows the robot: the hip stays
horizontally centred and the view is centred vertically on the ground height
below the hip, at a fixed scale (equal aspect) that shows the whole robot in
every frame.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError
from .style import COLORS, RC, plt

FORMATS = ("gif", "mp4", "html")

#: Drawn disc radius as a fraction of the leg length (for drawing only).
DISC_RADIUS = 0.2
#: Torso length drawn when the torso's centre of mass is at the hip.
TORSO_FALLBACK = 0.3


def _positive(name: str, value, allowed: str = "a positive number") -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r}; allowed: {allowed}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} = {value!r}; allowed: {allowed}")
    return v


def _frame_times(t: np.ndarray, fps: float, speed: float, max_frames: int):
    """Uniform frame times in simulated seconds and the playback rate [1/s]."""
    t0, t1 = float(t[0]), float(t[-1])
    duration = max(t1 - t0, 0.0)
    dt = speed / fps
    n = int(math.floor(duration / dt + 1e-9)) + 1
    if n <= max_frames:
        return t0 + dt * np.arange(n), fps, dt
    if max_frames == 1:
        return np.array([t0]), fps, dt
    # too many frames: lower the rate so that the whole walk fits in max_frames
    dt = duration / (max_frames - 1)
    return np.linspace(t0, t1, max_frames), speed / dt, dt


def _camera(f: dict) -> dict:
    """Fixed view size relative to (hip x, ground height under the hip) [m]."""
    L = f["leg_length"]
    cx = f["hip"][:, 0]
    cz = f["ground_origin"][1] - math.tan(f["slope"]) * (cx - f["ground_origin"][0])
    pts = [f["stance_foot"], f["swing_foot"], f["hip"]]
    pad = [0.0, 0.0, 0.0]
    if f["torso_top"] is not None:
        pts.append(f["torso_top"])
        pad.append(0.0)
    if f["disc"] is not None:
        pts.append(f["disc"])
        pad.append(f["disc_radius"])
    dx = np.concatenate([np.abs(p[:, 0] - cx) + r for p, r in zip(pts, pad, strict=True)])
    up = np.concatenate([p[:, 1] - cz + r for p, r in zip(pts, pad, strict=True)])
    down = np.concatenate([p[:, 1] - cz - r for p, r in zip(pts, pad, strict=True)])
    margin = 0.15 * L
    half_width = max(float(np.max(dx)) + margin, 0.75 * L)
    ground_drop = abs(math.tan(f["slope"])) * half_width
    z_low = min(float(np.min(down)), -ground_drop) - margin
    z_high = max(float(np.max(up)), 0.0) + margin
    return {"half_width": half_width, "z_low": z_low, "z_high": z_high}


def frames(robot, traj, fps=30, speed=1.0, max_frames=600) -> dict:
    """Resample a walk at uniform times for drawing.

    ``fps`` [frames/s] of playback at ``speed`` times real time, so frames are
    ``speed / fps`` simulated seconds apart, from ``traj.t[0]`` to
    ``traj.t[-1]``; more than ``max_frames`` frames lower the rate (the
    returned ``fps`` is then smaller).  Each frame shows the *last* dense
    sample with ``traj.t <= t`` (``np.searchsorted(..., side='right') - 1``),
    never an interpolation across an impact.

    Returns a dict of numpy arrays (F = number of frames): ``t (F,)`` [s],
    ``sample (F,)`` the dense index shown, ``step (F,)`` = ``step_index + 1``,
    world ``(x, z)`` [m] ``(F, 2)`` of ``stance_foot``, ``swing_foot``,
    ``hip``, ``torso_top`` (``None`` without a torso), ``disc`` (centre;
    ``None`` without a disc), ``disc_marker`` (end of the radial marker at the
    absolute disc angle; ``None`` without a disc), ``disc_angle (F,)`` [rad]
    (or ``None``), and the scalars ``n_frames``, ``fps``, ``dt`` [s],
    ``speed``, ``leg_length`` [m], ``disc_radius`` [m] (drawing radius),
    ``slope`` [rad], ``ground_origin`` (the first stance foot) and ``camera``
    (``half_width``, ``z_low``, ``z_high`` [m] relative to the hip's x and the
    ground height below it).
    """
    fps = _positive("fps", fps)
    speed = _positive("speed", speed)
    if isinstance(max_frames, bool) or int(max_frames) != max_frames or max_frames < 1:
        raise InputError(f"max_frames = {max_frames!r}; allowed: an integer >= 1")
    max_frames = int(max_frames)
    t = np.asarray(traj.t, dtype=float)
    q = np.asarray(traj.q, dtype=float)
    if t.ndim != 1 or t.size == 0 or q.shape[0] != t.size:
        raise InputError(
            f"trajectory has t of shape {t.shape} and q of shape {q.shape}; "
            "allowed: at least one sample with matching lengths"
        )
    times, eff_fps, dt = _frame_times(t, fps, speed, max_frames)
    idx = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 1)

    names = robot.point_names()
    offset = np.column_stack([traj.stance_x, traj.stance_z]).astype(float)[idx]
    unique, inverse = np.unique(idx, return_inverse=True)
    local = np.array([robot.points(q[i]) for i in unique])[inverse.reshape(-1)]
    world = local + offset[:, None, :]

    def at(name):
        return world[:, names.index(name), :].copy()

    L = float(robot.params.leg.length)
    hip = at("hip")
    out = {
        "t": times,
        "sample": idx,
        "step": np.asarray(traj.step_index)[idx].astype(int) + 1,
        "stance_foot": at("stance_foot"),
        "swing_foot": at("swing_foot"),
        "hip": hip,
        "torso_top": None,
        "disc": None,
        "disc_marker": None,
        "disc_angle": None,
        "n_frames": int(times.size),
        "fps": float(eff_fps),
        "dt": float(dt),
        "speed": speed,
        "leg_length": L,
        "disc_radius": DISC_RADIUS * L,
        "slope": float(robot.slope),
        "ground_origin": (float(traj.stance_x[0]), float(traj.stance_z[0])),
    }
    torso = robot.params.torso
    if torso is not None:
        if torso.com > 1e-9:
            out["torso_top"] = hip + 2.0 * (at("torso_com") - hip)
        else:  # centre of mass on the hip: draw along the torso's absolute angle
            th = q[idx] @ robot.angle_map[robot.bodies.index("torso")]
            out["torso_top"] = hip + TORSO_FALLBACK * L * np.column_stack([np.sin(th), np.cos(th)])
    if robot.params.disc is not None:
        centre = at("disc")
        th = q[idx] @ robot.disc_row()
        out["disc"] = centre
        out["disc_angle"] = th
        out["disc_marker"] = centre + out["disc_radius"] * np.column_stack([np.sin(th), np.cos(th)])
    out["camera"] = _camera(out)
    return out


def _label(f: dict, k: int) -> str:
    digits = max(2, int(math.ceil(-math.log10(f["dt"]))) + 1) if f["dt"] > 0 else 3
    return f"step {int(f['step'][k])}   t = {f['t'][k]:.{digits}f} s"


def _ground_line(f: dict) -> tuple[np.ndarray, np.ndarray]:
    cam = f["camera"]
    x0, z0 = f["ground_origin"]
    lo = float(np.min(f["hip"][:, 0])) - 2.0 * cam["half_width"]
    hi = float(np.max(f["hip"][:, 0])) + 2.0 * cam["half_width"]
    x = np.array([lo, hi])
    return x, z0 - math.tan(f["slope"]) * (x - x0)


def _view(f: dict, k: int) -> tuple[tuple[float, float], tuple[float, float]]:
    cam = f["camera"]
    x0, z0 = f["ground_origin"]
    cx = float(f["hip"][k, 0])
    cz = z0 - math.tan(f["slope"]) * (cx - x0)
    w = cam["half_width"]
    return (cx - w, cx + w), (cz + cam["z_low"], cz + cam["z_high"])


def _figure(f: dict, robot_name: str):
    """Matplotlib figure and an ``update(k)`` that draws frame ``k``."""
    cam = f["camera"]
    aspect = (cam["z_high"] - cam["z_low"]) / (2.0 * cam["half_width"])
    width = 5.6
    height = float(np.clip(width * aspect + 0.5, 2.4, 7.2))
    with plt.rc_context(RC):
        fig, ax = plt.subplots(figsize=(width, height), dpi=80)
        fig.subplots_adjust(left=0.09, right=0.98, bottom=0.12, top=0.9)
        ax.set_aspect("equal", adjustable="box")
        ax.set(xlabel="x [m]", ylabel="z [m]", title=f"{robot_name}")
        gx, gz = _ground_line(f)
        ax.plot(gx, gz, color="#444444", lw=1.2, zorder=1)
        (stance,) = ax.plot([], [], color=COLORS[0], lw=3, solid_capstyle="round", zorder=3)
        (swing,) = ax.plot([], [], color=COLORS[1], lw=3, solid_capstyle="round", zorder=3)
        (torso,) = ax.plot([], [], color=COLORS[5], lw=4, solid_capstyle="round", zorder=4)
        (foot,) = ax.plot([], [], "^", color=COLORS[0], ms=9, zorder=5)
        (hip,) = ax.plot([], [], "o", color="k", ms=5, zorder=6)
        disc = marker = None
        if f["disc"] is not None:
            disc = plt.Circle(
                (0.0, 0.0),
                f["disc_radius"],
                facecolor=COLORS[3],
                edgecolor="k",
                alpha=0.8,
                lw=1.0,
                zorder=5,
            )
            ax.add_patch(disc)
            (marker,) = ax.plot([], [], color="k", lw=2, zorder=6)
        text = ax.text(
            0.02,
            0.95,
            "",
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=10,
            family="monospace",
        )

    def update(k: int):
        sf, wf, hp = f["stance_foot"][k], f["swing_foot"][k], f["hip"][k]
        stance.set_data([sf[0], hp[0]], [sf[1], hp[1]])
        swing.set_data([hp[0], wf[0]], [hp[1], wf[1]])
        if f["torso_top"] is not None:
            tt = f["torso_top"][k]
            torso.set_data([hp[0], tt[0]], [hp[1], tt[1]])
        foot.set_data([sf[0]], [sf[1]])
        hip.set_data([hp[0]], [hp[1]])
        if disc is not None:
            c, m = f["disc"][k], f["disc_marker"][k]
            disc.center = (float(c[0]), float(c[1]))
            marker.set_data([c[0], m[0]], [c[1], m[1]])
        text.set_text(_label(f, k))
        xl, zl = _view(f, k)
        ax.set_xlim(*xl)
        ax.set_ylim(*zl)
        return []

    return fig, update


def _html_data(f: dict, robot_name: str) -> dict:
    def arr(a):
        return None if a is None else np.round(np.asarray(a, dtype=float), 5).tolist()

    return {
        "robot": robot_name,
        "n_frames": f["n_frames"],
        "fps": f["fps"],
        "dt": f["dt"],
        "speed": f["speed"],
        "slope": f["slope"],
        "ground_origin": list(f["ground_origin"]),
        "disc_radius": f["disc_radius"],
        "camera": f["camera"],
        "colors": {"stance": COLORS[0], "swing": COLORS[1], "torso": COLORS[5], "disc": COLORS[3]},
        "t": arr(f["t"]),
        "step": np.asarray(f["step"]).tolist(),
        "stance_foot": arr(f["stance_foot"]),
        "swing_foot": arr(f["swing_foot"]),
        "hip": arr(f["hip"]),
        "torso_top": arr(f["torso_top"]),
        "disc": arr(f["disc"]),
        "disc_marker": arr(f["disc_marker"]),
    }


_HTML = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>discwalker: __TITLE__</title>
<style>
body { font-family: sans-serif; margin: 1em; color: #222; }
canvas { border: 1px solid #bbb; background: #fff; display: block; }
#controls { margin-top: 0.5em; display: flex; gap: 0.8em; align-items: center; }
#slider { width: 480px; }
#label { font-family: monospace; }
</style>
</head>
<body>
<h3>discwalker: __TITLE__</h3>
<canvas id="view" width="800" height="450"></canvas>
<div id="controls">
<button id="play" type="button">Pause</button>
<input id="slider" type="range" min="0" max="0" step="1" value="0">
<span id="label"></span>
</div>
<script id="frames" type="application/json">__DATA__</script>
<script>
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("frames").textContent);
  var canvas = document.getElementById("view");
  var ctx = canvas.getContext("2d");
  var slider = document.getElementById("slider");
  var button = document.getElementById("play");
  var label = document.getElementById("label");
  var cam = D.camera, n = D.n_frames, tanS = Math.tan(D.slope);
  var viewW = 2 * cam.half_width, viewH = cam.z_high - cam.z_low;
  canvas.height = Math.max(200, Math.min(700, Math.round(canvas.width * viewH / viewW)));
  var scale = Math.min(canvas.width / viewW, canvas.height / viewH);
  slider.max = String(n - 1);
  var k = 0, playing = n > 1, last = null, acc = 0;
  var period = 1000 / D.fps;

  function groundZ(x) { return D.ground_origin[1] - tanS * (x - D.ground_origin[0]); }

  function draw() {
    var cx = D.hip[k][0], cz = groundZ(cx);
    var midZ = cz + 0.5 * (cam.z_low + cam.z_high);
    function X(x) { return canvas.width / 2 + (x - cx) * scale; }
    function Z(z) { return canvas.height / 2 - (z - midZ) * scale; }
    function seg(a, b, color, width) {
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.lineCap = "round";
      ctx.beginPath(); ctx.moveTo(X(a[0]), Z(a[1])); ctx.lineTo(X(b[0]), Z(b[1])); ctx.stroke();
    }
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    var half = canvas.width / scale;
    seg([cx - half, groundZ(cx - half)], [cx + half, groundZ(cx + half)], "#444", 2);
    var sf = D.stance_foot[k], wf = D.swing_foot[k], hp = D.hip[k];
    seg(sf, hp, D.colors.stance, 6);
    seg(hp, wf, D.colors.swing, 6);
    if (D.torso_top) { seg(hp, D.torso_top[k], D.colors.torso, 8); }
    if (D.disc) {
      var c = D.disc[k], m = D.disc_marker[k];
      ctx.fillStyle = D.colors.disc; ctx.globalAlpha = 0.8;
      ctx.beginPath(); ctx.arc(X(c[0]), Z(c[1]), D.disc_radius * scale, 0, 2 * Math.PI);
      ctx.fill(); ctx.globalAlpha = 1; ctx.strokeStyle = "#000"; ctx.lineWidth = 1.5;
      ctx.stroke();
      seg(c, m, "#000", 3);
    }
    var s = 9;
    ctx.fillStyle = D.colors.stance;
    ctx.beginPath(); ctx.moveTo(X(sf[0]), Z(sf[1]) - s);
    ctx.lineTo(X(sf[0]) - s, Z(sf[1]) + s * 0.6); ctx.lineTo(X(sf[0]) + s, Z(sf[1]) + s * 0.6);
    ctx.closePath(); ctx.fill();
    ctx.fillStyle = "#000";
    ctx.beginPath(); ctx.arc(X(hp[0]), Z(hp[1]), 5, 0, 2 * Math.PI); ctx.fill();
    var text = "step " + D.step[k] + "   t = " + D.t[k].toFixed(3) + " s";
    ctx.font = "16px monospace"; ctx.fillText(text, 10, 22);
    label.textContent = "frame " + (k + 1) + "/" + n + "   " + text;
    slider.value = String(k);
  }

  function tick(now) {
    if (playing) {
      if (last !== null) {
        acc += now - last;
        while (acc >= period) { acc -= period; k = (k + 1) % n; }
      }
      last = now;
      draw();
    }
    window.requestAnimationFrame(tick);
  }

  button.addEventListener("click", function () {
    playing = !playing; last = null; acc = 0;
    button.textContent = playing ? "Pause" : "Play";
  });
  slider.addEventListener("input", function () {
    k = parseInt(slider.value, 10); playing = false; button.textContent = "Play"; draw();
  });
  button.textContent = playing ? "Pause" : "Play";
  draw();
  window.requestAnimationFrame(tick);
})();
</script>
</body>
</html>
"""


def _write_html(f: dict, robot_name: str, path: Path) -> None:
    data = json.dumps(_html_data(f, robot_name), separators=(",", ":"))
    data = data.replace("</", "<\\/")  # cannot end the <script> element early
    title = robot_name.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    html = _HTML.replace("__TITLE__", title).replace("__DATA__", data)
    path.write_text(html, encoding="utf-8")


def animate(
    robot,
    traj,
    stem,
    fps=30,
    speed=1.0,
    max_frames=600,
    formats=("gif", "mp4", "html"),
) -> list[Path]:
    """Write animations of a walk; returns the paths actually written.

    ``stem`` is the output path without extension: ``stem.gif`` (matplotlib's
    PillowWriter), ``stem.mp4`` (FFMpegWriter, only when ``ffmpeg`` is on the
    PATH; silently skipped otherwise) and ``stem.html`` (a self-contained
    player: the frame data as inline JSON drawn on a ``<canvas>`` with a
    play/pause button, a frame slider and the step/time label; no external
    resources).  ``formats`` selects among ``'gif'``, ``'mp4'``, ``'html'``.
    Frames, rate and camera as in :func:`frames`.
    """
    if isinstance(formats, str):
        formats = (formats,)
    formats = tuple(formats)
    bad = [x for x in formats if x not in FORMATS]
    if bad:
        raise InputError(f"formats = {list(formats)!r}; allowed: any of {', '.join(FORMATS)}")
    f = frames(robot, traj, fps=fps, speed=speed, max_frames=max_frames)
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    name = getattr(robot, "name", "walker")
    written: list[Path] = []

    def path(ext: str) -> Path:
        return stem.with_name(f"{stem.name}.{ext}")

    movies = [x for x in ("gif", "mp4") if x in formats]
    if "mp4" in movies and shutil.which("ffmpeg") is None:
        movies.remove("mp4")
    if movies:
        from matplotlib import animation as mpl_animation

        fig, update = _figure(f, name)
        try:
            anim = mpl_animation.FuncAnimation(
                fig, update, frames=f["n_frames"], blit=False, repeat=False
            )
            for ext in movies:
                p = path(ext)
                if ext == "gif":
                    anim.save(p, writer=mpl_animation.PillowWriter(fps=f["fps"]))
                else:
                    try:
                        anim.save(p, writer=mpl_animation.FFMpegWriter(fps=f["fps"]))
                    except (OSError, subprocess.CalledProcessError) as e:
                        warnings.warn(f"mp4 not written: ffmpeg failed ({e})", stacklevel=2)
                        continue
                written.append(p)
        finally:
            plt.close(fig)
    if "html" in formats:
        p = path("html")
        _write_html(f, name, p)
        written.append(p)
    return written
