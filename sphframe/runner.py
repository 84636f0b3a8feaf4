"""``sphframe run``: resolve a config, run it, report its error against the reference and its cost.

::

    sphframe run diffusion                                  # a scene with its defaults
    sphframe run diffusion --set scene.n=20 --set kernel.kind=quintic_spline
    sphframe run my_run.toml --out results/a                # a config file
    sphframe run dam_break --dump-config dam.toml           # the full resolved config, no run

Exit status: 0 done; 2 the user's error (a bad config or override, an unknown scene, an output
folder in the way; printed as ``path: message`` lines, never a traceback); 3 the run became
unstable; 130 interrupted (Ctrl-C). In the last two cases no output folder is left behind.
"""

from __future__ import annotations

import math
import shlex
import sys
from pathlib import Path
from typing import Any

from .config import ConfigError
from .configapi import save_toml, to_toml

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_UNSTABLE = 3
EXIT_INTERRUPTED = 130


# ---- resolving the config -------------------------------------------------------------------
# moved to sphframe.configapi (the one config API of the CLI and the TUI); re-exported here
from .configapi import (  # noqa: E402,F401,I001
    _check_scene_params, _looks_like_file, _prefill_lists, _read_toml, apply_overrides,
    check_scene, resolve_config, resolve_data,
)


def command_line(args: Any) -> str:
    """The effective command, rebuilt from the parsed arguments (for the manifest)."""
    parts = ["sphframe", "run", args.target]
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

    cfg = resolve_config(args.target, args.overrides or [], out=args.out)
    if args.dump_config is not None:
        return dump_config(cfg, args.dump_config)

    from .output import OutputWriter, resolve_folder
    from .solver.observers import ProgressBar, SimulationUnstable
    from .solver.simulation import Simulation

    console = Console(highlight=False)
    err = Console(stderr=True, highlight=False)
    folder = None
    if not args.no_output:
        folder = resolve_folder(cfg.output.folder, cfg.scene.kind,
                                explicit=args.out is not None)

    observers: list[Any] = []
    interactive = console.is_terminal and not args.quiet
    if not args.quiet:
        observers.append(_Announce(console, folder))
    if interactive:
        observers.append(ProgressBar(console=console))
    writer = None
    if folder is not None:
        writer = OutputWriter(folder, config=cfg, command=command_line(args))
        observers.append(writer)

    sim = Simulation.from_config(cfg)
    try:
        result = sim.run(observers)
    except SimulationUnstable as exc:
        err.print(f"[bold red]sphframe: the run became unstable:[/] {_esc(exc)}")
        err.print("no output written" if folder is not None else "")
        return EXIT_UNSTABLE
    except KeyboardInterrupt:
        st = sim.state
        where = f" at step {st.step}, t = {st.t:.6g} s" if st is not None else ""
        err.print(f"sphframe: interrupted{where}; "
                  + ("no output written" if folder is not None else "nothing written"))
        return EXIT_INTERRUPTED
    except ValueError as exc:
        if sim.state is None:  # the composition cannot be built: the user's error
            raise ConfigError([f"(composition): {exc}"]) from None
        raise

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


def _esc(obj: Any) -> str:
    from rich.markup import escape

    return escape(str(obj))
