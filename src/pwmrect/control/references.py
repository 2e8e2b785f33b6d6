"""Reference prefilters and the power-limited trajectory generator, with ANALYTIC derivatives.

The paper (section VI) feeds the backward differences of step references forward
(``delta/h``, ``delta/h^2``): on a real plant that is a kA, duty-1000 demand. The practical
controllers instead shape each raw reference by a small dynamical system whose state carries the
reference AND its derivatives exactly: the derivative used by the control law is the derivative of
the trajectory actually generated, never a difference of samples. Everything here is a numba
kernel helper (``from pwmrect._jit import jit``) taking and returning floats, usable inside the
controller kernels; the Python class :class:`PowerLimitedTrajectory` only wraps it for tests and
plots.

Two generators:

* :func:`prefilter2_advance` / :func:`prefilter2_accel` -- critically damped second-order
  prefilter ``y'' = w^2 (u - y) - 2 w y'``, advanced EXACTLY over a sample with the input held
  (zero-order hold). State ``(y, y')``; ``y''`` is an algebraic function of state and input.
* :func:`trajectory_accel` / :func:`trajectory_advance` -- a time-optimal-like second-order
  trajectory for ``x* = v_dc*^2``: acceleration bounded by ``|x''| <= A`` (the power slew the
  current loop can deliver), velocity bounded by ``[xd_lo, xd_hi]`` (the power available at the
  current limit minus the load, computed by the caller each sample), and a braking curve
  ``xd = -sgn(e) (sqrt(2 A_b |e| + c^2) - c)`` that reaches the target without overshoot; near
  the target it is linear (``xd = -K e``, ``c = A_b / K``). The acceleration is held over the
  sample, so within the sample the trajectory is an exact quadratic in time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..params import check_positive, check_range


@jit
def clamp(v: float, lo: float, hi: float) -> float:
    """``v`` limited to ``[lo, hi]`` (``lo <= hi``); NaN passes through."""
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@jit
def prefilter2_accel(y: float, yd: float, u: float, omega: float) -> float:
    """Second derivative ``y'' = w^2 (u - y) - 2 w y'`` of the critically damped prefilter."""
    return omega * omega * (u - y) - 2.0 * omega * yd


@jit
def prefilter2_advance(
    y: float, yd: float, u: float, omega: float, dt: float
) -> tuple[float, float]:
    """Advance the critically damped prefilter exactly over ``dt`` [s] with ``u`` held.

    With ``e = y - u``: ``e(t) = (e0 + (yd0 + w e0) t) exp(-w t)``,
    ``y'(t) = (yd0 - w (yd0 + w e0) t) exp(-w t)``.
    """
    if dt <= 0.0:
        return y, yd
    e0 = y - u
    k = yd + omega * e0
    ex = math.exp(-omega * dt)
    return u + (e0 + k * dt) * ex, (yd - omega * k * dt) * ex


@jit
def braking_velocity(e: float, accel: float, gain: float) -> float:
    """Velocity that brings the error ``e`` to 0 with deceleration ``accel``, linear near 0.

    ``-sgn(e) (sqrt(2 accel |e| + c^2) - c)`` with ``c = accel / gain``: ``-gain e`` for small
    ``|e|``, the constant-deceleration braking curve ``-sgn(e) sqrt(2 accel |e|)`` for large.
    """
    c = accel / gain
    mag = math.sqrt(2.0 * accel * abs(e) + c * c) - c
    return -mag if e > 0.0 else mag


@jit
def trajectory_accel(
    x: float,
    xd: float,
    target: float,
    xd_lo: float,
    xd_hi: float,
    accel: float,
    brake_fraction: float,
    gain: float,
) -> float:
    """Acceleration of the power-limited trajectory for this sample.

    Parameters
    ----------
    x, xd : float
        Trajectory state ``x* [V^2]`` and ``dx*/dt [V^2/s]``.
    target : float
        Raw target ``v_dc*^2`` [V^2].
    xd_lo, xd_hi : float
        Velocity bounds [V^2/s] (from the power available at the current limit); ``xd_lo <= xd_hi``.
    accel : float
        Acceleration bound A [V^2/s^2].
    brake_fraction : float
        Braking curve planned with ``brake_fraction * A`` (< 1 leaves margin to follow it).
    gain : float
        Linear-zone gain K [1/s]; the velocity loop has gain 4 K (critical damping near the target).

    Returns
    -------
    float
        ``d^2 x*/dt^2`` [V^2/s^2], in ``[-A, A]``, held over the sample.
    """
    v_des = clamp(braking_velocity(x - target, brake_fraction * accel, gain), xd_lo, xd_hi)
    return clamp(4.0 * gain * (v_des - xd), -accel, accel)


@jit
def trajectory_advance(x: float, xd: float, a: float, dt: float) -> tuple[float, float]:
    """Exact advance with the acceleration held: ``x + xd dt + a dt^2/2``, ``xd + a dt``."""
    return x + xd * dt + 0.5 * a * dt * dt, xd + a * dt


@jit
def modulation_max_id(
    e_d: float, r: float, omega_l: float, v_dc: float, i_q: float, duty_max: float
) -> float:
    """Largest steady-state i_d [A] whose converter voltage fits ``|v_dq| <= duty_max v_dc``.

    Steady state of the averaged model: ``v_d = e_d - r i_d + w L i_q``,
    ``v_q = -r i_q - w L i_d``; the largest root of ``v_d^2 + v_q^2 = (duty_max v_dc)^2`` in i_d,
    ``-inf`` when no i_d fits (a reactive current must be drawn first). Compiled, and callable
    from Python too (re-exported by :mod:`pwmrect.bounds`).
    """
    a = e_d + omega_l * i_q
    b = r * i_q
    vm = duty_max * v_dc
    qa = r * r + omega_l * omega_l
    qb = 2.0 * (-r * a + omega_l * b)
    qc = a * a + b * b - vm * vm
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return -math.inf
    return (-qb + math.sqrt(disc)) / (2.0 * qa)


@dataclass(frozen=True)
class PowerLimitedTrajectory:
    """Python wrapper of the trajectory generator (for tests and figures).

    Parameters
    ----------
    accel : float
        Acceleration bound A [V^2/s^2].
    gain : float
        Linear-zone gain K [1/s].
    brake_fraction : float
        Fraction of A used by the braking curve, in (0, 1].
    """

    accel: float
    gain: float
    brake_fraction: float = 0.7

    def __post_init__(self) -> None:
        check_positive("accel", self.accel, "V^2/s^2")
        check_positive("gain", self.gain, "1/s")
        check_range("brake_fraction", self.brake_fraction, 1e-3, 1.0, "-")

    def generate(
        self, x0: float, target: float, xd_lo: float, xd_hi: float, dt: float, n: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(x, xd, a)`` at ``k dt``, k = 0..n-1, from rest at ``x0``, constant velocity bounds."""
        x = np.empty(n)
        xd = np.empty(n)
        acc = np.empty(n)
        xs, vs = x0, 0.0
        for k in range(n):
            a = trajectory_accel(
                xs, vs, target, xd_lo, xd_hi, self.accel, self.brake_fraction, self.gain
            )
            x[k], xd[k], acc[k] = xs, vs, a
            xs, vs = trajectory_advance(xs, vs, a, dt)
        return x, xd, acc
