r"""A study's figures: the work-precision diagram and the convergence plot.

*Work-precision diagram* (the benchmarks of DifferentialEquations.jl draw them): the chosen
error against the cost (the study's ``cost``: the worker's CPU time by default, or the wall
time, or the pair interactions evaluated; the x label says which), both logarithmic, one line
per *family* (the runs that differ only in resolution, e.g. one kernel), each point labelled by
its resolution. Lower left is better; a line's slope is how fast that family buys accuracy with
its cost.

*Convergence plot*: the error against the resolution (and, where the time step is swept,
against dt), one line per family, with the order fitted by least squares in the legend: the
slope :math:`p` of :math:`\log e = c - p \log n` (``n`` particles per length; error
:math:`\propto \Delta x^p`), or of :math:`\log e = c + p\log \Delta t` for dt.

Both figures list the runs they leave out (refused, unstable, failed, or without a positive
finite value of the plotted error) and why, under the axes.
"""

from __future__ import annotations

import math
import textwrap
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from sphframe.study.records import COSTS, DEFAULT_COST, StudyTable, _short, cost_of

#: at most this many left-out runs are listed under a figure; the rest are counted
LIST_LEFT_OUT = 8


def number(raw: str) -> float:
    """A swept value as a number (NaN when it is not one)."""
    try:
        v = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return math.nan
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def fitted_order(x: Any, e: Any, decreasing: bool = True) -> float:
    """Least-squares slope of log e against log x, sign chosen so that a converging error
    has a positive order (``decreasing``: e falls as x grows, as with n)."""
    x, e = np.asarray(x, float), np.asarray(e, float)
    ok = np.isfinite(x) & np.isfinite(e) & (x > 0) & (e > 0)
    if ok.sum() < 2 or np.unique(x[ok]).size < 2:
        return math.nan
    slope = float(np.polyfit(np.log(x[ok]), np.log(e[ok]), 1)[0])
    return -slope if decreasing else slope


def plottable(rec: dict[str, Any], cost: str = DEFAULT_COST) -> bool:
    """A finished run with a positive finite error and a positive cost on ``cost``."""
    e = rec.get("error")
    c = cost_of(rec, cost)
    return (
        rec["outcome"] == "ok"
        and isinstance(e, (int, float))
        and math.isfinite(e)
        and e > 0
        and math.isfinite(c)
        and c > 0
    )


def left_out(table: StudyTable) -> list[str]:
    """One line per run not in the figures, with the reason."""
    lines = []
    for r in table.records:
        if plottable(r, table.cost):
            continue
        if r["outcome"] != "ok":
            why = f"{r['outcome']}: {r.get('reason', '')}"
        else:
            e = r.get("error")
            why = (
                f"no error {table.error_name!r} reported"
                if e is None or e != e
                else f"error {e:g} cannot be drawn on a log axis"
                if not (isinstance(e, (int, float)) and e > 0)
                else f"no {COSTS[table.cost][2]} cost recorded"
            )
        lines.append(f"{table.label(r)} -- {' '.join(why.split())}")
    return lines


def families(table: StudyTable, along: str | None) -> dict[str, list[dict[str, Any]]]:
    """Plottable runs grouped by every swept setting except ``along``, sorted along it."""
    others = [p for p in table.sweeps if p != along]
    out: dict[str, list[dict[str, Any]]] = {}
    for r in table.records:
        if plottable(r, table.cost):
            key = ", ".join(r["settings"][p] for p in others) if others else table.scene
            out.setdefault(key, []).append(r)
    if along is not None:
        for runs in out.values():
            runs.sort(key=lambda r: number(r["settings"][along]))
    return out


def _footer(fig: Any, table: StudyTable, lines: list[str]) -> int:
    """Write the left-out runs under the axes; returns how many text lines it used."""
    if not lines:
        return 0
    shown = lines[:LIST_LEFT_OUT]
    text = [f"left out ({len(lines)} of {len(table.records)} runs):"]
    width = int(fig.get_figwidth() * 72 / (7 * 0.66))  # characters of 7-pt monospace
    for ln in shown:
        text += textwrap.wrap(ln, width, subsequent_indent="    ")[:2]
    if len(lines) > len(shown):
        text.append(f"... and {len(lines) - len(shown)} more (see study.csv)")
    fig.text(0.01, 0.005, "\n".join(text), fontsize=7, va="bottom", ha="left", family="monospace")
    return len(text)


def _footer_lines(lines: list[str]) -> int:
    return 2 * len(lines[:LIST_LEFT_OUT]) + 2 if lines else 0


def _figure(nplots: int, footer_lines: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h = 4.6 + 0.13 * footer_lines
    fig = Figure(figsize=(6.4 * nplots, h), dpi=110)
    FigureCanvasAgg(fig)
    bottom = (0.13 * footer_lines + 0.55) / h
    fig.subplots_adjust(left=0.12 / nplots + 0.02, right=0.98, top=0.88, bottom=bottom, wspace=0.25)
    return fig, [fig.add_subplot(1, nplots, k + 1) for k in range(nplots)]


def _save(fig: Any, path: Path) -> Path:
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp)
    tmp.replace(path)
    return path


def _along(table: StudyTable) -> str | None:
    return table.resolution or table.dt_path


def work_precision(table: StudyTable, path: str | Path, title: str | None = None) -> Path:
    """``path``: error against the table's cost, one line per family, points labelled."""
    path = Path(path)
    along = _along(table)
    lines = left_out(table)
    fig, (ax,) = _figure(1, _footer_lines(lines))
    _footer(fig, table, lines)
    fams = families(table, along)
    for k, (name, runs) in enumerate(fams.items()):
        t = [table.cost_of(r) for r in runs]
        e = [r["error"] for r in runs]
        ax.plot(t, e, "o-", color=f"C{k % 10}", label=name, ms=4, lw=1.2)
        for r in runs:
            lab = r["settings"][along] if along else ""
            if along and lab:  # lab is "" without along
                ax.annotate(
                    f"{_short(along)}={lab}" if len(runs) == 1 else lab,
                    (table.cost_of(r), r["error"]),
                    textcoords="offset points",
                    xytext=(4, 3),
                    fontsize=7,
                    color=f"C{k % 10}",
                )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(COSTS[table.cost][1])
    ax.set_ylabel(f"error {table.error_name}")
    ax.grid(True, which="both", alpha=0.3)
    label_paths = [p for p in table.sweeps if p != along]
    sub = (f"lines: {', '.join(_short(p) for p in label_paths)}; " if label_paths else "") + (
        f"points labelled by {_short(along)}" if along else ""
    )
    ax.set_title(
        (title or f"work-precision: {table.scene}") + (f"\n{sub}" if sub else ""), fontsize=10
    )
    if fams:
        ax.legend(fontsize=7, loc="best")
    else:
        ax.text(0.5, 0.5, "no run to plot", transform=ax.transAxes, ha="center")
    return _save(fig, path)


def convergence(table: StudyTable, path: str | Path, title: str | None = None) -> Path:
    """``path``: error against resolution (and against dt when dt is swept), fitted orders."""
    path = Path(path)
    axes_for = [p for p in (table.resolution, table.dt_path) if p is not None]
    if not axes_for:  # nothing to converge in: use the first numeric sweep
        axes_for = [
            next(
                (
                    p
                    for p in table.sweeps
                    if all(math.isfinite(number(r["settings"][p])) for r in table.records)
                ),
                table.sweeps[0],
            )
        ]
    lines = left_out(table)
    fig, axes = _figure(len(axes_for), _footer_lines(lines))
    _footer(fig, table, lines)
    for ax, along in zip(axes, axes_for, strict=True):
        is_step = along == table.dt_path or along.split(".")[-1] in ("dt", "dx", "spacing")
        for k, (name, runs) in enumerate(families(table, along).items()):
            x = np.array([number(r["settings"][along]) for r in runs])
            e = np.array([r["error"] for r in runs])
            p = fitted_order(x, e, decreasing=not is_step)
            ax.plot(
                x,
                e,
                "o-",
                color=f"C{k % 10}",
                ms=4,
                lw=1.2,
                label=f"{name}: order {p:.2f}" if math.isfinite(p) else f"{name}",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(_short(along) + (" (larger: coarser)" if is_step else " (larger: finer)"))
        ax.set_ylabel(f"error {table.error_name}")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(title or f"convergence: {table.scene}", fontsize=11)
        if ax.lines:
            ax.legend(
                fontsize=7,
                loc="best",
                title=(
                    "order p: error ~ "
                    + (
                        "dt^p"
                        if along == table.dt_path
                        else "dx^p"
                        if is_step
                        else f"{_short(along)}^-p"
                    )
                ),
                title_fontsize=7,
            )
    return _save(fig, path)


def write_figures(table: StudyTable, folder: str | Path) -> list[Path]:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [
        work_precision(table, folder / "work_precision.png"),
        convergence(table, folder / "convergence.png"),
    ]
