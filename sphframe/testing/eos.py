"""Conformance checks of an equation of state (for first-party and third-party plugins).

Each check takes an :class:`~sphframe.interfaces.EquationOfState` instance and raises
``AssertionError`` with a message naming the law and the broken property:

* :func:`check_reference_state`: :math:`p(\\rho_0) = 0`;
* :func:`check_inverse`: :math:`\\rho(p(\\rho)) = \\rho` over a weakly compressible range;
* :func:`check_sound_speed`: :math:`dp/d\\rho = c^2(\\rho)` by central differences, and
  :math:`c(\\rho_0) = c_0`;
* :func:`check_excess_density_function`: the compiled scalar inverse used in pair loops,
  :math:`\\rho(p) - \\rho_0`, agrees with the vectorised :meth:`density`;
* :func:`check_excess_density_parts_function`: where the law gives them, the odd and even
  parts of that excess agree with :math:`[E(p) \\mp E(-p)]/2`.

They use the law's own methods only, never its constants: a wrong stiffness, exponent or
inverse fails at least one of them.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "check_reference_state",
    "check_inverse",
    "check_sound_speed",
    "check_excess_density_function",
    "check_excess_density_parts_function",
    "ALL_CHECKS",
]

RHO0, C0 = 1000.0, 30.0
#: densities within +-3 % of rho0: the weakly compressible range (Mach 0.1 gives ~1 %)
RHO = RHO0 * np.linspace(0.97, 1.03, 61)


def _name(eos) -> str:
    return repr(getattr(eos, "kind", type(eos).__name__))


def check_reference_state(eos, rho0: float = RHO0, c0: float = C0) -> None:
    p0 = float(np.asarray(eos.pressure(np.array([rho0]), rho0, c0))[0])
    assert abs(p0) <= 1e-9 * rho0 * c0 * c0, f"{_name(eos)}: p(rho0) = {p0:g}, not 0"


def check_inverse(eos, rho0: float = RHO0, c0: float = C0) -> None:
    p = np.asarray(eos.pressure(RHO, rho0, c0), float)
    back = np.asarray(eos.density(p, rho0, c0), float)
    err = np.abs(back - RHO).max() / rho0
    assert err < 1e-10, f"{_name(eos)}: density(pressure(rho)) differs from rho by {err:.3g} rho0"


def check_sound_speed(eos, rho0: float = RHO0, c0: float = C0) -> None:
    d = 1e-6 * rho0
    dpdrho = (
        np.asarray(eos.pressure(RHO + d, rho0, c0)) - np.asarray(eos.pressure(RHO - d, rho0, c0))
    ) / (2 * d)
    c2 = np.asarray(eos.sound_speed(RHO, rho0, c0), float) ** 2
    err = np.abs(dpdrho - c2).max() / c0**2
    assert err < 1e-5, f"{_name(eos)}: dp/drho differs from sound_speed^2 by {err:.3g} c0^2"
    c_ref = float(np.asarray(eos.sound_speed(np.array([rho0]), rho0, c0))[0])
    assert abs(c_ref - c0) < 1e-9 * c0, f"{_name(eos)}: sound speed at rho0 is {c_ref}, not c0"


def check_excess_density_function(eos, rho0: float = RHO0, c0: float = C0) -> None:
    fn, k = eos.excess_density_function()
    p = np.asarray(eos.pressure(RHO, rho0, c0), float)
    scalar = rho0 + np.array([fn(float(pi), rho0, c0, float(k)) for pi in p])
    ref = np.asarray(eos.density(p, rho0, c0), float)
    err = np.abs(scalar - ref).max() / rho0
    assert err < 1e-8, (
        f"{_name(eos)}: the compiled density function differs from density() by {err:.3g} rho0"
    )


def check_excess_density_parts_function(eos, rho0: float = RHO0, c0: float = C0) -> None:
    """The parts in one call, against the excess at p and -p, over the weakly compressible
    pressures and the hydrostatic ones of a few spacings (where a closed form may differ from
    the law's own branch). Both ways agree to rounding: 1e-12 of :math:`|E(p)| + |E(-p)|`
    leaves room for the cancellation in :math:`E(p) + E(-p)`, and a part with a wrong sign,
    order or coefficient is off by its own size."""
    given = eos.excess_density_parts_function()
    if given is None:  # optional: pair loops call the excess twice
        return
    parts, k = given
    fn, k_excess = eos.excess_density_function()
    assert float(k) == float(k_excess), (
        f"{_name(eos)}: the parts function's constant {k} is not the excess function's {k_excess}"
    )
    scale = rho0 * c0 * c0
    p = np.concatenate(
        [np.asarray(eos.pressure(RHO, rho0, c0), float), scale * np.geomspace(1e-9, 1e-2, 40)]
    )
    for pi in np.concatenate([p, -p]):
        e_plus, e_minus = fn(float(pi), rho0, c0, float(k)), fn(float(-pi), rho0, c0, float(k))
        odd, even = parts(float(pi), rho0, c0, float(k))
        tol = 1e-12 * (abs(e_plus) + abs(e_minus)) + 1e-300
        for what, got, want in (
            ("odd", odd, 0.5 * (e_plus - e_minus)),
            ("even", even, 0.5 * (e_plus + e_minus)),
        ):
            assert abs(got - want) <= tol, (
                f"{_name(eos)}: the {what} part of the excess density at p = {pi:.6g} is "
                f"{got:.17g}, not {want:.17g}"
            )


ALL_CHECKS = (
    check_reference_state,
    check_inverse,
    check_sound_speed,
    check_excess_density_function,
    check_excess_density_parts_function,
)
