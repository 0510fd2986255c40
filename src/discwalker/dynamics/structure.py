"""Structure of a walker (which bodies it has) and the names of its points.

Kept free of sympy so that loading a cached robot never imports it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..description.params import coordinates_for

#: Named points, in the order of the compiled ``points`` kernel.
POINT_NAMES: tuple[str, ...] = (
    "stance_foot",
    "swing_foot",
    "hip",
    "stance_leg_com",
    "swing_leg_com",
    "torso_com",
    "disc",
    "com",
    "stance_knee",
    "swing_knee",
)

#: Bodies, in the order of the absolute-angle map rows.
BODY_NAMES: tuple[str, ...] = ("disc", "swing_leg", "torso", "stance_leg")
#: Bodies of a kneed walker (legs split into thighs and shanks), same role.
KNEED_BODY_NAMES: tuple[str, ...] = (
    "disc",
    "swing_shank",
    "swing_thigh",
    "torso",
    "stance_thigh",
    "stance_shank",
)
#: Bodies that swap at impact (stance <-> swing), whichever exist.
SWAPPED_BODIES: tuple[tuple[str, str], ...] = (
    ("stance_leg", "swing_leg"),
    ("stance_thigh", "swing_thigh"),
    ("stance_shank", "swing_shank"),
)


@dataclass(frozen=True)
class Structure:
    """The structural key of a walker: which bodies it has."""

    torso: bool
    disc: str | None  # None, "hip" or "torso"
    knees: bool = False

    @property
    def key(self) -> str:
        k = "legs"
        if self.knees:
            k += "_knees"
        if self.torso:
            k += "_torso"
        if self.disc:
            k += f"_disc_{self.disc}"
        return k

    @property
    def coordinates(self) -> tuple[str, ...]:
        return coordinates_for(self.torso, self.disc is not None, self.knees)

    @property
    def bodies(self) -> tuple[str, ...]:
        return tuple(
            b
            for b in (KNEED_BODY_NAMES if self.knees else BODY_NAMES)
            if not ((b == "disc" and not self.disc) or (b == "torso" and not self.torso))
        )

    @classmethod
    def of(cls, params) -> Structure:
        return cls(
            params.torso is not None,
            params.disc.mount if params.disc else None,
            getattr(params, "knees", None) is not None,
        )
