r"""The pair term of delta-SPH density diffusion (imports numba; imported by
:mod:`sphframe_plugins.equations.delta_sph` only when it builds its term).

Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861, with the hydrostatic correction of
Fourtakas, Dominguez, Vacondio & Rogers (2019), Comput. Fluids 190, 346.
"""

import numba

from sphframe.ops.terms import brookshaw_weight, dot3


@numba.njit(cache=True)
def delta_sph_pair(
    xij, r2, F, eta2, vol_j, rho_i, rho_j, coeff, correct, grav, rho0, c0, eos_k, excess_density
):
    r"""Molteni & Colagrossi (2009) density diffusion, one pair:
    :math:`2\delta h c_0\,V_j\psi_{ij}\,\mathbf x_{ji}\cdot\nabla_i W_{ij}/(r^2 + \eta^2)`
    with :math:`\psi_{ij} = \rho_j - \rho_i`, less (``correct``) its hydrostatic part
    :math:`\rho(\rho_0\mathbf g\cdot\mathbf x_{ji}) - \rho_0` from the inverse equation of state
    (Fourtakas et al. 2019). ``coeff`` = :math:`2\delta h c_0`."""
    psi = rho_j - rho_i
    if correct:
        psi -= excess_density(-rho0 * dot3(grav, xij), rho0, c0, eos_k)  # p_h = rho0 g.x_ji
    return -coeff * vol_j * psi * brookshaw_weight(F, r2, eta2)
