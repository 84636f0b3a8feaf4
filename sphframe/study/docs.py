"""The studies behind ``docs/studies.md``: one command makes the page, its tables and figures.

::

    python -m sphframe.study.docs                 # writes docs/studies.md, docs/figures/study_*.png
    python -m sphframe.study.docs --jobs 2 --repeat 3 --out docs

For each of the five first-party scenes it sweeps every installed kernel that has the scene's
dimension over three or more resolutions (coarse ones, and end times shortened where the scene
allows, so that the whole page takes minutes on a 2-core machine); for diffusion it also
sweeps the explicit and implicit integrators over the time step. The run data go to
``OUT/studies/NAME/`` (study.csv, study.json and the run cache, so a second invocation only
runs what changed), the figures to ``OUT/figures/``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sphframe.study.plots import convergence, families, fitted_order, number, work_precision
from sphframe.study.records import COSTS, StudyTable
from sphframe.study.run import run_study

TARGET = 0.01  # "reaches 1 % error"
#: runs within this factor of the cheapest one's cost are named beside it (the spread of
#: equal-work runs in CPU time is well below it; in wall time on a shared machine it is not)
CLOSE = 1.2
TITLES = {
    "diffusion": "Diffusion",
    "taylor_green": "Taylor–Green vortex",
    "poiseuille": "Poiseuille flow",
    "hydrostatic": "Hydrostatic column",
    "dam_break": "Dam break",
}


@dataclass
class DocStudy:
    name: str
    scene: str
    overrides: list[str]
    sweeps: dict[str, list[Any]]
    shortened: str  # what the page says about the sizes and end time
    kernels: bool = True  # sweep the kernels (filled in from the registry)
    remark: str = ""  # what explains the numbers (no numbers: those come from the runs)
    extra: dict[str, Any] = field(default_factory=dict)


def kernels_for(dim: int) -> list[str]:
    """Every usable kernel with a form in ``dim`` dimensions (``Kernel.dimensions``)."""
    from sphframe import registry

    return [
        k
        for k in registry.available("kernels")
        if dim in getattr(registry.get("kernels", k), "dimensions", (1, 2, 3))
    ]


def studies() -> list[DocStudy]:
    return [
        DocStudy(
            "diffusion",
            "diffusion",
            ["scene.t_end=0.1", "scene.steady_tol=0"],
            {"scene.n": [10, 20, 30, 40]},
            "t_end = 0.1 s instead of the run to steady state (about 0.46 s); forward "
            "Euler with the scene's fixed dt = 1e-5 s (10,000 steps at every resolution)",
        ),
        DocStudy(
            "diffusion_integrators",
            "diffusion",
            ["scene.t_end=0.1", "scene.steady_tol=0", "scene.n=20"],
            {
                "integrator.kind": ["euler", "backward_euler", "crank_nicolson"],
                "time_step.dt": [1e-5, 1e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2],
            },
            "n = 20, t_end = 0.1 s, cubic spline; the time step swept from 1e-5 to 1e-2 s",
            kernels=False,
            remark="at n = 20 the spatial error is the floor that every small enough time "
            "step reaches, so the orders fitted in dt over the whole range are near "
            "zero; the time-step error shows at the largest steps only, and forward "
            "Euler is unstable past its stability limit (the unstable rows below)",
        ),
        DocStudy(
            "taylor_green",
            "taylor_green",
            ["scene.t_end=0.25"],
            {"scene.n": [16, 24, 32, 48]},
            "t_end = 0.25 s instead of 0.5 s; 16 x 16 to 48 x 48 particles (the "
            "validation uses 50 x 50)",
        ),
        DocStudy(
            "poiseuille",
            "poiseuille",
            ["scene.t_end=0.5"],
            {"scene.n": [10, 15, 20, 30]},
            "t_end = 0.5 s instead of 1 s (the flow is within 0.1 % of u_max of steady "
            "by then); 10 to 30 particles across the channel",
        ),
        DocStudy(
            "hydrostatic",
            "hydrostatic",
            ["scene.t_end=0.5"],
            {"scene.n": [20, 30, 40]},
            "t_end = 0.5 s instead of 1 s (four acoustic periods); 20 to 40 particles "
            "over the height",
        ),
        DocStudy(
            "dam_break",
            "dam_break",
            ["scene.T_end=3"],
            {"scene.n": [10, 15, 25]},
            "T_end = 3 instead of 3.5 (front_rms uses the measurements at T <= 3 either "
            "way); a/dx = 10 to 25 (the default is 25)",
            remark="the simulated front runs ahead of Martin & Moyce's, more so as dx "
            "falls: the SPH column starts moving at once, the experiment's was "
            "released by a gate (docs/validation.md)",
        ),
    ]


# ---- reading a study ------------------------------------------------------------------------
def below(table: StudyTable, target: float) -> list[dict[str, Any]]:
    """The finished runs with a cost whose error is at most ``target``."""
    return [
        r
        for r in table.ok
        if _finite(r.get("error")) and r["error"] <= target and _finite(table.cost_of(r))
    ]


def tied(table: StudyTable, target: float) -> list[dict[str, Any]]:
    """The runs reaching ``target`` that cost at most :data:`CLOSE` times the cheapest such
    run, cheapest first. On a measured axis (CPU or wall time) the clock does not rank these:
    equal-work runs spread by about as much. On the pair count (exact) only the cheapest."""
    ok = below(table, target)
    if not ok:
        return []
    ok.sort(key=table.cost_of)
    if table.cost == "pairs":
        return ok[:1]
    limit = CLOSE * table.cost_of(ok[0])
    return [r for r in ok if table.cost_of(r) <= limit]


def fastest_below(table: StudyTable, target: float) -> dict[str, Any] | None:
    """The pick "fastest to ``target``": of the runs the clock does not separate
    (:func:`tied`), the one with the smallest error (deterministic: a second regeneration of
    the page, with other timings, picks the same run unless the tie set itself changes); on
    the pair count, the cheapest run."""
    ties = tied(table, target)
    return min(ties, key=lambda r: (r["error"], table.cost_of(r))) if ties else None


def smallest(table: StudyTable) -> dict[str, Any] | None:
    ok = [r for r in table.ok if _finite(r.get("error"))]
    return min(ok, key=lambda r: r["error"]) if ok else None


def orders(table: StudyTable) -> dict[str, float]:
    along = table.resolution
    out: dict[str, float] = {}
    if along is None:
        return out
    for name, runs in families(table, along).items():
        out[name] = fitted_order(
            [number(r["settings"][along]) for r in runs], [r["error"] for r in runs]
        )
    return out


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def _pct(v: Any) -> str:
    if not _finite(v):
        return "–"
    return f"{100 * v:.3g} %"


def _wall(v: Any) -> str:
    if not _finite(v):
        return "–"
    return f"{v:.3g} s" if v >= 0.01 else f"{v * 1e3:.3g} ms"


def _count(v: Any) -> str:
    return f"{v:.3g}" if _finite(v) else "–"


def _cost(table: StudyTable, rec: dict[str, Any]) -> str:
    """The run's cost on the table's axis, with its unit (``1.2 s CPU``, ``3.4e+07 pairs``)."""
    v = table.cost_of(rec)
    if table.cost == "pairs":
        return f"{_count(v)} pair interactions"
    return f"{_wall(v)} {COSTS[table.cost][2]}"


def _composition(table: StudyTable, rec: dict[str, Any]) -> str:
    base = table.meta["base_config"]
    kernel = rec["settings"].get("kernel.kind", base.get("kernel", {}).get("kind"))
    integ = rec["settings"].get("integrator.kind", base.get("integrator", {}).get("kind"))
    bits = [f"`{kernel}`", f"`{integ}`"]
    if "scene.n" in rec["settings"]:
        bits.append(f"n = {rec['settings']['scene.n']}")
    if "time_step.dt" in rec["settings"]:
        bits.append(f"dt = {rec['settings']['time_step.dt']} s")
    return ", ".join(bits)


def run_table(table: StudyTable) -> list[str]:
    cols = [*table.sweeps]
    head = [
        "run",
        *(c.removeprefix("scene.") for c in cols),
        "particles",
        "steps",
        f"error `{table.error_name}`",
        "wall",
        "CPU",
        "pair interactions",
        "particle updates",
        "particle-steps/s",
        "outcome",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in table:
        why = r["outcome"]
        if why != "ok":
            why = f"{why}: {' '.join(str(r.get('reason', '')).split())[:90]}"
        pss = r.get("particle_steps_per_s")
        lines.append(
            "| "
            + " | ".join(
                [
                    str(r["run"]),
                    *(f"`{r['settings'][c]}`" for c in cols),
                    f"{r['particles']:,}" if _finite(r.get("particles")) else "–",
                    f"{r['steps']:,}" if _finite(r.get("steps")) else "–",
                    _pct(r.get("error")),
                    _wall(r.get("wall_s")),
                    _wall(r.get("cpu_s")),
                    _count(r.get("pair_interactions")),
                    _count(r.get("particle_updates")),
                    f"{pss:.3g}" if _finite(pss) else "–",
                    why.replace("|", "/"),
                ]
            )
            + " |"
        )
    return lines


# ---- the page -------------------------------------------------------------------------------
def page(
    results: list[tuple[DocStudy, StudyTable]],
    command: str,
    elapsed: float,
    figdir: str,
    jobs: int = 2,
) -> str:
    env = results[0][1].meta if results else {}
    cost = results[0][1].cost if results else "cpu"
    m = env.get("machine", {})
    total = sum(len(t) for _, t in results)
    cached = sum(1 for _, t in results for r in t if r.get("cached"))
    work = sum(r.get("elapsed_s") or 0.0 for _, t in results for r in t)
    v = env.get("versions", {})
    out = [
        "# Studies: error against run time",
        "",
        "<!-- generated by `" + command + "`; edit sphframe/study/docs.py, not this file -->",
        "",
        "Which kernel, resolution and integrator buy accuracy fastest? Each scene below was run "
        "over a grid of settings with `sphframe study` (the Python API, "
        "`sphframe.study.run_study`). Every run reports the scene's errors against its "
        "reference and three costs of its stepping, compilation excluded: the wall time and "
        "the CPU time of its worker process (each the minimum of "
        f"{env.get('protocol', {}).get('repeat', 1)} timed runs after a warm-up, each in a "
        "worker process with one numba thread), and deterministic work counts (pair "
        "interactions evaluated: the listed pairs of every pair loop summed over its calls; "
        "particle updates: free particles times steps). The plotted error is each scene's "
        "primary error (`sphframe.study.errors`).",
        "",
        f"**Cost axis: {COSTS[cost][1]}** (`--cost {cost}`). The work-precision figures and "
        'the "fastest to 1 %" picks use it. '
        + (
            "CPU time is what the run itself consumed: other jobs on a shared machine stretch "
            "its wall time far more than its CPU time, but they still move it (shared caches, "
            "memory bandwidth, the host's own load under a virtual machine), so runs within "
            "20 % of the cheapest one's cost are a tie: the pick is the most accurate of "
            "them and the others are listed beside it (docs/performance.md measures how much "
            "two regenerations of this page differ). The pair-interaction count is the same on "
            "every machine (`--cost pairs`) but blind to how much a pair costs, and to an "
            "implicit integrator's sparse solves."
            if cost == "cpu"
            else ""
        ),
        "",
        f"**Reproduce.** The {total} runs took {work / 60:.1f} minutes of worker time in all "
        f"(warm-ups and repeats included), so about {work / 60 / jobs:.0f} minutes from "
        f"scratch with {jobs} workers on the machine below; the run cache makes a second "
        f"invocation redraw only (this one read {cached} of {total} runs from it and took "
        f"{elapsed / 60:.1f} minutes):",
        "",
        "```",
        command,
        "```",
        "",
        "The data behind each section (one row per run, every error the scene reports, the "
        "resolved base config and versions) are in `studies/NAME/study.csv` and "
        "`study.json` beside this page.",
        "",
        f"Machine: {m.get('cpu_count', '?')} cores ({m.get('processor') or m.get('machine', '')}"
        f", {m.get('platform', '')}), shared with other jobs while this ran, so wall times "
        "vary by tens of percent between repeats; read them as ratios. Versions: "
        + ", ".join(f"{k} {val}" for k, val in v.items() if val)
        + ".",
        "",
        "**Sizes.** To keep the page to minutes the resolutions are coarse and end times "
        "shortened where the scene allows; each section says how. A kernel is swept by its "
        "`kind`, with that kernel's default `h_factor` (cubic spline, Liu's quartic and "
        "Wendland C2: 1.3; quintic spline: 1.0; Lucy's quartic: 2.6, its support being h), "
        "except where the scene sets its own for its default kernel (diffusion: cubic spline "
        "with 1.25).",
        "",
        "## Summary",
        "",
        f"| scene | error | fastest to 1 % ({COSTS[cost][2]}) "
        "| fitted order of the error in n, per kernel |",
        "|---|---|---|---|",
    ]
    for st, t in results:
        if st.name == "diffusion_integrators":
            continue
        best = fastest_below(t, TARGET)
        if best is not None:
            fast = f"{_composition(t, best)}: {_pct(best['error'])} in {_cost(t, best)}"
        else:
            s = smallest(t)
            fast = (
                "none reaches 1 %; smallest " + f"{_pct(s['error'])} ({_composition(t, s)})"
                if s
                else "no run finished"
            )
        od = ", ".join(f"{k} {p:.2f}" for k, p in orders(t).items() if math.isfinite(p))
        out.append(f"| {st.scene} | `{t.error_name}` | {fast} | {od} |")
    out.append("")
    for st, t in results:
        out += section(st, t, figdir)
    return "\n".join(out) + "\n"


def section(st: DocStudy, t: StudyTable, figdir: str) -> list[str]:
    title = (
        "Diffusion: explicit and implicit integrators"
        if st.name == "diffusion_integrators"
        else TITLES.get(st.scene, st.scene)
    )
    sweeps = " ".join(
        f"--sweep {p}={','.join(map(str, v))}" for p, v in t.meta["grid"]["sweeps"].items()
    )
    sets = " ".join(f"--set {o}" for o in st.overrides)
    out = [
        f"## {title}",
        "",
        f"**Settings.** {st.shortened}. Equivalent command: "
        f"`sphframe study {st.scene} {sets} {sweeps}`.",
        "",
    ]
    out.append(_sentence(st, t))
    out.append("")
    od = orders(t)
    if st.name != "diffusion_integrators" and od:
        out.append(
            "Fitted order p (least squares of log error on log n; error ~ n^-p): "
            + ", ".join(f"{k} **{p:.2f}**" if math.isfinite(p) else f"{k} –" for k, p in od.items())
            + "."
        )
        out.append("")
    if any(math.isfinite(p) and p < 0 for p in od.values()):
        out.append(
            "A negative order means that the error against the reference grows as the "
            "spacing falls: what is left is the model's error, not the discretisation's"
            + (f" ({st.remark})" if st.remark else "")
            + "."
        )
        out.append("")
    elif st.remark:
        out += [st.remark[0].upper() + st.remark[1:] + ".", ""]
    if st.name == "diffusion_integrators":
        out += _equal_error(t)
    else:
        out += estimate_lines(t)
    out += run_table(t)
    out += [
        "",
        f"![work-precision, {st.name}]({figdir}/study_{st.name}_work_precision.png)",
        f"![convergence, {st.name}]({figdir}/study_{st.name}_convergence.png)",
        "",
    ]
    left = [r for r in t if r["outcome"] != "ok"]
    if left:
        out.append(
            f"Left out of the figures: {len(left)} run(s), "
            + "; ".join(f"{t.label(r)} ({r['outcome']})" for r in left)
            + "."
        )
        out.append("")
    return out


def _sentence(st: DocStudy, t: StudyTable) -> str:
    best = fastest_below(t, TARGET)
    if best is not None:
        close = [r for r in tied(t, TARGET) if r is not best]
        tail = ""
        if close:  # closer than the spread of equal-work runs: not a ranking
            tail = (
                f" It is the most accurate of the runs within {100 * (CLOSE - 1):.0f} % of "
                "the cheapest one's cost, which the clock does not rank; the others: "
                + "; ".join(
                    f"{_composition(t, r)} ({_pct(r['error'])}, {_cost(t, r)})" for r in close
                )
                + "."
            )
        return (
            f"**Fastest to 1 %:** {_composition(t, best)} reaches "
            f"{_pct(best['error'])} in {_cost(t, best)} of stepping.{tail}"
        )
    s = smallest(t)
    if s is None:
        return "**No run finished.**"
    return (
        f"**No combination reaches 1 %** ({t.error_name}); the smallest error, "
        f"{_pct(s['error'])}, comes from {_composition(t, s)} in {_cost(t, s)}."
    )


def estimate_lines(t: StudyTable) -> list[str]:
    """The Richardson estimate of the plotted error per family, beside its true value: the
    plotted error is against a reference, so its own true value is 0 and the finest run's
    true error is the error itself (how well the estimate would do without the reference)."""
    from sphframe.study.richardson import Richardson, estimates

    if t.resolution is None or t.error_name is None:
        return []
    found = estimates(t, t.error_name)
    if not found:
        return []
    lines = [
        f"Richardson estimate of `{t.error_name}` from the finest three resolutions (what "
        "`--estimate` reports for a case without a reference), against the finest run's "
        "actual error; flagged when oscillatory, divergent, or when the order of the finest "
        "three and of the next three differ by more than a factor 1.5. The estimate sees "
        "only the part of the error that vanishes as n grows: the *limit* column is where "
        "the error itself extrapolates to. Where that limit is not small against the "
        "actual error, most of the error does not go away with resolution at the fixed "
        "h/dx, time step and model of these runs (SPH's discretisation error at fixed h/dx, "
        "a model error against an experiment), and no resolution study can see it:",
        "",
        "| family | order p (finest three; next) | est. error of the finest | actual | "
        "est. / actual | limit | GCI | flag |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for fam, est in found.items():
        if not isinstance(est, Richardson):
            lines.append(f"| {fam} | – | – | – | – | – | – | {est} |")
            continue
        actual = abs(est.values[0])
        ratio = est.error / actual if actual > 0 and _finite(est.error) else math.nan
        orders = "; ".join(f"{o:.2f}" for o in est.orders)
        flag = est.flag
        if not flag and _finite(est.extrapolated) and abs(est.extrapolated) > est.error:
            flag = f"limit {_pct(est.extrapolated)}: most of the error does not vanish with n"
        lines.append(
            f"| {fam} | {orders} | {_pct(est.error)} | {_pct(actual)} | "
            + (f"{ratio:.2f}" if _finite(ratio) else "–")
            + f" | {_pct(est.extrapolated)} | {_pct(est.gci_abs)} | "
            + f"{(flag or '–').replace('|', '/')} |"
        )
    return [*lines, ""]


def _equal_error(t: StudyTable) -> list[str]:
    """The integrators compared at an error every one of them reaches."""
    best: dict[str, float] = {}
    for r in t.ok:
        k = r["settings"]["integrator.kind"]
        if _finite(r.get("error")):
            best[k] = min(best.get(k, math.inf), r["error"])
    if not best:
        return []
    level = 1.05 * max(best.values())
    lines = [
        f"At equal error (the fastest run of each integrator within {_pct(level)}, an "
        "error every integrator reaches):",
        "",
        "| integrator | dt | steps | error | wall | CPU |",
        "|---|---|---|---|---|---|",
    ]
    for k in best:
        runs = [
            r
            for r in t.ok
            if r["settings"]["integrator.kind"] == k
            and _finite(r.get("error"))
            and r["error"] <= level
        ]
        r = min(runs, key=t.cost_of)
        lines.append(
            f"| `{k}` | {r['settings']['time_step.dt']} s | {r['steps']:,} | "
            f"{_pct(r['error'])} | {_wall(r['wall_s'])} | {_wall(r.get('cpu_s'))} |"
        )
    return [*lines, ""]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m sphframe.study.docs",
        description="Run the studies of docs/studies.md and write it.",
    )
    ap.add_argument("--out", default="docs", help="the docs folder (default docs)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per configuration")
    ap.add_argument(
        "--only",
        action="append",
        default=None,
        metavar="NAME",
        help="only this study (repeatable; the page then has only these)",
    )
    ap.add_argument("--force", action="store_true", help="rerun cached runs")
    ap.add_argument(
        "--cost",
        default="cpu",
        choices=tuple(COSTS),
        help="the cost axis of the figures and the picks (default cpu)",
    )
    args = ap.parse_args(argv)
    docs = Path(args.out)
    figs = docs / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    command = (
        "python -m sphframe.study.docs"
        + (f" --out {args.out}" if args.out != "docs" else "")
        + (f" --cost {args.cost}" if args.cost != "cpu" else "")
    )
    t0 = time.perf_counter()
    results = []
    for st in studies():
        if args.only and st.name not in args.only:
            continue
        sweeps = dict(st.sweeps)
        if st.kernels:
            from sphframe.config.pipeline import resolve_config

            dim = resolve_config(st.scene, st.overrides).scene.dim
            sweeps = {"kernel.kind": kernels_for(dim), **sweeps}
        print(f"== {st.name}: {' x '.join(str(len(v)) for v in sweeps.values())} runs", flush=True)
        table = run_study(
            st.scene,
            sweeps,
            overrides=st.overrides,
            out=docs / "studies" / st.name,
            jobs=args.jobs,
            repeat=args.repeat,
            force=args.force,
            figures=False,
            command=command,
            cost=args.cost,
        )
        work_precision(
            table, figs / f"study_{st.name}_work_precision.png", title=f"work-precision: {st.name}"
        )
        convergence(
            table, figs / f"study_{st.name}_convergence.png", title=f"convergence: {st.name}"
        )
        results.append((st, table))
    elapsed = time.perf_counter() - t0
    text = page(results, command, elapsed, "figures", jobs=max(1, args.jobs))
    dest = docs / "studies.md"
    tmp = dest.with_name(".studies.md.tmp")
    tmp.write_text(text)
    tmp.replace(dest)
    print(f"wrote {dest} in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
