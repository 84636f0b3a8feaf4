r"""Density by kernel summation, plain and Shepard-normalised.

.. math::
    \rho_i = \sum_j m_j W_{ij}
    \qquad\text{and}\qquad
    \rho_i^{S} = \frac{\sum_j m_j W_{ij}}{\sum_j \frac{m_j}{\rho_j} W_{ij}}

The sums run over the CSR row of i, which includes i itself (the self term :math:`m_i W(0)`
is part of the summation density). The Shepard form divides by the particle approximation of
unity, which removes the deficit near free surfaces and corrects the lattice error of a
uniform distribution (Shepard 1968; Randles & Libersky 1996; Liu & Liu 2003).

References
----------
Monaghan, J.J. (1992), Smoothed particle hydrodynamics, ARA&A 30, 543-574.
Liu, G.R. & Liu, M.B. (2003), *Smoothed Particle Hydrodynamics: a meshfree particle method*,
World Scientific.
Randles, P.W. & Libersky, L.D. (1996), Comput. Methods Appl. Mech. Engrg. 139, 375-408.
"""

from __future__ import annotations

import numpy as np

from sphframe.compile.fusion import PairTerm
from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common, terms
from sphframe.ops.run import run_terms

__all__ = ["summation_density", "shepard_density"]


def _run(kernel, x, fields, term, nl, period):
    x, per, _, _ = _common.positions(kernel, x, nl, period)
    return run_terms(
        kernel,
        nl,
        {"x": x, **fields},
        [PairTerm(**term)],
        out={"rho": 1},
        period=per,
        name="density",
    )["rho"]


def summation_density(kernel: CompiledKernel, x, m, nl: NeighbourList, period=None) -> np.ndarray:
    r"""Summation density :math:`\rho_i = \sum_j m_j W_{ij}` (self term included).

    Parameters
    ----------
    kernel : the kernel compiled for this h and dimension (:meth:`Kernel.compiled`).
    x : positions, shape ``(n, dim)`` (``(n,)`` in 1D).
    m : masses, scalar or ``(n,)``.
    nl : CSR neighbour list holding every pair within the kernel support.
    period : box lengths per direction, 0 = not periodic (default: ``nl.period``).

    Monaghan (1992), ARA&A 30, 543.
    """
    n = np.shape(x)[0]
    m = _common.per_particle(m, n, "m")
    return _run(
        kernel,
        x,
        {"m": m},
        dict(pair=terms.summation_pair, into=("rho",), assign=True, include_self=True),
        nl,
        period,
    )


def shepard_density(
    kernel: CompiledKernel, x, m, rho, nl: NeighbourList, period=None
) -> np.ndarray:
    r"""Shepard-normalised summation density

    .. math::
        \rho_i = \frac{\sum_j m_j W_{ij}}{\sum_j \frac{m_j}{\rho_j} W_{ij}}

    with :math:`\rho_j` the current densities (e.g. a previous summation or the continuity
    equation's). A uniform lattice with :math:`m = \rho_0\,\Delta x^d` gives :math:`\rho_0`
    exactly, whatever the kernel's lattice error.

    Randles & Libersky (1996), CMAME 139, 375; Liu & Liu (2003).
    """
    n = np.shape(x)[0]
    m = _common.per_particle(m, n, "m")
    rho = _common.per_particle(rho, n, "rho")
    # in place is exact: the volumes V_j = m_j / rho_j are taken before any row is written
    return _run(
        kernel,
        x,
        {"m": m, "rho": rho},
        dict(
            pair=terms.shepard_pair,
            into=("mass", "volume"),
            finish=terms.shepard_finish,
            include_self=True,
        ),
        nl,
        period,
    )
