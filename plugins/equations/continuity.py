"""Density: the continuity equation (three forms) and summation (or Shepard) density."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Equation, Stage

#: the density field, evolved by its rate when the continuity equation is composed
DENSITY = FieldSpec("rho", unit="kg/m^d", initial=1.0, description="density (mass per d-volume)")
EVOLVED_DENSITY = FieldSpec(
    "rho", unit="kg/m^d", initial=1.0, rate="drho", description="density (mass per d-volume)"
)


class Continuity(Equation):
    r"""Continuity equation :math:`\dot\rho = -\rho\nabla\cdot\mathbf v`, in one of three forms
    (:math:`\mathbf v_{ij} = \mathbf v_i - \mathbf v_j`, :math:`V_j = m_j/\rho_j`):

    .. math::
        (1)\ \dot\rho_i = -\rho_i\sum_j V_j\,\mathbf v_j\cdot\nabla_i W_{ij}\qquad
        (2)\ \dot\rho_i = \rho_i\sum_j V_j\,\mathbf v_{ij}\cdot\nabla_i W_{ij}\qquad
        (3)\ \dot\rho_i = \sum_j m_j\,\mathbf v_{ij}\cdot\nabla_i W_{ij}

    Form 3 (Monaghan 1992, ARA&A 30, 543) is the lecture's third formula, used for the dam
    break; form 1 is not exact for a uniform flow on a disordered set. One pair term
    (:mod:`sphframe.ops.terms`), fused with the other rates.
    """

    kind: Literal["continuity"] = "continuity"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("drho",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (EVOLVED_DENSITY,)

    form: Literal[1, 2, 3] = Field(3, description="which of the three continuity formulas")

    def pair_terms(self, state):
        from sphframe.ops import terms

        if self.form == 3:
            return [PairTerm(terms.continuity_monaghan_pair, into=("drho",), mirror=1)]
        pair = terms.continuity_direct_pair if self.form == 1 else terms.continuity_difference_pair
        return [PairTerm(pair, into=("acc",), finish=terms.times_rho_finish)]


class SummationDensity(Equation):
    r"""Summation density :math:`\rho_i = \sum_j m_j W_{ij}` over every neighbour (walls
    included), or with ``normalised`` Shepard's :math:`\rho_i = \sum_j m_j W_{ij} /
    \sum_j V_j W_{ij}` (exact for a uniform density even where the kernel is truncated, e.g.
    near a free surface); evaluated first at every rate evaluation (stage ``DENSITY``).
    """

    kind: Literal["summation_density"] = "summation_density"
    reads: ClassVar[tuple[str, ...]] = ("x", "m")
    writes: ClassVar[tuple[str, ...]] = ("rho",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (DENSITY,)
    stage: ClassVar[int] = Stage.DENSITY

    normalised: bool = Field(
        False,
        description="Shepard-normalised summation (uses the previous density for the volumes V_j)",
    )

    def pair_terms(self, state):
        from sphframe.ops import terms

        if self.normalised:
            return [
                PairTerm(
                    terms.shepard_pair,
                    into=("mass", "volume"),
                    finish=terms.shepard_finish,
                    include_self=True,
                )
            ]
        return [
            PairTerm(terms.summation_pair, into=("rho",), assign=True, include_self=True, mirror=1)
        ]
