r"""Cell-list (linked-cell) neighbour search, O(N), built in parallel with numba.

Space is cut into a grid of cells no smaller than r / R along every axis (R =
:data:`._cells.REACH`, 2), so the neighbours of a particle lie within R cells of its own along
each axis. Along a periodic axis the grid covers the box ``[lo, lo + L)`` with
:math:`\lfloor R L / r \rfloor` cells and the neighbouring cells wrap around; along the others
it covers the particles' bounding box. The total number of cells is capped at
:data:`CELLS_PER_PARTICLE` N (and at least 64) by enlarging the cells, so that a sparse cloud
with a small radius does not allocate a huge grid.

Particles are counting-sorted by cell in parallel and the CSR list is filled in two parallel
passes (count, then fill), gathering per particle; see :mod:`._cells` for the stages.
Hockney, R.W. & Eastwood, J.W. (1988), *Computer simulation using particles*, IOP, §8-4.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import PrivateAttr

from sphframe.compile.jit import PAIRS_PER_ROW, runs_serial
from sphframe.data.neighbours import NeighbourList
from sphframe.interfaces import NeighbourSearch

from ._common import prepare, trivial

#: cells are made this much (relatively) larger than r / REACH, so that a pair at distance
#: exactly r is never put more than REACH cells apart by the rounding of ``(x - origin) / size``
CELL_MARGIN = 1e-9
#: the most cells per particle: half-radius cells hold 2 to 4 particles where the fluid is
#: (2D and 3D lattices at h = 1.3 dx), and the bounding box of a dam break is mostly air
CELLS_PER_PARTICLE = 4
#: the largest padded table (entries of 4 bytes) of the one-pass build, 64 MB: up to about
#: 4 x 10^5 particles in 2D (2 x 10^5 in 3D); larger sets count and then fill, so that the
#: table never adds to the memory per particle of the largest runs
TABLE_MAX = 2**24


def grid(
    n: int,
    xmin: np.ndarray,
    xmax: np.ndarray,
    radius: float,
    per: np.ndarray,
    lo: np.ndarray,
    reach: int = 1,
):
    """Cell geometry padded to 3 axes, ``(origin, size, ncell, periodic)``, for n particles
    whose bounding box is ``[xmin, xmax]``, searched ``reach`` cells along each axis.

    ``size[k] >= radius * (1 + CELL_MARGIN) / reach`` on every used axis; unused axes have one
    cell.
    """
    dim = xmin.shape[0]
    periodic = per > 0.0
    lower = np.where(periodic, lo, xmin)
    extent = np.where(periodic, per, xmax - lower)
    cap = max(64, CELLS_PER_PARTICLE * n)
    cell = radius * (1.0 + CELL_MARGIN) / reach
    if cell <= 0.0:  # r = 0: only coincident points are neighbours; any cell size works
        cell = max(float(extent.max()), 1.0) / cap ** (1.0 / dim)

    def counts(c: float) -> np.ndarray:
        with np.errstate(divide="ignore", over="ignore"):
            return np.maximum(1, np.floor(np.minimum(extent / c, 2.0**40))).astype(np.int64)

    while math.prod(counts(cell).tolist()) > cap:
        cell *= 1.25
    ncell = counts(cell)
    size = np.where(extent > 0.0, extent / ncell, 1.0)
    pad = 3 - dim
    return (
        np.concatenate([lower, np.zeros(pad)]),
        np.concatenate([size, np.ones(pad)]),
        np.concatenate([ncell, np.ones(pad, dtype=np.int64)]),
        np.concatenate([periodic, np.zeros(pad, dtype=bool)]),
    )


class CellList(NeighbourSearch):
    """Cell-list search, O(N): parallel counting sort into cells of size >= r / 2, CSR filled in
    one pass once a build has sized the rows (two passes the first time).

    Contract: row i of the returned CSR list holds every j (i included) with minimum-image
    squared distance <= radius^2, computed exactly as :class:`AllPairs` computes it, so the two
    agree pair for pair. Works in 1D, 2D and 3D, with any mix of periodic and open directions;
    open directions use the particles' bounding box. Rows are in cell-traversal order.
    """

    kind: Literal["cell_list"] = "cell_list"
    #: row capacity for the one-pass build, from the previous build (0: count, then fill)
    _row_cap: int = PrivateAttr(0)

    def build(self, x, radius, period=None, lo=None) -> NeighbourList:
        x, radius, per, lo = prepare(x, radius, period, lo)
        n = x.shape[0]
        if n <= 1:
            return trivial(n, radius, per)
        import numba

        from . import _cells

        nthreads = numba.get_num_threads()
        # all stages threaded, or all serial: waking the thread pool for each of them costs more
        # than the work of a small set, and much more on a busy machine. A particle's search
        # (the candidates in its neighbouring cells) costs about a pair-loop row.
        serial = nthreads == 1 or runs_serial(n, n * PAIRS_PER_ROW)
        k = _cells.serial if serial else _cells.parallel
        xmin, xmax = k.bounds(x, nthreads)
        origin, size, ncell, periodic = grid(n, xmin, xmax, radius, per, lo, _cells.REACH)
        cid = k.cell_ids(x, origin, size, ncell, periodic)
        order, start = k.counting_sort(cid, int(np.prod(ncell)), nthreads)
        xs = k.gather_rows(x, order)
        r2max = radius * radius
        cap = self._row_cap
        table = None
        if cap:
            counts, table = k.count_fill_capped(
                xs, order, cid, start, ncell, periodic, per, r2max, cap
            )
        else:
            counts = k.count_rows(xs, order, cid, start, ncell, periodic, per, r2max)
        offsets = k.prefix_offsets(counts)
        most = int(counts.max())
        if table is not None and most <= cap:
            indices = k.compress_rows(table, offsets)
        else:  # no table, or a row outgrew it: fill the list in a second pass
            indices = k.fill_rows(xs, order, cid, start, ncell, periodic, per, r2max, offsets)
        # the next build of a set of this size fills a padded table in one pass when its rows
        # fit: a quarter more than the fullest row now (rebuilds of a moving set change little)
        cap = int(1.25 * most) + 4
        self._row_cap = cap if n * cap <= TABLE_MAX and n < 2**31 else 0
        return NeighbourList(offsets, indices, radius, per)
