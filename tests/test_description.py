"""Robot description: presets, TOML format, validation messages, CLI errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

import discwalker as dw
from discwalker.description import load_params, parse_params, to_toml

GOOD = """
[robot]
name = "test"
[environment]
gravity = 9.81
slope = 0.0
friction = 0.8
[leg]
length = 0.8
mass = 2.0
com = 0.4
inertia = 0.1
[hip]
mass = 4.0
[disc]
mass = 2.0
inertia = 0.0225
mount = "hip"
"""


def test_good_file_parses():
    p = parse_params(GOOD, "good.toml")
    assert p.coordinates == ("q_d", "q_r", "q_N")
    assert p.total_mass == pytest.approx(10.0)


def test_compass_gait_preset_matches_goswami():
    # Goswami, Thuilot, Espiau (1998): a = b = 0.5 m, m = 5 kg, m_H = 10 kg, 3 deg slope.
    p = load_params("compass_gait")
    assert (p.leg.length, p.leg.mass, p.leg.com, p.hip_mass) == (1.0, 5.0, 0.5, 10.0)
    assert p.environment.slope == 0.0525 and p.environment.gravity == 9.81
    assert p.disc is None and p.coordinates == ("q_r", "q_N")


def test_torso_disc_preset_matches_westervelt():
    # Westervelt et al. (2007) three-link walker: r = 1, m = 5, M_H = 15, M_T = 10, L = 0.5.
    p = load_params("torso_disc")
    assert (p.leg.length, p.leg.mass, p.hip_mass) == (1.0, 5.0, 15.0)
    assert (p.torso.mass, p.torso.com) == (10.0, 0.5)
    assert p.coordinates == ("q_d", "q_r", "q_t", "q_N")


@pytest.mark.parametrize("name", dw.preset_names())
def test_presets_name_their_source_and_round_trip(name):
    p = load_params(name)
    assert p.source, f"preset {name} must state its parameter source"
    assert parse_params(to_toml(p)) == p


def _edit(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


BAD = {
    "unknown field": (_edit("mass = 4.0", "mass = 4.0\ncolour = 3"), ["hip.colour", "allowed"]),
    "unknown section": (GOOD + "\n[wings]\nspan = 1\n", ["[wings]", "allowed"]),
    "wrong type": (_edit("length = 0.8", 'length = "long"'), ["leg.length", "'long'", "number"]),
    "missing field": (_edit("inertia = 0.1\n", ""), ["leg.inertia", "missing"]),
    "missing section": (_edit("[hip]\nmass = 4.0\n", ""), ["[hip]", "missing"]),
    "zero mass": (
        _edit("[hip]\nmass = 4.0\n[disc]\nmass = 2.0", "[hip]\nmass = 4.0\n[disc]\nmass = 0.0"),
        ["disc.mass", "= 0", "> 0"],
    ),
    "negative mass": (_edit("mass = 2.0\ncom", "mass = -2.0\ncom"), ["leg.mass", "-2", "> 0"]),
    "zero length": (_edit("length = 0.8", "length = 0.0"), ["leg.length", "= 0", "> 0"]),
    "negative length": (_edit("length = 0.8", "length = -1.0"), ["leg.length", "-1", "> 0"]),
    "negative inertia": (_edit("inertia = 0.1", "inertia = -0.1"), ["leg.inertia", "-0.1", ">= 0"]),
    "zero disc inertia": (
        _edit("inertia = 0.0225", "inertia = 0.0"),
        ["disc.inertia", "= 0", "> 0"],
    ),
    "com outside leg": (
        _edit("com = 0.4", "com = 0.9"),
        ["leg.com", "0.9", "between 0 (the foot) and leg.length = 0.8"],
    ),
    "negative com": (_edit("com = 0.4", "com = -0.1"), ["leg.com", "-0.1", "between 0"]),
    "NaN": (_edit("gravity = 9.81", "gravity = nan"), ["environment.gravity", "nan", "finite"]),
    "bad mount": (_edit('mount = "hip"', 'mount = "knee"'), ["disc.mount", "knee", "hip, torso"]),
    "unequal legs": (
        _edit(
            "[leg]\nlength = 0.8\nmass = 2.0\ncom = 0.4\ninertia = 0.1",
            "[[legs]]\nlength = 0.8\nmass = 2.0\ncom = 0.4\ninertia = 0.1\n"
            "[[legs]]\nlength = 0.8\nmass = 2.5\ncom = 0.4\ninertia = 0.1",
        ),
        ["legs[1].mass", "2.5", "identical"],
    ),
    "not toml": ("[robot\nname=", ["not valid TOML"]),
    "limit on unknown joint": (
        GOOD + "\n[limits]\ntorque = { q_x = 3.0 }\n",
        ["limits.torque.q_x", "q_d, q_r"],
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_files_are_refused_with_a_precise_message(case, tmp_path):
    text, needles = BAD[case]
    path = tmp_path / "bad_robot.toml"
    path.write_text(text)
    with pytest.raises(dw.InputError, match=re.escape(str(path))) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg
    for needle in needles:
        assert needle in msg, f"{case}: {needle!r} not in {msg!r}"


@pytest.mark.parametrize("case", ["unknown field", "com outside leg", "unequal legs", "NaN"])
def test_cli_bad_robot_exits_2_with_one_line(case, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD[case][0])
    res = subprocess.run(
        [sys.executable, "-m", "discwalker.cli", "robots", "show", str(path)],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and str(path) in lines[0], res.stderr


def test_cli_robots_show_json_lists_every_parameter_with_unit():
    res = subprocess.run(
        [sys.executable, "-m", "discwalker.cli", "robots", "show", "compass_disc", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    data = json.loads(res.stdout)
    assert data["name"] == "compass_disc"
    assert data["coordinates"] == ["q_d", "q_r", "q_N"]
    assert data["params"]["disc_inertia"] == {
        "value": 0.0108,
        "unit": "kg m^2",
        "description": "disc rotational inertia about its axis",
    }
    assert all("unit" in v for v in data["params"].values())


def test_cli_lists_presets_and_prints_urdf():
    out = subprocess.run(
        [sys.executable, "-m", "discwalker.cli", "robots"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for name in dw.preset_names():
        assert name in out
    urdf = subprocess.run(
        [sys.executable, "-m", "discwalker.cli", "robots", "urdf", "torso_disc"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for joint in ("q_N", "q_r", "q_t", "q_d"):
        assert f'joint name="{joint}" type="revolute"' in urdf


def test_with_params_validates_names_and_values():
    p = load_params("compass_disc")
    assert p.with_params(leg_mass=2.2).leg.mass == 2.2
    with pytest.raises(dw.InputError, match="torso_mass"):
        p.with_params(torso_mass=1.0)
    with pytest.raises(dw.InputError, match="leg.mass"):
        p.with_params(leg_mass=-1.0)
