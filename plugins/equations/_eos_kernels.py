"""Scalar inverse equations of state for pair loops (imports numba).

Each is the density excess ``rho(p) - rho0`` as a function ``(p, rho0, c0, k)`` with one
law-specific constant ``k`` (:meth:`sphframe.interfaces.EquationOfState.excess_density_function`).
The excess, not the density: delta-SPH subtracts hydrostatic density differences of a fraction
of a per mille of rho0, which ``rho(p) - rho0`` would compute with a cancellation error of
1e-16 rho0.
"""

import numba


@numba.njit(cache=True)
def tait_excess_density(p, rho0, c0, gamma):
    r""":math:`\rho_0[(1 + p/B)^{1/\gamma} - 1]`, :math:`B = \rho_0 c_0^2/\gamma`. For
    :math:`|p/B| < 10^{-2}` (always, in weakly compressible flow) the binomial series to the
    fourth power is used: exact to a relative 1e-8 and several times cheaper than ``pow``."""
    u = p * gamma / (rho0 * c0 * c0)
    if u > -1e-2 and u < 1e-2:
        s = 1.0 / gamma
        return (
            rho0
            * s
            * u
            * (
                1.0
                + (s - 1.0) * u / 2.0 * (1.0 + (s - 2.0) * u / 3.0 * (1.0 + (s - 3.0) * u / 4.0))
            )
        )
    # below p = -B the inverse does not exist (tension beyond the law): clamp as Tait.density
    return rho0 * (max(1.0 + u, 1e-6) ** (1.0 / gamma) - 1.0)


@numba.njit(cache=True)
def tait_excess_density_parts(p, rho0, c0, gamma):
    r"""The odd and even parts in p of :func:`tait_excess_density`, :math:`[E(p) \mp E(-p)]/2`.
    In the range of its binomial series, :math:`E = \rho_0 s(u + a u^2 + ab u^3 + abc u^4)` with
    :math:`s = 1/\gamma`, :math:`a = (s-1)/2`, :math:`b = (s-2)/3`, :math:`c = (s-3)/4`: the
    odd powers and the even powers, one series instead of two and the even part free of the
    cancellation of the odd ones. Beyond it, the two branches of the law."""
    u = p * gamma / (rho0 * c0 * c0)
    if u > -1e-2 and u < 1e-2:
        s = 1.0 / gamma
        a = (s - 1.0) / 2.0
        b = (s - 2.0) / 3.0
        c = (s - 3.0) / 4.0
        u2 = u * u
        return rho0 * s * u * (1.0 + a * b * u2), rho0 * s * a * u2 * (1.0 + b * c * u2)
    e_plus = tait_excess_density(p, rho0, c0, gamma)
    e_minus = tait_excess_density(-p, rho0, c0, gamma)
    return 0.5 * (e_plus - e_minus), 0.5 * (e_plus + e_minus)


@numba.njit(cache=True)
def linear_excess_density(p, rho0, c0, k):
    r""":math:`p/c_0^2`."""
    return p / (c0 * c0)


@numba.njit(cache=True)
def linear_excess_density_parts(p, rho0, c0, k):
    r"""The odd and even parts in p of :func:`linear_excess_density`: itself and 0."""
    return p / (c0 * c0), 0.0
