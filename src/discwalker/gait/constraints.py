"""The design's inequality constraints (``>= 0`` feasible) and the failure
messages that name the condition a request could not meet.

Every margin is a named constant here (``docs/gait-design.md``, "Solver").
State layout ``q = (q_d, q_r..., q_N)``.  The functions take the
:class:`~discwalker.gait.problem.DesignProblem` (``prob``) and a candidate
``z``; the constraint vector is, in order:

1. ``lambda^2 >= LAMBDA2_MIN`` (a periodic momentum exists),
2. ``delta >= DELTA_MIN`` (the impact keeps ``q_N`` moving forward),
3. ``min V >= MIN_SPEED sqrt(g / l)`` (a walk, not a creep),
4. landing and take-off leg slopes below ``MAX_LEG_SLOPE`` (kneed legs:
   the swing foot's height falls at landing and rises at take-off at least
   as fast as a straight leg's at those margins, :func:`foot_approach`),
5. swing-foot clearance on the uniform grid (one entry per point),
6. normal force ``>= NORMAL_FORCE_FRACTION m_tot g`` (one entry per point),
7. the ground reaction inside ``FRICTION_MARGIN`` of the friction cone,
8. trailing-foot lift-off and the impact impulse inside the same cone,
9. kneed legs with knee limits: both knees inside them on the uniform grid
   (two entries per knee and point, in rad),
10. robots with torque limits: ``|u_i| <= limit_i`` on the Gauss grid (two
    entries per limited input and point, relative to the limit),
11. robots with motors or a disc-speed limit (:func:`envelope_margins`): each
    motor's envelope at the orbit's joint speed, its torque-speed line and
    its current limit (four entries per motor and point, relative to the
    stall torque; the torque includes the reflected rotor inertia's
    ``N^2 J ddq``), and ``|dq_d| <= limits.max_disc_speed`` (one entry per
    point); the disc's speed is the final gait's, after the momentum offset
    that sets the requested mean disc speed,
12. only with ``zd_slope_max`` (a gait for the HZD baseline): the slope of
    the restricted Poincare map of the HZD zero dynamics at most
    ``zd_slope_max`` (:func:`zero_dynamics_slope`).

Robots with straight legs, no torque limits and no motors (and no
``zd_slope_max``) get entries 1-8 only, as before the kneed design existed
(their designs are unchanged bit for bit).
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from ..impact.plastic import impact_map, relabel_matrix

#: lower bound of lambda^2 (V = lambda v): a strictly positive speed scale
LAMBDA2_MIN = 1e-4
#: an infeasible lambda^2 <= 0 still gets an orbit, from max(|lambda^2|, this),
#: so that every constraint stays a continuous function of z
LAMBDA2_FLOOR = 1e-8
#: smallest speed ratio dq_N^+ / dq_N^- at impact (below: the impact nearly
#: stops or reverses q_N)
DELTA_MIN = 0.05
#: a walking gait, not a creep: dq_N >= MIN_SPEED sqrt(g / l) all along the step
MIN_SPEED = 0.08
#: the leg slope dh_r/dq_N at which the swing foot would graze the ground
#: tangentially at the ends (the guard's own slope)
MAX_LEG_SLOPE = 2.0
#: the leg slope at landing stays this far below MAX_LEG_SLOPE: a clear downward
#: approach, so that small shape errors still end the step
LANDING_MARGIN = 0.5
#: the leg slope at take-off stays this far below MAX_LEG_SLOPE (the foot leaves
#: the ground upward at the start)
TAKEOFF_MARGIN = 0.05
#: smallest normal force, as a fraction of the robot's weight m_tot g
NORMAL_FORCE_FRACTION = 0.05
#: the ground reaction and the impact impulse stay inside this fraction of the
#: friction coefficient: a nominal gait on the edge of the cone slips when perturbed
FRICTION_MARGIN = 0.95
#: default swing-foot clearance required away from midstance, in leg lengths
DEFAULT_CLEARANCE = 0.005
#: default half width of the midstance band (scuffing ignored there), in leg lengths
DEFAULT_SCUFF_BAND = 0.1
#: default swing-foot clearance of a kneed leg, in leg lengths (the swing
#: knee bends to lift the foot: a real clearance, RABBIT's gaits lift it a few cm)
KNEED_CLEARANCE = 0.04
#: default midstance band of a kneed leg, in leg lengths (small: a bent swing
#: knee clears the ground at midstance too)
KNEED_SCUFF_BAND = 0.02
#: the clearance requirement ramps up over this fraction of the band outside it
BAND_RAMP = 0.5
#: ... and back down over this fraction of the step length before the feet meet
END_RAMP = 0.25
#: denominators of the friction ratios (a vanishing normal force or impulse)
FORCE_FLOOR = 1e-9
IMPULSE_FLOOR = 1e-12
#: a start is feasible (phase 1 done) when no constraint is below -FEASIBLE_TOL
FEASIBLE_TOL = 1e-12
#: a design is accepted when no constraint is below -ACCEPT_TOL ...
ACCEPT_TOL = 1e-6
#: ... and it meets a requested walking speed to this relative tolerance
SPEED_TOL = 1e-4
#: height [m] by which the swing foot may miss the clearance before the
#: failure message blames it
CLEARANCE_REPORT_TOL = 1e-9


def smoothstep(x):
    """``3 x^2 - 2 x^3`` on ``[0, 1]``, clipped to 0 and 1 outside (C1)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def clearance_profile(prob, ahead):
    """Required clearance as a fraction of ``prob.clear`` at the swing-foot
    distances ``ahead`` [m]: 0 inside the midstance band, 1 away from it,
    back to 0 where the foot leaves or reaches the ground (smooth, so the
    constraints are continuous)."""
    d = np.abs(ahead)
    ell = prob.step_length
    return smoothstep((d - prob.band) / (BAND_RAMP * prob.band)) * smoothstep(
        (ell - d) / (END_RAMP * ell)
    )


def foot_approach(prob, z) -> tuple[float, float]:
    """Kneed legs: ``(dH^-, dH^+)``, the swing foot's height rate ``dH/dq_N``
    [m/rad] along the orbit at the end (landing, < 0) and at the start
    (take-off, > 0) of the step, from the swing-foot Jacobian at ``q^-`` and
    ``q^+`` and the shape slopes there."""
    r, par = prob.r, prob.par
    _, nrm = r.ground_frame()
    dh_minus = par.end_slopes(z)
    dh_plus, _, _ = par.impact_slopes(dh_minus)
    out = []
    for q, dh in ((par.q_end, dh_minus), (relabel_matrix(r) @ par.q_end, dh_plus)):
        dq = np.zeros(r.n)
        dq[r.shape_slice] = dh
        dq[-1] = 1.0
        out.append(float(nrm @ (r.point_jacobian("swing_foot", q) @ dq)))
    return out[0], out[1]


def knee_range(prob, z) -> list[float]:
    """Kneed legs: the knee-limit margins [rad] (``>= 0`` inside) of both
    knees on the uniform grid; empty without limits."""
    knees = prob.r.params.knees
    if knees is None or (knees.min_angle is None and knees.max_angle is None):
        return []
    h = prob.uniform_shape(z)[:, prob.par.knee_rows]
    c = []
    if knees.min_angle is not None:
        c += list((h - knees.min_angle).ravel())
    if knees.max_angle is not None:
        c += list((knees.max_angle - h).ravel())
    return c


def torque_margins(prob, e) -> list[float]:
    """Robots with torque limits: ``1 - |u_i| / limit_i`` (``>= 0`` inside)
    of every limited input on the Gauss grid of candidate ``e``."""
    lim = prob.r.params.limits
    if lim is None or not lim.torque:
        return []
    names = prob.r.params.actuated_coordinates
    c = []
    for k, v in lim.torque.items():
        c += list(1.0 - np.abs(e.orbit.u[:, names.index(k)]) / v)
    return c


def disc_speed_offset(prob, e) -> float:
    """[rad/s] what the final gait adds to candidate ``e``'s relative disc
    speed ``dq_d``: the candidate's orbit has ``sigma^+ = 0``, the gait's
    momentum offset (the reference builder's, set by the requested mean disc
    speed) shifts ``dq_d`` by ``sigma^+ / D_N,d`` (:func:`zero_dynamics_slope`)."""
    r = prob.r
    o = e.orbit
    mean0 = float(prob.wq @ (o.disc_speed / o.V)) / e.period
    D = r.mass_matrix(prob.par.q_end)
    coef = r.disc_row()[0] / D[-1, 0]
    sigma_plus = (prob.st.mean_disc_speed - mean0) / coef
    return float(sigma_plus / D[-1, 0])


def motor_torques(robot, u, ddq) -> np.ndarray:
    """Torques ``(N, n-1)`` the motors give on an orbit: ``u`` plus the
    reflected rotor inertias' ``N^2 J ddq_i`` (the motor model adds them to
    the mass matrix's diagonal)."""
    out = np.array(u, dtype=float, copy=True)
    for i, c in enumerate(robot.coordinates[:-1]):
        m = (robot.params.motors or {}).get(c)
        if m is not None:
            out[:, i] += m.armature * ddq[:, i]
    return out


def envelope_margins(
    robot, u, dq, ddq, disc_shift: float = 0.0, reserve: float = 0.0
) -> list[float]:
    """Margins (``>= 0`` inside) of an orbit's ``u``, ``dq``, ``ddq`` (``(N,
    .)`` each) to the robot's motors and disc-speed limit: per motor and
    point ``1 - r - t``, ``1 + r + t`` (the torque-speed line, ``r = dq_i /
    no_load_speed``, ``t = u_i / stall_torque``), ``1 - t``, ``1 + t`` (the
    current limit), each less ``reserve`` (a share of the stall torque kept
    free: the stopping step's, :data:`discwalker.gait.stopping.MOTOR_RESERVE`);
    per point ``1 - |dq_d + disc_shift| / max_disc_speed``.  Empty without
    motors and disc-speed limit."""
    p = robot.params
    c = []
    ut = motor_torques(robot, u, ddq) if p.motors else u
    for i, name in enumerate(robot.coordinates[:-1]):
        m = (p.motors or {}).get(name)
        if m is None:
            continue
        w = dq[:, i] + (disc_shift if name == "q_d" else 0.0)
        r = w / m.no_load_speed
        t = ut[:, i] / m.stall_torque
        c += [
            *(1.0 - reserve - r - t),
            *(1.0 - reserve + r + t),
            *(1.0 - reserve - t),
            *(1.0 - reserve + t),
        ]
    if p.limits is not None and p.limits.max_disc_speed is not None and robot.has_disc:
        c += list(1.0 - np.abs(dq[:, 0] + disc_shift) / p.limits.max_disc_speed)
    return c


def envelope_message(robot, u, dq, ddq, disc_shift: float = 0.0) -> str:
    """The worst breach of :func:`envelope_margins` in words, naming the
    limit and the value the orbit needs (``""`` when none)."""
    p = robot.params
    worst = (0.0, "")
    ut = motor_torques(robot, u, ddq) if p.motors else u
    for i, name in enumerate(robot.coordinates[:-1]):
        m = (p.motors or {}).get(name)
        if m is None:
            continue
        w = dq[:, i] + (disc_shift if name == "q_d" else 0.0)
        hi = np.minimum(m.stall_torque * (1 - w / m.no_load_speed), m.stall_torque)
        lo = np.maximum(-m.stall_torque * (1 + w / m.no_load_speed), -m.stall_torque)
        excess = np.maximum(ut[:, i] - hi, lo - ut[:, i]) / m.stall_torque
        k = int(np.argmax(excess))
        if excess[k] > worst[0]:
            avail = hi[k] if ut[k, i] > hi[k] else lo[k]
            worst = (
                float(excess[k]),
                f"the gait needs {ut[k, i]:.3g} N m at {w[k]:.3g} rad/s on {name}, beyond "
                f"the envelope of motors.{name} ({avail:.3g} N m at that speed; stall "
                f"{m.stall_torque:g} N m, no-load {m.no_load_speed:g} rad/s)",
            )
    if p.limits is not None and p.limits.max_disc_speed is not None and robot.has_disc:
        top = float(np.abs(dq[:, 0] + disc_shift).max())
        excess = top / p.limits.max_disc_speed - 1.0
        if excess > worst[0]:
            worst = (
                excess,
                f"the gait needs a disc speed of {top:.4g} rad/s > limits.max_disc_speed = "
                f"{p.limits.max_disc_speed:g} rad/s",
            )
    return worst[1]


def impact_check(prob, e, z) -> dict:
    """The impact at the end of candidate ``e``: ``vtrail`` (trailing-foot
    normal velocity, > 0 lifts off), ``mu`` (friction the impulse needs),
    ``impact`` (the :class:`~discwalker.impact.plastic.Impact`)."""
    par = prob.par
    qm = par.q_end.copy()
    dqm = e.orbit.dq[-1].copy()
    # the grid does not contain q_N^- itself: rebuild the end state exactly
    # (dq_d stays that of the last grid point: the disc spin moves no foot, so
    # neither the impulse nor the trailing foot's velocity depends on it)
    Vm = e.lam * e.vshape[-1] if e.V_minus is None else e.V_minus
    dqm[prob.r.shape_slice] = par.end_slopes(z) * Vm
    dqm[-1] = Vm
    imp = impact_map(prob.r, qm, dqm)
    mu_imp = abs(imp.impulse_tn[0]) / max(imp.impulse_tn[1], IMPULSE_FLOOR)
    return {"vtrail": imp.trailing_normal_velocity, "mu": mu_imp, "impact": imp}


def constraint_vector(prob, z) -> np.ndarray:
    """The inequality constraints (``>= 0`` feasible) of candidate ``z`` (see
    the module docstring for their order)."""
    r = prob.r
    env = r.params.environment
    L = r.params.leg.length
    e = prob.evaluate(z)
    c = [e.lam2 - LAMBDA2_MIN, e.delta - DELTA_MIN]
    w0 = np.sqrt(env.gravity / L)
    c.append(float(e.orbit.V.min()) / w0 - MIN_SPEED)
    # the swing foot comes down onto the ground at the end (the guard is a
    # downward crossing) and leaves it at the start
    if prob.par.knees:
        # a straight leg's rate at the same margins: -L sin(a) (MAX_LEG_SLOPE - slope)
        rate = L * np.sin(prob.st.step_angle)
        dHm, dHp = foot_approach(prob, z)
        c += [(-dHm / rate - LANDING_MARGIN), (dHp / rate - TAKEOFF_MARGIN)]
    else:
        dh_plus, _, _ = prob.par.impact_slopes(prob.par.end_slopes(z))
        c += [
            (MAX_LEG_SLOPE - z[0]) - LANDING_MARGIN,
            (MAX_LEG_SLOPE - dh_plus[0]) - TAKEOFF_MARGIN,
        ]
    height, ahead = prob.swing_foot(z)
    c += list((height - prob.clear * clearance_profile(prob, ahead)) / L)
    grf = e.orbit.grf
    fn = grf[:, 1]
    g_mtot = r.total_mass * env.gravity
    c += list(fn / g_mtot - NORMAL_FORCE_FRACTION)
    mu = FRICTION_MARGIN * env.friction
    c.append(mu - np.max(np.abs(grf[:, 0]) / np.maximum(fn, FORCE_FLOOR)))
    imp = impact_check(prob, e, z)
    c += [imp["vtrail"], mu - imp["mu"]]
    c += knee_range(prob, z)
    c += torque_margins(prob, e)
    if r.params.motors or (r.params.limits is not None and r.params.limits.max_disc_speed):
        o = e.orbit
        c += envelope_margins(r, o.u, o.dq, o.ddq, disc_speed_offset(prob, e))
    if prob.st.zd_slope_max is not None:
        c.append(prob.st.zd_slope_max - zero_dynamics_slope(prob, e))
    return np.array(c)


def zero_dynamics_slope(prob, e) -> float:
    """``delta_zero^2 = (sigma^+ / sigma^-)^2`` of candidate ``e``: the slope of
    the restricted Poincare map ``zeta^- -> delta_zero^2 zeta^- - V_zero`` of
    the HZD baseline, whose zero dynamics (``q_d = h_d(q_N)``, ``q_r =
    h_r(q_N)``) contains the designed orbit
    (:mod:`discwalker.analysis.zero_dynamics`).  ``sigma^+`` is fixed by the
    requested mean disc speed as in the reference builder (the candidate's
    orbit has ``sigma^+ = 0``; shifting ``S`` by ``sigma`` shifts the disc speed
    by ``coef sigma``), ``sigma^- = sigma^+ - kappa V(q_N^-)`` by the impact."""
    r = prob.r
    o = e.orbit
    mean0 = float(prob.wq @ (o.disc_speed / o.V)) / e.period
    coef = r.disc_row()[0] / r.mass_matrix(prob.par.q_end)[-1, 0]
    sigma_plus = (prob.st.mean_disc_speed - mean0) / coef
    sigma_minus = sigma_plus - e.kappa * e.lam * e.vshape[-1]
    return float((sigma_plus / sigma_minus) ** 2)


def fail_message(e, step_angle: float) -> str:
    """Why candidate ``e`` cannot be a gait at all (the impact stops ``q_N``,
    or no speed makes the momentum periodic), or ``""``."""
    a = np.degrees(step_angle)
    if e.delta <= DELTA_MIN:
        return (
            f"the impact reverses or stops q_N (speed ratio {e.delta:.3g}) at step angle "
            f"{a:g} deg: no forward gait; try a shorter step"
        )
    if e.lam2 <= 0:
        sign = "negative" if -e.kappa > 0 else "positive"
        return (
            f"the net gravity impulse over the step is {sign} ({e.I:.3g} kg m^2/s per "
            f"unit speed) while the impact changes the momentum by {e.kappa:.3g} per "
            f"rad/s: no positive V can make the momentum periodic at step angle {a:g} deg; "
            "try a shorter step, a downhill slope or more freedom in V (--deg-v)"
        )
    return ""


def constraint_message(prob, z, res) -> str:
    """The failed constraints of ``z`` in words (``res``: the last SLSQP
    result, quoted when no single condition is to blame)."""
    e = prob.evaluate(z)
    r = prob.r
    st = prob.st
    parts = []
    height, ahead = prob.swing_foot(z)
    if np.any(height < prob.clear * clearance_profile(prob, ahead) - CLEARANCE_REPORT_TOL):
        parts.append(
            f"the swing foot cannot keep {prob.clear * 100:.3g} cm of clearance away "
            "from midstance (try a smaller --clearance or a longer step)"
        )
    mu = r.params.environment.friction
    fn = e.orbit.grf[:, 1]
    req = float(np.max(np.abs(e.orbit.grf[:, 0]) / np.maximum(fn, FORCE_FLOOR)))
    if req > mu or fn.min() <= 0:
        parts.append(
            f"the gait needs a friction coefficient {req:.3g} > the robot's {mu:g} "
            "or a negative normal force"
        )
    imp = impact_check(prob, e, z)
    if imp["vtrail"] < 0:
        parts.append("the trailing foot would not lift off at impact")
    if imp["mu"] > mu:
        parts.append(f"the impact impulse needs friction {imp['mu']:.3g} > {mu:g}")
    knees = r.params.knees
    if knees is not None and min(knee_range(prob, z), default=0.0) < -CLEARANCE_REPORT_TOL:
        lo = "-inf" if knees.min_angle is None else f"{np.degrees(knees.min_angle):g}"
        hi = "inf" if knees.max_angle is None else f"{np.degrees(knees.max_angle):g}"
        parts.append(
            f"the knees leave their limits (knee.min_angle, knee.max_angle) = [{lo}, {hi}] "
            "deg (the swing knee must bend to clear the ground; widen the limits or try "
            "another --knee-angle)"
        )
    if min(torque_margins(prob, e), default=0.0) < 0:
        names = r.params.actuated_coordinates
        worst = max(
            r.params.limits.torque.items(),
            key=lambda kv: np.abs(e.orbit.u[:, names.index(kv[0])]).max() / kv[1],
        )
        peak = np.abs(e.orbit.u[:, names.index(worst[0])]).max()
        parts.append(
            f"the gait needs {peak:.3g} N m at {worst[0]} > limits.torque.{worst[0]} = "
            f"{worst[1]:g} N m"
        )
    if r.params.motors or (r.params.limits is not None and r.params.limits.max_disc_speed):
        o = e.orbit
        msg = envelope_message(r, o.u, o.dq, o.ddq, disc_speed_offset(prob, e))
        if msg:
            parts.append(msg)
    detail = "; ".join(parts) or f"the optimizer stopped: {res.message}"
    return (
        f"no gait satisfies the constraints at step angle {np.degrees(st.step_angle):g} "
        f"deg: {detail}"
    )


def feasible(prob, z) -> bool:
    """Whether ``z`` is an acceptable design: every constraint above
    ``-ACCEPT_TOL`` and a requested speed met to ``SPEED_TOL``."""
    ok = prob.constraints(z).min() >= -ACCEPT_TOL
    return ok and (prob.st.speed is None or abs(prob.speed_gap(z)) <= SPEED_TOL)


def check_design(prob, z, res) -> None:
    """Raise :class:`~discwalker.errors.DesignError` naming the failed
    condition unless ``z`` is an acceptable design."""
    st = prob.st
    msg = fail_message(prob.evaluate(z), st.step_angle)
    if msg:
        raise DesignError(msg)
    if prob.constraints(z).min() < -ACCEPT_TOL:
        raise DesignError(constraint_message(prob, z, res))
    if st.speed is not None and abs(prob.speed_gap(z)) > SPEED_TOL:
        raise DesignError(
            f"no gait walks at {st.speed:g} m/s with step angle "
            f"{np.degrees(st.step_angle):g} deg within the constraints (SLSQP: {res.message})"
        )
