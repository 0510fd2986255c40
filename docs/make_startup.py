"""Write docs/start-up.md from docs/start-up.md.in with the numbers of the runs.

    python docs/make_startup.py              # about a minute (first use compiles torso_disc)
    python docs/make_startup.py --out DIR    # writes DIR/docs/start-up.md instead

Every ``{{name}}`` of the template is a number or a status line computed here
(:func:`compute`): ``discwalker simulate`` from its default rest posture
(:func:`discwalker.app.runs.run_walk`, 50 steps) for ``torso_disc`` at the
gains of the template (``gamma`` = 0.01 and the scaling rule's
of docs/gains.md, the default ``gamma = auto``) and for
``compass_disc`` at the paper's gains, and for the kneed ``rabbit_disc`` at
``gamma = auto`` (the scaling rule's value), each from its default rest
posture (for ``rabbit_disc`` its gait's post-impact posture): with the start-up rule (the default),
without it on real ground, and without it on ideal ground (the friction that
start needs).  ``tests/test_startup.py`` renders it again
and fails when the committed file differs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # docs/_fill.py
from _fill import fill  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = ROOT / "docs" / "start-up.md.in"
TARGET = "docs/start-up.md"
#: the runs: (key, robot, gamma); every other option at its default
CASES = (
    ("t01", "torso_disc", 0.01),
    ("tauto", "torso_disc", "auto"),
    ("c", "compass_disc", 0.35),
    ("r", "rabbit_disc", "auto"),
)
STEPS = 50


#: the friction cone alone: ideal actuators (the motors' start is docs/motors.md's)
IDEAL = {"motors": "ideal"}


def walk(robot: str, gamma, **options):
    """``discwalker simulate --robot ROBOT --gamma GAMMA`` (from rest) as a run."""
    from discwalker.app.experiment import Experiment
    from discwalker.app.runs import run_walk

    values = {"robot": robot, "gamma": gamma, "steps": STEPS, **IDEAL, **options}
    return run_walk(Experiment.from_values(values))


def peak_demand(tr, step: int | None = None) -> float:
    """Peak ``|F_t / F_n|`` of the stance foot (dense series and impacts),
    over the whole walk or in one step."""
    steps = tr.steps if step is None else tr.steps[step : step + 1]
    return max(s.required_friction for s in steps)


def bound(x: float) -> str:
    """``< 1e-9`` below that (round-off: not reproducible digit for digit), else 2 digits."""
    return "< 1e-9" if x < 1e-9 else f"{x:.1e}"


def case_values(key: str, robot: str, gamma) -> dict:
    """The numbers of one robot and gain (keys prefixed ``start_<key>_``)."""
    from discwalker.control.envelope import limit_names

    on = walk(robot, gamma)
    plain = walk(robot, gamma, startup="off")
    ideal = walk(robot, gamma, startup="off", ideal_ground=True)
    tr = on.trajectory
    nr = on.model.n_shape
    y = tr.steps[-1].y_minus
    first = tr.step_index == 0
    q0 = on.scenario.x0[: on.model.n]
    knees = [q0[on.model.index(c)] for c in ("q_ks", "q_kw") if c in on.model.coordinates]
    v = {
        "qN": f"{np.degrees(q0[on.model.index('q_N')]):.3g}",
        "knees": ", ".join(f"{k:.3g}" for k in knees) or "-",
        "gamma": f"{on.controller.gamma:.3g}",
        "mu": f"{on.plant.params.environment.friction:g}",
        "status": tr.status.message,
        "plain_status": plain.trajectory.status.message,
        "ideal_status": ideal.trajectory.status.message,
        "ideal_demand": f"{peak_demand(ideal.trajectory, 0):.3f}",
        "demand0": f"{peak_demand(tr, 0):.3f}",
        "demand_rest": f"{max(s.required_friction for s in tr.steps[1:]):.3f}",
        "limited0": f"{tr.steps[0].limited_time:.3g}",
        "limited_any": ", ".join(limit_names(np.bitwise_or.reduce(tr.limited))) or "none",
        "limited_after": ", ".join(limit_names(np.bitwise_or.reduce(tr.limited[~first]))) or "none",
        "dv_shape": f"{tr.dv[first, 0].max():.3g}",
        "dv_rest": f"{tr.dv[first, 1].max():.3g}",
        "period0": f"{tr.steps[0].period:.2f}",
        "period0_ideal": f"{ideal.trajectory.steps[0].period:.2f}",
        "period": f"{tr.steps[-1].period:.4f}",
        "hr": bound(np.max(np.abs(y[:nr]))),
        "c": bound(abs(y[-1])),
        "torque0": f"{tr.steps[0].max_torque[0]:.0f}",
        "torque": f"{tr.steps[-1].max_torque[0]:.0f}",
        "disc0": f"{tr.steps[0].max_disc_speed:.0f}",
        "disc": f"{tr.steps[-1].max_disc_speed:.0f}",
    }
    return {f"start_{key}_{k}": x for k, x in v.items()}


def compute(log=print) -> dict:
    """Every value the template needs."""
    from discwalker.control.startup import DEFAULT_MARGIN, DEFAULT_MIN_NORMAL, DEFAULT_STEPS

    v = {
        "start_margin": f"{DEFAULT_MARGIN:g}",
        "start_min_normal": f"{DEFAULT_MIN_NORMAL:g}",
        "start_steps": f"{DEFAULT_STEPS}",
        "start_walk_steps": f"{STEPS}",
    }
    for key, robot, gamma in CASES:
        log(f"{robot}, gamma = {gamma} ...")
        v.update(case_values(key, robot, gamma))
    return v


def render(values: dict) -> str:
    """The template with every ``{{key}}`` replaced (an unknown key is an error)."""
    return fill(TEMPLATE.read_text(), values, str(TARGET))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--out", type=Path, default=ROOT, help="root to write under (default: the repo)"
    )
    args = ap.parse_args(argv)
    path = args.out / TARGET
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(compute(log=lambda m: print(m, file=sys.stderr))))
    print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
