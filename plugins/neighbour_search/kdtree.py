"""k-d tree neighbour search with :class:`scipy.spatial.cKDTree` (no numba).

Pairs come from ``cKDTree.query_pairs`` (each unordered pair once, as an array, no Python object
per particle); both directions and the self pairs are added and the CSR rows are assembled by
scipy's compiled COO -> CSR conversion. Periodic directions use the tree's ``boxsize``, which
needs coordinates in ``[0, L)``: they are shifted by ``lo`` and wrapped first.

Because of that shift and because the tree computes distances its own way, a pair whose
distance lies within a few ulps of r may be decided differently from :class:`AllPairs`; every
pair farther than that from the boundary is decided the same.

Maneewongvatana, S. & Mount, D.M. (1999), Analysis of approximate nearest neighbor searching
with clustered point sets, arXiv:cs/9901013.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from sphframe.data.neighbours import NeighbourList
from sphframe.interfaces import NeighbourSearch

from ._common import prepare, trivial


class KDTree(NeighbourSearch):
    """scipy cKDTree search: query_pairs, then CSR; periodic through boxsize.

    Contract: row i of the returned CSR list holds every j (i included) within ``radius``
    (minimum image along periodic directions). Pairs at a distance within rounding of the
    radius may differ from :class:`AllPairs` (see the module docstring).
    """

    kind: Literal["kdtree"] = "kdtree"
    leafsize: int = Field(16, ge=1, le=1024, description="points per leaf of the tree [-]")

    def build(self, x, radius, period=None, lo=None) -> NeighbourList:
        x, radius, per, lo = prepare(x, radius, period, lo)
        n = x.shape[0]
        if n <= 1:
            return trivial(n, radius, per)
        from scipy import sparse
        from scipy.spatial import cKDTree

        periodic = per > 0.0
        boxsize = None
        if periodic.any():
            x = x.copy()  # never touch the caller's array
            for k in np.flatnonzero(periodic):
                col = np.mod(x[:, k] - lo[k], per[k])
                col[col >= per[k]] = 0.0  # np.mod of a tiny negative value can give L
                x[:, k] = col
            boxsize = per  # 0 leaves a direction open
        tree = cKDTree(x, leafsize=self.leafsize, boxsize=boxsize)
        pairs = tree.query_pairs(radius, output_type="ndarray")
        diag = np.arange(n, dtype=np.int64)
        rows = np.concatenate([pairs[:, 0], pairs[:, 1], diag])
        cols = np.concatenate([pairs[:, 1], pairs[:, 0], diag])
        ones = np.ones(rows.shape[0], dtype=np.int8)
        csr = sparse.csr_matrix((ones, (rows, cols)), shape=(n, n))
        return NeighbourList(csr.indptr, csr.indices, radius, per)
