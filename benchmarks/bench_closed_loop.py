"""Issue benchmark: 30 closed-loop steps of compass_disc under the paper's
controller at rtol 1e-9, our compiled closed loop (plant, controller, guards
and impacts all in compiled code) vs a straightforward scipy + numpy version
of the same controller (``solve_ivp`` DOP853 with events, the control law in
Python on the robot's numpy model), in the same run, from the paper's start
from rest.  Both must reach the same pre-impact states.  Target: >= 100x."""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

import discwalker as dw
from _common import report
from discwalker.closedloop.loop import ClosedLoop
from discwalker.control.controllers import PaperController
from discwalker.gait.design import design_gait
from discwalker.impact import impact_map

RTOL = 1e-9
STEPS = 30
TARGET = 100.0
REPEAT = 5


def scipy_walker(r, g, ctrl):
    """The straightforward implementation: the paper's law written out in
    numpy (same math as ``discwalker.control._kernels.paper_law``), the
    plant's acceleration from ``np.linalg.solve``, two ``solve_ivp`` phases
    per step (until the swing foot is ahead, then until heel strike) and the
    robot's impact map."""
    n = r.n
    beta0, gamma = ctrl.beta0, ctrl.gamma
    kp, kv = float(ctrl.Kp[0, 0]), float(ctrl.Kv[0, 0])
    rr = gamma / beta0
    B = np.vstack([np.eye(n - 1), np.zeros((1, n - 1))])
    min_ahead = 0.01 * r.params.leg.length

    def control(q, dq, D, H, GN):
        qN, dqN = q[-1], dq[-1]
        h, dh, ddh = (a[0, 0] for a in g.shape_ref(np.atleast_1d(qN)))
        V, dV = (float(np.ravel(a)[0]) for a in g.V(np.atleast_1d(qN)))
        S, dS, ddS = (float(np.ravel(a)[0]) for a in g.S(np.atleast_1d(qN)))
        h_r = q[1] - h
        dh_r = dq[1] - dh * dqN
        sigma = D[-1] @ dq
        b = sigma - S
        k2 = -GN
        db = k2 - dS * dqN
        vN = dV * dqN + gamma * dS * b - beta0 * (dqN - V) + rr * (ddS * dqN * b + dS * db)
        ddq = np.zeros(n)
        ddq[2] = vN
        ddq[1] = -kp * h_r - kv * dh_r + dh * vN + ddh * dqN**2
        ddq[0] = -(H[-1] + D[-1, 1] * ddq[1] + D[-1, 2] * ddq[2]) / D[-1, 0]
        return (D @ ddq + H)[: n - 1]

    def rhs(t, x):
        q, dq = x[:n], x[n:]
        D = r.mass_matrix(q)
        H = r.bias(q, dq)
        GN = r.gravity_vector(q)[-1]
        u = control(q, dq, D, H, GN)
        return np.concatenate([dq, np.linalg.solve(D, B @ u - H)])

    def foot_ahead(t, x):
        return r.swing_foot_ahead(x[:n]) - min_ahead

    foot_ahead.terminal = True
    foot_ahead.direction = 1

    def heel_strike(t, x):
        return r.swing_foot_height(x[:n])

    heel_strike.terminal = True
    heel_strike.direction = -1

    def walk(x0, steps):
        x = np.asarray(x0, float)
        t = 0.0
        out = []
        opts = dict(method="DOP853", rtol=RTOL, atol=RTOL)
        for _ in range(steps):
            if foot_ahead(t, x) <= 0:
                a = solve_ivp(rhs, (t, t + 20), x, events=foot_ahead, **opts)
                t, x = a.t[-1], a.y[:, -1]
            b = solve_ivp(rhs, (t, t + 20), x, events=heel_strike, **opts)
            if not b.t_events[0].size:
                raise RuntimeError("scipy baseline: no heel strike")
            t, xm = b.t_events[0][0], b.y_events[0][0]
            imp = impact_map(r, xm[:n], xm[n:])
            x = np.concatenate([imp.q, imp.dq])
            out.append((t, xm))
        return out

    return walk


def main() -> dict:
    r = dw.load_robot("compass_disc")
    g = design_gait(r, step_angle=np.radians(12))  # not timed
    ctrl = PaperController(r, g)
    loop = ClosedLoop(r, ctrl.blocks())
    x0 = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]  # the paper's start from rest
    loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False)  # warm (compiled, cached)

    t0 = time.perf_counter()
    for _ in range(REPEAT):
        tr = loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False)
    t_ours = (time.perf_counter() - t0) / REPEAT
    if len(tr.steps) != STEPS:
        raise RuntimeError(f"our closed loop took {len(tr.steps)} steps ({tr.status})")
    ours_t = np.array([s.t_impact for s in tr.steps])
    ours_x = np.array([s.x_minus for s in tr.steps])

    walk = scipy_walker(r, g, ctrl)
    t0 = time.perf_counter()
    theirs = walk(x0, STEPS)
    t_scipy = time.perf_counter() - t0
    theirs_t = np.array([t for t, _ in theirs])
    theirs_x = np.array([x for _, x in theirs])

    dx = np.abs(ours_x - theirs_x).max()
    dt = np.abs(ours_t - theirs_t).max()
    ratio = t_scipy / t_ours
    met = "MET" if ratio >= TARGET else "NOT MET"
    report(
        f"{STEPS} closed-loop steps of compass_disc (paper's controller) at rtol {RTOL:g}",
        [
            ("discwalker (compiled)", f"{t_ours * 1e3:9.2f} ms"),
            ("scipy solve_ivp (DOP853) + numpy", f"{t_scipy * 1e3:9.2f} ms"),
            ("speed-up", f"{ratio:9.1f}x (target >= {TARGET:g}x: {met})"),
            ("walked time", f"{ours_t[-1]:9.3f} s"),
            ("pre-impact states differ by", f"{dx:.2e} (max abs over {STEPS} steps)"),
            ("impact times differ by", f"{dt:.2e} s"),
        ],
    )
    return {"speedup": ratio, "diff": dx, "dt": dt, "t_ours": t_ours, "t_scipy": t_scipy}


if __name__ == "__main__":
    main()
