r"""Naive numpy oracles of the first-party pair terms, over all pairs (O(n²)).

Written from the formulas in the equations' docstrings, with nothing from the generated loops:
no import of :mod:`sphframe.compile.fusion`, :mod:`sphframe.ops` or of the njit pair functions,
and the cubic spline written out again here (:func:`cubic_w`, :func:`cubic_f`; checked against
``Kernel.W``/``Kernel.F`` in the tests). Every pair (i, j) with :math:`r_{ij} < R = 2h` is
visited, with the minimum image along periodic axes.

Each oracle returns ``(value, scale)``: ``scale`` is, per particle (and component), the sum of
the absolute values of everything that is added up to make ``value``. The rounding error of a
floating-point sum is bounded by a small multiple of :math:`\varepsilon` times that sum (Higham
2002, *Accuracy and Stability of Numerical Algorithms*, §4.2), whatever the order of the
additions, so ``|loop - oracle| <= rtol * scale`` is the right test even where the sum cancels
to nearly nothing; relative to the value itself it would not be.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SIGMA = {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi}


# ---- the cubic spline, again ----------------------------------------------------------------
def cubic_w(r: np.ndarray, h: float, dim: int) -> np.ndarray:
    r"""Monaghan & Lattanzio (1985): :math:`\sigma_d h^{-d}` times :math:`1 - \tfrac32q^2 +
    \tfrac34q^3` on [0, 1), :math:`\tfrac14(2 - q)^3` on [1, 2), 0 beyond."""
    q = np.asarray(r, float) / h
    w = np.where(
        q < 1.0,
        1.0 - 1.5 * q**2 + 0.75 * q**3,
        np.where(q < 2.0, 0.25 * (2.0 - np.minimum(q, 2.0)) ** 3, 0.0),
    )
    return SIGMA[dim] / h**dim * w


def cubic_f(r: np.ndarray, h: float, dim: int) -> np.ndarray:
    r""":math:`F = \frac1r\frac{\partial W}{\partial r} = \sigma_d h^{-d-2}\,w'(q)/q`, with
    :math:`w'(q)/q = -3 + \tfrac94 q` on [0, 1) (finite at q = 0 in closed form) and
    :math:`-\tfrac34(2 - q)^2/q` on [1, 2)."""
    q = np.asarray(r, float) / h
    qs = np.where(q > 0.5, q, 1.0)  # no division by q where the inner branch applies
    f = np.where(
        q < 1.0,
        -3.0 + 2.25 * q,
        np.where(q < 2.0, -0.75 * (2.0 - np.minimum(q, 2.0)) ** 2 / qs, 0.0),
    )
    return SIGMA[dim] / h ** (dim + 2) * f


# ---- all pairs -------------------------------------------------------------------------------
@dataclass
class Pairs:
    """Every pair of a particle set: ``xij[i, j] = x_i - x_j`` (minimum image, padded to 3
    components), ``r``, ``W``, ``F`` and the masks of pairs within the support."""

    x: np.ndarray
    h: float
    period: np.ndarray
    nfree: int  # particles [0, nfree) are free (fluid), the rest fixed (walls)

    def __post_init__(self) -> None:
        n, dim = self.x.shape
        self.n, self.dim = n, dim
        d = self.x[:, None, :] - self.x[None, :, :]
        for k in range(dim):
            L = self.period[k]
            if L > 0:
                d[..., k] -= L * np.round(d[..., k] / L)
        self.xij = np.zeros((n, n, 3))
        self.xij[..., :dim] = d
        self.r2 = (d * d).sum(axis=-1)
        self.r = np.sqrt(self.r2)
        inside = self.r < 2.0 * self.h
        self.with_self = inside  # pairs within the support, (i, i) included
        self.others = inside & ~np.eye(n, dtype=bool)  # ... excluded
        self.W = np.where(inside, cubic_w(self.r, self.h, dim), 0.0)
        self.F = np.where(inside, cubic_f(self.r, self.h, dim), 0.0)
        self.eta2 = 1e-4 * self.h * self.h
        #: x_ij . grad_i W_ij / (r^2 + eta^2) = F r^2 / (r^2 + eta^2)
        self.brook = self.F * self.r2 / (self.r2 + self.eta2)
        self.j_free = np.zeros(n, bool)
        self.j_free[: self.nfree] = True

    def gradW(self) -> np.ndarray:
        return self.F[..., None] * self.xij

    def pad(self, v: np.ndarray) -> np.ndarray:
        """A (n, dim) vector field padded to (n, 3)."""
        out = np.zeros((v.shape[0], 3))
        out[:, : v.shape[1]] = v
        return out


def rowsum(terms: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sum over j, sum of |.| over j) of per-pair terms (n, n) or (n, n, 3) within ``mask``."""
    m = mask if terms.ndim == 2 else mask[..., None]
    t = np.where(m, terms, 0.0)
    return t.sum(axis=1), np.abs(t).sum(axis=1)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(axis=-1)


def adot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The scale of ``dot(a, b)``: the sum of the absolute values of its products."""
    return np.abs(a * b).sum(axis=-1)


# ---- density ---------------------------------------------------------------------------------
def summation_density(P: Pairs, m):
    r""":math:`\rho_i = \sum_j m_j W_{ij}`, (i, i) included."""
    return rowsum(m[None, :] * P.W, P.with_self)


def shepard_density(P: Pairs, m, rho):
    r""":math:`\rho_i = \sum_j m_j W_{ij} / \sum_j V_j W_{ij}`, :math:`V_j = m_j/\rho_j`."""
    num, _ = rowsum(m[None, :] * P.W, P.with_self)
    den, _ = rowsum((m / rho)[None, :] * P.W, P.with_self)
    val = num / den
    return val, np.abs(val)


def continuity(P: Pairs, form: int, m, rho, v):
    r"""The three forms of :class:`Continuity`:
    (1) :math:`-\rho_i\sum_j V_j\mathbf v_j\cdot\nabla_iW_{ij}`,
    (2) :math:`\rho_i\sum_j V_j\mathbf v_{ij}\cdot\nabla_iW_{ij}`,
    (3) :math:`\sum_j m_j\mathbf v_{ij}\cdot\nabla_iW_{ij}`."""
    v3 = P.pad(v)
    g = P.gradW()
    vol = m / rho
    if form == 1:
        s, _ = rowsum(-vol[None, :] * dot(v3[None, :, :], g), P.others)
        _, a = rowsum(vol[None, :] * adot(v3[None, :, :], g), P.others)
        return rho * s, rho * a
    vij = v3[:, None, :] - v3[None, :, :]
    # the scale counts v_i and v_j apart (v_ij itself may cancel)
    vabs = adot(v3[:, None, :], g) + adot(v3[None, :, :], g)
    if form == 2:
        s, _ = rowsum(vol[None, :] * dot(vij, g), P.others)
        _, a = rowsum(vol[None, :] * vabs, P.others)
        return rho * s, rho * a
    s, _ = rowsum(m[None, :] * dot(vij, g), P.others)
    _, a = rowsum(m[None, :] * vabs, P.others)
    return s, a


def brookshaw(P: Pairs, m, rho, T, D):
    r""":math:`2D\sum_j V_j (T_i - T_j)\,\mathbf x_{ij}\cdot\nabla_i W_{ij}/(r^2 + \eta^2)`."""
    vol = m / rho
    c = 2.0 * D * vol[None, :] * P.brook
    s, _ = rowsum(c * (T[:, None] - T[None, :]), P.others)
    _, a = rowsum(np.abs(c) * (np.abs(T[:, None]) + np.abs(T[None, :])), P.others)
    return s, a


# ---- momentum --------------------------------------------------------------------------------
def seen_velocity(P: Pairs, v, vw):
    r""":math:`\mathbf v_i - \mathbf v_j`, with the wall velocity ``vw`` for a fixed j."""
    v3 = P.pad(v)
    vj = np.where(P.j_free[:, None], v3, P.pad(vw) if vw is not None else v3)
    return v3[:, None, :] - vj[None, :, :], np.abs(v3)[:, None, :] + np.abs(vj)[None, :, :]


def momentum(P: Pairs, m, rho, p, v, vw, nu, g, wall_suction):
    r"""Symmetric pressure gradient, Morris viscosity and a body force (see :class:`Momentum`):

    .. math:: -\sum_j m_j(p_i/\rho_i^2 + p_j/\rho_j^2)\nabla_iW_{ij}
              + \sum_j \nu m_j(1/\rho_i + 1/\rho_j)\frac{\mathbf x_{ij}\cdot\nabla_iW_{ij}}
              {r^2 + \eta^2}(\mathbf v_i - \mathbf v_j) + \mathbf g

    A fixed j enters with its ``vw``; without ``wall_suction`` its pressure factor is
    :math:`\max(p_i/\rho_i^2 + p_j/\rho_j^2, 0)`."""
    pr = p / rho**2
    s = pr[:, None] + pr[None, :]
    if not wall_suction:
        s = np.where(P.j_free[None, :], s, np.maximum(s, 0.0))
    sabs = np.abs(pr)[:, None] + np.abs(pr)[None, :]
    g_ = P.gradW()
    press = -(m[None, :] * s)[..., None] * g_
    press_abs = (m[None, :] * sabs)[..., None] * np.abs(g_)
    u, uabs = seen_velocity(P, v, vw)
    c = nu * m[None, :] * (1.0 / rho[:, None] + 1.0 / rho[None, :]) * P.brook
    visc = c[..., None] * u
    visc_abs = np.abs(c)[..., None] * uabs
    val, _ = rowsum(press + visc, P.others)
    _, a = rowsum(press_abs + visc_abs, P.others)
    g3 = np.zeros(3)
    g3[: len(g)] = g
    return val + g3[None, :], a + np.abs(g3)[None, :]


def artificial_viscosity(P: Pairs, m, rho, v, vw, alpha, c0):
    r"""Monaghan (1992): :math:`-\sum_j m_j\Pi_{ij}\nabla_iW_{ij}`, :math:`\Pi_{ij} =
    -\alpha c_0 h\mu_{ij}/\bar\rho_{ij}` with :math:`\mu_{ij} = \mathbf v_{ij}\cdot\mathbf
    x_{ij}/(r^2 + \eta^2)` where the pair approaches (:math:`\mathbf v_{ij}\cdot\mathbf x_{ij}
    < 0`), else 0."""
    u, uabs = seen_velocity(P, v, vw)
    vx = dot(u, P.xij)
    mu = vx / (P.r2 + P.eta2)
    rhobar = 0.5 * (rho[:, None] + rho[None, :])
    Pi = np.where(vx < 0.0, -alpha * c0 * P.h * mu / rhobar, 0.0)
    g_ = P.gradW()
    val, _ = rowsum(-(m[None, :] * Pi)[..., None] * g_, P.others)
    mu_abs = dot(uabs, np.abs(P.xij)) / (P.r2 + P.eta2)
    Pi_abs = np.where(vx < 0.0, alpha * c0 * P.h * mu_abs / rhobar, 0.0)
    _, a = rowsum((m[None, :] * Pi_abs)[..., None] * np.abs(g_), P.others)
    return val, a


# ---- equations of state (inverse) ------------------------------------------------------------
def tait_inverse(p, rho0, c0, gamma):
    r""":math:`\rho_0(1 + p/B)^{1/\gamma}`, :math:`B = \rho_0c_0^2/\gamma`."""
    B = rho0 * c0 * c0 / gamma
    return rho0 * (1.0 + np.asarray(p, float) / B) ** (1.0 / gamma)


def linear_inverse(p, rho0, c0):
    r""":math:`\rho_0 + p/c_0^2`."""
    return rho0 + np.asarray(p, float) / (c0 * c0)


def delta_sph(P: Pairs, m, rho, delta, c0, rho0=None, g=None, inverse=None):
    r"""Molteni & Colagrossi (2009):
    :math:`2\delta hc_0\sum_j V_j\psi_{ij}\,\mathbf x_{ji}\cdot\nabla_iW_{ij}/(r^2 + \eta^2)`,
    :math:`\psi_{ij} = \rho_j - \rho_i`, less (when ``inverse`` is given) the hydrostatic part
    :math:`\rho(\rho_0\mathbf g\cdot\mathbf x_{ji}) - \rho_0` (Fourtakas et al. 2019)."""
    vol = m / rho
    c = 2.0 * delta * P.h * c0 * vol[None, :] * (-P.brook)  # x_ji . grad = -x_ij . grad
    psi = rho[None, :] - rho[:, None]
    psi_abs = rho[None, :] + rho[:, None]
    if inverse is not None:
        g3 = np.zeros(3)
        g3[: len(g)] = g
        ph = rho0 * dot(-P.xij, g3[None, None, :])  # rho0 g . x_ji
        hyd = inverse(ph) - rho0
        psi = psi - hyd
        # rho(p) - rho0 rounds relative to rho0, and p_h relative to rho0 |g_k x_k|
        ph_abs = rho0 * adot(P.xij, g3[None, None, :])
        dp = 1e-6 * (ph_abs + 1.0)
        drdp = np.abs(inverse(ph + dp) - inverse(ph - dp)) / (2 * dp)
        psi_abs = psi_abs + np.abs(inverse(ph)) + rho0 + drdp * ph_abs
    s, _ = rowsum(c * psi, P.others)
    _, a = rowsum(np.abs(c) * psi_abs, P.others)
    return s, a


# ---- particle shifting -----------------------------------------------------------------------
def shifting(P: Pairs, m, rho, v, dx, C, R, n, max_fraction):
    r"""Sun et al. (2017) as a velocity: :math:`\delta\mathbf v_i = -CUh\sum_j[1 + R(W_{ij}/
    W(\Delta x))^n]V_j\nabla_iW_{ij}`, capped at :math:`|\delta\mathbf v_i| \le`
    ``max_fraction`` U, U the largest speed of the free particles. Returns ``(dv_shift,
    scale)`` for every particle (rows of fixed particles are not meaningful)."""
    U = float(np.sqrt((v[: P.nfree] ** 2).sum(axis=1)).max()) if P.nfree else 0.0
    wdx = float(cubic_w(np.array([dx]), P.h, P.dim)[0])
    vol = m / rho
    fac = (1.0 + R * (P.W / wdx) ** n) * vol[None, :]
    g_ = P.gradW()
    s, a = rowsum(fac[..., None] * g_, P.others)
    vs = -C * U * P.h * s
    scale = C * U * P.h * a
    mag = np.sqrt((vs**2).sum(axis=1))
    vmax = max_fraction * U
    over = (mag > vmax) & (vmax > 0)
    f = np.where(over, vmax / np.where(mag > 0, mag, 1.0), 1.0)
    return vs * f[:, None], scale * f[:, None]


def shifting_advection(P: Pairs, m, rho, v, vs):
    r"""Lind et al. (2012): :math:`\sum_j V_j(\mathbf v_j - \mathbf v_i)(\delta\mathbf v_i\cdot
    \nabla_iW_{ij})`."""
    v3, vs3 = P.pad(v), P.pad(vs)
    vol = m / rho
    g_ = P.gradW()
    proj = dot(vs3[:, None, :], g_)  # dv_i . grad_i W_ij
    vji = v3[None, :, :] - v3[:, None, :]
    val, _ = rowsum((vol[None, :] * proj)[..., None] * vji, P.others)
    absv = np.abs(v3[None, :, :]) + np.abs(v3[:, None, :])
    _, a = rowsum((vol[None, :] * adot(vs3[:, None, :], g_))[..., None] * absv, P.others)
    return val, a


# ---- the generalised wall --------------------------------------------------------------------
def adami_wall(P: Pairs, p, rho, v, wall_volume, g, no_slip, clamp, inverse):
    r"""Adami, Hu & Adams (2012) for every fixed particle w, over its free neighbours f:
    :math:`p_w = (\sum_f p_fW_{wf} + \mathbf g\cdot\sum_f\rho_f\mathbf x_{wf}W_{wf})/
    \sum_fW_{wf}` (0 without fluid neighbours, at least 0 with ``clamp``),
    :math:`\rho_w = \rho(p_w)`, :math:`m_w = \rho_wV_w`, :math:`\mathbf v_w =
    -\tilde{\mathbf v}_w` for no-slip (a resting wall), :math:`\tilde{\mathbf v}_w -
    2(\tilde{\mathbf v}_w\cdot\mathbf n)\mathbf n` for free-slip, with
    :math:`\tilde{\mathbf v}_w = \sum_f\mathbf v_fW_{wf}/\sum_fW_{wf}` and
    :math:`\mathbf n` the unit :math:`\sum_f\nabla_wW_{wf}`.

    Returns a dict of (value, scale) for p, rho, m and vw, over the wall rows only."""
    rows = slice(P.nfree, P.n)
    mask = P.with_self[rows] & P.j_free[None, :]
    W = np.where(mask, P.W[rows], 0.0)
    g3 = np.zeros(3)
    g3[: len(g)] = g
    gx = dot(P.xij[rows], g3[None, None, :])
    gx_abs = adot(P.xij[rows], g3[None, None, :])
    sw = W.sum(axis=1)
    sp = (W * p[None, :]).sum(axis=1)
    sg = (W * rho[None, :] * gx).sum(axis=1)
    ok = sw > 0
    safe = np.where(ok, sw, 1.0)
    pw = np.where(ok, (sp + sg) / safe, 0.0)
    pw_abs = np.where(
        ok,
        ((W * np.abs(p)[None, :]).sum(axis=1) + (W * np.abs(rho)[None, :] * gx_abs).sum(axis=1))
        / safe,
        0.0,
    )
    if clamp:
        pw_abs = np.where(pw < 0, 0.0, pw_abs)
        pw = np.maximum(pw, 0.0)
    rw = inverse(pw)
    # d rho / d p by a central difference, to carry the pressure's rounding into rho
    dp = 1e-6 * (np.abs(pw) + 1.0)
    drdp = np.abs(inverse(pw + dp) - inverse(pw - dp)) / (2 * dp)
    rw_abs = np.abs(rw) + drdp * pw_abs
    V = wall_volume[rows]
    v3 = P.pad(v)
    sv = W @ v3
    sv_abs = W @ np.abs(v3)
    if no_slip:
        vw = np.where(ok[:, None], -sv / safe[:, None], 0.0)
        vw_abs = np.where(ok[:, None], sv_abs / safe[:, None], 0.0)
    else:
        # mirrored across the wall: tangential kept, normal reversed; n along sum_f grad W_wf
        F = np.where(mask, P.F[rows], 0.0)
        sn = (F[..., None] * P.xij[rows]).sum(axis=1)
        n2 = (sn * sn).sum(axis=1)
        n = np.where(n2[:, None] > 0, sn / np.sqrt(np.where(n2 > 0, n2, 1.0))[:, None], 0.0)
        vt = np.where(ok[:, None], sv / safe[:, None], 0.0)
        vw = vt - 2.0 * (vt * n).sum(axis=1)[:, None] * n
        # each component mixes all three of the interpolated velocity's (the projection)
        vw_abs = np.where(ok[:, None], 3.0 * sv_abs.sum(axis=1)[:, None] / safe[:, None], 0.0)
    return {
        "p": (pw, pw_abs),
        "rho": (rw, rw_abs),
        "m": (rw * V, rw_abs * V),
        "vw": (vw[:, : P.dim], vw_abs[:, : P.dim]),
    }


# ---- comparing -------------------------------------------------------------------------------
def assert_close(got, want, scale, rtol: float, what: str) -> None:
    """``|got - want| <= rtol * scale`` everywhere (see the module docstring), with a report of
    the worst entry."""
    got, want, scale = (np.asarray(a, float) for a in (got, want, scale))
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    assert np.all(np.isfinite(got)), f"{what}: not finite: {got}"
    err = np.abs(got - want)
    # plus the smallest normal double: the loops are compiled with fastmath, which flushes
    # subnormal results (coordinates such as 4e-323 that hypothesis finds) to zero
    bound = rtol * scale + np.finfo(float).tiny
    bad = err > bound
    if bad.any():
        k = np.unravel_index(
            np.argmax(np.where(bad, err / np.maximum(bound, 1e-300), 0)), err.shape
        )
        raise AssertionError(
            f"{what}: {int(bad.sum())} of {bad.size} entries differ; worst at {k}: "
            f"loop {got[k]!r}, oracle {want[k]!r}, |diff| {err[k]:.3e} > {rtol:g} x scale "
            f"{scale[k]:.3e}"
        )
