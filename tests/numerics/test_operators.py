"""Accuracy of the SPH operators in :mod:`sphframe.ops` against analytic derivatives.

Set-up: cell-centred lattices of spacing dx in the unit box, m = rho0 dx^d with rho0 = 1000
(so that a missing or misplaced density factor shows up as a factor 1000, not 1), cubic
spline at h = 1.3 dx unless stated. "Interior" particles are farther than the support radius
from every edge, so their kernel support is complete; periodic boxes are used where the field
is periodic. Perturbed lattices move every particle by a uniform random offset of at most 10 %
of dx per direction (fixed seed).

Two kinds of reference are used:

* the analytic value (derivative of a polynomial or a Fourier mode); each bound is the measured
  error with a margin, and the comment says where the error comes from and what it was;
* for linear fields, the exact discrete identity the formula satisfies: the difference forms
  give :math:`\\mathsf{M}_i \\nabla f` with the moment
  :math:`\\mathsf{M}_i = -\\sum_j V_j \\mathbf{x}_{ij} \\otimes \\nabla_i W_{ij}`, computed here
  independently with numpy from :meth:`Kernel.gradW`. These hold to roundoff on any particle set
  and pin down every sign and factor.

A numpy brute-force version of every operator checks the compiled loops on a periodic, perturbed
3D set (minimum image across the box faces) and in 1D.
"""

from __future__ import annotations

import functools
import math
from typing import Literal, NamedTuple

import numba
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.spatial import cKDTree

from sphframe import ops
from sphframe.compile.kernel_eval import eval_w
from sphframe.data.neighbours import NeighbourList
from sphframe.interfaces import Kernel
from sphframe_plugins.kernels.cubic_spline import CubicSpline

RHO0 = 1000.0
JITTER = 0.1  # perturbation amplitude in units of dx


# ---- a third-party kernel: two @njit functions and a spec, nothing else --------------------
@numba.njit(cache=True)
def _wendland_w(q):
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return t * t * t * t * (2.0 * q + 1.0)
    return 0.0


@numba.njit(cache=True)
def _wendland_dwdq(q):
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * q * t * t * t
    return 0.0


class ThirdPartyWendland(Kernel):
    """Wendland C2 (support 2h) as a third-party package would write it; no second derivative."""

    kind: Literal["test_wendland"] = "test_wendland"
    dimensions = (2, 3)

    def sigma(self, dim: int) -> float:
        self.check_dimension(dim)
        return {2: 7.0 / (4.0 * math.pi), 3: 21.0 / (16.0 * math.pi)}[dim]

    def shape_functions(self):
        return _wendland_w, _wendland_dwdq


CUBIC = CubicSpline()
KERNELS = {"cubic": CUBIC, "wendland": ThirdPartyWendland()}


# ---- lattices and neighbour lists --------------------------------------------------------
def csr(x: np.ndarray, radius: float, period=None) -> NeighbourList:
    """All pairs within ``radius`` (i itself included) with scipy's k-d tree."""
    if period is None:
        rows = cKDTree(x).query_ball_point(x, radius)
        per = None
    else:
        per = np.asarray(period, dtype=float)
        xw = np.mod(x, per)
        rows = cKDTree(xw, boxsize=per).query_ball_point(xw, radius)
    return NeighbourList.from_rows([np.asarray(r, dtype=np.int64) for r in rows], radius, per)


class Case(NamedTuple):
    x: np.ndarray
    dx: float
    ck: object  # CompiledKernel
    nl: NeighbourList
    inner: np.ndarray  # complete support
    deep: np.ndarray  # complete support of every neighbour too (for summation densities)
    m: np.ndarray
    period: np.ndarray | None


@functools.cache
def case(
    n: int,
    dim: int,
    hf: float = 1.3,
    jitter: float = 0.0,
    periodic: bool = False,
    kernel: str = "cubic",
    seed: int = 1,
) -> Case:
    dx = 1.0 / n
    g = (np.arange(n) + 0.5) * dx
    x = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)
    if jitter:
        x = x + jitter * dx * np.random.default_rng(seed).uniform(-1.0, 1.0, x.shape)
    ck = KERNELS[kernel].compiled(hf * dx, dim)
    period = np.ones(dim) if periodic else None
    nl = csr(x, ck.radius, period)
    r = ck.radius
    if periodic:
        inner = deep = np.ones(len(x), bool)
    else:
        inner = np.all((x > r) & (x < 1.0 - r), axis=1)
        deep = np.all((x > 2 * r) & (x < 1.0 - 2 * r), axis=1)
    return Case(x, dx, ck, nl, inner, deep, np.full(len(x), RHO0 * dx**dim), period)


# ---- numpy references ---------------------------------------------------------------------
def pairs(c: Case, kernel: Kernel = CUBIC, skip_self: bool = True):
    """(i, j, x_ij, r, grad_i W_ij, W_ij) over the CSR list, computed with numpy and the
    spec-level kernel functions (not the compiled loops)."""
    n = len(c.x)
    i = np.repeat(np.arange(n), c.nl.counts())
    j = c.nl.indices.copy()
    if skip_self:
        keep = i != j
        i, j = i[keep], j[keep]
    xij = c.x[i] - c.x[j]
    if c.period is not None:
        xij -= c.period * np.floor(xij / c.period + 0.5)
    r = np.sqrt((xij**2).sum(axis=1))
    dim = c.x.shape[1]
    return i, j, xij, r, kernel.gradW(xij, c.ck.h, dim), kernel.W(r, c.ck.h, dim)


def gather(i: np.ndarray, vals: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n,) + vals.shape[1:])
    np.add.at(out, i, vals)
    return out


def moment(c: Case, vol: np.ndarray, kernel: Kernel = CUBIC) -> np.ndarray:
    """M_i = -sum_j V_j x_ij (x) grad_i W_ij, shape (n, d, d); the continuum value is I."""
    i, j, xij, _, gw, _ = pairs(c, kernel)
    return -gather(i, vol[j, None, None] * gw[:, None, :] * xij[:, :, None], len(c.x))


def rel(err: np.ndarray, scale: float) -> float:
    return float(np.max(np.abs(err)) / scale)


# ==== density ===============================================================================
@pytest.mark.parametrize(
    "dim,n,bound", [(1, 60, 1e-2), (2, 30, 1e-3), (3, 12, 1e-2)], ids=["1d", "2d", "3d"]
)
def test_summation_density_uniform_lattice(dim, n, bound):
    # Periodic lattice, every particle. The error is the lattice quadrature error of
    # sum_j W_ij dx^d against int W dV = 1, at h = 1.3 dx measured +3.5e-3 (1D), -5.3e-5 (2D),
    # -2.7e-3 (3D). The bounds leave a margin of 3-20x and are far below what a wrong
    # constant (sigma_2 = 15/(7 pi) for this polynomial: +50 %) or a missing self term
    # (m W(0) = 27 % of rho0 in 2D) would give.
    c = case(n, dim, periodic=True)
    rho = ops.summation_density(c.ck, c.x, c.m, c.nl)
    assert rel(rho / RHO0 - 1.0, 1.0) < bound


def test_free_surface_deficit_and_shepard():
    # Without neighbours outside the box a particle half a spacing from two faces misses a
    # large part of its support: its summation density is far below rho0 (measured 0.58 rho0
    # at the corners, 0.76 along the faces). The Shepard form divides by sum (m/rho) W and
    # gives rho0 exactly for a uniform lattice with m = rho0 dx^d (the sums cancel; roundoff only).
    c = case(30, 2)
    rho = ops.summation_density(c.ck, c.x, c.m, c.nl)
    assert rho.min() < 0.65 * RHO0
    assert rel(rho[c.inner] / RHO0 - 1.0, 1.0) < 1e-3
    rs = ops.shepard_density(c.ck, c.x, c.m, RHO0, c.nl)
    assert rel(rs / RHO0 - 1.0, 1.0) < 1e-12
    # and on a perturbed lattice it is the ratio of the two sums, with rho_j used as given
    p = case(30, 2, jitter=JITTER)
    rho_p = ops.summation_density(p.ck, p.x, p.m, p.nl)
    rs_p = ops.shepard_density(p.ck, p.x, p.m, rho_p, p.nl)
    i, j, _, _, _, w = pairs(p, skip_self=False)
    ref = gather(i, p.m[j] * w, len(p.x)) / gather(i, p.m[j] / rho_p[j] * w, len(p.x))
    assert rel(rs_p - ref, RHO0) < 1e-12


# ==== particle approximation ================================================================
def test_approximation_constant_and_vector_field():
    # <c> = c sum_j V_j W_ij: the same lattice error as the summation density (5.3e-5 in 2D).
    c = case(30, 2, periodic=True)
    f = np.full(len(c.x), 3.0)
    a = ops.approximate(c.ck, c.x, f, c.m, RHO0, c.nl)
    assert rel(a - 3.0, 3.0) < 1e-3
    vec = np.stack([f, -2.0 * f], axis=1)
    av = ops.approximate(c.ck, c.x, vec, c.m, RHO0, c.nl)
    assert av.shape == vec.shape
    np.testing.assert_allclose(av[:, 1], -2.0 * a, rtol=1e-14)


@pytest.mark.parametrize("dim,n", [(1, 60), (2, 30), (3, 12)], ids=["1d", "2d", "3d"])
def test_approximation_smoothing_error_of_quadratic(dim, n):
    # For f = |x|^2, <f>_i - f_i <1>_i = sum_j V_j |x_ij|^2 W_ij, whose continuum value is the
    # kernel's second moment mu2 h^2 = int r^2 W dV (h^2/3 in 1D for the cubic B-spline);
    # the smoothing error of the kernel estimate is O(h^2) with this constant. mu2 is
    # integrated here from the kernel; the lattice sum differs from it by +0.52 % (1D),
    # -0.70 % (2D), -1.26 % (3D). Bound 2 %: a wrong volume or W factor is off by far more.
    c = case(n, dim)
    f = (c.x**2).sum(axis=1)
    one = ops.approximate(c.ck, c.x, np.ones_like(f), c.m, RHO0, c.nl)
    a = ops.approximate(c.ck, c.x, f, c.m, RHO0, c.nl)
    surface = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}[dim]
    mu2 = quad(
        lambda r: r**2 * CUBIC.W(r, 1.0, dim) * surface * r ** (dim - 1), 0.0, 2.0, points=[1.0]
    )[0]
    if dim == 1:
        assert mu2 == pytest.approx(1.0 / 3.0, rel=1e-10)
    smoothing = (a - f * one)[c.inner] / (mu2 * c.ck.h**2)
    assert rel(smoothing - 1.0, 1.0) < 2e-2


# ==== gradient ==============================================================================
LIN_G = np.array([2.0, -3.0])


def linear(x: np.ndarray) -> np.ndarray:
    return x[:, :2] @ LIN_G + 1.0


@pytest.mark.parametrize("form", [1, 2, 3])
def test_gradient_of_constant(form):
    # Regular periodic lattice: every form sums to zero by symmetry (roundoff, ~1e-13 c/h).
    c = case(30, 2, periodic=True)
    g = ops.gradient(c.ck, c.x, np.full(len(c.x), 3.0), c.m, RHO0, c.nl, form=form)
    assert rel(g * c.ck.h, 3.0) < 1e-10
    # Perturbed lattice: only the difference form is exactly zero (f_j - f_i = 0 term by
    # term). The plain form returns c sum_j V_j grad W_ij, which is O(c * jitter / h): measured
    # max |grad c| h / c = 0.14. The symmetric form with uniform rho is
    # sum_j V_j (c + c) grad W_ij, exactly twice the plain form.
    p = case(30, 2, jitter=JITTER)
    cst = np.full(len(p.x), 3.0)
    g = ops.gradient(p.ck, p.x, cst, p.m, RHO0, p.nl, form=form)
    if form == 2:
        assert np.all(g == 0.0)
    else:
        assert rel(g[p.inner] * p.ck.h, 3.0) > 0.05
    if form == 3:
        g1 = ops.gradient(p.ck, p.x, cst, p.m, RHO0, p.nl, form=1)
        np.testing.assert_allclose(g, 2.0 * g1, rtol=1e-12, atol=1e-12 * np.abs(g1).max())


@pytest.mark.parametrize("form", ["plain", "difference", "symmetric"])
def test_gradient_of_linear_field_regular_lattice(form):
    # On a regular lattice (interior) all three forms give M_i grad f (the f_i terms cancel by
    # symmetry), to roundoff. M_i = (1 - 0.0105) I for the cubic spline at h = 1.3 dx: the
    # lattice error of the second moment (its continuum value is I). So the error against
    # the analytic gradient is 1.05 % per component (0.88 % of |grad f|); bound 1.5 %. A wrong
    # sign is a 200 % error, a missing or extra density factor a factor 1000.
    c = case(30, 2)
    g = ops.gradient(c.ck, c.x, linear(c.x), c.m, RHO0, c.nl, form=form)
    mg = moment(c, c.m / RHO0) @ LIN_G
    scale = np.linalg.norm(LIN_G)
    assert rel((g - mg)[c.inner], scale) < 1e-10
    assert rel((g - LIN_G)[c.inner], scale) < 1.5e-2


def test_gradient_of_linear_field_perturbed_lattice():
    # Difference form: first-order consistent up to the moment matrix, g = M_i grad f exactly
    # on any particle set (checked to roundoff). With 10 % jitter M_i deviates from I: error
    # measured 8.7 %, 9.4 %, 9.3 % of |grad f| at n = 20, 30, 45 (it does not shrink with dx
    # at fixed h/dx and jitter); bound 20 %. The plain form adds f_i sum_j V_j grad W_ij,
    # O(f jitter / h): measured 1.63 |grad f| at n = 30, over ten times the difference form's.
    c = case(30, 2, jitter=JITTER)
    f = linear(c.x)
    scale = np.linalg.norm(LIN_G)
    g2 = ops.gradient_difference(c.ck, c.x, f, c.m, RHO0, c.nl)
    mg = moment(c, c.m / RHO0) @ LIN_G
    assert rel((g2 - mg)[c.inner], scale) < 1e-10
    err2 = rel((g2 - LIN_G)[c.inner], scale)
    assert err2 < 0.2
    g1 = ops.gradient_plain(c.ck, c.x, f, c.m, RHO0, c.nl)
    assert rel((g1 - LIN_G)[c.inner], scale) > 5.0 * err2


def test_gradient_of_quadratic():
    # f = x^2 + y^2, grad f = 2x. On a regular lattice the quadratic term of the Taylor series
    # is even in x_ij and cancels, so g = M_i grad f and the relative error is the 1.05 % of
    # the moment again, per particle; bound 1.5 %.
    c = case(30, 2)
    f = (c.x**2).sum(axis=1)
    for form in (1, 2, 3):
        g = ops.gradient(c.ck, c.x, f, c.m, RHO0, c.nl, form=form)[c.inner]
        exact = 2.0 * c.x[c.inner]
        err = np.linalg.norm(g - exact, axis=1) / np.linalg.norm(exact, axis=1)
        assert err.max() < 1.5e-2, form


@pytest.mark.parametrize("form", [1, 2, 3])
def test_gradient_with_variable_density(form):
    # rho = rho0 (1 + 0.3 x + 0.2 y^2), m_j = rho_j dx^2 (so V_j = dx^2). Forms 1 and 2 see
    # the same volumes as before. The symmetric form
    # rho_i sum_j m_j (f_i / rho_i^2 + f_j / rho_j^2) grad W_ij still estimates grad f, via
    # grad f = rho [grad(f / rho) + (f / rho^2) grad rho]: measured 0.87 % of |grad f| (the
    # lattice moment again; 0.88 % for forms 1, 2); bound 1.5 %. Using rho_i for rho_j anywhere, or
    # dropping the leading rho_i, leaves an O(f |grad rho| / rho) error, over 30 % here.
    c = case(30, 2)
    rho = RHO0 * (1.0 + 0.3 * c.x[:, 0] + 0.2 * c.x[:, 1] ** 2)
    m = rho * c.dx**2
    g = ops.gradient(c.ck, c.x, linear(c.x), m, rho, c.nl, form=form)
    assert rel((g - LIN_G)[c.inner], np.linalg.norm(LIN_G)) < 1.5e-2


def test_gradient_of_vector_field_3d():
    # A vector field's gradient is the Jacobian out[i, c, k] = d f_c / d x_k. In 3D the
    # moment error of the cubic at h = 1.3 dx is 0.65 % (12^3 lattice); bound 1 %.
    c = case(12, 3)
    a = np.array([[1.0, 2.0, -1.0], [0.5, -3.0, 2.0]])
    f = c.x @ a.T
    jac = ops.gradient(c.ck, c.x, f, c.m, RHO0, c.nl, form="difference")
    assert jac.shape == (len(c.x), 2, 3)
    assert rel((jac - a)[c.inner], np.abs(a).max()) < 1e-2
    comp = ops.gradient(c.ck, c.x, f[:, 1], c.m, RHO0, c.nl, form=2)
    np.testing.assert_array_equal(jac[:, 1, :], comp)


def test_gradient_periodic_fourier_mode():
    # f = sin(2 pi x) sin(2 pi y) on a periodic 32^2 lattice, every particle (so the rows that
    # wrap around the box count). Errors: smoothing O((k h)^2) plus the 1 % moment error,
    # measured 1.03 % of |k|; bound 3 %. A missing minimum image gives O(1) errors at the faces.
    c = case(32, 2, periodic=True)
    k = 2.0 * math.pi
    sx, sy = np.sin(k * c.x[:, 0]), np.sin(k * c.x[:, 1])
    cx, cy = np.cos(k * c.x[:, 0]), np.cos(k * c.x[:, 1])
    exact = k * np.stack([cx * sy, sx * cy], axis=1)
    for form in (1, 2, 3):
        g = ops.gradient(c.ck, c.x, sx * sy, c.m, RHO0, c.nl, form=form)
        assert rel(g - exact, k) < 3e-2, form
    # the box lengths default to the list's; given explicitly they give the same result
    np.testing.assert_array_equal(
        ops.gradient(c.ck, c.x, sx * sy, c.m, RHO0, c.nl, period=[1.0, 1.0], form=3), g
    )


# ==== divergence and continuity =============================================================
A2 = np.array([[2.0, 1.0], [1.0, -5.0]])  # v = A x, div v = -3


@pytest.mark.parametrize("jitter", [0.0, JITTER], ids=["regular", "perturbed"])
def test_divergence_of_linear_field(jitter):
    # Difference form: tr(M_i A) exactly on any set (roundoff). Against div v = -3: regular
    # lattice 1.05 % (the moment error), perturbed lattice measured 15 %; bounds 1.5 %, 30 %.
    c = case(30, 2, jitter=jitter)
    v = c.x @ A2.T
    d = ops.divergence(c.ck, c.x, v, c.m, RHO0, c.nl)
    tr = np.einsum("nij,ji->n", moment(c, c.m / RHO0), A2)
    assert rel((d - tr)[c.inner], 3.0) < 1e-10
    assert rel((d + 3.0)[c.inner], 3.0) < (1.5e-2 if jitter == 0 else 0.3)
    if jitter == 0:
        # the plain form differs by v_i . sum_j V_j grad W_ij, zero by symmetry
        dp = ops.divergence_plain(c.ck, c.x, v, c.m, RHO0, c.nl)
        assert rel((dp - d)[c.inner], 3.0) < 1e-10


@pytest.mark.parametrize("form", [1, 2, 3, "direct", "difference", "monaghan"])
def test_continuity_of_linear_velocity(form):
    # drho/dt = -rho div v = +3 rho. Regular lattice, uniform rho0: all forms equal
    # -rho0 tr(M A), error 1.05 %; bound 1.5 %. With rho = rho0 (1 + 0.3 x + 0.2 y^2) and
    # m = rho dx^2 (Monaghan's form then uses m_j = rho_j dx^2 instead of rho_i dx^2): measured
    # 1.05 %, 1.05 %, 1.11 %; bound 2 %. A missing rho_i (forms 1, 2) is a factor 1000, a sign
    # error 200 %.
    c = case(30, 2)
    v = c.x @ A2.T
    r = ops.continuity(c.ck, c.x, v, c.m, RHO0, c.nl, form=form)
    assert rel(r[c.inner] / (3.0 * RHO0) - 1.0, 1.0) < 1.5e-2
    rho = RHO0 * (1.0 + 0.3 * c.x[:, 0] + 0.2 * c.x[:, 1] ** 2)
    r = ops.continuity(c.ck, c.x, v, rho * c.dx**2, rho, c.nl, form=form)
    assert rel(r[c.inner] / (3.0 * rho[c.inner]) - 1.0, 1.0) < 2e-2


def test_continuity_named_wrappers_and_galilean_invariance():
    # A uniform translation on a perturbed lattice: the difference and Monaghan forms depend on
    # v_i - v_j only and give exactly 0; the direct form gives -rho u . sum_j V_j grad W_ij,
    # O(rho |u| jitter / h) (measured max |drho/dt| h / (rho0 |u|) = 0.15). The named
    # wrappers are the numbered forms.
    c = case(30, 2, jitter=JITTER)
    u = np.tile([0.3, -0.2], (len(c.x), 1))
    assert np.all(ops.continuity_difference(c.ck, c.x, u, c.m, RHO0, c.nl) == 0.0)
    assert np.all(ops.continuity_monaghan(c.ck, c.x, u, c.m, None, c.nl) == 0.0)
    direct = ops.continuity_direct(c.ck, c.x, u, c.m, RHO0, c.nl)
    assert rel(direct[c.inner] * c.ck.h, RHO0 * 0.36) > 0.01
    v = c.x @ A2.T
    for f, fn in [
        (1, ops.continuity_direct),
        (2, ops.continuity_difference),
        (3, ops.continuity_monaghan),
    ]:
        np.testing.assert_array_equal(
            fn(c.ck, c.x, v, c.m, RHO0, c.nl), ops.continuity(c.ck, c.x, v, c.m, RHO0, c.nl, form=f)
        )
    # difference and Monaghan forms: -rho0 tr(M A) to roundoff with uniform rho0
    tr = np.einsum("nij,ji->n", moment(c, c.m / RHO0), A2)
    for f in (2, 3):
        r = ops.continuity(c.ck, c.x, v, c.m, RHO0, c.nl, form=f)
        assert rel((r + RHO0 * tr)[c.inner], 3.0 * RHO0) < 1e-10


def test_unknown_form_is_rejected():
    c = case(10, 2)
    with pytest.raises(ValueError, match="continuity form 4"):
        ops.continuity(c.ck, c.x, c.x, c.m, RHO0, c.nl, form=4)
    with pytest.raises(ValueError, match="gradient form"):
        ops.gradient(c.ck, c.x, c.x[:, 0], c.m, RHO0, c.nl, form="upwind")


# ==== Laplacian =============================================================================
@pytest.mark.parametrize(
    "dim,n,bound", [(1, 60, 3e-2), (2, 30, 2e-2), (3, 12, 2e-2)], ids=["1d", "2d", "3d"]
)
def test_brookshaw_laplacian_of_quadratic(dim, n, bound):
    # f = |x|^2, lap f = 2 d. On a regular lattice the linear term cancels by symmetry and the
    # result is tr(H M_i)-like: the moment error again, measured 2.22 % (1D), 1.04 % (2D),
    # 0.66 % (3D, 12^3 lattice) at h = 1.3 dx. With the sign of (f_i - f_j) or of F wrong the
    # result is -2d (200 %); without the factor 2 it is off by 50 %.
    c = case(n, dim)
    f = (c.x**2).sum(axis=1)
    lap = ops.laplacian_brookshaw(c.ck, c.x, f, c.m, RHO0, c.nl)
    assert rel(lap[c.inner] / (2.0 * dim) - 1.0, 1.0) < bound
    # linear field: zero by symmetry, up to roundoff (~1e-13 relative to |grad f| / h)
    lin = ops.laplacian_brookshaw(c.ck, c.x, c.x.sum(axis=1), c.m, RHO0, c.nl)
    assert rel(lin[c.inner] * c.ck.h, math.sqrt(dim)) < 1e-10


def test_brookshaw_laplacian_perturbed_lattice():
    # Constant: exactly zero on any particle set. A vector field is done component by
    # component. (The Brookshaw form is not first-order consistent on disordered particles:
    # the linear Taylor term leaves 2 grad f . sum_j V_j x_ij F_ij, O(|grad f| jitter / h);
    # measured 325 % error for |x|^2 at 10 % jitter, n = 30, so no accuracy is asserted
    # here; see docs/operators.md.)
    c = case(30, 2, jitter=JITTER)
    assert np.all(ops.laplacian(c.ck, c.x, np.full(len(c.x), 2.0), c.m, RHO0, c.nl) == 0.0)
    f = np.stack([(c.x**2).sum(axis=1), c.x[:, 0] * c.x[:, 1]], axis=1)
    lv = ops.laplacian_brookshaw(c.ck, c.x, f, c.m, RHO0, c.nl)
    assert lv.shape == f.shape
    np.testing.assert_array_equal(
        lv[:, 1], ops.laplacian_brookshaw(c.ck, c.x, f[:, 1], c.m, RHO0, c.nl)
    )


@pytest.mark.parametrize("hf,bound", [(1.3, 0.15), (2.0, 1e-2)], ids=["h1.3dx", "h2dx"])
def test_w2_laplacian_of_quadratic(hf, bound):
    # The nabla^2 W form sum_j V_j (f_j - f_i) (W'' + (d-1)/r W') is consistent in the
    # continuum (int r^2 nabla^2 W dV = 2d) but its lattice sum converges slowly in h/dx for
    # the cubic, whose W'' is only piecewise linear: measured 11.3 % at h = 1.3 dx and 0.33 %
    # at h = 2 dx in 2D. Without the (d-1)/r W' term the continuum value is 1.5 lap f
    # (50 % off); with the wrong sign -lap f.
    c = case(30, 2, hf=hf)
    f = (c.x**2).sum(axis=1)
    lap = ops.laplacian_w2(c.ck, c.x, f, c.m, RHO0, c.nl, second_derivative=CUBIC)
    assert rel(lap[c.inner] / 4.0 - 1.0, 1.0) < bound
    via = ops.laplacian(
        c.ck, c.x, f, c.m, RHO0, c.nl, form="a", second_derivative=CUBIC.second_derivative()
    )
    np.testing.assert_array_equal(via, lap)


def test_w2_laplacian_needs_a_second_derivative():
    kern = KERNELS["wendland"]
    c = case(10, 2, kernel="wendland")
    f = c.x[:, 0]
    with pytest.raises(ValueError, match="test_wendland"):
        ops.laplacian_w2(c.ck, c.x, f, c.m, RHO0, c.nl, second_derivative=kern)
    with pytest.raises(ValueError, match="second derivative"):
        ops.laplacian(c.ck, c.x, f, c.m, RHO0, c.nl, form="w2")


def test_laplacian_converges_with_resolution():
    # f = sin(2 pi x) sin(2 pi y), lap f = -8 pi^2 f, periodic box, h = 2 dx fixed. The error
    # of both forms is then the O(h^2) smoothing error (the lattice error at h = 2 dx is
    # ~0.1 %, below it). Measured, relative to max |lap f|: Brookshaw 9.0e-2, 2.5e-2, 7.1e-3;
    # nabla^2 W form 1.7e-1, 4.3e-2, 8.6e-3 at n = 16, 32, 64: orders 1.8 and 2.1. Asserted:
    # the error falls at every refinement and the fitted order is above 1.5. (At h = 1.3 dx
    # the Brookshaw error stalls at the ~1 % lattice floor instead: SPH converges only if
    # h/dx grows as well, Quinlan, Basa & Lastiwka 2006.)
    k = 2.0 * math.pi
    ns = (16, 32, 64)
    errs = {"brookshaw": [], "w2": []}
    for n in ns:
        c = case(n, 2, hf=2.0, periodic=True)
        f = np.sin(k * c.x[:, 0]) * np.sin(k * c.x[:, 1])
        for form in errs:
            lap = ops.laplacian(c.ck, c.x, f, c.m, RHO0, c.nl, form=form, second_derivative=CUBIC)
            errs[form].append(rel(lap + 2 * k * k * f, 2 * k * k))
    for form, e in errs.items():
        assert e[0] > e[1] > e[2], (form, e)
        order = -np.polyfit(np.log(ns), np.log(e), 1)[0]
        assert order > 1.5, (form, e, order)
        assert e[-1] < 2e-2, (form, e)


# ==== a third-party kernel runs in the same loops ============================================
def test_third_party_kernel():
    # Wendland C2 at h = 2 dx, periodic 30^2: summation density measured 1.2e-3 off rho0
    # (its lattice error is larger than the cubic's at equal h/dx), bound 5e-3; difference
    # gradient of a linear field equals M_i grad f (roundoff) and is 8e-4 off; bound 3e-3.
    kern = KERNELS["wendland"]
    c = case(30, 2, hf=2.0, periodic=True, kernel="wendland")
    rho = ops.summation_density(c.ck, c.x, c.m, c.nl)
    assert rel(rho / RHO0 - 1.0, 1.0) < 5e-3
    p = case(30, 2, hf=2.0, kernel="wendland")
    g = ops.gradient(p.ck, p.x, linear(p.x), p.m, RHO0, p.nl)
    mg = moment(p, p.m / RHO0, kern) @ LIN_G
    assert rel((g - mg)[p.inner], 3.0) < 1e-10
    assert rel((g - LIN_G)[p.inner], 3.0) < 3e-3


# ==== the compiled loops against numpy brute force ==========================================
@pytest.mark.parametrize(
    "dim,n,periodic", [(1, 40, False), (3, 7, True)], ids=["1d-open", "3d-periodic"]
)
def test_loops_match_numpy_reference(dim, n, periodic):
    # Perturbed set, random fields and densities; every operator against the formula written
    # out with numpy over the same pairs. Roundoff only (summation order differs).
    c = case(n, dim, hf=1.3, jitter=0.3, periodic=periodic)
    rng = np.random.default_rng(7)
    npart = len(c.x)
    rho = RHO0 * (1.0 + 0.1 * rng.uniform(-1, 1, npart))
    m = c.m * (1.0 + 0.1 * rng.uniform(-1, 1, npart))
    f = rng.normal(size=npart)
    v = rng.normal(size=(npart, dim))
    vol = m / rho
    i, j, xij, r, gw, w = pairs(c, skip_self=False)
    g = lambda vals: gather(i, vals, npart)  # noqa: E731

    def close(actual, expected):
        scale = np.abs(expected).max()
        np.testing.assert_allclose(actual, expected, rtol=1e-10, atol=1e-11 * scale)

    close(ops.summation_density(c.ck, c.x, m, c.nl), g(m[j] * w))
    close(ops.approximate(c.ck, c.x, f, m, rho, c.nl), g(vol[j] * f[j] * w))
    close(ops.gradient(c.ck, c.x, f, m, rho, c.nl, form=1), g((vol[j] * f[j])[:, None] * gw))
    close(
        ops.gradient(c.ck, c.x, f, m, rho, c.nl, form=2), g((vol[j] * (f[j] - f[i]))[:, None] * gw)
    )
    sym = rho[i] * m[j] * (f[i] / rho[i] ** 2 + f[j] / rho[j] ** 2)
    close(ops.gradient(c.ck, c.x, f, m, rho, c.nl, form=3), g(sym[:, None] * gw))
    vdotg = ((v[j] - v[i]) * gw).sum(axis=1)
    close(ops.divergence(c.ck, c.x, v, m, rho, c.nl), g(vol[j] * vdotg))
    close(ops.divergence_plain(c.ck, c.x, v, m, rho, c.nl), g(vol[j] * (v[j] * gw).sum(1)))
    close(
        ops.continuity(c.ck, c.x, v, m, rho, c.nl, form=1),
        -rho * g(vol[j] * (v[j] * gw).sum(axis=1)),
    )
    close(ops.continuity(c.ck, c.x, v, m, rho, c.nl, form=2), -rho * g(vol[j] * vdotg))
    close(ops.continuity(c.ck, c.x, v, m, rho, c.nl, form=3), -g(m[j] * vdotg))
    # Laplacians (the self pair contributes nothing: f_i - f_i = 0)
    s = i != j
    eta2 = (ops.ETA_DEFAULT * c.ck.h) ** 2
    xdotg = (xij * gw).sum(axis=1)
    brook = np.where(s, 2.0 * vol[j] * (f[i] - f[j]) * xdotg / (r**2 + eta2), 0.0)
    close(ops.laplacian_brookshaw(c.ck, c.x, f, m, rho, c.nl), g(brook))
    q = np.where(s, r / c.ck.h, 1.0)
    d2 = eval_w(CUBIC.second_derivative(), q)
    d1 = eval_w(CUBIC.shape_functions()[1], q)
    lapw = CUBIC.norm(c.ck.h, dim) / c.ck.h**2 * (d2 + (dim - 1) * d1 / q)
    close(
        ops.laplacian_w2(c.ck, c.x, f, m, rho, c.nl, second_derivative=CUBIC),
        g(np.where(s, vol[j] * (f[j] - f[i]) * lapw, 0.0)),
    )


def test_argument_checks():
    c = case(10, 2)
    with pytest.raises(ValueError, match="compiled for 2D"):
        ops.summation_density(c.ck, np.zeros((100, 3)), c.m, c.nl)
    with pytest.raises(ValueError, match="rows for"):
        ops.summation_density(c.ck, c.x[:50], c.m[:50], c.nl)
    with pytest.raises(ValueError, match="shape"):
        ops.gradient(c.ck, c.x, np.zeros(7), c.m, RHO0, c.nl)
