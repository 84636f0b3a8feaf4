r"""The three SPH forms of the continuity equation :math:`d\rho/dt = -\rho\,\nabla\cdot\mathbf{v}`.

With :math:`V_j = m_j/\rho_j`, :math:`\mathbf{v}_{ij} = \mathbf{v}_i - \mathbf{v}_j` and
:math:`\nabla_i W_{ij} = F(r_{ij})\,\mathbf{x}_{ij}`:

1. direct form, :math:`-\rho_i` times the plain divergence,

   .. math:: \frac{d\rho_i}{dt} = -\rho_i \sum_j V_j\, \mathbf{v}_j\cdot\nabla_i W_{ij}

   (not zero for a uniform translation on a disordered set: it is not Galilean invariant);

2. difference form, :math:`-\rho_i` times the difference-form divergence,

   .. math:: \frac{d\rho_i}{dt} = \rho_i \sum_j V_j\, \mathbf{v}_{ij}\cdot\nabla_i W_{ij}

3. Monaghan's form, the time derivative of the summation density
   :math:`\rho_i = \sum_j m_j W_{ij}` (the one used for the dam break),

   .. math:: \frac{d\rho_i}{dt} = \sum_j m_j\, \mathbf{v}_{ij}\cdot\nabla_i W_{ij}

Forms 2 and 3 are Galilean invariant (they depend on velocity differences only) and agree when
the density is uniform.

References
----------
Monaghan, J.J. (1992), ARA&A 30, 543-574 (form 3).
Monaghan, J.J. (2005), Rep. Prog. Phys. 68, 1703-1759.
Liu, G.R. & Liu, M.B. (2003), *Smoothed Particle Hydrodynamics*, World Scientific (forms 1-3).
"""

from __future__ import annotations

import numpy as np

from sphframe.compile.fusion import PairTerm
from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common, terms
from sphframe.ops.run import run_terms

__all__ = [
    "continuity",
    "continuity_direct",
    "continuity_difference",
    "continuity_monaghan",
    "CONTINUITY_FORMS",
]

CONTINUITY_FORMS = {1: "direct", 2: "difference", 3: "monaghan"}


def continuity(
    kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None, form: int | str = 3
) -> np.ndarray:
    r"""Density rate :math:`d\rho_i/dt`, shape ``(n,)``.

    ``form``: 1 / ``"direct"`` :math:`-\rho_i\sum_j V_j\mathbf{v}_j\cdot\nabla_i W_{ij}`,
    2 / ``"difference"`` :math:`\rho_i\sum_j V_j\mathbf{v}_{ij}\cdot\nabla_i W_{ij}`,
    3 / ``"monaghan"`` (default) :math:`\sum_j m_j\mathbf{v}_{ij}\cdot\nabla_i W_{ij}`.
    """
    name = _common.pick_form(form, CONTINUITY_FORMS, "continuity")
    x, per, _, _ = _common.positions(kernel, x, nl, period)
    n, dim = x.shape
    fields = {"x": x, "v": _common.vector_field(v, n, dim), "m": _common.per_particle(m, n, "m")}
    if name == "monaghan":
        term = PairTerm(terms.continuity_monaghan_pair, into=("drho",))
    else:
        fields["rho"] = _common.per_particle(rho, n, "rho")
        pair = (
            terms.continuity_direct_pair if name == "direct" else terms.continuity_difference_pair
        )
        term = PairTerm(pair, into=("acc",), finish=terms.times_rho_finish)
    return run_terms(
        kernel, nl, fields, [term], out={"drho": 1}, period=per, name=f"continuity ({name})"
    )["drho"]


def continuity_direct(
    kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Form 1: :math:`\dot\rho_i = -\rho_i\sum_j \frac{m_j}{\rho_j}\mathbf{v}_j\cdot
    \nabla_i W_{ij}`."""
    return continuity(kernel, x, v, m, rho, nl, period, form=1)


def continuity_difference(
    kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Form 2: :math:`\dot\rho_i = \rho_i\sum_j \frac{m_j}{\rho_j}\mathbf{v}_{ij}\cdot
    \nabla_i W_{ij}`."""
    return continuity(kernel, x, v, m, rho, nl, period, form=2)


def continuity_monaghan(
    kernel: CompiledKernel, x, v, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Form 3 (Monaghan 1992): :math:`\dot\rho_i = \sum_j m_j\,\mathbf{v}_{ij}\cdot
    \nabla_i W_{ij}`. ``rho`` is not used (it may be None)."""
    return continuity(kernel, x, v, m, rho, nl, period, form=3)
