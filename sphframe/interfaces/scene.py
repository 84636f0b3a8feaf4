"""The scene interface: particles, reference solution, errors and figures of one problem."""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field

from sphframe.interfaces.plugin import PluginSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.data.particles import ParticleSet
    from sphframe.io.plotting import Figure
    from sphframe.solver.state import SolverState

from sphframe.interfaces.context import BuildContext
from sphframe.interfaces.recorder import Recorder
from sphframe.interfaces.tracked import Tracked


class Scene(PluginSpec, abc.ABC):
    """A problem to simulate: geometry, initial state, default components and a reference.

    A scene is a builder: its pydantic fields are its parameters and it holds no per-run state,
    so one scene object can be built and run any number of times (the TUI and studies do). What
    a run records lives in the :class:`~sphframe.interfaces.recorder.Recorder` that
    :meth:`recorder` makes
    for that run, and the figures are data (:class:`~sphframe.io.plotting.Figure`) that the output
    layer draws.

    Contract
    --------
    Must provide
        * ``sections`` (class variable): which config sections the scene uses, among
          ``kernel, neighbour_search, equations, boundaries, integrator, time_step``. A section
          not listed does not exist in the scene's config.
        * :meth:`defaults`: the default contents of those sections (a dict, as in TOML).
        * :meth:`spacing`: the initial particle spacing.
        * :meth:`build`: the initial :class:`~sphframe.data.particles.ParticleSet`, from a
          :class:`~sphframe.interfaces.context.BuildContext` (spacing, h, dimension, kernel and the
          composed equation of state; use ``ctx.eos.density(p, rho0, c0)`` for an initial
          state at rest, never a formula of one particular equation of state).
        * :meth:`errors`: named errors of the final state (and of what the run's record holds)
          against the scene's reference (analytic solution or experiment).
    May provide
        :meth:`constants` (named physical constants equations may read, e.g. ``rho0``, ``c0``,
        ``g``); :meth:`parts` (the named fixed parts a force gauge may name); :meth:`recorder`
        (a fresh :class:`~sphframe.interfaces.recorder.Recorder` that records
        what ``errors`` or ``figures`` need while the run advances: probes, a front position,
        errors at given times); :meth:`finished` (an end condition besides ``t_end``);
        :meth:`figures` (figure data comparing with the reference: no matplotlib in a scene);
        :attr:`primary_error` (the error a study plots); :meth:`tracked` (the quantity a front
        end plots live, default: the kinetic energy).
    Must not
        hard-code its kernel, integrator or equations except as defaults; keep per-run state on
        the scene (in fields or private attributes): it goes in the recorder; cache anything
        from the composition while the config is validated (``validate_composition`` checks,
        ``build`` receives the composition).
    """

    group: ClassVar[str] = "scenes"
    section: ClassVar[str] = "scene"
    sections: ClassVar[tuple[str, ...]] = (
        "kernel",
        "neighbour_search",
        "equations",
        "boundaries",
        "integrator",
        "time_step",
    )

    #: the name of the error (a key of :meth:`errors`) that a study plots and tabulates unless
    #: ``--error NAME`` picks another: the one that measures the scene best against its
    #: reference. A name may end in ``@end`` for an error named by the time it was taken
    #: (``L2@t=0.4608``), taken at the run's final time. None (the default): the first error
    #: :meth:`errors` reports.
    primary_error: ClassVar[str | None] = None

    #: the int field that sets the resolution (the particle spacing), e.g. ``"n"``: the
    #: memory check names it and the largest value that fits. None: the scene has none.
    resolution: ClassVar[str | None] = None

    #: whether the free particles are a fluid (pressure, density, velocity): the scene's
    #: config then takes a ``[[gauges]]`` list (:mod:`sphframe.config.gauges`)
    has_fluid: ClassVar[bool] = True

    dim: int = Field(2, ge=1, le=3, description="spatial dimension [-]")
    t_end: float = Field(1.0, gt=0, description="simulated end time [s]")

    @abc.abstractmethod
    def defaults(self) -> dict[str, Any]:
        """Default contents of the config sections the scene uses."""

    @abc.abstractmethod
    def spacing(self) -> float:
        """Initial particle spacing dx [m]; the kernel's h is ``h_factor * dx``."""

    @abc.abstractmethod
    def build(self, ctx: BuildContext) -> ParticleSet:
        """The initial particles for the composition described by ``ctx``."""

    def particle_count(self, ctx: BuildContext) -> int | None:
        """How many particles :meth:`build` would make for ``ctx``, counted without making
        them (a formula of the lattice sizes): the memory check refuses a run that would not
        fit before anything is allocated. None (the default): unknown, and the check counts
        the built particles instead, before the fields and the neighbour list are
        allocated."""
        return None

    @abc.abstractmethod
    def errors(self, state: SolverState, record: Recorder) -> dict[str, float]:
        """Errors against the reference for the current state and this run's record."""

    def recorder(self) -> Recorder:
        """A new, empty record for one run (the default records nothing)."""
        from sphframe.interfaces.recorder import Recorder

        return Recorder()

    def box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The domain box (lo, hi); needed when a boundary makes an axis periodic."""
        return None

    def parts(self, particles: ParticleSet) -> dict[str, slice]:
        """The named fixed parts of the particle set (a wall, an obstacle), as the rows of
        each: what a force gauge names in ``part``. Each is a slice of fixed particles, which
        the solver never re-sorts (only the free particles are reordered). The default: the
        particle set's groups other than the free one (e.g. ``wall``); a scene may add finer
        parts (a tank's bottom and side walls) as slices within them."""
        free = self.free_group()
        return {g: s for g, s in particles.groups.items() if g != free}

    def free_group(self) -> str:
        """The particle group the integrator moves/updates (the rest stay fixed)."""
        return "fluid"

    def validate_composition(self, config: Any) -> None:
        """Reject a composed config this scene cannot run (raise ``ValueError`` with the field
        and the rule); called when the config is validated. Checks only: it must not store
        anything on the scene."""

    def constants(self) -> dict[str, float]:
        """Physical constants the composed equations may use (``rho0``, ``c0``, ``g`` ...)."""
        return {}

    def velocity_scale(self) -> float | None:
        """The speed U [m/s] the flow is expected to reach, for the pre-run check of the sound
        speed (weakly compressible SPH needs :math:`c_0 \\ge 10 U`). None (the default): the
        check estimates it from the set-up state (the initial speeds, the long-wave speed
        :math:`\\sqrt{aH}` of the acceleration over the fluid's depth, capped by the viscous
        channel speed; :func:`sphframe.solver.checks.velocity_scale`)."""
        return None

    def finished(self, state: SolverState, record: Recorder) -> bool:
        """An end condition besides ``t >= t_end`` (e.g. steady state)."""
        return False

    def figures(self, state: SolverState, record: Recorder) -> list[Figure]:
        """Figures comparing the run with the reference, as data
        (:class:`~sphframe.io.plotting.Figure`); the output layer draws them."""
        return []

    def tracked(self, state: SolverState, t_end: float) -> Tracked | None:
        r"""The quantity a front end plots while the run goes on, and what to plot it against
        (:class:`~sphframe.interfaces.tracked.Tracked`); None: nothing to track.

        Called once per run on the initial, set-up state, with the run's end time (the
        simulation's, which a script may have raised above the scene's ``t_end``). Measure from
        the particle arrays the returned ``measure`` is given (fix indices and scales here);
        the record is the scene's business and is not read. The default tracks the kinetic
        energy :math:`E_k = \tfrac12\sum_i m_i|\mathbf v_i|^2` of the free particles against
        time, for particles with a velocity, and nothing for particles without one.
        """
        if "v" not in state.particles:
            return None

        def kinetic(st: SolverState) -> tuple[float, float]:
            q, free = st.particles, st.free
            v = q["v"][free]
            return st.t, 0.5 * float((q["m"][free] * (v * v).sum(axis=1)).sum())

        return Tracked(
            "kinetic energy E_k [J/m]",
            kinetic,
            f"{self.kind}: kinetic energy",
            ylabel="E_k",
            legend="topright",
        )
