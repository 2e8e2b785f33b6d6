"""Dispatch from :class:`~pwmrect.control.kinds.ControllerKind` to the controller kernels.

This is the only place the compiled loop learns about controllers: adding a controller means
writing its kernel (signature in :mod:`pwmrect.control.layout`) and one branch here.
"""

from __future__ import annotations

from .._jit import jit
from . import open_loop
from .base import FloatArray


@jit
def controller_step(
    kind: int,
    p: FloatArray,
    s: FloatArray,
    t: float,
    meas: FloatArray,
    ref: FloatArray,
    out: FloatArray,
) -> None:
    """Run the kernel of controller ``kind`` (see :class:`ControllerKind`)."""
    if kind == 0:
        open_loop.step(p, s, t, meas, ref, out)
    else:
        out[0] = 0.0
        out[1] = 0.0
