"""Issue 22's bad inputs, each refused with one line (exit 2) by the command
line, and the damaged files a run meets (a gait file, a sweep store, a
trajectory, the compile cache) named, kept, or rebuilt.

``BAD_INPUTS`` is the issue's whole list, run through :func:`discwalker.cli.main`
in this process (the parser, the dispatch and the error printing of the
``discwalker`` command; only the interpreter start is skipped), one test per
item; the items that need a file build it in the test's folder.
"""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import discwalker_cli
from discwalker.cli import main
from test_cli import cli, one_line_error

ROOT = Path(__file__).resolve().parents[1]


def run_main(argv, cwd=None) -> tuple[int, str, str]:
    """``(exit code, stderr, stdout)`` of ``discwalker ARGV`` run in this
    process (:func:`conftest.discwalker_cli`), the Dask commands too: their
    refusals come before a cluster starts."""
    res = discwalker_cli(*argv, cwd=cwd, own_process=False)
    return res.returncode, res.stderr, res.stdout


def refused(code: int, err: str, needle: str) -> bool:
    lines = [ln for ln in err.splitlines() if ln.startswith("discwalker: error")]
    return code == 2 and len(lines) == 1 and needle in lines[0] and "Traceback" not in err


@pytest.fixture(scope="module")
def gait_file(tmp_path_factory):
    """A gait file written by ``discwalker design`` (the shipped reference design)."""
    out = tmp_path_factory.mktemp("gait") / "g.json"
    assert main(["design", "--out", str(out)]) == 0
    return out


def edited_gait(gait_file, folder, edit) -> Path:
    """A copy of ``gait_file`` changed by ``edit(dict)`` and stamped with a
    fresh digest (the digest guards against accidents, not against content)."""
    from discwalker.gait.gait import content_digest

    d = json.loads(gait_file.read_text())
    edit(d)
    d["content_digest"] = content_digest(d)
    p = folder / "edited.json"
    p.write_text(json.dumps(d))
    return p


def _store(folder: Path, rows: int = 300) -> Path:
    """A sweep store of ``rows`` rows (several pages) written by SweepStore."""
    from discwalker.app.store import SweepStore

    folder.mkdir(parents=True, exist_ok=True)
    st = SweepStore(folder / "sweep.sqlite", {"kind": "basin", "pad": 1}, False)
    st.write([{"idx": i, "status": "converged", "pad": "x" * 200} for i in range(rows)])
    st.close()
    return folder / "sweep.sqlite"


def damaged_store(kind: str, folder: Path) -> Path:
    """``folder`` holding a ``sweep.sqlite`` truncated, overwritten with
    garbage, corrupted in the middle, or written by another program."""
    if kind == "foreign":
        folder.mkdir(parents=True)
        db = sqlite3.connect(folder / "sweep.sqlite")
        db.execute("CREATE TABLE photos (name TEXT)")
        db.commit()
        db.close()
        return folder
    p = _store(folder)
    data = p.read_bytes()
    assert len(data) > 5 * 4096
    if kind == "truncated":
        data = data[: len(data) // 3]
    elif kind == "garbage":
        data = bytes((i * 7919) % 251 for i in range(len(data)))
    else:  # the middle of a page of rows overwritten
        mid = len(data) // 2
        data = data[:mid] + b"\x5a" * 2048 + data[mid + 2048 :]
    p.write_bytes(data)
    return folder


def _sweep_store_items():
    return [
        (
            f"basin --resume on a {kind} store",
            lambda t, g, k=kind: [
                "basin",
                "--grid",
                "2x2",
                "--out",
                damaged_store(k, t / "s"),
                "--resume",
                "--quiet",
            ],
            "damaged" if kind != "foreign" else "no discwalker sweep wrote",
        )
        for kind in ("truncated", "garbage", "middle", "foreign")
    ]


def _binary(t: Path) -> Path:
    p = t / "heights.txt"
    p.write_bytes(bytes(range(256)) * 4)
    return p


def _damaged_result(t: Path) -> Path:
    out = t / "walk"
    assert main(["simulate", "--steps", "1", "--no-figures", "--out", str(out)]) == 0
    data = (out / "trajectory.npz").read_bytes()
    (out / "trajectory.npz").write_bytes(data[: len(data) // 2])
    return out


def _gait_edit(edit):
    return lambda t, g: ["simulate", "--steps", "1", "--gait", edited_gait(g, t, edit)]


def _set(key, value):
    return lambda d: d.__setitem__(key, value)


def _set_piece(key, field, value):
    return lambda d: d[key][0].__setitem__(field, value(d[key][0]))


#: the issue's bad inputs: (what, argv or argv(tmp_path, gait_file), the error's needle)
BAD_INPUTS = [
    ("simulate --beta0 0", ["simulate", "--beta0", "0"], "'beta0' = 0.0: must be > 0"),
    ("poincare --beta0 0", ["poincare", "--beta0", "0"], "'beta0' = 0.0: must be > 0"),
    ("gait: empty momentum", _gait_edit(_set("momentum", [])), "momentum: expected a non-empty"),
    (
        "gait: momentum with equal interval ends",
        _gait_edit(_set_piece("momentum", "b", lambda p: p["a"])),
        "momentum: piece 0 has ends",
    ),
    (
        "gait: momentum without coefficients",
        _gait_edit(_set_piece("momentum", "coef", lambda p: [])),
        "momentum: piece 0 needs a non-empty list",
    ),
    ("gait: params as a string", _gait_edit(_set("robot_params", "abc")), "'robot_params'"),
    ("gait: settings as a string", _gait_edit(_set("settings", "abc")), "key 'settings'"),
    ("gait: equal step ends", _gait_edit(lambda d: d.update(q_plus=d["q_minus"])), "q_plus <"),
    ("gait: a period off its speed", _gait_edit(_set("period", 2.0)), "period = 2.0 s"),
    (
        "gait: a degenerate disc reference",
        _gait_edit(_set("disc_reference", [{"a": 0, "b": 0, "coef": []}])),
        "disc_reference: piece 0",
    ),
    (
        "gait: a shape row too many",
        _gait_edit(lambda d: d.update(shape=d["shape"] * 2)),
        "2 shape row(s)",
    ),
    (
        "terrain file= binary",
        lambda t, g: ["simulate", "--steps", "1", "--terrain", f"file={_binary(t)}"],
        "not a text file",
    ),
    *_sweep_store_items(),
    (
        "basin --out where the store cannot be written",
        lambda t, g: (
            (t / "ro" / "sweep.sqlite").mkdir(parents=True),
            ["basin", "--grid", "2x2", "--out", t / "ro", "--resume", "--quiet"],
        )[1],
        "sweep.sqlite",
    ),
    (
        "mfpt --mesh 100001",
        ["mfpt", "--terrain-std", "0.001", "--mesh", "100001"],
        "one-step simulations, more than",
    ),
    ("mfpt --seed -1", ["mfpt", "--terrain-std", "0.001", "--seed", "-1"], "--seed -1"),
    ("animate on a damaged trajectory", lambda t, g: ["animate", _damaged_result(t)], "walk"),
    ("terrain-limits --resolution 1e-300", ["terrain-limits", "--resolution", "1e-300"], "1e-06"),
    (
        "animate --fps 100000",
        lambda t, g: ["animate", t, "--fps", "100000"],
        "--fps 100000: allowed",
    ),
    ("design --mean-disc-speed 1e6", ["design", "--mean-disc-speed", "1e6"], "mean_disc_speed"),
    ("design --clearance -1", ["design", "--clearance", "-1"], "'clearance' = -1.0"),
    (
        "--noise ''",
        ["simulate", "--control-rate", "1000", "--noise", ""],
        "noise '': empty",
    ),
    (
        "--noise with a duplicate key",
        ["simulate", "--control-rate", "1000", "--noise", "imu=0.1,imu=0.2"],
        "'imu' given twice",
    ),
    ("--control-rate 1e12", ["simulate", "--control-rate", "1e12"], "'control_rate'"),
    ("--out ''", ["simulate", "--out", ""], "--out '': empty"),
    (
        "basin --resume --force",
        lambda t, g: ["basin", "--grid", "2x2", "--out", t, "--resume", "--force"],
        "--resume and --force together",
    ),
    (
        "a 3000x3000 basin without --yes",
        lambda t, g: ["basin", "--grid", "3000x3000", "--out", t / "b", "--quiet"],
        "add --yes",
    ),
    ("pushes --phases 100000 without --yes", ["pushes", "--phases", "100000"], "add --yes"),
]


@pytest.mark.parametrize(
    "argv,needle", [item[1:] for item in BAD_INPUTS], ids=[item[0] for item in BAD_INPUTS]
)
def test_every_bad_input_of_the_issue_is_refused_with_one_line(tmp_path, gait_file, argv, needle):
    if callable(argv):
        argv = argv(tmp_path, gait_file)
    code, err, _ = run_main(argv, cwd=tmp_path)
    assert refused(code, err, needle), (code, err)


@pytest.mark.parametrize("kind", ["truncated", "garbage", "middle", "foreign"])
def test_a_damaged_sweep_store_is_kept_as_it_is(tmp_path, kind):
    folder = damaged_store(kind, tmp_path / "s")
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    code, err, _ = run_main(["basin", "--grid", "2x2", "--out", folder, "--resume"])
    assert code == 2 and {p.name: p.read_bytes() for p in folder.iterdir()} == before
    if kind != "foreign":
        assert "--force" in err  # how to start fresh


def test_the_bad_inputs_exit_2_from_the_installed_command(tmp_path):
    """Two of the list through the ``discwalker`` process itself (the
    console entry point: its exit code and stderr)."""
    res = cli("simulate", "--beta0", "0", cwd=tmp_path)
    assert one_line_error(res) and "beta0" in res.stderr
    res = cli("mfpt", "--terrain-std", "0.001", "--seed", "-1", cwd=tmp_path)
    assert one_line_error(res) and "--seed -1" in res.stderr


def test_a_terrain_file_shorter_than_the_walk_is_flat_past_its_end(tmp_path):
    """docs/terrain.md and the Terrain docstring: past its last foothold the
    ground is flat.  A 3 mm step then nothing, for a 4-step walk: the steps
    are those of a file that writes the flat ground out, and a warning says
    from which step the file's ground ends."""
    short, full = tmp_path / "short.txt", tmp_path / "full.txt"
    short.write_text("0.003\n0.0\n")
    full.write_text("0.003\n0.0\n0.0\n0.0\n")
    walks = []
    for f in (short, full):
        code, err, out = run_main(["simulate", "--steps", "4", "--json", "--terrain", f"file={f}"])
        assert code == 0, err
        walks.append((json.loads(out)["steps"], err))
    assert "2 height(s) for 4 steps" in walks[0][1] and "from step 2 on" in walks[0][1]
    assert "warning" not in walks[1][1]
    assert len(walks[0][0]) == 4 and walks[0][0] == walks[1][0]


def test_a_huge_study_says_its_estimate_and_runs_with_yes(monkeypatch):
    """Above an hour the estimate refuses without ``--yes``; with it, the
    study would start (``run_sweep`` stubbed: the test checks the gate)."""
    from discwalker.app import budget

    monkeypatch.setattr(budget, "ESTIMATE_FROM", 4)
    monkeypatch.setattr(budget, "CONFIRM_ABOVE_S", 1e-9)
    code, err, _ = run_main(["pushes", "--impulses", "3", "--phases", "2", "--steps", "5"])
    assert refused(code, err, "6 walks, about") and "ms for one full walk" in err
    code, err, _ = run_main(["pushes", "--impulses", "3", "--phases", "2", "--steps", "5", "--yes"])
    assert code == 0 and "6 walks, about" in err


def test_a_damaged_generated_module_is_rebuilt(tmp_path, monkeypatch, capsys):
    """A generated module cut short, emptied, cut mid-docstring or edited is
    found by its completion marker and rebuilt with a notice."""
    from discwalker.dynamics import codegen

    monkeypatch.setenv("DISCWALKER_CACHE_DIR", str(tmp_path))
    text = '"""A generated module."""\n\nVALUE = 42\n\n\ndef f():\n    return VALUE\n'
    name = "dwtest_marker_0123456789abcdef"
    path = tmp_path / name / f"{name}.py"

    def load():
        codegen._LOADED.pop(name, None)
        sys.modules.pop(name, None)
        return codegen.load_generated(name, lambda: text, "the test module")

    assert load().f() == 42 and codegen.check_generated(name, path) is None
    good = path.read_bytes()
    capsys.readouterr()
    for damage in (
        good[: len(good) // 2],  # cut short
        b"",  # emptied
        good[:10],  # cut in the docstring
        good.replace(b"42", b"43"),  # edited: the marker no longer matches
    ):
        path.write_bytes(damage)
        assert codegen.check_generated(name, path) is not None
        assert load().f() == 42
        assert "is damaged" in capsys.readouterr().err and path.read_bytes() == good


def test_a_second_process_waits_for_the_first_compile(tmp_path):
    """Two processes that need the same generated module on a cold cache
    (pytest-xdist or Dask workers) compiled it twice; now the second waits on
    the module's lock (with a notice) while the first holds it, then loads
    it.  Here this test holds the lock: the process must block, then go on."""
    import threading
    import time

    from discwalker.dynamics import codegen

    name = "dwtest_lock_0123456789abcdef"
    script = (
        "from discwalker.dynamics import codegen\n"
        f"m = codegen.load_generated({name!r}, lambda: 'VALUE = 7\\n', 'the test module')\n"
        "print(m.VALUE)\n"
    )
    env = {**os.environ, "DISCWALKER_CACHE_DIR": str(tmp_path)}
    with codegen.generation_lock(tmp_path / name, "the test module"):
        proc = subprocess.Popen(
            [sys.executable, "-c", script], env=env, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        watchdog = threading.Timer(120, proc.kill)  # never hang the suite
        watchdog.start()
        seen = []
        while not any("another process is compiling it" in line for line in seen):
            line = proc.stderr.readline()
            if not line:
                break
            seen.append(line)
        time.sleep(0.5)
        blocked = proc.poll() is None
        written = (tmp_path / name / f"{name}.py").exists()
    out, err = proc.communicate(timeout=120)
    watchdog.cancel()
    err = "".join(seen) + err
    assert blocked and not written, err  # it waited, and wrote nothing meanwhile
    assert proc.returncode == 0, err
    assert out.strip() == "7"
    assert "compiling the test module: another process is compiling it; waiting" in err
    assert codegen.check_generated(name, tmp_path / name / f"{name}.py") is None


def test_a_damaged_kernel_module_is_rebuilt_by_the_command(tmp_path):
    """The same through the command: a copy of this session's generated
    dynamics of compass_disc in a fresh cache, cut mid-docstring, is rebuilt
    (a notice, the paper's gait's numbers) instead of a SyntaxError on every
    run.  ``design`` of the shipped paper's gait loads the dynamics and no
    closed loop (whose numba cache is by path: a fresh cache would compile
    it anew, 28 s of CPU); the session's numba cache of the package's own
    code is kept."""
    import discwalker as dw
    from discwalker.app.experiment import Experiment

    r = dw.load_robot("compass_disc")
    src = Path(r.kernels.__file__)
    dst = tmp_path / "cache" / src.parent.name / src.name
    dst.parent.mkdir(parents=True)
    text = src.read_text()
    dst.write_text(text[: text.index('"""', 10) + 20])
    env = {**os.environ, "DISCWALKER_CACHE_DIR": str(tmp_path / "cache")}
    res = subprocess.run(
        [sys.executable, "-m", "discwalker.cli", "design", "--robot", "compass_disc", "--json",
         "--out", str(tmp_path / "g.json")],
        capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "is damaged" in res.stderr and "Traceback" not in res.stderr
    exp = Experiment.from_values({})
    paper = exp.gait(exp.model())
    assert json.loads(res.stdout)["period"] == paper.info["period"]
    assert dst.read_text() == src.read_text()


def test_basin_out_in_a_read_only_directory_is_one_line(read_only_dir):
    """A read-only --out was a sqlite3 traceback (issue 22)."""
    argv = ["basin", "--grid", "2x2", "--out", read_only_dir, "--quiet"]
    code, err, _ = run_main(argv)
    assert refused(code, err, str(read_only_dir)), err
