"""Terrain studies of an :class:`~discwalker.app.experiment.Experiment`: the
single-step limits of :mod:`discwalker.analysis.terrain` from the orbit."""

from __future__ import annotations


def terrain_limits(exp, *, steps: int = 30, resolution: float = 2.5e-4, h_max: float = 0.1):
    """The largest single step up and down ``exp``'s controller survives from
    its orbit (``from_orbit``; bisection to ``resolution`` [m]) as a JSON-ready dict."""
    from ..analysis.terrain import step_limit

    exp = exp.replace(from_orbit=True, from_rest=None)
    model = exp.model()
    gait = exp.gait(model)
    loop = exp.closed_loop(exp.plant(model), exp.controller(model, gait))
    x0 = exp.initial_state(model, gait)
    out = {
        "robot": model.name,
        "controller": exp["controller"],
        "ideal_ground": bool(exp["ideal_ground"]),
        "steps": steps,
        "resolution": resolution,
    }
    for direction in ("up", "down"):
        lim = step_limit(loop, x0, direction, steps=steps, h_max=h_max, resolution=resolution)
        out[direction] = lim.to_dict()
    return out
