"""What a scene records during one run: a :class:`Recorder`, made fresh for every run.

A scene holds parameters only; everything measured while a run advances (the dam break's front
position, probes, errors at given times, the steady-state change) lives in the recorder that
:meth:`Scene.recorder() <sphframe.interfaces.Scene.recorder>` makes for that run. The
:class:`~sphframe.solver.simulation.Simulation` creates it in ``setup()`` and drives it as an
observer: :meth:`Recorder.start` once on the initial state, :meth:`Recorder.record` after every
step. The scene reads it back in ``errors(state, record)``, ``finished(state, record)`` and
``figures(state, record)``, so two runs of one scene object never share a record.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from sphframe.interfaces.observer import Observer

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.simulation import Simulation
    from sphframe.solver.state import SolverState

__all__ = ["Recorder", "TimeSamples"]


class Recorder(Observer):
    """The per-run record of a scene (the base records nothing).

    Subclasses override :meth:`start` and :meth:`record`, which see the solver state only, and
    keep what they measure in plain attributes that the scene's ``errors``/``figures`` read.
    """

    def on_start(self, sim: Simulation) -> None:
        self.start(sim.current_state)

    def on_step(self, sim: Simulation) -> None:
        self.record(sim.current_state)

    def start(self, state: SolverState) -> None:
        """Called once with the initial state (after setup, before the first step)."""

    def record(self, state: SolverState) -> None:
        """Called after every step."""


class TimeSamples:
    """Values taken once, at the first step that reaches each of the given times.

    ``take(state)`` computes the value (e.g. the errors against the reference at that moment);
    :meth:`update` is called from :meth:`Recorder.record`. A time counts as reached within a
    relative 1e-9, so that a run whose steps land on it up to round-off samples it there.
    """

    def __init__(self, times: Iterable[float], take: Callable[[SolverState], Any]):
        self.times = tuple(times)
        self.take = take
        self.values: dict[float, Any] = {}

    def update(self, state: SolverState) -> None:
        for tr in self.times:
            if tr not in self.values and state.t >= tr * (1 - 1e-9):
                self.values[tr] = self.take(state)

    def items(self) -> list[tuple[float, Any]]:
        """(time, value) pairs in time order."""
        return sorted(self.values.items())
