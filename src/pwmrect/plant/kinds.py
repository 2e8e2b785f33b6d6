"""Integer identifiers of the plant models, as dispatched by the compiled loop."""

from __future__ import annotations

from enum import IntEnum


class PlantKind(IntEnum):
    """Which vector field the simulation loop integrates."""

    AVERAGED = 0
    PAPER = 1
    SWITCHING = 2

    @classmethod
    def from_name(cls, name: str) -> PlantKind:
        return cls[name.upper()]
