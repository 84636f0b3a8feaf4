r"""SPH divergence of a vector field.

With :math:`V_j = m_j/\rho_j` and :math:`\nabla_i W_{ij} = F(r_{ij})\,\mathbf{x}_{ij}`:

* difference form (default), zero for a uniform field on any particle set,

  .. math:: \langle\nabla\cdot\mathbf{v}\rangle_i
            = \sum_j V_j\, (\mathbf{v}_j - \mathbf{v}_i)\cdot\nabla_i W_{ij}

* plain form, the divergence of the particle approximation,

  .. math:: \langle\nabla\cdot\mathbf{v}\rangle_i = \sum_j V_j\, \mathbf{v}_j\cdot\nabla_i W_{ij}

For a linear field :math:`\mathbf{v} = \mathsf{A}\mathbf{x} + \mathbf{b}` the difference form
gives :math:`\mathrm{tr}(\mathsf{M}_i \mathsf{A})` with the discrete moment
:math:`\mathsf{M}_i = -\sum_j V_j\,\mathbf{x}_{ij}\otimes\nabla_i W_{ij}` (identity in the
continuum limit).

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
from sphframe.ops.pairs import grad_factor, separation
from sphframe.compile.jit import kernel_loop

__all__ = ["divergence", "divergence_difference", "divergence_plain", "DIVERGENCE_FORMS"]

DIVERGENCE_FORMS = {1: "plain", 2: "difference"}


@kernel_loop(parallel=True)
def _divergence_loop(dwdq, h, norm, x, v, wgt, offsets, indices, period, subtract_i, out):
    """out_i = sum_j wgt_j (v_j - s v_i) . grad_i W_ij with s = 1 if ``subtract_i`` else 0.

    ``wgt`` is the volume m/rho for the divergence, the mass for Monaghan's continuity form."""
    n, dim = x.shape
    sep = np.empty((n, dim))
    s = 1.0 if subtract_i else 0.0
    for i in numba.prange(n):
        xij = sep[i]
        acc = 0.0
        for p in range(offsets[i], offsets[i + 1]):
            j = indices[p]
            if j == i:
                continue
            r2 = separation(x, i, j, period, xij)
            fr = grad_factor(dwdq, np.sqrt(r2), h, norm)
            dot = 0.0
            for k in range(dim):
                dot += (v[j, k] - s * v[i, k]) * xij[k]
            acc += wgt[j] * fr * dot
        out[i] = acc
    return out


def _div(kernel, x, v, wgt, nl, period, subtract_i):
    """Shared driver: ``sum_j wgt_j (v_j - [v_i]) . grad_i W_ij``; ``wgt`` is a callable of n."""
    x, per, off, idx = _common.positions(kernel, x, nl, period)
    n, dim = x.shape
    v = _common.vector_field(v, n, dim)
    out = np.empty(n)
    return _divergence_loop(kernel.dwdq, kernel.h, kernel.norm, x, v, wgt(n), off, idx, per,
                            subtract_i, out)


def divergence(kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None,
               form: int | str = "difference") -> np.ndarray:
    r"""SPH divergence of ``v`` (shape ``(n, dim)``); returns ``(n,)``.

    ``form``: 2 / ``"difference"`` (default)
    :math:`\sum_j V_j(\mathbf{v}_j-\mathbf{v}_i)\cdot\nabla_i W_{ij}`, or 1 / ``"plain"``
    :math:`\sum_j V_j\mathbf{v}_j\cdot\nabla_i W_{ij}`, with :math:`V_j = m_j/\rho_j`.
    """
    name = _common.pick_form(form, DIVERGENCE_FORMS, "divergence")

    def vol(n):
        return _common.per_particle(m, n, "m") / _common.per_particle(rho, n, "rho")

    return _div(kernel, x, v, vol, nl, period, name == "difference")


def divergence_difference(kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList,
                          period=None) -> np.ndarray:
    r""":math:`\langle\nabla\cdot\mathbf{v}\rangle_i = \sum_j \frac{m_j}{\rho_j}
    (\mathbf{v}_j - \mathbf{v}_i)\cdot\nabla_i W_{ij}`."""
    return divergence(kernel, x, v, m, rho, nl, period, form="difference")


def divergence_plain(kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList,
                     period=None) -> np.ndarray:
    r""":math:`\langle\nabla\cdot\mathbf{v}\rangle_i = \sum_j \frac{m_j}{\rho_j}
    \mathbf{v}_j\cdot\nabla_i W_{ij}`."""
    return divergence(kernel, x, v, m, rho, nl, period, form="plain")
