"""Figures that read a Result; no computation beyond unit scaling."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._canvas import agg_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sim.result import Result


def overview(result: Result, title: str | None = None) -> Figure:
    """Four stacked panels: v_dc and v_dc*, Q and Q*, dq currents, duty magnitude."""
    fig = agg_figure((8.0, 9.0))
    axes = fig.subplots(4, 1, sharex=True)
    t = result.t
    axes[0].plot(t, result.v_dc_ref, "C0", label="$v_{dc}^*$")
    axes[0].plot(t, result.v_dc, "C1", label="$v_{dc}$")
    axes[0].set_ylabel("V")
    axes[1].plot(t, result.q_ref / 1e3, "C0", label="$Q^*$")
    axes[1].plot(t, result.q / 1e3, "C1", label="$Q$")
    axes[1].set_ylabel("kvar")
    axes[2].plot(t, result.i_d, label="$i_d$")
    axes[2].plot(t, result.i_q, label="$i_q$")
    axes[2].set_ylabel("A")
    axes[3].plot(t, result.duty_magnitude, label="$|d_{dq}|$ commanded")
    axes[3].set_ylabel("-")
    axes[3].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
