"""The run's progress bar, drawn on the terminal (rich)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from sphframe.interfaces.observer import Observer

if TYPE_CHECKING:  # pragma: no cover
    from rich.progress import Progress

    from sphframe.solver.simulation import RunResult, Simulation


class ProgressBar(Observer):
    """A rich progress bar: simulated time, step, dt and its limiting criterion, ETA.

    Redrawn every ``refresh_every`` steps (and after the first, which includes compilation).
    ``console``: the rich Console to draw on (default: a new one on stdout).
    """

    def __init__(self, refresh_every: int = 20, console: Any = None, min_interval: float = 0.25):
        self.refresh_every = refresh_every
        self.console = console
        #: at most one redraw per this many wall seconds. The bar is drawn from the run's own
        #: thread, not by rich's refresh thread, which would take the GIL ten times a second
        #: between the step's compiled loops (the difference was within this machine's noise)
        self.min_interval = min_interval
        self._progress: Progress | None = None
        self._drawn = 0.0

    def on_start(self, sim: Simulation) -> None:
        from rich.progress import (
            BarColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn("t = {task.completed:.4g}/{task.total:.4g} s"),
            TextColumn("{task.fields[info]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            transient=False,
            console=self.console,
            auto_refresh=False,
        )
        progress.start()
        self._task = progress.add_task(
            sim.scene.kind, total=sim.t_end, info="first step (compiling) ..."
        )
        progress.refresh()
        self._drawn = time.monotonic()

    def on_step(self, sim: Simulation) -> None:
        st = sim.current_state
        if self._progress is None or (
            st.step % self.refresh_every and st.step != 1 and st.t < sim.t_end
        ):
            return
        now = time.monotonic()
        if st.step != 1 and st.t < sim.t_end and now - self._drawn < self.min_interval:
            return
        self._drawn = now
        self._progress.update(
            self._task,
            completed=min(st.t, sim.t_end),
            info=f"step {st.step}  dt {st.dt:.2e} ({sim.dt_limit})",
            refresh=True,
        )

    def on_end(self, sim: Simulation, result: RunResult) -> None:
        if self._progress is not None:
            st = sim.current_state
            self._progress.update(
                self._task,
                completed=min(st.t, sim.t_end),
                info=f"step {st.step}  dt {st.dt:.2e} ({sim.dt_limit})",
                refresh=True,
            )
            self._progress.stop()
            self._progress = None

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
