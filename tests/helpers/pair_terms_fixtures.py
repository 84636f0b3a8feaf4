r"""Test equations with pair terms, as a third-party package would write them (sphframe's public
interfaces only), and broken ones for the bad-input tests.

The njit functions live here, in an importable module, because the framework imports pair
functions by module path to cache the loops it generates. Registered through fake entry points
(``tests/conftest.py``) as ``helpers.pair_terms_fixtures:<Class>``, or passed to
:class:`~sphframe.Simulation` directly.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numba
from pydantic import Field

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Equation


# ---- pair functions ----------------------------------------------------------------------------
@numba.njit(cache=True)
def scalar_diffusion_pair(F, r2, eta2, vol_j, c_i, c_j, kappa):
    r"""A passive scalar diffusing: :math:`2\kappa\sum_j V_j(c_i - c_j)F r^2/(r^2 + \eta^2)`."""
    return 2.0 * kappa * vol_j * (c_i - c_j) * F * r2 / (r2 + eta2)


@numba.njit(cache=True)
def density_source_pair(W, m_j, gain):
    r"""A made-up density source :math:`\dot\rho_i \mathrel{+}= g\sum_j m_j W_{ij}`."""
    return gain * m_j * W


@numba.njit(cache=True)
def plain_pair(W, m_j):
    return m_j * W


@numba.njit(cache=True)
def tuple_plus_float_pair(W, m_j):
    return m_j * W + (1.0, 2.0)  # a typing error: a float plus a tuple


@numba.njit(cache=True)
def writes_its_input_finish(i, acc, rho):
    rho[i] = acc  # rho is only read by the component: a read-only array in the loop


# ---- a third-party equation that joins the fused loop ------------------------------------------
class PassiveScalar(Equation):
    r"""A dye concentration c carried by the fluid and diffusing:
    :math:`\dot c_i = 2\kappa\sum_j V_j(c_i - c_j)\mathbf x_{ij}\cdot\nabla_iW_{ij}/(r^2 +
    \eta^2)`."""

    kind: Literal["test_scalar"] = "test_scalar"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho", "c")
    writes: ClassVar[tuple[str, ...]] = ("dc",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (
        FieldSpec("c", unit="kg/kg", initial=0.0, rate="dc", description="dye concentration"),
    )

    kappa: float = Field(1e-3, ge=0, description="diffusivity [m^2/s]")

    def pair_terms(self, state):
        return [PairTerm(scalar_diffusion_pair, into=("dc",), constants={"kappa": self.kappa})]


class DensitySource(Equation):
    """A third-party term adding into the density rate that the continuity equation declares."""

    kind: Literal["test_density_source"] = "test_density_source"
    reads: ClassVar[tuple[str, ...]] = ("x", "m")
    writes: ClassVar[tuple[str, ...]] = ("drho",)

    gain: float = Field(0.5, description="source strength [1/s]")

    def pair_terms(self, state):
        return [PairTerm(density_source_pair, into=("drho",), constants={"gain": self.gain})]


# ---- bad input -------------------------------------------------------------------------------
class ReadsUnprovided(Equation):
    """Reads a field ``conc`` that no scene or component provides."""

    kind: Literal["test_reads_conc"] = "test_reads_conc"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "conc")
    writes: ClassVar[tuple[str, ...]] = ("q",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("q"),)

    def pair_terms(self, state):
        return [PairTerm(plain_pair, into=("q",))]


class ScalarC(Equation):
    """Declares ``c`` as a dimensionless scalar."""

    kind: Literal["test_c_scalar"] = "test_c_scalar"
    reads: ClassVar[tuple[str, ...]] = ("x",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("c", unit="-"),)


class VectorC(Equation):
    """Declares ``c`` as a dimensionless vector."""

    kind: Literal["test_c_vector"] = "test_c_vector"
    reads: ClassVar[tuple[str, ...]] = ("x",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("c", vector=True, unit="-"),)


class KelvinC(Equation):
    """Declares ``c`` as a scalar in kelvin."""

    kind: Literal["test_c_kelvin"] = "test_c_kelvin"
    reads: ClassVar[tuple[str, ...]] = ("x",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("c", unit="K"),)


class DoesNotCompile(Equation):
    """Its pair function adds a tuple to a float."""

    kind: Literal["test_does_not_compile"] = "test_does_not_compile"
    reads: ClassVar[tuple[str, ...]] = ("x", "m")
    writes: ClassVar[tuple[str, ...]] = ("q",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("q"),)

    def pair_terms(self, state):
        return [PairTerm(tuple_plus_float_pair, into=("q",))]


class IntoUndeclared(Equation):
    """Sums into ``rho`` through ``into`` but declares no writes of it."""

    kind: Literal["test_into_undeclared"] = "test_into_undeclared"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("q",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("q"),)

    def pair_terms(self, state):
        return [PairTerm(plain_pair, into=("rho",))]


class FinishWritesInput(Equation):
    """Its finish function writes ``rho``, which the component only reads."""

    kind: Literal["test_finish_writes_input"] = "test_finish_writes_input"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("q",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (FieldSpec("q"),)

    def pair_terms(self, state):
        return [PairTerm(plain_pair, into=("acc",), finish=writes_its_input_finish)]
