"""Integer identifiers of the controller kernels, as dispatched by the compiled loop."""

from __future__ import annotations

from enum import IntEnum


class ControllerKind(IntEnum):
    OPEN_LOOP = 0
    BSC_PAPER = 1
    ADAPTIVE_BSC_PAPER = 2
    BSC_PRACTICAL = 3
    ADAPTIVE_BSC_PRACTICAL = 4
    LOAD_IDENTIFYING_BSC = 5
