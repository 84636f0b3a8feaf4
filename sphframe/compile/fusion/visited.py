"""The lists the fused loops visit, derived from the neighbour list once per list (imports
numba; :mod:`.loop` imports it when a loop is first called).

A fused loop tests each listed neighbour before it computes anything of the pair: a half loop
skips the free j below i whose own row visits the pair (:mod:`.codegen`, *The half loop*), a
loop whose terms take only the free neighbours (the walls' boundary sums) skips the others.
Where about every other entry is skipped, with no pattern the processor can predict, the
test costs more than the list it saves: so :class:`~.loop.FusedLoop` passes the loop a list
without them, made here when the neighbour list is new (every few steps, with a skin), and
the loop's own test never skips. The rows keep their free neighbours in ascending order where
that is cheap to give, so that the loop reads their fields forwards through memory.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from sphframe.compile.jit import sized_loop

__all__ = ["free_rows", "half_rows", "sorted_half_rows"]


@numba.njit(cache=True, inline="always")
def _offsets(counts):
    """CSR offsets (n + 1) from the row counts: an exclusive prefix sum."""
    out = np.empty(counts.shape[0] + 1, dtype=np.int64)
    out[0] = 0
    for i in range(counts.shape[0]):
        out[i + 1] = out[i] + counts[i]
    return out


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
    out_offsets = _offsets(counts)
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
    out_offsets = _offsets(counts)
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


@sized_loop()
def free_rows(offsets, indices, r0, r1, f0, f1):
    """The list a loop over rows ``r0 .. r1`` whose terms take only free neighbours visits:
    each of those rows' neighbours j in ``f0 .. f1``, in their listed order, every other row
    empty; CSR ``(offsets, indices)`` over all n rows. The Adami wall rows of a dam break list
    about as many walls as fluid."""
    n = offsets.shape[0] - 1
    counts = np.zeros(n, dtype=np.int64)
    for i in prange(r0, r1):
        k = 0
        for kk in range(offsets[i], offsets[i + 1]):
            j = indices[kk]
            k += (j >= f0) & (j < f1)
        counts[i] = k
    out_offsets = _offsets(counts)
    out = np.empty(out_offsets[n], dtype=indices.dtype)
    for i in prange(r0, r1):
        w = out_offsets[i]
        for kk in range(offsets[i], offsets[i + 1]):
            j = indices[kk]
            if j >= f0 and j < f1:
                out[w] = j
                w += 1
    return out_offsets, out
