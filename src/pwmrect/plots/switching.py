"""Figures of the switching plant: averaged vs switching overlay, and a waveform window."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ._canvas import agg_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sim.result import Result


def overlay(
    averaged_result: Result,
    switching_result: Result,
    title: str | None = None,
    zooms: Sequence[tuple[float, float]] = (),
) -> Figure:
    """v_dc, Q and the dq currents of an averaged and a switching run of the same scenario.

    The switching run is drawn from its samples at the controller instants (carrier
    synchronous); when it has fine waveforms, its v_dc is drawn from them as well (thin line),
    showing the switching ripple.

    Parameters
    ----------
    averaged_result, switching_result : Result
        Runs of the same scenario with ``model = "averaged"`` and ``"switching"``.
    title : str, optional
    zooms : sequence of (t0, t1)
        Extra columns, each zoomed on ``[t0, t1]`` [s] (e.g. the steps).

    Returns
    -------
    matplotlib.figure.Figure
        Rows: v_dc [V], Q [kvar], i_d and i_q [A], and the switching-minus-averaged v_dc [V].
    """
    spans: list[tuple[float, float] | None] = [None, *zooms]
    fig = agg_figure((8.0 + 4 * len(zooms), 10.0))
    axes = fig.subplots(4, len(spans), sharex="col", squeeze=False)
    a, s = averaged_result, switching_result
    w = s.waveforms
    n = min(a.t.size, s.t.size)
    for col, span in enumerate(spans):
        ax = axes[:, col]
        ax[0].plot(a.t, a.v_dc_ref, "k:", lw=0.8, label="$v_{dc}^*$")
        ax[0].plot(a.t, a.v_dc, "C0", label="averaged")
        ax[0].plot(s.t, s.v_dc, "C1--", label="switching (samples)")
        if w:
            ax[0].plot(w["t"], w["v_dc"], "C1", lw=0.4, alpha=0.6, label="switching (fine)")
        ax[0].set_ylabel("$v_{dc}$ [V]")
        ax[1].plot(a.t, a.q_ref / 1e3, "k:", lw=0.8, label="$Q^*$")
        ax[1].plot(a.t, a.q / 1e3, "C0", label="averaged")
        ax[1].plot(s.t, s.q / 1e3, "C1--", label="switching")
        ax[1].set_ylabel("Q [kvar]")
        ax[2].plot(a.t, a.i_d, "C0", label="$i_d$ averaged")
        ax[2].plot(s.t, s.i_d, "C1--", label="$i_d$ switching")
        ax[2].plot(a.t, a.i_q, "C2", label="$i_q$ averaged")
        ax[2].plot(s.t, s.i_q, "C3--", label="$i_q$ switching")
        ax[2].set_ylabel("current [A]")
        ax[3].plot(s.t[:n], s.v_dc[:n] - a.v_dc[:n], "C1")
        ax[3].set_ylabel("$v_{dc}$ switching - averaged [V]")
        ax[3].set_xlabel("t [s]")
        if span is not None:
            ax[0].set_xlim(*span)
            for axis, t, y in (
                (ax[0], a.t, a.v_dc),
                (ax[1], a.t, a.q / 1e3),
                (ax[3], s.t[:n], s.v_dc[:n] - a.v_dc[:n]),
            ):
                sel = (t >= span[0]) & (t <= span[1])
                if sel.any():
                    lo, hi = float(np.min(y[sel])), float(np.max(y[sel]))
                    pad = 0.1 * (hi - lo) + 1e-3
                    axis.set_ylim(lo - pad, hi + pad)
        for axis in ax:
            axis.grid(True, alpha=0.3)
        ax[0].legend(loc="best", fontsize=7)
        ax[2].legend(loc="best", fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def waveform_window(
    result: Result, t0: float | None = None, t1: float | None = None, title: str | None = None
) -> Figure:
    """Fine waveforms of a switching run over ``[t0, t1]`` [s] (default: all recorded).

    Rows: phase currents [A]; v_dc [V]; pole voltages from the negative rail [V] (held over the
    step ending at each point, drawn as steps; legs b and c offset by 2 % and 4 % of v_dc so
    that coincident edges stay visible).
    """
    from ..errors import ParameterError

    w = result.waveforms
    if not w:
        raise ParameterError(
            "switching.record", "the run has no fine waveforms: set record = 'all' or a window"
        )
    t = w["t"]
    a = t[0] if t0 is None else t0
    b = t[-1] if t1 is None else t1
    sel = (t >= a) & (t <= b)
    fig = agg_figure((9.0, 8.0))
    axes = fig.subplots(3, 1, sharex=True)
    ts = t[sel] * 1e3
    for name, color in (("i_a", "C0"), ("i_b", "C1"), ("i_c", "C2")):
        axes[0].plot(ts, w[name][sel], color, lw=0.8, label=name)
    axes[0].set_ylabel("phase current [A]")
    axes[1].plot(ts, w["v_dc"][sel], "C3", lw=0.8, label="v_dc")
    axes[1].set_ylabel("$v_{dc}$ [V]")
    for k, (name, color) in enumerate((("v_pole_a", "C0"), ("v_pole_b", "C1"), ("v_pole_c", "C2"))):
        axes[2].plot(
            ts,
            w[name][sel] + 0.02 * k * float(np.max(w["v_dc"][sel])),
            color,
            lw=0.6,
            drawstyle="steps-pre",
            label=f"{name} (+{2 * k} % offset)",
        )
    axes[2].set_ylabel("pole voltage [V]")
    axes[2].set_xlabel("t [ms]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
