"""Metrics of a walk, for comparing controllers on the same scenario.

* ``steps_to_converge``: the first step after which the pre-impact state
  (without the disc angle and speed, which the paper's law leaves free)
  changes by less than ``tol`` from step to step for the rest of the walk:
  the walk has settled on a periodic orbit (the nominal one or not).
* ``paper_converged_at``: for the paper's law, the first step from which on
  ``|h_r|, |dh_r| < 1e-3``, ``|c| < 1e-3 rad/s`` and ``|b| < 1e-3 range(S)``.
* actuator effort: positive work ``int sum max(0, u_i dq_i) dt`` [J],
  ``int |u|^2 dt``, peak torque; cost of transport = positive work /
  (m g distance travelled).
* disc drift: absolute disc angle change per step and the trend of the
  mean disc speed over the last steps.
"""

from __future__ import annotations

import numpy as np


def steps_to_converge(tr, robot, tol: float = 1e-4) -> int | None:
    """First step index ``k`` such that all later consecutive pre-impact
    states differ by < ``tol`` (q_d, dq_d excluded); ``None`` if never."""
    if tr.n_steps < 3:
        return None
    n = robot.n
    keep = [i for i, c in enumerate(robot.coordinates) if c != "q_d"]
    X = np.array([np.r_[s.x_minus[:n][keep], s.x_minus[n:][keep]] for s in tr.steps])
    d = np.abs(np.diff(X, axis=0)).max(axis=1)
    bad = np.nonzero(d >= tol)[0]
    if bad.size == 0:
        return 0
    k = int(bad[-1]) + 1
    return k if k < tr.n_steps - 1 else None


def paper_converged_at(tr, robot, s_range: float) -> int | None:
    """First step from which on the paper's thresholds hold (see module doc)."""
    nr = robot.n_shape
    ok = []
    for s in tr.steps:
        y = s.y_minus
        ok.append(
            bool(
                np.all(np.abs(y[: 2 * nr]) < 1e-3)
                and abs(y[2 * nr + 1]) < 1e-3
                and abs(y[2 * nr]) < 1e-3 * s_range
            )
        )
    for k in range(len(ok)):
        if all(ok[k:]):
            return k
    return None


def walk_metrics(tr, robot, nominal_period: float | None = None, last: int = 10) -> dict:
    """Summary numbers of a trajectory (see module docstring)."""
    st = tr.steps
    out = {
        "ok": tr.status.ok,
        "status": tr.status.message,
        "steps": tr.n_steps,
        "steps_to_converge": steps_to_converge(tr, robot),
    }
    if not st:
        return out
    pos = sum(s.positive_work for s in st)
    dist = abs(sum(s.step_length for s in st))
    g = robot.params.environment.gravity
    out.update(
        positive_work=pos,
        positive_work_per_step=pos / len(st),
        int_u2=sum(s.int_u2 for s in st),
        peak_torque=np.max([s.max_torque for s in st], axis=0).tolist(),
        required_friction=max(s.required_friction for s in st),
        cost_of_transport=pos / (robot.total_mass * g * dist) if dist > 0 else float("nan"),
        final_period=st[-1].period,
    )
    if nominal_period:
        out["period_error"] = st[-1].period / nominal_period - 1.0
    if robot.has_disc:
        drow = robot.disc_row()
        th = np.array([drow @ s.x_minus[: robot.n] for s in st])
        md = np.array([s.mean_disc_speed for s in st])
        k = min(last, len(st) - 1)
        out["final_mean_disc_speed"] = float(md[-1])
        out["disc_angle_drift_per_step"] = float((th[-1] - th[-1 - k]) / k) if k else 0.0
        out["disc_speed_drift_per_step"] = (
            float(np.polyfit(np.arange(k + 1), md[-k - 1 :], 1)[0]) if k >= 2 else 0.0
        )
        out["max_disc_speed"] = max(s.max_disc_speed for s in st)
    return out
