"""MuJoCo with the rigid engine's sampled controller, sensors and motors
(issue 12), and the engine comparison report (``discwalker engines``).

The MuJoCo kernel calls the rigid engine's own sample body
(``sampled_control`` of the generated closed loop) at each control sample and
its touchdown hold (``hold_through_impact``) at the label switch, so a
sampled block without noise or delay must reproduce the exact-state MuJoCo
walk sample for sample; noise is seeded; the engine's rate must equal the
controller's; the motors' rotor inertia becomes MuJoCo's armature and the
torque-speed line clips the held torque.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from conftest import designed, discwalker_cli, message_lines, robot
from discwalker.closedloop import layout as L
from discwalker.closedloop.loop import ClosedLoop, motors_block
from discwalker.closedloop.mujoco_engine import MujocoEngine, MujocoLoop
from discwalker.closedloop.sampling import Noise, Sampling
from discwalker.control.controllers import PaperController
from discwalker.errors import InputError

FROM_REST = np.r_[0.0, np.radians(-20), np.radians(-10), 0.0, 0.0, 0.0]  # q_d, q_r, q_N
STEPS = 8


@functools.cache
def gait():
    return designed("compass_disc", 12)


def mj_walk(sampling=None, rate=1000.0, motors=False, steps=STEPS, x0=FROM_REST):
    r = robot("compass_disc")
    loop = ClosedLoop(r, PaperController(r, gait()).blocks(), sampling=sampling, motors=motors)
    ml = MujocoLoop(loop, MujocoEngine(control_rate=rate))
    return ml, ml.simulate(x0, steps=steps)


@functools.cache
def exact_walk():
    return mj_walk()[1]


def test_sampled_block_without_noise_reproduces_the_exact_state_walk():
    a = exact_walk()
    _, b = mj_walk(Sampling(rate=1000.0))
    assert a.status.ok and b.status.ok and b.n_steps == STEPS
    for sa, sb in zip(a.steps, b.steps, strict=True):
        assert sa.t_impact == sb.t_impact
        assert np.allclose(sa.x_minus, sb.x_minus, rtol=0, atol=1e-9)
    assert np.allclose(a.u, b.u, rtol=0, atol=1e-8)


def test_the_controller_acts_at_a_lower_rate_and_holds_its_torque():
    _, tr = mj_walk(Sampling(rate=250.0), rate=250.0)
    assert tr.status.ok and tr.n_steps == STEPS
    # one row per 4 ms sample (two at a touchdown); the torque is nonzero
    dt = np.diff(tr.t)
    assert np.allclose(dt[dt > 0], 4e-3, atol=1e-9)
    assert np.max(np.abs(tr.u[:, 0])) > 1.0
    last = tr.steps[-1]
    ref = exact_walk().steps[-1]
    assert abs(last.period / ref.period - 1) < 0.03


def test_seeded_noise_and_delay_change_the_walk_and_repeat_with_the_seed():
    s = Sampling(rate=1000.0, delay=0.003, noise=Noise(encoders=4096, imu=1e-4, seed=2))
    _, a = mj_walk(s)
    _, b = mj_walk(s)
    assert a.status.ok and a.n_steps == STEPS
    assert np.array_equal(a.u, b.u)  # the same seed, the same walk
    _, c = mj_walk(Sampling(rate=1000.0, delay=0.003, noise=Noise(encoders=4096, imu=1e-4, seed=3)))
    assert not np.array_equal(a.u[: len(c.u)], c.u[: len(a.u)])
    # what the controller saw differs from the true state: u differs from the exact walk
    ex = exact_walk()
    n = min(len(ex.u), len(a.u))
    assert np.max(np.abs(a.u[:n] - ex.u[:n])) > 1e-3


def test_the_engine_rate_must_be_the_controllers():
    r = robot("compass_disc")
    loop = ClosedLoop(r, PaperController(r, gait()).blocks(), sampling=Sampling(rate=500.0))
    with pytest.raises(InputError, match="control_rate = 1000 Hz of the MuJoCo engine"):
        MujocoLoop(loop, MujocoEngine(control_rate=1000.0))


def test_motors_set_the_armature_and_keep_the_held_torque_in_the_envelope():
    # from rest the paper's law asks the disc for ~38 N m, above the 24 N m
    # stall torque of the compass_disc disc motor: the constrained law rides
    # the motor's edge (docs/motors.md) and the robot starts; the held torque
    # stays inside the envelope at the sampled speeds (the plant's clip at the
    # speeds of the hold is the rest)
    r = robot("compass_disc")
    ml, tr = mj_walk(Sampling(rate=1000.0), motors=True)
    m = ml.model
    arm = motors_block(r)[L.motors_layout(r.n - 1).slice("armature")]
    for c, a in zip(r.coordinates[:-1], arm, strict=True):
        assert m.dof_armature[m.joint(c).dofadr[0]] == a > 0
    assert tr.status.ok, tr.status.message
    mo = r.params.motors
    for i, c in enumerate(r.coordinates[:-1]):
        stall, w0 = mo[c].stall_torque, mo[c].no_load_speed
        hi = np.minimum(stall * (1 - tr.dq[:, i] / w0), stall)
        lo = np.maximum(-stall * (1 + tr.dq[:, i] / w0), -stall)
        assert np.all(tr.u[:, i] <= hi + 1e-9) and np.all(tr.u[:, i] >= lo - 1e-9)
    assert np.max(np.abs(tr.u[:, 0])) > 0.9 * mo["q_d"].stall_torque


def cli(*args):
    return discwalker_cli(*args)


def test_engines_report_json_text_and_figure(tmp_path):
    g = tmp_path / "gait.json"
    gait().save(g)
    res = cli("engines", "--steps", 12, "--gait", g, "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)["comparison"]
    assert out["start"]["from_rest"] == "-10,-20"
    for e in ("rigid", "mujoco"):
        assert out[e]["status"]["ok"] and len(out[e]["steps"]) == 12
        for key in ("period", "step_length", "mean_disc_speed", "max_torque", "required_friction"):
            assert key in out[e]["steps"][0]
    rel = out["summary"]["relative"]
    assert abs(rel["period"]["worst_step"]) < 0.03 and abs(rel["step_length"]["worst_step"]) < 0.03
    res = cli("compare", "--engines", "--steps", 6, "--gait", g, "--out", tmp_path / "o")
    assert res.returncode == 0, res.stderr
    assert "| step | period [s] rigid | MuJoCo |" in res.stdout
    for f in ("engines.json", "engines.md", "engines.png", "manifest.json"):
        assert (tmp_path / "o" / f).exists()
    res = cli("compare", "--json")
    assert res.returncode == 2 and "--engines" in res.stderr and len(message_lines(res.stderr)) == 1


def test_the_engine_comparison_takes_the_mujoco_contact_damping():
    """``engines`` walks both engines, so an option of either acts on it:
    ``--contact-damping`` (MuJoCo's) was refused there as "this run uses
    'rigid'"; it reaches the MuJoCo walk and the stiffness study's contacts,
    and a rigid-only run still refuses it in one line."""
    from discwalker.app.engines import engine_comparison, stiffness_study

    values = {"motors": "ideal", "contact_damping": 2.0}
    c = engine_comparison(values, steps=4, tail=2)
    assert c["mujoco_settings"]["mujoco"]["solref"][1] == 2.0
    st = stiffness_study(values, time_constants=(0.005,), steps=4, tail=2)
    assert st["dampratio"] == 2.0 and st["mujoco"][0]["settings"]["mujoco"]["solref"][1] == 2.0
    res = cli("simulate", "--contact-damping", 2, "--steps", 1, "--no-figures")
    assert res.returncode == 2 and len(message_lines(res.stderr)) == 1, res.stderr
    assert "acts only on the mujoco engine, and this run uses 'rigid'" in res.stderr


def test_mujoco_refuses_terrain_and_a_rate_off_its_time_step_with_one_line():
    for args, needle in (
        (
            ("--terrain", "std=0.005,seed=1"),
            "the MuJoCo engine needs the ground as geometry: the foothold model",
        ),
        (("--control-rate", "300"), "control_rate = 300 Hz: the control period must be"),
    ):
        res = cli("simulate", "--engine", "mujoco", "--steps", 2, *args)
        assert res.returncode == 2, res.stderr
        assert needle in res.stderr and len(message_lines(res.stderr)) == 1


def test_mujoco_orbit_approaches_the_rigid_one_as_the_contact_stiffens():
    from discwalker.app.engines import stiffness_study

    st = stiffness_study(  # the paper's ideal actuators, as docs/mujoco.md
        {"motors": "ideal"}, time_constants=(0.01, 0.002, 0.0005), steps=12, tail=4
    )
    rows = st["mujoco"]
    assert all("period" in r for r in rows), [r["status"] for r in rows]
    per = [abs(r["error"]["period"]) for r in rows]
    vel = [r["error"]["post_impact_velocity"] for r in rows]
    assert per[0] > per[1] > per[2] and per[2] < 3e-3, per
    assert vel[0] > vel[1] > vel[2], vel
    assert rows[2]["settings"]["mujoco"]["timestep"] == 0.00025  # timeconst / 2
    assert all(abs(r["error"]["step_length"]) < 2e-3 for r in rows)
