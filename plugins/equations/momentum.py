"""The momentum equation of weakly compressible SPH, as the lecture writes it."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, PrivateAttr

from sphframe.interfaces import Equation


def gravity_vector(state, enabled: bool = True) -> np.ndarray:
    """The scene's gravity ``g`` as a vector of length dim (zeros when disabled/absent)."""
    g = np.zeros(state.dim)
    if enabled and "g" in state.constants:
        g[:] = np.asarray(state.constants["g"], dtype=float).reshape(-1)[: state.dim]
    return g


def body_force_vector(state) -> np.ndarray:
    """Gravity plus any body force ``body_force`` the scene declares (Poiseuille driving)."""
    g = gravity_vector(state)
    if "body_force" in state.constants:
        g = g + np.asarray(state.constants["body_force"], dtype=float).reshape(-1)[: state.dim]
    return g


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
    214 (viscosity). When ``artificial_viscosity`` is composed too, its term is evaluated in
    this equation's pair loop (one pass over the pairs instead of two); so are ``continuity``
    and ``delta_sph`` when composed (they only add into ``drho`` and read nothing the momentum
    equation writes), with the pair geometry and kernel derivative computed once per pair
    (:func:`._loops.wcsph_rates`).

    Time-step limits: viscous :math:`C_\nu R^2/\nu`, force :math:`C_f\sqrt{R/|\mathbf a|_{max}}`.
    """

    kind: Literal["momentum"] = "momentum"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "m", "rho", "p")
    writes: ClassVar[tuple[str, ...]] = ("dv",)
    # Morris et al. (1997): dt <= 0.125 h^2 / nu for the quintic spline, whose support is 3h;
    # written for R = 3h that is 0.125 / 9 = 0.0139, safe for every first-party kernel
    dt_criteria: ClassVar[dict[str, float]] = {"viscous": 0.0139, "force": 0.125}

    viscosity: bool = Field(True, description="include the Morris laminar viscosity term")
    gravity: bool = Field(True, description="include the scene's gravity / body force")
    wall_suction: bool = Field(
        True, description="let a negative pressure pull fluid towards wall particles (False: "
                          "the fluid-wall pressure term only repels, so free-surface particles "
                          "with a slightly negative pressure are not drawn into a wall)")

    _alpha_c: float = PrivateAttr(0.0)
    _continuity: Any = PrivateAttr(None)
    _delta: Any = PrivateAttr(None)

    def setup(self, state):
        from .continuity import Continuity
        from .delta_sph import DeltaSPH

        self._alpha_c, self._continuity, self._delta = 0.0, None, None
        for eq in state.equations:
            if getattr(eq, "kind", None) == "artificial_viscosity":
                self._alpha_c = eq.alpha * float(state.constant("c0"))
                eq.fused_into = self.kind
            elif isinstance(eq, Continuity) and self._continuity is None:
                self._continuity = eq
                eq._fused_into = self.kind
            elif isinstance(eq, DeltaSPH) and self._delta is None:
                self._delta = eq
                eq._fused_into = self.kind

    def nu(self, state) -> float:
        return float(state.constants.get("nu", 0.0)) if self.viscosity else 0.0

    def evaluate(self, state):
        from ._loops import momentum

        p, ck, nl, f = state.particles, state.ck, state.nl, state.free
        vw = p.fields.get("vw", p["v"])
        g = body_force_vector(state) if self.gravity else np.zeros(state.dim)
        if self._continuity is None and self._delta is None:
            momentum(ck.dwdq, ck.h, ck.norm, p["x"], p["v"], vw, p["m"], p["rho"], p["p"],
                     state.period, nl.offsets, nl.indices, f.start, f.stop, f.stop,
                     self.nu(state), g, self._alpha_c, self.wall_suction, p["dv"])
            return
        from ._loops import wcsph_rates

        form = self._continuity.form if self._continuity is not None else 0
        coeff, rho0, grav_h, b_eos, gamma = 0.0, 1.0, np.zeros(state.dim), 0.0, 1.0
        if self._delta is not None:
            coeff, rho0, grav_h, b_eos, gamma = self._delta.coefficients(state)
        wcsph_rates(ck.dwdq, ck.h, ck.norm, ck.radius, p["x"], p["v"], vw, p["m"], p["rho"],
                    p["p"], state.period, nl.offsets, nl.indices, f.start, f.stop, f.stop,
                    self.nu(state), g, self._alpha_c, self.wall_suction, form, coeff, rho0,
                    grav_h, b_eos, gamma, p["dv"], p["drho"])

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

    Monaghan, J.J. (1992) ARA&A 30, 543-574. Fused into ``momentum``'s loop when both are
    composed.
    """

    kind: Literal["artificial_viscosity"] = "artificial_viscosity"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("dv",)

    alpha: float = Field(0.02, ge=0, le=10, description="viscosity coefficient alpha [-]")

    fused_into: str | None = Field(None, exclude=True, description="(set by the solver)")

    def evaluate(self, state):
        if self.fused_into or self.alpha == 0:
            return
        from ._loops import momentum

        p, ck, nl, f = state.particles, state.ck, state.nl, state.free
        zero_p = np.zeros(p.n)
        momentum(ck.dwdq, ck.h, ck.norm, p["x"], p["v"], p["v"], p["m"], p["rho"], zero_p,
                 state.period, nl.offsets, nl.indices, f.start, f.stop, p.n, 0.0,
                 np.zeros(state.dim), self.alpha * float(state.constant("c0")), True, p["dv"])
