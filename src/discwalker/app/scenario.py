"""One builder for every walk: robot -> gait -> plant -> controller -> loop -> start.

Every command and study that walks a robot builds its walks here
(:func:`build_scenario`), so an option means the same thing everywhere: the
start-up rule acts on every start from rest of the controllers it is made for
(``simulate``, ``basin --mode rest``, ``montecarlo``, the realism and engine
studies, ``gains --robustness``), the checks, motors, sampling, terrain and
engine are those of the experiment, and :meth:`Scenario.applied` records what
was applied (the manifests and ``--json`` outputs carry it).

The options that cannot act on a run are refused before this point, when the
:class:`~discwalker.app.experiment.Experiment` is made
(:func:`~discwalker.app.experiment.check_applicable`: each option declares the
controllers, engines, robot parts, start and other options it needs).

A study that walks many variants of one scenario derives them here too:
:meth:`Scenario.with_parts` (a perturbed plant, Monte Carlo; other gains),
:meth:`Scenario.starting` (another initial state: a basin's cells).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from .experiment import ALWAYS, OPTION_BY_NAME, Experiment

#: the friction guard (``friction_guard``): the start-up rule on this many steps, every walk's
GUARD_STEPS = ALWAYS
#: the starts of a walk: at rest (the start-up rule acts), or on or near the
#: nominal orbit (a perturbed post-impact state: it does not)
STARTS = ("rest", "orbit")


def startup_rule(exp: Experiment, start: str):
    """The start-up rule of a walk of ``exp`` from ``start``
    (:class:`~discwalker.control.startup.FrictionStart`), or ``None``: it acts
    on starts from rest of the controllers its option names
    (``OPTIONS['startup'].controllers``), unless ``startup = 'off'``; with
    ``friction_guard`` on every step of every walk (its default margin)."""
    from ..control.startup import FrictionStart

    o = OPTION_BY_NAME["startup"]
    if exp["friction_guard"] and exp["controller"] in OPTION_BY_NAME["friction_guard"].controllers:
        return FrictionStart(steps=GUARD_STEPS)  # every step (docs/gaits.md)
    if o.controllers and exp["controller"] not in o.controllers:
        return None
    if start != "rest" or exp["startup"] == "off":
        return None
    return FrictionStart(margin=exp["startup_margin"])


def closed_loop(exp: Experiment, plant, ctrl, start: str, schedule=None):
    """The compiled closed loop of ``ctrl`` on ``plant`` with ``exp``'s checks,
    saturation, ground, sampling, actuators (:meth:`Experiment.actuators`) and
    the start-up rule of ``start``; with the motor model the friction cone is
    part of the law's envelope at every step (``startup`` not ``off``, real
    ground: the law knows its ground as it knows its motors).  ``schedule``:
    the gait family's members switched at impacts (a planned walk,
    :mod:`discwalker.app.plan`; ``ctrl`` is its first member's)."""
    from ..closedloop.loop import ClosedLoop
    from ..control.startup import FrictionStart

    if start not in STARTS:
        raise InputError(f"start = {start!r}: allowed {', '.join(STARTS)}")
    motors = exp.actuators(plant) == "model"
    friction = startup_rule(exp, start)
    if motors and exp["startup"] != "off" and not exp["ideal_ground"]:
        friction = FrictionStart(margin=exp["startup_margin"], steps=ALWAYS)
    return ClosedLoop(
        plant,
        ctrl.blocks(),
        saturate=exp["saturate"],
        checks=exp.checks(),
        terrain=exp.terrain(),
        sampling=exp.sampling(getattr(ctrl, "gait", None), plant),
        motors=motors,
        startup=friction,
        schedule=schedule,
    )


def controller_of(exp: Experiment, model, gait):
    """``exp``'s controller (its law and gains) on ``gait``: one gait family
    member's (:mod:`discwalker.app.gaits`; ``gamma = auto`` resolved for it)."""
    return exp.controller(model, gait)


@dataclass(frozen=True)
class Scenario:
    """A walk ready to run: the experiment and every object it resolved to.

    ``model``: the controller's model robot; ``plant``: the simulated robot
    (the model perturbed by ``plant_error``); ``loop``: the compiled
    :class:`~discwalker.closedloop.ClosedLoop`; ``x0 = (q, dq)``: the start,
    of kind ``start`` (:data:`STARTS`)."""

    experiment: Experiment
    model: object
    plant: object
    gait: object
    controller: object
    loop: object
    x0: np.ndarray
    start: str
    #: the schedule of a planned walk's loop (:mod:`discwalker.closedloop.schedule`), or None
    schedule: object = None

    def simulate(self, steps: int | None = None, record: bool = True, x0=None):
        """Walk from ``x0`` (default the scenario's start) on the experiment's
        engine, with its push; ``steps`` default the experiment's."""
        x = self.x0 if x0 is None else x0
        return self.experiment.simulate(self.loop, x, steps=steps, record=record)

    def with_parts(self, *, plant=None, controller=None) -> Scenario:
        """The same scenario on another plant (the controller's model
        unchanged: Monte Carlo draws) and/or with another controller (other
        gains); the closed loop is rebuilt with the same options."""
        plant = plant or self.plant
        controller = controller or self.controller
        loop = closed_loop(self.experiment, plant, controller, self.start, self.schedule)
        return replace(self, plant=plant, controller=controller, loop=loop)

    def starting(self, x0, start: str) -> Scenario:
        """The same scenario from another state ``x0`` of kind ``start``
        (the loop is rebuilt only when the kind changes the start-up rule)."""
        if start == self.start:
            return replace(self, x0=np.asarray(x0, dtype=float))
        loop = closed_loop(self.experiment, self.plant, self.controller, start, self.schedule)
        return replace(self, x0=np.asarray(x0, dtype=float), start=start, loop=loop)

    def applied(self) -> dict:
        """What this walk applies, as a JSON-ready dict (manifests, ``--json``):
        robot and plant, controller and its gains, engine and its settings,
        start and start-up rule, checks, saturation, motors, sampling, terrain,
        push."""
        exp = self.experiment
        loop = self.loop
        ctrl = exp["controller"]
        from ..control.registry import get

        # the options the controller takes as parameters, as it got them
        gains = {k: exp[k] for k in get(ctrl).options if k != "gamma"}
        if ctrl == "paper":
            gains = {**exp.gains(self.gait), **gains}
            if not exp["regulate_disc"]:
                gains = {
                    k: v for k, v in gains.items() if k not in ("regulation_gain", "disc_target")
                }
        if exp["engine"] == "mujoco":
            from .experiment import mujoco_engine

            engine = mujoco_engine(exp.values)
            settings = engine.as_dict(self.plant.params)
        else:
            settings = {"integrator": "DOP853", "rtol": exp["rtol"], "atol": exp["rtol"]}
        samp = loop.sampling
        su = loop.startup
        start = {"kind": self.start}
        if self.start == "rest":
            q = self.x0[: self.model.n]
            start.update(
                q_N_deg=float(np.degrees(q[self.model.index("q_N")])),
                q_r_deg=float(np.degrees(q[self.model.index("q_r")])),
            )
        return {
            "robot": self.model.name,
            "plant_error": exp["plant_error"],
            "controller": ctrl,
            "gains": gains,
            "engine": exp["engine"],
            "engine_settings": settings,
            "start": start,
            "startup": None
            if su is None
            else {"rule": "friction", "margin": su.margin, "steps": su.steps},
            "checks": {
                "friction": bool(loop.checks.friction),
                "normal": bool(loop.checks.normal),
                "actuator_limits": bool(
                    loop.checks.limits and self.plant.params.limits is not None
                ),
            },
            "saturate": bool(loop.saturate),
            "motors": bool(loop.motors),
            "actuators": "model" if loop.motors else "ideal",
            "control": "continuous"
            if samp is None
            else {
                "rate_hz": samp.rate,
                "delay_s": samp.delay,
                "noise": exp["noise"],
                **(
                    {}
                    if samp.sensing is None
                    else {
                        "sensors": exp["sensors"],
                        "estimator": samp.sensing.estimator.kind,
                        "estimator_settings": samp.sensing.estimator.settings(samp.sensing.suite),
                    }
                ),
            },
            "terrain": exp["terrain"] or "flat",
            "push": None
            if exp["push"] is None
            else {"impulse_Ns": exp["push"], "phase": exp["push_phase"]},
        }


def build_scenario(
    exp: Experiment,
    *,
    model=None,
    gait=None,
    plant=None,
    start: str | None = None,
    controller=None,
    schedule=None,
) -> Scenario:
    """Resolve ``exp`` into a :class:`Scenario`: the model robot (``model``,
    else the experiment's robot), its gait (``gait``, else loaded or designed),
    the plant (``plant``, else the model perturbed by ``plant_error``), the
    controller (``controller``, else the experiment's), the start and the
    closed loop.  ``start``: ``"orbit"`` or ``"rest"`` for studies that fix it
    (``mfpt``, ``pushes``, ``terrain-limits`` walk from the orbit); default
    the experiment's (``from_orbit``, else at rest at ``from_rest``).
    ``schedule``: a planned walk's gait switches (``controller`` and ``gait``
    its first member's)."""
    if not isinstance(exp, Experiment):
        raise InputError(f"exp = {exp!r}: expected an Experiment (Experiment.from_values)")
    if start is not None:
        if start not in STARTS:
            raise InputError(f"start = {start!r}: allowed {', '.join(STARTS)}")
        given = {"from_rest", "from_orbit"} & exp.explicit
        if given and (start == "rest") != (not exp["from_orbit"]):
            raise InputError(
                f"{', '.join(sorted(given))}: this study walks from the {start}; drop it"
            )
        exp = exp.replace(
            from_orbit=start == "orbit", from_rest=exp["from_rest"] if start == "rest" else None
        )
    kind = "orbit" if exp["from_orbit"] else "rest"
    model = model or exp.model()
    gait = gait or exp.gait(model)
    plant = plant or exp.plant(model)
    ctrl = controller or exp.controller(model, gait)
    x0 = exp.initial_state(model, gait)
    loop = closed_loop(exp, plant, ctrl, kind, schedule)
    return Scenario(exp, model, plant, gait, ctrl, loop, x0, kind, schedule)
