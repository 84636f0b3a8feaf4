"""Conformance checks for :class:`~sphframe.interfaces.NeighbourSearch` plugins.

A plugin author checks a search against the all-pairs reference with :func:`check_search`, on
fixed clouds or on the hypothesis strategy :func:`clouds`::

    from hypothesis import given
    from sphframe.testing.neighbours import check_search, clouds

    @given(clouds(dim=2))
    def test_my_search(cloud):
        check_search(MySearch(), cloud.x, cloud.radius, cloud.period, cloud.lo)

The checks, in order: ``build`` leaves ``x`` unchanged and returns a
:class:`~sphframe.data.neighbours.NeighbourList`; the CSR arrays are well formed (``offsets`` has
n + 1 entries, starts at 0, never decreases and ends at ``len(indices)``; indices lie in
``[0, n)``; no row repeats an index; every row holds its own particle); and every row holds the
same set as the reference's row. Failures raise ``AssertionError`` with the offending rows and
the distances involved.

The reference is the ``all_pairs`` plugin, obtained through the registry. It decides
:math:`r_{ij}^2 \\le r^2` with the minimum-image arithmetic of :mod:`sphframe.ops.pairs`; a
search that computes distances differently (a tree that shifts coordinates, say) may decide a
pair within rounding of the radius the other way. Pass ``rtol`` to ignore disagreements on
pairs whose distance is within ``rtol * r`` of r.

hypothesis is needed only by :func:`clouds` (it is imported when that is called).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sphframe.data.neighbours import NeighbourList, period_array

__all__ = ["Cloud", "check_csr", "check_search", "clouds", "reference", "CLOUD_KINDS"]

#: the kinds of cloud :func:`clouds` draws
CLOUD_KINDS = ("uniform", "coincident", "clustered", "lattice", "periodic")

_SHOW = 5  # offending rows shown in a message


@dataclass
class Cloud:
    """Arguments of one ``build`` call: positions, radius, box (None = not periodic)."""

    x: np.ndarray
    radius: float
    period: np.ndarray | None = None
    lo: np.ndarray | None = None
    kind: str = ""

    def __repr__(self) -> str:
        # every digit, so that a failing example printed by hypothesis can be pasted back
        with np.printoptions(floatmode="unique", threshold=10_000):
            return (
                f"Cloud(kind={self.kind!r}, radius={self.radius!r}, period={self.period!r}, "
                f"lo={self.lo!r}, x=np.{self.x!r})"
            )

    def _repr_pretty_(self, p, cycle) -> None:  # hypothesis' pretty printer uses this hook
        p.text(repr(self))


# ---------------------------------------------------------------------------------------------
def reference(x, radius, period=None, lo=None) -> NeighbourList:
    """The all-pairs reference list (the ``all_pairs`` plugin from the registry)."""
    from sphframe import registry

    search = registry.get("neighbour_search", "all_pairs")()  # type: ignore[call-arg]  # a registered plugin declares its kind
    return search.build(x, radius, period, lo)


def _distances(x: np.ndarray, i: np.ndarray, j: np.ndarray, period: np.ndarray) -> np.ndarray:
    """Minimum-image distances of the pairs (i, j)."""
    r2 = np.zeros(i.shape[0])
    for k in range(x.shape[1]):
        d = x[i, k] - x[j, k]
        if period[k] > 0:
            d -= period[k] * np.floor(d / period[k] + 0.5)
        r2 += d * d
    return np.sqrt(r2)


def _row_of(offsets: np.ndarray) -> np.ndarray:
    return np.repeat(np.arange(offsets.shape[0] - 1, dtype=np.int64), np.diff(offsets))


def check_csr(nl: Any, n: int, name: str = "search") -> None:
    """Assert that ``nl`` is a well-formed CSR list for ``n`` particles, self pairs included."""
    assert isinstance(nl, NeighbourList), (
        f"{name}.build returned {type(nl).__name__}, not a sphframe.data.neighbours.NeighbourList"
    )
    off, idx = nl.offsets, nl.indices
    assert off.ndim == 1 and off.shape[0] == n + 1, (
        f"{name}: offsets has shape {off.shape}, expected ({n + 1},) for {n} particles"
    )
    assert off[0] == 0, f"{name}: offsets[0] is {off[0]}, not 0"
    steps = np.diff(off)
    bad = np.flatnonzero(steps < 0)
    assert bad.size == 0, (
        f"{name}: offsets decrease at rows {bad[:_SHOW].tolist()} "
        f"(offsets there {off[bad[:_SHOW]].tolist()} -> {off[bad[:_SHOW] + 1].tolist()})"
    )
    assert off[-1] == idx.shape[0], (
        f"{name}: offsets[-1] = {off[-1]} but there are {idx.shape[0]} indices"
    )
    out = np.flatnonzero((idx < 0) | (idx >= n))
    assert out.size == 0, (
        f"{name}: indices out of [0, {n}) at positions {out[:_SHOW].tolist()}: "
        f"{idx[out[:_SHOW]].tolist()}"
    )
    keys = _row_of(off) * max(n, 1) + idx
    uniq, count = np.unique(keys, return_counts=True)
    dup = uniq[count > 1]
    assert dup.size == 0, f"{name}: rows repeat an index: " + ", ".join(
        f"row {k // n} holds {k % n} {c}x"
        for k, c in zip(dup[:_SHOW], count[count > 1][:_SHOW], strict=True)
    )
    selfk = np.arange(n, dtype=np.int64) * (n + 1)
    missing = selfk[~np.isin(selfk, uniq)] // max(n, 1)
    assert missing.size == 0, (
        f"{name}: rows do not contain their own particle: {missing[:_SHOW].tolist()}"
        f"{' ...' if missing.size > _SHOW else ''} ({missing.size} rows)"
    )


def check_search(
    search: Any,
    x,
    radius: float,
    period=None,
    lo=None,
    rtol: float = 0.0,
    ref: NeighbourList | None = None,
) -> NeighbourList:
    """Build with ``search`` and assert that the list is well formed and equal, row by row as
    sets, to the all-pairs reference (or to ``ref``). Returns the list built.

    ``rtol`` > 0 ignores disagreements on pairs whose distance d satisfies
    ``|d - radius| <= rtol * radius`` (decided by rounding; see the module docstring).
    """
    name = getattr(search, "kind", type(search).__name__)
    xa = np.asarray(x, dtype=np.float64)
    before = xa.copy()
    nl = search.build(xa, radius, period, lo)
    assert np.array_equal(xa, before, equal_nan=True), f"{name}.build modified x"
    if xa.ndim == 1:
        xa = xa[:, None]
    n = xa.shape[0]
    check_csr(nl, n, name)
    if ref is None:
        ref = reference(before, radius, period, lo)
    got = np.unique(_row_of(nl.offsets) * max(n, 1) + nl.indices)
    want = np.unique(_row_of(ref.offsets) * max(n, 1) + ref.indices)
    per = period_array(period, xa.shape[1])
    problems = []
    for label, keys in (("missing", np.setdiff1d(want, got)), ("extra", np.setdiff1d(got, want))):
        if keys.size == 0:
            continue
        i, j = keys // n, keys % n
        d = _distances(xa, i, j, per)
        if rtol > 0:
            keep = np.abs(d - radius) > rtol * radius
            i, j, d = i[keep], j[keep], d[keep]
        for a, b, dist in list(zip(i.tolist(), j.tolist(), d.tolist(), strict=True))[:_SHOW]:
            problems.append(
                f"{label} pair ({a}, {b}) at distance {dist!r} "
                f"(radius {radius!r}, d - r = {dist - radius:.3g})"
            )
        if i.size > _SHOW:
            problems.append(f"... {i.size - _SHOW} more {label} pairs")
    assert not problems, (
        f"{name} disagrees with the all-pairs reference on {n} points in {xa.shape[1]}D "
        f"(period={None if period is None else per.tolist()}):\n  " + "\n  ".join(problems)
    )
    return nl


# ---------------------------------------------------------------------------------------------
def clouds(
    dim: int | Sequence[int] = (1, 2, 3), kinds: str | Sequence[str] = CLOUD_KINDS, max_n: int = 60
):
    """A hypothesis strategy of :class:`Cloud` s.

    Kinds:

    ``uniform``
        0..max_n points anywhere in a box of random size and origin (hypothesis' floats bring
        repeated values, zeros and box edges).
    ``coincident``
        a uniform cloud in which some points are repeated exactly.
    ``clustered``
        a few tight clusters (spread ~1e-3 r) plus scattered points: many points per cell.
    ``lattice``
        points on a dyadic lattice with a dyadic radius, so pair distances equal r exactly and
        points lie exactly on cell boundaries.
    ``periodic``
        points in ``[lo, lo + L)`` with a mix of periodic (L between 2r and 7r, so also fewer
        than three cells) and open directions, some points on the box faces.
    """
    from hypothesis import strategies as st
    from hypothesis.extra import numpy as hnp

    dims = (dim,) if isinstance(dim, int) else tuple(dim)
    kinds = (kinds,) if isinstance(kinds, str) else tuple(kinds)
    unknown = set(kinds) - set(CLOUD_KINDS)
    if unknown:
        raise ValueError(f"unknown cloud kinds {sorted(unknown)}; kinds are {CLOUD_KINDS}")

    def points(draw, n, d, lower, upper):
        cols = [
            draw(
                hnp.arrays(
                    np.float64,
                    n,
                    elements=st.floats(
                        float(lower[k]),
                        float(upper[k]),
                        allow_nan=False,
                        allow_infinity=False,
                        exclude_max=True,
                    ),
                )
            )
            for k in range(d)
        ]
        return np.stack(cols, axis=1) if n else np.zeros((0, d))

    @st.composite
    def cloud(draw):
        d = draw(st.sampled_from(dims))
        kind = draw(st.sampled_from(kinds))
        radius = draw(st.sampled_from([0.05, 0.1, 0.25]) | st.floats(0.01, 0.5))
        offset = draw(st.sampled_from([0.0, -1.0, 3.5]) | st.floats(-100.0, 100.0))
        if kind == "lattice":
            spacing = 2.0 ** -draw(st.integers(2, 4))
            radius = spacing * draw(st.sampled_from([1, 2, 3]))
            n = draw(st.integers(1, max_n))
            cells = draw(hnp.arrays(np.int64, (n, d), elements=st.integers(0, 12)))
            x = float(np.floor(offset)) + cells * spacing
            return Cloud(x, radius, kind=kind)
        if kind == "periodic":
            ratio = draw(hnp.arrays(np.float64, d, elements=st.floats(2.0, 7.0)))
            length = ratio * radius
            open_axes = draw(hnp.arrays(np.bool_, d))
            if open_axes.all():
                open_axes[draw(st.integers(0, d - 1))] = False
            lo = np.full(d, offset)
            n = draw(st.integers(1, max_n))
            x = points(draw, n, d, lo, lo + length)
            on_face = draw(hnp.arrays(np.bool_, x.shape))
            x[on_face] = np.broadcast_to(lo, x.shape)[on_face]
            return Cloud(x, radius, np.where(open_axes, 0.0, length), lo, kind=kind)
        extent = radius * draw(st.floats(0.5, 8.0))
        lo = np.full(d, offset)
        if kind == "clustered":
            k = draw(st.integers(1, 4))
            centres = points(draw, k, d, lo, lo + extent)
            n = draw(st.integers(k, max_n))
            which = draw(hnp.arrays(np.int64, n, elements=st.integers(0, k - 1)))
            spread = points(draw, n, d, np.full(d, -1e-3), np.full(d, 1e-3)) * radius
            x = centres[which] + spread
            return Cloud(x, radius, kind=kind)
        n = draw(st.integers(0 if kind == "uniform" else 2, max_n))
        x = points(draw, n, d, lo, lo + extent)
        if kind == "coincident":
            src = draw(hnp.arrays(np.int64, n, elements=st.integers(0, n - 1)))
            copy = draw(hnp.arrays(np.bool_, n))
            copy[0] = True
            x[copy] = x[src[copy]]
        return Cloud(x, radius, kind=kind)

    return cloud()
