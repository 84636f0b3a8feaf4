"""What equations and boundaries share: stages, declared fields, pair terms, dt limits."""

from __future__ import annotations

import abc
import enum
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, ClassVar

from sphframe.data.fields import FieldSpec
from sphframe.interfaces.plugin import PluginSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.compile.fusion import PairTerm
    from sphframe.solver.state import SolverState


class Stage(enum.IntEnum):
    """When a component runs within one rate evaluation (a stable order: within a stage the
    configured order is kept)."""

    DENSITY = 0  #: fields from positions alone (summation density)
    STATE = 1  #: closures of the state (equations of state)
    BOUNDARY = 2  #: boundary values from the fluid (wall pressure, Dirichlet values)
    RATES = 3  #: the rates of the integrated fields


class _Component(PluginSpec, abc.ABC):
    """What equations and boundaries share: declared fields, pair terms, time-step limits."""

    reads: ClassVar[tuple[str, ...]] = ()
    writes: ClassVar[tuple[str, ...]] = ()
    #: fields this component introduces (:class:`~sphframe.data.fields.FieldSpec`): allocated by the
    #: solver, and integrated when they name a rate some component writes
    fields: ClassVar[tuple[FieldSpec, ...]] = ()
    #: fields read when present, each with the field read in its place when absent
    #: (``{"vw": "v"}``: the wall velocity if a wall boundary provides one, else the velocity)
    optional_reads: ClassVar[dict[str, str]] = {}
    stage: ClassVar[int] = Stage.RATES
    #: the time-step criteria :meth:`dt_limits` reports, with their default coefficients
    #: (overridden by the adaptive policy's config; read them with ``state.dt_coefficient``)
    dt_criteria: ClassVar[dict[str, float]] = {}

    def setup(self, state: SolverState) -> None:
        """Bind constants, allocate private data; called once before the first step."""

    def pair_terms(self, state: SolverState) -> Sequence[PairTerm]:
        """The pair terms (:class:`~sphframe.compile.fusion.PairTerm`) of this component, fused by
        the framework with the other components' terms into generated loops. Called once, after
        :meth:`setup`."""
        return ()

    def own_evaluation(self) -> Callable[[SolverState], None] | None:
        """The component's own work per rate evaluation besides its pair terms (its overridden
        ``evaluate``/``apply``), or None."""
        return None

    def dt_limits(self, state: SolverState) -> dict[str, float]:
        """Named upper bounds on the time step that this component imposes (empty if none);
        the names are those of :attr:`dt_criteria`."""
        return {}
