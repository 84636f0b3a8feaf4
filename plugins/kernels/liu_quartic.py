"""Quartic kernel of Liu, Liu & Lam (2003), support 2h."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from sphframe.interfaces import Kernel


class LiuQuartic(Kernel):
    r"""Quartic of Liu, Liu & Lam (2003), support 2h.

    .. math::
        w(q) = \begin{cases} \tfrac23 - \tfrac98 q^2 + \tfrac{19}{24} q^3 - \tfrac5{32} q^4
               & 0 \le q < 2 \\ 0 & q \ge 2 \end{cases}
        \qquad \sigma_1 = 1,\ \sigma_2 = \tfrac{15}{7\pi},\ \sigma_3 = \tfrac{315}{208\pi}.

    Equivalently :math:`w = -\tfrac1{96}(q - 2)^2 (15 q^2 - 16 q - 16)`: w and w' vanish at
    q = 2 but w'' does not (w''(2^-) = -1/4), so the kernel is only C1 at its support. It is
    **not non-negative**: w < 0 for :math:`(8 + 4\sqrt{19})/15 < q < 2` (q > 1.696), with a
    minimum of -19/12000 at q = 9/5, where w' changes sign (``non_negative = False``).

    Liu, M.B., Liu, G.R. & Lam, K.Y. (2003), "Constructing smoothing functions in smoothed
    particle hydrodynamics with applications", J. Comput. Appl. Math. 155, 263-284;
    Liu, G.R. & Liu, M.B. (2003), *Smoothed Particle Hydrodynamics: a Meshfree Particle
    Method*, World Scientific; Liu, M.B. & Liu, G.R. (2010), Arch. Comput. Methods Eng. 17, 25-76.
    """

    kind: Literal["liu_quartic"] = "liu_quartic"
    support: ClassVar[float] = 2.0
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)
    shapes: ClassVar[str] = ".shapes:liu"
    #: read by :func:`sphframe.testing.kernels.check_non_negative`
    non_negative: ClassVar[bool] = False

    def sigma(self, dim: int) -> float:
        self.check_dimension(dim)
        return {1: 1.0, 2: 15.0 / (7.0 * math.pi), 3: 315.0 / (208.0 * math.pi)}[dim]
