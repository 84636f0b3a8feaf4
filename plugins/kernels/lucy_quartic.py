"""Quartic kernel of Lucy (1977), support h."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import Field

from sphframe.interfaces import Kernel


class LucyQuartic(Kernel):
    r"""Lucy's quartic (Lucy 1977), support h (not 2h).

    .. math::
        w(q) = \begin{cases} (1 + 3q)(1 - q)^3 & 0 \le q < 1 \\ 0 & q \ge 1 \end{cases}
        \qquad \sigma_1 = \tfrac54,\ \sigma_2 = \tfrac5\pi,\ \sigma_3 = \tfrac{105}{16\pi}.

    The support radius is :math:`\kappa h` with :math:`\kappa = 1`: h here plays the role that
    2h plays for the cubic spline, so ``h_factor`` defaults to 2.6 (support 2.6 dx, the same
    neighbourhood as a cubic spline with h = 1.3 dx). Stability limits and neighbour searches
    must be written in terms of the support radius, not of h. C2 (w, w', w'' vanish at q = 1);
    it is Wendland's C2 function of 1D, rescaled to support 1.

    Lucy, L.B. (1977), "A numerical approach to the testing of the fission hypothesis",
    Astron. J. 82, 1013-1024.
    """

    kind: Literal["lucy_quartic"] = "lucy_quartic"
    support: ClassVar[float] = 1.0
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)
    shapes: ClassVar[str] = ".shapes:lucy"

    h_factor: float = Field(
        2.6,
        gt=0,
        le=10,
        description="smoothing length h in units of the particle spacing dx; for this kernel h "
        "is the support radius [-]",
    )

    def sigma(self, dim: int) -> float:
        self.check_dimension(dim)
        return {1: 5.0 / 4.0, 2: 5.0 / math.pi, 3: 105.0 / (16.0 * math.pi)}[dim]
