"""The exported controller: a controller and its sensors -> a small C99 library.

:func:`export_controller` takes a controller of :mod:`discwalker.control`
(its model, gait and gains: the same :class:`~discwalker.control.blocks.ControllerBlocks`
the closed loop packs) and the settings of the robot's sampled loop
(:class:`ExportSettings`: control rate, the estimator's cut-off, the encoders'
resolution, saturation, the touchdown rule) and returns an :class:`Exported`:
the text of every file of the library, written by :meth:`Exported.write`.

The files (``c/`` next to this module holds the hand-written ones):

==========================  ====================================================
``dw_controller.h``/``.c``  the API, the state struct, the sampled controller,
                            the gait evaluation and the laws (hand-written:
                            a port of the compiled Python)
``dw_estimator.h``,         the velocity estimator (:data:`ESTIMATORS`)
``dw_estimator_fd.c``
``dw_ekf.h``/``.c``         with a sensor suite: the EKF (:data:`ESTIMATORS`)
``dw_dynamics.h``/``.c``    ``D``, ``C dq + G``, ``G_N`` and the swing foot,
                            printed from the sympy expressions (:mod:`.ccode`)
``dw_config.h``             sizes, the law, the rate, every layout's offsets
                            (``DW_P_*``, ``DW_G_*``, ``DW_K_*``), the joints
``dw_mathf.h``              sine, cosine, exponential in float arithmetic
                            alone (the float build: the same bits everywhere)
``dw_tables.h``/``.c``      the constant tables: the model's parameters, the
                            packed gait (:meth:`~discwalker.gait.gait.Gait.pack`),
                            the gains, ``Delta_q``, limits, encoder calibration
``dw_udp.h``                the software-in-the-loop packets (:mod:`.sil`)
``dw_udp_controller.c``     the controller as a UDP process (POSIX)
``example_main.c``          the minimal main loop of the README
``README.md``               how to build it and call it
==========================  ====================================================

Extending it (issues 23 and 24): a part of the exported controller is one
entry of :data:`ESTIMATORS` or :data:`LAWS` naming its C files (and the
generated functions of :data:`discwalker.export.ccode.FUNCTIONS` it needs);
the exporter copies the files of the parts chosen.  The estimators: the
filtered difference (the estimator of :mod:`discwalker.control._sensors`)
and, with a sensor suite, the EKF of :mod:`discwalker.closedloop._estimator`
(``dw_ekf.h``: it estimates the whole state and detects the touchdown
itself, so the controller calls it through its own ``dw_step_readings``);
the laws: the plain law (with the optional
clip at the torque limits) or the constrained law of
:mod:`discwalker.control.envelope` (``dw_envelope.h``: the law's commanded
accelerations realized within the motors, the torque limits, the disc-speed
range and the friction cone, exported where the robot runs its motor model:
the ``envelope`` of :func:`export_controller`).

Length: about 680 lines: every generated file's text (the configuration
header's defines, the constant tables, the README) is assembled here from
the layouts the compiled Python reads, so that one module names them all.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from string import Template

import numpy as np

from ..control._kernels import CTRL_HEAD, ctrl_layout
from ..control._sensors import estimator_pole
from ..control.blocks import KIND_HZD, KIND_PAPER, KIND_TIME
from ..dynamics.codegen import PARAM_LAYOUT
from ..errors import InputError
from ..gait._kernels import CHEB_HEAD, GAIT_HEADER, PIECE_HEAD
from ..impact.plastic import relabel_matrix
from . import ccode

C_DIR = Path(__file__).with_name("c")

#: the estimators: name -> (C files, compiled sources, generated functions, what it is)
ESTIMATORS = {
    "filtered_difference": (
        ("dw_estimator.h", "dw_estimator_fd.c"),
        ("dw_estimator_fd.c",),
        (),
        "first-order low-pass on the backward difference (discwalker.control._sensors)",
    ),
    "ekf": (
        ("dw_estimator.h", "dw_ekf.h", "dw_ekf.c"),
        ("dw_ekf.c",),
        ("ekf_jacobians", "hip_jdot", "impact_derivatives"),
        "the extended Kalman filter on the swing dynamics with the impact map as its reset "
        "(discwalker.closedloop._estimator, docs/estimation.md)",
    ),
}
#: the laws: name -> (C files, generated functions, what it is)
LAWS = {
    "plain": (
        ("dw_controller.h", "dw_controller.c"),
        ("dynamics", "swing_foot"),
        "the law as designed, optionally clipped to the torque limits",
    ),
    "constrained": (
        ("dw_controller.h", "dw_controller.c", "dw_envelope.h"),
        ("dynamics", "swing_foot", "com_kinematics"),
        "the law's commands realized within the motors' torque-speed lines, the torque "
        "limits, the disc-speed range and the friction cone (discwalker.control.envelope)",
    ),
}
#: the files of every export, whatever its parts
COMMON_FILES = (
    "dw_tables.h",
    "dw_mathf.h",
    "dw_udp.h",
    "dw_udp_controller.c",
    "example_main.c",
)

LAW_CODES = {KIND_PAPER: "DW_LAW_PAPER", KIND_HZD: "DW_LAW_HZD", KIND_TIME: "DW_LAW_TIME"}
LAW_NAMES = {KIND_PAPER: "paper", KIND_HZD: "hzd", KIND_TIME: "time"}

#: the C library's source files (compiled), in link order, with the filtered
#: difference (an export's own: :attr:`Exported.sources`)
SOURCES = ("dw_controller.c", "dw_estimator_fd.c", "dw_dynamics.c", "dw_tables.c")


def sources_of(estimator: str) -> tuple[str, ...]:
    """The compiled sources of an export with ``estimator`` (:data:`ESTIMATORS`)."""
    return ("dw_controller.c", *ESTIMATORS[estimator][1], "dw_dynamics.c", "dw_tables.c")


@dataclass(frozen=True)
class ExportSettings:
    """How the robot runs the exported controller.

    ``rate`` [Hz]: the control rate (the estimator's period ``T = 1/rate``);
    ``cutoff`` [Hz]: the velocity estimator's cut-off (below ``rate / 2``);
    ``encoders``: counts per revolution of every joint's encoder, one
    integer or one per joint (``{coordinate: counts}``; negative: reversed;
    ``None``: 16384, or with the EKF the sensor suite's ``[sensors.encoders]``
    at the joint, ``counts`` times the gear ratio for motor-side encoders);
    ``saturate``: clip the torques at the robot's ``[limits]``;
    ``min_ahead`` [m]: a closed swing-foot switch ends the step only with the
    swing foot this far ahead (default 1 % of the leg, the closed loop's
    :class:`~discwalker.closedloop.loop.Checks`).
    """

    rate: float = 1000.0
    cutoff: float = 50.0
    encoders: object = None
    saturate: bool = False
    min_ahead: float | None = None

    def check(self) -> None:
        """Refuse a rate, cut-off or touchdown distance out of range."""
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise InputError(f"control rate = {self.rate!r} Hz: must be a positive number")
        if not (np.isfinite(self.cutoff) and 0 < self.cutoff < 0.5 * self.rate):
            raise InputError(
                f"cutoff = {self.cutoff!r} Hz: must be > 0 and below half the control rate "
                f"({0.5 * self.rate:g} Hz)"
            )
        if self.min_ahead is not None and not (np.isfinite(self.min_ahead) and self.min_ahead >= 0):
            raise InputError(f"min_ahead = {self.min_ahead!r} m: must be >= 0")

    def counts(self, joints) -> list[int]:
        """Counts per revolution of each of ``joints`` (coordinate names)."""
        enc = 16384 if self.encoders is None else self.encoders
        per = dict(enc) if isinstance(enc, dict) else {j: enc for j in joints}
        unknown = set(per) - set(joints)
        if unknown:
            raise InputError(
                f"encoders: no joint {sorted(unknown)[0]!r} (joints: {', '.join(joints)})"
            )
        out = []
        for j in joints:
            c = per.get(j)
            if c is None:
                raise InputError(f"encoders: no counts per revolution for joint {j!r}")
            if int(c) != c or not 16 <= abs(int(c)) <= 2**30:
                raise InputError(
                    f"encoders: {j} = {c!r}: counts per revolution must be an integer "
                    "with 16 <= |counts| <= 2^30"
                )
            out.append(int(c))
        return out


@dataclass(frozen=True)
class Exported:
    """The exported library: ``files`` (name -> text) and what it is
    (``info``: robot, gait digest, law, sizes, rate ...)."""

    files: dict
    info: dict = field(default_factory=dict)

    @property
    def sources(self) -> tuple[str, ...]:
        """The C files to compile, in link order."""
        return sources_of(self.info.get("estimator", "filtered_difference"))

    def write(self, out) -> Path:
        """Write every file into the directory ``out`` (created; each file
        replaced atomically) and return it."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        for name, text in self.files.items():
            fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{name}.", suffix=".tmp")
            with os.fdopen(fd, "w") as f:
                f.write(text)
            os.replace(tmp, out / name)
        return out


def _real(x: float) -> str:
    """A table entry: ``repr`` (the shortest text that reads back the same
    double) inside ``DW_C``; infinities as ``INFINITY``."""
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    if not math.isfinite(x):
        raise ValueError(f"a non-finite table entry {x!r}")
    return f"DW_C({float(x)!r})"


def _table(ctype: str, name: str, size: str, values, fmt=_real, per_line: int = 4) -> str:
    vals = [fmt(v) for v in values]
    rows = [", ".join(vals[i : i + per_line]) for i in range(0, len(vals), per_line)]
    body = ",\n".join(f"    {r}" for r in rows) if rows else "    0"
    return f"const {ctype} {name}[{size}] = {{\n{body}\n}};\n"


def _defines(prefix: str, layout, comment: str) -> str:
    lines = [f"/* {comment} */"]
    lines += [f"#define {prefix}{k.upper()} {o}" for k, o in layout.offsets.items()]
    return "\n".join(lines) + "\n"


def _joint_lines(model) -> list[str]:
    """What each coordinate measures while leg A stands (the angle map)."""
    names = {
        "stance_leg": "leg A",
        "swing_leg": "leg B",
        "stance_thigh": "thigh A",
        "swing_thigh": "thigh B",
        "stance_shank": "shank A",
        "swing_shank": "shank B",
        "torso": "torso",
        "disc": "disc",
    }
    A = model.angle_map
    out = []
    for b, row in zip(model.bodies, A, strict=True):
        terms = []
        for c, a in zip(model.coordinates, row, strict=True):
            if a != 0:
                sign = "+" if a > 0 else "-"
                mag = "" if abs(a) == 1 else f"{abs(a):g} "
                terms.append(f"{sign} {mag}{c}")
        text = " ".join(terms).lstrip("+ ")
        out.append(f" *   theta({names.get(b, b)}) = {text}")
    return out


def export_controller(
    controller, settings: ExportSettings | None = None, envelope=None, sensing=None
) -> Exported:
    """The C library of ``controller`` (a :class:`~discwalker.control.controllers.PaperController`,
    ``HZDController`` or ``TimeController``) run as :class:`ExportSettings` say.

    ``envelope``: the limits of the constrained law
    (:class:`~discwalker.control.envelope.Envelope`, the closed loop's
    ``ClosedLoop.envelope``: with the motor model, its ``motors`` and the
    friction cone); ``None`` or an empty one: the plain law.  With its
    ``motors`` the law's mass matrix carries the motors' reflected rotor
    inertias, as the closed loop's does.

    ``sensing``: the robot's sensor suite and estimator
    (:class:`~discwalker.closedloop.sensing.Sensing`, the closed loop's
    ``Sampling.sensing``): with its ``ekf`` the library estimates the state
    by the EKF from the suite's readings, with its settings (noise variances
    from the datasheets, gate, ...) as the table ``dw_ekf_cfg``; ``None``:
    the filtered difference on the encoders and an absolute pitch."""
    settings = settings or ExportSettings()
    settings.check()
    if sensing is not None and sensing.estimator.kind != "ekf":
        raise InputError(
            f"estimator = {sensing.estimator.kind!r}: the export carries the EKF (--sensors, "
            "--estimator ekf) or, without --sensors, the filtered difference on the encoders "
            "and an absolute pitch; the complementary filter and the suite's difference are "
            "not exported"
        )
    blocks = controller.blocks()
    model, gait = controller.model, controller.gait
    if blocks.kind not in LAW_CODES:
        raise InputError(f"controller kind {blocks.kind}: only paper, hzd and time export")
    n, nu, nr = model.n, model.n - 1, model.n_shape
    joints = list(model.coordinates[:-1])
    counts = settings.counts(joints) if sensing is None else _suite_counts(model, sensing, settings)
    limits = model.params.limits
    torque = [
        float(limits.torque[c]) if limits is not None and c in limits.torque else math.inf
        for c in joints
    ]
    if settings.saturate and not all(math.isfinite(v) for v in torque):
        missing = [c for c, v in zip(joints, torque, strict=True) if not math.isfinite(v)]
        raise InputError(
            f"saturation needs a torque limit for every joint; robot {model.name!r} has none "
            f"for {', '.join(missing)} (add [limits] torque = {{...}})"
        )
    gait_block = trim_gait(np.asarray(blocks.gait, float), GAIT_PARTS[blocks.kind])
    ctrl = np.asarray(blocks.ctrl, float)
    if len(ctrl) != len(ctrl_layout(nr)):
        raise AssertionError("controller block of the wrong length")
    digest = gait.to_dict()["content_digest"]
    period = 1.0 / settings.rate
    alpha = estimator_pole(settings.cutoff, period)
    slope = float(model.slope)
    min_ahead = 0.01 * model.params.leg.length if settings.min_ahead is None else settings.min_ahead
    deg_max = max(gait.shape.shape[1] - 1, gait.speed.size - 1)
    estimator = "filtered_difference" if sensing is None else "ekf"
    law = "plain" if envelope is None or envelope.empty else "constrained"
    law_files, functions, _ = LAWS[law]
    est_files, _, est_functions, _ = ESTIMATORS[estimator]
    needed = list(functions) + [f for f in est_functions if f not in functions]
    funcs = ccode.generate(model.structure, needed)
    ekf_cfg = None
    if estimator == "ekf":
        sensing.check(model, settings.rate)
        ekf_cfg = _ekf_settings(model, sensing, settings.rate, min_ahead)
    info = {
        "robot": model.name,
        "coordinates": list(model.coordinates),
        "joints": joints,
        "controller": LAW_NAMES[blocks.kind],
        "estimator": estimator,
        "law": law,
        "motors": bool(law == "constrained" and envelope.motors),
        "friction_cone": bool(law == "constrained" and envelope.friction is not None),
        "gait_digest": digest,
        "rate": settings.rate,
        "cutoff": settings.cutoff,
        "alpha": alpha,
        "counts_per_rev": counts,
        "saturate": settings.saturate,
        "min_ahead": min_ahead,
        "n": n,
        "n_shape": nr,
        "gait_len": int(gait_block.size),
        "regulate_disc": bool(ctrl[CTRL_HEAD["reg_on"]]),
    }
    if ekf_cfg is not None:
        st = sensing.suite
        info["sensors"] = [
            k
            for k in ("encoders", "gyro", "accelerometer", "tilt", "contact")
            if getattr(st, k) is not None
        ]
    from .. import __version__

    config = [
        "/*",
        " * dw_config.h -- written by `discwalker export`; do not edit (export again).",
        f" * discwalker {__version__}: robot {model.name!r}, controller "
        f"{LAW_NAMES[blocks.kind]!r}, estimator {estimator!r}, law {law!r}.",
        f" * Gait: content digest {digest}",
        f" * (q_N from {gait.q_plus!r} to {gait.q_minus!r} rad, period {gait.period!r} s).",
        " *",
        f" * Coordinates q = ({', '.join(model.coordinates)}); the joints (encoders) are",
        f" * {', '.join(joints)} and q_N is the IMU's.  The absolute angle of each body",
        " * from the world vertical while leg A stands:",
        *_joint_lines(model),
        " */",
        "#ifndef DW_CONFIG_H",
        "#define DW_CONFIG_H",
        "",
        f'#define DW_ROBOT "{model.name}"',
        f'#define DW_GAIT_DIGEST "{digest}"',
        f'#define DW_DISCWALKER_VERSION "{__version__}"',
        f"#define DW_NQ {n} /* coordinates */",
        f"#define DW_NU {nu} /* motors */",
        f"#define DW_NJ {nu} /* encoders (the joints) */",
        f"#define DW_NR {nr} /* shape coordinates */",
        f"#define DW_RS {model.shape_slice.start} /* the first shape coordinate */",
        f"#define DW_NY {2 * nr + 2} /* the law's outputs */",
        f"#define DW_NP {len(PARAM_LAYOUT)}",
        f"#define DW_GAIT_LEN {gait_block.size}",
        f"#define DW_CTRL_LEN {ctrl.size}",
        f"#define DW_DEG_MAX {deg_max}",
        f"#define DW_HAS_DISC {int(model.has_disc)}",
        "",
        "#define DW_LAW_PAPER 1",
        "#define DW_LAW_HZD 2",
        "#define DW_LAW_TIME 3",
        f"#define DW_LAW {LAW_CODES[blocks.kind]}",
        f"#define DW_SATURATE {int(settings.saturate)} /* clip at dw_torque_limit */",
        f"#define DW_CONSTRAINED {int(law == 'constrained')} /* {LAWS[law][2]} */",
        "",
        f"#define DW_RATE {settings.rate!r} /* [Hz] */",
        f"#define DW_PERIOD DW_C({period!r}) /* [s] */",
        f"#define DW_CUTOFF {settings.cutoff!r} /* [Hz] the estimator's cut-off */",
        f"#define DW_ALPHA DW_C({alpha!r}) /* exp(-2 pi DW_CUTOFF DW_PERIOD) */",
        f"#define DW_MIN_AHEAD DW_C({min_ahead!r}) /* [m] */",
        f"#define DW_COS_SLOPE DW_C({math.cos(slope)!r}) /* the model's ground slope */",
        f"#define DW_SIN_SLOPE DW_C({math.sin(slope)!r})",
        f"#define DW_SIGMA_OFFSET0 DW_C({float(blocks.sigma_offset)!r}) /* [kg m^2/s] */",
        "",
        "#define DW_JOINT_NAMES {" + ", ".join(f'"{j}"' for j in joints) + "}",
        "#define DW_Y_NAMES {" + ", ".join(f'"{y}"' for y in _y_names(blocks.kind, model)) + "}",
        "",
        _defines("DW_P_", PARAM_LAYOUT, "the parameter vector dw_params (PARAM_LAYOUT)"),
        _defines("DW_G_", GAIT_HEADER, "the gait header of dw_gait (gait._kernels.GAIT_HEADER)"),
        _defines("DW_CH_", CHEB_HEAD, "a piecewise-Chebyshev block's head (CHEB_HEAD)"),
        f"#define DW_CH_FIRST_PIECE {len(CHEB_HEAD)}",
        _defines("DW_PC_", PIECE_HEAD, "a Chebyshev piece's head (PIECE_HEAD), then f, f', f''"),
        f"#define DW_PC_COEF {len(PIECE_HEAD)}",
        _defines("DW_K_", CTRL_HEAD, "the controller block dw_ctrl (control._kernels.CTRL_HEAD)"),
        f"#define DW_K_KP {len(CTRL_HEAD)} /* Kp (row-major), then Kv */",
        "",
        *(_envelope_config(model) if law == "constrained" else []),
        *(_ekf_config(model, sensing, law) if ekf_cfg is not None else ["#define DW_EKF 0", ""]),
        "#endif",
        "",
    ]
    R = relabel_matrix(model)
    disc_row = model.disc_row() if model.has_disc else np.zeros(n)
    tables = (
        "/* dw_tables.c -- written by `discwalker export`; do not edit (export again).\n"
        f" * Robot {model.name!r}, gait {digest}. */\n"
        '#include "dw_tables.h"\n\n'
        + _table("dw_real", "dw_params", "DW_NP", model.p)
        + _table("dw_real", "dw_gait", "DW_GAIT_LEN", gait_block)
        + _table("dw_real", "dw_ctrl", "DW_CTRL_LEN", ctrl)
        + _table("dw_real", "dw_relabel", "DW_NQ * DW_NQ", R.ravel(), per_line=n)
        + _table("dw_real", "dw_disc_row", "DW_NQ", disc_row)
        + _table("dw_real", "dw_torque_limit", "DW_NU", torque)
        + "const dw_real dw_binomial[DW_DEG_MAX + 1][DW_DEG_MAX + 1] = {\n"
        + ",\n".join(
            "    {" + ", ".join(_real(math.comb(a, b)) for b in range(deg_max + 1)) + "}"
            for a in range(deg_max + 1)
        )
        + "\n};\n"
        + (_envelope_tables(model, envelope) if law == "constrained" else "")
        + (_ekf_tables(model, ekf_cfg) if ekf_cfg is not None else "")
        + _table("int32_t", "dw_counts_per_rev", "DW_NJ", counts, fmt=str)
        + _table("int32_t", "dw_counts_zero", "DW_NJ", [0] * nu, fmt=str)
    )
    header = "/* dw_dynamics.c -- printed by sympy (discwalker.export.ccode); do not edit. */\n"
    dyn_h = (
        "/* dw_dynamics.h -- printed by sympy (discwalker.export.ccode); do not edit. */\n"
        "#ifndef DW_DYNAMICS_H\n#define DW_DYNAMICS_H\n\n"
        '#include "dw_controller.h"\n\n' + "\n".join(f.prototype for f in funcs) + "\n#endif\n"
    )
    dyn_c = header + '#include "dw_dynamics.h"\n\n' + "\n".join(f.definition for f in funcs)
    files = {name: (C_DIR / name).read_text() for name in (*law_files, *est_files, *COMMON_FILES)}
    files["dw_config.h"] = "\n".join(config)
    files["dw_tables.c"] = tables
    files["dw_dynamics.h"] = dyn_h
    files["dw_dynamics.c"] = dyn_c
    files["README.md"] = _readme(info, files["example_main.c"])
    return Exported(files=files, info=info)


def _total_mass(model) -> float:
    """The sum of the body masses, added as the compiled ``total_mass`` adds
    them (parameter-vector order: :func:`discwalker.dynamics.codegen`'s
    ``_total_mass_source``), so the same double."""
    import sympy as sp

    from ..description.params import PARAM_NAMES
    from ..dynamics.symbolic import derive

    _, mtot = sp.fraction(derive(model.structure).points["com"][0])
    terms = {}
    for term in sp.Add.make_args(sp.expand(mtot)):
        coeff, sym = term.as_coeff_Mul()
        terms[sym.name] = int(coeff)
    p = dict(zip(PARAM_NAMES, model.p, strict=True))
    total = None
    for k in PARAM_NAMES:
        if k in terms:
            v = p[k] if terms[k] == 1 else terms[k] * p[k]
            total = v if total is None else total + v
    return float(total)


def _suite_counts(model, sensing, settings: ExportSettings) -> list[int]:
    """The joint-side counts per revolution of the suite's encoders (the
    EKF's measurement variances are theirs); a suite without encoders (the
    joint angles read exactly, as the closed loop's sensors then read them):
    ``settings``' counts for ``dw_step``'s conversion."""
    enc = sensing.suite.encoders
    if enc is None:  # exact joint angles (a simulation's): the EKF trusts them as exact
        return settings.counts(list(model.coordinates[:-1]))
    if settings.encoders is not None:
        raise InputError(
            f"--encoders {settings.encoders!r}: with --sensors the encoders are the suite's "
            "[sensors.encoders] (change them there: --sensors robot,encoders.counts=N)"
        )
    out = []
    for c, step in zip(model.coordinates[:-1], sensing.encoder_steps(model), strict=True):
        counts = 2 * math.pi / step
        if abs(counts - round(counts)) > 1e-6 * counts or not 16 <= round(counts) <= 2**30:
            raise InputError(
                f"sensors: encoders on {c}: {counts:.6g} counts per joint revolution (counts "
                "times the gear ratio): must be a whole number between 16 and 2^30"
            )
        out.append(int(round(counts)))
    return out


def _ekf_settings(model, sensing, rate: float, min_ahead: float) -> np.ndarray:
    """The settings of the closed loop's estimator block
    (:meth:`~discwalker.closedloop.sensing.Sensing.estimator_block`, from
    ``kind`` to ``p0``): the table ``dw_ekf_cfg``."""
    from ..control._estimator import estimator_layout

    block = sensing.estimator_block(model, rate, min_ahead)
    lay = estimator_layout(model.n)
    return block[: lay.slice("p0").stop]


def _ekf_config(model, sensing, law: str) -> list[str]:
    from ..control._estimator import estimator_layout

    lay = estimator_layout(model.n)
    end = lay.slice("p0").stop
    lines = ["/* the EKF's settings dw_ekf_cfg (control._estimator.estimator_layout) */"]
    lines += [f"#define DW_EK_{k.upper()} {o}" for k, o in lay.offsets.items() if o < end]
    acc = sensing.suite.accelerometer
    acc_range = math.inf if acc is None else float(acc.range)
    lines += [
        f"#define DW_EK_LEN {end}",
        "#define DW_EKF 1 /* the state estimated by the EKF (dw_ekf.h) */",
        f"#define DW_ACC_RANGE {_real(acc_range)} /* [m/s^2] the accelerometer's range */",
    ]
    if law != "constrained":
        lines.append(f"#define DW_TOTAL_MASS DW_C({_total_mass(model)!r}) /* [kg] */")
    return [*lines, ""]


def _ekf_tables(model, cfg: np.ndarray) -> str:
    R = relabel_matrix(model)
    nu = model.n - 1
    # the torques' relabeling: generalized forces Q+ = Delta_q^-T Q- (as the
    # closed loop's Sampling.block computes it)
    urel = np.linalg.inv(R).T[:nu, :nu]
    return _table("dw_real", "dw_ekf_cfg", "DW_EK_LEN", cfg) + _table(
        "dw_real", "dw_urel", "DW_NU * DW_NU", urel.ravel(), per_line=nu
    )


def _envelope_config(model) -> list[str]:
    from ..control._kernels import envelope_layout, envelope_rows

    lay = envelope_layout(model.n - 1)
    return [
        _defines("DW_EN_", lay, "the constrained law's limits dw_envelope (envelope_layout)"),
        f"#define DW_EN_LEN {len(lay)}",
        f"#define DW_NCON {envelope_rows(model.n - 1)} /* the program's rows at most */",
        f"#define DW_TOTAL_MASS DW_C({_total_mass(model)!r}) /* [kg] */",
        "",
    ]


def _envelope_tables(model, envelope) -> str:
    from ..closedloop.layout import motors_layout
    from ..closedloop.loop import motors_block

    nu = model.n - 1
    arm = np.zeros(nu)
    if envelope.motors:
        arm = motors_block(model)[motors_layout(nu).slice("armature")]
    return _table("dw_real", "dw_envelope", "DW_EN_LEN", envelope.block(model)) + _table(
        "dw_real", "dw_armature", "DW_NU", arm
    )


#: the gait's sub-blocks each law reads (the others are dropped from dw_gait)
GAIT_PARTS = {
    KIND_PAPER: ("shape_at", "landing_at", "speed_at", "momentum_at"),
    KIND_HZD: ("shape_at", "landing_at", "disc_ref_at"),
    KIND_TIME: ("shape_at", "landing_at", "time_ref_at"),
}
_GAIT_SLOTS = ("shape_at", "speed_at", "momentum_at", "disc_ref_at", "time_ref_at", "landing_at")


def trim_gait(block: np.ndarray, keep) -> np.ndarray:
    """The packed gait ``block`` with only the sub-blocks ``keep`` (slots of
    :data:`~discwalker.gait._kernels.GAIT_HEADER`, e.g. ``"momentum_at"``);
    a dropped one's offset is -1, as for a reference the gait lacks.  The
    kept sub-blocks are the same numbers in the same layout."""
    G = GAIT_HEADER
    head = np.array(block[: len(G)], dtype=float)
    starts = sorted(int(head[G[k]]) for k in _GAIT_SLOTS if head[G[k]] >= 0) + [block.size]
    parts = []
    pos = len(G)
    for k in _GAIT_SLOTS:
        o = int(head[G[k]])
        if o < 0 or k not in keep:
            head[G[k]] = -1
            continue
        end = starts[starts.index(o) + 1]
        parts.append(block[o:end])
        head[G[k]] = pos
        pos += end - o
    return np.concatenate([head, *parts])


def _y_names(kind: int, model) -> list[str]:
    shape = list(model.coordinates[model.shape_slice])
    h = [f"h_{c}" for c in shape] + [f"dh_{c}" for c in shape]
    tail = {KIND_PAPER: ["b", "c"], KIND_HZD: ["e_d", "de_d"], KIND_TIME: ["e_N", "de_N"]}
    return h + tail[kind]


def _law_line(info: dict) -> str:
    """What the README says of the exported law."""
    if info["law"] == "plain":
        return (
            "**plain**: the law as designed, on ideal actuators (exported without the motor "
            "model: `--motors ideal`, or a robot without `[motors]`)."
        )
    parts = ["the motors' torque-speed lines and current limits at the joint speeds"] * info[
        "motors"
    ]
    parts += ["the torque limits, the disc-speed range"] * info["motors"]
    parts += ["the friction cone and a least normal force"] * info["friction_cone"]
    return (
        "**constrained** (the motor model): the law's commanded accelerations realized within "
        + ", ".join(parts)
        + " (`dw_envelope.h`, discwalker's docs/motors.md; the shape outputs first)"
        + ("; the mass matrix carries the motors' reflected rotor inertias" * info["motors"])
        + ".  Where nothing binds the torques are the law's own, untouched; `state.limited` "
        "says which limits bound.  "
        + (
            "In the float build its program of two unknowns runs in float too (solved by "
            "enumeration: `solve_w2`)."
            if info["n"] == 3
            else "Its small program runs in double in the float build too (in float its "
            "active-set steps are too ill-conditioned): on a single-precision FPU (a "
            "Cortex-M4F) that part is software floating point."
        )
    )


def _estimator_line(info: dict) -> str:
    """What the README says of the exported estimator."""
    if info["estimator"] != "ekf":
        return f"velocities estimated by the filtered difference (cut-off {info['cutoff']:g} Hz)"
    return (
        "the state (angles and velocities) estimated by the **extended Kalman filter** "
        f"(`dw_ekf.h`) from the {', '.join(info['sensors'])}: its prediction on the swing "
        "dynamics under the torques it commanded, its reset at the contact switch the rigid "
        "impact map (with its Jacobian), its noise variances the sensors' datasheet figures "
        "(the table `dw_ekf_cfg`, discwalker's docs/estimation.md).  It starts on a known "
        "state: `dw_init`'s rates and the configuration given to `dw_start_state` (without it, "
        "the first sample's encoders and `imu_pitch`); it detects each touchdown itself (the "
        "swing foot's switch, that foot ahead in its estimate)"
    )


def _readme(info: dict, example: str) -> str:
    text = (C_DIR / "README.md.in").read_text()
    return Template(text).substitute(
        ROBOT=info["robot"],
        CONTROLLER=info["controller"],
        DIGEST=info["gait_digest"],
        RATE=f"{info['rate']:g}",
        CUTOFF=f"{info['cutoff']:g}",
        JOINTS=", ".join(info["joints"]),
        COUNTS=", ".join(
            f"{j} {c}" for j, c in zip(info["joints"], info["counts_per_rev"], strict=True)
        ),
        SATURATE="clipped to the robot's torque limits" if info["saturate"] else "not clipped",
        LAW=_law_line(info),
        ESTIMATOR=_estimator_line(info),
        READINGS=(
            "the IMU's pitch [rad]"
            if info["estimator"] != "ekf"
            else "the gyro's rate [rad/s] and the accelerometer's (forward, up) specific force "
            "[m/s^2] of the IMU body (`in.gyro`, `in.acc`; `in.imu_pitch`: a fused tilt output, "
            "read if the robot has one)"
        ),
        SOURCES=" ".join(sources_of(info["estimator"])),
        EXAMPLE=example.rstrip("\n"),
    )
