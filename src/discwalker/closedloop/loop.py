"""A walker as a compiled hybrid system: plant + controller + validity checks.

:class:`ClosedLoop` packs the plant's parameters, the controller (its model,
gait and gains) and the validity thresholds into the flat data vector of
:mod:`discwalker.closedloop.layout`, loads the generated closed-loop functions of
the robot's structure (``_glue.tmpl``, compiled once per structure and cached
on disk) and hands both to the generic core :func:`discwalker.sim.hybrid.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from string import Template

import numpy as np

from ..control.blocks import ControllerBlocks
from ..description.params import PARAM_NAMES
from ..dynamics.codegen import load_generated, load_kernels, source_fingerprint
from ..dynamics.robot import Robot
from ..errors import InputError
from ..impact.plastic import relabel_matrix
from ..sim.hybrid import HybridSystem
from . import layout as L

_TEMPLATE = Path(__file__).with_name("_glue.tmpl")
#: what the generated closed loop is made of (its fingerprint hashes these)
LOOP_SOURCES = ("description", "dynamics", "impact", "gait", "control", "sim", "closedloop")


def load_loop(robot: Robot):
    """The generated closed-loop module (flow, guard, armed, reset, monitor)."""
    st = robot.structure
    kern = load_kernels(st)
    name = f"dwloop_{st.key}_{source_fingerprint(LOOP_SOURCES)}"

    def text():
        return Template(_TEMPLATE.read_text()).substitute(
            KEY=st.key,
            COORDS=str(st.coordinates),
            KERNELS=kern.__name__,
            NQ=robot.n,
            NR=robot.n_shape,
            RS=robot.shape_slice.start,
            HAS_DISC=str(robot.has_disc),
            NP=len(PARAM_NAMES),
            NPTS=kern.NPOINTS,
        )

    return load_generated(name, text, f"the closed loop of {st.key}")


@dataclass(frozen=True)
class Checks:
    """Validity thresholds checked at every accepted point and impact.

    ``min_ahead`` [m]: the impact guard is armed only once the swing foot is
    this far ahead of the stance foot (smaller "steps" are midstance scuffing
    of rigid point-foot legs, which the model ignores); default 1% of the leg.
    ``hip_min`` [m]: fall when the hip is lower above the ground (default
    half a leg).  ``max_step_time`` [s]: fall when no impact comes.
    ``min_dq_N`` [rad/s]: fall when q_N runs backwards.  ``friction``: check
    the Coulomb cone (stance force and impact impulse) with the plant's
    coefficient.  ``normal``: require a positive stance normal force.
    ``limits``: fail when the description's actuator limits are exceeded
    (ignored when the controller saturates instead).  ``scuff_band`` [m]:
    swing-foot clearance is not tracked this close to the stance foot.
    ``liftoff_tol`` [m/s]: the trailing foot must leave faster than ``-tol``.
    """

    min_ahead: float | None = None
    hip_min: float | None = None
    max_step_time: float = 20.0
    min_dq_N: float = -1e-3
    friction: bool = True
    normal: bool = True
    limits: bool = True
    scuff_band: float | None = None
    liftoff_tol: float = 1e-6

    def block(self, robot: Robot, saturating: bool) -> np.ndarray:
        """The checks block of the data vector for ``robot``."""
        L_leg = robot.params.leg.length
        b = np.zeros(L.CHECKS_LEN)
        b[L.C_FRICTION] = robot.params.environment.friction
        b[L.C_MIN_AHEAD] = 0.01 * L_leg if self.min_ahead is None else self.min_ahead
        b[L.C_HIP_MIN] = 0.5 * L_leg if self.hip_min is None else self.hip_min
        b[L.C_MAX_STEP_TIME] = self.max_step_time
        b[L.C_CHECK_FRICTION] = float(self.friction)
        has_limits = robot.params.limits is not None
        b[L.C_CHECK_LIMITS] = float(self.limits and has_limits and not saturating)
        b[L.C_SCUFF_BAND] = 0.1 * L_leg if self.scuff_band is None else self.scuff_band
        b[L.C_MIN_DQN] = self.min_dq_N
        b[L.C_CHECK_NORMAL] = float(self.normal)
        b[L.C_LIFTOFF_TOL] = self.liftoff_tol
        return b


def limits_block(robot: Robot, saturate: bool) -> np.ndarray:
    """The actuator-limits block of the data vector."""
    nu = robot.n - 1
    b = np.full(2 + nu, np.inf)
    b[0] = float(saturate)
    lim = robot.params.limits
    if lim is not None:
        if lim.max_disc_speed is not None:
            b[1] = lim.max_disc_speed
        for i, c in enumerate(robot.coordinates[:-1]):
            if c in lim.torque:
                b[2 + i] = lim.torque[c]
    if saturate and not np.all(np.isfinite(b[2:])):
        missing = [c for i, c in enumerate(robot.coordinates[:-1]) if not np.isfinite(b[2 + i])]
        raise InputError(
            f"saturation needs a torque limit for every actuated coordinate; robot "
            f"{robot.name!r} has none for {', '.join(missing)} (add [limits] torque = {{...}})"
        )
    return b


class ClosedLoop:
    """Plant + controller (or none: passive) + checks, ready to simulate.

    ``blocks`` comes from a controller's ``blocks()`` method (see
    :mod:`discwalker.control`); ``None`` means passive (``u = 0``).
    """

    def __init__(
        self,
        plant: Robot,
        blocks: ControllerBlocks | None = None,
        *,
        checks: Checks | None = None,
        saturate: bool = False,
    ):
        self.plant = plant
        self.blocks = blocks or ControllerBlocks(kind=L.KIND_PASSIVE, model=plant)
        if self.blocks.model.structure != plant.structure:
            raise InputError(
                f"the controller's model ({self.blocks.model.params.topology}) and the plant "
                f"({plant.params.topology}) must have the same structure"
            )
        self.checks = checks or Checks()
        self.saturate = saturate
        self.loop = load_loop(plant)
        self._data = self._pack()

    @property
    def kind(self) -> str:
        return L.KIND_NAMES[self.blocks.kind]

    def with_checks(self, **changes) -> ClosedLoop:
        """The same closed loop with some checks changed."""
        return ClosedLoop(
            self.plant, self.blocks, checks=replace(self.checks, **changes), saturate=self.saturate
        )

    def _pack(self) -> np.ndarray:
        r = self.plant
        n = r.n
        model = self.blocks.model
        parts: list[tuple[int, np.ndarray]] = [
            (L.H_PLANT, r.p),
            (L.H_MODEL, model.p),
            (L.H_RELABEL, relabel_matrix(r).ravel()),
            (L.H_DISCROW, r.disc_row() if r.has_disc else np.zeros(n)),
            (L.H_GAIT, self.blocks.gait),
            (L.H_CTRL, self.blocks.ctrl),
            (L.H_STATE, np.zeros(L.STATE_LEN)),
            (L.H_LIMITS, limits_block(r, self.saturate)),
            (L.H_CHECKS, self.checks.block(r, self.saturate)),
            (L.H_SCRATCH, np.zeros(self.loop.SCRATCH_LEN)),
        ]
        data = [np.zeros(L.HEADER)]
        pos = L.HEADER
        header = data[0]
        header[L.H_KIND] = self.blocks.kind
        header[L.H_SAME] = float(np.array_equal(model.p, r.p))
        for slot, arr in parts:
            arr = np.asarray(arr, dtype=np.float64).ravel()
            header[slot] = pos if arr.size else -1
            data.append(arr)
            pos += arr.size
        out = np.concatenate(data)
        out[L.H_LEN] = out.size
        out[int(out[L.H_STATE]) + L.ST_SIGMA_OFFSET] = self.blocks.sigma_offset
        return out

    def data(self, t0: float = 0.0, q0=None, state=None) -> np.ndarray:
        """A fresh copy of the data vector (the reset map mutates it), with the
        step clock and disc-angle reference initialized at ``(t0, q0)``, or
        with the controller ``state`` (a vector of :data:`layout.STATE_LEN`
        values, as returned in ``Trajectory.controller_state``) to resume."""
        d = self._data.copy()
        ost = int(d[L.H_STATE])
        if state is not None:
            d[ost : ost + L.STATE_LEN] = state
            return d
        d[ost + L.ST_T_START] = t0
        if q0 is not None and self.plant.has_disc:
            d[ost + L.ST_DISC_START] = float(self.plant.disc_row() @ np.asarray(q0))
        return d

    def hybrid_system(self, t0: float = 0.0, q0=None, state=None) -> HybridSystem:
        """The generic :class:`~discwalker.sim.hybrid.HybridSystem` with fresh data."""
        m = self.loop
        nu = self.plant.n - 1
        return HybridSystem(
            flow=m.flow,
            guard=m.guard,
            armed=m.armed,
            reset=m.reset,
            monitor=m.monitor,
            n_state=2 * self.plant.n,
            data=self.data(t0, q0, state),
            n_out=L.out_index(nu, self.plant.n_shape)["len"],
            n_info=L.N_INFO,
            n_stats=L.stats_index(nu)["len"],
            codes=L.CODES,
        )

    def simulate(self, x0, **kwargs):
        """Simulate from ``x0 = (q, dq)``; see :func:`discwalker.closedloop.simulate.simulate`."""
        from .simulate import simulate

        return simulate(self, x0, **kwargs)
