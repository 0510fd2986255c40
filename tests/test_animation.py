"""Animation of walks: uniform resampling, GIF/MP4/HTML output."""

from __future__ import annotations

import json
import math
import re
import shutil
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

import discwalker as dw
from discwalker.analysis.passive import find_passive_cycle
from discwalker.closedloop.loop import Checks, ClosedLoop
from discwalker.errors import InputError
from discwalker.viz import animation
from discwalker.viz.animation import animate, frames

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
    from discwalker.gait.design import design_gait, nominal_velocity

    r2 = dw.load_robot("compass_disc")
    g = design_gait(r2, step_angle=np.radians(12))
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


def test_max_frames_lowers_the_rate(passive):
    r, tr = passive
    f = frames(r, tr, fps=FPS, max_frames=10)
    assert f["n_frames"] == 10
    assert f["t"][0] == tr.t[0] and f["t"][-1] == tr.t[-1]
    assert f["fps"] < FPS
    np.testing.assert_allclose(f["fps"] * f["dt"], 1.0)


def test_frames_show_last_sample_at_or_before(passive):
    r, tr = passive
    f = frames(r, tr, fps=100)
    s = f["sample"]
    assert np.all(tr.t[s] <= f["t"])
    later = s + 1 < len(tr.t)
    assert np.all(tr.t[s[later] + 1] > f["t"][later])
    np.testing.assert_array_equal(f["step"], tr.step_index[s] + 1)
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
    with pytest.raises(InputError, match="formats"):
        animate(r, tr, tmp_path / "x", formats=("avi",))


# ---- files ------------------------------------------------------------------------


def test_gif_frames(passive, passive_files):
    r, tr = passive
    gif = by_suffix(passive_files, "gif")
    assert gif is not None and gif.exists() and gif.name == "passive.gif"
    with Image.open(gif) as im:
        assert im.n_frames == expected_count(tr)
        im.seek(im.n_frames // 2)
        pix = np.asarray(im.convert("RGB"), dtype=float)
    assert pix.var() > 0


def test_gif_frames_disc(disc_walk, disc_files):
    _, tr2 = disc_walk
    assert [p.name for p in disc_files] == ["disc.walk.gif", "disc.walk.html"]
    with Image.open(disc_files[0]) as im:
        assert im.n_frames == expected_count(tr2)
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


def test_mp4_only_with_ffmpeg(passive_files):
    mp4 = by_suffix(passive_files, "mp4")
    if shutil.which("ffmpeg") is None:
        assert mp4 is None
    else:
        assert mp4 is not None and mp4.exists() and mp4.stat().st_size > 0
    for p in passive_files:
        assert p.exists()


def test_mp4_skipped_when_ffmpeg_absent(passive, tmp_path, monkeypatch):
    r, tr = passive
    monkeypatch.setattr(animation.shutil, "which", lambda name: None)
    out = animate(r, tr, tmp_path / "walk", fps=FPS, formats=("mp4", "html"))
    assert out == [tmp_path / "walk.html"]
    assert not (tmp_path / "walk.mp4").exists()


def test_html_player_script_runs_in_node(tmp_path, disc_walk):
    """The player's inline script runs (node, a stub DOM) and draws frames."""
    import shutil
    import subprocess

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
