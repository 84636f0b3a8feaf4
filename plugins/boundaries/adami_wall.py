"""The generalised wall boundary condition of Adami, Hu & Adams (2012)."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from sphframe.compile.fusion import PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.interfaces import Boundary


class AdamiWall(Boundary):
    r"""Generalised wall of Adami, Hu & Adams (2012), J. Comput. Phys. 231, 7057-7075.

    Fixed wall particles (several layers, group ``wall``) get, at every rate evaluation, a
    pressure extrapolated from the fluid and a density from the inverse equation of state,

    .. math::
        p_w = \frac{\sum_f p_f W_{wf} + (\mathbf g - \mathbf a_w)\cdot
              \sum_f \rho_f \mathbf x_{wf} W_{wf}}{\sum_f W_{wf}},\qquad
        \rho_w = \rho(p_w),

    and a velocity :math:`\mathbf v_w` that enters only the viscous terms (Morris's laminar
    term and the artificial viscosity), mirrored from the Shepard-interpolated fluid velocity
    :math:`\tilde{\mathbf v}_w` across the wall: for no-slip
    :math:`\mathbf v_w = 2\mathbf v_\mathrm{wall} - \tilde{\mathbf v}_w` (Adami et al.,
    eq. 22), for free-slip the tangential component kept and the normal one reversed,
    :math:`\mathbf v_w = \tilde{\mathbf v}_w - 2(\tilde{\mathbf v}_w\cdot\mathbf n)
    \mathbf n`, with :math:`\mathbf n` the unit sum :math:`\sum_f\nabla_w W_{wf}` (from the
    wall into the fluid). So the Morris term sees no tangential velocity difference where the
    fluid slides uniformly along a free-slip wall (no drag; at a free-slip wall the shear
    stress vanishes), and the artificial viscosity still sees the normal approach (the wall is
    impermeable either way). The walls rest: :math:`\mathbf a_w = 0`.

    Each wall particle keeps the volume :math:`V_w` it was built with (the lattice cell it
    stands for, as in Adami et al., whose equations are written with particle volumes): its
    mass follows its density, :math:`m_w = \rho_w V_w`. With a fixed mass instead, a wall
    under hydrostatic pressure would stand for less volume than its lattice cell
    (:math:`m_w/\rho_w < V_w`), the kernel sum :math:`\sum_j V_j\nabla W_{ij}` of the fluid
    next to it would not vanish, and the symmetric pressure gradient would pull that fluid
    into the wall (16 % of g with the cubic spline, 20 particles over a 1 m column).
    """

    kind: Literal["adami_wall"] = "adami_wall"
    reads: ClassVar[tuple[str, ...]] = ("x", "v", "rho", "p")
    writes: ClassVar[tuple[str, ...]] = ("p", "rho", "vw", "m")
    fields: ClassVar[tuple[FieldSpec, ...]] = (
        FieldSpec(
            "vw",
            vector=True,
            unit="m/s",
            description="velocity a wall particle presents to the viscous terms",
        ),
        FieldSpec(
            "wall_volume",
            unit="m^d",
            description="volume V_w a wall particle stands for (its lattice cell; m_w = rho_w V_w)",
        ),
    )

    no_slip: bool = Field(True, description="no-slip (True) or free-slip (False) walls")
    negative_pressure: bool = Field(
        True,
        description="keep negative extrapolated wall pressures (False: clamp p_w >= 0, "
        "so that free-surface particles are not held on walls)",
    )
    group_name: str = Field("wall", alias="group", description="the wall particle group")

    model_config = {"populate_by_name": True}

    def fixed_groups(self):
        return (self.group_name,)

    def setup(self, state):
        s = state.particles.group(self.group_name)
        if state.eos is None:
            raise ValueError(
                "boundaries: adami_wall needs an equation of state "
                "(an EquationOfState plugin such as tait) among the equations"
            )
        if s.start < state.free.stop:
            raise ValueError("boundaries: adami_wall expects wall particles after the fluid")
        p = state.particles
        p["wall_volume"][s] = p["m"][s] / p["rho"][s]

    def pair_terms(self, state):
        from sphframe_plugins.equations.momentum import gravity_vector

        from . import _adami_wall_terms as terms

        excess, k = state.eos.excess_density_function()
        consts = {
            "grav": gravity_vector(state, pad=3),
            "no_slip": self.no_slip,
            "clamp": not self.negative_pressure,
            "rho0": float(state.constant("rho0")),
            "c0": float(state.constant("c0")),
            "eos_k": float(k),
            "excess_density": excess,
        }
        return [
            PairTerm(
                terms.adami_wall_pair,
                into=("sw", "sp", "sg", "sv", "sn"),
                vectors=("sv", "sn"),
                finish=terms.adami_wall_finish,
                rows=self.group_name,
                constants=consts,
                free_neighbours_only=True,
            )
        ]
