"""A run as the TUI launches it: built from a config dict, observed, cancellable between steps.

:meth:`RunJob.execute` runs in a Textual thread worker (so the UI never freezes) and returns a
:class:`RunRecord`. The UI reads :attr:`RunJob.progress` and :attr:`RunJob.tracked` a few
times a second; both are written by observers in the worker thread.

Cancelling sets a flag that an observer checks after every step and answers by raising
:class:`RunCancelled`: ``Simulation.run`` then closes its observers, and the output writer,
which assembles the run folder aside, removes it, so a cancelled run leaves nothing behind.
A step takes milliseconds, so a cancel takes effect at once; only the first step, which
compiles (or loads from numba's cache) the pair loops, cannot be cut short.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from .tracked import Figure, TrackedQuantity


def _esc(text: Any) -> str:
    """Text for the log pane, which reads rich markup: brackets in messages stay literal."""
    from rich.markup import escape

    return escape(str(text))


class RunCancelled(Exception):
    """Raised between two steps when the user cancelled the run."""


class RunRefused(Exception):
    """The pre-run checks (:mod:`sphframe.solver.checks`) refused the run: nothing was started."""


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


class _Watch:
    """Observer: progress samples (every ``every`` s of wall time) and the cancel check."""

    def __init__(self, job: "RunJob", every: float = 0.1):
        self.job, self.every = job, every
        self._t1 = None  # wall clock when the first (compiling) step ended
        self._t_first = 0.0
        self._step_first = 0
        self._last = -math.inf

    def on_start(self, sim: Any) -> None:
        st = sim.state
        self.job.progress = Progress("first step (compiling or loading numba's cache)", st.t,
                                     sim.t_end, st.step, n=st.particles.n)

    def on_step(self, sim: Any) -> None:
        if self.job.cancel_event.is_set():
            raise RunCancelled()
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
        return Progress("running", st.t, sim.t_end, st.step, st.dt, sim.dt_limit,
                        st.particles.n, elapsed, eta, pss)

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

    @property
    def label(self) -> str:
        k = self.config.get("kernel", {}).get("kind", "")
        n = self.config.get("scene", {}).get("n", "")
        return f"#{self.number} {self.scene}" + (f" {k}" if k else "") + (f" n={n}" if n else "")


class RunJob:
    """Everything one run needs; :meth:`execute` is the worker's body."""

    def __init__(self, number: int, cfg: Any, folder: Path | None, command: str = "",
                 log: Callable[[str], None] | None = None):
        from sphframe.config.pipeline import to_dict, to_toml

        self.cfg = cfg
        self.folder = folder
        self.command = command
        self.log = log or (lambda msg: None)
        self.cancel_event = threading.Event()
        self.progress = Progress()
        self.tracked = TrackedQuantity()
        self.record = RunRecord(number, cfg.scene.kind, to_toml(cfg), to_dict(cfg))

    def cancel(self) -> None:
        self.cancel_event.set()

    @property
    def cancelled(self) -> bool:
        return self.cancel_event.is_set()

    def execute(self) -> RunRecord:
        rec = self.record
        try:
            self._execute(rec)
        except RunCancelled:
            self._stopped(rec, "cancelled", "cancelled")
        except RunRefused as exc:
            rec.status = "refused"
            rec.message = f"refused by the pre-run checks: {exc}"
            self.log(f"[red]{_esc(rec.message)}[/]; nothing written")
        except Exception as exc:  # noqa: BLE001 - reported in the UI, never a crash of the app
            from sphframe.errors import SimulationUnstable

            if isinstance(exc, SimulationUnstable):
                self._stopped(rec, "unstable", f"the run became unstable: {exc}")
            else:
                rec.status = "failed"
                rec.message = f"{type(exc).__name__}: {exc}"
                self.log(f"[red]failed:[/] {_esc(rec.message)}")
                self.log(traceback.format_exc().rstrip())
        rec.figure = self.tracked.figure()
        return rec

    def _stopped(self, rec: RunRecord, status: str, message: str) -> None:
        rec.status = status
        p = self.progress
        rec.message = f"{message} at step {p.step}, t = {p.t:.6g} s"
        tail = "no output written" if self.folder is not None else "nothing written"
        self.log(f"[{'yellow' if status == 'cancelled' else 'red'}]{_esc(rec.message)}[/]; "
                 f"{tail}")

    def _execute(self, rec: RunRecord) -> None:
        from sphframe import Simulation
        from sphframe.io.output import OutputWriter

        self.log(f"run #{rec.number}: {rec.scene}: building the particles")
        sim = Simulation.from_config(rec.config)  # fresh plugin objects for every run
        findings = sim.check()  # the pre-run checks (sets the simulation up)
        for f in findings:
            self.log(f"[{'red' if f.severity == 'error' else 'yellow'}]{f.severity}:[/] "
                     f"{_esc(f.line())}")
        refused = [f for f in findings if f.severity == "error"]
        if refused:
            raise RunRefused("; ".join(f.line() for f in refused))
        rec.t_end = sim.t_end
        st = sim.state
        self.log(f"{st.particles.n:,} particles ({st.n_free:,} free), t_end = {sim.t_end:g} s"
                 + (f" -> {self.folder}" if self.folder else " (no output)"))
        if self.cancelled:
            raise RunCancelled()
        observers: list[Any] = [_Watch(self), self.tracked]
        writer = None
        if self.folder is not None:  # last: it opens its folder after the others started
            writer = OutputWriter(self.folder, config=sim.config, command=self.command)
            observers.append(writer)
        result = sim.run(observers, check=False)  # checked above
        rec.result = result
        rec.status = "done"
        stopped = result.t < sim.t_end * (1 - 1e-9)
        rec.message = "scene stopped (end condition)" if stopped else "t_end reached"
        if writer is not None:
            rec.folder = writer.folder
            rec.figures = [writer.folder / f for f in writer.figures]
            rec.warnings = list(writer.warnings)
            for w in writer.warnings:
                self.log(f"[yellow]warning:[/] {_esc(w)}")
        self.log(f"[green]done[/]: {result.steps:,} steps, wall time {result.wall_time:.3g} s"
                 + (f"; output: {rec.folder}" if rec.folder else ""))
