"""Dispatch from :class:`~pwmrect.control.kinds.ControllerKind` to the controller kernels.

This is the only place the compiled loop learns about controllers: adding a controller means
writing its kernel (signature in :mod:`pwmrect.control.layout`) and one branch here.
"""

from __future__ import annotations

from .._jit import jit
from . import open_loop, paper, practical
from .base import FloatArray


@jit(nrt=False)  # called once per sample with five arrays: no refcounting (see _jit.jit)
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
    elif kind == 1:
        paper.paper_bsc_step(p, s, t, meas, ref, out)
    elif kind == 2:
        paper.paper_adaptive_step(p, s, t, meas, ref, out)
    elif kind == 3:
        practical.practical_bsc_step(p, s, t, meas, ref, out)
    elif kind == 4:
        practical.practical_adaptive_step(p, s, t, meas, ref, out)
    elif kind == 5:
        practical.load_identifying_step(p, s, t, meas, ref, out)
    else:
        out[0] = 0.0
        out[1] = 0.0
