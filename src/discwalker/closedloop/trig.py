"""Kernels that share their trigonometry: variants of generated dynamics
kernels that read ``sin`` and ``cos`` of the coordinates from a table
instead of computing them.

The sympy-generated kernels (:mod:`discwalker.dynamics.codegen`) each
evaluate the sines and cosines they need: the mass matrix, the bias, the
points' Jacobians and their ``dJ/dt dq`` of the compass with a disc compute
``sin``/``cos`` of the same three angles twelve times at one state.  The
EKF's prediction (``closedloop/_estimator.py``) evaluates all four at its
estimate every sample, and half of its finite differences only change the
speeds.  :func:`trig_source` writes, from the text of a structure's kernel
module, a module with

* ``trig_values(q, tr)``: ``tr[k]`` the ``k``-th distinct ``math.sin(...)``
  or ``math.cos(...)`` of the named kernels (``NTRIG`` of them), each from
  the same expression of the same locals (``q_r = q[1]``) as in the kernel;
* ``<kernel>_t(q, [dq,] tr, p, out)``: the kernel with each of those calls
  replaced by its entry ``tr[k]``, all else as generated.

An entry is the same floating-point operations on the same inputs as the
call it replaces, so a variant's results equal the kernel's to the last bit
(``tests/test_estimation.py`` compares them on random states; the walks'
records do not move).  Calls whose argument holds anything but the
coordinates' locals (a parameter) stay in the kernel.
"""

from __future__ import annotations

import ast

#: the kernels the EKF's prediction evaluates at each sample (and the rigid
#: engine's sensors at the true state, with the centre of mass's kinematics)
TRIG_KERNELS = ("mass_matrix", "bias", "point_jacobians", "point_jdot_dq", "com_kinematics")


def _coordinate_locals(fn: ast.FunctionDef) -> dict[str, str]:
    """``{name: source}`` of a kernel's ``name = q[i]`` lines."""
    out = {}
    for st in fn.body:
        if (
            isinstance(st, ast.Assign)
            and len(st.targets) == 1
            and isinstance(st.targets[0], ast.Name)
            and isinstance(st.value, ast.Subscript)
            and isinstance(st.value.value, ast.Name)
            and st.value.value.id == "q"
        ):
            out[st.targets[0].id] = ast.unparse(st)
    return out


def _pure_expressions(fn: ast.FunctionDef, loc: dict[str, str]) -> dict[str, ast.expr]:
    """``{name: expression in the coordinates' locals}`` of the kernel's
    temporaries that are arithmetic of those locals alone (sympy's common
    subexpressions, ``t0 = q_N - q_r``), in their order."""
    pure: dict[str, ast.expr] = {v: ast.Name(v, ast.Load()) for v in loc}

    class Sub(ast.NodeTransformer):
        def visit_Name(self, node):
            return pure[node.id]

    for st in fn.body:
        if not (
            isinstance(st, ast.Assign)
            and len(st.targets) == 1
            and isinstance(st.targets[0], ast.Name)
        ):
            continue
        name = st.targets[0].id
        if name in loc:
            continue
        ok = all(
            isinstance(
                n,
                ast.BinOp
                | ast.UnaryOp
                | ast.Constant
                | ast.Name
                | ast.operator
                | ast.unaryop
                | ast.Load,
            )
            for n in ast.walk(st.value)
        ) and all(n.id in pure for n in ast.walk(st.value) if isinstance(n, ast.Name))
        if ok:
            pure[name] = Sub().visit(ast.parse(ast.unparse(st.value), mode="eval").body)
    return pure


def _trig_calls(fn: ast.FunctionDef, pure: dict[str, ast.expr]):
    """``(call, key)``: the ``math.sin``/``math.cos`` calls of ``fn`` whose
    argument is arithmetic of the coordinates' locals, and that call's text
    in the locals alone (the table's key)."""

    class Sub(ast.NodeTransformer):
        def visit_Name(self, node):
            return pure[node.id]

    for node in ast.walk(fn):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and isinstance(node.func.value, ast.Name)
            and node.func.value.id == "math"
            and node.func.attr in ("sin", "cos")
            and len(node.args) == 1
        ):
            arg = node.args[0]
            if all(n.id in pure for n in ast.walk(arg) if isinstance(n, ast.Name)):
                sub = Sub().visit(ast.parse(ast.unparse(arg), mode="eval").body)
                yield node, f"math.{node.func.attr}({ast.unparse(sub)})"


class _Replace(ast.NodeTransformer):
    def __init__(self, keys: dict[int, int]):
        self.keys = keys  # id(call node) -> table entry

    def visit_Call(self, node):
        if id(node) in self.keys:
            return ast.Subscript(
                ast.Name("tr", ast.Load()), ast.Constant(self.keys[id(node)]), ast.Load()
            )
        self.generic_visit(node)
        return node


def trig_source(kernel_text: str, kernels=TRIG_KERNELS) -> str:
    """The text of the shared-trigonometry module (module docstring) of the
    generated kernel module ``kernel_text``, for ``kernels``."""
    tree = ast.parse(kernel_text)
    fns = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    first = min(n.lineno for n in tree.body if isinstance(n, ast.FunctionDef))
    first = min(first, *(d.lineno for n in fns.values() for d in n.decorator_list))
    header = "\n".join(kernel_text.splitlines()[: first - 1])
    table: dict[str, int] = {}
    local_src: dict[str, str] = {}
    copies = {}
    for name in kernels:
        fn = ast.parse(ast.unparse(fns[name])).body[0]  # a copy, transformed below
        loc = _coordinate_locals(fn)
        pure = _pure_expressions(fn, loc)
        keys = {}
        for call, key in _trig_calls(fn, pure):
            if key not in table:
                table[key] = len(table)
                used = {n.id for n in ast.walk(ast.parse(key)) if isinstance(n, ast.Name)}
                for v in used - {"math"}:
                    local_src.setdefault(v, loc[v])
            keys[id(call)] = table[key]
        copies[name] = (_Replace(keys).visit(fn), keys)
    out = [header.rstrip(), "", f"NTRIG = {len(table)}", ""]
    body = [f"    {local_src[v]}" for v in sorted(local_src)]
    body += [f"    tr[{k}] = {key}" for key, k in table.items()]
    out += [
        '@njit(cache=True, nogil=True, error_model="numpy")',
        "def trig_values(q, tr):",
        '    """tr[k]: the sines and cosines the *_t kernels read (closedloop/trig.py)."""',
        *(body or ["    pass"]),
        "",
    ]
    for name in kernels:
        fn = copies[name][0]
        fn.name = f"{name}_t"
        args = fn.args.args
        at = 2 if args[1].arg == "dq" else 1
        args.insert(at, ast.arg("tr"))
        doc = ast.get_docstring(fn) or ""
        fn.body[0] = ast.Expr(
            ast.Constant(f"{doc}  With the table tr of trig_values(q, tr) (closedloop/trig.py).")
        )
        out += [ast.unparse(ast.fix_missing_locations(fn)), ""]
    return "\n".join(out) + "\n"
