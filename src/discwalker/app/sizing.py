"""Sizing the disc: ``discwalker size --robot R``.

A sweep (on Dask) over the disc's mass, radius and gear ratio, for the
robot file's disc motor (its motor-side figures: stall torque ``N0 tau``,
no-load speed ``w / N0``, rotor, ``K_t``, ``R`` re-geared to each ratio
``N``: stall ``N tau_m``, no-load ``w_m / N``).  The disc's inertia is
``k m r^2`` (``k = 1/2`` a solid disc, 1 a ring).  For each design:

1. the nominal gait, designed once per disc (mass, radius) on the robot
   without motors and kept only where its orbit is inside the re-geared
   motor's envelope (:func:`~discwalker.app.gait_cache.gait_within_envelope`;
   else the design fails "orbit");
2. the start from rest within the motors (the constrained law,
   :mod:`discwalker.control.envelope`): whether it walks and converges, the
   peak disc speed and its margin to the disc's range (``1 - peak /
   w_max``), the peak disc torque;
3. the cost of transport of the converged step, mechanical and electrical;
4. the MFPT at one stated roughness (the chain of :mod:`discwalker.app.mfpt`
   on a coarse mesh), when ``terrain_std > 0``.

The targets (:class:`Targets`) name the lightest disc meeting them; the
frontier is, for each disc mass, the design of least electrical cost of
transport that meets them; every frontier design is simulated again in this
process and must give the same start (``verified``), and the disc 10 %
lighter than the named one (same radius and gear) is evaluated too, to say
which target it fails.  The chosen design is written as a robot file.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

#: inertia factors of the disc's shape: I = k m r^2
SHAPES = {"disc": 0.5, "ring": 1.0}
#: the chain's mesh of the MFPT of each design (coarse: a sweep's budget)
MFPT_MESH = 3
MFPT_SAMPLES = 3
MFPT_TRIALS = 6
MFPT_CAP = 100
#: the steps of each start from rest
START_STEPS = 20
#: the lighter disc whose failure is checked: this share of the named one's mass
LIGHTER = 0.9


@dataclass(frozen=True)
class Targets:
    """What a design must meet: it walks from rest within its motors and
    converges, with ``min_margin`` of the disc's range unused at its peak;
    electrical cost of transport of the converged step at most ``max_cot``;
    MFPT at least ``min_mfpt`` steps (``None``: no such target)."""

    min_margin: float = 0.1
    max_cot: float | None = None
    min_mfpt: float | None = None

    def failures(self, row: dict) -> list[str]:
        """The targets ``row`` (a design's result) misses, in words."""
        out = []
        if not row.get("walks"):
            return [f"walks from rest within its motors and converges ({row.get('status')})"]
        if row["margin"] < self.min_margin:
            out.append(f"disc-speed margin {row['margin']:.3f} < {self.min_margin:g}")
        if self.max_cot is not None:
            c = row.get("cot_electrical")
            if c is None or c > self.max_cot:
                out.append(f"electrical cost of transport {c} > {self.max_cot:g}")
        if self.min_mfpt is not None:
            f = row.get("mfpt")
            if f is not None and f < self.min_mfpt:  # None: unbounded
                out.append(f"MFPT {f:.3g} steps < {self.min_mfpt:g}")
        return out


def _grid(text: str, name: str) -> list[float]:
    """``A:B:N`` (N values from A to B) or ``A,B,...`` or one number."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            vals = np.linspace(float(a), float(b), int(n))
        else:
            vals = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise InputError(f"--{name} {text!r}: expected A:B:N or a comma-separated list") from None
    if vals.size == 0 or not np.all(np.isfinite(vals)) or np.any(vals <= 0):
        raise InputError(f"--{name} {text!r}: every value must be a number > 0")
    return [float(v) for v in vals]


def grid(mass: str, radius: str, gear: str) -> dict:
    """The sweep's axes from the command line's texts."""
    g = {
        "mass": _grid(mass, "mass"),
        "radius": _grid(radius, "radius"),
        "gear": _grid(gear, "gear"),
    }
    if min(g["gear"]) < 1.0:
        raise InputError(f"--gear {gear!r}: a gear ratio is >= 1")
    return g


def design_params(params, mass: float, radius: float, gear: float, shape: str = "disc"):
    """The robot description with the disc ``mass`` [kg], ``radius`` [m] and
    its motor re-geared to ``gear`` (module docstring)."""
    from ..description.params import Disc, Motor

    if params.disc is None:
        raise InputError(f"robot {params.name!r} has no disc to size")
    m0 = (params.motors or {}).get("q_d")
    if m0 is None:
        raise InputError(f"robot {params.name!r} declares no disc motor ([motors.q_d])")
    d = params.disc
    disc = Disc(mass, SHAPES[shape] * mass * radius**2, d.mount, d.distance)
    motor = Motor(
        no_load_speed=m0.no_load_speed * m0.gear_ratio / gear,
        stall_torque=m0.stall_torque / m0.gear_ratio * gear,
        gear_ratio=gear,
        rotor_inertia=m0.rotor_inertia,
        torque_constant=m0.torque_constant,
        winding_resistance=m0.winding_resistance,
    )
    name = f"{params.name}_m{mass:.4g}_r{radius:.4g}_N{gear:.4g}"
    return dataclasses.replace(
        params,
        name=name,
        disc=disc,
        motors={**params.motors, "q_d": motor},
        source=f"{params.source}; disc sized by discwalker size",
    )


def _files(spec: dict, idx: int) -> tuple[Path, Path]:
    """The robot file of design ``idx`` and the gait file of its disc."""
    m, r, n = spec["designs"][idx]
    d = Path(spec["dir"])
    return d / f"design_{idx}.toml", d / f"gait_m{m:.6g}_r{r:.6g}.json"


def design_gait(spec: dict, mass: float, radius: float) -> dict:
    """Design (or reuse) the gait of one disc on the robot without motors
    and write it next to the designs; ``{"ok", "error"}``."""
    from ..description.loader import load_params
    from ..dynamics.robot import Robot
    from ..errors import DiscwalkerError
    from .experiment import Experiment
    from .gait_cache import cached_gait

    p = design_params(load_params(spec["robot"]), mass, radius, spec["gear"][0], spec["shape"])
    bare = Robot(dataclasses.replace(p, motors=None))
    path = Path(spec["dir"]) / f"gait_m{mass:.6g}_r{radius:.6g}.json"
    try:
        exp = Experiment.from_values(spec["values"])
        gait = cached_gait(bare, exp.design_settings())
    except DiscwalkerError as exc:
        return {"ok": False, "error": str(exc)}
    gait.save(path)
    return {"ok": True, "error": None}


def evaluate(spec: dict, idx: int) -> dict:
    """The results of design ``idx`` of ``spec`` (module docstring)."""
    from ..analysis.metrics import step_costs
    from ..description.loader import load_params, to_toml
    from ..dynamics.robot import Robot
    from ..errors import DiscwalkerError
    from ..gait.gait import Gait
    from .experiment import Experiment
    from .gait_cache import gait_within_envelope
    from .motors import _peaks
    from .runs import run_walk

    mass, radius, gear = spec["designs"][idx]
    p = design_params(load_params(spec["robot"]), mass, radius, gear, spec["shape"])
    row = {"index": idx, "mass": mass, "radius": radius, "gear": gear,
           "inertia": p.disc.inertia, "robot_mass": p.total_mass,
           "no_load_speed": p.motors["q_d"].no_load_speed,
           "stall_torque": p.motors["q_d"].stall_torque}  # fmt: skip
    toml, gait_file = _files(spec, idx)
    toml.write_text(to_toml(p))
    if not gait_file.exists():
        return {**row, "walks": False, "status": "no gait: the design failed"}
    robot = Robot(p)
    gait = Gait.load(gait_file)
    if not gait_within_envelope(robot, gait):
        return {**row, "walks": False, "status": "the orbit exceeds the disc motor's envelope"}
    values = {**spec["values"], "robot": str(toml), "gait": str(gait_file), "motors": "model"}
    try:
        exp = Experiment.from_values({**values, "steps": spec["steps"]})
        run = run_walk(exp, record=False)
    except DiscwalkerError as exc:
        return {**row, "walks": False, "status": str(exc)}
    tr = run.trajectory
    pk = _peaks(run)
    conv = run.metrics.get("converged_at")
    costs = step_costs(tr.steps[-1], run.plant) if tr.steps else {}
    row.update(
        status=tr.status.message,
        walks=bool(tr.status.ok and conv is not None),
        converged_at=conv,
        peak_disc_speed=pk.get("peak_disc_speed"),
        disc_range=pk.get("disc_range"),
        margin=1.0 - pk["peak_disc_speed"] / pk["disc_range"] if pk.get("peak_disc_speed") else 0,
        peak_disc_torque=pk["peak_torque"]["q_d"],
        cot_mechanical=costs.get("cost_of_transport"),
        cot_electrical=costs.get("cost_of_transport_electrical"),
        mfpt=None,
        mfpt_status=None,
    )
    if spec["terrain_std"] > 0 and row["walks"]:
        from .mfpt import mfpt_study

        orbit = Experiment.from_values({**values, "from_orbit": True})
        d = mfpt_study(
            orbit,
            spec["terrain_std"],
            mesh=MFPT_MESH,
            samples=MFPT_SAMPLES,
            trials=MFPT_TRIALS,
            cap=MFPT_CAP,
        )
        row["mfpt"] = d["mfpt_steps"]  # None: no failure the chain can reach (unbounded)
        row["mfpt_status"] = "unbounded" if d["mfpt_steps"] is None else "finite"
    return row


def _run_all(fn, spec, items, workers: int) -> list:
    """``fn(spec, *item)`` for every item, on ``workers`` Dask processes when > 1."""
    if workers <= 1:
        return [fn(spec, *it) for it in items]
    from .sweeps import _client

    client, cluster = _client(workers, None)
    try:
        futs = [client.submit(fn, spec, *it, pure=False) for it in items]
        return [f.result() for f in futs]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def size_sweep(
    robot: str,
    axes: dict,
    out,
    *,
    targets: Targets | None = None,
    terrain_std: float = 0.0,
    shape: str = "disc",
    values: dict | None = None,
    workers: int = 1,
    steps: int = START_STEPS,
    log=print,
) -> dict:
    """Run the sweep of the module docstring into ``out``; returns its
    JSON-ready result (also written to ``out/size.json``)."""
    t0 = time.time()
    targets = targets or Targets()
    if shape not in SHAPES:
        raise InputError(f"--shape {shape!r}: allowed {', '.join(SHAPES)}")
    if not (np.isfinite(terrain_std) and terrain_std >= 0):
        raise InputError(f"--terrain-std {terrain_std!r}: must be a number >= 0 [m]")
    out = Path(out)
    (out / "designs").mkdir(parents=True, exist_ok=True)
    designs = [(m, r, n) for m in axes["mass"] for r in axes["radius"] for n in axes["gear"]]
    spec = {
        "robot": robot,
        "shape": shape,
        "gear": axes["gear"],
        "designs": list(designs),  # the grid's, then the refinement's (appended)
        "dir": str((out / "designs").resolve()),
        "values": dict(values or {}),
        "terrain_std": float(terrain_std),
        "steps": steps,
    }
    from ..description.loader import load_params

    design_params(load_params(robot), *designs[0], shape)  # bad robot: fails here
    discs = sorted({(m, r) for m, r, _ in designs})
    log(f"designing {len(discs)} gait(s) ...")
    _run_all(design_gait, spec, discs, workers)
    log(f"simulating {len(designs)} design(s) ...")
    rows = _run_all(evaluate, spec, [(i,) for i in range(len(designs))], workers)
    for r in rows:
        r["failures"] = targets.failures(r)
        r["meets"] = not r["failures"]
    res = {
        "robot": robot,
        "axes": axes,
        "shape": shape,
        "terrain_std": terrain_std,
        "targets": dataclasses.asdict(targets),
        "rows": rows,
        "frontier": [],
        "chosen": None,
    }
    frontier = []
    for m in axes["mass"]:
        ok = [r for r in rows if r["mass"] == m and r["meets"]]
        if ok:
            frontier.append(min(ok, key=lambda r: (r["cot_electrical"] or np.inf, r["gear"])))
    for r in frontier:  # every claimed design simulated again here
        again = evaluate(spec, r["index"])
        r["verified"] = again.get("status") == r["status"] and again.get(
            "peak_disc_speed"
        ) == r.get("peak_disc_speed")
    res["frontier"] = [r["index"] for r in frontier]
    if frontier:
        best = min(frontier, key=lambda r: (r["mass"], r["cot_electrical"] or np.inf))
        best = _refine(spec, rows, best, targets, log)
        if "verified" not in best:  # a refined design: simulated again too
            again = evaluate(spec, best["index"])
            best["verified"] = again.get("status") == best["status"] and again.get(
                "peak_disc_speed"
            ) == best.get("peak_disc_speed")
        res["chosen"] = best["index"]
        toml, _ = _files(spec, best["index"])
        chosen = out / "chosen.toml"
        chosen.write_text(toml.read_text())
        res["chosen_file"] = str(chosen)
        res["refined"] = [r["index"] for r in rows[len(designs) :]]
        # the disc 10 % lighter, same radius and gear: which target does it miss?
        # (the refinement's last probe where it stopped there, of best's radius
        # and gear as all its probes: not designed twice)
        mass = LIGHTER * best["mass"]
        done = [r for r in rows[len(designs) :] if r["mass"] == mass]
        if done:
            lighter = done[-1]
        else:
            lighter = _evaluate_new(spec, rows, mass, best["radius"], best["gear"])
            lighter["failures"] = targets.failures(lighter)
            lighter["meets"] = not lighter["failures"]
        res["lighter"] = lighter
    res["wall_time_s"] = time.time() - t0
    (out / "size.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
    return res


def _evaluate_new(spec: dict, rows: list, mass: float, radius: float, gear: float) -> dict:
    """Design, simulate and append one more design (``spec["designs"]`` and
    ``rows`` grow by one)."""
    spec["designs"].append((mass, radius, gear))
    design_gait(spec, mass, radius)
    row = evaluate(spec, len(spec["designs"]) - 1)
    rows.append(row)
    return row


#: the refinement's bisections on the disc mass at most
REFINE_MAX = 8


def _refine(spec: dict, rows: list, best: dict, targets: Targets, log) -> dict:
    """The lightest disc of ``best``'s radius and gear that meets the targets,
    to :data:`LIGHTER`: bisect the mass between the heaviest lighter design of
    the grid that misses them (half of ``best``'s mass if none) and ``best``,
    until the disc ``LIGHTER`` times as heavy as the one named misses them."""
    same = [r for r in rows if r["radius"] == best["radius"] and r["gear"] == best["gear"]]
    below = [r["mass"] for r in same if r["mass"] < best["mass"] and not r["meets"]]
    lo, hi = (max(below) if below else 0.5 * best["mass"]), best
    for _ in range(REFINE_MAX):
        if lo >= LIGHTER * hi["mass"]:
            probe = LIGHTER * hi["mass"]  # the claim's own check, evaluated
        else:
            probe = 0.5 * (lo + hi["mass"])
        log(f"refining: disc of {probe:.4g} kg ...")
        r = _evaluate_new(spec, rows, probe, best["radius"], best["gear"])
        r["failures"] = targets.failures(r)
        r["meets"] = not r["failures"]
        if r["meets"]:
            hi = r
        else:
            lo = probe
            if probe == LIGHTER * hi["mass"]:
                break
    return hi


def summary_lines(res: dict) -> list[str]:
    """What ``discwalker size`` prints."""
    rows = res["rows"]
    ok = sum(r["meets"] for r in rows)
    lines = [f"{res['robot']}: {len(rows)} designs, {ok} meet the targets {res['targets']}"]
    if res["chosen"] is None:
        lines.append("no design meets the targets")
        return lines
    b = rows[res["chosen"]]
    lines.append(
        f"lightest disc meeting them: {b['mass']:.4g} kg, radius {b['radius']:.4g} m "
        f"(I = {b['inertia']:.4g} kg m^2), gear {b['gear']:.4g}: peak disc speed "
        f"{b['peak_disc_speed']:.0f} of {b['disc_range']:.0f} rad/s (margin {b['margin']:.2f}), "
        f"cost of transport {b['cot_mechanical']:.2f} mechanical, "
        f"{b['cot_electrical'] if b['cot_electrical'] is None else round(b['cot_electrical'], 2)}"
        f" electrical" + (f", MFPT {b['mfpt']}" if res["terrain_std"] > 0 else "")
    )
    lt = res.get("lighter")
    if lt:
        lines.append(
            f"the disc {100 * (1 - LIGHTER):.0f} % lighter ({lt['mass']:.4g} kg) misses: "
            + ("; ".join(lt["failures"]) or "nothing")
        )
    v = [rows[i].get("verified") for i in res["frontier"]]
    lines.append(
        f"frontier: {len(v)} design(s) of the grid, {sum(bool(x) for x in v)} simulated again "
        f"alike; the named design (refined on the mass, {len(res.get('refined', []))} more "
        f"design(s)) simulated again {'alike' if b.get('verified') else 'DIFFERENTLY'}"
    )
    lines.append(f"robot file of the chosen design: {res['chosen_file']}")
    return lines
