"""``sphframe run``: resolve a config, run it, report its error against the reference and its cost.

::

    sphframe run diffusion                                  # a scene with its defaults
    sphframe run diffusion --set scene.n=20 --set kernel.kind=quintic_spline
    sphframe run my_run.toml --out results/a                # a config file
    sphframe run dam_break --dump-config dam.toml           # the full resolved config, no run

Exit status: 0 done; 2 the user's error (a bad config or override, an unknown scene, an output
folder in the way, a run refused by the pre-run checks of :mod:`sphframe.solver.checks`; printed as
``path: message`` lines, never a traceback); 3 the run became unstable (the stability guard);
4 the output could not be written (a full disk); 130, 143, 129 interrupted by SIGINT (Ctrl-C),
SIGTERM, SIGHUP (:mod:`sphframe.session.signals`). After 3, 4 or an interrupt no output folder is
left behind, except that an interrupted run with checkpoints keeps its hidden temporary folder for
``--resume`` (:mod:`sphframe.io.checkpoint`).

The run itself is a :class:`~sphframe.session.session.RunSession`, as in the terminal UI and in
studies; this module resolves the arguments and maps the session's outcome to these exit
statuses and messages.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path
from signal import Signals
from typing import Any

from sphframe.config.pipeline import load_config, resolve_config, save_toml, to_toml
from sphframe.errors import ConfigError, ResumeRefused
from sphframe.session.report import result_table
from sphframe.session.session import Outcome, RunSession, Status

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_UNSTABLE = 3
EXIT_OUTPUT = 4
EXIT_INTERRUPTED = 130


def command_line(args: Any) -> str:
    """The effective command, rebuilt from the parsed arguments (for the manifest)."""
    parts = ["sphframe", "run", *([args.target] if args.target else [])]
    for o in getattr(args, "overrides", None) or []:
        parts += ["--set", o]
    if getattr(args, "out", None):
        parts += ["--out", args.out]
    if getattr(args, "no_output", False):
        parts.append("--no-output")
    if getattr(args, "quiet", False):
        parts.append("--quiet")
    return shlex.join(parts)


class _Announce:
    """Prints one start line once the particles exist (the count is known after setup)."""

    def __init__(self, console: Any, folder: Path | None):
        self.console, self.folder = console, folder

    def on_start(self, sim: Any) -> None:
        from rich.markup import escape

        cfg, st = sim.config, sim.state
        bits = [f"{st.particles.n:,} particles ({st.n_free:,} free)", f"t_end = {sim.t_end:g} s"]
        for section in ("kernel", "integrator"):
            if cfg is not None and section in type(cfg).model_fields:
                bits.append(f"{section} {getattr(cfg, section).kind}")
        ts = getattr(cfg, "time_step", None) if cfg is not None else None
        if ts is not None:
            bits.append(f"dt {ts.kind}" + (f" {ts.dt:g} s" if ts.kind == "fixed" else ""))
        dest = f" -> {self.folder}" if self.folder is not None else " (no output)"
        self.console.print(
            escape(f"running {sim.scene.kind}: {', '.join(bits)}{dest}"),
            highlight=False,
            soft_wrap=True,
        )

    def on_step(self, sim: Any) -> None: ...

    def on_end(self, sim: Any, result: Any) -> None: ...


# ---- the command ----------------------------------------------------------------------------
def dump_config(cfg: Any, dest: str) -> int:
    if dest == "-":
        sys.stdout.write(to_toml(cfg))
        sys.stdout.flush()
    else:
        path = Path(dest)
        if path.is_dir():
            raise ConfigError([f"--dump-config: {path} is a folder"])
        if not path.parent.exists():
            raise ConfigError([f"--dump-config: folder {path.parent} does not exist"])
        try:
            save_toml(cfg, path)
        except OSError as exc:
            print(
                f"sphframe: cannot write the config: {exc.strerror or exc}: {path}; "
                "nothing written",
                file=sys.stderr,
            )
            return EXIT_OUTPUT
        print(f"wrote {path}", file=sys.stderr)
    return EXIT_OK


def run_command(args: Any) -> int:
    """``sphframe run``; returns the exit status (``ConfigError`` propagates to ``cli.main``)."""
    from rich.console import Console

    cfg, resume = _resolve(args)
    if args.dump_config is not None:
        return dump_config(cfg, args.dump_config)
    folder = None
    if resume is not None:
        if args.no_output:
            raise ResumeRefused(["--resume: --no-output cannot continue a run's folder"])
    elif not args.no_output:
        from sphframe.io.folder import resolve_folder

        folder = resolve_folder(cfg.output.folder, cfg.scene.kind, explicit=args.out is not None)
    session = RunSession(
        cfg,
        folder=folder,
        command=command_line(args),
        resume=resume,
        checks=not getattr(args, "no_checks", False),
        signals=True,
    )
    as_json = bool(getattr(args, "json", False))
    err = Console(stderr=True, highlight=False)
    # --json: stdout carries the result record alone; the start line, the progress bar and
    # the end table go to stderr
    console = err if as_json else Console(highlight=False)
    for f in session.prepare():
        if f.severity == "warning":
            err.print(f"[yellow]warning:[/] {_esc(f.line())}", soft_wrap=True)
    observers: list[Any] = []
    if session.ready:  # else the outcome says why at once: nothing is swept or started
        _sweep(session.folder, resume, err)
        if not args.quiet:
            observers.append(_Announce(console, session.folder))
        if console.is_terminal and not args.quiet:
            from sphframe.session.progress import ProgressBar

            observers.append(ProgressBar(console=console))
        if session.folder is None and cfg.output.checkpoint_every is not None:
            err.print(
                "[yellow]warning:[/] output.checkpoint_every needs an output folder; "
                "no checkpoints are written with --no-output"
            )
    outcome = session.execute(observers)
    code = _report(outcome, session.folder is not None, console, err)
    if as_json:
        from sphframe.io.manifest import jsonable

        sys.stdout.write(json.dumps(jsonable(result_record(outcome, code)), indent=2) + "\n")
        sys.stdout.flush()
    return code


def result_record(outcome: Outcome, exit_status: int) -> dict[str, Any]:
    """What ``sphframe run --json`` prints: how the run ended (``status``, ``exit_status``,
    ``reason``), its output folder (null without one) and, for a finished run, the result's
    :meth:`~sphframe.solver.simulation.RunResult.summary` (``errors``, ``wall_time_s``,
    ``steps`` ...)."""
    record: dict[str, Any] = {
        "status": str(outcome.status),
        "exit_status": exit_status,
        "reason": outcome.reason,
        "output": str(outcome.folder) if outcome.folder is not None else None,
    }
    if outcome.checkpoint is not None:
        record["checkpoint"] = str(outcome.checkpoint)
    if outcome.result is not None:
        record.update(outcome.result.summary())
        record["figures"] = [str(f) for f in outcome.figures]
    else:
        record.update({"step": outcome.step, "t": outcome.t})
    record["warnings"] = list(outcome.warnings)
    return record


def _resolve(args: Any) -> tuple[Any, Any]:
    """The run's config, and the checkpoint it continues (``--resume``) or None."""
    resume = getattr(args, "resume", None)
    if resume is None:
        if args.target is None:
            raise ConfigError(["TARGET: give a scene name or a TOML file (or --resume DIR)"])
        return resolve_config(args.target, args.overrides or [], out=args.out), None
    from sphframe.io.checkpoint import Resume

    ck = Resume.find(resume)
    if args.out is not None:
        raise ResumeRefused(
            ["--resume: a resumed run writes the folder it was writing; --out cannot change it"]
        )
    if args.target is not None:
        cfg = resolve_config(args.target, args.overrides or [])
    else:
        if args.overrides:
            raise ResumeRefused(
                [
                    "--resume: --set needs the TARGET it applies to; a resumed "
                    "run takes its config from the checkpoint"
                ]
            )
        cfg = load_config(ck.config())
    ck.verify(cfg)
    return cfg, ck.claim()  # accepted: take the folder up before anything is built


def _sweep(folder: Path | None, resume: Any, err: Any) -> None:
    """Remove the temporary folders of dead runs beside ``folder``; name those that hold a
    checkpoint (other than the one being resumed)."""
    if folder is None:
        return
    from sphframe.io.folder import sweep_stale

    removed, kept = sweep_stale(folder.absolute().parent)
    for p in removed:
        err.print(f"removed the temporary folder of a dead run: {_esc(p)}", soft_wrap=True)
    for p in kept:
        if resume is None or p.resolve() != resume.folder.resolve():
            err.print(
                f"[yellow]note:[/] {_esc(p)} holds the checkpoint of a killed run; "
                f"continue it with: sphframe run --resume {_esc(p)}",
                soft_wrap=True,
            )


def _report(outcome: Outcome, output: bool, console: Any, err: Any) -> int:
    """The outcome as ``sphframe run`` reports it: its messages and its exit status.
    ``output``: whether the run had an output folder."""
    status = outcome.status
    if status in (Status.REFUSED, Status.FAILED):
        # a refusal is a ConfigError (cli.main prints it, exit 2); a failure is a bug in
        # sphframe or a plugin, and a traceback says where
        assert outcome.error is not None, "a refusal or a failure carries its exception"
        raise outcome.error
    if status is Status.UNSTABLE:
        err.print(f"[bold red]sphframe: the run became unstable:[/] {_esc(outcome.diagnosis)}")
        if outcome.checkpoint is not None:
            err.print(
                f"no output written; the run's last checkpoint, with its snapshots and gauges "
                f"so far, is kept in {_esc(shlex.quote(str(outcome.checkpoint)))} (resuming it "
                f"repeats the same steps; read it with sphframe.io.checkpoint.load)",
                soft_wrap=True,
            )
        else:
            err.print("no output written" if output else "")
        return EXIT_UNSTABLE
    if status is Status.CANCELLED:
        where = (
            f" at step {outcome.step}, t = {outcome.t:.6g} s" if outcome.step is not None else ""
        )
        if outcome.checkpoint is not None:
            tail = (
                f"checkpoint written; continue with: sphframe run --resume "
                f"{shlex.quote(str(outcome.checkpoint))}"
            )
        else:
            tail = "no output written" if output else "nothing written"
        sig = Signals(outcome.signal).name if outcome.signal is not None else "SIGINT"
        err.print(f"sphframe: interrupted{where} ({sig}); {_esc(tail)}", soft_wrap=True)
        return 128 + outcome.signal if outcome.signal is not None else EXIT_INTERRUPTED
    if status is Status.OUT_OF_MEMORY:
        where = f" at step {outcome.step}" if outcome.step is not None else " while setting up"
        err.print(
            f"sphframe: out of memory{where}; "
            f"{'no output written' if output else 'nothing written'}; "
            "use a coarser resolution or free memory",
            soft_wrap=True,
        )
        return EXIT_OUTPUT
    if status is Status.OUTPUT_FAILED:
        exc = outcome.error
        assert isinstance(exc, OSError), "the output fails with an OSError"
        where = exc.filename
        err.print(
            f"sphframe: cannot write the output: {_esc(exc.strerror or exc)}"
            f"{': ' + _esc(where) if where else ''}; nothing written",
            soft_wrap=True,
        )
        return EXIT_OUTPUT
    console.print(
        result_table(outcome.result, outcome.t_end, outcome.stopped_early, writing=outcome.writing)
    )
    if output:
        for w in outcome.warnings:
            err.print(f"[yellow]warning:[/] {_esc(w)}")
        console.print(f"output: {_esc(outcome.folder)}", highlight=False, soft_wrap=True)
    else:
        console.print("output: none (--no-output)")
    return EXIT_OK


def _esc(obj: Any) -> str:
    from rich.markup import escape

    return escape(str(obj))
