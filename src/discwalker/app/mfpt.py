"""The MFPT study of an :class:`~discwalker.app.experiment.Experiment` on
rough ground (:mod:`discwalker.analysis.mfpt`): Monte Carlo walks, the mesh
box from them, the one-step transitions (on Dask with ``workers > 1``, in
chunks of cells, like :mod:`discwalker.app.sweeps`), the chain's estimate."""

from __future__ import annotations

import numpy as np

from ..errors import InputError

#: the mesh box: the Monte Carlo walks' range of (b, c), widened by this fraction
BOX_WIDEN = 0.25
#: fewest cells per axis: the orbit must sit inside the mesh, not on its edge
MIN_MESH = 3


def _setup(exp):
    from ..analysis.poincare import ControlledSection
    from ..control.controllers import PaperController
    from .experiment import Experiment  # noqa: F401 (type of exp)

    exp = exp.replace(from_orbit=True, from_rest=None)
    model = exp.model()
    gait = exp.gait(model)
    plant = exp.plant(model)
    ctrl = exp.controller(model, gait)
    loop = exp.closed_loop(plant, ctrl)
    chart = ctrl if isinstance(ctrl, PaperController) else PaperController(model, gait)
    return exp, model, gait, loop, ControlledSection(plant, chart), exp.initial_state(model, gait)


def _chunk_rows(exp_values, cells, mesh, samples):
    from ..analysis.mfpt import transition_rows
    from .experiment import Experiment

    _, _, _, loop, section, _ = _setup(Experiment.from_values(exp_values))
    return transition_rows(loop, section, mesh, cells, samples)


def mfpt_study(
    exp,
    std: float,
    *,
    mesh: int = 6,
    samples: int = 8,
    trials: int = 100,
    cap: int = 500,
    seed: int = 0,
    workers: int = 1,
    monte_carlo_max: float = 1000.0,
) -> dict:
    """MFPT of ``exp``'s controller on N(0, std^2) footholds [m]: the chain
    (``mesh`` cells per axis of ``(b, c, dh)``, ``samples`` next heights per
    cell) and Monte Carlo (``trials`` walks capped at ``cap`` steps; reported
    when its mean is below ``monte_carlo_max``).  JSON-ready dict."""
    from ..analysis.mfpt import Mesh, chain_mfpt, monte_carlo, transition_rows

    if not (np.isfinite(std) and std >= 0):
        raise InputError(f"--terrain-std {std!r}: must be a number >= 0 [m]")
    if mesh < MIN_MESH:
        raise InputError(
            f"--mesh {mesh}: too coarse to hold the orbit inside the mesh (at least {MIN_MESH} "
            "cells per axis)"
        )
    if samples < 1 or trials < 2 or cap < 1:
        raise InputError("mfpt: need samples >= 1, trials >= 2 and cap >= 1")
    exp, model, gait, loop, section, x0 = _setup(exp)
    mc, states = monte_carlo(loop, section, x0, std, trials, cap, seed)
    y0 = section.y_from_x(section.x_from_y(np.zeros(2 * model.n_shape + 2)))
    pts = np.vstack([states, y0[-2:][None, :]]) if len(states) else y0[-2:][None, :]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-6)
    lo, hi = lo - BOX_WIDEN * span, hi + BOX_WIDEN * span
    m = Mesh(mesh, np.linspace(lo[0], hi[0], mesh + 1), np.linspace(lo[1], hi[1], mesh + 1), std)
    cells = list(range(m.cells))
    if workers <= 1:
        rows = transition_rows(loop, section, m, cells, samples)
    else:
        from .sweeps import _client

        client, cluster = _client(workers, None)
        try:
            chunks = [cells[k :: workers * 4] for k in range(workers * 4)]
            futs = [
                client.submit(_chunk_rows, exp.to_dict(), ch, m, samples, pure=False)
                for ch in chunks
            ]
            rows = [r for f in futs for r in f.result()]
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    start = m.index(float(y0[-2]), float(y0[-1]), 0.0)
    ch = chain_mfpt(rows, m.cells, start)
    finite = lambda v: None if not np.isfinite(v) else float(v)  # noqa: E731
    out = {
        "robot": model.name,
        "controller": exp["controller"],
        "terrain_std": std,
        "mfpt_steps": finite(ch.mfpt_steps),
        "lambda2": ch.lambda2,
        "mesh_cells": m.cells,
        "mesh": {
            "per_axis": mesh,
            "samples_per_cell": samples,
            "b_range": [float(lo[0]), float(hi[0])],
            "c_range": [float(lo[1]), float(hi[1])],
            "failure_fraction": ch.failure_fraction,
        },
        "monte_carlo": None,
    }
    if mc.capped < mc.steps.size or mc.mean < monte_carlo_max:
        out["monte_carlo"] = mc.to_dict()
    if std == 0:
        # flat ground: no chance enters; a stable loop walks for ever, an unstable one leaves
        if mc.capped == mc.steps.size:
            out["mfpt_steps"] = None
            out["lambda2"] = 1.0
        else:
            out["mfpt_steps"] = float(mc.steps.min())
    return out
