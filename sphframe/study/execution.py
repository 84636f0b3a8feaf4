"""Where a study's runs execute, and what one run measures.

:func:`execute` runs one configuration in a worker and returns its record (a plain dict, so
it crosses process and network boundaries): a warm-up of ``warmup_steps`` steps (numba
compiles or loads its cached loops; its start-up time is reported as ``startup_s``), then
``repeat`` full runs, each on a freshly built simulation; the wall time is the minimum of
theirs (DiffEqDevTools' protocol: the minimum is the least disturbed by other load), each
itself without its first step; the CPU time of the worker process over the same steps
(``time.process_time``, one numba thread: the work done, whatever else runs) likewise. The
work counts (pair interactions, particle updates, rate evaluations, neighbour builds) are
deterministic, the same in every repeat. Errors come from the first full run (runs are
deterministic). A run that cannot be built, becomes unstable or fails is a record with that outcome.

Backends, none of them written here:

* ``jobs = N`` (default): a :class:`concurrent.futures.ProcessPoolExecutor` with a *spawn*
  context, one numba thread per worker (``NUMBA_NUM_THREADS=1`` set in the worker before numba
  is imported), so that timings are comparable between runs however many run at once;
* ``scheduler = ADDRESS``: an existing dask.distributed cluster (``Client.map`` and
  ``as_completed``); ``scheduler = "local"``: a ``LocalCluster`` of ``jobs`` single-threaded
  worker processes started for the study;
* ``jobs = 0``: in this process, one run after another (debugging; numba threads as set).
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterable
from typing import Any

# the session imports no numba: one_numba_thread() still acts before numba is loaded
from sphframe.session.session import RunSession, Status

#: steps of the warm-up run (enough to compile every loop of a step)
WARMUP_STEPS = 3
#: seconds to wait for a dask scheduler before the study is refused
CONNECT_TIMEOUT = 10.0


# ---- in the worker --------------------------------------------------------------------------
def one_numba_thread() -> None:
    """Run numba's parallel loops on one thread in this process (before or after import)."""
    if "numba" not in sys.modules:
        os.environ["NUMBA_NUM_THREADS"] = "1"
    else:  # already imported (a dask worker that ran something else): limit this thread
        import numba

        numba.set_num_threads(1)


def _pool_initializer() -> None:
    one_numba_thread()
    # Ctrl-C goes to the whole process group: the parent stops the study and ends the
    # workers; a worker must not die on its own with a traceback in the middle of a run
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def mean_neighbours(state: Any) -> float:
    """Mean number of other particles within the support radius R of each free particle."""
    import numpy as np

    nl = state.nl
    if nl is None or state.n_free == 0:
        return math.nan
    f = state.free
    x = state.particles["x"]
    lo, hi = int(nl.offsets[f.start]), int(nl.offsets[f.stop])
    counts = np.diff(nl.offsets[f.start : f.stop + 1])
    i = np.repeat(np.arange(f.start, f.stop), counts)
    j = nl.indices[lo:hi]
    d = x[j] - x[i]
    period = np.asarray(state.period, dtype=float)
    if period.size and (period > 0).any():  # minimum image along periodic axes
        p = np.where(period > 0, period, 1.0)
        d = np.where(period > 0, d - p * np.round(d / p), d)
    r2 = (d * d).sum(axis=1)
    inside = (r2 <= state.radius**2) & (i != j)
    return float(inside.sum() / state.n_free)


#: a session's status as a study row's ``outcome`` (``cancelled`` has none: it stops the study)
ROW_OUTCOME = {
    Status.DONE: "ok",
    Status.REFUSED: "refused",
    Status.UNSTABLE: "unstable",
    Status.OUTPUT_FAILED: "error",
    Status.OUT_OF_MEMORY: "error",
    Status.FAILED: "error",
}


def execute(task: dict[str, Any]) -> dict[str, Any]:
    """Run one configuration (``task["config"]``: a config dict) and return its record.

    Every run is a :class:`~sphframe.session.session.RunSession` of its own (a simulation
    built afresh from the config, its pre-run checks, no output); the first that does not end
    ``done`` decides the row. A cancelled run (Ctrl-C in this process) raises
    ``KeyboardInterrupt``: the study stops, it does not record a row.
    """
    one_numba_thread()
    from sphframe.study.errors import with_end_aliases

    started = time.perf_counter()
    rec: dict[str, Any] = {
        "outcome": "ok",
        "reason": "",
        "errors": {},
        "pid": os.getpid(),
        "host": _host(),
    }
    t0 = time.perf_counter()
    outcome = RunSession(task["config"]).execute(max_steps=task.get("warmup_steps", WARMUP_STEPS))
    if outcome.status is Status.DONE:
        assert outcome.result is not None, "a finished run has its result"
        rec["startup_s"] = outcome.result.startup_time
        rec["warmup_s"] = time.perf_counter() - t0
        walls: list[float] = []
        cpus: list[float] = []
        first = None
        for _ in range(max(1, int(task.get("repeat", 1)))):
            # a new session, so a new simulation from the config: nothing carries over
            session = RunSession(task["config"])
            outcome = session.execute()
            if outcome.status is not Status.DONE:
                break
            assert outcome.result is not None and session.simulation is not None, "it ran"
            walls.append(outcome.result.wall_time)
            cpus.append(outcome.result.cpu_time)
            if first is None:
                first = outcome.result
                rec["mean_neighbours"] = mean_neighbours(session.simulation.current_state)
        else:
            assert first is not None, "the loop ran at least once"
            rec.update(_figures(first, walls, cpus))
            rec["errors"] = with_end_aliases(first.errors, first.t)
    if outcome.status is Status.CANCELLED:
        raise KeyboardInterrupt(outcome.reason)
    if outcome.status is not Status.DONE:
        rec.update(outcome=ROW_OUTCOME[outcome.status], reason=outcome.reason)
        if outcome.step is not None:
            rec.update(
                steps=outcome.step,
                t=outcome.t,
                particles=outcome.n_particles,
                free_particles=outcome.n_free,
            )
    rec["numba_threads"] = _numba_threads()
    rec["elapsed_s"] = time.perf_counter() - started  # all of it: warm-up, repeats, errors
    return rec


def _figures(res: Any, walls: list[float], cpus: list[float]) -> dict[str, Any]:
    wall = min(walls)
    steps = max(res.steps - 1, 0)  # the first step is not in the wall time
    total = sum(res.dt_limits.values()) or 1
    return {
        "wall_s": wall,
        "wall_all_s": walls,
        # the worker's CPU seconds over the same steps: one numba thread, so the work done
        "cpu_s": min(cpus),
        "cpu_all_s": cpus,
        # deterministic counts of the whole run (its first step included)
        "pair_interactions": res.pair_interactions,
        "particle_updates": res.particle_updates,
        "steps": res.steps,
        "t": res.t,
        "particles": res.n_particles,
        "free_particles": res.n_free,
        "particle_steps_per_s": res.n_particles * steps / wall if wall > 0 else math.nan,
        "rate_evaluations": res.rate_evaluations,
        "neighbour_builds": res.neighbour_builds,
        "dt_min": res.dt_min,
        "dt_max": res.dt_max,
        "dt_limits": {
            k: v / total for k, v in sorted(res.dt_limits.items(), key=lambda kv: -kv[1])
        },
    }


def _numba_threads() -> int | None:
    if "numba" not in sys.modules:
        return None
    import numba

    return int(numba.get_num_threads())


def _host() -> str:
    import platform

    return platform.node()


# ---- in the parent --------------------------------------------------------------------------
Done = Callable[[int, dict[str, Any]], None]


def connect(scheduler: str, jobs: int, timeout: float | None = None):
    """A dask ``Client`` (and the ``LocalCluster`` it owns, or None); ``ConfigError`` when the
    scheduler cannot be reached within ``timeout`` seconds."""
    from sphframe.errors import ConfigError

    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    try:
        import distributed
    except ImportError:
        raise ConfigError(
            [f"--scheduler {scheduler}: needs dask.distributed; install sphframe[dask]"]
        ) from None
    if scheduler == "local":
        import logging

        cluster = distributed.LocalCluster(
            n_workers=max(1, jobs),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
            env={"NUMBA_NUM_THREADS": "1"},
        )
        return distributed.Client(cluster), cluster
    try:
        client = distributed.Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ConfigError(
            [
                f"--scheduler {scheduler}: cannot reach a dask scheduler there "
                f"within {timeout:g} s ({type(exc).__name__}: {exc})"
            ]
        ) from None
    return client, None


def run_pool(tasks: list[dict[str, Any]], jobs: int, done: Done) -> None:
    """Run ``tasks`` in a spawn process pool; ``done(i, record)`` as each finishes."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ex = ProcessPoolExecutor(
        max_workers=max(1, min(jobs, len(tasks))),
        mp_context=mp.get_context("spawn"),
        initializer=_pool_initializer,
    )
    try:
        futures = {ex.submit(execute, t): i for i, t in enumerate(tasks)}
        for fut in as_completed(futures):
            done(futures[fut], _record_of(fut))
    except BaseException:
        _kill_pool(ex)
        raise
    ex.shutdown(wait=True)


def _kill_pool(ex: Any) -> None:
    """Cancel what has not started and end the workers now (a run can take minutes)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())  # no public way before 3.14
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass


def run_dask(tasks: list[dict[str, Any]], client: Any, done: Done) -> None:
    """Run ``tasks`` on a dask cluster; ``done(i, record)`` as each finishes."""
    from distributed import as_completed

    futures = client.map(execute, tasks, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in as_completed(futures):
            done(index[fut.key], _record_of(fut))
    except BaseException:
        client.cancel(futures)
        raise


def run_inline(tasks: Iterable[dict[str, Any]], done: Done) -> None:
    for i, t in enumerate(tasks):
        done(i, execute(t))


def _record_of(fut: Any) -> dict[str, Any]:
    """The record of a finished future; a worker that died is a failed row, not a crash."""
    try:
        return fut.result()
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - BrokenProcessPool, a killed dask worker
        return {
            "outcome": "error",
            "reason": f"worker failed: {type(exc).__name__}: {exc}",
            "errors": {},
        }
