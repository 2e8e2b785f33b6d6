"""The one way figures are made here: a :class:`matplotlib.figure.Figure` on the Agg canvas.

No pyplot state (nothing to close, no backend switch, no display needed).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def agg_figure(size: tuple[float, float]) -> Figure:
    """A new figure of ``size`` inches with an Agg canvas attached (``savefig`` works)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig
