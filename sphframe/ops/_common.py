"""Argument checks shared by the public operator wrappers (no numba code here).

Every wrapper turns its inputs into the exact types the compiled loops are specialised on
(C-contiguous float64 / int64 arrays, positions of shape ``(n, dim)``, fields of shape
``(n, c)``), so each loop is compiled once per kernel and never again for another call.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sphframe.data.neighbours import NeighbourList, period_array


def positions(kernel: Any, x: Any, nl: NeighbourList, period: Any):
    """Check ``x`` against the kernel's dimension and the list; return the loop arguments
    ``(x (n, dim), period (dim,), offsets, indices)``.

    ``period`` falls back on ``nl.period`` when not given (0 or None: not periodic)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise ValueError(f"positions must have shape (n, dim), got {x.shape}")
    n, dim = x.shape
    if dim != kernel.dim:
        raise ValueError(f"positions are {dim}D but the kernel was compiled for {kernel.dim}D")
    if nl.n != n:
        raise ValueError(f"neighbour list has {nl.n} rows for {n} particles")
    if period is None:
        period = nl.period
    return (np.ascontiguousarray(x), period_array(period, dim), nl.offsets, nl.indices)


def per_particle(a: Any, n: int, name: str) -> np.ndarray:
    """A scalar or an ``(n,)`` array as a contiguous float64 ``(n,)`` array."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {a.shape}")
    return np.ascontiguousarray(a)


def field(f: Any, n: int, name: str = "f") -> tuple[np.ndarray, bool]:
    """A scalar field ``(n,)`` or vector field ``(n, c)`` as ``(n, c)``; also whether it was
    scalar (so that the wrapper returns the matching shape)."""
    f = np.asarray(f, dtype=np.float64)
    if f.ndim == 1 and f.shape[0] == n:
        return np.ascontiguousarray(f[:, None]), True
    if f.ndim == 2 and f.shape[0] == n:
        return np.ascontiguousarray(f), False
    raise ValueError(f"{name} must have shape ({n},) or ({n}, c), got {f.shape}")


def vector_field(v: Any, n: int, dim: int, name: str = "v") -> np.ndarray:
    """A vector field of shape ``(n, dim)`` (in 1D ``(n,)`` is accepted)."""
    v = np.asarray(v, dtype=np.float64)
    if v.ndim == 1 and dim == 1:
        v = v[:, None]
    if v.shape != (n, dim):
        raise ValueError(f"{name} must have shape ({n}, {dim}), got {v.shape}")
    return np.ascontiguousarray(v)


def operands(
    kernel: Any, x: Any, f: Any, m: Any, rho: Any, nl: NeighbourList, period: Any
) -> tuple[dict[str, np.ndarray], np.ndarray, bool, np.ndarray]:
    """The inputs of an operator on a field ``f`` with volumes ``m/rho``: ``(fields, f as
    (n, c), whether f was scalar, period)``, ``fields`` holding ``x``, ``m`` and ``rho``."""
    x, per, _, _ = positions(kernel, x, nl, period)
    n = x.shape[0]
    f2, scalar = field(f, n)
    return (
        {"x": x, "m": per_particle(m, n, "m"), "rho": per_particle(rho, n, "rho")},
        f2,
        scalar,
        per,
    )


def pick_form(form: Any, names: dict[Any, str], what: str) -> str:
    """Map a form given by number or name onto its canonical name."""
    canonical = set(names.values())
    if form in canonical:
        return form
    try:
        return names[form]
    except (KeyError, TypeError):
        choices = ", ".join(f"{k!r}" for k in names)
        raise ValueError(f"unknown {what} form {form!r}; choose one of {choices}") from None
