"""The package's import graph obeys the layer order of docs/architecture.md.

Every ``import`` and ``from ... import`` in the package (module level and
inside functions), the closed loop's generated modules' sources included, is read with ``ast``; the
test fails on an import of a higher layer or on any import cycle between
modules, so the one-way data flow stays true as the code grows.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import discwalker

PACKAGE = Path(discwalker.__file__).parent

#: lowest first; a module may import its own layer and the layers before it
LAYERS = (
    ("errors", "progress", "blas", "cachedir", "interrupts", "files", "checks"),
    ("description",),
    ("dynamics",),
    ("impact",),
    ("gait",),
    ("control",),
    ("sim",),
    ("closedloop",),
    ("analysis",),
    ("export",),
    ("viz",),
    ("app",),
    ("cli", "__main__"),  # python -m discwalker runs the cli
)
RANK = {name: i for i, names in enumerate(LAYERS) for name in names}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of the discwalker modules that ``path`` imports."""
    text = path.read_text()
    mod = _module_name(path)
    is_pkg = path.name == "__init__.py"
    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = [target] if node.module else [f"{target}.{a.name}" for a in node.names]
            for name in names:
                if name.startswith("discwalker"):
                    out.add(name)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("discwalker")}
    return out


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _graph() -> dict[str, set[str]]:
    files = sorted(PACKAGE.rglob("*.py"))
    known = {_module_name(f) for f in files}
    graph = {}
    for f in files:
        name = _module_name(f)
        targets = set()
        for t in _imports(f):
            while t not in known and "." in t:  # "from pkg import name" of a non-module
                t = t.rsplit(".", 1)[0]
            targets.add(t)
        graph[name] = targets - {name}
    return graph


def test_every_subpackage_has_a_layer():
    subpackages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    modules = {p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    assert subpackages | modules == set(RANK), (
        "a top-level module or subpackage is not in LAYERS (docs/architecture.md)"
    )


def _violations(graph) -> list[str]:
    bad = []
    for mod, targets in graph.items():
        src = _layer(mod)
        if src is None:  # the top-level facade re-exports lazily
            continue
        for t in targets:
            dst = _layer(t)
            if dst is not None and RANK[dst] > RANK[src]:
                bad.append(f"{mod} ({src}) imports {t} ({dst})")
    return sorted(bad)


def test_no_import_of_a_higher_layer():
    bad = _violations(_graph())
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_no_import_cycles():
    graph = _graph()
    # packages import their modules in __init__; a module importing its own
    # package's __init__ is then a cycle, so that counts too
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in graph.get(n, ()):
            if m == "discwalker":
                continue
            if state.get(m) == 1:
                cycles.append(" -> ".join(stack[stack.index(m) :] + [m]))
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_checker_is_not_vacuous():
    """The reader finds a relative import two levels up and a function-local
    one, and an upward import in a made-up graph is reported."""
    found = _imports(PACKAGE / "dynamics" / "robot.py")
    assert "discwalker.description.loader" in found
    assert "discwalker.description.urdf" in found  # imported inside a method
    fake = {"discwalker.dynamics.robot": {"discwalker.gait.gait", "discwalker.errors"}}
    assert _violations(fake) == [
        "discwalker.dynamics.robot (dynamics) imports discwalker.gait.gait (gait)"
    ]


#: a module longer than this says why in its docstring, in a paragraph "Length: ..."
MAX_LINES = 500


def test_long_modules_say_why_in_their_docstring():
    unexplained = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text()
        if len(text.splitlines()) > MAX_LINES:
            doc = ast.get_docstring(ast.parse(text)) or ""
            if not re.search(r"^Length: \S", doc, re.M):
                unexplained.append(f"{path.relative_to(PACKAGE)} ({len(text.splitlines())} lines)")
    assert not unexplained, f"over {MAX_LINES} lines without a 'Length:' reason: {unexplained}"


def test_the_closed_loops_generated_modules_are_their_sources_specialized(tmp_path):
    """The closed loop's compiled modules are generated from real, linted
    sources (``closedloop/_glue.py``, ``_sample.py``, ``_sense.py``, ``_mujoco.py``): the
    generated text is the source with only its structure block replaced (by
    the structure's constants and explicit imports of every name it uses from
    the generated kernels), and it passes pyflakes' checks (ruff's F rules:
    no undefined or unused name) on its own."""
    import subprocess
    import sys

    import discwalker as dw
    from discwalker.closedloop.loop import loop_source, sampled_source, sensing_source
    from discwalker.closedloop.mujoco_engine import sample_kernels_source
    from discwalker.dynamics.codegen import BLOCK_END, BLOCK_START

    r = dw.load_robot("compass_disc")
    for make, src in (
        (loop_source, "_glue.py"),
        (sampled_source, "_sample.py"),
        (sensing_source, "_sense.py"),
        (sample_kernels_source, "_mujoco.py"),
    ):
        text = make(r)
        source = (PACKAGE / "closedloop" / src).read_text()

        def outside(t):
            a, b = t.index(BLOCK_START), t.index(BLOCK_END)
            return t[:a], t[b:]

        head, tail = outside(text)
        s_head, s_tail = outside(source)
        assert head.split("\n", 1)[1] == s_head and tail == s_tail, src  # the source, verbatim
        assert "_reference" not in text.split(BLOCK_START)[1].split(BLOCK_END)[0]
        (tmp_path / src).write_text(text)
    ruff = [sys.executable, "-m", "ruff", "check", "--isolated", "--select", "F,E9", str(tmp_path)]
    res = subprocess.run(ruff, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
