r"""All-pairs neighbour search: the O(N^2) reference every faster search is checked against.

Row i holds every j with

.. math::
    r_{ij}^2 = \sum_k \bigl(\operatorname{mi}_k(x_{i,k} - x_{j,k})\bigr)^2 \le r^2,
    \qquad \operatorname{mi}_k(d) = d - L_k \left\lfloor d / L_k + \tfrac12 \right\rfloor

(the minimum image along periodic directions, :math:`L_k > 0`; the identity otherwise), summed
in the order k = 0, 1, 2 — exactly the floating-point operations of
:func:`sphframe.ops.pairs.min_image` and of the cell list, so that the two agree even on pairs
at distance exactly r.

Plain numpy, in blocks of rows (about 4 million pair distances per block), so 10^4 points need
some 100 MB at most, and no compilation: it is meant to be obviously right, not fast.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from sphframe.data.neighbours import NeighbourList
from sphframe.interfaces import NeighbourSearch

from ._common import prepare, trivial

#: pair distances evaluated per block of rows
BLOCK_PAIRS = 1 << 22


def squared_distances(xa: np.ndarray, xb: np.ndarray, period: np.ndarray) -> np.ndarray:
    """Minimum-image squared distances between every row of ``xa`` and every row of ``xb``,
    shape ``(len(xa), len(xb))``, computed with the same operations as the compiled loops."""
    r2 = np.zeros((xa.shape[0], xb.shape[0]))
    for k in range(xa.shape[1]):
        d = xa[:, k, None] - xb[None, :, k]
        length = period[k]
        if length > 0.0:
            d -= length * np.floor(d / length + 0.5)
        r2 += d * d
    return r2


class AllPairs(NeighbourSearch):
    """All-pairs search, O(N^2) distance checks in numpy blocks (the reference).

    Contract: row i of the returned CSR list holds every j (i included) with minimum-image
    squared distance <= radius^2, in increasing order of j. Use it to check other searches and
    for a few thousand particles; the time grows as N^2 (10^4 points take about a second).
    """

    kind: Literal["all_pairs"] = "all_pairs"

    def build(self, x, radius, period=None, lo=None) -> NeighbourList:
        x, radius, per, _ = prepare(x, radius, period, lo)
        n = x.shape[0]
        if n <= 1:
            return trivial(n, radius, per)
        r2max = radius * radius
        block = max(1, BLOCK_PAIRS // n)
        counts = np.empty(n, dtype=np.int64)
        pieces = []
        for s in range(0, n, block):
            e = min(n, s + block)
            rows, cols = np.nonzero(squared_distances(x[s:e], x, per) <= r2max)
            counts[s:e] = np.bincount(rows, minlength=e - s)
            pieces.append(cols)  # np.nonzero is row-major: grouped by row, j increasing
        offsets = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        return NeighbourList(offsets, np.concatenate(pieces), radius, per)
