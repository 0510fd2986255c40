"""Issue 3 benchmark: 100 passive steps of compass_gait at rtol 1e-10, our
compiled hybrid simulator vs a plain scipy ``solve_ivp`` implementation of the
same equations (lambdified numpy right-hand side, scipy events, numpy impact
map), in the same run, both reaching the same fixed point.  Target: >= 30x."""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

import discwalker as dw
from _common import lambdified_model, report
from discwalker.analysis.passive import find_passive_cycle
from discwalker.closedloop.loop import Checks, ClosedLoop
from discwalker.impact import relabel_matrix

RTOL = 1e-10
STEPS = 100


def scipy_walker(r):
    """The straightforward implementation: two solve_ivp phases per step
    (until the stance leg passes the slope normal, then until heel strike,
    which ignores midstance scuffing) and an extended-coordinates impact."""
    f = lambdified_model(r.structure)
    p = list(r.p)
    s = r.slope
    n = r.n
    M = r.total_mass
    nrm = np.array([np.sin(s), np.cos(s)])
    R = relabel_matrix(r)

    def rhs(t, x):
        q, dq = x[:n], x[n:]
        D = np.asarray(f["D"](q, dq, p), dtype=float)
        b = np.asarray(f["bias"](q, dq, p), dtype=float).ravel()
        return np.concatenate([dq, np.linalg.solve(D, -b)])

    def passed_normal(t, x):
        return x[n - 1] - s

    passed_normal.terminal = True
    passed_normal.direction = 1

    def heel_strike(t, x):
        return float(np.asarray(f["foot"](x[:n], x[n:], p), dtype=float).ravel() @ nrm)

    heel_strike.terminal = True
    heel_strike.direction = -1

    def impact(x):
        q, dq = x[:n], x[n:]
        D = np.asarray(f["D"](q, dq, p), dtype=float)
        Jc = np.asarray(f["Jcom"](q, dq, p), dtype=float)
        Jf = np.asarray(f["Jfoot"](q, dq, p), dtype=float)
        De = np.block([[D, M * Jc.T], [M * Jc, M * np.eye(2)]])
        E = np.hstack([Jf, np.eye(2)])
        K = np.block([[De, -E.T], [E, np.zeros((2, 2))]])
        rhs_ = np.concatenate([De @ np.r_[dq, 0, 0], [0, 0]])
        sol = np.linalg.solve(K, rhs_)
        return np.concatenate([R @ q, R @ sol[:n]])

    def walk(x0, steps):
        x = np.asarray(x0, float)
        t = 0.0
        for _ in range(steps):
            a = solve_ivp(
                rhs, (t, t + 10), x, method="DOP853", rtol=RTOL, atol=RTOL, events=passed_normal
            )
            b = solve_ivp(
                rhs,
                (a.t[-1], a.t[-1] + 10),
                a.y[:, -1],
                method="DOP853",
                rtol=RTOL,
                atol=RTOL,
                events=heel_strike,
            )
            t = b.t_events[0][0]
            x = impact(b.y_events[0][0])
        return x

    return walk


def main() -> dict:
    r = dw.load_robot("compass_gait")
    cyc = find_passive_cycle(r)
    x0 = cyc.x_plus * np.array([1, 1, 1.1, 0.97])  # converge onto the cycle
    loop = ClosedLoop(r, checks=Checks(friction=False))
    loop.simulate(x0, steps=2, rtol=RTOL, atol=RTOL, record=False)  # warm (compiled, cached)

    t0 = time.perf_counter()
    for _ in range(5):
        tr = loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False)
    t_ours = (time.perf_counter() - t0) / 5
    ours = tr.steps[-1].x_plus

    walk = scipy_walker(r)
    t0 = time.perf_counter()
    theirs = walk(x0, STEPS)
    t_scipy = time.perf_counter() - t0
    diff = np.abs(ours - theirs).max()
    dfix = max(np.abs(ours - cyc.x_plus).max(), np.abs(theirs - cyc.x_plus).max())
    ratio = t_scipy / t_ours
    report(
        f"{STEPS} passive steps of compass_gait at rtol {RTOL:g}",
        [
            ("discwalker (compiled)", f"{t_ours * 1e3:9.2f} ms"),
            ("scipy solve_ivp (DOP853)", f"{t_scipy * 1e3:9.2f} ms"),
            ("speed-up", f"{ratio:9.1f}x (target >= 30x: {'MET' if ratio >= 30 else 'NOT MET'})"),
            ("final states differ by", f"{diff:.2e}"),
            ("distance to the Newton fixed point", f"{dfix:.2e} (target 1e-9)"),
        ],
    )
    return {"speedup": ratio, "diff": diff}


if __name__ == "__main__":
    main()
