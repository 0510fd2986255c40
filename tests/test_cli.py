"""End-to-end command-line runs in temporary directories: outputs, numbers,
files, exit codes (0 ok, 1 the robot failed with results written, 2 bad
input, 130 interrupted), manifests that reproduce, the README's promises."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import discwalker_cli, message_lines

ROOT = Path(__file__).resolve().parents[1]


def cli(*args, cwd=None, **kw):
    """``discwalker ARGS`` (:func:`conftest.discwalker_cli`: in this process
    unless the command needs one of its own)."""
    return discwalker_cli(*args, cwd=cwd, **kw)


def not_blank(png):
    a = np.asarray(Image.open(png).convert("L"), dtype=float)
    return a.std() > 5.0


def one_line_error(res):
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("discwalker: error")]
    return res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--steps", "0"],  # a refusal: one line on stderr, exit 2
        ["frobnicate"],  # argparse's own error: usage and exit 2
        ["robots", "show", "compass_disc"],
        ["passive", "--robot", "compass_gait", "--json"],
    ],
    ids=["refusal", "usage", "robots-show", "passive-json"],
)
def test_the_command_in_this_process_is_the_command_in_its_own(args):
    """:func:`conftest.discwalker_cli` in this process (what most tests here
    run) prints what ``python -m discwalker.cli`` prints and exits with its
    code (the first-use notices aside: this process compiled long ago)."""
    here = cli(*args)
    own = discwalker_cli(*args, own_process=True)
    assert here.returncode == own.returncode
    assert here.stdout == own.stdout
    assert message_lines(here.stderr) == message_lines(own.stderr)


def test_passive_json_keys_and_numbers():
    res = cli("passive", "--robot", "compass_gait", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert set(d) >= {"fixed_point", "period", "step_length", "eigenvalues", "status"}
    assert set(d["fixed_point"]) >= {"q", "dq"} and d["status"] == "stable"
    assert all(len(e) == 2 for e in d["eigenvalues"]) and 0.5 < d["period"] < 1.0


def test_design_writes_a_reloadable_gait_and_its_figure(tmp_path):
    out = tmp_path / "g.json"
    res = cli("design", "--robot", "compass_disc", "--step-angle", "12", "--json", "--out", out)
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    for k in (
        "q_plus",
        "q_minus",
        "sigma_plus",
        "period",
        "step_length",
        "speed",
        "mean_disc_speed",
        "max_torque",
        "min_clearance",
        "required_friction",
    ):
        assert k in d
    assert abs(d["q_minus"] - np.radians(12)) < 1e-12 and d["q_plus"] < d["q_minus"]
    assert not_blank(tmp_path / "g.png") and (tmp_path / "g.svg").exists()
    # the gait file is reloadable by later commands
    res = cli("simulate", "--gait", out, "--from-orbit", "--steps", "3", "--json")
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert abs(s["steps"][0]["period"] - d["period"]) < 1e-6


def test_simulate_json_and_result_directory(tmp_path):
    out = tmp_path / "sim"
    res = cli("simulate", "--robot", "compass_disc", "--steps", "8", "--out", out, "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["status"]["ok"] and len(d["steps"]) == 8
    for k in ("t_impact", "period", "y_minus", "mean_disc_speed", "max_torque"):
        assert k in d["steps"][0]
    assert len(d["steps"][-1]["y_minus"]) == 4 and abs(d["steps"][-1]["y_minus"][0]) < 1e-3
    for f in ("trajectory.npz", "steps.csv", "summary.json", "manifest.json", "gait.json"):
        assert (out / f).exists()
    for f in ("states.png", "motion.png", "effort.png"):
        assert not_blank(out / f)


def test_simulate_writes_svg_on_request_and_force_leaves_no_stale_figures(tmp_path):
    """PNG figures by default (drawn by the figure workers), SVG copies with
    --svg; --force over a directory with SVGs of a previous run removes them
    (the directory holds one run)."""
    out = tmp_path / "sim"
    res = cli("simulate", "--steps", "2", "--out", out, "--svg")
    assert res.returncode == 0, res.stderr
    svgs = sorted(p.name for p in out.glob("*.svg"))
    assert svgs == ["effort.svg", "motion.svg", "states.svg"]
    assert "<text" in (out / "states.svg").read_text()  # text stays text
    res = cli("simulate", "--steps", "2", "--out", out, "--force")
    assert res.returncode == 0, res.stderr
    assert not list(out.glob("*.svg"))
    for f in ("states.png", "motion.png", "effort.png"):
        assert not_blank(out / f)
    files = json.loads((out / "manifest.json").read_text())["files"]
    assert not any(str(f).endswith(".svg") for f in files)


def test_a_robot_failure_exits_1_and_still_writes_results(tmp_path):
    out = tmp_path / "fall"
    res = cli(
        "simulate", "--controller", "hzd", "--from-rest=-10,-20", "--steps", "5", "--out", out
    )
    assert res.returncode == 1
    assert "fall" in res.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"]["ok"] is False and "fall" in summary["status"]["reason"]


def test_rerunning_the_manifest_command_gives_the_same_numbers(tmp_path):
    out = tmp_path / "a"
    assert (
        cli(
            "simulate", "--steps", "6", "--plant-error", "masses=+5%", "--out", out, "--no-figures"
        ).returncode
        == 0
    )
    m = json.loads((out / "manifest.json").read_text())
    assert m["versions"]["numpy"] and m["wall_time_s"] > 0 and m["inputs"]["plant_error"]
    argv = shlex.split(m["command"])
    assert argv[0] == "discwalker"
    out2 = tmp_path / "b"
    argv = [a if a != str(out) else str(out2) for a in argv[1:]]
    assert cli(*argv).returncode == 0
    a = json.loads((out / "steps.json").read_text())
    b = json.loads((out2 / "steps.json").read_text())
    assert a == b


def test_experiment_file_runs_with_the_same_option_names(tmp_path):
    exp = tmp_path / "exp.toml"
    exp.write_text(
        'command = "simulate"\nrobot = "compass_disc"\nsteps = 4\n'
        'from_rest = "-10,-20"\nbeta0 = 4.5\ngamma = 0.35\nout = "res"\n'
    )
    res = cli("run", exp)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "res" / "steps.json").exists()
    direct = cli(
        "simulate", "--robot", "compass_disc", "--steps", "4", "--from-rest=-10,-20", "--json"
    )
    a = json.loads((tmp_path / "res" / "steps.json").read_text())
    assert a == json.loads(direct.stdout)["steps"]
    bad = tmp_path / "bad.toml"
    bad.write_text('command = "simulate"\nbeta_zero = 3\n')
    res = cli("run", bad)
    assert one_line_error(res) and "unknown key 'beta_zero'" in res.stderr


def test_animate_a_saved_run(tmp_path):
    out = tmp_path / "s"
    assert (
        cli("simulate", "--steps", "2", "--from-orbit", "--out", out, "--no-figures").returncode
        == 0
    )
    res = cli("animate", out, "--fps", "10", "--max-frames", "40")
    assert res.returncode == 0, res.stderr
    gif = Image.open(out / "animation.gif")
    assert gif.n_frames > 5
    html = (out / "animation.html").read_text()
    assert "<canvas" in html and "http" not in html


def test_poincare_compare_and_gains_commands(tmp_path):
    res = cli("poincare", "--robot", "compass_disc", "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    for k in (
        "fixed_point",
        "eigenvalues_numeric",
        "eigenvalues_closed_form",
        "eigenvalues_as_printed",
        "spectral_radius",
    ):
        assert k in d
    assert d["spectral_radius"] < 1 and d["closed_form_max_rel_diff"] < 1e-4
    res = cli("compare", "--steps", "15", "--out", tmp_path / "c")
    assert res.returncode == 0, res.stderr
    assert "| rest | paper |" in (tmp_path / "c" / "claims.md").read_text()
    res = cli("gains", "--points", "3", "--out", tmp_path / "g", "--json")
    assert res.returncode == 0, res.stderr
    g = json.loads(res.stdout)
    assert set(g["studies"]) == {"gamma_over_beta0", "beta0", "kp", "kv"}
    assert not_blank(tmp_path / "g" / "gains.png")


@pytest.mark.parametrize(
    "args,needle",
    [
        (["simulate", "--steps", "0"], "steps"),
        (["simulate", "--controller", "pid"], "pid"),
        (["simulate", "--from-rest", "abc"], "from_rest"),
        (["simulate", "--plant-error", "wings=+3%"], "wings"),
        (["design", "--step-angle", "80"], "step angle"),
        (["simulate", "--gait", "/nonexistent.json"], "nonexistent"),
        (["simulate", "--gait", "g.json", "--step-angle", "10"], "step_angle is a design setting"),
        (["passive", "--robot", "compass_gait", "--slope", "0"], "slope"),
        (["animate", "/nonexistent"], "nonexistent"),
        (["frobnicate"], "frobnicate"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle):
    res = cli(*args)
    assert one_line_error(res), (res.returncode, res.stderr)
    assert needle in res.stderr


def test_readme_starts_with_the_two_commands_and_ci_runs_the_second():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```\n(.*?)\n```", text, flags=re.S)
    first, second = blocks[0].strip(), blocks[1].strip()
    assert "discwalker reproduce" in first and "python3.11 -m venv" in first
    assert "pytest" in second and "python3.11 -m venv" in second
    # .ci/run takes them from the README (the fenced blocks' non-empty lines,
    # first and second) and runs them: the same extraction here
    ci = (ROOT / ".ci" / "run").read_text()
    extract = "awk '/^```/{f=!f; next} f && NF' README.md | sed -n %dp"
    assert f"first=$({extract % 1})" in ci and f"second=$({extract % 2})" in ci
    assert 'bash -c "$second"' in ci and 'bash -c "$first"' in ci
    fenced, inside = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            inside = not inside
        elif inside and line.split():
            fenced.append(line)
    assert fenced[:2] == [first, second]
    assert text.index(first) < 1200  # at the top


def test_cli_startup_does_not_import_the_heavy_stack():
    code = (
        "import sys, discwalker.cli as c; c.build_parser(); "
        "print(sorted(m for m in ('sympy', 'matplotlib', 'dask', 'numba') "
        "if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env={**os.environ}
    ).stdout.strip()
    assert out == "[]", out


@pytest.mark.parametrize(
    "args,what",
    [
        (["robots", "show"], "not a text (TOML) robot file"),
        (["simulate", "--gait"], "not a text (JSON) gait file"),
        (["run"], "not a text (TOML) experiment file"),
    ],
)
def test_binary_or_unreadable_input_files_are_named(tmp_path, args, what):
    binary = tmp_path / "x.bin"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    res = cli(*args, binary)
    assert one_line_error(res) and f"{binary}: {what}" in res.stderr
    res = cli(*args, tmp_path)  # a directory cannot be read as a file: said so
    assert one_line_error(res)
    assert any(s in res.stderr for s in ("cannot read", "no such file", "is a directory"))
