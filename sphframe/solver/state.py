"""SolverState: everything a plugin sees during a run.

Equations, boundaries and integrators receive the state, never the Simulation: the state holds
the particles, the compiled kernel, the current neighbour list, the time, the scene's physical
constants and the list of integrated fields. ``compute_rates()`` is the one entry point through
which an integrator evaluates the right-hand side.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.compile.kernel_eval import CompiledKernel
    from sphframe.data.neighbours import NeighbourList
    from sphframe.data.particles import ParticleSet
    from sphframe.interfaces import EquationOfState, Kernel


@dataclass
class SolverState:
    particles: ParticleSet
    kernel: Kernel
    ck: CompiledKernel
    dx: float
    period: np.ndarray  # box lengths (0: not periodic)
    lo: np.ndarray  # box origin along periodic axes
    constants: dict[str, Any]
    #: integrated (state field, rate field) pairs, in update order
    integrated: list[tuple[str, str]]
    #: slice of the particles that the integrator updates (fluid / free particles)
    free: slice
    compute_rates: Callable[[], None] = field(repr=False, default=lambda: None)
    nl: NeighbourList | None = None
    t: float = 0.0
    step: int = 0
    dt: float = 0.0
    #: the equation of state, when one is composed (boundaries and delta-SPH use its inverse)
    eos: EquationOfState | None = None
    #: time-step coefficients from the adaptive policy (names as in AdaptiveTimeStep)
    dt_coefficients: dict[str, float] = field(default_factory=dict)
    #: the composed equations, in evaluation order (implicit integrators assemble them)
    equations: list = field(default_factory=list)
    #: True when positions are integrated (the neighbour list must follow them)
    moves: bool = False
    #: True while the rates in the particle arrays belong to the current state
    rates_valid: bool = False
    rate_evaluations: int = 0
    #: pair interactions evaluated: the listed pairs of each generated pair loop's rows,
    #: summed over every call of every loop (one count per loop call, not per pair)
    pair_interactions: int = 0
    #: particle updates: the free particles advanced, summed over the steps
    particle_updates: int = 0
    #: wall seconds spent per part of the step (neighbours, rates, integrator, time step,
    #: each observer by class name), accumulated over the run: the bench's breakdown
    timings: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    neighbour_builds: int = 0
    #: per-free-particle work arrays that live across a rate evaluation (an integrator's
    #: saved stage), from :meth:`buffer`: re-sorting the particles permutes them too
    buffers: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def h(self) -> float:
        return self.ck.h

    @property
    def dim(self) -> int:
        return self.particles.dim

    @property
    def radius(self) -> float:
        """Kernel support radius R = kappa h."""
        return self.ck.radius

    @property
    def n_free(self) -> int:
        return self.free.stop - self.free.start

    def buffer(self, name: str, like: np.ndarray) -> np.ndarray:
        """A work array shaped like ``like`` (rows = the free particles), kept between calls
        under ``name`` and permuted with the particles when they are re-sorted (a neighbour
        rebuild within a rate evaluation may reorder them, :meth:`reorder`)."""
        buf = self.buffers.get(name)
        if buf is None or buf.shape != like.shape:
            buf = self.buffers[name] = np.empty_like(like)
        return buf

    def reorder(self, order: np.ndarray) -> None:
        """Re-sort the free particles: new free row k is old free row ``order[k]``; every
        field, the ids and the work arrays follow."""
        self.particles.permute(self.free, order)
        for buf in self.buffers.values():
            buf[...] = buf[order]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.particles[name]

    def dt_coefficient(self, criterion: str) -> float:
        """The coefficient of the named time-step criterion (``acoustic``, ``viscous``, ...),
        from the adaptive policy, or the default for a fixed step (so that limits can still be
        computed and checked)."""
        try:
            return self.dt_coefficients[criterion]
        except KeyError:
            raise KeyError(
                f"no coefficient for the time-step criterion {criterion!r}: declare "
                "it in the equation's dt_criteria"
            ) from None

    def constant(self, name: str) -> Any:
        try:
            return self.constants[name]
        except KeyError:
            raise KeyError(
                f"this scene provides no constant {name!r} "
                f"(it has: {', '.join(sorted(self.constants)) or 'none'})"
            ) from None
