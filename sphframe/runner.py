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

import copy
import difflib
import math
import shlex
import sys
import tomllib
from pathlib import Path
from typing import Any

from . import registry
from .config import ConfigError, defaults_for, load_config, save_toml, set_value, to_toml

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_UNSTABLE = 3
EXIT_INTERRUPTED = 130


# ---- resolving the config -------------------------------------------------------------------
def _looks_like_file(target: str) -> bool:
    p = Path(target)
    return p.suffix.lower() == ".toml" or "/" in target or "\\" in target or (
        p.is_file() and target not in registry.discover("scenes"))


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError([f"{path}: no such file"]) from None
    except IsADirectoryError:
        raise ConfigError([f"{path}: is a folder, not a TOML file"]) from None
    except (PermissionError, UnicodeDecodeError) as exc:
        raise ConfigError([f"{path}: cannot read ({exc})"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{path}: not valid TOML ({exc})"]) from None


def check_scene(name: str, target: bool = False) -> None:
    """Raise ``ConfigError`` naming the problem when ``name`` is not a usable scene."""
    found = registry.discover("scenes")
    ok = registry.available("scenes")
    if name in ok:
        return
    if name in found:
        pi = found[name]
        why = pi.error or f"also claimed by {', '.join(pi.clash_with)}"
        raise ConfigError([f"scene: {name!r} ({pi.distribution}) cannot be used: {why}"])
    close = difflib.get_close_matches(name, list(found), n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    tail = " (a TOML file needs the .toml suffix or a path)" if target else ""
    raise ConfigError([f"scene: unknown scene {name!r}; {hint}available: "
                       f"{', '.join(ok) or 'none'}{tail}"])


def _check_scene_params(scene: dict[str, Any]) -> None:
    """Validate the scene's own parameters first, so that their errors read ``scene.n: ...``
    (the scene's defaults depend on them)."""
    from pydantic import ValidationError

    from .config import _format_errors

    cls = registry.get("scenes", scene["kind"])
    try:
        cls.model_validate(scene)
    except ValidationError as exc:
        lines = _format_errors(exc, scene)
        raise ConfigError([ln if ln.startswith("(config)") else f"scene.{ln}"
                           for ln in lines]) from None


def _prefill_lists(data: dict[str, Any], keys: list[str]) -> None:
    """An override that reaches into a list the user has not written (``equations.0.alpha``)
    starts from the scene's default list, so that index 0 means the default's first item."""
    node: Any = data
    defaults: Any = None
    path: list[str] = []
    for key in keys[:-1]:
        if isinstance(node, list):
            try:
                node = node[int(key)]
            except (ValueError, IndexError):
                return
            path.append(key)
            continue
        if not isinstance(node, dict):
            return
        if key not in node:
            if defaults is None:
                scene = data.get("scene")
                if not isinstance(scene, dict) or "kind" not in scene:
                    return
                check_scene(scene["kind"])
                _check_scene_params(scene)
                defaults = defaults_for(scene["kind"],
                                        {k: v for k, v in scene.items()})
            d: Any = defaults
            for k in [*path, key]:
                if isinstance(d, dict):
                    d = d.get(k)
                elif isinstance(d, list):
                    try:
                        d = d[int(k)]
                    except (ValueError, IndexError):
                        d = None
                else:
                    d = None
            if not isinstance(d, list):
                return
            node[key] = copy.deepcopy(d)
        node = node[key]
        path.append(key)


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``--set PATH=VALUE`` items to a (sparse) config dict, in place.

    Items that change a plugin's ``kind`` are applied first, so ``--set kernel.h_factor=1.5
    --set kernel.kind=quintic_spline`` keeps ``h_factor`` whatever the order on the line.
    """
    parsed = []
    for item in overrides:
        if "=" not in item:
            raise ConfigError([f"--set {item}: expected PATH=VALUE (e.g. --set scene.n=20)"])
        path, raw = item.split("=", 1)
        path, raw = path.strip(), raw.strip()
        keys = path.split(".")
        if not path or any(not k for k in keys):
            raise ConfigError([f"--set {item}: PATH must be dotted names, e.g. kernel.h_factor"])
        parsed.append((keys, path, raw))
    parsed.sort(key=lambda p: (p[0][-1] != "kind", len(p[0]) if p[0][-1] == "kind" else 0))
    for keys, path, raw in parsed:
        _prefill_lists(data, keys)
        try:
            set_value(data, path, raw)
        except ConfigError:
            raise
        except IndexError:
            raise ConfigError([f"{path}: no such list item (items are numbered from 0; the "
                               "index after the last appends one)"]
                              ) from None
        except (ValueError, TypeError, AttributeError, KeyError) as exc:
            raise ConfigError([f"{path}: cannot set this path ({type(exc).__name__}: {exc})"]
                              ) from None
    return data


def resolve_config(target: str, overrides: list[str] = (), out: str | None = None):
    """The validated config of ``sphframe run TARGET [--set ...] [--out DIR]``."""
    if _looks_like_file(target):
        data = _read_toml(Path(target))
        if not isinstance(data.get("scene"), (dict, str)):
            raise ConfigError([f"{target}: scene: missing; a config needs a [scene] table with "
                               f"kind = one of {', '.join(registry.available('scenes'))}"])
        if isinstance(data["scene"], str):
            data["scene"] = {"kind": data["scene"]}
        if isinstance(data["scene"].get("kind"), str):
            check_scene(data["scene"]["kind"])
    else:
        check_scene(target, target=True)
        data = {"scene": {"kind": target}}
    apply_overrides(data, list(overrides))
    scene = data.get("scene")
    if isinstance(scene, dict) and isinstance(scene.get("kind"), str):
        check_scene(scene["kind"])  # --set scene.kind=... may have changed it
        _check_scene_params(scene)
    if out is not None:
        data.setdefault("output", {})
        if not isinstance(data["output"], dict):
            raise ConfigError(["output: must be a table"])
        data["output"]["folder"] = str(out)
    return load_config(data)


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
        from .fusion import PairTermError
        from .solver.simulation import CompositionError

        # the composition cannot be built (also when a component's setup or a pair term
        # refuses it, after the state exists): the user's error
        if sim.state is None or isinstance(exc, (CompositionError, PairTermError)):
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
