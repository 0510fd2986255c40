"""Every command docs/tutorial.md shows, rerun: its output is the page's
(issue 22: the tutorial's outputs were pasted once and never recomputed).

The tutorial's robot has a shipped reference gait (``app/reference_gaits``,
``python -m discwalker.app.record_gaits my_walker``), so its numbers are the
same on every machine; only wall times differ (``in 6.5 s``), and they are
left out of the comparison."""

from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import pytest

from conftest import discwalker_cli

ROOT = Path(__file__).resolve().parents[1]
#: what a run prints that is not its result: wall times
WALL_TIME = re.compile(r"\bin \d+(\.\d+)? s\b")


def make_tutorial():
    spec = importlib.util.spec_from_file_location(
        "make_tutorial", ROOT / "docs" / "make_tutorial.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _blocks(text: str) -> dict[str, str]:
    """``{command: its block}`` of the page's fenced blocks that start with ``$ ``."""
    out = {}
    for block in re.findall(r"```\n(\$ .*?)\n```", text, flags=re.S):
        out[block.splitlines()[0][2:]] = block
    return out


def _normal(block: str) -> list[str]:
    return [WALL_TIME.sub("in _ s", ln.rstrip()) for ln in block.splitlines()]


def in_process(environ: dict):
    """A stand-in for make_tutorial's shell: each ``discwalker ...`` command
    through :func:`conftest.discwalker_cli` (in this process unless it starts
    Dask workers), with ``environ`` set meanwhile."""

    def execute(cmd: str, cwd: Path):
        argv = shlex.split(cmd)
        assert argv[0] == "discwalker", cmd
        return discwalker_cli(*argv[1:], cwd=cwd, environ=environ)

    return execute


@pytest.mark.slow
def test_every_tutorial_command_gives_its_documented_output(tmp_path):
    mt = make_tutorial()
    exp = mt.prepare(tmp_path)
    assert exp == (ROOT / "examples" / "paper_from_rest.toml").read_text()
    page = (ROOT / "docs" / "tutorial.md").read_text()
    documented = _blocks(page)
    assert f"```toml\n{exp.strip()}\n```" in page  # the tutorial's exp.toml is the example's
    fresh = mt.outputs(tmp_path, in_process(mt.ENV))
    assert set(mt.COMMANDS) == set(fresh)
    stale = []
    for key, cmd in mt.COMMANDS.items():
        want = documented.get(cmd)
        assert want is not None, f"docs/tutorial.md does not show `{cmd}`"
        if _normal(want) != _normal(fresh[key]):
            stale.append(f"{cmd}:\n--- page\n{want}\n--- now\n{fresh[key]}")
    assert not stale, "stale tutorial outputs (run `python docs/make_tutorial.py`):\n" + "\n".join(
        stale
    )
