"""Conformance of every registered kernel, first-party or installed by another package.

The tests are generated over ``registry.available("kernels")`` and each kernel's dimensions
(ids such as ``test_normalisation[wendland_c2-2d]``), so a kernel added by ``pip install`` is
tested with no edit here. The checks themselves live in :mod:`sphframe.testing.kernels`; the
second half of this file proves that they catch deliberately broken kernels.
"""

from __future__ import annotations

import io
import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rich.console import Console

from sphframe import registry
from sphframe.interfaces import Kernel
from sphframe.testing import kernels as kc
from sphframe.testing import strategies as sst
from sphframe_plugins.kernels.cubic_spline import CubicSpline
from sphframe_plugins.kernels.liu_quartic import LiuQuartic
from sphframe_plugins.kernels.lucy_quartic import LucyQuartic
from sphframe_plugins.kernels.quintic_spline import QuinticSpline

FEW = settings(max_examples=8, deadline=None)


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise ``kernel`` (and ``dim``) over every usable registered kernel."""
    if "kernel" not in metafunc.fixturenames:
        return
    names = registry.available("kernels")
    if "dim" in metafunc.fixturenames:
        cases = [(n, d) for n in names for d in registry.get("kernels", n).dimensions]
        metafunc.parametrize(
            ("kernel", "dim"),
            [(registry.get("kernels", n)(), d) for n, d in cases],
            ids=[f"{n}-{d}d" for n, d in cases],
        )
    else:
        metafunc.parametrize("kernel", [registry.get("kernels", n)() for n in names], ids=names)


def _assert(result: kc.CheckResult) -> None:
    if result.skipped:
        pytest.skip(result.message)
    assert result.passed, result.message


# ---- every registered kernel ------------------------------------------------------------
@FEW
@given(h=sst.smoothing_lengths())
def test_normalisation(kernel: Kernel, dim: int, h: float) -> None:
    _assert(kc.check_normalisation(kernel, dim, hs=(h,)))


@FEW
@given(h=sst.smoothing_lengths(), data=st.data())
def test_symmetry(kernel: Kernel, dim: int, h: float, data: st.DataObject) -> None:
    x = data.draw(sst.separations(dim, max_radius=1.5 * kernel.radius(h)), label="x")
    _assert(kc.check_symmetry(kernel, dim, h, x))


@FEW
@given(h=sst.smoothing_lengths(), data=st.data())
def test_radial_gradient(kernel: Kernel, dim: int, h: float, data: st.DataObject) -> None:
    x = data.draw(sst.separations(dim, max_radius=1.5 * kernel.radius(h)), label="x")
    _assert(kc.check_radial_gradient(kernel, dim, h, x))


@FEW
@given(h=sst.smoothing_lengths(), data=st.data())
def test_compact_support(kernel: Kernel, dim: int, h: float, data: st.DataObject) -> None:
    radius = kernel.radius(h)
    x = data.draw(sst.separations(dim, min_radius=radius, max_radius=4 * radius), label="x")
    _assert(kc.check_compact_support(kernel, dim, h, x))


def test_derivative(kernel: Kernel) -> None:
    _assert(kc.check_derivative(kernel))


def test_second_derivative(kernel: Kernel) -> None:
    _assert(kc.check_second_derivative(kernel))


def test_gradient_factor(kernel: Kernel) -> None:
    _assert(kc.check_gradient_factor(kernel))


def test_non_negative(kernel: Kernel) -> None:
    _assert(kc.check_non_negative(kernel))


@FEW
@given(h=sst.smoothing_lengths())
def test_finite_gradient_at_origin(kernel: Kernel, dim: int, h: float) -> None:
    _assert(kc.check_gradient_at_origin(kernel, dim, h))


def test_delta_limit(kernel: Kernel, dim: int) -> None:
    _assert(kc.check_delta_limit(kernel, dim))


def test_consistency_regular_lattice(kernel: Kernel, dim: int) -> None:
    _assert(kc.check_lattice_consistency(kernel, dim))


@settings(max_examples=3, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_consistency_perturbed_lattice(kernel: Kernel, dim: int, seed: int) -> None:
    _assert(kc.check_lattice_consistency(kernel, dim, perturbation=kc.PERTURBATION, seed=seed))


def test_laplacian(kernel: Kernel, dim: int) -> None:
    _assert(kc.check_laplacian(kernel, dim))


def test_vectorised_matches_compiled(kernel: Kernel, dim: int) -> None:
    """W, ∂W/∂r and F (what scripts use) equal the compiled constants × shape functions (what
    the pair loops use)."""
    h = 0.7
    ck = kernel.compiled(h, dim)
    r = np.linspace(0.0, 1.2 * kernel.radius(h), 97)[1:]
    w = np.array([ck.norm * ck.w(x / h) for x in r])
    dw = np.array([ck.norm / h * ck.dwdq(x / h) for x in r])
    assert ck.radius == pytest.approx(kernel.support * h)
    np.testing.assert_allclose(kernel.W(r, h, dim), w, rtol=1e-14, atol=0)
    np.testing.assert_allclose(kernel.dWdr(r, h, dim), dw, rtol=1e-14, atol=0)
    np.testing.assert_allclose(kernel.F(r, h, dim) * r, dw, rtol=1e-12, atol=1e-14 * abs(dw).max())


def test_report_passes(kernel: Kernel) -> None:
    out = io.StringIO()
    ok = kc.check_kernel_report(kernel, console=Console(file=out, width=200))
    assert ok, out.getvalue()
    assert "checks passed" in out.getvalue()


# ---- first-party specifics --------------------------------------------------------------
def _first_party(name: str) -> Kernel:
    return registry.get("kernels", name)()


@pytest.mark.parametrize(
    "name, support, h_factor",
    [
        ("cubic_spline", 2.0, 1.3),
        ("lucy_quartic", 1.0, 2.6),
        ("liu_quartic", 2.0, 1.3),
        ("quintic_spline", 3.0, 1.0),
        ("wendland_c2", 2.0, 1.3),
    ],
)
def test_support_radius_and_default_spacing(name: str, support: float, h_factor: float) -> None:
    """The support radius is κh (Lucy's is h, not 2h); the defaults give 2.6-3 dx."""
    k = _first_party(name)
    assert k.support == support
    assert k.radius(0.5) == pytest.approx(0.5 * support)
    assert k.h_factor == h_factor
    assert 2.5 <= k.h_factor * k.support <= 3.0


def test_wendland_has_no_1d_form_and_points_to_lucy() -> None:
    k = _first_party("wendland_c2")
    assert k.dimensions == (2, 3)
    for call in (lambda: k.check_dimension(1), lambda: k.sigma(1), lambda: k.norm(1.0, 1)):
        with pytest.raises(ValueError, match="no form in 1D.*lucy_quartic"):
            call()
    [result] = [r for r in kc.check_kernel(k, dims=[1]) if r.dim == 1]
    assert not result.passed and "lucy_quartic" in result.message


def test_wendland_1d_is_lucy_rescaled() -> None:
    """Wendland's C2 function of 1D, (1 - r)^3 (1 + 3r), is Lucy's w(q) (support 1)."""
    lucy_w, _ = _first_party("lucy_quartic").shape_functions()
    r = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(
        [lucy_w(x) for x in r], (1 - r) ** 3 * (1 + 3 * r), rtol=1e-14, atol=1e-16
    )


def test_every_first_party_kernel_has_a_second_derivative() -> None:
    for name in ("cubic_spline", "lucy_quartic", "liu_quartic", "quintic_spline", "wendland_c2"):
        assert _first_party(name).second_derivative() is not None, name


@pytest.mark.parametrize(
    "name, dim", [("cubic_spline", 2), ("quintic_spline", 3), ("lucy_quartic", 1)]
)
def test_laplacian_at_origin_is_d_times_w2(name: str, dim: int) -> None:
    r""":math:`\nabla^2 W(0) = d\,\sigma_d h^{-d-2} w''(0)` (the (d-1) W'/r term → (d-1) W'')."""
    k = _first_party(name)
    h = 0.3
    d2 = k.second_derivative()
    expected = dim * k.norm(h, dim) / h**2 * d2(0.0)
    assert k.lap(np.array([0.0]), h, dim)[0] == pytest.approx(expected, rel=1e-9)


def test_liu_quartic_goes_negative_as_documented() -> None:
    """w(9/5) = -19/12000 < 0: why it declares non_negative = False."""
    w, dwdq = _first_party("liu_quartic").shape_functions()
    assert w(1.8) == pytest.approx(-19 / 12000, rel=1e-12)
    assert dwdq(1.8) == pytest.approx(0.0, abs=1e-14)
    assert LiuQuartic.non_negative is False


# ---- the checks catch broken kernels ----------------------------------------------------
@numba.njit
def _leaky_w(q):
    """Cubic spline with a tail on [2, 2.5): non-zero beyond the declared support."""
    if q < 2.0:
        return CUBIC_W(q)
    if q < 2.5:
        return 1e-4 * (2.5 - q)
    return 0.0


@numba.njit
def _leaky_dwdq(q):
    if q < 2.0:
        return CUBIC_DWDQ(q)
    if q < 2.5:
        return -1e-4
    return 0.0


@numba.njit
def _steep_dwdq(q):
    """1 % too steep."""
    return 1.01 * CUBIC_DWDQ(q)


@numba.njit
def _spiky_w(q):
    """(2 - q)^3: a cusp at q = 0 (w'(0) = -12)."""
    return (2.0 - q) ** 3 if q < 2.0 else 0.0


@numba.njit
def _spiky_dwdq(q):
    return -3.0 * (2.0 - q) ** 2 if q < 2.0 else 0.0


@numba.njit
def _summed_quintic_dwdq(q):
    """The quintic's w' as a sum of three terms: cancels to O(q) from size 480 near q = 0."""
    if q >= 3.0:
        return 0.0
    s = -5.0 * (3.0 - q) ** 4
    if q < 2.0:
        s += 30.0 * (2.0 - q) ** 4
    if q < 1.0:
        s -= 75.0 * (1.0 - q) ** 4
    return s


@numba.njit
def _lucy_d2(q):
    return -12.0 * (1.0 - q) * (1.0 - 3.0 * q) if q < 1.0 else 0.0


def _cubic():
    from sphframe_plugins.kernels.shapes import cubic_dwdq, cubic_w

    return cubic_w, cubic_dwdq


CUBIC_W, CUBIC_DWDQ = _cubic()


class WrongSigma(CubicSpline):
    """Cubic spline with every constant 5 % too large."""

    kind: str = "wrong_sigma"

    def sigma(self, dim: int) -> float:
        return 1.05 * super().sigma(dim)


class Leaky(CubicSpline):
    kind: str = "leaky"

    def shape_functions(self):
        return _leaky_w, _leaky_dwdq

    def second_derivative(self):
        return None


class SteepDerivative(CubicSpline):
    kind: str = "steep"

    def shape_functions(self):
        return CUBIC_W, _steep_dwdq

    def second_derivative(self):
        return None


class Spiky(CubicSpline):
    """(2 - q)^3 with its correct constants 1/8, 5/(16 pi), 15/(64 pi)."""

    kind: str = "spiky"

    def sigma(self, dim: int) -> float:
        return {1: 1 / 8, 2: 5 / (16 * math.pi), 3: 15 / (64 * math.pi)}[dim]

    def shape_functions(self):
        return _spiky_w, _spiky_dwdq

    def second_derivative(self):
        return None


class CancellingQuintic(QuinticSpline):
    kind: str = "cancelling_quintic"

    def shape_functions(self):
        return QuinticSpline.shape_functions(self)[0], _summed_quintic_dwdq

    def second_derivative(self):
        return None


class WrongSecondDerivative(CubicSpline):
    kind: str = "wrong_d2"

    def second_derivative(self):
        return _lucy_d2


class OffsetGradient(CubicSpline):
    """A gradW override with a constant offset: not odd in x."""

    kind: str = "offset_gradient"

    def gradW(self, xij, h, dim):
        return super().gradW(xij, h, dim) + 1e-3 * self.norm(h, dim) / h


class WrongF(CubicSpline):
    """F = (1/r) dW/dr off by 1 %, so ∇W = F x disagrees with ∂W/∂r."""

    kind: str = "wrong_f"

    def F(self, r, h, dim):
        return 1.01 * super().F(r, h, dim)


class RoughGradient(CubicSpline):
    """A gradW override with a radial ripple of 10 % of max |∇W| and wavelength h/30: odd in x
    (so symmetric, and cancelling on a regular lattice) but rough on the scale of disorder."""

    kind: str = "rough_gradient"

    def gradW(self, xij, h, dim):
        xij = np.atleast_2d(np.asarray(xij, dtype=float))
        r = np.linalg.norm(xij, axis=1)
        ripple = 0.1 * self.norm(h, dim) / h * np.sin(200 * r / h) * (r < self.radius(h))
        return super().gradW(xij, h, dim) + (ripple / np.maximum(r, 1e-300))[:, None] * xij


class WrongGradientFactor(CubicSpline):
    """w'(q)/q of another kernel (Lucy's) beside the cubic spline's own w and w'."""

    kind: str = "wrong_gradient_factor"

    def gradient_factor(self):
        return LucyQuartic().gradient_factor()


class ClaimsNonNegative(LiuQuartic):
    kind: str = "claims_non_negative"
    non_negative = True


BROKEN = [
    (WrongSigma(), 2, {"normalisation", "delta limit", "laplacian"}),
    (Leaky(), 2, {"compact support"}),
    (SteepDerivative(), 2, {"derivative"}),
    (Spiky(), 2, {"finite F(0)"}),
    (CancellingQuintic(), 3, {"finite F(0)"}),
    (WrongSecondDerivative(), 2, {"second derivative", "laplacian"}),
    (
        OffsetGradient(),
        2,
        {"symmetry", "radial gradient", "compact support", "consistency (regular)"},
    ),
    (WrongF(), 2, {"radial gradient", "finite F(0)"}),
    (RoughGradient(), 1, {"radial gradient", "consistency (5% perturbed)"}),
    (ClaimsNonNegative(), 2, {"non-negativity"}),
    (WrongGradientFactor(), 2, {"gradient factor"}),
]


@pytest.mark.parametrize("broken, dim, failing", BROKEN, ids=[k.kind for k, _, _ in BROKEN])
def test_checks_catch_broken_kernel(broken: Kernel, dim: int, failing: set[str]) -> None:
    """Exactly the broken property fails, and its message names the property."""
    results = kc.check_kernel(broken, dims=[dim])
    failed = {r.name for r in results if not r.passed}
    assert failed == failing, [r.message for r in results if not r.passed]
    for r in results:
        if not r.passed:
            assert r.message.startswith(r.name), r.message


def test_normalisation_message_says_how_far_off() -> None:
    r = kc.check_normalisation(WrongSigma(), 2)
    assert not r.passed
    assert r.message.startswith("normalisation 2D: ∫W dV = 1.05")
    assert "expected 1 ± 1e-06" in r.message
    assert r.value == pytest.approx(0.05, rel=1e-9)


def test_compact_support_message_says_where() -> None:
    r = kc.check_compact_support(Leaky(), 3, h=0.5)
    assert not r.passed and "beyond the support radius R = 2 h = 1" in r.message
    assert r.value > 0


def test_assert_kernel_conforms_lists_failures() -> None:
    kc.assert_kernel_conforms(CubicSpline(), dims=[1])
    with pytest.raises(AssertionError, match="normalisation 1D"):
        kc.assert_kernel_conforms(WrongSigma(), dims=[1])


def test_a_raising_kernel_fails_its_checks_without_crashing() -> None:
    class Raises(CubicSpline):
        kind: str = "raises"

        def sigma(self, dim: int) -> float:
            raise RuntimeError("no table")

    results = kc.check_kernel(Raises(), dims=[2])
    norm = next(r for r in results if r.name == "normalisation")
    assert not norm.passed and "RuntimeError: no table" in norm.message


# ---- the public strategies deliver what they promise ------------------------------------
@FEW
@given(h=sst.smoothing_lengths(1e-2, 1e2), dim=sst.dimensions(), data=st.data())
def test_separation_strategy_respects_its_radii(h: float, dim: int, data: st.DataObject) -> None:
    assert 1e-2 <= h <= 1e2 * (1 + 1e-12)
    x = data.draw(sst.separations(dim, min_radius=h, max_radius=3 * h))
    r = np.linalg.norm(x, axis=1)
    assert x.shape[1] == dim and len(x) >= 1
    assert np.all(r >= h * (1 - 1e-12)) and np.all(r <= 3 * h * (1 + 1e-12))


@FEW
@given(data=st.data())
def test_point_cloud_strategy_stays_in_its_box(data: st.DataObject) -> None:
    box = (1.0, 2.5, 0.5)
    x = data.draw(sst.point_clouds(dim=3, max_n=40, box=box))
    assert x.shape[1] == 3
    assert np.all(x >= 0) and np.all(x < np.array(box))


def test_point_cloud_strategy_can_produce_coincident_and_empty_clouds() -> None:
    from hypothesis import find

    find(sst.point_clouds(dim=2, min_n=2), lambda x: len(np.unique(x, axis=0)) < len(x))
    find(sst.point_clouds(dim=1), lambda x: len(x) == 0)


@FEW
@given(data=st.data())
def test_periodic_box_strategy_allows_the_search_assumption(data: st.DataObject) -> None:
    period = data.draw(sst.periodic_boxes(2, radius=0.3))
    assert period.shape == (2,)
    assert all(p == 0.0 or p >= 0.6 for p in period)


@settings(max_examples=5, deadline=None)
@given(k=sst.kernels(h_factor=st.floats(0.5, 3.0)))
def test_kernel_strategy_builds_registered_kernels(k: Kernel) -> None:
    assert k.kind in registry.available("kernels") and 0.5 <= k.h_factor <= 3.0


def test_a_gradient_factor_that_is_not_compiled_is_refused_by_name() -> None:
    from sphframe.errors import PluginError

    class PythonFactor(CubicSpline):
        kind: str = "python_factor"

        def gradient_factor(self):
            return lambda q: -3.0 + 2.25 * q

    with pytest.raises(
        PluginError,
        match="kernel 'python_factor': gradient_factor\\(\\) must return a numba @njit function",
    ):
        PythonFactor().compiled(0.1, 2)


# ---- shape functions declared once (``shapes``) or written by hand -----------------------
FIRST_PARTY_PREFIXES = {
    "cubic_spline": "cubic",
    "lucy_quartic": "lucy",
    "liu_quartic": "liu",
    "quintic_spline": "quintic",
    "wendland_c2": "wendland_c2",
}


@pytest.mark.parametrize("name", sorted(FIRST_PARTY_PREFIXES))
def test_first_party_kernels_resolve_their_declared_shapes(name: str) -> None:
    from sphframe_plugins.kernels import shapes

    prefix = FIRST_PARTY_PREFIXES[name]
    k = _first_party(name)
    assert type(k).shapes == f".shapes:{prefix}"
    assert k.shape_functions() == (
        getattr(shapes, f"{prefix}_w"),
        getattr(shapes, f"{prefix}_dwdq"),
    )
    assert k.gradient_factor() is getattr(shapes, f"{prefix}_f")
    assert k.gradient_factor_in_use() is getattr(shapes, f"{prefix}_f")
    assert k.second_derivative() is getattr(shapes, f"{prefix}_d2wdq2")


class HandWrittenCubic(Kernel):
    """A kernel that writes its methods itself, as a third-party package may (no ``shapes``)."""

    kind: str = "hand_written_cubic"

    def sigma(self, dim: int) -> float:
        return CubicSpline().sigma(dim)

    def shape_functions(self):
        return CUBIC_W, CUBIC_DWDQ

    def gradient_factor(self):
        return CubicSpline().gradient_factor()

    def second_derivative(self):
        return CubicSpline().second_derivative()


def test_a_kernel_writing_its_shape_functions_by_hand_conforms_and_uses_its_factor() -> None:
    k = HandWrittenCubic()
    assert HandWrittenCubic.shapes is None
    assert k.gradient_factor_in_use() is CubicSpline().gradient_factor()
    failures = [c for c in kc.check_kernel(k, dims=[2]) if not c.passed]
    assert not failures, failures


class DeclaredSpiky(HandWrittenCubic):
    """New shapes declared below a parent that wrote a gradient factor and d2w/dq2 by hand: the
    declaration gives all three methods, and this module has no ``_spiky_f``/``_spiky_d2wdq2``."""

    kind: str = "declared_spiky"
    shapes = f"{__name__}:_spiky"


def test_declared_shapes_replace_a_parents_hand_written_methods() -> None:
    k = DeclaredSpiky()
    assert k.shape_functions() == (_spiky_w, _spiky_dwdq)
    assert k.gradient_factor() is None and k.gradient_factor_in_use() is None
    assert k.second_derivative() is None


def test_a_subclass_writing_new_shapes_does_not_inherit_the_declared_factor() -> None:
    # Spiky (above) derives from CubicSpline, whose three methods come from its declaration
    assert Spiky().gradient_factor() is CubicSpline().gradient_factor()
    assert Spiky().gradient_factor_in_use() is None
    assert WrongGradientFactor().gradient_factor_in_use() is LucyQuartic().gradient_factor()


@pytest.mark.parametrize("declared", ["", "x:", ":cubic", "a b:c", "shapes:cubic:w", 3])
def test_a_malformed_shapes_declaration_is_refused_when_the_class_is_made(declared) -> None:
    with pytest.raises(TypeError, match="shapes must be 'module:prefix' or 'module'"):
        type(
            "Malformed",
            (CubicSpline,),
            {
                "__module__": __name__,
                "shapes": declared,
                "__annotations__": {"kind": str},
                "kind": "m",
            },
        )


def test_a_declaration_naming_missing_functions_is_refused_by_name() -> None:
    from sphframe.registry import PluginError

    class NoSuchPrefix(CubicSpline):
        kind: str = "no_such_prefix"
        shapes = f"{__name__}:_nothing"

    class NoSuchModule(CubicSpline):
        kind: str = "no_such_module"
        shapes = "sphframe_plugins.kernels.no_such_module:cubic"

    class RelativeOutsideAPackage(CubicSpline):
        kind: str = "relative_outside"
        shapes = ".shapes:cubic"  # relative to this test module, which is in no package

    with pytest.raises(PluginError, match="kernel 'no_such_prefix': shapes = .* names no w "):
        NoSuchPrefix().compiled(0.1, 2)
    assert NoSuchPrefix().second_derivative() is None
    with pytest.raises(
        PluginError,
        match="kernel 'no_such_module': .*cannot import 'sphframe_plugins.kernels.no_such_module'",
    ):
        NoSuchModule().shape_functions()
    with pytest.raises(PluginError, match="kernel 'relative_outside': .*cannot import"):
        RelativeOutsideAPackage().gradient_factor()


def test_a_kernel_with_neither_shapes_nor_shape_functions_cannot_be_made() -> None:
    class Shapeless(Kernel):
        kind: str = "shapeless"

        def sigma(self, dim: int) -> float:
            return 1.0

    with pytest.raises(TypeError, match="abstract method shape_functions"):
        Shapeless()
