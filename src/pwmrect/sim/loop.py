"""The ONE compiled simulation loop, shared by every plant / controller pair.

At each sampling instant ``t_k = k Ts`` the loop (1) measures the plant in the grid-oriented
amplitude-invariant frame, (2) calls the controller kernel, (3) passes the commanded duty through
the modulator's linear-range limit (counting saturated samples), (4) records, and (5) advances
the plant to ``t_{k+1}`` with the duty held (zero-order hold), either by ``n_sub`` Euler or RK4
substeps of an averaged vector field or by the switching model's own edge-resolved stepping.
An optional one-sample computational delay applies at ``t_k`` the duty computed at ``t_{k-1}``.

Events (load, grid amplitude and frequency steps) are tabulated per sample by the Python layer:
they act from the first sampling instant at or after their time.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from ..control.kernel import controller_step
from ..control.layout import (
    M_E_D,
    M_E_Q,
    M_I_D,
    M_I_Q,
    M_OMEGA,
    M_SATURATED,
    M_V_DC,
    N_MEAS,
    N_OUT,
    N_REF,
)
from ..modulation.limits import limit_duty
from ..plant import averaged, paper, switching

FloatArray = NDArray[np.float64]

#: integrator codes
EULER = 0
RK4 = 1

#: returned status codes
OK = 0
DIVERGED = 1

#: physical-domain guard: a state beyond this magnitude (A, V or V^2) is declared diverged
STATE_BOUND = 1e12


@jit
def _rhs(
    plant_kind: int,
    t: float,
    x: tuple[float, float, float],
    u: tuple[float, float, float, float, float, float],
    p: FloatArray,
) -> tuple[float, float, float]:
    if plant_kind == 0:
        return averaged.vector_field(t, x, u, p)
    return paper.vector_field(t, x, u, p)


@jit(nrt=False)  # called once per sample with two arrays: no refcounting (see _jit.jit)
def integrate_averaged(
    plant_kind: int,
    method: int,
    t0: float,
    x: FloatArray,
    u: tuple[float, float, float, float, float, float],
    p: FloatArray,
    ts: float,
    n_sub: int,
) -> None:
    """Advance a 3-state averaged vector field over ``ts`` with ``n_sub`` Euler/RK4 substeps."""
    h = ts / n_sub
    x0, x1, x2 = x[0], x[1], x[2]
    t = t0
    for _ in range(n_sub):
        if method == EULER:
            k1 = _rhs(plant_kind, t, (x0, x1, x2), u, p)
            x0 += h * k1[0]
            x1 += h * k1[1]
            x2 += h * k1[2]
        else:
            k1 = _rhs(plant_kind, t, (x0, x1, x2), u, p)
            k2 = _rhs(
                plant_kind,
                t + 0.5 * h,
                (x0 + 0.5 * h * k1[0], x1 + 0.5 * h * k1[1], x2 + 0.5 * h * k1[2]),
                u,
                p,
            )
            k3 = _rhs(
                plant_kind,
                t + 0.5 * h,
                (x0 + 0.5 * h * k2[0], x1 + 0.5 * h * k2[1], x2 + 0.5 * h * k2[2]),
                u,
                p,
            )
            k4 = _rhs(plant_kind, t + h, (x0 + h * k3[0], x1 + h * k3[1], x2 + h * k3[2]), u, p)
            x0 += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            x1 += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            x2 += h / 6.0 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        t += h
    x[0] = x0
    x[1] = x1
    x[2] = x2


@jit
def measure(
    plant_kind: int, x: FloatArray, theta: float, e_d: float, omega: float, meas: FloatArray
) -> None:
    """Fill ``meas[M_I_D:M_OMEGA+1]`` from the plant state (grid-oriented, amplitude-invariant)."""
    if plant_kind == 0:
        i_d, i_q, v_dc = x[0], x[1], x[2]
    elif plant_kind == 1:
        # paper state (V_o^2, P, Q) with P = e_d i_d, Q = -e_d i_q (e_q = 0)
        v_dc = math.sqrt(x[0]) if x[0] >= 0.0 else math.nan
        i_d = x[1] / e_d
        i_q = -x[2] / e_d
    else:
        # switching state (i_a, i_b, i_c, v_dc): amplitude-invariant Park at theta
        c0 = math.cos(theta)
        c1 = math.cos(theta - 2.0 * math.pi / 3.0)
        c2 = math.cos(theta + 2.0 * math.pi / 3.0)
        s0 = math.sin(theta)
        s1 = math.sin(theta - 2.0 * math.pi / 3.0)
        s2 = math.sin(theta + 2.0 * math.pi / 3.0)
        i_d = (2.0 / 3.0) * (x[0] * c0 + x[1] * c1 + x[2] * c2)
        i_q = -(2.0 / 3.0) * (x[0] * s0 + x[1] * s1 + x[2] * s2)
        v_dc = x[3]
    meas[M_I_D] = i_d
    meas[M_I_Q] = i_q
    meas[M_V_DC] = v_dc
    meas[M_E_D] = e_d
    meas[M_E_Q] = 0.0
    meas[M_OMEGA] = omega


@jit
def _bad_state(x: FloatArray, n: int, v_index: int, allow_zero: bool) -> int:
    """Index of the first state outside the physical domain, or -1.

    ``allow_zero``: the paper model (state V_o^2) may sit at V_o = 0 (the paper starts there).
    """
    for i in range(n):
        if not math.isfinite(x[i]):
            return i
    if x[v_index] < 0.0 or (x[v_index] == 0.0 and not allow_zero):
        return v_index
    for i in range(n):
        if abs(x[i]) > STATE_BOUND:
            return i
    return -1


@jit
def run_loop(
    plant_kind: int,
    p_plant: FloatArray,
    x0: FloatArray,
    ctrl_kind: int,
    p_ctrl: FloatArray,
    s_ctrl: FloatArray,
    ref: FloatArray,
    e_amp: FloatArray,
    omega: FloatArray,
    g_load: FloatArray,
    ts: float,
    n_sub: int,
    method: int,
    mod_kind: int,
    delay: bool,
    out_meas: FloatArray,
    out_ctrl: FloatArray,
    out_duty: FloatArray,
    out_sat: NDArray[np.bool_],
    fine: FloatArray,
    fine_count: NDArray[np.int64],
) -> tuple[int, int, int, float]:
    """Run ``N = ref.shape[0] - 1`` sampling intervals; fill the ``out_*`` arrays in place.

    Parameters
    ----------
    plant_kind : int
        0 averaged, 1 paper, 2 switching (:class:`pwmrect.plant.PlantKind`).
    p_plant, x0 : ndarray
        Plant parameter vector and initial state (3 states averaged/paper, 4 switching).
    ctrl_kind, p_ctrl, s_ctrl : int, ndarray, ndarray
        Controller kernel, its parameters and its state (updated in place).
    ref : ndarray, shape (N+1, 2)
        Raw references ``(v_dc* [V], Q* [var])`` at each sampling instant.
    e_amp, omega, g_load : ndarray, shape (N+1,)
        Grid d-axis voltage [V] (= phase peak), grid angular frequency [rad/s] and load
        conductance [S] in force over each interval.
    ts : float
        Sampling period [s].
    n_sub, method : int
        Substeps per sample and integrator (0 Euler, 1 RK4) for averaged plants.
    mod_kind : int
        Linear-range limit (:class:`pwmrect.modulation.ModulationKind`).
    delay : bool
        One-sample computational delay.
    out_meas : ndarray, shape (N+1, 3)
        Recorded ``(i_d, i_q, v_dc)`` at each sampling instant.
    out_ctrl : ndarray, shape (N+1, N_OUT)
        Controller outputs (commanded duty and internals).
    out_duty : ndarray, shape (N+1, 2)
        Duty applied over ``[t_k, t_{k+1})`` after the limit (and the delay).
    out_sat : ndarray of bool, shape (N+1,)
        Sample saturated by the modulator limit.
    fine, fine_count :
        Waveform buffer of the switching plant (unused by the averaged plants).

    Returns
    -------
    status, k, i : int
        ``status`` 0 OK, 1 diverged at sample ``k`` in state ``i``.
    value : float
        The offending state's value at sample ``k`` (0.0 when OK).
    """
    n = ref.shape[0] - 1
    nx = x0.shape[0]
    v_index = nx - 1 if plant_kind == 2 else (0 if plant_kind == 1 else 2)
    x = x0.copy()
    meas = np.zeros(N_MEAS)
    r = np.zeros(N_REF)
    out = np.zeros(N_OUT)
    theta = -0.5 * math.pi
    pending_d = 0.0
    pending_q = 0.0
    saturated = False
    for k in range(n + 1):
        t = k * ts
        measure(plant_kind, x, theta, e_amp[k], omega[k], meas)
        meas[M_SATURATED] = 1.0 if saturated else 0.0
        r[0] = ref[k, 0]
        r[1] = ref[k, 1]
        for j in range(N_OUT):
            out[j] = math.nan
        controller_step(ctrl_kind, p_ctrl, s_ctrl, t, meas, r, out)
        d_d, d_q, saturated = limit_duty(mod_kind, out[0], out[1])
        if delay:
            if k == 0:
                pending_d, pending_q = d_d, d_q
            d_d, pending_d = pending_d, d_d
            d_q, pending_q = pending_q, d_q
        out_meas[k, 0] = meas[M_I_D]
        out_meas[k, 1] = meas[M_I_Q]
        out_meas[k, 2] = meas[M_V_DC]
        for j in range(N_OUT):
            out_ctrl[k, j] = out[j]
        out_duty[k, 0] = d_d
        out_duty[k, 1] = d_q
        out_sat[k] = saturated
        if k == n:
            break
        if plant_kind == 2:
            switching.advance(
                x, d_d, d_q, t, theta, ts, e_amp[k], omega[k], g_load[k], p_plant, fine, fine_count
            )
        else:
            u = (d_d, d_q, e_amp[k], 0.0, omega[k], g_load[k])
            integrate_averaged(plant_kind, method, t, x, u, p_plant, ts, n_sub)
        theta += omega[k] * ts
        if theta > math.pi:
            theta -= 2.0 * math.pi
        bad = _bad_state(x, nx, v_index, plant_kind == 1)
        if bad >= 0:
            return DIVERGED, k + 1, bad, x[bad]
    return OK, n, -1, 0.0
