"""The neighbour-search interface: all pairs within a radius, as a CSR list."""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from pydantic import Field

from sphframe.interfaces.plugin import PluginSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.data.neighbours import NeighbourList


class NeighbourSearch(PluginSpec, abc.ABC):
    """Finds, for every particle, the particles within a radius; returns a CSR list.

    Contract
    --------
    Must provide
        :meth:`build` returning a :class:`~sphframe.data.neighbours.NeighbourList` in which row i
        holds
        every j (i itself included) with :math:`|\\mathbf{x}_i - \\mathbf{x}_j| \\le r` — with the
        minimum-image distance along periodic directions. The order within a row is free.
        The list is then symmetric (j in row i exactly when i is in row j); the fused loops
        use that to put each row they visit in ascending order
        (:func:`sphframe.compile.fusion.visited.sorted_half_rows`), and keep the rows as
        listed where a list is not.
    May assume
        finite coordinates; for periodic directions, coordinates in ``[lo, lo + L)`` and
        ``L >= 2 r``.
    Must not
        modify ``x``; keep references to it after returning.

    ``skin`` and ``reorder`` are used by the solver, not by the search: lists are built with
    radius ``r (1 + skin)`` and rebuilt only when some pair may have closed in by more than
    ``skin r`` (:mod:`sphframe.ops.displacement`); before every ``reorder``-th rebuild the free
    particles are re-sorted into spatial order.
    """

    group: ClassVar[str] = "neighbour_search"
    section: ClassVar[str] = "neighbour_search"

    skin: float = Field(
        0.0, ge=0, le=1, description="Verlet skin as a fraction of the kernel support [-]"
    )
    # off by default: on the dam break re-sorting did not pay (docs/performance.md)
    reorder: int = Field(
        0,
        ge=0,
        description="re-sort moving particles into spatial order at every N-th "
        "neighbour rebuild, for cache locality (0: never); snapshots keep each particle's "
        "'id'",
    )

    @abc.abstractmethod
    def build(
        self,
        x: np.ndarray,
        radius: float,
        period: np.ndarray | None = None,
        lo: np.ndarray | None = None,
    ) -> NeighbourList:
        """All pairs within ``radius``. ``period[k] > 0`` makes direction k periodic with that
        length, the box starting at ``lo[k]`` (0 by default)."""
