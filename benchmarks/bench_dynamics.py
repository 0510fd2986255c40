"""Issue 2 benchmark: one mass-matrix + bias evaluation, compiled vs plain numpy,
and the warm-cache CLI start.  Target: <= 100 ns per evaluation for
compass_gait inside compiled loops; warm CLI start < 1.5 s."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
from numba import njit

import discwalker as dw
from _common import best_time, lambdified_model, report


def compiled_loop(kern):
    mass_matrix, bias = kern.mass_matrix, kern.bias

    @njit(cache=False)
    def loop(q, dq, p, n):
        D = np.empty((q.size, q.size))
        h = np.empty(q.size)
        acc = 0.0
        for _ in range(n):
            q[0] += 1e-9  # defeat hoisting
            mass_matrix(q, p, D)
            bias(q, dq, p, h)
            acc += D[0, 0] + h[0]
        return acc

    return loop


def main() -> dict:
    rows = []
    results = {}
    for name in ("compass_gait", "compass_disc", "torso_disc"):
        r = dw.load_robot(name)
        q = np.linspace(0.1, 0.3, r.n)
        dq = np.linspace(-1, 1, r.n)
        loop = compiled_loop(r.kernels)
        loop(q.copy(), dq, r.p, 10)
        n = 2_000_000
        t_c = best_time(lambda loop=loop, q=q, dq=dq, r=r, n=n: loop(q.copy(), dq, r.p, n), 3) / n
        f = lambdified_model(r.structure)
        p = list(r.p)
        m = 20_000

        def numpy_loop(f=f, q=q, dq=dq, p=p, m=m):
            for _ in range(m):
                np.asarray(f["D"](q, dq, p))
                np.asarray(f["bias"](q, dq, p))

        t_n = best_time(numpy_loop, 3) / m
        results[name] = (t_c, t_n)
        rows.append((f"{name} compiled", f"{t_c * 1e9:8.1f} ns / evaluation"))
        rows.append(
            (f"{name} plain numpy", f"{t_n * 1e9:8.1f} ns / evaluation (ratio {t_n / t_c:,.0f}x)")
        )
    ok = results["compass_gait"][0] <= 100e-9
    rows.append(("target compass_gait <= 100 ns", "MET" if ok else "NOT MET"))
    # warm-cache CLI start
    cmds = [
        [sys.executable, "-m", "discwalker.cli", "robots", "show", "compass_disc"],
        [sys.executable, "-m", "discwalker.cli", "passive", "--robot", "compass_gait"],
    ]
    times = []
    for c in cmds:
        subprocess.run(c, check=True, capture_output=True)  # warm the caches
        t0 = time.perf_counter()
        subprocess.run(c, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    rows.append(("warm CLI 'robots show'", f"{times[0]:.2f} s (target < 1.5 s)"))
    rows.append(("warm CLI 'passive' (compiled sim)", f"{times[1]:.2f} s"))
    report("dynamics evaluation (mass matrix + bias)", rows)
    return {"compiled_ns": results["compass_gait"][0] * 1e9, "cli_s": times[0]}


if __name__ == "__main__":
    main()
