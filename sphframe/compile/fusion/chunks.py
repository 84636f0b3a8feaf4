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


@numba.njit(cache=True)
def half_chunks(offsets, indices, i0, i1, target):
    """Bounds ``b`` (``b[0] = i0``, ``b[-1] = i1``) of chunks of at least ``target`` rows in
    which every mutual neighbour j (``i0 <= j < i1``, j > i) of a row of chunk t is below
    ``b[t + 2]``."""
    n = i1 - i0
    reach = np.empty(n, np.int64)  # the last mutual neighbour of each row (itself if none)
    for i in range(i0, i1):
        top = i
        for kk in range(offsets[i], offsets[i + 1]):
            j = indices[kk]
            if j > top and j < i1:
                top = j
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
