r"""Spatial order of particles, for cache locality of the pair loops (numpy only).

A pair loop reads the fields of every neighbour j of row i. When the neighbours of a particle
sit at nearby indices, those reads hit the cache; when they are scattered through the arrays,
each is a miss. Particles built on a lattice start in a good order; a flow that mixes them
loses it (the dam break's rate evaluation at 90,207 particles took 15 ms in lattice order and
42 ms with the fluid shuffled).

Measured on the dam break (docs/performance.md), it did not pay: to T = 3 at 11,892 particles
the run took the same time with and without re-sorting, and at 90,207 particles the rate
evaluation of the state at T = 1 was 11 % slower re-sorted than in the order the run had kept
(the lattice order degrades little in that flow). So it is off by default
(``neighbour_search.reorder = 0``) and there for flows that mix their particles thoroughly; a
random order costs 2.7x.

The order used here is a *column sweep*: the positions are cut into columns one spacing wide
along the longest axis of their bounding box (in 3D, into columns along the two longest
axes), and each column is ordered along the shortest axis. Neighbours in the adjacent columns
then lie in a few contiguous index runs, which the hardware prefetcher streams. A lattice
built column by column is already in this order (a freshly built scene is left as it is), and
that order beat Morton (Z-order) cells of R/2 on the same particles: 1.84 against 2.28 ms at
11,892 particles, 15.3 against 21.1 ms at 90,207.
"""

from __future__ import annotations

import numpy as np

#: the sweep axis is quantised in steps of spacing / QUANTA (order within a column)
QUANTA = 16


def sweep_axes(extent: np.ndarray, previous: tuple[int, ...] | None = None) -> tuple[int, ...]:
    """Axes by decreasing extent (longest first). A previous choice is kept while its first
    axis is at least 0.9 of the longest: a square cloud then does not flip its sweep (and
    move every particle) from one rebuild to the next."""
    axes = tuple(int(a) for a in np.argsort(-extent, kind="stable"))
    if (
        previous is not None
        and len(previous) == len(axes)
        and extent[previous[0]] >= 0.9 * extent[axes[0]]
    ):
        return previous
    return axes


def sweep_keys(x: np.ndarray, spacing: float, axes: tuple[int, ...]) -> np.ndarray:
    """Integer keys whose ascending order is the column sweep of the points ``x`` (n, dim)
    along ``axes`` (columns along all but the last, ordered along the last)."""
    n, dim = x.shape
    lo = x.min(axis=0)
    extent = x.max(axis=0) - lo
    key = np.zeros(n, dtype=np.int64)
    span = 1
    for rank, a in enumerate(axes):
        step = spacing if rank < dim - 1 else spacing / QUANTA
        count = int(extent[a] // step) + 2
        if span * count >= 2**62:  # absurd extents: coarser steps keep the key in int64
            count = max(1, 2**62 // span)
            step = max(float(extent[a]), step) / count * (1 + 1e-12)
        # + 1/2: points of a lattice of this spacing fall mid-cell, never on a cut where
        # rounding would split one lattice column between two cells
        cells = np.minimum(((x[:, a] - lo[a]) / step + 0.5).astype(np.int64), count)
        key = key * count + cells
        span *= count
    return key


class SpatialSorter:
    """Column-sweep order of one moving particle set, re-chosen at every ``every``-th
    neighbour rebuild (:meth:`at_rebuild`)."""

    def __init__(self, spacing: float, every: int = 1):
        self.spacing = float(spacing)
        self.every = max(1, int(every))
        self.axes: tuple[int, ...] | None = None
        self.sorts = 0  # how many times particles were moved
        self.rebuilds = 0  # neighbour rebuilds seen

    def at_rebuild(self, x: np.ndarray) -> np.ndarray | None:
        """Called before each neighbour rebuild: the permutation to apply (:meth:`order`) at
        every ``every``-th, else None. Particles drift out of order slowly (each moves less
        than the skin between rebuilds), and a sort with its permutation of every field
        costs about a fifth of a rebuild: every few rebuilds is enough."""
        self.rebuilds += 1
        return self.order(x) if self.rebuilds % self.every == 0 else None

    def order(self, x: np.ndarray) -> np.ndarray | None:
        """The permutation that puts ``x`` (n, dim) in column-sweep order (``x[order]`` is
        sorted), or None when ``x`` already is (nothing to move).

        A stable sort on keys that are almost sorted (particles move less than a spacing
        between neighbour rebuilds) costs little more than one pass.
        """
        if x.shape[0] < 2 or not self.spacing > 0 or not np.all(np.isfinite(x)):
            return None
        self.axes = sweep_axes(x.max(axis=0) - x.min(axis=0), self.axes)
        key = sweep_keys(x, self.spacing, self.axes)
        if bool(np.all(key[1:] >= key[:-1])):
            return None
        self.sorts += 1
        return np.argsort(key, kind="stable")
