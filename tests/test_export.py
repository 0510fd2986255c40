"""The exported C controller (discwalker.export) against the compiled Python one.

The library is built with the system C compiler (skipped, with the reason,
only where there is none); the law it computes is compared with the closed
loop's compiled ``control_law`` at seeded states, in double (to 1e-12) and in
float (its error stated and bounded).
"""

from __future__ import annotations

import functools
import subprocess

import numpy as np
import pytest

from conftest import discwalker_cli, message_lines
from discwalker.export import ExportSettings, export_controller
from discwalker.export.host import build_host, build_program, compiler
from discwalker.export.verify import (
    binding_states,
    motor_envelope,
    pre_impact_difference,
    python_law,
    seeded_states,
)

pytestmark = pytest.mark.skipif(compiler() is None, reason="no C compiler (cc, gcc or clang)")

#: the float build's torques are within this much of the double's, relative
#: to max(1 N m, |u|) (measured on 10,000 states: 3e-5 paper, 3e-5 time,
#: 1e-4 HZD on compass_disc; 8e-4 paper on rabbit_disc)
FLOAT_TOL = {"compass_disc": 3e-4, "rabbit_disc": 2.5e-3}


@functools.cache
def setup(robot: str = "compass_disc", controller: str = "paper", **options):
    """(experiment, model, gait, controller) of the shipped gait."""
    from discwalker.app.experiment import Experiment

    exp = Experiment.from_values({"robot": robot, "controller": controller, **options})
    m = exp.model()
    g = exp.gait(m)
    return exp, m, g, exp.controller(m, g)


@functools.cache
def exported(robot="compass_disc", controller="paper", **options):
    return export_controller(setup(robot, controller, **options)[3])


@functools.cache
def library(robot="compass_disc", controller="paper", precision="double"):
    return build_host(exported(robot, controller), precision)


@pytest.mark.parametrize("controller", ["paper", "hzd", "time"])
def test_exported_law_equals_the_compiled_python_law(controller):
    """10,000 seeded states, double: the same codes and torques to 1e-12
    (relative to max(1 N m, |u|)); a nonzero step clock and momentum offset."""
    _, m, g, c = setup("compass_disc", controller)
    t, q, dq = seeded_states(m, g, 10_000)
    codes_py, u_py = python_law(m, c, t, q, dq, t_start=0.01, sigma_offset=0.02)
    codes, u, _ = library("compass_disc", controller).law(q, dq, t, 0.01, 0.02)
    assert np.array_equal(codes, codes_py) and np.all(codes == 0)
    err = np.abs(u - u_py) / np.maximum(1.0, np.abs(u_py))
    assert err.max() <= 1e-12, err.max()
    # and the float build: its error is bounded (FLOAT_TOL)
    _, uf, _ = library("compass_disc", controller, "float").law(q, dq, t, 0.01, 0.02)
    errf = np.abs(uf - u_py) / np.maximum(1.0, np.abs(u_py))
    assert 1e-7 < errf.max() <= FLOAT_TOL["compass_disc"], errf.max()


def test_exported_law_of_a_kneed_robot_with_a_torso():
    """rabbit_disc (six coordinates, the disc on the torso), 2,000 states."""
    _, m, g, c = setup("rabbit_disc", "paper")
    t, q, dq = seeded_states(m, g, 2_000, seed=1)
    codes_py, u_py = python_law(m, c, t, q, dq)
    codes, u, _ = library("rabbit_disc", "paper").law(q, dq, t)
    assert np.array_equal(codes, codes_py)
    err = np.abs(u - u_py) / np.maximum(1.0, np.abs(u_py))
    assert err.max() <= 1e-12, err.max()
    _, uf, _ = library("rabbit_disc", "paper", "float").law(q, dq, t)
    errf = np.abs(uf - u_py) / np.maximum(1.0, np.abs(u_py))
    assert errf.max() <= FLOAT_TOL["rabbit_disc"], errf.max()


@pytest.mark.parametrize("landing", ["hold-knee", "hold-pose"])
def test_exported_law_holds_the_knee_as_the_python_law_does(landing):
    """rabbit_disc's gait with the landing rule ``hold-knee`` (the swing knee
    levels off past the end of the step: seeded states reach 0.1 rad past it)
    or ``hold-pose`` (every row settles past the end and before the start, the
    ``landing_at`` block), 2,000 states, double, to 1e-12."""
    _, m, g, c = setup("rabbit_disc", "paper", landing=landing)
    assert g.hold_rows() if landing == "hold-knee" else g.landing_rows() is not None
    t, q, dq = seeded_states(m, g, 2_000, seed=2)
    assert (q[:, -1] > g.q_minus + g.tangent_margin * g.width).sum() > 100
    if landing == "hold-pose":
        assert (q[:, -1] < g.q_plus - g.tangent_margin * g.width).sum() > 100
    codes_py, u_py = python_law(m, c, t, q, dq)
    codes, u, _ = build_host(export_controller(c), "double").law(q, dq, t)
    assert np.array_equal(codes, codes_py)
    err = np.abs(u - u_py) / np.maximum(1.0, np.abs(u_py))
    assert err.max() <= 1e-12, err.max()
    # and the tangent rule's law differs there: the held row reaches the C code
    codes_t, u_t, _ = library("rabbit_disc", "paper").law(q, dq, t)
    assert np.abs(u_t - u).max() > 1e-3


@pytest.mark.parametrize(
    "robot, controller",
    [
        ("compass_disc", "paper"),
        ("compass_disc", "hzd"),
        ("compass_disc", "time"),
        ("torso_disc", "paper"),  # a disc on a torso
        ("rabbit", "hzd"),  # no disc: HZD on the shape alone
    ],
)
def test_the_exported_files_compile_cleanly_and_the_readme_loop_runs(tmp_path, robot, controller):
    """-std=c99 -pedantic -Wall -Wextra -Werror in both precisions (and
    -Wdouble-promotion in float: no double arithmetic sneaks into the law),
    for every law and the structures with a disc on the hip, on a torso and
    none; the README's main loop is example_main.c, which builds and runs."""
    e = exported(robot, controller)
    assert e.files["example_main.c"].strip() in e.files["README.md"]
    d = e.write(tmp_path / "lib")
    srcs = ["dw_controller.c", "dw_estimator_fd.c", "dw_dynamics.c", "dw_tables.c"]
    cc = compiler()
    strict = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-c"]
    subprocess.run([cc, *strict, *srcs], cwd=d, check=True)
    subprocess.run([cc, *strict, "-DDW_FLOAT", "-Wdouble-promotion", *srcs], cwd=d, check=True)
    exe = build_program(e, "example_main.c", "example")
    out = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.split()
    assert len(out) == 10 and all(np.isfinite(float(v)) for v in out)


def test_exports_share_one_derivation_and_leave_it_as_it_was():
    """``derive`` runs once per structure and process (``functools.cache``):
    two more exports of compass_disc derive nothing again, and they leave
    the shared symbolic model's matrices as they were."""
    import sympy as sp

    from discwalker.dynamics.symbolic import derive

    m = setup("compass_disc", "paper")[1]
    model = derive(m.structure)
    before = {k: sp.Matrix(getattr(model, k)) for k in ("D", "C", "G", "angles")}
    before["com"] = sp.Matrix(model.points["com"])
    misses = derive.cache_info().misses
    export_controller(setup("compass_disc", "hzd")[3])
    export_controller(setup("compass_disc", "time")[3])
    assert derive.cache_info().misses == misses and derive(m.structure) is model
    after = {k: getattr(model, k) for k in ("D", "C", "G", "angles")}
    after["com"] = model.points["com"]
    assert all(before[k] == after[k] for k in before)


def test_header_carries_the_gait_digest_and_no_mutable_globals():
    e = exported()
    _, _, g, _ = setup()
    assert f'#define DW_GAIT_DIGEST "{g.to_dict()["content_digest"]}"' in e.files["dw_config.h"]
    tables = e.files["dw_tables.c"]
    # every table is const; the controller keeps nothing static but functions
    defs = [line for line in tables.splitlines() if "] = {" in line]
    assert len(defs) == 9 and all(line.startswith("const ") for line in defs)
    for name in ("dw_controller.c", "dw_estimator_fd.c", "dw_dynamics.c", "dw_tables.c"):
        for line in e.files[name].splitlines():
            s = line.strip()
            if s.startswith("static ") and "(" not in s:
                raise AssertionError(f"{name}: a static variable: {s}")
        assert "malloc" not in e.files[name]


def test_export_settings_are_checked():
    from discwalker.errors import InputError

    c = setup()[3]
    with pytest.raises(InputError, match="cutoff"):
        export_controller(c, ExportSettings(cutoff=600.0))
    with pytest.raises(InputError, match="no joint 'q_x'"):
        export_controller(c, ExportSettings(encoders={"q_x": 4096}))
    with pytest.raises(InputError, match="counts per revolution"):
        export_controller(c, ExportSettings(encoders=3))
    with pytest.raises(InputError, match="torque limit"):
        export_controller(c, ExportSettings(saturate=True))  # compass_disc has no limits


# ---- the constrained law (the motor model) -------------------------------------


@functools.cache
def constrained(controller="paper", friction_only=False):
    """(envelope, exported, double library) of compass_disc's constrained law:
    the motor model with the friction cone at every step (as
    ``discwalker export --motors model`` exports it), or the friction cone alone."""
    from discwalker.control.envelope import Envelope

    c = setup("compass_disc", controller)[3]
    env = motor_envelope()
    if friction_only:
        env = Envelope(motors=False, friction=env.friction)
    e = export_controller(c, envelope=env)
    return env, e, build_host(e)


@pytest.mark.parametrize("controller", ["paper", "hzd", "time"])
def test_constrained_stage_is_the_compiled_python_one_bit_for_bit(controller):
    """dw_envelope_apply (the rows of within_envelope, law_map and the dual
    active-set program, ported to C) on the inputs of the compiled Python
    law (its D with the motors' armature, ddq, u, h_r_ref'), 2,000 seeded
    states: the same bits of the limits and the same ddq and u, bit for bit,
    where nothing binds and where the motors' lines (the disc's too), the
    friction cone, the disc-speed range and q_N's advance bind."""
    from discwalker.control.envelope import LIMIT_BITS
    from discwalker.export.verify import python_envelope

    env, e, lib = constrained(controller)
    assert e.info["law"] == "constrained" and "#define DW_CONSTRAINED 1" in e.files["dw_config.h"]
    _, m, g, c = setup("compass_disc", controller)
    t, q, dq = binding_states(m, g, 2_000)
    (D, dh, a0, u0), (bits_py, a_py, u_py) = python_envelope(m, c, t, q, dq, env.friction)
    bits, a, u = lib.envelope(q, dq, D, dh, a0, u0)
    assert np.array_equal(bits, bits_py)
    assert np.array_equal(u, u_py) and np.array_equal(a, a_py)
    assert np.array_equal(u[bits == 0], u0[bits == 0])  # the law's own, untouched
    seen = np.bitwise_or.reduce(bits)
    for name in ("motor", "friction", "disc_speed", "advance"):
        assert seen & LIMIT_BITS[name], name
    assert np.sum(bits == 0) > 50  # and states where nothing binds
    # the disc motor's own torque-speed line binds at some states
    stall, w0 = m.params.motors["q_d"].stall_torque, m.params.motors["q_d"].no_load_speed
    line = np.where(u[:, 0] > 0, stall * np.minimum(1.0, 1.0 - dq[:, 0] / w0),
                    -stall * np.minimum(1.0, 1.0 + dq[:, 0] / w0))  # fmt: skip
    assert np.sum((bits & 1) & (np.abs(u[:, 0] - line) < 1e-6)) > 10


def test_constrained_export_is_the_compiled_python_law():
    """The whole exported constrained law (dw_law) against the closed loop's
    compiled control_law with the motor model, 2,000 seeded states: the
    same codes; the torques to 1e-12 where nothing binds and where the
    friction cone binds; where a motor's line binds to 1e-6, because there
    the Python law itself moves by up to 2.5e-7 N m when q moves by 1e-15
    relative (the program's second priority has weight 1e-6: its solution
    amplifies the last bits of D and H, printed independently in C), while
    on the same inputs the two agree bit for bit (the test above)."""
    env, _, lib = constrained("paper")
    _, m, g, c = setup("compass_disc", "paper")
    t, q, dq = binding_states(m, g, 2_000, seed=3)
    codes_py, u_py, bits = python_law(
        m, c, t, q, dq, 0.01, 0.02, motors=True, startup=env.friction, limited=True
    )
    codes, u, _ = lib.law(q, dq, t, 0.01, 0.02)
    assert np.array_equal(codes, codes_py) and np.all(codes == 0)
    err = (np.abs(u - u_py) / np.maximum(1.0, np.abs(u_py))).max(axis=1)
    smooth = (bits & ~8) == 0  # nothing, or the friction cone alone
    assert np.sum(bits == 8) > 100 and np.sum(bits == 0) > 100
    assert err[smooth].max() <= 1e-12, err[smooth].max()
    assert err.max() <= 1e-6, err.max()
    # the float build (its program of two unknowns in float by enumeration,
    # docs/export.md): bounded as the plain law's float build is (measured 3.5e-5)
    _, uf, _ = build_host(constrained("paper")[1], "float").law(q, dq, t, 0.01, 0.02)
    errf = np.abs(uf - u_py) / np.maximum(1.0, np.abs(u_py))
    assert errf.max() <= FLOAT_TOL["compass_disc"], errf.max()


@pytest.mark.parametrize("controller", ["hzd", "time"])
def test_constrained_float_program_is_the_weighted_program(controller):
    """The float build's program of two unknowns (solve_w2: by enumeration,
    in float) on the HZD and time-indexed laws' rows, 1,000 seeded states
    where the limits bind: the torques within the plain law's float bound of
    the compiled Python constrained law's (double, the active-set program;
    measured 3.3e-5 HZD, 7.8e-5 time)."""
    env = motor_envelope()
    _, m, g, c = setup("compass_disc", controller)
    t, q, dq = binding_states(m, g, 1_000, seed=5)
    _, u_py, bits = python_law(
        m, c, t, q, dq, 0.01, 0.02, motors=True, startup=env.friction, limited=True
    )
    assert np.sum(bits != 0) > 300
    _, uf, _ = build_host(export_controller(c, envelope=env), "float").law(q, dq, t, 0.01, 0.02)
    errf = np.abs(uf - u_py) / np.maximum(1.0, np.abs(u_py))
    assert 1e-7 < errf.max() <= FLOAT_TOL["compass_disc"], errf.max()


def test_constrained_law_passes_the_plain_law_through_where_nothing_binds():
    """The friction cone alone (no motors, so no armature: the same D as the
    plain law): where it does not bind the constrained export's torques are
    the plain export's, bit for bit; where it binds they differ."""
    _, _, lib = constrained("paper", friction_only=True)
    _, m, g, c = setup("compass_disc", "paper")
    t, q, dq = seeded_states(m, g, 2_000, seed=4)
    _, u_plain, _ = library("compass_disc", "paper").law(q, dq, t, 0.01, 0.02)
    _, u, _ = lib.law(q, dq, t, 0.01, 0.02)
    _, u_py, bits = python_law(m, c, t, q, dq, 0.01, 0.02, startup=constrained(
        "paper", friction_only=True)[0].friction, limited=True)  # fmt: skip
    free = bits == 0
    assert 100 < free.sum() < len(t)
    assert np.array_equal(u[free], u_plain[free])
    assert np.all(np.any(u[~free] != u_plain[~free], axis=1))


def test_constrained_files_compile_cleanly_and_run_the_readme_loop(tmp_path):
    """-std=c99 -pedantic -Wall -Wextra -Werror in both precisions, and
    -Wdouble-promotion in float (the program's double arithmetic is
    explicit conversions only); the README's main loop runs."""
    _, e, _ = constrained("paper")
    d = e.write(tmp_path / "lib")
    srcs = ["dw_controller.c", "dw_estimator_fd.c", "dw_dynamics.c", "dw_tables.c"]
    strict = [compiler(), "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-c"]
    subprocess.run([*strict, *srcs], cwd=d, check=True)
    subprocess.run([*strict, "-DDW_FLOAT", "-Wdouble-promotion", *srcs], cwd=d, check=True)
    exe = build_program(e, "example_main.c", "example")
    out = subprocess.run([exe], capture_output=True, text=True, check=True).stdout.split()
    assert len(out) == 10 and all(np.isfinite(float(v)) for v in out)


def test_cli_export_says_which_law(tmp_path):
    """compass_disc declares motors: `--motors auto` (the default) exports the
    constrained law and says so in dw_config.h, the README and --json;
    `--motors ideal` the plain law."""
    import json

    res = cli("export", "--robot", "compass_disc", "--out", tmp_path / "a", "--json")
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["law"] == "constrained" and info["motors"] and info["friction_cone"]
    assert "#define DW_CONSTRAINED 1" in (tmp_path / "a" / "dw_config.h").read_text()
    assert "**constrained**" in (tmp_path / "a" / "README.md").read_text()
    from discwalker.app.experiment import Experiment
    from discwalker.app.scenario import build_scenario

    # the limits exported are the closed loop's with the motor model (motor_envelope)
    loop = build_scenario(Experiment.from_values({"robot": "compass_disc"})).loop
    assert loop.motors and loop.envelope == motor_envelope()
    res = cli("export", "--robot", "compass_disc", "--motors", "ideal", "--out", tmp_path / "b")
    assert res.returncode == 0, res.stderr
    assert "exported law: plain" in res.stdout
    assert "#define DW_CONSTRAINED 0" in (tmp_path / "b" / "dw_config.h").read_text()
    assert "**plain**" in (tmp_path / "b" / "README.md").read_text()


# ---- in the loop ------------------------------------------------------------


def in_loop(controller, engine, steps, regulate=False, mode="angles"):
    """(Python walk, exported walk) from the orbit at 1 kHz
    (:func:`discwalker.export.verify.in_loop`)."""
    from discwalker.export.verify import in_loop as walks

    options = {"from_orbit": True}
    if regulate:
        options["regulate_disc"] = True
    return walks(*setup("compass_disc", controller, **options), engine, steps, mode)


def same_walk(a, b, tol):
    assert a.status.ok and b.status.ok, (a.status, b.status)
    err = pre_impact_difference(a, b)
    assert err.max() <= tol, err
    return err.max()


def test_exported_constrained_law_in_the_rigid_loop_walks_the_python_walk():
    """The motor model's plant (torque-speed lines, armature) walked 4 steps
    at 1 kHz by the Python loop's constrained law and by the library
    exported with it: the motors' lines bind (at about 4 % of the recorded
    points) and the pre-impact states agree to 1e-9 (measured 6.5e-13); HZD's
    walk from the orbit too."""
    from discwalker.export.verify import in_loop as walks

    env = constrained("paper")[0]
    a, b = walks(*setup("compass_disc", "paper"), "rigid", 4, envelope=env)
    assert np.sum(np.asarray(a.limited).astype(int) & 1) > 50
    same_walk(a, b, 1e-9)
    # HZD from the orbit on the motor model (its D with the armature; measured 1.5e-13)
    a, b = walks(*setup("compass_disc", "hzd", from_orbit=True), "rigid", 4, envelope=env)
    same_walk(a, b, 1e-9)


def test_exported_constrained_law_in_mujoco_walks_the_python_walk():
    """MuJoCo on the motor model (its hinges' armature, the held torques
    clipped to the motors' lines), the time-indexed law from rest, 4 steps:
    the disc's motor is on its torque-speed line at about 10 % of the
    recorded points, and the pre-impact states agree to 1e-9 (measured 9e-13)."""
    from discwalker.export.verify import in_loop as walks

    _, m, _, _ = setup("compass_disc", "time")
    a, b = walks(*setup("compass_disc", "time"), "mujoco", 4, envelope=constrained("time")[0])
    u, dq = np.asarray(a.u), np.asarray(a.dq)
    mo = m.params.motors["q_d"]
    line = mo.stall_torque * np.minimum(1.0, 1.0 - np.sign(u[:, 0]) * dq[:, 0] / mo.no_load_speed)
    assert np.mean(np.abs(np.abs(u[:, 0]) - line) < 1e-6) > 0.05
    same_walk(a, b, 1e-9)


@pytest.mark.parametrize("controller", ["paper", "hzd"])
def test_exported_controller_in_the_rigid_loop_walks_the_python_walk(controller):
    """10 steps at 1 kHz: the same pre-impact states to 1e-9 (measured
    1.6e-11 for the paper's law after 10 steps), the same outputs y."""
    py, ext = in_loop(controller, "rigid", 10)
    same_walk(py, ext, 1e-9)
    assert np.abs(py.y - ext.y).max() <= 1e-6


@pytest.mark.parametrize("controller, regulate", [("paper", True), ("time", False)])
def test_exported_controller_in_mujoco_walks_the_python_walk(controller, regulate):
    """MuJoCo, 5 steps (its own walk amplifies a difference about five
    times a step: a 1e-14 change of the start moves the 10th pre-impact
    state by 1.6e-5, with the Python controller alone), with the disc-speed
    regulation and the time-indexed clock, which both start at the
    touchdown sample in MuJoCo as in the exported controller: the same
    pre-impact states to 1e-9."""
    py, ext = in_loop(controller, "mujoco", 5, regulate=regulate)
    same_walk(py, ext, 1e-9)
    assert [s.period for s in py.steps] == [s.period for s in ext.steps]
    if regulate:
        offsets = [s.sigma_offset for s in ext.steps]
        assert np.allclose([s.sigma_offset for s in py.steps], offsets, atol=1e-12)
        assert min(abs(o) for o in offsets) > 1e-4  # the regulation acted


def test_exported_controller_on_encoder_counts_walks():
    """The robot's own entry point dw_step, on 16384-count encoders: the walk
    goes on, its pre-impact configurations within 5 mrad of the exact
    angles' walk and its periods within 1 % (the quantization's noise goes
    through the estimator: 2 pi / 16384 rad a sample)."""
    py, ext = in_loop("paper", "rigid", 10, mode="counts")
    assert ext.status.ok and len(ext.steps) == 10
    n = 3
    qa = np.array([s.x_minus[:n] for s in py.steps])
    qb = np.array([s.x_minus[:n] for s in ext.steps])
    err = np.abs(qa - qb)[:, 1:].max()  # q_r, q_N (the disc angle is neutral)
    assert 1e-9 < err < 5e-3, err
    pa = np.array([s.period for s in py.steps])
    pb = np.array([s.period for s in ext.steps])
    assert np.abs(pb / pa - 1).max() < 0.01


# ---- the EKF (issue 24's estimator) in the library ------------------------------


@functools.cache
def ekf_walks(
    spec: str = "robot,seed=1", precision: str = "double", steps: int = 3, engine: str = "rigid"
):
    """(Python walk, exported walk, its ExternalLoop) of the paper's law from
    the orbit at 1 kHz on ``engine``, both estimating the state by the EKF
    from the sensor suite ``spec`` (its seeded readings: the same for both),
    the exported library's build ``precision``."""
    from discwalker.closedloop.sensing import parse_sensing
    from discwalker.export.verify import in_loop as walks

    exp, m, g, c = setup("compass_disc", "paper", from_orbit=True)
    sensing = parse_sensing(spec, m.params, "ekf")
    return walks(exp, m, g, c, engine, steps, sensing=sensing, external=True, precision=precision)


def test_exported_ekf_is_the_compiled_python_ekf_on_the_same_readings():
    """compass_disc's own sensors ([sensors]: motor-side encoders, gyro,
    accelerometer, contact switches, seeded noise), 3 steps with the exported
    controller and its EKF in the loop; at every sample the loop's compiled
    EKF runs beside it on the same readings and torques.  The two are in the
    same labels at every sample (each touchdown detected at the same sample,
    each reset the impact map), their estimates within 1e-9 in double
    (measured 2.7e-11, on the disc's speed, 4e-12 elsewhere: the Jacobian's
    forward differences, step 1e-6, divide the last-bit differences of the two
    printings of the dynamics by 1e-6).  The float build's estimate is within
    1 % of the EKF's own error against the true state (measured 3.5e-4 rad/s
    on the disc's speed, 5.5e-5 rad/s, 1.5e-6 rad: at most 0.5 % of it)."""
    py, walk, ext = ekf_walks()
    assert py.status.ok and walk.status.ok and len(walk.steps) == 3
    est = ext.estimates()
    assert est["label_differs"] == 0 and est["samples"] > 2000, est
    assert est["x"] <= 1e-9 and est["gyro"] <= 1e-9, est
    _, walk_f, ext_f = ekf_walks(precision="float")
    est_f = ext_f.estimates()
    assert est_f["label_differs"] == 0 and walk_f.status.ok
    own = np.abs(walk_f.estimation_error).max(axis=0)  # the compiled EKF's, against the truth
    each = np.array(est_f["each"][: len(own)])
    assert np.all(each <= 0.01 * own) and each.max() > 1e-6, (each, own)


def test_exported_ekf_in_mujoco_is_the_compiled_python_ekf():
    """MuJoCo as the robot (its contact forces close the switches, its hip
    velocity feeds the accelerometer), 3 steps: the exported EKF and the
    loop's compiled one on the same readings agree in labels at every sample
    and in their estimates to 1e-9 (measured 7.7e-11)."""
    py, walk, ext = ekf_walks(engine="mujoco")
    assert py.status.ok and walk.status.ok and len(walk.steps) == 3
    est = ext.estimates()
    assert est["label_differs"] == 0 and est["samples"] > 2000, est
    assert est["x"] <= 1e-9 and est["gyro"] <= 1e-9, est


def test_exported_ekf_keeps_the_standing_start_noise_until_the_first_touchdown():
    """The encoders, the switches and a tilt output (no gyro: the process
    noise is q_acc_start = 5e-4 until the first touchdown, then q_acc = 0.01,
    docs/estimation.md), 3 steps from the orbit: the exported EKF and the
    loop's compiled one on the same readings agree in labels at every sample
    and in their estimates to 1e-9, on both sides of the first touchdown (a C
    port that keeps q_acc throughout parts from the loop's EKF by 1.8e-2,
    measured)."""
    py, walk, ext = ekf_walks("robot,gyro=none,accelerometer=none,tilt.noise=0.01,seed=1")
    assert py.status.ok and walk.status.ok and len(walk.steps) == 3
    est = ext.estimates()
    assert est["label_differs"] == 0 and est["samples"] > 2000, est
    assert est["x"] <= 1e-9, est


def test_exported_ekf_in_the_rigid_loop_walks_the_python_walk():
    """The suite's gyro, accelerometer and switches (seeded noise) with the
    joint angles read exactly (no encoders: a walk that crosses an encoder
    count's edge where the other does not reads one count more, 6e-5 rad at
    the disc, and with the robot's encoders the two walks part by 1e-5 in 3
    steps), 5 steps: the Python loop with its EKF and the loop with the
    exported controller and EKF walk the same pre-impact states to 1e-9
    (measured 8e-11)."""
    py, walk, ext = ekf_walks("robot,encoders=none,seed=1", steps=5)
    same_walk(py, walk, 1e-9)
    assert ext.estimates()["label_differs"] == 0


def test_cli_export_with_the_ekf(tmp_path):
    """`discwalker export --sensors robot`: compass_disc's suite and the EKF
    (with the constrained law of its motor model): the joint-side counts are
    the suite's (4096 motor-side counts times the gears 4 and 30), the files
    compile cleanly in both precisions (-Wdouble-promotion in float) and the
    README's main loop runs; an estimator or a suite the export cannot carry
    is refused with one line."""
    import json

    out = tmp_path / "lib"
    res = cli("export", "--sensors", "robot", "--out", out, "--json")
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["estimator"] == "ekf" and info["law"] == "constrained"
    assert info["counts_per_rev"] == [4096 * 4, 4096 * 30]
    assert info["sensors"] == ["encoders", "gyro", "accelerometer", "contact"]
    assert "#define DW_EKF 1" in (out / "dw_config.h").read_text()
    assert "extended Kalman filter" in (out / "README.md").read_text()
    srcs = ["dw_controller.c", "dw_ekf.c", "dw_dynamics.c", "dw_tables.c"]
    strict = [compiler(), "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-c"]
    subprocess.run([*strict, *srcs], cwd=out, check=True)
    subprocess.run([*strict, "-DDW_FLOAT", "-Wdouble-promotion", *srcs], cwd=out, check=True)
    for name in srcs:
        for line in (out / name).read_text().splitlines():
            s = line.strip()
            assert not (s.startswith("static ") and "(" not in s), (name, s)
        assert "malloc" not in (out / name).read_text()
    subprocess.run([compiler(), "-std=c99", "-O2", "-o", "ex", "example_main.c", *srcs, "-lm"],
                   cwd=out, check=True)  # fmt: skip
    run = subprocess.run([out / "ex"], capture_output=True, text=True, check=True)
    assert len(run.stdout.split()) == 10 and all(np.isfinite(float(v)) for v in run.stdout.split())
    for args, needle in (
        (["--sensors", "robot", "--estimator", "complementary"], "not exported"),
        (["--sensors", "robot,encoders=none"], "needs [sensors.encoders]"),
        (["--sensors", "robot", "--encoders", "4096"], "the suite's"),
        (["--estimator", "ekf"], "--sensors"),
    ):
        res = cli("export", "--out", tmp_path / "bad", *args)
        assert res.returncode == 2 and needle in res.stderr, res.stderr
        assert len(message_lines(res.stderr)) == 1, res.stderr


# ---- on a Cortex-M4F (QEMU) --------------------------------------------------


def test_float_math_is_within_two_ulps():
    """dw_mathf.h's sine, cosine and exponential (the float build's, the
    same bits on every target) against the double functions, on 200,000
    seeded arguments over |x| < 100 (exp: |x| < 80): within 2 units in the
    last place of max(|f(x)|, 1/2) for sine and cosine (measured 1.47: near
    their zeros the error is the reduction's, 1.3 2^-24 absolute) and of
    exp(x) for the exponential (measured 0.93)."""
    import ctypes

    f = library("compass_disc", "paper", "float").lib.dw_host_mathf
    P = ctypes.POINTER(ctypes.c_float)
    rng = np.random.default_rng(0)
    for which, ref, span, floor in (
        (0, np.sin, 100.0, 0.5),
        (1, np.cos, 100.0, 0.5),
        (2, np.exp, 80.0, 0.0),
    ):
        x = rng.uniform(-span, span, 200_000).astype(np.float32)
        y = np.zeros_like(x)
        f(which, len(x), x.ctypes.data_as(P), y.ctypes.data_as(P))
        exact = ref(x.astype(np.float64))
        scale = np.maximum(np.abs(exact), floor).astype(np.float32)
        ulp = np.spacing(scale).astype(np.float64)
        assert (np.abs(y - exact) / ulp).max() <= 2.0, which


def _arm_tools():
    from discwalker.export.arm import missing_tools

    return missing_tools()


#: the Cortex-M4F tests: skipped only without the cross toolchain and QEMU
#: (.ci/run installs them, so CI runs these)
needs_arm = pytest.mark.skipif(
    bool(_arm_tools()),
    reason=f"no Cortex-M4F toolchain: {', '.join(_arm_tools())} "
    "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)",
)


@functools.cache
def arm_runs(robot):
    from discwalker.export.arm import run_arm, run_host_float, vectors

    _, m, _, c = setup(robot, "paper")
    e = exported(robot, "paper")
    v = vectors(m, c, e)
    return run_arm(e, v), run_host_float(e, v)


@needs_arm
@pytest.mark.parametrize("robot, budget", [("compass_disc", 16_800), ("rabbit_disc", 168_000)])
def test_cortex_m4f_prints_the_host_float_torques_within_its_budget(robot, budget):
    """Cross-compiled for a Cortex-M4F, run under QEMU (mps2-an386,
    semihosting): 1000 samples of dw_step through a touchdown and 64 dw_law
    calls print the host float build's torques to the last bit; every call
    takes at most ``budget`` instructions (QEMU's count: 10 kHz at 168 MHz
    for compass_disc, 1 kHz for rabbit_disc)."""
    arm, host = arm_runs(robot)
    assert arm.touchdowns == host.touchdowns >= 1
    assert np.all(arm.step_codes == 0) and np.all(arm.law_codes == 0)
    assert np.array_equal(arm.step_torques, host.step_torques)
    assert np.array_equal(arm.law_torques, host.law_torques)
    assert 39.0 < arm.instructions_per_tick < 41.0  # QEMU's 25 MHz SysTick, 1 ns an instruction
    assert 500 < arm.step_instructions.max() <= budget
    assert arm.law_instructions.max() <= arm.step_instructions.max()
    assert arm.code_bytes > 1000 and arm.table_bytes > 1000


@functools.cache
def arm_runs_ekf(robot="compass_disc"):
    from discwalker.closedloop.sensing import parse_sensing
    from discwalker.export.arm import run_arm, run_host_float, vectors

    _, m, _, c = setup(robot, "paper")
    e = export_controller(c, sensing=parse_sensing("robot", m.params, "ekf"))
    v = vectors(m, c, e)
    return run_arm(e, v), run_host_float(e, v)


@needs_arm
def test_cortex_m4f_runs_the_ekf_within_a_millisecond():
    """The export with the EKF (compass_disc's suite) on the Cortex-M4F under
    QEMU: 1000 samples of dw_step on an ideal IMU's readings through a
    touchdown (the EKF detects it and resets) print the host float build's
    torques to the last bit; every call within 168,000 instructions (1 kHz at
    168 MHz; measured 44,320 at the touchdown, 14,778 on average)."""
    arm, host = arm_runs_ekf()
    assert arm.touchdowns == host.touchdowns >= 1
    assert np.all(arm.step_codes == 0) and np.all(arm.law_codes == 0)
    assert np.array_equal(arm.step_torques, host.step_torques)
    assert np.array_equal(arm.law_torques, host.law_torques)
    assert 5_000 < arm.step_instructions.max() <= 168_000
    assert arm.sizes["dw_ekf.o"][0] > 2000


# ---- software in the loop over UDP ------------------------------------------


def sil_setup():
    from discwalker.closedloop.loop import ClosedLoop
    from discwalker.closedloop.sampling import Sampling

    exp, m, g, c = setup("compass_disc", "paper", from_orbit=True)
    loop = ClosedLoop(m, c.blocks(), checks=exp.checks(), sampling=Sampling(1000.0))
    return exported("compass_disc", "paper", from_orbit=True), loop, exp.initial_state(m, g)


@pytest.mark.parametrize("engine, latency", [("rigid", 0), ("mujoco", 1)])
def test_udp_walk_is_the_inprocess_walk(engine, latency):
    """MuJoCo (or the rigid model) as the robot, the controller a process of
    its own over UDP on the loopback: with no packet lost, the walk is the
    in-process one with the same latency (0: the answer within the sample;
    1: applied a sample later), bit for bit."""
    from discwalker.export.sil import inprocess_walk, sil_walk

    e, loop, x0 = sil_setup()
    ref = inprocess_walk(e, loop, x0, steps=5, engine=engine, latency=latency)
    run = sil_walk(e, loop, x0, steps=5, engine=engine, latency=latency, timeout=5.0)
    assert run.trajectory.status.ok and len(run.trajectory.steps) == 5
    assert run.robot["lost"] == run.robot["late"] == run.robot["bad"] == 0
    assert run.robot["sent"] == run.robot["answered"] == run.controller["answered"]
    for a, b in zip(ref.steps, run.trajectory.steps, strict=True):
        assert np.array_equal(a.x_minus, b.x_minus) and a.period == b.period


def test_udp_lost_and_late_packets_are_held_counted_and_survived():
    """Every 50th sensor packet never sent (the robot holds its torques, the
    controller's estimator bridges the gap), every 77th answer sent 30 ms
    late (past the robot's 20 ms wait: held, then dropped as late when it
    comes): the walk goes on, both ends count exactly that, neither fails."""
    from discwalker.export.sil import sil_walk

    e, loop, x0 = sil_setup()
    run = sil_walk(
        e, loop, x0, steps=5, engine="rigid", timeout=0.02, drop_every=50,
        controller_args=("--late-every", "77", "--late-us", "30000"),
    )  # fmt: skip
    r, c = run.robot, run.controller
    assert run.trajectory.status.ok and len(run.trajectory.steps) == 5
    assert r["dropped"] > 50 and r["dropped"] == c["gaps"] == c["missed"]
    assert c["delayed"] > 30 and c["failures"] == 0 and c["bad"] == 0
    assert r["lost"] >= r["dropped"] + c["delayed"]  # each held
    assert 0 < r["late"] <= r["lost"]  # a late answer was a lost one, then dropped


def test_udp_packets_are_the_documented_format():
    """A sensor packet built from dw_udp.h's table with Python's struct,
    garbage around it: the controller ignores the garbage (counted) and
    answers the packet with the torques dw_step gives on the same readings."""
    import socket
    import struct

    from discwalker.export.sil import ControllerProcess

    e, _, x0 = sil_setup()
    lib = build_host(e)
    n = 3
    angles = x0[:n].copy()
    host = lib.new_host("counts", 0, dq0=x0[n:])
    tau = np.zeros(n - 1)
    y = np.zeros(4)
    P = np.ctypeslib.as_ctypes
    lib.lib.dw_host_step(host.ctypes.data, 0.0, P(angles), 1, P(tau), P(y))
    counts = [int(round(a * 16384 / (2 * np.pi))) for a in angles[:2]]
    with ControllerProcess(e, dq0=x0[n:]) as proc:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.settimeout(5.0)
        addr = ("127.0.0.1", proc.port)
        s.sendto(b"not a packet", addr)
        packet = struct.pack("<IIdII2id", 0x31535744, 0, 0.0, 1, 2, *counts, angles[2])
        assert len(packet) == 24 + 4 * 2 + 8
        s.sendto(packet, addr)
        answer = s.recv(512)
        magic, seq, code, nu, *torque = struct.unpack("<IIiI2d", answer)
        s.sendto(struct.pack("<II", 0x31515744, 1), addr)  # stop
        counts_out = proc.stop()
    assert (magic, seq, code, nu) == (0x31545744, 0, 0, 2)
    assert torque == list(tau)
    assert counts_out["bad"] == 1 and counts_out["answered"] == 1


# ---- docs/export.md ------------------------------------------------------------


def test_export_page_is_what_its_stored_runs_give():
    """docs/export.md = docs/export.md.in filled from docs/export.json (run
    ``python docs/make_export.py``), and the json's Cortex-M4F numbers are
    the code's: sizes and instruction counts recomputed (exact under QEMU's
    instruction count, for the toolchain the json names)."""
    import importlib.util
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("make_export", root / "docs" / "make_export.py")
    mk = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mk)
    res = json.loads(mk.RESULTS.read_text())
    assert mk.PAGE.read_text() == mk.render(res), (
        "stale docs/export.md: run `python docs/make_export.py --render` (template edited) "
        "or `python docs/make_export.py` (code changed)"
    )
    if _arm_tools() or mk.tool_versions() != res["tools"]:
        pytest.skip("the Cortex-M4F numbers are checked with the json's toolchain")
    arm, _ = arm_runs("compass_disc")
    stored = res["arm"]["compass_disc"]
    assert arm.code_bytes == stored["code_bytes"] and arm.table_bytes == stored["table_bytes"]
    assert arm.step_instructions.max() == stored["step_max"]
    assert arm.law_instructions.mean() == pytest.approx(stored["law_mean"], rel=1e-12)
    # the constrained law's column (the motor model's export)
    con = mk.arm_numbers("compass_disc", motor_envelope())
    stored = res["constrained"]["arm"]
    assert con["equal"] and stored["equal"]
    for k in ("code_bytes", "table_bytes", "step_max", "law_max"):
        assert con[k] == stored[k], k
    # the float program: the constrained law within the 10 kHz budget too, on the walk's
    # samples and on 64 states where its limits bind (measured 9,400 and 10,400)
    assert con["step_max"] <= 16_800 and con["law_max"] <= 16_800
    # the EKF's column (the export with compass_disc's [sensors])
    arm, _ = arm_runs_ekf()
    stored = res["ekf"]["arm"]["compass_disc"]
    assert arm.code_bytes == stored["code_bytes"] and arm.table_bytes == stored["table_bytes"]
    assert arm.step_instructions.max() == stored["step_max"]


# ---- the command ----------------------------------------------------------------


def cli(*args):
    return discwalker_cli(*args)


def test_cli_export_of_a_gait_file_builds(tmp_path):
    """`discwalker export --gait FILE --controller time --out DIR --json`:
    the robot is the gait file's, the library is the time-indexed law on that
    gait (its digest), and the exported README's main loop builds and runs."""
    import json

    _, _, g, _ = setup()
    path = g.save(tmp_path / "gait.json")
    out = tmp_path / "lib"
    res = cli("export", "--gait", path, "--controller", "time", "--encoders", "q_d=4096,q_r=-8192",
              "--rate", 500, "--out", out, "--json")  # fmt: skip
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert info["robot"] == "compass_disc" and info["controller"] == "time"
    assert info["gait_digest"] == g.to_dict()["content_digest"]
    assert info["counts_per_rev"] == [4096, -8192] and info["rate"] == 500.0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["resolved"]["export"]["gait_digest"] == info["gait_digest"]
    config = (out / "dw_config.h").read_text()
    assert "#define DW_LAW DW_LAW_TIME" in config and "#define DW_PERIOD DW_C(0.002)" in config
    srcs = [
        "example_main.c",
        "dw_controller.c",
        "dw_estimator_fd.c",
        "dw_dynamics.c",
        "dw_tables.c",
    ]
    subprocess.run([compiler(), "-std=c99", "-O2", "-o", "ex", *srcs, "-lm"], cwd=out, check=True)
    run = subprocess.run([out / "ex"], capture_output=True, text=True, check=True)
    assert len(run.stdout.split()) == 10


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--cutoff", "600"], "cutoff = 600.0 Hz"),
        (["--encoders", "many"], "--encoders 'many'"),
        (["--encoders", "q_x=4096"], "no joint 'q_x'"),
        (["--controller", "hzd", "--beta0", "3"], "--beta0"),
        (["--saturate"], "torque limit"),
    ],
)
def test_cli_export_bad_input_exits_2_with_one_line(tmp_path, args, needle):
    res = cli("export", "--out", tmp_path / "lib", *args)
    assert res.returncode == 2 and needle in res.stderr, res.stderr
    assert len(message_lines(res.stderr)) == 1, res.stderr


def test_the_external_sample_body_is_its_source_specialized(tmp_path):
    """export/_external.py generates the external sample body as the closed
    loop's sources generate theirs: the source verbatim outside its structure
    block, and the generated text passes ruff's F rules on its own."""
    import sys
    from pathlib import Path

    import discwalker as dw
    from discwalker.dynamics.codegen import BLOCK_END, BLOCK_START
    from discwalker.export.inloop import external_source

    text = external_source(dw.load_robot("compass_disc"))
    source = (Path(dw.__file__).parent / "export" / "_external.py").read_text()

    def outside(t):
        a, b = t.index(BLOCK_START), t.index(BLOCK_END)
        return t[:a], t[b:]

    head, tail = outside(text)
    s_head, s_tail = outside(source)
    assert head.split("\n", 1)[1] == s_head and tail == s_tail
    (tmp_path / "_external.py").write_text(text)
    ruff = [sys.executable, "-m", "ruff", "check", "--isolated", "--select", "F,E9", str(tmp_path)]
    res = subprocess.run(ruff, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
