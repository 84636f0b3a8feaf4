"""The momentum equation of weakly compressible SPH, as the lecture writes it."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, PrivateAttr

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Equation


def gravity_vector(state, enabled: bool = True, pad: int = 0) -> np.ndarray:
    """The scene's gravity ``g`` as a vector of length dim, or ``pad`` with zeros past dim
    (zeros when disabled/absent)."""
    g = np.zeros(max(state.dim, pad))
    if enabled and "g" in state.constants:
        g[: state.dim] = np.asarray(state.constants["g"], dtype=float).reshape(-1)[: state.dim]
    return g


def body_force_vector(state, pad: int = 0) -> np.ndarray:
    """Gravity plus any body force ``body_force`` the scene declares (Poiseuille driving)."""
    g = gravity_vector(state, pad=pad)
    if "body_force" in state.constants:
        g[: state.dim] += np.asarray(state.constants["body_force"], dtype=float).reshape(-1)[
            : state.dim
        ]
    return g


#: the velocity, evolved by the acceleration
VELOCITY = FieldSpec("v", vector=True, unit="m/s", rate="dv", description="velocity")


class Momentum(Equation):
    r"""Momentum equation: symmetric pressure gradient, Morris laminar viscosity, gravity.

    .. math::
        \frac{d\mathbf v_i}{dt} = -\sum_j m_j\left(\frac{p_i}{\rho_i^2}
          + \frac{p_j}{\rho_j^2}\right)\nabla_i W_{ij}
          + \sum_j \frac{m_j(\mu_i + \mu_j)}{\rho_i\rho_j}
            \frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}\mathbf v_{ij}
          + \mathbf g

    with :math:`\mu = \rho\nu` (the scene's kinematic viscosity ``nu``), :math:`\eta = 0.01h`.
    Monaghan (1992) ARA&A 30, 543 (pressure); Morris, Fox & Zhu (1997) J. Comput. Phys. 136,
    214 (viscosity). One pair term (:func:`._momentum_terms.momentum_pair`, beside this
    module), fused by the framework with whatever else the composition sums over the same
    pairs (continuity, artificial viscosity, delta-SPH, a third-party term).

    With ``modified_pressure`` (Filho 2019, *Smoothed Particle Hydrodynamics: Fundamentals
    and Basic Applications in Continuum Mechanics*, Springer; the lecture's reservoir at rest)
    the pressure gradient acts on :math:`p_\mathrm{mod} = p - p_0 - \rho_0 g(H - y)` and the
    hydrostatic part is applied exactly,

    .. math:: -\frac{\nabla p}{\rho} + \mathbf g = -\frac{\nabla p_\mathrm{mod}}{\rho}
              + \Big(1 - \frac{\rho_0}{\rho}\Big)\mathbf g,

    so :math:`\nabla p_\mathrm{mod} = 0` at rest (for :math:`\rho = \rho_0`) and the discrete
    gradient no longer has to balance gravity to the kernel's accuracy.

    Time-step limits: viscous :math:`C_\nu R^2/\nu`, force :math:`C_f\sqrt{R/|\mathbf a|_{max}}`.
    """

    kind: Literal["momentum"] = "momentum"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "m", "rho", "p")
    writes: ClassVar[tuple[str, ...]] = ("dv",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (VELOCITY,)
    optional_reads: ClassVar[dict[str, str]] = {"vw": "v"}
    # Morris et al. (1997): dt <= 0.125 h^2 / nu for the quintic spline, whose support is 3h;
    # written for R = 3h that is 0.125 / 9 = 0.0139, safe for every first-party kernel
    dt_criteria: ClassVar[dict[str, float]] = {"viscous": 0.0139, "force": 0.125}

    viscosity: bool = Field(True, description="include the Morris laminar viscosity term")
    gravity: bool = Field(True, description="include the scene's gravity / body force")
    wall_suction: bool = Field(
        True,
        description="let a negative pressure pull fluid towards wall particles (False: "
        "the fluid-wall pressure term only repels, so free-surface particles "
        "with a slightly negative pressure are not drawn into a wall)",
    )
    modified_pressure: bool = Field(
        False,
        description="Filho's modified pressure p - p0 - rho0 g (H - y) in the pressure "
        "gradient, with the hydrostatic part applied exactly (for liquid at "
        "rest under gravity; H from the initial state)",
    )

    _p_level: float = PrivateAttr(0.0)

    def nu(self, state) -> float:
        return float(state.constants.get("nu", 0.0)) if self.viscosity else 0.0

    def setup(self, state):
        r"""With the modified pressure: the level :math:`p_0 + \rho_0 g H` from the initial
        state, the mean over the free particles of :math:`p - \rho_0\mathbf g\cdot\mathbf x`
        (the same everywhere in a column at rest: the piezometric head, times
        :math:`\rho_0 g`)."""
        if not self.modified_pressure:
            return
        g = gravity_vector(state)
        if not self.gravity or not g.any():
            raise ValueError(
                "equations: momentum.modified_pressure needs gravity (the scene "
                "gives no g, or momentum.gravity is false)"
            )
        p, f = state.particles, state.free
        rho0 = float(state.constant("rho0"))
        self._p_level = float(np.mean(p["p"][f] - rho0 * (p["x"][f] @ g)))

    def constants(self, state) -> dict:
        g = body_force_vector(state, pad=3) if self.gravity else np.zeros(3)
        out = {"nu": self.nu(state), "wall_suction": self.wall_suction, "grav": g}
        if self.modified_pressure:
            out.update(
                grav_h=gravity_vector(state, pad=3),
                p_level=self._p_level,
                rho0=float(state.constant("rho0")),
            )
        return out

    def pair_terms(self, state):
        from . import _momentum_terms as terms

        if self.modified_pressure:
            prepare, finish = terms.modified_pressure_prepare, terms.add_body_force_modified_finish
        else:
            prepare, finish = terms.momentum_prepare, terms.add_body_force_finish
        return [
            PairTerm(
                terms.momentum_pair,
                into=("acc",),
                vectors=("acc",),
                finish=finish,
                constants=self.constants(state),
                prepare=prepare,
                prepared=("pr", "inv_rho"),
                mirror=-1,
            )
        ]

    def dt_limits(self, state):
        out = {}
        nu = self.nu(state)
        if nu > 0:
            out["viscous"] = state.dt_coefficient("viscous") * state.radius**2 / nu
        from ._loops import max_norm

        amax = float(max_norm(state.particles["dv"], state.free.start, state.free.stop))
        if amax > 0:
            out["force"] = state.dt_coefficient("force") * np.sqrt(state.radius / amax)
        return out


class ArtificialViscosity(Equation):
    r"""Monaghan (1992) artificial viscosity:

    .. math::
        \frac{d\mathbf v_i}{dt} \mathrel{+}= -\sum_j m_j \Pi_{ij}\nabla_i W_{ij},\quad
        \Pi_{ij} = \begin{cases} -\alpha c_0 h\,\mu_{ij}/\bar\rho_{ij} & \mathbf v_{ij}\cdot
          \mathbf x_{ij} < 0\\ 0 & \text{otherwise}\end{cases},\quad
        \mu_{ij} = \frac{\mathbf v_{ij}\cdot\mathbf x_{ij}}{r_{ij}^2 + 0.01h^2}

    Monaghan, J.J. (1992) ARA&A 30, 543-574. A wall neighbour enters with its extrapolated
    velocity ``vw`` when a wall boundary provides one. Its pair term joins the momentum
    equation's loop when both are composed (the framework fuses them; neither knows the other).
    """

    kind: Literal["artificial_viscosity"] = "artificial_viscosity"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("dv",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (VELOCITY,)
    optional_reads: ClassVar[dict[str, str]] = {"vw": "v"}

    alpha: float = Field(0.02, ge=0, le=10, description="viscosity coefficient alpha [-]")

    def pair_terms(self, state):
        from . import _momentum_terms as terms

        if self.alpha == 0:
            return []
        return [
            PairTerm(
                terms.artificial_viscosity_pair,
                into=("dv",),
                constants={"alpha_c": self.alpha * float(state.constant("c0"))},
                mirror=-1,
            )
        ]
