"""A run as the TUI launches it: one :class:`~sphframe.session.session.RunSession`, observed,
cancellable between steps.

:meth:`RunJob.execute` runs in a Textual thread worker (so the UI never freezes) and returns a
:class:`RunRecord`: the session's outcome in the TUI's words (:data:`STATUS`). The UI reads
:attr:`RunJob.progress` and :attr:`RunJob.tracked` a few times a second; both are written by
observers in the worker thread.

Cancelling asks the session to stop after the step in progress: ``Simulation.run`` then closes
its observers, and the output writer, which assembles the run folder aside, removes it, so a
cancelled run leaves nothing behind. A step takes milliseconds, so a cancel takes effect at
once; only the first step, which compiles (or loads from numba's cache) the pair loops, cannot
be cut short.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sphframe.session.session import Outcome, RunSession, Status

from .tracked import Figure, TrackedQuantity

#: a session's status as a run's status in the TUI (whose words predate the session's: a run
#: that could not write its files is one more failure there)
STATUS = {
    Status.DONE: "done",
    Status.REFUSED: "refused",
    Status.UNSTABLE: "unstable",
    Status.CANCELLED: "cancelled",
    Status.OUTPUT_FAILED: "failed",
    Status.OUT_OF_MEMORY: "failed",
    Status.FAILED: "failed",
}


def _esc(text: Any) -> str:
    """Text for the log pane, which reads rich markup: brackets in messages stay literal."""
    from rich.markup import escape

    return escape(str(text))


@dataclass
class Progress:
    """What the progress panel shows (replaced as a whole, so a reader sees one consistent
    sample)."""

    phase: str = "starting"
    t: float = 0.0
    t_end: float = 1.0
    step: int = 0
    dt: float = math.nan
    limit: str = ""
    n: int = 0
    elapsed: float = 0.0  # wall seconds since the first step ended
    eta: float = math.nan
    particle_steps_per_s: float = math.nan


#: the phase shown while the first step compiles the pair loops (or loads numba's cache)
COMPILING = "compiling… (the first step; numba's cache makes it quick next time)"


def compiling(sim: Any) -> Progress:
    """The progress of a simulation that is set up and has not taken its first step."""
    st = sim.state
    return Progress(COMPILING, st.t, sim.t_end, st.step, n=st.particles.n)


class _Watch:
    """Observer: progress samples (every ``every`` s of wall time)."""

    def __init__(self, job: RunJob, every: float = 0.1):
        self.job, self.every = job, every
        self._t1 = None  # wall clock when the first (compiling) step ended
        self._t_first = 0.0
        self._step_first = 0
        self._last = -math.inf

    def on_start(self, sim: Any) -> None:
        self.job.progress = compiling(sim)

    def on_step(self, sim: Any) -> None:
        now = time.perf_counter()
        st = sim.state
        if self._t1 is None:
            self._t1, self._t_first, self._step_first = now, st.t, st.step
        if now - self._last < self.every:
            return
        self._last = now
        self.job.progress = self._sample(sim, now)

    def _sample(self, sim: Any, now: float) -> Progress:
        st = sim.state
        elapsed = now - self._t1
        done = st.t - self._t_first
        eta = elapsed / done * max(sim.t_end - st.t, 0.0) if done > 0 and elapsed > 0 else math.nan
        steps = st.step - self._step_first
        pss = st.particles.n * steps / elapsed if elapsed > 0 else math.nan
        return Progress(
            "running",
            st.t,
            sim.t_end,
            st.step,
            st.dt,
            sim.dt_limit,
            st.particles.n,
            elapsed,
            eta,
            pss,
        )

    def on_end(self, sim: Any, result: Any) -> None:
        p = self._sample(sim, time.perf_counter())
        p.phase, p.eta = "finished", 0.0
        self.job.progress = p


@dataclass
class RunRecord:
    """One run of the session: its config, how it ended, its result."""

    number: int
    scene: str
    config_toml: str
    config: dict[str, Any]
    status: str = "running"  # running, done, cancelled, refused, unstable, failed
    message: str = ""  # the stability guard's diagnosis, the error, or where it stopped
    result: Any = None
    folder: Path | None = None
    figure: Figure | None = None
    figures: list[Path] = field(default_factory=list)
    t_end: float = math.nan
    started: float = field(default_factory=time.time)
    warnings: list[str] = field(default_factory=list)
    #: the session's outcome, as it came (None while running)
    outcome: Outcome | None = None

    @property
    def label(self) -> str:
        k = self.config.get("kernel", {}).get("kind", "")
        n = self.config.get("scene", {}).get("n", "")
        return f"#{self.number} {self.scene}" + (f" {k}" if k else "") + (f" n={n}" if n else "")


class RunJob:
    """Everything one run needs; :meth:`execute` is the worker's body."""

    def __init__(
        self,
        number: int,
        cfg: Any,
        folder: Path | None,
        command: str = "",
        log: Callable[[str], None] | None = None,
    ):
        from sphframe.config.pipeline import to_dict, to_toml

        self.cfg = cfg
        self.folder = folder
        self.command = command
        self.log = log or (lambda msg: None)
        # before the particles exist: this run's end time, not a placeholder's
        self.progress = Progress("building the particles…", 0.0, float(cfg.scene.t_end))
        self.tracked = TrackedQuantity()
        self.record = RunRecord(number, cfg.scene.kind, to_toml(cfg), to_dict(cfg))
        # from the config dict: fresh plugin objects for every run. The TUI cannot resume a
        # run, so its runs write no checkpoints (a cancelled run leaves nothing behind)
        self.session = RunSession(
            self.record.config, folder=folder, command=command, checkpoints=False
        )

    def cancel(self) -> None:
        self.session.cancel()

    @property
    def cancelled(self) -> bool:
        return self.session.cancelled

    def execute(self) -> RunRecord:
        rec, session = self.record, self.session
        self.log(f"run #{rec.number}: {rec.scene}: building the particles")
        for f in session.prepare():  # the pre-run checks (sets the simulation up)
            self.log(
                f"[{'red' if f.severity == 'error' else 'yellow'}]{f.severity}:[/] {_esc(f.line())}"
            )
        if session.ready:
            sim = session.simulation
            rec.t_end = sim.t_end
            self.progress = compiling(sim)
            st = sim.state
            self.log(
                f"{st.particles.n:,} particles ({st.n_free:,} free), "
                f"t_end = {sim.t_end:g} s"
                + (f" -> {self.folder}" if self.folder else " (no output)")
            )
        self._record(session.execute([_Watch(self), self.tracked]))
        rec.figure = self.tracked.figure()
        return rec

    def figure(self) -> Figure:
        """What the live plot draws: the tracked quantity once the run has started, else empty
        axes over this run's time (never the previous run's)."""
        if self.tracked.started:
            return self.tracked.figure()
        return Figure(self.record.scene, "t [s]", "", [], (0.0, self.progress.t_end), (0.0, 1.0))

    def _record(self, outcome: Outcome) -> None:
        """The outcome as the TUI shows it: the record's status and message, the log."""
        rec = self.record
        rec.outcome = outcome
        rec.status = STATUS[outcome.status]
        status = outcome.status
        if status is Status.DONE:
            rec.result = outcome.result
            rec.message = outcome.reason
            rec.folder = outcome.folder
            rec.figures = list(outcome.figures)
            rec.warnings = list(outcome.warnings)
            for w in outcome.warnings:
                self.log(f"[yellow]warning:[/] {_esc(w)}")
            result = outcome.result
            self.log(
                f"[green]done[/]: {result.steps:,} steps, wall time "
                f"{result.wall_time:.3g} s" + (f"; output: {rec.folder}" if rec.folder else "")
            )
        elif status is Status.REFUSED:
            rec.message = f"refused by the pre-run checks: {outcome.reason}"
            self.log(f"[red]{_esc(rec.message)}[/]; nothing written")
        elif status in (Status.CANCELLED, Status.UNSTABLE):
            what = (
                "cancelled"
                if status is Status.CANCELLED
                else f"the run became unstable: {outcome.diagnosis}"
            )
            rec.message = f"{what} at step {outcome.step}, t = {outcome.t:.6g} s"
            tail = "no output written" if self.folder is not None else "nothing written"
            colour = "yellow" if status is Status.CANCELLED else "red"
            self.log(f"[{colour}]{_esc(rec.message)}[/]; {tail}")
        else:
            rec.message = outcome.reason
            self.log(f"[red]failed:[/] {_esc(rec.message)}")
            self.log(outcome.traceback())
