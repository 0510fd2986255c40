"""Raster drawing of the animation's frames (see :mod:`discwalker.viz.animation`):
the palette, the drawing constants and :class:`_Canvas`, which draws a frame
of the walk (legs, torso, disc with its swept sector and speed dial, ground,
label) into one RGBA buffer with matplotlib's Agg renderer and Pillow text."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: Drawn disc radius as a fraction of the leg length (for drawing only).
DISC_RADIUS = 0.2


#: Torso length drawn when the torso's centre of mass is at the hip.
TORSO_FALLBACK = 0.3


#: Pixels of the robot's view (width x height), about; the header band is extra.
VIEW_PIXELS = 260_000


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


def _label(f: dict, k: int) -> str:
    digits = max(2, int(math.ceil(-math.log10(f["dt"]))) + 1) if f["dt"] > 0 else 3
    return f"step {int(f['step'][k])}   t = {f['t'][k]:.{digits}f} s"


def _speed_text(w: float) -> str:
    return f"disc {w:+.3g} rad/s" if abs(w) >= 1e-3 else "disc 0 rad/s"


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
        keys = ("stance_foot", "swing_foot", "hip", "torso_top", "disc", "disc_marker")
        for key in keys + ("stance_knee", "swing_knee"):
            p = f.get(key)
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
        self._poly([sf, px["stance_knee"], hp] if "stance_knee" in px else [sf, hp], _STANCE, 5.0)
        self._poly([hp, px["swing_knee"], wf] if "swing_knee" in px else [hp, wf], _SWING, 5.0)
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
