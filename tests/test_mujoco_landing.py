"""``rabbit_disc`` stepping down a real step in MuJoCo (guard, landing hold-knee).

After a step down the foot lands behind the step's start (``q_N^+`` = -0.120
rad against the gait's -0.084 rad at 16.5 mm), where the momentum reference
``S`` is steep: the momentum error ``b = sigma_N - S(q_N)`` is about -9 kg m^2/s
at the touchdown.  With the paper's ``beta0`` = 4.5 /s, in MuJoCo's soft
impact the new stance foot leaves the ground for about 15 ms, ``q_N``'s rate
falls to 0.1 rad/s, and the foot slides past the engine's 5 mm slip limit;
the rebound is MuJoCo's contact's: overdamped (``contact_damping`` 2, solref's
damping ratio; the default is 1) the foot stays down and the walk goes on
with the paper's gains.  On the default contact ``beta0`` = 18 /s (``gamma``
by the scaling rule, so ``gamma / beta0`` is the same) keeps ``q_N`` turning
and the walk goes on too (docs/gaits.md, "Why rabbit_disc slips in MuJoCo
after a step down").  A 20 mm step (2.5 % of the leg), 5 steps: the failure
comes in step 2.
"""

import numpy as np
import pytest

from discwalker.analysis.terrain import edge_position
from discwalker.app.experiment import Experiment
from discwalker.app.scenario import build_scenario
from discwalker.closedloop.terrain import Profile

STEP = -0.020  # [m], 2.5 % of the 0.8 m leg
STEPS = 5
BASE = {
    "motors": "ideal",
    "robot": "rabbit_disc",
    "friction_guard": True,
    "landing": "hold-knee",
    "engine": "mujoco",
}


def walk(beta0, damping=None):
    exp = Experiment.from_values({**BASE, "beta0": beta0, "contact_damping": damping})
    sc = build_scenario(exp, start="orbit")
    x = edge_position(sc.loop, sc.x0, 1, 0.5)  # the edge mid-swing of step 1
    lp = sc.loop.with_terrain(Profile.step(x, STEP))
    return sc, sc.experiment.simulate(lp, sc.x0, steps=STEPS, record=True)


def off_ground_after_landing(tr, window=0.05):
    """Seconds the new stance foot has no contact force in the ``window`` [s]
    after the landing touchdown (the start of step 2), and the least ``dq_N``
    there."""
    k = np.flatnonzero(tr.step_index == 2)
    w = k[tr.t[k] <= tr.t[k[0]] + window]
    dt = float(np.median(np.diff(tr.t[w])))
    return dt * np.count_nonzero(tr.grf[w, 1] <= 0.0), float(tr.dq[w, -1].min())


@pytest.fixture(scope="module")
def walks():
    return {b: walk(b) for b in (4.5, 18.0)} | {"damped": walk(4.5, 2.0)}


def test_with_the_papers_beta0_the_stance_foot_bounces_and_slips(walks):
    sc, tr = walks[4.5]
    assert not tr.status.ok and tr.status.code == 41, tr.status  # slipped (MuJoCo)
    assert tr.status.step == 2  # in the step after the landing
    land = tr.steps[1]
    qn = sc.plant.index("q_N")
    assert land.x_plus[qn] < sc.gait.q_plus - 0.02  # landed behind the step's start
    off, slowest = off_ground_after_landing(tr)
    assert off > 0.01 and slowest < 0.15, (off, slowest)


def test_a_faster_speed_law_keeps_q_N_turning_and_walks_the_step(walks):
    sc, tr = walks[18.0]
    assert tr.status.ok and len(tr.steps) == STEPS, tr.status
    off, slowest = off_ground_after_landing(tr)
    assert off < 0.01 and slowest > 0.15, (off, slowest)
    # gamma follows beta0 (the scaling rule): the momentum term of c is the same
    g4, _ = walks[4.5][0].experiment.gamma(walks[4.5][0].gait)
    g18, _ = sc.experiment.gamma(sc.gait)
    assert g18 / 18.0 == pytest.approx(g4 / 4.5, rel=1e-12)


def test_an_overdamped_contact_keeps_the_foot_down_and_walks_the_step(walks):
    sc, tr = walks["damped"]
    assert tr.meta["mujoco"]["solref"][1] == 2.0  # the option reached the engine
    assert walks[4.5][1].meta["mujoco"]["solref"][1] == 1.0
    assert tr.status.ok and len(tr.steps) == STEPS, tr.status
    off, slowest = off_ground_after_landing(tr)
    assert off == 0.0 and slowest > 0.15, (off, slowest)
    # the same touchdown as on the default contact: the rebound, not the landing, differs
    a, b = walks[4.5][1].steps[1], tr.steps[1]
    n = sc.plant.n  # the posture (without the disc angle) and dq_N before the strike
    np.testing.assert_allclose(a.x_minus[1:n], b.x_minus[1:n], atol=0.005)
    assert abs(a.x_minus[-1] - b.x_minus[-1]) < 0.005
