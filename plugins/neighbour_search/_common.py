"""Argument handling shared by the neighbour-search plugins (numpy only, no numba).

Every search takes the same arguments and returns the same CSR list; this module normalises the
arguments once so that all of them agree on shapes, dtypes and the box.
"""

from __future__ import annotations

import numpy as np

from sphframe.data.neighbours import NeighbourList, period_array


def prepare(x, radius, period, lo) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """Positions as a C-contiguous float64 ``(n, dim)`` array (1-D input is read as 1D
    positions), the radius as a float, and ``period``/``lo`` as float arrays of length dim
    (``period[k] = 0``: direction k not periodic; ``lo`` defaults to 0).

    The caller's ``x`` is never modified: a copy is made only when a conversion is needed, and
    the searches only read the result.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise ValueError(f"positions must have shape (n, dim), not {x.shape}")
    x = np.ascontiguousarray(x)
    dim = x.shape[1]
    if not 1 <= dim <= 3:
        raise ValueError(f"positions must be 1D, 2D or 3D, not {dim}D")
    radius = float(radius)
    if not radius >= 0.0 or not np.isfinite(radius):
        raise ValueError(f"search radius must be finite and >= 0, not {radius}")
    per = period_array(period, dim)
    if np.any(per < 0) or not np.all(np.isfinite(per)):
        raise ValueError(f"period must hold box lengths > 0 (or 0 = not periodic), not {per}")
    origin = np.zeros(dim) if lo is None else np.asarray(lo, dtype=np.float64).reshape(-1)
    if origin.shape[0] != dim:
        raise ValueError(f"lo has {origin.shape[0]} entries for {dim}D positions")
    return x, radius, per, origin


def trivial(n: int, radius: float, per: np.ndarray) -> NeighbourList:
    """The list of a set of ``n <= 1`` particles: each is its own only neighbour."""
    return NeighbourList(
        np.arange(n + 1, dtype=np.int64), np.arange(n, dtype=np.int64), radius, per
    )
