"""Issue 14 as a user hits it: each fix tested end to end through the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import discwalker as dw
from test_cli import cli, one_line_error

ROOT = Path(__file__).resolve().parents[1]


def test_version():
    res = cli("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"discwalker {dw.__version__}"


def test_python_dash_m_discwalker_is_the_command():
    res = subprocess.run(
        [sys.executable, "-m", "discwalker", "--version"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == f"discwalker {dw.__version__}"


def test_negative_values_without_equals_sign(tmp_path):
    a = cli("simulate", "--from-rest", "-10,-20", "--steps", "2", "--json")
    b = cli("simulate", "--from-rest=-10,-20", "--steps", "2", "--json")
    assert a.returncode == b.returncode == 0, a.stderr
    assert json.loads(a.stdout)["steps"] == json.loads(b.stdout)["steps"]


@pytest.mark.parametrize("slope_deg", [2.8648, -2.8648])
def test_default_start_is_on_the_ground_on_slopes_of_both_signs(slope_deg):
    """The default start (both feet down, 10 deg behind the slope normal) is a
    valid posture on any slope (it was refused by rounding before)."""
    from discwalker.app.experiment import Experiment

    exp = Experiment.from_values({"slope": slope_deg})
    model = exp.model()
    x0 = exp.initial_state(model, None)
    q = x0[: model.n]
    assert abs(model.swing_foot_height(q)) < 1e-12 and not x0[model.n :].any()
    assert abs(q[model.index("q_N")] - (model.slope - np.radians(10))) < 1e-15


def test_default_start_walks_down_a_slope():
    res = cli("simulate", "--slope", "2.8648", "--steps", "2", "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["status"]["ok"]


def test_slope_is_in_degrees_on_the_command_line(tmp_path):
    """2.8648 deg is 0.0500002 rad (the slope of the walk above, so that its
    designed gait is the cached one: a design takes about 12 s of CPU)."""
    res = cli("design", "--slope", "2.8648", "--json", "--out", tmp_path / "g.json")
    assert res.returncode == 0, res.stderr
    g = json.loads((tmp_path / "g.json").read_text())
    assert abs(g["robot_params"]["environment"]["slope"] - 0.05000019241113355) < 1e-15


def test_resting_swing_foot_in_the_air_is_allowed_and_said():
    res = cli("simulate", "--from-rest=-10,-24", "--steps", "2")
    assert res.returncode == 0, res.stderr
    assert "swing foot is" in res.stderr and "above the ground" in res.stderr
    res = cli("simulate", "--from-rest=-10,-16", "--steps", "2")
    assert one_line_error(res) and "below the ground" in res.stderr


def test_out_directory_is_not_silently_overwritten(tmp_path):
    out = tmp_path / "walk"
    assert cli("simulate", "--steps", "2", "--no-figures", "--out", out).returncode == 0
    before = (out / "steps.json").read_text()
    res = cli("simulate", "--steps", "3", "--no-figures", "--out", out)
    assert one_line_error(res) and "--force" in res.stderr
    assert (out / "steps.json").read_text() == before
    res = cli("simulate", "--steps", "3", "--no-figures", "--out", out, "--force")
    assert res.returncode == 0 and (out / "steps.json").read_text() != before


@pytest.mark.parametrize(
    "text,needle",
    [
        ("", "is empty"),
        ("steps = 5\n", "missing key 'command'"),
        ('command = "simulate"\nsteps = "abc"\n', "key 'steps' = 'abc'"),
        ('command = "simulate"\nsteps = 0\n', "key 'steps' = 0"),
        ('command = "simulate"\npush = 1.0\npush_phase = 1.5\n', "key 'push_phase' = 1.5"),
    ],
)
def test_experiment_file_errors_name_the_file_and_key(tmp_path, text, needle):
    f = tmp_path / "exp.toml"
    f.write_text(text)
    res = cli("run", f)
    assert one_line_error(res) and str(f) in res.stderr and needle in res.stderr
    assert "--steps" not in res.stderr and "command line" not in res.stderr


def test_relative_paths_in_an_experiment_file_resolve_against_its_folder(tmp_path):
    folder = tmp_path / "exp"
    folder.mkdir()
    (folder / "run.toml").write_text('command = "simulate"\nsteps = 2\nout = "result"\n')
    res = cli("run", folder / "run.toml", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (folder / "result" / "steps.json").exists() and not (tmp_path / "result").exists()


def test_edited_gait_file_is_refused_as_damaged(tmp_path):
    g = tmp_path / "g.json"
    assert cli("design", "--out", g).returncode == 0
    d = json.loads(g.read_text())
    d["q_minus"] *= 1.01
    bad = tmp_path / "edited.json"
    bad.write_text(json.dumps(d))
    res = cli("simulate", "--gait", bad, "--steps", "2")
    assert one_line_error(res) and "edited or damaged" in res.stderr
    del d["speed"]
    bad.write_text(json.dumps(d))
    res = cli("simulate", "--gait", bad, "--steps", "2")
    assert one_line_error(res) and "missing key 'speed'" in res.stderr


def test_robots_json_lists_the_presets_and_survives_a_closed_pipe():
    res = cli("robots", "--json")
    assert res.returncode == 0
    names = [r["name"] for r in json.loads(res.stdout)]
    assert set(names) >= {"compass_disc", "torso_disc", "compass_gait", "simplest_walker"}
    p = subprocess.run(
        f"{sys.executable} -m discwalker.cli robots show compass_disc --json | head -c 10",
        shell=True,
        capture_output=True,
        text=True,
    )
    assert "Broken pipe" not in p.stderr and "Traceback" not in p.stderr


def test_directory_bom_and_implausible_robot_files(tmp_path):
    res = cli("robots", "show", tmp_path)
    assert one_line_error(res) and "is a directory" in res.stderr
    text = (ROOT / "examples" / "my_walker.toml").read_text()
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    res = cli("robots", "show", bom)
    assert res.returncode == 0, res.stderr  # a byte-order mark is not an error
    heavy = tmp_path / "heavy.toml"
    lines = text.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.strip() == "[leg]")
    j = next(k for k in range(i, len(lines)) if lines[k].startswith("mass"))
    lines[j] = "mass = 1200.0"
    heavy.write_text("\n".join(lines) + "\n")
    res = cli("robots", "show", heavy)
    assert res.returncode == 0 and "implausible" in res.stderr and "leg.mass" in res.stderr


def test_design_prints_degrees_and_units(tmp_path):
    res = cli("design", "--out", tmp_path / "g.json")
    assert res.returncode == 0, res.stderr
    first = res.stdout.splitlines()[0]
    assert first.endswith("deg") and "-12.000" in first and "12.000000000000002" not in res.stdout
    assert "period" in res.stdout and " s\n" in res.stdout


def test_one_convergence_definition_in_simulate_and_reproduce_outputs():
    res = cli("simulate", "--steps", "12", "--json")
    m = json.loads(res.stdout)["metrics"]
    assert "converged_at" in m and "paper_converged_at" not in m and "steps_to_converge" not in m
    assert m["converged_at"] is not None and m["converged_at"] <= 4
    # the drift is measured after convergence: a from-rest transient is not a drift
    assert abs(m["disc_speed_drift_per_step"]) < 1e-2


def test_the_readme_tour_works_as_written(tmp_path):
    """The tour's lines run in a shell after the README's set-up: the
    activation puts ``discwalker`` on PATH; the quick commands run, the long
    ones at least parse (``--help``)."""
    text = (ROOT / "README.md").read_text()
    block = text.split("## A five-minute tour", 1)[1].split("```", 2)[1]
    lines = [ln.split("#", 1)[0].strip() for ln in block.splitlines()]
    lines = [ln for ln in lines if ln]
    assert lines[0] == ". .venv/bin/activate"
    script = [f". {ROOT / '.venv/bin/activate'}"]
    for ln in lines[1:]:
        assert ln.startswith("discwalker"), ln
        quick = ln in ("discwalker --version", "discwalker robots")
        script.append(ln if quick else f"{ln} --help > /dev/null")
    res = subprocess.run(
        ["bash", "-ec", "\n".join(script)], capture_output=True, text=True, cwd=tmp_path
    )
    assert res.returncode == 0, res.stderr
    assert "compass_disc" in res.stdout and dw.__version__ in res.stdout


def test_ctrl_c_during_a_long_simulate_writes_the_walk_so_far(tmp_path):
    """SIGINT while the solver runs: the walk so far is written (trajectory,
    steps, manifest: ``animate`` accepts the directory) and the exit code is 130."""
    import signal
    import time

    out = tmp_path / "long"
    assert cli("simulate", "--steps", "1").returncode == 0  # compile and cache first
    proc = subprocess.Popen(
        [sys.executable, "-m", "discwalker.cli", "simulate", "--steps", "200000"]
        + ["--no-figures", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # past the start-up (imports, cached kernels and gait): --out is made as
    # the walk starts; a second of walking is some hundred steps to write
    t0 = time.time()
    while not out.exists() and proc.poll() is None and time.time() - t0 < 240:
        time.sleep(0.02)
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "kept" in err and "Traceback" not in err
    steps = json.loads((out / "steps.json").read_text())
    assert 0 < len(steps) < 200000
    assert (out / "manifest.json").exists() and (out / "trajectory.npz").exists()
    res = cli("animate", out, "--max-frames", "20")
    assert res.returncode == 0, res.stderr
