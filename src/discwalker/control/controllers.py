"""Controllers: the paper's two-level law and the two baselines.

Each controller holds its *model* (a :class:`~discwalker.dynamics.Robot`,
possibly different from the plant), a :class:`~discwalker.gait.Gait`
designed on that model, and its gains.  ``blocks()`` packs them for the
compiled closed loop (:class:`discwalker.closedloop.loop.ClosedLoop`); the laws
themselves are in :mod:`discwalker.control._kernels`.

* :class:`PaperController` -- Novaes, Pereira da Silva, Rouchon: output
  ``h = (q_r - h_r_ref(q_N), q_N)``, ``v_r = -Kp h_r - Kv dh_r`` and ``v_N``
  of eq. (ControlLaw_vn) on ``b = sigma_N - S(q_N)`` and
  ``c = dq_N - V - (gamma/beta0) S' b``; optional step-to-step disc-speed
  regulation (the paper's conclusion): after each step the momentum offset
  moves by ``-k I_d (mean disc speed - target)``.
* :class:`HZDController` -- classic hybrid zero dynamics (Westervelt,
  Grizzle et al.): every actuator holds geometry, ``q_d - h_d(q_N)`` included;
  nothing is left to control the momentum.
* :class:`TimeController` -- time-indexed computed torque on the nominal
  ``q_r(t)``, ``q_N(t)``, clock reset at each impact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import checks
from ..dynamics.robot import Robot
from ..errors import InputError
from ..gait.gait import Gait
from .blocks import KIND_HZD, KIND_PAPER, KIND_TIME, ControllerBlocks

DEFAULT_KP = 300.0  # 1/s^2: shape error poles at -10 and -30 1/s with KV
DEFAULT_KV = 40.0  # 1/s
PAPER_BETA0 = 4.5  # 1/s, paper sec. 5
PAPER_GAMMA = 0.35  # 1/(kg^2 m^4 s^2), paper sec. 5 (dimensional!)
#: the largest |disc speed target| [rad/s] accepted: about 9,500 rpm, past any
#: reaction-wheel motor of a walker this size (the presets' gaits: under 10 rad/s)
MAX_DISC_TARGET = 1000.0


def _matrix(k, nr: int, name: str) -> np.ndarray:
    try:
        a = np.asarray(k)
    except (TypeError, ValueError):
        a = np.asarray(None)
    if a.dtype.kind not in "iuf" or a.dtype == bool:
        raise InputError(
            f"{name} = {checks.show(k)}: expected a real number, {nr} diagonal entries or a "
            f"{nr}x{nr} matrix of real numbers"
        )
    a = a.astype(float)
    if a.ndim == 0:
        a = np.eye(nr) * float(a)
    elif a.ndim == 1:
        a = np.diag(a)
    if a.shape != (nr, nr):
        raise InputError(f"{name} must be a scalar, {nr} diagonal entries or a {nr}x{nr} matrix")
    if not np.all(np.isfinite(a)) or np.any(np.linalg.eigvals(a + a.T).real <= 0):
        raise InputError(f"{name} = {a.tolist()}: must be positive definite")
    return a


def _ctrl_block(nr: int, kp, kv, **slots) -> np.ndarray:
    """The controller block (:func:`discwalker.control._kernels.ctrl_layout`):
    ``Kp``, ``Kv`` and the named ``slots``; the slots not given are 0
    (``beta0`` and ``gamma`` 1), a law reads only its own."""
    from ._kernels import ctrl_layout  # here: importing the controllers needs no numba

    Kp = _matrix(kp, nr, "kp")
    Kv = _matrix(kv, nr, "kv")
    lay = ctrl_layout(nr)
    b = np.zeros(len(lay))
    b[lay["n_r"]] = nr
    b[lay["beta0"]] = 1.0
    b[lay["gamma"]] = 1.0
    for name, value in slots.items():
        b[lay[name]] = value
    b[lay.slice("Kp")] = Kp.ravel()
    b[lay.slice("Kv")] = Kv.ravel()
    return b


def gains_block(model: Robot, kp, kv, **slots) -> np.ndarray:
    """The gains block of a controller of ``model`` for the closed loop:
    ``Kp``, ``Kv`` (scalars, diagonals or positive-definite ``n_r x n_r``
    matrices) and the named fixed slots of
    :data:`discwalker.control._kernels.CTRL_HEAD` (``kp_N=...``); what a new
    controller's ``blocks()`` packs (:mod:`discwalker.control.registry`)."""
    return _ctrl_block(model.n_shape, kp, kv, **slots)


def _check_pair(ctrl, disc_optional: bool = False) -> None:
    """The checks every controller makes: its model and gait, its gains."""
    where = type(ctrl).__name__
    model = checks.instance(
        where, "model", ctrl.model, Robot, "a Robot", "discwalker.load_robot('compass_disc')"
    )
    gait = checks.instance(
        where, "gait", ctrl.gait, Gait, "a Gait", "discwalker.design_gait(robot) or Gait.load(path)"
    )
    for k in ("kp", "kv"):
        _matrix(getattr(ctrl, k), model.n_shape, k)
    if not model.has_disc and not disc_optional:
        raise InputError(f"robot {model.name!r} has no disc: the controllers here need one")
    gait.check_robot(model)


@dataclass(frozen=True)
class PaperController:
    """The paper's controller (see module docstring); gains in SI units.

    ``kp``, ``kv``: scalars or ``n_r x n_r`` positive-definite matrices.
    ``beta0`` [1/s] > 0, ``gamma`` [1/(kg^2 m^4 s^2)] > 0.
    ``regulate_disc``: step-to-step disc-speed regulation, with gain
    ``regulation_gain`` in (0, 2) (1 = dead-beat on the model) towards
    ``disc_speed_target`` [rad/s] (default: the gait's mean disc speed).
    """

    model: Robot
    gait: Gait
    beta0: float = PAPER_BETA0
    gamma: float = PAPER_GAMMA
    kp: object = DEFAULT_KP
    kv: object = DEFAULT_KV
    regulate_disc: bool = False
    regulation_gain: float = 0.5
    disc_speed_target: float | None = None

    kind = KIND_PAPER
    name = "paper"

    def __post_init__(self):
        _check_pair(self)
        w = "PaperController"
        for k in ("beta0", "gamma"):
            checks.real(w, k, getattr(self, k), 0.0, lo_open=True)
        checks.flag(w, "regulate_disc", self.regulate_disc)
        top = MAX_DISC_TARGET
        checks.optional_real(w, "disc_speed_target", self.disc_speed_target, -top, top)
        gain = self.regulation_gain
        checks.real(w, "regulation_gain", gain, 0.0, 2.0, lo_open=True, hi_open=True)

    @property
    def Kp(self) -> np.ndarray:
        return _matrix(self.kp, self.model.n_shape, "kp")

    @property
    def Kv(self) -> np.ndarray:
        return _matrix(self.kv, self.model.n_shape, "kv")

    @property
    def target(self) -> float:
        return (
            self.gait.mean_disc_speed
            if self.disc_speed_target is None
            else float(self.disc_speed_target)
        )

    def gains_block(self) -> np.ndarray:
        """The controller block of the data vector (:func:`_ctrl_block`)."""
        return _ctrl_block(
            self.model.n_shape,
            self.kp,
            self.kv,
            beta0=self.beta0,
            gamma=self.gamma,
            reg_on=float(self.regulate_disc),
            reg_gain=self.regulation_gain,
            reg_target=self.target,
        )

    def blocks(self) -> ControllerBlocks:
        """Model, packed gait and gains for :class:`~discwalker.closedloop.ClosedLoop`."""
        return ControllerBlocks(
            kind=self.kind, model=self.model, gait=self.gait.pack(), ctrl=self.gains_block()
        )

    def stopping_blocks(self, stop_gait: Gait) -> ControllerBlocks:
        """Blocks of the stopping step :func:`~discwalker.gait.stopping.stopping_gait`
        of this controller's gait: its gains with ``gamma = 0`` (no momentum
        loop: nothing periodic is left to keep; ``v_N = V' dq_N - beta0
        (dq_N - V)``) and no disc-speed regulation."""
        if stop_gait.speed_form != "V^2":
            raise InputError("stopping_blocks needs a stopping step (gait.stopping.stopping_gait)")
        stop_gait.check_robot(self.model)
        ctrl = _ctrl_block(self.model.n_shape, self.kp, self.kv, beta0=self.beta0, gamma=0.0)
        return ControllerBlocks(kind=self.kind, model=self.model, gait=stop_gait.pack(), ctrl=ctrl)

    # ---- the paper's coordinates (numpy; for analysis) -----------------------
    def y(self, q, dq, sigma_offset: float = 0.0) -> np.ndarray:
        """``y = (h_r, dh_r, b, c)`` (paper eqs. (NewCoordinates), (NewVectorState))."""
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        m, g = self.model, self.gait
        qN, dqN = q[-1], dq[-1]
        h, dh, _ = g.shape_ref(qN)
        V, _ = g.V(qN)
        S, dS, _ = g.S(qN)
        hr = q[m.shape_slice] - h[0]
        dhr = dq[m.shape_slice] - dh[0] * dqN
        b = m.momentum(q, dq) - S[0] - sigma_offset
        c = dqN - V[0] - self.gamma / self.beta0 * dS[0] * b
        return np.concatenate([hr, dhr, [b, c]])

    def state_from_y(self, y, qN: float, q_d: float = 0.0, sigma_offset: float = 0.0):
        """Invert :meth:`y` at a given ``q_N``: returns ``(q, dq)``."""
        m, g = self.model, self.gait
        nr = m.n_shape
        y = np.asarray(y, float)
        hr, dhr, b, c = y[:nr], y[nr : 2 * nr], y[2 * nr], y[2 * nr + 1]
        h, dh, _ = g.shape_ref(qN)
        V, _ = g.V(qN)
        S, dS, _ = g.S(qN)
        q = np.zeros(m.n)
        q[0] = q_d
        q[m.shape_slice] = hr + h[0]
        q[-1] = qN
        dq = np.zeros(m.n)
        dq[-1] = c + V[0] + self.gamma / self.beta0 * dS[0] * b
        dq[m.shape_slice] = dhr + dh[0] * dq[-1]
        sigma = b + S[0] + sigma_offset
        D = m.mass_matrix(q)
        dq[0] = (sigma - D[-1, 1:] @ dq[1:]) / D[-1, 0]
        return q, dq

    def states_from_y(self, Y, qN: float, q_d: float = 0.0, sigma_offset: float = 0.0):
        """:meth:`state_from_y` of each row of ``Y (N, 2 n_r + 2)`` at one
        ``q_N``: ``(Q, DQ)``, each ``(N, n)``, the same numbers bit for bit
        (the same operations elementwise; the references evaluated once, the
        mass matrix once per distinct ``q``; an MFPT mesh's states at one
        height share both)."""
        m, g = self.model, self.gait
        nr = m.n_shape
        Y = np.atleast_2d(np.asarray(Y, float))
        hr, dhr, b, c = Y[:, :nr], Y[:, nr : 2 * nr], Y[:, 2 * nr], Y[:, 2 * nr + 1]
        h, dh, _ = g.shape_ref(qN)
        V, _ = g.V(qN)
        S, dS, _ = g.S(qN)
        N = Y.shape[0]
        Q = np.zeros((N, m.n))
        Q[:, 0] = q_d
        Q[:, m.shape_slice] = hr + h[0]
        Q[:, -1] = qN
        DQ = np.zeros((N, m.n))
        DQ[:, -1] = c + V[0] + self.gamma / self.beta0 * dS[0] * b
        DQ[:, m.shape_slice] = dhr + dh[0] * DQ[:, -1:]
        sigma = b + S[0] + sigma_offset
        shapes, which = np.unique(Q, axis=0, return_inverse=True)
        for u, q in enumerate(shapes):
            D = m.mass_matrix(q)
            for i in np.flatnonzero(which.ravel() == u):
                DQ[i, 0] = (sigma[i] - D[-1, 1:] @ DQ[i, 1:]) / D[-1, 0]
        return Q, DQ


@dataclass(frozen=True)
class HZDController:
    """Hybrid-zero-dynamics baseline: outputs ``(q_d - h_d(q_N), q_r - h_r(q_N))``.

    Needs a gait whose mean disc speed is 0 (otherwise ``h_d`` is not impact
    invariant: the disc angle would have to jump)."""

    model: Robot
    gait: Gait
    kp: object = DEFAULT_KP
    kv: object = DEFAULT_KV
    kp_disc: float = DEFAULT_KP
    kv_disc: float = DEFAULT_KV

    kind = KIND_HZD
    name = "hzd"

    def __post_init__(self):
        # classic HZD needs no disc: without one it holds the shape outputs only
        _check_pair(self, disc_optional=True)
        for k in ("kp_disc", "kv_disc"):
            checks.real("HZDController", k, getattr(self, k), 0.0, lo_open=True)
        if not self.model.has_disc:
            return
        if self.gait.disc_reference is None:
            raise InputError("this gait has no disc reference h_d (redesign it)")
        if abs(self.gait.mean_disc_speed) > 1e-9:
            raise InputError(
                f"the HZD baseline needs a gait with mean disc speed 0 (this one: "
                f"{self.gait.mean_disc_speed:g} rad/s): otherwise h_d(q_N) is not impact invariant"
            )

    def blocks(self) -> ControllerBlocks:
        """Model, packed gait and gains for :class:`~discwalker.closedloop.ClosedLoop`."""
        ctrl = _ctrl_block(
            self.model.n_shape, self.kp, self.kv, kp_d=self.kp_disc, kv_d=self.kv_disc
        )
        return ControllerBlocks(kind=self.kind, model=self.model, gait=self.gait.pack(), ctrl=ctrl)


@dataclass(frozen=True)
class TimeController:
    """Time-indexed computed-torque baseline on ``q_r(t)``, ``q_N(t)`` of the
    nominal trajectory (``t`` since the last impact)."""

    model: Robot
    gait: Gait
    kp: object = DEFAULT_KP
    kv: object = DEFAULT_KV
    kp_N: float = DEFAULT_KP
    kv_N: float = DEFAULT_KV

    kind = KIND_TIME
    name = "time"

    def __post_init__(self):
        _check_pair(self)
        for k in ("kp_N", "kv_N"):
            checks.real("TimeController", k, getattr(self, k), 0.0, lo_open=True)
        if self.gait.time_reference is None:
            raise InputError("this gait has no time reference q_N(t) (redesign it)")

    def blocks(self) -> ControllerBlocks:
        """Model, packed gait and gains for :class:`~discwalker.closedloop.ClosedLoop`."""
        ctrl = _ctrl_block(self.model.n_shape, self.kp, self.kv, kp_N=self.kp_N, kv_N=self.kv_N)
        return ControllerBlocks(kind=self.kind, model=self.model, gait=self.gait.pack(), ctrl=ctrl)
