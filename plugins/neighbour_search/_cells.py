r"""Compiled kernels of the cell-list search (imports numba; loaded by ``CellList.build``).

The build has three parallel stages, none with a Python call per particle:

1. :func:`bounds` — the bounding box (for the open directions); :func:`cell_ids` — the
   linear cell index of every particle;
2. :func:`counting_sort` — a parallel counting sort of the particles by cell: each thread
   histograms its own contiguous chunk of particles, an exclusive scan over (cell, chunk) gives
   every chunk its slots inside every cell, then each thread places its chunk (stable, so the
   order within a cell is the input order);
3. :func:`count_rows` then :func:`fill_rows` — two passes over the occupied cells with the same
   loop: the first counts the neighbours of each particle, the offsets follow by a prefix sum,
   the second writes the indices. When the previous build of the same search says how many
   neighbours a row can have, :func:`count_fill_capped` does both in one pass into a padded
   table, which :func:`compress_rows` packs (a row that overflows the table sends the build
   back to the two passes). Both gather per particle, so no two threads write the same
   row. Positions are read from a copy sorted by cell, so the candidates of a cell lie together
   in memory.

Each stage is a :func:`sphframe.compile.jit.sized_loop`, compiled with threads
(:data:`parallel`) and serially (:data:`serial`, used for small sets).

The grid is padded to three axes (unused ones have one cell). A particle's candidates are the
cells within :data:`REACH` of its own along each axis; along x they are one run of sorted slots,
tested in one loop. Along a periodic axis the neighbouring cells wrap around; with fewer than
``2 REACH + 1`` cells the wrapped neighbours would repeat a cell, so then every cell of that
axis is visited exactly once.

Distances are the minimum-image ones of :func:`sphframe.ops.pairs.min_image`, summed over
k = 0, 1, 2 and compared with ``r2max = r * r``: bit for bit what the all-pairs reference does.
"""

import types

import numba
import numpy as np
from numba import prange

from sphframe.compile.jit import sized_loop
from sphframe.ops.pairs import min_image

#: cells are at least r / REACH wide along every used axis, and a particle's neighbours lie
#: within REACH cells of its own along each axis. Half-radius cells (REACH = 2) test
#: (5/2)^d r^d of candidates' space instead of 3^d r^d with cells of r: 31 % fewer distance
#: tests in 2D, 42 % fewer in 3D
REACH = 2


@sized_loop()
def bounds(x, nthreads):
    """Per-axis minimum and maximum of the positions (one chunk of rows per thread)."""
    n, dim = x.shape
    nchunks = max(1, min(nthreads, n // 4096 + 1))
    chunk = (n + nchunks - 1) // nchunks
    lo = np.empty((nchunks, dim))
    hi = np.empty((nchunks, dim))
    for t in prange(nchunks):
        for k in range(dim):
            lo[t, k] = np.inf
            hi[t, k] = -np.inf
        for i in range(t * chunk, min(n, (t + 1) * chunk)):
            for k in range(dim):
                v = x[i, k]
                if v < lo[t, k]:
                    lo[t, k] = v
                if v > hi[t, k]:
                    hi[t, k] = v
    out_lo = np.empty(dim)
    out_hi = np.empty(dim)
    for k in range(dim):
        out_lo[k] = lo[:, k].min()
        out_hi[k] = hi[:, k].max()
    return out_lo, out_hi


@sized_loop()
def cell_ids(x, origin, size, ncell, periodic):
    """Linear cell index ``cx + nx (cy + ny cz)`` of every particle.

    Along a non-periodic axis the index is clamped into the grid (the last cell is closed);
    along a periodic one it is wrapped, so coordinates a rounding error outside the box land
    in the cell at the other end, which is a neighbour of the one they touch.
    """
    n, dim = x.shape
    out = np.empty(n, dtype=np.int64)
    for i in prange(n):
        lin = 0
        stride = 1
        for k in range(dim):
            nk = ncell[k]
            f = np.floor((x[i, k] - origin[k]) / size[k])
            if periodic[k]:
                f -= nk * np.floor(f / nk)
            c = 0
            if f >= nk - 1:
                c = nk - 1
            elif f > 0.0:
                c = np.int64(f)
            lin += c * stride
            stride *= nk
        out[i] = lin
    return out


@sized_loop()
def counting_sort(cid, ncells, nthreads):
    """Stable parallel counting sort by cell: ``order`` (particle at each sorted slot) and
    ``start`` (n_cells + 1; cell c holds slots ``start[c]:start[c + 1]``). The particles are
    cut into one chunk per thread (``nthreads``, at most one per 4096 particles)."""
    n = cid.shape[0]
    nchunks = max(1, min(nthreads, n // 4096 + 1))
    chunk = (n + nchunks - 1) // nchunks
    slot = np.zeros((nchunks, ncells), dtype=np.int64)
    for t in prange(nchunks):
        for i in range(t * chunk, min(n, (t + 1) * chunk)):
            slot[t, cid[i]] += 1
    count = np.empty(ncells, dtype=np.int64)
    for c in prange(ncells):  # counts -> offsets of each chunk inside the cell
        s = 0
        for t in range(nchunks):
            v = slot[t, c]
            slot[t, c] = s
            s += v
        count[c] = s
    start = np.empty(ncells + 1, dtype=np.int64)
    start[0] = 0
    for c in range(ncells):  # serial scan over cells (n / particles-per-cell steps)
        start[c + 1] = start[c] + count[c]
    for c in prange(ncells):
        for t in range(nchunks):
            slot[t, c] += start[c]
    order = np.empty(n, dtype=np.int64)
    for t in prange(nchunks):
        for i in range(t * chunk, min(n, (t + 1) * chunk)):
            c = cid[i]
            order[slot[t, c]] = i
            slot[t, c] += 1
    return order, start


@sized_loop()
def gather_rows(x, order):
    """``x[order]``, in parallel."""
    n, dim = x.shape
    out = np.empty((n, dim))
    for p in prange(n):
        for k in range(dim):
            out[p, k] = x[order[p], k]
    return out


@numba.njit(cache=True, inline="always")
def _wrap(c, d, n, periodic):
    """Index of the neighbour cell ``c + d`` along one axis, or -1 if there is none (or it
    is visited at another offset: with fewer than ``2 REACH + 1`` periodic cells only the n
    offsets ``-((n - 1) // 2) .. n // 2`` are used, one for each cell)."""
    cc = c + d
    if periodic:
        if n < 2 * REACH + 1:
            if d < -((n - 1) // 2) or d > n // 2:
                return -1
            return cc % n
        if cc < 0:
            return cc + n
        if cc >= n:
            return cc - n
        return cc
    if cc < 0 or cc >= n:
        return -1
    return cc


@numba.njit(cache=True, inline="always")
def _dist2(xs, p, q, period):
    r2 = 0.0
    for k in range(xs.shape[1]):
        d = min_image(xs[p, k] - xs[q, k], period[k])
        r2 += d * d
    return r2


@numba.njit(cache=True, inline="always")
def _take(xs, order, p, q0, q1, period, r2max, out, w, limit):
    """Test the slots q0..q1-1 against the particle in slot p; write ``order[q]`` of each one
    within the radius at ``out[w]`` while ``w < limit``, and advance w (returned).

    Without a branch on the test: half the candidates of half-radius cells lie within the
    radius, a coin toss the processor cannot predict. Every candidate is written at ``out[w]``
    and w advances only for one within the radius, so the next one overwrites a rejected one
    (a row ends with its last accepted entry; the padded table's slack may hold a rejected
    one, beyond the count). Open 2D and 3D boxes have their distance written out (no loop of
    unknown length, no minimum image per component); the sums are the same as
    :func:`_dist2`'s, and :class:`AllPairs`'s, bit for bit."""
    dim = xs.shape[1]
    open_box = True
    for k in range(dim):
        open_box = open_box and not period[k] > 0.0
    if open_box and dim == 2:
        a0, a1 = xs[p, 0], xs[p, 1]
        for q in range(q0, q1):
            d0 = a0 - xs[q, 0]
            d1 = a1 - xs[q, 1]
            r2 = 0.0 + d0 * d0
            r2 += d1 * d1
            if w < limit:
                out[w] = order[q]
            w += r2 <= r2max
        return w
    if open_box and dim == 3:
        a0, a1, a2 = xs[p, 0], xs[p, 1], xs[p, 2]
        for q in range(q0, q1):
            d0 = a0 - xs[q, 0]
            d1 = a1 - xs[q, 1]
            d2 = a2 - xs[q, 2]
            r2 = 0.0 + d0 * d0
            r2 += d1 * d1
            r2 += d2 * d2
            if w < limit:
                out[w] = order[q]
            w += r2 <= r2max
        return w
    for q in range(q0, q1):
        inside = _dist2(xs, p, q, period) <= r2max
        if w < limit:
            out[w] = order[q]
        w += inside
    return w


@numba.njit(cache=True, inline="always")
def _scan(xs, order, start, c, p, ncell, periodic, period, r2max, out, w, limit):
    """Visit the neighbour cells of cell c (``REACH`` cells along each axis) for the particle
    in slot p and every slot q there within the radius: write ``order[q]`` at ``out[w]`` while
    ``w < limit`` and advance w. Returns the advanced w: with ``limit = w`` (nothing written)
    the count, with a padded row and ``limit`` its length the count of a row that may have
    overflowed it.

    Cells that follow each other along x follow each other in the sorted slots, so the cells
    of one (y, z) row are one run of slots, tested in one loop; only a periodic x row that
    wraps around (a cell within ``REACH`` of an end) is visited cell by cell."""
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    cx = c % nx
    cy = (c // nx) % ny
    cz = c // (nx * ny)
    px = periodic[0]
    one_run = not px or (nx >= 2 * REACH + 1 and REACH <= cx < nx - REACH)
    x0 = max(cx - REACH, 0) if not px else cx - REACH
    x1 = min(cx + REACH, nx - 1) if not px else cx + REACH
    for dz in range(-REACH, REACH + 1):
        z = _wrap(cz, dz, nz, periodic[2])
        if z < 0:
            continue
        for dy in range(-REACH, REACH + 1):
            y = _wrap(cy, dy, ny, periodic[1])
            if y < 0:
                continue
            base = nx * (y + ny * z)
            if one_run:
                w = _take(
                    xs,
                    order,
                    p,
                    start[base + x0],
                    start[base + x1 + 1],
                    period,
                    r2max,
                    out,
                    w,
                    limit,
                )
                continue
            for dx in range(-REACH, REACH + 1):
                xq = _wrap(cx, dx, nx, px)
                if xq < 0:
                    continue
                nc = base + xq
                w = _take(xs, order, p, start[nc], start[nc + 1], period, r2max, out, w, limit)
    return w


@sized_loop()
def count_rows(xs, order, cid, start, ncell, periodic, period, r2max):
    """Neighbour count of every particle, indexed by original particle number. In parallel
    over the sorted slots (``cid``: each particle's cell), not the cells: the threads then
    share the particles evenly wherever they sit (by cells, the thread given the lower half
    of a dam break's tank got most of the fluid)."""
    n = xs.shape[0]
    counts = np.empty(n, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int64)
    for p in prange(n):
        i = order[p]
        counts[i] = _scan(xs, order, start, cid[i], p, ncell, periodic, period, r2max, dummy, 0, 0)
    return counts


@sized_loop()
def fill_rows(xs, order, cid, start, ncell, periodic, period, r2max, offsets):
    """CSR indices for the ``offsets`` that :func:`count_rows` gave (same loop, same test)."""
    n = xs.shape[0]
    indices = np.empty(offsets[n], dtype=np.int64)
    for p in prange(n):
        i = order[p]
        _scan(
            xs,
            order,
            start,
            cid[i],
            p,
            ncell,
            periodic,
            period,
            r2max,
            indices,
            offsets[i],
            offsets[i + 1],
        )
    return indices


@sized_loop()
def count_fill_capped(xs, order, cid, start, ncell, periodic, period, r2max, cap):
    """One pass for both :func:`count_rows` and :func:`fill_rows`: every particle's count and
    its first ``cap`` neighbours in a padded ``(n, cap)`` table (rows indexed by original
    particle number). Where no count exceeds ``cap`` the table is the list
    (:func:`compress_rows`), and the distance tests are made once instead of twice."""
    n = xs.shape[0]
    counts = np.empty(n, dtype=np.int64)
    table = np.empty((n, cap), dtype=np.int32)  # half the memory of int64 (n < 2^31)
    for p in prange(n):
        i = order[p]
        counts[i] = _scan(
            xs, order, start, cid[i], p, ncell, periodic, period, r2max, table[i], 0, cap
        )
    return counts, table


@sized_loop()
def compress_rows(table, offsets):
    """The CSR indices from the padded table of :func:`count_fill_capped`."""
    n = table.shape[0]
    indices = np.empty(offsets[n], dtype=np.int64)
    for i in prange(n):
        o = offsets[i]
        for k in range(offsets[i + 1] - o):
            indices[o + k] = table[i, k]
    return indices


@numba.njit(cache=True)
def prefix_offsets(counts):
    """CSR offsets (n + 1) from row counts."""
    n = counts.shape[0]
    offsets = np.empty(n + 1, dtype=np.int64)
    offsets[0] = 0
    for i in range(n):
        offsets[i + 1] = offsets[i] + counts[i]
    return offsets


_STAGES = (
    bounds,
    cell_ids,
    counting_sort,
    gather_rows,
    count_rows,
    fill_rows,
    count_fill_capped,
    compress_rows,
)

#: the stages compiled with threads, and their serial twins
#: (:func:`~sphframe.compile.jit.sized_loop`), under the same names: a build runs all of the one
#: or all of the other
parallel = types.SimpleNamespace(
    prefix_offsets=prefix_offsets, **{s.__name__: s.parallel for s in _STAGES}
)
serial = types.SimpleNamespace(
    prefix_offsets=prefix_offsets, **{s.__name__: s.serial for s in _STAGES}
)
