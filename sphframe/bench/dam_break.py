r"""``sphframe bench dam_break``: particle-steps per second of the dam break, and start-up time.

Throughput = (fluid + wall particles) x steps / wall seconds, over ``--steps`` steps taken after
the first one (which compiles or loads numba's cache). The composition is the scene's default
(continuity, Tait, momentum with fused artificial viscosity, delta-SPH, Adami walls, kick-drift-
kick, adaptive dt, cell list with a Verlet skin) with the kernel that PySPH's ``dam_break_2d``
example uses, the Wendland C2 function (PySPH's ``WendlandQuintic``) at h = 1.3 dx, so that
the two can be compared at equal particle count and h/dx. ``--sizes`` are target total particle
counts; the column resolution ``n`` (particles across the column) is chosen to approach them.

``--set PATH=VALUE`` (repeatable, as ``sphframe run`` takes it) changes every configuration
the bench builds, e.g. ``--set neighbour_search.reorder=1`` to time the re-sorted particle
order against the default (one command per side, so that an A/B tool can interleave them).

``--add-equation KIND`` (repeatable) also times, at each size and in the same session, the
scene's equations plus that one (for example the ``passive_scalar`` of examples/sphframe-scalar),
and the table says how many pair passes each makes.

Start-up is measured in a fresh Python process (import, config, particles, neighbour list,
first step) with the warm numba cache that the throughput runs leave behind.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from typing import Any

from sphframe.bench import _table

DEFAULT_SIZES = [10**4, 10**5]
#: the largest column resolution the scene takes (about 2.3e7 particles)
MAX_N = 4000
KERNEL = {"kind": "wendland_c2", "h_factor": 1.3}
#: the ``--set PATH=VALUE`` items of this bench run, applied to every configuration it builds
#: (the throughput runs, the fresh start-up and memory processes, the particle counts)
SETS: list[str] = []


def _config(n: int, T_end: float = 50.0, add: tuple[str, ...] = (), dim: int = 2) -> dict:
    scene = {"kind": "dam_break", "n": n, "T_end": T_end}
    if dim != 2:
        scene["dim"] = dim  # 3D: the scene's default depth w = a/2, walls across it
    cfg: dict[str, Any] = {"scene": scene, "kernel": dict(KERNEL)}
    if add:  # the scene's default equations plus these (with their default parameters)
        from sphframe.config.pipeline import defaults_for

        eqs = defaults_for("dam_break", cfg["scene"])["equations"]
        cfg["equations"] = [*eqs, *({"kind": k} for k in add)]
    if SETS:
        from sphframe.config.pipeline import apply_overrides

        apply_overrides(cfg, list(SETS))
    return cfg


def pair_passes(sim) -> int:
    """Generated pair loops per rate evaluation (one per fused group of pair terms)."""

    return len(sim.fused_loops)


def particles_for(n: int, dim: int = 2) -> int:
    from sphframe.solver.simulation import Simulation

    sim = Simulation.from_config(_config(n, dim=dim))
    return sim.scene.build(sim.build_context()).n


def resolution_for(target: int, dim: int = 2) -> int:
    """The column resolution n whose particle count is closest to ``target``: the count grows
    about as n^dim (the walls as n^(dim-1)), so n is found by a few power-law steps from a
    small tank, then the neighbours of the estimate are compared (no tank far larger than the
    target is ever built)."""
    counts: dict[int, int] = {}

    def count(k: int) -> int:
        if k not in counts:
            counts[k] = particles_for(k, dim)
        return counts[k]

    n = 16
    for _ in range(6):
        m = max(4, min(MAX_N, int(round(n * (target / count(n)) ** (1.0 / dim)))))
        if m == n:
            break
        n = m
    for k in (n - 1, n + 1):
        if 4 <= k <= MAX_N:
            count(k)
    return min(counts, key=lambda k: abs(counts[k] - target))


_STARTUP = """
import json, time
t0 = time.perf_counter()
from sphframe import Simulation
sim = Simulation.from_config({cfg})
sim.setup()
t1 = time.perf_counter()
sim.step()
t2 = time.perf_counter()
print(json.dumps({{"setup": t1 - t0, "first_step": t2 - t1}}))
"""

_MEMORY = """
import json, os
from sphframe import Simulation
page = os.sysconf("SC_PAGE_SIZE")
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * page
small = Simulation.from_config({small})  # loads the compiled code: the baseline
small.setup(); small.step()
base = rss()
sim = Simulation.from_config({cfg})
sim.setup()
peak = rss()
for _ in range(4):
    sim.step()
    peak = max(peak, rss())
print(json.dumps({{"rss_base": base, "rss_peak": peak}}))
"""


def _fresh(script: str, **cfgs) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", script.format(**{k: repr(v) for k, v in cfgs.items()})],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def startup_time(n: int, add: tuple[str, ...] = (), dim: int = 2) -> dict:
    """Start-up in a fresh process with a warm cache: import, setup and first step."""
    return _fresh(_STARTUP, cfg=_config(n, add=add, dim=dim))


def peak_memory(n: int, add: tuple[str, ...] = (), dim: int = 2) -> float:
    """Bytes: the largest resident set of a fresh process after setup and after each of four
    steps, less that of the same process after a tiny run of the composition has loaded its
    compiled code (``/proc/self/statm``; 0 where it cannot be read)."""
    if not os.path.exists("/proc/self/statm"):
        return 0.0
    m = _fresh(_MEMORY, cfg=_config(n, add=add, dim=dim), small=_config(8, add=add, dim=dim))
    return float(m["rss_peak"] - m["rss_base"])


#: the parts of a step in the breakdown, from ``SolverState.timings``
PARTS = (
    ("neighbour build", ("neighbours",)),
    ("pair loops", ("rates",)),
    ("integrator", ("integrator",)),
    ("time step", ("time step",)),
    ("guard", ("StabilityGuard",)),
    ("output", ("OutputWriter",)),
)


#: untimed steps before the timed ones: the first compiles or loads the cache, and the next
#: ones still ran 15 to 70 % slower than the steps after them (buffers and caches warming)
WARMUP_STEPS = 5
#: blocks the timed steps are cut into to see whether the machine held still
BLOCKS = 5
#: a spread of the blocks' step time beyond this (or one thread faster than several) marks the
#: figures as taken on a machine that did not hold still
UNSTEADY = 0.25


def _timed(sim, steps: int, threads: int | None) -> tuple[float, float, dict, float]:
    """(wall seconds, simulated T advanced, timings, spread) of ``steps`` steps at ``threads``.

    ``spread``: the steps are timed in :data:`BLOCKS` blocks; for each, the time per step less
    its neighbour rebuilds (which fall on some blocks and not others); the spread is (largest -
    smallest) / median of those, :func:`block_spread`. The work per step changes little over a
    bench's steps, so a large spread is the machine, not the run."""
    import numba

    before = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]  # set at run time
    st = sim.state
    for loop in sim.fused_loops:  # their lists depend on the threads: derived before the clock
        loop.prepare(st)
    st.timings.clear()
    t_sim0 = st.t
    nblocks = max(1, min(BLOCKS, steps))
    per_step: list[float] = []
    t0 = time.perf_counter()
    try:
        for b in range(nblocks):
            k = steps * (b + 1) // nblocks - steps * b // nblocks
            tb, nb = time.perf_counter(), st.timings.get("neighbours", 0.0)
            for _ in range(k):
                sim.step()
            work = time.perf_counter() - tb - (st.timings.get("neighbours", 0.0) - nb)
            per_step.append(work / max(k, 1))
    finally:
        numba.set_num_threads(before)
    wall = time.perf_counter() - t0
    T = (st.t - t_sim0) / sim.scene.time_unit  # t sqrt(2g/a)
    return wall, T, dict(st.timings), block_spread(per_step)


def block_spread(per_step: list[float]) -> float:
    """(largest - smallest) / median of the blocks' times per step; 0 for fewer than two."""
    if len(per_step) < 2:
        return 0.0
    mid = statistics.median(per_step)
    return (max(per_step) - min(per_step)) / mid if mid > 0 else 0.0


def steadiness_note(rows: list[dict], threads: int) -> str | None:
    """The warning for a table whose timings the machine disturbed, or None: a block spread
    beyond :data:`UNSTEADY`, or, with several threads, one thread faster than them."""
    what = []
    for r in rows:
        why = []
        if r["spread"] > UNSTEADY:
            why.append(f"the step time moved by {100 * r['spread']:.0f} % within a run")
        if threads > 1 and r["scaling"] < 1.0:
            why.append(f"one thread ran faster than {threads}")
        if why:
            what.append(f"at {r['particles']:,} particles " + " and ".join(why))
    if not what:
        return None
    return (
        "unsteady machine: "
        + "; ".join(what)
        + ". Something else is using the cores, so these figures are not fit to compare; "
        "rerun on an idle machine"
    )


def _front_error(n: int, dim: int) -> float:
    """The front RMS against Martin & Moyce of a full run to T = 3 at this resolution."""
    from sphframe.solver.simulation import Simulation

    cfg = _config(n, T_end=3.0, dim=dim)
    return float(Simulation.from_config(cfg).run().errors["front_rms"])


def main(args: argparse.Namespace) -> int:
    from sphframe.config.pipeline import resolve_data

    SETS[:] = list(getattr(args, "overrides", None) or [])
    try:
        resolve_data(_config(8))  # a bad --set is refused (exit 2) before anything is timed
        return _main(args)
    finally:
        SETS.clear()


def _main(args: argparse.Namespace) -> int:
    import numba

    from sphframe.solver.simulation import Simulation

    sizes = args.sizes or DEFAULT_SIZES
    steps = getattr(args, "steps", None) or 200
    dim = getattr(args, "dim", None) or 2
    front = bool(getattr(args, "front", False))
    threads = (
        numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]  # set at run time
        if args.threads is None
        else args.threads
    )
    C = _table.Column
    report = _table.Report("dam_break", as_json=bool(getattr(args, "json", False)))
    label3 = " 3D (depth a/2, walls across it)" if dim == 3 else ""
    t = report.add(
        _table.BenchTable(
            "throughput",
            f"dam break{label3}: particle-steps per second (wendland_c2, h = 1.3 dx, scene "
            "defaults otherwise)",
            [
                C("n", "n (column)"),
                C("equations", "equations", "left"),
                C("particles", "particles"),
                C("fluid", "fluid"),
                C("s_per_step", f"ms/step ({threads} thr)", unit="s"),
                C("particle_steps_per_s", "particle-steps/s", unit="1/s"),
                C("s_per_step_1_thread", "ms/step (1 thr)", unit="s"),
                C("scaling", "scaling"),
                C("spread", "spread"),
                C("startup_s", "start-up (s)", unit="s"),
            ],
            caption=(
                f"{steps} steps after {WARMUP_STEPS} untimed ones (the first compiles or loads "
                "the cache); "
                "scaling = 1-thread / multi-thread time; spread = (largest - smallest) / "
                f"median step time of {BLOCKS} blocks of either run, neighbour rebuilds left out "
                f"(over {100 * UNSTEADY:.0f} %: the machine did not hold still); start-up in a "
                "fresh process with a warm cache: import, setup and first step"
            ),
        )
    )
    sol = report.add(
        _table.BenchTable(
            "solution",
            "time to solution and memory",
            [
                C("n", "n (column)"),
                C("equations", "equations", "left"),
                C("pair_passes", "pair passes"),
                C("steps_per_T", "steps/T"),
                C("wall_s_per_T", "wall s/T", unit="s"),
                C("front_rms", "front RMS"),
                C("peak_bytes", "peak MB", unit="B"),
                C("bytes_per_particle", "B/particle", unit="B"),
            ],
            caption=(
                "steps/T over the timed steps, from the start of the collapse (dt follows "
                "c0 + |v|max, so later steps are a little shorter); wall s/T = ms/step x "
                "steps/T; front RMS (--front): a full run to T = 3 against Martin & Moyce; "
                "peak MB: resident memory of a fresh process over setup and four steps, "
                "less that with the compiled code loaded; pair passes: generated pair loops "
                "per rate evaluation"
            ),
        )
    )
    parts = report.add(
        _table.BenchTable(
            "parts",
            "share of the step (multi-threaded run)",
            [
                C("n", "n (column)"),
                C("equations", "equations", "left"),
                *(C(_key(name), name) for name, _ in PARTS),
                C("other", "other"),
            ],
        )
    )
    add = tuple(getattr(args, "add_equations", None) or ())
    if add:
        from sphframe import registry

        for kind in add:
            registry.get("equations", kind)  # an unknown kind: PluginError, reported by the CLI
    variants = [()] + ([add] if add else [])
    for target, extra in ((t, e) for t in sizes for e in variants):
        n = resolution_for(target, dim)
        sim = Simulation.from_config(_config(n, add=extra, dim=dim))
        sim.setup()
        for _ in range(WARMUP_STEPS):  # the first compiles or loads the cache
            sim.step()
        wall, T, timings, spread = _timed(sim, steps, threads)
        wall1, _, _, spread1 = _timed(sim, max(steps // 4, 5), 1)
        wall1 *= steps / max(steps // 4, 5)
        st = sim.state
        assert st is not None, "set up above"
        su = startup_time(n, extra, dim)
        label = "defaults" + "".join(f" + {k}" for k in extra)
        ms_step = 1e3 * wall / steps
        steps_per_T = steps / T if T > 0 else float("nan")
        peak = peak_memory(n, extra, dim)
        err = _front_error(n, dim) if front and not extra else float("nan")
        startup = su["setup"] + su["first_step"]
        t.add_row(
            {
                "n": n,
                "equations": label,
                "particles": st.particles.n,
                "fluid": st.n_free,
                "s_per_step": wall / steps,
                "particle_steps_per_s": st.particles.n * steps / wall,
                "s_per_step_1_thread": wall1 / steps,
                "scaling": wall1 / wall,
                "spread": max(spread, spread1),
                "startup_s": startup,
            },
            [
                str(n),
                label,
                f"{st.particles.n:,}",
                f"{st.n_free:,}",
                f"{ms_step:.2f}",
                _table.rate(st.particles.n * steps / wall),
                f"{1e3 * wall1 / steps:.2f}",
                f"{wall1 / wall:.2f}x",
                f"{100 * max(spread, spread1):.0f} %",
                f"{startup:.2f}",
            ],
        )
        sol.add_row(
            {
                "n": n,
                "equations": label,
                "pair_passes": pair_passes(sim),
                "steps_per_T": steps_per_T,
                "wall_s_per_T": ms_step * steps_per_T / 1e3,
                "front_rms": err,
                "peak_bytes": peak,
                "bytes_per_particle": peak / st.particles.n,
            },
            [
                str(n),
                label,
                str(pair_passes(sim)),
                f"{steps_per_T:,.0f}",
                f"{ms_step * steps_per_T / 1e3:.2f}",
                "-" if err != err else f"{100 * err:.1f} %",
                f"{peak / 1e6:,.0f}",
                f"{peak / st.particles.n:,.0f}",
            ],
        )
        shares = [sum(timings.get(k, 0.0) for k in keys) / wall for _, keys in PARTS]
        other = max(0.0, 1 - sum(shares))
        parts.add_row(
            {
                "n": n,
                "equations": label,
                **{_key(name): v for (name, _), v in zip(PARTS, shares, strict=True)},
                "other": other,
            },
            [
                str(n),
                label,
                *(f"{100 * v:.1f} %" for v in shares),
                f"{100 * other:.1f} %",
            ],
        )
    note = steadiness_note(t.rows, threads)
    if note:
        report.notes.append(note)
    report.emit()
    return 0


def _key(name: str) -> str:
    """A part's JSON key (``"neighbour build"`` -> ``"neighbour_build"``): a share of the
    step's wall time, 0 to 1."""
    return name.replace(" ", "_")
