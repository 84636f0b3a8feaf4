"""The observer protocol: hooks into the run loop; none is hard-wired into the Simulation.

An observer implements any of ``on_start(sim)``, ``on_step(sim)``, ``on_end(sim, result)``. The
stability guard, the progress bar, the output writer, the checkpointer and a scene's recorder are
observers; they run in the order given, the guard first.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.simulation import RunResult, Simulation


class Observer:
    """Base class with no-op hooks."""

    def on_start(self, sim: Simulation) -> None: ...

    def on_step(self, sim: Simulation) -> None: ...

    def on_end(self, sim: Simulation, result: RunResult) -> None: ...
