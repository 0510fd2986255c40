"""Issue 22, "lighter and clearer": what ``import discwalker`` and the CLI's
parser import, where numba's cache goes, and the dependency decisions
(pyproject.toml: no xarray/pandas for the one NetCDF file; numba bounded
above; the lower bounds are run by .ci/lower-bounds)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str, **env) -> str:
    e = {**os.environ, **env}
    for k, v in env.items():
        if v is None:
            e.pop(k)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e)
    assert res.returncode == 0, res.stderr
    return res.stdout.strip()


def test_import_discwalker_is_light():
    """No numpy, no description layer, no xml.sax (which imports urllib and
    http): ``import discwalker`` took 0.5-0.75 s, 28 % of it xml.sax.saxutils."""
    heavy = ("numpy", "xml.sax.saxutils", "discwalker.description", "discwalker.dynamics", "numba")
    out = _python(f"import sys, discwalker; print([m for m in {heavy!r} if m in sys.modules])")
    assert out == "[]", out


def test_building_the_cli_parser_does_not_import_numpy():
    out = _python(
        "import sys, discwalker.cli as c; c.build_parser(); "
        "print([m for m in ('numpy', 'xml.sax.saxutils') if m in sys.modules])"
    )
    assert out == "[]", out


def test_import_sets_numba_cache_dir_only_when_unset(tmp_path):
    """``import discwalker`` points NUMBA_CACHE_DIR (for the process and its
    children: numba fixes a function's cache place at import) at
    <cache>/numba/<fingerprint>, and leaves a value the user set."""
    code = "import os, discwalker; print(os.environ['NUMBA_CACHE_DIR'])"
    got = _python(code, DISCWALKER_CACHE_DIR=str(tmp_path), NUMBA_CACHE_DIR=None)
    assert Path(got).parent == tmp_path / "numba" and len(Path(got).name) == 16
    mine = str(tmp_path / "mine")
    assert _python(code, NUMBA_CACHE_DIR=mine) == mine
    doc = (ROOT / "src" / "discwalker" / "cachedir.py").read_text()
    assert "sets the environment\nvariable ``NUMBA_CACHE_DIR`` for the whole process" in doc


def test_import_lets_idle_blas_threads_sleep_only_when_unset():
    """``import discwalker`` sets OPENBLAS_THREAD_TIMEOUT=4 (discwalker/blas.py:
    OpenBLAS's idle threads sleep at once instead of spinning on another
    core) before numpy loads in the ``discwalker`` command, and leaves a value
    the user set."""
    code = (
        "import os, sys, discwalker; "
        "print(os.environ['OPENBLAS_THREAD_TIMEOUT'], 'numpy' in sys.modules)"
    )
    assert _python(code, OPENBLAS_THREAD_TIMEOUT=None) == "4 False"
    assert _python(code, OPENBLAS_THREAD_TIMEOUT="12") == "12 False"


def _deps() -> dict:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    return {re.split(r"[<>=\[]", d)[0]: d for d in deps}


def _version(text: str) -> tuple:
    return tuple(int(x) for x in re.findall(r"\d+", text)[:3])


def test_dependencies_decided_no_xarray_and_numba_bounded():
    deps = _deps()
    assert "xarray" not in deps and "pandas" not in deps
    lo, hi = re.match(r"numba>=([\d.]+),<([\d.]+)$", deps["numba"]).groups()
    assert _version(lo) <= _version(metadata.version("numba")) < _version(hi)
    assert (ROOT / ".ci" / "lower-bounds").stat().st_mode & 0o111  # the lower bounds' run


def test_the_netcdf_export_needs_neither_xarray_nor_pandas(tmp_path):
    """results.nc is written with scipy's NetCDF writer, in a process where
    importing xarray or pandas fails."""
    code = f"""
import sys
sys.modules["xarray"] = None; sys.modules["pandas"] = None
import numpy as np
from pathlib import Path
from discwalker.app.sweeps import SweepResult, to_dataset, write_netcdf
spec = {{"kind": "basin", "steps": 5,
        "grid": {{"mode": "rest", "nx": 2, "ny": 1, "x": [-12, -8], "y": [-20, -20]}}}}
rows = [{{"idx": 0, "ix": 0, "iy": 0, "status": "converged", "converged_at": 2}},
        {{"idx": 1, "ix": 1, "iy": 0, "status": "failed", "code": 32}}]
p = write_netcdf(to_dataset(SweepResult(spec, rows, 2, 0.0, Path({str(tmp_path)!r}))),
                 Path({str(tmp_path)!r}) / "r.nc")
from scipy.io import netcdf_file
with netcdf_file(p, "r", mmap=False) as f:
    print(f.variables["status"][:].tolist(), f.variables["q_N_deg"][:].tolist(),
          f.variables["converged_at"][:].tolist())
"""
    out = _python(code)
    assert out == "[[0, 2]] [-12.0, -8.0] [[2.0, nan]]", out
