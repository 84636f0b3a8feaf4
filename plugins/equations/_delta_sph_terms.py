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


@numba.njit(cache=True)
def delta_sph_split_pair(
    xij, r2, F, eta2, vol_j, rho_i, rho_j, coeff, grav, rho0, c0, eos_k, excess_density
):
    r""":func:`delta_sph_pair` with the hydrostatic correction, as two values whose sum it is.
    With :math:`E(p) = \rho(p) - \rho_0` and :math:`p = \rho_0\mathbf g\cdot\mathbf x_{ij}`,
    the correction :math:`E(-p)` is :math:`E_e - E_o`, with the even part :math:`E_e = [E(p) +
    E(-p)]/2` and the odd part :math:`E_o = [E(p) - E(-p)]/2`, so that :math:`c_{ij}` is the
    sum of

    .. math:: c^o_{ij} = -2\delta h c_0 V_j(\rho_j - \rho_i + E_o)\,w,\qquad
              c^e_{ij} = 2\delta h c_0 V_j E_e\,w,\qquad
              w = \frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r^2 + \eta^2}.

    Exchanging i and j flips the sign of :math:`\rho_j - \rho_i` and of :math:`E_o`, not of
    :math:`E_e` or w: the odd value of (j, i) is :math:`-(V_i/V_j)` times that of (i, j), the
    even one :math:`+(V_i/V_j)` times. A loop over each pair once (``mirror=(-1, 1)``,
    weighed by the volume) then evaluates the pair's two inverse laws of state once, instead
    of calling the pair function again; the nonlinear inverse law is neither odd nor even, so
    the whole correction has no mirror."""
    p = rho0 * dot3(grav, xij)
    e_plus = excess_density(p, rho0, c0, eos_k)
    e_minus = excess_density(-p, rho0, c0, eos_k)
    k = coeff * vol_j * brookshaw_weight(F, r2, eta2)
    odd = -k * (rho_j - rho_i + 0.5 * (e_plus - e_minus))
    even = k * 0.5 * (e_plus + e_minus)
    return odd, even


@numba.njit(cache=True)
def delta_sph_parts_pair(
    xij, r2, F, eta2, vol_j, rho_i, rho_j, coeff, grav, rho0, c0, eos_k, excess_parts
):
    r""":func:`delta_sph_split_pair` from a law that gives the odd and even parts of its excess
    in one call (:meth:`~sphframe.interfaces.EquationOfState.excess_density_parts_function`),
    the same two values: :math:`c^o_{ij} = -2\delta h c_0 V_j(\rho_j - \rho_i + E_o)\,w` and
    :math:`c^e_{ij} = 2\delta h c_0 V_j E_e\,w`. 3 % of the 12k dam break's fluid loop less
    than evaluating the law at p and -p."""
    odd_e, even_e = excess_parts(rho0 * dot3(grav, xij), rho0, c0, eos_k)
    k = coeff * vol_j * brookshaw_weight(F, r2, eta2)
    return -k * (rho_j - rho_i + odd_e), k * even_e


@numba.njit(cache=True)
def add_parts_finish(i, odd, even, drho):
    """drho_i += the odd and the even sum of :func:`delta_sph_split_pair`."""
    drho[i] += odd + even
