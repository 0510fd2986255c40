"""Issue 22, "what a new user trips on": each item through the command line
(in this process, :func:`discwalker.cli.main`, or as a script)."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

from test_refusals import run_main

ROOT = Path(__file__).resolve().parents[1]


def test_one_step_numbering_in_the_cli_files_and_animation(tmp_path):
    """Steps count from 0 in the printed status, steps.csv and the animation's
    frame labels (docs/conventions.md); the animation showed step + 1."""
    out = tmp_path / "walk"
    code, err, stdout = run_main(
        ["simulate", "--steps", "3", "--from-orbit", "--out", out, "--no-figures"]
    )
    assert code == 0, err
    assert "in step 2)" in stdout  # the last of 3 steps
    with (out / "steps.csv").open() as f:
        assert [int(r["step"]) for r in csv.DictReader(f)] == [0, 1, 2]
    code, err, _ = run_main(["animate", out, "--fps", "10"])
    assert code == 0, err
    html = (out / "animation.html").read_text()
    steps = json.loads(re.search(r'"step": ?(\[[^\]]*\])', html).group(1))
    assert steps[0] == 0 and set(steps) == {0, 1, 2}
    assert "step (0: the first)" in (ROOT / "src/discwalker/viz/figures.py").read_text()


def test_the_push_map_prints_forward_pushes_on_top():
    """As the figure (impulse axis up) and docs/pushes.md's text maps; the
    command printed the backward pushes first."""
    code, err, out = run_main(
        ["pushes", "--impulses", "3", "--phases", "1", "--steps", "5", "--max-impulse", "1"]
    )
    assert code == 0, err
    rows = [ln.split()[0] for ln in out.splitlines() if ln.strip().endswith(("o", "x", "~"))]
    assert rows == ["+1", "+0", "-1"] and "forward pushes on top" in out


def test_design_gait_from_python_uses_the_gait_cache(monkeypatch, tmp_path):
    """``dw.design_gait`` keeps its designs with the command line's
    (``app/gait_cache.py``): the shipped reference gait for the preset's
    settings, and a request designed once per cache, not once per call (the
    design counted through a stand-in that returns the reference gait)."""
    import numpy as np

    import discwalker as dw
    import discwalker.gait.design as design
    from discwalker.app import gait_cache as gc
    from discwalker.gait.settings import DesignSettings

    r = dw.load_robot("compass_disc")
    ref = gc.reference_gait(r, DesignSettings(step_angle=np.radians(12.0)))
    assert dw.design_gait(r, step_angle=np.radians(12.0)).to_dict() == ref.to_dict()
    monkeypatch.setenv("DISCWALKER_CACHE_DIR", str(tmp_path))
    calls = []
    monkeypatch.setattr(design, "design_gait", lambda model, st: calls.append(st) or ref)
    for _ in range(2):
        g = dw.design_gait(r, step_angle=np.radians(11.5))
        assert g.to_dict() == ref.to_dict()
    assert len(calls) == 1 and list((tmp_path / "gaits").glob("*.json"))
    dw.design_gait(r, step_angle=np.radians(11.5), use_cache=False)
    assert len(calls) == 2


def test_design_gait_from_a_script_prints_no_design_notice():
    """A script as a new user writes it (examples/walk_from_rest.py's first
    lines): the paper's gait comes from the cache, no SLSQP run."""
    script = (
        "import numpy as np, discwalker as dw\n"
        "r = dw.load_robot('compass_disc')\n"
        "g = dw.design_gait(r, dw.DesignSettings(step_angle=np.radians(12.0)))\n"
        "print(round(g.period, 6))\n"
    )
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "designing" not in res.stderr and 0.6 < float(res.stdout) < 0.75


def test_robots_show_lists_the_motors():
    code, err, out = run_main(["robots", "show", "compass_disc"])
    assert code == 0 and "motor on q_d: no-load 400 rad/s, stall 24 N m" in out
    assert "reflected 0.00192 kg m^2" in out  # 4^2 x 1.2e-4
    code, err, out = run_main(["robots", "show", "compass_disc", "--json"])
    m = json.loads(out)["motors"]
    assert set(m) == {"q_d", "q_r"} and m["q_r"]["gear_ratio"] == 30.0
    code, err, out = run_main(["robots", "show", "compass_gait"])
    assert code == 0 and "no actuator limits or motors declared" in out


def test_robots_export_writes_a_preset_to_start_from(tmp_path):
    """The preset's own file (its comments: where the numbers come from),
    loadable as a robot with the same description; not overwritten silently."""
    from discwalker.description import load_params

    out = tmp_path / "my.toml"
    code, err, stdout = run_main(["robots", "export", "compass_disc", "--out", out])
    assert code == 0 and str(out) in stdout
    text = out.read_text()
    assert text.startswith("# Exported by discwalker") and "maxon EC 45" in text
    assert load_params(out) == load_params("compass_disc")
    code, err, _ = run_main(["robots", "export", "compass_disc", "--out", out])
    assert code == 2 and "--force" in err
    code, err, stdout = run_main(["robots", "export", out])  # a file: written back
    again = tmp_path / "again.toml"
    again.write_text(stdout)
    assert code == 0 and "[motors" in stdout and load_params(again) == load_params(out)


def test_realism_is_a_subcommand_printing_a_table(tmp_path):
    """``discwalker realism`` prints one table row per controller and start
    (it was ``python -m discwalker.app.realism`` printing dicts); 2 steps, 1
    seed: the thresholds of a short walk, the table's shape and its numbers
    are the study's (``--json``)."""
    code, err, out = run_main(["realism", "--steps", "2", "--seeds", "1", "--out", tmp_path])
    assert code == 0, err
    lines = out.splitlines()
    assert lines[1].startswith("controller, start") and "lowest rate [Hz]" in lines[1]
    study = json.loads((tmp_path / "realism.json").read_text())["rigid"]
    rows = {
        ln.split("  ")[0].strip(): ln for ln in lines[3:] if ln.startswith(("paper", "hzd", "time"))
    }
    assert set(rows) == set(study["results"]) and len(rows) == 8
    paper = study["results"]["paper, from orbit"]
    assert f"{paper['lowest_rate']:g}" in rows["paper, from orbit"].split()
    assert "{" not in out and "{" not in err  # no dicts


def test_gains_prints_the_interpolated_threshold_docs_gains_gives(tmp_path):
    """``discwalker gains`` printed the first stable sample (Kp 40.7) where
    docs/gains.md gives the root of spectral radius = 1 between the samples
    (34.3): both now give the root; gains.png names where gamma came from."""
    code, err, out = run_main(["gains", "--out", tmp_path / "g"])
    assert code == 0, err
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("kp"))
    value = re.search(r"stable above ([\d.]+)", line).group(1)
    doc = (ROOT / "docs" / "gains.md").read_text()
    assert f"| `Kp` | above {value} 1/s^2 (unstable below)" in doc, (line, value)
    study = json.loads((tmp_path / "g" / "gains.json").read_text())
    assert study["gamma_source"] == "paper" and study["thresholds"]["kp"][0]["stable"] == "above"
    lo, hi = study["thresholds"]["kp"][0]["between"]
    assert lo < float(value) < hi


def test_the_gains_figure_says_where_gamma_came_from(monkeypatch, tmp_path):
    from discwalker.viz import figures

    seen = []
    monkeypatch.setattr(figures, "save", lambda fig, stem: seen.append(fig) or [])
    sweep = {"values": [1.0, 10.0], "spectral_radius": [0.5, 0.4]}
    study = {
        "base": {"beta0": 4.5, "gamma": 0.02, "kp": 300.0, "kv": 40.0},
        "base_spectral_radius": 0.3,
        "studies": {k: sweep for k in ("gamma_over_beta0", "beta0", "kp", "kv")},
        "gamma_source": "scaling rule",
    }
    figures.gains_figure(study, tmp_path / "g")
    title = seen[0]._suptitle.get_text()
    assert "scaling rule" in title and "paper's gains" not in title


def test_figure_titles_name_the_engine_and_the_control(tmp_path):
    """A walk's figures say what produced them: the engine and the control
    rate (and sensors) in the title (the SVG keeps its text)."""
    out = tmp_path / "walk"
    argv = ["simulate", "--steps", "2", "--from-orbit", "--control-rate", "500"]
    code, err, _ = run_main([*argv, "--noise", "imu=0.0001,seed=1", "--out", out, "--svg"])
    assert code == 0, err
    svg = (out / "states.svg").read_text()
    assert "rigid model" in svg and "control at 500 Hz" in svg
    assert "sensors imu=0.0001,seed=1" in svg


def test_motion_png_overlays_the_steps_instead_of_a_sawtooth():
    """q_N(t) over many steps was a sawtooth: the panel now draws each step
    against the time since it began, one line per step (first and last
    labelled with their 0-based numbers)."""
    import numpy as np

    from discwalker.app.experiment import Experiment
    from discwalker.app.runs import run_walk
    from discwalker.viz.figures import walk_figures
    from discwalker.viz.style import plt

    run = run_walk(Experiment.from_values({"steps": 12}))
    fig = walk_figures(run.trajectory, run.plant, gait=run.gait)["motion"]
    a = fig.axes[0]
    lines = a.get_lines()
    assert len(lines) == 12 and [t.get_text() for t in a.get_legend().get_texts()] == [
        "step 0",
        "step 11",
    ]
    for ln, s in zip(lines, run.trajectory.steps, strict=True):  # each line is one step
        x = ln.get_xdata()
        assert x[0] == 0.0 and abs(x[-1] - s.period) < 1e-9 and np.all(np.diff(x) >= 0)
    plt.close(fig)


def _documented_command(page: str, start: str) -> list[str]:
    """The command a page quotes (in backticks, possibly over two lines)."""
    text = (ROOT / "docs" / page).read_text()
    m = re.search(r"`(" + re.escape(start) + r"[^`]*)`", text)
    return m.group(1).split()[1:]


def test_the_documented_terrain_and_tilt_commands_give_the_documented_numbers():
    """docs/terrain.md's and docs/pushes.md's tables used a coarser bisection
    than the command's default: the pages now quote the command with their
    settings, and that command gives their numbers (the paper controller's
    row), and says the bracket is not a monotone limit."""
    argv = _documented_command("terrain.md", "discwalker terrain-limits --controller C")
    argv = [a if a != "C" else "paper" for a in argv]
    code, err, out = run_main(argv)
    assert code == 0, err
    up = re.search(r"step up  : survives ([\d.]+) mm", out).group(1)
    down = re.search(r"step down: survives ([\d.]+) mm", out).group(1)
    row = next(
        ln
        for ln in (ROOT / "docs/terrain.md").read_text().splitlines()
        if ln.startswith("| paper | ")
    )
    assert row.startswith(f"| paper | {up} mm |") and f"| {down} mm |" in row, (out, row)
    assert "need not be monotone" in out and "first failure found at" in out
    argv = _documented_command("pushes.md", "discwalker terrain-limits --tilt --controller C")
    argv = [a if a != "C" else "paper" for a in argv]
    code, err, out = run_main(argv)
    assert code == 0, err
    down = re.search(r"tilt down: survives ([\d.]+) rad", out).group(1)
    rows = (ROOT / "docs/pushes.md").read_text().splitlines()
    row = next(ln for ln in rows if ln.startswith("| paper | ") and " deg) |" in ln)
    assert row.startswith(f"| paper | {float(down):.5f} ("), (out, row)
