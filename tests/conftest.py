"""Shared fixtures.  All randomness is seeded.

OpenBLAS picks its kernels by CPU; the shipped reference gaits, the golden
reproduction and the pages' finite-difference figures were recorded with its
Haswell kernels (``OPENBLAS_CORETYPE=Haswell``, this project's machines).  On
the same machine with the kernels OpenBLAS detects itself, a fresh SLSQP
design ended 12 % above the reference's effort and finite-difference
eigenvalues moved at 1e-8, failing 7 tests.  So the suite asks for those
kernels (before numpy loads OpenBLAS; its subprocesses inherit it) unless
the variable is set or the CPU lacks AVX2, which they need.  discwalker is
imported before numpy too, so that its ``OPENBLAS_THREAD_TIMEOUT`` (idle BLAS
threads sleep at once, ``discwalker/blas.py``; the same results) holds in the
test workers as in the ``discwalker`` command: one worker's spinning BLAS
thread does not take the core the other worker needs.
"""

from __future__ import annotations

import os


def _avx2() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            return " avx2" in f.read()
    except OSError:
        return False


if "OPENBLAS_CORETYPE" not in os.environ and _avx2():
    os.environ["OPENBLAS_CORETYPE"] = "Haswell"

import discwalker as dw  # noqa: E402  (before numpy: discwalker.blas)

# isort: split
import functools  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

PRESETS = ("compass_gait", "compass_disc", "torso_disc", "simplest_walker")


@pytest.hookimpl(optionalhook=True)  # pytest-xdist's hook: without it (.ci/lower-bounds) unused
def pytest_xdist_auto_num_workers(config):
    """``-n auto`` (the README's test command): one worker per core the
    process may use, at most 4 (each worker compiles the kernels its tests
    need on a cold cache; beyond that they mostly compile the same ones)."""
    return max(1, min(4, len(os.sched_getaffinity(0))))


#: test files that share an expensive session fixture (``reproduction``: the
#: paper's reproduction, about a minute on a cold cache): under pytest-xdist
#: they form one unit of work, so one worker builds the fixture once
_SHARED_UNITS = {
    "tests/test_docs.py": "reproduction",
    "tests/test_reproduce_golden.py": "reproduction",
    "tests/test_startup.py": "reproduction",
}

#: seconds each test file took in a recorded run (``DISCWALKER_RECORD_DURATIONS=
#: tests/durations.json``, the README's test command): the units of work are
#: handed out longest first, so the last ones, which decide how long the
#: other worker waits at the end, are short
_DURATIONS = Path(__file__).with_name("durations.json")


#: the units handed out first, one to each worker in this order, before the
#: others (longest first).  On a cold compile cache most units begin by
#: compiling compass_disc's closed loop (20 to 45 s of CPU), and a second
#: worker that needs it too waits for the first one's compile (measured: a
#: 27 and a 43 s wait at the start of the suite, one core idle).  test_export
#: compiles it; test_gait's first tests design gaits (SLSQP: about a minute,
#: no closed loop), so the second worker works beside that compile.
_STARTERS = ("tests/test_export.py", "tests/test_gait.py")


def _unit(nodeid: str) -> str:
    """The unit of work (a file, or a group of files) of a test."""
    path = nodeid.split("::", 1)[0]
    return _SHARED_UNITS.get(path, path)


def _unit_seconds(items) -> dict[str, float]:
    """Each unit's recorded seconds; a unit with no record (a new file) counts
    as the longest, so it is started early rather than left for the end."""
    try:
        recorded = json.loads(_DURATIONS.read_text())
    except (OSError, ValueError):
        recorded = {}
    seconds: dict[str, float] = {}
    for path in {item.nodeid.split("::", 1)[0] for item in items}:
        unit = _unit(path)
        seconds[unit] = seconds.get(unit, 0.0) + recorded.get(path, float("inf"))
    return seconds


def pytest_configure(config):
    if hasattr(config.option, "loadscopereorder"):  # keep the order set below
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(session, config, items):
    """Order the tests by unit of work: :data:`_STARTERS` first, then
    longest first (stable: a file's tests keep their order, a unit's files
    stay together)."""
    seconds = _unit_seconds(items)

    def key(item):
        unit = _unit(item.nodeid)
        first = _STARTERS.index(unit) if unit in _STARTERS else len(_STARTERS)
        return first, -seconds[unit], unit

    items.sort(key=key)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadfile`` with :data:`_SHARED_UNITS` grouped into one unit."""
    if config.getoption("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class Scheduler(LoadFileScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return _unit(nodeid)

    return Scheduler(config, log)


_recorded: dict[str, float] = {}


def pytest_runtest_logreport(report):
    path = report.nodeid.split("::", 1)[0]
    _recorded[path] = _recorded.get(path, 0.0) + report.duration


def pytest_sessionfinish(session, exitstatus):
    """With ``DISCWALKER_RECORD_DURATIONS=FILE``, write each test file's
    seconds (setup + call + teardown of its tests) to FILE (the process that
    ran or scheduled the tests; not in an xdist worker)."""
    target = os.environ.get("DISCWALKER_RECORD_DURATIONS")
    if target and not hasattr(session.config, "workerinput") and _recorded:
        rounded = {k: round(v, 1) for k, v in sorted(_recorded.items())}
        Path(target).write_text(json.dumps(rounded, indent=1) + "\n")


def message_lines(err: str) -> list[str]:
    """stderr without the first-use notices (generating, compiling, or
    waiting for another process's compile, designing a gait): what a command
    says about its own run."""
    skip = ("discwalker: compiling", "discwalker: generating", "discwalker: designing")
    return [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(skip)]


@functools.cache
def robot(name: str) -> dw.Robot:
    return dw.load_robot(name)


@functools.cache
def designed(name: str, degrees: float):
    """A fresh design (SLSQP by this session's code on this machine, not a
    shipped reference gait) of preset ``name`` at a step angle of
    ``degrees``, done once per test session: the modules that need
    compass_disc's 12-degree gait share it (a design takes 5 to 25 s of
    CPU; a Gait is frozen).  The pytest-xdist workers share it too: the
    first to need it designs it into the compile cache under the gait
    cache's key (the robot, the settings and the design code's fingerprint:
    a change of the design code designs anew), the other waits for it."""
    from discwalker.app.gait_cache import gait_key
    from discwalker.dynamics.codegen import cache_root, generation_lock
    from discwalker.gait.design import design_gait
    from discwalker.gait.gait import Gait
    from discwalker.gait.settings import DesignSettings

    r = robot(name)
    st = DesignSettings(step_angle=np.radians(degrees))
    path = cache_root() / "designed" / f"{gait_key(r, st)}.json"
    with generation_lock(path.parent, f"the test design of {name} at {degrees} deg"):
        if path.exists():
            return Gait.load(path)
        gait = design_gait(r, st)
        gait.save(path)
    return gait


@pytest.fixture
def read_only_dir(tmp_path):
    """A directory nobody may write to: mode 555, or for root (who writes
    anyway; CI runs as root) a read-only tmpfs mounted there, unmounted after;
    skipped only where root cannot mount one."""
    import subprocess

    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() != 0:
        d.chmod(0o555)
        yield d
        d.chmod(0o755)
        return
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(d)], capture_output=True
    )
    if r.returncode != 0:
        pytest.skip("root cannot mount a read-only tmpfs here")
    try:
        yield d
    finally:
        subprocess.run(["umount", str(d)], capture_output=True)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_states(r: dw.Robot, count: int, seed: int = 0):
    """Seeded random (q, dq): angles in [-pi, pi], speeds ~ N(0, 2^2)."""
    g = np.random.default_rng(seed)
    for _ in range(count):
        yield g.uniform(-np.pi, np.pi, r.n), g.normal(0.0, 2.0, r.n)


def configuration(r: dw.Robot, **angles: float) -> np.ndarray:
    """``q`` of ``r`` with the named coordinates set (e.g. ``q_r=0.4``), the others 0."""
    q = np.zeros(r.n)
    for c, v in angles.items():
        q[r.index(c)] = v
    return q


@pytest.fixture(scope="session")
def reproduce_command(tmp_path_factory):
    """``discwalker reproduce --out DIR --no-animation`` run once per session
    (:func:`discwalker_cli`: in this process; about a minute on a cold
    cache): ``(DIR, its summary.json as read back from disk, the command's
    CompletedProcess)``.  The golden test, the docs test and the command's
    own test share it."""
    out = tmp_path_factory.mktemp("reproduce") / "repro"
    res = discwalker_cli("reproduce", "--out", out, "--no-animation")
    assert res.returncode == 0, res.stderr
    return out, json.loads((out / "summary.json").read_text()), res


@pytest.fixture(scope="session")
def reproduction(reproduce_command):
    """``(output directory, summary.json)`` of :func:`reproduce_command`."""
    return reproduce_command[:2]


#: the commands :func:`discwalker_cli` runs as a process of their own: those
#: that start a Dask cluster of worker processes (``run`` may name one of them)
_OWN_PROCESS = frozenset({"basin", "montecarlo", "run"})

#: a fresh interpreter's warning filters (``python -c "import warnings;
#: print(warnings.filters)"``, Python 3.11): what a user's command shows
_FRESH_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, ""),
    ("ignore", PendingDeprecationWarning, ""),
    ("ignore", ImportWarning, ""),
    ("ignore", ResourceWarning, ""),
)


def discwalker_cli(
    *args, cwd=None, env=None, environ=None, timeout=None, module="discwalker.cli", own_process=None
):
    """``discwalker ARGS`` (``python -m MODULE ARGS``), as a
    :class:`subprocess.CompletedProcess` (``returncode``, ``stdout``,
    ``stderr``: text).

    Run in this process (:func:`discwalker.cli.main`: the parser, the
    dispatch, the error and exit-code handling of the command; only the
    interpreter's start and :func:`discwalker.cli.console`'s signal handlers
    are skipped), which saves each command the 1.1 to 1.6 s of CPU that
    importing numpy, scipy and numba and loading the compiled modules costs
    a new process.  ``environ`` is set in ``os.environ`` meanwhile (the
    variables a command reads as it runs, e.g. ``DISCWALKER_QUIET``).  The
    warnings are shown on stderr with a fresh interpreter's filters, as the
    command shows them (pytest's own recording is set aside meanwhile), and
    the figures are drawn in this process (``DISCWALKER_FIGURE_WORKERS=0``:
    a forked worker would write its warnings past the captured stderr).

    As a process of its own (with ``environ`` added to this process's
    environment) where this process cannot stand for one: an ``env`` given
    (a whole environment: what a command reads at import), a command that
    starts Dask workers (:data:`_OWN_PROCESS`, ``--workers``,
    ``--scheduler``), or ``module`` other than the CLI's.  ``own_process``
    True or False overrides that choice (False: a refusal of a Dask command,
    which comes before any cluster).  The tests of signals, of first-use
    compiles and of ``console``'s exit start their processes themselves."""
    import contextlib
    import io
    import subprocess
    import sys
    import warnings

    argv = [str(a) for a in args]
    command = next((a for a in argv if not a.startswith("-")), None)
    assert env is None or own_process is not False, "a whole env needs a process of its own"
    own = own_process
    if own is None:
        own = (
            env is not None
            or module not in ("discwalker", "discwalker.cli")
            or command in _OWN_PROCESS
            or any(a.split("=", 1)[0] in ("--workers", "--scheduler") for a in argv)
        )
    if own:
        if environ:
            env = {**(os.environ if env is None else env), **environ}
        return subprocess.run(
            [sys.executable, "-m", module, *argv],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=env,
            timeout=timeout,
        )
    from discwalker.cli import main

    out, err = io.StringIO(), io.StringIO()

    def show(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    settings = {**(environ or {}), "DISCWALKER_FIGURE_WORKERS": "0"}
    old_cwd, old_env = os.getcwd(), {k: os.environ.get(k) for k in settings}
    os.environ.update(settings)
    try:
        with (
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(err),
            warnings.catch_warnings(),
        ):
            warnings.resetwarnings()
            for action, category, mod in reversed(_FRESH_FILTERS):
                warnings.filterwarnings(action, category=category, module=mod)
            warnings.showwarning = show
            if cwd is not None:
                os.chdir(cwd)
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse: --help, --version, a usage error
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
                if isinstance(exc.code, str):
                    print(exc.code, file=sys.stderr)
    finally:
        os.chdir(old_cwd)
        for k, v in old_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return subprocess.CompletedProcess(["discwalker", *argv], code, out.getvalue(), err.getvalue())
