"""The impact layer: guard geometry, the plastic impact, relabeling,
``Delta_omega`` (and its derivative) and the charts of the impact surface.

Above :mod:`discwalker.dynamics` (it uses a :class:`~discwalker.dynamics.Robot`'s
kernels), below the gait, the controllers and the closed loop, which all
read the impact from here.
"""

from .guard import landing_angle, leg_index, q_leg_on_guard, q_N_on_guard
from .plastic import Impact, delta_omega, delta_omega_derivative, impact_map, relabel_matrix
from .sections import PassiveSection, PreImpactSection

__all__ = [
    "Impact",
    "PassiveSection",
    "PreImpactSection",
    "delta_omega",
    "delta_omega_derivative",
    "impact_map",
    "landing_angle",
    "leg_index",
    "q_N_on_guard",
    "q_leg_on_guard",
    "relabel_matrix",
]
