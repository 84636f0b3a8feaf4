"""Hypothesis strategies for testing sphframe plugins (as xarray ships its own strategies).

Use them in a plugin's own tests::

    from hypothesis import given
    from sphframe.testing import strategies as sst

    @given(h=sst.smoothing_lengths(), x=sst.separations(dim=2, max_radius=4.0))
    def test_my_kernel_is_symmetric(h, x):
        ...

Everything here returns float64 NumPy arrays, with no NaN or infinity.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

__all__ = [
    "smoothing_lengths",
    "dimensions",
    "separations",
    "point_clouds",
    "periodic_boxes",
    "kernel_names",
    "kernels",
]


def smoothing_lengths(min_value: float = 1e-3, max_value: float = 1e3) -> st.SearchStrategy[float]:
    """Smoothing lengths h, log-uniform over [min_value, max_value] (shrinks towards 1 when
    the range holds it)."""
    if not 0 < min_value <= max_value:
        raise ValueError("need 0 < min_value <= max_value")
    lo, hi = np.log10(min_value), np.log10(max_value)
    return st.floats(lo, hi, allow_nan=False).map(lambda e: float(10.0**e))


def dimensions(kernel: Any = None) -> st.SearchStrategy[int]:
    """A spatial dimension: one the kernel (instance or class) declares, else 1, 2 or 3."""
    return st.sampled_from(tuple(kernel.dimensions) if kernel is not None else (1, 2, 3))


@st.composite
def separations(
    draw: st.DrawFn,
    dim: int,
    max_radius: float,
    min_radius: float = 0.0,
    min_size: int = 1,
    max_size: int = 32,
) -> np.ndarray:
    """Rows of separation vectors ``x_i - x_j`` of shape (n, dim) with norms in
    [min_radius, max_radius] (up to rounding; the zero vector is possible when min_radius = 0).

    Directions are drawn uniformly from a cube and normalised; a zero direction becomes the first
    axis."""
    if not 0 <= min_radius <= max_radius:
        raise ValueError("need 0 <= min_radius <= max_radius")
    n = draw(st.integers(min_size, max_size))
    raw = draw(hnp.arrays(np.float64, (n, dim), elements=st.floats(-1.0, 1.0, width=64)))
    norm = np.linalg.norm(raw, axis=1)
    tiny = norm < 1e-150
    raw[tiny] = np.eye(dim)[0]
    norm[tiny] = 1.0
    radii = draw(hnp.arrays(np.float64, n, elements=st.floats(min_radius, max_radius)))
    return raw / norm[:, None] * radii[:, None]


@st.composite
def point_clouds(
    draw: st.DrawFn,
    dim: int | None = None,
    min_n: int = 0,
    max_n: int = 64,
    box: float | Sequence[float] = 1.0,
    coincident: bool = True,
) -> np.ndarray:
    """Particle positions of shape (n, dim) in ``[0, box)`` along each axis.

    With ``coincident=True`` some points may be exact copies of others (coincident particles
    are legal in SPH and a classic source of 0/0). Empty (n = 0) and single-particle clouds are
    included when ``min_n`` allows."""
    d = dim if dim is not None else draw(st.integers(1, 3))
    length = np.broadcast_to(np.asarray(box, dtype=float), (d,))
    n = draw(st.integers(min_n, max_n))
    unit = draw(
        hnp.arrays(np.float64, (n, d), elements=st.floats(0.0, 1.0, exclude_max=True, width=64))
    )
    x = unit * length
    if coincident and n > 1:
        pairs = draw(
            st.lists(
                st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=max(1, n // 4)
            )
        )
        for dst, src in pairs:
            x[dst] = x[src]
    return np.minimum(x, np.nextafter(length, 0.0))  # stay in [0, box) after scaling


@st.composite
def periodic_boxes(
    draw: st.DrawFn, dim: int, radius: float, max_length: float | None = None
) -> np.ndarray:
    """Box lengths per axis for a periodic search: 0 (not periodic) or a length >= 2 radius,
    as :class:`~sphframe.interfaces.NeighbourSearch` may assume."""
    top = max_length if max_length is not None else 10.0 * radius
    lengths = st.one_of(st.just(0.0), st.floats(2.0 * radius, max(top, 2.0 * radius)))
    return np.array(draw(st.lists(lengths, min_size=dim, max_size=dim)), dtype=float)


def kernel_names() -> st.SearchStrategy[str]:
    """The names of the usable registered kernels."""
    from sphframe import registry

    return st.sampled_from(registry.available("kernels"))


def kernels(h_factor: st.SearchStrategy[float] | None = None) -> st.SearchStrategy[Any]:
    """Instances of the registered kernels (default parameters, or ``h_factor`` drawn)."""
    from sphframe import registry

    def build(name: str, hf: float | None) -> Any:
        cls = registry.get("kernels", name)
        return cls() if hf is None else cls(h_factor=hf)  # type: ignore[call-arg]  # a registered plugin declares its kind

    return st.builds(build, kernel_names(), h_factor if h_factor is not None else st.none())
