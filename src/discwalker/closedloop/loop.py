"""A walker as a compiled hybrid system: plant + controller + validity checks.

:class:`ClosedLoop` packs the plant's parameters, the controller (its model,
gait and gains) and the validity thresholds into the flat data vector of
:mod:`discwalker.closedloop.layout`, loads the generated closed-loop functions of
the robot's structure (``_glue.py``, compiled once per structure and cached
on disk; the sampled controller's time event, ``_sample.py``, only when a
run samples the controller; its sensors and estimator, ``_sense.py``, only
with a sensor suite) and hands both to the generic core
:func:`discwalker.sim.hybrid.simulate`.

Length: about 520 lines: the loop, its checks, and the loaders of the
generated modules it packs the addresses of (one fingerprint names them all).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import checks as chk
from ..control import registry
from ..control.blocks import ControllerBlocks
from ..control.envelope import Envelope
from ..control.startup import FrictionStart
from ..dynamics.codegen import (
    PARAM_LAYOUT,
    load_generated,
    load_kernels,
    source_fingerprint,
    specialize,
)
from ..dynamics.robot import Robot
from ..errors import InputError
from ..impact.plastic import relabel_matrix
from ..sim.hybrid import HybridSystem
from . import layout as L
from .sampling import Sampling
from .schedule import Schedule
from .terrain import Profile, Terrain

_SOURCE = Path(__file__).with_name("_glue.py")
_SAMPLE_SOURCE = Path(__file__).with_name("_sample.py")
_SENSE_SOURCE = Path(__file__).with_name("_sense.py")
_ESTIMATOR_SOURCE = Path(__file__).with_name("_estimator.py")
#: what the generated closed loop is made of (its fingerprint hashes these)
LOOP_SOURCES = ("description", "dynamics", "impact", "gait", "control", "sim", "closedloop")


def loop_fingerprint() -> str:
    """What names the generated closed-loop modules: the sources they come
    from and call (:data:`LOOP_SOURCES`) and the registered controllers
    (:func:`discwalker.control.registry.digest`: another controller, or an
    edit of its law's module, generates anew)."""
    return f"{source_fingerprint(LOOP_SOURCES)}{registry.digest()}"


def _title(structure) -> str:
    """The header of a generated module: the structure and its coordinates."""
    return f"structure {structure.key}, q = {tuple(structure.coordinates)}"


def loop_source(robot: Robot) -> str:
    """The text of the generated closed-loop module of ``robot``'s structure
    (``_glue.py`` specialized: :func:`~discwalker.dynamics.codegen.specialize`)."""
    kern = load_kernels(robot.structure)
    constants = (
        f"NQ = {robot.n}\nNR = {robot.n_shape}\nRS = {robot.shape_slice.start}\n"
        f"HAS_DISC = {robot.has_disc}\nNP = {len(PARAM_LAYOUT)}\nNPTS = {kern.NPOINTS}\n"
        + L.template_constants(robot.n, robot.n_shape, kern.NPOINTS)
        + registry.laws_source()
    )
    return specialize(_SOURCE, _title(robot.structure), constants, [kern])


def load_loop(robot: Robot):
    """The generated closed-loop module (flow, guard, armed, reset, monitor)."""
    st = robot.structure
    load_kernels(st)  # imported by name by the generated module
    name = f"dwloop_{st.key}_{loop_fingerprint()}"
    return load_generated(name, lambda: loop_source(robot), f"the closed loop of {st.key}")


def sampled_source(robot: Robot) -> str:
    """The text of the generated sampled-controller module of ``robot``'s
    structure (``_sample.py`` specialized on :func:`load_loop`'s module)."""
    loop = load_loop(robot)
    constants = f"NQ = {robot.n}\n" + L.template_constants(robot.n, robot.n_shape, loop.NPTS)
    return specialize(
        _SAMPLE_SOURCE,
        _title(robot.structure),
        constants,
        [loop, load_trig(robot), load_kernels(robot.structure)],
    )


def sensing_source(robot: Robot) -> str:
    """The text of the generated sensors-and-estimator module of ``robot``'s
    structure (``_sense.py`` specialized on :func:`load_sampled`'s and
    :func:`load_estimator`'s modules)."""
    sampled = load_sampled(robot)
    constants = f"NQ = {robot.n}\n" + L.template_constants(robot.n, robot.n_shape, sampled.NPTS)
    return specialize(
        _SENSE_SOURCE, _title(robot.structure), constants, [sampled, load_estimator(robot)]
    )


def load_trig(robot: Robot):
    """The generated kernels of ``robot``'s structure that share their
    trigonometry (:mod:`discwalker.closedloop.trig`: ``trig_values`` and the
    ``*_t`` variants of the kernels the EKF evaluates every sample)."""
    from .trig import trig_source

    st = robot.structure
    kern = load_kernels(st)
    name = f"dwtrig_{st.key}_{loop_fingerprint()}"
    return load_generated(
        name,
        lambda: trig_source(Path(kern.__file__).read_text()),
        f"the shared-trigonometry kernels of {st.key}",
    )


def estimator_source(robot: Robot) -> str:
    """The text of the generated state-estimator module of ``robot``'s
    structure (``_estimator.py`` specialized on its kernels)."""
    kern = load_kernels(robot.structure)
    trig = load_trig(robot)
    sl = L.estimator_layout(robot.n).slice("trig")
    slot = sl.stop - sl.start
    if trig.NTRIG > slot:
        raise ValueError(
            f"{robot.structure.key}: {trig.NTRIG} distinct sines and cosines, more than the "
            f"estimator block's trig slot ({slot}): enlarge it (control/_estimator.py)"
        )
    constants = (
        f"NQ = {robot.n}\nNPTS = {kern.NPOINTS}\nHAS_DISC = {robot.has_disc}\n"
        + L.estimator_constants(robot.n)
    )
    return specialize(_ESTIMATOR_SOURCE, _title(robot.structure), constants, [trig, kern])


def load_estimator(robot: Robot):
    """The generated state estimators of ``robot``'s structure (``_estimator.py``:
    ``estimator_update`` and the EKF's prediction, measurements and impact
    reset), imported by :func:`load_sensing`'s module."""
    st = robot.structure
    load_kernels(st)  # imported by name by the generated module
    load_trig(robot)
    name = f"dwest_{st.key}_{loop_fingerprint()}"
    return load_generated(
        name, lambda: estimator_source(robot), f"the state estimators of {st.key}"
    )


def load_sampled(robot: Robot):
    """The generated time event of the sampled controller (``sample``) on
    :func:`load_loop`'s module: apart from it, so that only a run that samples
    the controller compiles it (its sensors and estimator: :func:`load_sensing`)."""
    st = robot.structure
    load_loop(robot)  # imported by name by the generated module
    load_trig(robot)
    name = f"dwsample_{st.key}_{loop_fingerprint()}"
    return load_generated(
        name, lambda: sampled_source(robot), f"the sampled controller of {st.key}"
    )


def load_sensing(robot: Robot):
    """The generated sensors and state estimator (``estimate``) of the sampled
    controller: compiled only for a run with a sensor suite."""
    st = robot.structure
    load_sampled(robot)  # both imported by name by the generated module
    load_estimator(robot)
    name = f"dwsense_{st.key}_{loop_fingerprint()}"
    return load_generated(
        name, lambda: sensing_source(robot), f"the sensors and estimator of {st.key}"
    )


@dataclass(frozen=True)
class Checks:
    """Validity thresholds checked at every accepted point and impact.

    ``min_ahead`` [m]: the impact guard is armed only once the swing foot is
    this far ahead of the stance foot (smaller "steps" are midstance scuffing
    of rigid point-foot legs, which the model ignores); default 1% of the leg.
    ``hip_min`` [m]: fall when the hip is lower above the ground (default
    half a leg).  ``max_step_time`` [s]: fall when no impact comes.
    ``min_dq_N`` [rad/s]: fall when q_N runs backwards.  ``friction``: check
    the Coulomb cone (stance force and impact impulse) with the plant's
    coefficient.  ``normal``: require a positive stance normal force.
    ``limits``: fail when the description's actuator limits are exceeded
    (ignored when the controller saturates instead).  ``scuff_band`` [m]:
    swing-foot clearance is not tracked this close to the stance foot.
    ``liftoff_tol`` [m/s]: the trailing foot must leave faster than ``-tol``.
    """

    min_ahead: float | None = None
    hip_min: float | None = None
    max_step_time: float = 20.0
    min_dq_N: float = -1e-3
    friction: bool = True
    normal: bool = True
    limits: bool = True
    scuff_band: float | None = None
    liftoff_tol: float = 1e-6

    def __post_init__(self):
        for k in ("min_ahead", "hip_min", "scuff_band"):
            chk.optional_real("Checks", k, getattr(self, k), 0.0)
        chk.real("Checks", "max_step_time", self.max_step_time, 0.0, lo_open=True)
        chk.real("Checks", "min_dq_N", self.min_dq_N)
        chk.real("Checks", "liftoff_tol", self.liftoff_tol, 0.0)
        for k in ("friction", "normal", "limits"):
            chk.flag("Checks", k, getattr(self, k))

    def block(self, robot: Robot, saturating: bool) -> np.ndarray:
        """The checks block of the data vector for ``robot``."""
        L_leg = robot.params.leg.length
        C = L.CHECKS
        b = np.zeros(len(C))
        b[C["friction"]] = robot.params.environment.friction
        b[C["min_ahead"]] = 0.01 * L_leg if self.min_ahead is None else self.min_ahead
        b[C["hip_min"]] = 0.5 * L_leg if self.hip_min is None else self.hip_min
        b[C["max_step_time"]] = self.max_step_time
        b[C["check_friction"]] = float(self.friction)
        has_limits = robot.params.limits is not None
        b[C["check_limits"]] = float(self.limits and has_limits and not saturating)
        b[C["scuff_band"]] = 0.1 * L_leg if self.scuff_band is None else self.scuff_band
        b[C["min_dq_N"]] = self.min_dq_N
        b[C["check_normal"]] = float(self.normal)
        b[C["liftoff_tol"]] = self.liftoff_tol
        return b


def limits_block(robot: Robot, saturate: bool) -> np.ndarray:
    """The actuator-limits block of the data vector (:func:`layout.limits_layout`;
    a limit the description does not give is infinite)."""
    lay = L.limits_layout(robot.n - 1)
    b = np.full(len(lay), np.inf)
    b[lay["saturate"]] = float(saturate)
    torque = b[lay.slice("torque")]  # a view
    lim = robot.params.limits
    if lim is not None:
        if lim.max_disc_speed is not None:
            b[lay["max_disc_speed"]] = lim.max_disc_speed
        for i, c in enumerate(robot.coordinates[:-1]):
            if c in lim.torque:
                torque[i] = lim.torque[c]
    if saturate and not np.all(np.isfinite(torque)):
        missing = [c for i, c in enumerate(robot.coordinates[:-1]) if not np.isfinite(torque[i])]
        raise InputError(
            f"saturation needs a torque limit for every actuated coordinate; robot "
            f"{robot.name!r} has none for {', '.join(missing)} (add [limits] torque = {{...}})"
        )
    return b


def motors_block(robot: Robot) -> np.ndarray:
    """The motors block of the data vector (:func:`layout.motors_layout`); an
    actuated coordinate without a motor has no line and no armature."""
    nu = robot.n - 1
    lay = L.motors_layout(nu)
    motors = robot.params.motors
    if not motors:
        raise InputError(
            f"the motor model needs [motors.<coordinate>] tables; robot {robot.name!r} has none"
        )
    b = np.zeros(len(lay))
    b[lay.slice("no_load")] = np.inf
    b[lay.slice("stall")] = np.inf
    for i, c in enumerate(robot.coordinates[:-1]):
        m = motors.get(c)
        if m is not None:
            b[lay["no_load"] + i] = m.no_load_speed
            b[lay["stall"] + i] = m.stall_torque
            b[lay["armature"] + i] = m.armature
    return b


class ClosedLoop:
    """Plant + controller (or none: passive) + checks, ready to simulate.

    ``blocks`` comes from a controller's ``blocks()`` method (see
    :mod:`discwalker.control`); ``None`` means passive (``u = 0``).
    ``sampling``: a :class:`~discwalker.closedloop.sampling.Sampling` (rate,
    delay, sensors) runs the controller at a fixed rate with zero-order hold;
    ``None``: continuous time (the law at every evaluation of the flow).
    ``motors``: apply the description's motor model (``[motors.<coordinate>]``:
    torque-speed lines on the plant's torques, reflected rotor inertias in the
    plant's and the controller's mass matrices), and realize the law's
    commands within the model's motors (the constrained law of
    :mod:`discwalker.control.envelope`: torque-speed lines, torque limits,
    disc-speed range).
    ``startup``: a :class:`~discwalker.control.startup.FrictionStart` (the
    friction-aware start from rest: during the first step(s) the commands are
    realized within the friction cone the controller's model predicts, the
    same constrained law); ``None``: off.
    ``envelope``: the constrained law's limits given in full (instead of
    ``motors``' and ``startup``'s defaults; its ``motors`` must equal
    ``motors``).
    ``schedule``: a :class:`~discwalker.closedloop.schedule.Schedule` (gait
    family members switched at impacts; ``blocks`` must be its initial
    member's); ``None``: one gait for the whole walk.
    """

    def __init__(
        self,
        plant: Robot,
        blocks: ControllerBlocks | None = None,
        *,
        checks: Checks | None = None,
        saturate: bool = False,
        terrain: Terrain | Profile | None = None,
        sampling: Sampling | None = None,
        motors: bool = False,
        startup: FrictionStart | None = None,
        envelope: Envelope | None = None,
        schedule: Schedule | None = None,
    ):
        w = "ClosedLoop"
        chk.instance(w, "plant", plant, Robot, "a Robot", "discwalker.load_robot('compass_disc')")
        if blocks is not None:
            hint = "controller.blocks(), or None for a passive walker"
            chk.instance(w, "blocks", blocks, ControllerBlocks, "a controller's blocks", hint)
        for name, v, kind in (
            ("checks", checks, Checks),
            ("terrain", terrain, (Terrain, Profile)),
            ("sampling", sampling, Sampling),
            ("startup", startup, FrictionStart),
        ):
            if v is not None:
                chk.instance(w, name, v, kind)
        chk.flag(w, "saturate", saturate)
        chk.flag(w, "motors", motors)
        self.plant = plant
        self.startup = startup
        if envelope is None:
            envelope = Envelope(motors=bool(motors), friction=startup)
        elif envelope.motors != bool(motors) or envelope.friction != startup:
            raise InputError(
                "ClosedLoop: the envelope's motors and friction must be the loop's motors "
                "and startup"
            )
        self.envelope = envelope
        self.schedule = schedule
        self.sampling = sampling
        self.motors = motors
        self.blocks = blocks or ControllerBlocks(kind=L.KIND_PASSIVE, model=plant)
        if self.blocks.model.structure != plant.structure:
            raise InputError(
                f"the controller's model ({self.blocks.model.params.topology}) and the plant "
                f"({plant.params.topology}) must have the same structure"
            )
        if schedule is not None and self.blocks.kind != L.KIND_PAPER:
            raise InputError("a gait schedule switches the paper's law (controller 'paper')")
        self.checks = checks or Checks()
        self.saturate = saturate
        self.terrain = terrain or Terrain.flat()
        self.loop = load_loop(plant)
        self._data = self._pack()

    @property
    def profile(self) -> Profile | None:
        """The ground as geometry (a :class:`~discwalker.closedloop.terrain.Profile`
        given as ``terrain``), or ``None`` (footholds or flat ground)."""
        return self.terrain if isinstance(self.terrain, Profile) else None

    @property
    def kind(self) -> str:
        return L.KIND_NAMES[self.blocks.kind]

    def with_checks(self, **changes) -> ClosedLoop:
        """The same closed loop with some checks changed."""
        return ClosedLoop(
            self.plant,
            self.blocks,
            checks=replace(self.checks, **changes),
            saturate=self.saturate,
            terrain=self.terrain,
            sampling=self.sampling,
            motors=self.motors,
            startup=self.startup,
            envelope=self.envelope,
            schedule=self.schedule,
        )

    def armature(self) -> np.ndarray | None:
        """The inertias the loop adds to the plant's mass matrix diagonal (the
        motors' reflected rotor inertias with the motor model; ``n``, zero on
        the unactuated ``q_N``), or ``None`` without the motor model."""
        if not self.motors:
            return None
        b = motors_block(self.plant)
        nu = self.plant.n - 1
        return np.r_[b[L.motors_layout(nu).slice("armature")], 0.0]

    def with_terrain(self, terrain: Terrain | Profile | None) -> ClosedLoop:
        """The same closed loop on other ground (``None``: flat; a
        :class:`~discwalker.closedloop.terrain.Profile`: ground as geometry);
        compiles nothing."""
        new = object.__new__(ClosedLoop)
        new.__dict__.update(self.__dict__)
        new.terrain = terrain or Terrain.flat()
        new._data = new._pack()
        return new

    def _pack(self) -> np.ndarray:
        r = self.plant
        n = r.n
        model = self.blocks.model
        H = L.HEADER
        parts: list[tuple[str, np.ndarray]] = [
            ("plant", r.p),
            ("model", model.p),
            ("relabel", relabel_matrix(r).ravel()),
            ("disc_row", r.disc_row() if r.has_disc else np.zeros(n)),
            ("gait", self.blocks.gait),
            ("ctrl", self.blocks.ctrl),
            ("state", np.zeros(len(L.STATE))),
            ("limits", limits_block(r, self.saturate)),
            ("checks", self.checks.block(r, self.saturate)),
            ("scratch", np.zeros(self.loop.W_LEN)),
            # last: flat ground keeps every offset
            ("terrain", np.zeros(0) if self.profile is not None else self.terrain.block()),
        ]
        if self.sampling is not None:
            parts.append(("sampled", self.sampling.block(r)))
            sensing = self.sampling.sensing
            if sensing is not None:
                rate = self.sampling.rate
                min_ahead = self.checks.block(r, self.saturate)[L.CHECKS["min_ahead"]]
                parts.append(("sensors", sensing.sensor_block(r, rate)))
                parts.append(("estimator", sensing.estimator_block(model, rate, min_ahead)))
        if self.motors:
            parts.append(("motors", motors_block(r)))
        if not self.envelope.empty and self.blocks.kind != L.KIND_PASSIVE:
            parts.append(("envelope", self.envelope.block(model)))
        if self.schedule is not None:
            parts.append(("schedule", None))  # placed where it lands (absolute offsets)
        if self.profile is not None:
            parts.append(("profile", self.profile.block()))
        header = np.zeros(len(H))
        header[H["kind"]] = self.blocks.kind
        header[H["same_model"]] = float(np.array_equal(model.p, r.p))
        optional = "sampled motors envelope sensors estimator schedule profile".split()
        header[[H[slot] for slot in optional]] = -1.0  # absent unless placed below
        header[H["law"]] = self.loop.law.address  # this process's (see layout.HEADER)
        if self.sampling is not None and self.sampling.sensing is not None:
            header[H["estimate"]] = load_sensing(r).estimate.address
        data = [header]
        pos = len(H)
        for slot, arr in parts:
            if slot == "schedule":
                arr = self.schedule.block(pos)
            arr = np.asarray(arr, dtype=np.float64).ravel()
            header[H[slot]] = pos if arr.size else -1
            data.append(arr)
            pos += arr.size
        out = np.concatenate(data)
        out[H["size"]] = out.size
        memo = int(out[H["scratch"]]) + self.loop.W_MEMO + L.memo_layout(n)["t"]
        out[memo] = np.nan  # no memo yet (_glue.py, accel_memo)
        out[int(out[H["state"]]) + L.STATE["sigma_offset"]] = self.blocks.sigma_offset
        return out

    def data(self, t0: float = 0.0, q0=None, state=None) -> np.ndarray:
        """A fresh copy of the data vector (the reset map mutates it), with the
        step clock and disc-angle reference initialized at ``(t0, q0)``, or
        with the controller ``state`` (a vector laid out as :data:`layout.STATE`,
        as returned in ``Trajectory.controller_state``) to resume."""
        d = self._data.copy()
        S = L.STATE
        ost = int(d[L.HEADER["state"]])
        osm = int(d[L.HEADER["sampled"]])
        if osm >= 0:
            d[osm + L.sampled_layout(self.plant.n)["t0"]] = t0
        if state is not None:
            d[ost : ost + len(S)] = state
            return d
        d[ost + S["t_start"]] = t0
        if q0 is not None and self.plant.has_disc:
            d[ost + S["disc_start"]] = float(self.plant.disc_row() @ np.asarray(q0))
        return d

    def hybrid_system(
        self, t0: float = 0.0, q0=None, state=None, switching: bool = False
    ) -> HybridSystem:
        """The generic :class:`~discwalker.sim.hybrid.HybridSystem` with fresh data.

        ``switching``: with the loop's switching function (``_glue.switch``:
        where the shape reference leaves its Bezier for its tangent
        extension and the commanded accelerations jump), so the integration
        steps onto that surface and across it (:mod:`discwalker.sim._hybrid`)
        instead of crawling through the jump; the same walk to the
        tolerance, in fewer steps (the MFPT chain's one-step walks:
        :mod:`discwalker.closedloop.batch`).  Off by default: the walks of
        every other command keep their steps bit for bit."""
        m = self.loop
        nu = self.plant.n - 1
        return HybridSystem(
            flow=m.flow,
            guard=m.guard,
            armed=m.armed,
            reset=m.reset,
            monitor=m.monitor,
            n_state=2 * self.plant.n,
            data=self.data(t0, q0, state),
            n_out=len(L.out_layout(nu, self.plant.n_shape)),
            n_info=len(L.INFO),
            n_stats=len(L.stats_layout(nu)),
            codes=L.CODES,
            sample=None if self.sampling is None else load_sampled(self.plant).sample,
            t_sample=t0,
            switch=m.switch if switching else None,
        )

    def simulate(self, x0, **kwargs):
        """Simulate from ``x0 = (q, dq)``; see :func:`discwalker.closedloop.simulate.simulate`."""
        from .simulate import simulate

        return simulate(self, x0, **kwargs)
