"""Results: the session's runs, the end table of the selected one, its comparison plot.

The end table is the one ``sphframe run`` prints (errors against the reference, wall time,
steps, particle-steps/s); the plot draws the tracked quantity against the reference in
terminal cells, everywhere. ``space`` marks a run, ``c`` compares the marked run with the
highlighted one side by side, ``v`` shows the saved PNG figure.
"""

from __future__ import annotations

import math
from typing import Any

from rich import box
from rich.console import Group
from rich.markup import escape
from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import DataTable, Static
from textual_plot import PlotWidget

from ..widgets.plot import draw
from ..workers import RunRecord

STATUS_STYLE = {
    "done": "green",
    "cancelled": "yellow",
    "unstable": "red",
    "refused": "red",
    "failed": "red",
    "running": "cyan",
}


def main_error(rec: RunRecord) -> str:
    """The first error the scene reports (its headline number)."""
    if rec.result is None or not rec.result.errors:
        return ""
    name, value = next(iter(rec.result.errors.items()))
    return f"{name} {value:.3g}"


def end_table(rec: RunRecord) -> Any:
    """The CLI's end-of-run table, or the reason there is none."""
    from sphframe.session.report import result_table

    if rec.result is None:
        style = STATUS_STYLE.get(rec.status, "bold")
        return Text.from_markup(
            f"[{style}]run #{rec.number}: {rec.status}[/]\n{escape(rec.message)}"
        )
    stopped = rec.result.t < rec.t_end * (1 - 1e-9) if math.isfinite(rec.t_end) else False
    full = result_table(rec.result, rec.t_end, stopped)
    # the CLI's rows, without its notes column, so that a plot fits beside it at 80 columns
    table = Table(
        title=f"run #{rec.number}: {rec.scene}",
        title_justify="left",
        box=box.SIMPLE_HEAD,
        header_style="bold",
        pad_edge=False,
    )
    table.add_column("quantity", no_wrap=True)
    # numbers never wrap (21 cells at most: a dt range); the dt limit's shares wrap at their
    # commas, so that the plot keeps room beside the table at 80 columns
    table.add_column("value", justify="right", max_width=24)
    names, values = full.columns[0]._cells, full.columns[1]._cells
    for i, (name, value) in enumerate(zip(names, values, strict=True)):
        style = full.rows[i].style if i < len(full.rows) else None
        name = name.removeprefix("error ") if isinstance(name, str) else name
        table.add_row(name, value, style=style, end_section=name == "simulated time")
    return table


class RunsTable(DataTable):
    """The session's runs, newest last."""

    BINDINGS = [
        Binding("space", "mark", "Mark"),
        Binding("c", "compare", "Compare"),
        Binding("v", "view_figure", "Figure"),
    ]

    def action_mark(self) -> None:
        self.app.action_mark_run()  # type: ignore[attr-defined]

    def action_compare(self) -> None:
        self.app.action_compare_runs()  # type: ignore[attr-defined]

    def action_view_figure(self) -> None:
        self.app.action_view_figure()  # type: ignore[attr-defined]


class ResultsPane(Vertical):
    """Runs list on top; the selected run's table and plot below."""

    def compose(self) -> ComposeResult:
        yield RunsTable(id="runs", cursor_type="row", zebra_stripes=True)
        with Horizontal(id="res-body"):
            with VerticalScroll(id="res-left"):
                yield Static("no runs yet", id="res-table")
                yield Static("", id="res-output", markup=False)
            yield PlotWidget(id="res-plot")

    def on_mount(self) -> None:
        t = self.query_one(RunsTable)
        t.add_columns(" ", "#", "run", "status", "error", "wall", "steps")

    def add_run(self, rec: RunRecord, marked: bool = False) -> None:
        t = self.query_one(RunsTable)
        r = rec.result
        style = STATUS_STYLE.get(rec.status, "bold")
        t.add_row(
            "*" if marked else " ",
            str(rec.number),
            rec.label.removeprefix(f"#{rec.number} "),  # the number has its own column
            Text(rec.status, style=style),
            main_error(rec),
            f"{r.wall_time:.3g} s" if r is not None else "",
            f"{r.steps:,}" if r is not None else "",
            key=str(rec.number),
        )
        t.move_cursor(row=t.row_count - 1)

    def set_mark(self, number: int | None) -> None:
        t = self.query_one(RunsTable)
        col = list(t.columns)[0]
        for key in list(t.rows):
            t.update_cell(key, col, "*" if number is not None and key.value == str(number) else " ")

    def show(self, rec: RunRecord | None) -> None:
        if rec is None:
            return
        table = end_table(rec)
        # the table takes the width it needs (whole names and dt rows), the plot the rest
        need = self.app.console.measure(table).maximum
        self.query_one("#res-table", Static).styles.width = need
        self.query_one("#res-left").styles.width = need + 2  # and the scroll bar
        self.query_one("#res-table", Static).update(Group(table))
        if rec.folder is not None:
            out = f"output: {rec.folder}"
            figs = [p.name for p in rec.figures if p.suffix == ".png"]
            if figs:
                out += f"\nfigures: {', '.join(figs)} (v: view)"
        else:
            out = "output: none written" + (f" ({rec.status})" if rec.status != "done" else "")
        if rec.status == "unstable":
            out = f"stability guard: {rec.message}\n" + out
        self.query_one("#res-output", Static).update(out)
        draw(self.query_one("#res-plot", PlotWidget), rec.figure, self.app.legend_shown())  # type: ignore[attr-defined]
