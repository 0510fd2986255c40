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


def run(cmd: str, cwd: Path) -> str:
    env = {**os.environ, "DISCWALKER_QUIET": "1"}
    res = subprocess.run(cmd, shell=True, cwd=cwd, capture_output=True, text=True, env=env)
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


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="dwtutorial"))
    shutil.copy(ROOT / "examples" / "my_walker.toml", tmp)
    (tmp / "bad.toml").write_text(
        (ROOT / "examples" / "my_walker.toml").read_text().replace("com = 0.3", "com = 0.9")
    )
    exp = (ROOT / "examples" / "paper_from_rest.toml").read_text()
    exp = exp.replace(
        'out = "results/paper_from_rest"  # relative to this file\'s folder',
        'out = "paper_from_rest"  # relative to this file\'s folder',
    )
    assert 'out = "paper_from_rest"' in exp, "examples/paper_from_rest.toml changed its out line"
    exp = exp.replace("animate = true", "animate = false")
    assert 'out = "paper_from_rest"' in exp and "animate = false" in exp, exp
    (tmp / "exp.toml").write_text(exp)
    R = "discwalker"
    g = "--robot my_walker.toml --gait gait.json"
    o = {
        "show": run(f"{R} robots show my_walker.toml", tmp),
        "bad": run(f"{R} robots show bad.toml", tmp),
        "design": run(f"{R} design --robot my_walker.toml --step-angle 12 --out gait.json", tmp),
        "gains": run(f"{R} gains {g} --points 9 --out gains", tmp),
        "walk": run(f"{R} simulate {g} --from-rest=-10,-20 --steps 30 --out walk --animate", tmp),
        "poincare": run(f"{R} poincare {g}", tmp),
        "basin": run(f"{R} basin {g} --grid 25x25 --steps 15 --out basin --quiet", tmp),
        "mc": run(f"{R} montecarlo {g} --samples 16 --level 0.1 --steps 30 --out mc --quiet", tmp),
        "errors": run(
            f"{R} simulate {g} --from-rest=-10,-20 --steps 30 "
            "--plant-error masses=+10%,inertias=-10% --regulate-disc",
            tmp,
        ),
        "hzd": run(f"{R} simulate {g} --controller hzd --from-rest=-10,-20", tmp),
        "badarg": run(f"{R} simulate {g} --beta0 -1", tmp),
        "run": run(f"{R} run exp.toml", tmp),
        "passive": run(f"{R} passive --robot compass_gait", tmp),
    }
    import json

    o["manifest_cmd"] = json.loads((tmp / "paper_from_rest" / "manifest.json").read_text())[
        "command"
    ].replace(str(tmp), "/tmp/tutorial")
    (DOCS / "images").mkdir(exist_ok=True)
    shutil.copy(tmp / "basin" / "basin.png", DOCS / "images" / "basin_my_walker.png")
    text = (DOCS / "tutorial.md.in").read_text()
    for k, v in o.items():
        text = text.replace("{{" + k + "}}", v.replace(str(tmp), "/tmp/tutorial"))
    text = text.replace(
        "{{robot_toml}}", (ROOT / "examples" / "my_walker.toml").read_text().strip()
    )
    text = text.replace("{{exp_toml}}", exp.strip())
    (DOCS / "tutorial.md").write_text(text)
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"wrote {DOCS / 'tutorial.md'}", file=sys.stderr)


if __name__ == "__main__":
    main()
