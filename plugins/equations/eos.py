"""Equations of state of weakly compressible SPH (stage 1: after density, before rates)."""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from sphframe.interfaces import EquationOfState


def acoustic_limit(state) -> dict[str, float]:
    r"""Acoustic CFL limit :math:`C_a R / (c_0 + |v|_{max})` (R the support radius), the
    criterion ``acoustic`` (coefficient: the adaptive policy's ``cfl``)."""
    c = state.dt_coefficient("acoustic")
    vmax = 0.0
    if "v" in state.particles:
        from ._loops import max_norm

        vmax = float(max_norm(state.particles["v"], state.free.start, state.free.stop))
    return {"acoustic": c * state.radius / (float(state.constant("c0")) + vmax)}


class Tait(EquationOfState):
    r"""Tait's equation of state (Batchelor 1967; Monaghan 1994, J. Comput. Phys. 110, 399):

    .. math:: p = B\left[\left(\frac{\rho}{\rho_0}\right)^\gamma - 1\right],\qquad
              B = \frac{\rho_0 c_0^2}{\gamma},\qquad
              \rho(p) = \rho_0\left(1 + \frac{p}{B}\right)^{1/\gamma}

    with the scene's ``rho0`` and ``c0`` (artificial sound speed, typically 10 |v|_max).
    """

    kind: Literal["tait"] = "tait"
    dt_criteria: ClassVar[dict[str, float]] = {"acoustic": 0.125}
    gamma: float = Field(7.0, gt=1, le=20, description="polytropic exponent gamma [-]")

    def stiffness(self, rho0: float, c0: float) -> float:
        """:math:`B = \\rho_0 c_0^2/\\gamma`."""
        return rho0 * c0 * c0 / self.gamma

    def pressure(self, rho, rho0, c0):
        return self.stiffness(rho0, c0) * ((np.asarray(rho, float) / rho0) ** self.gamma - 1.0)

    def density(self, p, rho0, c0):
        # below p = -B the inverse does not exist (tension beyond the EOS): clamp near 0
        u = np.maximum(np.asarray(p, float) / self.stiffness(rho0, c0) + 1.0, 1e-6)
        return rho0 * u ** (1.0 / self.gamma)

    def sound_speed(self, rho, rho0, c0):
        return c0 * (np.asarray(rho, float) / rho0) ** (0.5 * (self.gamma - 1.0))

    def excess_density_function(self):
        from ._eos_kernels import tait_excess_density

        return tait_excess_density, float(self.gamma)

    def excess_density_parts_function(self):
        from ._eos_kernels import tait_excess_density_parts

        return tait_excess_density_parts, float(self.gamma)

    def evaluate(self, state):
        from ._loops import tait

        f = state.free
        rho0, c0 = float(state.constant("rho0")), float(state.constant("c0"))
        tait(
            state.particles["rho"],
            f.start,
            f.stop,
            rho0,
            self.stiffness(rho0, c0),
            self.gamma,
            state.particles["p"],
        )

    def dt_limits(self, state):
        return acoustic_limit(state)


class LinearEOS(EquationOfState):
    r"""Linear equation of state :math:`p = c_0^2 (\rho - \rho_0)` (Morris et al. 1997)."""

    kind: Literal["linear_eos"] = "linear_eos"
    dt_criteria: ClassVar[dict[str, float]] = {"acoustic": 0.125}

    def pressure(self, rho, rho0, c0):
        return c0 * c0 * (np.asarray(rho, float) - rho0)

    def density(self, p, rho0, c0):
        return rho0 + np.asarray(p, float) / (c0 * c0)

    def sound_speed(self, rho, rho0, c0):
        return np.full(np.shape(rho), float(c0))

    def excess_density_function(self):
        from ._eos_kernels import linear_excess_density

        return linear_excess_density, 0.0

    def excess_density_parts_function(self):
        from ._eos_kernels import linear_excess_density_parts

        return linear_excess_density_parts, 0.0

    def dt_limits(self, state):
        return acoustic_limit(state)
