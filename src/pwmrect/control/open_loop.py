"""Open-loop modulation: fixed modulation index and angle (for comparison with circuit simulators).

The rectifier pole-voltage fundamental of phase k = 0, 1, 2 is
``m v_dc / 2 sin(w t + delta - k 120 deg)`` against grid phase voltages ``E sin(w t - k 120 deg)``,
so ``delta < 0`` makes the converter voltage lag the grid and the bridge rectifies. In the
grid-oriented frame (amplitude-invariant, q axis leading, :mod:`pwmrect.frames`):
``v_d = m v_dc/2 cos(delta)``, ``v_q = m v_dc/2 sin(delta)``, i.e. the dq duty ratios are
``d_d = (m/2) cos(delta)``, ``d_q = (m/2) sin(delta)``.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from .._jit import jit
from ..params import check_positive, check_range
from .base import Controller, FloatArray
from .kinds import ControllerKind


def open_loop_duty(modulation_index: float, angle_deg: float) -> tuple[float, float]:
    """dq duty ratios ``(d_d, d_q) = (m/2)(cos delta, sin delta)`` of open-loop modulation.

    Parameters
    ----------
    modulation_index : float
        m [-].
    angle_deg : float
        delta [deg].
    """
    delta = math.radians(angle_deg)
    return 0.5 * modulation_index * math.cos(delta), 0.5 * modulation_index * math.sin(delta)


@jit
def step(
    p: FloatArray, s: FloatArray, t: float, meas: FloatArray, ref: FloatArray, out: FloatArray
) -> None:
    """Kernel: constant duty ``(p[0], p[1])``."""
    out[0] = p[0]
    out[1] = p[1]


class OpenLoop(Controller):
    """Fixed modulation index ``m`` [-] and angle ``delta`` [deg] (see module docstring).

    Parameters
    ----------
    modulation_index : float
        m in (0, 2/sqrt(3)]: beyond 1 only SVPWM stays linear.
    angle_deg : float
        delta [deg] in [-90, 90]; negative rectifies.
    """

    kind: ClassVar[ControllerKind] = ControllerKind.OPEN_LOOP
    name: ClassVar[str] = "open-loop"

    def __init__(self, modulation_index: float, angle_deg: float) -> None:
        check_positive("controller.modulation_index", modulation_index, "-")
        check_range("controller.modulation_index", modulation_index, 0.0, 2.0 / math.sqrt(3.0), "-")
        check_range("controller.angle_deg", angle_deg, -90.0, 90.0, "deg")
        self.modulation_index = float(modulation_index)
        self.angle_deg = float(angle_deg)
        super().__init__()

    @property
    def duty(self) -> tuple[float, float]:
        """``(d_d, d_q) = (m/2)(cos delta, sin delta)``."""
        return open_loop_duty(self.modulation_index, self.angle_deg)

    def parameter_vector(self) -> FloatArray:
        return np.array(self.duty)

    def initial_state(self) -> FloatArray:
        return np.zeros(0)

    def describe(self) -> dict[str, object]:
        return {
            "controller": self.name,
            "modulation_index": self.modulation_index,
            "angle_deg": self.angle_deg,
        }
