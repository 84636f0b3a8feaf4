r"""The three SPH gradient formulas.

With :math:`\nabla_i W_{ij} = F(r_{ij})\,\mathbf{x}_{ij}`, :math:`\mathbf{x}_{ij} =
\mathbf{x}_i - \mathbf{x}_j`, :math:`F = \frac{1}{r}\frac{\partial W}{\partial r}` and the
particle volume :math:`V_j = m_j/\rho_j`:

1. plain (direct) form, the derivative of the particle approximation,

   .. math:: \langle\nabla f\rangle_i = \sum_j V_j\, f_j\, \nabla_i W_{ij}

   It is not zero for a constant field unless :math:`\sum_j V_j \nabla_i W_{ij} = 0`, which
   holds on a symmetric lattice away from boundaries but not on a disordered one.

2. difference form, form 1 minus :math:`f_i` times the approximation of :math:`\nabla 1 = 0`,

   .. math:: \langle\nabla f\rangle_i = \sum_j V_j\, (f_j - f_i)\, \nabla_i W_{ij}

   exactly zero for a constant on any particle distribution (zeroth-order consistent). For a
   linear field it returns :math:`\mathsf{M}_i\nabla f` with the discrete moment
   :math:`\mathsf{M}_i = -\sum_j V_j\,\mathbf{x}_{ij}\otimes\nabla_i W_{ij}`, which is the identity
   in the continuum limit but only close to it on a lattice (Bonet & Lok 1999 divide by it).

3. symmetric form, the one used for the pressure gradient (it conserves momentum when the
   pair force is antisymmetric),

   .. math::
       \langle\nabla f\rangle_i = \rho_i \sum_j m_j \left(\frac{f_i}{\rho_i^2}
       + \frac{f_j}{\rho_j^2}\right) \nabla_i W_{ij}

   derived from :math:`\nabla f/\rho = \nabla(f/\rho) + (f/\rho^2)\nabla\rho`. It is not zero
   for a constant on a disordered set; it is the pressure-gradient estimate of Monaghan
   (1992, 2005).

References
----------
Monaghan, J.J. (1992), Smoothed particle hydrodynamics, ARA&A 30, 543-574.
Monaghan, J.J. (2005), Smoothed particle hydrodynamics, Rep. Prog. Phys. 68, 1703-1759.
Liu, G.R. & Liu, M.B. (2003), *Smoothed Particle Hydrodynamics*, World Scientific.
Bonet, J. & Lok, T.-S.L. (1999), Comput. Methods Appl. Mech. Engrg. 180, 97-115.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from sphframe.compile.fusion import PairTerm
from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common, terms
from sphframe.ops.run import VECTOR, run_components

__all__ = [
    "gradient",
    "gradient_plain",
    "gradient_difference",
    "gradient_symmetric",
    "GRADIENT_FORMS",
]

#: form number -> name; ``gradient(form=...)`` takes either.
GRADIENT_FORMS = {1: "plain", 2: "difference", 3: "symmetric"}
_PAIRS: dict[str, Callable[..., Any]] = {
    "plain": terms.gradient_plain_pair,
    "difference": terms.gradient_difference_pair,
    "symmetric": terms.gradient_symmetric_pair,
}


def gradient(
    kernel: CompiledKernel,
    x,
    f,
    m,
    rho,
    nl: NeighbourList,
    period=None,
    form: int | str = "difference",
) -> np.ndarray:
    r"""SPH gradient of a scalar ``(n,)`` or vector ``(n, c)`` field.

    ``form``: 1 / ``"plain"`` :math:`\sum_j V_j f_j\nabla_i W_{ij}`, 2 / ``"difference"``
    :math:`\sum_j V_j (f_j - f_i)\nabla_i W_{ij}` (default), 3 / ``"symmetric"``
    :math:`\rho_i\sum_j m_j (f_i/\rho_i^2 + f_j/\rho_j^2)\nabla_i W_{ij}`; see the module
    docstring for the properties of each.

    Returns shape ``(n, dim)`` for a scalar field and ``(n, c, dim)`` (the Jacobian,
    ``out[i, c, k]`` = :math:`\partial f_c/\partial x_k`) for a vector field.

    Monaghan (1992), ARA&A 30, 543; Monaghan (2005), Rep. Prog. Phys. 68, 1703.
    """
    name = _common.pick_form(form, GRADIENT_FORMS, "gradient")
    fields, f2, scalar, per = _common.operands(kernel, x, f, m, rho, nl, period)
    out = run_components(
        kernel,
        nl,
        fields,
        f2,
        PairTerm(_PAIRS[name], into=("grad",)),
        VECTOR,
        per,
        f"gradient ({name})",
    )
    return out[:, 0, :] if scalar else out


def gradient_plain(
    kernel: CompiledKernel, x, f, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Form 1: :math:`\langle\nabla f\rangle_i = \sum_j \frac{m_j}{\rho_j} f_j \nabla_i W_{ij}`
    (Monaghan 1992)."""
    return gradient(kernel, x, f, m, rho, nl, period, form="plain")


def gradient_difference(
    kernel: CompiledKernel, x, f, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Form 2: :math:`\langle\nabla f\rangle_i = \sum_j \frac{m_j}{\rho_j}(f_j - f_i)
    \nabla_i W_{ij}`, zero for a constant on any particle set (Monaghan 1992;
    Liu & Liu 2003)."""
    return gradient(kernel, x, f, m, rho, nl, period, form="difference")


def gradient_symmetric(
    kernel: CompiledKernel, x, f, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Form 3: :math:`\langle\nabla f\rangle_i = \rho_i\sum_j m_j\left(\frac{f_i}{\rho_i^2}
    + \frac{f_j}{\rho_j^2}\right)\nabla_i W_{ij}`, the pressure-gradient form
    (Monaghan 1992; Monaghan 2005)."""
    return gradient(kernel, x, f, m, rho, nl, period, form="symmetric")
