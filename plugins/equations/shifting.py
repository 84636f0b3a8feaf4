"""Particle shifting: a transport velocity that keeps the particles evenly spread."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Equation


class ParticleShifting(Equation):
    r"""Particle shifting as a transport velocity :math:`\delta\mathbf v` added to the
    advection of the positions, with the arbitrary-Lagrangian-Eulerian correction of the
    momentum equation.

    The shifting law is that of the :math:`\delta^+`-SPH scheme (Sun, Colagrossi, Marrone &
    Zhang 2017, Comput. Methods Appl. Mech. Engrg. 315, 25-49), written as a velocity:
    their displacement per step :math:`\delta\mathbf r_i = -\mathrm{CFL}\,\mathrm{Ma}\,(2h)^2
    \sum_j [\dots]` with :math:`\mathrm{CFL}\,\mathrm{Ma} = U\Delta t/h` is
    :math:`\delta\mathbf v_i\,\Delta t` with

    .. math::
        \delta\mathbf v_i = -C\,U h \sum_j \Big[1 + R\Big(\frac{W_{ij}}{W(\Delta x)}\Big)^n\Big]
            V_j\,\nabla_i W_{ij},\qquad C = 4,\ R = 0.2,\ n = 4,

    which does not depend on the time step. C = 4 is their :math:`(2h)^2/h^2`; read with the
    support radius of a 3h-support kernel instead of 2h it would be 9, and the Taylor–Green
    scene uses 12 (measured best between 8 and 16). :math:`U` is the current largest particle
    speed (the flow distorts the particle lattice at a rate proportional to it),
    :math:`V_j = m_j/\rho_j`, and :math:`|\delta\mathbf v_i|` is capped at ``max_fraction``
    U. The first term moves particles down the gradient of the particle concentration (Lind,
    Xu, Stansby & Rogers 2012, J. Comput. Phys. 231, 1499); the second is the anti-clumping
    term of Monaghan (2000), J. Comput. Phys. 159, 290.

    The positions move with :math:`\mathbf v + \delta\mathbf v` (the explicit integrators add
    the field ``vs`` to the drift), so the particles no longer follow the material: the
    velocity carried by a particle then changes by the advection along the shift,

    .. math:: \frac{d\mathbf v_i}{dt} \mathrel{+}= (\delta\mathbf v_i\cdot\nabla)\mathbf v\,\big|_i
              = \sum_j V_j\,(\mathbf v_j - \mathbf v_i)\,(\delta\mathbf v_i\cdot\nabla_i W_{ij}),

    (the first-order Taylor correction of Lind et al. 2012, applied continuously). It is the
    advection of the velocity field along the shift, not a pair force, so it does not conserve
    momentum pair by pair: with :math:`A_i = G_i^T\delta\mathbf v_i`, :math:`G_i = \sum_j
    V_j\nabla_i W_{ij}\otimes(\mathbf v_j - \mathbf v_i)` the SPH velocity gradient, the
    momentum it adds per unit time is bounded by
    :math:`|\sum_i m_i A_i| \le f U \sum_i m_i\|G_i\|`, f = ``max_fraction`` (the cap on
    :math:`|\delta\mathbf v|`); on a lattice with a coincident pair it is 20 % of
    :math:`\sum_i m_i|A_i|` and 4 % of the bound (``tests/numerics/test_shifting_momentum.py``).
    Where the flow conserves momentum by symmetry the run still does (Taylor–Green, 20 x 20 to
    t = 0.25: the total momentum moves by 1e-13 of M U). The
    density's own advection along the shift, :math:`\delta\mathbf v\cdot\nabla\rho`, is
    left out: in weakly compressible flow :math:`\nabla\rho = \nabla p/c_0^2` is of order
    Ma², and adding it changed no Taylor–Green figure in the fourth digit (with summation
    density the density follows from the positions anyway). Meant for flows without a free
    surface: the shift is not limited near one.

    Cost: two pair terms; the second reads the first's result, so the framework runs it in a
    second pass over the pairs.
    """

    kind: Literal["particle_shifting"] = "particle_shifting"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("vs", "dv")
    #: the transport velocity: explicit integrators drift positions with v + vs
    fields: ClassVar[tuple[FieldSpec, ...]] = (
        FieldSpec("vs", vector=True, unit="m/s", description="shifting (transport) velocity"),
    )

    coefficient: float = Field(
        4.0,
        ge=0,
        le=100,
        description="shifting coefficient C of dv = -C U h sum_j [...] V_j grad W_ij [-]",
    )
    R: float = Field(0.2, ge=0, le=1, description="weight R of the anti-clumping term [-]")
    n: int = Field(4, ge=1, le=8, description="exponent n of the anti-clumping term [-]")
    max_fraction: float = Field(
        0.5,
        gt=0,
        le=10,
        description="cap on |dv| as a fraction of the largest particle speed U [-]",
    )
    advection_correction: bool = Field(
        True, description="add the ALE term (dv . grad) v to the momentum equation"
    )

    def constants(self, state) -> dict:
        """The shifting law's constants; U, the largest particle speed, changes every step."""
        from ._loops import max_norm

        ck = state.ck
        U = float(max_norm(state.particles["v"], state.free.start, state.free.stop))
        return {
            "coeff": self.coefficient * U * ck.h,
            "vmax": self.max_fraction * U,
            "w_dx": ck.norm * float(ck.w(state.dx / ck.h)),
            "big_r": self.R,
            "n_exp": int(self.n),
        }

    def pair_terms(self, state):
        from . import _shifting_terms as terms

        out = [
            PairTerm(
                terms.shifting_pair,
                into=("acc",),
                vectors=("acc",),
                finish=terms.shifting_finish,
                constants=self.constants,
            )
        ]
        if self.advection_correction:  # reads vs: the framework runs it as a second pass
            out.append(PairTerm(terms.shifting_advection_pair, into=("dv",)))
        return out
