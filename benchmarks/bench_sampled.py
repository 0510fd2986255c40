"""Issue benchmark: sampled-data control at 1 kHz (zero-order hold, sample
instants as time events of the hybrid core) vs the continuous closed loop,
same process, side by side: 30 compass_disc steps of the paper's controller
from the paper's rest start at rtol 1e-9, ``record=False``.  Also with the
sensors (encoders 4096, IMU 1e-4 rad, estimator at 50 Hz) and a 2-sample
delay.  Target: sampled <= 2x continuous.
"""

from __future__ import annotations

import numpy as np

import discwalker as dw
from _common import best_time, report
from discwalker.closedloop.loop import ClosedLoop
from discwalker.closedloop.sampling import Noise, Sampling
from discwalker.control.controllers import PaperController
from discwalker.gait.design import design_gait

STEPS = 30
RTOL = 1e-9
TARGET = 2.0


def main() -> dict:
    r = dw.load_robot("compass_disc")
    g = design_gait(r, step_angle=np.radians(12))  # not timed
    blocks = PaperController(r, g).blocks()
    x0 = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]  # the paper's start from rest
    loops = {
        "continuous": ClosedLoop(r, blocks),
        "1 kHz": ClosedLoop(r, blocks, sampling=Sampling(1000.0)),
        "1 kHz + sensors + 2 ms delay": ClosedLoop(
            r,
            blocks,
            sampling=Sampling(1000.0, 0.002, Noise(encoders=4096, imu=1e-4, seed=1)),
        ),
    }
    times, walked = {}, {}
    for name, loop in loops.items():
        tr = loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False)  # warm
        walked[name] = tr.n_steps
        times[name] = best_time(
            lambda loop=loop: loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False),
            repeat=5,
        )
    ratio = times["1 kHz"] / times["continuous"]
    met = "met" if ratio <= TARGET else "NOT met"
    rows = [(f"{k} ({walked[k]} steps)", f"{v * 1e3:9.2f} ms") for k, v in times.items()]
    rows.append(("1 kHz / continuous", f"{ratio:9.2f}x (target <= {TARGET:g}x: {met})"))
    rows.append(
        (
            "with sensors + delay / continuous",
            f"{times['1 kHz + sensors + 2 ms delay'] / times['continuous']:9.2f}x",
        )
    )
    report(f"{STEPS} compass_disc steps, paper's controller, sampled vs continuous", rows)
    return {"ratio": ratio, "times": times}


if __name__ == "__main__":
    main()
