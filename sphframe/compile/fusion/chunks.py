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

The list the half loop visits over these chunks is :func:`.visited.half_rows`'s.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from sphframe.compile.jit import sized_loop

__all__ = ["even_chunks", "half_chunks"]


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
