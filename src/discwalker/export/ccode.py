"""The robot's dynamics as C99, printed by sympy's C code printer.

The expressions are the ones the numba kernels are generated from
(:func:`discwalker.dynamics.symbolic.derive`: ``D``, ``C``, ``G`` and the
named points), printed by :class:`sympy.printing.c.C99CodePrinter` after one
common-subexpression pass (``sympy.cse``, as :mod:`discwalker.dynamics.codegen`
does), so the C and the compiled Python evaluate the same formulas.  Nothing
here is written by hand but the function frames.

The printed code compiles in either precision: every number is wrapped in
``DW_C(...)`` (a cast to ``dw_real`` that the compiler folds: no double
arithmetic in a ``float`` build), ``sin``/``cos``/``sqrt`` are the macros
``DW_SIN``/``DW_COS``/``DW_SQRT`` (``sinf``... in a float build) and small
integer powers are products.  A parameter is read from the table ``p`` by its
name, ``p[DW_P_LEG_MASS]`` (the ``DW_P_*`` offsets are those of
:data:`~discwalker.dynamics.codegen.PARAM_LAYOUT`).

Functions (``n`` coordinates ``q = (q_d, q_r..., q_N)``, row-major matrices):

=====================================  ===========================================
``dw_dynamics(q, dq, p, D, H, &G_N)``  ``D[n*n] = D(q)``, ``H[n] = C(q, dq) dq + G(q)``,
                                       ``G_N = G(q)[n-1]`` (one pass: the
                                       trigonometry once)
``dw_swing_foot(q, p, r)``             ``r[2] = (x, z)`` of the swing foot [m],
                                       stance foot at the origin
``dw_com_kinematics(q, dq, p, CK)``    the centre of mass's Jacobian and
                                       ``dJ_com/dt dq`` (the constrained law's
                                       ground reaction)
``dw_ekf_jacobians(q, p, JP)``         the Jacobians of the hip, the swing foot
                                       and the centre of mass (the EKF)
``dw_hip_jdot(q, dq, p, JD)``          ``dJ_hip/dt dq`` (the EKF's accelerometer)
``dw_impact_derivatives(q, p, dD,      ``dD/dq`` and the Hessians of the centre of
HS)``                                  mass and the swing foot (the EKF's impact
                                       map Jacobian)
=====================================  ===========================================

Parts of the exported controller that need more add an entry to :data:`FUNCTIONS`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..description.params import PARAM_NAMES
from ..dynamics.structure import POINT_NAMES


def _printer():
    import sympy as sp
    from sympy.printing.c import C99CodePrinter

    class Printer(C99CodePrinter):
        """C99 with ``dw_real`` literals and the precision's math macros."""

        def __init__(self):
            super().__init__(
                {"user_functions": {"sin": "DW_SIN", "cos": "DW_COS", "sqrt": "DW_SQRT"}}
            )

        def _print_Rational(self, expr):
            return f"DW_C({expr.p}.0/{expr.q}.0)"

        def _print_Float(self, expr):
            return f"DW_C({super()._print_Float(expr)})"

        def _print_Pow(self, expr):
            b, e = expr.as_base_exp()
            if e.is_Integer and 1 <= abs(int(e)) <= 4:
                base = self.parenthesize(b, 1000)  # any operator binds looser
                prod = "*".join([base] * abs(int(e)))
                return f"({prod})" if e > 0 else f"(DW_C(1.0)/({prod}))"
            if e == sp.Rational(1, 2):
                return f"DW_SQRT({self._print(b)})"
            return f"DW_POW({self._print(b)}, {self._print(e)})"

    return Printer()


@dataclass(frozen=True)
class CFunction:
    """One generated C function: ``signature`` and ``body`` (the printed
    statements); ``doc`` is its comment."""

    name: str
    signature: str
    doc: str
    body: str

    @property
    def prototype(self) -> str:
        return f"/* {self.doc} */\n{self.signature};\n"

    @property
    def definition(self) -> str:
        return f"/* {self.doc} */\n{self.signature}\n{{\n{self.body}}}\n"


def _body(model, outputs, with_dq: bool) -> str:
    """Statements computing ``outputs`` (a list of ``(C lvalue, expr)``) after
    one CSE pass, reading ``q``, ``dq`` and the parameter table ``p``."""
    import sympy as sp

    pr = _printer()
    exprs = [sp.sympify(e) for _, e in outputs]
    repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"), optimizations="basic")
    used = set()
    for e in [r for _, r in repl] + reduced:
        used |= {s.name for s in e.free_symbols}
    lines = []
    for i, s in enumerate(model.q):
        if s.name in used:
            lines.append(f"const dw_real {s.name} = q[{i}];")
    if with_dq:
        for i, s in enumerate(model.dq):
            if s.name in used:
                lines.append(f"const dw_real {s.name} = dq[{i}];")
    for k in PARAM_NAMES:
        if k in used:
            lines.append(f"const dw_real {k} = p[DW_P_{k.upper()}];")
    for sym, e in repl:
        lines.append(f"const dw_real {sym} = {pr.doprint(e)};")
    for (lhs, _), e in zip(outputs, reduced, strict=True):
        lines.append(f"{lhs} = {pr.doprint(e)};")
    return "".join(f"    {line}\n" for line in lines)


def _dynamics(model) -> CFunction:
    import sympy as sp

    n = len(model.q)
    H = model.C * sp.Matrix(model.dq) + model.G
    outputs = [(f"D[{i * n + j}]", model.D[i, j]) for i in range(n) for j in range(n)]
    outputs += [(f"H[{i}]", H[i]) for i in range(n)]
    outputs.append(("*G_N", model.G[n - 1]))
    return CFunction(
        "dw_dynamics",
        "void dw_dynamics(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real p[], "
        "dw_real D[DW_NQ * DW_NQ], dw_real H[DW_NQ], dw_real *G_N)",
        "D = D(q) (row-major), H = C(q, dq) dq + G(q), G_N = G(q)[n-1]",
        _body(model, outputs, with_dq=True),
    )


def _swing_foot(model) -> CFunction:
    r = model.points["swing_foot"]
    return CFunction(
        "dw_swing_foot",
        "void dw_swing_foot(const dw_real q[DW_NQ], const dw_real p[], dw_real r[2])",
        "r = (x, z) of the swing foot [m] (x forward, z up, stance foot at the origin)",
        _body(model, [("r[0]", r[0]), ("r[1]", r[1])], with_dq=False),
    )


def _com_kinematics(model) -> CFunction:
    """The centre of mass's Jacobian and velocity product (the generated
    ``com_kinematics`` of :mod:`discwalker.dynamics.codegen`): the
    constrained law's ground reaction."""
    import sympy as sp

    n = len(model.q)
    qv, dqv = sp.Matrix(model.q), sp.Matrix(model.dq)
    J = model.points["com"].jacobian(qv)
    jdot = (J * dqv).jacobian(qv) * dqv
    outputs = [(f"CK[{a * (n + 1) + j}]", J[a, j]) for a in range(2) for j in range(n)]
    outputs += [(f"CK[{a * (n + 1) + n}]", jdot[a]) for a in range(2)]
    return CFunction(
        "dw_com_kinematics",
        "void dw_com_kinematics(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], "
        "const dw_real p[], dw_real CK[2 * (DW_NQ + 1)])",
        "CK[a (n+1) + j] = d r_com,a / dq_j (j < n), CK[a (n+1) + n] = (dJ_com/dt dq)_a "
        "(a = 0: x, 1: z)",
        _body(model, outputs, with_dq=True),
    )


#: the points whose Jacobians the EKF reads, in the order of ``JP``'s rows
EKF_POINTS = ("hip", "swing_foot", "com")


def _ekf_jacobians(model) -> CFunction:
    """The Jacobians of the hip, the swing foot and the centre of mass
    (:data:`EKF_POINTS`; the generated ``point_jacobians`` rows the EKF reads)."""
    import sympy as sp

    n = len(model.q)
    qv = sp.Matrix(model.q)
    outputs = []
    for k, name in enumerate(EKF_POINTS):
        J = model.points[name].jacobian(qv)
        outputs += [(f"JP[{(2 * k + a) * n + j}]", J[a, j]) for a in range(2) for j in range(n)]
    return CFunction(
        "dw_ekf_jacobians",
        "void dw_ekf_jacobians(const dw_real q[DW_NQ], const dw_real p[], "
        "dw_real JP[3 * 2 * DW_NQ])",
        "JP[(2 k + a) n + j] = d r_ka / dq_j for k = 0 the hip, 1 the swing foot, 2 the centre "
        "of mass (a = 0: x, 1: z)",
        _body(model, outputs, with_dq=False),
    )


def _hip_jdot(model) -> CFunction:
    """``dJ_hip/dt dq`` (the generated ``point_jdot_dq``'s hip row): the
    accelerometer's velocity-product part."""
    import sympy as sp

    qv, dqv = sp.Matrix(model.q), sp.Matrix(model.dq)
    J = model.points["hip"].jacobian(qv)
    jdot = (J * dqv).jacobian(qv) * dqv
    return CFunction(
        "dw_hip_jdot",
        "void dw_hip_jdot(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real p[], "
        "dw_real JD[2])",
        "JD = dJ_hip/dt dq, the velocity-product part of the hip's acceleration",
        _body(model, [("JD[0]", jdot[0]), ("JD[1]", jdot[1])], with_dq=True),
    )


def _impact_derivatives(model) -> CFunction:
    """``dD/dq`` and the Hessians of the centre of mass and the swing foot
    (the generated ``mass_matrix_dq`` and ``point_hessians``): the impact
    map's Jacobian by implicit differentiation."""
    import sympy as sp

    n = len(model.q)
    outputs = [
        (f"dD[{(k * n + i) * n + j}]", sp.diff(model.D[i, j], model.q[k]))
        for k in range(n)
        for i in range(n)
        for j in range(n)
    ]
    for c, name in enumerate(("com", "swing_foot")):
        r = model.points[name]
        outputs += [
            (f"HS[{((2 * c + a) * n + i) * n + j}]", sp.diff(r[a], model.q[i], model.q[j]))
            for a in range(2)
            for i in range(n)
            for j in range(n)
        ]
    return CFunction(
        "dw_impact_derivatives",
        "void dw_impact_derivatives(const dw_real q[DW_NQ], const dw_real p[], "
        "dw_real dD[DW_NQ * DW_NQ * DW_NQ], dw_real HS[2 * 2 * DW_NQ * DW_NQ])",
        "dD[(k n + i) n + j] = dD_ij / dq_k; HS[((2 c + a) n + i) n + j] = d2 r_ca / dq_i dq_j "
        "for c = 0 the centre of mass, 1 the swing foot",
        _body(model, outputs, with_dq=False),
    )


#: the generated functions a part of the exported controller may ask for
FUNCTIONS = {
    "dynamics": _dynamics,
    "swing_foot": _swing_foot,
    "com_kinematics": _com_kinematics,
    "ekf_jacobians": _ekf_jacobians,
    "hip_jdot": _hip_jdot,
    "impact_derivatives": _impact_derivatives,
}


def generate(structure, names=("dynamics", "swing_foot")) -> list[CFunction]:
    """The generated C functions ``names`` (of :data:`FUNCTIONS`) for ``structure``."""
    from ..dynamics.symbolic import derive

    if "swing_foot" not in POINT_NAMES:  # pragma: no cover - the structure's contract
        raise AssertionError("the named points have no swing foot")
    model = derive(structure)
    return [FUNCTIONS[k](model) for k in names]
