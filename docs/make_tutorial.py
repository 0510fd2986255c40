"""Regenerate docs/tutorial.md: run every command it shows, paste the outputs.

    python docs/make_tutorial.py        # about two minutes

The commands run in a temporary directory holding examples/my_walker.toml;
images the tutorial shows are copied to docs/images/.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


#: what the commands run with: the progress bars and first-use notices silenced
ENV = {"DISCWALKER_QUIET": "1"}


def shell(cmd: str, cwd: Path) -> subprocess.CompletedProcess:
    """``cmd`` run by the shell in ``cwd`` with :data:`ENV`."""
    env = {**os.environ, **ENV}
    return subprocess.run(cmd, shell=True, cwd=cwd, capture_output=True, text=True, env=env)


def run(cmd: str, cwd: Path, execute=shell) -> str:
    """``$ cmd`` and what it printed (stdout, then stderr), run by ``execute``
    (:func:`shell`, or a stand-in with its signature and :data:`ENV`)."""
    res = execute(cmd, cwd)
    out = (res.stdout + res.stderr).rstrip()
    # Dask's notice that another cluster (someone else's) holds the dashboard port
    # says nothing about the command: keep it out of the tutorial
    out = re.sub(
        r"\n\S*distributed/node.py:\d+: UserWarning: Port \d+ is already in use\.\n"
        r"Perhaps you already have a cluster running\?\n"
        r"Hosting the HTTP server on port \d+ instead\n  warnings.warn\($",
        "",
        out,
        flags=re.M,
    )
    code = "" if res.returncode == 0 else f"\n(exit code {res.returncode})"
    return f"$ {cmd}\n{out}{code}"


#: the tutorial's commands, by the template key of their output (run in order,
#: in a folder prepared by :func:`prepare`)
_G = "--robot my_walker.toml --gait gait.json"
COMMANDS = {
    "show": "discwalker robots show my_walker.toml",
    "bad": "discwalker robots show bad.toml",
    "design": "discwalker design --robot my_walker.toml --step-angle 12 --out gait.json",
    "gains": f"discwalker gains {_G} --points 9 --out gains",
    "walk": f"discwalker simulate {_G} --from-rest=-10,-20 --steps 30 --out walk --animate",
    "poincare": f"discwalker poincare {_G}",
    "basin": f"discwalker basin {_G} --grid 25x25 --steps 15 --out basin --quiet",
    "mc": f"discwalker montecarlo {_G} --samples 16 --level 0.1 --steps 30 --out mc --quiet",
    "errors": (
        f"discwalker simulate {_G} --from-rest=-10,-20 --steps 30 "
        "--plant-error masses=+10%,inertias=-10% --regulate-disc"
    ),
    "hzd": f"discwalker simulate {_G} --controller hzd --from-rest=-10,-20",
    "badarg": f"discwalker simulate {_G} --beta0 -1",
    "run": "discwalker run exp.toml",
    "passive": "discwalker passive --robot compass_gait",
}


def prepare(tmp: Path) -> str:
    """The tutorial's folder: my_walker.toml, bad.toml (com = 0.9) and exp.toml
    (examples/paper_from_rest.toml, verbatim); returns exp.toml's text."""
    shutil.copy(ROOT / "examples" / "my_walker.toml", tmp)
    (tmp / "bad.toml").write_text(
        (ROOT / "examples" / "my_walker.toml").read_text().replace("com = 0.3", "com = 0.9")
    )
    exp = (ROOT / "examples" / "paper_from_rest.toml").read_text()
    (tmp / "exp.toml").write_text(exp)
    return exp


def outputs(tmp: Path, execute=shell) -> dict:
    """Every command of :data:`COMMANDS` run in order in ``tmp`` (prepared by
    :func:`prepare`) by ``execute`` (see :func:`run`): ``{key: "$ command\\noutput"}``,
    with ``tmp`` written as /tmp/tutorial (``tests/test_tutorial_outputs.py``
    reruns them)."""
    return {
        key: run(cmd, tmp, execute).replace(str(tmp), "/tmp/tutorial")
        for key, cmd in COMMANDS.items()
    }


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="dwtutorial"))
    exp = prepare(tmp)
    o = outputs(tmp)
    import json

    out_line = next(ln for ln in exp.splitlines() if ln.startswith("out = "))
    out_dir = out_line.split('"')[1]
    o["manifest_cmd"] = json.loads((tmp / out_dir / "manifest.json").read_text())[
        "command"
    ].replace(str(tmp), "/tmp/tutorial")
    (DOCS / "images").mkdir(exist_ok=True)
    shutil.copy(tmp / "basin" / "basin.png", DOCS / "images" / "basin_my_walker.png")
    text = (DOCS / "tutorial.md.in").read_text()
    for k, v in o.items():
        text = text.replace("{{" + k + "}}", v)
    text = text.replace(
        "{{robot_toml}}", (ROOT / "examples" / "my_walker.toml").read_text().strip()
    )
    text = text.replace("{{exp_toml}}", exp.strip())
    (DOCS / "tutorial.md").write_text(text)
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"wrote {DOCS / 'tutorial.md'}", file=sys.stderr)


if __name__ == "__main__":
    main()
