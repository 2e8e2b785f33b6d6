"""Placeholder kernels (see control/kinds.py); replaced by the controller issue."""

from __future__ import annotations

from .._jit import jit
from .base import FloatArray


@jit
def _zero(out: FloatArray) -> None:
    out[0] = 0.0
    out[1] = 0.0


@jit
def paper_bsc_step(
    p: FloatArray, s: FloatArray, t: float, meas: FloatArray, ref: FloatArray, out: FloatArray
) -> None:
    _zero(out)


@jit
def paper_adaptive_step(
    p: FloatArray, s: FloatArray, t: float, meas: FloatArray, ref: FloatArray, out: FloatArray
) -> None:
    _zero(out)
