"""The exported controller in the loop: the C library as the sampled controller.

:class:`ExternalLoop` is a :class:`~discwalker.closedloop.loop.ClosedLoop`
(plant, checks, a :class:`~discwalker.closedloop.sampling.Sampling` at the
exported rate) whose controller at each sample is an external C function
called through its address: ``dw_host_step`` of the host build (the
exported library, in-process) or ``dw_host_sil_step`` (the robot end of the
UDP link, :mod:`.sil`).  The sample body (``_external.py``, generated
per structure and cached like the closed loop's own) makes what the robot
reads from the state, the joints' angles in leg A's labels and the stance
foot's contact switch, calls the function, and holds its torques; the rigid
engine calls it as its time event, the MuJoCo engine from its per-sample
kernel (:func:`~discwalker.closedloop.mujoco_engine.load_sample_kernels`
with ``sampled=``).  Everything else (plant, impact, checks, step records,
the :class:`~discwalker.closedloop.trajectory.Trajectory`) is the engines'.

The contact switch is the engine's own touchdown: the rigid model's impact,
MuJoCo's first sample with the swing foot's contact force.  The exported
controller ends a step at the first sample whose swing-foot switch is
closed with that foot ahead of the stance foot; its step clock and the
disc-speed regulation therefore start at that sample, as MuJoCo's
bookkeeping does (the rigid model's reset stamps the exact impact instant).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ..closedloop import layout as L
from ..closedloop.loop import ClosedLoop, load_loop, load_sampled, loop_fingerprint
from ..closedloop.simulate import simulate as simulate_rigid
from ..dynamics.codegen import load_generated, source_fingerprint, specialize
from ..errors import InputError
from ..impact.plastic import relabel_matrix

_SOURCE = Path(__file__).with_name("_external.py")


def external_source(robot) -> str:
    """The text of the generated external sample body of ``robot``'s
    structure (``_external.py`` specialized on :func:`load_loop`'s module)."""
    loop = load_loop(robot)
    constants = f"NQ = {robot.n}\nNR = {robot.n_shape}\n" + L.template_constants(
        robot.n, robot.n_shape, loop.NPTS
    )
    title = f"structure {robot.structure.key}, q = {tuple(robot.structure.coordinates)}"
    return specialize(_SOURCE, title, constants, [loop, load_sampled(robot)])


def load_external(robot):
    """The generated external sample body of ``robot``'s structure."""
    st = robot.structure
    load_loop(robot)  # imported by name by the generated module
    load_sampled(robot)
    name = f"dwext_{st.key}_{loop_fingerprint()}{source_fingerprint(('export',))}"
    return load_generated(
        name, lambda: external_source(robot), f"the external controller's sample of {st.key}"
    )


def joints_of(robot, x, stance: int = 0) -> np.ndarray:
    """The robot's joint angles and IMU pitch, then their rates (leg A's
    labels), of the state ``x = (q, dq)`` in the labels of stance leg
    ``stance`` (0: A, 1: B)."""
    x = np.asarray(x, dtype=float)
    n = robot.n
    if stance == 0:
        return x.copy()
    R = relabel_matrix(robot)
    return np.concatenate([R @ x[:n], R @ x[n:]])


class ExternalLoop(ClosedLoop):
    """``loop`` with its sampled controller replaced by the C function
    ``function`` of the host build ``library`` (``"dw_host_step"`` or
    ``"dw_host_sil_step"``) on the harness state ``host``
    (:meth:`~discwalker.export.host.HostLibrary.new_host`, kept alive here).

    ``loop`` must be sampled (its rate the exported one) with neither delay
    nor noise (the latency and the sensors are the harness's and the
    library's).  A ``loop`` with a sensor suite (``Sampling.sensing``, an
    export with the EKF) reads its sensors as the Python loop does (the same
    seeded readings) and runs its own estimator beside the library's on them:
    :meth:`estimates` says how far the two estimates were apart."""

    def __init__(self, loop: ClosedLoop, library, host: np.ndarray, function: str = "dw_host_step"):
        s = loop.sampling
        if s is None:
            raise InputError("the external controller runs in a sampled loop (give a Sampling)")
        ekf = library.exported.info.get("estimator") == "ekf"
        if ekf != (s.sensing is not None):
            raise InputError(
                "an export with the EKF runs in a loop with its sensor suite "
                "(Sampling(sensing=...)), a filtered-difference export in one without"
            )
        if s.delay_samples or s.noise is not None:
            raise InputError(
                "the external controller brings its own sensors and latency: the loop's "
                "Sampling must have no delay and no noise"
            )
        rate = library.exported.info["rate"]
        if not np.isclose(s.rate, rate, rtol=1e-12):
            raise InputError(
                f"control rate {s.rate:g} Hz: the library was exported for {rate:g} Hz"
            )
        self.__dict__.update(loop.__dict__)
        self.library = library
        self.host = host
        self.function = function
        self.external = load_external(loop.plant)

    def data(self, t0: float = 0.0, q0=None, state=None) -> np.ndarray:
        """The closed loop's data vector with the external block appended."""
        d = super().data(t0, q0, state)
        K = self.external
        ext = np.zeros(K.XB_LEN)
        ext[K.XB_FN] = self.library.address(self.function)
        ext[K.XB_HOST] = self.host.ctypes.data
        out = np.concatenate([d, ext])
        out[L.HEADER["size"]] = out.size
        self._data = out  # the engines walk on this array: estimates() reads it
        return out

    def estimates(self) -> dict:
        """After a walk with the EKF: the largest difference between the
        library's estimate and the loop's own (Python) EKF's on the same
        readings and torques, over the samples where both are in the same
        labels (``x``: of ``(q, dq)``, ``gyro``: of the gyro's bias and filter
        state, ``each``: of each of the estimate's entries), how many samples
        that is (``samples``) and at how many the labels differed
        (``label_differs``: a touchdown seen one sample apart)."""
        K = self.external
        e = self._data[self._data.size - K.XB_LEN :]
        d = e[K.XB_DIFF : K.XB_DIFF + K.NE]
        return {
            "x": float(d[: K.NX].max()),
            "gyro": float(d[K.NX :].max()),
            "each": [float(v) for v in d],
            "samples": int(e[K.XB_DIFF_N]),
            "label_differs": int(e[K.XB_LABEL_DIFF]),
        }

    def hybrid_system(self, t0: float = 0.0, q0=None, state=None, switching: bool = False):
        """The rigid engine's system with the external sample as its time event
        (``switching``: as :meth:`ClosedLoop.hybrid_system`)."""
        sys_ = super().hybrid_system(t0, q0, state, switching=switching)
        return replace(sys_, sample=self.external.sample)

    def simulate(self, x0, **kwargs):
        """Walk on the rigid engine (:func:`discwalker.closedloop.simulate.simulate`)."""
        return simulate_rigid(self, x0, **kwargs)

    def simulate_mujoco(self, x0, engine=None, **kwargs):
        """Walk in MuJoCo (:class:`~discwalker.closedloop.mujoco_engine.MujocoLoop`)."""
        from ..closedloop.mujoco_engine import MujocoEngine, MujocoLoop

        engine = engine or MujocoEngine(control_rate=self.sampling.rate)
        return MujocoLoop(self, engine, sampled=self.external).simulate(x0, **kwargs)
