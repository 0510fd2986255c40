"""discwalker size (discwalker.app.sizing): the sweep names the lightest disc
that meets its targets, and the disc 10 % lighter (same radius and gear
ratio) misses one; the frontier's designs and the named one, simulated again,
walk alike; the chosen design's robot file is a valid description with that
disc and its re-geared motor; the trade-off figure is drawn."""

from __future__ import annotations

import pytest

from discwalker.app.sizing import LIGHTER, Targets, design_params, grid, size_sweep
from discwalker.description.loader import load_params
from discwalker.errors import InputError


def test_regearing_keeps_the_motor_and_bad_grids_are_input_errors():
    p = load_params("compass_disc")
    q = design_params(p, 1.0, 0.1, 2.0)
    m0, m = p.motors["q_d"], q.motors["q_d"]
    assert q.disc.inertia == pytest.approx(0.5 * 1.0 * 0.1**2)
    # the same motor behind another gearbox: torque x N, speed / N, power kept
    assert m.stall_torque * m.no_load_speed == pytest.approx(m0.stall_torque * m0.no_load_speed)
    assert m.stall_torque / m.gear_ratio == pytest.approx(m0.stall_torque / m0.gear_ratio)
    assert m.voltage_stall_torque == pytest.approx(m0.voltage_stall_torque * 2.0 / 4.0)
    for bad in (("0:1:3", "0.1", "2"), ("1", "x", "2"), ("1", "0.1", "0.5")):
        with pytest.raises(InputError):
            grid(*bad)


@pytest.mark.slow
def test_size_names_the_lightest_disc_and_a_lighter_one_fails(tmp_path):
    from discwalker.viz.sizing import tradeoff_figure

    # a grid that brackets the answer (1.15 kg meets the targets, 0.975 kg
    # does not): the refinement bisects once (1.0625 kg), then evaluates the
    # disc 10 % lighter (1.035 kg) and stops; four designs, each about 8 s of
    # CPU on a cold cache (the grid 0.8, 1.5 took six for the same claims)
    res = size_sweep(
        "compass_disc",
        grid("0.975,1.15", "0.12", "4"),
        tmp_path,
        targets=Targets(min_margin=0.1),
        log=lambda m: None,
    )
    assert res["chosen"] is not None
    best = res["rows"][res["chosen"]]
    assert best["meets"] and best["walks"] and best["margin"] >= 0.1
    lighter = res["lighter"]
    assert lighter["mass"] == pytest.approx(LIGHTER * best["mass"])
    assert lighter["radius"] == best["radius"] and lighter["gear"] == best["gear"]
    assert lighter["failures"], "the disc 10 % lighter meets every target"
    # the refinement's rows follow the grid's two (``refined`` was empty: the
    # grid's list grew with them); it stopped on that disc: its row is reused,
    # not designed again
    assert res["refined"] == list(range(2, len(res["rows"]))) and len(res["rows"]) > 3
    assert [r["mass"] for r in res["rows"]].count(lighter["mass"]) == 1
    assert all(res["rows"][i]["verified"] for i in res["frontier"]) and best["verified"]
    chosen = load_params(res["chosen_file"])
    assert chosen.disc.mass == pytest.approx(best["mass"])
    assert chosen.motors["q_d"].gear_ratio == best["gear"]
    files = tradeoff_figure(res, tmp_path / "tradeoff")
    assert all(f.exists() and f.stat().st_size > 0 for f in files)
