"""docs/gaits.md is what its stored runs give, and the runs are the code's.

* the page = docs/gaits.md.in filled from docs/gaits.json (cheap);
* one family member's analysis recomputed (its spectrum and cost of
  transport) equals the stored one;
* the planned walk ran with the motor model and stopped at rest, and its
  stopping step designed again is the stored one;
* the MFPT design: the stored MFPT-optimal gait and gains walk longer than
  the effort-optimal gait on footholds N(0, (9 mm)^2), both in the chain
  (recomputed on the stored mesh frame, and equal to the stored values) and
  in Monte Carlo (60 fresh seeded walks each: the 95 % intervals do not
  overlap).
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _generator():
    spec = importlib.util.spec_from_file_location("make_gaits", ROOT / "docs" / "make_gaits.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def stored():
    mg = _generator()
    return mg, json.loads(mg.RESULTS.read_text())


def test_the_page_is_what_its_stored_runs_give(stored):
    mg, res = stored
    assert mg.render(res) == mg.PAGE.read_text(), (
        "stale docs/gaits.md: run `python docs/make_gaits.py --render` (template edited) "
        "or `python docs/make_gaits.py` (code changed)"
    )
    assert res["settings"]["speeds"] == mg.SPEEDS and res["settings"]["plan"] == mg.PLAN


def test_a_members_stored_analysis_is_the_codes(stored):
    from discwalker.app.experiment import Experiment
    from discwalker.app.gaits import member_analysis
    from discwalker.gait.family import GaitFamily

    _, res = stored
    fam = GaitFamily.from_dict(res["family"]["file"], "docs/gaits.json")
    exp = Experiment.from_values({"motors": "ideal"})  # as docs/gaits.md
    a = member_analysis(exp, exp.model(), fam.members[1])
    b = fam.analysis[1]
    for k in ("spectral_radius", "cot_positive", "required_friction", "effort"):
        assert a[k] == pytest.approx(b[k], rel=1e-9), k


def test_the_pages_planned_stop_is_the_codes_and_came_to_rest_within_the_motors(stored):
    """The page's plan ran with the motor model and stopped at rest; its
    stopping step, designed again from the stored slowest member, is the
    stored one (the design within the motors' envelopes, with its reserve)."""
    from discwalker.app.experiment import Experiment
    from discwalker.gait.family import GaitFamily
    from discwalker.gait.stopping import MOTOR_RESERVE, stopping_gait

    mg, res = stored
    plan = res["plan"]
    assert res["plan_actuators"] == "model" and plan["stopped_at_rest"], res["plan_status"]
    fam = GaitFamily.from_dict(res["family"]["file"], "docs/gaits.json")
    model = Experiment.from_values(mg.PLAN_MOTORS).model()
    st = stopping_gait(model, fam.members[0]).info
    stored_st = plan["stopping_step"]
    assert stored_st["motor_reserve"] == MOTOR_RESERVE
    # SLSQP's stopping point moves with the BLAS build's rounding (app/gait_cache.py): loose
    np.testing.assert_allclose(st["speed_factor"], stored_st["speed_factor"], rtol=1e-3, atol=1e-5)
    assert st["max_abs_dq_d"] == pytest.approx(stored_st["max_abs_dq_d"], rel=1e-4)
    assert st["envelope_margin"] >= MOTOR_RESERVE - 1e-6 and not st["envelope_breach"]


def test_the_mfpt_optimal_gait_walks_longer_in_the_chain_and_in_monte_carlo(stored):
    from discwalker.analysis.mfpt import monte_carlo
    from discwalker.app.experiment import Experiment
    from discwalker.app.mfpt import chain_on_frame
    from discwalker.app.mfpt_design import _walker
    from discwalker.gait.gait import Gait

    _, res = stored
    md = res["mfpt_design"]
    std = md["terrain_std"]
    ax = md["mesh"]["axes"]
    frame = (np.array(ax["centre"]), np.array(ax["M"]), md["mesh"]["box"])
    exp = Experiment.from_values({"motors": "ideal"})  # as docs/gaits.md
    model = exp.model()
    out = {}
    for key in ("effort_optimal", "mfpt_optimal"):
        e = md[key]
        gait = Gait.from_dict(e["gait"], key)
        _, loop, chart, x0 = _walker(exp, model, gait, e["gains"])
        ch = chain_on_frame(
            loop, chart, x0, std, md["mesh"]["per_axis"], md["mesh"]["samples"], frame, 2
        )
        assert ch.mfpt_steps == pytest.approx(e["mfpt_steps"], rel=1e-8)
        mc, _ = monte_carlo(loop, chart, x0, std, 60, 300, seed=1000)
        out[key] = (ch.mfpt_steps, mc)
    (cb, mb), (co, mo) = out["effort_optimal"], out["mfpt_optimal"]
    assert co > 1.3 * cb
    assert mo.capped == 0 and mb.capped == 0
    assert mo.ci95[0] > mb.ci95[1], (mb.to_dict(), mo.to_dict())
