r"""The compiled part of the passive scalar (imports numba; loaded from ``pair_terms``).

Two small ``@numba.njit`` functions, handed to sphframe as a :class:`~sphframe.api.PairTerm`:
sphframe inlines them into the one generated loop that also sums the continuity, momentum and
every other rate term of the composition (no pass of its own over the neighbours).
"""

import numba

from sphframe.api import terms

#: x_ij . grad_i W_ij / (r_ij^2 + eta^2), sphframe's Brookshaw weight (finite at r = 0)
brookshaw_weight = terms.brookshaw_weight


@numba.njit(cache=True)
def inverse_density(rho):
    """1/rho, once per particle (not once per pair)."""
    return 1.0 / rho


@numba.njit(cache=True)
def scalar_pair(j_free, F, r2, eta2, m_j, inv_rho_i, inv_rho_j, c_i, c_j, D):
    r"""One pair of the symmetric Brookshaw Laplacian of Cleary & Monaghan (1999):

    .. math:: D\,m_j\Big(\frac1{\rho_i} + \frac1{\rho_j}\Big)(c_i - c_j)
              \frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}

    Zero for a fixed j (a wall): no dye flows into or out of the walls."""
    if not j_free:
        return 0.0
    return D * m_j * (inv_rho_i + inv_rho_j) * (c_i - c_j) * brookshaw_weight(F, r2, eta2)
