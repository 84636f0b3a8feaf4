"""delta-SPH density diffusion."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field, PrivateAttr

from sphframe.interfaces import Equation


class DeltaSPH(Equation):
    r"""Density diffusion of Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861:

    .. math::
        \frac{d\rho_i}{dt} \mathrel{+}= 2\delta h c_0 \sum_j \frac{m_j}{\rho_j}\psi_{ij}
          \frac{\mathbf x_{ji}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}

    with :math:`\psi_{ij} = \rho_j - \rho_i`, or, with ``hydrostatic_correction``, the
    difference less its hydrostatic part (Fourtakas, Dominguez, Vacondio & Rogers 2019,
    Comput. Fluids 190, 346), so that a fluid at rest is not diffused out of equilibrium:
    :math:`\psi_{ij} = (\rho_j - \rho_i) - \rho_0[(1 + \rho_0\mathbf g\cdot\mathbf x_{ji}/B)
    ^{1/\gamma} - 1]`.
    """

    kind: Literal["delta_sph"] = "delta_sph"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("drho",)

    delta: float = Field(0.1, ge=0, le=1, description="diffusion coefficient delta [-]")
    hydrostatic_correction: bool = Field(
        True, description="subtract the hydrostatic density difference (Fourtakas et al. 2019)")

    #: set by ``momentum`` when it evaluates this term in its own pair loop
    _fused_into: str | None = PrivateAttr(None)

    def coefficients(self, state) -> tuple:
        """``(2 delta h c0, rho0, g, B, gamma)`` for the pair loop (B = 0: no correction)."""
        from .momentum import gravity_vector

        c0 = float(state.constant("c0"))
        rho0 = float(state.constant("rho0"))
        g = gravity_vector(state)
        b_eos, gamma = 0.0, 1.0
        if self.hydrostatic_correction and state.eos is not None and g.any():
            rho0_, c0_ = float(state.constant("rho0")), float(state.constant("c0"))
            gamma = float(getattr(state.eos, "gamma", 1.0))
            b_eos = rho0_ * c0_ * c0_ / gamma
        return 2.0 * self.delta * state.ck.h * c0, rho0, g, b_eos, gamma

    def evaluate(self, state):
        if self._fused_into:
            return
        from ._loops import delta_sph

        p, ck, nl, f = state.particles, state.ck, state.nl, state.free
        coeff, rho0, g, b_eos, gamma = self.coefficients(state)
        delta_sph(ck.dwdq, ck.h, ck.norm, p["x"], p["m"], p["rho"], state.period, nl.offsets,
                  nl.indices, f.start, f.stop, coeff, rho0, g, b_eos, gamma, p["drho"])
