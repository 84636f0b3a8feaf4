"""The run monitor: progress, a live plot of the tracked quantity, the log.

Redrawn from the UI thread a few times a second (a timer in the app reads what the worker's
observers last wrote), so a fast run never floods the UI.
"""

from __future__ import annotations

import math
from typing import Any

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.widgets import Button, RichLog, Static
from textual_plot import PlotWidget

from ..workers import Progress


def _secs(v: float) -> str:
    if not math.isfinite(v):
        return "?"
    if v < 60:
        return f"{v:.0f} s" if v >= 10 else f"{v:.1f} s"
    return f"{int(v // 60)} min {int(v % 60):02d} s"


def progress_text(p: Progress, title: str, tracked: str = "", width: int = 16) -> Text:
    """Two or three lines: time bar; step, dt and its limit, ETA, throughput; tracked value."""
    frac = min(max(p.t / p.t_end, 0.0), 1.0) if p.t_end > 0 else 0.0
    filled = int(round(frac * width))
    t = Text()
    t.append(f"{title}  ", style="bold")
    t.append(f"t = {p.t:.4g} / {p.t_end:.4g} s  ")
    t.append("█" * filled, style="green")
    t.append("░" * (width - filled), style="dim")
    t.append(f" {100 * frac:3.0f}%  ETA {_secs(p.eta)}")
    if p.phase != "running":
        t.append(f"  {p.phase}", style="dim")
    dt = f"{p.dt:.3g} s" if math.isfinite(p.dt) else "?"
    pss = f"{p.particle_steps_per_s:.3g}" if math.isfinite(p.particle_steps_per_s) else "?"
    t.append(
        f"\nstep {p.step:,}  dt {dt}"
        + (f" ({p.limit})" if p.limit else "")
        + f"  {pss} particle-steps/s  {p.n:,} particles"
    )
    if tracked:
        t.append(f"\n{tracked}", style="cyan")
    return t


class RunPane(Vertical):
    """Progress line, live plot and log of the current (or last) run."""

    def compose(self) -> ComposeResult:
        yield Static("no run yet: ctrl+r runs the config", id="progress")
        yield PlotWidget(id="live-plot")
        yield RichLog(id="log", markup=True, wrap=True, max_lines=5000)
        with Horizontal(id="run-bar"):
            yield Static("", id="run-state")
            yield Button(
                "Cancel ■",
                id="cancel-button",
                variant="error",
                compact=True,
                disabled=True,
                tooltip="stop the run, write nothing (ctrl+k)",
            )

    def show(self, p: Progress, title: str, tracked: str = "") -> None:
        self.query_one("#progress", Static).update(progress_text(p, title, tracked))

    def log_line(self, msg: Any) -> None:
        self.query_one("#log", RichLog).write(msg)

    def set_running(self, running: bool, state: str = "") -> None:
        self.query_one("#cancel-button", Button).disabled = not running
        self.query_one("#run-state", Static).update(state)
