"""Swing-phase dynamics derived from a description: sympy -> numba kernels.

:class:`Robot` is the entry point; :mod:`.symbolic` derives, :mod:`.codegen`
generates and caches, :mod:`._impact` holds the plastic impact.
"""

from .robot import Impact, Robot, load_robot
from .structure import POINT_NAMES, Structure

__all__ = ["Impact", "POINT_NAMES", "Robot", "Structure", "load_robot"]
