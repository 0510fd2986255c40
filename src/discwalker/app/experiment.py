"""Experiments: every choice of a run in one validated object.

The same option names are used on the command line (``--step-angle``) and in
experiment files (``step_angle = 12``): :data:`OPTIONS` is the single list of
them, with their types, units, defaults and meaning.  An :class:`Experiment`
resolves them into the objects of the library: the plant, the controller's
model, the gait, the controller and the initial state.

Length: about 900 lines, most of it :data:`OPTIONS` (one entry per option,
with its type, unit, default and help text), which the command line, the
experiment files and :class:`Experiment` all read.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:  # numpy is imported where it is used: the CLI's parser reads OPTIONS
    import numpy as np


@dataclass(frozen=True)
class Option:
    name: str  # python / TOML name; the CLI flag is --name-with-dashes
    type: type
    default: object
    help: str
    group: str
    choices: tuple | None = None
    auto: bool = False  # also takes the value "auto" (resolved by the Experiment)
    # where the option acts (:func:`check_applicable`); a given option outside
    # them is refused, never dropped
    controllers: tuple[str, ...] | None = None  # the control laws it acts on (None: all)
    engines: tuple[str, ...] | None = None  # the engines it acts on (None: all)
    robot: str | None = None  # a part the robot must have: a ROBOT_PARTS key
    needs: str | None = None  # another option that must be set for it to act
    start: str | None = None  # the start it acts on: "rest" or "orbit" (None: both)

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    def allowed(self) -> tuple | None:
        """The values it takes (``None``: any of its type): its ``choices``;
        for ``controller``, the registered controllers
        (:mod:`discwalker.control.registry`)."""
        if self.name == "controller":
            from ..control.registry import names

            return names()
        return self.choices

    def acts_on(self) -> tuple[str, ...] | None:
        """The controllers it acts on (``None``: every one): ``controllers``,
        or the registered controllers that take it as a parameter
        (``ControllerSpec.options``) when some do and others not."""
        if self.controllers:
            return self.controllers
        if self.group != "controller":
            return None
        from ..control.registry import get, names

        takers = tuple(n for n in names() if self.name in get(n).options)
        return takers if takers and len(takers) < len(names()) else None

    def scope(self) -> str:
        """Where the option acts, in words (``""``: everywhere), for help texts
        and docs/options.md: ``"paper controller; rigid engine; needs --push"``."""
        parts = []
        if self.acts_on():
            parts.append(" or ".join(self.acts_on()) + " controller")
        if self.engines:
            parts.append(" or ".join(self.engines) + " engine")
        if self.robot:
            parts.append(f"robots with {ROBOT_PARTS[self.robot][0]}")
        if self.start:
            parts.append(f"starts from {self.start}")
        if self.needs:
            parts.append(f"with {OPTION_BY_NAME[self.needs].flag}")
        return "; ".join(parts)

    @property
    def arg_type(self):
        """The command-line parser of a value (``"auto"`` or ``type`` for ``auto``)."""
        return _number_or_auto if self.auto else self.type


def _number_or_auto(text: str):
    """``"auto"`` or a number (the command-line type of an ``auto`` option)."""
    import argparse

    if text.strip().lower() == "auto":
        return AUTO
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'auto' or a number, got {text!r}") from None


#: the value of an option resolved from the robot and gait (``gamma``)
AUTO = "auto"
#: the values of ``motors`` (``auto``: ``model`` where the robot declares motors)
MOTOR_CHOICES = ("auto", "model", "ideal")


OPTIONS: tuple[Option, ...] = (
    # robot
    Option("robot", str, "compass_disc", "preset name or robot TOML file", "robot"),
    Option("slope", float, None, "override the ground slope [deg]", "robot"),
    # gait
    Option("gait", str, None, "gait file written by 'discwalker design' (else design one)", "gait"),
    Option("step_angle", float, 12.0, "half the inter-leg angle at impact [deg]", "gait"),
    Option(
        "mean_disc_speed",
        float,
        0.0,
        "time average of the disc's absolute speed over a step [rad/s]",
        "gait",
        robot="disc",
    ),
    Option("deg_h", int, 6, "Bezier degree of the shape h_r_ref", "gait"),
    Option("deg_v", int, 4, "Bezier degree of the speed reference V", "gait"),
    Option(
        "objective",
        str,
        "effort",
        "design objective: effort int |u|^2 dt, peak torque, or mfpt (discwalker design "
        "--objective mfpt --terrain-std S: the gait and gains of the longest mean first-passage "
        "time on rough ground, docs/gaits.md)",
        "gait",
        ("effort", "peak", "mfpt"),
    ),
    Option("walk_speed", float, None, "target walking speed [m/s]", "gait"),
    Option("clearance", float, None, "required swing-foot clearance [m]", "gait"),
    Option("torso_angle", float, 0.0, "torso lean at impact [deg]", "gait", robot="torso"),
    Option("zd_slope_max", float, None, "bound on HZD's zero-dynamics slope (0-1)", "gait"),
    Option(
        "knee_angle",
        float,
        None,
        "kneed robots: knee flexion at impact [deg]",
        "gait",
        robot="knees",
    ),
    Option(
        "landing",
        str,
        "tangent",
        "the tracked shape past the end of the step (a late landing, a step down): "
        "'tangent' continues every shape coordinate along its tangent, 'hold-knee' slows the "
        "swing knee to a stop short of its limit instead, 'hold-pose' also stops the swing "
        "thigh, the torso and the stance knee turning in the world (the swing leg keeps its "
        "angle of attack: a long landing step on a step down; the nominal step unchanged; "
        "docs/gaits.md)",
        "gait",
        ("tangent", "hold-knee", "hold-pose"),
        robot="knees",
    ),
    Option(
        "no_cache",
        bool,
        False,
        "design the gait anew instead of reusing the cached design of this robot and settings",
        "gait",
    ),
    # controller
    Option(
        "controller",
        str,
        "paper",
        "control law (the registered controllers: discwalker.control.registry)",
        "controller",
    ),
    Option("beta0", float, 4.5, "decay rate of c [1/s]", "controller"),
    Option(
        "gamma",
        float,
        AUTO,
        "momentum gain [1/(kg^2 m^4 s^2)], or 'auto': docs/gains.md's scaling rule "
        "gamma = beta0 ln(20) / psi_T for the robot and gait, the paper's gamma/beta0 = "
        "0.35/4.5 where that is within 10 % of the rule (compass_disc)",
        "controller",
        auto=True,
    ),
    Option("kp", float, 300.0, "shape stiffness Kp [1/s^2]", "controller"),
    Option("kv", float, 40.0, "shape damping Kv [1/s]", "controller"),
    Option(
        "regulate_disc",
        bool,
        False,
        "step-to-step disc-speed regulation",
        "controller",
        robot="disc",
    ),
    Option(
        "regulation_gain",
        float,
        0.5,
        "disc-speed regulation gain in (0, 2)",
        "controller",
        needs="regulate_disc",
    ),
    Option(
        "disc_target",
        float,
        None,
        "target mean disc speed of the regulation [rad/s] (default: the gait's)",
        "controller",
        needs="regulate_disc",
    ),
    Option(
        "saturate",
        bool,
        False,
        "clip torques at the robot's limits",
        "controller",
        robot="limits",
    ),
    Option(
        "ideal_ground",
        bool,
        False,
        "pinned, bilateral stance foot (the paper's model): no friction-cone and no "
        "normal-force checks",
        "run",
        engines=("rigid",),
    ),
    # plant
    Option(
        "plant_error",
        str,
        None,
        "parametric error of the plant, e.g. 'masses=+10%,inertias=-10%' or "
        "'random=10%,seed=3' (see docs)",
        "plant",
    ),
    # initial state and run
    Option(
        "from_rest",
        str,
        None,
        "start at rest at QN_DEG,QR_DEG; write --from-rest=-10,-20 (the paper's start; "
        "default: that stance about the slope normal, or the gait's post-impact posture "
        "where its reference there has the trailing foot under the ground: rabbit_disc)",
        "run",
    ),
    Option("from_orbit", bool, False, "start on the nominal orbit just after impact", "run"),
    Option(
        "startup",
        str,
        "friction",
        "walks from rest: 'friction' realizes the commanded accelerations in the first step "
        "within the friction cone mu (1 - startup_margin) (inactive where the plain law fits; "
        "docs/start-up.md; with the motor model the cone holds at every step), 'off' the "
        "plain law",
        "run",
        ("friction", "off"),
        start="rest",
    ),
    Option(
        "friction_guard",
        bool,
        False,
        "the start-up rule's friction scale on every step of the walk, not only the first "
        "from rest: the paper's law unchanged wherever it fits the friction cone, its "
        "commanded accelerations scaled down where it would slip (blind rough ground; "
        "docs/gaits.md)",
        "run",
        controllers=("paper",),
    ),
    Option(
        "startup_margin",
        float,
        0.1,
        "start-up rule: share of the friction coefficient kept in reserve",
        "run",
        start="rest",
        needs="startup",
    ),
    Option(
        "push",
        float,
        None,
        "horizontal impulse on the hip in step 2 [N s] (+: forward), at push_phase",
        "run",
    ),
    Option(
        "push_phase",
        float,
        0.5,
        "when the push hits, a fraction in [0, 1) of step 1's period after the impact "
        "that starts step 2 (0.5: mid-step; a cell's phase of 'discwalker pushes')",
        "run",
        needs="push",
    ),
    Option(
        "terrain",
        str,
        None,
        "uneven ground, one foothold height per step relative to the previous one [m]: "
        "'std=0.005,seed=N[,slope_std=RAD]' (normal law; slope_std: per-step slope "
        "changes) or 'file=PATH' (one height per line, optionally a slope change [rad]); "
        "or ground as geometry (the feet meet its edges, docs/gaits.md): 'edge=X:H[;X:H...]' "
        "(steps of H [m] at X [m] from the first stance foot), 'tiles=W,std=S[,seed=N,start=X]' "
        "(tiles of W [m] at heights from N(0, S^2)) or 'profile=PATH' (rows x z [m], a "
        "repeated x an edge); the foothold forms on the rigid engine only, geometry on both",
        "run",
    ),
    Option(
        "motors",
        str,
        "auto",
        "actuators: 'model' the robot file's motors (torque-speed lines, current limits, "
        "reflected rotor inertia; the law realizes its commands within them, docs/motors.md), "
        "'ideal' the paper's ideal actuators, 'auto' the motors where the robot declares them",
        "control",
        MOTOR_CHOICES,
        robot="motors",
    ),
    # sampled-data control (closedloop/sampling.py)
    Option(
        "control_rate",
        float,
        None,
        "run the controller at this rate with zero-order hold [Hz] (default: continuous)",
        "control",
    ),
    Option(
        "delay",
        float,
        0.0,
        "measurement-to-torque latency [s], rounded to whole samples",
        "control",
        needs="control_rate",
    ),
    Option(
        "noise",
        str,
        None,
        "sensors, e.g. 'encoders=4096,imu=0.002,imu_bias=0.001,cutoff=50,seed=3': encoder "
        "counts/rev, IMU std and bias on q_N [rad], velocity-estimator cut-off [Hz]",
        "control",
        needs="control_rate",
    ),
    # sensors and state estimation (closedloop/sensing.py, docs/estimation.md)
    Option(
        "sensors",
        str,
        None,
        "a sensor suite and a state estimator instead of the exact state: 'robot' (the "
        "robot file's [sensors]) and PART.FIELD=VALUE changes, PART=none, seed=N, e.g. "
        "'robot,gyro.noise_density=1e-3,seed=3' (docs/estimation.md)",
        "control",
        needs="control_rate",
    ),
    Option(
        "estimator",
        str,
        None,
        "the state estimator with sensors: ekf (default), complementary or difference, "
        "optionally with settings, e.g. 'ekf,q_acc=10' (docs/estimation.md)",
        "control",
        needs="sensors",
    ),
    Option(
        "plan",
        str,
        None,
        "a planned walk (gait family, speed set-points per step or per time, start, stop): "
        "a TOML or JSON plan file (docs/gaits.md); the walk ends at rest or after steps",
        "run",
        controllers=("paper",),
        engines=("rigid",),
    ),
    Option("steps", int, 50, "number of steps", "run"),
    Option(
        "rtol",
        float,
        1e-9,
        "integrator relative (and absolute) tolerance",
        "run",
        engines=("rigid",),
    ),
    Option(
        "engine",
        str,
        "rigid",
        "simulation engine: rigid (the paper's hybrid model: exact impacts, pinned stance "
        "foot) or mujoco (MuJoCo's soft contact, controller sampled at 1 kHz; see "
        "docs/mujoco.md)",
        "run",
        ("rigid", "mujoco"),
    ),
    Option(
        "contact_damping",
        float,
        None,
        "MuJoCo: damping ratio of the foot-ground contact (solref's dampratio; default the "
        "engine's 1, critical, where a hard landing can rebound: after a step down the new "
        "stance foot leaves the ground; 2: overdamped, the foot stays down as in the rigid "
        "engine's plastic impact; docs/gaits.md)",
        "run",
        engines=("mujoco",),
    ),
)
#: each option's default, by name
OPTION_DEFAULTS = {o.name: o.default for o in OPTIONS}

OPTION_BY_NAME = {o.name: o for o in OPTIONS}

#: the friction cone's steps with the motor model: every step of a walk
ALWAYS = 1_000_000
#: a resting swing foot this close to the ground (fraction of a leg) is on it
REST_GROUND_TOL = 1e-4
#: the step (0-based) the ``push`` option hits (``run_with_push``'s and MuJoCo's default)
PUSH_STEP = 2


def mujoco_engine(values: dict):
    """The :class:`~discwalker.closedloop.mujoco_engine.MujocoEngine` of the
    option values ``values``: its defaults, at ``control_rate`` (else 1 kHz)
    and with the contact's damping ratio ``contact_damping`` (else MuJoCo
    settings' default)."""
    from dataclasses import replace

    from ..closedloop.mujoco_engine import MujocoEngine
    from ..description.mjcf import MujocoSettings

    rate = values.get("control_rate") or MujocoEngine.control_rate
    settings = MujocoSettings()
    if values.get("contact_damping") is not None:
        settings = replace(settings, solref=(settings.solref[0], values["contact_damping"]))
    return MujocoEngine(settings=settings, control_rate=rate)


def check_values(values: dict, origin: str) -> dict:
    """Validate names and types of option values (from a file or the CLI);
    errors start with ``origin`` (a file path, or "command line")."""
    what = "option" if origin == "command line" else "key"
    out = {}
    for k, v in values.items():
        o = OPTION_BY_NAME.get(k)
        if o is None:
            raise InputError(
                f"{origin}: unknown option {k!r}; allowed: {', '.join(OPTION_BY_NAME)}"
            )
        if v is None:
            continue
        if o.auto and isinstance(v, str) and v.strip().lower() == AUTO:
            out[k] = AUTO
            continue
        if o.type is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if o.name == "from_rest" and isinstance(v, list):
            v = ",".join(str(x) for x in v)
        if o.name == "motors" and isinstance(v, bool):  # the former switch
            v = "model" if v else "ideal"
        if not isinstance(v, o.type) or (o.type is not bool and isinstance(v, bool)):
            want = f"'{AUTO}' or a number" if o.auto else o.type.__name__
            raise InputError(f"{origin}: {what} {k!r} = {v!r}: expected {want}")
        if o.allowed() and v not in o.allowed():
            raise InputError(f"{origin}: {what} {k!r} = {v!r}: allowed {', '.join(o.allowed())}")
        if o.type is float and not math.isfinite(v):
            raise InputError(f"{origin}: {what} {k!r} = {v!r}: must be a finite number")
        out[k] = v
    for k, (lo, hi) in _RANGES.items():
        if k in out and out[k] != AUTO and not lo <= out[k] <= hi:
            raise InputError(
                f"{origin}: {what} {k!r} = {out[k]!r}: must be between {lo:g} and {hi:g}"
            )
    for k, (hi, why) in _POSITIVE.items():
        if k in out and out[k] != AUTO and not 0 < out[k] <= hi:
            raise InputError(f"{origin}: {what} {k!r} = {out[k]!r}: must be > 0 and <= {hi:g}{why}")
    return out


#: the robot parts an option may need (``Option.robot``): words, and a test of
#: a :class:`~discwalker.description.RobotParams`
ROBOT_PARTS = {
    "disc": ("a disc", lambda p: p.disc is not None),
    "torso": ("a torso", lambda p: p.torso is not None),
    "knees": ("knees", lambda p: p.knees is not None),
    "limits": (
        "torque limits ([limits] torque)",
        lambda p: p.limits is not None and bool(p.limits.torque),
    ),
    "motors": ("motors ([motors.<coordinate>])", lambda p: bool(p.motors)),
}


def _is_set(values: dict, name: str) -> bool:
    """Whether option ``name`` is on in the resolved ``values`` (what
    ``Option.needs`` asks): a flag given, a value given, a rule not ``off``."""
    v = values.get(name)
    if name == "startup":
        return v != "off"
    return bool(v) if OPTION_BY_NAME[name].type is bool else v is not None


def check_applicable(values: dict, given, origin: str, params=None, engines=None) -> None:
    """Refuse every option in ``given`` (names) that would not act on the run of
    the resolved ``values``: another controller, another engine, a robot part
    the robot lacks (``params``: its description; ``None`` skips those), the
    other start, or an option it needs that is off.  One line, naming the
    option, its value and what would make it act (``Option`` fields).
    ``engines``: the engines the run walks on (default its ``engine``; both
    for the engine comparison, where each engine's options act on its walk)."""
    cli = origin == "command line"
    engines = (values["engine"],) if engines is None else tuple(engines)

    def name(o):
        return o.flag if cli else repr(o.name)

    start = "orbit" if values.get("from_orbit") else "rest"
    for o in OPTIONS:  # in the table's order: the same message every time
        k = o.name
        if k not in given or values.get(k) is None:
            continue
        head = f"{origin}: {'option' if cli else 'key'} {name(o)} = {values[k]!r}"
        acts_on = o.acts_on()
        if acts_on and values["controller"] not in acts_on:
            raise InputError(
                f"{head} acts only on the {' or '.join(acts_on)} controller, and this run "
                f"uses {values['controller']!r}; drop it"
            )
        if o.engines and not set(engines) & set(o.engines):
            raise InputError(
                f"{head} acts only on the {' or '.join(o.engines)} engine, and this run uses "
                f"{' and '.join(map(repr, engines))}; drop it"
            )
        if o.start and start != o.start:
            raise InputError(f"{head} acts only on starts from {o.start}; drop it")
        if o.needs and not _is_set(values, o.needs):
            raise InputError(
                f"{head} acts only with {name(OPTION_BY_NAME[o.needs])}; add it or drop this one"
            )
        if o.robot and params is not None and not ROBOT_PARTS[o.robot][1](params):
            raise InputError(
                f"{head} acts only on robots with {ROBOT_PARTS[o.robot][0]}, and robot "
                f"{params.name!r} has none; drop it"
            )


#: plausibility ranges of option values (others are checked where they are used)
_RANGES = {
    "rtol": (1e-14, 1e-3),
    "steps": (1, 1_000_000),
    "torso_angle": (-90.0, 90.0),
    "push": (-1e4, 1e4),
    "disc_target": (-1000.0, 1000.0),  # rad/s: about 9,500 rpm (MAX_DISC_TARGET of the controller)
    "deg_h": (3, 12),
    "deg_v": (1, 10),
    "startup_margin": (0.0, 0.95),
    "mean_disc_speed": (-1000.0, 1000.0),  # [rad/s]: 9500 rpm, past any reaction-wheel motor
    "clearance": (0.0, 1.0),  # [m]: a leg is about 1 m
}

#: options that must be positive, with their upper bounds and why (``beta0 = 0``
#: divided by zero in the gamma scaling rule; a control rate of 1e12 Hz never ends)
_POSITIVE = {
    "beta0": (1e4, " [1/s]"),
    "gamma": (1e6, ""),
    "kp": (1e8, " [1/s^2]"),
    "kv": (1e5, " [1/s]"),
    "walk_speed": (10.0, " [m/s]"),
    "contact_damping": (100.0, " [-]"),
    "control_rate": (
        1e5,
        " [Hz] (above 100 kHz a walk of a few seconds takes hours: one solver restart per sample)",
    ),
}


@dataclass(frozen=True)
class Experiment:
    """Resolved option values (defaults filled from :data:`OPTIONS`)."""

    values: dict = field(default_factory=dict)
    #: the options given explicitly (the others are defaults): each was checked
    #: to act on this run (:func:`check_applicable`)
    explicit: frozenset = frozenset()

    @classmethod
    def from_values(
        cls, values: dict, origin: str = "command line", given=None, engines=None
    ) -> Experiment:
        """Validate ``values`` (option names -> values; ``None``: not given)
        and fill the defaults.  Every option given (``given``: their names,
        default the keys of ``values`` with a value; ``()`` for a stored
        experiment already checked when it was made, such as a sweep's spec)
        must act on the run (:func:`check_applicable`; ``engines``: the
        engines it walks on, default its ``engine``), else
        :class:`InputError`."""
        v = {o.name: o.default for o in OPTIONS}
        v.update(check_values(values, origin))
        explicit = frozenset(
            (k for k, x in values.items() if x is not None) if given is None else given
        )
        if values.get("push_phase") is not None and not 0.0 <= v["push_phase"] < 1.0:
            what = "option" if origin == "command line" else "key"
            raise InputError(
                f"{origin}: {what} 'push_phase' = {v['push_phase']!r}: must be in [0, 1) "
                "(a fraction of step 1's period)"
            )
        if v["push"] is not None and v["steps"] <= PUSH_STEP:
            what = "option" if origin == "command line" else "key"
            raise InputError(
                f"{origin}: {what} 'push' hits step {PUSH_STEP} (0-based): it needs steps >= "
                f"{PUSH_STEP + 1} (steps = {v['steps']}: the walk would end before the push)"
            )
        if v["from_rest"] is not None and v["from_orbit"]:
            raise InputError(f"{origin}: give either from_rest or from_orbit, not both")
        if v["engine"] == "mujoco" or "mujoco" in (engines or ()):
            from ..closedloop.mujoco_engine import require_mujoco

            require_mujoco(f"{origin}: option 'engine' = 'mujoco'")
            mujoco_engine(v)  # a rate off MuJoCo's time step, bad settings: they fail now
        if v["terrain"] is not None:
            parse_terrain(v["terrain"], v["steps"])  # bad specs and files fail before any work
        if v["gait"] is not None:
            design = [
                o.name
                for o in OPTIONS
                if o.group == "gait" and o.name != "gait" and values.get(o.name) is not None
            ]
            if design:
                what = "is a design setting" if len(design) == 1 else "are design settings"
                raise InputError(
                    f"{origin}: {', '.join(design)} {what} but gait = {v['gait']!r} loads a "
                    "designed gait; drop one or the other"
                )
        if explicit:
            from ..description.loader import load_params

            check_applicable(v, explicit, origin, load_params(v["robot"]), engines)
        return cls(v, explicit)

    def __getitem__(self, k):
        return self.values[k]

    def given(self) -> dict:
        """The option values that differ from the defaults."""
        defaults = {o.name: o.default for o in OPTIONS}
        return {k: v for k, v in self.values.items() if v != defaults[k]}

    # ---- objects ----------------------------------------------------------------
    def model(self):
        """The controller's model robot (the nominal description)."""
        from ..dynamics.robot import load_robot

        r = load_robot(self["robot"])
        if self["slope"] is not None:
            r = r.with_params(slope=math.radians(self["slope"]))
        return r

    def plant(self, model=None):
        """The simulated robot: the model, perturbed by ``plant_error``."""
        from ..control.plant_errors import apply_plant_error

        model = model or self.model()
        return apply_plant_error(model, self["plant_error"])

    def design_settings(self):
        """Gait design settings from the options (angles in degrees)."""
        from ..gait.settings import DesignSettings  # not gait.design: scipy, numba

        return DesignSettings(
            step_angle=math.radians(self["step_angle"]),
            mean_disc_speed=self["mean_disc_speed"],
            deg_h=self["deg_h"],
            deg_v=self["deg_v"],
            objective=self["objective"],
            speed=self["walk_speed"],
            clearance=self["clearance"],
            torso_angle=math.radians(self["torso_angle"]),
            zd_slope_max=self["zd_slope_max"],
            knee_angle=None if self["knee_angle"] is None else math.radians(self["knee_angle"]),
        )

    def gait(self, model=None, for_controller: bool = True):
        """Load the ``gait`` file, or design a gait on ``model`` (reusing the
        cached design unless ``no_cache``: :mod:`discwalker.app.gait_cache`).
        ``for_controller``: the gait is for this experiment's ``controller``,
        so a controller that cannot drive ``model`` is refused first (a paper
        or time controller on a robot without a disc: before minutes of design,
        not after)."""
        from ..gait.gait import Gait
        from .gait_cache import cached_gait

        model = model or self.model()
        if for_controller and not model.has_disc and self["controller"] in ("paper", "time"):
            raise InputError(
                f"robot {model.name!r} has no disc: the {self['controller']} controller needs "
                "one (its momentum goes through the disc); use controller = hzd (the zero "
                "dynamics fix the speed), a robot with a disc, or 'discwalker passive'"
            )
        if self["gait"] is not None:
            g = Gait.load(self["gait"])
            g.check_robot(model)
            return g if self["landing"] == "tangent" else g.with_landing(self["landing"])
        if self["objective"] == "mfpt":
            raise InputError(
                "--objective mfpt: a search over the gait and the gains with 'discwalker design "
                "--objective mfpt --terrain-std S'; walk its gait file with --gait and its gains"
            )
        g = cached_gait(model, self.design_settings(), use_cache=not self["no_cache"])
        return g.with_landing(self["landing"])

    def controller(self, model, gait):
        """The controller named by ``controller`` (its registered class,
        :mod:`discwalker.control.registry`) with the options it takes as
        parameters (``ControllerSpec.options``; ``gamma = auto`` resolved by
        :meth:`gamma`)."""
        from ..control.registry import get

        spec = get(self["controller"])
        kwargs = {}
        for option, keyword in spec.options.items():
            value = self.gamma(gait)[0] if option == "gamma" else self[option]
            if value is not None:
                kwargs[keyword] = value
        return spec.make(model, gait, **kwargs)

    def gamma(self, gait) -> tuple[float, str]:
        """The paper controller's ``gamma`` for ``gait`` and where it comes from:
        the given number (``"given"``), or for ``gamma = auto``
        :func:`~discwalker.analysis.gains.default_gamma` (``"scaling rule"`` or
        ``"paper"``)."""
        if self["gamma"] != AUTO:
            return float(self["gamma"]), "given"
        from ..analysis.gains import default_gamma

        # one integral per gait: a command asks for it to build, print and record
        memo = self.__dict__.setdefault("_gamma_memo", {})
        key = (id(gait), self["beta0"])
        if key not in memo or memo[key][0] is not gait:
            memo[key] = (gait, default_gamma(gait, self["beta0"]))
        return memo[key][1]

    def gamma_line(self, gait) -> str:
        """``gamma = 0.000593 (scaling rule, docs/gains.md)``: the value used and
        its source, as the commands print it."""
        from ..analysis.gains import PAPER_TOLERANCE

        value, source = self.gamma(gait)
        note = {
            "given": "given",
            "scaling rule": "scaling rule, docs/gains.md",
            "paper": f"the paper's, within {100 * PAPER_TOLERANCE:g} % of the scaling rule, "
            "docs/gains.md",
        }[source]
        return f"gamma = {value:.3g} ({note})"

    def gains(self, gait) -> dict:
        """The paper controller's gains of this run (``--json``, manifests):
        ``beta0``, ``gamma``, ``gamma_source`` (see :meth:`gamma`), ``kp``, ``kv``."""
        value, source = self.gamma(gait)
        return {
            "beta0": self["beta0"],
            "gamma": value,
            "gamma_source": source,
            "kp": self["kp"],
            "kv": self["kv"],
        }

    def checks(self):
        """Validity checks (relaxed with ``ideal_ground``)."""
        from ..closedloop.loop import Checks

        ideal = bool(self["ideal_ground"])
        return Checks(friction=not ideal, normal=not ideal)

    def terrain(self):
        """The ground of this run (:func:`parse_terrain` of ``terrain``; ``None``: flat)."""
        if self["terrain"] is None:
            return None
        return parse_terrain(self["terrain"], self["steps"])

    def sampling(self, gait=None, robot=None):
        """The :class:`~discwalker.closedloop.sampling.Sampling` of ``control_rate``,
        ``delay``, ``noise``, ``sensors`` and ``estimator`` (``None``: continuous
        time), checked against the nominal step period of ``gait`` and the
        ``robot`` (default: the model) the sensors are on."""
        from ..closedloop.sampling import Noise, Sampling

        rate = self["control_rate"]
        if rate is None:
            for k in ("delay", "noise", "sensors"):
                if self[k]:
                    raise InputError(f"--{k} needs --control-rate (sampled control)")
            if self["estimator"] is not None:
                raise InputError("--estimator needs --sensors (and --control-rate)")
            return None
        if self["estimator"] is not None and self["sensors"] is None:
            raise InputError("--estimator needs --sensors (a sensor suite to estimate from)")
        if rate <= 0:
            raise InputError(f"--control-rate = {rate:g} Hz: must be > 0")
        if self["delay"] < 0:
            raise InputError(f"--delay = {self['delay']:g} s: must be >= 0")
        robot = robot if robot is not None or self["sensors"] is None else self.model()
        sensing = None
        if self["sensors"] is not None:
            try:
                sensing = self.sensing(robot.params)
                sensing.check(robot, float(rate))
            except InputError as err:
                msg = str(err)
                if not msg.startswith(("sensors", "estimator")):
                    msg = f"sensors = {self['sensors']!r}: {msg}"
                raise InputError(f"--{msg}") from None
        try:
            noise = None if self["noise"] is None else Noise.parse(self["noise"])
            samp = Sampling(
                rate=float(rate), delay=float(self["delay"]), noise=noise, sensing=sensing
            )
            samp.check(None if gait is None else gait.period)
        except InputError as err:
            raise InputError(f"--{str(err).replace('control rate', 'control-rate')}") from None
        return samp

    def actuators(self, robot) -> str:
        """``"model"`` or ``"ideal"``: the actuators of this run on ``robot``
        (``motors = auto``: the motor model where the robot declares motors).
        ``motors = model`` on a robot without motor tables is an input error."""
        choice = self["motors"]
        declared = bool(robot.params.motors)
        if choice == "model" and not declared:
            raise InputError(
                f"option 'motors' = 'model': robot {robot.name!r} declares no motors (add "
                "[motors.<coordinate>] tables, docs/robot-format.md, or use motors = 'ideal')"
            )
        if choice == "ideal" or not declared:
            return "ideal"
        return "model"

    def actuators_line(self, robot) -> str:
        """``actuators: motor model (the robot file's motors)`` or ``actuators:
        ideal (...)``: what the commands print."""
        if self.actuators(robot) == "model":
            return "actuators: motor model (the robot file's motors; --motors ideal: the paper's)"
        why = "--motors ideal" if self["motors"] == "ideal" else "the robot declares no motors"
        return f"actuators: ideal, the paper's ({why})"

    def sensing(self, params):
        """The :class:`~discwalker.closedloop.sensing.Sensing` of ``sensors`` and
        ``estimator`` on the robot description ``params`` (``None`` without sensors)."""
        if self["sensors"] is None:
            return None
        from ..closedloop.sensing import parse_sensing

        return parse_sensing(self["sensors"], params, self["estimator"])

    def simulate(self, loop, x0, steps: int | None = None, record: bool = True):
        """Walk ``loop`` from ``x0`` on this run's ``engine`` (with its ``push`` at
        ``push_phase``)."""
        steps = self["steps"] if steps is None else steps
        if self["engine"] == "mujoco":
            from ..closedloop.mujoco_engine import simulate_mujoco

            return simulate_mujoco(
                loop,
                x0,
                steps=steps,
                record=record,
                engine=mujoco_engine(self.values),
                push=self["push"],
                push_phase=self["push_phase"],
            )
        from ..analysis.scenarios import run_with_push

        return run_with_push(
            loop,
            x0,
            steps,
            self["push"],
            rtol=self["rtol"],
            record=record,
            push_phase=self["push_phase"],
        )

    def initial_state(self, model, gait) -> np.ndarray:
        """``x0 = (q, dq)``: at rest at ``from_rest`` (default: the symmetric
        stance 10 deg behind the slope normal, i.e. the paper's -10, -20 deg on
        level ground) or on the nominal orbit just after impact.

        A posture at rest must have no foot below the ground: both feet down
        (within :data:`REST_GROUND_TOL` of a leg length, then ``q_r`` is put
        exactly on the guard ``q_r = 2 (q_N - slope)``), or the swing foot in the
        air (a notice on stderr says so); the stance foot is the one at the
        origin.

        The law drives the shape to the gait's reference at the posture's
        ``q_N`` (continued along its tangent before the step's ``q_N^+``).
        Where that reference posture has the trailing foot below the ground
        (:func:`reference_foot_gap`; ``rabbit_disc``: its gait starts at
        ``q_N^+ = -4.84`` deg with bent knees, and its reference at -10 deg
        puts the trailing foot 121 mm under the ground), the start would
        push the trailing foot into the ground: the rigid engine, which on
        flat ground does not check a foot behind the stance foot, lets it
        pass under the ground (22 mm for ``rabbit_disc``), MuJoCo's ground
        holds it and the robot stands up on it (the
        stance foot leaves the ground).  So the *default* start is then the
        gait's own post-impact posture ``q^+`` at rest (both feet down, the
        shape on its reference), and a posture given in ``from_rest`` gets a
        warning (docs/motors.md).  ``gait`` None (a start at rest without
        one): the posture alone, no reference to compare."""
        import numpy as np

        from ..gait.orbit import nominal_velocity  # not gait.design: scipy.optimize
        from ..impact.guard import leg_index, q_leg_on_guard

        if self["from_orbit"]:
            Q, DQ = nominal_velocity(model, gait, [gait.q_plus])
            return np.r_[Q[0], DQ[0]]
        text = self["from_rest"]
        if text is None:
            qN = model.slope - np.radians(10.0)
            qr = float(q_leg_on_guard(model, qN))
            tol = REST_GROUND_TOL * model.params.leg.length
            if gait is not None and reference_foot_gap(model, gait, qN) < -tol:
                return np.r_[gait_rest_posture(model, gait), np.zeros(model.n)]
        else:
            try:
                qN_deg, qr_deg = (float(x) for x in text.replace(" ", "").split(","))
            except ValueError:
                raise InputError(
                    f"from_rest = {text!r}: expected 'QN_DEG,QR_DEG', e.g. '-10,-20'"
                ) from None
            s_deg = np.degrees(model.slope)
            if not (
                np.isfinite(qN_deg)
                and np.isfinite(qr_deg)
                and abs(qN_deg - s_deg) < 60
                and abs(qr_deg) < 120
            ):
                raise InputError(
                    f"from_rest = {text!r}: q_N must be within 60 deg of the slope normal "
                    "and |q_r| < 120 deg (hip above the ground, legs less than 120 deg apart)"
                )
            qN, qr = np.radians(qN_deg), np.radians(qr_deg)
        q = np.zeros(model.n)
        q[model.index("q_N")] = qN
        q[leg_index(model)] = qr
        if model.n_shape > 1:  # torso upright
            q[model.index("q_t")] = q[model.index("q_N")] - np.radians(self["torso_angle"])
        height = model.swing_foot_height(q)
        tol = REST_GROUND_TOL * model.params.leg.length
        if abs(height) <= tol:  # both feet down: exactly on the guard
            q[leg_index(model)] = q_leg_on_guard(model, qN)
        elif height < 0:
            raise InputError(
                f"from_rest = {text!r}: the swing foot is {-height * 1000:.3g} mm below the "
                f"ground; both feet are down when q_r = 2 (q_N - slope) (in degrees: q_r = "
                f"{2 * (np.degrees(qN) - np.degrees(model.slope)):.4g} for this q_N), and a "
                "larger |q_r| lifts the swing foot"
            )
        else:
            from ..progress import warning

            warning(
                f"starting at rest on the stance foot; the swing foot is "
                f"{height * 1000:.3g} mm above the ground"
            )
        gap = 0.0 if gait is None or text is None else reference_foot_gap(model, gait, qN)
        if gap < -tol:
            from ..progress import warning

            warning(
                f"from_rest = {text!r}: the gait's reference at q_N = {np.degrees(qN):.4g} deg "
                f"(its step starts at {np.degrees(gait.q_plus):.4g} deg) has the trailing foot "
                f"{-gap * 1000:.3g} mm below the ground: the law drives it into the ground "
                "(MuJoCo: the robot stands up on it); the default start (no from_rest) is the "
                "gait's post-impact posture"
            )
        return np.r_[q, np.zeros(model.n)]

    def to_dict(self) -> dict:
        """All option values (a plain dict)."""
        return dict(self.values)

    def replace(self, **changes) -> Experiment:
        """A copy with some option values changed (by a study: the changed
        options are no longer the user's, so they leave :attr:`explicit`)."""
        return dataclasses.replace(
            self, values={**self.values, **changes}, explicit=self.explicit - set(changes)
        )


def reference_foot_gap(model, gait, qN: float) -> float:
    """Height [m] of the swing foot above the ground in the gait's reference
    posture at ``qN`` (the shape ``h_r`` on the reference the law tracks,
    continued along its tangent outside the step): negative where a start
    at that ``q_N`` is driven to put the trailing foot below the ground."""
    from ..gait.orbit import gait_orbit

    q = gait_orbit(model, gait, [float(qN)], disc_reference=False).q[0]
    return model.swing_foot_height(q)


def gait_rest_posture(model, gait):
    """The gait's post-impact configuration ``q^+`` (both feet on the ground,
    the shape on its reference at ``q_N^+``, the disc at 0): the posture of
    a start at rest on the gait."""
    from ..gait.orbit import gait_orbit

    return gait_orbit(model, gait, [gait.q_plus], disc_reference=False).q[0].copy()


def parse_terrain(spec: str, steps: int):
    """A :class:`~discwalker.closedloop.terrain.Terrain` from ``spec``:
    ``std=S,seed=N[,slope_std=A]`` (``steps`` heights from N(0, S^2) [m],
    seed default 0, and per-step slope changes from N(0, A^2) [rad], default
    0) or ``file=PATH`` (one height [m] per line, optionally a second column,
    the slope change [rad]; ``#`` comments; fewer rows than ``steps``: the
    ground is flat past the last foothold, as in :class:`Terrain`, and a
    warning says from which step).  Bad specs and files raise
    :class:`InputError` with one line."""
    from pathlib import Path

    import numpy as np

    from ..closedloop.terrain import MAX_HEIGHT, MAX_SLOPE_CHANGE, Terrain

    head = spec.replace(" ", "").split(",")[0].partition("=")[0]
    if head in ("edge", "tiles", "profile"):
        return parse_profile(spec, steps)
    items = {}
    if spec.lstrip().startswith("file="):  # the rest is the path, as given (spaces, commas)
        items["file"] = spec.lstrip()[len("file=") :]
    for part in [] if items else spec.replace(" ", "").split(","):
        key, sep, val = part.partition("=")
        if not sep or key not in ("std", "seed", "slope_std", "file") or key in items:
            raise InputError(
                f"terrain = {spec!r}: expected 'std=METRES,seed=N[,slope_std=RAD]' or 'file=PATH'"
            )
        items[key] = val
    if "file" in items:
        if len(items) > 1:
            raise InputError(f"terrain = {spec!r}: 'file=' takes no other keys")
        path = Path(items["file"])
        try:
            lines = path.read_text(encoding="utf-8-sig").splitlines()
        except OSError as exc:
            raise InputError(
                f"terrain file {str(path)!r}: cannot read it ({exc.strerror})"
            ) from None
        except UnicodeDecodeError:
            raise InputError(
                f"terrain file {str(path)!r}: not a text file (expected one height [m] per "
                "line, optionally a slope change [rad])"
            ) from None
        rows = []
        for i, line in enumerate(lines, 1):
            text = line.split("#", 1)[0].strip()
            if not text:
                continue
            cols = text.replace(",", " ").split()
            if len(cols) > 2:
                raise InputError(
                    f"terrain file {str(path)!r} line {i}: {text!r} has {len(cols)} columns "
                    "(allowed: height [m], optionally slope change [rad])"
                )
            row = []
            for col, what in zip(cols, ("height [m]", "slope change [rad]"), strict=False):
                try:
                    v = float(col)
                except ValueError:
                    raise InputError(
                        f"terrain file {str(path)!r} line {i}: {col!r} is not a number ({what})"
                    ) from None
                if not np.isfinite(v):
                    raise InputError(
                        f"terrain file {str(path)!r} line {i}: {col!r} is not finite ({what})"
                    )
                top = MAX_HEIGHT if not row else MAX_SLOPE_CHANGE
                if abs(v) > top:
                    raise InputError(
                        f"terrain file {str(path)!r} line {i}: {col!r} {what} is implausible; "
                        f"allowed: at most {top:g} {'m' if not row else 'rad'} either way (the "
                        "walkers here fail at steps of a few cm)"
                    )
                row.append(v)
            rows.append(row)
        if not rows:
            raise InputError(
                f"terrain file {str(path)!r}: no heights (one height [m] per line, '#' comments)"
            )
        if len(rows) < steps:  # docs/terrain.md: past its last foothold the ground is flat
            from ..progress import warning_once

            warning_once(
                f"terrain file {str(path)!r}: {len(rows)} height(s) for {steps} steps; the "
                f"ground is flat (relative to the last foothold) from step {len(rows)} on"
            )
        widths = {len(r) for r in rows}
        if len(widths) > 1:
            raise InputError(
                f"terrain file {str(path)!r}: some rows have a slope change and some not "
                "(give it on every row or none)"
            )
        if widths == {2}:
            return Terrain.with_slope_changes([r[0] for r in rows], [r[1] for r in rows])
        return Terrain(np.array([r[0] for r in rows]))
    if "std" not in items:
        raise InputError(f"terrain = {spec!r}: give std=METRES (and seed=N) or file=PATH")
    try:
        std = float(items["std"])
        seed = int(items.get("seed", "0"))
        slope_std = float(items.get("slope_std", "0"))
    except ValueError:
        raise InputError(
            f"terrain = {spec!r}: std must be a number [m], slope_std a number [rad] "
            "and seed an integer"
        ) from None
    if not (np.isfinite(std) and std >= 0):
        raise InputError(f"terrain = {spec!r}: std must be a finite number >= 0 [m]")
    if not (np.isfinite(slope_std) and slope_std >= 0):
        raise InputError(f"terrain = {spec!r}: slope_std must be a finite number >= 0 [rad]")
    if seed < 0:
        raise InputError(f"terrain = {spec!r}: seed must be >= 0")
    return Terrain.normal(std, seed, steps, slope_std=slope_std)


def parse_profile(spec: str, steps: int):
    """A terrain :class:`~discwalker.closedloop.terrain.Profile` from ``spec``
    (ground as geometry): ``edge=X:H[;X:H...]``, ``tiles=W,std=S[,seed=N,
    start=X]`` (``50 steps`` tiles of ``W`` [m] from ``X`` [m], default 0.1 m,
    at heights from N(0, S^2)) or ``profile=PATH`` (rows ``x z`` [m], ``#``
    comments; a repeated ``x`` is a vertical edge).  One-line errors."""
    from pathlib import Path

    from ..closedloop.terrain import Profile

    text = spec.replace(" ", "")
    key, _, val = text.partition("=")
    if key == "edge":
        pts = []
        for item in val.split(";"):
            x, sep, h = item.partition(":")
            try:
                pts.append((float(x), float(h)))
            except ValueError:
                raise InputError(
                    f"terrain = {spec!r}: expected edge=X:H[;X:H...] (metres)"
                ) from None
            if not sep:
                raise InputError(f"terrain = {spec!r}: expected edge=X:H[;X:H...] (metres)")
        return Profile.edges([p[0] for p in pts], [p[1] for p in pts])
    if key == "profile":
        path = Path(val)
        try:
            lines = path.read_text().splitlines()
        except OSError as exc:
            raise InputError(f"terrain profile {val!r}: cannot read it ({exc.strerror})") from None
        xs, zs = [], []
        for i, line in enumerate(lines, 1):
            t = line.split("#", 1)[0].strip()
            if not t:
                continue
            cols = t.replace(",", " ").split()
            try:
                x, z = (float(c) for c in cols)
            except ValueError:
                raise InputError(
                    f"terrain profile {val!r} line {i}: {t!r}: expected two numbers, x z [m]"
                ) from None
            xs.append(x)
            zs.append(z)
        return Profile.from_points(xs, zs)
    items = {}
    for part in text.split(","):
        k, sep, v = part.partition("=")
        if not sep or k not in ("tiles", "std", "seed", "start") or k in items:
            raise InputError(f"terrain = {spec!r}: expected tiles=W,std=S[,seed=N,start=X]")
        items[k] = v
    try:
        w = float(items["tiles"])
        std = float(items["std"])
        seed = int(items.get("seed", "0"))
        start = float(items.get("start", "0.1"))
    except (KeyError, ValueError):
        raise InputError(f"terrain = {spec!r}: expected tiles=W,std=S[,seed=N,start=X]") from None
    return Profile.random_tiles(std, seed, start, w, 50 * steps)
