"""A scene that builds a given particle set, to drive the production solver path on random data.

:func:`simulate` composes the given equations and boundaries with a :class:`CloudScene` holding
the particles (``fluid`` first, then ``wall``), the cubic spline, a cell list and an explicit
integrator, and runs :meth:`Simulation.setup`: field allocation, the plan of fused loops and one
rate evaluation, exactly as a run starts. The particle arrays then hold what one evaluation of
the right-hand side gives.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from pydantic import PrivateAttr

from sphframe.config.models import FixedTimeStep
from sphframe.data.particles import ParticleSet
from sphframe.interfaces import Scene
from sphframe.solver.simulation import Simulation

H_FACTOR = 1.3


class CloudScene(Scene):
    """Builds (a copy of) the particle set it is given; periodic along the axes whose
    ``period`` entry is positive (box ``[0, period)``)."""

    kind: Literal["test_cloud"] = "test_cloud"
    dim: int = 2
    dx: float = 0.1
    period: list[float] = []
    _particles: Any = PrivateAttr(None)
    _constants: dict = PrivateAttr(default_factory=dict)

    def defaults(self) -> dict:
        return {}

    def spacing(self) -> float:
        return self.dx

    def build(self, ctx) -> ParticleSet:
        return copy.deepcopy(self._particles)

    def errors(self, state, record) -> dict:
        return {}

    def constants(self) -> dict:
        return dict(self._constants)

    def box(self):
        if not any(L > 0 for L in self.period):
            return None
        hi = np.array([L if L > 0 else 1.0 for L in self.period])
        return np.zeros(self.dim), hi


def particle_set(dim: int, groups: dict[str, dict[str, np.ndarray]]) -> ParticleSet:
    """A set with the given groups in order (``fluid`` then ``wall``); empty groups dropped."""
    parts = {g: f for g, f in groups.items() if f["x"].shape[0] > 0}
    return ParticleSet.from_groups(dim, parts)


def simulate(
    particles: ParticleSet,
    dx: float,
    equations: Sequence[Any],
    boundaries: Sequence[Any] = (),
    constants: dict | None = None,
    period: Sequence[float] | None = None,
    kernel: Any = None,
) -> Simulation:
    """Set up a Simulation of ``particles`` with the given components (see the module doc)."""
    from sphframe_plugins.boundaries.periodic import Periodic
    from sphframe_plugins.integrators.explicit import Euler
    from sphframe_plugins.kernels.cubic_spline import CubicSpline
    from sphframe_plugins.neighbour_search.cell_list import CellList

    dim = particles.dim
    per = [float(L) for L in (period if period is not None else [0.0] * dim)]
    scene = CloudScene(dim=dim, dx=dx, period=per)
    scene._particles = particles
    scene._constants = dict(constants or {})
    bnds = list(boundaries)
    axes = [k for k, L in enumerate(per) if L > 0]
    if axes:
        bnds.append(Periodic(axes=axes))
    sim = Simulation(
        scene,
        kernel=kernel or CubicSpline(h_factor=H_FACTOR),
        neighbour_search=CellList(),
        equations=list(equations),
        boundaries=bnds,
        integrator=Euler(),
        time_step=FixedTimeStep(dt=1e-9),
    )
    sim.setup()
    return sim
