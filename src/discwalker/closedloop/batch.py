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

Two things make a batch cheap (both on by default, :data:`SWITCHING`,
:data:`SHARED`): the walks step onto the law's switching surfaces instead
of crawling through the jumps of its commands (``_glue.switch``, the cut
steps of :mod:`discwalker.sim._hybrid`: the same walks to the tolerance),
and the walks from one state (rows one after another with the same
``X_minus``: a chain state's next heights, a threshold's bisection
heights) are one integration, each walk's touchdown located on it
(:func:`~discwalker.sim._batch.run_group`: bit for bit what one
integration each gives).

Not for sampled control (its time event) or a gait schedule: those raise.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import InputError
from ..sim import _hybrid as H
from ..sim._batch import run_batch, run_batch_grouped
from . import layout as L
from .terrain import Terrain

#: integration tolerances of the one-step walks (those of ``ClosedLoop.simulate``)
RTOL = 1e-9
ATOL = 1e-9
#: accepted solver steps of one walk at most
MAX_SOLVER_STEPS = 200_000
#: walks per compiled call (between two looks at the interrupt flag: about
#: 0.1-0.3 s of walks); each call's dispatch types the six compiled
#: functions it is given, about 1 ms with the GIL held: at 64 walks a call
#: an 11^2 x 20 mesh spent 1.4 s in it over 1362 calls (cProfile), the
#: 10^4-cell mesh some 6 s; at 512 an eighth of that
CHUNK = 512
#: the walks step onto the law's switching surfaces and across them
#: (``ClosedLoop.hybrid_system(switching=True)``): a walk that starts off
#: its gait's orbit crosses the shape's tangent margins, where the commanded
#: accelerations jump, and crawling through each jump took more than half
#: of a walk's solver steps (one_step does the same)
SWITCHING = True
#: the walks from one state onto its next heights are one integration
#: (:func:`~discwalker.sim._batch.run_group`): until its own touchdown each
#: walk takes the same steps (only the guard and the impact read the
#: foothold), so the 20 next heights of a chain's state cost about one walk
#: (the same results bit for bit)
SHARED = True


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


def one_steps(
    loop, X_minus, dh, *, workers: int = 1, switching=None, rtol=None, atol=None, shared=None
):
    """``(X_next (N, 2n), ok (N,), code (N,))``: one step of ``loop`` after
    the impact at each ``X_minus[i]`` onto a foothold ``dh[i]`` [m] (see the
    module docstring); ``X_next[i]`` is NaN where the walk failed, ``code``
    its failure code (``layout.CODES``).  ``switching``, ``rtol``,
    ``atol``, ``shared``: :data:`SWITCHING`, :data:`RTOL`, :data:`ATOL`,
    :data:`SHARED` unless given."""
    switching = SWITCHING if switching is None else bool(switching)
    shared = SHARED if shared is None else bool(shared)
    rtol = RTOL if rtol is None else float(rtol)
    atol = ATOL if atol is None else float(atol)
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
    sys_ = lp.hybrid_system(switching=switching)
    from ..sim.hybrid import no_sample, no_switch

    switch = no_switch if sys_.switch is None else sys_.switch

    # walks from one state, one after another (a state's next heights): one group
    new = np.ones(N, dtype=bool)
    new[1:] = np.any(X[1:] != X[:-1], axis=1)
    starts = np.r_[np.flatnonzero(new), N].astype(np.int64)

    def run(a, b):
        if shared:
            st = starts[(starts >= a) & (starts <= b)] - a
            run_batch_grouped(
                sys_.flow, sys_.guard, sys_.armed, sys_.reset, sys_.monitor, switch,
                X[a:b], d, slots, mods[a:b], 0, st, dot, row, 0.0, rtol, atol,
                MAX_SOLVER_STEPS, sys_.n_out, sys_.n_info, sys_.n_stats,
                out[a:b], status[a:b], code[a:b],
            )  # fmt: skip
            return
        run_batch(
            sys_.flow, sys_.guard, sys_.armed, sys_.reset, sys_.monitor, no_sample, switch,
            X[a:b], d, slots, mods[a:b], True, dot, row, 0.0, np.inf, rtol, atol, np.inf,
            MAX_SOLVER_STEPS, sys_.n_out, sys_.n_info, sys_.n_stats,
            out[a:b], status[a:b], code[a:b],
        )  # fmt: skip

    from ..interrupts import Interrupted
    from ..sim import hybrid

    # pieces of about CHUNK walks, whole groups each
    edges = [0]
    for s0 in starts[1:]:
        if s0 - edges[-1] >= CHUNK or s0 == N:
            edges.append(int(s0))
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
