"""Terrain studies of an :class:`~discwalker.app.experiment.Experiment`: the
single-step and single-tilt limits of :mod:`discwalker.analysis.terrain` from
the orbit."""

from __future__ import annotations


def _loop(exp):
    from .scenario import build_scenario

    sc = build_scenario(exp, start="orbit")
    return sc.experiment, sc.model, sc.loop, sc.x0


def _limits(exp, limit, steps: int, resolution: float, extra: dict, **bounds) -> dict:
    """``limit`` (:func:`~discwalker.analysis.terrain.step_limit` or
    :func:`~discwalker.analysis.terrain.tilt_limit`) up and down from
    ``exp``'s orbit, with the run's settings, as a JSON-ready dict."""
    exp, model, loop, x0 = _loop(exp)
    out = {
        "robot": model.name,
        "controller": exp["controller"],
        "ideal_ground": bool(exp["ideal_ground"]),
        "friction_guard": bool(exp["friction_guard"]),
        "landing": exp["landing"],
        **extra,
        "steps": steps,
        "resolution": resolution,
    }
    for direction in ("up", "down"):
        lim = limit(loop, x0, direction, steps=steps, resolution=resolution, **bounds)
        out[direction] = lim.to_dict()
    return out


def terrain_limits(
    exp,
    *,
    steps: int = 30,
    resolution: float = 2.5e-4,
    h_max: float = 0.1,
    edge: float | None = None,
):
    """The largest single step up and down ``exp``'s controller survives from
    its orbit (``from_orbit``; bisection to ``resolution`` [m]) as a JSON-ready
    dict; ``edge``: a real step, its edge at that fraction of the step ahead
    of step 1's stance foot (:func:`~discwalker.analysis.terrain.step_limit`;
    ``None``: the foothold model)."""
    from ..analysis.terrain import step_limit

    extra = {} if edge is None else {"edge": edge}
    sim = None
    if exp["engine"] != "rigid":
        if edge is None:
            from ..errors import InputError

            raise InputError(
                "terrain-limits --engine mujoco: the ground as geometry only (give --edge F)"
            )
        extra["engine"] = exp["engine"]
        if exp["contact_damping"] is not None:
            extra["contact_damping"] = exp["contact_damping"]
        sim = lambda lp, x0, n: exp.simulate(lp, x0, steps=n, record=False)  # noqa: E731
    return _limits(exp, step_limit, steps, resolution, extra, h_max=h_max, edge=edge, simulate=sim)


def tilt_limits(exp, *, steps: int = 30, resolution: float = 2.5e-4, s_max: float = 0.4):
    """The largest single tilt up and down (one slope change [rad] of the
    foothold at the end of step 1, the ground staying tilted) ``exp``'s
    controller survives from its orbit, bisected to ``resolution`` [rad], as a
    JSON-ready dict (``tilt: true``; the limits' ``angle`` [rad], down > 0)."""
    from ..analysis.terrain import tilt_limit

    return _limits(exp, tilt_limit, steps, resolution, {"tilt": True}, s_max=s_max)
