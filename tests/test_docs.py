"""The documents' numbers are the code's.

README.md, docs/paper-errata.md and docs/gains.md are written by
``docs/make_docs.py`` from their templates (``docs/*.md.in``); the test runs
the generator into a temporary directory (on the session's reproduction, see
``conftest.reproduction``) and fails when a committed file differs: a stale
number.  The same values back the numbers in the ``compass_disc`` preset's
comment, and the error message quoted in docs/robot-format.md is the one the
loader gives.  (docs/tutorial.md has its own generator, docs/make_tutorial.py,
whose outputs include wall times.  docs/terrain.md is written by
docs/make_terrain.py from the runs it stores in docs/terrain.json, and
docs/pushes.md by docs/make_pushes.py from docs/pushes.json: the tests
re-render each page from its json and recompute some of its values.)
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.util
import re
from pathlib import Path

import pytest

from discwalker.description import load_params
from discwalker.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def generator(name: str):
    """The document generator ``docs/<name>.py`` as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def make_docs():
    return generator("make_docs")


@pytest.fixture(scope="module")
def generated(reproduction, tmp_path_factory):
    md = make_docs()
    root = tmp_path_factory.mktemp("docs")
    _, values = md.generate(root, reproduction=reproduction, log=lambda m: None)
    return md, root, values


@pytest.mark.slow
def test_committed_documents_are_what_the_generator_writes(generated):
    md, root, _ = generated
    stale = []
    for name in md.TEMPLATES:
        old, new = (ROOT / name).read_text(), (root / name).read_text()
        if old != new:
            diff = difflib.unified_diff(
                old.splitlines(True), new.splitlines(True), f"{name} (committed)", "regenerated"
            )
            stale.append("".join(diff))
    assert not stale, (
        "stale numbers: edit the docs/*.md.in template, then run `python docs/make_docs.py`\n"
        + "\n".join(stale)
    )


@pytest.mark.slow
def test_compass_disc_preset_comment_states_the_computed_numbers(generated, reproduction):
    _, _, v = generated
    text = (ROOT / "src/discwalker/description/presets/compass_disc.toml").read_text()
    comment = " ".join(ln.lstrip("# ") for ln in text.splitlines() if ln.startswith("#"))

    def number(pattern):
        m = re.search(pattern, comment)
        assert m, f"{pattern!r} not in the compass_disc.toml comment"
        return m.group(1)

    assert number(r"S'\^2 is about ([\d.]+) 1/s") == v["gains_rate"]
    assert number(r"shrinks by about (\d+)x per step") == v["gains_contraction"]
    assert int(number(r"converges within (\d+) steps")) == v["readme_converged_steps"]
    peak = max(reproduction[1]["runs"]["a_exact_model"]["peak_torque"])
    assert peak < int(number(r"peak torques under (\d+) N m")) < peak + 5
    assert number(r"rate near ([\d.]+) 1/s") == v["gains_big_rate"]
    assert number(r"speeds of ~([\d.]+) rad/s") == v["gains_big_demand"]
    assert "slips" in v["gains_big_status"] and "foot slips" in comment


def test_fill_refuses_unknown_and_unused_values():
    md = make_docs()
    assert md.fill_page("a {{readme_x}} b", {"readme_x": 1}, "README.md") == "a 1 b"
    with pytest.raises(KeyError, match=r"README.md: no value for \{\{readme_y\}\}"):
        md.fill_page("{{readme_y}}", {}, "README.md")
    with pytest.raises(KeyError, match=r"computed but not used: \['readme_z'\]"):
        md.fill_page("x", {"readme_z": 1}, "README.md")


def test_number_formats():
    md = make_docs()
    assert md.sci(2.2e-6) == "2.2e-6" and md.sci(-0.036253, 4) == "-0.03625"
    assert md.sci(449.99) == "450" and md.sci(0.0017983, 4) == "1.798e-3"
    assert md.signed(0.06430, 4) == "+0.0643" and md.order(3.2e-9) == "1e-8"
    assert md.spectrum([0.1105, 1e-9, 0.019 + 0.047j, 0.019 - 0.047j]) == (
        "0.110500, 0.019000 +- 0.047000 i, ~0"
    )
    assert md.matrix_lines([[0.0, -1.5], [2.25, -1e-9]], 2) == ["[    0 -1.50]", "[ 2.25  0.00]"]


def test_templates_keep_the_readme_set_up_commands():
    # the README's first two code blocks (the set-up commands) live in its template
    blocks = [
        re.findall(r"```\n(.*?)\n```", p.read_text(), flags=re.S)[:2]
        for p in (ROOT / "README.md", ROOT / "docs" / "README.md.in")
    ]
    assert blocks[0] == blocks[1]


def test_robot_format_quotes_the_loaders_message(tmp_path, monkeypatch):
    # docs/robot-format.md shows the error for examples/my_walker.toml with com = 0.9
    text = (ROOT / "examples" / "my_walker.toml").read_text()
    assert "com = 0.3" in text
    (tmp_path / "bad.toml").write_text(text.replace("com = 0.3", "com = 0.9"))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="leg.com") as info:
        load_params("bad.toml")
    line = f"discwalker: error: {info.value}"
    assert line in (ROOT / "docs" / "robot-format.md").read_text().splitlines()


def test_robot_format_example_is_a_valid_robot_file(tmp_path):
    text = (ROOT / "docs" / "robot-format.md").read_text()
    example = re.search(r"## Example\n\n```toml\n(.*?)```", text, flags=re.S).group(1)
    (tmp_path / "example.toml").write_text(example)
    p = load_params(tmp_path / "example.toml")
    assert p.name == "my_walker" and p.disc is not None


def test_conventions_state_the_convergence_tolerance_and_default_gains():
    from discwalker.analysis.metrics import CONVERGENCE_TOL
    from discwalker.control.controllers import PaperController

    text = (ROOT / "docs" / "conventions.md").read_text()
    assert CONVERGENCE_TOL == 1e-4 and "less than `1e-4`" in text
    defaults = {f.name: f.default for f in dataclasses.fields(PaperController)}
    assert f"`beta0 = {defaults['beta0']:g}`, `gamma = {defaults['gamma']:g}`" in text
    assert f"defaults {defaults['kp']:g} 1/s^2, {defaults['kv']:g} 1/s" in text


@pytest.mark.parametrize(
    "generated_file,template",
    [
        ("README.md", "docs/README.md.in"),
        ("docs/paper-errata.md", "docs/paper-errata.md.in"),
        ("docs/gains.md", "docs/gains.md.in"),
        ("docs/tutorial.md", "docs/tutorial.md.in"),
        ("docs/terrain.md", "docs/terrain.md.in"),
        ("docs/pushes.md", "docs/pushes.md.in"),
    ],
)
def test_generated_files_follow_their_templates(generated_file, template):
    # fast: every literal piece of the template, in order, in the generated file
    # (a template edited without rerunning its generator fails here)
    text = (ROOT / generated_file).read_text()
    pos = 0
    for piece in re.split(r"\{\{\w+\}\}", (ROOT / template).read_text()):
        i = text.find(piece, pos)
        assert i >= 0, f"{generated_file} is not generated from {template}: {piece[:200]!r}"
        pos = i + len(piece)


# ---- docs/mujoco.md, docs/sampled-control.md, docs/realism.md ---------------------
def make_engine_docs():
    return generator("make_engine_docs")


def test_engine_documents_are_what_their_stored_runs_give(tmp_path):
    # fast: the templates filled from docs/engines.json and docs/realism.json
    md = make_engine_docs()
    stale = []
    for p in md.generate(tmp_path, figures=False):
        name = p.relative_to(tmp_path).as_posix()
        old, new = (ROOT / name).read_text(), p.read_text()
        if old != new:
            diff = difflib.unified_diff(
                old.splitlines(True), new.splitlines(True), f"{name} (committed)", "regenerated"
            )
            stale.append("".join(diff))
    assert not stale, (
        "stale numbers: edit the template, then run `python docs/make_engine_docs.py`\n"
        + "\n".join(stale)
    )


@pytest.mark.slow
def test_stored_engine_runs_are_what_the_code_computes():
    # the walks behind docs/mujoco.md and docs/sampled-control.md (about a minute)
    import json

    md = make_engine_docs()
    stored = json.loads(md.RUNS.read_text())
    fresh = json.loads(json.dumps(md.run_all(log=lambda m: None), default=_json_default))
    assert md.values(fresh) == md.values(stored)


def _json_default(o):
    from discwalker.app.manifest import json_default

    return json_default(o)


# ---- docs/terrain.md ---------------------------------------------------------
def make_terrain():
    return generator("make_terrain")


def test_terrain_page_is_what_its_stored_runs_give():
    """docs/terrain.md = docs/terrain.md.in filled from docs/terrain.json (cheap:
    no run); a page edited by hand or a template changed without
    `python docs/make_terrain.py --render` fails here."""
    import json

    mt = make_terrain()
    res = json.loads(mt.RESULTS.read_text())
    assert mt.render(res) == mt.PAGE.read_text(), (
        "stale docs/terrain.md: run `python docs/make_terrain.py --render` (template edited) "
        "or `python docs/make_terrain.py` (code changed)"
    )
    assert tuple(res["settings"]["roughness"]) == mt.ROUGHNESS
    assert res["settings"]["mesh"] == mt.MESH and res["settings"]["trials"] == mt.TRIALS


def test_terrain_json_is_the_codes():
    """One stored value recomputed: the HZD Monte Carlo mean at the smallest
    roughness (its walks fall within a few steps, so this is cheap), and the
    step down of 1% of the leg on real ground."""
    import json

    from discwalker.analysis.mfpt import monte_carlo
    from discwalker.app.experiment import Experiment
    from discwalker.app.mfpt import _setup

    mt = make_terrain()
    res = json.loads(mt.RESULTS.read_text())
    d = res["mfpt"]["hzd"][0]
    # the page's runs have ideal actuators (docs/make_terrain.py)
    _, _, loop, chart, x0 = _setup(Experiment.from_values({"controller": "hzd", "motors": "ideal"}))
    s = res["settings"]
    mc, _ = monte_carlo(loop, chart, x0, d["terrain_std"], s["trials"], s["cap"], 0)
    assert mc.to_dict() == d["monte_carlo"]
    assert res["step_down"]["ok"] and res["step_down"]["steps"] == 32


# ---- docs/pushes.md ----------------------------------------------------------
def make_pushes():
    return generator("make_pushes")


def test_pushes_page_is_what_its_stored_runs_give():
    """docs/pushes.md = docs/pushes.md.in filled from docs/pushes.json (cheap:
    no run), with the generator's settings, and every figure there."""
    import json

    mp = make_pushes()
    res = json.loads(mp.RESULTS.read_text())
    assert mp.render(res) == mp.PAGE.read_text(), (
        "stale docs/pushes.md: run `python docs/make_pushes.py --render` (template edited) "
        "or `python docs/make_pushes.py` (code changed)"
    )
    s = res["settings"]
    assert (s["impulses"], s["phases"], s["max_impulse"], s["steps"]) == (
        mp.IMPULSES,
        mp.PHASES,
        mp.MAX_IMPULSE,
        mp.STEPS,
    )
    assert (s["tilt_steps"], s["tilt_resolution"]) == (mp.TILT_STEPS, mp.TILT_RESOLUTION)
    assert set(res["maps"]) == set(res["tilts"]) == set(mp.CONTROLLERS)
    for name, d in res["maps"].items():
        assert len(d["rows"]) == s["impulses"] * s["phases"]
        assert all(r["status"] == "converged" for r in d["rows"] if r["impulse"] == 0.0), name
        assert (ROOT / "docs" / "images" / f"pushes_{name}.png").stat().st_size > 0


def test_pushes_json_is_the_codes():
    """Recomputed: HZD's map row of the smallest forward push (every phase) and
    HZD's single-tilt limit up (its walks fail or settle within few steps).
    Outcomes exactly; the end times to 1e-3 and the tilt to two bisection
    steps, since another BLAS build moves the designed gait by ~1e-5
    (tests/test_reproduce_golden.py) and every walk with it."""
    import json

    from discwalker.analysis.terrain import tilt_limit
    from discwalker.app.pushes import run_row

    mp = make_pushes()
    res = json.loads(mp.RESULTS.read_text())
    d = res["maps"]["hzd"]
    iy = next(i for i, p in enumerate(d["impulses"]) if p > 0)
    stored = [r for r in d["rows"] if r["iy"] == iy]
    # the page's runs have ideal actuators (docs/make_pushes.py)
    hzd = {"controller": "hzd", "motors": "ideal"}
    fresh = run_row(hzd, iy, d["impulses"][iy], d["phases"], d["steps"])
    keys = ("ix", "iy", "phase", "impulse", "status", "code", "reason", "steps", "converged_at")
    assert [[r[k] for k in keys] for r in fresh] == [[r[k] for k in keys] for r in stored]
    assert [r["t_end"] for r in fresh] == pytest.approx([r["t_end"] for r in stored], rel=1e-3)
    from discwalker.app.scenario import build_scenario

    sc = build_scenario(mp.experiment("hzd"), start="orbit")
    loop = sc.loop
    s = res["settings"]
    lim = tilt_limit(
        loop,
        sc.x0,
        "up",
        steps=s["tilt_steps"],
        s_max=s["tilt_max"],
        resolution=s["tilt_resolution"],
    ).to_dict()
    want = res["tilts"]["hzd"]["up"]
    tol = 2 * s["tilt_resolution"]
    assert lim["angle"] == pytest.approx(want["angle"], abs=tol)
    assert lim["failing"] == pytest.approx(want["failing"], abs=tol)
    assert lim["reason"] == want["reason"]


def test_the_readme_gives_no_time_of_a_failed_test_command():
    """docs/first_use.json's test command measured as failing (exit 1) is
    refused, never printed in the README as the suite's time."""
    import json

    d = json.loads((ROOT / "docs" / "first_use.json").read_text())
    wall = f"{d['tests']['wall_s'] / 60:.1f} min wall"  # the committed measurement
    assert wall in make_docs().first_use_text(d)
    d["tests"]["exit_code"] = 1
    with pytest.raises(SystemExit, match="the timed test command failed"):
        make_docs().first_use_text(d)
