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

import numpy as np

from sphframe.compile.fusion import PairTerm
from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common, terms
from sphframe.ops.run import run_components

__all__ = ["approximate"]

#: the pair (i, i) is part of the sum: W(0) carries the largest weight
_TERM = PairTerm(terms.approximation_pair, into=("out",), include_self=True)


def approximate(kernel: CompiledKernel, x, f, m, rho, nl: NeighbourList, period=None) -> np.ndarray:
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
    fields, f2, scalar, per = _common.operands(kernel, x, f, m, rho, nl, period)
    out = run_components(kernel, nl, fields, f2, _TERM, 1, per, "approximation")
    return out[:, 0] if scalar else out
