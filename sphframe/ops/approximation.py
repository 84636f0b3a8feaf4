r"""Particle approximation of a field.

.. math::
    \langle f \rangle_i = \sum_j \frac{m_j}{\rho_j}\, f_j\, W_{ij}

the quadrature of the kernel estimate :math:`\int f(\mathbf{x}')\,W(\mathbf{x}-\mathbf{x}', h)
\,d\mathbf{x}'` with the particle volumes :math:`m_j/\rho_j` as weights. It is exact for a
constant only where :math:`\sum_j (m_j/\rho_j) W_{ij} = 1` (not near a boundary, not exactly on
a lattice); the kernel estimate itself is second-order, :math:`f + O(h^2)`, for a symmetric
kernel.

References
----------
Monaghan, J.J. (1992), ARA&A 30, 543-574.
Liu, G.R. & Liu, M.B. (2003), *Smoothed Particle Hydrodynamics*, World Scientific.
"""

from __future__ import annotations

import numba
import numpy as np

from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common
from sphframe.ops.pairs import min_image
from sphframe.compile.jit import kernel_loop

__all__ = ["approximate"]


@kernel_loop(parallel=True)
def _approximation_loop(w, h, norm, x, f, vol, offsets, indices, period, out):
    """out[i, c] = sum_j vol_j f[j, c] W_ij."""
    n, dim = x.shape
    nc = f.shape[1]
    inv_h = 1.0 / h
    for i in numba.prange(n):
        for c in range(nc):
            out[i, c] = 0.0
        for p in range(offsets[i], offsets[i + 1]):
            j = indices[p]
            r2 = 0.0
            for k in range(dim):
                d = min_image(x[i, k] - x[j, k], period[k])
                r2 += d * d
            s = norm * vol[j] * w(np.sqrt(r2) * inv_h)
            for c in range(nc):
                out[i, c] += s * f[j, c]
    return out


def approximate(kernel: CompiledKernel, x, f, m, rho, nl: NeighbourList,
                period=None) -> np.ndarray:
    r"""Particle approximation :math:`\langle f\rangle_i = \sum_j (m_j/\rho_j) f_j W_{ij}`.

    Parameters
    ----------
    kernel : the kernel compiled for this h and dimension.
    x : positions ``(n, dim)``.
    f : scalar field ``(n,)`` or vector field ``(n, c)``; the result has the same shape.
    m, rho : masses and densities, scalars or ``(n,)``.
    nl : CSR neighbour list covering the kernel support.
    period : box lengths, 0 = not periodic (default: ``nl.period``).

    Monaghan (1992), ARA&A 30, 543.
    """
    x, per, off, idx = _common.positions(kernel, x, nl, period)
    n = x.shape[0]
    f2, scalar = _common.field(f, n)
    vol = _common.per_particle(m, n, "m") / _common.per_particle(rho, n, "rho")
    out = np.empty_like(f2)
    _approximation_loop(kernel.w, kernel.h, kernel.norm, x, f2, vol, off, idx, per, out)
    return out[:, 0] if scalar else out
