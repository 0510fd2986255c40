"""Timing helpers shared by the benchmarks (best of several repeats)."""

from __future__ import annotations

import time


def best_time(func, repeat: int = 5, number: int = 1) -> float:
    """Smallest wall time [s] of ``number`` calls over ``repeat`` repeats, per call."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            func()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def report(title: str, rows: list[tuple[str, str]]) -> None:
    print(f"\n== {title}")
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"  {k:<{w}}  {v}")


def lambdified_model(structure):
    """Plain numpy functions D(q), bias(q, dq), swing-foot position and Jacobians,
    lambdified from the same sympy derivation (the baseline a user would write)."""
    import sympy as sp

    from discwalker.description.params import PARAM_NAMES
    from discwalker.dynamics.symbolic import derive

    m = derive(structure)
    qs, dqs = m.q, m.dq
    ps = [m.p[k] for k in PARAM_NAMES]
    qv = sp.Matrix(qs)
    bias = m.C * sp.Matrix(dqs) + m.G
    args = (qs, dqs, ps)
    f = {
        "D": sp.lambdify(args, m.D, "numpy"),
        "bias": sp.lambdify(args, bias, "numpy"),
        "foot": sp.lambdify(args, m.points["swing_foot"], "numpy"),
        "Jfoot": sp.lambdify(args, m.points["swing_foot"].jacobian(qv), "numpy"),
        "Jcom": sp.lambdify(args, m.points["com"].jacobian(qv), "numpy"),
    }
    return f
