"""Issue benchmark: the MuJoCo engine's real-time factor at 1 kHz control.

30 steps of compass_disc under the paper's controller from the paper's start
from rest (about 21 s of walking), on MuJoCo (soft contact, the controller
sampled at 1 kHz with zero-order hold, default
:class:`discwalker.description.MujocoSettings`: 0.5 ms time step,
implicitfast, solref (0.002 s, 1), elliptic cone) side by side with the
rigid closed loop (DOP853 at rtol 1e-9, continuous control, exact impacts)
in the same process.  Real-time factor = walked time / wall time, best of
several repeats, with and without the dense series; also per process CPU
time (``time.process_time``), which the other processes of a shared machine
disturb less than the wall clock.  Target: MuJoCo >= 50x faster than real
time.  Also splits MuJoCo's time into ``mj_step`` and the rest (the
per-sample kernel and the Python loop)."""

from __future__ import annotations

import time

import numpy as np

import discwalker as dw
from _common import best_time, report
from discwalker.closedloop.loop import ClosedLoop
from discwalker.closedloop.mujoco_engine import MujocoLoop
from discwalker.control.controllers import PaperController
from discwalker.gait.design import design_gait

STEPS = 30
TARGET = 50.0
REPEAT = 5


def best_cpu(func, repeat: int = REPEAT) -> float:
    """Smallest CPU time [s] of this process over ``repeat`` calls."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        func()
        best = min(best, time.process_time() - t0)
    return best


def main() -> dict:
    import mujoco

    r = dw.load_robot("compass_disc")
    g = design_gait(r, step_angle=np.radians(12))  # not timed
    loop = ClosedLoop(r, PaperController(r, g).blocks())
    x0 = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]  # the paper's start from rest
    ml = MujocoLoop(loop)  # not timed: MJCF compile, kernels loaded (compiled, cached)
    ml.simulate(x0, steps=2)
    loop.simulate(x0, steps=2)

    res = {}
    for record in (False, True):
        tr = ml.simulate(x0, steps=STEPS, record=record)
        if tr.n_steps != STEPS:
            raise RuntimeError(f"MuJoCo walk took {tr.n_steps} steps ({tr.status})")
        run = lambda rec=record: ml.simulate(x0, steps=STEPS, record=rec)  # noqa: E731
        res[("mujoco", record)] = (tr.status.t, best_time(run, REPEAT), best_cpu(run))
        tr = loop.simulate(x0, steps=STEPS, record=record)
        run = lambda rec=record: loop.simulate(x0, steps=STEPS, record=rec)  # noqa: E731
        res[("rigid", record)] = (tr.status.t, best_time(run, REPEAT), best_cpu(run))

    # how much of MuJoCo's wall time is MuJoCo itself
    m = ml.model
    d = mujoco.MjData(m)
    d.qpos[ml.qadr] = x0[: r.n]
    n_samples = int(round(res[("mujoco", False)][0] * ml.engine.control_rate))
    nsub = ml.engine.substeps
    t0 = time.process_time()
    for _ in range(n_samples):
        mujoco.mj_step(m, d, nsub)
    t_step = time.process_time() - t0

    rows = []
    for (engine, record), (walked, wall, cpu) in res.items():
        rows.append(
            (
                f"{engine:6s} {'with' if record else 'without'} series",
                f"wall {wall * 1e3:7.1f} ms ({walked / wall:6.1f}x real time), "
                f"CPU {cpu * 1e3:7.1f} ms ({walked / cpu:6.1f}x) for {walked:.2f} s walked",
            )
        )
    walked, wall, cpu = res[("mujoco", False)]
    rtf, rtf_cpu = walked / wall, walked / cpu
    met = "MET" if rtf >= TARGET else "NOT MET"
    rows += [
        (
            "MuJoCo real-time factor",
            f"{rtf:.1f}x wall (target >= {TARGET:g}x: {met}), {rtf_cpu:.1f}x on CPU time",
        ),
        (
            "  of which mj_step",
            f"CPU {t_step * 1e3:.1f} ms ({n_samples} x mj_step(nstep={nsub}), "
            f"{t_step / (n_samples * nsub) * 1e6:.2f} us per MuJoCo step)",
        ),
        (
            "MuJoCo / rigid wall time",
            f"{res[('mujoco', False)][1] / res[('rigid', False)][1]:.2f}",
        ),
    ]
    report(
        f"{STEPS} steps of compass_disc from rest: MuJoCo at 1 kHz control vs the rigid "
        "closed loop",
        rows,
    )
    results = {f"{e}_{rec}": v for (e, rec), v in res.items()}
    return {"rtf": rtf, "rtf_cpu": rtf_cpu, "results": results}


if __name__ == "__main__":
    main()
