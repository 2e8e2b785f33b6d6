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


#: Layout of the exogenous-input part of ``u`` shared by every averaged vector field.
#: ``u = (d_d, d_q, e_d, e_q, omega, g_load)``.
U_D_D, U_D_Q, U_E_D, U_E_Q, U_OMEGA, U_G_LOAD = range(6)
