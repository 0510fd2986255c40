"""Named layouts of the closed loop: its data vector and what its functions write.

Each packed vector is a :class:`~discwalker.dynamics.codegen.Layout` built
from a list of names, stated once here; the Python side (the packer
:meth:`discwalker.closedloop.loop.ClosedLoop._pack`, the unpacker
:func:`discwalker.closedloop.simulate._to_trajectory`) indexes with it, and
the generated closed-loop module (``_glue.py``) gets the same offsets as
named constants (:func:`template_constants`, in the structure block of
``_glue.py``).

* :data:`HEADER`: ``data[:len(HEADER)]``; ``size`` holds the length of
  ``data`` (the generic core's convention: slot 0), ``kind`` the controller
  kind (``KIND_*``), ``same_model`` 1.0 if the controller's model equals the
  plant (the second dynamics evaluation is skipped), every other slot the
  offset of a block (-1 if empty): ``plant`` and ``model`` parameter vectors
  (:data:`~discwalker.dynamics.codegen.PARAM_LAYOUT`), ``relabel`` (Delta_q,
  n x n row-major), ``gait`` (:data:`~discwalker.gait._kernels.GAIT_HEADER`),
  ``ctrl`` (:func:`~discwalker.control._kernels.ctrl_layout`), ``state``
  (:data:`STATE`), ``limits`` (:func:`~discwalker.control._kernels.limits_layout`),
  ``checks`` (:data:`CHECKS`), ``scratch`` (:func:`scratch_layout`),
  ``disc_row`` (absolute disc angle = row . q; zeros without a disc),
  ``terrain`` (:func:`terrain_layout`; -1 on flat ground),
  ``sampled`` (:func:`sampled_layout`; -1 in continuous time),
  ``motors`` (:func:`motors_layout`; -1 without the motor model),
  ``envelope`` (:func:`~discwalker.control._kernels.envelope_layout`; -1
  without the constrained law of :mod:`discwalker.control.envelope`), ``sensors``
  (:data:`~discwalker.control._sensors.SUITE`) and ``estimator``
  (:func:`~discwalker.control._estimator.estimator_layout`): the sensor suite
  and the state estimator of a sampled controller (:mod:`.sensing`; -1
  without), ``schedule`` (:func:`schedule_layout`; -1 for a walk on one
  gait), ``profile`` (:func:`profile_layout`, ground as geometry; -1 without
  one).
* :data:`INFO`: what the reset writes at each impact;
  :func:`stats_layout`: the per-step statistics the monitor accumulates;
  :func:`out_layout`: what the monitor records at every point.
* :data:`FAILURES`: the failure codes of the monitor and the reset.

The blocks read by compiled code of lower layers (controller, state, limits,
gait) are named next to that code; they are re-exported here.
"""

from __future__ import annotations

from ..control._estimator import estimator_layout
from ..control._kernels import (
    CODE_DECOUPLING,
    CODE_ZERO_DYNAMICS,
    CTRL_HEAD,
    ENVELOPE_HEAD,
    LIMITS_HEAD,
    STATE,
    ctrl_layout,
    envelope_layout,
    envelope_rows,
    limits_layout,
)
from ..control._sensors import SENSORS, SUITE
from ..control.blocks import KIND_HZD, KIND_NAMES, KIND_PAPER, KIND_PASSIVE, KIND_TIME
from ..control.registry import kind_names
from ..dynamics.codegen import Layout
from ..gait._kernels import GAIT_HEADER

__all__ = [
    "CHECKS",
    "CODES",
    "CTRL_HEAD",
    "ENVELOPE_HEAD",
    "FAILURES",
    "GAIT_HEADER",
    "HEADER",
    "INFO",
    "KIND_HZD",
    "KIND_NAMES",
    "KIND_PAPER",
    "KIND_PASSIVE",
    "KIND_TIME",
    "LIMITS_HEAD",
    "STATE",
    "STOPS",
    "ctrl_layout",
    "envelope_layout",
    "envelope_rows",
    "limits_layout",
    "out_layout",
    "profile_layout",
    "schedule_layout",
    "scratch_layout",
    "memo_layout",
    "motors_layout",
    "sampled_layout",
    "stats_layout",
    "constant_values",
    "template_constants",
    "terrain_layout",
]

#: the header of the data vector (offsets of the blocks; see module docstring)
HEADER = Layout(
    "data header",
    [
        "size",
        "kind",
        "plant",
        "model",
        "same_model",
        "relabel",
        "gait",
        "ctrl",
        "state",
        "limits",
        "checks",
        "scratch",
        "disc_row",
        "terrain",
        "sampled",
        "motors",
        "envelope",
        "sensors",
        "estimator",
        "schedule",
        "profile",
        # the address of the closed loop's control law (a cfunc of this process:
        # ClosedLoop._pack writes it; exact in a float64, addresses < 2**53)
        "law",
        # with a sensor suite, the address of its estimator (_sense.py's estimate)
        "estimate",
    ],
)
assert HEADER["size"] == 0  # discwalker.sim: data[0] holds the length of data

#: validity thresholds (block at data[HEADER["checks"]]; see loop.Checks)
CHECKS = Layout(
    "checks block",
    [
        "friction",  # plant's Coulomb coefficient
        "min_ahead",  # [m] the guard is armed once the swing foot is this far ahead
        "hip_min",  # [m] fall when the hip is lower than this above the ground
        "max_step_time",  # [s] fall when a step lasts longer
        "check_friction",
        "check_limits",
        "scuff_band",  # [m] swing-foot clearance is not tracked this close to the stance foot
        "min_dq_N",  # [rad/s] fall when dq_N drops below (walking backwards)
        "check_normal",
        "liftoff_tol",  # [m/s] trailing foot must leave faster than -tol
    ],
)

#: what the reset writes at each impact
INFO = Layout(
    "event info row",
    [
        "ft",  # impact impulse, tangential [N s]
        "fn",  # impact impulse, normal [N s]
        "v_trail",  # normal velocity of the trailing foot after impact [m/s]
        "mu_impact",  # |ft| / fn
        "step_length",  # [m]
        "mean_disc",  # mean disc speed of the step [rad/s]
        "sigma_offset",  # momentum offset after the step [kg m^2/s]
        "duration",  # [s]
        "pivot",  # smallest relative pivot of the impact solve
        "terrain",  # [m] height of the foothold struck, above the previous one
        "terrain_slope",  # [rad] slope of the foothold struck, relative to the ground line
        "member",  # gait-family member the step walked (schedule_layout; -1 without one)
    ],
)

#: failure codes of the monitor and the reset: name -> (code, message)
FAILURES = {
    "decoupling": (
        CODE_DECOUPLING,
        "the decoupling matrix LgLf h is singular (no disc torque reaches q_N)",
    ),
    "zero_dynamics": (CODE_ZERO_DYNAMICS, "the HZD zero-dynamics inertia vanished"),
    "impulse_inward": (
        21,
        "the impact impulse pulls the foot into the ground (normal impulse <= 0)",
    ),
    "impact_slip": (22, "the impact impulse leaves the friction cone: the striking foot slips"),
    "no_liftoff": (23, "the trailing foot does not lift off after impact"),
    "impact_singular": (24, "the impact map is singular"),
    "stance_liftoff": (31, "the stance foot lifts off (normal force <= 0)"),
    "riser": (
        25,
        "the swing foot strikes a step's riser (a vertical edge of the terrain profile) "
        "instead of landing on top",
    ),
    "stance_slip": (32, "the stance foot slips (ground reaction outside the friction cone)"),
    "hip_low": (33, "fall: the hip dropped too low"),
    "backwards": (34, "fall: q_N stopped advancing (the robot falls backwards)"),
    "no_impact": (35, "fall: no impact within the maximum step time"),
    "torque_limit": (36, "an actuator torque exceeds its limit"),
    "disc_speed_limit": (37, "the disc speed exceeds its limit"),
    "scuff": (
        38,
        "the swing foot passes below the ground (terrain profile) outside the midstance band: "
        "it scuffs",
    ),
}
#: codes that end a walk as it was asked to end (``WalkStatus.ok``): name -> (code, message)
STOPS = {
    "at_rest": (
        41,
        "stopped at rest in double support (the stopping step's speed reached its rest "
        "speed: links at rest, both feet on the ground)",
    ),
    "landed": (
        42,
        "stopped: the stopping step's swing foot landed before its rest speed (an impact "
        "at the speed left: see the last step record)",
    ),
}
#: failure (or stop) code -> message
CODES = {code: message for code, message in (*FAILURES.values(), *STOPS.values())}
#: the failure codes of the impact (the reset): the walk's last step record is
#: the impact that failed, and ``WalkStatus.step`` is the index after it
IMPACT_FAILURES = frozenset(
    FAILURES[k][0]
    for k in ("impulse_inward", "impact_slip", "no_liftoff", "impact_singular", "riser")
)


def terrain_layout(n: int) -> Layout:
    """The terrain block (at ``data[HEADER["terrain"]]``): ``count`` footholds,
    ``height[k]`` [m] the height of the foothold that ends step ``k`` above the
    stance foot of step ``k``, along the normal of that foothold's patch; past
    the last one the ground is flat; ``slope[k]`` [rad] that patch's slope
    relative to the robot's ground line (:mod:`discwalker.closedloop.terrain`).
    Its length is the one thing the compiled code reads from a fixed place:
    ``TR_HEIGHT`` is the offset of ``height[0]`` whatever ``n``, and
    ``slope[0]`` follows the heights, at ``TR_HEIGHT + count``."""
    return Layout("terrain block", ["count", ("height", n), ("slope", n)])


def profile_layout(n: int) -> Layout:
    """The terrain profile's block (at ``data[HEADER["profile"]]``;
    :class:`discwalker.closedloop.terrain.Profile`): ``count`` segments, the
    stance foot's position on the profile ``stance_x``, ``stance_z`` [m]
    (updated by the reset at every landing), then per segment its start
    ``x0`` (the first at -1e300), height there ``z0`` and ``slope``; the
    compiled code finds ``z0`` and ``slope`` after ``x0`` from ``count``."""
    return Layout(
        "profile block", ["count", "stance_x", "stance_z", ("x0", n), ("z0", n), ("slope", n)]
    )


def schedule_layout(n_slots: int, n_points: int) -> Layout:
    """The schedule block of a walk that switches gaits at impacts (at
    ``data[HEADER["schedule"]]``; :mod:`discwalker.closedloop.schedule`):
    ``by_time`` (1: the set-points' keys are times [s], 0: step indices),
    ``n_slots`` (the family's members, slowest first, and last the stopping
    step's slot), ``n_points`` (set-points), ``max_jump`` (members a switch
    may move), ``dwell`` (steps on a member before the next switch),
    ``stop_dwell`` (steps on the slowest member before the stopping step),
    ``rest_speed`` [rad/s] (the stopping step is over below it), the state
    ``current`` (member of the step in progress) and ``since`` (steps walked
    on it), then per slot the absolute offsets ``gait_at`` and ``ctrl_at`` of
    its gait and gains blocks (-1: no stopping step), per set-point its
    ``key`` and ``target`` (a member, or -1: stop), sorted by key.  The
    compiled code reads the slots after the fixed head from ``gait_at`` on,
    their offsets following from ``n_slots`` and ``n_points``."""
    return Layout(
        "schedule block",
        [
            "by_time",
            "n_slots",
            "n_points",
            "max_jump",
            "dwell",
            "stop_dwell",
            "rest_speed",
            "current",
            "since",
            ("gait_at", n_slots),
            ("ctrl_at", n_slots),
            ("key", n_points),
            ("target", n_points),
        ],
    )


def stats_layout(nu: int) -> Layout:
    """Per-step statistics the monitor accumulates (``max_u``: ``nu`` entries).

    ``*_prev`` hold the integrands at the previous point (trapezoidal rule):
    ``u2_prev`` of ``int_u2``, ``pos_prev`` of ``int_pos_work``, ``abs_prev`` of
    ``int_abs_work``, ``u2_each_prev`` of ``int_u2_each`` (``int u_i^2 dt``
    per input: the copper losses); ``t_prev`` is that point's time.  With a state
    estimator: ``est_sq`` and ``est_max`` (``2 (nu + 1)``: per coordinate of
    ``x``) the sum of squares and the largest absolute value of the
    estimation error over the step's samples, ``est_n`` their number."""
    return Layout(
        "per-step statistics",
        [
            ("max_u", nu),
            "max_mu",
            "min_fn",
            "max_dq_d",
            "max_disc_speed",
            "int_u2",
            "int_pos_work",
            "t_prev",
            "u2_prev",
            "pos_prev",
            "min_clearance",
            "sat_time",
            "abs_prev",
            "int_abs_work",
            "limited_time",
            ("int_u2_each", nu),
            ("u2_each_prev", nu),
            ("est_sq", 2 * (nu + 1)),
            ("est_max", 2 * (nu + 1)),
            "est_n",
        ],
    )


def out_layout(nu: int, nr: int) -> Layout:
    """Outputs recorded at every point: ``u`` (``nu``), the ground reaction
    ``ft``, ``fn``, ``sat`` (1 when saturated), the swing foot's ``height``
    and ``ahead``, the controller's ``y`` (``2 nr + 2``), ``code``; the
    constrained law's ``limited`` (the bits of
    :data:`discwalker.control.envelope.LIMIT_BITS` of the limits that bound;
    0: the plain law), ``dv_shape`` and ``dv_rest`` (the largest change of
    the commanded shape accelerations, and of the rest, that they forced
    [rad/s^2]).  ``est``: the
    state estimator's error (estimate minus true state, ``2 (nu + 1)``) at the
    last sample (NaN without an estimator)."""
    return Layout(
        "recorded outputs",
        [
            ("u", nu),
            "ft",
            "fn",
            "sat",
            "height",
            "ahead",
            ("y", 2 * nr + 2),
            "code",
            "limited",
            "dv_shape",
            "dv_rest",
            ("est", 2 * (nu + 1)),
        ],
    )


def scratch_layout(nq: int, nr: int, npts: int) -> Layout:
    """Workspace of the compiled functions (block at ``data[HEADER["scratch"]]``)."""
    return Layout(
        "scratch block",
        [
            ("D", nq * nq),  # mass matrix
            ("H", nq),  # bias C dq + G
            ("G", nq),  # gravity vector
            ("HB", 3 * nr),  # h_r_ref and its two derivatives
            ("PTS", 4),  # swing foot and hip (2, 2): kernels' foot_and_hip
            # the named points' Jacobians (npts, 2, nq) at an impact; elsewhere
            # the centre of mass's with dJ/dt dq (2, nq + 1): com_kinematics
            ("J", 2 * max(npts * nq, nq + 1)),
            ("DDQ", nq),  # accelerations
            ("U", nq - 1),  # inputs
            ("Y", 2 * nr + 2),  # controller outputs
            ("K", (nq + 4) * (nq + 4)),  # impact system matrix
            ("R", nq + 4),  # its right-hand side
            ("DQP", nq),  # post-impact velocity (pre-impact labels)
            ("BASE_VEL", 2),  # velocity of the former stance foot (world x, z)
            ("IMPULSE", 2),  # impact impulse on the swing foot (world x, z)
            # the constrained law (_glue.py, within_envelope): the law's map
            # L = d ddq / d v, the inputs' U = D[:nu] L, the program's rows
            # (A, b, their limit's bit), its solution, cost, workspace
            ("LMAP", nq * (nq - 1)),
            ("UMAP", (nq - 1) * (nq - 1)),
            ("QA", envelope_rows(nq - 1) * (nq - 1)),
            ("QB", envelope_rows(nq - 1)),
            ("QBIT", envelope_rows(nq - 1)),
            ("QX", nq - 1),
            ("QP", nq - 1),
            ("QC", nq - 1),
            ("QACT", envelope_rows(nq - 1)),
            ("QLAM", envelope_rows(nq - 1)),
            ("QW", (nq - 1) * (nq - 1) + 4 * (nq - 1) + 2 * envelope_rows(nq - 1)),
            "LIMITED",  # the bits of the limits that bound (0: the plain law)
            ("DV", 2),  # largest |delta| of the shape's and of the rest's commands
            # the least slack of the law's own numbers in the envelope's limits
            # (each a fraction of its limit; < 0: the program runs): the sign
            # the switching function reads (_glue.py, switch)
            "MARGIN",
            ("MEMO", 2 * nq + 3),  # accel's memo: t, x, code, sat (MEMO_LAYOUT)
        ],
    )


def memo_layout(nq: int) -> Layout:
    """The memo of the closed loop's accelerations inside the scratch block
    (``_glue.py``, ``accel_memo``): the key ``(t, x)`` and the returned codes."""
    return Layout("accel memo", ["t", ("x", 2 * nq), "code", "sat"])


def motors_layout(nu: int) -> Layout:
    """The motor model's block (``data[HEADER["motors"]]``), per actuated
    coordinate: the torque-speed line's ``no_load`` speed [rad/s] and ``stall``
    torque [N m] (infinite: no line), and the reflected rotor inertia
    ``armature`` [kg m^2] added to the mass matrix's diagonal."""
    return Layout("motors block", [("no_load", nu), ("stall", nu), ("armature", nu)])


def sampled_layout(nq: int) -> Layout:
    """The sampled controller's block (``data[HEADER["sampled"]]``): the
    sensors (:data:`~discwalker.control._sensors.SENSORS`), then the sample
    clock ``t0`` (first sample) and ``count``, the delay ``delay_n`` [samples],
    ``pending`` (1: a touchdown since the last sample, the controller relabels
    at the next one), the law's ``code`` and ``sat`` at the last sample, the
    held torques ``u_hold``, the measurements ``qm``, the estimator's memory
    ``qm_prev`` and ``dq_hat``, the state the law sees ``xs``, ``u_relabel``
    (the held torques of the same physical actuators in the new labels:
    ``(Delta_q^-T)[:n-1, :n-1]``), and last the delay line ``queue``
    (``(delay_n + 1) (n - 1)`` entries, oldest first; not in this layout's
    length)."""
    nu = nq - 1
    return SENSORS.extended(
        "sampled block",
        [
            "t0",
            "count",
            "delay_n",
            "pending",
            "code",
            "sat",
            ("u_hold", nu),
            ("qm", nq),
            ("qm_prev", nq),
            ("dq_hat", nq),
            ("xs", 2 * nq),
            ("u_relabel", nu * nu),
            ("queue", 0),
        ],
    )


def estimator_constants(nq: int) -> str:
    """The named offsets of the sensor block (``SN_*``) and the estimator block
    (``EK_*``), as source lines for the structure block of ``_estimator.py``."""
    return SUITE.constants("SN_") + estimator_layout(nq).constants("EK_")


def constant_values(nq: int, nr: int, npts: int) -> dict:
    """:func:`template_constants` as a dict (name -> value)."""
    ns: dict = {}
    exec(template_constants(nq, nr, npts), ns)  # the same lines the generator writes
    ns.pop("__builtins__", None)
    return ns


def template_constants(nq: int, nr: int, npts: int) -> str:
    """The named offsets of every layout, as source lines ``NAME = value``
    for the structure block of ``_glue.py`` and ``_sample.py``
    (:func:`discwalker.dynamics.codegen.specialize`)."""
    nu = nq - 1
    parts = [
        HEADER.constants("H_"),
        STATE.constants("ST_"),
        envelope_layout(nu).constants("EN_"),
        f"NCON = {envelope_rows(nu)}\n",
        CHECKS.constants("C_"),
        INFO.constants("I_"),
        terrain_layout(0).constants("TR_"),
        schedule_layout(0, 0).constants("SC_"),
        profile_layout(0).constants("PF_"),
        stats_layout(nu).constants("S_"),
        out_layout(nu, nr).constants("O_"),
        scratch_layout(nq, nr, npts).constants("W_"),
        memo_layout(nq).constants("MEMO_"),
        sampled_layout(nq).constants("SM_"),
        motors_layout(nu).constants("MO_"),
        SUITE.constants("SN_"),
        estimator_layout(nq).constants("EK_"),
        "# controller kinds\n"
        + "".join(f"KIND_{name.upper()} = {kind}\n" for kind, name in kind_names().items()),
        "# failure codes\n"
        + "".join(f"FAIL_{k.upper()} = {code}\n" for k, (code, _) in FAILURES.items())
        + "# stop codes (a walk that ended as asked)\n"
        + "".join(f"STOP_{k.upper()} = {code}\n" for k, (code, _) in STOPS.items()),
    ]
    return "\n".join(parts)
