"""discwalker: planar bipeds with an inertial disc.

Describe a robot, design a periodic gait, control it with the two-level
trajectory controller of Novaes, Pereira da Silva and Rouchon, simulate it as
a hybrid system and measure the stability of the result.

Data flows one way: description -> dynamics -> impact -> gait -> control ->
sim -> closedloop -> analysis -> viz -> app -> cli (``docs/architecture.md``).
The names below are imported lazily, so that ``import discwalker`` (and the
CLI's start) stays light.
"""

from __future__ import annotations

from .blas import quiet_idle_threads
from .cachedir import configure_numba_cache
from .errors import DesignError, DiscwalkerError, InputError

__version__ = "0.1.0"

# sets NUMBA_CACHE_DIR for this process and its children unless it is set
# already (numba fixes a function's cache place at import): see discwalker.cachedir
configure_numba_cache()
# sets OPENBLAS_THREAD_TIMEOUT unless set: idle BLAS threads sleep instead of
# spinning on a second core (the same results, half a design's CPU): discwalker.blas
quiet_idle_threads()

_LAZY = {
    "Robot": ("dynamics.robot", "Robot"),
    "load_robot": ("dynamics.robot", "load_robot"),
    "RobotParams": ("description.params", "RobotParams"),
    "load_params": ("description.loader", "load_params"),
    "preset_names": ("description.loader", "preset_names"),
    "design_gait": ("app.gait_cache", "design_gait"),  # cached like the CLI's designs
    "Gait": ("gait.gait", "Gait"),
    "PaperController": ("control.controllers", "PaperController"),
    "HZDController": ("control.controllers", "HZDController"),
    "TimeController": ("control.controllers", "TimeController"),
    "ClosedLoop": ("closedloop.loop", "ClosedLoop"),
    "Checks": ("closedloop.loop", "Checks"),
    "Trajectory": ("closedloop.trajectory", "Trajectory"),
    "DesignSettings": ("gait.design", "DesignSettings"),
    "nominal_velocity": ("gait.design", "nominal_velocity"),
    "impact_map": ("impact.plastic", "impact_map"),
    "apply_plant_error": ("control.plant_errors", "apply_plant_error"),
    "find_passive_cycle": ("analysis.passive", "find_passive_cycle"),
    "controlled_cycle": ("analysis.poincare", "controlled_cycle"),
    "poincare_report": ("analysis.poincare", "poincare_report"),
    "closed_form_jacobian": ("analysis.closed_form", "closed_form_jacobian"),
    "walk_metrics": ("analysis.metrics", "walk_metrics"),
}

__all__ = ["DesignError", "DiscwalkerError", "InputError", "__version__", *_LAZY]


def __dir__():
    return sorted((set(globals()) - {"annotations"}) | set(_LAZY))


def __getattr__(name):
    if name in _LAZY:
        import importlib

        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(f".{mod}", __name__), attr)
    raise AttributeError(f"module 'discwalker' has no attribute {name!r}")
