r"""Where a case's particles go: the lattice points of each fluid region, wall and obstacle
(:func:`layout`), numpy and scipy only.

**Walls and obstacles.** A solid part covers a set of lattice points (its *solid*,
:meth:`~.models.Part.covers`). Its wall particles are the points of its solid within
``layers`` cells (Chebyshev distance, so a tank's corners are filled) of a point the fluid may
reach: a point of the domain that no solid covers. That gives every fluid particle next to
a wall a full kernel support of wall particles when ``layers`` =
:math:`\lceil\kappa h/\Delta x\rceil` (:func:`sphframe_plugins.scenes._lattice.wall_layers`),
the fixed wall particles that the generalised wall boundary of Adami, Hu & Adams (2012, J.
Comput. Phys. 231, 7057) extrapolates its pressure onto. That boundary needs no wall normals
(it extrapolates from the fluid through the kernel), so a case computes none. A point two
solids cover belongs to the first in the list; each part's particles are contiguous in the
wall group, in the order of the parts.

For an open tank (``wall_box`` open at the top) whose inside is :math:`[0, n_x\Delta x]\times
[0, n_y\Delta x]` these are exactly the points of :func:`sphframe_plugins.scenes._tank.
tank_walls` (the tests compare the two), listed in lattice order instead of that function's.

**Fluid.** A fluid region covers its lattice points in the domain, less the points an
earlier region took, less any solid: an obstacle's silently (fluid is not filled where a solid
is), a wall's only with ``remove_overlap`` (otherwise the case is refused, :mod:`.validate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .fill import Lattice


@dataclass
class Layout:
    """The lattice and, per part (by index in the case's list), the points it holds."""

    lattice: Lattice
    points: np.ndarray
    in_domain: np.ndarray
    solid: np.ndarray  #: covered by any wall or obstacle
    fluid: dict[int, np.ndarray] = field(default_factory=dict)  #: per fluid region: its points
    overlap: dict[int, int] = field(default_factory=dict)  #: wall points each region lost
    wall: dict[int, np.ndarray] = field(default_factory=dict)  #: per solid part: its particles
    covered: dict[int, np.ndarray] = field(default_factory=dict)  #: per part: all it covers


def layout(scene, layers: int) -> Layout:
    """Every part's lattice points for walls ``layers`` cells thick (see the module
    docstring)."""
    from scipy import ndimage

    lat = Lattice.make(
        scene.domain.lo, scene.domain.hi, scene.dx, layers + 1, periodic=tuple(scene.periodic)
    )
    x = lat.points()
    dom = lat.in_domain()
    band = layers * scene.dx
    out = Layout(lat, x, dom, np.zeros(len(x), dtype=bool))
    solids = [(k, p) for k, p in enumerate(scene.geometry) if p.role != "fluid"]
    for k, part in solids:
        out.covered[k] = part.covers(x, band)
        out.solid |= out.covered[k]
    walls = np.zeros(len(x), dtype=bool)
    for k, part in solids:
        if part.role == "wall":
            walls |= out.covered[k]
    taken = np.zeros(len(x), dtype=bool)
    for k, part in enumerate(scene.geometry):
        if part.role != "fluid":
            continue
        m = part.covers(x, band) & dom
        out.covered[k] = m.copy()
        m &= ~taken
        m &= ~(out.solid & ~walls)  # obstacles: not filled where a solid is
        out.overlap[k] = int((m & walls).sum())
        m &= ~walls
        out.fluid[k] = m
        taken |= m
    reach = (~out.solid & dom).reshape(lat.shape)
    modes = ["wrap" if k in scene.periodic else "constant" for k in range(len(lat.shape))]
    near = (
        ndimage.maximum_filter(reach.astype(np.uint8), size=2 * layers + 1, mode=modes, cval=0)
        .ravel()
        .astype(bool)
    )
    claimed = np.zeros(len(x), dtype=bool)
    for k, _ in solids:
        m = out.covered[k] & near & ~claimed
        out.wall[k] = m
        claimed |= m
    return out


def leaks(scene, lay: Layout) -> dict[int, list[str]]:
    r"""Per fluid region, the sides of the domain through which its fluid can flow out: a
    path of lattice points no solid covers (face neighbours) from the region to a point
    beyond a side of the domain that is neither along a periodic axis nor the side gravity
    points away from (an open top holds its fluid in; the space above the domain is an
    exit, not a path)."""
    from scipy import ndimage

    lat = lay.lattice
    g = np.asarray(scene.gravity_vector(), dtype=float)
    up = None
    if np.any(g != 0):
        ax = int(np.argmax(np.abs(g)))
        up = (ax, 1 if g[ax] < 0 else -1)
    idx = [lat.index(k) for k in range(len(lat.shape))]
    beyond_up = np.zeros(len(lay.points), dtype=bool)
    if up is not None:
        ax, sign = up
        beyond_up = idx[ax] >= lat.cells[ax] if sign > 0 else idx[ax] < 0
    # the space above the domain is an exit, not a path (fluid does not flow over a wall
    # whose top is the domain's top and down its other side)
    labels, _ = ndimage.label((~lay.solid & ~beyond_up).reshape(lat.shape))
    labels = labels.ravel()
    out: dict[int, list[str]] = {}
    for k, m in lay.fluid.items():
        mine = np.unique(labels[m])
        mine = mine[mine > 0]
        if not mine.size:
            continue
        reached = np.isin(labels, mine) & ~beyond_up
        sides = []
        for ax in range(len(lat.shape)):
            if ax in scene.periodic:
                continue
            name = "xyz"[ax]
            if (reached & (idx[ax] < 0)).any():
                sides.append(f"{name}-")
            if (reached & (idx[ax] >= lat.cells[ax])).any():
                sides.append(f"{name}+")
        if sides:
            out[k] = sides
    return out
