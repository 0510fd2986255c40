"""The landing rules ``hold-knee`` and ``hold-pose`` (``Gait.landing``,
``--landing``): a kneed gait's tracked shape past the end of the step.

Along the tangent (the default rule) ``rabbit_disc``'s swing knee straightens
while the foot reaches for lower ground; the impact on the nearly straight
leg stops ``q_N`` and the walk ends "falls backwards" on a step down of 15 mm
(docs/gaits.md).  Holding the knee lands it.  ``hold-pose`` also stops the
swing thigh retracting (and the torso and the stance knee turning): the swing
leg keeps its angle of attack and lands 120 mm down, 15 % of the leg.  The
walks are short (8 steps, the step at the end of step 1) and share one
scenario per rule.
"""

import numpy as np
import pytest

from discwalker.app.experiment import Experiment
from discwalker.app.scenario import build_scenario
from discwalker.closedloop.terrain import Profile, Terrain
from discwalker.errors import InputError
from discwalker.gait import _kernels as K
from discwalker.gait.gait import KNEE_RESERVE, POSE_SETTLE, Gait

LEG = 0.8  # rabbit_disc's leg [m] (its preset)
STEPS = 8


def compiled_is_numpy(g, blk, x):
    """The compiled ``shape_eval`` of the packed gait ``blk`` at ``q_N = x``
    equals ``g.shape_ref`` (h, h', h'') to 1e-12; returns ``shape_ref``'s h."""
    n = g.n_shape
    h, dh, ddh = np.zeros(n), np.zeros(n), np.zeros(n)
    K.shape_eval(blk, 0, x, h, dh, ddh)
    hn, dhn, ddhn = g.shape_ref(x)
    np.testing.assert_allclose(h, hn[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dh, dhn[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ddh, ddhn[0], rtol=1e-12, atol=1e-12)
    return hn


def scenario(landing, motors="ideal"):
    exp = Experiment.from_values(
        {"motors": motors, "robot": "rabbit_disc", "friction_guard": True, "landing": landing}
    )
    return build_scenario(exp, start="orbit")


@pytest.fixture(scope="module")
def held():
    return scenario("hold-knee")


@pytest.fixture(scope="module")
def tangent():
    return scenario("tangent")


def walk(sc, dh, edge=None, record=False):
    """``STEPS`` steps from the orbit, one step ``dh`` [m] at the end of step 1
    (footholds) or with its edge ``edge`` of a step ahead of step 1's stance
    foot (a real step)."""
    from discwalker.analysis.terrain import edge_position

    if edge is None:
        ground = Terrain.single(dh, 1)
    else:
        ground = Profile.step(edge_position(sc.loop, sc.x0, 1, edge), dh)
    return sc.loop.with_terrain(ground).simulate(sc.x0, steps=STEPS, record=record)


def test_along_the_tangent_the_straightened_knee_stops_q_N_at_a_15_mm_step_down(tangent):
    tr = walk(tangent, -0.015, record=True)
    assert not tr.status.ok and tr.status.code == 34, tr.status  # falls backwards
    land = tr.steps[1]  # the impact on the lower foothold
    i_kw, i_N = 4, 5  # q_kw, q_N in (q_d, q_r, q_t, q_ks, q_kw, q_N)
    orbit = tr.steps[0]
    # the swing knee landed far straighter than designed (0.25 rad) ...
    assert orbit.x_minus[i_kw] == pytest.approx(0.25, abs=1e-6)
    assert land.x_minus[i_kw] < 0.15
    # ... and the impact left q_N still (the orbit's impact leaves it at 0.28 rad/s)
    assert orbit.x_plus[6 + i_N] > 0.25
    assert land.x_plus[6 + i_N] < 0.0


@pytest.mark.parametrize(
    "dh, edge",
    [
        (-0.015, None),  # the step the tangent rule falls on
        (-0.08, None),  # 10 % of the leg, footholds
        (-0.04, 0.5),  # 5 % of the leg, a real step, edge mid-swing
        (0.04, 0.5),  # 5 % of the leg up
    ],
)
def test_holding_the_knee_lands_steps_down_and_keeps_the_knees_in_their_limits(held, dh, edge):
    tr = walk(held, dh, edge, record=True)
    assert tr.status.ok, (dh, edge, tr.status)
    assert len(tr.steps) == STEPS
    # the walk's knees never pass the robot's limits (the rigid engine does not check them)
    lo, hi = 0.0, 2.5  # rabbit_disc's [knee] min_angle, max_angle
    knees = tr.q[:, 3:5]
    assert knees.min() > lo and knees.max() < hi, (knees.min(), knees.max())


def test_the_held_knee_is_the_compiled_one_and_stops_short_of_its_limit(held):
    g = held.gait
    assert g.landing == "hold-knee" and g.hold_rows() == 1 << 3  # q_kw, the 4th shape row
    blk = g.pack()
    plain = g.with_landing("tangent")
    for x in np.linspace(g.q_plus - 0.3, g.q_minus + 0.6, 181):
        hn = compiled_is_numpy(g, blk, x)
        # only the swing knee past the end differs from the tangent rule
        ht = plain.shape_ref(x)[0][0]
        np.testing.assert_array_equal(hn[0, :3], ht[:3])
        if x <= g.q_minus + g.tangent_margin * g.width:
            assert hn[0, 3] == ht[3]
    # C1 across the tangent margin's end; far out the knee keeps KNEE_RESERVE of
    # its distance to the straight knee (0 rad), where the tangent passes it
    qe = g.q_minus + g.tangent_margin * g.width
    e = 1e-7
    a, b = g.shape_ref(qe - e), g.shape_ref(qe + e)
    assert abs(a[0][0, 3] - b[0][0, 3]) < 1e-6 and abs(a[1][0, 3] - b[1][0, 3]) < 1e-5
    he = float(g.shape_ref(qe)[0][0, 3])
    far = float(g.shape_ref(g.q_minus + 2.0)[0][0, 3])
    assert far == pytest.approx(KNEE_RESERVE * he, rel=1e-6)
    assert float(plain.shape_ref(g.q_minus + 2.0)[0][0, 3]) < 0.0


def test_the_rule_is_a_gait_setting_absent_by_default(held, tangent):
    g = tangent.gait
    assert g.landing == "tangent" and "landing" not in g.settings
    assert g.with_landing("tangent") is g
    head = g.pack()[: len(K.GAIT_HEADER)]
    assert head[K.GAIT_HEADER["hold_rows"]] == 0.0
    # the rule travels with the gait file, and changes its digest
    d = held.gait.to_dict()
    back = Gait.from_dict(d)
    assert back.landing == "hold-knee" and d["content_digest"] != g.to_dict()["content_digest"]
    assert d["shape"] == g.to_dict()["shape"]  # the same nominal step
    with pytest.raises(InputError, match="landing rule 'sideways'"):
        g.with_landing("sideways")
    comp = Experiment.from_values({"robot": "compass_disc"})
    with pytest.raises(InputError, match="no swing knee"):
        comp.gait(comp.model()).with_landing("hold-knee")


def test_within_the_robots_motors_an_85_mm_step_down_walks(held):
    """On ideal actuators the step after an 85 mm step down asks for more than
    500 N m (disc, hip, torso) and is cut short: its impact leaves the friction
    cone.  Within the robot file's motors (``motors = "model"``: stall 300 N m
    for the disc, 200 N m for the joints) the same walk goes on (docs/gaits.md,
    "Within the robot's motors")."""
    ideal = walk(held, -0.085)
    assert not ideal.status.ok and ideal.status.code == 22, ideal.status  # impact slips
    exp = Experiment.from_values(
        {"motors": "model", "robot": "rabbit_disc", "friction_guard": True, "landing": "hold-knee"}
    )
    sc = build_scenario(exp, start="orbit")
    tr = walk(sc, -0.085, record=True)
    assert tr.status.ok and len(tr.steps) == STEPS, tr.status
    after = tr.steps[2]  # the step after the landing
    assert after.max_torque.max() <= 300.0 + 1e-6
    assert after.required_friction < 0.8


@pytest.fixture(scope="module")
def posed():
    """``hold-pose`` within the robot file's motors (the goal's setting)."""
    return scenario("hold-pose", motors="model")


def test_holding_the_pose_lands_a_step_down_of_15_percent_of_the_leg(posed):
    """120 mm down (15 % of the 0.8 m leg), a foothold at the end of step 1,
    blind, the robot's motors: under ``hold-knee`` the swing thigh goes on
    retracting (1.4 rad per rad of q_N at the end of the step), the foot
    lands behind the hip in a short step and the hip falls; holding the pose
    the leg keeps its angle of attack, lands a long step ahead of the hip and
    the walk goes on."""
    exp = Experiment.from_values(
        {"motors": "model", "robot": "rabbit_disc", "friction_guard": True,
         "landing": "hold-knee"}
    )  # fmt: skip
    knee = walk(build_scenario(exp, start="orbit"), -0.12, record=False)
    assert not knee.status.ok and "hip dropped too low" in knee.status.message, knee.status
    tr = walk(posed, -0.12, record=True)
    assert tr.status.ok and len(tr.steps) == STEPS, tr.status
    orbit, land = tr.steps[0], tr.steps[1]
    i_N = 5  # q_N in (q_d, q_r, q_t, q_ks, q_kw, q_N)
    # a long landing step, the new stance leg behind the vertical (the orbit's
    # q_N^+ = -0.084 rad; hold-knee's 0.27 rad, ahead of it)
    assert land.step_length > 1.3 * orbit.step_length
    assert land.x_plus[i_N] < orbit.x_plus[i_N] < 0.0
    assert land.required_friction < 0.8
    # back on the orbit by the end, within the motors; knees inside their limits
    assert tr.steps[-1].x_minus[1:6] == pytest.approx(orbit.x_minus[1:6], abs=1e-3)  # not q_d
    assert max(s.max_torque.max() for s in tr.steps) <= 300.0 + 1e-6
    knees = tr.q[:, 3:5]
    assert knees.min() > 0.0 and knees.max() < 2.5, (knees.min(), knees.max())


def test_the_held_pose_is_the_compiled_one_and_levels_the_world_angles_off(posed):
    g = posed.gait
    rows = g.landing_rows()
    assert g.landing == "hold-pose" and g.hold_rows() == 0 and rows.shape == (4, 4)
    blk = g.pack()
    plain = g.with_landing("tangent")
    m = g.tangent_margin * g.width
    for x in np.linspace(g.q_plus - 0.4, g.q_minus + 0.6, 201):
        hn = compiled_is_numpy(g, blk, x)
        if g.q_plus - m <= x <= g.q_minus + m:  # the nominal step and its margin unchanged
            np.testing.assert_array_equal(hn, plain.shape_ref(x)[0])
    # C1 across both ends of the tangent margin
    e = 1e-7
    for qe in (g.q_plus - m, g.q_minus + m):
        a, b = g.shape_ref(qe - e), g.shape_ref(qe + e)
        np.testing.assert_allclose(a[0], b[0], atol=1e-5)  # slopes up to ~7: 1.4e-6 apart
        np.testing.assert_allclose(a[1], b[1], atol=1e-4)
    # far past the end: the angles in the world of the swing thigh (q_N - q_ks
    # - q_r) and of the torso (q_N - q_ks - q_t) and the stance knee stop
    # turning, the swing knee keeps KNEE_RESERVE of its way to straight
    far = g.q_minus + m + 20 * POSE_SETTLE * g.width
    hf, dhf, _ = g.shape_ref(far)
    r, t, ks, kw = dhf[0]
    assert abs(1 - ks - r) < 1e-6 and abs(1 - ks - t) < 1e-6 and abs(ks) < 1e-6
    he = float(g.shape_ref(g.q_minus + m)[0][0, 3])
    assert hf[0, 3] == pytest.approx(KNEE_RESERVE * he, rel=1e-6)
    # along the tangent the swing thigh retracts on: 1.4 rad per rad of q_N
    _, dht, _ = plain.shape_ref(far)
    assert 1 - dht[0, 2] - dht[0, 0] == pytest.approx(1.40, abs=0.01)
    # the rule travels with the gait file
    back = Gait.from_dict(g.to_dict())
    assert back.landing == "hold-pose"
    np.testing.assert_array_equal(back.pack(), blk)
