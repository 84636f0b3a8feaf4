"""Heat / mass diffusion with the lecture's (Brookshaw / Filho) Laplacian."""

from __future__ import annotations

from typing import ClassVar, Literal

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Equation


class Diffusion(Equation):
    r"""Diffusion :math:`\dot T = D \nabla^2 T` with the Brookshaw (1985) Laplacian.

    .. math::
        \frac{dT_i}{dt} = 2D \sum_j \frac{m_j}{\rho_j} (T_i - T_j)
            \frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2},\qquad \eta = 0.01h

    (Brookshaw 1985, Proc. ASA 6, 207; the lecture's form after Filho). The diffusivity D is the
    scene's constant ``D``. Linear in T: it provides ``linear_operator`` for implicit
    integrators, assembled from the same pair weight. Explicit stability:
    :math:`\Delta t \le C_D R^2 / D`.
    """

    kind: Literal["diffusion"] = "diffusion"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho", "T")
    writes: ClassVar[tuple[str, ...]] = ("dT",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (
        FieldSpec("T", unit="K", rate="dT", description="temperature"),
    )
    dt_criteria: ClassVar[dict[str, float]] = {"diffusion": 0.03}

    def pair_terms(self, state):
        from ._diffusion_terms import brookshaw_pair

        return [PairTerm(brookshaw_pair, into=("dT",), constants={"D": float(state.constant("D"))})]

    def linear_operator(self, state):
        """(A, b) with dT/dt = A T + b over all particles (b = 0)."""
        import numpy as np

        from ._diffusion_terms import diffusion_matrix

        return diffusion_matrix(state, float(state.constant("D"))), np.zeros(state.particles.n)

    def dt_limits(self, state):
        c = state.dt_coefficient("diffusion")
        return {"diffusion": c * state.radius**2 / float(state.constant("D"))}
