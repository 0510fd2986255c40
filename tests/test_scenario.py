"""Issue 22, first part: one scenario builder, and no option accepted and then
ignored.  Each option declares where it acts (controllers, engines, robot
parts, start, another option); given anywhere else it is refused with one line
naming it (exit 2), and every walk of every command is built by
:func:`discwalker.app.scenario.build_scenario`."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

from discwalker.app.experiment import OPTION_BY_NAME, OPTIONS, ROBOT_PARTS, Experiment
from discwalker.app.scenario import build_scenario
from discwalker.errors import InputError
from test_cli import cli, one_line_error

SRC = Path(__file__).resolve().parents[1] / "src" / "discwalker"

#: a value of each restricted option that differs from its default
SAMPLE = {
    "mean_disc_speed": 1.0,
    "torso_angle": 5.0,
    "knee_angle": 10.0,
    "landing": "hold-knee",
    "beta0": 5.0,
    "gamma": 0.3,
    "regulate_disc": True,
    "regulation_gain": 0.7,
    "disc_target": 1.0,
    "saturate": True,
    "ideal_ground": True,
    "startup": "off",
    "startup_margin": 0.2,
    "push_phase": 0.3,
    "terrain": "std=0.001,seed=1",
    "motors": True,
    "delay": 0.002,
    "noise": "imu=0.001",
    "sensors": "robot",
    "estimator": "complementary",
    "rtol": 1e-8,
    "plan": "plan.toml",
    "friction_guard": True,
    "contact_damping": 2.0,
}
#: a robot without each part (the presets)
WITHOUT = {
    "disc": "compass_gait",
    "torso": "compass_disc",
    "knees": "compass_disc",
    "limits": "compass_gait",
    "motors": "compass_gait",
}


def restricted():
    return [o for o in OPTIONS if o.scope()]


def test_every_restricted_option_has_a_sample_value():
    assert {o.name for o in restricted()} <= set(SAMPLE), "add the new option to SAMPLE"
    assert set(WITHOUT) == set(ROBOT_PARTS)


@pytest.fixture(scope="module")
def limited_robot(tmp_path_factory):
    """compass_disc with torque limits (no preset declares [limits] yet)."""
    from discwalker.description.loader import preset_path

    p = tmp_path_factory.mktemp("robot") / "limited.toml"
    text = preset_path("compass_disc").read_text().replace('name = "compass_disc"', 'name = "lim"')
    p.write_text(text + "\n[limits]\ntorque = { q_d = 24.0, q_r = 40.0 }\n")
    return str(p)


@pytest.mark.parametrize("o", restricted(), ids=lambda o: o.name)
def test_an_option_outside_its_scope_is_refused_naming_it(o, limited_robot):
    """For each restriction of each option: a run outside it refuses the
    option, naming it; the same option inside its scope is accepted."""
    base = {o.name: SAMPLE[o.name]}
    names = o.name if not o.needs else f"({o.name}|{o.needs})"  # what may be named first
    if o.needs:
        on = {"startup": "friction"}.get(o.needs, SAMPLE.get(o.needs, True))
        if o.needs == "control_rate":
            on = 500.0
        if o.needs == "push":
            on = 0.5
        off = {"startup": "off"}.get(o.needs)  # a default that is on: turned off
        with pytest.raises(InputError, match=rf"'{o.name}' = .* acts only with"):
            Experiment.from_values({**base, o.needs: off}, "file.toml")
        base[o.needs] = on
        need = OPTION_BY_NAME[o.needs].needs  # what the needed option needs in turn
        while need:
            base[need] = 500.0 if need == "control_rate" else SAMPLE.get(need, True)
            need = OPTION_BY_NAME[need].needs
    if o.robot:
        with pytest.raises(InputError, match=rf"'{o.name}' = .* acts only on robots with"):
            Experiment.from_values({**base, "robot": WITHOUT[o.robot]}, "file.toml")
        candidates = ("rabbit_disc", "torso_disc", "compass_disc", limited_robot)
        has = next(r for r in candidates if _has(r, o.robot))
        base["robot"] = has
    for field, key, other in (
        ("controllers", "controller", ("paper", "hzd", "time")),
        ("engines", "engine", ("rigid", "mujoco")),
    ):
        allowed = getattr(o, field)
        if allowed:
            bad = next(x for x in other if x not in allowed)
            names = o.name if not o.needs else f"({o.name}|{o.needs})"
            with pytest.raises(InputError, match=rf"'{names}' = .* acts only on the"):
                Experiment.from_values({**base, key: bad}, "file.toml")
    if o.start == "rest":
        names = o.name if not o.needs else f"({o.name}|{o.needs})"
        with pytest.raises(InputError, match=rf"'{names}' = .* acts only on starts from rest"):
            Experiment.from_values({**base, "from_orbit": True}, "file.toml")
    if o.engines and "rigid" not in o.engines:  # an option of another engine (MuJoCo's)
        base["engine"] = o.engines[0]
    exp = Experiment.from_values(base, "file.toml")  # inside its scope: accepted
    assert o.name in exp.explicit


def _has(robot, part):
    from discwalker.description.loader import load_params

    return ROBOT_PARTS[part][1](load_params(robot))


def test_a_study_may_change_what_it_walks_without_refusing_the_users_options():
    """A study that derives its runs (the claims table: HZD rows beside the
    paper's) checks the user's options once, on the user's experiment."""
    exp = Experiment.from_values({"beta0": 5.0})
    hzd = exp.replace(controller="hzd")
    assert hzd["beta0"] == 5.0 and "controller" not in hzd.explicit
    # a stored experiment (a sweep's spec) holds every value: not re-checked
    full = Experiment.from_values(hzd.to_dict(), "sweep", given=())
    assert full["controller"] == "hzd" and not full.explicit


@pytest.mark.parametrize(
    "args, flag",
    [
        (("simulate", "--controller", "hzd", "--beta0", "99"), "--beta0"),
        (("simulate", "--controller", "time", "--gamma", "7"), "--gamma"),
        (("simulate", "--controller", "hzd", "--regulate-disc"), "--regulate-disc"),
        (("simulate", "--regulate-disc", "--disc-target", "5", "--controller", "hzd"), "--"),
        (("simulate", "--disc-target", "5"), "--disc-target"),
        (("simulate", "--engine", "mujoco", "--rtol", "1e-8"), "--rtol"),
        (("simulate", "--engine", "mujoco", "--ideal-ground"), "--ideal-ground"),
        (("simulate", "--from-orbit", "--startup", "off"), "--startup"),
        (("design", "--robot", "compass_disc", "--knee-angle", "10"), "--knee-angle"),
        (("design", "--robot", "compass_disc", "--torso-angle", "7"), "--torso-angle"),
        (("poincare", "--controller", "hzd", "--regulate-disc"), "--regulate-disc"),
        (("simulate", "--robot", "compass_gait", "--motors", "model"), "--motors"),
        (("simulate", "--from-orbit", "--startup-margin", "0.2"), "--startup-margin"),
    ],
)
def test_the_cli_refuses_an_option_that_would_be_ignored(args, flag, tmp_path):
    res = cli(*args, cwd=tmp_path)
    assert one_line_error(res), res.stderr
    assert flag in res.stderr and "acts only" in res.stderr
    assert not any(tmp_path.iterdir()), "nothing is written"


def test_help_says_where_each_option_acts():
    res = cli("simulate", "--help")
    assert res.returncode == 0
    text = " ".join(res.stdout.split())
    assert "decay rate of c [1/s] (default 4.5) [acts on: paper controller]" in text
    assert "[acts on: rigid engine]" in text


def test_app_and_cli_build_every_closed_loop_in_the_scenario_builder():
    """The sequence robot -> gait -> plant -> controller -> loop -> start is
    written once: no other module of app/ or cli/ makes a ClosedLoop (the
    passive walker of ``mfpt``, with no controller, aside), builds a
    controller or an initial state from an experiment."""
    found = []
    for layer in ("app", "cli"):
        for path in sorted((SRC / layer).glob("*.py")):
            if path.name == "scenario.py":
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if not isinstance(node, ast.Call):
                    continue
                f = node.func
                name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                if name in ("ClosedLoop", "closed_loop", "startup_rule"):
                    found.append(f"{path.name}:{node.lineno} {name}")
                if name in ("controller", "initial_state") and isinstance(f, ast.Attribute):
                    found.append(f"{path.name}:{node.lineno} {name}")
    allowed = {"mfpt.py ClosedLoop"}  # the passive walker: no experiment
    rest = [f for f in found if f"{f.split(':')[0]} {f.split()[-1]}" not in allowed]
    # sweeps checks a bad start before starting its workers (no walk)
    rest = [f for f in rest if not f.startswith("sweeps.py") or "initial_state" not in f]
    assert not rest, rest


def test_a_basin_from_rest_uses_the_start_up_rule_as_simulate_does(tmp_path):
    """torso_disc at rest at (-10, -20) deg, ideal actuators (its motors keep
    the start inside the cone on their own): simulate walks with the start-up
    rule; a basin's cells at the same posture did not (both slipped) before
    the builder."""
    ideal = ("--motors", "ideal")
    sim = cli(
        "simulate", "--robot", "torso_disc", "--from-rest=-10,-20", "--steps", "2", "--json", *ideal
    )
    assert sim.returncode == 0, sim.stderr
    d = json.loads(sim.stdout)
    assert d["status"]["ok"] and d["applied"]["startup"]["rule"] == "friction"
    out = tmp_path / "b"
    res = cli(
        "basin",
        "--robot",
        "torso_disc",
        "--grid",
        "2x1",
        "--x-range=-10,-9.999",
        "--y-range=-20,-19.999",
        "--steps",
        "2",
        "--workers",
        "1",
        "--quiet",
        "--json",
        "--out",
        out,
        *ideal,
    )
    assert res.returncode == 0, res.stderr
    counts = json.loads(res.stdout)["counts"]
    assert counts.get("failed", 0) == 0, counts
    off = cli(
        "simulate",
        "--robot",
        "torso_disc",
        "--from-rest=-10,-20",
        "--steps",
        "2",
        "--startup",
        "off",
        "--json",
        *ideal,
    )
    assert "slips" in json.loads(off.stdout)["status"]["reason"]  # the rule is what walks


def test_the_realism_study_from_rest_uses_the_start_up_rule():
    from discwalker.app.realism import _walks

    base = {"robot": "torso_disc", "from_rest": "-10,-20", "motors": "ideal"}
    ok, tr, why = _walks(base, 2)
    assert ok, why
    assert not _walks({**base, "startup": "off"}, 2)[0]


def test_a_sampled_walk_records_what_it_applied(tmp_path):
    res = cli(
        "simulate", "--control-rate", "500", "--steps", "1", "--json", "--out", tmp_path / "w"
    )
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    a = d["applied"]
    assert a["control"] == {"rate_hz": 500.0, "delay_s": 0.0, "noise": None}
    assert a["start"]["kind"] == "rest" and a["engine_settings"]["rtol"] == 1e-9
    man = json.loads((tmp_path / "w" / "manifest.json").read_text())
    assert man["resolved"]["applied"] == a
    assert json.loads((tmp_path / "w" / "summary.json").read_text())["applied"] == a


def test_applied_names_the_gains_the_controller_uses():
    exp = Experiment.from_values({"controller": "hzd", "kp": 250.0, "from_orbit": True})
    a = build_scenario(exp).applied()
    assert a["controller"] == "hzd" and a["gains"] == {"kp": 250.0, "kv": 40.0}
    # the motor model (compass_disc's default): the friction cone at every step
    assert a["actuators"] == "model" and a["startup"]["steps"] == 1_000_000
    assert a["start"] == {"kind": "orbit"}
    ideal = build_scenario(exp.replace(motors="ideal")).applied()
    assert ideal["actuators"] == "ideal" and ideal["startup"] is None


def test_a_study_that_walks_from_the_orbit_refuses_a_start_at_rest():
    exp = Experiment.from_values({"from_rest": "-10,-20"})
    with pytest.raises(InputError, match="walks from the orbit"):
        build_scenario(exp, start="orbit")


def test_design_json_without_out_says_where_it_wrote(tmp_path):
    res = cli("design", "--json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["gait_file"] == "gait.json"
    assert "wrote gait.json" in res.stderr and "default --out" in res.stderr


def test_the_options_page_is_the_option_table():
    """docs/options.md is written from OPTIONS (docs/make_options.py): an
    option added or restricted without the page following fails here."""
    import importlib.util

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("mo", root / "docs" / "make_options.py")
    mo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mo)
    assert (root / "docs" / "options.md").read_text() == mo.render(), (
        "run python docs/make_options.py"
    )
    for o in OPTIONS:
        assert f"| `{o.flag}` |" in mo.render()


def test_settings_a_robot_has_no_part_for_do_not_change_its_gait_cache_key():
    """A torso lean or a knee angle on the compass (from Python: the CLI refuses
    them) is ignored by the design, and so by the cache: no redesign."""
    import dataclasses

    import numpy as np

    from discwalker.app.gait_cache import gait_key, reference_key

    exp = Experiment.from_values({})
    model = exp.model()
    st = exp.design_settings()
    odd = dataclasses.replace(st, torso_angle=np.radians(7), knee_angle=np.radians(10))
    assert gait_key(model, odd) == gait_key(model, st)
    assert reference_key(model, odd) == reference_key(model, st)
    torso = Experiment.from_values({"robot": "torso_disc"})
    m, s = torso.model(), torso.design_settings()
    assert gait_key(m, dataclasses.replace(s, torso_angle=0.1)) != gait_key(m, s)
