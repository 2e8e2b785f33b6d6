"""The carrier-based modulator of the switching plant (pwmrect.modulation.pwm).

Natural sampling of the rotating reference against a triangular carrier, SPWM and SVPWM, dead
time; ``gate_edges`` is the function the ngspice netlist uses and must give the plant's gating.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pwmrect import InitialState, References, SimOptions, StepProfile, paper_plant, simulate
from pwmrect.control.open_loop import OpenLoop
from pwmrect.errors import ParameterError
from pwmrect.frames import THETA0
from pwmrect.modulation.pwm import SPWM, SVPWM, gate_edges, leg_duty
from pwmrect.plant.switching import SwitchingOptions

W = paper_plant().grid.omega
FC = 10e3
TC = 1.0 / FC
CODES = {"svpwm": SVPWM, "spwm": SPWM}


def _carrier(t: float) -> float:
    """Unit triangle, valleys at j Tc, peaks at (j + 1/2) Tc."""
    ph = (t * FC) % 1.0
    return 2.0 * ph if ph < 0.5 else 2.0 - 2.0 * ph


def _fundamental(kind: str, d_d: float, d_q: float, cycles: int = 3) -> tuple[float, float]:
    """dq fundamental of the pole-to-neutral voltage over v_dc (exact Fourier integrals).

    ``cycles = 3``: 500 carrier periods, so the window is periodic for the PWM as well.
    """
    T = cycles / 60.0
    t, g = gate_edges(kind, d_d, d_q, W, THETA0, FC, T)
    keep = t < T
    edges = np.append(t[keep], T)
    s = g[keep, :3].astype(float)
    v_n = s - s.mean(axis=1, keepdims=True)
    a, b = edges[:-1], edges[1:]
    cos_int = (np.sin(W * b) - np.sin(W * a)) / W
    sin_int = (np.cos(W * a) - np.cos(W * b)) / W
    A = 2.0 / T * (v_n[:, 0] * cos_int).sum()
    B = 2.0 / T * (v_n[:, 0] * sin_int).sum()
    # v_a = d_d cos(theta) - d_q sin(theta), theta = w t - pi/2: v_a = d_d sin(w t) + d_q cos(w t)
    return float(B), float(A)


@pytest.mark.parametrize("kind", ["svpwm", "spwm"])
@pytest.mark.parametrize("angle", [0.3, -1.2, 2.0])
def test_fundamental_equals_commanded_duty_in_the_linear_range(kind: str, angle: float) -> None:
    """Over whole grid cycles the pole-voltage fundamental is the commanded v_dq / v_dc."""
    radius = 0.999 / math.sqrt(3.0) if kind == "svpwm" else 0.4999
    for mag in (0.3, radius):
        d_d, d_q = mag * math.cos(angle), mag * math.sin(angle)
        f_d, f_q = _fundamental(kind, d_d, d_q)
        # natural sampling has no baseband error for a rotating reference; what is left is the
        # crossings' 1e-12 s, < 4e-8 of duty per period (test below), twice that in a Fourier
        # coefficient: bound 1e-7, measured 8e-9
        assert abs(f_d - d_d) < 1e-7 and abs(f_q - d_q) < 1e-7, (f_d, f_q, d_d, d_q)


def test_svpwm_is_linear_up_to_one_over_sqrt3_and_not_beyond() -> None:
    """SVPWM reaches |d| = 1/sqrt(3); beyond it (SPWM: beyond 1/2) the fundamental falls short."""
    for kind, limit in (("svpwm", 1.0 / math.sqrt(3.0)), ("spwm", 0.5)):
        m = [
            leg_duty(CODES[kind], limit * math.cos(0.7), limit * math.sin(0.7), th, k)
            for th in np.linspace(-math.pi, math.pi, 3601)
            for k in range(3)
        ]
        assert min(m) >= -1e-12 and max(m) <= 1.0 + 1e-12  # the leg duty stays in [0, 1]
        f_d, f_q = _fundamental(kind, 1.05 * limit, 0.0)
        assert math.hypot(f_d, f_q) < 0.99 * 1.05 * limit  # overmodulation: gain < 1
    # SPWM cannot reach the SVPWM radius
    f_d, _ = _fundamental("spwm", 1.0 / math.sqrt(3.0), 0.0)
    assert f_d < 0.98 / math.sqrt(3.0)


@pytest.mark.parametrize("kind", ["svpwm", "spwm"])
@pytest.mark.parametrize("update", ["single", "double"])
def test_mean_pole_voltage_per_carrier_period(kind: str, update: str) -> None:
    """Per carrier period the upper-switch on-time is (Tc/2)(m(t1) + m(t2)) EXACTLY (the
    natural-sampling identity, t1/t2 the crossings), which is the commanded duty to first order:
    within |d| w Tc of the period average of m_k (the reference's change over a period)."""
    code = CODES[kind]
    mag = 0.55 if kind == "svpwm" else 0.48
    d_d, d_q = mag * math.cos(-0.4), mag * math.sin(-0.4)
    t, g = gate_edges(kind, d_d, d_q, W, THETA0, FC, 1.0 / 60.0, update=update)
    worst_identity = 0.0
    worst_mean = 0.0
    for j in range(0, 166, 3):
        a, b = j * TC, (j + 1) * TC
        inside = (t > a) & (t < b)
        bounds = np.concatenate([[a], t[inside], [b]])
        rows = np.searchsorted(t, bounds[:-1], side="right") - 1
        on = (g[rows, :3] * np.diff(bounds)[:, None]).sum(axis=0) / TC
        changed = g[1:] != g[:-1]  # changed[r - 1, k]: leg k switched at t[r]
        rows_in = np.flatnonzero(inside)
        for k in range(3):
            crossings = [t[r] for r in rows_in if changed[r - 1, k]]
            assert len(crossings) == 2
            m1 = leg_duty(code, d_d, d_q, THETA0 + W * crossings[0], k)
            m2 = leg_duty(code, d_d, d_q, THETA0 + W * crossings[1], k)
            worst_identity = max(worst_identity, abs(on[k] - 0.5 * (m1 + m2)))
            s = a + (np.arange(400) + 0.5) / 400 * TC
            m_mean = np.mean([leg_duty(code, d_d, d_q, THETA0 + W * si, k) for si in s])
            worst_mean = max(worst_mean, abs(on[k] - m_mean))
    # the crossings are solved to 1e-12 s: 2 x 1e-12 s / (Tc / 2) = 4e-8 of duty
    assert worst_identity < 4e-8
    assert worst_mean < mag * W * TC


def test_edges_sit_on_the_carrier_crossings() -> None:
    """Edge-time error of the modulator: |m_k(t_e) - c(t_e)| / (carrier slope) < 1e-11 s."""
    for kind in ("svpwm", "spwm"):
        d_d, d_q = 0.45, -0.1
        t, g = gate_edges(kind, d_d, d_q, W, THETA0, FC, 0.02)
        worst = 0.0
        for row in range(1, t.size):
            for k in np.flatnonzero(g[row] != g[row - 1]):
                m = leg_duty(CODES[kind], d_d, d_q, THETA0 + W * t[row], int(k))
                worst = max(worst, abs(m - _carrier(t[row])) / (2.0 * FC))
        assert worst < 1e-11, worst


def test_dead_time_gates() -> None:
    """With dead time: (M, 6) states, never both switches of a leg on, every turn-on comes
    exactly td after the other switch's turn-off, and the upper on-time loses td per period."""
    td = 2e-6
    t, g = gate_edges("svpwm", 0.4, -0.05, W, THETA0, FC, 1.0 / 60.0, dead_time=td)
    t0, g0 = gate_edges("svpwm", 0.4, -0.05, W, THETA0, FC, 1.0 / 60.0)
    assert g.shape == (t.size, 6) and g0.shape == (t0.size, 3)
    assert np.all(np.diff(t) > 0.0)
    up, lo = g[:, :3], g[:, 3:]
    assert not np.any((up == 1) & (lo == 1))
    for k in range(3):
        on_up = t[1:][(up[1:, k] == 1) & (up[:-1, k] == 0)]
        off_lo = t[1:][(lo[1:, k] == 0) & (lo[:-1, k] == 1)]
        on_lo = t[1:][(lo[1:, k] == 1) & (lo[:-1, k] == 0)]
        off_up = t[1:][(up[1:, k] == 0) & (up[:-1, k] == 1)]
        np.testing.assert_allclose(on_up - off_lo[: on_up.size], td, atol=1e-12)
        np.testing.assert_allclose(on_lo - off_up[: on_lo.size], td, atol=1e-12)
    # the ideal edges are the no-dead-time edges
    assert np.all(np.isin(np.round(t0[1:], 13), np.round(t, 13)))


def test_plant_uses_the_gate_edges() -> None:
    """Same code path: the plant's recorded pole voltages are exactly gate * v_dc (ideal
    switches, CCM, no dead time) with the gates of gate_edges, step by step."""
    plant = paper_plant()
    d_d, d_q = 0.39, -0.035
    m, delta = 2.0 * math.hypot(d_d, d_q), math.degrees(math.atan2(d_q, d_d))
    opts = SwitchingOptions(record="all")
    res = simulate(
        plant,
        OpenLoop(m, delta),
        References(v_dc=StepProfile.constant(800.0)),
        SimOptions(t_end=0.01, ts=1e-4, model="switching"),
        initial=InitialState(i_d=7.0, i_q=0.3, v_dc=800.0),
        switching_options=opts,
    )
    w = res.waveforms
    assert w is not None
    c = OpenLoop(m, delta).duty
    t_e, g = gate_edges("svpwm", c[0], c[1], W, THETA0, FC, 0.01)
    tw = w["t"]
    mid = 0.5 * (tw[1:] + tw[:-1])
    rows = np.searchsorted(t_e, mid, side="right") - 1
    for k, name in enumerate(("v_pole_a", "v_pole_b", "v_pole_c")):
        np.testing.assert_array_equal(w[name][1:], g[rows, k] * w["v_dc"][1:])
    # every edge is an integration point
    assert np.all(np.isin(t_e[(t_e > 0) & (t_e < 0.01)], tw))


def test_inconsistent_sampling_and_modulation_are_refused() -> None:
    plant = paper_plant()
    args = (plant, OpenLoop(0.8, -5.0), References(v_dc=StepProfile.constant(800.0)))
    with pytest.raises(ParameterError) as err:
        simulate(
            *args,
            SimOptions(t_end=0.01, ts=1e-4, model="switching"),
            switching_options=SwitchingOptions(update="double"),
        )
    assert err.value.field == "sim.ts"
    with pytest.raises(ParameterError) as err:
        simulate(*args, SimOptions(t_end=0.01, ts=2e-4, model="switching"))
    assert err.value.field == "sim.ts"
    with pytest.raises(ParameterError) as err:
        simulate(*args, SimOptions(t_end=0.01, ts=1e-4, model="switching", modulation="none"))
    assert err.value.field == "sim.modulation"
    # double update at 10 kHz samples at 20 kHz
    res = simulate(
        *args,
        SimOptions(t_end=0.002, ts=5e-5, model="switching"),
        switching_options=SwitchingOptions(update="double"),
    )
    assert res.t.size == 41


def test_switching_options_table() -> None:
    opt = SwitchingOptions.from_table(
        {"carrier_frequency": 5e3, "update": "double", "dead_time": 1e-6, "record": [0.1, 0.2]}
    )
    assert opt.sample_period == pytest.approx(1e-4) and opt.record == (0.1, 0.2)
    for table, field in (
        ({"carrier": 5e3}, "switching.carrier"),
        ({"dead_time": 1e-4}, "switching.dead_time"),
        ({"update": "triple"}, "switching.update"),
        ({"record": "some"}, "switching.record"),
        ({"record": [0.2, 0.1]}, "switching.record"),
        ({"max_step": 1e-3}, "switching.max_step"),
        ({"record_decimation": 0}, "switching.record_decimation"),
        ({"switch_resistance": -1.0}, "switching.switch_resistance"),
        ({"carrier_frequency": "10k"}, "switching.carrier_frequency"),
    ):
        with pytest.raises(ParameterError) as err:
            SwitchingOptions.from_table(table)
        assert err.value.field == field
