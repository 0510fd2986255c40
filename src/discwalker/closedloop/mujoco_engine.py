"""A second engine: the same controller in MuJoCo's loop, with soft contact.

:func:`simulate_mujoco` runs a :class:`~discwalker.closedloop.loop.ClosedLoop`
(plant + controller blocks + checks) on the MJCF model of its plant
(:func:`discwalker.description.to_mjcf`: planar floating base, sphere feet,
motors) and returns the same :class:`~.trajectory.Trajectory` and
:class:`~.trajectory.StepRecord` s as the rigid engine, so analysis, figures,
the animation, the claims table and the sweeps take its walks unchanged.
There is no impact map and no guard: touchdown, slipping and lift-off are
whatever MuJoCo's contact computes.  State layout as everywhere:
``q = (q_d, q_r..., q_N)``, ``x = (q, dq)``.

**The loop.**  The controller runs at a fixed ``control_rate`` (default
1 kHz) with zero-order hold: at each sample the compiled kernel
(``_mujoco.py``, generated per structure and cached like the rigid closed
loop)

1. decodes the ground reaction on each foot from MuJoCo's contacts (the
   decoding of ``mj_contactForce``, elliptic or pyramidal cone) in the slope
   frame ``(F_t, F_n)``; MuJoCo computes them at the start of its last time
   step, so they lag the state by one MuJoCo step;
2. maps MuJoCo's hinges to our labels: ``q = q_mj`` while ``leg_a`` stands,
   ``q = Delta_q q_mj`` while ``leg_b`` does (``Delta_q`` =
   :func:`discwalker.impact.relabel_matrix`), the same for ``dq``;
3. **label switch**: at the first sample at which the swing foot has contact
   with a positive normal force while it is more than ``Checks.min_ahead``
   ahead of the stance foot (the rigid guard's arming rule) the step ends: the
   step bookkeeping of the rigid reset (:func:`step_bookkeeping` in the
   kernel: mean disc speed of the step, disc-speed regulation of the momentum
   offset, new step clock and disc reference, step count) is applied, the
   labels swap and the controller is evaluated in the new labels at this same
   sample.  The controller therefore sees velocities in the middle of the
   soft impact: expect a one-sample torque spike at each touchdown (in
   ``StepRecord.max_torque``) and a nonzero mean disc speed (a slow drift of
   the disc angle), which disc-speed regulation removes;
4. **midstance band**: the rigid model ignores the swing foot near the stance
   foot (``Checks.scuff_band``, 10 % of the leg: the gait's clearance is zero
   where the legs cross).  The same convention here: once the swing foot has
   left the ground after a touchdown (no contact, above the ground line), its
   contact is switched off (``geom_contype = 0``) while it is within
   ``scuff_band`` of the stance foot along the ground, and on again outside.
   Before lift-off (the trailing foot still on the ground, or resting on the
   ground line at a start from rest) it is never switched off.
   ``band_filter=False`` drops the rule (the walker then "steps" at midstance
   and fails);
5. evaluates the closed loop's own controller (``accel`` of the generated
   closed-loop module: the same compiled law, saturation and model as the
   rigid engine) and sends ``tau = Delta_q^T (u, 0)`` to the motors (MuJoCo's
   clamping is off: limits are checked, or saturated, on ``u`` as in the rigid
   engine).  With a ``sampled`` block (:class:`~.sampling.Sampling`: rate,
   delay, sensors) the kernel first calls the rigid engine's own sample body
   (``sampled_control``: measurements, velocity estimator, law, delay line),
   and ``accel`` returns the held torque; at the label switch it calls the
   rigid reset's ``hold_through_impact`` (held and queued commands relabeled,
   the estimator told by the contact signal).  The sampled rate must equal
   ``control_rate``.  With the motor model ``accel`` clips the held torque to
   the torque-speed lines at the sample's joint speeds (held over the
   period; the rigid engine clips continuously) and the rotor inertias are
   MuJoCo's ``armature`` on the physical hinges;
6. accumulates the step statistics and checks the walk.

**Records.**  ``x_minus``: the last sample before the touchdown sample (old
labels); ``x_plus``: the touchdown sample in the new labels; ``impulse``:
the striking foot's ``int (F_t, F_n) dt`` over double support (touchdown to
the trailing foot's lift-off); ``liftoff_velocity``: the trailing foot's
normal velocity at the first sample without its contact; ``step_length``:
the distance between the feet along the ground at touchdown;
``required_friction``: the largest ``|F_t| / F_n`` of the stance foot over
the step, counted where ``F_n`` exceeds 2 % of the weight (MuJoCo's contact
never leaves its cone: a foot that would need more slides, and
``slip`` reports it).  Touchdown times are quantized to the control period.
The dense series has one point per control sample (two at a touchdown, in
the old and the new labels); ``stance_x``/``stance_z`` follow the stance
foot's actual position, sliding included.

**Failures** (``WalkStatus.code``): the rigid engine's 33 (hip too low),
34 (q_N runs backwards), 35 (no touchdown in the maximum step time), 36/37
(limits), the controller's 11/12, and this engine's :data:`CODES`: the stance
foot slides more than ``slip`` [m] from where it landed, the stance foot is
off the ground longer than ``liftoff_time`` [s], a non-finite state.  The
foot position is the sphere's centre, which also moves by rolling (about
``foot_radius`` x the leg's swing angle, 1.3 mm per step for
``compass_disc``, well inside the default 5 mm).
The rigid engine judges ``q_N``'s rate after its impact map; here the impact
takes MuJoCo's contact a few milliseconds, and the touchdown sample sees the
new stance leg still turning with the striking leg's velocity (for
``rabbit_disc`` on its orbit ``dq_N = -0.09`` rad/s at that sample, +0.24
rad/s one sample later, at the trailing foot's lift-off;
``tests/test_mujoco_kneed.py``).  So from a touchdown until the trailing
foot's lift-off (the end of the soft impact, ``MujocoSamples.liftoff``), for
less than ``impact_time`` [s], ``q_N`` running backwards is not a fall (34);
before the first touchdown and after each lift-off it is checked at every
sample.

**Layout surface.**  The kernel reads the closed loop's data vector only
through names, bound once in one block at the top of ``_mujoco.py``: the
header slots ``H_PLANT``, ``H_MODEL``, ``H_KIND``, ``H_CTRL``, ``H_STATE``,
``H_CHECKS``, ``H_LIMITS``, ``H_SCRATCH``, ``H_DISCROW``, the controller
state ``ST_*``, the checks ``C_MIN_AHEAD``, ``C_SCUFF_BAND``, ``C_HIP_MIN``,
``C_MIN_DQN``, ``C_MAX_STEP_TIME``, ``C_CHECK_LIMITS``, the rigid failure
codes ``FAIL_*`` (33-37) and the regulation entries of the controller block
(via :func:`discwalker.control._kernels.gains_offsets`); the controller's
outputs come from the closed-loop module's ``W_U``, ``W_Y`` and ``accel``.
On the Python side only :func:`_state_block` and the messages of
:data:`discwalker.closedloop.layout.CODES` touch the layout.

Length: about 510 lines: the engine's Python loop (samples, steps, the push,
the interrupt flag) and its records are one function over one set of
kernel offsets; splitting it would pass a dozen of them around.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..description.mjcf import MujocoSettings, hip_bodies, to_mjcf
from ..description.params import PARAM_NAMES, check_number
from ..dynamics.codegen import load_generated, load_kernels, specialize
from ..dynamics.structure import POINT_NAMES
from ..errors import InputError
from ..impact.plastic import relabel_matrix
from ..interrupts import Interrupted, catching
from ..sim.hybrid import INTERRUPTED
from . import layout as L
from .loop import load_loop, load_sampled, loop_fingerprint, motors_block
from .trajectory import StepRecord, Trajectory, WalkStatus

_SOURCE = Path(__file__).with_name("_mujoco.py")

#: failure codes of this engine (the kernel's ``FAIL_*``) and their messages
CODES = {
    41: "the stance foot slipped along the ground (MuJoCo)",
    42: "the stance foot left the ground (MuJoCo)",
    43: "MuJoCo's state became non-finite",
}

MUJOCO_REQUIREMENT = "mujoco>=4.0.1"


def require_mujoco(what: str = "option 'engine' = 'mujoco'"):
    """Import and return ``mujoco``, or raise a one-line :class:`InputError`."""
    try:
        import mujoco
    except Exception as exc:  # noqa: BLE001 - any import failure means "not usable"
        raise InputError(
            f"{what}: the mujoco package cannot be imported ({exc}); allowed: engine = "
            f"rigid, or install {MUJOCO_REQUIREMENT}"
        ) from None
    return mujoco


def sample_kernels_source(robot, sampled=None) -> str:
    """The text of the generated per-sample kernel module of ``robot``'s
    structure (``_mujoco.py`` specialized; ``sampled``: :func:`load_sample_kernels`)."""
    st = robot.structure
    loop = load_loop(robot)
    sampled = sampled or load_sampled(robot)
    kern = load_kernels(st)
    values = dict(NQ=robot.n, NR=robot.n_shape, HAS_DISC=robot.has_disc, NPTS=kern.NPOINTS)
    values.update(NP=len(PARAM_NAMES), I_SWING=POINT_NAMES.index("swing_foot"))
    values.update(I_HIP=POINT_NAMES.index("hip"), P_DISC_INERTIA=PARAM_NAMES.index("disc_inertia"))
    constants = "".join(f"{k} = {v}\n" for k, v in values.items())
    title = f"structure {st.key}, q = {tuple(st.coordinates)}"
    return specialize(_SOURCE, title, constants, [loop, sampled, kern])


def load_sample_kernels(robot, sampled=None):
    """The generated per-sample kernel module of ``robot``'s structure;
    ``sampled``: the module of its ``sampled_control`` (default the rigid
    engine's; :mod:`discwalker.export.inloop` brings its own)."""
    st = robot.structure
    for load in (load_loop, load_sampled):  # the generated module imports them by name
        load(robot)
    tag = "" if sampled is None else "_" + sampled.__name__
    name = f"dwmj_{st.key}_{loop_fingerprint()}{tag}"
    return load_generated(
        name,
        lambda: sample_kernels_source(robot, sampled),
        f"the MuJoCo control sample of {st.key}",
    )


@dataclass(frozen=True)
class MujocoEngine:
    """How the closed loop runs in MuJoCo (see the module docstring).

    ``settings``: MuJoCo's time step, integrator and contact parameters
    (:class:`~discwalker.description.mjcf.MujocoSettings`); ``control_rate``
    [Hz]: the controller's sample rate, a whole number of MuJoCo steps per
    sample; ``slip`` [m]: the stance foot may slide this far from where it
    landed; ``liftoff_time`` [s]: the stance foot may be off the ground this
    long; ``band_filter``: the midstance rule (module docstring, item 4);
    ``impact_time`` [s]: from a touchdown until the trailing foot's lift-off,
    for less than this long, ``q_N`` running backwards is not a fall (module
    docstring, **Failures**; 0: judged at every sample).
    """

    settings: MujocoSettings = field(default_factory=MujocoSettings)
    control_rate: float = 1000.0
    slip: float = 0.005
    liftoff_time: float = 0.02
    band_filter: bool = True
    impact_time: float = 0.02

    def __post_init__(self) -> None:
        rate = check_number("control_rate", self.control_rate, "Hz", gt=0)
        n = 1.0 / (rate * self.settings.timestep)
        if round(n) < 1 or abs(n - round(n)) > 1e-6 * n:
            raise InputError(
                f"control_rate = {rate:g} Hz: the control period must be a whole number (>= 1) "
                f"of MuJoCo time steps of {self.settings.timestep:g} s"
            )
        check_number("mujoco slip", self.slip, "m", gt=0)
        check_number("mujoco liftoff_time", self.liftoff_time, "s", ge=0)
        check_number("mujoco impact_time", self.impact_time, "s", ge=0)

    @property
    def substeps(self) -> int:
        """MuJoCo steps per control sample."""
        return int(round(1.0 / (self.control_rate * self.settings.timestep)))

    def as_dict(self, params=None) -> dict:
        """Plain dict (trajectory meta, manifests)."""
        return {
            "engine": "mujoco",
            "control_rate": self.control_rate,
            "slip": self.slip,
            "liftoff_time": self.liftoff_time,
            "band_filter": self.band_filter,
            "impact_time": self.impact_time,
            "mujoco": self.settings.as_dict(params),
        }


@dataclass
class MujocoSamples:
    """Per-sample series of the engine that a :class:`Trajectory` does not hold
    (same rows as its series): ground reaction on the swing foot
    ``swing_grf (N, 2)`` [N] and ``filtered (N,)``, whether the swing foot's
    contact was off (midstance band) after that sample; and per step
    ``liftoff``: ``(step, t, x)`` at the trailing foot's lift-off (the end of
    the soft impact: ``x`` in the new labels, the counterpart of the rigid
    model's post-impact state), also kept with ``record=False``."""

    swing_grf: np.ndarray
    filtered: np.ndarray
    liftoff: list = field(default_factory=list)


class MujocoLoop:
    """A :class:`~discwalker.closedloop.loop.ClosedLoop` on MuJoCo: the
    compiled MuJoCo model of its plant, the sample kernel and the engine's
    parameters.  :meth:`simulate` runs a walk; ``samples`` then holds the
    engine's extra series of the last run (``sampled``: :func:`load_sample_kernels`)."""

    def __init__(self, loop, engine: MujocoEngine | None = None, sampled=None):
        mujoco = require_mujoco("the MuJoCo engine")
        self.mujoco = mujoco
        self.loop = loop
        self.engine = engine or MujocoEngine()
        r = loop.plant
        self.kernels = load_sample_kernels(r, sampled)
        prof = loop.profile
        if prof is None and loop.terrain.heights.size:
            raise InputError(
                "the MuJoCo engine needs the ground as geometry: the foothold model (one "
                "height per landing) is the rigid engine's; give --terrain edge=..., tiles=... "
                "or profile=..."
            )
        if prof is not None and abs(float(prof.height(0.0))) > 1e-12:
            raise InputError("terrain profile: the first stance foot (x = 0) must be at z = 0")
        segs = None if prof is None else prof.mjcf_segments()
        xml = to_mjcf(r.params, settings=self.engine.settings, profile=segs)
        self.model = mujoco.MjModel.from_xml_string(xml)
        # limits are checked or saturated on u in our coordinates (module docstring)
        self.model.actuator_ctrllimited[:] = 0
        # an unstable step leaves a non-finite state (failure 43) instead of
        # MuJoCo silently resetting the robot to its reference pose
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        m = self.model
        self.qadr = np.array([m.joint(c).qposadr[0] for c in r.coordinates], dtype=np.int64)
        dofs = [m.joint(c).dofadr[0] for c in r.coordinates]
        if list(self.qadr) != dofs or [m.actuator(i).name for i in range(m.nu)] != list(
            r.coordinates[:-1]
        ):
            raise AssertionError("MJCF layout: hinges or motors out of the expected order")
        if loop.sampling is not None and not np.isclose(
            loop.sampling.rate, self.engine.control_rate, rtol=1e-9
        ):
            raise InputError(
                f"control_rate = {self.engine.control_rate:g} Hz of the MuJoCo engine: must be "
                f"the sampled controller's rate {loop.sampling.rate:g} Hz"
            )
        if loop.motors:
            # the motors' reflected rotor inertias on the physical hinges (the
            # rigid model adds them to the diagonal in the current labels: the
            # same while leg_a stands; see docs/sampled-control.md)
            arm = motors_block(r)[L.motors_layout(r.n - 1).slice("armature")]
            for c, a in zip(r.coordinates[:-1], arm, strict=True):
                m.dof_armature[m.joint(c).dofadr[0]] = a
        self.R = np.ascontiguousarray(np.stack([np.eye(r.n), relabel_matrix(r)]))
        # tau = Delta_q^T (u, 0) puts no torque on the unactuated q_N hinge:
        # the relative coordinates do not depend on q_N in either labelling
        if np.any(self.R[:, : r.n - 1, r.n - 1] != 0.0):
            raise AssertionError("relabeling mixes q_N into an actuated coordinate")
        self.samples: MujocoSamples | None = None

    def _engine_parameters(self) -> np.ndarray:
        K, m, r = self.kernels, self.model, self.loop.plant
        ep = np.zeros(K.EP_LEN)
        ep[K.P_H] = 1.0 / self.engine.control_rate
        ep[K.P_SLIP] = self.engine.slip
        ep[K.P_LIFTOFF_TIME] = self.engine.liftoff_time
        ep[K.P_FN_MIN] = 0.02 * r.total_mass * r.params.environment.gravity
        ep[K.P_FOOT_A] = m.geom("foot_a").id
        ep[K.P_FOOT_B] = m.geom("foot_b").id
        ep[K.P_ELLIPTIC] = float(m.opt.cone == self.mujoco.mjtCone.mjCONE_ELLIPTIC)
        ep[K.P_SX] = m.joint("x").qposadr[0]
        ep[K.P_SZ] = m.joint("z").qposadr[0]
        ep[K.P_BAND_RULE] = float(self.engine.band_filter)
        ep[K.P_IMPACT_TIME] = self.engine.impact_time
        return ep

    def _push(self, d, impulse: float, nsub: int) -> None:
        """A horizontal impulse [N s] on the hip as a force over one MuJoCo step,
        then the rest of the control period."""
        mujoco, m = self.mujoco, self.model
        qfrc = np.zeros(m.nv)
        force = np.array([impulse / m.opt.timestep, 0.0, 0.0])
        carrier, child = hip_bodies(self.loop.plant.params)
        hip = d.xpos[m.body(child).id].copy()  # the child's frame origin is the hip
        mujoco.mj_applyFT(m, d, force, np.zeros(3), hip, m.body(carrier).id, qfrc)
        d.qfrc_applied[:] = qfrc
        mujoco.mj_step(m, d)
        d.qfrc_applied[:] = 0.0
        if nsub > 1:
            mujoco.mj_step(m, d, nsub - 1)

    def simulate(
        self,
        x0,
        *,
        steps: int = 10,
        t_end: float | None = None,
        t0: float = 0.0,
        record: bool = True,
        push: float | None = None,
        push_step: int = 2,
        push_phase: float = 0.5,
    ) -> Trajectory:
        """Walk ``steps`` steps (or until ``t_end``) from ``x0 = (q, dq)`` with
        ``leg_a`` as the stance leg and its foot at the origin.

        ``push`` [N s]: a horizontal impulse on the hip at the phase
        ``push_phase`` in ``[0, 1)`` (in time, a fraction of the previous step's
        period; 0.5: half-way) through step ``push_step`` (0-based), applied as
        a force over one MuJoCo step at the first control sample past that time
        (as in :func:`discwalker.analysis.scenarios.run_with_push`, a push
        due after the step has ended is not applied).  Never raises for a failure
        of the robot: the status says why and when it ended; Ctrl-C or SIGTERM
        raises :class:`~discwalker.interrupts.Interrupted` with the walk so far
        in ``partial`` (as the rigid engine does).
        """
        mujoco = self.mujoco
        K, m, r = self.kernels, self.model, self.loop.plant
        n = r.n
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (2 * n,):
            raise InputError(
                f"initial state x0 = (q, dq) must have shape ({2 * n},) for coordinates "
                f"{r.coordinates}, got {x0.shape}"
            )
        if steps < 1:
            raise InputError(f"steps = {steps}: must be >= 1")
        if not (0.0 <= push_phase < 1.0):
            raise InputError(
                f"push phase = {push_phase!r}: must be in [0, 1) (a fraction of a step)"
            )
        for foot in ("foot_a", "foot_b"):
            m.geom_contype[m.geom(foot).id] = 1  # the band rule switches them per run
        d = mujoco.MjData(m)
        d.qpos[self.qadr] = x0[:n]
        d.qvel[self.qadr] = x0[n:]
        mujoco.mj_forward(m, d)
        data = self.loop.data(t0, x0[:n])
        ws = np.zeros(K.WS_LEN)
        ws[K.WS_EP : K.WS_EP + K.EP_LEN] = self._engine_parameters()
        s = r.slope
        ws[K.WS_TN : K.WS_TN + 4] = (np.cos(s), -np.sin(s), np.sin(s), np.cos(s))
        es = ws[K.WS_ES : K.WS_ES + K.E_LEN]  # a view: the kernel updates it
        es[K.E_FIRST] = 1.0
        es[K.E_OFF_SINCE] = -1.0
        rec = np.zeros((8192 if record else 4, K.R_LEN))
        samp = self.loop.sampling
        estimating = samp is not None and samp.sensing is not None
        nsub = self.engine.substeps
        t_stop = np.inf if t_end is None else float(t_end)
        pending: list[dict] = []
        lifted: list[tuple] = []
        t_prev = t0
        code = 0
        step, sample, contype, qadr, R = mujoco.mj_step, K.sample, m.geom_contype, self.qadr, self.R
        E_ROWS, TOUCHDOWN, LIFTOFF = K.E_ROWS, K.EV_TOUCHDOWN, K.EV_LIFTOFF
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl  # fixed arrays of mjData (views)
        with catching() as interrupted:
            while True:
                t = t0 + d.time
                if record and es[E_ROWS] + 3 > len(rec):
                    rec = np.concatenate([rec, np.zeros_like(rec)])
                c = d.contact
                ev, code = sample(
                    t, qpos, qvel, ctrl, contype, d.ncon, c.geom, c.frame, c.efc_address,
                    c.friction, d.efc_force, qadr, R, data, ws, rec, record,
                )  # fmt: skip
                if ev:
                    if ev == TOUCHDOWN:
                        pending.append(_step_fields(K, es, len(pending), t_prev, t, n, estimating))
                        t_prev = t
                    elif ev == LIFTOFF and pending:
                        pending[-1]["impulse"] = np.array([es[K.E_IMP_T], es[K.E_IMP_N]])
                        pending[-1]["liftoff_velocity"] = float(es[K.E_VTRAIL])
                        lifted.append((len(pending) - 1, t, ws[K.WS_X : K.WS_X + 2 * n].copy()))
                    if len(pending) >= steps:
                        break
                if code or t >= t_stop:
                    break
                if interrupted.signum is not None:  # Ctrl-C, SIGTERM: stop, say so
                    code = INTERRUPTED
                    break
                if push is not None and len(pending) == push_step >= 1:
                    if t - t_prev >= push_phase * pending[-1]["period"]:
                        self._push(d, push, nsub)
                        push = None
                        continue
                step(m, d, nsub)
        ne = len(pending)
        if code == 0:
            reason = f"walked {ne} step(s)" if ne >= steps else f"reached t_end after {ne} step(s)"
        elif code == INTERRUPTED:
            reason = "interrupted"
        else:
            reason = CODES.get(code) or L.CODES.get(code, f"failure code {code}")
        status = WalkStatus(
            ok=code == 0, reason=reason, t=float(t), step=ne if code else ne - 1, code=int(code)
        )
        k = int(es[K.E_ROWS]) if record else 0
        rr = rec[:k]
        self.samples = MujocoSamples(
            swing_grf=rr[:, [K.R_SW_FT, K.R_SW_FN]].copy(),
            filtered=rr[:, K.R_FILTERED] > 0,
            liftoff=lifted,
        )
        tr = Trajectory(
            coordinates=r.coordinates,
            t=rr[:, K.R_T].copy(),
            q=rr[:, K.R_X : K.R_X + n].copy(),
            dq=rr[:, K.R_X + n : K.R_X + 2 * n].copy(),
            u=rr[:, K.R_U : K.R_U + n - 1].copy(),
            grf=rr[:, [K.R_FT, K.R_FN]].copy(),
            saturated=rr[:, K.R_SAT] > 0,
            y=rr[:, K.R_Y : K.R_Y + K.NY].copy(),
            swing_height=rr[:, K.R_HEIGHT].copy(),
            swing_ahead=rr[:, K.R_AHEAD].copy(),
            step_index=rr[:, K.R_STEP].astype(int),
            stance_x=rr[:, K.R_SX].copy(),
            stance_z=rr[:, K.R_SZ].copy(),
            steps=[StepRecord(**p) for p in pending],
            status=status,
            x_final=ws[K.WS_X : K.WS_X + 2 * n].copy(),
            controller=self.loop.kind,
            meta={"robot": r.name, **self.engine.as_dict(r.params)},
            controller_state=_state_block(data).copy(),
            estimation_error=rr[:, K.R_EST : K.R_EST + 2 * n].copy() if estimating else None,
        )
        if interrupted:
            raise Interrupted(interrupted.signum, partial=tr)
        return tr


def _state_block(data: np.ndarray) -> np.ndarray:
    """The controller's step state in the data vector (a view)."""
    o = int(data[L.HEADER["state"]])
    return data[o : o + len(L.STATE)]


def _step_fields(
    K, es, index: int, t_start: float, t: float, n: int, estimating: bool = False
) -> dict:
    """The fields of the :class:`StepRecord` of the step that ended at ``t``
    (impulse and lift-off velocity follow at the trailing foot's lift-off)."""
    S = es[K.E_STATS_DONE : K.E_STATS_DONE + K.S_LEN]
    nu = n - 1
    est = {}
    if estimating:
        count = S[K.S_EST_N]
        sq = S[K.S_EST_SQ : K.S_EST_SQ + 2 * n]
        mx = S[K.S_EST_MAX : K.S_EST_MAX + 2 * n]
        est = {
            "estimation_rms": np.sqrt(sq / count) if count > 0 else np.full(2 * n, np.nan),
            "estimation_max": mx.copy() if count > 0 else np.full(2 * n, np.nan),
        }
    return dict(
        **est,
        index=index,
        t_start=float(t_start),
        t_impact=float(t),
        period=float(t - t_start),
        x_minus=es[K.E_X_MINUS : K.E_X_MINUS + 2 * n].copy(),
        x_plus=es[K.E_X_PLUS : K.E_X_PLUS + 2 * n].copy(),
        impulse=np.full(2, np.nan),
        step_length=float(es[K.E_STEP_LENGTH]),
        mean_disc_speed=float(es[K.E_INFO]) if K.HAS_DISC else float("nan"),
        max_torque=S[K.S_MAX_U : K.S_MAX_U + nu].copy(),
        required_friction=float(S[K.S_MAX_MU]),
        min_normal_force=float(S[K.S_MIN_FN]),
        liftoff_velocity=float("nan"),
        int_u2=float(S[K.S_INT_U2]),
        positive_work=float(S[K.S_POS_WORK]),
        abs_work=float(S[K.S_ABS_WORK]),
        max_dq_d=float(S[K.S_MAX_DQD]),
        max_disc_speed=float(S[K.S_MAX_DISC]),
        min_clearance=float(S[K.S_MIN_CLEAR]),
        saturated_time=float(S[K.S_SAT_TIME]),
        int_u2_each=S[K.S_INT_U2_EACH : K.S_INT_U2_EACH + nu].copy(),
        sigma_offset=float(es[K.E_INFO + 1]),
        y_minus=es[K.E_Y_MINUS : K.E_Y_MINUS + K.NY].copy(),
    )


def simulate_mujoco(
    loop,
    x0,
    *,
    steps: int = 10,
    t_end: float | None = None,
    t0: float = 0.0,
    record: bool = True,
    engine: MujocoEngine | None = None,
    push: float | None = None,
    push_step: int = 2,
    push_phase: float = 0.5,
) -> Trajectory:
    """Walk ``loop`` (a :class:`~discwalker.closedloop.loop.ClosedLoop`) in
    MuJoCo from ``x0 = (q, dq)``; see :meth:`MujocoLoop.simulate`."""
    return MujocoLoop(loop, engine).simulate(
        x0,
        steps=steps,
        t_end=t_end,
        t0=t0,
        record=record,
        push=push,
        push_step=push_step,
        push_phase=push_phase,
    )
