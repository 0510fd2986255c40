"""Gait design: impact-invariant ``h_r_ref``, ``V`` and ``S`` (paper, sec. 3).

The paper's procedure "Finding a periodic step", made a solver.

**Conditions** (derived in ``docs/gait-design.md``).  Let ``q^- =
(0, h(q_N^-), q_N^-)`` be the end configuration (swing foot on the ground
ahead) and write the impact in the paper's coordinates
``omega = (sigma_N, dq_r, dq_N)`` as

    Delta_omega(q^-) = [[1, a^T], [0, M]]      (first column e_1: q_d cyclic).

1. Shape (configuration): ``(h(q_N^+), q_N^+) = Delta_q (h(q_N^-), q_N^-)``.
2. Shape (slopes): on ``W``, ``dq_r = h' dq_N``, so with
   ``(v_r, v_N) = M (h'(q_N^-), 1)`` the impact keeps ``W`` invariant iff
   ``h'(q_N^+) = v_r / v_N``; then ``dq_N^+ = delta dq_N^-`` with
   ``delta = v_N`` and ``sigma^+ - sigma^- = kappa dq_N^-`` with
   ``kappa = a . (h'(q_N^-), 1)``.
3. Speed: ``V(q_N^+) = delta V(q_N^-)``.
4. Momentum: ``S(q_N^-) - S(q_N^+) = int k_2 / V dq_N = -kappa V(q_N^-)``.
   Writing ``V = lambda v`` with a shape ``v`` (``v(q_N^-) = 1``) this fixes
   ``lambda^2 = I[v] / (-kappa)``, ``I[v] = int k_2(0, q_N) / v dq_N``: a
   gait exists only if the net gravity impulse ``I[v]`` has the sign of
   ``-kappa`` (the momentum the impact removes must be given back by gravity).
5. ``sigma_plus = S(q_N^+)`` is free: it sets the disc's mean speed (the disc
   absorbs ``S`` minus the links' momentum).

**Search.**  The free parameters are the end slopes ``h'(q_N^-)``, the
interior Bezier control points of ``h_r_ref`` and of the speed shape ``v``;
SLSQP minimizes the nominal actuator effort ``int |u|^2 dt`` (or the peak
torque) subject to ``lambda^2 > 0``, positive ``v``, swing-foot clearance
outside the midstance band, positive normal force, the robot's friction
cone, trailing-foot lift-off and, optionally, a target walking speed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from ..dynamics.robot import Robot
from ..errors import DesignError, InputError
from ..impact.plastic import delta_omega, impact_map, relabel_matrix
from .functions import PiecewiseCheb, bezier_eval, cheb_antiderivative, cheb_fit
from .gait import Gait

OBJECTIVES = ("effort", "peak")
#: the leg slope at landing stays this far below 2 (the slope at which the swing
#: foot would graze the ground tangentially): a clear downward approach, so that
#: small shape errors still end the step
LANDING_MARGIN = 0.5


@dataclass(frozen=True)
class DesignSettings:
    """What to design.

    ``step_angle`` [rad]: half the angle between the legs at impact, measured
    about the slope normal (step length ``2 l sin(step_angle)``).
    ``mean_disc_speed`` [rad/s]: time average over a step of the disc's
    absolute angular velocity.  ``deg_h``/``deg_v``: Bezier degrees of the
    shape and of ``V``.  ``objective``: ``"effort"`` (``int |u|^2 dt``) or
    ``"peak"`` (largest torque).  ``speed`` [m/s]: optional target walking
    speed.  ``clearance`` [m]: swing-foot height required away from the ends
    and outside the midstance band ``scuff_band`` [m] (defaults 0.5 % and 10 %
    of the leg: rigid legs without knees clear the ground only by swinging
    ahead of the mirror position, so large clearances force violent swings).
    ``min_speed_ratio``: lower bound of the interior control points of ``V``
    relative to ``V(q_N^-)``.  ``torso_angle`` [rad]: torso lean from the vertical at impact
    (robots with a torso).  ``extension`` [rad]: width of the pieces that
    continue ``S`` beyond the step.
    """

    step_angle: float
    mean_disc_speed: float = 0.0
    deg_h: int = 6
    deg_v: int = 4
    objective: str = "effort"
    speed: float | None = None
    clearance: float | None = None
    scuff_band: float | None = None
    torso_angle: float = 0.0
    extension: float = 0.35
    min_speed_ratio: float = 0.3
    n_eval: int = 64
    max_iter: int = 200

    def check(self) -> None:
        """Raise :class:`~discwalker.errors.InputError` for out-of-range settings."""
        if not (np.isfinite(self.step_angle) and 0.01 < self.step_angle < 0.7):
            raise InputError(
                f"step angle = {np.degrees(self.step_angle):g} deg: must be between "
                f"{np.degrees(0.01):.2g} and {np.degrees(0.7):.3g} deg"
            )
        if not (3 <= self.deg_h <= 12):
            raise InputError(f"deg_h = {self.deg_h}: must be between 3 and 12")
        if not (1 <= self.deg_v <= 10):
            raise InputError(f"deg_v = {self.deg_v}: must be between 1 and 10")
        if self.objective not in OBJECTIVES:
            raise InputError(f"objective = {self.objective!r}: allowed {', '.join(OBJECTIVES)}")
        if self.speed is not None and not self.speed > 0:
            raise InputError(f"speed = {self.speed}: must be > 0 m/s")
        if not np.isfinite(self.mean_disc_speed):
            raise InputError(f"mean disc speed = {self.mean_disc_speed}: must be finite")


class _Problem:
    """Evaluates a candidate design on a Gauss-Legendre grid of ``q_N``."""

    def __init__(self, robot: Robot, st: DesignSettings):
        self.r = robot
        self.st = st
        self.nr = robot.n_shape
        self.rs = robot.shape_slice
        self.n = robot.n
        L = robot.params.leg.length
        self.clear = 0.005 * L if st.clearance is None else st.clearance
        self.band = 0.1 * L if st.scuff_band is None else st.scuff_band
        s, a = robot.slope, st.step_angle
        self.q_minus = s + a
        hm = [2 * a]
        if robot.n_shape > 1:  # torso: q_t = q_N - theta_torso
            hm.append(self.q_minus - st.torso_angle)
        self.h_minus = np.array(hm)
        qm = np.zeros(self.n)
        qm[self.rs] = self.h_minus
        qm[-1] = self.q_minus
        self.qm_full = qm
        qp = relabel_matrix(robot) @ qm
        self.q_plus = float(qp[-1])
        self.h_plus = qp[self.rs]
        if not abs(robot.swing_foot_height(qm)) < 1e-12:
            raise DesignError("internal: end configuration is not on the ground")
        W = delta_omega(robot, qm)
        self.W_a = W[0, 1:]
        self.W_M = W[1:, 1:]
        self.w = self.q_minus - self.q_plus
        x, wts = np.polynomial.legendre.leggauss(st.n_eval)
        self.qs = self.q_plus + (x + 1) * self.w / 2
        self.wq = wts * self.w / 2
        self.ss = (self.qs - self.q_plus) / self.w
        # cumulative-integration matrix on the grid (Chebyshev-free: exact for
        # polynomials of degree < n_eval via the Legendre-Vandermonde system)
        V = np.polynomial.legendre.legvander(x, st.n_eval - 1)
        Vi = np.linalg.inv(V)
        integ = np.zeros((st.n_eval, st.n_eval))
        for k in range(st.n_eval):
            c = np.zeros(st.n_eval)
            c[k] = 1
            ci = np.polynomial.legendre.legint(c, lbnd=-1)
            integ[:, k] = np.polynomial.legendre.legval(x, ci)
        self.cum = integ @ Vi * self.w / 2
        # interior points: at the ends the foot is on the ground by construction
        self.s_uniform = np.linspace(0.0, 1.0, 163)[1:-1]
        M, K = st.deg_h, st.deg_v
        self.nz_h = self.nr * (M - 2)
        self.nz_v = K - 1

    # ---- parametrization -----------------------------------------------------
    def impact_slopes(self, dh_minus):
        vr_vN = self.W_M @ np.r_[dh_minus, 1.0]
        vN = vr_vN[-1]
        return vr_vN[:-1] / vN, vN, float(self.W_a @ np.r_[dh_minus, 1.0])

    def unpack(self, z):
        M = self.st.deg_h
        nr = self.nr
        dh_minus = z[:nr]
        inner = z[nr : nr + nr * (M - 3)].reshape(nr, M - 3)
        vin = z[self.nz_h : self.nz_h + self.nz_v]
        dh_plus, delta, kappa = self.impact_slopes(dh_minus)
        ctrl = np.empty((nr, M + 1))
        for j in range(nr):
            ctrl[j, 0] = self.h_plus[j]
            ctrl[j, 1] = self.h_plus[j] + dh_plus[j] * self.w / M
            ctrl[j, M - 1] = self.h_minus[j] - dh_minus[j] * self.w / M
            ctrl[j, M] = self.h_minus[j]
            ctrl[j, 2 : M - 1] = inner[j]
        vshape = np.r_[delta, vin, 1.0]
        return ctrl, vshape, delta, kappa

    def initial(self, landing: float = 1.0, v_hi: float = 1.6, v_lo: float = 0.8):
        """Start: the leg angle follows a smooth S-curve through midstance
        (steeper than the straight line there, so the swing foot clears the
        ground), landing slope 1 per rad (< 2: the foot comes down onto the
        ground), other shape coordinates on straight lines; the speed shape
        is fast early and slow late (weights the forward-leaning part of the
        step, where gravity gives momentum back)."""
        M, K, nr = self.st.deg_h, self.st.deg_v, self.nr
        z = [landing] + [0.0] * (nr - 1)
        k = np.arange(2, M - 1) / M
        for j in range(nr):
            a, b = self.h_plus[j], self.h_minus[j]
            if j == 0:
                z += list(a + (b - a) * k**2 * (3 - 2 * k))
            else:
                z += list(a + (b - a) * k)
        z += list(np.linspace(v_hi, v_lo, K - 1)) if K > 1 else []
        return np.array(z, dtype=float)

    # ---- the nominal orbit on the grid -----------------------------------------
    def orbit(self, z, sigma_plus=0.0, qs=None):
        """All nominal quantities along the step for parameters ``z``."""
        r, n = self.r, self.n
        ctrl, vshape, delta, kappa = self.unpack(z)
        qs = self.qs if qs is None else qs
        ss = (qs - self.q_plus) / self.w
        h = np.array([bezier_eval(c, ss) for c in ctrl]).T
        dh = np.array([bezier_eval(c, ss, 1) for c in ctrl]).T / self.w
        ddh = np.array([bezier_eval(c, ss, 2) for c in ctrl]).T / self.w**2
        v = bezier_eval(vshape, ss)
        dv = bezier_eval(vshape, ss, 1) / self.w
        N = qs.size
        Q = np.zeros((N, n))
        Q[:, self.rs] = h
        Q[:, -1] = qs
        K = r.kernels
        k2 = np.empty(N)
        G = np.empty(n)
        for i in range(N):
            K.gravity_vector(Q[i], r.p, G)
            k2[i] = -G[-1]
        return dict(
            ctrl=ctrl,
            vshape=vshape,
            delta=delta,
            kappa=kappa,
            q=Q,
            h=h,
            dh=dh,
            ddh=ddh,
            v=v,
            dv=dv,
            k2=k2,
            qs=qs,
        )

    def evaluate(self, z):
        """Memoized :meth:`_evaluate` (SLSQP asks for objective and constraints
        at the same points)."""
        return self._memo("evaluate", z, self._evaluate)

    def _memo(self, kind, z, fn):
        key = (kind, np.asarray(z, dtype=float).tobytes())
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = fn(z)
        return cache[key]

    def _evaluate(self, z):
        """Constraint values (>= 0 feasible) and the objective for ``z``."""
        o = self.orbit(z)
        r, n = self.r, self.n
        I = float(self.wq @ (o["k2"] / o["v"]))
        lam2 = I / (-o["kappa"]) if o["kappa"] != 0 else -1.0
        out = {"lam2": lam2, "I": I, "delta": o["delta"], "kappa": o["kappa"]}
        # an infeasible lambda^2 <= 0 still gets an orbit (with |lambda^2|) so
        # that every constraint stays a continuous function of z
        lam = np.sqrt(max(abs(lam2), 1e-8))
        V = lam * o["v"]
        dV = lam * o["dv"]
        N = V.size
        dq = np.zeros((N, n))
        dq[:, self.rs] = o["dh"] * V[:, None]
        dq[:, -1] = V
        ddq = np.zeros((N, n))
        ddq[:, self.rs] = o["ddh"] * V[:, None] ** 2 + o["dh"] * (dV * V)[:, None]
        ddq[:, -1] = dV * V
        Sdot = o["k2"] / V  # dS/dq_N
        S0 = self.cum @ Sdot  # S - sigma_plus
        K = r.kernels
        Q = np.ascontiguousarray(o["q"])
        u = np.empty((N, n - 1))
        grf = np.empty((N, 2))
        K.orbit_inverse_dynamics(Q, dq, ddq, np.ascontiguousarray(S0), r.p, u, grf)
        foot = np.empty((N, 2))
        K.swing_foot_batch(Q, r.p, foot)
        height, ahead = foot[:, 0], foot[:, 1]
        dqd = dq[:, 0]
        out.update(
            lam=lam,
            V=V,
            dV=dV,
            dq=dq,
            ddq=ddq,
            u=u,
            S0=S0,
            height=height,
            ahead=ahead,
            grf=grf,
            dq_d=dqd,
        )
        out["effort"] = float(self.wq @ ((u**2).sum(axis=1) / V))
        out["peak"] = float(np.abs(u).max())
        out["period"] = float(self.wq @ (1.0 / V))
        return out, o

    def clearance_profile(self, ahead):
        """Required clearance as a fraction of ``clearance``: 0 inside the
        midstance band, 1 away from it, back to 0 where the foot leaves or
        reaches the ground (smooth, so the constraints are continuous)."""
        d = np.abs(ahead)
        ell = 2 * self.r.params.leg.length * np.sin(self.st.step_angle)
        return _smoothstep((d - self.band) / (0.5 * self.band)) * _smoothstep(
            (ell - d) / (0.25 * ell)
        )

    def swing_foot(self, z):
        """Swing-foot (height, distance ahead) on a uniform grid of the step."""
        ctrl, _, _, _ = self.unpack(z)
        ss = self.s_uniform
        Q = np.zeros((ss.size, self.n))
        Q[:, self.rs] = np.array([bezier_eval(c, ss) for c in ctrl]).T
        Q[:, -1] = self.q_plus + ss * self.w
        out = np.empty((ss.size, 2))
        self.r.kernels.swing_foot_batch(Q, self.r.p, out)
        return out[:, 0], out[:, 1]

    def constraints(self, z):
        """Memoized constraint vector (>= 0 feasible) for SLSQP."""
        return self._memo("constraints", z, self._constraints)

    def _constraints(self, z):
        """Vector of inequality constraints (>= 0) for SLSQP."""
        e, _ = self.evaluate(z)
        c = [e["lam2"] - 1e-4, e["delta"] - 0.05]
        # a walking gait, not a creep: dq_N >= 0.08 sqrt(g / l) all along the step
        w0 = np.sqrt(self.r.params.environment.gravity / self.r.params.leg.length)
        c.append(float(e["V"].min()) / w0 - 0.08)
        # the swing foot comes down onto the ground at the end (the guard is a
        # downward crossing) and leaves it at the start: leg slopes < 2
        dh_plus, _, _ = self.impact_slopes(z[: self.nr])
        c += [(2.0 - z[0]) - LANDING_MARGIN, (2.0 - dh_plus[0]) - 0.05]
        height, ahead = self.swing_foot(z)
        c += list((height - self.clear * self.clearance_profile(ahead)) / self.r.params.leg.length)
        fn = e["grf"][:, 1]
        g_mtot = self.r.total_mass * self.r.params.environment.gravity
        c += list(fn / g_mtot - 0.05)
        # a 5 % margin: a nominal gait on the edge of the cone slips when perturbed
        mu = 0.95 * self.r.params.environment.friction
        c.append(mu - np.max(np.abs(e["grf"][:, 0]) / np.maximum(fn, 1e-9)))
        imp = self._impact_check(e, z)
        c += [imp["vtrail"], mu - imp["mu"]]
        return np.array(c)

    def _impact_check(self, e, z):
        qm = self.qm_full.copy()
        dqm = e["dq"][-1].copy()
        # the grid does not contain q_N^- itself: rebuild the end state exactly
        ctrl, vshape, delta, kappa = self.unpack(z)
        dh_minus = z[: self.nr]
        Vm = e["lam"] * vshape[-1]
        dqm[self.rs] = dh_minus * Vm
        dqm[-1] = Vm
        imp = impact_map(self.r, qm, dqm)
        mu_imp = abs(imp.impulse_tn[0]) / max(imp.impulse_tn[1], 1e-12)
        return {"vtrail": imp.trailing_normal_velocity, "mu": mu_imp, "impact": imp}

    def objective(self, z):
        e, _ = self.evaluate(z)
        f = e[self.st.objective]
        if self.st.objective == "effort":
            f = f / (self.r.total_mass * self.r.params.environment.gravity) ** 2
        return f


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _fail_message(prob: _Problem, e: dict, st: DesignSettings) -> str:
    a = np.degrees(st.step_angle)
    if e["delta"] <= 0.05:
        return (
            f"the impact reverses or stops q_N (speed ratio {e['delta']:.3g}) at step angle "
            f"{a:g} deg: no forward gait; try a shorter step"
        )
    if e["lam2"] <= 0:
        sign = "negative" if -e["kappa"] > 0 else "positive"
        return (
            f"the net gravity impulse over the step is {sign} ({e['I']:.3g} kg m^2/s per "
            f"unit speed) while the impact changes the momentum by {e['kappa']:.3g} per "
            f"rad/s: no positive V can make the momentum periodic at step angle {a:g} deg; "
            "try a shorter step, a downhill slope or more freedom in V (--deg-v)"
        )
    return ""


def design_gait(robot: Robot, settings: DesignSettings | None = None, **kwargs) -> Gait:
    """Design the nominal gait of ``robot`` (a robot with a disc).

    ``settings`` or keyword arguments of :class:`DesignSettings`.  Raises
    :class:`~discwalker.errors.DesignError` naming the failed condition.
    """
    if not robot.has_disc:
        raise InputError(
            f"robot {robot.name!r} has no disc: the paper's gait design needs the disc to "
            "absorb the momentum (use 'discwalker passive' for passive walkers)"
        )
    st = settings or DesignSettings(**kwargs)
    st.check()
    prob = _Problem(robot, st)
    z0 = prob.initial()
    bounds = [(-20.0, 20.0)] * prob.nr + [(-3.0, 3.0)] * (prob.nz_h - prob.nr)
    bounds += [(st.min_speed_ratio, 20.0)] * prob.nz_v
    cons = [{"type": "ineq", "fun": prob.constraints}]
    if st.speed is not None:
        ell = 2 * robot.params.leg.length * np.sin(st.step_angle)

        def speed_gap(z):
            e, _ = prob.evaluate(z)
            return (ell / e["period"] - st.speed) / st.speed

        cons.append({"type": "eq", "fun": speed_gap})

    def feasible(v):
        ok = prob.constraints(v).min() >= -1e-6
        return ok and (st.speed is None or abs(cons[1]["fun"](v)) <= 1e-4)

    def phase1(guess):
        """A feasible point near ``guess``: its projection onto the constraints
        (minimize |z - guess|^2 subject to c(z) >= 0); failing that, maximize
        the smallest constraint margin t (epigraph form: c(z) >= t)."""
        if prob.constraints(guess).min() >= -1e-12:
            return guess, None
        rp = minimize(
            lambda v: float(np.sum((v - guess) ** 2)),
            guess,
            method="SLSQP",
            bounds=bounds,
            constraints=[{"type": "ineq", "fun": prob.constraints}],
            options={"maxiter": 200, "ftol": 1e-12},
        )
        if prob.constraints(rp.x).min() >= -1e-12:
            return rp.x, rp
        zt = np.r_[guess, prob.constraints(guess).min()]
        r1 = minimize(
            lambda v: -v[-1],
            zt,
            method="SLSQP",
            bounds=bounds + [(-10.0, 1e-3)],
            constraints=[{"type": "ineq", "fun": lambda v: prob.constraints(v[:-1]) - v[-1]}],
            options={"maxiter": 200, "ftol": 1e-12},
        )
        return r1.x[:-1], r1

    def phase2(start):
        return minimize(
            prob.objective,
            start,
            method="SLSQP",
            bounds=bounds,
            constraints=cons,
            options={"maxiter": st.max_iter, "ftol": 1e-10},
        )

    # a few starting guesses; from each: phase 1 then phase 2, or phase 2 directly
    starts = [
        z0,
        prob.initial(0.9, 0.8, 0.3),
        prob.initial(0.5),
        prob.initial(1.5),
        prob.initial(1.0, 2.5, 0.5),
        prob.initial(0.5, 1.2, 1.0),
        prob.initial(1.0, 1.0, 0.3),
    ]
    # multi-start: keep the better of the first two feasible designs (SLSQP finds
    # local optima; the first feasible one alone depends on the order of the guesses)
    found = []
    res = None
    for guess in starts:
        zf, res = phase1(guess)
        if prob.constraints(zf).min() >= -1e-12:
            res = phase2(zf)
            found.append(res.x if feasible(res.x) else zf)  # SLSQP may wander: zf walks
        else:
            res = phase2(guess)
            if feasible(res.x):
                found.append(res.x)
        if len(found) == 2:
            break
    z = min(found, key=prob.objective) if found else res.x
    e, o = prob.evaluate(z)
    msg = _fail_message(prob, e, st)
    if msg:
        raise DesignError(msg)
    c = prob.constraints(z)
    if c.min() < -1e-6:
        raise DesignError(_constraint_message(prob, z, st, res))
    if st.speed is not None and abs(cons[1]["fun"](z)) > 1e-4:
        raise DesignError(
            f"no gait walks at {st.speed:g} m/s with step angle "
            f"{np.degrees(st.step_angle):g} deg within the constraints (SLSQP: {res.message})"
        )
    try:
        return _build_gait(robot, prob, z, st)
    except ArithmeticError as exc:
        raise DesignError(
            f"the designed references cannot be represented accurately ({exc}); try another "
            "step angle or lower Bezier degrees"
        ) from None


def _constraint_message(prob, z, st, res) -> str:
    e, _ = prob.evaluate(z)
    r = prob.r
    parts = []
    height, ahead = prob.swing_foot(z)
    if np.any(height < prob.clear * prob.clearance_profile(ahead) - 1e-9):
        parts.append(
            f"the swing foot cannot keep {prob.clear * 100:.3g} cm of clearance away "
            "from midstance (try a smaller --clearance or a longer step)"
        )
    mu = r.params.environment.friction
    fn = e["grf"][:, 1]
    req = float(np.max(np.abs(e["grf"][:, 0]) / np.maximum(fn, 1e-9)))
    if req > mu or fn.min() <= 0:
        parts.append(
            f"the gait needs a friction coefficient {req:.3g} > the robot's {mu:g} "
            "or a negative normal force"
        )
    imp = prob._impact_check(e, z)
    if imp["vtrail"] < 0:
        parts.append("the trailing foot would not lift off at impact")
    if imp["mu"] > mu:
        parts.append(f"the impact impulse needs friction {imp['mu']:.3g} > {mu:g}")
    detail = "; ".join(parts) or f"the optimizer stopped: {res.message}"
    return (
        f"no gait satisfies the constraints at step angle {np.degrees(st.step_angle):g} "
        f"deg: {detail}"
    )


def _build_gait(robot: Robot, prob: _Problem, z, st: DesignSettings) -> Gait:
    """Accurate references (Chebyshev), the momentum offset and diagnostics."""
    ctrl, vshape, delta, kappa = prob.unpack(z)
    e, _ = prob.evaluate(z)
    lam = e["lam"]
    speed = lam * vshape
    qp, qm = prob.q_plus, prob.q_minus
    n = robot.n
    w = qm - qp
    margin = _continuation_margin(speed)
    ext = {"margin": margin}
    E = max(1.5 * margin * w, min(st.extension, 1.5 * w))  # extension width, scaled to the step
    a_lo, a_hi = qp - margin * w, qm + margin * w  # references analytic on [a_lo, a_hi]
    stub = PiecewiseCheb((cheb_fit(lambda x: 0 * x, qp, qm),))

    def provisional(speed):  # a gait with S = 0, to evaluate the extensions consistently
        return Gait(
            robot.name,
            robot.params.to_dict(),
            robot.coordinates,
            qp,
            qm,
            ctrl,
            speed,
            0.0,
            stub,
            None,
            None,
            0.0,
            0.0,
            settings=ext,
        )

    def sdot(g, x):
        h, _, _ = g.shape_ref(x)
        V, _ = g.V(x)
        Q = np.zeros((x.size, n))
        Q[:, robot.shape_slice] = h
        Q[:, -1] = x
        G = np.empty(n)
        out = np.empty(x.size)
        for i in range(x.size):
            robot.kernels.gravity_vector(Q[i], robot.p, G)
            out[i] = -G[-1] / V[i]
        return out

    def momentum_pieces(g):
        f = lambda x: sdot(g, x)  # noqa: E731
        mid = cheb_antiderivative(cheb_fit(f, a_lo, a_hi), qp, 0.0)
        lo = cheb_antiderivative(cheb_fit(f, qp - E, a_lo), a_lo, float(mid(a_lo)))
        hi = cheb_antiderivative(cheb_fit(f, a_hi, qm + E), a_hi, float(mid(a_hi)))
        return PiecewiseCheb((lo, mid, hi))

    dS = float(momentum_pieces(provisional(speed))(qm)[0])  # S(q-) - S(q+) = -kappa V(q-)
    if abs(dS - (-kappa * speed[-1])) > 1e-6 * (1 + abs(dS)):
        raise DesignError(
            f"internal: momentum periodicity not met accurately ({dS:.6g} vs "
            f"{-kappa * speed[-1]:.6g}); raise n_eval"
        )
    # refine lambda so the Chebyshev-accurate momentum condition holds to 1e-13:
    # S scales as 1/lambda, so lambda_new^2 = lambda^2 * dS / (-kappa V(q-))
    speed = speed * np.sqrt(dS / (-kappa * speed[-1]))
    g0 = provisional(speed)
    momentum0 = momentum_pieces(g0)
    # mean absolute disc speed over a step with sigma_plus = 0, then shift
    T_piece = cheb_fit(lambda x: 1.0 / g0.V(x)[0], qp, qm)
    period = float(cheb_antiderivative(T_piece, qp, 0.0)(qm))
    drow = robot.disc_row()

    def disc_speed(x, sigma_plus):
        h, dh, _ = g0.shape_ref(x)
        V, _ = g0.V(x)
        S = momentum0(x) + sigma_plus
        Dm = np.empty((n, n))
        out = np.empty(x.size)
        for i in range(x.size):
            q = np.zeros(n)
            q[robot.shape_slice] = h[i]
            q[-1] = x[i]
            robot.kernels.mass_matrix(q, robot.p, Dm)
            dq = np.zeros(n)
            dq[robot.shape_slice] = dh[i] * V[i]
            dq[-1] = V[i]
            dq[0] = (S[i] - Dm[-1, 1:] @ dq[1:]) / Dm[-1, 0]
            out[i] = drow @ dq
        return out

    Dm = robot.mass_matrix(prob.qm_full)
    coef = drow[0] / Dm[-1, 0]  # d(disc speed)/d(sigma_plus)
    w0 = cheb_fit(lambda x: disc_speed(x, 0.0) / g0.V(x)[0], qp, qm)
    mean0 = float(cheb_antiderivative(w0, qp, 0.0)(qm)) / period
    sigma_plus = (st.mean_disc_speed - mean0) / coef
    momentum = PiecewiseCheb(
        tuple(
            type(p)(p.a, p.b, p.coef + np.r_[sigma_plus, np.zeros(p.coef.size - 1)])
            for p in momentum0.pieces
        )
    )
    g1 = replace(
        g0,
        sigma_plus=sigma_plus,
        momentum=momentum,
        period=period,
        mean_disc_speed=st.mean_disc_speed,
    )
    disc_ref = _disc_reference(robot, g1, (qp - E, a_lo, a_hi, qm + E))
    time_ref = _time_reference(g1, E)
    info = _diagnostics(robot, g1, prob, st, kappa, delta)
    return replace(
        g1,
        disc_reference=disc_ref,
        time_reference=time_ref,
        info=info,
        settings={**asdict(st), **ext},
    )


def nominal_velocity(robot: Robot, gait: Gait, qN):
    """Nominal ``(q, dq)`` on the orbit at each ``q_N`` (``q_d = h_d(q_N)`` if the
    gait has a disc reference, else 0; ``dq_d`` from ``sigma_N = S``)."""
    qN = np.atleast_1d(np.asarray(qN, dtype=float))
    n = robot.n
    h, dh, _ = gait.shape_ref(qN)
    V, _ = gait.V(qN)
    S = gait.momentum(qN)
    Q = np.zeros((qN.size, n))
    DQ = np.zeros((qN.size, n))
    Dm = np.empty((n, n))
    hd = gait.disc_reference(qN) if gait.disc_reference is not None else np.zeros(qN.size)
    for i in range(qN.size):
        Q[i, robot.shape_slice] = h[i]
        Q[i, -1] = qN[i]
        Q[i, 0] = hd[i]
        robot.kernels.mass_matrix(Q[i], robot.p, Dm)
        DQ[i, robot.shape_slice] = dh[i] * V[i]
        DQ[i, -1] = V[i]
        DQ[i, 0] = (S[i] - Dm[-1, 1:] @ DQ[i, 1:]) / Dm[-1, 0]
    return Q, DQ


def _disc_reference(robot: Robot, gait: Gait, breaks):
    """Nominal relative disc angle ``h_d(q_N)`` with ``h_d(q_plus) = 0``;
    periodic under relabeling only when the mean disc speed is 0.
    ``breaks = (a, b, c, d)``: pieces [a, b], [b, c] (analytic), [c, d]."""
    a, b, c, d = breaks

    def rate(x):  # dq_d / dq_N along the orbit
        _, DQ = nominal_velocity(robot, _without_disc_ref(gait), x)
        return DQ[:, 0] / gait.V(x)[0]

    mid = cheb_antiderivative(cheb_fit(rate, b, c), gait.q_plus, 0.0)
    lo = cheb_antiderivative(cheb_fit(rate, a, b), b, float(mid(b)))
    hi = cheb_antiderivative(cheb_fit(rate, c, d), c, float(mid(c)))
    return PiecewiseCheb((lo, mid, hi))


def _continuation_margin(speed, start: float = 0.25) -> float:
    """Largest margin ``m <= start`` (halving) over which the continued Bezier
    speed stays above half its smallest nominal value."""
    vmin = bezier_eval(speed, np.linspace(0, 1, 101)).min()
    m = start
    while m > 1e-3:
        s_ext = np.r_[np.linspace(-m, 0, 26), np.linspace(1, 1 + m, 26)]
        if bezier_eval(speed, s_ext).min() >= 0.5 * vmin:
            return m
        m /= 2
    return 0.0


def _without_disc_ref(gait: Gait) -> Gait:
    return replace(gait, disc_reference=None)


def _time_reference(gait: Gait, E: float):
    """Nominal ``q_N(tau)``, ``tau`` = time since the step began, by
    integrating ``dq_N/dt = V(q_N)`` from ``q_plus`` (rtol 1e-13).

    Pieces break where ``V`` changes its formula (the end of the step, the
    end of the continuation margin), so each is smooth; a piece that still
    cannot be fitted ends the reference there (beyond, C2 Taylor).
    """
    T = gait.period
    qp, qm = gait.q_plus, gait.q_minus
    q_margin = qm + gait.margin * gait.width

    def f(t, y):
        return [float(gait.V(y[0])[0][0])]

    def beyond(t, y):
        return y[0] - (qm + E)

    def past_margin(t, y):
        return y[0] - q_margin

    beyond.terminal = True
    sol = solve_ivp(
        f,
        (0.0, 3 * T),
        [qp],
        method="DOP853",
        rtol=1e-13,
        atol=1e-14,
        dense_output=True,
        events=[beyond, past_margin],
    )
    t_end = float(sol.t[-1])
    t_m = float(sol.t_events[1][0]) if len(sol.t_events[1]) else t_end
    breaks = [0.0, T] + [t for t in (t_m, t_end) if t > T * 1.0001]
    breaks = sorted(set(breaks))
    pieces = []
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        if b - a < 1e-9:
            continue
        try:
            pieces.append(cheb_fit(lambda t: sol.sol(t)[0], a, b, tol=1e-13))
        except ArithmeticError:
            if not pieces:
                raise
            break
    return PiecewiseCheb(tuple(pieces))


def _diagnostics(robot: Robot, gait: Gait, prob: _Problem, st: DesignSettings, kappa, delta):
    """What a researcher checks before trusting the design (fine grid)."""
    qs = np.linspace(gait.q_plus, gait.q_minus, 201)
    Q, DQ = nominal_velocity(robot, gait, qs)
    h, dh, ddh = gait.shape_ref(qs)
    V, dV = gait.V(qs)
    n = robot.n
    ddq = np.zeros((qs.size, n))
    ddq[:, robot.shape_slice] = ddh * V[:, None] ** 2 + dh * (dV * V)[:, None]
    ddq[:, -1] = dV * V
    u = np.empty((qs.size, n - 1))
    grf = np.empty((qs.size, 2))
    height = np.empty(qs.size)
    ahead = np.empty(qs.size)
    wdisc = np.empty(qs.size)
    for i in range(qs.size):
        D = robot.mass_matrix(Q[i])
        H = robot.bias(Q[i], DQ[i])
        ddq[i, 0] = -(H[-1] + D[-1, 1:] @ ddq[i, 1:]) / D[-1, 0]
        u[i] = (D @ ddq[i] + H)[:-1]
        grf[i] = robot.ground_reaction(Q[i], DQ[i], ddq[i])
        height[i] = robot.swing_foot_height(Q[i])
        ahead[i] = robot.swing_foot_ahead(Q[i])
        wdisc[i] = robot.disc_speed(Q[i], DQ[i])
    ell = 2 * robot.params.leg.length * np.sin(st.step_angle)
    outside = np.abs(ahead) > prob.band
    clear_mid = prob.clearance_profile(ahead) >= 1.0
    qm = prob.qm_full.copy()
    dqm = nominal_velocity(robot, gait, [gait.q_minus])[1][0]
    imp = impact_map(robot, qm, dqm)
    req_mu = float(
        max(np.max(np.abs(grf[:, 0]) / grf[:, 1]), abs(imp.impulse_tn[0]) / imp.impulse_tn[1])
    )
    S = gait.momentum(qs)
    return {
        "q_plus": gait.q_plus,
        "q_minus": gait.q_minus,
        "step_angle_deg": float(np.degrees(st.step_angle)),
        "sigma_plus": gait.sigma_plus,
        "period": gait.period,
        "step_length": float(ell),
        "speed": float(ell * np.cos(robot.slope) / gait.period),
        "mean_disc_speed": gait.mean_disc_speed,
        "speed_ratio_at_impact": float(delta),
        "momentum_jump_per_speed": float(kappa),
        "S_range": float(S.max() - S.min()),
        "max_torque": np.abs(u).max(axis=0).tolist(),
        "max_abs_disc_speed": float(np.abs(wdisc).max()),
        "max_abs_dq_d": float(np.abs(DQ[:, 0]).max()),
        "min_clearance": float(height[clear_mid].min()) if np.any(clear_mid) else 0.0,
        "min_clearance_outside_band": float(height[outside].min()),
        "max_scuff_depth": float(max(0.0, -height[~outside].min())) if np.any(~outside) else 0.0,
        "required_friction": req_mu,
        "min_normal_force": float(grf[:, 1].min()),
        "trailing_liftoff_velocity": float(imp.trailing_normal_velocity),
        "effort": float(np.trapezoid((u**2).sum(axis=1) / V, qs)),
        "V_range": [float(V.min()), float(V.max())],
        "series": {
            "q_N": qs.tolist(),
            "h_r": h.tolist(),
            "V": V.tolist(),
            "S": S.tolist(),
            "u": u.tolist(),
            "clearance": height.tolist(),
            "swing_ahead": ahead.tolist(),
            "disc_speed": wdisc.tolist(),
            "grf": grf.tolist(),
        },
    }
