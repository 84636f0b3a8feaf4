"""Wendland's C2 kernel (Wendland 1995), support 2h, for 2D and 3D."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from sphframe.interfaces import Kernel


class WendlandC2(Kernel):
    r"""Wendland C2 (Wendland 1995), support 2h, 2D and 3D only.

    .. math::
        w(q) = \begin{cases} \left(1 - \tfrac q2\right)^4 (2q + 1) & 0 \le q < 2 \\
               0 & q \ge 2 \end{cases}
        \qquad \sigma_2 = \tfrac7{4\pi},\ \sigma_3 = \tfrac{21}{16\pi}.

    This is Wendland's :math:`\psi_{3,1}(r) = (1 - r)_+^4 (4r + 1)` with r = q/2, the C2
    function of minimal degree that is positive definite in 2D and 3D. Its Fourier transform is
    positive, so it does not suffer from the pairing instability (Dehnen & Aly 2012). The C2
    function of minimal degree in 1D is a different polynomial, :math:`(1 - r)_+^3 (3r + 1)`,
    which is Lucy's quartic: use ``lucy_quartic`` in 1D.

    Wendland, H. (1995), "Piecewise polynomial, positive definite and compactly supported radial
    functions of minimal degree", Adv. Comput. Math. 4, 389-396;
    Dehnen, W. & Aly, H. (2012), MNRAS 425, 1068-1082.
    """

    kind: Literal["wendland_c2"] = "wendland_c2"
    support: ClassVar[float] = 2.0
    dimensions: ClassVar[tuple[int, ...]] = (2, 3)
    shapes: ClassVar[str] = ".shapes:wendland_c2"

    def check_dimension(self, dim: int) -> None:
        """As :meth:`Kernel.check_dimension`, pointing 1D users at ``lucy_quartic``."""
        if dim == 1:
            raise ValueError(
                "kernel 'wendland_c2' has no form in 1D (defined in 2D, 3D): Wendland's C2 "
                "function of 1D is (1 - q)^3 (1 + 3q), Lucy's quartic; use kind = "
                "'lucy_quartic' (support h, so double h_factor for the same support radius)"
            )
        super().check_dimension(dim)

    def sigma(self, dim: int) -> float:
        self.check_dimension(dim)
        return {2: 7.0 / (4.0 * math.pi), 3: 21.0 / (16.0 * math.pi)}[dim]
