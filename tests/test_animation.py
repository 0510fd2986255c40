"""Animation of walks: uniform resampling, MP4/GIF/HTML output, the disc's
swept sector and dial, progress, the ``animate`` command."""

from __future__ import annotations

import json
import math
import re
import subprocess
from types import SimpleNamespace

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

import discwalker as dw
from conftest import designed, discwalker_cli, robot
from discwalker.analysis.passive import find_passive_cycle
from discwalker.closedloop.loop import Checks, ClosedLoop
from discwalker.errors import InputError
from discwalker.viz import animation
from discwalker.viz.animation import animate, frames, playback

FPS = 20


def expected_count(traj, fps=FPS, speed=1.0):
    return int(math.floor((traj.t[-1] - traj.t[0]) * fps / speed + 1e-9)) + 1


@pytest.fixture(scope="module")
def passive():
    r = dw.load_robot("compass_gait")
    cyc = find_passive_cycle(r)
    tr = ClosedLoop(r, checks=Checks(friction=False)).simulate(cyc.x_plus, steps=3)
    assert tr.status.ok and tr.n_steps == 3
    return r, tr


@pytest.fixture(scope="module")
def disc_walk():
    from discwalker.control.controllers import PaperController
    from discwalker.gait.design import nominal_velocity

    r2 = robot("compass_disc")
    g = designed("compass_disc", 12)
    Q, DQ = nominal_velocity(r2, g, [g.q_plus])
    tr2 = ClosedLoop(r2, PaperController(r2, g).blocks()).simulate(np.r_[Q[0], DQ[0]], steps=2)
    assert tr2.status.ok
    return r2, tr2


@pytest.fixture(scope="module")
def passive_files(passive, tmp_path_factory):
    r, tr = passive
    stem = tmp_path_factory.mktemp("anim") / "passive"
    return animate(r, tr, stem, fps=FPS)


@pytest.fixture(scope="module")
def disc_files(disc_walk, tmp_path_factory):
    r2, tr2 = disc_walk
    stem = tmp_path_factory.mktemp("anim") / "disc.walk"  # a dot in the name is kept
    return animate(r2, tr2, stem, fps=FPS, formats=("gif", "html"))


def by_suffix(paths, ext):
    hits = [p for p in paths if p.suffix == f".{ext}"]
    return hits[0] if hits else None


def html_data(path):
    text = path.read_text(encoding="utf-8")
    m = re.search(r'<script id="frames" type="application/json">(.*?)</script>', text, re.S)
    assert m, "embedded JSON frame data not found"
    return text, json.loads(m.group(1))


# ---- frames ---------------------------------------------------------------------


def test_frame_count_and_uniform_times(passive):
    r, tr = passive
    f = frames(r, tr, fps=FPS)
    n = expected_count(tr)
    assert f["n_frames"] == n == len(f["t"])
    for key in ("sample", "step", "stance_foot", "swing_foot", "hip"):
        assert len(f[key]) == n
    assert f["t"][0] == tr.t[0]
    np.testing.assert_allclose(np.diff(f["t"]), 1.0 / FPS, rtol=1e-12)
    assert f["t"][-1] <= tr.t[-1]
    assert f["fps"] == FPS
    # slow motion: twice the frames
    assert frames(r, tr, fps=FPS, speed=0.5)["n_frames"] == expected_count(tr, speed=0.5)
    # no torso, no disc
    assert f["torso_top"] is None and f["disc"] is None and f["disc_marker"] is None


def test_max_frames_lowers_the_rate_and_says_so(passive):
    r, tr = passive
    f = frames(r, tr, fps=FPS, max_frames=10)
    assert f["n_frames"] == 10 and f["capped"]
    assert f["t"][0] == tr.t[0] and f["t"][-1] == tr.t[-1]
    assert f["fps"] < FPS
    np.testing.assert_allclose(f["fps"] * f["dt"], 1.0)
    line = playback(tr, fps=FPS, max_frames=10)
    assert line.startswith("10 frames at ") and "lowered the rate from the 20 fps" in line


def test_default_is_real_time_at_25_fps_without_a_frame_cap(passive):
    """A 60 s walk: 1501 frames at 25 fps, nothing capped (the old default
    capped at 300 frames, i.e. 5 fps)."""
    r, _ = passive
    n = 200
    traj = SimpleNamespace(
        t=np.linspace(0.0, 60.0, n),
        q=np.tile([0.4, 0.2], (n, 1)),
        stance_x=np.zeros(n),
        stance_z=np.zeros(n),
        step_index=np.zeros(n, dtype=int),
    )
    f = frames(r, traj)
    assert f["fps"] == 25 and f["n_frames"] == 1501 and not f["capped"]
    np.testing.assert_allclose(f["dt"], 0.04)
    line = playback(traj)
    assert line.startswith("1501 frames at 25 fps, 60.0 s (real time)")
    assert "GIF at 12.5 fps (1 frame in 2)" in line and "lowered" not in line


def test_frames_show_last_sample_at_or_before(passive):
    r, tr = passive
    f = frames(r, tr, fps=100)
    s = f["sample"]
    assert np.all(tr.t[s] <= f["t"])
    later = s + 1 < len(tr.t)
    assert np.all(tr.t[s[later] + 1] > f["t"][later])
    np.testing.assert_array_equal(f["step"], tr.step_index[s])  # 0-based, as the CLI
    # positions are the robot's points shifted to the world stance foot
    k = len(s) // 2
    pts = r.points(tr.q[s[k]]) + (tr.stance_x[s[k]], tr.stance_z[s[k]])
    np.testing.assert_allclose(f["hip"][k], pts[r.point_names().index("hip")])
    np.testing.assert_allclose(f["stance_foot"][k], (tr.stance_x[s[k]], tr.stance_z[s[k]]))


def test_feet_advance_at_impacts(passive):
    r, tr = passive
    L = r.params.leg.length
    f = frames(r, tr, fps=100)
    new = np.flatnonzero(np.diff(f["step"]) > 0) + 1
    assert len(new) >= 2
    for k in new:
        # the new swing foot is the old stance foot (it may have moved a little since)
        assert np.linalg.norm(f["swing_foot"][k] - f["stance_foot"][k - 1]) < 0.1 * L
        assert f["stance_foot"][k][0] > f["stance_foot"][k - 1][0] + 0.2 * L
    # frames showing the post-impact sample itself: exactly the old stance foot
    post = np.flatnonzero(np.diff(tr.step_index) > 0) + 1
    exact = [k for k in new if f["sample"][k] in post]
    assert exact
    for k in exact:
        np.testing.assert_allclose(f["swing_foot"][k], f["stance_foot"][k - 1], atol=1e-9)


def test_disc_marker_rotates(disc_walk):
    r2, tr2 = disc_walk
    f = frames(r2, tr2, fps=FPS)
    assert f["n_frames"] == expected_count(tr2)
    c, m = f["disc"], f["disc_marker"]
    d = m - c
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]), f["disc_radius"])
    angle = np.unwrap(np.arctan2(d[:, 0], d[:, 1]))  # from the vertical, (sin, cos)
    assert np.max(np.abs(np.diff(angle))) > 1e-3
    assert np.ptp(angle) > 0.5
    np.testing.assert_allclose(np.sin(angle), np.sin(f["disc_angle"]), atol=1e-9)
    k = len(f["t"]) // 2
    th = r2.absolute_angles(tr2.q[f["sample"][k]])["disc"]
    np.testing.assert_allclose(d[k], f["disc_radius"] * np.array([np.sin(th), np.cos(th)]))
    # the disc sits on the hip axis of this robot
    np.testing.assert_allclose(c, f["hip"], atol=1e-12)


def test_torso_top_and_camera(rng):
    r = dw.load_robot("torso_disc")
    n = 12
    q = rng.uniform(-0.3, 0.3, (n, r.n))
    traj = SimpleNamespace(
        t=np.linspace(0.0, 1.1, n),
        q=q,
        stance_x=np.repeat([0.0, 0.4, 0.8], 4),
        stance_z=np.repeat([0.0, -0.02, -0.04], 4),
        step_index=np.repeat([0, 1, 2], 4),
    )
    f = frames(r, traj, fps=10)
    assert f["n_frames"] == 12
    length = np.linalg.norm(f["torso_top"] - f["hip"], axis=1)
    np.testing.assert_allclose(length, 2.0 * r.params.torso.com)
    # every drawn point is inside the fixed-size view that follows the hip
    cam = f["camera"]
    x0, z0 = f["ground_origin"]
    cx = f["hip"][:, 0]
    cz = z0 - np.tan(f["slope"]) * (cx - x0)
    for key in ("stance_foot", "swing_foot", "hip", "torso_top", "disc", "disc_marker"):
        p = f[key]
        assert np.all(np.abs(p[:, 0] - cx) <= cam["half_width"])
        assert np.all(p[:, 1] - cz >= cam["z_low"]) and np.all(p[:, 1] - cz <= cam["z_high"])


def test_bad_arguments(passive, tmp_path):
    r, tr = passive
    with pytest.raises(InputError, match="fps"):
        frames(r, tr, fps=0)
    with pytest.raises(InputError, match="max_frames"):
        frames(r, tr, max_frames=0)
    with pytest.raises(InputError, match="max_frames"):
        playback(tr, max_frames=2.5)
    with pytest.raises(InputError, match="formats"):
        animate(r, tr, tmp_path / "x", formats=("avi",))


# ---- files ------------------------------------------------------------------------

GIF_EVERY = math.ceil(FPS / animation.GIF_MAX_FPS)  # 2: the GIF plays at 10 fps


def gif_count(traj, fps=FPS):
    return len(range(0, expected_count(traj, fps), math.ceil(fps / animation.GIF_MAX_FPS)))


def test_files_written(passive_files, disc_files):
    assert [p.name for p in passive_files] == ["passive.gif", "passive.mp4", "passive.html"]
    assert [p.name for p in disc_files] == ["disc.walk.gif", "disc.walk.html"]
    for p in passive_files + disc_files:
        assert p.exists() and p.stat().st_size > 0


def test_mp4_plays_every_frame_in_real_time(passive, passive_files):
    """The MP4 is a real MP4 (an ISO 'ftyp' box first), H.264 at the asked
    rate, one video frame per animation frame, lasting the walk."""
    r, tr = passive
    mp4 = by_suffix(passive_files, "mp4")
    head = mp4.read_bytes()[:12]
    assert head[4:8] == b"ftyp"
    n = expected_count(tr)
    count, secs = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    assert count == n
    assert abs(secs - n / FPS) < 1.5 / FPS
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    assert meta["fps"] == FPS and "h264" in meta["codec"]
    w, h = meta["size"]
    assert w % 2 == 0 and h % 2 == 0 and 320 <= w <= 1280
    frames_rgb = [np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in reader]
    assert len(frames_rgb) == n
    mid = frames_rgb[n // 2].astype(int)
    # the stance leg is drawn in its colour (H.264 blurs colours a little)
    stance = np.array([0x1F, 0x5F, 0xA8])
    assert (np.abs(mid - stance).sum(axis=2) < 60).sum() > 100
    assert not np.array_equal(frames_rgb[0], frames_rgb[-1])


def test_gif_is_the_small_real_time_fallback(passive, passive_files):
    r, tr = passive
    gif = by_suffix(passive_files, "gif")
    mp4 = by_suffix(passive_files, "mp4")
    w, h = next(imageio_ffmpeg.read_frames(str(mp4)))["size"]
    with Image.open(gif) as im:
        assert im.n_frames == gif_count(tr)
        assert abs(im.size[0] - animation.GIF_SCALE * w) <= 2
        assert abs(im.size[1] - animation.GIF_SCALE * h) <= 2
        assert im.info["loop"] == 0
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
            if k == im.n_frames // 2:
                rgb = im.convert("RGB")
                pix = np.asarray(rgb, dtype=float)
                colors = rgb.getcolors(maxcolors=256)
    assert pix.var() > 0
    assert colors is not None and len(colors) <= 100
    # 10 fps: every delay is 100 ms, and the GIF lasts as long as the walk
    assert set(durations) == {1000 * GIF_EVERY // FPS}
    assert abs(sum(durations) / 1000 - gif_count(tr) * GIF_EVERY / FPS) < 1e-9


def test_gif_delays_keep_real_time_in_whole_centiseconds():
    """30 fps cannot be written in centiseconds: delays of 3 and 4 cs that add
    up to the real duration."""
    d = animation._gif_delays(90, 1, 30.0)
    assert len(d) == 90 and set(d) == {3, 4} and sum(d) == 300
    d = animation._gif_delays(100, 3, 30.0)  # every 3rd frame: 10 fps
    assert len(d) == 34 and set(d) == {10}


def test_gif_frames_disc(disc_walk, disc_files):
    _, tr2 = disc_walk
    with Image.open(disc_files[0]) as im:
        assert im.n_frames == gif_count(tr2)
        im.seek(im.n_frames // 2)
        assert np.asarray(im.convert("RGB"), dtype=float).var() > 0


def test_html_player(passive, passive_files, disc_walk, disc_files):
    for (_, tr), files in ((passive, passive_files), (disc_walk, disc_files)):
        page = by_suffix(files, "html")
        assert page is not None and page.exists()
        text, data = html_data(page)
        assert "<canvas" in text
        assert 'type="range"' in text and "Pause" in text
        assert "http://" not in text and "https://" not in text
        assert "<link" not in text and "src=" not in text
        n = expected_count(tr)
        assert data["n_frames"] == n == len(data["t"]) == len(data["hip"])
        assert f'"n_frames":{n}' in text
    _, data = html_data(by_suffix(disc_files, "html"))
    assert data["disc"] is not None and len(data["disc_marker"]) == data["n_frames"]
    assert len(data["disc_swept"]) == len(data["disc_speed"]) == data["n_frames"]


def test_mp4_skipped_with_a_warning_without_ffmpeg(passive, tmp_path, monkeypatch):
    r, tr = passive

    def missing():
        raise RuntimeError("No ffmpeg exe could be found")

    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", missing)
    with pytest.warns(UserWarning, match="mp4 not written: no ffmpeg"):
        out = animate(r, tr, tmp_path / "walk", fps=FPS, formats=("mp4", "gif", "html"))
    assert out == [tmp_path / "walk.gif", tmp_path / "walk.html"]
    assert not (tmp_path / "walk.mp4").exists()


def test_a_failing_ffmpeg_leaves_no_broken_mp4(passive, tmp_path, monkeypatch):
    r, tr = passive
    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", lambda: "false")
    with pytest.warns(UserWarning, match="mp4 not written: ffmpeg failed"):
        out = animate(r, tr, tmp_path / "walk", fps=FPS, formats=("mp4", "html"))
    assert out == [tmp_path / "walk.html"]
    assert not (tmp_path / "walk.mp4").exists()


def test_html_player_script_runs_in_node(tmp_path, disc_walk):
    """The player's inline script runs (node, a stub DOM) and draws frames."""
    import shutil

    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed: the HTML player's script cannot be executed")
    robot, traj = disc_walk
    files = animate(robot, traj, tmp_path / "p", fps=10, max_frames=20, formats=("html",))
    text, _ = html_data(files[0])
    data = re.search(
        r'<script id="frames" type="application/json">(.*?)</script>', text, re.S
    ).group(1)
    code = re.findall(r"<script>(.*?)</script>", text, re.S)[-1]
    stub = (
        "var calls = 0, frames = " + json.dumps(data) + ";\n"
        "var ctx = new Proxy({}, {get: function () { return function () { calls++; }; },"
        " set: function () { return true; }});\n"
        "function el(id) { return {textContent: frames, value: 0, max: 0, style: {},"
        " width: 400, height: 400, addEventListener: function () {},"
        " getContext: function () { return ctx; }}; }\n"
        "var document = {getElementById: el};\n"
        "var ticks = 0;\n"
        "var window = {requestAnimationFrame: function (f) { if (ticks++ < 5) f(ticks * 50); }};\n"
    )
    script = tmp_path / "run.js"
    script.write_text(stub + code + "\nif (calls < 10) { throw new Error('nothing drawn'); }\n")
    res = subprocess.run([node, str(script)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr


# ---- the disc: swept sector and dial -----------------------------------------------

SWEPT = np.array([0xA8, 0x5A, 0x00])
DISC = np.array([0xED, 0xB5, 0x64])


def _pixel(img, height, centre, radius, angle):
    x = centre[0] + radius * math.sin(angle)
    y = centre[1] + radius * math.cos(angle)
    return img[int(height - y), int(x)]


def test_swept_sector_shows_how_far_and_which_way_the_disc_turned(disc_walk):
    """In each frame the dark sector covers the angle turned since the last
    frame (area within a few per cent of |swept| / 2 pi), behind the marker
    and not ahead of it."""
    r2, tr2 = disc_walk
    f = frames(r2, tr2, fps=FPS)
    canvas = animation._Canvas(f, r2.name)
    H = canvas.height
    checked = 0
    for k in range(1, f["n_frames"]):
        swept, th = float(f["disc_swept"][k]), float(f["disc_angle"][k])
        if not 0.3 < abs(swept) < 4.0:
            continue
        img = canvas.draw(k)[:, :, :3].astype(int)
        cx, cy = canvas.px["disc"][k]
        R = f["disc_radius"] * canvas.scale
        yy, xx = np.mgrid[0:H, 0 : canvas.width]
        rr = np.hypot(xx + 0.5 - cx, (H - yy - 0.5) - cy)
        ring = (rr > 0.15 * R) & (rr < 0.9 * R)
        is_swept = ring & (np.abs(img - SWEPT).sum(axis=2) < 40)
        is_disc = ring & (np.abs(img - DISC).sum(axis=2) < 40)
        frac = is_swept.sum() / (is_swept.sum() + is_disc.sum())
        assert abs(frac - abs(swept) / (2 * np.pi)) < 0.03, (k, frac, swept)

        # world angles, from the vertical towards +x
        behind = _pixel(img, H, (cx, cy), 0.6 * R, th - swept / 2)
        ahead = _pixel(img, H, (cx, cy), 0.6 * R, th + swept / 4)
        assert np.abs(behind - SWEPT).sum() < 40
        assert np.abs(ahead - DISC).sum() < 40
        checked += 1
    assert checked > 10


def test_disc_speed_and_dial(disc_walk):
    r2, tr2 = disc_walk
    f = frames(r2, tr2, fps=FPS)
    w = tr2.dq[f["sample"]] @ r2.disc_row()
    np.testing.assert_allclose(f["disc_speed"], w)
    np.testing.assert_allclose(np.diff(f["disc_angle"]), f["disc_swept"][1:])
    assert f["disc_swept"][0] == 0
    M = f["dial_range"]
    assert M >= np.percentile(np.abs(w), animation.DIAL_PERCENTILE)
    mant = M / 10 ** math.floor(math.log10(M))
    assert min(abs(mant - m) for m in (1, 2, 5)) < 1e-9


def test_no_disc_no_dial(passive):
    r, tr = passive
    f = frames(r, tr, fps=FPS)
    assert f["dial_range"] is None and f["disc_speed"] is None and f["disc_swept"] is None


# ---- progress -----------------------------------------------------------------------


def test_progress_bar_on_stderr(passive, tmp_path, monkeypatch, capsys):
    r, tr = passive
    monkeypatch.setattr(animation, "PROGRESS_DELAY", 0.0)
    animate(r, tr, tmp_path / "a", fps=FPS, formats=("gif",), progress=True)
    err = capsys.readouterr().err
    assert "animation" in err and f"{expected_count(tr)}/{expected_count(tr)}" in err
    monkeypatch.setenv("DISCWALKER_QUIET", "1")
    animate(r, tr, tmp_path / "b", fps=FPS, formats=("gif",))
    assert capsys.readouterr().err == ""


# ---- the command ---------------------------------------------------------------------


def test_animate_command_writes_mp4_and_says_when_the_rate_was_lowered(tmp_path):
    cli = discwalker_cli
    out = tmp_path / "s"
    res = cli("simulate", "--steps", "2", "--from-orbit", "--out", out, "--no-figures")
    assert res.returncode == 0, res.stderr
    res = cli("animate", out)
    assert res.returncode == 0, res.stderr
    for ext in ("gif", "mp4", "html"):
        assert (out / f"animation.{ext}").exists()
    assert "at 25 fps" in res.stdout and "(real time)" in res.stdout
    n, secs = imageio_ffmpeg.count_frames_and_secs(str(out / "animation.mp4"))
    assert f"{n} frames at 25 fps" in res.stdout
    res = cli("animate", out, "--fps", "10", "--max-frames", "8")
    assert res.returncode == 0, res.stderr
    assert "8 frames at" in res.stdout
    assert "max_frames = 8 lowered the rate from the 10 fps asked for" in res.stdout
    assert imageio_ffmpeg.count_frames_and_secs(str(out / "animation.mp4"))[0] == 8


@pytest.mark.parametrize(
    "args,needle", [(["--fps", "0"], "--fps 0"), (["--max-frames", "0"], "--max-frames 0")]
)
def test_animate_command_refuses_a_bad_rate_in_one_line(tmp_path, args, needle):
    res = discwalker_cli("animate", tmp_path, *args)
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr
