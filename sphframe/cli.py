"""The ``sphframe`` command line.

Subcommands: ``run``, ``tui``, ``plugins``, ``schema``, ``check``, ``study``, ``bench``,
``cache``. Every error that is the user's (a bad config, an unknown plugin) is printed as a
message naming the field and the rule, with exit status 2; a traceback means a bug in sphframe.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence

from sphframe import registry
from sphframe.errors import ConfigError

EXIT_USAGE = 2


def _console():
    from rich.console import Console

    return Console()


def _plugin_rows(groups: Sequence[str]) -> list[dict[str, str]]:
    """One row per plugin of ``groups`` (and one per shadowed claimant of a built-in's name),
    with the plain-text summary of :func:`sphframe.text.first_sentence` or the reason the
    plugin is unusable."""
    rows: list[dict[str, str]] = []
    for g in groups:
        for name, pi in sorted(registry.discover(g).items()):
            detail = pi.summary
            if pi.error:
                detail = pi.error
            if pi.clash_with:
                detail = f"also claimed by {', '.join(pi.clash_with)}"
            rows.append(
                {
                    "group": g,
                    "name": name,
                    "status": pi.status,
                    "distribution": pi.distribution,
                    "version": pi.version,
                    "summary": detail,
                }
            )
            for other in pi.shadowed:
                rows.append(
                    {
                        "group": g,
                        "name": name,
                        "status": "clash",
                        "distribution": other.split(" ")[0],
                        "version": "",
                        "summary": f"ignored: {name!r} is a built-in of {pi.distribution}, "
                        f"which keeps the name; {other} must be renamed",
                    }
                )
    return rows


_PLUGIN_COLUMNS = ("group", "name", "status", "distribution", "version", "summary")


def _plain_columns(rows: list[dict[str, str]]) -> str:
    """Rows as plain text columns aligned by spaces, the last (the summary) left unbounded:
    no cell is ever wrapped or cut, so ``cut``, ``grep`` and ``awk`` see whole names."""
    cols = _PLUGIN_COLUMNS
    widths = {c: max([len(c)] + [len(r[c]) for r in rows]) for c in cols[:-1]}
    lines = []
    for r in [dict(zip(cols, cols, strict=True)), *rows]:
        cells = [r[c].ljust(widths[c]) for c in cols[:-1]] + [r[cols[-1]]]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines) + "\n"


def cmd_plugins(args: argparse.Namespace) -> int:
    groups = [args.group] if args.group else list(registry.GROUPS)
    rows = _plugin_rows(groups)
    bad = sum(r["status"] != "ok" for r in rows)
    fmt = args.format
    if fmt == "auto":
        fmt = "table" if sys.stdout.isatty() else "plain"
    if fmt == "json":
        print(json.dumps(rows, indent=2))
    elif fmt == "plain":
        sys.stdout.write(_plain_columns(rows))
    else:
        from rich import box
        from rich.markup import escape
        from rich.table import Table

        # one table per group, without side borders, so that the summary keeps some width at
        # 80 columns; a name is never wrapped (its column is as wide as its longest cell), the
        # summary takes what is left and wraps at spaces
        cols = [c for c in _PLUGIN_COLUMNS if c != "group"]
        style = {"ok": "green", "broken": "red", "clash": "yellow"}
        tables = []
        for g in groups:
            mine = [r for r in rows if r["group"] == g]
            table = Table(title=g, title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False)
            for col in cols:
                if col == "summary":
                    table.add_column(col, overflow="fold", ratio=1)
                else:
                    wide = max([len(col)] + [len(r[col]) for r in mine])
                    table.add_column(col, no_wrap=True, min_width=wide)
            for r in mine:
                cells = [escape(r[c]) for c in cols]
                cells[1] = f"[{style[r['status']]}]{cells[1]}[/]"
                table.add_row(*cells)
            tables.append(table)
        console = _console()
        for table in tables:
            console.print(table)
        if bad:
            console.print(f"[yellow]{bad} plugin(s) unusable; see status[/]")
        return 0
    if bad:
        print(f"sphframe: {bad} plugin(s) unusable; see status", file=sys.stderr)
    return 0


class _Version(argparse.Action):
    """``--version``: sphframe's version, then each distribution that declares plugins."""

    def __init__(self, option_strings: Sequence[str], dest: str, help: str | None = None):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: object,
        option_string: str | None = None,
    ) -> None:
        sys.stdout.write(version_text())
        parser.exit()


def version_text() -> str:
    """``sphframe X.Y.Z``, then one line per plugin distribution with its version and groups."""
    from sphframe.version import __version__

    lines = [f"sphframe {__version__}"]
    dists = registry.distributions()
    if dists:
        lines.append("plugin distributions:")
        width = max(len(d) for d in dists)
        for dist, (ver, groups) in dists.items():
            lines.append(f"  {dist.ljust(width)}  {ver or '?':<8}  {', '.join(groups)}")
    return "\n".join(lines) + "\n"


def cmd_schema(args: argparse.Namespace) -> int:
    from sphframe.config.models import json_schema

    print(json.dumps(json_schema(args.scene), indent=2))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    from sphframe.testing.kernels import check_kernel_report

    cls = registry.get("kernels", args.name)
    kernel = cls()  # type: ignore[call-arg]  # a registered plugin declares its kind
    ok = check_kernel_report(kernel, console=_console(), dims=args.dim)
    return 0 if ok else 1


def cmd_check_stability(args: argparse.Namespace) -> int:
    from sphframe.testing.stability import run_suite

    return 0 if run_suite(_console(), select=args.only) else 1


def cmd_bench(args: argparse.Namespace) -> int:
    from sphframe import bench

    return bench.run_benchmark(args)


def cmd_run(args: argparse.Namespace) -> int:
    from sphframe.session.runner import run_command

    return run_command(args)


def cmd_preview(args: argparse.Namespace) -> int:
    from pathlib import Path

    from sphframe.config.pipeline import resolve_config
    from sphframe.io.preview import draw_preview

    cfg = resolve_config(args.target, args.overrides)
    dest = args.out or f"{Path(args.target).stem}_preview.png"
    try:
        path, counts = draw_preview(cfg, dest)
    except OSError as exc:
        print(
            f"sphframe: cannot write the preview: {exc.strerror or exc}: {dest}; nothing written",
            file=sys.stderr,
        )
        return 4  # as an output that cannot be written in sphframe run
    for name, n in counts.items():
        print(f"{name}: {n:,} particles")
    print(f"wrote {path}")
    return 0


def cmd_tui(args: argparse.Namespace) -> int:
    from sphframe.errors import ConfigError

    try:
        from sphframe_tui import main as tui_main
    except ImportError as exc:  # pragma: no cover - an install without the tui package
        raise ConfigError([f"tui: the terminal UI cannot be imported ({exc})"]) from None
    return tui_main(args.target, write_output=not args.no_output)


def _days(text: str) -> float:
    """--older-than: a number of days >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of days") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number of days >= 0")
    return value


def cmd_cache(args: argparse.Namespace) -> int:
    from sphframe.compile.cache import clear, entries
    from sphframe.compile.jit import cache_dir

    root = cache_dir()
    if args.action == "clear":
        done = clear(root, args.older_than)
        which = f"not used for {args.older_than:g} days" if args.older_than is not None else "all"
        print(
            f"removed {done.removed} generated modules ({which}), {done.freed / 1e6:.1f} MB, "
            f"from {root}"
        )
        for path, why in done.failed[:5]:
            print(f"sphframe: could not remove {path}: {why}", file=sys.stderr)
        if done.failed:
            print(f"sphframe: {len(done.failed)} modules left in place", file=sys.stderr)
            return 1
        return 0
    found = entries(root)
    total = sum(e.size for e in found)
    print(f"{root}: {len(found)} generated modules, {total / 1e6:.1f} MB")
    if found:
        age = (time.time() - found[0].last_used) / 86400.0
        print(
            f"least recently used: {found[0].name} ({age:.1f} days ago); "
            "`sphframe cache clear --older-than DAYS` removes the unused ones"
        )
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from sphframe.study.cli import study_command

    return study_command(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sphframe",
        description="Smoothed Particle Hydrodynamics in which every ingredient is a plugin.",
        epilog="Examples:\n  sphframe run dam_break\n  sphframe run diffusion --set scene.n=20\n"
        "  sphframe tui dam_break\n"
        "  sphframe preview examples/cases/beach.toml\n"
        "  sphframe plugins\n  sphframe check kernel cubic_spline\n"
        "  sphframe check stability\n"
        "  sphframe bench neighbours",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--version",
        action=_Version,
        help="show sphframe's version and each plugin distribution's, and exit",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser(
        "run",
        help="run a scene (its defaults) or a TOML config",
        description="Run a simulation and report its error against the scene's "
        "reference and its wall time.",
        epilog="Examples:\n"
        "  sphframe run diffusion --set scene.n=20\n"
        "  sphframe run diffusion --set kernel.kind=quintic_spline "
        "--out runs/quintic\n"
        "  sphframe run diffusion --dump-config my.toml   "
        "# edit, then: sphframe run my.toml\n\n"
        "Output folder (unless --no-output): manifest.json, config.toml, "
        "snapshots/*.npz,\nvtk/*.vtu + snapshots.pvd (ParaView), "
        "plots/*.png; see docs/user_guide.md.\n\n"
        "Exit status: 0 done, 2 bad config or arguments (or refused by "
        "the pre-run checks),\n3 the run became unstable, 4 the output "
        "could not be written, 130/143/129\ninterrupted by "
        "SIGINT/SIGTERM/SIGHUP; after 3, 4 or an interrupt no output "
        "folder is\nleft (an interrupted run with checkpoints keeps "
        "its hidden folder for --resume).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument(
        "target",
        metavar="TARGET",
        nargs="?",
        default=None,
        help="a scene name (see `sphframe plugins --group scenes`) or a TOML file "
        "(a path, or a name ending in .toml)",
    )
    r.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="override one setting, e.g. --set kernel.kind=quintic_spline "
        "--set scene.dx=0.01 (repeatable; VALUE is parsed as TOML)",
    )
    r.add_argument(
        "--dump-config",
        nargs="?",
        const="-",
        default=None,
        metavar="FILE",
        help="write the full resolved config as TOML (to FILE, or stdout) and exit",
    )
    r.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (overrides output.folder)"
    )
    r.add_argument("--no-output", action="store_true", help="write no files, only report")
    r.add_argument(
        "--no-checks",
        action="store_true",
        help="skip the pre-run checks (time step, neighbours, finite values, "
        "integrator); the stability guard still watches the run",
    )
    r.add_argument(
        "--resume",
        default=None,
        metavar="RUN_DIR",
        help="continue a killed or interrupted run from its last checkpoint "
        "(RUN_DIR: the output folder it was writing, or its hidden "
        ".NAME.tmp-PID folder); needs output.checkpoint_every",
    )
    r.add_argument(
        "--quiet",
        action="store_true",
        help="no progress bar and no start line (the end table is still printed); "
        "the bar is also left out when stdout is not a terminal",
    )
    r.add_argument(
        "--json",
        action="store_true",
        help="print the result record as JSON to stdout (status, exit_status, errors, "
        "wall_time_s, steps, output ...); the start line, progress and end table go to stderr",
    )
    r.set_defaults(func=cmd_run)

    pv = sub.add_parser(
        "preview",
        help="draw a config's initial particles coloured by part to a PNG (no run)",
        description="Build the particles a run of TARGET would start from and draw them "
        "coloured by part (a case's named parts; other scenes by group). Nothing is run.",
    )
    pv.add_argument("target", metavar="TARGET", help="a scene name or a TOML config")
    pv.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="override one setting (as in `sphframe run`)",
    )
    pv.add_argument(
        "--out", default=None, metavar="FILE", help="the PNG to write (default: NAME_preview.png)"
    )
    pv.set_defaults(func=cmd_preview)

    t = sub.add_parser(
        "tui",
        help="edit, run and compare configs in a terminal UI",
        description="The terminal UI: pick a scene and its plugins, edit their "
        "parameters (validated as you type), run and watch, compare "
        "runs; saves the TOML that `sphframe run` takes.",
        epilog="Keys: ctrl+r run, ctrl+k cancel, ctrl+s save, ctrl+o open, "
        "F1/F2/F3 tabs, ctrl+p commands, ctrl+q quit.",
    )
    t.add_argument(
        "target",
        nargs="?",
        default=None,
        metavar="SCENE | CONFIG.toml",
        help="a scene name or a TOML config to open (default: dam_break)",
    )
    t.add_argument("--no-output", action="store_true", help="runs write no output folder")
    t.set_defaults(func=cmd_tui)

    pl = sub.add_parser(
        "plugins",
        help="list installed plugins (broken ones marked)",
        description="Every installed plugin with its distribution, version and a one-line "
        "summary; broken and clashing ones with the reason.",
        epilog="Formats: table (a terminal's default), plain (aligned columns, whole names, "
        "one plugin a line; the default when stdout is not a terminal), json (a list of "
        "objects with the keys group, name, status, distribution, version, summary).",
    )
    pl.add_argument("--group", choices=list(registry.GROUPS), help="only this group")
    pl.add_argument(
        "--format",
        choices=["auto", "table", "plain", "json"],
        default="auto",
        help="output format (default auto: table on a terminal, plain otherwise)",
    )
    pl.set_defaults(func=cmd_plugins)

    s = sub.add_parser("schema", help="print the JSON schema of the composed config")
    s.add_argument("scene", nargs="?", default=None, help="only this scene's config")
    s.set_defaults(func=cmd_schema)

    c = sub.add_parser("check", help="conformance checks on a plugin, or the stability suite")
    csub = c.add_subparsers(dest="what", metavar="WHAT", required=True)
    ck = csub.add_parser(
        "kernel",
        help="check a kernel: normalisation, symmetry, support, "
        "consistency, delta limit, finite F(0)",
    )
    ck.add_argument("name", help="kernel name (see `sphframe plugins --group kernels`)")
    ck.add_argument(
        "--dim",
        type=int,
        action="append",
        choices=[1, 2, 3],
        default=None,
        help="only this dimension (repeatable; default: every one the kernel has)",
    )
    ck.set_defaults(func=cmd_check)
    cs = csub.add_parser(
        "stability",
        help="the stiff-and-extreme suite: each case with what is expected and what happened",
        description="Runs the stiff-and-extreme cases (explicit diffusion "
        "around its limit for every kernel, implicit at 100x, "
        "Lucy, Re = 0.01, stiff EOS, coincident and fast "
        "particles, ballistic, disordered start, small and "
        "large h/dx, every kernel on the dam break) and prints a "
        "table; exit 1 if any case is not as expected.",
    )
    cs.add_argument(
        "--only", default=None, metavar="TEXT", help="only the cases whose name contains TEXT"
    )
    cs.set_defaults(func=cmd_check_stability)

    st = sub.add_parser(
        "study",
        help="error against run time over a grid of settings",
        description="Run a scene over a grid of settings and compare them by "
        "error against wall time (work-precision diagram, "
        "convergence plot with fitted orders).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from sphframe.study.cli import EPILOG, add_arguments

    st.epilog = EPILOG
    add_arguments(st)
    st.set_defaults(func=cmd_study)

    ca = sub.add_parser(
        "cache",
        help="the compiled-loop cache: its size, or clear it",
        description="Generated jit modules and numba's compiled code "
        "($SPHFRAME_CACHE_DIR, default ~/.cache/sphframe/jit). "
        "A new sphframe, plugin or numba version writes new ones "
        "and leaves the old; clearing costs a recompilation "
        "(about 15 s) the next time a composition runs.",
    )
    ca.add_argument(
        "action",
        nargs="?",
        choices=["info", "clear"],
        default="info",
        help="info (default): count and size; clear: remove modules",
    )
    ca.add_argument(
        "--older-than",
        type=_days,
        default=None,
        metavar="DAYS",
        help="clear only the modules not used for DAYS days",
    )
    ca.set_defaults(func=cmd_cache)

    b = sub.add_parser("bench", help="benchmarks that print a table")
    from sphframe.bench import add_bench_arguments

    add_bench_arguments(b)
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"sphframe: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except registry.PluginError as exc:
        print(f"sphframe: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("sphframe: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
