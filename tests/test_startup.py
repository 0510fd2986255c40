"""The friction-aware start from rest (discwalker.control.startup).

What must hold (the friction cone is one case of the constrained law, whose
solver and optimality tests/test_envelope.py checks): ``torso_disc``, which
slips at t = 0 with the paper's law alone, walks 50 steps from rest on real
ground and converges with its friction demand below its own coefficient; the
rule changes nothing after the start-up, nor on ``compass_disc`` whose plain
start already fits the cone;
docs/start-up.md holds the numbers of these runs; a bad margin exits 2.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from conftest import discwalker_cli
from discwalker.app.experiment import Experiment
from discwalker.app.runs import run_walk
from discwalker.closedloop.layout import FAILURES
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.envelope import LIMIT_BITS
from discwalker.control.startup import DEFAULT_MARGIN, FrictionStart
from discwalker.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
#: the larger of docs/start-up.md's two torso_disc gains (ten times the scaling
#: rule's 0.00104 of docs/gains.md, the default gamma = auto)
TORSO_GAMMA = 0.01


def test_bad_parameters_are_input_errors():
    for kw in ({"margin": 1.0}, {"margin": -0.1}, {"min_normal": 2.0}, {"steps": 0}):
        with pytest.raises(InputError, match="start-up"):
            FrictionStart(**kw)


@pytest.fixture(scope="module")
def torso():
    # ideal actuators: the friction cone alone (its motors keep the start
    # inside the cone on their own, docs/motors.md)
    exp = Experiment.from_values(
        {"robot": "torso_disc", "gamma": TORSO_GAMMA, "steps": 50, "motors": "ideal"}
    )
    return exp, run_walk(exp), run_walk(exp.replace(startup="off"))


@pytest.mark.slow
def test_torso_disc_walks_from_rest_on_real_ground_and_converges(torso):
    exp, on, plain = torso
    assert not exp["ideal_ground"] and exp["from_rest"] is None  # simulate's default start
    # the paper's law alone slips at once ...
    assert plain.trajectory.status.code == FAILURES["stance_slip"][0]
    assert plain.trajectory.status.t == 0.0
    # ... with the start-up rule it walks, converges, and never needs more than mu
    tr = on.trajectory
    assert tr.status.ok and tr.n_steps == 50, tr.status.message
    mu = on.plant.params.environment.friction
    y = tr.steps[-1].y_minus
    nr = on.model.n_shape
    assert np.max(np.abs(y[:nr])) < 1e-3 and abs(y[-1]) < 1e-3
    demand = np.array([s.required_friction for s in tr.steps])
    assert demand.max() < mu
    assert demand[0] <= mu * (1 - DEFAULT_MARGIN) + 1e-9
    first = tr.step_index == 0
    assert np.any(tr.limited[first] & LIMIT_BITS["friction"])  # the rule did act
    # the demand again, independently of the compiled loop: the recorded torques
    # through the numpy dynamics (forward dynamics, then m (a_com + g))
    r = on.plant
    idx = np.flatnonzero(first)[:: max(1, first.sum() // 60)]
    for i in idx:
        q, dq = tr.q[i], tr.dq[i]
        ft, fn = r.ground_reaction(q, dq, r.forward_dynamics(q, dq, tr.u[i]))
        np.testing.assert_allclose([ft, fn], tr.grf[i], rtol=1e-7, atol=1e-6)
        assert abs(ft) <= mu * (1 - DEFAULT_MARGIN) * fn * (1 + 1e-7)


def _loops(robot, gamma):
    exp = Experiment.from_values({"robot": robot, "gamma": gamma})
    m = exp.model()
    g = exp.gait(m)
    c = exp.controller(m, g)
    x0 = exp.initial_state(m, g)
    return ClosedLoop(m, c.blocks(), startup=FrictionStart()), ClosedLoop(m, c.blocks()), x0


@pytest.mark.slow
def test_the_rule_is_off_after_the_start_up():
    on, off, x0 = _loops("torso_disc", TORSO_GAMMA)
    whole = on.simulate(x0, steps=6)
    assert whole.status.ok
    assert np.any(whole.limited[whole.step_index == 0] != 0)
    assert np.all(whole.limited[whole.step_index >= 1] == 0)
    # the first step with the rule, then the plain law from the same state:
    # the same walk, step for step
    first = on.simulate(x0, steps=1)
    rest = off.simulate(
        first.x_final, steps=5, t0=first.steps[-1].t_impact, state=first.controller_state
    )
    a = np.array([s.x_minus for s in whole.steps[1:]])
    b = np.array([s.x_minus for s in rest.steps])
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_compass_disc_start_is_untouched():
    """The plain start fits the cone (peak demand 0.566 < 0.8 (1 - 0.1)): the
    rule passes the law through bit for bit (the reproduction's golden file
    holds the same on the whole of `discwalker reproduce`)."""
    on, off, x0 = _loops("compass_disc", 0.35)
    a, b = on.simulate(x0, steps=2), off.simulate(x0, steps=2)
    assert np.all(a.limited == 0)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u)


@pytest.mark.slow
def test_start_up_doc_holds_the_numbers_of_the_runs():
    spec = importlib.util.spec_from_file_location("make_startup", ROOT / "docs" / "make_startup.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    fresh = mod.render(mod.compute(log=lambda m: None))
    assert (ROOT / mod.TARGET).read_text() == fresh, (
        "stale numbers in docs/start-up.md: edit docs/start-up.md.in, then run "
        "`python docs/make_startup.py`"
    )


def test_bad_margin_exits_2_with_one_line():
    res = discwalker_cli("simulate", "--startup-margin", "2")
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr
    assert "startup_margin" in lines[0] and "0.95" in lines[0]
