"""Clarke and Park transforms with ONE scaling: amplitude-invariant.

Conventions (used everywhere in pwmrect):

* phase k = 0, 1, 2 (a, b, c) lags phase a by k * 120 deg;
* the grid phase voltages are ``e_k = E sin(w t - k 120 deg)``;
* the synchronous frame angle is ``theta = w t - pi/2`` so that the d axis is aligned with the
  grid-voltage vector (``e_d = E``, ``e_q = 0``);
* the q axis LEADS the d axis by 90 deg: ``x_k = x_d cos(theta - k 120) - x_q sin(theta - k 120)``;
* amplitude-invariant: a balanced set of peak X has ``|x_dq| = X``; physical three-phase power is
  ``P = 1.5 (e_d i_d + e_q i_q)``, ``Q = 1.5 (e_q i_d - e_d i_q)`` (Q > 0: the current lags the
  voltage, the rectifier absorbs reactive power like an inductor).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI_3 = 2.0 * math.pi / 3.0
#: Angle of the synchronous frame at t = 0 for grid-voltage orientation with e_a = E sin(w t).
THETA0 = -0.5 * math.pi

FloatArray = NDArray[np.float64]


def clarke(x_abc: ArrayLike) -> FloatArray:
    """Amplitude-invariant Clarke transform abc -> (alpha, beta, zero).

    Parameters
    ----------
    x_abc : array_like, shape (..., 3)
        Phase quantities [any unit].

    Returns
    -------
    ndarray, shape (..., 3)
        ``alpha = (2/3)(a - b/2 - c/2)``, ``beta = (b - c)/sqrt(3)``, ``zero = (a + b + c)/3``.
    """
    x = np.asarray(x_abc, dtype=float)
    a, b, c = x[..., 0], x[..., 1], x[..., 2]
    alpha = (2.0 * a - b - c) / 3.0
    beta = (b - c) / math.sqrt(3.0)
    zero = (a + b + c) / 3.0
    return np.stack([alpha, beta, zero], axis=-1)


def inverse_clarke(x_ab0: ArrayLike) -> FloatArray:
    """Inverse of :func:`clarke`: (alpha, beta, zero) -> abc."""
    x = np.asarray(x_ab0, dtype=float)
    alpha, beta, zero = x[..., 0], x[..., 1], x[..., 2]
    a = alpha + zero
    b = -0.5 * alpha + 0.5 * math.sqrt(3.0) * beta + zero
    c = -0.5 * alpha - 0.5 * math.sqrt(3.0) * beta + zero
    return np.stack([a, b, c], axis=-1)


def park(x_abc: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Amplitude-invariant Park transform abc -> (d, q, zero) at frame angle ``theta`` [rad].

    ``x_d = (2/3) sum_k x_k cos(theta - k 120)``, ``x_q = -(2/3) sum_k x_k sin(theta - k 120)``.
    """
    x = np.asarray(x_abc, dtype=float)
    th = np.asarray(theta, dtype=float)
    ab0 = clarke(x)
    c, s = np.cos(th), np.sin(th)
    d = c * ab0[..., 0] + s * ab0[..., 1]
    q = -s * ab0[..., 0] + c * ab0[..., 1]
    return np.stack([d, q, ab0[..., 2]], axis=-1)


def inverse_park(x_dq0: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Inverse of :func:`park`: (d, q, zero) -> abc at frame angle ``theta`` [rad]."""
    x = np.asarray(x_dq0, dtype=float)
    th = np.asarray(theta, dtype=float)
    c, s = np.cos(th), np.sin(th)
    alpha = c * x[..., 0] - s * x[..., 1]
    beta = s * x[..., 0] + c * x[..., 1]
    return inverse_clarke(np.stack([alpha, beta, x[..., 2]], axis=-1))


def active_power(e_d: ArrayLike, e_q: ArrayLike, i_d: ArrayLike, i_q: ArrayLike) -> FloatArray:
    """Physical three-phase active power ``P = 1.5 (e_d i_d + e_q i_q)`` [W].

    Amplitude-invariant Park transform, any synchronous frame.
    """
    return 1.5 * (np.asarray(e_d) * np.asarray(i_d) + np.asarray(e_q) * np.asarray(i_q))


def reactive_power(e_d: ArrayLike, e_q: ArrayLike, i_d: ArrayLike, i_q: ArrayLike) -> FloatArray:
    """Physical three-phase reactive power ``Q = 1.5 (e_q i_d - e_d i_q)`` [var].

    Amplitude-invariant Park transform, q axis leading (:mod:`pwmrect.frames`).
    Q > 0 when the current lags the voltage (the rectifier absorbs reactive power).
    """
    return 1.5 * (np.asarray(e_q) * np.asarray(i_d) - np.asarray(e_d) * np.asarray(i_q))
