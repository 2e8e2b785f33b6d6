"""The paper's state-space model, exactly as printed (eq:matrixMain in [1]); paper mode only.

States ``x = (x_p = V_o^2 [V^2], P [W], Q [var])`` where P and Q are the paper's powers
eq:Power_active and eq:Power_reactive, ``P = e_d i_d + e_q i_q``, ``Q = e_q i_d - e_d i_q``:
WITHOUT the factor 1.5 of the amplitude-invariant frame, so the physical three-phase powers are
``1.5 P`` and ``1.5 Q``. Inputs are the same tuple as the averaged model,
``u = (D_d, D_q, e_d, e_q, omega, g_load)``; parameters ``p = (L_s, r_s, C)`` with, as printed,
``L_s = L / (sqrt(3) E)`` and ``r_s = r_L / (sqrt(3) E)``.

    dx_p/dt = -2/(R C) x_p + (3/C) P
    dP/dt   = -(r_s/L_s) P - omega Q + e_d / L_s - D_d V_o / L_s
    dQ/dt   =  omega P + (r_s/L_s) Q + D_q V_o / L_s          (+r_s/L_s: sic)

Known defects, kept on purpose so that paper mode reproduces the paper (docs/paper-notes.md):

* the Q row has ``+r_s/L_s``; physics gives ``-r/L`` (differentiate ``Q = -e_d i_q``);
* ``L_s = L/(sqrt(3) E)`` with E = 311 V gives ``e_d/L_s = sqrt(3) E e_d / L``; the physical
  value is ``e_d^2 / L``, i.e. L_s must equal ``L/e_d`` in whatever Park scaling is used
  (``L/E_peak`` amplitude-invariant, ``L/(sqrt(3) E_rms)`` power-invariant);
* the DC row uses the grid power ``P`` in place of the converter power: resistive losses and
  the inductor energy (the boost right-half-plane zero) are absent.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..params import PlantParams

STATE_NAMES = ("x_p", "p_paper", "q_paper")


@jit
def vector_field(
    t: float, x: tuple[float, float, float], u: tuple[float, ...], p: NDArray[np.float64]
) -> tuple[float, float, float]:
    """Right-hand side of eq:matrixMain as printed.

    Parameters
    ----------
    t : float
        Time [s] (unused: time invariant).
    x : tuple of 3 float
        ``(x_p = V_o^2 [V^2], P [W], Q [var])``, paper powers without the factor 1.5.
    u : tuple of 6 float
        ``(D_d, D_q, e_d [V], e_q [V], omega [rad/s], g_load = 1/R_l [S])``; e_q is unused (the
        printed input matrix has no e_q column).
    p : ndarray of 3 float
        ``(L_s [H/V], r_s [ohm/V], C [F])``.

    Returns
    -------
    tuple of 3 float
        ``(dx_p/dt, dP/dt, dQ/dt)``.
    """
    x_p, P, Q = x
    d_d, d_q, e_d, omega, g_load = u[0], u[1], u[2], u[4], u[5]
    L_s, r_s, C = p[0], p[1], p[2]
    v_o = math.sqrt(x_p) if x_p >= 0.0 else math.nan
    dx_p = -2.0 * g_load / C * x_p + 3.0 / C * P
    dP = -(r_s / L_s) * P - omega * Q + e_d / L_s - d_d * v_o / L_s
    dQ = omega * P + (r_s / L_s) * Q + d_q * v_o / L_s
    return dx_p, dP, dQ


def scaled_inductance(params: PlantParams) -> tuple[float, float]:
    """``(L_s, r_s) = (L, r_L) / (sqrt(3) E)`` as printed below eq:matrixMain, E = 311 V."""
    k = math.sqrt(3.0) * params.grid.voltage_peak
    return params.filter.inductance / k, params.filter.resistance / k


def parameter_vector(params: PlantParams) -> NDArray[np.float64]:
    """``p = (L_s, r_s, C)`` for :func:`vector_field`."""
    L_s, r_s = scaled_inductance(params)
    return np.array([L_s, r_s, params.dc_link.capacitance])


def state_from_physical(
    i_d: float, i_q: float, v_dc: float, e_d: float, e_q: float = 0.0
) -> tuple[float, float, float]:
    """Paper state ``(V_o^2, P, Q)`` from currents and voltage (paper powers, no 1.5)."""
    return v_dc * v_dc, e_d * i_d + e_q * i_q, e_q * i_d - e_d * i_q
