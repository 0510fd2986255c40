"""Faults never falsify or lose a result (issue 27): interrupts, full disks,
concurrent runs.

Two kinds of checks:

* in this process, deterministic: a Ctrl-C *inside the k-th walk* of each
  study (the compiled loop's interrupt flag set in that walk, as SIGINT sets
  it) makes the study raise :class:`~discwalker.interrupts.Interrupted`; no
  study returns a number computed from an interrupted walk, or counts it as
  a fall.  The argument checks of the public API and the refused option
  combinations are here too.
* through the real command line, started in its own session and signalled
  as a terminal does (``os.killpg``: the command, its figure workers and its
  Dask workers): SIGINT once and twice, SIGTERM and SIGKILL at several
  moments; a full disk (an ``OSError(ENOSPC)`` injected by
  ``tests/faults_site/sitecustomize.py``, and a real 256 KiB tmpfs where this
  user may mount one); a second run on the same ``--out``.  Each checks the
  exit code, what the message says, that no result was printed, and that
  every file left is complete and valid (:func:`check_files`) or absent.

The long commands run long workloads (minutes if not stopped) so that the
signal lands inside the computation; each test says where it landed when
it fails.
"""

from __future__ import annotations

import csv
import dataclasses
import errno
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import discwalker as dw
from conftest import discwalker_cli, message_lines
from discwalker import files as dwfiles
from discwalker import interrupts
from discwalker.interrupts import Interrupted

SITE = Path(__file__).parent / "faults_site"


# ------------------------------------------------------------------ helpers
def _as_from_a_terminal():
    """SIGINT and SIGTERM at their defaults, unblocked, whatever the test
    runner's own (a process started from a terminal has them so)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def start(*args, cwd=None, env=None):
    """The CLI in its own session (its process group is what a terminal signals)."""
    return subprocess.Popen(
        [sys.executable, "-m", "discwalker.cli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        env={**os.environ, **(env or {})},
        start_new_session=True,
        preexec_fn=_as_from_a_terminal,
    )


def run(*args, cwd=None, env=None, timeout=600):
    """Run the CLI to its end: ``(returncode, stdout, stderr)``."""
    proc = start(*args, cwd=cwd, env=env)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def here(*args, cwd=None):
    """The CLI in this process (:func:`conftest.discwalker_cli`), for the runs
    that no signal or fault injection reaches: ``(returncode, stdout, stderr)``."""
    res = discwalker_cli(*args, cwd=cwd)
    return res.returncode, res.stdout, res.stderr


def press(proc, sig=signal.SIGINT) -> None:
    """Send ``sig`` to the command's process group, as a terminal does."""
    try:
        os.killpg(proc.pid, sig)
    except ProcessLookupError:
        pass


def wait_for(cond, proc, timeout: float = 240.0) -> bool:
    """Poll ``cond()`` until true (``False`` if the process ended first or the time ran out)."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        if cond():
            return True
        if proc.poll() is not None:
            return bool(cond())
        time.sleep(0.02)
    return False


def cpu_seconds(proc) -> float:
    """CPU seconds (user + system, all its threads) the command has used so
    far, from ``/proc/PID/stat``; 0 once it has ended."""
    try:
        stat = Path(f"/proc/{proc.pid}/stat").read_text()
    except OSError:
        return 0.0
    fields = stat.rsplit(")", 1)[1].split()  # after the command's name, which may hold spaces
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def wait_for_cpu(proc, seconds: float, timeout: float = 240.0) -> bool:
    """Wait until the command has used ``seconds`` of CPU (``False`` if it
    ended first or the time ran out).  A command's start (imports, the gait
    and the compiled loop from the cache) takes 1 to 1.5 s of CPU whatever
    the machine's load, where a fixed sleep gives it less CPU the busier the
    machine is."""
    return wait_for(lambda: cpu_seconds(proc) >= seconds, proc, timeout)


def finish(proc, timeout: float = 120.0):
    """``(stdout, stderr)`` of a signalled command, which must end by itself."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        press(proc, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"the command did not stop within {timeout} s of the signal:\n{err}")


def _valid(p: Path) -> None:
    """Raise unless ``p`` is a complete file of its kind."""
    s = p.suffix
    if s == ".json":
        json.loads(p.read_text())
    elif s == ".csv":
        rows = list(csv.reader(p.open(newline="")))
        assert rows and all(len(r) == len(rows[0]) for r in rows), "ragged csv"
    elif s == ".npz":
        with np.load(p, allow_pickle=False) as z:
            for k in z.files:
                z[k]
    elif s in (".png", ".gif"):
        from PIL import Image

        with Image.open(p) as im:
            im.verify()
        with Image.open(p) as im:
            im.load()
    elif s == ".svg":
        ET.parse(p)
    elif s == ".html":
        assert p.read_text().rstrip().endswith("</html>"), "html cut short"
    elif s == ".mp4":
        import imageio_ffmpeg

        r = subprocess.run(
            [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(p), "-f", "null", "-"],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    elif s == ".sqlite":
        db = sqlite3.connect(f"file:{p}?mode=ro", uri=True)
        try:
            assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        finally:
            db.close()
    elif s == ".nc":
        import xarray as xr

        xr.open_dataset(p, engine="scipy").load().close()
    else:
        p.read_text()


def check_files(root, killed: bool = False) -> list[Path]:
    """Every file under ``root`` is complete and valid; after a handled stop
    no temporary and no lock file is left (after SIGKILL they may be: hidden
    names, removed by the next run); a manifest's files all exist.  Returns
    the result files."""
    root = Path(root)
    bad, found = [], []
    for p in sorted(root.rglob("*")) if root.exists() else []:
        if p.is_dir() or "sweep.sqlite-" in p.name:  # SQLite's own journal files
            continue
        if dwfiles.is_bookkeeping(p):
            if not killed:
                bad.append(f"left behind: {p.name}")
            continue
        try:
            _valid(p)
        except Exception as exc:  # noqa: BLE001 - reported below
            bad.append(f"{p}: {type(exc).__name__}: {exc}")
        found.append(p)
    for man in root.rglob("*manifest.json") if root.exists() else []:
        m = json.loads(man.read_text())
        for f in m["files"]:
            q = Path(m["cwd"]) / f
            if not q.exists():
                bad.append(f"{man} lists {f}, which is missing")
    assert not bad, "\n".join(bad)
    return found


@pytest.fixture(scope="module")
def warm():
    """Compile and cache the kernels the commands load (a first use takes
    minutes: no signal should land in a compilation)."""
    code, _, err = here("simulate", "--steps", "3", "--json")
    assert code == 0, err
    return True


# ---------------------------------------- in this process: a Ctrl-C in the k-th walk
class CtrlCInWalk:
    """Stands for :func:`discwalker.interrupts.catching` in the compiled
    loops: the flag of the ``k``-th walk is set, as a SIGINT during that walk
    sets it (the loop stops after its first chunk of solver steps)."""

    def __init__(self, k: int):
        self.k = k
        self.walks = 0

    def __call__(self):
        self.walks += 1
        flag = interrupts.catching()
        if self.walks == self.k:
            flag.signum = signal.SIGINT
        return flag


@pytest.fixture
def ctrl_c_in_walk(monkeypatch):
    """``ctrl_c_in_walk(k)``: the next ``k``-th walk (either engine) is interrupted."""

    def arm(k: int) -> CtrlCInWalk:
        fake = CtrlCInWalk(k)
        monkeypatch.setattr("discwalker.sim.hybrid.catching", fake)
        monkeypatch.setattr("discwalker.closedloop.mujoco_engine.catching", fake)
        return fake

    return arm


@pytest.fixture(scope="module")
def paper():
    """The paper's experiment and its scenario from the orbit."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario

    exp = Experiment.from_values({})
    return exp, build_scenario(exp.replace(from_orbit=True, from_rest=None))


def test_an_interrupted_walk_raises_with_the_walk_so_far(paper, ctrl_c_in_walk):
    loop, x0 = paper[1].loop, paper[1].x0
    ctrl_c_in_walk(1)
    with pytest.raises(Interrupted) as info:
        loop.simulate(x0, steps=5000, record=False)  # more than one chunk of solver steps
    tr = info.value.partial
    assert isinstance(tr, dw.Trajectory) and not tr.status.ok
    assert tr.status.reason == "interrupted" and 0 < tr.n_steps < 5000
    assert info.value.exit_code == 130
    # a Ctrl-C in the last chunk: the walk is whole, and still not returned as a result
    ctrl_c_in_walk(1)
    with pytest.raises(Interrupted) as info:
        loop.simulate(x0, steps=3)
    assert info.value.partial.status.ok and info.value.partial.n_steps == 3


def test_a_pushed_walk_interrupted_in_a_later_segment_keeps_every_segment(paper, ctrl_c_in_walk):
    from discwalker.analysis.scenarios import run_with_push

    loop, x0 = paper[1].loop, paper[1].x0
    whole = run_with_push(loop, x0, 6, 0.5)
    ctrl_c_in_walk(3)  # the segment after the push
    with pytest.raises(Interrupted) as info:
        run_with_push(loop, x0, 6, 0.5)
    part = info.value.partial
    assert part.n_steps >= 2 and part.steps[0].t_impact == whole.steps[0].t_impact
    assert np.array_equal(part.steps[1].x_minus, whole.steps[1].x_minus)


def _studies():
    """Each study that runs walks: ``{name: (call(exp), walks k to interrupt)}``,
    at its smallest settings."""
    from discwalker.analysis.gains import robustness_map
    from discwalker.analysis.poincare import poincare_report
    from discwalker.app import realism
    from discwalker.app.claims import claims_table
    from discwalker.app.engines import engine_comparison
    from discwalker.app.mfpt import Passive, mfpt_study
    from discwalker.app.pushes import push_map
    from discwalker.app.runs import run_walk
    from discwalker.app.terrain import terrain_limits, tilt_limits

    def ctrl(e):
        m = e.model()
        return e.controller(m, e.gait(m))

    def robustness(e):
        from discwalker.app.gains import scenario_walk
        from discwalker.app.scenario import build_scenario

        sc = build_scenario(e)
        walk = scenario_walk(sc)
        return robustness_map(
            sc.controller, walk, np.array([0.35]), np.array([0.1]), draws=3, steps=4
        )

    return {
        "simulate": (lambda e: run_walk(e.replace(steps=4)), (1,)),
        "terrain-limits": (
            lambda e: terrain_limits(e, steps=4, resolution=0.004, h_max=0.02),
            (1, 3),
        ),
        "terrain-limits --tilt": (
            lambda e: tilt_limits(e, steps=4, resolution=0.01, s_max=0.05),
            (1, 3),
        ),
        # six interruptible runs: the sample walks, then the chain's compiled
        # batches of one-step walks (closedloop/batch.one_steps), the last one 6th
        "mfpt": (lambda e: mfpt_study(e, 0.004, mesh=3, samples=3, trials=4, cap=6), (1, 3, 6)),
        "mfpt passive": (
            lambda e: mfpt_study(Passive(), 0.002, mesh=3, samples=3, trials=4, cap=6),
            (1, 5),
        ),
        "pushes": (lambda e: push_map(e, 3, 1, 0.5, steps=5), (1, 3)),
        "gains --robustness": (robustness, (1, 3)),
        "poincare": (lambda e: poincare_report(e.model(), ctrl(e)), (1, 3)),
        "poincare hzd": (
            lambda e: poincare_report(e.model(), ctrl(e.replace(controller="hzd"))),
            (1, 3),
        ),
        "compare": (lambda e: claims_table(e, steps=4, scenarios=("rest",)), (1, 3)),
        "realism": (lambda e: realism._walks({"from_orbit": True}, 4), (1,)),
        "engines": (lambda e: engine_comparison({"from_orbit": True}, steps=3), (1, 2)),
    }


def _study_cases():
    return [(name, k) for name, (_, ks) in _studies().items() for k in ks]


@pytest.mark.parametrize("name, k", _study_cases())
def test_no_study_counts_an_interrupted_walk_as_a_fall(name, k, paper, ctrl_c_in_walk):
    """A Ctrl-C in the k-th walk of each study stops it (Interrupted): before
    issue 27 it returned a limit, an MFPT, a map ... computed with that walk
    counted as a failure."""
    if name == "engines":
        pytest.importorskip("mujoco")
    call = _studies()[name][0]
    exp = paper[0]
    fake = ctrl_c_in_walk(k)
    with pytest.raises(Interrupted):
        call(exp)
    assert fake.walks == k  # it stopped at the interrupted walk, and ran none after it


def test_an_interrupted_reproduction_leaves_only_complete_files(tmp_path, ctrl_c_in_walk):
    from discwalker.app.reproduce import reproduce

    ctrl_c_in_walk(2)
    with pytest.raises(Interrupted):
        reproduce(tmp_path / "r", animate=False, log=lambda *a: None, steps=3, scenarios=("rest",))
    check_files(tmp_path)


# ---------------------------------------------------- in this process: bad arguments
def _api_calls():
    from discwalker.analysis.metrics import walk_metrics

    r = dw.load_robot("compass_disc")
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario

    exp = Experiment.from_values({})
    sc = build_scenario(exp, model=r)
    g, c, loop, x0 = sc.gait, sc.controller, sc.loop, sc.x0
    return [
        (lambda: dw.design_gait(None), "design_gait: robot"),
        (lambda: dw.design_gait("compass_disc"), "design_gait: robot"),
        (lambda: dw.design_gait(r, step_angle=0.2, bogus=1), "bogus"),
        (lambda: dw.PaperController(r, None), "PaperController: gait"),
        (lambda: dw.PaperController(None, g), "PaperController: model"),
        (lambda: dw.PaperController(r, g, beta0="4.5"), "PaperController: beta0"),
        (lambda: dw.PaperController(r, g, kp=1j), "kp"),
        (lambda: dw.PaperController(r, g, regulation_gain=2.5), "regulation_gain"),
        (lambda: dw.PaperController(r, g, disc_speed_target=1e6), "disc_speed_target"),
        (lambda: dw.HZDController(r, g, kp_disc=-1.0), "HZDController: kp_disc"),
        (lambda: dw.ClosedLoop(None), "ClosedLoop: plant"),
        (lambda: dw.ClosedLoop(r, c), "ClosedLoop: blocks"),
        (lambda: dw.ClosedLoop(r, c.blocks(), saturate="yes"), "ClosedLoop: saturate"),
        (lambda: dw.apply_plant_error(r, 10), "apply_plant_error: spec"),
        (lambda: dw.apply_plant_error(None, "masses=+10%"), "apply_plant_error: robot"),
        (lambda: walk_metrics(None, r), "walk_metrics: tr"),
        (lambda: dw.walk_metrics(loop.simulate(x0, steps=1), None), "walk_metrics: robot"),
        (lambda: dw.poincare_report(None), "poincare_report: plant"),
        (lambda: dw.poincare_report(r, "paper"), "poincare_report: controller"),
        (lambda: dw.closed_form_jacobian(r, None), "closed_form_jacobian: ctrl"),
        (lambda: dw.controlled_cycle(r, None), "controlled_cycle: controller"),
        (lambda: dw.find_passive_cycle(None), "find_passive_cycle: robot"),
        (lambda: dw.impact_map(r, [0, 0, 0], "abc"), "impact_map: dq"),
        (lambda: dw.nominal_velocity(r, None, 0.1), "nominal_velocity: gait"),
        (lambda: dw.load_robot(3), "load_robot"),
        (lambda: dw.load_params(None), "robot = None"),
        (lambda: dw.Robot("compass_disc"), "Robot: params"),
        (lambda: loop.simulate(x0, steps=2.5), "steps = 2.5"),
        (lambda: loop.simulate(x0, steps=0), "steps = 0"),
        (lambda: loop.simulate(x0, t_end=-1), "t_end = -1"),
        (lambda: loop.simulate(x0 + 0j, steps=1), "complex"),
        (lambda: loop.simulate(x0[:2], steps=1), "shape"),
        (lambda: loop.simulate(x0, steps=1, rtol=0.0), "rtol"),
        (lambda: dw.Checks(friction="no"), "Checks: friction"),
        (lambda: dw.Checks(max_step_time=-1.0), "Checks: max_step_time"),
        (lambda: dw.DesignSettings(0.2, deg_h=2.5).check(), "DesignSettings: deg_h"),
        (lambda: dw.DesignSettings("12").check(), "DesignSettings: step_angle"),
        (lambda: dw.Gait.load(None), "Gait.load: path"),
        (lambda: dataclasses.replace(r.params, leg=None), "RobotParams: leg"),
    ]


def test_the_public_api_names_the_bad_argument():
    for call, needle in _api_calls():
        with pytest.raises(dw.InputError) as info:
            call()
        assert needle in str(info.value), (needle, str(info.value))


# ---------------------------------------------- in this process: refused combinations
@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate", "--steps", "2", "--push", "9999"], "'push'"),
        (["simulate", "--steps", "1", "--push", "0.5"], "'push'"),
        (["simulate", "--steps", "2", "--push", "1", "--engine", "mujoco"], "'push'"),
        (["simulate", "--disc-target", "1e6"], "disc_target"),
        (["terrain-limits", "--max-tilt", "0.3"], "--max-tilt"),
        (["terrain-limits", "--tilt", "--max-height", "0.05"], "--max-height"),
        (["gains", "--draws", "3", "--out", "{tmp}/g"], "--draws"),
        (["robots", "show", "compass_disc", "--pinned"], "--pinned"),
        (["robots", "--pinned"], "--pinned"),
        (["basin", "--components", "h_r,b", "--out", "{tmp}/b"], "--components"),
        (["mfpt", "--terrain-std", "1e6"], "--terrain-std"),
        (["simulate", "--terrain", "std=1e6,seed=1"], "std"),
        (["simulate", "--terrain", "file={tmp}/huge.txt"], "huge.txt"),
        (["robots", "show", "{tmp}/nul.toml"], "U+0000"),
        (["robots", "show", "{tmp}/newline.toml"], "U+000A"),
        (["robots", "show", "{tmp}/rlo.toml"], "U+202E"),
    ],
)
def test_combinations_that_would_do_nothing_are_refused(argv, needle, tmp_path, capsys):
    from discwalker.cli import main

    if "mujoco" in argv:
        pytest.importorskip("mujoco")
    (tmp_path / "huge.txt").write_text("0.0\n1e300\n0.0\n" + "0.0\n" * 60)
    preset = Path(dw.__file__).parent / "description" / "presets" / "compass_disc.toml"
    text = preset.read_text()
    bad_names = {"nul": "\\u0000", "newline": "two\\nlines", "rlo": "evil\\u202Egnp.exe"}
    for name, bad in bad_names.items():
        lines = [f'name = "{bad}"' if ln.startswith("name =") else ln for ln in text.splitlines()]
        (tmp_path / f"{name}.toml").write_text("\n".join(lines) + "\n")
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("discwalker: error")]
    assert code == 2 and len(lines) == 1 and needle in lines[0], err
    assert not (tmp_path / "g").exists() and not (tmp_path / "b").exists()


def test_mfpt_labels_the_terrain_as_a_normal_law_of_its_std():
    from discwalker.cli import mfpt

    source = Path(mfpt.__file__).read_text()
    assert "mm)^2)" in source and "mm^2)" not in source


def test_a_terrain_file_path_keeps_its_spaces(tmp_path):
    from discwalker.app.experiment import parse_terrain

    d = tmp_path / "my terrain"
    d.mkdir()
    (d / "ground 1.txt").write_text("0.001\n-0.002\n0.0\n")
    t = parse_terrain(f"file={d}/ground 1.txt", 3)
    assert t.heights.tolist() == [0.001, -0.002, 0.0]
    (tmp_path / "myterrain").mkdir()  # the path with the spaces stripped: must not be read
    (tmp_path / "myterrain" / "ground1.txt").write_text("0.05\n0.05\n0.05\n")
    assert parse_terrain(f"file={d}/ground 1.txt", 3).heights[0] == 0.001


# ------------------------------------------------------- the command line, signalled
def _walk_dir_ok(out: Path, steps_asked: int) -> int:
    """The interrupted walk kept in ``out``: complete files, marked interrupted;
    returns its steps."""
    check_files(out)
    man = json.loads((out / "manifest.json").read_text())
    summ = json.loads((out / "summary.json").read_text())
    assert man["status"]["reason"] == summ["status"]["reason"] == "interrupted"
    n = len(json.loads((out / "steps.json").read_text()))
    assert 0 < n < steps_asked
    return n


@pytest.mark.parametrize(
    "signals",
    [(signal.SIGINT,), (signal.SIGINT, signal.SIGINT), (signal.SIGTERM,)],
    ids=["ctrl-c", "ctrl-c-twice", "sigterm"],
)
def test_simulate_interrupted_keeps_the_walk_so_far(signals, tmp_path, warm):
    """One Ctrl-C, two (the second while the walk is being written), or
    SIGTERM: the command stops, prints no result, writes the walk so far to
    --out marked 'interrupted', says so, and exits 128 + the first signal."""
    # until the signal lands in the walk; a short walk is written in seconds
    # (writing takes about 1 s per 300 steps, and the walk runs ~800 steps/s)
    for delay in (0.5, 3.0, 25.0):
        out = tmp_path / f"walk{delay:g}"
        proc = start("simulate", "--steps", "200000", "--out", out)
        assert wait_for(lambda out=out: (out / dwfiles.LOCK_NAME).exists(), proc)
        time.sleep(delay)  # loading the kernels and the gait, then walking
        press(proc, signals[0])
        for s in signals[1:]:
            time.sleep(0.3)  # the first one's walk is being written
            press(proc, s)
        stdout, err = finish(proc)
        assert proc.returncode == 128 + signals[0], err
        assert stdout == "" and "Traceback" not in err, err
        if "nothing was written" in err:  # it landed before the walk: the directory is gone
            assert not out.exists()
            continue
        lines = message_lines(err)
        assert lines[-1].startswith(f"discwalker: interrupted ({interrupts.NAMES[signals[0]]})")
        assert f"kept in {out}" in lines[-1] and "no result was printed" in lines[-1]
        assert len(lines) <= len(signals), err  # the second: one line, noted, not obeyed
        if len(signals) > 1 and len(lines) == 2:
            assert "still writing the walk computed so far" in lines[0] or (
                "already stopping after the first Ctrl-C" in lines[0]
            ), err
        n = _walk_dir_ok(out, 200000)
        assert f"({n} steps complete)" in lines[-1]
        return
    pytest.fail("the signal never landed in the walk")


def test_simulate_without_out_interrupted_prints_nothing(warm):
    for delay in (1.0, 4.0, 25.0):  # after ~2 s of start-up, until it lands in the walk
        proc = start("simulate", "--steps", "200000", "--json")
        time.sleep(delay + 2.0)
        press(proc)
        stdout, err = finish(proc)
        assert proc.returncode == 130 and stdout == "" and "Traceback" not in err, err
        last = message_lines(err)[-1]
        assert "no result was printed and nothing was written" in last
        if "the walk was stopped at" in last:
            assert "--out DIR keeps the walk" in last
            return
    pytest.fail("the signal never landed in the walk")


@pytest.mark.parametrize("moment", [0.0, 0.8])
def test_simulate_killed_while_writing_leaves_only_complete_files(moment, tmp_path, warm):
    """SIGKILL (nothing can be handled) while the results are written: each
    file left is whole (or a hidden temporary); a manifest lists only files
    that are there; the next run on the directory (--force) removes the
    temporaries and the previous run's animation."""
    out = tmp_path / "w"
    proc = start("simulate", "--steps", "60", "--out", out, "--animate")

    def writing():
        return out.exists() and any(
            not dwfiles.is_bookkeeping(p) or dwfiles.TEMPORARY.match(p.name) for p in out.iterdir()
        )

    assert wait_for(writing, proc)
    time.sleep(moment)
    press(proc, signal.SIGKILL)
    proc.communicate(timeout=60)
    check_files(out, killed=True)
    code, _, err = run("simulate", "--steps", "3", "--out", out, "--force", "--no-figures")
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert not any(dwfiles.is_bookkeeping(n) for n in names), names
    assert not names & {"animation.mp4", "animation.gif", "animation.html", "states.png"}
    man = json.loads((out / "manifest.json").read_text())
    assert {Path(f).name for f in man["files"]} | {"manifest.json"} == names
    check_files(out)


def test_force_removes_what_the_new_run_does_not_write(tmp_path, warm):
    out = tmp_path / "w"
    code, _, err = here("simulate", "--steps", "3", "--out", out, "--animate")
    assert code == 0 and (out / "animation.mp4").exists(), err
    code, _, err = here("simulate", "--steps", "3", "--out", out, "--force", "--no-figures")
    assert code == 0, err
    assert not list(out.glob("animation.*")) and not list(out.glob("*.png"))
    check_files(out)


@pytest.mark.parametrize(
    "argv, sig",
    [
        (["terrain-limits", "--steps", "3000", "--json"], signal.SIGINT),
        (["mfpt", "--terrain-std", "0.004", "--trials", "4000", "--cap", "3000"], signal.SIGINT),
        (["pushes", "--steps", "2000", "--out", "P"], signal.SIGINT),
        (["gains", "--points", "3000", "--out", "G"], signal.SIGTERM),
        (["compare", "--steps", "20000", "--paper-gait-only", "--out", "C"], signal.SIGTERM),
    ],
    ids=["terrain-limits", "mfpt", "pushes", "gains", "compare"],
)
def test_long_studies_stop_on_a_signal_and_print_no_result(argv, sig, tmp_path, warm):
    """Ctrl-C or SIGTERM while a study walks: it stops within seconds (mfpt
    and pushes ignored Ctrl-C before), exits 128 + signal, prints no result
    (no limit, MFPT or map from a partial study), says what it wrote, and
    leaves only complete files.  The signal goes once the study has used 3 s
    of CPU: twice its start's (imports, gait, compiled loop: 1 to 1.5 s), so
    it lands in the walks."""
    proc = start(*argv, cwd=tmp_path)
    assert wait_for_cpu(proc, 3.0), "the study ended before the signal: make it longer"
    assert proc.poll() is None, "the study ended before the signal: make it longer"
    t_signal = time.time()
    press(proc, sig)
    stdout, err = finish(proc, timeout=90)
    assert proc.returncode == 128 + sig, err
    assert stdout == "" and "Traceback" not in err, err
    lines = message_lines(err)
    assert lines[-1].startswith(f"discwalker: interrupted ({interrupts.NAMES[sig]})"), err
    assert "no result was printed" in lines[-1]
    assert time.time() - t_signal < 60
    check_files(tmp_path)


def test_mfpt_on_dask_workers_stops_on_ctrl_c(tmp_path, warm):
    """The chain's transitions on 2 workers (compiled batches on threads since
    issue 26; Dask only for sampled control, which the command does not take)
    on the 10^4-cell mesh: Ctrl-C stops the batch after its chunks under way,
    the command exits 130 and prints nothing."""
    argv = ["mfpt", "--terrain-std", "0.004", "--trials", "2", "--cap", "20", "--mesh", "23"]
    proc = start(*argv, "--samples", "20", "--workers", "2", cwd=tmp_path)
    time.sleep(12.0)
    assert proc.poll() is None
    press(proc)
    stdout, err = finish(proc, timeout=90)
    assert proc.returncode == 130, err
    assert stdout == "", stdout
    assert "Traceback" not in err, err
    assert len(message_lines(err)) <= 2, err


BASIN = ["basin", "--grid", "20x16", "--steps", "12", "--ideal-ground", "--rtol", "1e-8"]
BASIN += ["--chunk", "2", "--quiet"]


def _rows(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        c = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return c.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            c.close()
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("moment", [0.3, 1.5])
def test_basin_ctrl_c_while_its_cluster_starts_is_not_lost(moment, tmp_path, warm):
    """The Ctrl-C comes just after the store is made, while the 2-worker
    cluster starts (it used to ignore SIGINT for that second): the command
    stops once the cluster is up and closed again, exit 130, one line saying
    what the store keeps."""
    out = tmp_path / "b"
    proc = start(*BASIN, "--workers", "2", "--out", out)
    assert wait_for(lambda: (out / "sweep.sqlite").exists(), proc)
    time.sleep(moment)
    press(proc)
    stdout, err = finish(proc, timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    lines = message_lines(err)
    assert len(lines) <= 2 and "sweep.sqlite keeps" in lines[-1] and "--resume" in lines[-1], err
    check_files(out)


def test_basin_second_run_refused_then_sigterm_keeps_a_resumable_store(tmp_path, warm):
    """A second basin on the same --out is refused with one line naming the
    holder; SIGTERM (a batch scheduler's) stops the first like Ctrl-C: exit
    143, the store intact, and --resume completes it."""
    out = tmp_path / "b"
    proc = start(*BASIN, "--workers", "1", "--out", out)
    db = out / "sweep.sqlite"
    assert wait_for(lambda: _rows(db) >= 6, proc), proc.communicate()[1]
    code, _, err = run(*BASIN, "--workers", "1", "--out", out)
    line = message_lines(err)
    assert code == 2 and len(line) == 1, err
    assert f"pid {proc.pid}" in line[0] and "discwalker basin" in line[0], err
    press(proc, signal.SIGTERM)
    stdout, err = finish(proc, timeout=120)
    assert proc.returncode == 143, err
    assert stdout == "" and "Traceback" not in err, err
    n = _rows(db)
    assert f"keeps {n} of 320 runs" in message_lines(err)[-1], err
    check_files(out)
    code, _, err = run(*BASIN, "--workers", "1", "--out", out, "--resume", "--json")
    assert code == 0, err
    assert _rows(db) == 320


def test_a_second_simulate_on_the_same_out_is_refused(tmp_path, warm):
    out = tmp_path / "w"
    first = start("simulate", "--steps", "200000", "--out", out, "--no-figures")
    assert wait_for(lambda: (out / dwfiles.LOCK_NAME).exists(), first)
    code, stdout, err = here("simulate", "--steps", "2", "--out", out, "--force")
    lines = message_lines(err)
    assert code == 2 and stdout == "" and len(lines) == 1, err
    assert "in use by another discwalker run" in lines[0] and f"pid {first.pid}" in lines[0]
    assert "discwalker simulate --steps 200000" in lines[0] and "started 20" in lines[0]
    press(first)
    finish(first)
    assert first.returncode == 130
    check_files(out)


def test_montecarlo_quiet_ends_without_a_dask_traceback(tmp_path, warm):
    code, out, err = run(
        "montecarlo", "--samples", "4", "--steps", "6", "--workers", "2", "--quiet",
        "--out", tmp_path / "m",
    )  # fmt: skip
    assert code == 0, err
    assert "Traceback" not in err and "CommClosedError" not in err, err


# ------------------------------------------------------------------ full disks
def _full_disk(pattern: str, limit: int = 64) -> dict:
    return {
        "PYTHONPATH": os.pathsep.join([str(SITE), os.environ.get("PYTHONPATH", "")]),
        "DISCWALKER_TEST_ENOSPC": f"{pattern}:{limit}",
    }


def test_a_full_disk_names_the_file_and_leaves_no_part_of_it(tmp_path, warm):
    out = tmp_path / "w"
    code, stdout, err = run(
        "simulate", "--steps", "3", "--out", out, "--no-figures", env=_full_disk("*steps*.json")
    )
    lines = message_lines(err)
    assert code == 2 and len(lines) == 1, err
    assert f"cannot write {out}/steps.json: No space left on device [ENOSPC]" in lines[0]
    assert f"complete files written before it: {out}/trajectory.npz" in lines[0]
    assert not (out / "steps.json").exists() and not (out / "manifest.json").exists()
    check_files(out)


def test_a_full_disk_keeps_the_previous_gait_file(tmp_path, warm):
    code, _, err = here("design", "--out", "g.json", cwd=tmp_path)
    assert code == 0, err
    before = (tmp_path / "g.json").read_bytes()
    code, _, err = here("design", "--out", "g.json", cwd=tmp_path)
    assert code == 2 and "--force" in err  # design no longer overwrites without it
    code, _, err = run(
        "design", "--out", "g.json", "--force", cwd=tmp_path, env=_full_disk("*g*.json")
    )
    assert code == 2 and "cannot write g.json: No space left on device" in err, err
    assert (tmp_path / "g.json").read_bytes() == before
    check_files(tmp_path)


def test_a_real_full_file_system(tmp_path, warm):
    """A 256 KiB tmpfs (where this user may mount one): the walk's files do
    not fit; the error names the one that did not, the others are whole."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True
    )
    if r.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        code, stdout, err = here("simulate", "--steps", "40", "--out", mnt / "w", "--svg")
        lines = message_lines(err)
        assert code == 2 and len(lines) == 1, err
        assert f"cannot write {mnt}/w/" in lines[0] and "No space left on device" in lines[0]
        check_files(mnt)
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def test_a_read_only_output_is_one_line(read_only_dir, warm):
    code, _, err = here("simulate", "--steps", "2", "--out", read_only_dir / "w")
    lines = message_lines(err)
    assert code == 2 and len(lines) == 1 and f"{read_only_dir}/w" in lines[0], err


# -------------------------------------------------------------- the mechanisms
def test_atomic_writes_leave_the_old_file_or_none(tmp_path):
    p = tmp_path / "a.json"
    dwfiles.write_text(p, "old")
    with pytest.raises(ZeroDivisionError):
        with dwfiles.atomic(p) as f:
            f.write("new, half")
            raise ZeroDivisionError
    assert p.read_text() == "old" and [q.name for q in tmp_path.iterdir()] == ["a.json"]
    with pytest.raises(dwfiles.WriteError) as info:
        with dwfiles.writing(p):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert str(p) in str(info.value) and "[ENOSPC]" in str(info.value)
    assert p.read_text() == "old" and len(list(tmp_path.iterdir())) == 1


def test_the_lock_is_released_when_its_holder_dies(tmp_path):
    d = tmp_path / "d"
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from discwalker.files import OutputLock\n"
         f"with OutputLock({str(d)!r}, command='holder'):\n"
         "    print('held', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(dw.InputError, match=f"pid {holder.pid}, 'holder'"):
        with dwfiles.OutputLock(d):
            pass
    holder.kill()
    holder.wait()
    with dwfiles.OutputLock(d):  # the kernel released it
        assert (d / dwfiles.LOCK_NAME).exists()
    assert list(d.iterdir()) == []  # the lock file goes with its lock
    e = tmp_path / "e"
    with dwfiles.OutputLock(e):
        pass
    assert not e.exists()  # created by the lock and left empty: removed


def test_deferred_keeps_a_signal_for_the_end_and_catching_only_flags_it():
    with pytest.raises(Interrupted) as info:
        with interrupts.deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)
            done = True
    assert done and info.value.signum == signal.SIGTERM and info.value.exit_code == 143
    with interrupts.catching() as flag:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
    assert flag.signum == signal.SIGINT and flag.count == 1


def test_after_the_first_signal_further_ones_are_noted_and_the_third_quits():
    """Under the command line's handlers: the first signal raises; once the
    code holds it (keeps what was computed) a further one is noted, not
    raised; the third further one quits at once with the first's exit code."""
    code = (
        "import os, signal, time\n"
        "from discwalker import interrupts\n"
        "interrupts.install()\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGTERM); time.sleep(1)\n"
        "except interrupts.Interrupted as exc:\n"
        "    interrupts.hold(exc.signum)  # as run_walk, run_sweep do: it keeps what was done\n"
        "    print('first raised', flush=True)\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n"
        "    print('second noted', flush=True)\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n"
        "    print('not reached', flush=True)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.split("\n")[:2] == ["first raised", "second noted"], r.stdout
    assert "not reached" not in r.stdout and r.returncode == 143, (r.stdout, r.stderr)
    assert "already stopping after the first SIGTERM" in r.stderr and "quitting at once" in r.stderr
    # a walk's flag (the compiled loop's) starts the stop too: the next Ctrl-C,
    # while the interrupted walk is carried up to be written, is only noted
    code = (
        "import os, signal, time\n"
        "from discwalker import interrupts\n"
        "interrupts.install()\n"
        "with interrupts.catching() as flag:\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n"
        "os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n"
        "print('flag', flag.signum, 'stopping', interrupts.stopping(), flush=True)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "flag 2 stopping True", (r.stdout, r.stderr)
    # a Ctrl-C raised inside a callback from C is dropped by Python (numba's
    # cache loading has one): the next walk still stops at once
    code = (
        "import ctypes, os, signal, time\n"
        "from discwalker import interrupts\n"
        "interrupts.install()\n"
        "def ctrl_c():\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n"
        "cb = ctypes.CFUNCTYPE(None)(ctrl_c)\n"
        "cb()\n"
        "print('dropped', flush=True)\n"
        "with interrupts.catching() as flag:\n"
        "    pass\n"
        "print('walk flag', flag.signum, flush=True)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.split() == ["dropped", "walk", "flag", "2"], (r.stdout, r.stderr)


def test_the_dask_workers_preload_ignores_the_signals():
    code = (
        "import signal; from discwalker.app.dask_preload import dask_setup; dask_setup(None); "
        "print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN, "
        "signal.getsignal(signal.SIGTERM) is signal.SIG_IGN)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.split() == ["True", "True"], r.stderr


def test_check_files_is_not_vacuous(tmp_path):
    (tmp_path / "a.json").write_text('{"a": ')
    (tmp_path / ".b.tmp-1-0123abcd.json").write_text("{}")
    with pytest.raises(AssertionError, match="a.json"):
        check_files(tmp_path)
    (tmp_path / "a.json").write_text("{}")
    with pytest.raises(AssertionError, match="left behind"):
        check_files(tmp_path)
    assert check_files(tmp_path, killed=True) == [tmp_path / "a.json"]
    shutil.rmtree(tmp_path)
