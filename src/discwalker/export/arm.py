"""The exported controller on a Cortex-M4F: cross-compiled, run under QEMU.

:func:`run_arm` builds the exported library in float with Debian's
``arm-none-eabi-gcc`` (``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard
-mfpu=fpv4-sp-d16``, newlib with semihosting: ``--specs=rdimon.specs``)
together with ``c/arm/dw_vectors_main.c`` (a fixed set of inputs:
:func:`vectors`), runs it on QEMU's MPS2 AN386 board (a Cortex-M4 with its
FPU) with ``-semihosting-config enable=on,target=native`` and ``-icount
shift=0`` (the virtual clock advances one nanosecond per instruction, so the
board's SysTick timer, 25 MHz, counts instructions: 40 a tick, calibrated
in every run on a loop of known length), and returns an :class:`ArmRun`:
the torques it printed, the instructions per call, the code and table
sizes (``arm-none-eabi-size``).  :func:`run_host_float` runs the same
program built for the host in float, whose torques the M4's must equal.

The count is of instructions, not cycles: a Cortex-M4 takes one cycle for
most instructions and more for loads, branches and divisions (a float
division 14), so the control rates derived from it
(:attr:`ArmRun.max_rate`) are upper bounds at the clock given.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .exporter import C_DIR, Exported
from .host import _build

ARM_DIR = C_DIR / "arm"
#: the M4F's compiler flags (the library: -Wdouble-promotion, no double arithmetic)
ARM_FLAGS = (
    "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16",
    "-std=c99", "-O2", "-ffp-contract=off", "-DDW_FLOAT", "-Wall", "-Wextra", "-Werror",
)  # fmt: skip
QEMU = (
    "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
    "-semihosting-config", "enable=on,target=native", "-icount", "shift=0",
)  # fmt: skip
TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "qemu-system-arm")
#: the Debian packages of the tools (.ci/run installs them)
PACKAGES = "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"


def missing_tools() -> list[str]:
    """The tools of :data:`TOOLS` not on the PATH (and newlib's rdimon specs)."""
    missing = [t for t in TOOLS if shutil.which(t) is None]
    gcc = shutil.which("arm-none-eabi-gcc")
    if gcc is not None:
        res = subprocess.run([gcc, "-print-file-name=rdimon.specs"], capture_output=True, text=True)
        if not Path(res.stdout.strip()).is_file():
            missing.append("rdimon.specs (libnewlib-arm-none-eabi)")
    return missing


def vectors(model, controller, exported: Exported, steps: int = 1000) -> str:
    """``dw_vectors.h``: ``steps`` samples of sensor readings at the
    exported rate along a continuous-time walk of ``controller`` from its
    orbit (through its first touchdown: the joints in leg A's labels, the
    nearest encoder counts, the IMU's pitch, the stance foot's switch), and
    64 states of that walk for ``dw_law`` alone (a constrained law's: and
    64 seeded states where its limits bind, :func:`~.verify.binding_states`)."""
    from ..closedloop.loop import ClosedLoop
    from ..gait.orbit import nominal_velocity
    from .inloop import joints_of

    info = exported.info
    n = model.n
    T = 1.0 / info["rate"]
    loop = ClosedLoop(model, controller.blocks())
    Q, DQ = nominal_velocity(model, controller.gait, [controller.gait.q_plus])
    x0 = np.r_[Q[0], DQ[0]]  # on the orbit just after a touchdown
    tr = loop.simulate(x0, t_end=(steps + 1) * T, steps=10)
    if not tr.status.ok:
        raise RuntimeError(f"the vectors' walk failed: {tr.status}")
    ts = np.arange(steps) * T
    rows = []
    for t in ts:
        k = int(np.searchsorted(tr.t, t, side="right")) - 1
        k = min(max(k, 0), len(tr.t) - 2)
        if tr.step_index[k + 1] != tr.step_index[k]:  # a touchdown between: the earlier side
            x = np.concatenate([tr.q[k], tr.dq[k]])
        else:
            a = (t - tr.t[k]) / (tr.t[k + 1] - tr.t[k])
            x = (1 - a) * np.concatenate([tr.q[k], tr.dq[k]]) + a * np.concatenate(
                [tr.q[k + 1], tr.dq[k + 1]]
            )
        stance = int(tr.step_index[k]) % 2
        rows.append((joints_of(model, x, stance)[:n], stance))
    cpr = np.array(info["counts_per_rev"], dtype=float)
    counts = [np.rint(j[: n - 1] * cpr / (2 * np.pi)).astype(np.int64) for j, _ in rows]
    ekf = info.get("estimator") == "ekf"
    if ekf:
        gyro, acc = _imu_readings(model, ts, tr, rows, T)
    sel = np.linspace(0, len(tr.t) - 1, 64).astype(int)
    law_t, law_q, law_dq = tr.t[sel], tr.q[sel], tr.dq[sel]
    if info["law"] == "constrained":  # and 64 states where the limits bind: the program runs
        from .verify import binding_states

        bt, bq, bdq = binding_states(model, controller.gait, 64, seed=7)
        law_t, law_q, law_dq = np.r_[law_t, bt], np.r_[law_q, bq], np.r_[law_dq, bdq]

    def arr(name, ctype, values, shape):
        vals = ", ".join(values)
        return f"static const {ctype} {name}{shape} = {{{vals}}};\n"

    def real(v):
        return f"DW_C({float(v)!r})"

    dq0 = x0[n:]
    out = [
        "/* dw_vectors.h -- written by discwalker.export.arm: the fixed inputs of",
        " * dw_vectors_main.c (a continuous-time walk sampled at the exported rate). */",
        f"#define DW_V_STEPS {steps}",
        f"#define DW_V_LAWS {len(law_t)}",
        arr("dw_v_dq0", "dw_real", [real(v) for v in dq0], "[DW_NQ]"),
        arr("dw_v_t", "double", [repr(float(t)) for t in ts], "[DW_V_STEPS]"),
        arr(
            "dw_v_counts",
            "int32_t",
            ["{" + ", ".join(str(int(c)) for c in row) + "}" for row in counts],
            "[DW_V_STEPS][DW_NJ]",
        ),
        arr("dw_v_imu", "dw_real", [real(j[n - 1]) for j, _ in rows], "[DW_V_STEPS]"),
        arr("dw_v_contact", "uint32_t", [str(1 << st) for _, st in rows], "[DW_V_STEPS]"),
        *(
            [
                arr("dw_v_q0", "dw_real", [real(v) for v in x0[:n]], "[DW_NQ]"),
                arr("dw_v_gyro", "dw_real", [real(v) for v in gyro], "[DW_V_STEPS]"),
                arr(
                    "dw_v_acc",
                    "dw_real",
                    ["{" + ", ".join(real(v) for v in a) + "}" for a in acc],
                    "[DW_V_STEPS][2]",
                ),
            ]
            if ekf
            else []
        ),
        arr("dw_v_law_t", "double", [repr(float(t)) for t in law_t], "[DW_V_LAWS]"),
        arr(
            "dw_v_law_q",
            "dw_real",
            ["{" + ", ".join(real(v) for v in q) + "}" for q in law_q],
            "[DW_V_LAWS][DW_NQ]",
        ),
        arr(
            "dw_v_law_dq",
            "dw_real",
            ["{" + ", ".join(real(v) for v in dq) + "}" for dq in law_dq],
            "[DW_V_LAWS][DW_NQ]",
        ),
    ]
    return "\n".join(out)


def _imu_readings(model, ts, tr, rows, T):
    """The ideal IMU of the EKF's vectors at the sample times ``ts``: the IMU
    body's rate (the gyro) and the mean specific force at the hip over the
    last period in the body's (forward, up) axes (the accelerometer: the
    sensor model of :func:`discwalker.control._sensors.sense` without noise,
    bias or filter), on the walk ``tr`` sampled as :func:`vectors` does."""
    from ..closedloop.sensing import Sensing
    from ..description.sensors import SensorSuite
    from ..dynamics.codegen import POINT_LAYOUT, load_kernels
    from .inloop import joints_of

    n = model.n
    row = Sensing(model.params.sensors or SensorSuite()).imu_rows(model)[0]
    kern = load_kernels(model.structure)
    J = np.empty((len(POINT_LAYOUT), 2, n))
    hip = POINT_LAYOUT["hip"]
    lift = np.array([0.0, model.params.environment.gravity])
    gyro, acc, v_prev = [], [], None
    for t, (_, stance) in zip(ts, rows, strict=True):
        k = min(max(int(np.searchsorted(tr.t, t, side="right")) - 1, 0), len(tr.t) - 2)
        x = np.concatenate([tr.q[k], tr.dq[k]])
        if tr.step_index[k + 1] == tr.step_index[k]:
            a = (t - tr.t[k]) / (tr.t[k + 1] - tr.t[k])
            x = (1 - a) * x + a * np.concatenate([tr.q[k + 1], tr.dq[k + 1]])
        kern.point_jacobians(x[:n], model.p, J)
        v = J[hip] @ x[n:]  # the hip's world velocity, the stance foot at rest
        xa = joints_of(model, x, stance)  # leg A's labels: the IMU body is row . q there
        th, om = row @ xa[:n], row @ xa[n:]
        f = (v - (v if v_prev is None else v_prev)) / T + lift
        v_prev = v
        c, s = np.cos(th), np.sin(th)
        gyro.append(om)
        acc.append((f[0] * c - f[1] * s, f[0] * s + f[1] * c))
    return gyro, acc


@dataclass
class ArmRun:
    """What a run printed: ``step_torques (steps, n-1)`` of ``dw_step``,
    ``law_torques (64, n-1)`` of ``dw_law``, their codes, the instructions of
    each call (``step_instructions``, ``law_instructions``), the steps the
    controller counted, and the object sizes [bytes] (``sizes``: per object
    ``(text, data, bss)``; ``libm``: the math functions linked)."""

    step_torques: np.ndarray
    law_torques: np.ndarray
    step_codes: np.ndarray
    law_codes: np.ndarray
    touchdowns: int
    step_instructions: np.ndarray | None = None
    law_instructions: np.ndarray | None = None
    instructions_per_tick: float | None = None
    sizes: dict | None = None
    libm: int | None = None

    @property
    def code_bytes(self) -> int:
        """The library's code (and its small constants) [bytes]: ``.text`` of
        every object but the tables."""
        return sum(v[0] for k, v in self.sizes.items() if k != "dw_tables.o")

    @property
    def table_bytes(self) -> int:
        """The constant tables (``dw_tables.o``) [bytes]."""
        return self.sizes["dw_tables.o"][0]

    def max_rate(self, clock: float = 168e6, which: str = "step") -> float:
        """[Hz] the highest control rate at ``clock`` [Hz] if one instruction
        took one cycle (the worst call of ``which``: ``"step"`` or ``"law"``)."""
        ins = self.step_instructions if which == "step" else self.law_instructions
        return clock / float(np.max(ins))


def _parse(text: str, nu: int) -> ArmRun:
    steps, laws, sc, lc, st, lt = [], [], [], [], [], []
    touchdowns, ratio = None, None
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        if f[0] == "step":
            sc.append(int(f[2]))
            steps.append([float(v) for v in f[3 : 3 + nu]])
        elif f[0] == "law":
            lc.append(int(f[2]))
            laws.append([float(v) for v in f[3 : 3 + nu]])
        elif f[0] == "steps":
            touchdowns = int(f[1])
        elif f[0] == "calibration":
            ratio = int(f[1]) / int(f[3])
        elif f[0] == "tick":
            (st if f[1] == "step" else lt).append(int(f[3]))
    if touchdowns is None:
        raise RuntimeError(f"the program's output is incomplete:\n{text[-2000:]}")
    run = ArmRun(
        step_torques=np.array(steps),
        law_torques=np.array(laws),
        step_codes=np.array(sc),
        law_codes=np.array(lc),
        touchdowns=touchdowns,
    )
    if ratio is not None:
        run.instructions_per_tick = ratio
        run.step_instructions = np.array(st) * ratio
        run.law_instructions = np.array(lt) * ratio
    return run


def _with_vectors(exported: Exported, vectors_h: str) -> Exported:
    files = dict(exported.files)
    files["dw_vectors.h"] = vectors_h
    files["dw_vectors_main.c"] = (ARM_DIR / "dw_vectors_main.c").read_text()
    return Exported(files=files, info=exported.info)


def run_host_float(exported: Exported, vectors_h: str) -> ArmRun:
    """The fixed inputs through the host's float build."""
    from .host import build_program

    exe = build_program(_with_vectors(exported, vectors_h), "dw_vectors_main.c", "vectors", "float")
    out = subprocess.run([exe], capture_output=True, text=True, check=True).stdout
    return _parse(out, exported.info["n"] - 1)


def run_arm(exported: Exported, vectors_h: str, timeout: float = 300.0) -> ArmRun:
    """The fixed inputs through the Cortex-M4F build under QEMU (module docstring)."""
    missing = missing_tools()
    if missing:
        raise InputError(
            f"the Cortex-M4F run needs {', '.join(missing)} (apt-get install {PACKAGES})"
        )
    e = _with_vectors(exported, vectors_h)
    gcc = shutil.which("arm-none-eabi-gcc")
    extra = (ARM_DIR / "startup.c", ARM_DIR / "link.ld")
    lib_flags = (*ARM_FLAGS, "-Wdouble-promotion", "-c")
    objs = _build(e, lib_flags, e.sources, "objects.stamp", compiler_=gcc)
    d = objs.parent
    elf_flags = (*ARM_FLAGS, "-DDW_ARM_TIMING", "--specs=rdimon.specs", "-T", "link.ld")
    elf = _build(
        e, elf_flags, (*e.sources, "dw_vectors_main.c"), "vectors.elf", extra=extra, compiler_=gcc
    )
    sizes = {}
    size = subprocess.run(
        ["arm-none-eabi-size", *(Path(s).with_suffix(".o").name for s in e.sources)],
        cwd=d,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for line in size.splitlines()[1:]:
        f = line.split()
        sizes[f[5]] = (int(f[0]), int(f[1]), int(f[2]))
    nm = subprocess.run(
        ["arm-none-eabi-nm", "-S", "--size-sort", str(elf)], capture_output=True, text=True
    ).stdout
    libm = 0
    for line in nm.splitlines():
        f = line.split()
        if len(f) == 4 and re.search(r"(sinf|cosf|expf|rem_pio2f|sincosf|__math_)", f[3]):
            libm += int(f[1], 16)
    res = subprocess.run(
        ["qemu-system-arm", *QEMU, "-kernel", str(elf)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if res.returncode != 0:
        raise RuntimeError(f"qemu-system-arm exited {res.returncode}: {res.stderr[-2000:]}")
    run = _parse(res.stdout, exported.info["n"] - 1)
    run.sizes = sizes
    run.libm = libm
    return run
