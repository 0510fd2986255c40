"""The motor model: fields of the robot file (validated), torque-speed lines
that cap the torque at speed, the reflected rotor inertia on the mass
matrix's diagonal (hand derivation: for a rotor geared N:1 to joint i,
T_rotor = 1/2 J (N dq_i)^2 adds N^2 J to D_ii)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import discwalker as dw
from conftest import designed, discwalker_cli, robot
from discwalker.closedloop import layout as L
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.description.params import Limits, Motor
from discwalker.errors import InputError


def test_motor_fields_are_validated_and_contradictions_refused(tmp_path):
    r = dw.load_robot("compass_disc")
    p = r.params
    assert set(p.motors) == {"q_d", "q_r"} and p.motors["q_d"].armature == pytest.approx(
        16 * 1.2e-4
    )
    with pytest.raises(InputError, match="motors.no_load_speed"):
        Motor(no_load_speed=-1.0, stall_torque=1.0)
    with pytest.raises(InputError, match="gear_ratio"):
        Motor(no_load_speed=1.0, stall_torque=1.0, gear_ratio=0.5)
    with pytest.raises(InputError, match=r"motors.q_d.stall_torque.*must be >= the torque limit"):
        dataclasses.replace(p, limits=Limits({"q_d": 30.0}))
    with pytest.raises(InputError, match=r"\[motors.q_x\]"):
        dataclasses.replace(p, motors={"q_x": p.motors["q_d"]})
    # the TOML form round-trips and a bad field is named with its coordinate
    from discwalker.description.loader import load_params, to_toml

    f = tmp_path / "r.toml"
    f.write_text(to_toml(p))
    assert load_params(f).motors == p.motors
    f.write_text(to_toml(p).replace("stall_torque = 24.0", "stall_torque = -24.0"))
    with pytest.raises(InputError, match=r"motors.q_d.stall_torque"):
        load_params(f)


def loop_and_start(motors):
    r = robot("compass_disc")
    g = designed("compass_disc", 12)
    loop = ClosedLoop(r, PaperController(r, g).blocks(), motors=motors)
    x0 = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]
    return r, loop, x0


def test_reflected_inertia_adds_to_the_diagonal_of_the_plant():
    r, loop, x0 = loop_and_start(True)
    data = loop.data(0.0, x0[:3])
    x = np.r_[0.1, -0.3, 0.2, 1.5, -0.7, 0.9]
    loop.loop.accel(0.0, x, data)
    W = loop.loop.W_DDQ + int(data[L.HEADER["scratch"]])
    ddq = data[W : W + 3].copy()
    u = data[loop.loop.W_U + int(data[L.HEADER["scratch"]]) :][:2].copy()
    q, dq = x[:3], x[3:]
    D = r.mass_matrix(q) + np.diag(
        [r.params.motors["q_d"].armature, r.params.motors["q_r"].armature, 0.0]
    )
    rhs = np.r_[u, 0.0] - r.bias(q, dq)
    assert np.allclose(D @ ddq, rhs, atol=1e-10)


def test_plant_clips_to_the_torque_speed_line_and_the_current_limit():
    """The plant's motors (motor_clip): the line -stall (1 + w/w0) <= u <= stall
    (1 - w/w0) and |u| <= stall, by hand at a few speeds; the law itself stays
    inside (tests/test_envelope.py), so this is what a held or noisy command
    meets."""
    r, loop, x0 = loop_and_start(True)
    data = loop.data(0.0, x0[:3])
    mot = r.params.motors
    sd, wd = mot["q_d"].stall_torque, mot["q_d"].no_load_speed
    cases = [  # (u, dq) -> clipped u of the disc motor
        ((30.0, 0.0), sd),  # above stall at rest
        ((-30.0, 0.0), -sd),
        ((sd, 0.5 * wd), 0.5 * sd),  # half the stall torque left at half speed
        ((-sd, 0.5 * wd), -sd),  # braking: the current limit, not the line's 1.5 stall
        ((5.0, 1.2 * wd), -0.2 * sd),  # past no-load the motor only brakes
        ((3.0, 0.1 * wd), 3.0),  # inside: untouched
    ]
    for (u0, w), want in cases:
        u = np.array([u0, 0.0])
        dq = np.array([w, 0.0, 0.0])
        clipped = loop.loop.motor_clip(u, dq, data)
        assert u[0] == pytest.approx(want, abs=1e-12)
        assert clipped == (u0 != want)


def test_motor_model_walks_from_the_orbit_and_needs_motor_tables():
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario

    tr = build_scenario(Experiment.from_values({"from_orbit": True, "motors": True})).simulate(
        steps=5
    )
    assert tr.status.ok
    r = dw.load_robot("compass_gait")
    with pytest.raises(InputError, match=r"needs \[motors"):
        ClosedLoop(r, motors=True)


def test_design_refuses_a_disc_speed_limit_it_cannot_keep_and_names_it(tmp_path):
    """`design` honours limits.max_disc_speed (gait/constraints.py
    envelope_margins): the paper's robot's orbit swings the disc to 46 rad/s;
    with a 5 rad/s limit no gait exists, and the command exits 2 naming the
    limit and the speed the best gait it found needs."""
    import re

    from discwalker.description.loader import to_toml

    p = dataclasses.replace(
        dw.load_robot("compass_disc").params, limits=Limits({}, max_disc_speed=5.0)
    )
    f = tmp_path / "slow_disc.toml"
    f.write_text(to_toml(p))
    res = discwalker_cli("design", "--robot", f, "--no-cache")
    assert res.returncode == 2, res.stdout + res.stderr
    m = re.search(
        r"the gait needs a disc speed of ([0-9.]+) rad/s > limits.max_disc_speed = 5", res.stderr
    )
    assert m, res.stderr
    assert float(m.group(1)) > 5.0
