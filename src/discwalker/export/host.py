"""The exported library built and loaded on the host (the system C compiler).

:func:`build_host` compiles an :class:`~discwalker.export.exporter.Exported`
library with ``cc`` into a shared object, together with the host harness
``c/host/dw_host.c`` (the robot's side in simulation: sensors from a state,
the bus latency, the robot end of the UDP link, the calls of the tests and
the benchmark), and loads it with :mod:`ctypes` (:class:`HostLibrary`).
Builds are cached in ``<cache>/export/<hash>`` by the hash of their files and
flags.  Every build uses ``-ffp-contract=off`` (no fused multiply-adds: the
same roundings as the compiled Python and as the Cortex-M4F build) and
``-Wall -Wextra -Werror``.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..dynamics.codegen import cache_root
from ..errors import InputError
from .exporter import C_DIR, Exported

HOST_HARNESS = C_DIR / "host" / "dw_host.c"
#: the flags of every host build (the precision adds -DDW_FLOAT)
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", "-fPIC")

_P = ctypes.POINTER(ctypes.c_double)


def compiler() -> str | None:
    """The host's C compiler (``$CC``, else ``cc``, ``gcc`` or ``clang``), or ``None``."""
    for c in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if c and shutil.which(c):
            return shutil.which(c)
    return None


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_P)


def _build(
    exported: Exported, flags: tuple, sources: tuple, output: str, extra=(), compiler_=None
) -> Path:
    """Compile ``sources`` of ``exported`` (plus the files ``extra``) with
    ``compiler_`` (default :func:`compiler`) and ``flags`` in a build
    directory cached by their hash: into the program or library ``output``,
    or with ``-c`` into objects (``output`` then names a stamp file written
    last).  Returns the path of ``output``."""
    cc = compiler_ or compiler()
    if cc is None:
        raise InputError("no C compiler found (set CC, or install cc/gcc/clang)")
    h = hashlib.sha256(" ".join((cc, *flags, *sources, output)).encode())
    for name in sorted(exported.files):
        h.update(name.encode())
        h.update(exported.files[name].encode())
    for p in extra:
        h.update(Path(p).read_bytes())
    d = cache_root() / "export" / h.hexdigest()[:16]
    target = d / output
    if target.exists():
        return target
    d.mkdir(parents=True, exist_ok=True)
    exported.write(d)
    for p in extra:
        shutil.copy(p, d / Path(p).name)
    files = [*sources, *(Path(p).name for p in extra if not str(p).endswith(".ld"))]
    if "-c" in flags:
        cmd = [cc, *flags, *files]
        res = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed in {d}:\n{res.stdout}{res.stderr}")
        target.write_text(" ".join(cmd) + "\n")
        return target
    fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
    os.close(fd)
    cmd = [cc, *flags, "-o", tmp, *files, "-lm"]
    res = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    if res.returncode != 0:
        os.unlink(tmp)
        raise RuntimeError(f"{' '.join(cmd)} failed in {d}:\n{res.stdout}{res.stderr}")
    os.replace(tmp, target)
    return target


def build_host(exported: Exported, precision: str = "double") -> HostLibrary:
    """The library and the host harness as a shared object, loaded."""
    if precision not in ("double", "float"):
        raise InputError(f"precision = {precision!r}: 'double' or 'float'")
    flags = CFLAGS + (("-DDW_FLOAT",) if precision == "float" else ()) + ("-shared",)
    path = _build(exported, flags, exported.sources, "libdw_host.so", extra=(HOST_HARNESS,))
    return HostLibrary(path, exported, precision)


def build_program(exported: Exported, main: str, name: str, precision: str = "double") -> Path:
    """An executable of the library and the C file ``main`` of the export
    (``example_main.c``, ``dw_udp_controller.c``)."""
    flags = CFLAGS[:-1] + (("-DDW_FLOAT",) if precision == "float" else ())
    return _build(exported, flags, (*exported.sources, main), name)


@dataclass
class HostLibrary:
    """A loaded host build: the law on many states, the harness's state
    (:meth:`new_host`) and the addresses of its per-sample functions."""

    path: Path
    exported: Exported
    precision: str

    def __post_init__(self):
        lib = ctypes.CDLL(str(self.path))
        self.lib = lib
        lib.dw_host_size.restype = ctypes.c_size_t
        lib.dw_host_real_bytes.restype = ctypes.c_int
        lib.dw_host_law_many.argtypes = [
            ctypes.c_int, _P, ctypes.c_double, ctypes.c_double, _P, _P,
            ctypes.POINTER(ctypes.c_int), _P, _P,
        ]  # fmt: skip
        lib.dw_host_envelope_many.argtypes = [
            ctypes.c_int, _P, _P, _P, _P, _P, _P, ctypes.POINTER(ctypes.c_int),
        ]  # fmt: skip
        lib.dw_host_init.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int, _P]
        lib.dw_host_start_state.argtypes = [ctypes.c_void_p, _P]
        lib.dw_host_step.argtypes = [ctypes.c_void_p, ctypes.c_double, _P, ctypes.c_uint32, _P, _P]
        lib.dw_host_sil_open.argtypes = [
            ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_double,
        ]  # fmt: skip
        lib.dw_host_sil_close.argtypes = [ctypes.c_void_p]
        lib.dw_host_stats.argtypes = [ctypes.c_void_p, _P]
        lib.dw_host_bench_law.argtypes = [ctypes.c_int, _P, _P, ctypes.c_int]
        lib.dw_host_bench_law.restype = ctypes.c_double
        info = self.exported.info
        self.n = info["n"]
        self.nu = self.n - 1
        self.ny = 2 * info["n_shape"] + 2
        expect = 8 if self.precision == "double" else 4
        if lib.dw_host_real_bytes() != expect:
            raise AssertionError(f"{self.path}: dw_real is not {self.precision}")

    def law(self, q, dq, t=None, t_start: float = 0.0, sigma_offset: float = 0.0):
        """``dw_law`` on each row of ``q``, ``dq`` (``(N, n)``, current labels)
        at times ``t`` (default 0): returns ``(codes, u (N, n-1), y (N, n_y))``."""
        q = np.ascontiguousarray(q, dtype=float)
        dq = np.ascontiguousarray(dq, dtype=float)
        N = q.shape[0]
        t = np.zeros(N) if t is None else np.ascontiguousarray(np.broadcast_to(t, (N,)), float)
        codes = np.zeros(N, dtype=np.intc)
        u = np.zeros((N, self.nu))
        y = np.zeros((N, self.ny))
        self.lib.dw_host_law_many(
            N, _ptr(t), t_start, sigma_offset, _ptr(q), _ptr(dq),
            codes.ctypes.data_as(ctypes.POINTER(ctypes.c_int)), _ptr(u), _ptr(y),
        )  # fmt: skip
        return codes, u, y

    def envelope(self, q, dq, D, dh, ddq, u):
        """``dw_envelope_apply`` (the constrained law's stage alone, step
        count 0) on each row: ``q``, ``dq``, ``ddq`` ``(N, n)``, ``D``
        ``(N, n, n)``, ``dh`` ``(N, n_shape + 1)``, ``u`` ``(N, n-1)``;
        returns ``(bits, ddq, u)`` (bits -1: a plain export)."""
        q, dq, D, dh = (np.ascontiguousarray(a, dtype=float) for a in (q, dq, D, dh))
        ddq = np.array(ddq, dtype=float, order="C")
        u = np.array(u, dtype=float, order="C")
        bits = np.zeros(len(q), dtype=np.intc)
        self.lib.dw_host_envelope_many(
            len(q), _ptr(q), _ptr(dq), _ptr(D), _ptr(dh), _ptr(ddq), _ptr(u),
            bits.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
        )  # fmt: skip
        return bits, ddq, u

    def new_host(self, mode: str = "angles", latency: int = 0, dq0=None, q0=None) -> np.ndarray:
        """A fresh harness state (a byte buffer the caller keeps alive):
        ``mode`` ``'angles'`` (``dw_step_angles``, or with the EKF
        ``dw_step_readings``) or ``'counts'`` (``dw_step`` on the encoders'
        nearest counts), ``latency`` samples, start rates ``dq0`` (joint
        order; ``None``: at rest); with the EKF ``q0`` the known start
        configuration it starts on (``dw_start_state``; ``None``: the first
        readings)."""
        if mode not in ("angles", "counts"):
            raise InputError(f"mode = {mode!r}: 'angles' or 'counts'")
        buf = np.zeros(self.lib.dw_host_size(), dtype=np.uint8)
        d = None if dq0 is None else np.ascontiguousarray(dq0, dtype=float)
        self.lib.dw_host_init(
            buf.ctypes.data, int(mode == "counts"), int(latency), None if d is None else _ptr(d)
        )
        if q0 is not None:
            self.lib.dw_host_start_state(buf.ctypes.data, _ptr(np.ascontiguousarray(q0, float)))
        return buf

    def stats(self, host: np.ndarray) -> dict:
        """The UDP link's counts of a harness state: packets ``sent``,
        ``answered``, answers ``lost`` (none within the timeout: torques
        held), ``late`` (an earlier sample's, dropped), ``bad`` (not a torque
        packet), sensor packets ``dropped`` by the test's injection; the round
        trip's mean and largest [s] and the answers by round trip
        (``rtt_counts``: under 50, 100, 200, 500, 1000 us and longer)."""
        out = np.zeros(14)
        self.lib.dw_host_stats(host.ctypes.data, _ptr(out))
        keys = ("sent", "answered", "lost", "late", "bad", "dropped")
        d = {k: int(v) for k, v in zip(keys, out[:6], strict=True)}
        d["rtt_mean_s"] = float(out[6] / out[1]) if out[1] else float("nan")
        d["rtt_max_s"] = float(out[7])
        d["rtt_counts"] = [int(v) for v in out[8:14]]
        return d

    def sil_open(
        self, host: np.ndarray, port: int, timeout: float, drop_every: int = 0, pace: float = 0.0
    ) -> None:
        """Open the robot end of the UDP link of ``host`` to the controller on
        ``port`` of the loopback: an answer is awaited ``timeout`` [s];
        ``drop_every``: the test's lost sensor packets; ``pace`` [s]: one
        packet per ``pace`` of wall time (0: as fast as the answers come)."""
        if (
            self.lib.dw_host_sil_open(
                host.ctypes.data, int(port), int(timeout * 1e6), int(drop_every), float(pace)
            )
            != 0
        ):
            raise OSError("cannot open a UDP socket")

    def sil_close(self, host: np.ndarray) -> None:
        """Send the stop packet and close the link."""
        self.lib.dw_host_sil_close(host.ctypes.data)

    def address(self, function: str) -> int:
        """The address of the harness's per-sample ``function``
        (``dw_host_step``, ``dw_host_sil_step``)."""
        return ctypes.cast(getattr(self.lib, function), ctypes.c_void_p).value

    def bench_law(self, q, dq, reps: int) -> float:
        """[ns] per ``dw_law`` call, timed in C over ``reps`` passes of the
        states (at most 64)."""
        q = np.ascontiguousarray(q, dtype=float)
        dq = np.ascontiguousarray(dq, dtype=float)
        return float(self.lib.dw_host_bench_law(min(len(q), 64), _ptr(q), _ptr(dq), int(reps)))
