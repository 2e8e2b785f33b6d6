"""Physically correct averaged model of the three-phase boost rectifier, synchronous frame.

Grid-voltage oriented frame, amplitude-invariant Park transform (:mod:`pwmrect.frames`), q axis
leading. States ``x = (i_d [A], i_q [A], v_dc [V])``; inputs ``u = (d_d, d_q, e_d [V], e_q [V],
omega [rad/s], g_load [S])`` where ``d_dq`` are the dq duty ratios (converter pole voltage
``v_dq = d_dq v_dc`` measured from the grid neutral) and ``g_load = 1/R`` the load conductance.
Parameters ``p = (L [H], r [ohm], C [F])``.

    L di_d/dt  = e_d - r i_d + omega L i_q - v_d
    L di_q/dt  = e_q - r i_q - omega L i_d - v_q
    C dv_dc/dt = 1.5 (v_d i_d + v_q i_q) / v_dc - g_load v_dc

The DC equation is the exact power balance of the lossless bridge: the converter's AC power
``1.5 (v_d i_d + v_q i_q)`` equals its DC current times ``v_dc``. Compare the paper's model
(eq:matrixMain), which replaces the converter power by the grid power and has +r/L in its Q row
(see :mod:`pwmrect.plant.paper` and docs/paper-notes.md).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..params import PlantParams

STATE_NAMES = ("i_d", "i_q", "v_dc")


@jit
def vector_field(
    t: float, x: tuple[float, float, float], u: tuple[float, ...], p: NDArray[np.float64]
) -> tuple[float, float, float]:
    """Right-hand side ``dx/dt = f(t, x, u, p)`` of the averaged model (see module docstring).

    Parameters
    ----------
    t : float
        Time [s] (the model is time invariant; kept for the common signature).
    x : tuple of 3 float
        ``(i_d [A], i_q [A], v_dc [V])``.
    u : tuple of 6 float
        ``(d_d [-], d_q [-], e_d [V], e_q [V], omega [rad/s], g_load [S])``.
    p : ndarray of 3 float
        ``(L [H], r [ohm], C [F])``.

    Returns
    -------
    tuple of 3 float
        ``(di_d/dt [A/s], di_q/dt [A/s], dv_dc/dt [V/s])``.
    """
    i_d, i_q, v_dc = x
    d_d, d_q, e_d, e_q, omega, g_load = u[0], u[1], u[2], u[3], u[4], u[5]
    L, r, C = p[0], p[1], p[2]
    v_d = d_d * v_dc
    v_q = d_q * v_dc
    di_d = (e_d - r * i_d + omega * L * i_q - v_d) / L
    di_q = (e_q - r * i_q - omega * L * i_d - v_q) / L
    dv_dc = (1.5 * (d_d * i_d + d_q * i_q) - g_load * v_dc) / C
    return di_d, di_q, dv_dc


def parameter_vector(params: PlantParams) -> NDArray[np.float64]:
    """``p = (L, r, C)`` for :func:`vector_field`."""
    return np.array(
        [params.filter.inductance, params.filter.resistance, params.dc_link.capacitance]
    )


def open_loop_steady_state(
    params: PlantParams, modulation_index: float, angle_deg: float, resistance: float | None = None
) -> tuple[float, float, float]:
    """Closed-form steady state of the averaged model under open-loop modulation.

    The pole-voltage fundamental is ``m v_dc / 2 sin(w t + delta - k 120 deg)``, i.e.
    ``v_d = a v_dc``, ``v_q = b v_dc`` with ``a = (m/2) cos(delta)``, ``b = (m/2) sin(delta)``
    (q axis leading). Setting the derivatives of :func:`vector_field` to zero gives

        v_dc = 1.5 E (a r - b w L) / ((r^2 + w^2 L^2)/R + 1.5 r (a^2 + b^2))
        i_d  = (r E - v_dc (a r + b w L)) / (r^2 + w^2 L^2)
        i_q  = (-w L E + v_dc (a w L - b r)) / (r^2 + w^2 L^2)

    Parameters
    ----------
    params : PlantParams
    modulation_index : float
        m [-] (peak pole-voltage fundamental over v_dc/2).
    angle_deg : float
        delta [deg]; delta < 0 rectifies.
    resistance : float, optional
        Load R [ohm]; defaults to ``params.load.resistance``.

    Returns
    -------
    (i_d [A], i_q [A], v_dc [V])
    """
    E = params.grid.voltage_peak
    w = params.grid.omega
    L = params.filter.inductance
    r = params.filter.resistance
    R = params.load.resistance if resistance is None else resistance
    delta = math.radians(angle_deg)
    a = 0.5 * modulation_index * math.cos(delta)
    b = 0.5 * modulation_index * math.sin(delta)
    det = r * r + w * w * L * L
    v_dc = 1.5 * E * (a * r - b * w * L) / (det / R + 1.5 * r * (a * a + b * b))
    i_d = (r * E - v_dc * (a * r + b * w * L)) / det
    i_q = (-w * L * E + v_dc * (a * w * L - b * r)) / det
    return i_d, i_q, v_dc
