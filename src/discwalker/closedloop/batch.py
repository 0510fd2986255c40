"""Many one-step walks in one compiled call (the MFPT chain's simulations).

:func:`one_steps` takes pre-impact states ``X_minus (N, 2n)`` and foothold
heights ``dh (N,)``: for each, the plant's impact at ``X_minus[i]`` (the
closed loop's own reset: impulse, relabeling, step bookkeeping), then one
step of the closed loop onto a foothold ``dh[i]`` above the new stance foot,
every check of the loop on (along the step and at the impact that ends it):
the pre-impact state of that impact, or a failure.  It is
:func:`discwalker.analysis.mfpt.one_step` (a fresh loop per walk, the impact
by :func:`~discwalker.impact.plastic.impact_map`) for a whole batch in the
generic core's :func:`~discwalker.sim._batch.run_batch`: the same data
vector (the terrain block of one foothold, the controller state of a walk's
start), the same integration and the same event location, without a Python
call per walk.  The batch is cut into chunks of :data:`CHUNK` walks run on
``workers`` threads (the compiled loop releases the GIL); Ctrl-C or SIGTERM
stops it after the chunks under way and raises
:class:`~discwalker.interrupts.Interrupted` (no partial batch is returned,
so no study counts an unfinished walk as a fall).

Not for sampled control (its time event) or a gait schedule: those raise.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import InputError
from ..sim import _hybrid as H
from ..sim._batch import run_batch
from . import layout as L
from .terrain import Terrain

#: integration tolerances of the one-step walks (those of ``ClosedLoop.simulate``)
RTOL = 1e-9
ATOL = 1e-9
#: accepted solver steps of one walk at most
MAX_SOLVER_STEPS = 200_000
#: walks per compiled call (between two looks at the interrupt flag)
CHUNK = 64
#: the walks step onto the law's switching surfaces and across them
#: (``ClosedLoop.hybrid_system(switching=True)``): a walk that starts off
#: its gait's orbit crosses the shape's tangent margins, where the commanded
#: accelerations jump, and crawling through each jump took more than half
#: of a walk's solver steps (one_step does the same)
SWITCHING = True


def _template(loop):
    """``(template data, slots to write per walk, disc slot, disc row)``."""
    if loop.sampling is not None or loop.schedule is not None:
        raise InputError("one_steps: continuous control on one gait only (no sampling, no plan)")
    lp = loop.with_terrain(Terrain.single(0.0, 0))
    d = lp.data(0.0)
    ost = int(d[L.HEADER["state"]])
    otr = int(d[L.HEADER["terrain"]])
    S = L.STATE
    slots = np.array(
        [
            otr + L.terrain_layout(1)["height"],
            ost + S["steps"],
            ost + S["t_start"],
            ost + S["sigma_offset"],
            ost + S["last_mean_disc"],
        ],
        dtype=np.int64,
    )
    fixed = d[slots[1:]].copy()
    r = loop.plant
    if r.has_disc:
        row = np.r_[r.disc_row(), np.zeros(r.n)]
        dot = ost + S["disc_start"]
    else:
        row, dot = np.zeros(2 * r.n), -1
    return lp, d, slots, fixed, int(dot), row


def one_steps(loop, X_minus, dh, *, workers: int = 1):
    """``(X_next (N, 2n), ok (N,), code (N,))``: one step of ``loop`` after
    the impact at each ``X_minus[i]`` onto a foothold ``dh[i]`` [m] (see the
    module docstring); ``X_next[i]`` is NaN where the walk failed, ``code``
    its failure code (``layout.CODES``)."""
    X = np.ascontiguousarray(np.atleast_2d(X_minus), dtype=np.float64)
    dh = np.ascontiguousarray(np.broadcast_to(np.asarray(dh, dtype=np.float64), (X.shape[0],)))
    lp, d, slots, fixed, dot, row = _template(loop)
    N, nx = X.shape
    mods = np.empty((N, slots.size))
    mods[:, 0] = dh
    mods[:, 1:] = fixed
    out = np.full((N, nx), np.nan)
    status = np.zeros(N, dtype=np.int64)
    code = np.zeros(N, dtype=np.int64)
    sys_ = lp.hybrid_system(switching=SWITCHING)
    from ..sim.hybrid import no_sample, no_switch

    switch = no_switch if sys_.switch is None else sys_.switch

    def run(a, b):
        run_batch(
            sys_.flow, sys_.guard, sys_.armed, sys_.reset, sys_.monitor, no_sample, switch,
            X[a:b], d, slots, mods[a:b], True, dot, row, 0.0, np.inf, RTOL, ATOL, np.inf,
            MAX_SOLVER_STEPS, sys_.n_out, sys_.n_info, sys_.n_stats,
            out[a:b], status[a:b], code[a:b],
        )  # fmt: skip

    from ..interrupts import Interrupted
    from ..sim import hybrid

    edges = [*range(0, N, CHUNK), N]
    pieces = list(zip(edges[:-1], edges[1:], strict=True))
    workers = max(1, min(int(workers), len(pieces)))
    with hybrid.catching() as interrupted:

        def piece(ab):
            if not interrupted:
                run(*ab)

        if workers == 1:
            for ab in pieces:
                piece(ab)
        else:
            with ThreadPoolExecutor(workers) as pool:
                list(pool.map(piece, pieces))
    if interrupted:
        raise Interrupted(interrupted.signum)
    ok = status == H.ST_MAX_EVENTS
    out[~ok] = np.nan
    return out, ok, code
