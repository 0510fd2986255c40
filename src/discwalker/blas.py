"""OpenBLAS's idle threads: sleep at once instead of spinning.

After each multi-threaded call, OpenBLAS (numpy's and scipy's, from their
wheels) keeps its helper threads spinning for ``2**28`` cycles (about 0.1 s)
before they sleep.  A gait design (SLSQP) makes thousands of small BLAS calls,
so a helper thread spins on a second core almost the whole time: it doubles a
design's CPU, and where two processes share the cores (two test workers, two
Dask workers, a design beside a sweep) it takes the core the other one
needs.  ``OPENBLAS_THREAD_TIMEOUT=4`` (its smallest value, ``2**4`` cycles)
lets them sleep at once.  It changes when an idle thread sleeps, not how a
call's work is split among the threads, so every result is the same to the
last bit (``benchmarks/bench_blas_threads.py`` measures both and compares a
design's result bit for bit; the suite's golden reproduction and reference
gaits, recorded with OpenBLAS's default, pass with it).

OpenBLAS reads the variable once, when numpy loads it, so
:func:`quiet_idle_threads` (called by ``import discwalker``, like the numba
cache's place) sets it for the processes started afterwards (the Dask
workers, the CLI's figure workers) and for this one if numpy is not loaded
yet, as when the ``discwalker`` command starts.  A value set already is left
as it is.  In a script that imports numpy before discwalker, set
``OPENBLAS_THREAD_TIMEOUT=4`` in the shell to get it in that process too.
"""

from __future__ import annotations

import os

#: OpenBLAS's smallest thread timeout (2**4 cycles before an idle thread sleeps)
THREAD_TIMEOUT = "4"


def quiet_idle_threads() -> None:
    """Set ``OPENBLAS_THREAD_TIMEOUT`` (see the module docstring) unless set."""
    os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", THREAD_TIMEOUT)
