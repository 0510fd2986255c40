"""Layout of the flat ``data`` vector shared by a walker's compiled functions.

The generated closed-loop module (``_glue.tmpl``) and the Python packer
(:func:`discwalker.closedloop.loop.pack`) both read these constants, so the
layout is written down once.  ``data[:HEADER]`` holds offsets of the blocks.
"""

from __future__ import annotations

from ..control.blocks import KIND_HZD, KIND_NAMES, KIND_PAPER, KIND_PASSIVE, KIND_TIME  # noqa: F401

# ---- header slots -------------------------------------------------------
H_LEN = 0  # total length (the cfuncs read it to build array views)
H_KIND = 1  # controller kind, see KIND_*
H_PLANT = 2  # plant parameter vector (PARAM_NAMES order)
H_MODEL = 3  # controller's model parameter vector
H_SAME = 4  # 1.0 if model == plant (skip the second dynamics evaluation)
H_RELABEL = 5  # Delta_q, n x n row-major
H_GAIT = 6  # packed gait block (discwalker.gait._kernels) or -1
H_CTRL = 7  # controller gains block (discwalker.control._kernels)
H_STATE = 8  # controller / step state block
H_LIMITS = 9  # [saturate_on, max_disc_speed, |u_i|max ...]
H_CHECKS = 10  # validity thresholds, see C_*
H_SCRATCH = 11  # workspace for the compiled functions
H_DISCROW = 12  # absolute disc angle = row . q (zeros without a disc)
HEADER = 16

# ---- controller / step state block (offset data[H_STATE]) --------------------
ST_SIGMA_OFFSET = 0
ST_T_START = 1
ST_DISC_START = 2
ST_STEPS = 3
ST_LAST_MEAN_DISC = 4
STATE_LEN = 5

# ---- validity checks block (offset data[H_CHECKS]) ------------------------------
C_FRICTION = 0  # plant's Coulomb coefficient
C_MIN_AHEAD = 1  # [m] the guard is armed once the swing foot is this far ahead
C_HIP_MIN = 2  # [m] fall when the hip is lower than this above the ground
C_MAX_STEP_TIME = 3  # [s] fall when a step lasts longer
C_CHECK_FRICTION = 4
C_CHECK_LIMITS = 5
C_SCUFF_BAND = 6  # [m] swing-foot clearance is not tracked this close to the stance foot
C_MIN_DQN = 7  # [rad/s] fall when dq_N drops below (walking backwards)
C_CHECK_NORMAL = 8
C_LIFTOFF_TOL = 9  # [m/s] trailing foot must leave faster than -tol
CHECKS_LEN = 10

# ---- failure codes (monitor and reset) and their messages --------------------------
CODES = {
    11: "the decoupling matrix LgLf h is singular (no disc torque reaches q_N)",
    12: "the HZD zero-dynamics inertia vanished",
    21: "the impact impulse pulls the foot into the ground (normal impulse <= 0)",
    22: "the impact impulse leaves the friction cone: the striking foot slips",
    23: "the trailing foot does not lift off after impact",
    24: "the impact map is singular",
    31: "the stance foot lifts off (normal force <= 0)",
    32: "the stance foot slips (ground reaction outside the friction cone)",
    33: "fall: the hip dropped too low",
    34: "fall: q_N stopped advancing (the robot falls backwards)",
    35: "fall: no impact within the maximum step time",
    36: "an actuator torque exceeds its limit",
    37: "the disc speed exceeds its limit",
}

# ---- reset info row ------------------------------------------------------------------
I_FT = 0
I_FN = 1
I_VTRAIL = 2
I_MU_IMPACT = 3
I_STEP_LENGTH = 4
I_MEAN_DISC = 5
I_SIGMA_OFFSET = 6
I_DURATION = 7
I_PIVOT = 8
N_INFO = 9


def stats_index(nu: int) -> dict[str, int]:
    """Per-step statistics row: ``max_u`` is the first of ``nu`` entries."""
    names = [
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
        "sat_prev",
        "int_abs_work",
    ]
    idx = {"max_u": 0}
    idx.update({k: nu + i for i, k in enumerate(names)})
    idx["len"] = nu + len(names)
    return idx


def out_index(nu: int, nr: int) -> dict[str, int]:
    """Recorded outputs per point: ``u`` (nu), ``ft``, ``fn``, ``sat``,
    ``height``, ``ahead``, ``y`` (2 nr + 2), ``code``."""
    idx = {"u": 0, "ft": nu, "fn": nu + 1, "sat": nu + 2, "height": nu + 3, "ahead": nu + 4}
    idx["y"] = nu + 5
    idx["code"] = nu + 5 + 2 * nr + 2
    idx["len"] = idx["code"] + 1
    return idx
