"""Issue 22, "numbers that no run keeps": the documents' numbers that are not
generated are tied to the tests or runs that keep them."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_readmes_pinocchio_tolerances_are_the_tests():
    """README: 'mass matrix, gravity and Coriolis to 1e-10, impacts to 1e-9
    (1 + max|dq|)'; the Pinocchio comparisons assert exactly these."""
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert "mass matrix, gravity and Coriolis to 1e-10, impacts (post-impact" in readme
    assert "velocities) to 1e-9 (1 + max|dq|)" in readme
    dyn = (ROOT / "tests" / "test_dynamics.py").read_text()
    imp = (ROOT / "tests" / "test_impact.py").read_text()
    assert "assert max(worst.values()) < 1e-10" in dyn
    assert "< 1e-9 * (1 + np.abs(dq).max())" in imp


def test_gait_design_md_has_no_stale_step_down_numbers():
    """docs/gait-design.md said a 6 mm step-down slips and needs mu 0.92;
    since the landing rule it lands on mu 0.8 (docs/terrain.md, generated;
    tests/test_terrain.py).  The page now points there and keeps no number
    of its own for it."""
    text = (ROOT / "docs" / "gait-design.md").read_text()
    assert "0.92" not in text and "6 mm slips" not in text
    assert "A step down of 1% of the leg" in text
    terrain = (ROOT / "docs" / "terrain.md").read_text()
    assert "## A step down of 1% of the leg" in terrain and '"ok: walked 32 step(s)' in terrain


def test_terrain_md_says_the_roughness_is_in_metres():
    text = " ".join((ROOT / "docs" / "terrain.md").read_text().split())
    assert "S a fraction of each robot's leg" not in text
    assert "`--terrain-std S` in metres" in text


def test_mfpt_reports_a_censored_estimate_of_its_walks():
    """``mfpt``'s Monte Carlo interval was z = 1.96 on skewed, censored step
    counts; it is now the censored exponential MLE with Garwood's interval,
    computed from the walks it reports (``--json``: their steps)."""
    import json

    from discwalker.analysis.mfpt_walks import censored_mfpt
    from test_refusals import run_main

    argv = ["mfpt", "--terrain-std", "0.006", "--mesh", "3", "--samples", "3"]
    argv += ["--trials", "12", "--cap", "30"]
    code, err, out = run_main([*argv, "--json"])
    assert code == 0, err
    mc = json.loads(out)["monte_carlo"]
    steps = mc["steps"]
    m, (lo, hi) = censored_mfpt(steps, [s >= 30 for s in steps])
    assert mc["capped"] == sum(s >= 30 for s in steps) and "Garwood" in mc["estimator"]
    assert mc["ci95"][0] == lo and (mc["ci95"][1] == hi or mc["ci95"][1] is None)
    code, err, out = run_main(argv)
    assert code == 0 and "censored exponential MLE, Garwood interval" in out


# ---- one value of every stored table, recomputed (slow) ----------------------
def _generator(name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["rigid", "mujoco"])
def test_a_realism_table_value_is_what_the_code_computes(engine):
    """docs/realism.md's tables (one per engine) come from docs/realism.json:
    the paper controller's peak disc speed from the orbit without motors (a
    100-step walk), recomputed to the last digit."""
    import json

    from discwalker.app.realism import CONTROLLERS, STARTS, _walks

    if engine == "mujoco":
        pytest.importorskip("mujoco")
    study = json.loads((ROOT / "docs" / "realism.json").read_text())[engine]
    want = study["results"]["paper, from orbit"]["without_motors"]
    ok, tr, _ = _walks(
        {**CONTROLLERS["paper"], **STARTS["orbit"], "engine": engine}, study["steps"]
    )
    assert ok == want["walks"] and tr.n_steps == want["steps"]
    assert max(s.max_disc_speed for s in tr.steps) == pytest.approx(
        want["peak_disc_speed"], rel=1e-9
    )


@pytest.mark.slow
def test_the_terrain_step_down_and_refinement_values_are_the_codes():
    """docs/terrain.md's step-down section (the friction each step needs) and
    its refinement table (HZD's 200-walk Monte Carlo at 0.2% of the leg, the
    cheapest: its walks fall within tens of steps), recomputed."""
    import json

    from discwalker.analysis.mfpt import monte_carlo
    from discwalker.app.mfpt import _setup

    mt = _generator("make_terrain")
    res = json.loads(mt.RESULTS.read_text())
    fresh = mt.step_down_run()
    stored = res["step_down"]
    assert fresh["ok"] == stored["ok"] and fresh["steps"] == stored["steps"]
    assert fresh["required_friction"] == pytest.approx(stored["required_friction"], rel=1e-9)
    f = res["refinement"]["hzd"]
    _, _, loop, chart, x0 = _setup(mt._walker("hzd"))
    s = res["settings"]
    std = f["levels"][0]["terrain_std"]
    mc, _ = monte_carlo(loop, chart, x0, std, s["refine_trials"], s["cap"], 0)
    assert mc.to_dict() == f["monte_carlo"]
