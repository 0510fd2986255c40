"""``discwalker export``: the controller as a C99 library for the robot (docs/export.md)."""

from __future__ import annotations

from ..errors import InputError
from ._common import add_force, add_options, check_out_dir, experiment, print_json


def register(sub) -> None:
    """Add ``export`` to the subcommand parsers ``sub``."""
    d = sub.add_parser(
        "export",
        help="write the controller as a small C99 library for the robot (docs/export.md)",
    )
    add_options(d, ("robot", "gait", "controller"))
    # the sensor suite and its estimator: the EKF exported with it (docs/export.md)
    from ..app.experiment import OPTIONS

    add_options(
        d,
        ("control",),
        exclude=tuple(
            o.name for o in OPTIONS if o.group == "control" and o.name not in EXPORT_SENSING
        ),
    )
    d.add_argument("--out", required=True, help="directory to write the library into")
    d.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    d.add_argument(
        "--cutoff",
        type=float,
        default=50.0,
        help="the velocity estimator's cut-off [Hz], below half the rate (default 50)",
    )
    d.add_argument(
        "--encoders",
        default=None,
        help="encoder counts per revolution: one integer for every joint, or "
        "COORD=COUNTS,... (negative: reversed; default 16384; with --sensors the suite's "
        "[sensors.encoders])",
    )
    add_force(d)
    d.add_argument("--json", action="store_true", help="machine-readable output")
    d.set_defaults(func=run)


#: the control options ``export`` takes: with ``--sensors`` the library
#: estimates the state by the EKF from that suite (at ``--rate``)
EXPORT_SENSING = ("sensors", "estimator")


def parse_encoders(text: str):
    """``'4096'`` or ``'q_d=4096,q_r=16384'`` -> an int or a dict (validated
    against the robot's joints by :class:`~discwalker.export.ExportSettings`)."""
    text = text.replace(" ", "")
    try:
        if "=" not in text:
            return int(text)
        out = {}
        for item in text.split(","):
            k, _, v = item.partition("=")
            out[k] = int(v)
        return out
    except ValueError:
        raise InputError(
            f"--encoders {text!r}: expected an integer or COORD=COUNTS,... with integer counts"
        ) from None


def run(args) -> int:
    """Carry out ``export``."""
    import time

    from ..app.manifest import write_manifest
    from ..app.scenario import build_scenario
    from ..dynamics.robot import load_robot
    from ..export import ExportSettings, export_controller
    from ..gait.gait import Gait

    t0 = time.time()
    check_out_dir(args.out, args.force)
    if args.gait is not None and args.robot is None:
        # a gait file names its robot: a preset needs no --robot
        name = Gait.load(args.gait).robot_name
        try:
            load_robot(name)
            args.robot = name
        except InputError:
            pass  # check_robot below says which robot the gait needs
    if getattr(args, "sensors", None) is not None:
        args.control_rate = args.rate  # the sensors are read at the exported rate
    exp = experiment(args)
    scenario = build_scenario(exp)  # the one builder of every command
    controller = scenario.controller
    sampling = scenario.loop.sampling
    sensing = None if sampling is None else sampling.sensing
    # the constrained law where the walk runs the motor model (--motors, Experiment.actuators)
    envelope = scenario.loop.envelope if scenario.loop.motors else None
    settings = ExportSettings(
        rate=args.rate,
        cutoff=args.cutoff,
        encoders=None if args.encoders is None else parse_encoders(args.encoders),
        saturate=bool(exp["saturate"]),
    )
    if sensing is not None and sensing.suite.encoders is None:
        raise InputError(
            f"--sensors {args.sensors!r}: the exported EKF reads the joints' encoders: the suite "
            "needs [sensors.encoders] (e.g. --sensors robot,encoders.counts=4096)"
        )
    exported = export_controller(controller, settings, envelope=envelope, sensing=sensing)
    out = exported.write(args.out)
    man = write_manifest(
        out,
        argv=getattr(args, "argv", None),
        inputs=exp.given(),
        resolved={"options": exp.to_dict(), "export": exported.info},
        started=t0,
        files=[out / f for f in sorted(exported.files)],
    )
    info = {**exported.info, "out": str(out), "files": sorted(exported.files), "manifest": str(man)}
    if args.json:
        print_json(info)
        return 0
    estimator = (
        f"estimator cut-off {info['cutoff']:g} Hz"
        if info["estimator"] != "ekf"
        else f"estimator: EKF on {', '.join(info['sensors'])}"
    )
    print(
        f"{info['controller']} controller of {info['robot']} (gait {info['gait_digest'][:12]}), "
        f"{info['rate']:g} Hz, {estimator}"
    )
    print(exp.actuators_line(scenario.plant) + f"; exported law: {info['law']}")
    print(
        f"wrote {len(exported.files)} files and {man.name} to {out}/ (build: see {out}/README.md)"
    )
    return 0
