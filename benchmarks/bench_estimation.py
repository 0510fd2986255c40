"""Issue benchmark: the model-based estimator (the EKF with the sensor suite)
at 1 kHz against the sampled loop without it (the controller on the exact
state at each sample), same process, side by side: 30 compass_disc steps of
the paper's controller from the nominal orbit and from the paper's rest start
(``bench_sampled``'s: the plain law, no start-up rule) at rtol 1e-9,
``record=False``.
Also the complementary filter and the filtered difference on the same
sensors, and the sampled loop of ``--noise`` (ideal encoders and tilt, the
filtered difference: the sensors and estimator the loop had before).
Target: EKF <= 2x the sampled loop.  Wall time and this process's
CPU time (``time.process_time``), each the best of several repeats, run
alternately.

Where the EKF's time goes (``closedloop/_estimator.py``; perf with a map
of the JIT code, 30 steps, before the work of December 2026 and after):
per sample the sensors (``sense``, five normal draws), the prediction (the
model's flow and the accelerometer's hip kinematics at the estimate),
``A = df/dx`` by forward differences every ``jacobian_every = 8`` samples
(about 1.4 ms of a walk's 54), the covariance ``PHI P PHI^T + Q`` on
``2 n + 2 = 8`` states and six scalar updates.  What was cut, results
unchanged to the last bit: the scalar updates' per-entry divisions were
scalar with mirrored stores (now whole rows, vectorized: 12 % -> 7 % of the
walk), the covariance prediction ran its 8 x 8 loops with run-time trip
counts in a separate function (now inlined, row-wise, the disc's zero
columns skipped), the kernels recomputed the same sines and cosines (a
fifth of the walk: ``closedloop/trig.py`` shares them in the prediction and
the rigid sensors), and the plant's accelerations at each sample were
computed three times (the sensors' normal force, the core's next flow
evaluation, the monitor): now once, memoized.  The scalar updates'
divisions stay (a gain ``K = ph / S`` first rounds differently, and the
loop amplifies round-off into visibly different walks).
"""

from __future__ import annotations

import time

import numpy as np

import discwalker as dw
from _common import best_time, report
from discwalker.app.experiment import Experiment
from discwalker.closedloop.loop import ClosedLoop
from discwalker.closedloop.sampling import Noise, Sampling
from discwalker.closedloop.sensing import Estimator, Sensing

STEPS = 30
RTOL = 1e-9
TARGET = 2.0


def bench(r, blocks, x0, suite, title: str) -> dict:
    """The loops side by side from ``x0``; prints the table, returns the ratios."""

    def sensing(kind):
        return Sampling(1000.0, sensing=Sensing(suite, Estimator(kind), seed=1))

    noise = Noise(encoders=4096, imu=1e-4, seed=1)  # the sensors and estimator of --noise
    loops = {
        "1 kHz, exact state": ClosedLoop(r, blocks, sampling=Sampling(1000.0)),
        "1 kHz, --noise": ClosedLoop(r, blocks, sampling=Sampling(1000.0, noise=noise)),
        "1 kHz, sensors + EKF": ClosedLoop(r, blocks, sampling=sensing("ekf")),
        "1 kHz, sensors + complementary": ClosedLoop(r, blocks, sampling=sensing("complementary")),
        "1 kHz, sensors + difference": ClosedLoop(r, blocks, sampling=sensing("difference")),
    }
    times, cpu, walked = {}, {}, {}
    for name, loop in loops.items():
        tr = loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False)  # warm
        walked[name] = tr.n_steps
        times[name] = cpu[name] = float("inf")
    for _ in range(5):  # alternately, so that a burst of load hits all alike
        for name, loop in loops.items():

            def run(loop=loop):
                loop.simulate(x0, steps=STEPS, rtol=RTOL, atol=RTOL, record=False)

            times[name] = min(times[name], best_time(run, repeat=1))
            c0 = time.process_time()
            run()
            cpu[name] = min(cpu[name], time.process_time() - c0)
    base = "1 kHz, exact state"
    ekf = "1 kHz, sensors + EKF"
    ratio = times[ekf] / times[base]
    ratio_cpu = cpu[ekf] / cpu[base]
    rows = [
        (f"{k} ({walked[k]} steps)", f"wall {v * 1e3:9.2f} ms, CPU {cpu[k] * 1e3:9.2f} ms")
        for k, v in times.items()
    ]
    for k in loops:
        if k != base:
            rows.append(
                (
                    f"{k} / exact",
                    f"{times[k] / times[base]:9.2f}x wall, {cpu[k] / cpu[base]:9.2f}x CPU",
                )
            )
    met = "met" if ratio <= TARGET else "NOT met"
    rows.append(("EKF / exact", f"{ratio:9.2f}x wall (target <= {TARGET:g}x: {met})"))
    rows.append(("EKF / exact", f"{ratio_cpu:9.2f}x CPU (target <= {TARGET:g}x)"))
    cf = "1 kHz, sensors + complementary"
    rows.append(("EKF / complementary, same sensors", f"{cpu[ekf] / cpu[cf]:9.2f}x CPU"))
    report(f"{STEPS} compass_disc steps {title}, paper's controller at 1 kHz", rows)
    return {"ratio": ratio, "ratio_cpu": ratio_cpu, "times": times, "cpu": cpu}


def main() -> dict:
    e = Experiment.from_values({"from_orbit": True})
    r = dw.load_robot("compass_disc")
    g = e.gait(r)  # the shipped reference gait: not timed
    blocks = e.controller(r, g).blocks()
    suite = r.params.sensors
    rest = np.r_[0.0, np.radians(-20), np.radians(-10), 0, 0, 0]  # bench_sampled's start
    return {
        "orbit": bench(r, blocks, e.initial_state(r, g), suite, "from the orbit"),
        "rest": bench(r, blocks, rest, suite, "from the paper's rest start (as bench_sampled)"),
    }


if __name__ == "__main__":
    main()
