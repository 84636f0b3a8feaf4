"""Row bounds of the half loop (imports numba; :mod:`.loop` imports it when a half loop is
first called).

In the half loop (:mod:`.codegen`, *The half loop*) row i of chunk t gives the value of a pair
(i, j), j > i, to j when j lies in chunk t or t + 1; the pairs further apart are evaluated from
both ends. :func:`half_chunks` cuts the rows so that no pair is further apart: greedily from
the left, each chunk at least ``target`` rows and stretched until the reach of the one before
it ends inside it. Particles in spatial order (the scenes' lattices, the column sweep of
:mod:`sphframe.solver.ordering`) reach a few columns ahead, so the chunks stay small; a
periodic wrap reaches across the box, and the chunks become few (:mod:`.loop` then takes even
ones).

:func:`half_rows` then drops from the list what the half loop would skip, once per list: the
half loop reads each row's remaining entries without testing them.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from sphframe.compile.jit import sized_loop

__all__ = ["even_chunks", "half_chunks", "half_rows"]


@sized_loop()
def half_chunks(offsets, indices, i0, i1, target):
    """Bounds ``b`` (``b[0] = i0``, ``b[-1] = i1``) of chunks of at least ``target`` rows in
    which every mutual neighbour j (``i0 <= j < i1``, j > i) of a row of chunk t is below
    ``b[t + 2]``."""
    n = i1 - i0
    reach = np.empty(n, np.int64)  # the last mutual neighbour of each row (itself if none)
    for i in prange(i0, i1):
        top = i
        for kk in range(offsets[i], offsets[i + 1]):
            j = indices[kk]
            top = max(top, j if j < i1 else top)  # no branch: j >= i1 is a coin toss near walls
        reach[i - i0] = top
    bounds = [i0]
    start = i0
    end = min(i1, i0 + target)
    while end < i1:  # chunk [start, end) is fixed; the next must contain its reach
        top = end
        for i in range(start, end):
            if reach[i - i0] + 1 > top:
                top = reach[i - i0] + 1
        bounds.append(end)
        nxt = min(i1, max(end + target, top))
        start, end = end, nxt
    bounds.append(i1)
    return np.array(bounds, dtype=np.int64)


def even_chunks(i0: int, i1: int, count: int) -> np.ndarray:
    """``count`` (at most one a row) chunks of equal rows over ``[i0, i1)``: the full loop's."""
    count = max(1, min(count, i1 - i0))
    return np.linspace(i0, i1, count + 1).round().astype(np.int64)


@numba.njit(cache=True, inline="always")
def _kept(i, j, lo, skip_self):
    """Whether the half loop's row i (of a chunk whose rows share pairs from ``lo`` on) visits
    its listed neighbour j: not a j in [lo, i), whose own row gave i the pair's value, nor i
    itself where the loop skips it."""
    return not ((j < i and j >= lo) or (skip_self and j == i))


@sized_loop()
def half_rows(offsets, indices, chunks, skip_self):
    """The neighbour list the half loop over the rows ``chunks[0] .. chunks[-1]`` visits: each
    of those rows without the neighbours :func:`_kept` drops (about half of a row: the free j
    below i in the chunk before i's or in i's own), every other row empty. Returns CSR
    ``(offsets, indices)`` over all n rows.

    Made once per neighbour list (and chunks): testing each entry in the pair loop instead, a
    branch taken for about every other entry with no pattern to predict, cost the 12k dam
    break's fluid loop 9 % (at 1000 steps; 11 % at 2000, as the fluid mixes)."""
    n = offsets.shape[0] - 1
    nchunk = chunks.shape[0] - 1
    counts = np.zeros(n, dtype=np.int64)
    for c in prange(nchunk):
        lo = chunks[c - 1] if c > 0 else chunks[0]
        for i in range(chunks[c], chunks[c + 1]):
            k = 0
            for kk in range(offsets[i], offsets[i + 1]):
                k += _kept(i, indices[kk], lo, skip_self)
            counts[i] = k
    out_offsets = np.empty(n + 1, dtype=np.int64)
    out_offsets[0] = 0
    for i in range(n):
        out_offsets[i + 1] = out_offsets[i] + counts[i]
    out = np.empty(out_offsets[n], dtype=indices.dtype)
    for c in prange(nchunk):
        lo = chunks[c - 1] if c > 0 else chunks[0]
        for i in range(chunks[c], chunks[c + 1]):
            w = out_offsets[i]
            for kk in range(offsets[i], offsets[i + 1]):
                j = indices[kk]
                if _kept(i, j, lo, skip_self):
                    out[w] = j
                    w += 1
    return out_offsets, out


@sized_loop()
def sorted_half_rows(offsets, indices, chunks, skip_self, nparts):
    """:func:`half_rows`, each row's free neighbours in ascending order; ``(offsets, indices,
    ok)``. The rows ``chunks[0] .. chunks[-1]`` are the free particles.

    A row's neighbours outside the free rows come first (those below) and last (those above),
    as listed. Its free ones are gathered by transposing: sweeping the free rows j in
    ascending order and giving j to every row i that row j lists (and keeps, :func:`_kept`)
    leaves each row sorted, and in a symmetric list (j in row i exactly when i is in row j,
    as every neighbour search gives) those are the free neighbours of row i. ``ok`` is False,
    and the result is not to be used, where a row receives more or fewer than it lists: the
    list was not symmetric.

    The rows are cut into ``nparts`` ranges of equal entries, one a thread; each sweeps the
    rows between the smallest and largest free index its rows hold, so no two threads write
    one row. Rows in ascending order read their neighbours' fields forwards through memory:
    the 12k dam break's fluid loop took 9 % less time at step 2000 than with the rows in
    the order the cells were searched."""
    n = offsets.shape[0] - 1
    i0, i1 = chunks[0], chunks[chunks.shape[0] - 1]
    lo_of = np.empty(max(i1 - i0, 0), dtype=np.int64)
    for c in range(chunks.shape[0] - 1):
        lo = chunks[c - 1] if c > 0 else chunks[0]
        for i in range(chunks[c], chunks[c + 1]):
            lo_of[i - i0] = lo
    counts = np.zeros(n, dtype=np.int64)
    below = np.zeros(n, dtype=np.int64)
    above = np.zeros(n, dtype=np.int64)
    for i in prange(i0, i1):
        lo = lo_of[i - i0]
        k = kb = ka = 0
        for kk in range(offsets[i], offsets[i + 1]):
            j = indices[kk]
            k += _kept(i, j, lo, skip_self)
            kb += j < i0
            ka += j >= i1
        counts[i], below[i], above[i] = k, kb, ka
    out_offsets = np.empty(n + 1, dtype=np.int64)
    out_offsets[0] = 0
    for i in range(n):
        out_offsets[i + 1] = out_offsets[i] + counts[i]
    out = np.empty(out_offsets[n], dtype=indices.dtype)
    total = offsets[i1] - offsets[i0]
    nparts = max(1, min(nparts, i1 - i0))
    cut = np.empty(nparts + 1, dtype=np.int64)
    cut[0], cut[nparts] = i0, i1
    r = i0
    for t in range(1, nparts):  # the first row past each part's share of the entries
        share = offsets[i0] + total * t // nparts
        while r < i1 and offsets[r] < share:
            r += 1
        cut[t] = r
    good = np.ones(nparts, dtype=np.bool_)
    for t in prange(nparts):
        r0, r1 = cut[t], cut[t + 1]
        cursor = np.empty(max(r1 - r0, 0), dtype=np.int64)
        s0, s1 = i1, i0 - 1
        for i in range(r0, r1):
            wa = out_offsets[i]
            wc = out_offsets[i + 1] - above[i]
            for kk in range(offsets[i], offsets[i + 1]):
                j = indices[kk]
                if j < i0:
                    out[wa] = j
                    wa += 1
                elif j >= i1:
                    out[wc] = j
                    wc += 1
                else:
                    s0 = min(s0, j)
                    s1 = max(s1, j)
            cursor[i - r0] = wa
        for j in range(s0, s1 + 1):
            for kk in range(offsets[j], offsets[j + 1]):
                i = indices[kk]
                if i >= r0 and i < r1 and _kept(i, j, lo_of[i - i0], skip_self):
                    w = cursor[i - r0]
                    if w < out_offsets[i + 1] - above[i]:
                        out[w] = j
                    cursor[i - r0] = w + 1
        for i in range(r0, r1):
            if cursor[i - r0] != out_offsets[i + 1] - above[i]:
                good[t] = False
    return out_offsets, out, bool(np.all(good))
