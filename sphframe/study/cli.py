"""``sphframe study``: the subcommand's arguments and what it prints.

::

    sphframe study diffusion --sweep scene.n=10,20,40 --sweep kernel.kind=cubic_spline,wendland_c2
    sphframe study my.toml --sweep time_step.dt=1e-4,5e-5 --repeat 3 --out studies/dt
    sphframe study diffusion --sweep scene.n=10,20 --scheduler local       # a dask LocalCluster
    sphframe study diffusion --sweep scene.n=10,20 --scheduler tcp://host:8786

Exit status: 0 done (failed runs are rows of the table, not a failure of the study); 2 the
user's error, before any run; 130 interrupted (finished runs are kept in the cache, so the
same command resumes).
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import Any

EPILOG = """\
Examples:
  sphframe study diffusion --sweep scene.n=10,20,40 --sweep kernel.kind=cubic_spline,quintic_spline
  sphframe study diffusion --set scene.t_end=0.05 --set scene.steady_tol=0 \\
      --sweep integrator.kind=euler,backward_euler --sweep time_step.dt=1e-4,5e-5 --repeat 3
  sphframe study dam_break --sweep scene.n=10,20 --zip --sweep kernel.h_factor=1.3,1.2

Writes into --out (default studies/SCENE): study.csv (one row per run), study.json (the same,
plus the resolved base config and versions), work_precision.png, convergence.png, and cache/
(one file per finished run; a rerun runs only what changed, --force reruns all).

Exit status: 0 done (failed runs are rows), 2 bad arguments (nothing run), 130 interrupted
(finished runs stay in the cache: rerun the same command to go on)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "target",
        metavar="SCENE|CONFIG.toml",
        help="a scene name or a TOML config (as `sphframe run` takes)",
    )
    p.add_argument(
        "--sweep",
        dest="sweeps",
        action="append",
        default=[],
        metavar="PATH=V1,V2,...",
        help="a swept setting: any PATH that --set takes, with its values "
        "(repeatable; the grid is the product of the sweeps)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="override a setting of every run (as in `sphframe run`)",
    )
    p.add_argument(
        "--zip",
        action="store_true",
        help="pair the sweeps value by value instead of the Cartesian product",
    )
    p.add_argument(
        "--repeat",
        type=int,
        default=1,
        metavar="N",
        help="timed runs per configuration after one warm-up; the minimum wall "
        "time is kept (default 1)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="worker processes, one numba thread each (default: the CPU count); "
        "with --scheduler local, the LocalCluster's workers",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS|local",
        help="run on a dask.distributed cluster at ADDRESS, or on a LocalCluster "
        "started for the study",
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output folder (default studies/SCENE); its cache/ keeps the runs",
    )
    p.add_argument("--force", action="store_true", help="rerun every run, cached or not")
    p.add_argument(
        "--max-runs",
        type=int,
        default=None,
        metavar="N",
        help="allow a grid of up to N runs (default limit 1,000)",
    )
    p.add_argument(
        "--error",
        default=None,
        metavar="NAME",
        help="the error to plot (default: the scene's primary error; see sphframe.study.errors)",
    )
    p.add_argument(
        "--resolution",
        default=None,
        metavar="PATH",
        help="the swept path that is the resolution (default scene.n when swept)",
    )
    p.add_argument(
        "--cost",
        default="cpu",
        choices=("cpu", "wall", "pairs"),
        help="the cost axis of the work-precision diagram: the worker's CPU time (default; "
        "other load on the machine barely moves it), the wall time, or the pair "
        "interactions evaluated (a count, the same on any machine)",
    )
    p.add_argument(
        "--estimate",
        default=None,
        metavar="QUANTITY",
        help="estimate QUANTITY (any scalar the runs report: an error, a probe value; "
        "see study.csv's errors.* columns) by Richardson extrapolation over three or more "
        "swept resolutions: observed order, extrapolated value, the finest run's estimated "
        "error and Roache's GCI, flagged outside the asymptotic range",
    )
    p.add_argument(
        "--plot-estimate",
        action="store_true",
        help="with --estimate: plot each run's distance from its family's extrapolated value "
        "as its error (for a case without a reference)",
    )
    p.add_argument("--no-figures", action="store_true", help="write no figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def command_line(args: Any) -> str:
    parts = ["sphframe", "study", args.target]
    for s in args.sweeps:
        parts += ["--sweep", s]
    for o in args.overrides:
        parts += ["--set", o]
    for flag in ("zip", "force", "no_figures", "plot_estimate"):
        if getattr(args, flag):
            parts.append("--" + flag.replace("_", "-"))
    for opt in (
        "repeat",
        "jobs",
        "scheduler",
        "out",
        "max_runs",
        "error",
        "resolution",
        "cost",
        "estimate",
    ):
        v = getattr(args, opt)
        default = {"repeat": 1, "cost": "cpu"}.get(opt)
        if v is not None and v != default:
            parts += ["--" + opt.replace("_", "-"), str(v)]
    return shlex.join(parts)


def study_command(args: Any) -> int:
    """Run the study; ``ConfigError`` propagates to ``sphframe.cli.main`` (exit 2)."""
    from rich.console import Console
    from rich.markup import escape

    from sphframe.errors import ConfigError
    from sphframe.io.folder import check_writable
    from sphframe.study.records import COSTS
    from sphframe.study.run import StudyInterrupted, run_study

    console = Console(highlight=False)
    if not console.is_terminal:  # a file or a pipe: do not squeeze the table into 80 columns
        console = Console(highlight=False, width=max(console.width, 160))
    err = Console(stderr=True, highlight=False)
    if not args.sweeps:
        raise ConfigError(
            ["--sweep: a study needs at least one sweep, e.g. --sweep scene.n=10,20,40"]
        )
    out = args.out
    if out is None:
        from sphframe.config.pipeline import resolve_config

        out = f"studies/{resolve_config(args.target, args.overrides).scene.kind}"
    check_writable(Path(out), "--out")  # before any run, not when the first result is written
    try:
        table = run_study(
            args.target,
            args.sweeps,
            zip=args.zip,
            repeat=args.repeat,
            jobs=args.jobs,
            scheduler=args.scheduler,
            out=out,
            force=args.force,
            max_runs=args.max_runs,
            error=args.error,
            overrides=args.overrides,
            resolution=args.resolution,
            figures=not args.no_figures,
            progress=not args.quiet,
            console=console,
            command=command_line(args),
            cost=args.cost,
            estimate=args.estimate,
            plot_estimate=args.plot_estimate,
        )
    except StudyInterrupted as exc:
        err.print(
            f"sphframe: study interrupted after {exc.done} of {exc.total} runs; the "
            f"finished ones are cached in {escape(str(exc.cache))}: rerun the same "
            f"command to go on"
            if exc.cache
            else f"sphframe: {exc}"
        )
        return 130
    console.print(table.rich_table())
    est = table.estimate_table()
    if est is not None:
        console.print(est)
    ok, failed = len(table.ok), len(table.failed)
    cached = sum(1 for r in table if r.get("cached"))
    console.print(
        f"{len(table)} runs: {ok} ok, {failed} failed or refused, {cached} from the "
        f"cache; error plotted: {escape(str(table.error_name))}, against "
        f"{escape(COSTS[table.cost][1])}"
    )
    names = table.error_names()
    if table.ok and table.error_name not in names:
        err.print(
            f"[yellow]warning:[/] no run reported an error {escape(str(table.error_name))!s}"
            f"; the scene reports: {escape(', '.join(names))} (choose one with --error)"
        )
    files = [f"{out}/study.csv", f"{out}/study.json", *table.meta.get("figures", [])]
    console.print("wrote " + escape(", ".join(str(f) for f in files)), soft_wrap=True)
    return 0
