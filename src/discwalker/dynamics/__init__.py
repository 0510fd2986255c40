"""Swing-phase dynamics derived from a description: sympy -> numba kernels.

:class:`~discwalker.dynamics.robot.Robot` is the entry point;
:mod:`.symbolic` derives, :mod:`.codegen` generates and caches,
the impact lives one layer up, in :mod:`discwalker.impact`.
"""
