"""``sphframe preview``: a scene's initial particles coloured by part, drawn to a PNG without
running anything.

The particles are the ones a run starts from (the scene's ``build`` with the config's kernel
and equation of state). A scene that names its parts gives each particle's part through
``part_labels(particles) -> (label per particle, names)`` (the ``case`` scene does); any
other scene is coloured by particle group (fluid, wall, ...). In 3D two slices one
particle layer thick are drawn side by side: x-y through the middle of the depth (side
view) and x-z through the middle height of the first group, the fluid (plan).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np


def initial_particles(cfg: Any):
    """The particle set the run of ``cfg`` starts from (built, not run)."""
    from sphframe.interfaces import EquationOfState
    from sphframe.interfaces.context import BuildContext

    eos = next((e for e in getattr(cfg, "equations", []) if isinstance(e, EquationOfState)), None)
    return cfg.scene.build(BuildContext.for_scene(cfg.scene, cfg.kernel, eos))


def labels(scene: Any, particles: Any) -> tuple[np.ndarray, list[str]]:
    """Per particle, the index of its part in the returned names (by group by default)."""
    named = getattr(scene, "part_labels", None)
    if callable(named):
        return named(particles)
    out = np.zeros(particles.n, dtype=int)
    names = []
    for i, (g, s) in enumerate(particles.groups.items()):
        out[s] = i
        names.append(g)
    return out, names


def lattice_slice(x: np.ndarray, axis: int, at: float, spacing: float) -> tuple[np.ndarray, float]:
    """The particles of the lattice layer along ``axis`` nearest to ``at`` (within half a
    spacing of it), and that layer's coordinate: a 3D view through the middle of a tank, where
    a projection would show only its side walls. One layer, also where two straddle ``at``
    (the first of the two nearest). Used by ``sphframe preview``, the TUI's preview and the
    3D scenes' figures."""
    if not len(x):
        return np.zeros(0, dtype=bool), float(at)
    layer = float(x[np.argmin(np.abs(x[:, axis] - at)), axis])
    return np.abs(x[:, axis] - layer) <= 0.5 * spacing * (1 + 1e-9), layer


def draw_preview(cfg: Any, path: str | Path) -> tuple[Path, dict[str, int]]:
    """Draw the initial particles of ``cfg`` coloured by part to ``path`` (PNG); returns the
    path and the particle count of each part."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    particles = initial_particles(cfg)
    lab, names = labels(cfg.scene, particles)
    x = particles["x"]
    dim = x.shape[1]
    spacing = float(cfg.scene.spacing())
    views = [(0, 1)] if dim == 2 else [(0, 1), (0, 2)]
    cuts = [np.ones(len(x), dtype=bool)]
    titles = [""]
    if dim == 3:
        # a side view through the middle of the depth, a plan through the middle of the fluid
        # (a projection would show only the tank's side walls)
        fluid = particles.group(next(iter(particles.groups)))
        mid_z = 0.5 * (float(x[:, 2].min()) + float(x[:, 2].max()))
        mid_y = float(np.median(x[fluid, 1])) if fluid.stop > fluid.start else mid_z
        cuts, titles = [], []
        for axis, at in ((2, mid_z), (1, mid_y)):
            cut, layer = lattice_slice(x, axis, at, spacing)
            cuts.append(cut)
            titles.append(
                f"{'side view' if axis == 2 else 'plan'}: slice {'xyz'[axis]} = {layer:.4g} m"
            )
    fig = Figure(figsize=(6.5 * len(views), 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    for v, (a, b) in enumerate(views):
        ax = fig.add_subplot(1, len(views), v + 1)
        span = max(float(np.ptp(x[:, a])) if len(x) else 1.0, spacing)
        # a marker about one spacing wide: points^2 from the axes' width in points
        size = max(0.5, (5.5 * 72 * spacing / span) ** 2 * 0.6)
        for i, name in enumerate(names):
            m = (lab == i) & cuts[v]
            if m.any():
                ax.scatter(
                    x[m, a], x[m, b], s=size, label=f"{name} ({int((lab == i).sum()):,})", lw=0
                )
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[a] + " [m]")
        ax.set_ylabel("xyz"[b] + " [m]")
        ax.set_title(titles[v])
        if v == 0:
            ax.legend(fontsize=8, markerscale=6.0 / size**0.5, loc="best")
    fig.suptitle(f"{cfg.scene.kind}: {particles.n:,} particles, dx = {spacing:g} m")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # drawn to a temporary sibling and renamed into place: a full disk leaves no half a PNG
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        fig.savefig(tmp, dpi=110, format="png")
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    counts = {name: int((lab == i).sum()) for i, name in enumerate(names)}
    return path, counts
