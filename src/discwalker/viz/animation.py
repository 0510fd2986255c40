"""Animations of a simulated walk: MP4, GIF and an HTML player.

:func:`frames` resamples a :class:`~discwalker.closedloop.trajectory.Trajectory` at
uniform times and returns the world ``(x, z)`` [m] of the drawn points per
frame; :func:`animate` draws them and writes

* ``stem.mp4``: H.264 at the full frame rate (default 25 fps, real time),
  encoded by the ffmpeg binary that ships in the ``imageio-ffmpeg`` wheel (a
  dependency, so no system ffmpeg is needed);
* ``stem.gif``: the portable fallback, kept small: at most
  :data:`GIF_MAX_FPS` frames per second (every ``n``-th frame of the MP4,
  ``n = ceil(fps / GIF_MAX_FPS)``), :data:`GIF_SCALE` of the MP4's size and
  one fixed palette (the drawing's own colours and their antialiasing
  shades, under 100 colours); the frame delays are whole
  centiseconds (the GIF format's unit), rounded so that the total duration
  is still real time;
* ``stem.html``: a self-contained player (inline JavaScript on a ``<canvas>``,
  no external resources) with play/pause, a frame slider and the step/time
  label.

Frames are drawn with matplotlib's Agg rasterizer (antialiased) directly,
without figures or axes, and the text with Pillow, so a 50-step walk (about
900 frames) is written in a few seconds; work longer than about 2 s shows a
progress bar on stderr (silenced by ``DISCWALKER_QUIET=1`` or
``progress=False``).

What a frame shows: the ground (the line through the first stance foot with
slope ``robot.slope``, positive = downhill in +x, with ticks every
``frame["tick"]`` metres so that the walking is visible while the camera
follows the robot), the stance leg (blue, a triangle at the foot), the swing
leg (red), the torso, the disc and, in the band above, the robot's name, the
step, the time and the disc's absolute angular velocity.  The disc turns too
fast to follow by its marker alone (up to ~4 rad between frames at 25 fps in
the paper's start from rest), so it is drawn with

* its **swept sector**: the wedge between the marker's angle in the previous
  frame and in this one, in the direction the disc turned (a full disc when
  it turned a whole revolution or more since the last frame), and
* a **speed dial** in the top right corner: the needle turns the way the disc
  turns (right = clockwise on screen = positive absolute angular velocity,
  i.e. towards +x at the top), full scale ``frame["dial_range"]`` [rad/s]
  (the speed the disc stays under 90 % of the time, rounded up to 1, 2 or
  5 x 10^k, at least 1 rad/s; faster moments, such as the start from rest, peg the needle and
  turn it red), with the value printed next to it.

Conventions: world x forward, z up; the first stance foot of the trajectory
sits at ``(traj.stance_x[0], traj.stance_z[0])``.  A frame shows the *last*
dense sample at or before its time (no interpolation, so an impact is never
smeared).  The camera follows the robot: the hip stays horizontally centred
and the view is centred vertically on the ground height below the hip, at a
fixed scale (equal aspect) that shows the whole robot in every frame.

Length: about 1000 lines, in one module because the three outputs share one
frame model (:func:`frames`) and one rasterizer (``_Canvas``); the MP4 and GIF
writers, the progress bar and the HTML player (whose page, inline HTML and
JavaScript, is the string ``_HTML``, about 120 lines) are each short, and a
split would only move the shared private drawing helpers elsewhere.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError

FORMATS = ("gif", "mp4", "html")

#: Default playback rate [frames/s] (real time at ``speed = 1``).
DEFAULT_FPS = 25
#: The GIF shows at most this many frames per second (every n-th frame).
GIF_MAX_FPS = 12.5
#: The GIF's size as a fraction of the MP4's.
GIF_SCALE = 0.75
#: Drawn disc radius as a fraction of the leg length (for drawing only).
DISC_RADIUS = 0.2
#: Torso length drawn when the torso's centre of mass is at the hip.
TORSO_FALLBACK = 0.3
#: Pixels of the robot's view (width x height), about; the header band is extra.
VIEW_PIXELS = 260_000
#: The disc dial's full scale: this percentile of |disc speed| over the walk,
#: rounded up to 1, 2 or 5 x 10^k (faster moments peg the needle, drawn red).
DIAL_PERCENTILE = 90
#: Seconds of work before the progress bar appears.
PROGRESS_DELAY = 2.0
#: Height of the band above the view (label and disc dial) [px].
HEADER_PX = 46

# drawing colours (the figures' palette, see style.py)
_WHITE = "#ffffff"
_INK = "#222222"
_GROUND = "#444444"
_GROUND_FILL = "#eeeeee"
_STANCE = "#1f5fa8"
_SWING = "#d1495b"
_TORSO = "#555555"
_DISC = "#edb564"  # COLORS[3] (#e8a33d) at 80 % over white
_SWEPT = "#a85a00"
_DIAL = "#999999"
_PEGGED = "#d1495b"
_FAINT = "#777777"
_RULE = "#cccccc"
#: every colour drawn, for the GIF's palette (most used first)
_PALETTE = [_WHITE, _INK, _GROUND_FILL, _GROUND, _STANCE, _SWING, _DISC, _SWEPT, _TORSO]
_PALETTE += [_DIAL, _FAINT, _RULE, _PEGGED]


def _positive(name: str, value, allowed: str = "a positive number") -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r}; allowed: {allowed}") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} = {value!r}; allowed: {allowed}")
    return v


def _frame_times(t: np.ndarray, fps: float, speed: float, max_frames: int | None):
    """Uniform frame times in simulated seconds, the playback rate [1/s], the
    frame spacing [s] and whether ``max_frames`` lowered the rate."""
    t0, t1 = float(t[0]), float(t[-1])
    duration = max(t1 - t0, 0.0)
    dt = speed / fps
    n = int(math.floor(duration / dt + 1e-9)) + 1
    if max_frames is None or n <= max_frames:
        return t0 + dt * np.arange(n), fps, dt, False
    if max_frames == 1:
        return np.array([t0]), fps, dt, True
    # too many frames: lower the rate so that the whole walk fits in max_frames
    dt = duration / (max_frames - 1)
    return np.linspace(t0, t1, max_frames), speed / dt, dt, True


def _nice_ceil(v: float) -> float:
    """Smallest of 1, 2, 5 x 10^k that is >= v (v > 0)."""
    e = math.floor(math.log10(v))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**e >= v * (1 - 1e-12):
            return m * 10.0**e
    return 10.0 ** (e + 1)


def _nice_tick(span: float) -> float:
    """Ground tick spacing [m]: 1, 2 or 5 x 10^k, about 12 ticks across ``span``."""
    raw = span / 12.0
    e = math.floor(math.log10(raw))
    best = min(
        (m * 10.0**k for k in (e - 1, e, e + 1) for m in (1, 2, 5)),
        key=lambda c: abs(math.log(c / raw)),
    )
    return float(best)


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


def frames(robot, traj, fps=DEFAULT_FPS, speed=1.0, max_frames=None) -> dict:
    """Resample a walk at uniform times for drawing.

    ``fps`` [frames/s] of playback at ``speed`` times real time, so frames are
    ``speed / fps`` simulated seconds apart, from ``traj.t[0]`` to
    ``traj.t[-1]``.  ``max_frames`` (default ``None``: no limit) caps the
    number of frames: a longer walk is then shown at a lower rate (the
    returned ``fps`` is smaller, ``capped`` is true).  Each frame shows the
    *last* dense sample with ``traj.t <= t``
    (``np.searchsorted(..., side='right') - 1``), never an interpolation
    across an impact.

    Returns a dict of numpy arrays (F = number of frames): ``t (F,)`` [s],
    ``sample (F,)`` the dense index shown, ``step (F,)`` = ``step_index + 1``,
    world ``(x, z)`` [m] ``(F, 2)`` of ``stance_foot``, ``swing_foot``,
    ``hip``, ``torso_top`` (``None`` without a torso), ``disc`` (centre;
    ``None`` without a disc), ``disc_marker`` (end of the radial marker at the
    absolute disc angle; ``None`` without a disc), ``disc_angle (F,)`` [rad]
    (absolute, measured from the upward vertical towards +x; or ``None``),
    ``disc_swept (F,)`` [rad] the angle turned since the previous frame (0 in
    the first), ``disc_speed (F,)`` [rad/s] the absolute angular velocity
    (``None`` without a disc or without ``traj.dq``), and the scalars
    ``n_frames``, ``fps``, ``fps_requested``, ``capped``, ``dt`` [s],
    ``speed``, ``leg_length`` [m], ``disc_radius`` [m] (drawing radius),
    ``slope`` [rad], ``ground_origin`` (the first stance foot), ``tick`` [m]
    (ground tick spacing), ``dial_range`` [rad/s] (full scale of the disc
    dial; ``None`` without speeds) and ``camera`` (``half_width``, ``z_low``,
    ``z_high`` [m] relative to the hip's x and the ground height below it).
    """
    fps = _positive("fps", fps)
    speed = _positive("speed", speed)
    if max_frames is not None and (
        isinstance(max_frames, bool) or int(max_frames) != max_frames or max_frames < 1
    ):
        raise InputError(f"max_frames = {max_frames!r}; allowed: an integer >= 1, or None")
    max_frames = None if max_frames is None else int(max_frames)
    t = np.asarray(traj.t, dtype=float)
    q = np.asarray(traj.q, dtype=float)
    if t.ndim != 1 or t.size == 0 or q.shape[0] != t.size:
        raise InputError(
            f"trajectory has t of shape {t.shape} and q of shape {q.shape}; "
            "allowed: at least one sample with matching lengths"
        )
    times, eff_fps, dt, capped = _frame_times(t, fps, speed, max_frames)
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
        "disc_swept": None,
        "disc_speed": None,
        "n_frames": int(times.size),
        "fps": float(eff_fps),
        "fps_requested": float(fps),
        "capped": bool(capped),
        "dt": float(dt),
        "speed": speed,
        "leg_length": L,
        "disc_radius": DISC_RADIUS * L,
        "slope": float(robot.slope),
        "ground_origin": (float(traj.stance_x[0]), float(traj.stance_z[0])),
        "dial_range": None,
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
        row = robot.disc_row()
        th = q[idx] @ row
        out["disc"] = centre
        out["disc_angle"] = th
        out["disc_swept"] = np.r_[0.0, np.diff(th)]
        out["disc_marker"] = centre + out["disc_radius"] * np.column_stack([np.sin(th), np.cos(th)])
        dq = getattr(traj, "dq", None)
        if dq is not None:
            w = np.asarray(dq, dtype=float)[idx] @ row
            out["disc_speed"] = w
            typical = float(np.percentile(np.abs(w), DIAL_PERCENTILE)) if w.size else 0.0
            out["dial_range"] = max(_nice_ceil(typical), 1.0) if typical > 0 else 1.0
    out["camera"] = _camera(out)
    out["tick"] = _nice_tick(2.0 * out["camera"]["half_width"])
    return out


def _label(f: dict, k: int) -> str:
    digits = max(2, int(math.ceil(-math.log10(f["dt"]))) + 1) if f["dt"] > 0 else 3
    return f"step {int(f['step'][k])}   t = {f['t'][k]:.{digits}f} s"


def _speed_text(w: float) -> str:
    return f"disc {w:+.3g} rad/s" if abs(w) >= 1e-3 else "disc 0 rad/s"


def playback(traj, fps=DEFAULT_FPS, speed=1.0, max_frames=None, formats=FORMATS) -> str:
    """One line on how :func:`animate` with these arguments plays ``traj``:
    frames, rate, duration, the GIF's rate, and whether ``max_frames``
    lowered the rate (so that a cap never changes the rate silently)."""
    fps, speed = _positive("fps", fps), _positive("speed", speed)
    if max_frames is not None and (
        isinstance(max_frames, bool) or int(max_frames) != max_frames or max_frames < 1
    ):
        raise InputError(f"max_frames = {max_frames!r}; allowed: an integer >= 1, or None")
    t = np.asarray(traj.t, dtype=float)
    times, rate, dt, capped = _frame_times(t, fps, speed, max_frames)
    n = times.size
    line = f"{n} frames at {rate:.3g} fps, {n / rate:.1f} s"
    line += " (real time)" if speed == 1.0 else f" ({speed:g} x real time)"
    if "gif" in formats:
        every = _gif_every(rate)
        line += f"; GIF at {rate / every:.3g} fps" + (f" (1 frame in {every})" if every > 1 else "")
    if capped:
        line += f"; max_frames = {max_frames} lowered the rate from the {fps:g} fps asked for"
    return line


def _gif_every(fps: float) -> int:
    """The GIF shows every n-th frame: n = ceil(fps / GIF_MAX_FPS)."""
    return max(1, math.ceil(fps / GIF_MAX_FPS - 1e-9))


# ---- raster drawing (Agg paths, Pillow text) --------------------------------------


def _rgb(color: str) -> tuple[float, float, float]:
    c = color.lstrip("#")
    return tuple(int(c[i : i + 2], 16) / 255.0 for i in (0, 2, 4))


def _font(size: int):
    import matplotlib
    from PIL import ImageFont

    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    try:
        return ImageFont.truetype(str(path), size)
    except OSError:  # no FreeType or no font file: Pillow's own font
        return ImageFont.load_default(size)


class _Canvas:
    """Draws the frames of ``f`` (from :func:`frames`) into one RGBA buffer.

    ``zoom`` scales the whole picture (pixels, line widths, fonts): the MP4
    uses 1, the GIF :data:`GIF_SCALE`.  Display coordinates are pixels with
    y up from the bottom of the view (the header band lies above it);
    :meth:`draw` returns the buffer as a ``(height, width, 4)`` uint8 array,
    valid until the next call."""

    def __init__(self, f: dict, robot_name: str, zoom: float = 1.0):
        from matplotlib.backends.backend_agg import RendererAgg
        from matplotlib.path import Path as MPath
        from matplotlib.transforms import Affine2D, Bbox, IdentityTransform

        self.f, self.name, self.z = f, robot_name, float(zoom)
        self._MPath, self._Affine2D = MPath, Affine2D
        self._I = IdentityTransform()
        self._atlas: dict = {}
        self._luts: dict = {}
        self._gcs: dict = {}
        cam = f["camera"]
        w_m, h_m = 2.0 * cam["half_width"], cam["z_high"] - cam["z_low"]
        s = self.z * math.sqrt(VIEW_PIXELS / (w_m * h_m))
        width = int(np.clip(2 * round(0.5 * s * w_m), 320 * self.z, 1280 * self.z))
        width += width % 2
        s = width / w_m
        self.view_h = 2 * int(round(0.5 * s * h_m))
        self.header = 2 * int(round(0.5 * HEADER_PX * self.z))
        self.width, self.height, self.scale = width, self.view_h + self.header, s
        self.r = RendererAgg(self.width, self.height, 72)  # 1 pt = 1 px
        self.buf = np.asarray(self.r.buffer_rgba())
        self.font = _font(max(8, round(13 * self.z)))
        self.small = _font(max(7, round(10 * self.z)))
        self.px = self._pixels()
        self._static()
        self.background = self.r.copy_from_bbox(Bbox([[0, 0], [self.width, self.height]]))

    # -- primitives (sizes in pixels at zoom 1)
    def _gc(self, color: str, lw: float = 1.0, cap: str = "round"):
        key = (color, lw, cap)
        gc = self._gcs.get(key)
        if gc is None:
            gc = self._gcs[key] = self.r.new_gc()
            gc.set_foreground(color)
            gc.set_linewidth(lw * self.z)
            gc.set_capstyle(cap)
            gc.set_joinstyle("round")
            gc.set_antialiased(True)
        return gc

    def _poly(self, pts, color: str, lw: float, fill: str | None = None, closed=False):
        pts = np.asarray(pts, dtype=float)
        if closed:
            pts = np.vstack([pts, pts[:1]])
        gc = self._gc(color, lw)
        path = self._MPath(pts, closed=closed)
        self.r.draw_path(gc, path, self._I, None if fill is None else _rgb(fill))

    def _segments(self, segs, color: str, lw: float):
        segs = np.asarray(segs, dtype=float).reshape(-1, 2, 2)
        if not len(segs):
            return
        codes = np.tile([self._MPath.MOVETO, self._MPath.LINETO], len(segs))
        path = self._MPath(segs.reshape(-1, 2), codes)
        self.r.draw_path(self._gc(color, lw, cap="butt"), path, self._I)

    def _circle(self, c, radius: float, fill: str | None, edge: str, lw: float):
        tr = self._Affine2D().scale(radius).translate(float(c[0]), float(c[1]))
        fill = None if fill is None else _rgb(fill)
        self.r.draw_path(self._gc(edge, lw), self._MPath.unit_circle(), tr, fill)

    def _wedge(self, c, radius: float, theta1: float, theta2: float, fill: str):
        tr = self._Affine2D().scale(radius).translate(float(c[0]), float(c[1]))
        path = self._MPath.wedge(theta1, theta2)
        self.r.draw_path(self._gc(fill, 0.0), path, tr, _rgb(fill))

    def _text(self, x: float, y_top: float, text: str, color: str = _INK, small=False, right=False):
        """Text with its top-left (or top-right) corner at pixel (x, y_top), y
        measured down from the top of the image.  Composed from cached glyph
        masks (no kerning) and darkened onto the canvas (``min``), so the text
        shows where the background is lighter than the ink (the header, the
        ground's fill)."""
        from PIL import Image, ImageDraw

        font = self.small if small else self.font
        glyphs = self._atlas.setdefault(small, {})
        ascent, descent = font.getmetrics()
        h = ascent + descent
        pos, cur = [], 0.0
        for ch in text:
            g = glyphs.get(ch)
            if g is None:
                width = max(1, int(math.ceil(font.getbbox(ch)[2])))
                img = Image.new("L", (width, h))
                ImageDraw.Draw(img).text((0, 0), ch, fill=255, font=font)
                g = glyphs[ch] = (np.asarray(img), float(font.getlength(ch)))
            pos.append((int(round(cur)), g[0]))
            cur += g[1]
        w = max([p + m.shape[1] for p, m in pos], default=0)
        if w == 0:
            return
        mask = np.zeros((h, w), dtype=np.uint8)
        for p, m in pos:
            np.maximum(mask[:, p : p + m.shape[1]], m, out=mask[:, p : p + m.shape[1]])
        x = int(round(x - w if right else x))
        y = int(round(y_top))
        xa, ya = max(x, 0), max(y, 0)
        xb, yb = min(x + w, self.width), min(y + h, self.height)
        if xb <= xa or yb <= ya:
            return
        lut = self._luts.get(color)
        if lut is None:
            ink = np.array(_rgb(color)) * 255.0
            a = np.arange(256)[:, None] / 255.0
            lut = self._luts[color] = np.round(255.0 * (1 - a) + ink * a).astype(np.uint8)
        region = self.buf[ya:yb, xa:xb, :3]
        np.minimum(region, lut[mask[ya - y : yb - y, xa - x : xb - x]], out=region)

    # -- geometry
    def _ground_y(self, X):
        """Display y of the ground at display x (the same in every frame)."""
        cam = self.f["camera"]
        return -cam["z_low"] * self.scale - math.tan(self.f["slope"]) * (X - 0.5 * self.width)

    def _pixels(self) -> dict:
        """Display coordinates (F, 2) of every drawn point in every frame."""
        f, cam = self.f, self.f["camera"]
        x0, z0 = f["ground_origin"]
        cx = f["hip"][:, 0]
        cz = z0 - math.tan(f["slope"]) * (cx - x0)
        out = {}
        for key in ("stance_foot", "swing_foot", "hip", "torso_top", "disc", "disc_marker"):
            p = f[key]
            if p is not None:
                X = (p[:, 0] - cx) * self.scale + 0.5 * self.width
                Y = (p[:, 1] - cz - cam["z_low"]) * self.scale
                out[key] = np.column_stack([X, Y])
        return out

    def _dial(self):
        """Centre and radius [px] of the disc-speed dial (top right)."""
        z = self.z
        return (self.width - 30.0 * z, self.view_h + 9.0 * z), 22.0 * z

    def _static(self):
        """White page, the ground, the header's fixed text and the dial's face."""
        z = self.z
        self.r.clear()
        self.buf[...] = 255
        W, V = self.width, self.view_h
        g0, g1 = self._ground_y(0.0), self._ground_y(float(W))
        self._poly([(0, g0), (W, g1), (W, -2), (0, -2)], _GROUND_FILL, 0.0, fill=_GROUND_FILL)
        self._poly([(0, g0), (W, g1)], _GROUND, 2.0)
        self._segments([[(0, V + 0.5), (W, V + 0.5)]], _RULE, 1.0)
        self._text(8 * z, 6 * z, self.name)
        tick = self.f["tick"]
        tick_txt = f"ticks {tick * 100:g} cm" if tick < 1 else f"ticks {tick:g} m"
        self._text(8 * z, self.height - 14 * z, tick_txt, _FAINT, small=True)
        if self.f["dial_range"] is not None:
            (cx, cy), R = self._dial()
            ang = np.radians(np.linspace(0, 180, 61))
            self._poly(np.column_stack([cx + R * np.cos(ang), cy + R * np.sin(ang)]), _DIAL, 1.5)
            ticks = []
            for a in (0.0, 45.0, 90.0, 135.0, 180.0):
                u = (math.cos(math.radians(a)), math.sin(math.radians(a)))
                r0 = R - (6 if a in (0.0, 90.0, 180.0) else 3) * z
                ticks.append([(cx + r0 * u[0], cy + r0 * u[1]), (cx + R * u[0], cy + R * u[1])])
            self._segments(ticks, _DIAL, 1.5)
            M = self.f["dial_range"]
            self._text(cx - R - 8 * z, 25 * z, f"dial \u00b1{M:g}", _FAINT, small=True, right=True)

    def draw(self, k: int) -> np.ndarray:
        """Frame ``k`` as a ``(height, width, 4)`` uint8 RGBA array (a view of
        the canvas: copy it to keep it past the next call)."""
        f, z = self.f, self.z
        self.r.restore_region(self.background)
        px = {key: v[k] for key, v in self.px.items()}
        # ground ticks: world x multiples of the tick spacing scroll by
        cx, w, tick = float(f["hip"][k, 0]), f["camera"]["half_width"], f["tick"]
        segs = []
        for i in range(math.ceil((cx - w) / tick), math.floor((cx + w) / tick) + 1):
            X = (i * tick - cx) * self.scale + 0.5 * self.width
            Y = self._ground_y(X)
            segs.append([(X, Y), (X, Y - (9.0 if i % 5 == 0 else 5.0) * z)])
        self._segments(segs, _GROUND, 1.5)
        sf, wf, hp = px["stance_foot"], px["swing_foot"], px["hip"]
        self._poly([sf, hp], _STANCE, 5.0)
        self._poly([hp, wf], _SWING, 5.0)
        if "torso_top" in px:
            self._poly([hp, px["torso_top"]], _TORSO, 6.0)
        s = 7.0 * z
        foot = [(sf[0], sf[1] + s), (sf[0] - s, sf[1] - 0.6 * s), (sf[0] + s, sf[1] - 0.6 * s)]
        self._poly(foot, _STANCE, 0.0, fill=_STANCE, closed=True)
        if "disc" in px:
            c, R = px["disc"], f["disc_radius"] * self.scale
            self._circle(c, R, _DISC, _INK, 1.2)
            swept, th = float(f["disc_swept"][k]), float(f["disc_angle"][k])
            r_in = max(R - 0.6 * z, 0.0)
            if abs(swept) >= 2.0 * math.pi:  # a revolution or more since the last frame
                self._circle(c, r_in, _SWEPT, _SWEPT, 0.0)
            elif abs(swept) > 1e-3:
                # display angles: counterclockwise from +x; the marker is at 90 - th
                now, before = 90.0 - math.degrees(th), 90.0 - math.degrees(th - swept)
                lo, hi = (now, before) if swept > 0 else (before, now)
                self._wedge(c, r_in, lo, hi, _SWEPT)
            self._poly([c, px["disc_marker"]], _INK, 2.5)
        self._circle(hp, 4.0 * z, _INK, _INK, 0.0)
        if f["disc_speed"] is not None:
            v = float(f["disc_speed"][k])
            M = f["dial_range"]
            a = math.radians(90.0 - 90.0 * float(np.clip(v / M, -1.0, 1.0)))
            (cx, cy), R = self._dial()
            tip = (cx + (R - 2 * z) * math.cos(a), cy + (R - 2 * z) * math.sin(a))
            self._poly([(cx, cy), tip], _PEGGED if abs(v) > M else _SWEPT, 2.0)
            self._text(cx - R - 8 * z, 6 * z, _speed_text(v), right=True)
        self._text(8 * z + self._name_width() + 18 * z, 6 * z, _label(f, k))
        return self.buf

    def _name_width(self) -> int:
        if not hasattr(self, "_nw"):
            self._nw = int(self.font.getlength(self.name))
        return self._nw


# ---- writers -----------------------------------------------------------------------


class _Progress:
    """A tqdm bar on stderr that appears only after 2 s of work."""

    def __init__(self, total: int, enabled: bool | None):
        if enabled is None:
            enabled = not os.environ.get("DISCWALKER_QUIET")
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, desc="animation", unit="frame", delay=PROGRESS_DELAY, file=sys.stderr
            )

    def update(self):
        if self.bar is not None:
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _ffmpeg() -> str | None:
    """The ffmpeg binary of the ``imageio-ffmpeg`` wheel (or ``IMAGEIO_FFMPEG_EXE``)."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        warnings.warn(f"mp4 not written: no ffmpeg ({exc})", stacklevel=3)
        return None


class _Mp4:
    """Pipes RGBA frames to ffmpeg (libx264, yuv420p, +faststart)."""

    def __init__(self, exe: str, path: Path, width: int, height: int, fps: float):
        self.path = path
        self.log = tempfile.TemporaryFile()
        cmd = [
            exe,
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgba",
            "-s",
            f"{width}x{height}",
            "-r",
            f"{fps:.10g}",
            "-i",
            "-",
            "-an",
            "-c:v",
            "libx264",
            "-preset",
            "veryfast",
            "-crf",
            "23",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
            str(path),
        ]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=self.log)
        self.failed = False

    def write(self, rgba: np.ndarray) -> None:
        if self.failed:
            return
        try:
            self.proc.stdin.write(memoryview(rgba).cast("B"))
        except (BrokenPipeError, OSError):
            self.failed = True

    def close(self, abort: bool = False) -> bool:
        try:
            self.proc.stdin.close()
        except OSError:
            self.failed = True
        if abort:
            self.proc.kill()
        rc = self.proc.wait()
        self.log.seek(0)
        err = self.log.read().decode(errors="replace").strip()
        self.log.close()
        if abort:
            self.path.unlink(missing_ok=True)
            return False
        if rc != 0 or self.failed:
            warnings.warn(f"mp4 not written: ffmpeg failed ({err or rc})", stacklevel=3)
            self.path.unlink(missing_ok=True)
            return False
        return True


def _gif_palette(colors: list[str], levels=(0.25, 0.5, 0.75)):
    """A 'P' image whose palette holds ``colors``, each blended over white at
    ``levels``, and the blends of the overlaps the drawing has (lines on the
    ground's fill, on the disc, on the swept sector): the shades that
    antialiasing makes.  Returns ``(image, number of colours)``."""
    from PIL import Image

    pairs = [(c, _WHITE) for c in colors]
    pairs += [(c, _GROUND_FILL) for c in (_GROUND, _INK, _STANCE, _SWING, _FAINT)]
    pairs += [(_INK, _DISC), (_SWEPT, _DISC), (_INK, _SWEPT), (_DISC, _STANCE), (_DISC, _SWING)]
    out = [np.array(_rgb(c)) for c in colors]
    for fg, bg in pairs:
        f, b = np.array(_rgb(fg)), np.array(_rgb(bg))
        out += [a * f + (1 - a) * b for a in levels]
    pal, seen = [], set()
    for c in out:
        key = tuple(int(round(255 * v)) for v in c)
        if key not in seen:
            seen.add(key)
            pal.append(key)
    pal = pal[:256]
    img = Image.new("P", (1, 1))
    img.putpalette([v for c in pal for v in c])
    return img, len(pal)


class _Gif:
    """Writes a GIF frame by frame with Pillow's GIF encoder (its public
    ``getheader``/``getdata`` helpers): one global palette, each frame only
    where it differs from the previous one, so memory stays flat however
    long the walk."""

    def __init__(self, path: Path, colors: list[str]):
        self.path = path
        self.palette, self.n_colors = _gif_palette(colors)
        self.fp = None
        self.prev = None
        self.pending = None  # [frame image, offset, delay in cs], written once the next differs
        self.n_frames = 0

    def write(self, rgba: np.ndarray, delay_cs: int) -> None:
        from PIL import GifImagePlugin, Image

        h, w = rgba.shape[:2]
        rgb = Image.frombytes("RGB", (w, h), rgba, "raw", "RGBX")
        p = rgb.quantize(palette=self.palette, dither=Image.Dither.NONE)
        idx = np.asarray(p)
        if self.fp is None:
            self.fp = open(self.path, "wb")  # noqa: SIM115 - closed in close()
            header, _ = GifImagePlugin.getheader(p, info={"loop": 0, "optimize": False})
            for b in header:
                self.fp.write(b)
            frame, offset = p, (0, 0)
        else:
            diff = idx != self.prev
            rows, cols = np.flatnonzero(diff.any(axis=1)), np.flatnonzero(diff.any(axis=0))
            if rows.size == 0:  # unchanged: the previous frame stays longer
                self.pending[2] += delay_cs
                return
            y0, y1, x0, x1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
            frame, offset = p.crop((x0, y0, x1, y1)), (x0, y0)
        self._flush()
        self.pending = [frame, offset, delay_cs]
        self.prev = idx
        self.n_frames += 1

    def _flush(self):
        from PIL import GifImagePlugin

        if self.pending is not None:
            frame, offset, delay = self.pending
            for b in GifImagePlugin.getdata(frame, offset=offset, duration=10 * max(delay, 1)):
                self.fp.write(b)
            self.pending = None

    def close(self, abort: bool = False) -> bool:
        if self.fp is None:
            return False
        self._flush()
        self.fp.write(b";")
        self.fp.close()
        if abort:
            self.path.unlink(missing_ok=True)
            return False
        return True


def _gif_delays(n_frames: int, every: int, fps: float) -> list[int]:
    """Delays [cs] of the GIF's frames (every ``every``-th of ``n_frames`` at
    ``fps``), rounded so that the elapsed time stays real: frame ``j`` starts
    at ``round(100 j every / fps)`` centiseconds."""
    n = len(range(0, n_frames, every))
    starts = np.round(100.0 * every * np.arange(n + 1) / fps).astype(int)
    return [int(v) for v in np.maximum(np.diff(starts), 1)]


# ---- HTML player -------------------------------------------------------------------


def _html_data(f: dict, robot_name: str) -> dict:
    def arr(a, nd=5):
        return None if a is None else np.round(np.asarray(a, dtype=float), nd).tolist()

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
        "tick": f["tick"],
        "colors": {
            "stance": _STANCE,
            "swing": _SWING,
            "torso": _TORSO,
            "disc": _DISC,
            "swept": _SWEPT,
        },
        "t": arr(f["t"]),
        "step": np.asarray(f["step"]).tolist(),
        "stance_foot": arr(f["stance_foot"]),
        "swing_foot": arr(f["swing_foot"]),
        "hip": arr(f["hip"]),
        "torso_top": arr(f["torso_top"]),
        "disc": arr(f["disc"]),
        "disc_marker": arr(f["disc_marker"]),
        "disc_angle": arr(f["disc_angle"]),
        "disc_swept": arr(f["disc_swept"]),
        "disc_speed": arr(f["disc_speed"], 3),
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
<p>The dark sector on the disc is the angle it turned since the previous frame.</p>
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
    for (var i = Math.ceil((cx - half) / D.tick); i * D.tick <= cx + half; i++) {
      var xt = i * D.tick, len = (i % 5 === 0 ? 14 : 7) / scale;
      seg([xt, groundZ(xt)], [xt, groundZ(xt) - len], "#444", 1.5);
    }
    var sf = D.stance_foot[k], wf = D.swing_foot[k], hp = D.hip[k];
    seg(sf, hp, D.colors.stance, 6);
    seg(hp, wf, D.colors.swing, 6);
    if (D.torso_top) { seg(hp, D.torso_top[k], D.colors.torso, 8); }
    var text = "step " + D.step[k] + "   t = " + D.t[k].toFixed(3) + " s";
    if (D.disc) {
      var c = D.disc[k], m = D.disc_marker[k], R = D.disc_radius * scale;
      ctx.fillStyle = D.colors.disc;
      ctx.beginPath(); ctx.arc(X(c[0]), Z(c[1]), R, 0, 2 * Math.PI); ctx.fill();
      var sw = D.disc_swept[k], th = D.disc_angle[k];
      if (Math.abs(sw) > 1e-3) {
        // canvas angles: clockwise from +x; the marker is at th - pi/2
        ctx.fillStyle = D.colors.swept; ctx.beginPath(); ctx.moveTo(X(c[0]), Z(c[1]));
        if (Math.abs(sw) >= 2 * Math.PI) { ctx.arc(X(c[0]), Z(c[1]), R, 0, 2 * Math.PI); }
        else { ctx.arc(X(c[0]), Z(c[1]), R, th - sw - Math.PI / 2, th - Math.PI / 2, sw < 0); }
        ctx.closePath(); ctx.fill();
      }
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.arc(X(c[0]), Z(c[1]), R, 0, 2 * Math.PI); ctx.stroke();
      seg(c, m, "#000", 3);
      if (D.disc_speed) { text += "   disc " + D.disc_speed[k].toFixed(2) + " rad/s"; }
    }
    var s = 9;
    ctx.fillStyle = D.colors.stance;
    ctx.beginPath(); ctx.moveTo(X(sf[0]), Z(sf[1]) - s);
    ctx.lineTo(X(sf[0]) - s, Z(sf[1]) + s * 0.6); ctx.lineTo(X(sf[0]) + s, Z(sf[1]) + s * 0.6);
    ctx.closePath(); ctx.fill();
    ctx.fillStyle = "#000";
    ctx.beginPath(); ctx.arc(X(hp[0]), Z(hp[1]), 5, 0, 2 * Math.PI); ctx.fill();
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
    fps=DEFAULT_FPS,
    speed=1.0,
    max_frames=None,
    formats=FORMATS,
    progress: bool | None = None,
) -> list[Path]:
    """Write animations of a walk; returns the paths actually written.

    ``stem`` is the output path without extension: ``stem.mp4`` (H.264 at
    ``fps``, through the ``imageio-ffmpeg`` wheel's ffmpeg; skipped with a
    warning only if that binary is missing or fails), ``stem.gif`` (every
    ``ceil(fps / GIF_MAX_FPS)``-th frame at ``GIF_SCALE`` of the size, one
    palette, real-time delays in whole centiseconds) and ``stem.html`` (a
    self-contained player: the frame data as inline JSON drawn on a
    ``<canvas>`` with a play/pause button, a frame slider and the step/time
    label; no external resources).  ``formats`` selects among ``'gif'``,
    ``'mp4'``, ``'html'``.  Frames, rate, ``max_frames`` and camera as in
    :func:`frames` (default: ``fps = 25`` at real time, no frame limit);
    what is drawn in the module docstring.  ``progress``: a progress bar on
    stderr after 2 s of work (``None``: unless ``DISCWALKER_QUIET`` is set).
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

    want_mp4, want_gif = "mp4" in formats, "gif" in formats
    exe = _ffmpeg() if want_mp4 else None
    if exe is not None or want_gif:
        mp4 = None
        if exe is not None:
            canvas = _Canvas(f, name)
            mp4 = _Mp4(exe, path("mp4"), canvas.width, canvas.height, f["fps"])
        gif = every = delays = None
        if want_gif:
            every = _gif_every(f["fps"])
            delays = _gif_delays(f["n_frames"], every, f["fps"])
            gif_canvas = _Canvas(f, name, zoom=GIF_SCALE)
            gif = _Gif(path("gif"), _PALETTE)
        bar = _Progress(f["n_frames"], progress)
        ok = False
        try:
            for k in range(f["n_frames"]):
                if mp4 is not None:
                    mp4.write(canvas.draw(k))
                if gif is not None and k % every == 0:
                    gif.write(gif_canvas.draw(k), delays[k // every])
                bar.update()
            ok = True
        finally:
            bar.close()
            if mp4 is not None and mp4.close(abort=not ok):
                written.append(mp4.path)
            if gif is not None and gif.close(abort=not ok):
                written.insert(0, gif.path)
    if "html" in formats:
        p = path("html")
        _write_html(f, name, p)
        written.append(p)
    order = {"gif": 0, "mp4": 1, "html": 2}
    return sorted(written, key=lambda p: order[p.suffix[1:]])
