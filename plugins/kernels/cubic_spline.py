"""Cubic B-spline kernel of Monaghan & Lattanzio (1985)."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from sphframe.interfaces import Kernel


class CubicSpline(Kernel):
    r"""Cubic B-spline (Monaghan & Lattanzio 1985), support 2h.

    .. math::
        w(q) = \begin{cases} 1 - \tfrac32 q^2 + \tfrac34 q^3 & 0 \le q < 1 \\
               \tfrac14 (2 - q)^3 & 1 \le q < 2 \\ 0 & q \ge 2 \end{cases}
        \qquad \sigma_1 = \tfrac23,\ \sigma_2 = \tfrac{10}{7\pi},\ \sigma_3 = \tfrac1\pi.

    C2 at the knots; these constants are for this (1 - 1.5 q^2 + 0.75 q^3) form, not for the
    2/3 - q^2 + q^3/2 form (which needs 1, 15/(7 pi), 3/(2 pi)).

    Monaghan, J.J. & Lattanzio, J.C. (1985), A&A 149, 135-143.
    """

    kind: Literal["cubic_spline"] = "cubic_spline"
    support: ClassVar[float] = 2.0
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)
    shapes: ClassVar[str] = ".shapes:cubic"

    def sigma(self, dim: int) -> float:
        self.check_dimension(dim)
        return {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi}[dim]
