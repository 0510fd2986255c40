"""Mean first-passage time (MFPT) on rough ground: Byl and Tedrake (2009),
"Metastable walking machines", and a direct Monte Carlo check.

Ground: foothold heights i.i.d. N(0, std^2) per step (:mod:`discwalker.closedloop.terrain`).
A *failure* is whatever ends a ``simulate`` walk (every check of the closed loop).

**The chain's state.**  The pre-impact state, in a chart of the section,
plus the height ``dh`` of the foothold it is about to strike (the guard is
``height = dh``, so ``(chart, dh)`` fixes the pre-impact state).  Controlled
walkers (:class:`PaperChart`): the paper's chart ``y = (h_r, dh_r, b, c)``
(:class:`~discwalker.analysis.poincare.ControlledSection`, for every
controller) with the shape on its reference (``h_r = dh_r = 0``; with
``Kp = 300``, ``Kv = 40`` the walks' ``|h_r| < 2e-3`` at impact): the mesh
keeps ``(b, c, dh)``.  The disc angle ``q_d`` is no coordinate of ``y``: the
paper's and the time-indexed laws do not read it, but HZD regulates it to
``h_d(q_N)``, so its chart puts it there (``disc_on_reference``; at
``q_d = 0`` a one-step simulation's next ``b`` was off by about 0.01).  The
passive walker: its full pre-impact chart (:class:`PassiveChart`, ``(q_r,
dq)``), no approximation.  :class:`AxesChart` turns a chart affinely onto
the walks' principal axes or the return map's singular axes
(:mod:`discwalker.app.mfpt` chooses them and the box).

**The mesh** (:class:`Mesh`): ``n`` vertices per chart axis, evenly on a
box (or given per axis: a rectilinear mesh; the passive walker's, on the
return map's singular axes, :func:`singular_axes`), times ``samples``
height nodes (:func:`dh_nodes`), which are both the states' ``dh`` and
the quadrature of the next height (a state's ``dh`` is never rounded).
From each state one one-step simulation per next height
``dh'`` lands at a chart point ``y'``, split among the ``2^d`` vertices of
the box cell holding it with its multilinear (barycentric) weights times
the probability of ``dh'``, at node ``dh'`` (Byl and Tedrake's
interpolation, exact for a landing linear in the chart; the nearest-cell
rounding used before moved every landing by up to half a cell).  Failure
thresholds: where one next height fails and its neighbour lands, the
threshold between them is bisected (``split`` one-step simulations) and the
two bins are split there: the part of the landing bin beyond it fails, or
the part of the failing bin before it lands as the neighbour does.  Without
this a threshold inside a bin of width ``8 std / samples`` moved a whole
bin's probability, and the chain's MFPT swung by a third between
neighbouring ``samples``.  A landing outside the box is projected onto it
and counted: ``mfpt_box_exit_fails`` is the chain with those landings as
failures (a lower bound: its transient matrix is smaller entry by entry),
``box_exit`` their probability per step in the quasi-stationary law (the
left Perron vector), to set against the failure probability ``1 - lambda_2``.

``lambda_2`` is the largest eigenvalue of the transient block (the
absorbing state holds eigenvalue 1), ``MFPT = 1 / (1 - lambda_2)``; no
reachable failure, or ``1 - lambda_2 <`` :data:`UNRESOLVED`: unbounded.
``from_start``: the expected number of steps to absorption from the
orbit's pre-impact point on flat ground (``(I - Q) t = 1``, interpolated
like a landing), what the walks measure.

**Monte Carlo**: :mod:`discwalker.analysis.mfpt_walks`.

**Cost.**  The one-step walks run in compiled batches
(:mod:`discwalker.closedloop.batch`); the Python around them works on
arrays (:data:`VECTORIZED`): every state's pre-impact state at once
(:meth:`PaperChart.states`), every landing located at once
(:func:`multilinear_many`), the rows cut from one table, the chain's
matrix from arrays; bit for bit the state-by-state loops it replaced.

Length: about 1000 lines, one algorithm (charts, mesh, one-step simulations,
the chain's rows, its eigen-solve, the return map's Jacobian and singular axes), each part
short, the chain's rows and matrix entries twice (on arrays, and the loops they replaced,
kept as the reference of the bit-for-bit tests and the benchmark); the Monte Carlo side is
its own module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.stats import norm

from ..closedloop.batch import SWITCHING
from ..closedloop.terrain import Terrain
from ..impact.plastic import impact_map
from .mfpt_walks import MonteCarloResult, monte_carlo  # noqa: F401 (re-exported)
from .poincare import ControlledSection


def dh_nodes(std: float, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Heights and their probabilities: ``samples`` equal-width bins of
    ``[-4 std, 4 std]`` (the outer ones take the tails), each its
    conditional median with its probability (a resolution in height of
    ``8 std / samples``, the same everywhere, so a failure threshold is
    resolved in the tails too; an odd ``samples`` has the node 0)."""
    if std == 0:
        return np.zeros(1), np.ones(1)
    z = np.linspace(-4.0, 4.0, samples + 1)
    z[0], z[-1] = -np.inf, np.inf
    P = norm.cdf(z)
    w = np.diff(P)
    h = norm.ppf(0.5 * (P[:-1] + P[1:]))
    w = w / w.sum()
    return std * 0.5 * (h - h[::-1]), 0.5 * (w + w[::-1])  # symmetric: an odd middle is 0


def multilinear(nodes, point) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(flat vertex indices, weights, outside)`` of ``point`` on the grid
    ``nodes`` (one increasing array per axis, row-major flat index): the
    ``2^d`` vertices of the cell holding it and their tensor-product linear
    weights (non-negative, sum 1, reproduce every multilinear function
    exactly).  ``outside``: the point lay outside the box and was projected
    onto it first."""
    idx, wts = [np.zeros(1, dtype=np.int64)], [np.ones(1)]
    outside = False
    for e, v in zip(nodes, point, strict=True):
        n = e.size
        if not e[0] <= v <= e[-1]:
            outside = True
            v = min(max(v, e[0]), e[-1])
        k = int(np.clip(np.searchsorted(e, v, side="right") - 1, 0, n - 2))
        t = (v - e[k]) / (e[k + 1] - e[k])
        i, w = idx[-1], wts[-1]
        idx.append((i[:, None] * n + np.array([k, k + 1])[None, :]).ravel())
        wts.append((w[:, None] * np.array([1.0 - t, t])[None, :]).ravel())
    i, w = idx[-1], wts[-1]
    keep = w > 0
    return i[keep], w[keep], outside


def multilinear_many(nodes, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`multilinear` of each row of ``points (N, d)`` at once: ``(flat
    vertex indices (N, 2^d), weights (N, 2^d), outside (N,))``, the ``2^d``
    columns in :func:`multilinear`'s order with the zero weights kept (its
    ``keep = w > 0`` is the caller's mask).  The same operations elementwise,
    so the same numbers bit for bit."""
    P = np.atleast_2d(np.asarray(points, dtype=float))
    N = P.shape[0]
    idx, wts = np.zeros((N, 1), dtype=np.int64), np.ones((N, 1))
    outside = np.zeros(N, dtype=bool)
    for a, e in enumerate(nodes):
        e = np.asarray(e, dtype=float)
        n = e.size
        v = P[:, a]
        out = ~((e[0] <= v) & (v <= e[-1]))
        outside |= out
        v = np.where(out, np.minimum(np.maximum(v, e[0]), e[-1]), v)
        k = np.clip(np.searchsorted(e, v, side="right") - 1, 0, n - 2)
        t = (v - e[k]) / (e[k + 1] - e[k])
        idx = (idx[:, :, None] * n + np.stack([k, k + 1], axis=1)[:, None, :]).reshape(N, -1)
        wts = (wts[:, :, None] * np.stack([1.0 - t, t], axis=1)[:, None, :]).reshape(N, -1)
    return idx, wts, outside


@dataclass(frozen=True)
class Mesh:
    """The chain's states: ``n`` vertices per chart axis (or one count per
    axis, a tuple), evenly on ``box`` (``(lo, hi)`` per axis), times the
    ``samples`` height nodes of N(0, ``std``^2) [m] (see the module docstring).
    ``axis_nodes``: the vertices' coordinates along each axis instead (a
    rectilinear mesh, one increasing tuple per axis; ``n`` and ``box`` must
    be their counts and ends: :meth:`rectilinear` builds one)."""

    n: int | tuple
    box: tuple
    std: float
    samples: int
    axis_nodes: tuple | None = None

    def __post_init__(self):
        per = self.per_axis
        if self.axis_nodes is None:
            return
        if len(self.axis_nodes) != self.dims:
            raise ValueError(f"mesh: {len(self.axis_nodes)} node arrays for {self.dims} axes")
        for k, (e, m, (a, b)) in enumerate(zip(self.axis_nodes, per, self.box, strict=True)):
            e = np.asarray(e, dtype=float)
            if e.size != m or e.size < 2 or not np.all(np.diff(e) > 0):
                raise ValueError(
                    f"mesh axis {k}: {e.size} nodes (want {m} >= 2, strictly increasing)"
                )
            if (e[0], e[-1]) != (float(a), float(b)):
                raise ValueError(f"mesh axis {k}: nodes span {e[0]}..{e[-1]}, box {a}..{b}")

    @classmethod
    def rectilinear(cls, axis_nodes, std: float, samples: int) -> Mesh:
        """A mesh with the vertex coordinates ``axis_nodes`` (one increasing
        array per chart axis)."""
        nodes = tuple(tuple(float(v) for v in np.asarray(e, dtype=float)) for e in axis_nodes)
        return cls(
            tuple(len(e) for e in nodes),
            tuple((e[0], e[-1]) for e in nodes),
            std,
            samples,
            nodes,
        )

    @property
    def dims(self) -> int:
        return len(self.box)

    @property
    def per_axis(self) -> tuple:
        """The number of vertices along each chart axis."""
        if np.isscalar(self.n):
            return (int(self.n),) * self.dims
        if len(self.n) != self.dims:
            raise ValueError(f"mesh: {len(self.n)} vertex counts for {self.dims} chart axes")
        return tuple(int(k) for k in self.n)

    @property
    def n_dh(self) -> int:
        return self.samples if self.std > 0 else 1

    @property
    def vertices(self) -> int:
        return int(np.prod(self.per_axis))

    @property
    def cells(self) -> int:
        """Number of states (vertices times height nodes)."""
        return self.vertices * self.n_dh

    def nodes(self) -> tuple:
        """The vertices' coordinates along each chart axis."""
        if self.axis_nodes is not None:
            return tuple(np.asarray(e, dtype=float) for e in self.axis_nodes)
        per = self.per_axis
        return tuple(np.linspace(a, b, k) for (a, b), k in zip(self.box, per, strict=True))

    def dh_nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """Height nodes [m] and their probabilities (:func:`dh_nodes`)."""
        return dh_nodes(self.std, self.samples)

    def state(self, i: int) -> tuple:
        """``(coordinates..., dh)`` of state ``i``."""
        v, j = divmod(i, self.n_dh)
        xs = []
        for e in reversed(self.nodes()):
            v, k = divmod(v, e.size)
            xs.append(float(e[k]))
        return (*reversed(xs), float(self.dh_nodes()[0][j]))

    def states(self, cells) -> np.ndarray:
        """:meth:`state` of each of ``cells``, one row ``(coordinates..., dh)``
        each (the same numbers)."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1)
        v, j = np.divmod(cells, self.n_dh)
        nodes = self.nodes()
        ks = np.unravel_index(v, tuple(e.size for e in nodes))
        cols = [e[k] for e, k in zip(nodes, ks, strict=True)]
        return np.column_stack([*cols, self.dh_nodes()[0][j]]).reshape(cells.size, -1)

    def locate(self, coords, j: int) -> tuple[np.ndarray, np.ndarray, bool]:
        """States and weights of chart point ``coords`` at height node ``j``
        (:func:`multilinear`; ``outside``: projected onto the box)."""
        v, w, out = multilinear(self.nodes(), coords)
        return v * self.n_dh + j, w, out

    def locate_many(self, coords, j) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`locate` of each row of ``coords (N, d)`` at height node
        ``j[i]``: ``(states (N, 2^d), weights (N, 2^d), outside (N,))``, the
        zero weights kept (:func:`multilinear_many`)."""
        v, w, out = multilinear_many(self.nodes(), coords)
        return v * self.n_dh + np.asarray(j, dtype=np.int64).reshape(-1, 1), w, out

    def start(self, coords, dh: float = 0.0) -> list:
        """``[(state, weight), ...]`` of ``(coords, dh)``, linear in ``dh`` too
        between the two nearest nodes (the orbit's flat-ground point)."""
        h = self.dh_nodes()[0]
        i, w, _ = multilinear((h,), (dh,)) if h.size > 1 else (np.zeros(1, int), np.ones(1), 0)
        out = []
        for j, wj in zip(i, w, strict=True):
            s, ws, _ = self.locate(coords, int(j))
            out += [(int(a), float(b * wj)) for a, b in zip(s, ws, strict=True)]
        return out


def landing_qN(section: ControlledSection, dh: float) -> float:
    """``q_N`` where the reference shape puts the swing foot at height ``dh`` [m]
    (the last crossing before ``q_N^-`` going up, the first after it going down)."""
    r, g = section.plant, section.gait

    def foot(qN):
        q = np.zeros(r.n)
        q[-1] = qN
        q[r.shape_slice] = g.shape_ref(qN)[0][0]
        return r.swing_foot_height(q) - dh

    w = g.width
    grid = np.linspace(g.q_minus - 0.2 * w, g.q_minus + 0.5 * w, 141)
    vals = np.array([foot(x) for x in grid])
    k = np.nonzero((vals[:-1] > 0) & (vals[1:] <= 0))[0]
    if k.size == 0:
        raise ValueError(f"no landing at height {dh:.4g} m along the reference shape")
    k = k[-1] if dh >= 0 else k[0]
    return float(brentq(foot, grid[k], grid[k + 1], xtol=1e-14))


def pre_impact_state(
    section: ControlledSection,
    b: float,
    c: float,
    dh: float,
    qN: float | None = None,
    q_d: float = 0.0,
) -> np.ndarray:
    """The pre-impact state with the shape on its reference, momentum error
    ``b``, speed error ``c``, the swing foot at height ``dh`` above the stance
    foot's ground line (where the reference shape puts it: ``qN``,
    :func:`landing_qN` unless given) and the disc at angle ``q_d``."""
    nr = section.plant.n_shape
    if qN is None:
        qN = landing_qN(section, dh)
    y = np.zeros(2 * nr + 2)
    y[2 * nr] = b
    y[2 * nr + 1] = c
    q, dq = section.ctrl.state_from_y(y, qN, q_d=q_d)
    return np.r_[q, dq]


class PaperChart:
    """The mesh chart ``(b, c)`` of a controlled walker (see module docstring)."""

    def __init__(self, section: ControlledSection, disc_on_reference: bool = False):
        self.section = section
        #: put the disc angle on the gait's ``h_d(q_N)`` (a law that regulates it: HZD)
        self.disc_on_reference = disc_on_reference
        # dh -> (q_N, q_d), or the ValueError of a height the reference shape
        # never reaches: the landing point depends on dh only (a 10^4-cell
        # mesh asked again for each of its 529 states at such a height: 50 s)
        self._landing = {}

    def names(self) -> list[str]:
        """Names of the chart coordinates."""
        return ["b", "c"]

    def coords(self, x_minus) -> np.ndarray:
        """``(b, c)`` of a pre-impact state."""
        return self.section.y_from_x(x_minus)[-2:]

    def coords_batch(self, X) -> np.ndarray:
        """``(b, c)`` of the pre-impact states ``X (N, 2n)`` (the references
        evaluated once for all: :meth:`coords` row by row)."""
        ctrl = self.section.ctrl
        m, g = ctrl.model, ctrl.gait
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = m.n
        qN, dqN = X[:, n - 1], X[:, 2 * n - 1]
        V, _ = g.V(qN)
        S, dS, _ = g.S(qN)
        D = np.empty((n, n))
        sigma = np.empty(len(X))
        for i in range(len(X)):
            m.kernels.mass_matrix(np.ascontiguousarray(X[i, :n]), m.p, D)
            sigma[i] = D[-1] @ X[i, n:]
        b = sigma - S
        c = dqN - V - ctrl.gamma / ctrl.beta0 * dS * b
        return np.column_stack([b, c])

    def landing(self, dh: float) -> tuple[float, float]:
        """``(q_N, q_d)`` of a pre-impact state striking a foothold ``dh`` [m]
        (:func:`landing_qN`; ``ValueError``: the reference shape never reaches
        it), remembered."""
        if dh not in self._landing:
            try:
                qN = landing_qN(self.section, dh)
            except ValueError as exc:  # no landing at this height: remembered too
                self._landing[dh] = exc
                raise
            g = self.section.gait
            q_d = float(np.ravel(g.disc_reference(qN))[0]) if self.disc_on_reference else 0.0
            self._landing[dh] = qN, q_d
        if isinstance(self._landing[dh], ValueError):
            raise ValueError(str(self._landing[dh]))
        return self._landing[dh]

    def state(self, coords, dh: float) -> np.ndarray:
        """The pre-impact state of ``coords`` striking a foothold ``dh`` [m]."""
        qN, q_d = self.landing(dh)
        return pre_impact_state(self.section, float(coords[0]), float(coords[1]), dh, qN, q_d)

    def states(self, C, dh) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`state` of each row of ``C (N, 2)`` striking ``dh[i]``: ``(X (N,
        2n), valid (N,))`` (NaN rows, not valid: no landing at that height),
        the same numbers bit for bit (:meth:`PaperController.states_from_y
        <discwalker.control.controllers.PaperController.states_from_y>`, one
        call per height)."""
        C = np.atleast_2d(np.asarray(C, dtype=float))
        dh = np.asarray(dh, dtype=float).reshape(-1)
        sec = self.section
        nr, n = sec.plant.n_shape, sec.ctrl.model.n  # those of pre_impact_state
        X = np.full((C.shape[0], 2 * n), np.nan)
        valid = np.zeros(C.shape[0], dtype=bool)
        for h in np.unique(dh):
            try:
                qN, q_d = self.landing(float(h))
            except ValueError:
                continue
            rows = np.flatnonzero(dh == h)
            Y = np.zeros((rows.size, 2 * nr + 2))
            Y[:, 2 * nr] = C[rows, 0]
            Y[:, 2 * nr + 1] = C[rows, 1]
            Q, DQ = sec.ctrl.states_from_y(Y, qN, q_d=q_d)
            X[rows] = np.hstack([Q, DQ])
            valid[rows] = True
        return X, valid


class AxesChart:
    """An affine chart ``u = M^-1 (y - centre)`` on top of a chart ``base``
    (``y = centre + M u``): the mesh's axes along the principal axes of the
    states the walks visit (:mod:`discwalker.app.mfpt`), so the box holds
    them without empty corners (multilinear in ``u`` still reproduces every
    function linear in ``y``)."""

    def __init__(self, base, centre, M):
        self.base = base
        self.centre = np.asarray(centre, dtype=float)
        self.M = np.asarray(M, dtype=float)
        self._inv = np.linalg.inv(self.M)

    def names(self) -> list[str]:
        """``u1, u2, ...`` (the base chart's names are in ``base.names()``)."""
        return [f"u{k + 1}" for k in range(self.M.shape[1])]

    def coords(self, x_minus) -> np.ndarray:
        """``u`` of a pre-impact state."""
        return self._inv @ (self.base.coords(x_minus) - self.centre)

    def coords_batch(self, X) -> np.ndarray:
        """``u`` of the pre-impact states ``X (N, 2n)``."""
        return (chart_coords(self.base, X) - self.centre) @ self._inv.T

    def state(self, coords, dh: float) -> np.ndarray:
        """The pre-impact state of ``u = coords`` striking a foothold ``dh`` [m]."""
        return self.base.state(self.centre + self.M @ np.asarray(coords, dtype=float), dh)

    def states(self, U, dh) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`state` of each row of ``U (N, d)`` striking ``dh[i]``:
        ``(X (N, 2n), valid (N,))`` (:func:`chart_states` on the base chart;
        ``y = centre + M u`` row by row, the same operation as :meth:`state`)."""
        U = np.atleast_2d(np.asarray(U, dtype=float))
        Y = np.array([self.centre + self.M @ u for u in U]).reshape(U.shape[0], -1)
        return chart_states(self.base, Y, dh)


class PassiveChart:
    """The mesh chart of a passive walker: the full pre-impact chart
    ``z = (q_r, dq)`` (:class:`~discwalker.impact.sections.PreImpactSection`),
    ``q_N`` where the swing foot is at the foothold's height."""

    def __init__(self, robot):
        from ..impact.sections import PreImpactSection

        self.robot = robot
        self.section = PreImpactSection(robot)

    def names(self) -> list[str]:
        """Names of the chart coordinates."""
        c = self.robot.coordinates
        sl = self.robot.shape_slice
        return list(c[sl]) + ["d" + k for k in c]

    def coords(self, x_minus) -> np.ndarray:
        """``z`` of a pre-impact state."""
        return self.section.z_from_x(x_minus)

    def state(self, coords, dh: float) -> np.ndarray:
        """The pre-impact state of ``z = coords`` with the swing foot at ``dh`` [m]."""
        r = self.robot
        x = self.section.x_from_z(np.asarray(coords, dtype=float))  # q_N on flat ground
        q = x[: r.n].copy()

        def foot(qN):
            q[-1] = qN
            return r.swing_foot_height(q) - dh

        q0 = float(x[r.n - 1])
        try:
            qN = brentq(foot, q0 - 0.3, q0 + 0.3, xtol=1e-14)
        except ValueError as e:
            raise ValueError(f"no landing at height {dh:.4g} m for z = {coords}") from e
        q[-1] = qN
        return np.r_[q, x[r.n :]]


def one_step(loop, chart, x_minus, dh_next: float):
    """Impact at ``x_minus``, then one step onto a foothold ``dh_next`` [m]:
    the next pre-impact chart coordinates or ``None`` on a failure.

    The checks are the walk's (the compiled closed loop's): along the step and
    at the impact that ends it.  The impact at ``x_minus`` itself is not
    checked here: it ended the transition into this state, whose one-step
    simulation checked it (a walk that fails at an impact records that impact
    as its last step, so its last ``x_minus`` is no state the walk went on
    from: :mod:`discwalker.analysis.mfpt_walks`)."""
    r = loop.plant
    try:
        imp = impact_map(r, x_minus[: r.n], x_minus[r.n :], loop.armature())
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None
    tr = loop.with_terrain(Terrain.single(dh_next, 0)).simulate(
        np.r_[imp.q, imp.dq], steps=1, record=False, switching=SWITCHING
    )
    if not tr.status.ok or not tr.steps:
        return None
    return chart.coords(tr.steps[0].x_minus)


def return_map_jacobian(loop, chart, coords, eps: float = 1e-6):
    """Jacobian of the flat-ground return map ``coords -> coords'`` of the
    pre-impact chart ``chart`` at ``coords`` (central differences through
    :func:`one_step`, ``dh = dh' = 0``), with its eigenvalues and singular
    values.  Far apart they mean a strongly non-normal map: a landing's
    interpolation error along the first right singular vector is stretched
    by the largest singular value in one step, although the eigenvalues say
    the map contracts."""
    c = np.asarray(coords, dtype=float)
    d = c.size

    def f(y):
        z = one_step(loop, chart, chart.state(y, 0.0), 0.0)
        if z is None:
            raise ValueError(f"return map: the step from {y} fails")
        return z

    J = np.column_stack([(f(c + eps * e) - f(c - eps * e)) / (2 * eps) for e in np.eye(d)])
    return J, np.linalg.eigvals(J), np.linalg.svd(J, compute_uv=False)


def singular_axes(loop, chart, y0, eps: float = 1e-6):
    """``(centre, M, singular values)`` of an :class:`AxesChart` on ``chart``
    centred on the orbit's pre-impact point ``y0``, whose axes (``M``'s
    orthonormal columns) are the right singular vectors of the flat-ground
    return map's Jacobian there (:func:`return_map_jacobian`), the most
    stretched first (each signed so its largest component is positive).

    Why: a strongly non-normal map (the passive compass gait's singular
    values are about 32, 0.6 and 0.002 while its eigenvalues have modulus
    0.6 or less) stretches a landing's interpolation error along its first
    right singular vector some 30-fold in one step and erases it along the
    last; on these axes a mesh can be fine along the first and coarse along
    the last (``u_k`` maps to ``sigma_k`` times a unit step: the error each
    axis sends into the next landing), where the walks' principal axes mix
    them."""
    y0 = np.asarray(y0, dtype=float)
    J, _, _ = return_map_jacobian(loop, chart, y0, eps)
    _, s, Vt = np.linalg.svd(J)
    V = Vt.T
    V = V * np.sign(V[np.argmax(np.abs(V), axis=0), range(V.shape[1])])
    return y0.copy(), V, s


#: :func:`chain_rows` on arrays (every state's pre-impact state at once,
#: every landing located at once, the rows cut from one table) and
#: :func:`chain_mfpt`'s matrix from arrays; ``False``: state by state and
#: landing by landing in Python, as before (the same rows and MFPT bit for
#: bit; kept as the reference of ``tests/test_mfpt_arrays.py`` and
#: ``benchmarks/bench_mfpt.py``).  Profiled (cProfile, a 5^2 x 20 mesh):
#: the loops took about a third of a run, the compiled walks the rest.
VECTORIZED = True


def chain_rows(mesh: Mesh, cells, state, step=None, split: int = 6, steps=None, states=None):
    """Transitions of the states ``cells``: a list of ``(state, [next state
    or -1 (failure), ...], [probability, ...], [outside, ...])``, one entry
    per vertex of each landing's cell (``outside``: the landing was projected
    onto the box).  ``state(coords, dh)``: the system's state at a mesh
    point (``ValueError``: none, a failure), or ``states(C, dh)``, the same
    for all the states at once (``(X, valid)``, :func:`chart_states`);
    ``step(x, dh_next)``: the chart coordinates after one step onto
    ``dh_next``, or ``None`` on a failure; or ``steps(X, dh)``, the same for
    a batch (rows of ``X``, one height each; a list of coordinates or
    ``None``; or ``steps.arrays(X, dh)``: ``(coordinates (N, d), landed
    (N,))``), which is what is called: all the landings of all the states in
    one batch, then each bisection round of every failure threshold in one
    batch (the same simulations as state by state).  ``split``: bisections
    of a failure threshold between two neighbouring next heights (0: none;
    see the module docstring)."""
    if steps is None:
        steps = lambda X, D: [step(x, float(d)) for x, d in zip(X, D, strict=True)]  # noqa: E731
    if not VECTORIZED:
        return _chain_rows_one_by_one(mesh, cells, state, split, steps)
    cells = list(cells)
    nxt, wts = mesh.dh_nodes()
    nn, d = nxt.size, mesh.dims
    P = mesh.states(cells)
    if states is None:
        states = lambda C, D: states_by_rows(state, C, D)  # noqa: E731
    X, valid = states(P[:, :-1], P[:, -1]) if cells else (np.zeros((0, 0)), np.zeros(0, bool))
    vi = np.flatnonzero(valid)
    nv = vi.size
    XV = X[vi]
    if nv:
        CL, OK = _landings(steps, np.repeat(XV, nn, axis=0), np.tile(nxt, nv), d)
    else:
        CL, OK = np.zeros((0, d)), np.zeros(0, dtype=bool)
    OK2 = OK.reshape(nv, nn)
    # failure thresholds between neighbouring next heights (row, k), row by row
    if split and nv:
        r, k = np.nonzero(OK2[:, :-1] != OK2[:, 1:])
    else:
        r = k = np.zeros(0, dtype=np.int64)
    first = OK2[r, k]
    okn, bad = np.where(first, k, k + 1), np.where(first, k + 1, k)
    lo, hi = nxt[okn], nxt[bad]  # lands, fails
    if r.size and getattr(steps, "shared", False):
        lo, hi = _bisect_as_tree(lambda Xb, Db: _fails(steps, Xb, Db), XV[r], lo, hi, split)
    for _ in range(split if r.size and not getattr(steps, "shared", False) else 0):
        mid = 0.5 * (lo + hi)
        f = _fails(steps, XV[r], mid)
        hi = np.where(f, mid, hi)
        lo = np.where(f, lo, mid)
    # the parts of each state's next-height law: (row, order in the row, landing or -1, node, p)
    z = np.linspace(-4.0, 4.0, nn + 1)
    land = np.arange(nv * nn)
    part = [
        np.repeat(np.arange(nv), nn),
        np.tile(np.arange(nn), nv),
        np.where(OK, land, -1),
        np.tile(np.arange(nn), nv),
        np.tile(np.asarray(wts, dtype=float), nv),
    ]
    if r.size:
        tau, edge = 0.5 * (lo + hi), mesh.std * z[k + 1]
        q = np.abs(norm.cdf(edge / mesh.std) - norm.cdf(tau / mesh.std))
        far = (tau - edge) * (nxt[okn] - edge) > 0  # in the landing bin: its far part fails
        rank = np.arange(r.size) - np.searchsorted(r, r, side="left")
        src = r * nn + okn
        # far: (landing, ok, -q), (failure, bad, q); else (failure, bad, -q), (landing, ok, q)
        for half, land_first in ((0, True), (1, False)):
            is_land = far == land_first
            part[0] = np.r_[part[0], r]
            part[1] = np.r_[part[1], nn + 2 * rank + half]
            part[2] = np.r_[part[2], np.where(is_land, src, -1)]
            part[3] = np.r_[part[3], np.where(is_land, okn, bad)]
            part[4] = np.r_[part[4], -q if half == 0 else q]
    order = np.lexsort((part[1], part[0]))
    prow, _, psrc, pnode, pw = (a[order] for a in part)
    # each landing's cell, once (an extra part lands where its node's landing does)
    at = np.full(nv * nn, -1, dtype=np.int64)
    at[OK] = np.arange(int(OK.sum()))
    LJ, LW, LO = mesh.locate_many(CL[OK], land[OK] % nn)
    is_land = psrc >= 0
    g = at[np.where(is_land, psrc, 0)] if psrc.size else np.zeros(0, dtype=np.int64)
    V2 = 1 << d
    J = np.full((psrc.size, V2), -1, dtype=np.int64)
    W = np.zeros((psrc.size, V2))
    F = np.zeros((psrc.size, V2), dtype=bool)
    M = np.zeros((psrc.size, V2), dtype=bool)
    if is_land.any():
        gl = g[is_land]
        J[is_land] = LJ[gl]
        W[is_land] = pw[is_land, None] * LW[gl]
        F[is_land] = LO[gl, None]
        M[is_land] = LW[gl] > 0
    W[~is_land, 0] = pw[~is_land]
    M[~is_land, 0] = True
    ends = np.r_[0, np.cumsum(np.bincount(np.repeat(prow, M.sum(axis=1)), minlength=nv))]
    Jf, Wf, Ff = J[M].tolist(), W[M].tolist(), F[M].tolist()
    rows, slot = [], np.full(len(cells), -1, dtype=np.int64)
    slot[vi] = np.arange(nv)
    for i, s in zip(cells, slot.tolist(), strict=True):
        if s < 0:
            rows.append((i, [-1], [1.0], [False]))
            continue
        a, b = ends[s], ends[s + 1]
        rows.append((i, Jf[a:b], Wf[a:b], Ff[a:b]))
    return rows


def _landings(steps, X, D, d: int):
    """``(coordinates (N, d), landed (N,))`` of ``steps`` (its ``arrays``
    where it has them; NaN rows: the walk failed)."""
    f = getattr(steps, "arrays", None)
    if f is not None:
        return f(X, D)
    out = steps(X, D)
    ok = np.array([s is not None for s in out], dtype=bool)
    C = np.full((len(out), d), np.nan)
    for k, s in enumerate(out):
        if s is not None:
            C[k] = s
    return C, ok


def _fails(steps, X, D) -> np.ndarray:
    """Which walks of ``steps(X, D)`` fail (``steps.landed`` where it has it:
    no chart coordinates computed)."""
    f = getattr(steps, "landed", None)
    if f is not None:
        return ~f(X, D)
    f = getattr(steps, "arrays", None)
    if f is not None:
        return ~f(X, D)[1]
    return np.array([s is None for s in steps(X, D)], dtype=bool)


def _chain_rows_one_by_one(mesh: Mesh, cells, state, split: int, steps):
    """:func:`chain_rows` as it was (:data:`VECTORIZED` off): state by state,
    landing by landing."""
    nxt, wts = mesh.dh_nodes()
    nn = nxt.size
    z = np.linspace(-4.0, 4.0, nn + 1)
    mass = lambda a, b: float(abs(norm.cdf(b / mesh.std) - norm.cdf(a / mesh.std)))  # noqa: E731
    cells = list(cells)
    X = {}
    for i in cells:
        *xs, dh = mesh.state(i)
        try:
            X[i] = np.asarray(state(xs, dh), dtype=float)
        except ValueError:
            pass
    valid = [i for i in cells if i in X]
    land = {}
    if valid:
        XA = np.repeat(np.array([X[i] for i in valid]), nn, axis=0)
        out = steps(XA, np.tile(nxt, len(valid)))
        for k, i in enumerate(valid):
            land[i] = list(out[k * nn : (k + 1) * nn])
    # failure thresholds between neighbouring next heights: bisected, all at once
    pairs = []  # (cell, k, ok node, bad node)
    for i in valid if split else ():
        li = land[i]
        for k in range(nn - 1):
            if (li[k] is None) != (li[k + 1] is None):
                ok, bad = (k, k + 1) if li[k] is not None else (k + 1, k)
                pairs.append((i, k, ok, bad))
    lo = np.array([nxt[p[2]] for p in pairs])  # lands
    hi = np.array([nxt[p[3]] for p in pairs])  # fails
    fails = lambda Xb, Db: np.array([s is None for s in steps(Xb, Db)], dtype=bool)  # noqa: E731
    if pairs and split and getattr(steps, "shared", False):
        lo, hi = _bisect_as_tree(fails, np.array([X[p[0]] for p in pairs]), lo, hi, split)
    for _ in range(split if pairs and not getattr(steps, "shared", False) else 0):
        mid = 0.5 * (lo + hi)
        f = fails(np.array([X[p[0]] for p in pairs]), mid)
        hi = np.where(f, mid, hi)
        lo = np.where(f, lo, mid)
    extra = {i: [] for i in valid}
    for (i, k, ok, bad), a, b in zip(pairs, lo, hi, strict=True):
        tau, edge = 0.5 * (a + b), mesh.std * z[k + 1]
        q = mass(tau, edge)
        li = land[i]
        if (tau - edge) * (nxt[ok] - edge) > 0:  # in the landing bin: its far part fails
            extra[i] += [(li[ok], ok, -q), (None, bad, q)]
        else:  # in the failing bin: its near part lands, as its neighbour does
            extra[i] += [(None, bad, -q), (li[ok], ok, q)]  # (the bad node would fail)
    rows = []
    for i in cells:
        if i not in X:
            rows.append((i, [-1], [1.0], [False]))
            continue
        # (landing or None, height node, probability) of each part of the next height's law
        parts = [(s, k, float(w)) for k, (s, w) in enumerate(zip(land[i], wts, strict=True))]
        parts += extra[i]
        outs, ps, flags = [], [], []
        for s, k, w in parts:
            if s is None:
                outs.append(-1)
                ps.append(w)
                flags.append(False)
                continue
            js, ws, out = mesh.locate(s, k)
            outs += [int(j) for j in js]
            ps += [w * float(v) for v in ws]
            flags += [bool(out)] * len(js)
        rows.append((i, outs, ps, flags))
    return rows


def _bisect_as_tree(fails_of, XP, lo, hi, split: int):
    """The ``split`` bisection rounds of :func:`chain_rows` in one batch:
    every midpoint a round could ask for (the bisection tree's ``2^split - 1``
    nodes per threshold, each computed by the rounds' own operation ``0.5 (lo
    + hi)`` on the interval that leads to it, so the same numbers bit for
    bit), then each threshold's path down the tree: the same ``(lo, hi)`` as
    the rounds one after another.  For a ``steps`` whose walks from one state
    share their integration (:func:`batch_steps`: a state's heights cost
    about one walk), where 63 heights cost little more than the 6 of the
    rounds.  ``fails_of(X, dh)``: which of those walks fail."""
    n_nodes = (1 << split) - 1
    P = lo.size
    LO = np.empty((P, n_nodes))
    HI = np.empty((P, n_nodes))
    MID = np.empty((P, n_nodes))
    LO[:, 0], HI[:, 0] = lo, hi
    for k in range(n_nodes):
        MID[:, k] = 0.5 * (LO[:, k] + HI[:, k])
        a, b = 2 * k + 1, 2 * k + 2  # the child where mid fails, where it lands
        if b < n_nodes:
            LO[:, a], HI[:, a] = LO[:, k], MID[:, k]
            LO[:, b], HI[:, b] = MID[:, k], HI[:, k]
    fails = fails_of(np.repeat(XP, n_nodes, axis=0), MID.ravel()).reshape(P, n_nodes)
    lo, hi = lo.copy(), hi.copy()
    node = np.zeros(P, dtype=np.int64)
    rows = np.arange(P)
    for _ in range(split):
        f = fails[rows, node]
        mid = MID[rows, node]
        hi = np.where(f, mid, hi)
        lo = np.where(f, lo, mid)
        node = np.where(f, 2 * node + 1, 2 * node + 2)
    return lo, hi


def batch_steps(loop, chart, workers: int = 1):
    """``steps(X, dh)`` of :func:`chain_rows` for a walker: the compiled
    batch of one-step walks (:func:`discwalker.closedloop.batch.one_steps`,
    ``workers`` threads) and the chart's coordinates of each landing
    (``None``: the walk failed); ``steps.arrays(X, dh)``: the same as
    ``(coordinates (N, d), landed (N,))`` (NaN rows where a walk failed);
    ``steps.landed(X, dh)``: ``landed`` alone (the threshold bisections)."""
    from ..closedloop.batch import SHARED, one_steps

    d = len(chart.names())

    def arrays(X, dh):
        if len(X) == 0:
            return np.zeros((0, d)), np.zeros(0, dtype=bool)
        Y, ok, _ = one_steps(loop, X, dh, workers=workers)
        C = np.full((len(X), d), np.nan)
        if ok.any():
            C[ok] = chart_coords(chart, Y[ok])
        return C, ok

    def landed(X, dh):
        if len(X) == 0:
            return np.zeros(0, dtype=bool)
        return one_steps(loop, X, dh, workers=workers)[1]

    def steps(X, dh):
        C, ok = arrays(X, dh)
        return [c if good else None for c, good in zip(C, ok, strict=True)]

    steps.arrays = arrays
    steps.landed = landed
    steps.shared = SHARED
    return steps


def chart_coords(chart, X) -> np.ndarray:
    """The chart coordinates of the pre-impact states ``X (N, 2n)``
    (``chart.coords_batch`` where the chart has one)."""
    f = getattr(chart, "coords_batch", None)
    if f is not None:
        return f(X)
    return np.array([chart.coords(x) for x in X])


def chart_states(chart, C, dh) -> tuple[np.ndarray, np.ndarray]:
    """``(X (N, 2n), valid (N,))``: the states of the chart points ``C (N,
    d)`` striking ``dh[i]`` (``chart.states`` where the chart has one, else
    :func:`states_by_rows` of ``chart.state``)."""
    f = getattr(chart, "states", None)
    return f(C, dh) if f is not None else states_by_rows(chart.state, C, dh)


def states_by_rows(state, C, dh) -> tuple[np.ndarray, np.ndarray]:
    """``(X (N, 2n), valid (N,))`` of ``state(coords, dh)`` row by row (not
    valid, a NaN row: its ``ValueError``)."""
    C = np.atleast_2d(np.asarray(C, dtype=float))
    dh = np.asarray(dh, dtype=float).reshape(-1)
    rows, valid = [], np.zeros(C.shape[0], dtype=bool)
    for k, (c, h) in enumerate(zip(C, dh, strict=True)):
        try:
            rows.append(np.asarray(state(c, float(h)), dtype=float))
            valid[k] = True
        except ValueError:
            rows.append(None)
    width = next((r.size for r in rows if r is not None), 0)
    X = np.full((C.shape[0], width), np.nan)
    for k, r in enumerate(rows):
        if r is not None:
            X[k] = r
    return X, valid


def transition_rows(loop, chart, mesh: Mesh, cells, workers: int = 1):
    """:func:`chain_rows` of a walker: the state of ``chart``, one step of
    ``loop`` (compiled batches, :func:`batch_steps`; with sampled control
    one :func:`one_step` at a time)."""
    if loop.sampling is not None:
        return chain_rows(
            mesh,
            cells,
            chart.state,
            lambda x, d: one_step(loop, chart, x, d),
            states=lambda C, D: chart_states(chart, C, D),
        )
    return chain_rows(
        mesh,
        cells,
        chart.state,
        steps=batch_steps(loop, chart, workers),
        states=lambda C, D: chart_states(chart, C, D),
    )


#: a failure rate ``1 - lambda_2`` below this is round-off (the eigen-solver's
#: tolerance is 1e-12): the MFPT is reported unbounded, not as 1e15 steps
UNRESOLVED = 1e-10


@dataclass(frozen=True)
class ChainResult:
    """``mfpt_steps`` = ``1 / (1 - lambda2)`` (``inf``: no reachable failure),
    ``lambda2``, ``cells``, ``failure_fraction`` (of all sampled one-step
    simulations), ``from_start``: the expected number of transitions until
    absorption from the start (``(I - Q) t = 1``; what the Monte Carlo walks
    from the orbit measure, where ``mfpt_steps`` is the metastable rate once
    the start is forgotten); ``box_exit``: the probability per step, in the
    quasi-stationary law, of a landing outside the box (projected onto it);
    ``mfpt_box_exit_fails``: the MFPT with those landings counted as
    failures (a lower bound of ``mfpt_steps``); ``failing_states``: the share
    of all states whose one-step simulations fail with probability >= 1/2
    (a box mostly outside the walker's viable region: interpolating between
    the walks' states and such vertices spreads failure onto the walks)."""

    mfpt_steps: float
    lambda2: float
    cells: int
    failure_fraction: float
    from_start: float = float("inf")
    box_exit: float = 0.0
    mfpt_box_exit_fails: float = float("inf")
    failing_states: float = 0.0


def _perron(sub):
    """Largest eigenvalue of the non-negative matrix ``sub`` and its left
    eigenvector, normalised to a probability vector."""
    from scipy.sparse.linalg import eigs

    if sub.shape[0] <= 2:
        vals, vecs = np.linalg.eig(sub.toarray().T)
        k = int(np.argmax(np.abs(vals)))
        lam, v = float(np.abs(vals[k])), np.abs(np.real(vecs[:, k]))
    else:
        vals, vecs = eigs(sub.T.tocsc(), k=1, which="LM", tol=1e-12)
        lam, v = float(np.abs(vals[0])), np.abs(np.real(vecs[:, 0]))
    s = v.sum()
    return min(lam, 1.0), (v / s if s > 0 else v)


def _chain_entries(rows, n_cells: int):
    """``(I, J, V, X, fail, exit, total, nfail)`` of :func:`chain_mfpt`'s
    ``rows``: the transient entries (row, column, probability, outside) in
    the rows' order, each state's failure and box-exit probability (summed
    in the rows' order, as one by one), the number of entries and of
    failing ones."""
    from itertools import chain

    lens = np.array([len(r[1]) for r in rows], dtype=np.int64)
    total = int(lens.sum())
    Ia = np.repeat(np.array([r[0] for r in rows], dtype=np.int64), lens)
    Ja = np.fromiter(chain.from_iterable(r[1] for r in rows), dtype=np.int64, count=total)
    Wa = np.fromiter(chain.from_iterable(r[2] for r in rows), dtype=float, count=total)
    flags = (r[3] if len(r) > 3 else [False] * len(r[1]) for r in rows)
    Fa = np.fromiter(chain.from_iterable(flags), dtype=bool, count=total)
    bad = Ja < 0
    fail = np.zeros(n_cells)
    np.add.at(fail, Ia[bad], Wa[bad])  # in order, as fail[i] += w one by one
    good = ~bad
    I, J, V, X = Ia[good], Ja[good], Wa[good], Fa[good]
    exit_ = np.zeros(n_cells)
    np.add.at(exit_, I[X], V[X])
    return I, J, V, X, fail, exit_, total, int(bad.sum())


def _chain_entries_one_by_one(rows, n_cells: int):
    """:func:`_chain_entries` as it was (:data:`VECTORIZED` off)."""
    I, J, V, X = [], [], [], []
    fail = np.zeros(n_cells)
    exit_ = np.zeros(n_cells)
    total = nfail = 0
    for row in rows:
        i, outs, wts = row[:3]
        flags = row[3] if len(row) > 3 else [False] * len(outs)
        for j, w, f in zip(outs, wts, flags, strict=True):
            total += 1
            if j < 0:
                fail[i] += w
                nfail += 1
            else:
                I.append(i)
                J.append(j)
                V.append(w)
                X.append(bool(f))
                exit_[i] += w if f else 0.0
    return I, J, np.array(V, dtype=float), np.array(X, dtype=bool), fail, exit_, total, nfail


def chain_mfpt(rows, n_cells: int, start) -> ChainResult:
    """The Byl-Tedrake estimate from transition ``rows`` (see the module
    docstring; a row's fourth list, the ``outside`` flags, may be left out).
    ``start``: a state, or ``[(state, weight), ...]``."""
    import warnings

    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order
    from scipy.sparse.linalg import spsolve

    starts = [(int(start), 1.0)] if np.isscalar(start) else [(int(i), w) for i, w in start]
    if VECTORIZED:
        I, J, V, X, fail, exit_, total, nfail = _chain_entries(rows, n_cells)
    else:
        I, J, V, X, fail, exit_, total, nfail = _chain_entries_one_by_one(rows, n_cells)
    Q = sp.csr_matrix((V, (I, J)), shape=(n_cells, n_cells))
    Q.sum_duplicates()
    reach = np.unique(
        np.concatenate(
            [breadth_first_order(Q, s, directed=True, return_predecessors=False) for s, _ in starts]
        )
    )
    frac = nfail / max(total, 1)
    dead = float(np.mean(fail >= 0.5))
    if fail[reach].sum() + exit_[reach].sum() == 0.0:
        return ChainResult(float("inf"), 1.0, n_cells, frac, failing_states=dead)
    sub = Q[reach][:, reach]
    lam, pi = _perron(sub)
    pos = {int(s): k for k, s in enumerate(reach)}

    def rate(lam_):
        return float("inf") if lam_ >= 1.0 - UNRESOLVED else 1.0 / (1.0 - lam_)

    Qx = sp.csr_matrix((np.where(X, 0.0, V), (I, J)), shape=(n_cells, n_cells))[reach][:, reach]
    lam_x, _ = _perron(Qx) if exit_[reach].sum() > 0 else (lam, None)
    A = (sp.identity(sub.shape[0], format="csc") - sub.tocsc()).tocsc()
    with warnings.catch_warnings():  # singular: a closed set of states never fails
        warnings.simplefilter("ignore")
        t = np.atleast_1d(spsolve(A, np.ones(sub.shape[0])))
    t0 = sum(w * t[pos[s]] for s, w in starts)
    t0 = float(t0) if np.isfinite(t0) and 0 < t0 < 1 / UNRESOLVED else float("inf")
    exits = float(pi @ exit_[reach])
    return ChainResult(rate(lam), lam, n_cells, frac, t0, exits, rate(lam_x), dead)
