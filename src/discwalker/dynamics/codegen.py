"""Code generation: sympy expressions -> numba kernels, cached on disk.

For each robot *structure* (not each parameter set: the physical parameters
are a runtime vector ``p``) this module writes one Python module of
``numba.njit(cache=True)`` kernels into the cache directory and imports it.
A second process finds the module on disk (no sympy derivation) and numba
finds its compiled machine code (no recompilation).

Cache directory: ``$DISCWALKER_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/discwalker`` or ``~/.cache/discwalker``.  The file name
carries a fingerprint of the discwalker sources the generated code depends
on (:func:`source_fingerprint`), so an edit never reuses stale code.

Every kernel writes into a caller-provided output array (no allocation in
the hot path).  Argument layout, for ``n`` coordinates in the paper's order
``q = (q_d, q_r..., q_N)``:

================================  =========================================
``mass_matrix(q, p, out)``        ``out[n, n] = D(q)``
``coriolis_matrix(q, dq, p, out)`` ``out[n, n] = C(q, dq)`` (Christoffel)
``gravity_vector(q, p, out)``     ``out[n] = G(q)``
``bias(q, dq, p, out)``           ``out[n] = C(q, dq) dq + G(q)``
``gravity_jacobian(q, p, out)``   ``out[i, j] = dG_i / dq_j``
``mass_matrix_dq(q, p, out)``     ``out[k, i, j] = dD_ij / dq_k``
``points(q, p, out)``             ``out[k, :] = (x, z)`` of point ``k``
``point_jacobians(q, p, out)``    ``out[k, a, j] = d r_ka / dq_j``
``point_jdot_dq(q, dq, p, out)``  ``out[k, a] = (dJ_k/dt dq)_a``
``point_hessians(q, p, out)``     ``out[k, a, i, j] = d2 r_ka / dq_i dq_j``
``energy(q, dq, p, out)``         ``out = (kinetic, potential)``
``total_mass(p)``                 the sum of the body masses [kg]
``com_kinematics(q, dq, p, out)`` ``out[a, j] = d r_com,a / dq_j`` for
                                  ``j < n``, ``out[a, n] = (dJ_com/dt dq)_a``
``foot_and_hip(q, p, out)``       ``out[0] = (x, z)`` of the swing foot,
                                  ``out[1]`` of the hip
``solve_mass(A, b)``              ``b <- A^-1 b`` for the (symmetric positive
                                  definite) mass matrix ``A``
================================  =========================================

The last three serve the closed loop's innermost calls: the ground reaction
needs only the centre of mass's rows of ``point_jacobians`` and
``point_jdot_dq``, the guard and the hip check only two rows of ``points``
(the same expressions, one common-subexpression pass over fewer of them), and
``solve_mass`` is an LDL^T solve written out for this ``n`` (no loops, no
pivot search: about a fifth of the time of the general
:func:`~discwalker.dynamics._linalg.solve_inplace` on the 3-link walker).

The generated module also names every slot it indexes: ``P_<NAME>`` is the
offset of a parameter in ``p`` (:data:`PARAM_LAYOUT`, from
:data:`~discwalker.description.params.PARAM_NAMES`) and ``PT_<NAME>`` the row
of a named point in ``points`` and its derivatives (:data:`POINT_LAYOUT`, from
:data:`~discwalker.dynamics.structure.POINT_NAMES`); the closed-loop template
imports them, so no compiled code holds a bare parameter or point index.
:class:`Layout` is the one object that turns a list of names into offsets,
for every packed vector the compiled code reads.

Length: about 600 lines: the printer of the generated module, the source
text of the batch kernels, the named layouts and the cache loader change
together whenever a generated kernel does.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import shutil
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType, ModuleType

from ..cachedir import (  # noqa: F401 - re-exported: the cache's names, where they were
    CODEGEN_VERSION,
    KERNEL_SOURCES,
    NUMBA_SOURCES,
    cache_root,
    configure_numba_cache,
    source_fingerprint,
)
from ..description.params import MASS_PARAMS, PARAM_NAMES
from .structure import POINT_NAMES

_LOADED: dict[str, ModuleType] = {}


class Layout:
    """Named slots of a packed float64 vector: the one statement of its layout.

    Built from ``fields`` in order, each a name (one slot) or ``(name,
    size)``; ``layout["name"]`` is the offset of a field, ``layout.slice(name)``
    its slice (optionally relative to the block's start), ``len(layout)`` the
    length of the vector.  Python packers and unpackers index with it; compiled
    code reads the same offsets as named constants: module globals taken from
    the layout next to the numba code that reads them (numba freezes them at
    compile time and its cache watches only that file), or the source lines of
    :meth:`constants` written into generated code.  MuJoCo's ``mjModel``
    address fields and Drake's ``BasicVector`` named indices are the models.
    """

    __slots__ = ("what", "_offsets", "_sizes", "size")

    def __init__(self, what: str, fields):
        offsets: dict[str, int] = {}
        sizes: dict[str, int] = {}
        pos = 0
        for f in fields:
            name, size = (f, 1) if isinstance(f, str) else f
            size = int(size)
            if name in offsets:
                raise ValueError(f"{what}: slot {name!r} named twice")
            if size < 0:
                raise ValueError(f"{what}: slot {name!r} has size {size} < 0")
            offsets[name] = pos
            sizes[name] = size
            pos += size
        self.what = what
        self._offsets = offsets
        self._sizes = sizes
        self.size = pos

    def __getitem__(self, name: str) -> int:
        try:
            return self._offsets[name]
        except KeyError:
            raise KeyError(
                f"{self.what} has no slot {name!r} (slots: {', '.join(self._offsets)})"
            ) from None

    def __contains__(self, name: str) -> bool:
        return name in self._offsets

    def __len__(self) -> int:
        return self.size

    def __repr__(self) -> str:
        slots = ", ".join(
            f"{k}@{o}" + (f"[{self._sizes[k]}]" if self._sizes[k] != 1 else "")
            for k, o in self._offsets.items()
        )
        return f"Layout({self.what!r}: {slots}; length {self.size})"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._offsets)

    @property
    def offsets(self) -> Mapping[str, int]:
        """``name -> offset`` as a read-only mapping (a plain lookup, for loops)."""
        return MappingProxyType(self._offsets)

    def size_of(self, name: str) -> int:
        """Number of slots of the field ``name``."""
        self[name]
        return self._sizes[name]

    def slice(self, name: str, start: int = 0) -> slice:
        """The slots of ``name`` in a vector whose block starts at ``start``."""
        o = start + self[name]
        return slice(o, o + self._sizes[name])

    def extended(self, what: str, fields) -> Layout:
        """This layout followed by more fields (e.g. the variable-size tail
        of a block whose head has fixed offsets)."""
        return Layout(what, [(k, self._sizes[k]) for k in self._offsets] + list(fields))

    def constants(self, prefix: str) -> str:
        """Source lines ``<PREFIX><NAME> = offset`` for every field and
        ``<PREFIX>LEN = length``, for generated code."""
        lines = [f"# {self.what}"]
        seen = set()
        for k, o in self._offsets.items():
            const = f"{prefix}{k.upper()}"
            if const in seen or k.upper() == "LEN":
                raise ValueError(f"{self.what}: slot {k!r} clashes with another constant")
            seen.add(const)
            lines.append(f"{const} = {o}")
        lines.append(f"{prefix}LEN = {self.size}")
        return "\n".join(lines) + "\n"


#: the parameter vector ``p`` of every compiled kernel (``P_*`` in generated code)
PARAM_LAYOUT = Layout("parameter vector p (PARAM_NAMES)", PARAM_NAMES)
#: rows of the named points in ``points`` and its derivatives (``PT_*``)
POINT_LAYOUT = Layout("named points (POINT_NAMES)", POINT_NAMES)


def _printer():
    from sympy.printing.pycode import PythonCodePrinter

    return PythonCodePrinter({"standard": "python3", "fully_qualified_modules": True})


def _emit_function(name, args, outputs, model, doc, symmetric=False):
    """Source of one kernel.  ``outputs`` is a list of (index_string, expr).

    Zero entries are not written one by one: one ``out[:] = 0.0`` clears the
    array first.  ``symmetric``: the last two indices of ``out`` are a
    symmetric pair (a Hessian, ``D`` and its derivatives); when every entry
    below the diagonal is the same expression as its mirror, only the upper
    triangle is written and a loop copies it down.  numba's compile time
    grows with the number of element stores (RABBIT's point Hessians: 720
    stores, 179 of them nonzero), and neither change alters a value.
    """
    import sympy as sp

    pr = _printer()
    exprs = [sp.sympify(e) for _, e in outputs]
    repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"), optimizations="basic")
    index = [tuple(int(i) for i in idx.split(",")) for idx, _ in outputs]
    if symmetric:
        by_index = dict(zip(index, exprs, strict=True))
        symmetric = all(by_index[(*k[:-2], k[-1], k[-2])] == e for k, e in by_index.items())
    used = set()
    for e in [r for _, r in repl] + reduced:
        used |= {s.name for s in e.free_symbols}
    lines = [
        '@njit(cache=True, nogil=True, error_model="numpy")',
        f"def {name}({', '.join(args)}):",
        f'    """{doc}"""',
    ]
    for i, s in enumerate(model.q):
        if s.name in used:
            lines.append(f"    {s.name} = q[{i}]")
    if "dq" in args:
        for i, s in enumerate(model.dq):
            if s.name in used:
                lines.append(f"    {s.name} = dq[{i}]")
    for k in PARAM_NAMES:
        if k in used:
            lines.append(f"    {k} = p[P_{k.upper()}]")
    if any(e == 0 for e in reduced):
        lines.append("    out[:] = 0.0")
    for sym, e in repl:
        lines.append(f"    {sym} = {pr.doprint(e)}")
    for (idx, _), k, e in zip(outputs, index, reduced, strict=True):
        if e != 0 and not (symmetric and k[-2] > k[-1]):
            lines.append(f"    out[{idx}] = {pr.doprint(e)}")
    if symmetric:
        lead = [f"i{d}" for d in range(len(index[0]) - 2)]
        pad = "    "
        for d, v in enumerate(lead):
            lines.append(f"{pad}for {v} in range(out.shape[{d}]):")
            pad += "    "
        head = "".join(f"{v}, " for v in lead)
        lines += [
            f"{pad}for i in range(1, out.shape[{len(lead) + 1}]):",
            f"{pad}    for j in range(i):",
            f"{pad}        out[{head}i, j] = out[{head}j, i]",
        ]
    lines.append("")
    return "\n".join(lines)


def generate_source(structure) -> str:
    """The full text of the kernel module for ``structure``."""
    import sympy as sp

    from .symbolic import derive

    model = derive(structure)
    n = len(model.q)
    qv = sp.Matrix(model.q)
    dqv = sp.Matrix(model.dq)
    D, C, G = model.D, model.C, model.G
    pts = [model.points[k] for k in POINT_NAMES]
    jacs = [r.jacobian(qv) for r in pts]
    hdr = [
        f"# Generated by discwalker.dynamics.codegen (version {CODEGEN_VERSION}) for the",
        f"# structure {structure.key!r}; do not edit.  Coordinates q = {structure.coordinates};",
        f"# parameter vector p = {PARAM_NAMES}.",
        "import math  # noqa: F401",
        "",
        "import numpy as np",
        "",
        "from numba import njit",
        "",
        f"NQ = {n}",
        f"NPOINTS = {len(POINT_NAMES)}",
        f"COORDINATES = {structure.coordinates!r}",
        f"POINTS = {POINT_NAMES!r}",
        "",
        PARAM_LAYOUT.constants("P_"),
        POINT_LAYOUT.constants("PT_"),
    ]
    out = ["\n".join(hdr)]
    out.append(
        _emit_function(
            "mass_matrix",
            ["q", "p", "out"],
            [(f"{i}, {j}", D[i, j]) for i in range(n) for j in range(n)],
            model,
            "out[n, n] = D(q), the swing-phase inertia matrix.",
            symmetric=True,
        )
    )
    out.append(
        _emit_function(
            "coriolis_matrix",
            ["q", "dq", "p", "out"],
            [(f"{i}, {j}", C[i, j]) for i in range(n) for j in range(n)],
            model,
            "out[n, n] = C(q, dq) from the Christoffel symbols of D.",
        )
    )
    out.append(
        _emit_function(
            "gravity_vector",
            ["q", "p", "out"],
            [(f"{i}", G[i]) for i in range(n)],
            model,
            "out[n] = G(q) = dV/dq.",
        )
    )
    Cdq = C * dqv
    out.append(
        _emit_function(
            "bias",
            ["q", "dq", "p", "out"],
            [(f"{i}", Cdq[i] + G[i]) for i in range(n)],
            model,
            "out[n] = C(q, dq) dq + G(q).",
        )
    )
    dG = G.jacobian(qv)
    out.append(
        _emit_function(
            "gravity_jacobian",
            ["q", "p", "out"],
            [(f"{i}, {j}", dG[i, j]) for i in range(n) for j in range(n)],
            model,
            "out[i, j] = dG_i/dq_j.",
            symmetric=True,
        )
    )
    out.append(
        _emit_function(
            "mass_matrix_dq",
            ["q", "p", "out"],
            [
                (f"{k}, {i}, {j}", sp.diff(D[i, j], model.q[k]))
                for k in range(n)
                for i in range(n)
                for j in range(n)
            ],
            model,
            "out[k, i, j] = dD_ij/dq_k.",
            symmetric=True,
        )
    )
    out.append(
        _emit_function(
            "points",
            ["q", "p", "out"],
            [(f"{k}, {a}", pts[k][a]) for k in range(len(pts)) for a in range(2)],
            model,
            f"out[k] = (x, z) of the points {POINT_NAMES}, stance foot at the origin.",
        )
    )
    out.append(
        _emit_function(
            "point_jacobians",
            ["q", "p", "out"],
            [
                (f"{k}, {a}, {j}", jacs[k][a, j])
                for k in range(len(pts))
                for a in range(2)
                for j in range(n)
            ],
            model,
            "out[k, a, j] = d r_ka/dq_j.",
        )
    )
    jdot = [(J * dqv).jacobian(qv) * dqv for J in jacs]
    out.append(
        _emit_function(
            "point_jdot_dq",
            ["q", "dq", "p", "out"],
            [(f"{k}, {a}", jdot[k][a]) for k in range(len(pts)) for a in range(2)],
            model,
            "out[k, a] = (dJ_k/dt dq)_a, the velocity-product part of point accelerations.",
        )
    )
    out.append(
        _emit_function(
            "point_hessians",
            ["q", "p", "out"],
            [
                (f"{k}, {a}, {i}, {j}", sp.diff(pts[k][a], model.q[i], model.q[j]))
                for k in range(len(pts))
                for a in range(2)
                for i in range(n)
                for j in range(n)
            ],
            model,
            "out[k, a, i, j] = d2 r_ka/dq_i dq_j.",
            symmetric=True,
        )
    )
    out.append(
        _emit_function(
            "energy",
            ["q", "dq", "p", "out"],
            [("0", model.kinetic), ("1", model.potential)],
            model,
            "out = (kinetic, potential) energy; potential zero at stance-foot height.",
        )
    )
    out.append(_total_mass_source(model))
    icom = POINT_NAMES.index("com")
    out.append(
        _emit_function(
            "com_kinematics",
            ["q", "dq", "p", "out"],
            [(f"{a}, {j}", jacs[icom][a, j]) for a in range(2) for j in range(n)]
            + [(f"{a}, {n}", jdot[icom][a]) for a in range(2)],
            model,
            "out[a, j] = d r_com,a/dq_j (j < n), out[a, n] = (dJ_com/dt dq)_a.",
        )
    )
    out.append(
        _emit_function(
            "foot_and_hip",
            ["q", "p", "out"],
            [
                (f"{i}, {a}", pts[POINT_NAMES.index(k)][a])
                for i, k in enumerate(("swing_foot", "hip"))
                for a in range(2)
            ],
            model,
            "out[0] = (x, z) of the swing foot, out[1] of the hip (stance foot at the origin).",
        )
    )
    out.append(spd_solve_source(n))
    out.append(BATCH_KERNELS)
    angle_map = [[float(model.angle_map[i, j]) for j in range(n)] for i in range(n)]
    out.append(f"BODIES = {structure.bodies!r}")
    out.append(f"ANGLE_MAP = {angle_map!r}")
    out.append("")
    return "\n".join(out)


def spd_solve_source(n: int) -> str:
    """Source of ``solve_mass(A, b)``: ``b <- A^-1 b`` by ``A = L diag(d) L^T``
    written out for ``n`` unknowns (reads the lower triangle of ``A``, leaves
    ``A`` unchanged; returns ``det A = prod d``, not positive when ``A`` is
    not positive definite).  Checked against ``numpy.linalg.solve`` in
    ``tests/test_linalg.py``."""

    def l(i, j):  # noqa: E743 (the factor's entries)
        return f"l{i}_{j}"

    lines = [
        '@njit(cache=True, nogil=True, error_model="numpy")',
        "def solve_mass(A, b):",
        '    """b <- A^-1 b, A symmetric positive definite (lower triangle read): LDL^T."""',
    ]
    for j in range(n):
        sub = "".join(f" - {l(j, k)} * {l(j, k)} * d{k}" for k in range(j))
        lines += [f"    d{j} = A[{j}, {j}]{sub}", f"    e{j} = 1.0 / d{j}"]
        for i in range(j + 1, n):
            sub = "".join(f" - {l(i, k)} * {l(j, k)} * d{k}" for k in range(j))
            lines.append(f"    {l(i, j)} = (A[{i}, {j}]{sub}) * e{j}")
    for i in range(n):
        lines.append(f"    z{i} = b[{i}]" + "".join(f" - {l(i, k)} * z{k}" for k in range(i)))
    for i in range(n - 1, -1, -1):
        sub = "".join(f" - {l(k, i)} * x{k}" for k in range(i + 1, n))
        lines.append(f"    x{i} = z{i} * e{i}{sub}")
    lines += [f"    b[{i}] = x{i}" for i in range(n)]
    lines += ["    return " + " * ".join(f"d{j}" for j in range(n)), ""]
    return "\n".join(lines)


def _total_mass_source(model) -> str:
    """``total_mass(p)``: the sum of the body masses of the symbolic model.

    The masses are read off the model's centre of mass, ``sum(m r) /
    sum(m)``, and added in parameter-vector order (legs, hip, torso, disc),
    an order that does not depend on how sympy sorts the terms (floating-point
    addition is not associative: the ground reaction and the impact must not
    change in the last bit when sympy does).
    """
    import sympy as sp

    _, mtot = sp.fraction(model.points["com"][0])
    masses = {}
    for term in sp.Add.make_args(sp.expand(mtot)):
        coeff, sym = term.as_coeff_Mul()
        if not (sym.is_Symbol and sym.name in MASS_PARAMS and coeff.is_Integer and coeff > 0):
            raise ValueError(f"the total mass {mtot} is not a sum of body masses")
        masses[sym.name] = term
    names = [k for k in PARAM_NAMES if k in masses]
    pr = _printer()
    lines = [
        '@njit(cache=True, nogil=True, error_model="numpy")',
        "def total_mass(p):",
        f'    """The sum of the body masses [kg]: {mtot}."""',
    ]
    lines += [f"    {k} = p[P_{k.upper()}]" for k in names]
    lines.append(f"    return {' + '.join(pr.doprint(masses[k]) for k in names)}")
    lines.append("")
    return "\n".join(lines)


#: Hand-written batch kernels appended to every generated module (they call the
#: generated ones); used by the gait design to evaluate whole candidate orbits.
BATCH_KERNELS = '''
@njit(cache=True, nogil=True, error_model="numpy")
def swing_foot_batch(Q, p, out):
    """out[i] = (height above the ground line, distance ahead) of the swing foot."""
    P = np.empty((NPOINTS, 2))
    cs = math.cos(p[P_SLOPE])
    sn = math.sin(p[P_SLOPE])
    for i in range(Q.shape[0]):
        points(Q[i], p, P)
        out[i, 0] = P[PT_SWING_FOOT, 0] * sn + P[PT_SWING_FOOT, 1] * cs
        out[i, 1] = P[PT_SWING_FOOT, 0] * cs - P[PT_SWING_FOOT, 1] * sn


@njit(cache=True, nogil=True, error_model="numpy")
def orbit_inverse_dynamics(Q, DQ, DDQ, SIGMA, p, U, GRF):
    """Along a path with prescribed q, the velocities and accelerations of all
    coordinates but the first (q_d), and the momentum sigma_N = SIGMA: fill
    DQ[:, 0] from sigma_N = D_N dq, DDQ[:, 0] from the unactuated last row
    D_N ddq + H_N = 0, the inputs U = (D ddq + H)[:-1] and the stance ground
    reaction GRF = (tangential, normal) in the slope frame."""
    n = Q.shape[1]
    D = np.empty((n, n))
    H = np.empty(n)
    J = np.empty((NPOINTS, 2, n))
    JD = np.empty((NPOINTS, 2))
    mtot = total_mass(p)
    cs = math.cos(p[P_SLOPE])
    sn = math.sin(p[P_SLOPE])
    for i in range(Q.shape[0]):
        q = Q[i]
        dq = DQ[i]
        ddq = DDQ[i]
        mass_matrix(q, p, D)
        s = SIGMA[i]
        for j in range(1, n):
            s -= D[n - 1, j] * dq[j]
        dq[0] = s / D[n - 1, 0]
        bias(q, dq, p, H)
        a = H[n - 1]
        for j in range(1, n):
            a += D[n - 1, j] * ddq[j]
        ddq[0] = -a / D[n - 1, 0]
        for k in range(n - 1):
            acc = H[k]
            for j in range(n):
                acc += D[k, j] * ddq[j]
            U[i, k] = acc
        point_jacobians(q, p, J)
        point_jdot_dq(q, dq, p, JD)
        ax = JD[PT_COM, 0]
        az = JD[PT_COM, 1]
        for j in range(n):
            ax += J[PT_COM, 0, j] * ddq[j]
            az += J[PT_COM, 1, j] * ddq[j]
        fx = mtot * ax
        fz = mtot * (az + p[P_GRAVITY])
        GRF[i, 0] = fx * cs - fz * sn
        GRF[i, 1] = fx * sn + fz * cs
'''


#: the markers of the structure block of a specialized source (:func:`specialize`)
BLOCK_START = "# <structure>"
BLOCK_END = "# </structure>"


def specialize(source: Path, title: str, constants: str, providers=()) -> str:
    """The text of a generated module from the real, linted source ``source``
    (``closedloop/_glue.py`` and its siblings): its structure block (the lines
    from :data:`BLOCK_START` to :data:`BLOCK_END`, which in the source import
    :mod:`discwalker.closedloop._reference` for readers and linters) replaced
    by ``constants`` (source lines ``NAME = value``) and explicit imports, from
    the generated ``providers`` modules (in order), of every name the source
    uses and does not define.  A name that nothing defines raises
    ``NameError`` here, at generation, not inside numba.  ``title``: the
    header comment (what was generated, for which structure)."""
    import ast
    import builtins

    text = source.read_text()
    start, end = text.index(BLOCK_START), text.index(BLOCK_END)
    end = text.index("\n", end) + 1
    body = text[:start] + text[end:]
    tree = ast.parse(body)
    top = set()  # what the body itself binds at module level
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            top.add(node.name)
        elif isinstance(node, ast.Import | ast.ImportFrom):
            top |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                top |= {n.id for n in ast.walk(t) if isinstance(n, ast.Name)}
    bound = set(top)  # ... and anywhere (locals, arguments)
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            bound.add(node.id)
        elif isinstance(node, ast.arg):
            bound.add(node.arg)
    defined = set()  # what the block's own lines define: constants, functions, imports
    for node in ast.parse(constants).body:
        if isinstance(node, ast.Assign):
            defined |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.FunctionDef):
            defined.add(node.name)
        elif isinstance(node, ast.Import | ast.ImportFrom):
            defined |= {a.asname or a.name for a in node.names}
    loads = {
        n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)
    }
    wanted = loads - top - defined - set(dir(builtins))
    imports, found = [], set()
    for mod in providers:
        names = sorted(n for n in wanted - found if hasattr(mod, n) and not n.startswith("__"))
        if names:
            imports.append(
                f"from {mod.__name__} import (\n" + "".join(f"    {n},\n" for n in names) + ")"
            )
            found |= set(names)
    missing = sorted(wanted - found - bound)
    if missing:
        raise NameError(f"{source.name}: no definition of {', '.join(missing)} for {title}")
    block = "\n".join(
        [
            f"{BLOCK_START} {title}: generated by discwalker; do not edit",
            *imports,
            constants.rstrip(),
            BLOCK_END,
        ]
    )
    head = (
        f"# Generated from discwalker/{source.parent.name}/{source.name} ({title}); do not edit.\n"
    )
    return head + text[:start] + block + "\n" + text[end:]


def _import_file(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # numba's cache rebuilds environments by module name
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return mod


#: the last line of a generated module: its name and the SHA-256 of the text
#: before it, written last (a file cut short by a killed first compile or a
#: full disk, emptied, or edited, has no valid marker and is rebuilt)
_MARKER = "# discwalker generated module {name}, complete, sha256 {digest}\n"


def _with_marker(name: str, text: str) -> str:
    """``text`` (ending with a newline) followed by its completion marker."""
    if not text.endswith("\n"):
        text += "\n"
    digest = hashlib.sha256(text.encode()).hexdigest()
    return text + _MARKER.format(name=name, digest=digest)


def check_generated(name: str, path: Path) -> str | None:
    """Why the generated module at ``path`` cannot be used (``None``: it is
    complete): missing, unreadable, no completion marker, another module's
    marker, or text that does not match the marker's digest."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        return f"cannot read it ({exc.strerror})"
    body, sep, last = data.rstrip(b"\n").rpartition(b"\n")
    if not sep or not last.startswith(b"# discwalker generated module "):
        return "it is incomplete (no completion marker: cut short or emptied)"
    try:
        text = body.decode() + "\n"
    except UnicodeDecodeError:
        return "it is not text"
    if _with_marker(name, text).encode() != data:
        return "its text does not match its completion marker (damaged or edited)"
    return None


def _write_generated(name: str, directory: Path, path: Path, make_text) -> None:
    """Write the module atomically (temporary file + rename), marker last."""
    directory.mkdir(parents=True, exist_ok=True)
    text = _with_marker(name, make_text())
    fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_generated(name: str, make_text, what: str = "") -> ModuleType:
    """Import the generated module ``name`` from the cache, writing it first
    with ``make_text()`` if it is not there yet.

    Writes are atomic (temporary file + rename), so concurrent processes
    (Dask workers) never import half a file.  Before a cached module is
    imported it is checked (:func:`check_generated`: the fingerprint is in
    its name, the completion marker written last holds the name and the
    digest of the text); a damaged one is rebuilt, with a notice.  The check,
    the write and the import (which compiles the module's callbacks) hold the
    module's :func:`generation_lock`, so concurrent processes compile it once.
    """
    if name in _LOADED:
        return _LOADED[name]
    from ..progress import notice

    directory = cache_root() / name
    path = directory / f"{name}.py"
    with generation_lock(directory, what or name):
        if path.exists():
            why = check_generated(name, path)
            if why is not None:
                notice(
                    f"the cached code of {what or name} ({path}) is damaged: {why}; rebuilding it"
                )
                shutil.rmtree(directory / "__pycache__", ignore_errors=True)
                _write_generated(name, directory, path, make_text)
        else:
            notice(f"generating {what or name} (first use; cached in {directory.parent})")
            _write_generated(name, directory, path, make_text)
        if not _numba_cached(name, directory):
            notice(f"compiling {what or name} with numba (first use only; this takes a while)")
        mod = _import_file(name, path)
    _LOADED[name] = mod
    return mod


#: the lock file in a generated module's cache folder (:func:`generation_lock`)
GENERATION_LOCK = ".lock"


@contextlib.contextmanager
def generation_lock(directory: Path, what: str):
    """An exclusive ``fcntl.flock`` on the cache folder of one generated
    module while it is checked, written and imported: the import compiles
    the module's ``cfunc`` callbacks (and the kernels they call) and writes
    numba's cache, so processes that need the same module on a cold cache
    (pytest-xdist or Dask workers) compile it once; the others wait (with a
    notice), then load the cache.  The kernel releases the lock when its
    holder dies.  Best effort: where the folder cannot be written or locked
    (no ``fcntl``: Windows), the module is loaded without it."""
    from ..progress import notice

    try:
        import fcntl

        directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(directory / GENERATION_LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            notice(f"compiling {what}: another process is compiling it; waiting (first use only)")
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:  # a file system without locks: go on without
            pass
        yield
    finally:
        os.close(fd)


def _numba_cached(name: str, directory: Path) -> bool:
    """Whether numba has cached compiled code of the generated module ``name``:
    its index files (``*.nbi``) in ``NUMBA_CACHE_DIR`` (where
    :func:`configure_numba_cache` points numba: one folder per module,
    ``<name>_<hash of its path>``) or next to the source (``__pycache__``)."""
    if any(directory.glob("__pycache__/*.nbi")):
        return True
    root = os.environ.get("NUMBA_CACHE_DIR")
    return bool(root) and any(Path(root).glob(f"{name}_*/*.nbi"))


def load_kernels(structure) -> ModuleType:
    """Import (generating on first use) the kernel module of ``structure``."""
    name = f"dwgen_{structure.key}_{source_fingerprint()}"
    return load_generated(
        name, lambda: generate_source(structure), f"the dynamics of {structure.key} (sympy)"
    )
