"""Sensing as a robot does: the sensor suite and the state estimator of a
sampled controller (the ``sensors`` and ``estimator`` blocks of the data vector).

:class:`Sensing` holds what the robot carries (a
:class:`~discwalker.description.sensors.SensorSuite`, from the robot file's
``[sensors]`` section or an experiment's ``sensors`` option), the
:class:`Estimator` that turns its readings into the state the law sees, and
the seed of the noise.  It rides on a :class:`~.sampling.Sampling` (its
``sensing`` field; the sensors are read at the control rate and the
commands go through the same delay line).  At each sample
(``_sample.tmpl``, ``sense_and_estimate``):

1. the engine gives the true quantities the sensors see: the plant's state,
   the IMU point's (the hip's) world velocity and the normal force on each
   foot (the rigid engine from its model: ``J_hip dq``, the stance reaction
   under the held torques; MuJoCo from its state and contact forces);
2. :func:`discwalker.control._sensors.sense` reads the encoders, gyro,
   accelerometer, tilt output and contact switches (seeded noise);
3. the estimator (``estimator_update`` of ``_estimator.tmpl``) detects a
   touchdown from the swing foot's switch (the foot it believes is swinging,
   armed once its estimate puts that foot ``min_ahead`` ahead), switches its
   labels there (for the EKF: the impact map as its reset) and updates its
   estimate, which the law then sees;
4. the estimate's error against the true state is kept for the walk's
   records (per step: RMS and largest, per coordinate).

Without contact switches the estimator is told of a touchdown at the first
sample after it (the plant's own contact signal, as with ``noise``).  The
estimator's labels may lag the plant's by the detection delay: its law's
torques are then mapped to the plant's labels (the same physical motors).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from ..control import _estimator as E
from ..control import _sensors as S
from ..description.sensors import SensorSuite
from ..errors import InputError

#: the estimators (``estimator`` option)
ESTIMATORS = tuple(E.ESTIMATOR_KINDS)

#: estimator settings: unit, meaning (``--estimator ekf,q_acc=...``)
ESTIMATOR_INFO = {
    "cutoff": ("Hz", "difference: cut-off of the filtered differences (default 50)"),
    "crossover": ("Hz", "complementary filter's corner frequency (default 0.2)"),
    "q_acc": (
        "rad^2/s^3",
        "EKF: intensity of the white accelerations that the model misses (default: 1 with a "
        "gyro, 0.01 without one, when the model carries the velocities)",
    ),
    "q_acc_start": (
        "rad^2/s^3",
        "EKF: the process noise from the start to the first detected touchdown, before any "
        "impact (default: q_acc with a gyro, 5e-4 (at most q_acc) without one)",
    ),
    "bias_std": (
        "rad/s",
        "EKF: prior standard deviation of the gyro bias (default 0.02: the 1 deg/s zero-rate "
        "offset of an uncalibrated consumer MEMS gyro)",
    ),
    "acc_model_std": (
        "m/s^2",
        "EKF: accelerometer model error, the mean over a period read as the value at its "
        "end (default 0.3)",
    ),
    "height_std": ("m", "EKF: the swing foot's height at a touchdown (default 0.002)"),
    "impact_std": ("rad/s", "EKF: velocity error of the impact model (default 0.05)"),
    "gate": ("-", "EKF: innovations beyond this many standard deviations are rejected (5)"),
    "jacobian_every": (
        "samples",
        "EKF: df/dx and the accelerometer's rows are refreshed every this many samples (default 8)",
    ),
    "timed_reset": (
        "-",
        "EKF: 1 (default): the impact map at the estimate's own guard crossing; 0: at the "
        "detection instant",
    ),
}


#: [rad^2/s^3] the EKF's default process noise until the first touchdown
#: without a gyro (:meth:`Estimator.start_noise`)
START_NOISE = 5e-4


@dataclass(frozen=True)
class Estimator:
    """The state estimator and its settings (:data:`ESTIMATOR_INFO`)."""

    kind: str = "ekf"
    cutoff: float = 50.0
    crossover: float = 0.2
    q_acc: float | None = None
    q_acc_start: float | None = None
    bias_std: float = 0.02
    acc_model_std: float = 0.3
    height_std: float = 0.002
    impact_std: float = 0.05
    gate: float = 5.0
    jacobian_every: int = 8
    timed_reset: bool = True

    def __post_init__(self) -> None:
        if self.kind not in ESTIMATORS:
            raise InputError(f"estimator = {self.kind!r}: allowed: {', '.join(ESTIMATORS)}")
        if self.timed_reset not in (True, False, 0, 1, 0.0, 1.0):
            raise InputError(
                f"estimator: timed_reset = {self.timed_reset!r}: must be 0 or 1 "
                f"({ESTIMATOR_INFO['timed_reset'][1]})"
            )
        object.__setattr__(self, "timed_reset", bool(self.timed_reset))
        j = self.jacobian_every
        if not (isinstance(j, (int, float)) and j == int(j) and 1 <= j <= 100):
            raise InputError(
                f"estimator: jacobian_every = {j!r}: must be an integer between 1 and 100 "
                f"({ESTIMATOR_INFO['jacobian_every'][1]})"
            )
        object.__setattr__(self, "jacobian_every", int(j))
        for f in fields(self):
            if f.name in ("kind", "timed_reset", "jacobian_every"):
                continue
            if f.name in ("q_acc", "q_acc_start") and getattr(self, f.name) is None:
                continue
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(
                    f"estimator: {f.name} = {v!r}: must be a number > 0 "
                    f"[{ESTIMATOR_INFO[f.name][0]}] ({ESTIMATOR_INFO[f.name][1]})"
                )

    def process_noise(self, suite) -> float:
        """``q_acc`` [rad^2/s^3], or its default for ``suite``: 1 with a gyro
        (the gyro follows what the model misses: soft contact, a rolling foot),
        0.01 without one (the velocities then come from the model and a slow
        absolute angle; measured on both engines, docs/estimation.md)."""
        if self.q_acc is not None:
            return self.q_acc
        return 1.0 if suite.gyro is not None else 0.01

    def start_noise(self, suite) -> float:
        """``q_acc_start`` [rad^2/s^3], the process noise until the first
        touchdown, or its default for ``suite``: :meth:`process_noise` with a
        gyro (no schedule), ``5e-4`` (at most :meth:`process_noise`) without
        one: a standing start from rest creeps over the vertical with a margin
        of about 0.02 rad/s that the tilt output's noise, passed through the
        looser ``q_acc``, eats; below about ``2e-4`` the model is trusted
        against MuJoCo's contact even there (measured on both engines,
        docs/estimation.md)."""
        if self.q_acc_start is not None:
            return self.q_acc_start
        q = self.process_noise(suite)
        return q if suite.gyro is not None else min(START_NOISE, q)

    def settings(self, suite) -> dict:
        """Every setting of :data:`ESTIMATOR_INFO` with the defaults that
        depend on ``suite`` resolved (``q_acc``, ``q_acc_start``): what a run
        used (its manifest)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["q_acc"] = self.process_noise(suite)
        out["q_acc_start"] = self.start_noise(suite)
        return out

    @classmethod
    def parse(cls, spec: str) -> Estimator:
        """``'ekf'``, ``'complementary,crossover=0.5'``, ``'ekf,q_acc=10'``."""
        items = [s for s in spec.replace(" ", "").split(",") if s]
        if not items:
            raise InputError(f"estimator = {spec!r}: allowed: {', '.join(ESTIMATORS)}")
        values: dict = {"kind": items[0]}
        for it in items[1:]:
            k, eq, v = it.partition("=")
            if k not in ESTIMATOR_INFO or not eq:
                raise InputError(
                    f"estimator = {spec!r}: {it!r}: expected KEY=VALUE with KEY one of "
                    f"{', '.join(ESTIMATOR_INFO)}"
                )
            try:
                values[k] = float(v)
            except ValueError:
                raise InputError(f"estimator: {k} = {v!r}: {ESTIMATOR_INFO[k][1]}") from None
        return cls(**values)


@dataclass(frozen=True)
class Sensing:
    """The sensor suite, the estimator and the noise's seed of a sampled
    controller (module docstring)."""

    suite: SensorSuite
    estimator: Estimator = field(default_factory=Estimator)
    seed: int = 0

    def check(self, robot, rate: float) -> None:
        """Refuse a suite the robot or the estimator cannot use at ``rate`` [Hz]."""
        st = self.suite
        est = self.estimator
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise InputError(f"sensors: seed = {self.seed!r}: must be an integer >= 0")
        st.body_for(robot.params.torso is not None)
        if robot.n - 1 > S.NU_MAX:
            raise InputError(f"sensors: at most {S.NU_MAX} actuated joints")
        has_imu = st.gyro is not None and st.accelerometer is not None
        if est.kind == "difference" and st.tilt is None and not has_imu:
            raise InputError(
                "estimator = 'difference' needs an absolute angle: [sensors.tilt], or "
                "[sensors.gyro] and [sensors.accelerometer] (a complementary filter)"
            )
        if est.kind == "complementary" and (
            st.gyro is None or (st.accelerometer is None and st.tilt is None)
        ):
            raise InputError(
                "estimator = 'complementary' needs [sensors.gyro] and [sensors.accelerometer] "
                "(or [sensors.tilt])"
            )
        if est.kind == "difference" and not est.cutoff < 0.5 * rate:
            raise InputError(
                f"estimator: cutoff = {est.cutoff:g} Hz: must be below half the control rate "
                f"({0.5 * rate:g} Hz)"
            )
        c = st.contact
        if c is not None and round(c.delay * rate) > S.MAX_CONTACT_DELAY:
            raise InputError(
                f"sensors: contact.delay = {c.delay:g} s: at most {S.MAX_CONTACT_DELAY} samples "
                f"({S.MAX_CONTACT_DELAY / rate:g} s at {rate:g} Hz)"
            )

    def imu_rows(self, robot) -> np.ndarray:
        """``(2, n)``: the IMU body's absolute angle ``= row . q`` with leg a
        standing (label 0) and leg b standing (label 1)."""
        body = self.suite.body_for(robot.params.torso is not None)
        A = robot.angle_map
        names = list(robot.bodies)
        knees = robot.params.knees is not None
        if body == "torso":
            r = A[names.index("torso")]
            return np.stack([r, r])
        stance, swing = ("stance_thigh", "swing_thigh") if knees else ("stance_leg", "swing_leg")
        return np.stack([A[names.index(stance)], A[names.index(swing)]])

    def encoder_steps(self, robot) -> np.ndarray:
        """[rad] the joint-side resolution of each actuated joint (0: exact)."""
        nu = robot.n - 1
        enc = self.suite.encoders
        out = np.zeros(nu)
        if enc is None:
            return out
        motors = robot.params.motors or {}
        for i, c in enumerate(robot.coordinates[:-1]):
            gear = motors[c].gear_ratio if (enc.motor_side and c in motors) else 1.0
            out[i] = 2 * np.pi / (enc.counts * gear)
        return out

    def sensor_block(self, robot, rate: float) -> np.ndarray:
        """The sensor suite's block (:data:`discwalker.control._sensors.SUITE`)."""
        self.check(robot, rate)
        st = self.suite
        T = 1.0 / rate
        fs2 = math.sqrt(0.5 * rate)  # white noise per sample: ND sqrt(fs / 2)
        b = np.zeros(len(S.SUITE))
        o = S.SUITE.offsets
        nu = robot.n - 1
        b[o["period"]] = T
        b[o["seed"]] = self.seed
        if st.encoders is not None:
            b[o["enc_on"]] = 1.0
            b[o["enc_step"] : o["enc_step"] + nu] = self.encoder_steps(robot)
            b[o["backlash"] : o["backlash"] + nu] = st.encoders.backlash
        g = st.gyro
        if g is not None:
            b[o["gyro_on"]] = 1.0
            b[o["gyro_std"]] = g.noise_density * fs2
            b[o["gyro_pole"]] = math.exp(-2 * math.pi * g.bandwidth * T)
            b[o["gyro_bias0"]] = g.bias
            b[o["gyro_walk"]] = g.bias_walk * math.sqrt(T)
            b[o["gyro_range"]] = g.range
        a = st.accelerometer
        if a is not None:
            b[o["acc_on"]] = 1.0
            b[o["acc_std"]] = a.noise_density * fs2
            b[o["acc_range"]] = a.range
        b[o["gravity"]] = robot.params.environment.gravity
        t = st.tilt
        if t is not None:
            b[o["tilt_on"]] = 1.0
            b[o["tilt_std"]] = t.noise
            b[o["tilt_bias"]] = t.bias
        c = st.contact
        if c is not None:
            b[o["contact_on"]] = 1.0
            b[o["threshold"]] = c.threshold
            b[o["contact_delay_n"]] = round(c.delay * rate)
            b[o["bounce_n"]] = round(c.bounce * rate)
        rows = self.imu_rows(robot)
        n = robot.n
        b[o["imu_row"] : o["imu_row"] + n] = rows[0]
        b[o["imu_row"] + S.NQ_MAX : o["imu_row"] + S.NQ_MAX + n] = rows[1]
        return b

    def estimator_block(self, robot, rate: float, min_ahead: float) -> np.ndarray:
        """The estimator's block (:func:`discwalker.control._estimator.estimator_layout`):
        its settings from the datasheets of the suite and :class:`Estimator`,
        and its state zeroed (it starts on the known start state)."""
        from ..control._sensors import estimator_pole

        st, est = self.suite, self.estimator
        n = robot.n
        nu = n - 1
        T = 1.0 / rate
        lay = E.estimator_layout(n)
        o = lay.offsets
        b = np.zeros(len(lay))
        b[o["kind"]] = E.ESTIMATOR_KINDS[est.kind]
        b[o["period"]] = T
        b[o["alpha"]] = estimator_pole(est.cutoff, T)
        b[o["cf_alpha"]] = E.complementary_alpha(est.crossover, T)
        b[o["q_acc"]] = est.process_noise(st)
        b[o["q_start"]] = est.start_noise(st)
        fs2 = 0.5 * rate
        steps = self.encoder_steps(robot)
        backlash = 0.0 if st.encoders is None else st.encoders.backlash
        # quantization and play: uniform errors of widths step and backlash
        b[o["r_enc"] : o["r_enc"] + nu] = (steps**2 + backlash**2) / 12.0 + 1e-14
        b[o["use_enc"]] = 1.0
        g = st.gyro
        if g is not None:
            a = math.exp(-2 * math.pi * g.bandwidth * T)
            b[o["use_gyro"]] = 1.0
            # white noise through the low-pass: sigma_in^2 (1 - a) / (1 + a)
            # the reading is the filter's state plus the bias: its white input
            # noise is process noise of the state y (docs/estimation.md)
            b[o["r_gyro"]] = 1e-12
            b[o["gyro_pole"]] = a
            b[o["gyro_in_var"]] = g.noise_density**2 * fs2 + 1e-12
            b[o["q_bias"]] = g.bias_walk**2 + 1e-12
        acc = st.accelerometer
        if acc is not None:
            b[o["use_acc"]] = 1.0
            b[o["r_acc"]] = acc.noise_density**2 * fs2 + est.acc_model_std**2
        t = st.tilt
        if t is not None:
            b[o["use_tilt"]] = 1.0
            b[o["r_tilt"]] = t.noise**2 + 1e-12
        c = st.contact
        delay = 0.0 if c is None else round(c.delay * rate) * T
        b[o["use_contact"]] = float(c is not None)
        b[o["use_height"]] = 1.0
        b[o["r_height"]] = est.height_std**2
        b[o["imp_var"]] = est.impact_std**2
        # the touchdown is detected tau after the impact, tau uniform in
        # [delay, delay + T] (docs/estimation.md)
        b[o["tau_mean"]] = delay + 0.5 * T
        b[o["tau_sq"]] = (delay + 0.5 * T) ** 2 + T**2 / 12.0
        b[o["tau_max"]] = delay + 3.0 * T
        b[o["timed"]] = float(est.timed_reset)
        b[o["gate"]] = est.gate**2
        b[o["min_ahead"]] = min_ahead
        b[o["lockout_n"]] = (0 if c is None else round(c.bounce * rate)) + 2
        # the accelerometer's mean over the period that holds the impact
        b[o["blank_n"]] = 2
        b[o["jac_every"]] = est.jacobian_every
        b[o["gravity"]] = robot.params.environment.gravity
        rows = self.imu_rows(robot)
        b[o["imu_row"] : o["imu_row"] + 2 * n] = rows.ravel()
        # the filter's output starts on the true rate (the sensor's does), within
        # its own noise
        a = 0.0 if g is None else math.exp(-2 * math.pi * g.bandwidth * T)
        y0 = 0.0 if g is None else g.noise_density * math.sqrt(fs2 * (1 - a) / (1 + a))
        p0 = np.r_[np.full(n, 1e-3), np.full(n, 1e-2), est.bias_std, y0 + 1e-6] ** 2
        b[o["p0"] : o["p0"] + 2 * n + 2] = p0
        return b


def _value(part: str, fld: str, text: str):
    """A field's value from an option string: ``true``/``false``, an integer
    (``encoders.counts``) or a number."""
    what = f"sensors: {part}.{fld} = {text!r}"
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{what}: expected a number or true/false") from None
    if not math.isfinite(v):
        raise InputError(f"{what}: expected a finite number")
    if (part, fld) == ("encoders", "counts"):
        if v != int(v):
            raise InputError(f"{what}: expected an integer (counts per revolution)")
        return int(v)
    return v


def parse_sensing(spec: str, params, estimator: str | None = None) -> Sensing:
    """The :class:`Sensing` of the option ``sensors = spec`` on a robot of
    description ``params`` (``estimator``: the ``estimator`` option).

    ``spec`` is comma-separated: ``robot`` starts from the robot file's
    ``[sensors]`` section (else from no sensors), ``PART.FIELD=VALUE``
    changes a field (a part not there is added with its other fields at
    their defaults), ``PART=none`` removes a part, ``imu_body=NAME`` and
    ``seed=N``.  E.g. ``'robot,gyro.noise_density=1e-3,encoders.counts=1024,seed=2'``.
    """
    from ..description.sensors import SENSOR_INFO

    items = [s for s in spec.replace(" ", "").split(",") if s]
    base = None
    changes: dict = {}
    seed = 0
    for it in items:
        if it == "robot":
            if params.sensors is None:
                raise InputError(
                    f"sensors = {spec!r}: robot {params.name!r} has no [sensors] section "
                    "(docs/robot-format.md); give the parts, e.g. 'encoders.counts=4096,"
                    "gyro.noise_density=2.4e-4,accelerometer.noise_density=1.7e-3'"
                )
            base = params.sensors
            continue
        key, eq, val = it.partition("=")
        if not eq:
            raise InputError(
                f"sensors = {spec!r}: {it!r}: expected 'robot', PART.FIELD=VALUE, PART=none, "
                "imu_body=NAME or seed=N"
            )
        if key == "seed":
            try:
                seed = int(val)
            except ValueError:
                raise InputError(f"sensors: seed = {val!r}: must be an integer >= 0") from None
            if seed < 0:
                raise InputError(f"sensors: seed = {val!r}: must be an integer >= 0")
            continue
        if key == "imu_body":
            changes["imu_body"] = val
            continue
        part, dot, fld = key.partition(".")
        if part not in SENSOR_INFO:
            raise InputError(
                f"sensors: unknown part {part!r} in {it!r}; allowed: {', '.join(SENSOR_INFO)}"
            )
        if not dot:
            if val.lower() != "none":
                raise InputError(f"sensors: {it!r}: a whole part can only be removed ({part}=none)")
            changes[part] = None
            continue
        if fld not in SENSOR_INFO[part]:
            raise InputError(
                f"sensors: unknown field {part}.{fld!r}; allowed: {', '.join(SENSOR_INFO[part])}"
            )
        changes[key] = _value(part, fld, val)
    suite = (base or SensorSuite()).replace(changes)
    est = Estimator() if estimator is None else Estimator.parse(estimator)
    return Sensing(suite, est, seed)
