"""Draw a :class:`~sphframe_tui.tracked.Figure` with textual-plot's ``PlotWidget``.

Terminal cells only (Braille dots for lines), so it works over SSH and in any terminal.
"""

from __future__ import annotations

import math

from textual_plot import HiResMode, LegendLocation, PlotWidget

from ..tracked import Figure

_COLOURS = {"grey50": "grey50", "cyan": "cyan", "red": "red"}


def draw(plot: PlotWidget, fig: Figure | None, legend: bool = True) -> None:
    """Replace what ``plot`` shows by ``fig`` (``None``: empty); ``legend``: show its legend."""
    plot.clear()
    if fig is None:
        return
    plot.set_xlabel(fig.xlabel)
    plot.set_ylabel(fig.ylabel)
    for c in fig.curves:
        if not c.x:
            continue
        style = _COLOURS.get(c.colour, c.colour)
        if c.style == "points":
            plot.scatter(c.x, c.y, marker=c.marker, marker_style=style, label=c.label)
        else:
            plot.plot(c.x, c.y, line_style=style, hires_mode=HiResMode.BRAILLE, label=c.label)
    if fig.xlim is not None and all(math.isfinite(v) for v in fig.xlim):
        plot.set_xlimits(*fig.xlim)
    if fig.ylim is not None:
        plot.set_ylimits(*fig.ylim)
    else:
        ys = [y for c in fig.curves for y in c.y if math.isfinite(y)]
        if ys:
            lo, hi = min(ys), max(ys)
            pad = 0.05 * (hi - lo) if hi > lo else (abs(hi) * 0.1 or 1.0)
            plot.set_ylimits(lo - pad, hi + pad)
    plot.show_legend(LegendLocation[fig.legend.upper()], is_visible=legend)
