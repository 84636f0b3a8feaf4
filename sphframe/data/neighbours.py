"""The neighbour list every search returns: compressed sparse rows (CSR).

Row i is ``indices[offsets[i]:offsets[i + 1]]``: the particles within the search radius of
particle i, i itself included. Pair loops gather over a row per particle, so threads never write
to the same particle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class NeighbourList:
    """CSR neighbour list: ``offsets`` (n + 1, int64) and ``indices`` (int64)."""

    offsets: np.ndarray
    indices: np.ndarray
    radius: float
    period: np.ndarray | None = None  # box lengths, 0 where not periodic

    def __post_init__(self) -> None:
        self.offsets = np.ascontiguousarray(self.offsets, dtype=np.int64)
        self.indices = np.ascontiguousarray(self.indices, dtype=np.int64)

    @property
    def n(self) -> int:
        return self.offsets.shape[0] - 1

    @property
    def n_pairs(self) -> int:
        return int(self.indices.shape[0])

    def row(self, i: int) -> np.ndarray:
        return self.indices[self.offsets[i] : self.offsets[i + 1]]

    def counts(self) -> np.ndarray:
        return np.diff(self.offsets)

    def as_sets(self) -> list[frozenset[int]]:
        """Rows as sets (for comparisons in tests)."""
        return [frozenset(self.row(i).tolist()) for i in range(self.n)]

    @classmethod
    def from_rows(
        cls, rows: list[np.ndarray], radius: float, period: np.ndarray | None = None
    ) -> NeighbourList:
        counts = np.array([len(r) for r in rows], dtype=np.int64)
        offsets = np.zeros(len(rows) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        indices = np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, np.int64)
        return cls(offsets, indices, radius, period)


def period_array(period, dim: int) -> np.ndarray:
    """Box lengths as a float array of length ``dim`` (0 = not periodic)."""
    if period is None:
        return np.zeros(dim)
    p = np.asarray(period, dtype=float).reshape(-1)
    if p.shape[0] != dim:
        raise ValueError(f"period has {p.shape[0]} entries for {dim}D positions")
    return p
