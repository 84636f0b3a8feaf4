"""Pair geometry shared by every compiled pair loop (imports numba).

Periodic directions use the minimum-image convention: ``period[k] > 0`` is the box length along
k, 0 means not periodic.
"""

import numba
import numpy as np

from sphframe.compile.kernel_eval import Q_TINY


@numba.njit(cache=True, inline="always")
def min_image(d, length):
    """Minimum-image component of a separation ``d`` in a box of ``length`` (0: not periodic)."""
    if length > 0.0:
        d -= length * np.floor(d / length + 0.5)
    return d


@numba.njit(
    inline="always"
)  # called with a kernel function: no cache of its own (see sphframe.compile.jit)
def grad_factor(dwdq, r, h, norm):
    r"""F(r) = (1/r) dW/dr = norm / h^2 * w'(q)/q, finite at r = 0, so that
    :math:`\nabla_i W_{ij} = F\,\mathbf{x}_{ij}`."""
    q = r / h
    qe = q if q > Q_TINY else Q_TINY
    return norm / (h * h) * dwdq(qe) / qe
