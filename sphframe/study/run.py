"""``run_study``: plan the grid, reuse cached runs, run the rest, assemble the table.

::

    from sphframe.study import run_study

    table = run_study("diffusion", {"scene.n": [10, 20, 40],
                                    "kernel.kind": ["cubic_spline", "quintic_spline"]},
                      overrides=["scene.t_end=0.05", "scene.steady_tol=0"], out="studies/d")
    table.to_pandas()          # with pandas installed; table.rows() without

Everything the user got wrong (a sweep's path or value, an empty sweep, a grid over the limit,
an unreachable scheduler) raises :class:`sphframe.config.models.ConfigError` before any run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sphframe.study import execution
from sphframe.study.cache import RunCache, run_key, versions
from sphframe.study.errors import pick, primary_error
from sphframe.study.grid import Plan, plan
from sphframe.study.records import DEFAULT_COST, StudyTable, check_cost
from sphframe.study.richardson import apply_to_errors, check_estimate, estimates

#: swept paths read as "resolution" (the x of the convergence plot, the labels of points)
RESOLUTION_PATHS = ("scene.n", "scene.nx", "scene.resolution", "scene.dx")
DT_PATHS = ("time_step.dt",)


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: the finished runs are in the cache; ``done`` of ``total``."""

    def __init__(self, done: int, total: int, cache: str | None):
        self.done, self.total, self.cache = done, total, cache
        super().__init__(f"interrupted after {done} of {total} runs")


def run_study(
    base_config: Any,
    sweeps: Any,
    *,
    zip: bool = False,
    repeat: int = 1,
    jobs: int | None = None,
    scheduler: str | None = None,
    out: str | Path | None = None,
    force: bool = False,
    max_runs: int | None = None,
    error: str | None = None,
    overrides: Sequence[str] = (),
    resolution: str | None = None,
    cache: str | Path | None = None,
    figures: bool = True,
    progress: bool = True,
    console: Any = None,
    command: str = "",
    warmup_steps: int = execution.WARMUP_STEPS,
    cost: str = DEFAULT_COST,
    estimate: str | None = None,
    plot_estimate: bool = False,
) -> StudyTable:
    """Run the grid of ``sweeps`` over ``base_config`` and return the table of records.

    ``base_config``: a scene name, a TOML path, a config dict or a validated config model;
    ``sweeps``: ``{"scene.n": [10, 20]}``, ``["scene.n=10,20", ...]`` or ``Sweep`` objects;
    ``zip``: pair the sweeps instead of the Cartesian product; ``repeat``: timed runs per
    configuration (after one warm-up), the minimum wall time is kept; ``jobs``: worker
    processes (default: the CPU count; 0: in this process); ``scheduler``: a dask scheduler
    address, or ``"local"`` for a LocalCluster; ``out``: folder for study.csv, study.json,
    the figures and (unless ``cache`` names another) the run cache; ``force``: rerun cached
    runs; ``max_runs``: raise the 1,000-run limit; ``error``: the error to plot (default: the
    scene's primary error, :mod:`sphframe.study.errors`); ``overrides``: ``--set`` items for
    the base; ``resolution``: the swept path plotted as resolution (default: ``scene.n`` or
    another of ``RESOLUTION_PATHS`` when swept); ``cost``: the x axis of the work-precision
    diagram, ``"cpu"`` (the worker's CPU time, default), ``"wall"`` or ``"pairs"`` (pair
    interactions evaluated), :data:`sphframe.study.records.COSTS`; ``estimate``: a scalar the
    runs report (an error, a probe value, ``errors.NAME`` or ``NAME``) to estimate by
    Richardson extrapolation over the resolutions of each family
    (:mod:`sphframe.study.richardson`, ``table.estimates``); ``plot_estimate``: plot each
    run's distance from its family's extrapolated value as its error.
    """
    import os

    from sphframe.errors import ConfigError

    check_cost(cost)
    if not isinstance(repeat, int) or repeat < 1:
        raise ConfigError([f"--repeat {repeat}: must be a whole number of at least 1"])
    jobs = (os.cpu_count() or 1) if jobs is None else jobs
    if not isinstance(jobs, int) or jobs < 0:
        raise ConfigError([f"--jobs {jobs}: must be a whole number of at least 0"])
    pl = plan(base_config, sweeps, zipped=zip, base_overrides=overrides, max_runs=max_runs)
    paths = [s.path for s in pl.sweeps]
    if resolution is not None and resolution not in paths:
        raise ConfigError(
            [f"--resolution {resolution}: not a swept path (swept: {', '.join(paths)})"]
        )
    scene = pl.base.scene.kind
    error_name = error or primary_error(scene)
    resolution = resolution or next((p for p in RESOLUTION_PATHS if p in paths), None)
    if plot_estimate and estimate is None:
        raise ConfigError(["--plot-estimate: needs --estimate QUANTITY (the quantity to plot)"])
    if estimate is not None:
        check_estimate(estimate, resolution, paths)

    client = cluster = None
    if scheduler is not None:
        client, cluster = execution.connect(scheduler, jobs or 1)
    try:
        records = _run(
            pl,
            repeat,
            warmup_steps,
            jobs,
            client,
            force,
            Path(cache) if cache is not None else (Path(out) / "cache" if out else None),
            error_name,
            progress,
            console,
        )
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    if error is None and error_name is None:
        error_name = next((n for r in records for n in r.get("errors", {})), None)
        for r in records:
            r["error"] = pick(r.get("errors", {}), error_name)[1]
    table = StudyTable(
        scene=scene,
        sweeps=paths,
        records=records,
        error_name=error_name,
        resolution=resolution,
        dt_path=next((p for p in DT_PATHS if p in paths), None),
        meta=_meta(pl, repeat, warmup_steps, jobs, scheduler, command),
        cost=cost,
    )
    if estimate is not None:
        table.estimate_name = estimate
        table.estimates = estimates(table, estimate)
        if plot_estimate:
            apply_to_errors(table, estimate, table.estimates)
    if out is not None:
        table.write(out)
        if figures:
            from sphframe.study.plots import write_figures

            table.meta["figures"] = [str(p) for p in write_figures(table, out)]
    return table


def _protocol(repeat: int, warmup_steps: int) -> dict[str, Any]:
    return {"repeat": repeat, "warmup_steps": warmup_steps}


def _run(
    pl: Plan,
    repeat: int,
    warmup_steps: int,
    jobs: int,
    client: Any,
    force: bool,
    cache_dir: Path | None,
    error_name: str | None,
    progress: bool,
    console: Any,
) -> list[dict[str, Any]]:
    from sphframe.config.pipeline import to_dict

    store = RunCache(cache_dir) if cache_dir is not None else None
    proto = _protocol(repeat, warmup_steps)
    records: list[dict[str, Any] | None] = [None] * len(pl.points)
    todo: list[tuple[int, str, dict[str, Any]]] = []
    for p in pl.points:
        base = {"run": p.index, "settings": dict(p.settings)}
        if p.refused is not None:
            records[p.index] = {
                **base,
                "outcome": "refused",
                "reason": p.refused,
                "errors": {},
                "cached": False,
            }
            continue
        key = run_key(p.config, proto)
        hit = store.get(key) if store is not None and not force else None
        if hit is not None:
            records[p.index] = {**hit, **base, "cached": True, "key": key}
        else:
            todo.append((p.index, key, {"config": to_dict(p.config), **proto}))

    bar = _Progress(
        len(pl.points),
        len(pl.points) - len(todo),
        sum(1 for r in records if r is not None and r["outcome"] != "ok"),
        pl.base.scene.kind,
        progress,
        console,
    )

    def done(k: int, rec: dict[str, Any]) -> None:
        index, key, _ = todo[k]
        if store is not None and rec["outcome"] in ("ok", "unstable", "refused"):
            store.put(key, rec)  # an unexpected error may be transient: run it again next time
        records[index] = {
            **rec,
            "run": index,
            "settings": dict(pl.points[index].settings),
            "cached": False,
            "key": key,
        }
        bar.advance(rec["outcome"] != "ok")

    res = next((p for p in RESOLUTION_PATHS if p in pl.points[0].settings), None)
    if res is not None and res != "scene.dx":
        # the finest runs first: the longest ones then do not finish alone at the end
        from sphframe.study.plots import number

        todo.sort(key=lambda t: -(number(pl.points[t[0]].settings[res]) or 0.0))
    tasks = [t for _, _, t in todo]
    try:
        with bar:
            if not tasks:
                pass
            elif client is not None:
                execution.run_dask(tasks, client, done)
            elif jobs == 0:
                execution.run_inline(tasks, done)
            else:
                execution.run_pool(tasks, jobs, done)
    except KeyboardInterrupt:
        raise StudyInterrupted(
            sum(r is not None for r in records),
            len(records),
            str(cache_dir) if cache_dir is not None else None,
        ) from None
    out = [r for r in records if r is not None]
    for r in out:
        r["error"] = pick(r.get("errors", {}), error_name)[1] if error_name else math.nan
    return out


def _meta(
    pl: Plan, repeat: int, warmup_steps: int, jobs: int, scheduler: str | None, command: str
) -> dict[str, Any]:
    from sphframe.config.pipeline import to_dict
    from sphframe.io.manifest import environment, plugin_info

    env = environment()
    env["versions"].update(versions())
    return {
        "command": command,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "base_config": to_dict(pl.base),
        "base_overrides": pl.base_overrides,
        "base_plugins": plugin_info(pl.base),
        "grid": {
            "sweeps": {s.path: list(s.values) for s in pl.sweeps},
            "zip": pl.zipped,
            "runs": len(pl.points),
        },
        "protocol": {
            **_protocol(repeat, warmup_steps),
            "wall_time": "minimum over the repeats of the stepping time, first step "
            "(compilation) excluded",
            "cpu_time": "minimum over the repeats of the worker process's CPU time "
            "(time.process_time) over the same steps",
            "work_counts": "pair_interactions (listed pairs of each pair loop, summed over "
            "its calls), particle_updates (free particles x steps), rate_evaluations, "
            "neighbour_builds: whole run, first step included",
            "workers": "dask" if scheduler else (jobs or "this process"),
            "scheduler": scheduler,
            "numba_threads_per_worker": 1 if jobs or scheduler else None,
        },
        **env,
    }


class _Progress:
    """A rich progress bar counting finished and failed runs (nothing when off)."""

    def __init__(self, total: int, already: int, failed: int, scene: str, on: bool, console: Any):
        self.total, self.done, self.failed = total, already, failed
        self.on, self.console, self.scene = on and total > already, console, scene
        self._p = None

    def __enter__(self):
        if self.on:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._p = Progress(
                TextColumn("[bold]study {task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("runs"),
                TextColumn("[red]{task.fields[failed]} failed"),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=self.console,
            )
            self._p.start()
            self._task = self._p.add_task(
                self.scene, total=self.total, completed=self.done, failed=self.failed
            )
        return self

    def advance(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        if self._p is not None:
            self._p.update(self._task, completed=self.done, failed=self.failed)

    def __exit__(self, *exc) -> None:
        if self._p is not None:
            self._p.stop()
