"""Measure what the README's first use costs on this machine, into
docs/first_use.json (the README's "first use" sentence is filled from it by
docs/make_docs.py):

    python docs/make_first_use.py            # pip and the main job (~5 min)
    python docs/make_first_use.py --tests    # also the README's test command

* ``pip``: the README's set-up (``python3.11 -m venv`` + ``pip install -e .``)
  into a fresh virtual environment, with pip's download cache as it is on
  this machine (said in the json: a fresh machine also downloads ~200 MB);
* ``main job``: ``discwalker reproduce`` with an empty discwalker cache (the
  sympy derivation, the numba compilation, the runs);
* ``tests``: the README's whole second command (:func:`test_command`: its
  set-up, then ``pytest -q -n auto --dist loadfile``) in a fresh clone of this
  checkout's last commit, with an empty discwalker cache (every kernel
  compiled anew, as on a fresh machine), pip's download cache as above.

Wall and CPU seconds (children's user + system), the machine (cores, CPU
model, memory) and its load average before and after: a shared machine's
wall times are an upper bound of a quiet one's, its CPU seconds less so.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "first_use.json"


def _timed(cmd, check: bool = True, **kw) -> dict:
    """Wall and CPU seconds of ``cmd`` (a shell line) and its children, and
    its exit code (``check``: a failure raises)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    rc = subprocess.run(cmd, shell=True, check=check, **kw).returncode
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": round(wall, 1), "cpu_s": round(cpu, 1), "load_before": load,
            "load_after": os.getloadavg()[0], "exit_code": rc}  # fmt: skip


def machine() -> dict:
    model = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return {"cores": os.cpu_count(), "cpu": model, "memory_gib": round(mem),
            "python": platform.python_version(), "system": platform.system()}  # fmt: skip


def measure(tests: bool, log=None) -> dict:
    old = json.loads(OUT.read_text()) if OUT.exists() else {}
    res = {"machine": machine(), "date": time.strftime("%Y-%m-%d")}
    tmp = Path(tempfile.mkdtemp(prefix="dw_first_use_"))
    try:
        venv = tmp / "venv"
        cache = Path.home() / ".cache" / "pip"
        res["pip_cache"] = "warm" if cache.is_dir() and any(cache.iterdir()) else "empty"
        res["pip"] = _timed(f"python3.11 -m venv {venv} && {venv}/bin/pip install -q -e {ROOT}")
        env = {**os.environ, "DISCWALKER_CACHE_DIR": str(tmp / "cache"), "DISCWALKER_QUIET": "1"}
        env.pop("NUMBA_CACHE_DIR", None)
        # a fresh machine writes .pyc files: without them every process the
        # tests start compiles the package's sources (and the generated
        # modules) from text again, a slower suite than the user's
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        res["main_job"] = _timed(
            f"{venv}/bin/discwalker reproduce --out {tmp / 'reproduce'}",
            env=env,
            stdout=subprocess.DEVNULL,
        )
        if tests:
            clone = tmp / "clone"
            subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
            env["DISCWALKER_CACHE_DIR"] = str(tmp / "test-cache")
            del env["DISCWALKER_QUIET"]
            res["test_command"] = test_command()
            res["commit"] = subprocess.run(
                ["git", "rev-parse", "--short", "HEAD"], cwd=clone, capture_output=True, text=True
            ).stdout.strip()
            with open(log or os.devnull, "w") as out:
                res["tests"] = _timed(
                    test_command(), False, cwd=clone, env=env, stdout=out, stderr=subprocess.STDOUT
                )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if not tests and "tests" in old and old.get("test_command") == test_command():
        # still true of this command (a measurement of another commit's suite)
        for k in ("tests", "test_command", "commit"):
            if k in old:
                res[k] = old[k]
    return res


def test_command() -> str:
    """The README's test command, set-up included (the second command of
    docs/README.md.in)."""
    text = (ROOT / "docs" / "README.md.in").read_text()
    blocks = [b for b in text.split("```")[1::2] if b.strip()]
    return blocks[1].strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tests", action="store_true", help="also time the test suite")
    ap.add_argument("--log", help="with --tests: the file for pytest's output")
    a = ap.parse_args(argv)
    res = measure(a.tests, a.log)
    OUT.write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
