"""Robot descriptions: TOML format, validation, presets, URDF and MJCF export.

This layer knows nothing of sympy or numba.
"""

from .loader import load_params, parse_params, preset_names, resolve, to_toml
from .mjcf import MujocoSettings, to_mjcf
from .params import (
    PARAM_INFO,
    PARAM_NAMES,
    Disc,
    Environment,
    Leg,
    Limits,
    RobotParams,
    Torso,
)
from .urdf import to_urdf

__all__ = [
    "PARAM_INFO",
    "PARAM_NAMES",
    "Disc",
    "Environment",
    "Leg",
    "Limits",
    "MujocoSettings",
    "RobotParams",
    "Torso",
    "load_params",
    "parse_params",
    "preset_names",
    "resolve",
    "to_mjcf",
    "to_toml",
    "to_urdf",
]
