"""The generalised wall boundary condition of Adami, Hu & Adams (2012)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, PrivateAttr

from sphframe.interfaces import Boundary


class AdamiWall(Boundary):
    r"""Generalised wall of Adami, Hu & Adams (2012), J. Comput. Phys. 231, 7057-7075.

    Fixed wall particles (several layers, group ``wall``) get, at every rate evaluation, a
    pressure extrapolated from the fluid and a density from the inverse equation of state,

    .. math::
        p_w = \frac{\sum_f p_f W_{wf} + (\mathbf g - \mathbf a_w)\cdot
              \sum_f \rho_f \mathbf x_{wf} W_{wf}}{\sum_f W_{wf}},\qquad
        \rho_w = \rho(p_w),

    and, for no-slip, a velocity :math:`\mathbf v_w = 2\mathbf v_\mathrm{wall} -
    \tilde{\mathbf v}_w` (with :math:`\tilde{\mathbf v}_w` the Shepard-interpolated fluid
    velocity) that enters only the viscous terms. The walls rest: :math:`\mathbf a_w = 0`.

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

    no_slip: bool = Field(True, description="no-slip (True) or free-slip (False) walls")
    negative_pressure: bool = Field(
        True, description="keep negative extrapolated wall pressures (False: clamp p_w >= 0, "
                          "so that free-surface particles are not held on walls)")
    group_name: str = Field("wall", alias="group", description="the wall particle group")

    model_config = {"populate_by_name": True}

    _volume: Any = PrivateAttr(None)
    _gravity: Any = PrivateAttr(None)

    def fixed_groups(self):
        return (self.group_name,)

    def setup(self, state):
        s = state.particles.group(self.group_name)
        if state.eos is None:
            raise ValueError("boundaries: adami_wall needs an equation of state "
                             "(tait or linear_eos) among the equations")
        if s.start < state.free.stop:
            raise ValueError("boundaries: adami_wall expects wall particles after the fluid")
        # the wall velocity is a vector field: ParticleSet.ensure() gives unknown fields one
        # component, so (re)allocate it with one per dimension
        p = state.particles
        if p.fields.get("vw") is None or p.fields["vw"].shape != (p.n, state.dim):
            p.fields["vw"] = np.zeros((p.n, state.dim))
        self._volume = p["m"][s] / p["rho"][s]
        from sphframe_plugins.equations.momentum import gravity_vector

        self._gravity = gravity_vector(state)

    def apply(self, state):
        from sphframe_plugins.equations._loops import adami_wall

        p, ck, nl = state.particles, state.ck, state.nl
        s = p.group(self.group_name)
        if s.stop <= s.start:
            return
        vwall = np.zeros(state.dim)
        adami_wall(ck.w, ck.h, ck.norm, p["x"], p["v"], p["rho"], p["p"], state.period,
                   nl.offsets, nl.indices, s.start, s.stop, state.free.stop,
                   self._gravity, vwall, self.no_slip, p["vw"])
        if not self.negative_pressure:
            np.maximum(p["p"][s], 0.0, out=p["p"][s])
        rho_w = state.eos.density(p["p"][s], float(state.constant("rho0")),
                                  float(state.constant("c0")))
        p["rho"][s] = rho_w
        p["m"][s] = rho_w * self._volume
