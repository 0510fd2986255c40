"""The checks of an exported controller against the compiled Python one.

Shared by ``tests/test_export.py``, ``docs/make_export.py`` and
``benchmarks/bench_export.py``, so the numbers on the page are the tests':

* :func:`seeded_states` -- states around a gait;
* :func:`python_law` -- the closed loop's compiled ``control_law`` at them;
* :func:`law_errors` -- the exported law (double and float) against it;
* :func:`in_loop` -- a walk of the Python sampled controller next to the
  same walk with the exported library in the loop;
* :func:`pre_impact_difference` -- how far two walks' pre-impact states are.
"""

from __future__ import annotations

import numpy as np

from .exporter import export_controller
from .host import build_host


def seeded_states(m, g, count: int, seed: int = 0):
    """``(t, q, dq)`` of ``count`` seeded states around the gait ``g`` of
    the model ``m``: ``q_N`` over the step and 0.1 rad past each end, the
    shape near its reference (N(0, 0.05) rad), any disc angle in [-3, 3],
    ``dq_N`` in [0.2, 2] rad/s, the other rates N(0, 2), the disc's N(0, 20);
    times over 1.2 periods."""
    rng = np.random.default_rng(seed)
    n = m.n
    qN = rng.uniform(g.q_plus - 0.1, g.q_minus + 0.1, count)
    h = g.shape_ref(qN)[0]
    q = np.zeros((count, n))
    dq = np.zeros((count, n))
    q[:, 0] = rng.uniform(-3, 3, count)
    q[:, m.shape_slice] = h + rng.normal(0, 0.05, h.shape)
    q[:, -1] = qN
    dq[:, :-1] = rng.normal(0, 2, (count, n - 1))
    dq[:, 0] = rng.normal(0, 20, count)
    dq[:, -1] = rng.uniform(0.2, 2, count)
    t = rng.uniform(0, 1.2 * g.period, count)
    return t, q, dq


def binding_states(m, g, count: int, seed: int = 0):
    """:func:`seeded_states` with a quarter of them moved to the edge of the
    disc's speed range (``|dq_d|`` in [330, 390] rad/s: compass_disc's range
    is 360): there the constrained law's motors' lines (the disc's too), the
    friction cone, the disc-speed range and ``q_N``'s advance all bind
    somewhere."""
    t, q, dq = seeded_states(m, g, count, seed)
    rng = np.random.default_rng(seed + 1)
    k = count // 4
    dq[:k, 0] = rng.choice([-1.0, 1.0], k) * rng.uniform(330.0, 390.0, k)
    return t, q, dq


def motor_envelope():
    """The constrained law's limits that ``discwalker export --motors model``
    exports (the closed loop's with the motor model): the motors and the
    friction cone at every step."""
    from ..control.envelope import Envelope
    from ..control.startup import FrictionStart

    return Envelope(motors=True, friction=FrictionStart(steps=1_000_000))


def python_law(
    m,
    controller,
    t,
    q,
    dq,
    t_start: float = 0.0,
    sigma_offset: float = 0.0,
    motors: bool = False,
    startup=None,
    limited: bool = False,
):
    """The closed loop's compiled ``control_law`` at each state (the model
    as plant, no saturation): ``(codes, u)``; with ``motors`` (the motor
    model) and ``startup`` (a :class:`~discwalker.control.startup.FrictionStart`)
    the constrained law's, and with ``limited`` also the bits of the limits
    that bound at each state: ``(codes, u, bits)``."""
    from ..closedloop import layout as L
    from ..closedloop.loop import ClosedLoop

    loop = ClosedLoop(m, controller.blocks(), motors=motors, startup=startup)
    lm = loop.loop
    data = loop.data()
    ost = int(data[L.HEADER["state"]])
    data[ost + L.STATE["t_start"]] = t_start
    data[ost + L.STATE["sigma_offset"]] = sigma_offset
    w = int(data[lm.H_SCRATCH])
    codes = np.zeros(len(t), dtype=int)
    u = np.zeros((len(t), m.n - 1))
    bits = np.zeros(len(t), dtype=int)
    for k in range(len(t)):
        codes[k], _ = lm.control_law(t[k], q[k], dq[k], data)
        u[k] = data[w + lm.W_U : w + lm.W_U + m.n - 1]
        bits[k] = int(data[w + lm.W_LIMITED])
    return (codes, u, bits) if limited else (codes, u)


def law_errors(m, g, controller, exported=None, count: int = 10_000, seed: int = 0) -> dict:
    """The exported law against :func:`python_law` at :func:`seeded_states`
    (step clock 0.01 s, momentum offset 0.02): the largest error relative
    to ``max(1 N m, |u|)`` of the double and the float builds, whether the
    codes agree, and the largest ``|u|``."""
    exported = exported or export_controller(controller)
    t, q, dq = seeded_states(m, g, count, seed)
    codes_py, u_py = python_law(m, controller, t, q, dq, 0.01, 0.02)
    out = {"states": count, "max_abs_u": float(np.abs(u_py).max())}
    for precision in ("double", "float"):
        codes, u, _ = build_host(exported, precision).law(q, dq, t, 0.01, 0.02)
        err = np.abs(u - u_py) / np.maximum(1.0, np.abs(u_py))
        out[precision] = float(err.max())
        out[f"{precision}_codes_equal"] = bool(np.array_equal(codes, codes_py))
    out["all_ok"] = bool(np.all(codes_py == 0))
    return out


def in_loop(
    exp,
    m,
    g,
    controller,
    engine: str,
    steps: int,
    mode: str = "angles",
    envelope=None,
    sensing=None,
    external=False,
    precision: str = "double",
):
    """``(Python walk, exported walk)`` of ``controller`` from the start of
    the experiment ``exp`` at 1 kHz on ``engine`` (``"rigid"`` or
    ``"mujoco"``): the Python sampled controller with the filtered-difference
    estimator on exact angles (cut-off 50 Hz, the export's default), and the
    exported library called from the sampled loop (``mode``: ``"angles"``,
    exact, or ``"counts"``, the encoders').  ``envelope``: the motor model's
    (:class:`~discwalker.control.envelope.Envelope` with ``motors``): both
    walk the motor model's plant, the Python loop with its constrained law,
    the library exported with it.  ``sensing``: a sensor suite with the EKF
    (:class:`~discwalker.closedloop.sensing.Sensing`): the Python loop
    estimates the state by its EKF from the suite's seeded readings, the
    library, exported with that EKF, from the same readings (its loop runs
    the Python EKF beside it on them); ``external``: also return the
    :class:`~discwalker.export.inloop.ExternalLoop` (its ``estimates()``);
    ``precision``: the library's build."""
    from ..closedloop.loop import ClosedLoop
    from ..closedloop.mujoco_engine import MujocoEngine, simulate_mujoco
    from ..closedloop.sampling import Noise, Sampling
    from .inloop import ExternalLoop

    x0 = exp.initial_state(m, g)
    lib = build_host(export_controller(controller, envelope=envelope, sensing=sensing), precision)
    checks = exp.checks()
    motors = {}
    if envelope is not None:
        motors = {"motors": envelope.motors, "startup": envelope.friction, "envelope": envelope}
    if sensing is None:
        sampling, base_sampling = Sampling(1000.0, noise=Noise(cutoff=50.0)), Sampling(1000.0)
    else:
        sampling = base_sampling = Sampling(1000.0, sensing=sensing)
    python = ClosedLoop(m, controller.blocks(), checks=checks, sampling=sampling, **motors)
    base = ClosedLoop(m, controller.blocks(), checks=checks, sampling=base_sampling, **motors)
    q0 = None if sensing is None else x0[: m.n]
    ext = ExternalLoop(base, lib, lib.new_host(mode, 0, dq0=x0[m.n :], q0=q0))
    if engine == "rigid":
        out = python.simulate(x0, steps=steps), ext.simulate(x0, steps=steps)
    else:
        ref = simulate_mujoco(python, x0, steps=steps, engine=MujocoEngine(control_rate=1000.0))
        out = ref, ext.simulate_mujoco(x0, steps=steps)
    return (*out, ext) if external else out


def pre_impact_difference(a, b) -> np.ndarray:
    """The largest difference of the pre-impact states, step by step, of two
    walks with the same number of steps."""
    xa = np.array([s.x_minus for s in a.steps])
    xb = np.array([s.x_minus for s in b.steps])
    if xa.shape != xb.shape:
        raise ValueError(f"walks of {len(a.steps)} and {len(b.steps)} steps")
    return np.abs(xa - xb).max(axis=1)


def python_envelope(m, controller, t, q, dq, startup=None, t_start=0.0, sigma_offset=0.0):
    """The constrained law's stage alone in the compiled closed loop (the
    motor model, the model as plant): at each state the law's own ``D``
    (with the motors' armature), ``dh`` (``h_r_ref'``, then 0), ``ddq`` and
    ``u`` (the loop's ``control_law`` with its envelope off), then
    ``within_envelope`` on them.  Returns ``(inputs, (bits, ddq, u))`` with
    ``inputs = (D, dh, ddq, u)``, the arrays :meth:`HostLibrary.envelope` takes."""
    from ..closedloop import layout as L
    from ..closedloop.loop import ClosedLoop
    from ..control.blocks import KIND_HZD
    from ..gait._kernels import disc_ref

    loop = ClosedLoop(m, controller.blocks(), motors=True, startup=startup)
    lm = loop.loop
    data = loop.data()
    ost = int(data[L.HEADER["state"]])
    data[ost + L.STATE["t_start"]] = t_start
    data[ost + L.STATE["sigma_offset"]] = sigma_offset
    h_env = L.HEADER["envelope"]
    oen = int(data[h_env])
    w = int(data[lm.H_SCRATCH])
    n, nu, nr = m.n, m.n - 1, m.n_shape
    pm = data[int(data[lm.H_MODEL]) : int(data[lm.H_MODEL]) + lm.NP]
    kind = int(data[lm.H_KIND])
    hzd_disc = kind == KIND_HZD and m.has_disc
    N = len(t)
    D, dh = np.zeros((N, n, n)), np.zeros((N, nr + 1))
    ddq0, u0 = np.zeros((N, n)), np.zeros((N, nu))
    bits, ddq1, u1 = np.zeros(N, dtype=int), np.zeros((N, n)), np.zeros((N, nu))
    for k in range(N):
        data[h_env] = -1.0
        lm.control_law(t[k], q[k], dq[k], data)
        data[h_env] = oen
        D[k] = data[w + lm.W_D : w + lm.W_D + n * n].reshape(n, n)
        hb = data[w + lm.W_HB : w + lm.W_HB + 3 * nr].copy()
        dh[k, :nr] = hb[nr : 2 * nr]
        if hzd_disc:  # law_map's h_d'(q_N)
            dh[k, nr] = disc_ref(data, int(data[lm.H_GAIT]), q[k, -1])[1]
        ddq0[k] = data[w + lm.W_DDQ : w + lm.W_DDQ + n]
        u0[k] = data[w + lm.W_U : w + lm.W_U + nu]
        a, u = ddq0[k].copy(), u0[k].copy()
        bits[k] = lm.within_envelope(q[k], dq[k], D[k].copy(), pm, data, oen, kind, a, u, hb)
        ddq1[k], u1[k] = a, u
    return (D, dh, ddq0, u0), (bits, ddq1, u1)
