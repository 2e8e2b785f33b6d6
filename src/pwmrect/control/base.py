"""The controller protocol: a discrete-time object called at its sampling instants.

Each controller is a thin Python object around ONE compiled kernel (see
:mod:`pwmrect.control.layout` for the array layouts). The simulation loop calls the kernel
directly; :meth:`Controller.step` calls the very same kernel from Python, so a controller used
by hand and inside the compiled loop behave identically.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from .kinds import ControllerKind
from .layout import N_INTERNAL, N_MEAS, N_OUT, N_REF

FloatArray = NDArray[np.float64]


class Controller(ABC):
    """Discrete-time controller: explicit state, :meth:`reset`, :meth:`step`.

    Subclasses define :attr:`kind` (the kernel dispatched by the loop), :attr:`name`,
    :attr:`internal_names` (what the internal outputs mean), :meth:`parameter_vector` and
    :meth:`initial_state`.
    """

    kind: ClassVar[ControllerKind]
    name: ClassVar[str]
    internal_names: ClassVar[tuple[str, ...]] = ()
    #: modulator stage the controller is designed for ("none" in paper mode).
    default_modulation: ClassVar[str] = "svpwm"

    def __init__(self) -> None:
        if len(self.internal_names) > N_INTERNAL:
            raise ValueError("too many internal signals")
        self.state: FloatArray = self.initial_state()

    @abstractmethod
    def parameter_vector(self) -> FloatArray:
        """Kernel parameters ``p`` (float64)."""

    @abstractmethod
    def initial_state(self) -> FloatArray:
        """Kernel state ``s`` at reset (float64, may be empty but must be 1-D)."""

    def reset(self) -> None:
        """Return the controller to its initial state."""
        self.state = self.initial_state()

    def step(
        self, t: float, measurement: FloatArray, reference: FloatArray
    ) -> tuple[float, float, FloatArray]:
        """Run one sampling instant.

        Parameters
        ----------
        t : float
            Sampling instant [s].
        measurement : ndarray, shape (7,)
            See :mod:`pwmrect.control.layout` (``M_*``).
        reference : ndarray, shape (2,)
            ``(v_dc* [V], Q* [var])``.

        Returns
        -------
        d_d, d_q : float
            dq duty ratios (``v_dq = d_dq v_dc``, amplitude-invariant frame).
        internals : ndarray, shape (N_INTERNAL,)
        """
        from .kernel import controller_step

        meas = np.ascontiguousarray(measurement, dtype=np.float64)
        ref = np.ascontiguousarray(reference, dtype=np.float64)
        if meas.shape != (N_MEAS,) or ref.shape != (N_REF,):
            raise ValueError(f"measurement must have shape ({N_MEAS},), reference ({N_REF},)")
        out = np.full(N_OUT, np.nan)
        controller_step(int(self.kind), self.parameter_vector(), self.state, t, meas, ref, out)
        return float(out[0]), float(out[1]), out[2:].copy()

    def describe(self) -> dict[str, object]:
        """Metadata kept with a result."""
        return {"controller": self.name}
