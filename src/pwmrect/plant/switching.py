"""Switching-level model of the bridge (abc frame). Placeholder until issue 4 lands.

The compiled loop calls :func:`advance` to move the switched circuit over one controller
sample. State ``x = (i_a, i_b, i_c, v_dc)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._jit import jit

STATE_NAMES = ("i_a", "i_b", "i_c", "v_dc")


@jit
def advance(
    x: NDArray[np.float64],
    d_d: float,
    d_q: float,
    t0: float,
    theta0: float,
    ts: float,
    e_amp: float,
    omega: float,
    g_load: float,
    p: NDArray[np.float64],
    fine: NDArray[np.float64],
    fine_count: NDArray[np.int64],
) -> None:
    """Advance the switched circuit over ``[t0, t0 + ts]`` (not implemented yet: NaN state)."""
    for i in range(x.shape[0]):
        x[i] = np.nan
