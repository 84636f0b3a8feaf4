r"""Conformance checks for smoothing kernels, for use on any :class:`~sphframe.interfaces.Kernel`.

A plugin author runs them on a kernel with :func:`check_kernel` (a list of
:class:`CheckResult`), :func:`assert_kernel_conforms` (in a test) or ``sphframe check kernel
NAME`` (a table). Every check measures a property independently of the kernel's own tables and
says which property broke and by how much. With :math:`W(r, h) = \sigma_d h^{-d} w(q)`,
:math:`q = r/h`, support radius :math:`R = \kappa h`:

normalisation
    :math:`\int W\,dV = \int_0^R W(r)\,S_d(r)\,dr = 1` with :math:`S_1 = 2`,
    :math:`S_2 = 2\pi r`, :math:`S_3 = 4\pi r^2` (adaptive quadrature, for several h).
symmetry, radial gradient
    :math:`W(\mathbf{x}) = W(-\mathbf{x})`, :math:`\nabla W(\mathbf{x}) = -\nabla W(-\mathbf{x})`
    and :math:`\nabla W = \frac{\partial W}{\partial r}\frac{\mathbf{x}}{r}`.
compact support
    W, :math:`\partial W/\partial r`, F and :math:`\nabla W` are exactly 0 for :math:`r \ge R`.
derivative, second derivative
    ``dwdq`` (and ``second_derivative()`` if provided) match central differences of w (of w').
finite F(0)
    :math:`F = \frac1r \frac{\partial W}{\partial r}` is finite at r = 0 and equals its limit.
gradient factor (kernels with ``gradient_factor()``)
    :math:`f(q) = w'(q)/q`: :math:`q f(q)` matches ``dwdq`` on the support, f(0) is the limit
    of w'(q)/q, and f is 0 beyond the support.
delta limit
    :math:`\langle f\rangle(\mathbf{x}) = \int f(\mathbf{x}') W(\mathbf{x}-\mathbf{x}', h)\,dV'
    \to f(\mathbf{x})` as :math:`h \to 0`, with error :math:`O(h^2)`, for a plane wave
    :math:`f = \cos(\mathbf{k}\cdot\mathbf{x})`; then :math:`\langle f\rangle = \hat W(k) f`
    with the radial transform :math:`\hat W(k) = \int W(r)\,\phi_d(kr)\,S_d(r)\,dr`,
    :math:`\phi_1 = \cos`, :math:`\phi_2 = J_0`, :math:`\phi_3 = \sin(x)/x`.
consistency
    :math:`\sum_j V_j \nabla W_{ij} = 0` at interior particles of a regular lattice (to rounding)
    and, on a lattice perturbed by a fraction of dx, below the bound
    :math:`\sum_j V_j L_{ij} |\boldsymbol\eta_i - \boldsymbol\eta_j|` that follows from the
    displacements :math:`\boldsymbol\eta` and the Lipschitz constant :math:`L_{ij}` of
    :math:`\nabla W` between the pair's regular and perturbed separations (the largest
    |eigenvalue| of its Hessian there, :math:`|W''|` or :math:`|W'/r|`).
laplacian (kernels with ``second_derivative()``)
    :math:`\int \nabla^2 W\,dV = 0` and :math:`\int r^2 \nabla^2 W\,dV = 2d` (integration by parts
    twice: :math:`\nabla^2 r^2 = 2d`).
non-negativity
    :math:`w \ge 0` on the support, unless the kernel declares ``non_negative = False``.

References: Monaghan, J.J. (2005), Rep. Prog. Phys. 68, 1703-1759 (kernel properties, §2);
Dehnen, W. & Aly, H. (2012), MNRAS 425, 1068-1082 (smoothness and consistency).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from rich.console import Console

    from sphframe.interfaces import Kernel

__all__ = [
    "CheckResult",
    "check_kernel",
    "check_kernel_report",
    "assert_kernel_conforms",
    "check_normalisation",
    "check_symmetry",
    "check_radial_gradient",
    "check_compact_support",
    "check_derivative",
    "check_second_derivative",
    "check_gradient_factor",
    "check_gradient_at_origin",
    "check_delta_limit",
    "check_lattice_consistency",
    "check_laplacian",
    "check_non_negative",
]

#: |∫W dV - 1| allowed
NORMALISATION_TOL = 1e-6
#: max |dw/dq - central difference| / max |dw/dq| allowed (step 1e-6 κ)
DERIVATIVE_TOL = 1e-6
#: |F(0) - lim F| / |lim F| allowed
ORIGIN_TOL = 1e-6
#: rounding allowed in exact identities (symmetry, regular lattice), relative to the scale
ROUNDING_TOL = 1e-12
#: the delta-limit error must fall with this order (± the slack) as h halves
DELTA_ORDER, DELTA_ORDER_SLACK = 2.0, 0.1
#: default fractional displacement (of dx) of the perturbed lattice
PERTURBATION = 0.05

#: relative allowance for sampling the Hessian norm on a grid in the perturbed-lattice bound
_SAMPLING_ALLOWANCE = 1e-3

_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)  # irrational offset: grid points avoid rational knots


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check: what was measured (``value``) against what (``tolerance``)."""

    name: str
    dim: int | None
    passed: bool
    message: str
    value: float = math.nan
    tolerance: float = math.nan
    skipped: bool = False
    numbers: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name if self.dim is None else f"{self.name} {self.dim}D"

    @property
    def status(self) -> str:
        return "skip" if self.skipped else ("pass" if self.passed else "FAIL")


# ---- helpers ------------------------------------------------------------------------------
def _label(name: str, dim: int | None) -> str:
    return name if dim is None else f"{name} {dim}D"


def _surface(dim: int, r: float) -> float:
    """Measure of the sphere of radius r in dimension d: 2, 2πr, 4πr²."""
    return (2.0, 2.0 * math.pi * r, 4.0 * math.pi * r * r)[dim - 1]


def _breakpoints(kernel: Kernel, h: float) -> list[float]:
    """Interior points of [0, R] where piecewise kernels usually have knots (multiples of h/4)."""
    kappa = kernel.support
    return [h * q for q in np.arange(0.25, kappa, 0.25) if q < kappa]


def _radial_integral(
    kernel: Kernel, h: float, dim: int, f: Callable[[float], float], epsabs: float = 0.0
) -> tuple[float, float]:
    r""":math:`\int_0^R f(r) S_d(r)\,dr` by adaptive quadrature; returns (value, error estimate)."""
    from scipy.integrate import quad

    value, err = quad(
        lambda r: f(r) * _surface(dim, r),
        0.0,
        kernel.radius(h),
        points=_breakpoints(kernel, h) or None,
        limit=400,
        epsabs=epsabs,
        epsrel=1e-11,
    )
    return value, err


def _scalar_W(kernel: Kernel, h: float, dim: int) -> Callable[[float], float]:
    """W(r) for a float r, through the compiled kernel the pair loops use."""
    ck = kernel.compiled(h, dim)
    return lambda r: ck.norm * ck.w(r / h)


def _q_grid(kernel: Kernel, n: int = 997) -> np.ndarray:
    """n points in (0, κ) offset by an irrational fraction, so none lies on a rational knot."""
    return kernel.support * (np.arange(n) + _GOLDEN) / n


def _eval(f: Callable[[float], float], q: np.ndarray) -> np.ndarray:
    from sphframe.compile.kernel_eval import eval_w

    return eval_w(f, np.ascontiguousarray(q, dtype=float))


def _max_abs_grad(kernel: Kernel, h: float, dim: int) -> float:
    r"""max |∇W| over the support: :math:`\sigma_d h^{-d-1} \max_q |w'(q)|`."""
    _, dwdq = kernel.shape_functions()
    return kernel.norm(h, dim) / h * float(np.max(np.abs(_eval(dwdq, _q_grid(kernel)))))


def _default_points(dim: int, radius: float, n: int = 64, seed: int = 0) -> np.ndarray:
    """Random separation vectors with |x| up to 1.2 radius, the zero vector included."""
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(n, dim))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    x = dirs * (1.2 * radius * rng.random(n))[:, None]
    x[0] = 0.0
    return x


def _guard(name: str, dim: int | None, fn: Callable[[], CheckResult]) -> CheckResult:
    """Run one check; a kernel that raises fails that check with the exception as message."""
    try:
        return fn()
    except Exception as exc:  # noqa: BLE001 - a broken kernel must be reported, not crash
        return CheckResult(
            name, dim, False, f"{_label(name, dim)}: raised {type(exc).__name__}: {exc}"
        )


# ---- checks -------------------------------------------------------------------------------
def check_normalisation(
    kernel: Kernel, dim: int, hs: Sequence[float] = (0.37, 1.0, 2.9), tol: float = NORMALISATION_TOL
) -> CheckResult:
    r""":math:`\int W\,dV = 1` in dimension d for every h in ``hs`` (the worst one is reported)."""
    worst_h, worst = hs[0], None
    for h in hs:
        value, _ = _radial_integral(kernel, h, dim, _scalar_W(kernel, h, dim))
        if worst is None or abs(value - 1.0) > abs(worst - 1.0):
            worst_h, worst = h, value
    assert worst is not None, "hs is not empty (hs[0] above)"
    dev = abs(worst - 1.0)
    ok = dev <= tol
    msg = (
        f"normalisation {dim}D: ∫W dV = {worst:.10g} (h = {worst_h:g}, |∫W dV − 1| = "
        f"{dev:.2g}), expected 1 ± {tol:g}"
        + (
            ""
            if ok
            else f"; off by {worst - 1.0:+.3g} (is sigma({dim}) = "
            f"{kernel.sigma(dim):.10g} the constant of this w(q)?)"
        )
    )
    return CheckResult(
        "normalisation",
        dim,
        ok,
        msg,
        value=dev,
        tolerance=tol,
        numbers={"integral": worst, "h": worst_h},
    )


def check_symmetry(
    kernel: Kernel,
    dim: int,
    h: float = 1.0,
    points: np.ndarray | None = None,
    tol: float = ROUNDING_TOL,
) -> CheckResult:
    r""":math:`W(\mathbf{x}) = W(-\mathbf{x})` and
    :math:`\nabla W(\mathbf{x}) = -\nabla W(-\mathbf{x})` on separation vectors ``points``
    (rows), relative to :math:`W(0)` and max |∇W|."""
    x = _default_points(dim, kernel.radius(h)) if points is None else np.asarray(points, float)
    x = x.reshape(-1, dim)
    rp, rm = np.linalg.norm(x, axis=1), np.linalg.norm(-x, axis=1)
    w_scale = abs(float(kernel.W(np.array([0.0]), h, dim)[0])) or 1.0
    g_scale = _max_abs_grad(kernel, h, dim) or 1.0
    dev_w = float(np.max(np.abs(kernel.W(rp, h, dim) - kernel.W(rm, h, dim)))) / w_scale
    dev_g = float(np.max(np.abs(kernel.gradW(x, h, dim) + kernel.gradW(-x, h, dim)))) / g_scale
    ok = dev_w <= tol and dev_g <= tol
    msg = (
        f"symmetry {dim}D: max |W(x) − W(−x)| = {dev_w:.3g}·W(0), "
        f"max |∇W(x) + ∇W(−x)| = {dev_g:.3g}·max|∇W|, expected ≤ {tol:g}"
    )
    return CheckResult(
        "symmetry",
        dim,
        ok,
        msg,
        value=max(dev_w, dev_g),
        tolerance=tol,
        numbers={"W": dev_w, "gradW": dev_g, "h": h, "points": len(x)},
    )


def check_radial_gradient(
    kernel: Kernel,
    dim: int,
    h: float = 1.0,
    points: np.ndarray | None = None,
    tol: float = ROUNDING_TOL,
) -> CheckResult:
    r""":math:`\nabla W(\mathbf{x}) = \frac{\partial W}{\partial r}\,\mathbf{x}/r` (r > 0):
    ``gradW``, ``F`` and ``dWdr`` agree, so the 1/r folded into F is right."""
    x = _default_points(dim, kernel.radius(h)) if points is None else np.asarray(points, float)
    x = x.reshape(-1, dim)
    r = np.linalg.norm(x, axis=1)
    keep = r > 1e-8 * h
    x, r = x[keep], r[keep]
    g_scale = _max_abs_grad(kernel, h, dim) or 1.0
    if len(r) == 0:
        return CheckResult(
            "radial gradient",
            dim,
            True,
            f"radial gradient {dim}D: no r > 0 sampled",
            value=0.0,
            tolerance=tol,
        )
    expected = (kernel.dWdr(r, h, dim) / r)[:, None] * x
    dev = float(np.max(np.abs(kernel.gradW(x, h, dim) - expected))) / g_scale
    ok = dev <= tol
    msg = f"radial gradient {dim}D: max |∇W − (∂W/∂r) x/r| = {dev:.3g}·max|∇W|, expected ≤ {tol:g}"
    return CheckResult(
        "radial gradient",
        dim,
        ok,
        msg,
        value=dev,
        tolerance=tol,
        numbers={"h": h, "points": len(r)},
    )


def _beyond_support(kernel: Kernel, dim: int, h: float, points: np.ndarray | None) -> np.ndarray:
    """Separation vectors at and beyond the support radius (as ``q = r/h >= κ`` evaluates)."""
    radius = kernel.radius(h)
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(16, dim))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    factors = np.array([1.0, 1 + 1e-15, 1 + 1e-12, 1 + 1e-6, 1.001, 1.1, 1.5, 2.0, 3.0, 10.0])
    x = (dirs[:, None, :] * (radius * factors)[None, :, None]).reshape(-1, dim)
    x = np.vstack([x, (radius * factors)[:, None] * np.eye(dim)[0]])
    if points is not None:
        x = np.vstack([x, np.asarray(points, float).reshape(-1, dim)])
    r = np.sqrt((x * x).sum(axis=1))
    return x[r / h >= kernel.support]


def check_compact_support(
    kernel: Kernel, dim: int, h: float = 1.0, points: np.ndarray | None = None
) -> CheckResult:
    r"""W, ∂W/∂r, F and ∇W are exactly 0 for :math:`r \ge R = \kappa h`, sampled at R, just
    beyond and far beyond (plus any of ``points`` beyond R)."""
    x = _beyond_support(kernel, dim, h, points)
    r = np.sqrt((x * x).sum(axis=1))
    radius = kernel.radius(h)
    found = {
        "W": kernel.W(r, h, dim),
        "∂W/∂r": kernel.dWdr(r, h, dim),
        "F": kernel.F(r, h, dim),
        "|∇W|": np.linalg.norm(kernel.gradW(x, h, dim), axis=1),
    }
    worst_name, worst_i, worst = "W", 0, 0.0
    for name, values in found.items():
        i = int(np.argmax(np.abs(values)))
        if abs(values[i]) > worst:
            worst_name, worst_i, worst = name, i, float(abs(values[i]))
    ok = worst == 0.0
    where = f" at r = {r[worst_i] / radius:.6g} R" if not ok else ""
    msg = (
        f"compact support {dim}D: max |{worst_name}| = {worst:.3g}{where} beyond the support "
        f"radius R = {kernel.support:g} h = {radius:g}, expected exactly 0 "
        f"({len(r)} points sampled)"
    )
    return CheckResult(
        "compact support",
        dim,
        ok,
        msg,
        value=worst,
        tolerance=0.0,
        numbers={"h": h, "points": len(r), "worst": worst_name},
    )


def _fd_check(name: str, f, dfdq, what: str, kernel: Kernel, tol: float) -> CheckResult:
    """Compare ``dfdq`` with the central difference of ``f`` (step 1e-6 κ) on a grid in (0, κ)."""
    q = _q_grid(kernel)
    step = 1e-6 * kernel.support
    fd = (_eval(f, q + step) - _eval(f, q - step)) / (2.0 * step)
    exact = _eval(dfdq, q)
    scale = float(np.max(np.abs(exact)))
    if scale == 0.0:
        scale = float(np.max(np.abs(fd))) or 1.0
    err = np.abs(exact - fd) / scale
    i = int(np.argmax(err))
    ok = bool(err[i] <= tol)
    msg = (
        f"{name}: max |{what} − central difference| = {err[i]:.3g}·max|{what}| at q = "
        f"{q[i]:.4g} ({what} = {exact[i]:.6g}, difference quotient {fd[i]:.6g}), "
        f"expected ≤ {tol:g}"
    )
    return CheckResult(
        name, None, ok, msg, value=float(err[i]), tolerance=tol, numbers={"q": float(q[i])}
    )


def check_derivative(kernel: Kernel, tol: float = DERIVATIVE_TOL) -> CheckResult:
    """``dwdq`` is the derivative of ``w``: central differences agree to ``tol``."""
    w, dwdq = kernel.shape_functions()
    return _fd_check("derivative", w, dwdq, "dw/dq", kernel, tol)


def check_second_derivative(kernel: Kernel, tol: float = DERIVATIVE_TOL) -> CheckResult:
    """``second_derivative()`` (if provided) is the derivative of ``dwdq``."""
    d2 = kernel.second_derivative()
    if d2 is None:
        return CheckResult(
            "second derivative",
            None,
            True,
            "second derivative: not provided (optional; needed for ∇²W)",
            skipped=True,
        )
    _, dwdq = kernel.shape_functions()
    return _fd_check("second derivative", dwdq, d2, "d²w/dq²", kernel, tol)


def check_gradient_at_origin(
    kernel: Kernel, dim: int, h: float = 1.0, tol: float = ORIGIN_TOL
) -> CheckResult:
    r""":math:`F(0) = \lim_{r\to 0} \frac1r\frac{\partial W}{\partial r}` is finite and right.

    The limit is estimated from w' alone by Richardson extrapolation,
    :math:`2F(\delta) - F(2\delta)` with :math:`\delta = 10^{-5}\kappa h` (truncation error
    :math:`O(\delta^2)`, about 1e-9 relative for the first-party kernels)."""
    _, dwdq = kernel.shape_functions()
    norm = kernel.norm(h, dim) / h**2
    d = 1e-5 * kernel.support
    limit = norm * (2.0 * dwdq(d) / d - dwdq(2 * d) / (2 * d))
    f0 = float(kernel.F(np.array([0.0]), h, dim)[0])
    scale = max(abs(limit), norm * float(np.max(np.abs(_eval(dwdq, _q_grid(kernel))))))
    dev = abs(f0 - limit) / scale if math.isfinite(f0) else math.inf
    ok = dev <= tol
    msg = (
        f"finite F(0) {dim}D: F(0) = (1/r) ∂W/∂r at r = 0 is {f0:.6g}, its limit "
        f"{limit:.6g}; deviation {dev:.3g}, expected ≤ {tol:g}"
    )
    if not ok and dwdq(0.0) != 0.0:
        msg += f" (dw/dq(0) = {dwdq(0.0):.6g} ≠ 0: the kernel has a cusp at r = 0)"
    elif not ok:
        from sphframe.compile.kernel_eval import Q_TINY

        msg += (
            " (dw/dq loses its relative accuracy as q → 0, as when terms of O(1) cancel to "
            f"O(q); F(0) is evaluated as dw/dq(q)/q at q = {Q_TINY:g}: write dw/dq as "
            "q·g(q))"
        )
    return CheckResult(
        "finite F(0)", dim, ok, msg, value=dev, tolerance=tol, numbers={"F0": f0, "limit": limit}
    )


def check_gradient_factor(kernel: Kernel, tol: float = 1e-12) -> CheckResult:
    r"""``gradient_factor()`` (if provided) is :math:`w'(q)/q`: :math:`|q f(q) - w'(q)|` is at
    most ``tol`` of :math:`\max|w'|` on a grid of the support and beyond it (rounding only:
    the two are the same polynomial), and :math:`f(0)` is the Richardson limit of
    :math:`w'(q)/q` to ``ORIGIN_TOL`` of :math:`\max|w'/q|`."""
    f = kernel.gradient_factor_in_use()
    if f is None:
        return CheckResult(
            "gradient factor",
            None,
            True,
            "gradient factor: not provided, or "
            "inherited with other shapes (optional; pair loops divide dw/dq by "
            "q)",
            skipped=True,
        )
    _, dwdq = kernel.shape_functions()
    q = np.concatenate([_q_grid(kernel), kernel.support * np.array([1.0, 1.25, 2.0])])
    exact = _eval(dwdq, q)
    scale = float(np.max(np.abs(exact))) or 1.0
    err = np.abs(q * _eval(f, q) - exact) / scale
    i = int(np.argmax(err))
    d = 1e-5 * kernel.support
    limit = 2.0 * dwdq(d) / d - dwdq(2 * d) / (2 * d)
    fscale = max(abs(limit), float(np.max(np.abs(_eval(f, q)))))
    dev0 = abs(f(0.0) - limit) / fscale if math.isfinite(f(0.0)) else math.inf
    ok = bool(err[i] <= tol and dev0 <= ORIGIN_TOL)
    msg = (
        f"gradient factor: max |q·f(q) − dw/dq| = {err[i]:.3g}·max|dw/dq| at q = {q[i]:.4g} "
        f"(expected ≤ {tol:g}); f(0) = {f(0.0):.9g} against the limit {limit:.9g} of "
        f"dw/dq / q (deviation {dev0:.3g}, expected ≤ {ORIGIN_TOL:g})"
    )
    return CheckResult(
        "gradient factor",
        None,
        ok,
        msg,
        value=float(max(err[i], dev0)),
        tolerance=tol,
        numbers={"q": float(q[i]), "f0": float(f(0.0))},
    )


def _plane_wave_response(kernel: Kernel, h: float, dim: int, k: float) -> float:
    r""":math:`\hat W(k) = \int W(r)\,\phi_d(kr)\,S_d(r)\,dr`: the kernel estimate of
    :math:`\cos(\mathbf{k}\cdot\mathbf{x})` at x = 0."""
    from scipy.special import j0

    W = _scalar_W(kernel, h, dim)
    phi = (math.cos, lambda s: float(j0(s)), lambda s: math.sin(s) / s if s else 1.0)[dim - 1]
    value, _ = _radial_integral(kernel, h, dim, lambda r: W(r) * phi(k * r))
    return value


def check_delta_limit(
    kernel: Kernel,
    dim: int,
    radii: Sequence[float] = (0.8, 0.4, 0.2, 0.1),
    k: float = 1.0,
    order: float = DELTA_ORDER,
    slack: float = DELTA_ORDER_SLACK,
) -> CheckResult:
    r"""The kernel estimate of :math:`f = \cos(\mathbf{k}\cdot\mathbf{x})` tends to f as the
    support radius falls through ``radii`` (h = radius/κ), the error falling as :math:`h^2`."""
    hs = [R / kernel.support for R in radii]
    errors = [abs(_plane_wave_response(kernel, h, dim, k) - 1.0) for h in hs]
    orders = [
        math.log2(a / b) if a > 0 and b > 0 else math.nan for a, b in itertools.pairwise(errors)
    ]
    falling = all(b < a for a, b in itertools.pairwise(errors))
    ok = falling and abs(orders[-1] - order) <= slack
    msg = (
        f"delta limit {dim}D: |⟨f⟩ − f| = {', '.join(f'{e:.3g}' for e in errors)} for "
        f"kR = {', '.join(f'{k * R:g}' for R in radii)} (f = cos(k·x)); observed order "
        f"{orders[-1]:.3f}, expected {order:g} ± {slack:g}"
    )
    if not falling:
        msg += "; the error does not fall as h → 0"
    return CheckResult(
        "delta limit",
        dim,
        ok,
        msg,
        value=orders[-1],
        tolerance=slack,
        numbers={"errors": errors, "orders": orders, "radii": list(radii)},
    )


def _lattice(dim: int, m: int, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Points dx·(i, j, k) for integers in [-m, m]; and the indices of the 3^d central ones."""
    axis = np.arange(-m, m + 1)
    idx = np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    centre = np.flatnonzero(np.max(np.abs(idx), axis=1) <= 1)
    return dx * idx.astype(float), centre


def _hessian_norm(kernel: Kernel, dim: int, q: np.ndarray) -> np.ndarray:
    r"""Largest |eigenvalue| of the Hessian of w(|x|) at q: :math:`\max(|w''|, |w'/q|)` (the
    Hessian of a radial function has eigenvalues w'' and, for d > 1, w'/q); w'' from
    ``second_derivative()`` or central differences of w'."""
    from sphframe.compile.kernel_eval import eval_f

    _, dwdq = kernel.shape_functions()
    d2 = kernel.second_derivative()
    if d2 is not None:
        out = np.abs(_eval(d2, q))
    else:
        step = 1e-6 * kernel.support
        out = np.abs(_eval(dwdq, q + step) - _eval(dwdq, np.maximum(q - step, 0.0))) / (2 * step)
    if dim > 1:
        out = np.maximum(out, np.abs(eval_f(dwdq, np.ascontiguousarray(q))))
    return out


class _RangeMax:
    """Maximum of sampled values over index ranges in O(1) per query (a sparse table)."""

    def __init__(self, values: np.ndarray):
        self.levels = [values]
        while 2 ** len(self.levels) <= len(values):
            prev, half = self.levels[-1], 2 ** (len(self.levels) - 1)
            self.levels.append(np.maximum(prev[:-half], prev[half:]))

    def __call__(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """max(values[lo:hi + 1]) for each pair (lo <= hi)."""
        k = np.floor(np.log2(hi - lo + 1)).astype(int)
        out = np.empty(len(lo))
        for level in np.unique(k):
            sel = k == level
            table = self.levels[level]
            out[sel] = np.maximum(table[lo[sel]], table[hi[sel] - 2**level + 1])
        return out


def _pair_lipschitz(kernel: Kernel, dim: int, h: float, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    r"""For each row, a Lipschitz constant of ∇W on the segment from separation a to b: the
    largest Hessian norm :math:`\sigma_d h^{-d-2}\max(|w''|, |w'/q|)` over the q the segment
    passes through (sampled every 5e-5 κ, widened by one grid point each side, plus
    ``_SAMPLING_ALLOWANCE`` for a maximum between grid points)."""
    q = kernel.support * 1.5 * np.arange(30001) / 30000
    table = _RangeMax(_hessian_norm(kernel, dim, q))
    d = b - a
    t = np.clip(-(a * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-300), 0.0, 1.0)
    r_lo = np.linalg.norm(a + t[:, None] * d, axis=1)
    r_hi = np.maximum(np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1))
    lo = np.clip(np.searchsorted(q, r_lo / h) - 1, 0, len(q) - 1)
    hi = np.clip(np.searchsorted(q, r_hi / h), 0, len(q) - 1)
    return (1.0 + _SAMPLING_ALLOWANCE) * kernel.norm(h, dim) / h**2 * table(lo, hi)


def _lattice_sums(
    kernel: Kernel, dim: int, h: float, x: np.ndarray, centre: np.ndarray, volume: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""For each centre particle i: :math:`\sum_j V \nabla W_{ij}` (rows) and
    :math:`\sum_j V |\nabla W_{ij}|`, by brute force over all j."""
    sums, scales = [], []
    for i in centre:
        g = kernel.gradW(x[i] - x, h, dim)
        sums.append(volume * g.sum(axis=0))
        scales.append(volume * np.linalg.norm(g, axis=1).sum())
    return np.array(sums), np.array(scales)


def check_lattice_consistency(
    kernel: Kernel,
    dim: int,
    perturbation: float = 0.0,
    seed: int = 0,
    dx: float = 0.1,
    tol: float = ROUNDING_TOL,
) -> CheckResult:
    r""":math:`\sum_j V_j \nabla W_{ij} \approx 0` at interior particles of a lattice of spacing
    dx, :math:`V_j = dx^d`, :math:`h = h_\mathrm{factor}\,dx`.

    ``perturbation = 0``: a regular lattice, where the sum vanishes by symmetry up to rounding
    (``tol`` relative to :math:`\sum_j V|\nabla W_{ij}|`). ``perturbation > 0``: every
    coordinate moved by a uniform random amount in ±perturbation·dx; the sum must stay below
    :math:`\sum_j V L_{ij} |\boldsymbol\eta_i - \boldsymbol\eta_j|` + rounding (see
    :func:`_perturbation_bound`). The bound is rigorous, not sharp: the first-party kernels reach
    a fraction of it (their residuals partly cancel); it fails for a gradient that is rough on
    the scale of the displacements. Small systematic errors are the regular lattice's job."""
    h = kernel.h_factor * dx
    eps = perturbation * dx
    m = math.ceil((kernel.radius(h) + 2 * eps * math.sqrt(dim)) / dx) + 2
    x0, centre = _lattice(dim, m, dx)
    volume = dx**dim
    s0, scale0 = _lattice_sums(kernel, dim, h, x0, centre, volume)
    res0 = np.linalg.norm(s0, axis=1)
    name = "consistency (regular)" if eps == 0 else f"consistency ({perturbation:.0%} perturbed)"
    if eps == 0:
        rel = float(np.max(res0 / scale0))
        ok = rel <= tol
        msg = (
            f"{name} {dim}D: max |Σ_j V ∇W_ij| = {rel:.3g}·Σ_j V|∇W_ij| on a regular "
            f"lattice (h = {kernel.h_factor:g} dx), expected ≤ {tol:g} (rounding)"
        )
        return CheckResult(
            name,
            dim,
            ok,
            msg,
            value=rel,
            tolerance=tol,
            numbers={"relative residual": rel, "particles": len(x0)},
        )
    eta = np.random.default_rng(seed).uniform(-eps, eps, size=x0.shape)
    s, scale = _lattice_sums(kernel, dim, h, x0 + eta, centre, volume)
    res = np.linalg.norm(s, axis=1)
    bound = np.array([_perturbation_bound(kernel, dim, h, x0, eta, i, volume) for i in centre])
    bound += tol * (scale + scale0)
    worst = int(np.argmax(res / bound))
    ratio = float(res[worst] / bound[worst])
    rel = float(np.max(res / scale))
    ok = ratio <= 1.0
    msg = (
        f"{name} {dim}D: max |Σ_j V ∇W_ij| = {rel:.3g}·Σ_j V|∇W_ij| (h = "
        f"{kernel.h_factor:g} dx, displacements ≤ {perturbation:g} dx); residual/bound = "
        f"{ratio:.3g}, expected ≤ 1 (bound Σ_j V L_ij |η_i − η_j|)"
    )
    return CheckResult(
        name,
        dim,
        ok,
        msg,
        value=ratio,
        tolerance=1.0,
        numbers={"relative residual": rel, "residual/bound": ratio, "particles": len(x0)},
    )


def _perturbation_bound(
    kernel: Kernel, dim: int, h: float, x0: np.ndarray, eta: np.ndarray, i: int, volume: float
) -> float:
    r""":math:`\sum_j V L_{ij} |\boldsymbol\eta_i - \boldsymbol\eta_j|`: how far the sum at i
    can move from its regular-lattice value 0 when the particles move by η (mean-value theorem
    on each term, :math:`L_{ij}` the Lipschitz constant of ∇W between the two separations)."""
    a = x0[i] - x0
    b = a + eta[i] - eta
    near = np.minimum(np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)) < kernel.radius(h)
    a, b = a[near], b[near]
    lip = _pair_lipschitz(kernel, dim, h, a, b)
    return float(volume * (lip * np.linalg.norm(b - a, axis=1)).sum())


def check_laplacian(
    kernel: Kernel, dim: int, h: float = 1.0, tol: float = NORMALISATION_TOL
) -> CheckResult:
    r""":math:`\int \nabla^2 W\,dV = 0` and :math:`\int r^2\nabla^2 W\,dV = 2d`, through
    :meth:`~sphframe.interfaces.Kernel.lap` (kernels with ``second_derivative()`` only)."""
    if kernel.second_derivative() is None:
        return CheckResult(
            "laplacian",
            dim,
            True,
            f"laplacian {dim}D: no second_derivative() (optional)",
            skipped=True,
        )

    def lap(r: float) -> float:
        return float(kernel.lap(np.array([r]), h, dim)[0])

    absolute, _ = _radial_integral(kernel, h, dim, lambda r: abs(lap(r)))
    m0, _ = _radial_integral(kernel, h, dim, lap, epsabs=1e-13 * absolute)
    m2, _ = _radial_integral(kernel, h, dim, lambda r: r * r * lap(r))
    dev0, dev2 = abs(m0) / absolute, abs(m2 / (2 * dim) - 1.0)
    ok = dev0 <= tol and dev2 <= tol
    msg = (
        f"laplacian {dim}D: ∫∇²W dV = {m0:.3g} (= {dev0:.3g}·∫|∇²W| dV, expected 0), "
        f"∫r²∇²W dV = {m2:.10g} (expected 2d = {2 * dim}), tolerance {tol:g}"
    )
    return CheckResult(
        "laplacian",
        dim,
        ok,
        msg,
        value=max(dev0, dev2),
        tolerance=tol,
        numbers={"moment0": m0, "moment2": m2},
    )


def check_non_negative(kernel: Kernel) -> CheckResult:
    """w(q) ≥ 0 on the support; skipped for kernels that declare ``non_negative = False``."""
    w, _ = kernel.shape_functions()
    q = np.concatenate([[0.0], _q_grid(kernel, 20011)])
    values = _eval(w, q)
    i = int(np.argmin(values))
    lowest = f"min w = {values[i]:.6g} at q = {q[i]:.4g}"
    if not getattr(kernel, "non_negative", True):
        return CheckResult(
            "non-negativity",
            None,
            True,
            f"non-negativity: not claimed (non_negative = False); {lowest}",
            value=float(values[i]),
            skipped=True,
        )
    ok = bool(values[i] >= 0.0)
    return CheckResult(
        "non-negativity",
        None,
        ok,
        f"non-negativity: {lowest}, expected ≥ 0 (declare non_negative = False if intended)",
        value=float(values[i]),
        tolerance=0.0,
    )


# ---- all checks ---------------------------------------------------------------------------
def _dimension_checks(kernel: Kernel, dim: int) -> list[CheckResult]:
    checks: list[tuple[str, Callable[[], CheckResult]]] = [
        ("normalisation", lambda: check_normalisation(kernel, dim)),
        ("symmetry", lambda: check_symmetry(kernel, dim)),
        ("radial gradient", lambda: check_radial_gradient(kernel, dim)),
        ("compact support", lambda: check_compact_support(kernel, dim)),
        ("finite F(0)", lambda: check_gradient_at_origin(kernel, dim)),
        ("delta limit", lambda: check_delta_limit(kernel, dim)),
        ("consistency (regular)", lambda: check_lattice_consistency(kernel, dim)),
        (
            f"consistency ({PERTURBATION:.0%} perturbed)",
            lambda: check_lattice_consistency(kernel, dim, perturbation=PERTURBATION),
        ),
        ("laplacian", lambda: check_laplacian(kernel, dim)),
    ]
    return [_guard(name, dim, fn) for name, fn in checks]


def check_kernel(kernel: Kernel, dims: Iterable[int] | None = None) -> list[CheckResult]:
    """Every check, for each of ``dims`` (default: every dimension the kernel declares).

    A dimension the kernel has no form in gives one failed ``dimension`` result carrying the
    kernel's own ``check_dimension`` message."""
    results = [
        _guard("derivative", None, lambda: check_derivative(kernel)),
        _guard("second derivative", None, lambda: check_second_derivative(kernel)),
        _guard("gradient factor", None, lambda: check_gradient_factor(kernel)),
        _guard("non-negativity", None, lambda: check_non_negative(kernel)),
    ]
    for dim in kernel.dimensions if dims is None else dims:
        try:
            kernel.check_dimension(dim)
        except ValueError as exc:
            results.append(CheckResult("dimension", dim, False, str(exc)))
            continue
        results.extend(_dimension_checks(kernel, dim))
    return results


def failures(results: Iterable[CheckResult]) -> list[CheckResult]:
    """The results that did not pass."""
    return [r for r in results if not r.passed]


def assert_kernel_conforms(kernel: Kernel, dims: Iterable[int] | None = None) -> None:
    """Raise ``AssertionError`` listing every failed check (for a plugin author's test suite)."""
    bad = failures(check_kernel(kernel, dims))
    if bad:
        raise AssertionError(
            f"kernel {kernel.kind!r} fails {len(bad)} check(s):\n  "
            + "\n  ".join(r.message for r in bad)
        )


def check_kernel_report(
    kernel: Kernel, console: Console | None = None, dims: Iterable[int] | None = None
) -> bool:
    """Run :func:`check_kernel`, print a table, return whether every check passed."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = console or Console()
    results = check_kernel(kernel, dims)
    table = Table(title=f"kernel {kernel.kind!r}: conformance checks")
    for col in ("check", "dim", "result", "details"):
        table.add_column(col, overflow="fold")
    style = {"pass": "green", "FAIL": "bold red", "skip": "yellow"}
    for r in results:
        table.add_row(
            r.name,
            "" if r.dim is None else f"{r.dim}D",
            f"[{style[r.status]}]{r.status}[/]",
            escape(r.message),
        )
    console.print(table)
    bad = failures(results)
    if bad:
        console.print(
            f"[bold red]{len(bad)} of {len(results)} checks failed:[/] "
            + "; ".join(r.label for r in bad)
        )
    else:
        console.print(f"[green]all {len(results)} checks passed[/]")
    return not bad
