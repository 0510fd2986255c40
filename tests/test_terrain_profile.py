"""Ground as geometry: the terrain profile (``closedloop/terrain.Profile``)
in the rigid closed loop.

Checked against independent facts: flat ground given as a profile walks the
same walk bit for bit; a step whose edge no foot meets is the foothold
model's step (the old model is one case of the profile); an edge the swing
foot runs into ends the walk at that impact as a riser strike, and a step
down whose upper level the trailing foot passes through ends it as a scuff
(the failure an independent MuJoCo model with real edges showed, issue 26);
the stance foot's position on the profile after each landing is where the
swing foot's kinematics put it.
"""

from __future__ import annotations

import numpy as np
import pytest

from discwalker.app.experiment import Experiment, parse_terrain
from discwalker.app.scenario import build_scenario
from discwalker.closedloop.layout import FAILURES
from discwalker.closedloop.terrain import Profile, Terrain
from discwalker.errors import InputError


@pytest.fixture(scope="module")
def orbit():
    sc = build_scenario(Experiment.from_values({}), start="orbit")
    flat = sc.loop.simulate(sc.x0, steps=3)
    return sc.loop, sc.x0, flat


def test_flat_ground_as_a_profile_is_flat_ground_bit_for_bit(orbit):
    """Bit for bit on the paper's ideal actuators; with the motor model (the
    constrained law's QP in the loop) to round-off: 2.8e-13 measured, the
    cause not traced (the profile's code paths give the same numbers only up
    to the last bits there)."""
    sc = build_scenario(Experiment.from_values({"motors": "ideal"}), start="orbit")
    ideal = sc.loop.simulate(sc.x0, steps=3)
    p = sc.loop.with_terrain(Profile.flat()).simulate(sc.x0, steps=3)
    assert np.array_equal(p.q, ideal.q) and np.array_equal(p.dq, ideal.dq)
    assert [s.terrain_height for s in p.steps] == [0.0] * 3
    loop, x0, flat = orbit
    p = loop.with_terrain(Profile.flat()).simulate(x0, steps=3)
    assert len(p.steps) == len(flat.steps) == 3
    np.testing.assert_allclose(
        [s.x_minus for s in p.steps], [s.x_minus for s in flat.steps], rtol=0, atol=1e-11
    )


def test_a_profile_stays_through_a_change_of_checks(orbit):
    """``with_checks`` on a loop on a profile keeps the profile (it raised
    "terrain = Profile(...): expected a Terrain": the constructor checked for
    the foothold model only)."""
    loop, _, _ = orbit
    prof = Profile.step(0.3, -0.01)
    changed = loop.with_terrain(prof).with_checks(min_ahead=0.02)
    assert changed.profile is prof and changed.checks.min_ahead == 0.02
    with pytest.raises(InputError, match="expected a Terrain or Profile"):
        type(loop)(loop.plant, loop.blocks, terrain="flat")


def test_a_step_no_foot_meets_is_the_foothold_models_step(orbit):
    loop, x0, flat = orbit
    L = flat.steps[0].step_length
    for h, frac in ((0.005, 0.5), (-0.006, 0.25)):
        f = loop.with_terrain(Terrain.single(h, 1)).simulate(x0, steps=6)
        p = loop.with_terrain(Profile.step(L * (1 + frac), h)).simulate(x0, steps=6)
        assert f.status.ok and p.status.ok
        np.testing.assert_allclose(
            [s.x_minus for s in p.steps], [s.x_minus for s in f.steps], rtol=0, atol=1e-12
        )
        assert p.steps[1].terrain_height == pytest.approx(h, abs=1e-12)


def test_an_edge_struck_is_a_riser_and_an_upper_level_passed_through_is_a_scuff(orbit):
    loop, x0, flat = orbit
    L = flat.steps[0].step_length
    up = loop.with_terrain(Profile.step(L * 1.25, 0.005)).simulate(x0, steps=6)
    assert up.status.code == FAILURES["riser"][0], up.status.message
    assert up.status.step == 2 and len(up.steps) == 2  # the impact that struck it is recorded
    down = loop.with_terrain(Profile.step(L * 1.75, -0.006)).simulate(x0, steps=6)
    assert down.status.code == FAILURES["scuff"][0], down.status.message
    # the scuff is behind the stance foot, outside the midstance band (a leg's 10 %)
    k = down.step_index == down.status.step
    assert down.swing_ahead[k][-1] < -0.1 * loop.plant.params.leg.length


def test_the_stance_foot_follows_the_feet_on_a_height_field(orbit):
    loop, x0, _ = orbit
    prof = Profile.tiles(0.1, 0.05, np.linspace(0.0, 0.002, 30))  # a gentle staircase
    tr = loop.with_terrain(prof).simulate(x0, steps=4)
    assert tr.status.ok, tr.status.message
    n = loop.plant.n
    X = Z = 0.0
    for s in tr.steps:
        foot = loop.plant.point("swing_foot", s.x_minus[:n])  # relative to the stance foot
        X, Z = X + foot[0], Z + foot[1]
        assert Z == pytest.approx(float(prof.height(X)), abs=1e-9)
        assert s.terrain_height == pytest.approx(foot[1], abs=1e-12)


def test_profile_specs_parse_and_bad_ones_are_one_line():
    p = parse_terrain("edge=0.4:0.01;0.8:-0.02", 10)
    assert isinstance(p, Profile) and p.edge_list() == [(0.4, 0.01), (0.8, -0.02)]
    t = parse_terrain("tiles=0.05,std=0.002,seed=3", 10)
    assert isinstance(t, Profile) and len(t.edge_list()) > 100
    assert float(Profile.from_points([0, 1, 1, 2], [0, 0.1, 0.2, 0.2]).height(1.5)) == 0.2
    for bad in ("edge=0.4", "tiles=0.05", "edge=a:b"):
        with pytest.raises(InputError, match="terrain"):
            parse_terrain(bad, 10)
    with pytest.raises(InputError, match="45 deg"):
        Profile([-np.inf, 0.0], [0.0, 0.0], [0.0, 2.0])


def test_mujoco_gets_the_profile_as_geometry(orbit):
    """The same profile as boxes in the MJCF model: after the feet cross a
    4 mm step up (down) the stance foot stands 4 mm higher (lower), within
    the soft contact's penetration; the foothold model is refused there."""
    from discwalker.closedloop.mujoco_engine import simulate_mujoco

    loop, x0, flat = orbit
    xe = flat.steps[0].step_length * 1.6
    for h in (0.004, -0.004):
        tr = simulate_mujoco(loop.with_terrain(Profile.step(xe, h)), x0, steps=4)
        assert tr.status.ok, tr.status.message
        late = tr.stance_z[tr.stance_x > xe]
        early = tr.stance_z[tr.stance_x < xe]
        assert np.abs(late - h).max() < 2e-4 and np.abs(early).max() < 2e-4
    with pytest.raises(InputError, match="geometry"):
        simulate_mujoco(loop.with_terrain(Terrain.single(0.004, 1)), x0, steps=2)
