r"""A passive scalar carried by the fluid and diffusing: dye in water.

The scalar is the dye's mass fraction :math:`c` (kg of dye per kg of fluid), a field of every
particle. Advection needs no term: in SPH the particles move with the fluid, so the dye they
carry moves with them (the Lagrangian derivative is the time derivative of a particle's value).
What remains is Fickian diffusion,

.. math:: \frac{Dc}{Dt} = \frac1\rho\nabla\cdot(\rho D\nabla c),

discretised with the Brookshaw (1985) Laplacian in the symmetric form of Cleary & Monaghan
(1999, J. Comput. Phys. 148, 227) for a conductivity :math:`k = \rho D`:

.. math::
    \frac{dc_i}{dt} = D\sum_{j\ \mathrm{free}} m_j\Big(\frac1{\rho_i} + \frac1{\rho_j}\Big)
        (c_i - c_j)\,\frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2},
        \qquad \eta^2 = 10^{-4}h^2 .

For a uniform density it is the lecture's (Brookshaw/Filho) form
:math:`2D\sum_j V_j (c_i - c_j)\,\mathbf x_{ij}\cdot\nabla_i W_{ij}/(r_{ij}^2+\eta^2)`.

**What it conserves.** :math:`m_i\,dc_i/dt = \sum_j K_{ij}(c_i - c_j)` with
:math:`K_{ij} = D m_i m_j (1/\rho_i + 1/\rho_j)\,F_{ij} r_{ij}^2/(r_{ij}^2+\eta^2)` symmetric in
i and j, so :math:`\sum_i m_i\,dc_i/dt = 0` term by term: the dye mass :math:`\sum_i m_i c_i`
is conserved to round-off at every rate evaluation, and so by any explicit integrator, whatever
the particles do (the masses are constant). The form :math:`2D\sum_j V_j(\dots)` conserves
:math:`\sum_i V_i c_i` only while the volumes :math:`V_i = m_i/\rho_i` are those of the
evaluation; in a weakly compressible flow they change, and neither sum is then conserved.

**Walls.** The sum runs over the free (fluid) neighbours only: wall particles carry no dye and
take no part, so no dye diffuses into or out of a wall (zero flux, :math:`\partial c/\partial n =
0`, the physical condition at an impermeable wall), and the free surface is likewise a zero-flux
boundary. Including the walls with :math:`c_w = 0` would make them a sink (a Dirichlet wall)
and break the conservation above.

**Time step.** Explicit diffusion is stable for :math:`\Delta t \le C R^2/D` with the kernel's
support radius R; the criterion ``scalar_diffusion`` has the coefficient C = 0.03 (the one
sphframe uses for heat diffusion), set with the adaptive policy's
``criteria = {scalar_diffusion = ...}``.

**Initial condition** (on the free particles; set in :meth:`PassiveScalar.setup`, since the
scene builds the particles): a Gaussian blob
:math:`c = A\exp(-|\mathbf x - \mathbf x_0|^2/2\sigma_0^2)` (periodic axes by the minimum
image), or a uniform rectangular patch. For the blob in free space the solution is
:math:`\sigma^2(t) = \sigma_0^2 + 2Dt` per axis and, in d dimensions, a peak
:math:`A(\sigma_0^2/\sigma^2(t))^{d/2}`.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from sphframe.api import CompositionError, Equation, FieldSpec, PairTerm

#: the dye mass fraction, evolved by its rate ``dc``
SCALAR = FieldSpec(
    "c", unit="-", rate="dc", description="passive scalar: dye mass fraction (kg dye / kg fluid)"
)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


def _bounding_box(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return x.min(axis=0), x.max(axis=0)


def _check_length(name: str, value: list[float] | None, dim: int) -> np.ndarray | None:
    if value is None:
        return None
    if len(value) != dim:
        raise CompositionError(
            f"equation 'passive_scalar': initial.{name} = {value} has {len(value)} "
            f"component(s), but the scene is {dim}D (give {dim})"
        )
    return np.asarray(value, dtype=float)


class GaussianBlob(_Strict):
    r"""A Gaussian blob :math:`c = A\exp(-|\mathbf x - \mathbf x_0|^2 / 2\sigma_0^2)`."""

    kind: Literal["gaussian"] = "gaussian"
    centre: list[float] | None = Field(
        None,
        min_length=1,
        max_length=3,
        description="centre x0 [m] (default: the centre of the fluid's bounding box)",
    )
    width: float | None = Field(
        None,
        gt=0,
        description="standard deviation sigma0 per axis [m] (default: a tenth of "
        "the smallest side of the fluid's bounding box)",
    )
    amplitude: float = Field(1.0, ge=0, le=1, description="peak mass fraction A [-]")

    def values(self, x: np.ndarray, period: np.ndarray) -> np.ndarray:
        dim = x.shape[1]
        lo, hi = _bounding_box(x)
        centre = _check_length("centre", self.centre, dim)
        if centre is None:
            centre = 0.5 * (lo + hi)
        width = self.width if self.width is not None else 0.1 * float((hi - lo).min())
        if width <= 0.0:
            raise CompositionError(
                "equation 'passive_scalar': initial.width is not given and "
                "the fluid has no extent to derive it from"
            )
        d = x - centre
        per = np.asarray(period, dtype=float)[:dim]
        wrap = per > 0  # periodic axes: distance to the nearest image of the centre
        d[:, wrap] -= per[wrap] * np.round(d[:, wrap] / per[wrap])
        return self.amplitude * np.exp(-(d * d).sum(axis=1) / (2.0 * width * width))


class Patch(_Strict):
    """A uniform rectangular patch: ``value`` inside ``lo <= x <= hi``, 0 outside."""

    kind: Literal["patch"] = "patch"
    lo: list[float] = Field(min_length=1, max_length=3, description="lower corner [m]")
    hi: list[float] = Field(min_length=1, max_length=3, description="upper corner [m]")
    value: float = Field(1.0, ge=0, le=1, description="mass fraction inside [-]")

    @model_validator(mode="after")
    def _ordered(self):
        if len(self.lo) != len(self.hi):
            raise ValueError(f"lo = {self.lo} and hi = {self.hi} must have as many components")
        if any(a >= b for a, b in zip(self.lo, self.hi, strict=True)):
            raise ValueError(f"lo = {self.lo} must be below hi = {self.hi} in every component")
        return self

    def values(self, x: np.ndarray, period: np.ndarray) -> np.ndarray:
        dim = x.shape[1]
        lo, hi = _check_length("lo", self.lo, dim), _check_length("hi", self.hi, dim)
        inside = np.all((x >= lo) & (x <= hi), axis=1)
        return np.where(inside, self.value, 0.0)


Initial = Annotated[GaussianBlob | Patch, Field(discriminator="kind")]


class PassiveScalar(Equation):
    r"""Passive scalar (dye mass fraction c) carried by the fluid, diffusing with diffusivity D
    (symmetric Brookshaw Laplacian, Cleary & Monaghan 1999); zero flux at walls.

    See the module docstring for the formula, what it conserves (the dye mass
    :math:`\sum_i m_i c_i`) and the wall condition.
    """

    kind: Literal["passive_scalar"] = "passive_scalar"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho", "c")
    writes: ClassVar[tuple[str, ...]] = ("dc",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (SCALAR,)
    dt_criteria: ClassVar[dict[str, float]] = {"scalar_diffusion": 0.03}

    D: float = Field(
        1e-6,
        ge=0,
        le=1e3,
        description="diffusivity D of the dye [m^2/s] (0: carried without diffusing)",
    )
    initial: Initial = Field(
        default_factory=GaussianBlob,
        description="initial dye on the fluid: a Gaussian blob "
        "(kind = 'gaussian', the default) or a patch "
        "(kind = 'patch')",
    )

    @field_validator("initial", mode="before")
    @classmethod
    def _blob_by_default(cls, value: Any) -> Any:
        # a table without `kind` is a Gaussian blob: --set equations.5.initial.width=0.01
        if isinstance(value, dict) and "kind" not in value:
            return {"kind": "gaussian", **value}
        return value

    def setup(self, state: Any) -> None:
        """The initial dye on the free particles (the walls carry none); it replaces any ``c``
        the scene built."""
        p, f = state.particles, state.free
        c = p["c"]
        c[:] = 0.0
        c[f] = self.initial.values(p["x"][f].copy(), state.period)

    def pair_terms(self, state: Any) -> list[PairTerm]:
        if self.D == 0.0:
            return []  # carried only: the rate stays zero
        from ._pairs import inverse_density, scalar_pair

        return [
            PairTerm(
                scalar_pair,
                into=("dc",),
                constants={"D": float(self.D)},
                prepare=inverse_density,
                prepared=("inv_rho",),
            )
        ]

    def dt_limits(self, state: Any) -> dict[str, float]:
        if self.D == 0.0:
            return {}
        return {
            "scalar_diffusion": state.dt_coefficient("scalar_diffusion") * state.radius**2 / self.D
        }


def dye_mass(state: Any) -> float:
    r"""The conserved dye mass :math:`\sum_i m_i c_i` over the free particles."""
    p, f = state.particles, state.free
    return float(np.dot(p["m"][f], p["c"][f]))
