r"""The pair terms of the momentum equation and of Monaghan's artificial viscosity (imports
numba; :mod:`sphframe_plugins.equations.momentum` imports it only when it builds its terms, so
that discovering the plugins stays free of numba).

Symmetric pressure gradient (Monaghan 1992, ARA&A 30, 543), Morris laminar viscosity (Morris,
Fox & Zhu 1997, J. Comput. Phys. 136, 214), Filho's (2019) modified pressure and Monaghan's
(1992) artificial viscosity, each a scalar ``@numba.njit`` function of the named pair
quantities of :mod:`sphframe.compile.fusion`, written with the generic helpers of
:mod:`sphframe.ops.terms`.
"""

import numba

from sphframe.ops.terms import brookshaw_weight, dot3


@numba.njit(cache=True)
def velocity_seen(vij, v_i, vw_j, j_free):
    """v_i - v_j, with the wall's extrapolated velocity ``vw`` for a fixed j (3-tuple)."""
    if j_free:
        return vij
    return (v_i[0] - vw_j[0], v_i[1] - vw_j[1], v_i[2] - vw_j[2])


@numba.njit(cache=True)
def momentum_prepare(p, rho):
    r"""Per particle, once: :math:`p/\rho^2` and :math:`1/\rho` (a division costs several
    multiplications; per pair it would be paid about 20 times per particle)."""
    inv = 1.0 / rho
    return p * inv * inv, inv


@numba.njit(cache=True)
def modified_pressure_prepare(p, rho, x, rho0, grav_h, p_level):
    r"""Per particle, once: :math:`p_\mathrm{mod}/\rho^2` and :math:`1/\rho` with Filho's
    (2019) modified pressure :math:`p_\mathrm{mod} = p - \rho_0\mathbf g\cdot\mathbf x -
    p_\mathrm{level}`, i.e. :math:`p - p_0 - \rho_0 g (H - y)` for gravity along -y."""
    inv = 1.0 / rho
    p_mod = p - rho0 * dot3(grav_h, x) - p_level
    return p_mod * inv * inv, inv


@numba.njit(cache=True)
def add_body_force_modified_finish(i, acc, dv, rho_i, grav, grav_h, rho0):
    r"""dv_i += acc + b - (rho0 / rho_i) g: with the modified pressure, the hydrostatic part
    of the pressure gradient, :math:`\nabla p_h/\rho = \rho_0\mathbf g/\rho`, is taken out of
    the discrete sum and applied exactly (b: the whole body force, gravity included)."""
    f = rho0 / rho_i
    for k in range(dv.shape[1]):
        dv[i, k] += acc[k] + grav[k] - f * grav_h[k]


@numba.njit(cache=True)
def momentum_pair(
    j_free,
    xij,
    r2,
    F,
    eta2,
    m_j,
    pr_i,
    pr_j,
    inv_rho_i,
    inv_rho_j,
    vij,
    v_i,
    vw_j,
    nu,
    wall_suction,
):
    r"""Symmetric pressure gradient and Morris viscosity, one pair:

    .. math:: -m_j\Big(\frac{p_i}{\rho_i^2} + \frac{p_j}{\rho_j^2}\Big)\nabla_i W_{ij}
              + \nu m_j\Big(\frac1{\rho_i} + \frac1{\rho_j}\Big)
                \frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}\mathbf v_{ij}

    (:math:`\mu = \rho\nu`, so :math:`m_j(\mu_i + \mu_j)/(\rho_i\rho_j) = \nu m_j(1/\rho_i +
    1/\rho_j)`), with ``pr`` = :math:`p/\rho^2` and ``inv_rho`` from :func:`momentum_prepare`.
    A fixed j (a wall) enters the viscous term with its extrapolated velocity ``vw``; with
    ``wall_suction`` False its pressure term is taken as at least 0."""
    s = pr_i + pr_j
    if not j_free and not wall_suction and s < 0.0:
        s = 0.0
    c = -m_j * s * F
    a0 = c * xij[0]
    a1 = c * xij[1]
    a2 = c * xij[2]
    if nu > 0.0:
        u = velocity_seen(vij, v_i, vw_j, j_free)
        visc = nu * m_j * (inv_rho_j + inv_rho_i) * brookshaw_weight(F, r2, eta2)
        a0 += visc * u[0]
        a1 += visc * u[1]
        a2 += visc * u[2]
    return (a0, a1, a2)


@numba.njit(cache=True)
def add_body_force_finish(i, acc, dv, grav):
    """dv_i += acc + g (the body force per unit mass)."""
    for k in range(dv.shape[1]):
        dv[i, k] += acc[k] + grav[k]


@numba.njit(cache=True)
def artificial_viscosity_pair(
    j_free, xij, r2, F, eta2, h, m_j, rho_i, rho_j, vij, v_i, vw_j, alpha_c
):
    r"""Monaghan (1992): :math:`-m_j\Pi_{ij}\nabla_i W_{ij}` with
    :math:`\Pi_{ij} = -\alpha c_0 h\,\mu_{ij}/\bar\rho_{ij}`,
    :math:`\mu_{ij} = \mathbf v_{ij}\cdot\mathbf x_{ij}/(r^2 + \eta^2)` for approaching
    particles (0 otherwise); ``alpha_c`` = :math:`\alpha c_0`."""
    # approaching pairs only, without a branch: whether a pair approaches is a coin toss once
    # the fluid moves, and the mispredicted branch cost 7 % of the dam break's pair loop
    vx = min(dot3(velocity_seen(vij, v_i, vw_j, j_free), xij), 0.0)
    c = m_j * alpha_c * h * vx / (r2 + eta2) * 2.0 / (rho_i + rho_j) * F
    return (c * xij[0], c * xij[1], c * xij[2])
