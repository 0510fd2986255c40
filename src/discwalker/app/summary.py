"""Headline numbers of gaits and walks, as printed and as written in ``--json``."""

from __future__ import annotations

DESIGN_KEYS = (
    "q_plus",
    "q_minus",
    "sigma_plus",
    "period",
    "step_length",
    "speed",
    "mean_disc_speed",
    "max_torque",
    "min_clearance",
    "required_friction",
    "min_normal_force",
    "max_abs_disc_speed",
    "S_range",
    "speed_ratio_at_impact",
    "trailing_liftoff_velocity",
    "step_angle_deg",
)


def gait_summary(gait) -> dict:
    """The headline numbers of a gait (keys of ``design --json``)."""
    return {k: gait.info[k] for k in DESIGN_KEYS}


def gait_summary_from_dict(d: dict) -> dict:
    """Headline numbers of a gait stored as a dict (its robot and references)."""
    return {
        "robot": d["robot"],
        "robot_params": d["robot_params"],
        "q_plus": d["q_plus"],
        "q_minus": d["q_minus"],
        "period": d["period"],
        "sigma_plus": d["sigma_plus"],
    }


def walk_summary(run) -> dict:
    """``simulate --json``: status, controller, metrics and per-step rows of a
    :class:`~discwalker.app.runs.WalkRun`."""
    from .runs import step_rows

    return {
        "status": run.trajectory.status.to_dict(),
        "controller": run.experiment["controller"],
        "engine": run.experiment["engine"],
        "engine_settings": {k: v for k, v in run.trajectory.meta.items() if k != "robot"},
        "metrics": run.metrics,
        "steps": step_rows(run.trajectory),
    }
