"""Physical lower bounds (pwmrect.bounds): analytic checks, independent of the design notes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pwmrect import ParameterError, paper_plant
from pwmrect.bounds import (
    energy_to_move,
    modulation_max_id,
    net_power_limits,
    startup_time_bound,
    transition_time_bound,
)

PLANT = paper_plant()
E, R_F, C, L = 311.0, 0.1, 3.3e-3, 12e-3
W_L = 2.0 * math.pi * 60.0 * L


def test_energy_to_move_1000_to_800_at_3p3_mF():
    assert energy_to_move(C, 1000.0, 800.0) == pytest.approx(-594.0, rel=1e-12)
    assert energy_to_move(C, 800.0, 1000.0) == pytest.approx(594.0, rel=1e-12)


def test_net_power_limits_by_hand():
    p_lo, p_hi = net_power_limits(PLANT, 32.0)
    # regeneration at 32 A: 1.5 * 311 * 32 = 14928 W plus the copper losses 1.5 * 0.1 * 32^2
    assert p_lo == pytest.approx(-(14928.0 + 153.6), rel=1e-12)
    assert p_hi == pytest.approx(14928.0 - 153.6, rel=1e-12)
    # with a reactive current the active part shrinks to sqrt(32^2 - i_q^2)
    i_q = -10.7
    p_lo_q, p_hi_q = net_power_limits(PLANT, 32.0, i_q)
    i_dm = math.sqrt(32.0**2 - i_q**2)
    assert p_hi_q == pytest.approx(1.5 * (E * i_dm - R_F * 32.0**2), rel=1e-12)
    assert p_lo_q == pytest.approx(-1.5 * (E * i_dm + R_F * 32.0**2), rel=1e-12)
    with pytest.raises(ParameterError):
        net_power_limits(PLANT, 32.0, 40.0)


def test_lossless_limit_is_energy_over_power():
    """No load (R -> inf): T = |dW| / |P|; with r = 0 too, P = 1.5 E I exactly."""
    lossless = PLANT.with_(filter=PLANT.filter.with_(resistance=1e-12))
    t = transition_time_bound(lossless, None, 1000.0, 800.0, 32.0)
    assert t == pytest.approx(594.0 / (1.5 * E * 32.0), rel=1e-9)  # 39.8 ms by hand
    # a huge load resistance tends to the no-load value
    t_big = transition_time_bound(lossless, 1e12, 1000.0, 800.0, 32.0)
    assert t_big == pytest.approx(t, rel=1e-6)


def _integrate(p: float, r_load: float, v0: float, v1: float) -> float:
    """Time for (C/2) dx/dt = p - x/R to go from v0^2 to v1^2 (numerical, event-located)."""

    def rhs(t, y):
        return [2.0 / C * (p - y[0] / r_load)]

    def hit(t, y):
        return y[0] - v1 * v1

    hit.terminal = True
    sol = solve_ivp(rhs, (0.0, 1.0), [v0 * v0], events=hit, rtol=1e-11, atol=1e-6)
    return float(sol.t_events[0][0])


@pytest.mark.parametrize(
    ("r_load", "v0", "v1", "expected", "last_digit"),
    [
        (200.0, 1000.0, 800.0, 0.031, 1e-3),
        (100.0, 1000.0, 800.0, 0.0256, 1e-4),
        (200.0, 539.0, 1000.0, 0.102, 1e-3),
    ],
)
def test_closed_form_against_numerical_integration_and_notes(r_load, v0, v1, expected, last_digit):
    t = transition_time_bound(PLANT, r_load, v0, v1, 32.0)
    p_lo, p_hi = net_power_limits(PLANT, 32.0)
    assert t == pytest.approx(_integrate(p_hi if v1 > v0 else p_lo, r_load, v0, v1), rel=1e-6)
    # the figures quoted in the issue and the docstring (31 ms, 25.6 ms, 102 ms), to the digits
    # quoted: within half a unit of the last one
    assert t == pytest.approx(expected, abs=0.5 * last_digit)


def test_startup_bound_uses_precharge_and_nominal_load():
    t = startup_time_bound(PLANT)
    assert t == pytest.approx(
        transition_time_bound(PLANT, 200.0, math.sqrt(3.0) * E, 1000.0), rel=1e-12
    )
    assert startup_time_bound(PLANT, 100.0) > t  # a heavier load leaves less power to charge


def test_unreachable_and_trivial_cases():
    # at 20 ohm, 1000 V would need 50 kW: not reachable at 32 A
    assert transition_time_bound(PLANT, 20.0, 600.0, 1000.0) == math.inf
    assert transition_time_bound(PLANT, 200.0, 900.0, 900.0) == 0.0
    with pytest.raises(ParameterError):
        transition_time_bound(PLANT, 200.0, -1.0, 800.0)
    # the paper-mode start from 0 V is a valid (longer) transient
    assert transition_time_bound(PLANT, 200.0, 0.0, 1000.0) > startup_time_bound(PLANT)


def test_monotone_in_current_limit():
    ts = [transition_time_bound(PLANT, 200.0, 1000.0, 800.0, i) for i in (16.0, 32.0, 64.0)]
    assert ts[0] > ts[1] > ts[2]


def test_modulation_max_id_is_on_the_limit_circle():
    v_dc, i_q, dmax = 600.0, -5.0, 1.0 / math.sqrt(3.0)
    i_d = modulation_max_id(E, R_F, W_L, v_dc, i_q, dmax)
    v_d = E - R_F * i_d + W_L * i_q
    v_q = -R_F * i_q - W_L * i_d
    assert math.hypot(v_d, v_q) == pytest.approx(dmax * v_dc, rel=1e-12)
    # at the precharge voltage and zero reactive current only a few amperes fit (start-up needs i_q)
    assert 0.0 < modulation_max_id(E, R_F, W_L, 539.0, 0.0, dmax) < 5.0
    assert modulation_max_id(E, R_F, W_L, 539.0, -12.0, dmax) > 25.0
    assert modulation_max_id(E, R_F, W_L, 400.0, 0.0, dmax) == -math.inf
    # the root found is the LARGEST i_d on the circle: a little more current does not fit
    for v, iq, dm in ((700.0, 3.0, dmax), (539.0, -8.0, 0.95 * dmax), (1000.0, 0.0, dmax)):
        i_d = modulation_max_id(E, R_F, W_L, v, iq, dm)
        assert np.isfinite(i_d)
        v_d = E - R_F * i_d + W_L * iq
        v_q = -R_F * iq - W_L * i_d
        assert math.hypot(v_d, v_q) == pytest.approx(dm * v, rel=1e-12)
        i_more = i_d + 1e-3
        assert math.hypot(E - R_F * i_more + W_L * iq, -R_F * iq - W_L * i_more) > dm * v
    # bounds re-exports the compiled kernel helper itself (one implementation)
    from pwmrect.control.references import modulation_max_id as kernel_helper

    assert modulation_max_id is kernel_helper
