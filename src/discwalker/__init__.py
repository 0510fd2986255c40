"""discwalker: planar bipeds with an inertial disc.

Describe a robot, design a periodic gait, control it with the two-level
trajectory controller of Novaes, Pereira da Silva and Rouchon, simulate it as
a hybrid system and measure the stability of the result.

Data flows one way: description -> dynamics -> gait -> control -> sim ->
analysis -> viz/CLI.
"""

from .description import RobotParams, load_params, preset_names
from .dynamics import Robot, load_robot
from .errors import DesignError, DiscwalkerError, InputError, RobotFailure

__version__ = "0.1.0"

__all__ = [
    "DesignError",
    "DiscwalkerError",
    "InputError",
    "Robot",
    "RobotFailure",
    "RobotParams",
    "__version__",
    "load_params",
    "load_robot",
    "preset_names",
]
