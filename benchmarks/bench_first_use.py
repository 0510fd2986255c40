"""Issue 15 benchmark: first use of a robot (sympy derivation, code
generation, numba compilation of its kernels and of its closed loop) in an
empty cache, and the second use (everything from the cache).

Each robot runs in a fresh subprocess with its own empty
``DISCWALKER_CACHE_DIR`` (so numba's cache is empty too: nothing compiled by
an earlier robot is reused), ``compass_disc`` (the baseline) first; then
``rabbit_disc`` once more in ``compass_disc``'s cache, the usual first use
(the structure-independent kernels are compiled already).  Target:
``rabbit_disc`` under 120 s wall on the development machine (2 cores shared
with other work, so also the ratio to ``compass_disc``, which carries the
load); the second use a few seconds.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

from _common import report

#: what the subprocess does and times, phase by phase (one JSON line out)
FIRST_USE = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import discwalker as dw
from discwalker.description.loader import load_params
from discwalker.dynamics import codegen, symbolic
from discwalker.dynamics.structure import Structure
from discwalker.closedloop.loop import load_loop

T = {"import": time.perf_counter() - t0}
name, first = sys.argv[1], sys.argv[2] == "first"
st = Structure.of(load_params(name))
if first:
    t = time.perf_counter()
    symbolic.derive(st)
    T["sympy derivation"] = time.perf_counter() - t
    # generate_source's own derive() is the cached one (symbolic.derive: once per process)
    t = time.perf_counter()
    text = codegen.generate_source(st)
    T["code generation"] = time.perf_counter() - t
    mod = f"dwgen_{st.key}_{codegen.source_fingerprint()}"
    (codegen.cache_root() / mod).mkdir(parents=True)
    (codegen.cache_root() / mod / f"{mod}.py").write_text(codegen._with_marker(mod, text))
t = time.perf_counter()
r = dw.load_robot(name)
q, dq = np.full(r.n, 0.1), np.full(r.n, 0.2)
for f in ("mass_matrix", "gravity_vector", "gravity_jacobian", "points",
          "all_point_jacobians", "all_point_hessians", "mass_matrix_derivative"):
    getattr(r, f)(q)
for f in ("coriolis_matrix", "bias", "energy"):
    getattr(r, f)(q, dq)
r.point_jdot_dq("com", q, dq)
T["numba: robot kernels"] = time.perf_counter() - t
t = time.perf_counter()
load_loop(r)
T["numba: closed loop"] = time.perf_counter() - t
T["total"] = time.perf_counter() - t0
print(json.dumps(T))
"""

ROBOTS = ("compass_disc", "rabbit_disc")


def run(name: str, cache: str, phase: str) -> dict:
    env = dict(os.environ, DISCWALKER_CACHE_DIR=cache, DISCWALKER_QUIET="1")
    env.pop("NUMBA_CACHE_DIR", None)
    t = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", FIRST_USE, name, phase],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    res = json.loads(out.strip().splitlines()[-1])
    res["wall (process)"] = time.perf_counter() - t
    return res


def main() -> dict:
    results = {}
    with tempfile.TemporaryDirectory(prefix="dw_first_use_") as tmp:
        for name in ROBOTS:
            cache = os.path.join(tmp, name)
            first = run(name, cache, "first")
            results[name] = {"first": first, "second": run(name, cache, "second")}
        # the usual case: compass_disc's cache already holds the compiled
        # structure-independent kernels (controller, gait, impact, sensors)
        after = run("rabbit_disc", os.path.join(tmp, "compass_disc"), "first")
    rows = []
    for name in ROBOTS:
        for k, v in results[name]["first"].items():
            rows.append((f"{name} first use: {k}", f"{v:7.1f} s"))
        rows.append((f"{name} second use (cached)", f"{results[name]['second']['total']:7.1f} s"))
    for k, v in after.items():
        rows.append((f"rabbit_disc first use after compass_disc: {k}", f"{v:7.1f} s"))
    results["rabbit_disc after compass_disc"] = after
    a, b = (results[n]["first"]["wall (process)"] for n in ROBOTS)
    ratio = f"{b / a:7.2f}x ({b:.0f} s; target < 120 s)"
    rows.append(("rabbit_disc / compass_disc, first use", ratio))
    report("first use: derivation + compilation in an empty cache", rows)
    return results


if __name__ == "__main__":
    main()
