"""Sweeps: real Dask local clusters, a real kill and resume, exports."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import discwalker_cli

BASIN = [
    "basin",
    "--grid",
    "10x8",
    "--steps",
    "12",
    "--ideal-ground",
    "--rtol",
    "1e-8",
    "--workers",
    "1",
    "--chunk",
    "2",
    "--quiet",
]


def cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "discwalker.cli", *args], capture_output=True, text=True, **kw
    )


def refused(*args):
    """A sweep command that is refused before it starts a cluster, run in this
    process (:func:`conftest.discwalker_cli`: the same parser, checks and
    exit code, without a new interpreter's start)."""
    return discwalker_cli(*args, own_process=False)


#: the interrupted sweeps: long enough (320 rows, ~4 s on the development
#: machine) that a loaded machine's polling cannot miss the window between the
#: first rows and the end (80 rows took under a second: a run could finish
#: before the test's Ctrl-C)
BASIN_LONG = [a if a != "10x8" else "20x16" for a in BASIN]
LONG_TOTAL = 320


def rows_in(path):
    """Rows stored so far (0 before the store exists); a read that fails (the
    store being created) is retried, never read as 0 rows for good."""
    if not path.exists():
        return 0
    for _ in range(50):
        try:
            db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
            try:
                return db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
            finally:
                db.close()
        except sqlite3.OperationalError:
            time.sleep(0.05)
    return 0


def _as_from_a_terminal():
    """The child starts with SIGINT at its default, unblocked, whatever the
    test runner's own disposition and mask (a process started from a
    terminal has them so; an inherited "ignore" would make the CLI deaf to
    the Ctrl-C these tests send)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt_after_rows(proc, db, rows, killpg=False):
    """Wait for ``rows`` stored rows, then Ctrl-C; returns ``(stderr, how)``,
    ``how`` saying when the Ctrl-C went (for a failure's message)."""
    t0 = time.time()
    while rows_in(db) < rows and time.time() - t0 < 300 and proc.poll() is None:
        time.sleep(0.02)
    how = f"Ctrl-C at {rows_in(db)} rows, {time.time() - t0:.1f} s, exited before: {proc.poll()}"
    if killpg:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return err, how


def store_rows(path):
    with sqlite3.connect(path) as db:
        return [json.loads(r[0]) for r in db.execute("SELECT row FROM runs ORDER BY idx")]


@pytest.fixture(scope="module")
def full_basin(tmp_path_factory):
    """One uninterrupted :data:`BASIN` sweep, for the module's tests that
    compare with it or run on its results (each on a copy)."""
    full = tmp_path_factory.mktemp("sweeps") / "full"
    res = cli(*BASIN, "--out", str(full))
    assert res.returncode == 0, res.stderr
    return full


def test_basin_killed_halfway_and_resumed_equals_the_uninterrupted_sweep(tmp_path, full_basin):
    total = 80
    reference = store_rows(full_basin / "sweep.sqlite")
    assert len(reference) == total

    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "discwalker.cli", *BASIN, "--out", str(killed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    db = killed / "sweep.sqlite"
    deadline = time.time() + 120
    while rows_in(db) < 20 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the CLI, its Dask scheduler and workers
    proc.wait()
    partial = rows_in(db)
    assert 20 <= partial < total, f"kill landed at {partial} of {total} rows"
    res = cli(*BASIN, "--out", str(killed), "--resume", "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["computed_now"] == total - partial  # nothing computed twice
    assert store_rows(db) == reference  # row for row


def test_interrupted_sweep_exits_130_and_keeps_its_results(tmp_path):
    out = tmp_path / "b"
    args = [*BASIN_LONG, "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "discwalker.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_as_from_a_terminal,
    )
    db = out / "sweep.sqlite"
    err, how = interrupt_after_rows(proc, db, 10)
    assert proc.returncode == 130, (how, err)
    assert "interrupted" in err and "Traceback" not in err
    assert 10 <= rows_in(db) < LONG_TOTAL
    res = cli(*args, "--resume")
    assert res.returncode == 0, res.stderr


def test_ctrl_c_in_a_terminal_interrupts_quietly(tmp_path):
    """A terminal's Ctrl-C sends SIGINT to the whole process group (the CLI,
    the Dask scheduler, nannies and workers): one clean line, no tracebacks,
    the store kept and resumable."""
    out = tmp_path / "b"
    args = [*BASIN_LONG, "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "discwalker.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_as_from_a_terminal,
    )
    db = out / "sweep.sqlite"
    err, how = interrupt_after_rows(proc, db, 10, killpg=True)
    assert proc.returncode == 130, (how, err)
    lines = [
        ln
        for ln in err.splitlines()
        if ln.strip() and not ln.startswith(("discwalker: compiling", "discwalker: generating"))
    ]  # first-use compilation notices (a fresh cache) are not part of the interrupt
    assert "Traceback" not in err and len(lines) <= 3, err
    assert any("interrupted" in ln for ln in lines)
    assert cli(*args, "--resume").returncode == 0


def test_resume_refuses_another_sweep_and_existing_results(tmp_path, full_basin):
    out = tmp_path / "b"
    shutil.copytree(full_basin, out)
    again = refused(*BASIN, "--out", str(out))
    assert again.returncode == 2 and "--resume" in again.stderr
    other = refused(*[a if a != "12" else "11" for a in BASIN], "--out", str(out), "--resume")
    assert other.returncode == 2 and "different sweep" in other.stderr


class _NetCDF(dict):
    """A NetCDF file's variables (arrays), ``attrs`` and ``dims`` of ``status``."""


def read_netcdf(path):
    """Read results.nc with scipy's reader (what wrote it); xarray, when
    installed, reads the same variables."""
    from scipy.io import netcdf_file

    with netcdf_file(path, "r", mmap=False) as f:
        ds = _NetCDF({k: np.array(v[:]) for k, v in f.variables.items()})
        raw = {k: getattr(f, k) for k in ("spec", "status_codes")}
        ds.attrs = {k: v.decode() if isinstance(v, bytes) else v for k, v in raw.items()}
        ds.dims = f.variables["status"].dimensions
    try:
        import xarray as xr
    except ImportError:
        return ds
    with xr.open_dataset(path, engine="scipy") as x:
        for k, v in ds.items():
            np.testing.assert_array_equal(x[k].values, v)
    return ds


def test_basin_exports_netcdf_csv_and_map(tmp_path):
    out = tmp_path / "b"
    res = cli(*BASIN[:-3], "--workers", "2", "--out", str(out), "--json")
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    ds = read_netcdf(out / "results.nc")
    assert ds["status"].shape == (8, 10) and ds.dims == ("q_r_deg", "q_N_deg")
    codes = json.loads(ds.attrs["status_codes"])
    assert int((ds["status"] == codes["converged"]).sum()) == s["counts"]["converged"]
    # invalid starts are exactly those with the swing foot under the ground: q_r > 2 q_N
    qN, qr = np.meshgrid(ds["q_N_deg"], ds["q_r_deg"])
    invalid = ds["status"] == codes["invalid"]
    assert np.array_equal(invalid, qr > 2 * qN + 1e-9)
    lines = (out / "results.csv").read_text().splitlines()
    assert len(lines) == 81 and lines[0].startswith("idx,")
    assert (out / "basin.png").stat().st_size > 10_000
    m = json.loads((out / "manifest.json").read_text())
    assert m["command"].startswith("discwalker basin")


def test_montecarlo_reports_success_rate_and_orbit_statistics(tmp_path):
    out = tmp_path / "mc"
    res = cli(
        "montecarlo",
        "--samples",
        "6",
        "--steps",
        "25",
        "--level",
        "0.1",
        "--seed",
        "7",
        "--from-orbit",
        "--workers",
        "1",
        "--quiet",
        "--json",
        "--out",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["runs"] == 6 and s["success_rate"] == 1.0
    assert 0.6 < s["final_period"]["mean"] < 0.75
    ds = read_netcdf(out / "results.nc")
    f = ds["factor_leg_mass"]
    assert np.all((0.9 <= f) & (f <= 1.1)) and np.unique(f).size == 6  # seeded, distinct


@pytest.mark.parametrize(
    "bad,needle",
    [
        (["--grid", "10by8"], "--grid"),
        (["--workers", "0"], "--workers"),
        (["--mode", "y", "--components", "h_r,zz"], "zz"),
    ],
)
def test_bad_sweep_options_exit_2_with_one_line(tmp_path, bad, needle):
    res = refused("basin", *bad, "--out", str(tmp_path / "x"))
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr


def test_sweep_runs_on_an_existing_dask_cluster(tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        res = cli(
            "basin",
            "--grid",
            "4x3",
            "--steps",
            "6",
            "--ideal-ground",
            "--quiet",
            "--json",
            "--scheduler",
            cluster.scheduler_address,
            "--out",
            str(tmp_path / "s"),
        )
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["runs"] == 12 and s["computed_now"] == 12
