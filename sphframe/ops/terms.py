r"""The pair terms of the lecture's operators and of the first-party equations (imports numba).

One implementation: the equations hand these functions to the framework as
:class:`~sphframe.compile.fusion.PairTerm` objects, and the public operators of :mod:`sphframe.ops`
(summation and Shepard density, the continuity forms, the Brookshaw Laplacian) run the very same
functions through :func:`sphframe.ops.run_terms`. Each is a scalar ``@numba.njit`` function of
named pair quantities (see :mod:`sphframe.compile.fusion`): ``xij``, ``vij`` and ``gradW`` are 3-tuples,
``F`` is :math:`\frac1r\frac{\partial W}{\partial r}` (so :math:`\nabla_i W_{ij} = F\mathbf
x_{ij}`), ``vol_j`` the volume :math:`V_j = m_j/\rho_j`, :math:`\eta^2 = 10^{-4}h^2`, and
``rho_j``, ``v_i`` ... the values of the fields at i and j (3-tuples for vectors).
Every function here is checked in the tests against a numpy brute force over all pairs.
"""

import numba
import numpy as np


@numba.njit(cache=True)
def dot3(a, b):
    """Dot product of two 3-tuples."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True)
def brookshaw_weight(F, r2, eta2):
    r""":math:`\mathbf x_{ij}\cdot\nabla_i W_{ij}/(r_{ij}^2 + \eta^2) = F r^2/(r^2 + \eta^2)`,
    the weight of the Brookshaw (1985) Laplacian, finite at r = 0."""
    return F * r2 / (r2 + eta2)


# ---- density --------------------------------------------------------------------------------
@numba.njit(cache=True)
def summation_pair(W, m_j):
    r"""Summation density :math:`\rho_i = \sum_j m_j W_{ij}` (the pair (i, i) included)."""
    return m_j * W


@numba.njit(cache=True)
def shepard_pair(W, m_j, vol_j):
    r"""The two sums of Shepard's normalised density
    :math:`\rho_i = \sum_j m_j W_{ij} / \sum_j V_j W_{ij}`."""
    return m_j * W, vol_j * W


@numba.njit(cache=True)
def shepard_finish(i, mass, volume, rho):
    """rho_i = (sum_j m_j W_ij) / (sum_j V_j W_ij)."""
    rho[i] = mass / volume if volume > 0.0 else rho[i]


# ---- continuity -----------------------------------------------------------------------------
@numba.njit(cache=True)
def continuity_direct_pair(F, xij, v_j, vol_j):
    r"""Form 1, :math:`-\rho_i\sum_j V_j\mathbf v_j\cdot\nabla_i W_{ij}`, without the
    :math:`\rho_i` (applied by :func:`times_rho_finish`)."""
    return -vol_j * F * dot3(v_j, xij)


@numba.njit(cache=True)
def continuity_difference_pair(F, xij, vij, vol_j):
    r"""Form 2, :math:`\rho_i\sum_j V_j\mathbf v_{ij}\cdot\nabla_i W_{ij}`, without the
    :math:`\rho_i`."""
    return vol_j * F * dot3(vij, xij)


@numba.njit(cache=True)
def times_rho_finish(i, acc, rho, drho):
    """drho_i += rho_i * acc (forms 1 and 2)."""
    drho[i] += rho[i] * acc


@numba.njit(cache=True)
def continuity_monaghan_pair(F, xij, vij, m_j):
    r"""Form 3 (Monaghan 1992), :math:`\sum_j m_j\mathbf v_{ij}\cdot\nabla_i W_{ij}`."""
    return m_j * F * dot3(vij, xij)


# ---- diffusion ------------------------------------------------------------------------------
@numba.njit(cache=True)
def laplacian_brookshaw_pair(F, r2, eta2, vol_j, f_i, f_j):
    r"""Brookshaw's (1985) Laplacian of f, :math:`2\sum_j V_j(f_i - f_j)\frac{\mathbf x_{ij}
    \cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}` (F < 0, so this approximates
    :math:`+\nabla^2 f`)."""
    return 2.0 * vol_j * (f_i - f_j) * brookshaw_weight(F, r2, eta2)


@numba.njit(cache=True)
def brookshaw_pair(F, r2, eta2, vol_j, T_i, T_j, D):
    r"""Diffusion :math:`D\nabla^2 T` with Brookshaw's Laplacian (the lecture's, after Filho)."""
    return D * laplacian_brookshaw_pair(F, r2, eta2, vol_j, T_i, T_j)


# ---- momentum -------------------------------------------------------------------------------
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
def momentum_pair(j_free, xij, r2, F, eta2, m_j, pr_i, pr_j, inv_rho_i, inv_rho_j, vij, v_i,
                  vw_j, nu, wall_suction):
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
def artificial_viscosity_pair(j_free, xij, r2, F, eta2, h, m_j, rho_i, rho_j, vij, v_i, vw_j,
                              alpha_c):
    r"""Monaghan (1992): :math:`-m_j\Pi_{ij}\nabla_i W_{ij}` with
    :math:`\Pi_{ij} = -\alpha c_0 h\,\mu_{ij}/\bar\rho_{ij}`,
    :math:`\mu_{ij} = \mathbf v_{ij}\cdot\mathbf x_{ij}/(r^2 + \eta^2)` for approaching
    particles (0 otherwise); ``alpha_c`` = :math:`\alpha c_0`."""
    # approaching pairs only, without a branch: whether a pair approaches is a coin toss once
    # the fluid moves, and the mispredicted branch cost 7 % of the dam break's pair loop
    vx = min(dot3(velocity_seen(vij, v_i, vw_j, j_free), xij), 0.0)
    c = m_j * alpha_c * h * vx / (r2 + eta2) * 2.0 / (rho_i + rho_j) * F
    return (c * xij[0], c * xij[1], c * xij[2])


# ---- density diffusion ----------------------------------------------------------------------
@numba.njit(cache=True)
def delta_sph_pair(xij, r2, F, eta2, vol_j, rho_i, rho_j, coeff, correct, grav, rho0, c0,
                   eos_k, excess_density):
    r"""Molteni & Colagrossi (2009) density diffusion, one pair:
    :math:`2\delta h c_0\,V_j\psi_{ij}\,\mathbf x_{ji}\cdot\nabla_i W_{ij}/(r^2 + \eta^2)`
    with :math:`\psi_{ij} = \rho_j - \rho_i`, less (``correct``) its hydrostatic part
    :math:`\rho(\rho_0\mathbf g\cdot\mathbf x_{ji}) - \rho_0` from the inverse equation of state
    (Fourtakas et al. 2019). ``coeff`` = :math:`2\delta h c_0`."""
    psi = rho_j - rho_i
    if correct:
        psi -= excess_density(-rho0 * dot3(grav, xij), rho0, c0, eos_k)  # p_h = rho0 g.x_ji
    return -coeff * vol_j * psi * brookshaw_weight(F, r2, eta2)


# ---- particle shifting ----------------------------------------------------------------------
@numba.njit(cache=True)
def shifting_pair(xij, W, F, vol_j, w_dx, big_r, n_exp):
    r""":math:`[1 + R(W_{ij}/W(\Delta x))^n]\,V_j\nabla_i W_{ij}` (Sun et al. 2017's law with
    Monaghan's 2000 anti-clumping term); the integer power by multiplications."""
    c = 1.0
    if big_r > 0.0:
        ratio = W / w_dx
        pw = 1.0
        for _ in range(n_exp):
            pw *= ratio
        c += big_r * pw
    c *= vol_j * F
    return (c * xij[0], c * xij[1], c * xij[2])


@numba.njit(cache=True)
def shifting_finish(i, acc, vs, coeff, vmax):
    r""":math:`\delta\mathbf v_i = -C U h\sum_j[\dots]`, capped at :math:`|\delta\mathbf v_i|
    \le` ``vmax``."""
    s0 = -coeff * acc[0]
    s1 = -coeff * acc[1]
    s2 = -coeff * acc[2]
    mag = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    if vmax > 0.0 and mag > vmax:
        f = vmax / mag
        s0 *= f
        s1 *= f
        s2 *= f
    dim = vs.shape[1]
    vs[i, 0] = s0
    if dim > 1:
        vs[i, 1] = s1
    if dim > 2:
        vs[i, 2] = s2


@numba.njit(cache=True)
def shifting_advection_pair(xij, F, vol_j, vij, vs_i):
    r""":math:`V_j(\mathbf v_j - \mathbf v_i)(\delta\mathbf v_i\cdot\nabla_i W_{ij})`, the
    advection of the velocity along the shift (Lind et al. 2012)."""
    c = -vol_j * F * dot3(vs_i, xij)
    return (c * vij[0], c * vij[1], c * vij[2])


# ---- generalised wall (Adami, Hu & Adams 2012) ----------------------------------------------
@numba.njit(cache=True)
def adami_wall_pair(j_free, xij, W, p_j, rho_j, v_j, grav):
    r"""The Shepard sums of a wall particle over its fluid neighbours:
    :math:`\sum_f W_{wf}`, :math:`\sum_f p_f W_{wf}`, :math:`\sum_f\rho_f(\mathbf g\cdot
    \mathbf x_{wf})W_{wf}` and :math:`\sum_f\mathbf v_f W_{wf}`."""
    if not j_free:
        return 0.0, 0.0, 0.0, (0.0, 0.0, 0.0)
    return W, p_j * W, rho_j * dot3(grav, xij) * W, (v_j[0] * W, v_j[1] * W, v_j[2] * W)


@numba.njit(cache=True)
def adami_wall_finish(i, sw, sp, sg, sv, p, rho, m, vw, wall_volume, no_slip, clamp, rho0, c0,
                      eos_k, excess_density):
    r"""Wall pressure :math:`p_w = (\sum p_f W + \mathbf g\cdot\sum\rho_f\mathbf x_{wf}W)/\sum W`
    (0 without fluid neighbours; at least 0 with ``clamp``), density from the inverse equation
    of state, mass :math:`\rho_w V_w`, and the no-slip velocity
    :math:`2\mathbf v_\mathrm{wall} - \tilde{\mathbf v}_w` of a resting wall."""
    dim = vw.shape[1]
    pw = (sp + sg) / sw if sw > 0.0 else 0.0
    if clamp and pw < 0.0:
        pw = 0.0
    p[i] = pw
    rho[i] = rho0 + excess_density(pw, rho0, c0, eos_k)
    m[i] = rho[i] * wall_volume[i]
    for k in range(dim):
        vw[i, k] = -sv[k] / sw if (no_slip and sw > 0.0) else 0.0
