"""Issue 22: a failed walk names its culprit at the failing instant (which
joint, how much, which limit, that ``--saturate`` exists; the friction
demand; the foothold), writes no empty figures, and a robot that declares
no actuators hears when a walk asks more than a motor gives.  Through the
command line, in this process (:func:`discwalker.cli.main`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from test_refusals import refused, run_main

ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "src" / "discwalker" / "description" / "presets" / "compass_disc.toml"


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    """compass_disc with a 10 N m disc torque limit (its start asks 38 N m),
    and the preset's reference gait (a gait's robot digest leaves limits out).
    Walked with the paper's ideal actuators (``--motors ideal``): with the
    preset's motors the law stays inside them and no limit is met."""
    d = tmp_path_factory.mktemp("limited")
    robot = d / "limited.toml"
    robot.write_text(PRESET.read_text() + "\n[limits]\ntorque = { q_d = 10.0, q_r = 20.0 }\n")
    gait = d / "g.json"
    from discwalker.cli import main

    assert main(["design", "--out", str(gait)]) == 0
    return robot, gait


def test_a_torque_limit_names_the_joint_the_torque_the_limit_and_saturate(tmp_path, limited):
    robot, gait = limited
    out = tmp_path / "walk"
    argv = ["simulate", "--robot", robot, "--gait", gait, "--motors", "ideal", "--steps", "1"]
    argv += ["--out", out]
    code, err, stdout = run_main(argv)
    assert code == 1, err
    line = stdout.splitlines()[0]
    assert "q_d asks 38.0" in line and "limit 10 N m (limits.torque.q_d)" in line, line
    assert "--saturate" in line
    # the walk ended at its first instant: no empty figures, no matplotlib warning
    assert "no figures" in err and "Warning" not in err
    assert not list(out.glob("*.png")) and (out / "steps.csv").exists()
    status = json.loads((out / "summary.json").read_text())["status"]
    assert status["detail"].startswith("q_d asks 38.0")
    code, err, _ = run_main([*argv[:-2], "--saturate"])
    assert code == 0, err


def test_a_slip_reports_the_demand_at_the_failing_instant():
    """torso_disc at rest without the start-up rule slips at t = 0: the
    demand there (1.196 > mu = 0.8), which no completed step holds."""
    argv = ["simulate", "--robot", "torso_disc", "--from-rest=-10,-20", "--startup", "off"]
    argv += ["--motors", "ideal"]  # the preset's motors keep the law inside them
    code, err, out = run_main([*argv, "--steps", "1", "--json"])
    d = json.loads(out)
    assert code == 1 and d["metrics"]["steps"] == 0
    assert abs(d["metrics"]["friction_at_failure"] - 1.196) < 5e-4
    assert (
        "needs a friction coefficient of 1.196" in d["status"]["message"]
        and "mu = 0.8" in d["status"]["message"]
    )
    code, err, out = run_main([*argv, "--steps", "1"])
    assert code == 1 and "friction need at failure 1.196" in out


def test_a_rough_ground_failure_says_the_foothold():
    """std 4 cm, seed 1: the first foothold is 13.8 mm up and the walk slips
    in step 0, before any step record (steps.csv would be empty)."""
    code, err, out = run_main(
        ["simulate", "--terrain", "std=0.04,seed=1", "--steps", "3", "--json"]
    )
    st = json.loads(out)["status"]
    assert code == 1 and st["step"] == 0
    assert "the foothold ending step 0 is 13.8 mm above the stance foot" in st["message"]


def test_a_robot_without_actuators_is_warned_of_an_implausible_start(monkeypatch, tmp_path):
    """torso_disc without its [motors] tables declares no actuators; its start
    from rest asks the disc for about 90 kW (over 2000 W per kg, where 100 W
    per kg is plausible).  The preset itself declares motors: no warning.  The
    warning changes nothing (exit 0)."""
    import re

    from discwalker import progress

    text = (PRESET.parent / "torso_disc.toml").read_text()
    bare = tmp_path / "torso_disc.toml"
    bare.write_text(text[: text.index("[motors.")])
    monkeypatch.setattr(progress, "_WARNED", set())  # said once per process: not yet here
    code, err, _ = run_main(["simulate", "--robot", bare, "--steps", "1"])
    assert code == 0 and "torso_disc declares no actuator limits or motors" in err
    per_kg = float(re.search(r"kW on q_d \(([0-9.]+) W per kg", err).group(1))
    assert per_kg > 1000 and "plausible: <= 100" in err
    for robot in ("compass_disc", "torso_disc"):
        code, err, _ = run_main(["simulate", "--robot", robot, "--steps", "1"])
        assert code == 0 and "declares no actuator" not in err
    code, err, _ = run_main(["simulate", "--robot", bare, "--from-orbit"])
    assert code == 0 and "declares no actuator" not in err  # the orbit needs 20 W/kg


def test_a_controller_that_cannot_drive_the_robot_fails_before_the_design():
    """rabbit has no disc: the paper controller is refused before its gait is
    designed (it was refused after 544 s of SLSQP); a mean disc speed for it
    likewise."""
    code, err, _ = run_main(["simulate", "--robot", "rabbit", "--no-cache"])
    assert refused(code, err, "robot 'rabbit' has no disc") and "designing" not in err
    code, err, _ = run_main(["design", "--robot", "rabbit", "--mean-disc-speed", "3", "--no-cache"])
    assert refused(code, err, "rabbit") and "mean" in err and "designing" not in err
    from discwalker import load_robot
    from discwalker.errors import InputError
    from discwalker.gait.design import design_gait

    with pytest.raises(InputError, match="leave mean_disc_speed at 0"):  # the Python API too
        design_gait(load_robot("rabbit"), step_angle=0.2, mean_disc_speed=3.0)
