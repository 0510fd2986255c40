"""The MuJoCo engine: the same controller in MuJoCo's loop with soft contact.

What must hold (issue 12): ``simulate --engine mujoco --from-rest=-10,-20
--steps 30`` walks 30 steps with the paper's gains on ``compass_disc`` and
its last 10 periods and step lengths are within 3 % of the rigid model's.
MuJoCo's parameters are the defaults of
:class:`discwalker.description.MujocoSettings`: time step 0.5 ms,
``implicitfast``, ``solref = (0.002 s, 1)``, ``solimp = (0.95, 0.99, 1 mm,
0.5, 2)``, elliptic cone, sphere feet of 3 mm; control at 1 kHz.

Also: the midstance band (the swing foot's contact is off inside it after
lift-off, and without the rule the walker fails), the label switch at the
first sample after touchdown, the step bookkeeping equal to the rigid
reset's, disc-speed regulation removing the disc drift of the soft impacts,
and the one-line error when mujoco cannot be imported.
"""

from __future__ import annotations

import ctypes
import functools
import json
import sys

import numpy as np
import pytest

import discwalker as dw
from conftest import discwalker_cli, robot
from discwalker.app.experiment import Experiment
from discwalker.closedloop import layout as L
from discwalker.closedloop.loop import ClosedLoop
from discwalker.closedloop.mujoco_engine import MujocoEngine, MujocoLoop, load_sample_kernels
from discwalker.control.controllers import PaperController
from discwalker.description import MujocoSettings, to_mjcf
from discwalker.impact import relabel_matrix

STEPS = 30
FROM_REST = np.r_[0.0, np.radians(-20), np.radians(-10), 0.0, 0.0, 0.0]  # q_d, q_r, q_N


@functools.cache
def gait():
    # the shipped reference gait (app/gait_cache.py): the same on every machine
    e = Experiment.from_values({})
    return e.gait(e.model())


@functools.cache
def walk(regulate: bool = False, band_filter: bool = True, steps: int = STEPS):
    r = robot("compass_disc")
    loop = ClosedLoop(r, PaperController(r, gait(), regulate_disc=regulate).blocks())
    ml = MujocoLoop(loop, MujocoEngine(band_filter=band_filter))
    tr = ml.simulate(FROM_REST, steps=steps)
    return loop, tr, ml.samples


def cli(*args, **kw):
    return discwalker_cli(*args, **kw)


def test_cli_walks_30_steps_from_rest_within_3_percent_of_the_rigid_model(tmp_path):
    g = tmp_path / "gait.json"
    gait().save(g)
    common = ("simulate", "--from-rest=-10,-20", "--steps", STEPS, "--gait", g, "--json")
    out = {}
    for engine in ("rigid", "mujoco"):
        res = cli(*common, "--engine", engine)
        assert res.returncode == 0, res.stderr
        out[engine] = json.loads(res.stdout)
        assert out[engine]["engine"] == engine
        if engine == "mujoco":
            settings = out[engine]["engine_settings"]
            assert settings["control_rate"] == 1000.0 and settings["mujoco"]["cone"] == "elliptic"
        assert out[engine]["status"]["ok"] and len(out[engine]["steps"]) == STEPS
    for key in ("period", "step_length"):
        rigid = np.array([s[key] for s in out["rigid"]["steps"][-10:]])
        mj = np.array([s[key] for s in out["mujoco"]["steps"][-10:]])
        assert np.all(np.abs(mj / rigid - 1) < 0.03), (key, mj, rigid)


def test_step_records_and_series_follow_the_trajectory_conventions():
    loop, tr, _ = walk()
    r = loop.plant
    assert tr.status.ok and tr.n_steps == STEPS and tr.meta["engine"] == "mujoco"
    assert tr.meta["mujoco"]["timestep"] == MujocoSettings().timestep
    t = np.array([s.t_impact for s in tr.steps])
    assert np.all(np.diff(t) > 0.3)
    for s in tr.steps[1:-1]:
        assert s.impulse[1] > 0 and abs(s.impulse[0]) < s.impulse[1]  # pushes up, in the cone
        assert s.liftoff_velocity > 0  # the trailing foot leaves the ground
        assert 0 < s.required_friction <= r.params.environment.friction + 1e-9
        assert s.min_clearance > -2e-3  # outside the band the swing foot stays up
        assert np.isfinite(s.mean_disc_speed) and np.all(np.isfinite(s.y_minus))
    # one point per control sample, two at each touchdown
    dt = np.diff(tr.t)
    assert np.allclose(dt[dt > 0], 1e-3, atol=1e-9)
    assert np.sum(dt == 0) == STEPS
    assert len(tr.q) == len(tr.u) == len(tr.grf) == len(tr.stance_x) == len(tr.t)
    json.dumps(tr.to_dict())


def test_a_walk_compiles_the_control_sample_once():
    """MuJoCo's contact fields are strided views of its contact structs, but
    numpy marks a view of one contact (single support) or none contiguous:
    without the sample's explicit signature every walk compiled the whole
    sample twice (11.8 s of CPU instead of 6.5 on torso_disc, cold).  A walk
    from rest passes through one and two contacts (double support at rest)."""
    loop, tr, _ = walk()
    assert tr.status.ok
    K = load_sample_kernels(loop.plant)
    assert len(K.sample.signatures) == 1
    assert {str(K.sample.signatures[0][i].layout) for i in (6, 7, 8, 9)} == {"A"}


def test_label_switch_at_the_first_sample_after_touchdown():
    """At a touchdown the two points at the same time are the same MuJoCo
    state in the old and the new labels: q+ = Delta q-, dq+ = Delta dq-; the
    new stance foot is where the swing foot was; the controller's step clock
    restarts there."""
    loop, tr, _ = walk()
    r = loop.plant
    D = relabel_matrix(r)
    k = np.nonzero(np.diff(tr.t) == 0)[0]
    assert len(k) == STEPS
    for i, s in zip(k, tr.steps, strict=True):
        assert tr.t[i] == s.t_impact
        assert np.allclose(tr.q[i + 1], D @ tr.q[i], atol=1e-12)
        assert np.allclose(tr.dq[i + 1], D @ tr.dq[i], atol=1e-12)
        assert np.allclose(s.x_plus, np.r_[tr.q[i + 1], tr.dq[i + 1]])
        assert tr.step_index[i + 1] == tr.step_index[i] + 1
        foot = np.array([tr.stance_x[i], tr.stance_z[i]]) + r.point("swing_foot", tr.q[i])
        assert np.allclose([tr.stance_x[i + 1], tr.stance_z[i + 1]], foot, atol=1e-12)
        assert abs(s.step_length - r.swing_foot_ahead(tr.q[i])) < 1e-9
        # the swing foot has contact at the touchdown sample, not the sample before
        assert tr.swing_ahead[i] > 0.01 * r.params.leg.length
    assert np.allclose([s.period for s in tr.steps[1:]], np.diff([s.t_impact for s in tr.steps]))


def test_swing_foot_contact_is_off_inside_the_midstance_band_after_liftoff():
    loop, tr, samples = walk()
    band = 0.1 * loop.plant.params.leg.length
    f = samples.filtered
    assert f.any()
    inside = np.abs(tr.swing_ahead) < band
    assert np.all(inside[f])  # only inside the band
    # inside the band (after the first lift-off) always off, touchdown rows aside
    post = np.r_[False, np.diff(tr.t) == 0]
    steady = inside & (tr.t > tr.steps[0].t_impact + 0.05) & ~post
    assert np.all(f[steady])
    # and the contact really is off: no force on the swing foot one sample later
    later = np.r_[False, f[:-1] & f[1:]]
    assert np.all(samples.swing_grf[later] == 0.0)
    # every step passes the band with the swing foot filtered
    for s in tr.steps[1:]:
        m = (tr.t > s.t_start) & (tr.t < s.t_impact)
        assert f[m].any()


def test_without_the_band_rule_the_swing_foot_strikes_at_midstance_and_the_walk_fails():
    loop, tr, samples = walk(band_filter=False)
    band = 0.1 * loop.plant.params.leg.length
    assert not tr.status.ok
    assert not samples.filtered.any()
    # after the swing foot lifts off, its first contact is at midstance (inside
    # the band) with a hard strike (measured: 181 N at 3.7 mm behind the stance
    # foot), and every touchdown counted before the failure was one of those
    contact = np.abs(samples.swing_grf[:, 1]) > 1.0
    lift = int(np.argmax(~contact & (tr.t > 0.005)))
    strike = lift + int(np.argmax(contact[lift:]))
    assert contact[strike] and strike > lift
    assert abs(tr.swing_ahead[strike]) < band
    assert np.abs(samples.swing_grf[strike:, 1]).max() > 50.0
    assert all(abs(s.step_length) < band for s in tr.steps)


def test_step_bookkeeping_equals_the_rigid_reset():
    """The kernel's step_bookkeeping updates the controller's step state like
    the rigid closed loop's reset (without the impact), disc-speed regulation
    included."""
    r = robot("compass_disc")
    ctrl = PaperController(r, gait(), regulate_disc=True, regulation_gain=0.7)
    loop = ClosedLoop(r, ctrl.blocks())
    K = load_sample_kernels(r)
    g = np.random.default_rng(5)
    ptr = ctypes.POINTER(ctypes.c_double)
    for _ in range(5):
        q0 = g.uniform(-0.3, 0.3, r.n)
        xm = np.r_[g.uniform(-0.3, 0.3, r.n), g.normal(0, 1, r.n)]
        t = g.uniform(0.3, 1.0)
        a = loop.data(0.05, q0)
        b = a.copy()
        xp = np.zeros(2 * r.n)
        info = np.zeros(len(L.INFO))
        loop.loop.reset.ctypes(t, *(v.ctypes.data_as(ptr) for v in (xm, xp, a, info)))
        mean, duration = K.step_bookkeeping(t, xm[: r.n].copy(), b)
        o = int(a[L.HEADER["state"]])
        assert np.allclose(a[o : o + len(L.STATE)], b[o : o + len(L.STATE)], rtol=1e-13, atol=1e-13)
        assert np.isclose(mean, info[L.INFO["mean_disc"]]) and np.isclose(
            duration, info[L.INFO["duration"]]
        )
        assert a[o + L.STATE["sigma_offset"]] != 0.0  # the regulation acted


def test_soft_impacts_drift_the_disc_and_regulation_removes_it():
    """Each touchdown is sampled mid-impact: a one-sample torque spike on the
    disc and a nonzero mean disc speed (the disc angle drifts); disc-speed
    regulation brings the mean disc speed back to the target (0)."""
    _, plain, _ = walk()
    _, reg, _ = walk(regulate=True)
    assert reg.status.ok
    drift = np.mean([s.mean_disc_speed for s in plain.steps[-10:]])
    kept = np.mean(np.abs([s.mean_disc_speed for s in reg.steps[-10:]]))
    assert abs(drift) > 0.1 and kept < 0.2 * abs(drift), (drift, kept)
    # the spike: the largest disc torque of a late step sits on a touchdown sample
    i = np.nonzero(np.diff(plain.t) == 0)[0][-2] + 1
    window = plain.u[i - 20 : i + 20, 0]
    assert np.argmax(np.abs(window)) in (19, 20, 21)
    assert np.abs(window).max() > 1.5 * np.median(np.abs(window))


def test_engine_settings_are_validated():
    with pytest.raises(dw.InputError, match="control_rate"):
        MujocoEngine(control_rate=3000.0)  # not a whole number of 0.5 ms steps
    with pytest.raises(dw.InputError, match="slip"):
        MujocoEngine(slip=0.0)


def test_engine_mujoco_without_mujoco_exits_2_with_one_line(tmp_path):
    fake = tmp_path / "mujoco"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('blocked by the test')\n")
    import os

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    res = cli("simulate", "--engine", "mujoco", "--steps", "2", env=env)
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr
    assert "'engine'" in lines[0] and "rigid" in lines[0] and "blocked by the test" in lines[0]
    # the MJCF export needs no mujoco
    res = cli("robots", "mjcf", "compass_disc", env=env)
    assert res.returncode == 0 and res.stdout.startswith("<mujoco")


@pytest.mark.parametrize("cone", ["elliptic", "pyramidal"])
@pytest.mark.parametrize("slope", [0.0, 0.1, -0.08])
def test_ground_reaction_of_a_robot_standing_still_on_a_slope(cone, slope):
    """The kernel's decoding of MuJoCo's contacts: a robot made stiff (heavy
    joint damping) settles in double support; the feet carry its weight,
    normal ``m g cos(slope)`` and tangential ``-m g sin(slope)`` (friction
    holds it uphill), in the slope frame."""
    import mujoco

    r = robot("compass_disc").with_params(slope=slope)
    K = load_sample_kernels(r)
    m = mujoco.MjModel.from_xml_string(to_mjcf(r.params, settings=MujocoSettings(cone=cone)))
    hinges = [m.joint(c).dofadr[0] for c in r.coordinates]
    m.dof_damping[hinges] = 1e4
    d = mujoco.MjData(m)
    q = np.zeros(r.n)
    q[r.index("q_N")] = slope - 0.2
    q[r.index("q_r")] = -0.4  # both feet on the ground line
    d.qpos[hinges] = q
    mujoco.mj_step(m, d, 2000)
    ep = np.zeros(K.EP_LEN)
    ep[K.P_FOOT_A] = m.geom("foot_a").id
    ep[K.P_FOOT_B] = m.geom("foot_b").id
    ep[K.P_ELLIPTIC] = float(cone == "elliptic")
    tn = np.array([np.cos(slope), -np.sin(slope), np.sin(slope), np.cos(slope)])
    F = np.zeros((2, 3))
    c = d.contact
    K.foot_forces(d.ncon, c.geom, c.frame, c.efc_address, c.friction, d.efc_force, ep, tn, F)
    W = r.total_mass * r.params.environment.gravity
    assert np.all(F[:, 2] == 1) and np.all(F[:, 1] > 0)
    assert np.isclose(F[:, 1].sum(), W * np.cos(slope), rtol=1e-6)
    assert np.isclose(F[:, 0].sum(), -W * np.sin(slope), rtol=1e-6, atol=1e-6)
