"""The frozen :class:`Gait`: a nominal periodic step of a walker with a disc.

Paper, section 3.  Along the nominal step ``q_N`` runs from ``q_plus`` to
``q_minus`` (``q_plus < q_minus``) and

* the shape is tied to ``q_N``: ``q_r = h_r_ref(q_N)``, a Bezier polynomial
  in ``s = (q_N - q_plus) / (q_minus - q_plus)`` (one row per shape
  coordinate);
* the speed follows ``dq_N/dt = V(q_N) > 0``, a Bezier polynomial too;
* the angular momentum about the stance foot follows
  ``S(q_N) = int_{q_plus}^{q_N} k_2(0, tau) / V(tau) dtau + sigma_plus``
  with ``k_2 = -G_N`` (a piecewise Chebyshev series, accurate to ~1e-14).

Outside ``[q_plus, q_minus]`` the references continue smoothly (see
:mod:`discwalker.gait._kernels`): over a margin the Bezier polynomials are
simply continued (analytic), further out ``V`` by a positive exponential
(C1); ``S`` keeps its definition ``dS/dq_N = k_2 / V`` on extension pieces,
then C2 Taylor.  The tracked shape and speed are continued analytically
only over the short :attr:`Gait.tangent_margin`, then the shape along its
tangent and ``V`` levelling off (:data:`SPEED_SETTLE`; the landing rule,
``docs/gait-design.md``): past ``q_minus`` the swing foot keeps descending
at its nominal landing rate without the controller speeding up the fall,
so a step down lands on real ground.  ``S`` and ``h_d`` are integrals
along the analytic continuation (``shape_ref(..., analytic=True)``,
``V(..., analytic=True)``, the design's definition).

Length: one frozen class holds a gait's evaluation (the numpy twins of the
compiled kernels, landing rules included), its packing for them and its
file format with validation; split, the twins and the packing that must
agree would live apart.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, read_input_file
from .functions import PiecewiseCheb, bezier_eval

GAIT_FORMAT = "discwalker-gait-1"
#: the shape's analytic continuation past each end of the step, in units of
#: ``s`` (0.02: half a degree of q_N on a 24 deg step), before its tangent
#: extension; wide enough for the Poincare maps' finite differences (1e-6 rad)
#: and the closed form (values at the ends), narrow enough that the swing foot
#: is still descending (compass_disc: h' = 1.2 < 2 there, the guard's slope)
TANGENT_MARGIN = 0.02
#: past the tangent margin the tracked speed ``V`` levels off over this
#: length (units of ``s``; at most where ``V`` would have changed by half):
#: ``V' = V'_e exp(-|q_N - q_e| / L)``.  The design's exponential
#: continuation grows as ``exp(V'_e / V_e (q_N - q_e))`` (``V'/V`` about 9
#: per rad at ``q_N^-`` for ``compass_disc``): after a late landing the
#: controller accelerated the fall and the stance foot slipped
SPEED_SETTLE = 0.02
#: the landing rules of the tracked shape past the end of the step
#: (:attr:`Gait.landing`): ``"tangent"``, every row along its tangent (the
#: default); ``"hold-knee"``, the swing knee's row levels off instead (C1,
#: ``h' = h'_e exp(-(q_N - q_e) / L)``, :meth:`Gait.hold_settle`): the knee
#: goes on at its landing rate, slowing, and stops short of its limit.  Along
#: the tangent a kneed leg reaching for lower ground straightens
#: (``rabbit_disc``: 0.25 rad designed, 0.116 rad when it lands 15 mm low,
#: and through its limit further down) and the impact on the nearly straight
#: leg stops ``q_N`` (``dq_N^+ = -0.013`` rad/s against the orbit's 0.280;
#: docs/gaits.md); ``"hold-pose"``, the robot's pose in the world levels off
#: past the end and before the start (:meth:`Gait.landing_rows`): the swing
#: knee as under ``"hold-knee"``, the swing thigh, the torso and the stance
#: knee stop turning, so the swing leg stops retracting and lands a long step
#: ahead of the hip (``rabbit_disc``: a foothold 120 mm low, 15 % of the leg,
#: walks; along ``"hold-knee"`` the thigh retracts on at 1.4 rad per rad of
#: ``q_N``, the foot lands behind the hip and the hip falls)
LANDING_RULES = ("tangent", "hold-knee", "hold-pose")
#: ``"hold-knee"``: the share of the knee's distance to its limit (at the
#: tangent margin's end, in the direction it moves) it keeps however late the
#: foot lands: ``L = (1 - KNEE_RESERVE) |k_lim - h_e| / |h'_e|``
KNEE_RESERVE = 0.1
#: ``"hold-pose"``: the length (units of ``s``) over which the pose's angles
#: level off past the tangent margin (:meth:`Gait.landing_rows`); chosen on
#: ``rabbit_disc``'s foothold steps down (guard, its motors, every 10 mm to
#: 200 mm): 0.4 walks them all, 0.1 to 0.3 and 0.5 to 1.0 fail some
POSE_SETTLE = 0.4
#: the shape coordinate the ``"hold-knee"`` rule holds
SWING_KNEE = "q_kw"


#: a gait's ``period`` agrees with its speed reference to this relative
#: tolerance (the shipped designs: 2e-8 at most, a kneed gait's fitted speed)
PERIOD_TOLERANCE = 1e-6

#: what each key of a gait file holds (:func:`_check_types`)
_KEY_TYPES = {
    "robot": (str, "a robot name (text)"),
    "robot_params": (dict, "a table of robot parameters"),
    "coordinates": (list, "a list of coordinate names"),
    "q_plus": (float, "a number [rad]"),
    "q_minus": (float, "a number [rad]"),
    "shape": (list, "a table of Bezier control points (a list of lists)"),
    "speed": (list, "a list of Bezier control points"),
    "sigma_plus": (float, "a number [kg m^2/s]"),
    "momentum": (list, "a list of Chebyshev pieces"),
    "disc_reference": (list, "a list of Chebyshev pieces, or null"),
    "time_reference": (list, "a list of Chebyshev pieces, or null"),
    "period": (float, "a number [s]"),
    "mean_disc_speed": (float, "a number [rad/s]"),
    "info": (dict, "a table"),
    "settings": (dict, "a table"),
}


def _check_types(d: dict, origin: str) -> None:
    """Refuse a gait file whose keys hold the wrong kind of value (the digest
    guards against accidents, not against a file written wrong on purpose or
    by another program): :class:`InputError` naming the key."""
    for k, (kind, what) in _KEY_TYPES.items():
        v = d.get(k)
        if v is None and k in ("disc_reference", "time_reference", "info", "settings"):
            continue
        if kind is float:
            ok = isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)
        else:
            ok = isinstance(v, kind)
        if not ok:
            raise InputError(f"{origin}: key {k!r} = {_short(v)}: expected {what}")
    if len(d["coordinates"]) < 2 or not all(isinstance(c, str) for c in d["coordinates"]):
        raise InputError(
            f"{origin}: key 'coordinates' = {_short(d['coordinates'])}: expected at least "
            "two coordinate names"
        )


def _pieces(d: dict, key: str) -> PiecewiseCheb:
    """The Chebyshev reference ``d[key]``; a ``ValueError`` names the key."""
    try:
        return PiecewiseCheb.from_dict(d[key])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{key}: {exc}") from None


def _short(v) -> str:
    """``repr(v)``, cut to 40 characters."""
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def params_digest(params_dict: dict) -> str:
    """Short hash of a robot description (detects a gait used on another robot)."""
    # physics only: actuator and sensor data (limits, motors, sensors) do not
    # change the nominal gait
    skip = ("robot", "limits", "motors", "sensors")
    d = {k: v for k, v in params_dict.items() if k not in skip}
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]


def content_digest(d: dict) -> str:
    """SHA-256 of a gait dict (canonical JSON, without its ``content_digest``):
    a gait file whose numbers were edited or damaged no longer matches it."""
    body = {k: v for k, v in d.items() if k != "content_digest"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True)
class Gait:
    """A designed nominal step (see module docstring).

    ``shape (n_r, deg_h + 1)`` and ``speed (deg_V + 1)`` are Bezier control
    points; ``momentum`` is ``S`` (including ``sigma_plus``); ``disc_reference``
    is the nominal relative disc angle ``h_d(q_N)`` (used by the HZD
    baseline), ``time_reference`` the nominal ``q_N(tau)`` (time baseline).
    ``info`` holds the diagnostics a researcher checks before trusting the
    design (period, step length, clearance, torques, friction ...).
    """

    robot_name: str
    robot_params: dict
    coordinates: tuple
    q_plus: float
    q_minus: float
    shape: np.ndarray
    speed: np.ndarray
    sigma_plus: float
    momentum: PiecewiseCheb
    disc_reference: PiecewiseCheb | None
    time_reference: PiecewiseCheb | None
    period: float
    mean_disc_speed: float
    info: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    #: ``"V"``: ``speed`` holds the Bezier points of ``V``; ``"V^2"``: of
    #: ``W = V^2`` (a stopping step, :mod:`discwalker.gait.stopping`, whose
    #: speed falls to 0 at ``q_minus``)
    speed_form: str = "V"

    def __repr__(self) -> str:
        return (
            f"Gait({self.robot_name!r}, q_N {np.degrees(self.q_plus):+.3f}..."
            f"{np.degrees(self.q_minus):+.3f} deg, period={self.period:.6g} s, "
            f"mean_disc_speed={self.mean_disc_speed:g} rad/s)"
        )

    # ---- evaluation ------------------------------------------------------
    @property
    def width(self) -> float:
        return self.q_minus - self.q_plus

    @property
    def n_shape(self) -> int:
        return self.shape.shape[0]

    @property
    def shape_coordinates(self) -> list[str]:
        """The names of the shape rows: the coordinates but ``q_d`` and ``q_N``."""
        return [c for c in self.coordinates if c not in ("q_d", "q_N")]

    def _s(self, qN):
        return (np.atleast_1d(np.asarray(qN, dtype=float)) - self.q_plus) / self.width

    @property
    def margin(self) -> float:
        """Continuation margin (units of ``s``) of the Bezier polynomials."""
        return float(self.settings.get("margin", 0.0))

    @property
    def tangent_margin(self) -> float:
        """Analytic margin of the shape (units of ``s``): ``min(margin, TANGENT_MARGIN)``."""
        return min(self.margin, TANGENT_MARGIN)

    @property
    def landing(self) -> str:
        """The landing rule of the tracked shape past the end of the step
        (:data:`LANDING_RULES`; the gait's ``settings["landing"]``, default
        ``"tangent"``)."""
        return str(self.settings.get("landing", "tangent"))

    def hold_rows(self) -> int:
        """Bit mask of the shape rows that level off past the end (the compiled
        ``hold_rows``): the swing knee's under ``"hold-knee"``, else 0."""
        if self.landing != "hold-knee":
            return 0
        shape = self.shape_coordinates
        return 1 << shape.index(SWING_KNEE) if SWING_KNEE in shape else 0

    def hold_settle(self) -> float:
        """The length ``L / w`` (units of ``s``) over which the held row levels
        off (the compiled ``hold_settle``; 0 when no row is held): the knee
        moving at ``h'_e`` from ``h_e`` at the tangent margin's end towards
        its limit ``k_lim`` (the gait's robot's knee limits) covers at most
        ``h'_e L``, a share ``1 - KNEE_RESERVE`` of the way."""
        rows = self.hold_rows()
        if not rows:
            return 0.0
        return self._knee_settle(rows.bit_length() - 1)

    def _knee_settle(self, i: int) -> float:
        """The knee row ``i``'s settling length (units of ``s``), :meth:`hold_settle`."""
        se = 1.0 + self.tangent_margin
        h = float(bezier_eval(self.shape[i], se)[0])
        dh = float(bezier_eval(self.shape[i], se, 1)[0]) / self.width
        knee = self.robot_params.get("knee") or {}
        lim = knee.get("min_angle", 0.0) if dh < 0 else knee.get("max_angle", np.pi)
        room = abs(float(lim) - h)
        if dh == 0.0 or room == 0.0:
            return 1.0  # nothing moves (or nothing may): any length
        return (1.0 - KNEE_RESERVE) * room / abs(dh) / self.width

    def landing_rows(self) -> np.ndarray | None:
        """Per shape row ``(a, L / w)`` past the end of the step and before its
        start (``(n_r, 4)``, the compiled ``landing_at`` block; ``None`` but
        under ``"hold-pose"``): outside the tangent margin, ``d = q_N - q_e``
        from its edge ``q_e``, the row goes on as ``h = h_e + a d + sign(d)
        (h'_e - a) L (1 - exp(-|d| / L))`` (C1: its slope settles from
        ``h'_e`` to ``a``; ``L = 0``: along the tangent).  ``"hold-pose"``,
        past the end and before the start alike, over ``L =``
        :data:`POSE_SETTLE` ``w``: the swing knee as under ``"hold-knee"``
        (its own length; before the start over ``L``), the stance knee levels
        off (``a = 0``) and the rows measured from the stance thigh (``q_r``,
        ``q_t``) take ``a = 1``, so the swing thigh's and the torso's angles in
        the world level off (``theta = q_N - q_ks - h``) while the stance leg
        turns on: the swing leg stops retracting and keeps its angle of
        attack, its foot goes forward and down with the hip and the knee's
        extension."""
        if self.landing != "hold-pose":
            return None
        L = POSE_SETTLE
        out = np.zeros((self.n_shape, 4))
        for i, c in enumerate(self.shape_coordinates):
            if c == SWING_KNEE:
                out[i] = 0.0, self._knee_settle(i), 0.0, L
            elif c in ("q_r", "q_t"):
                out[i] = 1.0, L, 1.0, L
            else:
                out[i] = 0.0, L, 0.0, L
        return out

    def with_landing(self, rule: str) -> Gait:
        """This gait with the landing rule ``rule`` (:data:`LANDING_RULES`):
        the same nominal step (its orbit, period and references inside the
        step and over the tangent margin are unchanged), another tracked
        shape outside it.  ``"hold-knee"`` and ``"hold-pose"`` need a swing
        knee."""
        from dataclasses import replace

        if rule not in LANDING_RULES:
            raise InputError(f"landing rule {rule!r}: one of {', '.join(LANDING_RULES)}")
        if rule == self.landing:
            return self
        if rule != "tangent" and SWING_KNEE not in self.coordinates:
            raise InputError(
                f"landing rule {rule!r}: the gait of {self.robot_name!r} has no swing knee "
                f"({SWING_KNEE}; its coordinates are {', '.join(self.coordinates)})"
            )
        settings = {k: v for k, v in self.settings.items() if k != "landing"}
        if rule != "tangent":  # absent for the tangent: the digests of earlier gait files hold
            settings["landing"] = rule
        return replace(self, settings=settings)

    def shape_ref(self, qN, analytic: bool = False):
        """``(h, dh/dq_N, d2h/dq_N2)``, each ``(len(qN), n_r)``: the Bezier
        polynomial continued over :attr:`tangent_margin`, then along its
        tangent (the landing rule; the compiled ``shape_eval``), past the end
        the swing knee's row levelling off instead under :attr:`landing`
        ``"hold-knee"`` (:meth:`hold_settle`), every row settling past the end
        and before the start under ``"hold-pose"`` (:meth:`landing_rows`).
        ``analytic``:
        the design's continuation instead (Bezier over :attr:`margin`, then
        C2 Taylor), along which ``S`` and ``h_d`` are integrated."""
        s = self._s(qN)
        m = self.margin if analytic else self.tangent_margin
        se = np.clip(s, -m, 1.0 + m)
        d = (s - se) * self.width
        w = self.width
        c2 = 1.0 if analytic else 0.0
        hold = 0 if analytic else self.hold_rows()
        L = self.hold_settle() * w if hold else 1.0
        rows = None if analytic else self.landing_rows()
        h, dh, ddh = [], [], []
        for i, row in enumerate(self.shape):
            v = bezier_eval(row, se)
            d1 = bezier_eval(row, se, 1) / w
            d2 = bezier_eval(row, se, 2) / w**2
            if rows is not None:  # outside the tangent margin it settles (shape_eval)
                past = d > 0.0
                a = np.where(past, rows[i, 0], rows[i, 2])
                Li = np.where(past, rows[i, 1], rows[i, 3]) * w
                on = (d != 0.0) & (Li > 0.0)
                sg = np.where(past, 1.0, -1.0)
                Ls = np.where(on, Li, 1.0)
                e = np.exp(-sg * d / Ls)
                h.append(np.where(on, v + a * d + sg * (d1 - a) * Ls * (1.0 - e), v + d1 * d))
                dh.append(np.where(on, a + (d1 - a) * e, d1))
                ddh.append(np.where(d == 0.0, d2, np.where(on, -sg * (d1 - a) * e / Ls, 0.0)))
                continue
            if (hold >> i) & 1:  # past the end it levels off (the compiled shape_eval)
                e = np.exp(-np.maximum(d, 0.0) / L)
                past = d > 0.0
                h.append(np.where(past, v + d1 * L * (1.0 - e), v + d1 * d))
                dh.append(np.where(past, d1 * e, d1))
                ddh.append(np.where(d == 0.0, d2, np.where(past, -d1 * e / L, 0.0)))
                continue
            h.append(v + d1 * d + c2 * 0.5 * d2 * d**2)
            dh.append(d1 + c2 * d2 * d)
            ddh.append(np.where(d == 0.0, d2, c2 * d2))
        return np.array(h).T, np.array(dh).T, np.array(ddh).T

    def V(self, qN, analytic: bool = False):
        """``(V, dV/dq_N)``: Bezier over :attr:`tangent_margin`, then the
        settling extension (:data:`SPEED_SETTLE`, the landing rule; C1,
        ``V >= V_e / 2``; the compiled ``speed_at``).  ``analytic``: the
        design's continuation instead (Bezier over :attr:`margin`, then a
        positive exponential, C1), along which ``S`` is integrated.  A
        stopping step (``speed_form = "V^2"``): ``V = sqrt(W)``, 0 from
        ``q_minus`` on, held before ``q_plus`` minus the tangent margin (the
        compiled ``speed_at``)."""
        s = self._s(qN)
        w = self.width
        if self.speed_form == "V^2":
            m = self.tangent_margin
            se = np.clip(s, -m, 1.0)
            W = bezier_eval(self.speed, se)
            W1 = bezier_eval(self.speed, se, 1) / w
            ok = (s < 1.0) & (W > 0.0)
            v = np.sqrt(np.where(ok, W, 0.0))
            dv = np.where(ok & (s >= -m), 0.5 * W1 / np.where(v > 0, v, 1.0), 0.0)
            return v, dv
        m = self.margin if analytic else self.tangent_margin
        se = np.clip(s, -m, 1.0 + m)
        v = bezier_eval(self.speed, se)
        dv = bezier_eval(self.speed, se, 1) / w
        qe = self.q_plus + se * w
        qn = self.q_plus + s * w
        if analytic:
            out = np.where(s == se, v, v * np.exp(dv / v * (qn - qe)))
            dout = np.where(s == se, dv, dv / v * out)
            return out, dout
        # the settling extension (the compiled speed_at): C1, V >= V_e / 2
        L = np.minimum(SPEED_SETTLE * w, 0.5 * v / np.maximum(np.abs(dv), 1e-300))
        d = qn - qe
        e = np.exp(-np.abs(d) / L)
        out = np.where(s == se, v, v + np.sign(d) * dv * L * (1.0 - e))
        dout = np.where(s == se, dv, dv * e)
        return out, dout

    def S(self, qN):
        """``(S, dS/dq_N, d2S/dq_N2)`` [kg m^2/s per rad^k]."""
        return tuple(self.momentum(qN, k) for k in range(3))

    # ---- packing for the compiled loop -------------------------------------
    def pack(self) -> np.ndarray:
        """The flat block read by :mod:`discwalker.gait._kernels`: the header
        :data:`~discwalker.gait._kernels.GAIT_HEADER`, then the shape and speed
        Bezier coefficients, ``S`` and the optional disc and time references."""
        from ._kernels import GAIT_HEADER as G  # here: importing the gait needs no numba

        nr, m1 = self.shape.shape
        head = np.zeros(len(G))
        parts = [
            ("shape_at", self.shape.ravel()),
            ("speed_at", self.speed),
            ("momentum_at", self.momentum.pack()),
            ("disc_ref_at", None if self.disc_reference is None else self.disc_reference.pack()),
            ("time_ref_at", None if self.time_reference is None else self.time_reference.pack()),
        ]
        blocks = []
        pos = head.size
        for slot, b in parts:
            if b is None:  # an optional reference this gait lacks
                head[G[slot]] = -1
                continue
            head[G[slot]] = pos
            blocks.append(b)
            pos += b.size
        head[G["q_plus"]] = self.q_plus
        head[G["q_minus"]] = self.q_minus
        head[G["n_r"]] = nr
        head[G["deg_h"]] = m1 - 1
        head[G["deg_V"]] = self.speed.size - 1
        head[G["period"]] = self.period
        head[G["margin"]] = self.margin
        head[G["tangent_margin"]] = self.tangent_margin
        head[G["speed_settle"]] = SPEED_SETTLE
        head[G["speed_form"]] = float(self.speed_form == "V^2")
        head[G["hold_rows"]] = float(self.hold_rows())
        head[G["hold_settle"]] = self.hold_settle()
        rows = self.landing_rows()
        if rows is None:
            head[G["landing_at"]] = -1
        else:
            head[G["landing_at"]] = pos
            blocks.append(rows.ravel())
        return np.concatenate([head, *blocks])

    # ---- persistence -----------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready dict (the gait file format), stamped with its
        :func:`content_digest`."""
        d = {
            "format": GAIT_FORMAT,
            "robot": self.robot_name,
            "robot_params": self.robot_params,
            "robot_digest": params_digest(self.robot_params),
            "coordinates": list(self.coordinates),
            "q_plus": self.q_plus,
            "q_minus": self.q_minus,
            "shape": self.shape.tolist(),
            "speed": self.speed.tolist(),
            "sigma_plus": self.sigma_plus,
            "momentum": self.momentum.to_dict(),
            "disc_reference": self.disc_reference.to_dict() if self.disc_reference else None,
            "time_reference": self.time_reference.to_dict() if self.time_reference else None,
            "period": self.period,
            "mean_disc_speed": self.mean_disc_speed,
            "info": self.info,
            "settings": self.settings,
        }
        if self.speed_form != "V":  # absent for V: the digests of earlier gait files hold
            d["speed_form"] = self.speed_form
        d["content_digest"] = content_digest(d)
        return d

    def save(self, path) -> Path:
        """Write the gait file (JSON, atomically: :func:`discwalker.files.write_text`)
        and return its path."""
        from ..files import write_text

        return write_text(Path(path), json.dumps(self.to_dict(), indent=1))

    @classmethod
    def from_dict(cls, d: dict, origin: str = "<dict>") -> Gait:
        if not isinstance(d, dict) or d.get("format") != GAIT_FORMAT:
            fmt = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise InputError(
                f"{origin}: not a discwalker gait file (format {fmt!r}, expected {GAIT_FORMAT!r})"
            )
        required = (
            "robot",
            "robot_params",
            "coordinates",
            "q_plus",
            "q_minus",
            "shape",
            "speed",
            "sigma_plus",
            "momentum",
            "period",
            "mean_disc_speed",
        )
        missing = [k for k in required if k not in d]
        if missing:
            raise InputError(
                f"{origin}: not a complete gait file: missing key "
                f"{', '.join(repr(k) for k in missing)}"
            )
        if "content_digest" not in d:
            raise InputError(
                f"{origin}: not a complete gait file: missing key 'content_digest' (files "
                "written by discwalker 0.1 have none); design the gait again"
            )
        if d["content_digest"] != content_digest(d):
            raise InputError(
                f"{origin}: the gait file was edited or damaged (its content no longer "
                "matches its content_digest); design the gait again with 'discwalker design'"
            )
        _check_types(d, origin)
        try:
            g = cls(
                robot_name=d["robot"],
                robot_params=d["robot_params"],
                coordinates=tuple(d["coordinates"]),
                q_plus=float(d["q_plus"]),
                q_minus=float(d["q_minus"]),
                shape=np.array(d["shape"], dtype=float),
                speed=np.array(d["speed"], dtype=float),
                sigma_plus=float(d["sigma_plus"]),
                momentum=_pieces(d, "momentum"),
                disc_reference=_pieces(d, "disc_reference") if d.get("disc_reference") else None,
                time_reference=_pieces(d, "time_reference") if d.get("time_reference") else None,
                period=float(d["period"]),
                mean_disc_speed=float(d["mean_disc_speed"]),
                info=dict(d.get("info") or {}),
                settings=dict(d.get("settings") or {}),
                speed_form=str(d.get("speed_form", "V")),
            )
            g.validate()
        except KeyError as exc:
            raise InputError(f"{origin}: not a complete gait file: missing key {exc}") from None
        except (TypeError, ValueError, AttributeError, IndexError, ZeroDivisionError) as exc:
            raise InputError(f"{origin}: malformed gait file ({exc})") from None
        return g

    def validate(self) -> None:
        """Raise ``ValueError`` unless the gait is well formed (shapes, finite
        values, ``q_plus < q_minus``, ``V > 0``)."""
        if self.shape.ndim != 2 or self.shape.shape[1] < 4:
            raise ValueError(f"shape must be a table of Bezier rows, got {self.shape.shape}")
        if self.speed.ndim != 1 or self.speed.size < 2:
            raise ValueError(f"speed must be a list of Bezier control points, got {self.speed}")
        nums = [
            self.q_plus,
            self.q_minus,
            self.sigma_plus,
            self.period,
            self.mean_disc_speed,
            self.margin,
        ]
        arrays = [self.shape, self.speed] + [p.coef for p in self.momentum.pieces]
        if not (all(np.isfinite(nums)) and all(np.all(np.isfinite(a)) for a in arrays)):
            raise ValueError("non-finite values")
        # positive control points imply a positive speed; a speed fitted to the
        # zero dynamics (no disc) may have negative points and still be positive;
        # a stopping step's W = V^2 is positive before q_minus and 0 there
        if self.speed_form not in ("V", "V^2"):
            raise ValueError(f"speed_form {self.speed_form!r}: 'V' or 'V^2'")
        if self.speed_form == "V^2":
            positive = (
                bezier_eval(self.speed, np.linspace(0.0, 1.0, 201)[:-1]).min() > 0
                and abs(self.speed[-1]) <= 1e-12 * abs(self.speed).max()
            )
        else:
            positive = self.speed.min() > 0 or (
                bezier_eval(self.speed, np.linspace(0.0, 1.0, 201)).min() > 0
            )
        if not (self.q_plus < self.q_minus and self.period > 0 and positive):
            raise ValueError("need q_plus < q_minus, period > 0 and a positive speed")
        if not self.momentum.pieces:
            raise ValueError("the momentum reference has no pieces")
        n_shape = len(self.coordinates) - 1 - ("q_d" in self.coordinates)
        if self.shape.shape[0] != n_shape:
            raise ValueError(
                f"{self.shape.shape[0]} shape row(s) for the {n_shape} shape coordinate(s) of "
                f"{self.coordinates}"
            )
        m = self.momentum.pieces
        if not (m[0].a <= self.q_plus and m[-1].b >= self.q_minus):
            raise ValueError(
                f"the momentum reference covers [{m[0].a:.6g}, {m[-1].b:.6g}], not the step "
                f"[{self.q_plus:.6g}, {self.q_minus:.6g}]"
            )
        # the period is the integral of dq_N / V over the step (Gauss-Legendre, 64 points)
        x, w = np.polynomial.legendre.leggauss(64)
        T = float(np.sum(w / self.V(self.q_plus + 0.5 * (x + 1.0) * self.width)[0]))
        T *= 0.5 * self.width
        if not abs(T / self.period - 1.0) < PERIOD_TOLERANCE:
            raise ValueError(
                f"period = {self.period!r} s, but the speed reference gives {T:.6g} s "
                "(the integral of dq_N / V over the step)"
            )

    @property
    def s_range(self) -> float:
        """Range of ``S`` over the step [kg m^2/s] (the scale of ``b``)."""
        if "S_range" in self.info:
            return float(self.info["S_range"])
        S = self.momentum(np.linspace(self.q_plus, self.q_minus, 201))
        return float(S.max() - S.min())

    @classmethod
    def load(cls, path) -> Gait:
        """The gait file at ``path`` (written by :meth:`save` or ``discwalker design``)."""
        if not isinstance(path, (str, Path)):
            raise InputError(
                f"Gait.load: path = {path!r:.60} ({type(path).__name__}): expected the path of "
                "a gait file"
            )
        path = Path(path)
        try:
            d = json.loads(read_input_file(path, "gait", "JSON"))
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: not a JSON gait file ({exc})") from None
        return cls.from_dict(d, str(path))

    def check_robot(self, robot) -> None:
        """Refuse to use this gait on a robot other than the one it was designed
        for (another structure, or other parameters: the references would not be
        impact invariant there)."""
        if tuple(robot.coordinates) != self.coordinates:
            raise InputError(
                f"gait designed for {self.robot_name!r} with coordinates {self.coordinates}; "
                f"robot {robot.name!r} has {robot.coordinates}"
            )
        if params_digest(robot.params.to_dict()) != params_digest(self.robot_params):
            from ..description.loader import params_from_dict

            mine = params_from_dict(self.robot_params, "gait file").flat()
            other = robot.params.flat()
            diff = [f"{k} {mine[k]:g} vs {other[k]:g}" for k in mine if mine[k] != other[k]]
            raise InputError(
                f"gait designed for {self.robot_name!r} with other parameters "
                f"({', '.join(diff)}); design a gait for this robot (the controller's "
                "model; plant errors go in --plant-error)"
            )
