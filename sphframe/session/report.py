"""The end-of-run report: the table ``sphframe run`` prints and the terminal UI shows.

It reads a :class:`~sphframe.solver.simulation.RunResult` only, so every front end that has a
result (a :class:`~sphframe.session.session.Outcome` with status ``done``) draws the same rows.
Importing this module imports nothing of rich; the table is built on first use.
"""

from __future__ import annotations

import math
from typing import Any


def _fmt_s(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.3f} s" if v >= 0.01 else f"{v * 1e3:.3g} ms"


def _dt_limit_text(counts: dict[str, int]) -> str:
    total = sum(counts.values())
    if not total:
        return "n/a"
    parts = [
        f"{name} {100.0 * c / total:.0f}%"
        for name, c in sorted(counts.items(), key=lambda kv: -kv[1])
    ]
    return ", ".join(parts[:3]) + (", ..." if len(parts) > 3 else "")


def _format_value(value: float) -> str:
    """Counts (crossings, violations, data points) as integers, errors in scientific form."""
    v = float(value)
    if v == v and v.is_integer() and abs(v) < 1e9:
        return f"{int(v):,}"
    return f"{v:.4e}"


def result_table(result: Any, t_end: float, stopped_early: bool = False, writing: float = 0.0):
    """The end-of-run report (a rich ``Table``): errors against the reference, then the cost.

    ``t_end``: the run's end time (the simulated-time row names it, or says the scene stopped
    first when ``stopped_early``); ``writing``: seconds spent writing snapshots inside the
    timed loop (a row of its own when there were any).
    """
    from rich.markup import escape
    from rich.table import Table

    table = Table(
        title=f"sphframe run {result.scene}",
        title_justify="left",
        show_header=True,
        header_style="bold",
    )
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("", style="dim")
    for i, (name, value) in enumerate(result.errors.items()):
        table.add_row(f"error {escape(name)}", _format_value(value), "" if i else "vs reference")
    why = "scene stopped (end condition)" if stopped_early else "t_end reached"
    table.add_row(
        "simulated time",
        f"{result.t:.6g} s",
        escape(why) if stopped_early else f"t_end = {t_end:g} s",
    )
    table.add_row("wall time", _fmt_s(result.wall_time), "stepping, excl. first step", style="bold")
    if writing > 0.0:
        table.add_row("  of which output", _fmt_s(writing), "writing snapshots")
    table.add_row("startup", _fmt_s(result.startup_time), "setup, compile, first step")
    table.add_row("steps", f"{result.steps:,}", "")
    table.add_row("particles", f"{result.n_particles:,}", f"{result.n_free:,} free")
    pss = result.particle_steps_per_second
    table.add_row("particle-steps/s", "n/a" if not math.isfinite(pss) else f"{pss:.3g}", "")
    if math.isfinite(result.dt_min):
        rng = (
            f"{result.dt_min:.3g} s"
            if math.isclose(result.dt_min, result.dt_max, rel_tol=1e-6)
            else f"{result.dt_min:.3g} - {result.dt_max:.3g} s"
        )
    else:
        rng = "n/a"
    table.add_row("dt", rng, "")
    table.add_row("dt limit", escape(_dt_limit_text(result.dt_limits)), "share of steps")
    return table
