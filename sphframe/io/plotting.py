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
  :func:`comparison` builds the same panel as data;
* :func:`small_multiples` -- several snapshots side by side, to scale, one colour scale (like
  the photographs of a dam break in Martin & Moyce 1952);
* :func:`animate` -- every snapshot as an animated GIF (matplotlib's Pillow writer, no ffmpeg
  needed), and as MP4 as well when ffmpeg is installed.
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
    "Frame",
    "small_multiples",
    "animate",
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
    bar labelled ``label`` (the quantity and its unit: ``"T [K]"``). In 1D the field is drawn
    against x; in 3D the particles are projected on the x-y plane. ``vmin``/``vmax`` default to
    the finite range of ``values``.

    Drawn to scale, as SPH papers draw particles, when ``spacing`` (the particle spacing dx, in
    the units of ``x``) is given: each particle is a disc (``marker="s"``: a square) of
    diameter ``spacing`` in data units, so that a lattice tiles exactly whatever the figure's
    size; ``walls`` (positions, shape (m, dim)) are drawn in grey the same way; the axes are
    fitted to the particles and walls (the tank) with equal scales, the figure's height is set
    from that aspect, and the colour bar is as tall as the axes. Without ``spacing`` markers
    are sized to roughly tile a lattice over ``panel_width`` inches (default: the figure's width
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
    spacing: float | None = None
    walls: Any = None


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


#: the grey of wall (fixed) particles in a to-scale figure
WALL_GREY = "0.6"


def _wall_tiles(walls: Any, spacing: float, marker: str, ax: Any):
    """The fixed particles ``walls`` as grey tiles for ``ax``, or None where there are none."""
    if walls is None or not len(walls):
        return None
    w = np.asarray(walls, float)
    return _tiles(w, spacing, marker, ax.transData, facecolors=WALL_GREY, linewidths=0)


def _tiles(x: np.ndarray, spacing: float, marker: str, offset_transform, **kw):
    """One disc (``marker="s"``: square) of diameter ``spacing`` in data units per particle."""
    from matplotlib.collections import EllipseCollection, PolyCollection

    if marker == "s":
        half = 0.5 * spacing
        corners = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
        return PolyCollection(x[:, None, :2] + corners[None], **kw)
    d = np.full(len(x), spacing)
    return EllipseCollection(
        d,
        d,
        np.zeros(len(x)),
        units="xy",
        offsets=x[:, :2],
        offset_transform=offset_transform,
        **kw,
    )


def _to_scale(fig, ax, panel: FieldPanel, x: np.ndarray, values: np.ndarray, vmin, vmax):
    """The particles (and walls) of ``panel`` to scale; the colour bar as tall as the axes."""
    from matplotlib.colors import Normalize

    assert panel.spacing is not None
    dx = float(panel.spacing)
    walls = None if panel.walls is None else np.asarray(panel.walls, float).reshape(-1, x.shape[1])
    wall_tiles = _wall_tiles(walls, dx, panel.marker, ax)
    if wall_tiles is not None:
        ax.add_collection(wall_tiles)
    tiles = _tiles(x, dx, panel.marker, ax.transData, cmap=panel.cmap, linewidths=0)
    tiles.set_array(values)
    tiles.set_norm(Normalize(vmin=vmin, vmax=vmax))
    ax.add_collection(tiles)
    lo, hi = _extent(panel)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    # an inset in axes coordinates follows the axes' box after the equal aspect is applied,
    # so the bar is exactly as tall as the plot
    cax = ax.inset_axes((1.03, 0.0, 0.04, 1.0))
    fig.colorbar(tiles, cax=cax, label=panel.label)


def _extent(panel: FieldPanel) -> tuple[np.ndarray, np.ndarray]:
    """The box (lo, hi) of the particles and walls of a to-scale panel, half a spacing out."""
    x = np.asarray(panel.x, float)
    x = x.reshape(len(x), -1)[:, :2]
    if panel.walls is not None and len(panel.walls):
        w = np.asarray(panel.walls, float)
        x = np.concatenate([x, w.reshape(len(w), -1)[:, :2]])
    half = 0.5 * float(panel.spacing or 0.0)
    return x.min(axis=0) - half, x.max(axis=0) + half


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
    if panel.spacing is not None and x.ndim == 2 and x.shape[1] >= 2 and len(x):
        _to_scale(fig, ax, panel, x, values, vmin, vmax)
        title = panel.title
        if x.shape[1] == 3:
            title = f"{title} (projected on x-y)" if title else "projected on x-y"
        ax.set_title(title)
        return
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
    size = cast("tuple[float, float]", tuple(figure.size))
    fig = _figure(_fitted_size(size, panels))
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


def _fitted_size(size: tuple[float, float], panels: Sequence[Panel]) -> tuple[float, float]:
    """A row of to-scale field panels gets the height its data's aspect needs at the figure's
    width (no empty canvas around a flat tank); any other figure keeps its size."""
    scaled = [p for p in panels if isinstance(p, FieldPanel) and p.spacing is not None]
    if not scaled or len(scaled) != len(panels):
        return size
    aspects = []
    for p in scaled:
        lo, hi = _extent(p)
        span = hi - lo
        if span.size < 2 or span[0] <= 0:
            return size
        aspects.append(float(span[1] / span[0]))
    width = float(size[0])
    # per panel: the axes take what the labels (~0.9 in) and the colour bar (~1.1 in) leave
    axes_w = width / len(panels) - 2.0
    height = max(axes_w, 0.5) * max(aspects) + 1.0  # a title and the x label
    # a tall domain (a channel across its width) keeps a page-sized figure: the axes narrow
    return width, float(np.clip(height, 1.6, 1.1 * width))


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
    spacing: float | None = None,
    walls: np.ndarray | None = None,
) -> Path:
    """Particles at ``x`` (shape (n, dim)) coloured by ``values`` (shape (n,)); one PNG.

    In 1D the field is drawn against x; in 3D the particles are projected on the x-y plane.
    With ``spacing`` (dx) the particles are drawn to scale and ``walls`` in grey
    (:class:`FieldPanel`).
    """
    fig = Figure(
        Path(path).stem,
        [FieldPanel(x, values, label=label, title=title, cmap=cmap, spacing=spacing, walls=walls)],
        size=(6.5, 4.5),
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


# ---- several times: small multiples and an animation -----------------------------------------
@dataclass(frozen=True, eq=False)
class Frame:
    """One snapshot to draw: the moving particles ``x`` coloured by ``values`` at time ``t``,
    the fixed ones (``walls``) in grey."""

    t: float
    x: Any
    values: Any
    walls: Any = None


def _shared_range(frames: Sequence[Frame]) -> tuple[float, float]:
    """One colour scale for every frame: the 1st to 99th percentile of all their values (a
    pressure spike at one particle does not wash the others out)."""
    vals = np.concatenate([np.asarray(f.values, float).ravel() for f in frames])
    vals = vals[np.isfinite(vals)]
    if not vals.size:
        return 0.0, 1.0
    lo, hi = (float(v) for v in np.percentile(vals, [1.0, 99.0]))
    return (lo, hi) if hi > lo else (lo - 0.5, lo + 0.5)


def _frame_panel(frame: Frame, label: str, spacing: float, vmin: float, vmax: float, title: str):
    x = np.asarray(frame.x, float)
    walls = None if frame.walls is None else np.asarray(frame.walls, float)
    return FieldPanel(
        x[:, :2],
        frame.values,
        label,
        title,
        vmin=vmin,
        vmax=vmax,
        spacing=spacing,
        walls=None if walls is None else walls[:, :2],
    )


def small_multiples(
    frames: Sequence[Frame],
    path: str | Path,
    label: str,
    spacing: float,
    title: str = "",
    columns: int | None = None,
    width: float = 11.0,
) -> Path:
    """``frames`` side by side (``columns`` a row; default: up to 3), each to scale with its
    walls, under one colour scale and one colour bar as tall as the grid; one PNG."""
    from matplotlib.colors import Normalize

    if not frames:
        raise ValueError("small_multiples: no frames")
    vmin, vmax = _shared_range(frames)
    cols = max(1, min(columns or 3, len(frames)))
    rows = -(-len(frames) // cols)
    panels = [_frame_panel(f, label, spacing, vmin, vmax, f"t = {f.t:.4g} s") for f in frames]
    lo, hi = _extent(panels[0])
    for p in panels[1:]:  # one box for all: the tank does not move, the fluid does
        a, b = _extent(p)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0])) if hi[0] > lo[0] else 1.0
    axes_w = (width - 1.4) / cols - 0.5
    height = rows * (axes_w * aspect + 0.6) + (0.5 if title else 0.2)
    fig = _figure((width, float(np.clip(height, 2.0, 4 * width))))
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False))
    tiles = None
    for ax, panel, frame in zip(axes.ravel(), panels, frames, strict=False):
        x = np.asarray(panel.x, float)
        wall_tiles = _wall_tiles(panel.walls, spacing, "o", ax)
        if wall_tiles is not None:
            ax.add_collection(wall_tiles)
        tiles = _tiles(x, spacing, "o", ax.transData, cmap=panel.cmap, linewidths=0)
        tiles.set_array(np.asarray(frame.values, float))
        tiles.set_norm(Normalize(vmin=vmin, vmax=vmax))
        ax.add_collection(tiles)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(panel.title, fontsize=9)
    for ax in axes.ravel()[len(frames) :]:
        ax.set_axis_off()
    for ax in axes[-1]:
        ax.set_xlabel("x [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("y [m]")
    assert tiles is not None
    fig.colorbar(tiles, ax=list(axes.ravel()), label=label, extend="both")
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def animate(
    frames: Sequence[Frame],
    path: str | Path,
    label: str,
    spacing: float,
    title: str = "",
    fps: int = 4,
    mp4: bool | None = None,
) -> list[Path]:
    """Every frame in turn, to scale under one colour scale, as ``path`` with the suffix
    ``.gif`` (matplotlib's Pillow writer: no ffmpeg needed) and, when ffmpeg is installed
    (``mp4=None``: whenever matplotlib finds it), as ``.mp4`` too. Returns the files written."""
    from matplotlib.animation import FFMpegWriter, PillowWriter, writers
    from matplotlib.colors import Normalize

    if not frames:
        raise ValueError("animate: no frames")
    vmin, vmax = _shared_range(frames)
    panels = [_frame_panel(f, label, spacing, vmin, vmax, "") for f in frames]
    lo, hi = _extent(panels[0])
    for p in panels[1:]:
        a, b = _extent(p)
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    size = _fitted_size((8.0, 4.0), [FieldPanel(np.stack([lo, hi]), [0, 0], spacing=1e-12)])
    fig = _figure(size)
    ax = fig.add_subplot()
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    from matplotlib.cm import ScalarMappable

    norm = Normalize(vmin=vmin, vmax=vmax)
    cax = ax.inset_axes((1.03, 0.0, 0.04, 1.0))
    fig.colorbar(ScalarMappable(norm=norm, cmap=panels[0].cmap), cax=cax, label=label)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    targets: list[tuple[Path, Any]] = [(path.with_suffix(".gif"), PillowWriter(fps=fps))]
    if mp4 or (mp4 is None and writers.is_available("ffmpeg")):
        targets.append((path.with_suffix(".mp4"), FFMpegWriter(fps=fps)))
    written = []
    for target, writer in targets:
        with writer.saving(fig, str(target), dpi=fig.dpi):
            for panel, frame in zip(panels, frames, strict=True):
                wall_tiles = _wall_tiles(panel.walls, spacing, "o", ax)
                drawn = [] if wall_tiles is None else [wall_tiles]
                tiles = _tiles(
                    np.asarray(panel.x, float),
                    spacing,
                    "o",
                    ax.transData,
                    cmap=panel.cmap,
                    norm=norm,
                    linewidths=0,
                )
                tiles.set_array(np.asarray(frame.values, float))
                drawn.append(tiles)
                for c in drawn:
                    ax.add_collection(c)
                ax.set_title(f"{title}{', ' if title else ''}t = {frame.t:.4g} s")
                writer.grab_frame()
                for c in drawn:
                    c.remove()
        written.append(target)
    return written
