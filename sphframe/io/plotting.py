"""Figures that compare a run with its reference: a small data spec, drawn here to PNG.

Scenes describe their figures as data (no matplotlib in a scene): a :class:`Figure` is a named
row of panels, each a :class:`LinePanel` of :class:`Curve` objects (the simulated series and
its reference: an analytic solution, an experiment) or a :class:`FieldPanel` (particles coloured
by one field). :func:`draw` renders one to ``folder/NAME.png``; the output writer calls it for
every figure of :meth:`Scene.figures <sphframe.interfaces.Scene.figures>`, and a script or the
TUI can draw the same data its own way.

matplotlib is imported only when a figure is drawn, so importing this module (and listing
plugins, drawing the TUI) stays fast and works with no display: every helper uses the Agg
backend through :class:`matplotlib.figure.Figure` directly, never ``pyplot``, so it touches no
global GUI state and is safe in worker threads.

Helpers that write one PNG and return its path:

* :func:`scatter_field` -- particles coloured by one field (the generic final-state figure);
* :func:`line_compare` -- a simulated profile (markers) against a reference (line);
  :func:`comparison` builds the same panel as data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

__all__ = [
    "Curve",
    "LinePanel",
    "FieldPanel",
    "Figure",
    "draw",
    "comparison",
    "scatter_field",
    "line_compare",
    "main_field",
]


# ---- the spec ----------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Curve:
    """One series of a :class:`LinePanel`: ``y`` against ``x``.

    ``style`` is a matplotlib format string (``"-"`` line, ``"--"``, ``":"``, ``"o"`` markers,
    ``"C3-"``, ``"k:"``); ``color``, ``width`` (line width, points), ``marker_size`` (points) and
    ``hollow`` (unfilled markers) refine it, and are left to the style cycle when ``None``.
    ``reference`` marks a reference series (analytic solution, experiment) as opposed to the
    simulation's: a renderer other than this module's may use it. ``label=None``: not in the
    legend.
    """

    x: Any
    y: Any
    label: str | None = None
    style: str = "-"
    color: str | None = None
    width: float | None = None
    marker_size: float | None = None
    hollow: bool = False
    reference: bool = False


@dataclass(frozen=True, eq=False)
class LinePanel:
    """Axes with curves: title, axis labels, optional limits, grid, legend and horizontal
    guide lines (``hlines``, thin black, e.g. zero error)."""

    curves: Sequence[Curve]
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    grid: bool = False
    legend: bool = True
    legend_size: float | None = None
    hlines: Sequence[float] = ()


@dataclass(frozen=True, eq=False)
class FieldPanel:
    """Particles at ``x`` (shape (n, dim)) coloured by ``values`` (shape (n,)), with a colour
    bar labelled ``label``. In 1D the field is drawn against x; in 3D the particles are
    projected on the x-y plane. ``vmin``/``vmax`` default to the finite range of ``values``;
    markers are sized to tile a lattice over ``panel_width`` inches (default: the figure's width
    per panel less one inch)."""

    x: Any
    values: Any
    label: str = ""
    title: str = ""
    cmap: str = "viridis"
    vmin: float | None = None
    vmax: float | None = None
    marker: str = "o"
    panel_width: float | None = None


Panel = LinePanel | FieldPanel


@dataclass(frozen=True, eq=False)
class Figure:
    """A named figure: one row of panels, ``size`` in inches; drawn to ``NAME.png``."""

    name: str
    panels: Sequence[Panel] = field(default_factory=tuple)
    size: tuple[float, float] = (5.5, 4.5)


# ---- drawing -----------------------------------------------------------------------------------
def _figure(figsize: tuple[float, float]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _marker_size(ax_width_in: float, x: np.ndarray) -> float:
    """Marker area (points^2) so that a regular lattice of ``len(x)`` points roughly tiles."""
    n = max(len(x), 1)
    span = float(np.ptp(x[:, 0])) if x.ndim == 2 and len(x) > 1 else 1.0
    per_side = max(np.sqrt(n), 1.0)
    width_pt = 72.0 * ax_width_in * 0.8
    side = width_pt / per_side if span > 0 else 6.0
    return float(np.clip(side * side, 0.5, 60.0))


def _scatter(
    fig,
    ax,
    x: np.ndarray,
    values: np.ndarray,
    label: str,
    cmap: str = "viridis",
    vmin: float | None = None,
    vmax: float | None = None,
    marker: str = "o",
    width_in: float = 4.0,
):
    x = np.asarray(x, float)
    if x.ndim == 1:
        x = x[:, None]
    if x.shape[1] == 1:  # 1D: the field against x
        order = np.argsort(x[:, 0])
        ax.plot(x[order, 0], np.asarray(values)[order], ".-", ms=3)
        ax.set_xlabel("x [m]")
        ax.set_ylabel(label)
        return None
    sc = ax.scatter(
        x[:, 0],
        x[:, 1],
        c=values,
        s=_marker_size(width_in, x),
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        marker=marker,
        linewidths=0,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    fig.colorbar(sc, ax=ax, label=label, shrink=0.85)
    return sc


def _draw_lines(ax, panel: LinePanel) -> None:
    for c in panel.curves:
        kw: dict[str, Any] = {}  # only what is set: an unset colour follows the style cycle
        if c.color is not None:
            kw["color"] = c.color
        if c.width is not None:
            kw["lw"] = c.width
        if c.marker_size is not None:
            kw["ms"] = c.marker_size
        if c.hollow:
            kw["mfc"] = "none"
        if c.label is not None:
            kw["label"] = c.label
        ax.plot(np.asarray(c.x, float), np.asarray(c.y, float), c.style, **kw)
    for y in panel.hlines:
        ax.axhline(y, color="k", lw=0.8)
    if panel.xlim is not None:
        ax.set_xlim(*panel.xlim)
    if panel.ylim is not None:
        ax.set_ylim(*panel.ylim)
    ax.set_xlabel(panel.xlabel)
    ax.set_ylabel(panel.ylabel)
    ax.set_title(panel.title)
    if panel.grid:
        ax.grid(alpha=0.3)
    if panel.legend and any(c.label is not None for c in panel.curves):
        ax.legend(**({} if panel.legend_size is None else {"fontsize": panel.legend_size}))


def _draw_field(fig, ax, panel: FieldPanel, width_in: float) -> None:
    x = np.asarray(panel.x, float)
    values = np.asarray(panel.values, float)
    vmin, vmax = panel.vmin, panel.vmax
    finite = np.isfinite(values)
    if vmin is None and finite.any():
        vmin = float(values[finite].min())
    if vmax is None and finite.any():
        vmax = float(values[finite].max())
    _scatter(
        fig,
        ax,
        x,
        values,
        panel.label,
        cmap=panel.cmap,
        vmin=vmin,
        vmax=vmax,
        marker=panel.marker,
        width_in=panel.panel_width if panel.panel_width is not None else width_in,
    )
    title = panel.title
    if x.ndim == 2 and x.shape[1] == 3:
        title = f"{title} (projected on x-y)" if title else "projected on x-y"
    ax.set_title(title)


def _render(figure: Figure):
    """The matplotlib figure of ``figure`` (panels side by side)."""
    panels = list(figure.panels)
    if not panels:
        raise ValueError(f"figure {figure.name!r} has no panels")
    # tuple(): a plugin may give the (width, height) as a list
    fig = _figure(cast("tuple[float, float]", tuple(figure.size)))
    axes = [fig.add_subplot()] if len(panels) == 1 else list(fig.subplots(1, len(panels)))
    width_in = float(figure.size[0]) / len(panels) - 1.0
    for ax, panel in zip(axes, panels, strict=True):
        if isinstance(panel, FieldPanel):
            _draw_field(fig, ax, panel, width_in)
        elif isinstance(panel, LinePanel):
            _draw_lines(ax, panel)
        else:
            raise TypeError(f"figure {figure.name!r}: unknown panel {type(panel).__name__}")
    return fig


def draw(figure: Figure, folder: str | Path) -> Path:
    """Render ``figure`` to ``folder/NAME.png``; returns the path."""
    name = str(figure.name)
    if not name or Path(name).name != name or name in (".", ".."):
        raise ValueError(f"figure name {name!r} must be a plain file name")
    return _save(_render(figure), Path(folder) / f"{name}.png")


def comparison(
    xs: np.ndarray,
    ys_sim: np.ndarray,
    ys_ref: np.ndarray | None,
    xlabel: str = "",
    ylabel: str = "",
    title: str = "",
    labels: Sequence[str] = ("SPH", "reference"),
    xs_ref: np.ndarray | None = None,
) -> LinePanel:
    """A simulated profile (hollow markers) against its reference (a black line), as a panel.

    ``ys_ref`` is sampled at ``xs_ref`` when given (e.g. a fine grid for an analytic solution),
    else at ``xs``; ``None`` draws the simulated profile alone.
    """
    xs = np.asarray(xs, float)
    curves = []
    if ys_ref is not None:
        xr = xs if xs_ref is None else np.asarray(xs_ref, float)
        order = np.argsort(xr)
        curves.append(
            Curve(
                xr[order],
                np.asarray(ys_ref, float)[order],
                label=labels[1] if len(labels) > 1 else "reference",
                style="-",
                color="k",
                width=1.2,
                reference=True,
            )
        )
    order = np.argsort(xs)
    curves.append(
        Curve(
            xs[order],
            np.asarray(ys_sim, float)[order],
            label=labels[0] if labels else "SPH",
            style="o",
            color="C0",
            marker_size=4,
            hollow=True,
        )
    )
    return LinePanel(curves, title=title, xlabel=xlabel, ylabel=ylabel, grid=True)


def scatter_field(
    x: np.ndarray,
    values: np.ndarray,
    path: str | Path,
    title: str = "",
    label: str = "",
    cmap: str = "viridis",
) -> Path:
    """Particles at ``x`` (shape (n, dim)) coloured by ``values`` (shape (n,)); one PNG.

    In 1D the field is drawn against x; in 3D the particles are projected on the x-y plane.
    """
    fig = Figure(
        Path(path).stem,
        [FieldPanel(x, values, label=label, title=title, cmap=cmap)],
        size=(5.5, 4.5),
    )
    return _save(_render(fig), path)


def line_compare(
    xs: np.ndarray,
    ys_sim: np.ndarray,
    ys_ref: np.ndarray | None,
    path: str | Path,
    xlabel: str = "",
    ylabel: str = "",
    title: str = "",
    labels: Sequence[str] = ("SPH", "reference"),
    xs_ref: np.ndarray | None = None,
) -> Path:
    """:func:`comparison` drawn to one PNG."""
    panel = comparison(
        xs, ys_sim, ys_ref, xlabel=xlabel, ylabel=ylabel, title=title, labels=labels, xs_ref=xs_ref
    )
    return _save(_render(Figure(Path(path).stem, [panel], size=(5.5, 4.0))), path)


def main_field(particles: Any) -> tuple[str, np.ndarray, str]:
    """(name, values, label) of the field a generic figure is coloured by: pressure for fluids,
    temperature for diffusion, the speed otherwise (density as a last resort)."""
    fields = particles.fields if hasattr(particles, "fields") else particles
    if "p" in fields:
        return "p", np.asarray(fields["p"]), "p [Pa]"
    if "T" in fields:
        return "T", np.asarray(fields["T"]), "T [K]"
    if "v" in fields:
        return "speed", np.linalg.norm(np.asarray(fields["v"]), axis=1), "|v| [m/s]"
    if "rho" in fields:
        return "rho", np.asarray(fields["rho"]), "rho [kg/m^3]"
    return "none", np.zeros(np.asarray(fields["x"]).shape[0]), ""
