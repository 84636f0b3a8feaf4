"""Quintic spline kernel of Morris, Fox & Zhu (1997), support 3h."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import Field

from sphframe.interfaces import Kernel


class QuinticSpline(Kernel):
    r"""Quintic B-spline (Morris, Fox & Zhu 1997), support 3h.

    .. math::
        w(q) = \begin{cases}
            (3-q)^5 - 6(2-q)^5 + 15(1-q)^5 & 0 \le q < 1 \\
            (3-q)^5 - 6(2-q)^5 & 1 \le q < 2 \\
            (3-q)^5 & 2 \le q < 3 \\ 0 & q \ge 3 \end{cases}
        \qquad \sigma_1 = \tfrac1{120},\ \sigma_2 = \tfrac7{478\pi},\ \sigma_3 = \tfrac1{120\pi}.

    C4 at the knots. The 3D constant is :math:`1/(120\pi)` (proved by integration in the
    conformance suite); the value :math:`3/(359\pi)` found in some tables gives
    :math:`\int W\,dV = 360/359`. ``h_factor`` defaults to 1.0 (support 3 dx).

    Morris, J.P., Fox, P.J. & Zhu, Y. (1997), "Modeling low Reynolds number incompressible flows
    using SPH", J. Comput. Phys. 136, 214-226.
    """

    kind: Literal["quintic_spline"] = "quintic_spline"
    support: ClassVar[float] = 3.0
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)
    shapes: ClassVar[str] = ".shapes:quintic"

    h_factor: float = Field(
        1.0, gt=0, le=10, description="smoothing length h in units of the particle spacing dx [-]"
    )

    def sigma(self, dim: int) -> float:
        self.check_dimension(dim)
        return {1: 1.0 / 120.0, 2: 7.0 / (478.0 * math.pi), 3: 1.0 / (120.0 * math.pi)}[dim]
