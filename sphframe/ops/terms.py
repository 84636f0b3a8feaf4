r"""The generic pair functions: those of the lecture's operators, and the helpers a plugin's own
pair function may call (imports numba; public as ``sphframe.api.terms``).

One implementation: the public operators of :mod:`sphframe.ops` run these functions through
:func:`sphframe.ops.run.run_terms`, and the first-party equations that compute the same sums
(summation and Shepard density, the continuity forms) hand the very same functions to the
framework as :class:`~sphframe.compile.fusion.PairTerm` objects. A pair function that belongs
to one plugin (the momentum equation's, delta-SPH's, particle shifting's, the Adami wall's, the
diffusion equation's) lives beside that plugin in ``sphframe_plugins``, written with the helpers
here (:func:`dot3`, :func:`brookshaw_weight`, :func:`laplacian_brookshaw_pair`).

Each is a scalar ``@numba.njit`` function of named pair quantities (see
:mod:`sphframe.compile.fusion`): ``xij``, ``vij`` and ``gradW`` are 3-tuples, ``F`` is
:math:`\frac1r\frac{\partial W}{\partial r}` (so :math:`\nabla_i W_{ij} = F\mathbf x_{ij}`),
``vol_j`` the volume :math:`V_j = m_j/\rho_j`, :math:`\eta^2 = 10^{-4}h^2`, and ``rho_j``,
``v_i`` ... the values of the fields at i and j (3-tuples for vectors). Every function here is
checked in the tests against a numpy brute force over all pairs.
"""

import numba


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


# ---- approximation, gradient, divergence ----------------------------------------------------
@numba.njit(cache=True)
def approximation_pair(W, vol_j, f_j):
    r"""Particle approximation :math:`\langle f\rangle_i = \sum_j V_j f_j W_{ij}` (the pair
    (i, i) included)."""
    return vol_j * f_j * W


@numba.njit(cache=True)
def gradient_plain_pair(gradW, vol_j, f_j):
    r"""Gradient form 1, :math:`\sum_j V_j f_j\nabla_i W_{ij}` (3-tuple)."""
    s = vol_j * f_j
    return (s * gradW[0], s * gradW[1], s * gradW[2])


@numba.njit(cache=True)
def gradient_difference_pair(gradW, vol_j, f_i, f_j):
    r"""Gradient form 2, :math:`\sum_j V_j (f_j - f_i)\nabla_i W_{ij}`, zero for a constant
    on any particle set (3-tuple)."""
    s = vol_j * (f_j - f_i)
    return (s * gradW[0], s * gradW[1], s * gradW[2])


@numba.njit(cache=True)
def gradient_symmetric_pair(gradW, m_j, rho_i, rho_j, f_i, f_j):
    r"""Gradient form 3, :math:`\rho_i\sum_j m_j (f_i/\rho_i^2 + f_j/\rho_j^2)\nabla_i
    W_{ij}`, the pressure-gradient form (Monaghan 1992; 3-tuple)."""
    s = rho_i * m_j * (f_i / (rho_i * rho_i) + f_j / (rho_j * rho_j))
    return (s * gradW[0], s * gradW[1], s * gradW[2])


@numba.njit(cache=True)
def divergence_plain_pair(gradW, v_j, vol_j):
    r"""Divergence, plain form, :math:`\sum_j V_j\mathbf v_j\cdot\nabla_i W_{ij}`."""
    return vol_j * dot3(v_j, gradW)


@numba.njit(cache=True)
def divergence_difference_pair(gradW, vij, vol_j):
    r"""Divergence, difference form, :math:`\sum_j V_j(\mathbf v_j - \mathbf v_i)\cdot
    \nabla_i W_{ij}`, zero for a uniform field on any particle set."""
    return -vol_j * dot3(vij, gradW)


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


# ---- Laplacian ------------------------------------------------------------------------------
@numba.njit(cache=True)
def laplacian_brookshaw_pair(F, r2, eta2, vol_j, f_i, f_j):
    r"""Brookshaw's (1985) Laplacian of f, :math:`2\sum_j V_j(f_i - f_j)\frac{\mathbf x_{ij}
    \cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}` (F < 0, so this approximates
    :math:`+\nabla^2 f`)."""
    return 2.0 * vol_j * (f_i - f_j) * brookshaw_weight(F, r2, eta2)


@numba.njit(cache=True)
def laplacian_w2_pair(r, F, h, dim, vol_j, f_i, f_j, norm, d2wdq2):
    r"""Second-derivative Laplacian of f, :math:`\sum_j V_j (f_j - f_i)\nabla^2 W_{ij}` with
    :math:`\nabla^2 W = \frac{\sigma_d}{h^{d+2}}\big(w''(q) + (d - 1)\,w'(q)/q\big)
    = \frac{\sigma_d}{h^{d+2}} w''(q) + (d - 1) F`; ``norm`` is :math:`\sigma_d/h^d` and
    ``d2wdq2`` the kernel's njit :math:`w''(q)` (both constants of the term)."""
    lap_w = norm / (h * h) * d2wdq2(r / h) + (dim - 1) * F
    return vol_j * (f_j - f_i) * lap_w
