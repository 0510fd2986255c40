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
)

#: Bodies, in the order of the absolute-angle map rows.
BODY_NAMES: tuple[str, ...] = ("disc", "swing_leg", "torso", "stance_leg")


@dataclass(frozen=True)
class Structure:
    """The structural key of a walker: which bodies it has."""

    torso: bool
    disc: str | None  # None, "hip" or "torso"

    @property
    def key(self) -> str:
        k = "legs"
        if self.torso:
            k += "_torso"
        if self.disc:
            k += f"_disc_{self.disc}"
        return k

    @property
    def coordinates(self) -> tuple[str, ...]:
        return coordinates_for(self.torso, self.disc is not None)

    @property
    def bodies(self) -> tuple[str, ...]:
        return tuple(
            b
            for b in BODY_NAMES
            if not ((b == "disc" and not self.disc) or (b == "torso" and not self.torso))
        )

    @classmethod
    def of(cls, params) -> Structure:
        return cls(params.torso is not None, params.disc.mount if params.disc else None)
