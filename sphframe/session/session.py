"""One run session: how ``sphframe run``, the terminal UI and a study's worker run one config.

::

    session = RunSession(cfg, folder=Path("runs/a"), command="sphframe run ...")
    findings = session.prepare()        # build the simulation, run the pre-run checks
    outcome = session.execute([bar])    # run it with the caller's observers
    outcome.status                      # Status.DONE, Status.REFUSED, ...

The session does, in this order and nowhere else:

1. validate the config (a dict is copied first, so every session has fresh plugin objects),
   build and set up the simulation, run the pre-run checks (:mod:`sphframe.solver.checks`; not
   with ``checks=False``, nor on resume: a resumed run passed them when it started) and, on
   resume, put the checkpointed state back (:meth:`prepare`);
2. run with the observers in one order: the stability guard (the simulation's first, so no
   observer sees a state it has not passed), the caller's, the output writer, the checkpointer
   (after the writer, so that its record of the snapshots includes this step's), then the stop
   checks (:meth:`cancel`, and with ``signals=True``
   :class:`~sphframe.session.signals.StopOnSignal`,
   last, so that every observer has seen the step the run stops after);
3. end with the output folder committed (``done``) or discarded (any other status), except
   that a run stopped at a step boundary with checkpoints on writes a final checkpoint and keeps
   its temporary folder for ``sphframe run --resume``, and a run that failed (a bug) with
   checkpoints on keeps its folder as a killed run does (its last checkpoint is resumable).

Each front end only maps the :class:`Outcome` to its own form: ``sphframe run`` to an exit status
and its messages, the terminal UI to a run's status, a study to a row's ``outcome``.
"""

from __future__ import annotations

import contextlib
import copy
import math
import threading
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from signal import Signals
from traceback import format_exception
from typing import TYPE_CHECKING, Any

from sphframe.errors import ConfigError, SimulationUnstable
from sphframe.interfaces.observer import Observer
from sphframe.session.signals import Interrupted, StopOnSignal
from sphframe.solver.checks import CheckFailed, Finding, errors

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.io.checkpoint import Checkpointer, Resume
    from sphframe.io.output import OutputWriter
    from sphframe.solver.simulation import RunResult, Simulation


class Status(StrEnum):
    """How a run ended; one word for every front end (a ``str``: ``Status.DONE == "done"``).

    ``done``
        It reached ``t_end``, the scene's end condition or ``max_steps``; ``result`` holds its
        result and, with an output folder, ``folder`` the committed folder.
    ``refused``
        It never started: the config did not validate, the composition could not be built, or
        the pre-run checks found an error. ``error`` is the ``ConfigError`` (a
        :class:`~sphframe.solver.checks.CheckFailed` for the checks, whose ``findings`` are in
        ``findings``). Nothing was written.
    ``unstable``
        The stability guard stopped it (or a step raised an arithmetic error); ``diagnosis`` is
        the :class:`~sphframe.errors.SimulationUnstable` with what broke, where and the likely
        cause. No output folder is left.
    ``cancelled``
        It was stopped on request: :meth:`RunSession.cancel`, a signal (with ``signals=True``;
        ``signal`` is its number) or a ``KeyboardInterrupt``. No output folder is left; with
        checkpoints on and the stop at a step boundary, ``checkpoint`` is the temporary folder
        that holds a final checkpoint.
    ``output_failed``
        An ``OSError`` stopped it: its files could not be written (a full disk, a folder that
        cannot be created); ``error`` is that error. No output folder is left.
    ``out_of_memory``
        A ``MemoryError`` stopped it, in the set-up or a step, although the memory check
        (:func:`~sphframe.solver.checks.check_memory`) let it start; ``error`` is that error.
        No output folder is left.
    ``failed``
        Any other exception (a bug in sphframe or a plugin); ``error`` is that exception.
    """

    DONE = "done"
    REFUSED = "refused"
    UNSTABLE = "unstable"
    CANCELLED = "cancelled"
    OUTPUT_FAILED = "output_failed"
    OUT_OF_MEMORY = "out_of_memory"
    FAILED = "failed"


class Cancelled(Exception):
    """Raised at the end of a step after :meth:`RunSession.cancel` (the session catches it)."""


@dataclass
class Outcome:
    """What one session's run came to (see :class:`Status` for which fields each status sets).

    ``warnings``: problems that did not stop the run (a figure that failed to draw; the output
    writer's); ``findings``: every pre-run finding, warnings included; ``step``, ``t``,
    ``n_particles``, ``n_free``: the state when the run ended (None when it was never built);
    ``figures``: the figure files written (absolute paths); ``writing``: seconds of snapshot
    writing inside the timed loop, part of the result's ``wall_time``.
    """

    status: Status
    result: RunResult | None = None
    folder: Path | None = None
    warnings: list[str] = field(default_factory=list)
    diagnosis: SimulationUnstable | None = None
    error: BaseException | None = None
    findings: list[Finding] = field(default_factory=list)
    signal: int | None = None
    checkpoint: Path | None = None
    step: int | None = None
    t: float | None = None
    n_particles: int | None = None
    n_free: int | None = None
    t_end: float = math.nan
    figures: list[Path] = field(default_factory=list)
    writing: float = 0.0

    @property
    def stopped_early(self) -> bool:
        """Done before ``t_end``: the scene's end condition (or ``max_steps``) came first."""
        return self.result is not None and self.result.t < self.t_end * (1 - 1e-9)

    @property
    def problems(self) -> list[str]:
        """A refusal's ``path: message`` lines (empty for any other status)."""
        return list(self.error.problems) if isinstance(self.error, ConfigError) else []

    @property
    def reason(self) -> str:
        """One line on why the run ended as it did (a study's row shows it)."""
        if self.status is Status.DONE:
            return "scene stopped (end condition)" if self.stopped_early else "t_end reached"
        if self.status is Status.REFUSED:
            return "; ".join(self.problems)
        if self.status is Status.UNSTABLE:
            return str(self.diagnosis)
        if self.status is Status.CANCELLED:
            return (
                "cancelled" if self.signal is None else f"interrupted ({Signals(self.signal).name})"
            )
        return f"{type(self.error).__name__}: {self.error}"

    def traceback(self) -> str:
        """The traceback of a failure (``failed``, ``output_failed``), else ``""``."""
        if self.status not in (Status.FAILED, Status.OUTPUT_FAILED) or self.error is None:
            return ""
        return "".join(format_exception(self.error)).rstrip()


class _CancelCheck(Observer):
    """Raises :class:`Cancelled` at the end of the first step after the event is set."""

    def __init__(self, event: threading.Event):
        self.event = event

    def on_step(self, sim: Any) -> None:
        if self.event.is_set():
            raise Cancelled()


class RunSession:
    """One run of one config: :meth:`prepare`, then :meth:`execute` (once).

    ``config``: a config dict (copied) or a validated config model; ``folder``: the output
    folder to write (resolved by the caller, :func:`sphframe.io.folder.resolve_folder`), None
    for no output; ``command``: recorded in the manifest and the checkpoints; ``checks``: run the
    pre-run checks; ``checkpoints``: write checkpoints when ``output.checkpoint_every`` is set
    (only with a folder); ``resume``: a :class:`~sphframe.io.checkpoint.Resume` to continue (its
    folder and command replace ``folder`` and ``command``; the caller has verified the config
    against it); ``signals``: stop at the next step boundary on SIGINT, SIGTERM or SIGHUP
    (main thread only).

    :meth:`cancel` may be called from any thread, before or during the run.
    """

    def __init__(
        self,
        config: Any,
        *,
        folder: str | Path | None = None,
        command: str = "",
        checks: bool = True,
        checkpoints: bool = True,
        resume: Resume | None = None,
        signals: bool = False,
    ):
        self._source = config
        self.resume = resume
        if resume is not None:
            folder, command = resume.output_folder, resume.command
        self.folder: Path | None = Path(folder) if folder is not None else None
        self.command = command
        self.checks = checks and resume is None
        self.checkpoints = checkpoints
        self.signals = signals
        #: the validated config and the simulation, once :meth:`prepare` has built them
        self.config: Any = None
        self.simulation: Simulation | None = None
        self.findings: list[Finding] = []
        self._refusal: ConfigError | None = None
        self._failure: Exception | None = None
        self._prepared = self._executed = False
        self._cancel = threading.Event()

    # ---- before the run -------------------------------------------------------------------
    def prepare(self) -> list[Finding]:
        """Build and set up the simulation, run the pre-run checks (and restore a checkpoint's
        state); return the checks' findings, warnings and errors (the same list when called
        again).

        Raises nothing that is the config's or a plugin's fault: a config that does not
        validate, a composition that cannot be built, a refusing check and an unexpected
        exception are kept, and :meth:`execute` returns them as its outcome (:attr:`ready`
        tells at once). A ``KeyboardInterrupt`` propagates: nothing has started.
        """
        if self._prepared:
            return self.findings
        self._prepared = True
        from sphframe.config.pipeline import load_config
        from sphframe.solver.simulation import Simulation  # numba: not on importing the session

        source = self._source
        try:
            self.config = load_config(copy.deepcopy(source) if isinstance(source, dict) else source)
            self.simulation = sim = Simulation.from_config(self.config)
            if self.checks:
                self.findings = sim.check()  # sets the simulation up to evaluate them
            else:
                sim.setup()
            if self.resume is not None:
                sim.load_state_dict(self.resume.data["sim"])
        except ConfigError as exc:
            self._refusal = exc
        except MemoryError as exc:
            self._failure = exc
        except ValueError as exc:
            if self.simulation is None or self.simulation.state is None:
                # a composition that cannot be built (CompositionError, a scene's own check)
                # is the config's fault, found before anything ran
                self._refusal = ConfigError([f"(composition): {exc}"])
            else:
                self._failure = exc
        except Exception as exc:  # noqa: BLE001 - returned as the outcome by execute()
            self._failure = exc
        if self._refusal is None and errors(self.findings):
            self._refusal = CheckFailed(self.findings)
        return self.findings

    @property
    def ready(self) -> bool:
        """Prepared, and nothing stops the run: :meth:`execute` will start it (unless
        cancelled first)."""
        return self._prepared and self._refusal is None and self._failure is None

    def cancel(self) -> None:
        """Stop the run at the end of the step in progress (at once when it has not started;
        the first step, which compiles, cannot be cut short). Thread-safe."""
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    # ---- the run --------------------------------------------------------------------------
    def execute(self, observers: Iterable[Observer] = (), max_steps: int | None = None) -> Outcome:
        """Run (preparing first if :meth:`prepare` was not called) with the caller's
        ``observers`` and return the :class:`Outcome`; stop after ``max_steps`` steps when
        given. Every exception of the run is mapped to a status; a second call raises
        ``RuntimeError`` (a session runs once: make another to run again)."""
        if self._executed:
            raise RuntimeError("this session has run; make a new RunSession to run again")
        self._executed = True
        self.prepare()
        if self._refusal is not None:
            return self._outcome(Status.REFUSED, error=self._refusal)
        if isinstance(self._failure, MemoryError):
            return self._outcome(Status.OUT_OF_MEMORY, error=self._failure)
        if self._failure is not None:
            return self._outcome(Status.FAILED, error=self._failure)
        if self.cancelled:
            return self._outcome(Status.CANCELLED)
        sim = self.simulation
        assert sim is not None, "prepare() built it, or the outcome was a refusal or failure"
        writer, checkpointer = self._output()
        stop = StopOnSignal() if self.signals else None
        last = [
            ob for ob in (writer, checkpointer, _CancelCheck(self._cancel), stop) if ob is not None
        ]
        # the signal handlers stay installed until the outcome is settled: a second signal
        # while the final checkpoint is written stops that at once
        with stop if stop is not None else contextlib.nullcontext():
            try:
                result = sim.run(
                    [*observers, *last], max_steps=max_steps, check=False
                )  # checked in prepare()
            except SimulationUnstable as exc:
                # the last checkpoint (and the snapshots and gauges before it) stays: the
                # state it holds passed the guard, and it may be an hour's work
                kept = _checkpointed(writer, checkpointer)
                if kept is None:
                    _discard(writer)
                return self._outcome(Status.UNSTABLE, diagnosis=exc, checkpoint=kept)
            except (KeyboardInterrupt, Cancelled) as exc:
                return self._stopped(exc, writer, checkpointer, stop)
            except OSError as exc:
                _discard(writer)
                return self._outcome(Status.OUTPUT_FAILED, error=exc)
            except MemoryError as exc:
                _discard(writer)
                return self._outcome(Status.OUT_OF_MEMORY, error=exc)
            except Exception as exc:  # noqa: BLE001 - a bug or a plugin's fault: the outcome
                # the writer's close() has removed its folder, unless checkpoints are on:
                # then it stays with its last checkpoint, as a killed run's does
                return self._outcome(Status.FAILED, error=exc)
        if writer is None:
            return self._outcome(Status.DONE, result=result)
        return self._outcome(
            Status.DONE,
            result=result,
            folder=writer.folder,
            warnings=list(writer.warnings),
            writing=writer.loop_time,
            figures=[writer.folder / f for f in writer.figures],
        )

    def _output(self) -> tuple[OutputWriter | None, Checkpointer | None]:
        """The output writer and the checkpointer of this run (None without a folder), with a
        checkpoint's state put back on resume."""
        if self.folder is None:
            return None, None
        from sphframe.io.output import OutputWriter

        writer = OutputWriter(self.folder, config=self.config, command=self.command)
        checkpointer = None
        every = self.config.output.checkpoint_every
        if every is not None and self.checkpoints:
            from sphframe.io.checkpoint import Checkpointer

            checkpointer = Checkpointer(writer, every, self.config, command=self.command)
            writer.keep_on_failure = True  # kept only with a final checkpoint (_stopped)
        if self.resume is not None:
            writer.restore(self.resume.data["writer"], tmp=self.resume.folder)
            if checkpointer is not None:
                checkpointer.restore(self.resume.data)
        return writer, checkpointer

    def _stopped(
        self,
        exc: BaseException,
        writer: OutputWriter | None,
        checkpointer: Checkpointer | None,
        stop: Any,
    ) -> Outcome:
        """A cancel, a signal or Ctrl-C: a final checkpoint when checkpoints are on and the
        state is whole, else no folder."""
        assert self.simulation is not None, "only a run that started is stopped"
        st = self.simulation.state
        # whole only at a step boundary: a cancel, or a signal that StopOnSignal held until
        # the step ended (not one raised at once, while compiling or as a second signal, nor
        # a KeyboardInterrupt, which may land in the middle of a step)
        at_boundary = isinstance(exc, Cancelled) or (
            isinstance(exc, Interrupted) and stop is not None and stop.pending is None
        )
        kept = None
        if (
            checkpointer is not None
            and writer is not None
            and at_boundary
            and st is not None
            and st.step > 0
            and writer.tmp is not None
            and writer.tmp.exists()
        ):
            try:
                if checkpointer.write(self.simulation) is not None:
                    kept = writer.tmp
            except OSError:
                kept = None
        if kept is None:
            _discard(writer)
        return self._outcome(
            Status.CANCELLED,
            error=exc,
            checkpoint=kept,
            signal=exc.signum if isinstance(exc, Interrupted) else None,
        )

    def _outcome(self, status: Status, **kw: Any) -> Outcome:
        sim = self.simulation
        st = sim.state if sim is not None else None
        if st is not None:
            kw.update(step=st.step, t=st.t, n_particles=st.particles.n, n_free=st.n_free)
        return Outcome(
            status,
            findings=list(self.findings),
            t_end=sim.t_end if sim is not None else math.nan,
            **kw,
        )


def _checkpointed(writer: OutputWriter | None, checkpointer: Checkpointer | None) -> Path | None:
    """The temporary folder of a run that holds a checkpoint (written by this run, or the one
    it resumed from), else None."""
    if writer is None or checkpointer is None or writer.tmp is None:
        return None
    from sphframe.io.folder import has_checkpoint

    return Path(writer.tmp) if has_checkpoint(writer.tmp) else None


def _discard(writer: OutputWriter | None) -> None:
    """Remove an unfinished output folder, checkpoint or not."""
    if writer is not None and not writer.committed:
        writer.keep_on_failure = False
        writer.discard()
