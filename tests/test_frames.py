"""Clarke/Park transforms and the power definitions (pwmrect.frames).

Tiers: analytic (round trips, amplitude invariance, grid orientation, power identities) and
convention tests that pin the sign of the q axis and of Q.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pwmrect import frames

finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)
angles = st.floats(min_value=-100.0, max_value=100.0, allow_nan=False, allow_infinity=False)
shapes = st.sampled_from([(3,), (1, 3), (5, 3), (2, 4, 3)])

K = np.arange(3)
PHASE = K * frames.TWO_PI_3


def balanced(amplitude: float, phase: float, wt: np.ndarray | float) -> np.ndarray:
    """x_k = X sin(w t + phase - k 120 deg), shape (..., 3)."""
    wt = np.asarray(wt, dtype=float)[..., None]
    return amplitude * np.sin(wt + phase - PHASE)


@settings(max_examples=200, deadline=None)
@given(shapes.flatmap(lambda s: arrays(np.float64, s, elements=finite)))
def test_clarke_round_trip(x: np.ndarray) -> None:
    back = frames.inverse_clarke(frames.clarke(x))
    np.testing.assert_allclose(back, x, rtol=0, atol=1e-9 * (1.0 + np.abs(x).max()))


@settings(max_examples=200, deadline=None)
@given(shapes.flatmap(lambda s: arrays(np.float64, s, elements=finite)))
def test_inverse_clarke_round_trip(x: np.ndarray) -> None:
    back = frames.clarke(frames.inverse_clarke(x))
    np.testing.assert_allclose(back, x, rtol=0, atol=1e-9 * (1.0 + np.abs(x).max()))


@settings(max_examples=200, deadline=None)
@given(
    shapes.flatmap(
        lambda s: st.tuples(
            arrays(np.float64, s, elements=finite), arrays(np.float64, s[:-1], elements=angles)
        )
    )
)
def test_park_round_trip_arbitrary_theta(data: tuple[np.ndarray, np.ndarray]) -> None:
    x, theta = data
    tol = 1e-9 * (1.0 + np.abs(x).max())
    np.testing.assert_allclose(
        frames.inverse_park(frames.park(x, theta), theta), x, rtol=0, atol=tol
    )
    np.testing.assert_allclose(
        frames.park(frames.inverse_park(x, theta), theta), x, rtol=0, atol=tol
    )


@settings(max_examples=100, deadline=None)
@given(
    st.floats(min_value=1e-3, max_value=1e4),
    st.floats(min_value=-math.pi, max_value=math.pi),
    arrays(np.float64, (7,), elements=angles),
    angles,
)
def test_amplitude_invariance(amp: float, phase: float, wt: np.ndarray, theta0: float) -> None:
    """A balanced set of peak X has |x_dq| = X in ANY synchronous frame, at every instant, and
    zero homopolar component (amplitude-invariant scaling, not sqrt(3/2) X)."""
    x = balanced(amp, phase, wt)
    dq0 = frames.park(x, wt + theta0)
    np.testing.assert_allclose(np.hypot(dq0[:, 0], dq0[:, 1]), amp, rtol=1e-12)
    np.testing.assert_allclose(dq0[:, 2], 0.0, atol=1e-12 * amp)
    # constant in the frame rotating with the set: the phasor does not move
    np.testing.assert_allclose(dq0[:, 0], dq0[0, 0], atol=1e-9 * amp)
    np.testing.assert_allclose(dq0[:, 1], dq0[0, 1], atol=1e-9 * amp)


def test_grid_orientation_e_d_equals_peak() -> None:
    """e_k = E sin(w t - k 120 deg) at theta = w t - pi/2 (frames.THETA0) gives e_d = E, e_q = 0."""
    E, w = 311.0, 2 * math.pi * 60.0
    t = np.linspace(0.0, 0.05, 101)
    e = balanced(E, 0.0, w * t)
    dq0 = frames.park(e, w * t + frames.THETA0)
    np.testing.assert_allclose(dq0[:, 0], E, rtol=1e-13)
    np.testing.assert_allclose(dq0[:, 1], 0.0, atol=1e-11)
    assert frames.THETA0 == -0.5 * math.pi


@settings(max_examples=100, deadline=None)
@given(
    st.floats(min_value=1.0, max_value=1e3),
    st.floats(min_value=1e-2, max_value=1e2),
    st.floats(min_value=-math.pi, max_value=math.pi),
    st.floats(min_value=-math.pi, max_value=math.pi),
    st.floats(min_value=0.0, max_value=2 * math.pi),
)
def test_active_power_equals_abc_power(
    E: float, I: float, phi_v: float, phi_i: float, wt: float
) -> None:
    """sum_k v_k i_k computed in abc equals frames.active_power of the dq components, and
    equals the textbook 1.5 E I cos(phi) for balanced sets."""
    v = balanced(E, phi_v, wt)
    i = balanced(I, phi_i, wt)
    p_abc = float(np.sum(v * i))
    theta = wt + frames.THETA0
    vd, vq, _ = frames.park(v, theta)
    id_, iq, _ = frames.park(i, theta)
    p_dq = float(frames.active_power(vd, vq, id_, iq))
    scale = E * I
    assert abs(p_dq - p_abc) <= 1e-10 * scale
    assert abs(p_abc - 1.5 * E * I * math.cos(phi_v - phi_i)) <= 1e-10 * scale


@settings(max_examples=100, deadline=None)
@given(
    st.floats(min_value=1.0, max_value=1e3),
    st.floats(min_value=1e-2, max_value=1e2),
    st.floats(min_value=-math.pi, max_value=math.pi),
    st.floats(min_value=-math.pi, max_value=math.pi),
    st.floats(min_value=0.0, max_value=2 * math.pi),
)
def test_reactive_power_equals_abc_definition(
    E: float, I: float, phi_v: float, phi_i: float, wt: float
) -> None:
    """Q = (1/sqrt(3)) sum_k i_k (v_{k+1} - v_{k+2}) (the instantaneous reactive power in abc,
    positive for a lagging current) equals frames.reactive_power = 1.5 E I sin(phi_v - phi_i)."""
    v = balanced(E, phi_v, wt)
    i = balanced(I, phi_i, wt)
    q_abc = float(sum(i[k] * (v[(k + 1) % 3] - v[(k + 2) % 3]) for k in range(3)) / math.sqrt(3.0))
    theta = wt + frames.THETA0
    vd, vq, _ = frames.park(v, theta)
    id_, iq, _ = frames.park(i, theta)
    q_dq = float(frames.reactive_power(vd, vq, id_, iq))
    scale = E * I
    assert abs(q_dq - q_abc) <= 1e-10 * scale
    assert abs(q_dq - 1.5 * E * I * math.sin(phi_v - phi_i)) <= 1e-10 * scale


def test_lagging_current_gives_positive_q_and_negative_i_q() -> None:
    """A current lagging the grid voltage by 30 deg (inductive load) absorbs Q > 0; in the
    grid-oriented frame with the q axis leading this means i_q < 0."""
    E, I, w = 311.0, 10.0, 2 * math.pi * 60.0
    t = np.linspace(0.0, 1.0 / 60.0, 50)
    phi = math.radians(30.0)
    e = balanced(E, 0.0, w * t)
    i = balanced(I, -phi, w * t)
    theta = w * t + frames.THETA0
    ed, eq, _ = frames.park(e, theta).T
    id_, iq, _ = frames.park(i, theta).T
    q = frames.reactive_power(ed, eq, id_, iq)
    p = frames.active_power(ed, eq, id_, iq)
    np.testing.assert_allclose(q, 1.5 * E * I * math.sin(phi), rtol=1e-12)
    np.testing.assert_allclose(p, 1.5 * E * I * math.cos(phi), rtol=1e-12)
    assert np.all(iq < 0.0)
    np.testing.assert_allclose(iq, -I * math.sin(phi), rtol=1e-12)


def test_q_axis_leads_d_axis() -> None:
    """inverse_park of a pure q component gives a phase set leading the pure-d set by 90 deg."""
    w = 2 * math.pi * 60.0
    t = np.linspace(0.0, 1.0 / 60.0, 40)
    theta = w * t + frames.THETA0
    x_d = frames.inverse_park(np.stack([np.ones_like(t), 0 * t, 0 * t], -1), theta)
    x_q = frames.inverse_park(np.stack([0 * t, np.ones_like(t), 0 * t], -1), theta)
    np.testing.assert_allclose(x_d, balanced(1.0, 0.0, w * t), atol=1e-12)
    np.testing.assert_allclose(x_q, balanced(1.0, 0.5 * math.pi, w * t), atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(min_value=0.05, max_value=1.15),
    st.floats(min_value=-90.0, max_value=90.0),
    st.floats(min_value=100.0, max_value=1500.0),
)
def test_open_loop_pole_voltage_convention(m: float, delta_deg: float, v_dc: float) -> None:
    """The open-loop pole voltage of control/open_loop.py, m v_dc/2 sin(w t + delta - k 120 deg),
    is v_d = m v_dc/2 cos(delta), v_q = m v_dc/2 sin(delta) through frames.park at the grid
    angle: this states (and tests) the q sign convention used by OpenLoop.duty."""
    from pwmrect.control import OpenLoop

    w = 2 * math.pi * 60.0
    t = np.linspace(0.0, 0.02, 33)
    delta = math.radians(delta_deg)
    v_abc = balanced(0.5 * m * v_dc, delta, w * t)
    vd, vq, v0 = frames.park(v_abc, w * t + frames.THETA0).T
    np.testing.assert_allclose(vd, 0.5 * m * v_dc * math.cos(delta), atol=1e-9 * v_dc)
    np.testing.assert_allclose(vq, 0.5 * m * v_dc * math.sin(delta), atol=1e-9 * v_dc)
    np.testing.assert_allclose(v0, 0.0, atol=1e-9 * v_dc)
    d_d, d_q = OpenLoop(m, delta_deg).duty
    np.testing.assert_allclose([vd[0] / v_dc, vq[0] / v_dc], [d_d, d_q], atol=1e-12)


def test_rectifying_angle_draws_active_power() -> None:
    """delta < 0 (converter voltage lagging the grid) rectifies: in the averaged steady state
    the grid delivers P > 0 (reference value: m = 0.62, delta = -8 deg, paper plant)."""
    from pwmrect import paper_plant
    from pwmrect.plant import averaged

    i_d, i_q, v_dc = averaged.open_loop_steady_state(paper_plant(), 0.62, -8.0)
    assert v_dc > 0.0
    assert float(frames.active_power(311.0, 0.0, i_d, i_q)) > 1e3
