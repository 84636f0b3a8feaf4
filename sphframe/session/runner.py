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
SIGTERM, SIGHUP (:mod:`sphframe.session.signals`). After 3, 4 or an interrupt no output folder is left
behind, except that an interrupted run with checkpoints keeps its hidden temporary folder for
``--resume`` (:mod:`sphframe.io.checkpoint`).
"""

from __future__ import annotations

import copy
import math
import shlex
import sys
from pathlib import Path
from typing import Any

from sphframe.errors import ConfigError
from sphframe.config.pipeline import load_config, resolve_config, save_toml, to_toml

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


# ---- reporting ------------------------------------------------------------------------------
def _fmt_s(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.3f} s" if v >= 0.01 else f"{v * 1e3:.3g} ms"


def _dt_limit_text(counts: dict[str, int]) -> str:
    total = sum(counts.values())
    if not total:
        return "n/a"
    parts = [f"{name} {100.0 * c / total:.0f}%" for name, c in
             sorted(counts.items(), key=lambda kv: -kv[1])]
    return ", ".join(parts[:3]) + (", ..." if len(parts) > 3 else "")


def _format_value(value: float) -> str:
    """Counts (crossings, violations, data points) as integers, errors in scientific form."""
    v = float(value)
    if v == v and v.is_integer() and abs(v) < 1e9:
        return f"{int(v):,}"
    return f"{v:.4e}"


def result_table(result: Any, t_end: float, stopped_early: bool = False,
                 writing: float = 0.0):
    """The end-of-run report: errors against the reference, then the cost."""
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=f"sphframe run {result.scene}", title_justify="left",
                  show_header=True, header_style="bold")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("", style="dim")
    for i, (name, value) in enumerate(result.errors.items()):
        table.add_row(f"error {escape(name)}", _format_value(value), "" if i else "vs reference")
    why = "scene stopped (end condition)" if stopped_early else "t_end reached"
    table.add_row("simulated time", f"{result.t:.6g} s", escape(why) if stopped_early else
                  f"t_end = {t_end:g} s")
    table.add_row("wall time", _fmt_s(result.wall_time), "stepping, excl. first step",
                  style="bold")
    if writing > 0.0:
        table.add_row("  of which output", _fmt_s(writing), "writing snapshots")
    table.add_row("startup", _fmt_s(result.startup_time), "setup, compile, first step")
    table.add_row("steps", f"{result.steps:,}", "")
    table.add_row("particles", f"{result.n_particles:,}", f"{result.n_free:,} free")
    pss = result.particle_steps_per_second
    table.add_row("particle-steps/s", "n/a" if not math.isfinite(pss) else f"{pss:.3g}", "")
    if math.isfinite(result.dt_min):
        rng = (f"{result.dt_min:.3g} s" if math.isclose(result.dt_min, result.dt_max, rel_tol=1e-6)
               else f"{result.dt_min:.3g} - {result.dt_max:.3g} s")
    else:
        rng = "n/a"
    table.add_row("dt", rng, "")
    table.add_row("dt limit", escape(_dt_limit_text(result.dt_limits)), "share of steps")
    return table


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
        self.console.print(escape(f"running {sim.scene.kind}: {', '.join(bits)}{dest}"),
                           highlight=False, soft_wrap=True)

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
        save_toml(cfg, path)
        print(f"wrote {path}", file=sys.stderr)
    return EXIT_OK


def run_command(args: Any) -> int:
    """``sphframe run``; returns the exit status (``ConfigError`` propagates to ``cli.main``)."""
    from rich.console import Console

    resume = getattr(args, "resume", None)
    ck_dir = ck_data = None
    if resume is not None:
        from sphframe.io import checkpoint
        ck_dir = checkpoint.locate(resume)
        ck_data = checkpoint.load(ck_dir)
        if args.out is not None:
            raise ConfigError(["--resume: a resumed run writes the folder it was writing; "
                               "--out cannot change it"])
        if args.target is not None:
            cfg = resolve_config(args.target, args.overrides or [])
        else:
            if args.overrides:
                raise ConfigError(["--resume: --set needs the TARGET it applies to; a resumed "
                                   "run takes its config from the checkpoint"])
            cfg = load_config(copy.deepcopy(ck_data["config"]))
        checkpoint.verify(ck_data, cfg)
    else:
        if args.target is None:
            raise ConfigError(["TARGET: give a scene name or a TOML file (or --resume DIR)"])
        cfg = resolve_config(args.target, args.overrides or [], out=args.out)
    if args.dump_config is not None:
        return dump_config(cfg, args.dump_config)

    from sphframe.io.output import OutputWriter
    from sphframe.io.folder import resolve_folder, sweep_stale
    from sphframe.session.signals import StopOnSignal
    from sphframe.session.progress import ProgressBar
    from sphframe.errors import SimulationUnstable
    from sphframe.solver.simulation import Simulation

    console = Console(highlight=False)
    err = Console(stderr=True, highlight=False)

    folder = None
    if ck_data is not None:
        if args.no_output:
            raise ConfigError(["--resume: --no-output cannot continue a run's folder"])
        folder = Path(ck_data["folder"])
    elif not args.no_output:
        folder = resolve_folder(cfg.output.folder, cfg.scene.kind,
                                explicit=args.out is not None)

    sim = Simulation.from_config(cfg)
    try:
        findings = [] if (resume or getattr(args, "no_checks", False)) else sim.check()
        if ck_data is not None:
            sim.load_state_dict(ck_data["sim"])
    except ConfigError:
        raise
    except ValueError as exc:
        if sim.state is None:  # the composition cannot be built: the user's error
            raise ConfigError([f"(composition): {exc}"]) from None
        raise
    for f in findings:
        if f.severity == "warning":
            err.print(f"[yellow]warning:[/] {_esc(f.line())}", soft_wrap=True)
    from sphframe.solver.checks import raise_on_errors

    raise_on_errors(findings)  # exit 2, nothing written

    if folder is not None:
        removed, kept = sweep_stale(folder.absolute().parent)
        for p in removed:
            err.print(f"removed the temporary folder of a dead run: {_esc(p)}", soft_wrap=True)
        for p in kept:
            if ck_dir is None or p.resolve() != Path(ck_dir).resolve():
                err.print(f"[yellow]note:[/] {_esc(p)} holds the checkpoint of a killed run; "
                          f"continue it with: sphframe run --resume {_esc(p)}", soft_wrap=True)

    observers: list[Any] = []
    interactive = console.is_terminal and not args.quiet
    if not args.quiet:
        observers.append(_Announce(console, folder))
    if interactive:
        observers.append(ProgressBar(console=console))
    writer = checkpointer = None
    every = cfg.output.checkpoint_every
    if folder is not None:
        command = ck_data["command"] if ck_data is not None else command_line(args)
        writer = OutputWriter(folder, config=cfg, command=command)
        observers.append(writer)
        if every is not None:
            from sphframe.io.checkpoint import Checkpointer

            checkpointer = Checkpointer(writer, every, cfg, command=command)
            observers.append(checkpointer)
            writer.keep_on_failure = True  # decided below: kept only with a final checkpoint
        if ck_data is not None:
            writer.restore(ck_data["writer"], tmp=Path(ck_dir))
            if checkpointer is not None:
                checkpointer._restore = {"guard": ck_data.get("guard")}
    elif every is not None:
        err.print("[yellow]warning:[/] output.checkpoint_every needs an output folder; "
                  "no checkpoints are written with --no-output")
    stop = StopOnSignal()
    observers.append(stop)

    with stop:
        try:
            result = sim.run(observers, check=False)
        except SimulationUnstable as exc:
            _discard(writer)
            err.print(f"[bold red]sphframe: the run became unstable:[/] {_esc(exc)}")
            err.print("no output written" if folder is not None else "")
            return EXIT_UNSTABLE
        except KeyboardInterrupt as exc:
            return _interrupted(sim, exc, writer, checkpointer, stop, err)
        except OSError as exc:
            _discard(writer)
            where = exc.filename or (writer.tmp if writer is not None else "")
            err.print(f"sphframe: cannot write the output: {_esc(exc.strerror or exc)}"
                      f"{': ' + _esc(where) if where else ''}; nothing written", soft_wrap=True)
            return EXIT_OUTPUT
    stopped_early = result.t < sim.t_end * (1 - 1e-9)
    console.print(result_table(result, sim.t_end, stopped_early,
                               writing=writer.loop_time if writer is not None else 0.0))
    if writer is not None:
        for w in writer.warnings:
            err.print(f"[yellow]warning:[/] {_esc(w)}")
        console.print(f"output: {_esc(writer.folder)}", highlight=False, soft_wrap=True)
    else:
        console.print("output: none (--no-output)")
    return EXIT_OK


def _interrupted(sim: Any, exc: BaseException, writer: Any, checkpointer: Any, stop: Any,
                 err: Any) -> int:
    """Ctrl-C, SIGTERM or SIGHUP: a message, a final checkpoint when checkpoints are on and
    the state is whole (between steps), else no folder; exit 128 + the signal number."""
    from sphframe.session.signals import Interrupted

    code = exc.exit_code if isinstance(exc, Interrupted) else EXIT_INTERRUPTED
    name = exc.name if isinstance(exc, Interrupted) else "SIGINT"
    st = sim.state
    where = f" at step {st.step}, t = {st.t:.6g} s" if st is not None else ""
    tail = "no output written" if writer is not None else "nothing written"
    between_steps = isinstance(exc, Interrupted) and st is not None and st.step > 0 \
        and stop.pending is None
    if checkpointer is not None and writer is not None and between_steps:
        try:
            path = checkpointer.write(sim) if writer.tmp is not None and writer.tmp.exists() \
                else None
        except OSError:
            path = None
        if path is not None:
            tail = (f"checkpoint written; continue with: sphframe run --resume "
                    f"{shlex.quote(str(writer.tmp))}")
    err.print(f"sphframe: interrupted{where} ({name}); {_esc(tail)}", soft_wrap=True)
    if "checkpoint written" not in tail:
        _discard(writer)
    return code


def _discard(writer: Any) -> None:
    if writer is not None and not writer.committed:
        writer.keep_on_failure = False
        writer.discard()


def _esc(obj: Any) -> str:
    from rich.markup import escape

    return escape(str(obj))
