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

import numpy as np

from sphframe.compile.fusion import PairTerm
from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common, terms
from sphframe.ops.run import run_terms

__all__ = ["divergence", "divergence_difference", "divergence_plain", "DIVERGENCE_FORMS"]

DIVERGENCE_FORMS = {1: "plain", 2: "difference"}
_PAIRS = {"plain": terms.divergence_plain_pair, "difference": terms.divergence_difference_pair}


def divergence(
    kernel: CompiledKernel,
    x,
    v,
    m,
    rho,
    nl: NeighbourList,
    period=None,
    form: int | str = "difference",
) -> np.ndarray:
    r"""SPH divergence of ``v`` (shape ``(n, dim)``); returns ``(n,)``.

    ``form``: 2 / ``"difference"`` (default)
    :math:`\sum_j V_j(\mathbf{v}_j-\mathbf{v}_i)\cdot\nabla_i W_{ij}`, or 1 / ``"plain"``
    :math:`\sum_j V_j\mathbf{v}_j\cdot\nabla_i W_{ij}`, with :math:`V_j = m_j/\rho_j`.
    """
    name = _common.pick_form(form, DIVERGENCE_FORMS, "divergence")
    x, per, _, _ = _common.positions(kernel, x, nl, period)
    n, dim = x.shape
    fields = {
        "x": x,
        "v": _common.vector_field(v, n, dim),
        "m": _common.per_particle(m, n, "m"),
        "rho": _common.per_particle(rho, n, "rho"),
    }
    return run_terms(
        kernel,
        nl,
        fields,
        [PairTerm(_PAIRS[name], into=("div",))],
        out={"div": 1},
        period=per,
        name=f"divergence ({name})",
    )["div"]


def divergence_difference(
    kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r""":math:`\langle\nabla\cdot\mathbf{v}\rangle_i = \sum_j \frac{m_j}{\rho_j}
    (\mathbf{v}_j - \mathbf{v}_i)\cdot\nabla_i W_{ij}`."""
    return divergence(kernel, x, v, m, rho, nl, period, form="difference")


def divergence_plain(
    kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r""":math:`\langle\nabla\cdot\mathbf{v}\rangle_i = \sum_j \frac{m_j}{\rho_j}
    \mathbf{v}_j\cdot\nabla_i W_{ij}`."""
    return divergence(kernel, x, v, m, rho, nl, period, form="plain")
