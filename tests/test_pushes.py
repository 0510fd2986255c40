"""Push-recovery maps (app/pushes.py) and pushes at a phase of the step
(analysis/scenarios.run_with_push)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import discwalker_cli
from discwalker.analysis.scenarios import run_with_push
from discwalker.app.experiment import Experiment
from discwalker.app.pushes import map_axes, push_figure, push_map
from discwalker.app.scenario import build_scenario
from discwalker.errors import InputError


@pytest.fixture(scope="module")
def walk():
    sc = build_scenario(Experiment.from_values({"from_orbit": True}))
    return sc.loop, sc.x0


@pytest.mark.parametrize("controller", ["paper", "hzd", "time"])
def test_a_3x3_map_zero_walks_and_a_huge_push_falls(tmp_path, controller):
    """Impulses -50, 0, 50 N s (50 N s: a hip speed jump of several m/s on
    the 7.5 kg compass_disc) at three phases of step 2."""
    exp = Experiment.from_values({"controller": controller, "motors": "ideal"})
    d = push_map(exp, 3, 3, 50.0, steps=8)
    assert d["controller"] == controller
    assert d["impulses"] == [-50.0, 0.0, 50.0]
    assert d["phases"] == pytest.approx([1 / 6, 1 / 2, 5 / 6])
    by = {(r["iy"], r["ix"]): r for r in d["rows"]}
    assert len(by) == 9
    for ix in range(3):
        assert by[1, ix]["status"] == "converged" and by[1, ix]["steps"] == 8
        for iy in (0, 2):
            assert by[iy, ix]["status"] == "failed" and by[iy, ix]["steps"] <= 3
    assert d["counts"] == {"converged": 3, "walking": 0, "failed": 6}
    paths = push_figure(d, tmp_path / "pushes")
    assert all(p.stat().st_size > 0 for p in paths)


def test_mid_step_phase_is_the_old_push(walk):
    """``push_phase = 0.5`` is the ``push`` option's mid-step push, and the
    phase moves the push: a later push is a different walk."""
    loop, x0 = walk
    a = run_with_push(loop, x0, 5, 0.3, record=False)
    b = run_with_push(loop, x0, 5, 0.3, record=False, push_phase=0.5)
    c = run_with_push(loop, x0, 5, 0.3, record=False, push_phase=0.8)
    assert [s.t_impact for s in a.steps] == [s.t_impact for s in b.steps]
    assert np.array_equal(a.steps[-1].x_minus, b.steps[-1].x_minus)
    assert a.steps[2].period != pytest.approx(c.steps[2].period, rel=1e-6)
    z = run_with_push(loop, x0, 5, 0.3, record=False, push_phase=0.0)
    assert z.status.ok and z.n_steps == 5


@pytest.mark.parametrize("phase", [-0.1, 1.0, float("nan")])
def test_bad_phase(walk, phase):
    loop, x0 = walk
    with pytest.raises(InputError, match="phase"):
        run_with_push(loop, x0, 5, 0.3, push_phase=phase)


@pytest.mark.parametrize(
    "args, match",
    [((1, 3, 1.0), "--impulses"), ((3, 0, 1.0), "--phases"), ((3, 3, -1.0), "--max-impulse")],
)
def test_bad_map_axes(args, match):
    with pytest.raises(InputError, match=match):
        map_axes(*args)


def test_a_map_cell_is_simulate_with_its_push_phase():
    """The phase of a map cell is ``simulate --push-phase``: the cell
    (phase 3/8, +0.75 N s) of a 3 x 4 map of 8 steps and ``simulate
    --from-orbit --push 0.75 --push-phase 0.375 --steps 8 --json`` walk the
    same walk (status, steps, converged step, end time); at the default phase
    the walk is today's mid-step push bit for bit, and another phase is
    another walk."""
    import json

    from test_cli import cli

    d = push_map(Experiment.from_values({}), 3, 4, 0.75, steps=8)
    cell = next(r for r in d["rows"] if r["ix"] == 1 and r["iy"] == 2)
    assert (cell["phase"], cell["impulse"]) == (0.375, 0.75)
    runs = {}
    for phase in ("0.375", None, "0.5"):
        extra = () if phase is None else ("--push-phase", phase)
        args = ("simulate", "--from-orbit", "--push", "0.75", "--steps", "8", *extra, "--json")
        res = cli(*args)
        assert res.returncode in (0, 1), res.stderr
        runs[phase] = json.loads(res.stdout)
    s = runs["0.375"]
    assert s["status"]["ok"] == (cell["status"] != "failed")
    assert s["status"]["code"] == cell["code"] and s["metrics"]["steps"] == cell["steps"]
    assert s["metrics"]["converged_at"] == cell["converged_at"]
    assert s["status"]["t"] == pytest.approx(cell["t_end"], rel=1e-12)
    assert runs[None]["steps"] == runs["0.5"]["steps"]  # default = 0.5, bit for bit
    assert runs[None]["steps"][2]["period"] != pytest.approx(s["steps"][2]["period"], rel=1e-6)


def test_the_mujoco_engine_takes_the_push_phase():
    """``engine = mujoco``: the default phase is the explicit 0.5 (the same
    walk) and an earlier push (phase 0.2) shortens step 2 further."""
    walks = {}
    for phase in (None, 0.5, 0.2):
        v = {"engine": "mujoco", "from_orbit": True, "push": 0.5, "steps": 4}
        exp = Experiment.from_values(v if phase is None else {**v, "push_phase": phase})
        tr = build_scenario(exp).simulate(record=False)
        assert tr.status.ok, tr.status
        walks[phase] = [s.period for s in tr.steps]
    assert walks[None] == walks[0.5]
    assert walks[0.2][:2] == walks[0.5][:2] and walks[0.2][2] < walks[0.5][2] - 0.01


@pytest.mark.parametrize(
    "args, needle",
    [
        (("--push", "1", "--push-phase", "1"), "must be in [0, 1)"),
        (("--push", "1", "--push-phase", "-0.1"), "must be in [0, 1)"),
        (("--push-phase", "0.3"), "acts only with --push"),
    ],
)
def test_simulate_bad_push_phase_exits_2_with_one_line(args, needle):
    from test_cli import cli, one_line_error

    res = cli("simulate", "--from-orbit", "--steps", "4", *args)
    assert one_line_error(res), (res.returncode, res.stderr)
    assert ("push_phase" in res.stderr or "--push-phase" in res.stderr) and needle in res.stderr


def test_pushes_bad_input_exits_2_with_one_line():
    res = discwalker_cli("pushes", "--impulses", "1")
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
    assert res.returncode == 2 and len(lines) == 1, res.stderr


def test_a_saved_experiment_without_a_push_loads_again():
    # every saved experiment (a sweep's spec) carries every option, the default
    # phase included, and was checked when it was made: it loads (given=());
    # a phase given without a push is refused
    e = Experiment.from_values({})
    assert Experiment.from_values(e.to_dict(), "sweep", given=())["push_phase"] == 0.5
    with pytest.raises(InputError, match="'push_phase' = 0.3 acts only with 'push'"):
        Experiment.from_values({"push_phase": 0.3}, "sweep")


def test_pushes_out_writes_a_manifest_of_its_files(tmp_path):
    from test_cli import cli

    out = tmp_path / "p"
    res = cli("pushes", "--impulses", "2", "--phases", "1", "--steps", "5", "--out", out)
    assert res.returncode == 0, res.stderr
    import json

    man = json.loads((out / "manifest.json").read_text())
    names = ("pushes.json", "pushes.png", "pushes.svg")
    assert sorted(man["files"]) == sorted(str(out / f) for f in names)
    assert man["command"].startswith("discwalker pushes") and man["resolved"]["map"]["phases"]
