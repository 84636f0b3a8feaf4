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


@numba.njit(cache=True, inline="always")
def separation(x, i, j, period, xij):
    """Fill ``xij = x_i - x_j`` (minimum image) and return ``|x_ij|^2``."""
    r2 = 0.0
    for k in range(x.shape[1]):
        d = min_image(x[i, k] - x[j, k], period[k])
        xij[k] = d
        r2 += d * d
    return r2


@numba.njit(inline="always")  # called with a kernel function: no cache of its own (see sphframe.compile.jit)
def grad_factor(dwdq, r, h, norm):
    r"""F(r) = (1/r) dW/dr = norm / h^2 * w'(q)/q, finite at r = 0, so that
    :math:`\nabla_i W_{ij} = F\,\mathbf{x}_{ij}`."""
    q = r / h
    qe = q if q > Q_TINY else Q_TINY
    return norm / (h * h) * dwdq(qe) / qe
