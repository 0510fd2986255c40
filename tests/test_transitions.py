"""Switching gaits at impacts, planned walks and the stop (issue 26).

The two-member family of ``compass_disc`` of ``tests/test_gait_family.py``
(0.35 and 0.40 m/s, shipped reference gaits).  What is checked, and against
what:

* a switch ends on the new member's orbit, to the convergence threshold of
  ``analysis.metrics.CONVERGENCE_TOL`` (the nominal pre-impact state of the
  new gait, an independent computation from its references);
* a schedule that never switches gives the same walk, bit for bit, as the
  loop without one (the compiled reset's switch is inert);
* the closed form extends to the switched step as a linearization should:
  its prediction error shrinks linearly with the size of the switch's
  error (second-order remainder), however large it is at the full switch;
* the stop: the walk ends at rest (links below the rest speed, the swing
  foot on the ground), every check of the loop on (friction cone, normal
  force), and the disc's final momentum is the stopping step's designed
  ``sigma_end`` (the simulation integrates the dynamics, the design the
  gravity impulse along the nominal step);
* the stop within the presets' motors (the motor model): the stopping step
  designed within the motors' envelopes comes to rest with no limit of the
  constrained law binding on it, and every plant torque inside its motor's
  line; the one designed with bare stall-torque bounds lands at speed.
"""

from __future__ import annotations

import numpy as np
import pytest

from discwalker.app.experiment import Experiment
from discwalker.errors import InputError

SPEEDS = (0.35, 0.4)


@pytest.fixture(scope="module")
def family():
    from discwalker.app.gaits import design_family, member_controller

    exp = Experiment.from_values({"motors": "ideal"})  # as docs/gaits.md
    model = exp.model()
    fam = design_family(exp, "speed", SPEEDS, model=model)
    return exp, model, fam, [member_controller(exp, model, g) for g in fam.members]


@pytest.mark.parametrize("a,b", [(0, 1), (1, 0)])
def test_a_switch_ends_on_the_new_members_orbit(family, a, b):
    from discwalker.analysis.metrics import CONVERGENCE_TOL
    from discwalker.analysis.poincare import nominal_pre_impact
    from discwalker.analysis.transitions import transition

    exp, model, fam, ctrls = family
    t = transition(model, ctrls[a], ctrls[b], checks=exp.checks(), steps=10)
    assert t["walk_ok"], t["status"]
    assert t["members"] == [0] + [1] * 10  # schedule slots: A, then B
    assert t["converged_in"] is not None and t["converged_in"] <= 8
    assert max(t["errors"][t["converged_in"] - 1 :]) < CONVERGENCE_TOL
    assert t["errors"][0] > 100 * CONVERGENCE_TOL  # the switch was a real disturbance
    # the last landing is the new gait's nominal pre-impact state
    xb = nominal_pre_impact(ctrls[b])
    assert t["errors"][-1] < 1e-6 * max(1.0, np.abs(xb).max())
    assert t["peak_friction"] < model.params.environment.friction
    # at the switch the shape is on the new reference (same step angle: the
    # impact configuration is shared), the velocity errors are not
    y = np.array(t["y_at_switch"])
    assert abs(y[0]) < 1e-9 and np.abs(y[1:]).max() > 1e-3


def test_a_schedule_that_never_switches_changes_nothing(family):
    from discwalker.closedloop.loop import ClosedLoop
    from discwalker.closedloop.schedule import Schedule

    exp, model, fam, ctrls = family
    x0 = exp.replace(from_orbit=True).initial_state(model, fam.members[0])
    plain = ClosedLoop(model, ctrls[0].blocks(), checks=exp.checks())
    sch = Schedule(tuple(c.blocks() for c in ctrls), keys=(0,), targets=(0,))
    held = ClosedLoop(model, ctrls[0].blocks(), checks=exp.checks(), schedule=sch)
    ta, tb = plain.simulate(x0, steps=3), held.simulate(x0, steps=3)
    assert np.array_equal(ta.q, tb.q) and np.array_equal(ta.dq, tb.dq)
    assert [s.member for s in ta.steps] == [-1] * 3
    assert [s.member for s in tb.steps] == [0] * 3


def test_the_closed_form_extends_to_the_switched_step_to_second_order(family):
    from discwalker.analysis.closed_form import closed_form_jacobian
    from discwalker.analysis.poincare import ControlledSection, nominal_pre_impact, return_map
    from discwalker.analysis.transitions import switched_step
    from discwalker.closedloop.loop import Checks, ClosedLoop

    exp, model, fam, ctrls = family
    s = switched_step(model, ctrls[0], ctrls[1])
    assert s["closed_form"] is not None
    assert s["closed_form"]["rel_error_linear"] < 0.5
    # shrink the switch's error: the linear prediction's error falls as eps^2
    J = closed_form_jacobian(model, ctrls[1]).corrected
    loop = ClosedLoop(model, ctrls[1].blocks(), checks=Checks(friction=False, normal=False))
    sec = ControlledSection(model, ctrls[1])
    P = return_map(loop, sec, "y")
    ya = sec.y_from_x(nominal_pre_impact(ctrls[0]))
    err = []
    for eps in (0.2, 0.1, 0.05):
        y1 = P(eps * ya)
        err.append(np.linalg.norm(J @ (eps * ya) - y1))
    assert err[0] / err[1] == pytest.approx(4.0, rel=0.15)
    assert err[1] / err[2] == pytest.approx(4.0, rel=0.15)


PLAN = """
speeds = "0.35:0.4:0.05"
start = "orbit"
[[setpoint]]
at = 0
speed = 0.35
[[setpoint]]
at = 2
speed = 0.4
[[setpoint]]
at = 4
stop = true
"""


def test_a_planned_walk_switches_and_stops_at_rest_standing(family, tmp_path):
    from discwalker.app.runs import run_walk
    from discwalker.closedloop.layout import STOPS

    exp, model, fam, ctrls = family
    p = tmp_path / "plan.toml"
    p.write_text(PLAN)
    run = run_walk(exp.replace(plan=str(p), steps=20), model=model)
    tr, rep = run.trajectory, run.plan
    assert tr.status.ok and tr.status.code == STOPS["at_rest"][0], tr.status.message
    # steps 0, 1 on the slow member, 2, 3 on the fast one, then down and two on the slow one
    assert [s.member for s in tr.steps] == [0, 0, 1, 1, 0, 0]
    assert [(w["step"], w["from"], w["to"]) for w in rep["switches"][:2]] == [(2, 0, 1), (4, 1, 0)]
    n = model.n
    q, dq = tr.x_final[:n], tr.x_final[n:]
    rest = 1e-3 * float(
        rep["stopping_step"]["period"] and fam.members[0].V(fam.members[0].q_plus)[0][0]
    )
    assert np.abs(dq[1:]).max() < 1.5 * rest  # the links at rest (the rest speed's order)
    assert 0 <= model.swing_foot_height(q) < 1e-6  # both feet down (within a micrometre)
    st = rep["stance"]
    assert st["can_stand"] and st["max_disc_torque"] > 0 and st["braking_time"] > 0
    # every check held (friction cone on): the stopping step's friction need is inside it
    assert rep["stop_walk"]["required_friction"] < model.params.environment.friction
    # the disc holds what the design said the step would leave: sigma_end
    sigma = model.momentum(q, dq)
    assert sigma == pytest.approx(rep["stopping_step"]["sigma_end"], rel=2e-2)


def test_time_set_points_switch_at_the_first_impact_after_them(family, tmp_path):
    from discwalker.app.runs import run_walk

    exp, model, fam, _ = family
    p = tmp_path / "plan.toml"
    text = PLAN.replace('start = "orbit"', 'start = "orbit"\nby = "time"')
    text = text.replace("at = 2\n", "at = 1.0\n").replace("at = 4\n", "at = 100.0\n")
    p.write_text(text)
    run = run_walk(exp.replace(plan=str(p), steps=4), model=model)
    steps = run.trajectory.steps
    first = next(k for k, s in enumerate(steps) if s.member == 1)
    assert steps[first - 1].t_impact >= 1.0 > steps[first - 2].t_impact


@pytest.mark.parametrize(
    "text,match",
    [
        ("speeds = '0.3:0.4:0.05'\n", "setpoint"),
        ("[[setpoint]]\nat = 0\nspeed = 0.3\n", "family"),
        ("speeds = '0.3:0.4:0.05'\n[[setpoint]]\nat = 0\n", "exactly one"),
        ("speeds = '0.3:0.4:0.05'\nby = 'day'\n[[setpoint]]\nat = 0\nspeed = 0.3\n", "by"),
        ("speeds = '0.3:0.4:0.05'\nfoo = 1\n[[setpoint]]\nat = 0\nspeed = 0.3\n", "unknown"),
        (
            "speeds = '0.3:0.4:0.05'\n[[setpoint]]\nat = 2\nspeed = 0.3\n"
            "[[setpoint]]\nat = 1\nspeed = 0.3\n",
            "order",
        ),
    ],
)
def test_a_bad_plan_file_is_one_clear_error(tmp_path, text, match):
    from discwalker.app.plan import Plan

    p = tmp_path / "plan.toml"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        Plan.load(p)


def test_a_planned_stop_comes_to_rest_within_the_presets_motors(family, tmp_path):
    """With the presets' motor model (torque-speed lines, rotors) the same
    plan stops at rest standing, every check on, and the stopping step never
    leaves its law: the constrained law's limits did not bind on it.  Before
    the stopping step was designed within the motors' envelopes (it kept
    only ``|u| <= stall``) the disc motor's line bound in the step's last
    0.06 s, ``q_N`` arrived at 0.27 rad/s and the walk ended "stopped: the
    stopping step's swing foot landed before its rest speed"."""
    from discwalker.app.runs import run_walk
    from discwalker.closedloop.layout import STOPS
    from discwalker.gait.constraints import envelope_margins

    exp, model, fam, _ = family
    p = tmp_path / "plan.toml"
    p.write_text(PLAN)
    run = run_walk(exp.replace(plan=str(p), steps=20, motors="model"), model=model)
    tr, rep = run.trajectory, run.plan
    assert tr.status.ok and tr.status.code == STOPS["at_rest"][0], tr.status.message
    assert [s.member for s in tr.steps] == [0, 0, 1, 1, 0, 0]
    n = model.n
    q, dq = tr.x_final[:n], tr.x_final[n:]
    rest = 1e-3 * float(fam.members[0].V(fam.members[0].q_plus)[0][0])
    assert np.abs(dq[1:]).max() < 1.5 * rest  # the links at rest
    assert 0 <= model.swing_foot_height(q) < 1e-6  # both feet down
    st = rep["stance"]
    assert st["can_stand"] and st["braking_time"] > 0
    assert rep["stop_walk"]["required_friction"] < model.params.environment.friction
    # the design keeps its reserve inside every motor's envelope ...
    stop = rep["stopping_step"]
    assert stop["envelope_margin"] >= stop["motor_reserve"] - 1e-6 > 0
    # ... and the walk's stopping step stays inside them without the law giving way
    k = tr.step_index == tr.step_index.max()
    assert tr.limited is not None and not tr.limited[k].any()
    assert not tr.saturated[k].any()
    # the plant's torques (its model has the rotors: no N^2 J ddq to add) on every line
    walked = envelope_margins(model, tr.u[k], tr.dq[k], np.zeros_like(tr.dq[k]))
    assert min(walked) > 0, min(walked)


def test_a_stall_only_stopping_step_lands_at_speed_within_the_motors(family, tmp_path):
    """The cause, kept as a check: the stopping step designed with the
    motors as bare bounds ``|u| <= stall`` (``envelope=False``, the design
    before) asks the disc motor beyond its torque-speed line at the step's
    end; with the motor model the law gives way there (``motor`` bit), the
    foot lands with the links moving, and the walk is not called "at rest"
    (a stop is claimed only where every link is at rest)."""
    from discwalker.app.plan import plan_walk
    from discwalker.closedloop.layout import STOPS
    from discwalker.control.envelope import LIMIT_BITS

    exp, model, fam, _ = family
    p = tmp_path / "plan.toml"
    p.write_text(PLAN)
    _, tr, _, rep = plan_walk(
        exp.replace(plan=str(p), steps=20, motors="model"), model=model,
        stop_design={"envelope": False},
    )  # fmt: skip
    assert rep["stopping_step"]["envelope_breach"]  # the design leaves the line
    assert tr.status.code == STOPS["landed"][0], tr.status.message
    k = tr.step_index == tr.step_index.max()
    assert (tr.limited[k].astype(int) & LIMIT_BITS["motor"]).any()
    rest = 1e-3 * float(fam.members[0].V(fam.members[0].q_plus)[0][0])
    assert np.abs(tr.x_final[model.n + 1 :]).max() > 2.0 * rest
