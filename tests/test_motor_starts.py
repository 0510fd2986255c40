"""Every preset with a disc starts from rest within its own motors (the
constrained law, docs/motors.md): on the rigid engine it walks and converges
(analysis.metrics.converged_at), in MuJoCo it walks and its periods settle
(app.motors.settled_at); the disc stays inside its range and every torque
inside its motor's stall torque.  rabbit_disc starts from its default rest
posture, its gait's post-impact posture (tests/test_mujoco_kneed.py: why not
the straight-knee stance at -10 deg)."""

from __future__ import annotations

import pytest

from discwalker.app.motors import start_case

STEPS = 20
CASES = [
    ("compass_disc", "rigid"),
    ("compass_disc", "mujoco"),
    ("torso_disc", "rigid"),
    ("torso_disc", "mujoco"),
    ("rabbit_disc", "rigid"),
    ("rabbit_disc", "mujoco"),
]


@pytest.mark.slow
@pytest.mark.parametrize("robot,engine", CASES)
def test_preset_starts_from_rest_within_its_motors(robot, engine):
    values = {"robot": robot, "engine": engine}
    if robot == "compass_disc":
        values["from_rest"] = "-10,-20"  # the paper's start
    d = start_case(values, STEPS)
    assert d["actuators"] == "model"
    assert d["ok"] and d["steps"] == STEPS, d["status"]
    done = d["converged_at"] if engine == "rigid" else d["settled_at"]
    assert done is not None, d["status"]
    assert d["peak_disc_speed"] <= d["disc_range"] * (1 + 1e-9)
    for c, u in d["peak_torque"].items():
        # MuJoCo's held torque is clipped at the sample's speed (<= stall too)
        assert u <= d["stall_torque"][c] * (1 + 1e-9), c
