"""delta-SPH density diffusion."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Equation

from .continuity import EVOLVED_DENSITY


def _compiled(eos, method: str, fn):
    """``fn``, the function the law's ``method`` returned, if numba compiled it; else a
    :class:`~sphframe.errors.PluginError` naming the law and the rule (the pair loop that
    calls it would otherwise fail to compile with numba's typing error)."""
    from sphframe.compile.fusion.term import is_jit_function
    from sphframe.errors import PluginError

    if not is_jit_function(fn):
        raise PluginError(
            f"equation of state {getattr(eos, 'kind', type(eos).__name__)!r}: {method}() "
            f"must return a numba @njit function and its constant; it returned {fn!r}"
        )
    return fn


class DeltaSPH(Equation):
    r"""Density diffusion of Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861:

    .. math::
        \frac{d\rho_i}{dt} \mathrel{+}= 2\delta h c_0 \sum_j \frac{m_j}{\rho_j}\psi_{ij}
          \frac{\mathbf x_{ji}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2}

    with :math:`\psi_{ij} = \rho_j - \rho_i`, or, with ``hydrostatic_correction``, the
    difference less its hydrostatic part (Fourtakas, Dominguez, Vacondio & Rogers 2019,
    Comput. Fluids 190, 346), so that a fluid at rest is not diffused out of equilibrium:
    :math:`\psi_{ij} = (\rho_j - \rho_i) - [\rho(\rho_0\mathbf g\cdot\mathbf x_{ji}) - \rho_0]`
    with the composed equation of state's inverse :math:`\rho(p)` (for Tait's,
    :math:`\rho_0[(1 + \rho_0\mathbf g\cdot\mathbf x_{ji}/B)^{1/\gamma} - 1]`).
    """

    kind: Literal["delta_sph"] = "delta_sph"
    reads: ClassVar[tuple[str, ...]] = ("x", "m", "rho")
    writes: ClassVar[tuple[str, ...]] = ("drho",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (EVOLVED_DENSITY,)

    delta: float = Field(0.1, ge=0, le=1, description="diffusion coefficient delta [-]")
    hydrostatic_correction: bool = Field(
        True, description="subtract the hydrostatic density difference (Fourtakas et al. 2019)"
    )

    def constants(self, state) -> dict:
        from sphframe_plugins.equations._eos_kernels import linear_excess_density

        from .momentum import gravity_vector

        c0 = float(state.constant("c0"))
        g = gravity_vector(state, pad=3)
        correct = bool(self.hydrostatic_correction and state.eos is not None and g.any())
        excess, k = state.eos.excess_density_function() if correct else (linear_excess_density, 0.0)
        if correct:
            _compiled(state.eos, "excess_density_function", excess)
        return {
            "coeff": 2.0 * self.delta * state.ck.h * c0,
            "correct": correct,
            "grav": g,
            "rho0": float(state.constant("rho0")),
            "c0": c0,
            "eos_k": float(k),
            "excess_density": excess,
        }

    def pair_terms(self, state):
        if self.delta == 0:
            return []
        from ._delta_sph_terms import (
            add_parts_finish,
            delta_sph_pair,
            delta_sph_parts_pair,
            delta_sph_split_pair,
        )

        # a mapping, not the function: its values are fixed for the run (c0, g, h, the law), and
        # evaluating them cost 30 us a rate evaluation, 1 % of a 12k-particle step
        consts = self.constants(state)
        if not consts["correct"]:  # rho_j - rho_i alone: antisymmetric
            return [
                PairTerm(
                    delta_sph_pair, into=("drho",), constants=consts, mirror=-1, mirror_weight="vol"
                )
            ]
        split = {k: v for k, v in consts.items() if k != "correct"}
        pair = delta_sph_split_pair
        parts = state.eos.excess_density_parts_function()
        if parts is not None and float(parts[1]) == split["eos_k"]:  # the law's parts in one call
            pair = delta_sph_parts_pair
            del split["excess_density"]
            split["excess_parts"] = _compiled(state.eos, "excess_density_parts_function", parts[0])
        return [
            PairTerm(
                pair,
                into=("odd", "even"),
                finish=add_parts_finish,
                constants=split,
                mirror=(-1, 1),
                mirror_weight="vol",
            )
        ]
