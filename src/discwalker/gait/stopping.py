"""The stopping step: a last step that brings the robot to rest with both
feet on the ground (``simulate --plan``, ``docs/gaits.md``).

**Design.**  The stopping step keeps the shape ``h_r_ref`` of the gait it
stops from (the same landing posture, the feet ``2 l sin(step_angle)``
apart) and replaces its speed by

    V_stop(q_N) = V(s) c(s) sqrt(1 - s),     s = (q_N - q_N^+) / (q_N^- - q_N^+),

``c`` a Bezier polynomial of degree :data:`C_DEGREE` with ``c(0) = 1``, so that

* the step starts on the gait's own speed (``V_stop(q_N^+) = V(q_N^+)``): a
  robot on the orbit enters it with no speed error;
* ``q_N`` arrives at ``q_N^-`` with zero speed after a finite time under a
  finite deceleration (``ddq_N = V V' = -V(q_N^-)^2 c(1)^2 / (2 w)`` there,
  ``w = q_N^- - q_N^+``): with the shape tracked, ``dq_r = h' dq_N``
  vanishes with it, so the swing foot comes down onto the ground with zero
  velocity and no impact: the robot stands in double support, its links at
  rest.

**The momentum.**  No impact takes momentum away on this step, and during
single support only gravity changes the angular momentum about the stance
foot (``d sigma_N/dt = k_2``); with the links at rest at the end, what is
left, ``sigma_end = S(q_N^+) + int k_2 / V_stop dq_N``, is all the disc's
(``sigma_N = D_{N,d} dq_d``).  The plain ``c = 1`` leaves the walking
momentum and the gravity impulse of the slow second half in the disc (540
rad/s on ``compass_disc`` from 0.35 m/s).  ``c`` is chosen to keep the disc
slow: SLSQP minimizes the largest ``|dq_d|`` along the step (the disc motor's
speed; the end's included) plus ``C_SMOOTH int (c - 1)^2``, subject to, along
the step, the gait design's margins (:mod:`discwalker.gait.constraints`):
the ground reaction inside ``FRICTION_MARGIN`` of the cone, the normal force
above ``NORMAL_FORCE_FRACTION`` of the weight, the declared torque limits
(``[limits]``), each motor's envelope (below), and ``c >= C_MIN``.  The
robot lingers before midstance, where gravity takes momentum away (the
centre of mass behind the stance foot), and crosses the second half fast.
The integrals are regular in ``u = sqrt(1 - s)``: ``int k_2 / V_stop dq_N =
2 w int_0^1 k_2 / (V c) du``.  The disc's remaining speed is braked
afterwards in double support, a torque the two feet react
(:func:`discwalker.app.plan.standing_check`).

**Within the motors.**  With ``[motors]`` the step keeps, at every node,
each motor's torque-speed line and current limit at the orbit's joint
speed, the torque including the rotor's reflected inertia ``N^2 J ddq``
(:func:`~discwalker.gait.constraints.envelope_margins`, the gait design's
own rows), with :data:`MOTOR_RESERVE` of the stall torque left free.  A
stall-torque bound alone is not enough: at the end of the step the disc
spins fast in the direction of the torque that holds the robot's
deceleration against gravity, where the line leaves the motor much less
than its stall torque; the constrained law (``control.envelope``) then
gives way on ``v_N``, ``q_N`` arrives with speed left and the swing foot
lands with an impact (docs/gaits.md has the numbers).  The reserve is
room for the law's feedback: a walk with the motor model enters the step
off the design (the rotors take part in the impacts, which the gait does
not know), and a step designed on the line's edge binds there again.

``W = V_stop^2 = V^2 c^2 (1 - s)`` is a Bezier polynomial of degree
``2 (deg_V + C_DEGREE) + 1``, stored as such (``Gait.speed_form = "V^2"``).

**The law** on the stopping step is the paper's with ``gamma = 0``
(:meth:`~discwalker.control.controllers.PaperController.stopping_blocks`):
there is no periodicity left to keep, so the momentum loop is off (``v_N =
V' dq_N - beta0 (dq_N - V)``, eq. (ControlLaw_vn) with ``gamma = 0``); on the
orbit the momentum follows the design's by gravity alone.  ``V'`` grows
without bound as ``V -> 0`` (``V' = W' / (2 w V)``) while ``V' dq_N`` stays
finite on the orbit, so the closed loop ends the step *at rest* once
``V_stop(q_N)`` falls below :data:`REST_FRACTION` of its start
(``closedloop`` schedule's ``rest_speed``), before the singular end: the
swing foot is then micrometres short of the ground.
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .functions import bernstein, bezier_eval
from .gait import Gait

#: the stopping step is over (the robot at rest) once its speed reference is
#: below this fraction of its start (``closedloop``'s schedule block)
REST_FRACTION = 1e-3
#: degree of the speed factor ``c``, its least value, and the weight of its
#: distance from 1 in the objective (per unit of the disc speed scale)
C_DEGREE = 7
C_MIN = 0.15
C_SMOOTH = 1e-3
#: share of each motor's stall torque the stopping step leaves free at every
#: point of its envelope (the torque-speed line and the current limit, the
#: rotors' reflected inertia included): the law's feedback needs room where
#: the walk enters the step off its design (module docstring, "Within the
#: motors")
MOTOR_RESERVE = 0.1
#: Gauss-Legendre nodes in ``u = sqrt(1 - s)`` of the momentum integral and
#: the constraints
N_STOP = 48


def _c_points(z) -> np.ndarray:
    return np.r_[1.0, np.asarray(z, dtype=float)]


class StopProblem:
    """The stopping step of ``gait`` on ``robot`` as a function of the free
    points ``z = (c_1, ..., c_7)`` of ``c`` (see the module docstring).
    ``reserve``: share of each motor's stall torque left free;
    ``envelope=False``: the motors as bare torque bounds ``|u| <= stall``
    (the design before the motors' envelopes were kept: a comparison)."""

    def __init__(
        self,
        robot,
        gait: Gait,
        n: int = N_STOP,
        reserve: float = MOTOR_RESERVE,
        envelope: bool = True,
    ):
        from .orbit import gravity_k2, orbit_configurations

        if not (np.isfinite(reserve) and 0.0 <= reserve < 1.0):
            raise DesignError(f"stopping step: reserve = {reserve!r}: a share in [0, 1)")
        self.reserve, self.envelope = float(reserve), bool(envelope)
        self.r, self.g = robot, gait
        x, wts = np.polynomial.legendre.leggauss(n)
        self.u = 0.5 * (x + 1.0)  # u in (0, 1)
        self.wu = 0.5 * wts
        self.s = 1.0 - self.u**2
        w = gait.width
        self.w = w
        self.qN = gait.q_plus + self.s * w
        self.h, self.dh, self.ddh = gait.shape_ref(self.qN)
        self.V = bezier_eval(gait.speed, self.s)
        self.dVs = bezier_eval(gait.speed, self.s, 1)  # dV/ds
        self.k2 = gravity_k2(robot, orbit_configurations(robot, self.qN, self.h))
        self.sigma_plus = float(np.ravel(gait.momentum(gait.q_plus))[0])
        self.order = np.argsort(self.s)  # s increasing (u decreasing)

    def speed(self, z):
        """``(V_stop, dV_stop/dq_N)`` at the nodes."""
        c = bezier_eval(_c_points(z), self.s)
        dc = bezier_eval(_c_points(z), self.s, 1)
        root = self.u  # sqrt(1 - s)
        v = self.V * c * root
        dv = (self.dVs * c * root + self.V * dc * root - 0.5 * self.V * c / root) / self.w
        return v, dv, c

    def momentum_gap(self, z) -> float:
        """``sigma_end`` of ``z``: ``S(q^+) + 2 w int k_2 / (V c) du``."""
        c = bezier_eval(_c_points(z), self.s)
        return float(self.sigma_plus + 2 * self.w * self.wu @ (self.k2 / (self.V * c)))

    def momentum(self, z) -> np.ndarray:
        """``S_stop`` at the nodes (sorted by ``s``), by the trapezoid in ``u``
        from ``s = 0`` (``u = 1``)."""
        c = bezier_eval(_c_points(z), self.s)
        f = (self.k2 / (self.V * c))[self.order]  # integrand in u, at u sorted decreasing
        U = self.u[self.order]
        out = np.empty(U.size)
        acc = 0.0
        prev_u, prev_f = 1.0, None
        for i in range(U.size):
            if prev_f is None:  # from u = 1 (s = 0): extrapolate the integrand flat
                acc += 2 * self.w * f[i] * (prev_u - U[i])
            else:
                acc += self.w * (f[i] + prev_f) * (prev_u - U[i])
            prev_u, prev_f = U[i], f[i]
            out[i] = self.sigma_plus + acc
        return out

    def orbit(self, z):
        """The stopping step's orbit at the nodes, sorted by ``s``."""
        from .orbit import evaluate_orbit

        o = self.order
        v, dv, _ = self.speed(z)
        return evaluate_orbit(
            self.r,
            self.qN[o],
            self.h[o],
            self.dh[o],
            self.ddh[o],
            v[o],
            dv[o],
            self.momentum(z),
        )

    def constraints(self, z) -> np.ndarray:
        """``>= 0`` feasible: friction, normal force, torque limits, and the
        motors' envelopes with :attr:`reserve` of the stall torque kept free
        (and the disc-speed limit of the description)."""
        from .constraints import (
            FORCE_FLOOR,
            FRICTION_MARGIN,
            NORMAL_FORCE_FRACTION,
            envelope_margins,
        )

        r = self.r
        env = r.params.environment
        o = self.orbit(z)
        fn = o.grf[:, 1]
        mg = r.total_mass * env.gravity
        c = [FRICTION_MARGIN * env.friction - np.abs(o.grf[:, 0]) / np.maximum(fn, FORCE_FLOOR)]
        c.append(fn / mg - NORMAL_FORCE_FRACTION)
        c.append(bezier_eval(_c_points(z), np.linspace(0, 1, 41)) - C_MIN)
        names = list(r.coordinates[:-1])
        lim = torque_limits(r)
        if not self.envelope:  # the motors as bare torque bounds (the comparison)
            lim = {k: float(m.stall_torque) for k, m in (r.params.motors or {}).items()} | lim
        for k, v in lim.items():
            c.append(1.0 - np.abs(o.u[:, names.index(k)]) / v)
        if self.envelope:
            c.append(envelope_margins(r, o.u, o.dq, o.ddq, reserve=self.reserve))
        return np.concatenate([np.atleast_1d(a) for a in c])

    def disc_scale(self) -> float:
        """The disc speed of the gait's own step [rad/s] (the objective's unit)."""
        return max(float(self.g.info.get("max_abs_dq_d") or 0.0), 1.0)

    def solve(self):
        """``(z, peak, result)``: SLSQP from ``c = 1`` on the epigraph
        ``(z, t)``: minimize ``t / scale + C_SMOOTH int (c - 1)^2`` with
        ``t >= |dq_d|`` along the step (see the module docstring)."""
        from scipy.optimize import minimize

        sq = np.linspace(0, 1, 41)
        scale = self.disc_scale()

        def obj(v):
            return float(
                v[-1] / scale + C_SMOOTH * np.mean((bezier_eval(_c_points(v[:-1]), sq) - 1) ** 2)
            )

        def cons(v):
            z, t = v[:-1], v[-1]
            o = self.orbit(z)
            return np.r_[self.constraints(z), (t - np.abs(o.dq[:, 0])) / scale]

        z0 = np.ones(C_DEGREE)
        t0 = float(np.abs(self.orbit(z0).dq[:, 0]).max())
        res = minimize(
            obj,
            np.r_[z0, t0],
            method="SLSQP",
            bounds=[(C_MIN, 8.0)] * C_DEGREE + [(0.0, None)],
            constraints=[{"type": "ineq", "fun": cons}],
            options={"maxiter": 400, "ftol": 1e-10},
        )
        return res.x[:-1], float(res.x[-1]), res


def torque_limits(robot) -> dict:
    """The description's torque limits ``limits.torque`` [N m] the stopping
    step keeps (the motors' stall torques are in their envelopes:
    :func:`~discwalker.gait.constraints.envelope_margins`)."""
    lim = robot.params.limits
    return {} if lim is None else {k: float(v) for k, v in lim.torque.items()}


def stop_speed_points(speed, c_points) -> np.ndarray:
    """Bezier points (degree ``2 (K + len(c) - 1) + 1``) of ``W(s) = V(s)^2
    c(s)^2 (1 - s)``: exact (the polynomial interpolated at as many
    Chebyshev nodes as its degree plus one)."""
    speed = np.asarray(speed, dtype=float)
    deg = 2 * (speed.size - 1 + len(c_points) - 1) + 1
    s = 0.5 - 0.5 * np.cos(np.pi * (np.arange(deg + 1) + 0.5) / (deg + 1))
    W = (bezier_eval(speed, s) * bezier_eval(c_points, s)) ** 2 * (1.0 - s)
    pts = np.linalg.solve(bernstein(deg, s), W)
    pts[-1] = 0.0  # W(1) = 0 exactly (the solve gives it to round-off)
    return pts


def stopping_gait(robot, gait: Gait, reserve: float = MOTOR_RESERVE, envelope: bool = True) -> Gait:
    """The stopping step of ``gait`` on ``robot`` (see the module docstring).
    Raises :class:`~discwalker.errors.DesignError` when no ``c`` keeps the
    step within the friction cone and the torque limits."""
    if gait.speed_form != "V":
        raise DesignError("a stopping step stops a walking gait, not another stopping step")
    from .constraints import envelope_margins, envelope_message

    gait.check_robot(robot)
    prob = StopProblem(robot, gait, reserve=reserve, envelope=envelope)
    z, peak, res = prob.solve()
    worst = float(prob.constraints(z).min())
    if not worst >= -1e-6:
        raise DesignError(
            f"no stopping step from {gait.info.get('speed', float('nan')):.3g} m/s stays inside "
            f"the robot's friction cone, torque limits and motors with {reserve:.0%} of "
            f"their stall torques in reserve (worst constraint {worst:.3g}; SLSQP: "
            f"{res.message})"
        )
    cp = _c_points(z)
    W = stop_speed_points(gait.speed, cp)
    w = gait.width
    # period = 2 w int_0^1 du / (V c) (regular in u = sqrt(1 - s))
    period = float(2 * w * prob.wu @ (1.0 / (prob.V * bezier_eval(cp, prob.s))))
    o = prob.orbit(z)
    margins = envelope_margins(robot, o.u, o.dq, o.ddq)  # without the reserve
    length = float(gait.info.get("step_length", np.nan))
    info = {
        "stopping_step": True,
        "stops": gait.to_dict()["content_digest"],
        "speed_factor": cp.tolist(),
        "sigma_plus": prob.sigma_plus,
        "sigma_end": float(prob.momentum_gap(z)),
        "end_dq_d": float(o.dq[-1, 0]),
        "max_abs_dq_d": float(np.abs(o.dq[:, 0]).max()),
        "period": period,
        "step_length": length,
        "speed": length * np.cos(robot.slope) / period,
        "landing_deceleration": float((gait.speed[-1] * cp[-1]) ** 2 / (2 * w)),
        "required_friction": float(np.max(np.abs(o.grf[:, 0]) / o.grf[:, 1])),
        "max_torque": np.abs(o.u).max(axis=0).tolist(),
        "max_abs_disc_speed": float(np.abs(o.disc_speed).max()) if robot.has_disc else None,
        "rest_fraction": REST_FRACTION,
        "motor_reserve": reserve if robot.params.motors and envelope else None,
        "envelope_margin": None if not margins else float(min(margins)),
        "envelope_breach": envelope_message(robot, o.u, o.dq, o.ddq) or None,
    }
    return Gait(
        gait.robot_name,
        gait.robot_params,
        gait.coordinates,
        gait.q_plus,
        gait.q_minus,
        gait.shape,
        W,
        gait.sigma_plus,
        gait.momentum,
        None,
        None,
        period,
        gait.mean_disc_speed,
        info=info,
        settings={"margin": gait.margin, "stopping_step": True},
        speed_form="V^2",
    )
