r"""The pair term of the diffusion equation (imports numba; imported by
:mod:`sphframe_plugins.equations.diffusion` only when it builds its term).

Diffusion :math:`D\nabla^2 T` with the Laplacian of Brookshaw (1985), Proc. Astron. Soc. Aust.
6, 207, the lecture's form after Filho, written with the generic
:func:`sphframe.ops.terms.laplacian_brookshaw_pair`.
"""

import numba

from sphframe.ops.terms import laplacian_brookshaw_pair


@numba.njit(cache=True)
def brookshaw_pair(F, r2, eta2, vol_j, T_i, T_j, D):
    r"""Diffusion :math:`D\nabla^2 T` with Brookshaw's Laplacian (the lecture's, after Filho)."""
    return D * laplacian_brookshaw_pair(F, r2, eta2, vol_j, T_i, T_j)
