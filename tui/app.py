"""The sphframe terminal UI: edit a config, run it, watch it, compare the results.

Three tabs: **Config** (sections of the scene's config, each with a plugin picker and a form
generated from the plugin's pydantic model), **Run** (progress, live plot, log) and
**Results** (the session's runs, the end table, the comparison plot). Every action has a key
shown in the footer and an entry in the command palette (ctrl+p); the mouse works too.
"""

from __future__ import annotations

import time
from collections.abc import Awaitable, Callable, Iterable
from pathlib import Path
from typing import Any

from rich.markup import escape
from textual import on
from textual.app import App, ComposeResult, SystemCommand
from textual.binding import Binding
from textual.screen import Screen
from textual.widgets import Button, Footer, Header, TabbedContent, TabPane
from textual.worker import Worker, WorkerState
from textual_plot import PlotWidget

from sphframe.errors import ConfigError

from .draft import Draft
from .screens.config import ConfigPane
from .screens.dialogs import (
    UNSAVED,
    CompareScreen,
    ConfirmDialog,
    HelpScreen,
    ImageScreen,
    OpenDialog,
    QuitDialog,
    SaveDialog,
)
from .screens.results import ResultsPane
from .screens.run import RunPane
from .widgets.plot import draw
from .workers import RunJob, RunRecord


class SphApp(App[None]):
    """``sphframe tui``. ``draft``: the config to start from; ``write_output``: False runs
    without an output folder (as ``--no-output``)."""

    CSS_PATH = "app.tcss"
    TITLE = "sphframe"
    BINDINGS = [
        Binding("ctrl+r", "run", "Run", priority=True),
        Binding("ctrl+k", "cancel", "Cancel", priority=True),
        Binding("ctrl+s", "save", "Save", priority=True),
        Binding("ctrl+o", "open", "Open", priority=True, show=False),  # F1 and ctrl+p list it
        # F1 is help, as in htop and mc; the tabs are F2 to F4 (their labels say so)
        Binding("f1", "help", "Help"),
        Binding("question_mark", "help", "Help", show=False),
        Binding("f2", "tab('tab-config')", "Config tab", show=False),
        Binding("f3", "tab('tab-run')", "Monitor tab", show=False),
        Binding("f4", "tab('tab-results')", "Results tab", show=False),
        Binding("l", "legend", "Show / hide the plots' legends", show=False),
        Binding("f5", "preview", "Preview the particles", show=False),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]
    #: how often the run monitor redraws [s]
    TICK = 0.25

    def __init__(self, draft: Draft | None = None, write_output: bool = True):
        super().__init__()
        self.draft = draft or Draft.for_scene("dam_break")
        self.write_output = write_output
        self.job: RunJob | None = None
        self.runs: list[RunRecord] = []
        self.marked: int | None = None
        self._timer: Any = None
        #: the plots' legends: shown, hidden, or None (shown when the terminal is wide enough
        #: for a legend not to cover the curves)
        self.legend: bool | None = None

    @property
    def running(self) -> bool:
        return self.job is not None

    # ---- layout -------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield Header()
        with TabbedContent(initial="tab-config", id="tabs"):
            with TabPane("Config (F2)", id="tab-config"):
                yield ConfigPane(id="config")
            with TabPane("Monitor (F3)", id="tab-run"):
                yield RunPane(id="run")
            with TabPane("Results (F4)", id="tab-results"):
                yield ResultsPane(id="results")
        yield Footer(compact=True)

    async def on_mount(self) -> None:
        self._update_title()
        self.query_one("#sections").focus()
        if not self.draft.valid:
            self.call_after_refresh(self.query_one(ConfigPane).goto_problem)

    def _update_title(self) -> None:
        d = self.draft
        where = str(d.path) if d.path is not None else "not saved"
        self.sub_title = f"{d.scene} — {where}{' *' if d.dirty else ''}"

    @on(ConfigPane.Changed)
    def _config_changed(self) -> None:
        self._update_title()
        self.refresh_bindings()

    def action_tab(self, tab: str) -> None:
        self.query_one("#tabs", TabbedContent).active = tab
        self._focus_pane(tab)

    #: what has focus on each tab, so that the arrows work at once
    PANE_FOCUS = {"tab-config": "#sections", "tab-run": "#log", "tab-results": "#runs"}

    def _focus_pane(self, tab: str) -> None:
        screen = self.screen_stack[0]  # the tabs' screen, under any dialog
        focused = screen.focused
        for pane in screen.query(f"#{tab}"):
            if focused is None or pane not in focused.ancestors:
                for w in screen.query(self.PANE_FOCUS[tab]):
                    w.focus()

    def legend_shown(self) -> bool:
        return self.legend if self.legend is not None else self.size.width >= 100

    def action_legend(self) -> None:
        self.legend = not self.legend_shown()
        for plot in self.query(PlotWidget):
            plot.show_legend(is_visible=self.legend)
        for plot in self.screen.query(PlotWidget):
            plot.show_legend(is_visible=self.legend)

    def action_help(self) -> None:
        """The keys that work here (the focused widget's, its containers', the app's)."""
        if isinstance(self.screen, HelpScreen):
            self.pop_screen()
            return
        rows, seen, own = [], set(), []
        for key, active in self.screen.active_bindings.items():
            b = active.binding
            desc = b.description or b.action
            if (key, desc) in seen:
                continue
            seen.add((key, desc))
            where = "app" if active.node is self else type(active.node).__name__
            rows.append((self.get_key_display(b), desc, where, active.enabled))
            # sphframe's own keys first (the form's, the results', the app's), then those
            # its widgets inherit from Textual's (a table's cursor keys)
            cls = type(active.node)
            own.append(
                cls.__module__.startswith("sphframe_tui")
                and any(x.action == b.action for x in cls.__dict__.get("BINDINGS", []))
            )
        rows = [r for _, r in sorted(zip(own, rows, strict=True), key=lambda p: not p[0])]
        self.clear_notifications()
        self.push_screen(HelpScreen(rows))

    # ---- the command palette ------------------------------------------------------------
    def get_system_commands(self, screen: Screen) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        yield SystemCommand("Run", "Run the config (ctrl+r)", self.action_run)
        yield SystemCommand(
            "Preview", "Draw the particles a run starts from, by part (F5)", self.action_preview
        )
        if self.running:
            yield SystemCommand(
                "Cancel run", "Stop the run; nothing is written (ctrl+k)", self.action_cancel
            )
        yield SystemCommand("Help", "The keys that work here (F1, ?)", self.action_help)
        yield SystemCommand(
            "Toggle legends", "Show or hide the plots' legends (l)", self.action_legend
        )
        yield SystemCommand(
            "Save config", "Save as TOML, with preview and diff (ctrl+s)", self.action_save
        )
        yield SystemCommand("Open config", "Open a TOML config (ctrl+o)", self.action_open)
        yield SystemCommand(
            "Config tab", "Edit the config (F2)", lambda: self.action_tab("tab-config")
        )
        yield SystemCommand(
            "Monitor tab",
            "Progress, live plot and log of the run (F3)",
            lambda: self.action_tab("tab-run"),
        )
        yield SystemCommand(
            "Results tab", "Runs of this session (F4)", lambda: self.action_tab("tab-results")
        )
        yield SystemCommand(
            "Mark run", "Mark the highlighted run for comparison (space)", self.action_mark_run
        )
        yield SystemCommand(
            "Compare runs", "Marked run vs highlighted run (c)", self.action_compare_runs
        )
        yield SystemCommand(
            "View figure", "The run's saved PNG comparison figure (v)", self.action_view_figure
        )
        for scene in self._scenes():
            yield SystemCommand(
                f"New {scene} config",
                f"Start from the {scene} defaults",
                lambda s=scene: self.unless_unsaved(
                    f"starting from the {s} defaults", lambda: self.new_scene(s)
                ),
            )

    @staticmethod
    def _scenes() -> list[str]:
        from sphframe import registry

        return registry.available("scenes")

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        # only one of Run / Cancel is shown; Run stays enabled on an invalid config, so that
        # ctrl+r says what is wrong (a disabled binding's action is never reached)
        if action == "run":
            return not self.running
        if action == "cancel":
            return self.running
        return True

    # ---- config -------------------------------------------------------------------------
    async def new_scene(self, scene: str) -> None:
        """Start from another scene's defaults (``sphframe run SCENE``)."""
        self.draft = Draft.for_scene(scene)
        await self.query_one(ConfigPane).reload("scene")
        self._config_changed()

    async def open_target(self, target: str) -> bool:
        try:
            self.draft = Draft.open(target)
        except ConfigError as exc:
            self.notify("\n".join(exc.problems), title="cannot open", severity="error")
            return False
        await self.query_one(ConfigPane).reload()
        self._config_changed()
        if not self.draft.valid:
            await self.query_one(ConfigPane).goto_problem()
            self.notify(
                f"{len(self.draft.problems)} problem(s); marked at their fields",
                title="opened an invalid config",
                severity="warning",
            )
        return True

    def unless_unsaved(self, what: str, proceed: Callable[[], Awaitable[Any] | None]) -> None:
        """Call ``proceed`` now if nothing is unsaved; else ask first: save (then go on),
        discard (go on) or stay (nothing happens)."""
        if not self.draft.dirty:
            self.call_later(proceed)
            return

        def done(choice: str | None) -> None:
            if choice == "save":
                self.action_save(then=proceed)
            elif choice == "discard":
                self.call_later(proceed)

        self.push_screen(
            ConfirmDialog(
                f"[b]Unsaved changes[/] to the config. Save them as TOML before {escape(what)}?",
                UNSAVED,
            ),
            done,
        )

    def action_open(self) -> None:
        def done(target: str | None) -> None:
            if target:
                self.unless_unsaved(f"opening {target}", lambda: self.open_target(target))

        self.push_screen(OpenDialog("."), done)

    def action_save(
        self, then_quit: bool = False, then: Callable[[], Awaitable[Any] | None] | None = None
    ) -> None:
        d = self.draft
        if not d.valid:
            self.notify(
                "fix the problems first:\n" + "\n".join(d.problems[:5]),
                title="cannot save an invalid config",
                severity="error",
            )
            return
        path = str(d.path) if d.path is not None else f"{d.scene}.toml"

        def write(target: Path) -> None:
            try:
                d.save(target)
            except (ConfigError, OSError) as exc:
                msg = "\n".join(exc.problems) if isinstance(exc, ConfigError) else str(exc)
                self.notify(msg, title="not saved", severity="error")
                return
            self.notify(f"saved {target}; run it with: sphframe run {target}")
            self._update_title()
            if then_quit:
                self.exit()
            elif then is not None:
                self.call_later(then)

        def done(target: Path | None) -> None:
            if target is None:
                return
            own = d.path is not None and target.resolve() == d.path.resolve()
            if not target.exists() or own or target.is_dir():
                write(target)
                return
            self.push_screen(
                ConfirmDialog(
                    f"[b]{escape(str(target))}[/] exists. Overwrite it with this config?",
                    [("o", "Overwrite", "overwrite", "error")],
                ),
                lambda choice: write(target) if choice == "overwrite" else None,
            )

        self.push_screen(SaveDialog(path, d.toml(), d.diff()), done)

    async def action_quit(self) -> None:
        if self.running:
            self.action_cancel()
        if not self.draft.dirty:
            self.exit()
            return

        def done(choice: str | None) -> None:
            if choice == "save":
                self.action_save(then_quit=True)
            elif choice == "quit":
                self.exit()

        self.push_screen(
            QuitDialog("[b]Unsaved changes[/] to the config. Save them as TOML before quitting?"),
            done,
        )

    # ---- running ------------------------------------------------------------------------
    @on(Button.Pressed, "#run-button")
    def _run_button(self) -> None:
        self.action_run()

    @on(Button.Pressed, "#cancel-button")
    def _cancel_button(self) -> None:
        self.action_cancel()

    def action_preview(self) -> None:
        """The initial particles coloured by part, in the terminal (built, not run)."""
        from .screens.dialogs import PreviewScreen, preview_figure

        d = self.draft
        if not d.valid:
            self.notify("\n".join(d.problems[:5]), title="the config is invalid", severity="error")
            return
        try:
            fig, counts = preview_figure(d.cfg)
        except (ConfigError, ValueError) as exc:
            self.notify(str(exc), title="cannot build the particles", severity="error")
            return
        self.push_screen(PreviewScreen(fig, counts))

    def action_run(self) -> None:
        if self.running:
            self.notify("a run is going on; ctrl+k cancels it", severity="warning")
            return
        d = self.draft
        if not d.valid:
            self.notify("\n".join(d.problems[:5]), title="the config is invalid", severity="error")
            return
        folder = None
        if self.write_output:
            from sphframe.io.folder import resolve_folder

            try:
                folder = resolve_folder(d.cfg.output.folder, d.scene)
            except ConfigError as exc:
                self.notify("\n".join(exc.problems), title="output folder", severity="error")
                return
        number = len(self.runs) + 1
        self.job = job = RunJob(
            number, d.cfg, folder, command=d.command_line(), log=self._log_from_thread
        )
        pane = self.query_one(RunPane)
        pane.query_one("#log").clear()
        draw(pane.query_one("#live-plot", PlotWidget), job.figure(), self.legend_shown())
        self._tick()
        pane.set_running(True, f"run #{number} going; ctrl+k cancels")
        self.action_tab("tab-run")
        self._started = time.perf_counter()
        self._timer = self.set_interval(self.TICK, self._tick)
        self.query_one(ConfigPane).refresh_validation()
        self.refresh_bindings()
        self.run_worker(
            job.execute, thread=True, group="run", exit_on_error=False, name=f"run #{number}"
        )

    def action_cancel(self) -> None:
        if self.job is None:
            return
        self.job.cancel()
        self.query_one(RunPane).set_running(False, "cancelling ...")
        self.query_one(RunPane).log_line("[yellow]cancel requested[/]")

    def _log_from_thread(self, msg: str) -> None:
        try:
            self.call_from_thread(self.query_one(RunPane).log_line, msg)
        except Exception:  # noqa: BLE001 - the app is closing: the log no longer matters
            pass

    def _tick(self) -> None:
        job = self.job
        if job is None:
            return
        last = job.tracked.last()
        tracked = f"{job.tracked.name}: {last[1]:.4g} at {last[0]:.4g}" if last else ""
        self.query_one(RunPane).show(
            job.progress, f"run #{job.record.number} {job.record.scene}", tracked
        )
        draw(self.query_one("#live-plot", PlotWidget), job.figure(), self.legend_shown())

    @on(Worker.StateChanged)
    def _worker_changed(self, event: Worker.StateChanged) -> None:
        if event.worker.group != "run" or event.state not in (
            WorkerState.SUCCESS,
            WorkerState.ERROR,
            WorkerState.CANCELLED,
        ):
            return
        job = self.job
        if job is None:
            return
        rec = event.worker.result if event.state == WorkerState.SUCCESS else job.record
        if event.state == WorkerState.ERROR:
            rec.status, rec.message = "failed", str(event.worker.error)
        self._tick()
        if self._timer is not None:
            self._timer.stop()
            self._timer = None
        self.job = None
        self.runs.append(rec)
        pane = self.query_one(RunPane)
        pane.set_running(False, f"run #{rec.number}: {rec.status}")
        results = self.query_one(ResultsPane)
        results.add_run(rec, marked=False)
        results.show(rec)
        self.query_one(ConfigPane).refresh_validation()
        self.refresh_bindings()
        if rec.status == "done":
            # the results tab shows it all (the run's row, its table, its output folder): no
            # toast over the runs' table and the plot
            self.action_tab("tab-results")
        elif rec.status == "unstable":
            self.notify(
                escape(rec.message),
                title="stability guard stopped the run",
                severity="error",
                timeout=15,
            )
        else:
            self.notify(
                escape(rec.message), title=f"run #{rec.number} {rec.status}", severity="warning"
            )

    # ---- results ------------------------------------------------------------------------
    def _highlighted_run(self) -> RunRecord | None:
        t = self.screen_stack[0].query_one("#runs")  # under a dialog too
        if not self.runs or t.cursor_row is None or t.cursor_row >= len(self.runs):
            return None
        return self.runs[t.cursor_row]

    @on(TabbedContent.TabActivated)
    def _tab(self, event: TabbedContent.TabActivated) -> None:
        if event.pane.id in self.PANE_FOCUS:  # a click on a tab too
            self._focus_pane(event.pane.id)

    def on_data_table_row_highlighted(self, event: Any) -> None:
        if event.data_table.id == "runs" and self.screen_stack and self.is_running:
            rec = self._highlighted_run()
            if rec is not None:
                self.screen_stack[0].query_one(ResultsPane).show(rec)

    def action_mark_run(self) -> None:
        rec = self._highlighted_run()
        if rec is None:
            self.notify("no runs yet", severity="warning")
            return
        self.marked = None if self.marked == rec.number else rec.number
        self.query_one(ResultsPane).set_mark(self.marked)

    def action_compare_runs(self) -> None:
        rec = self._highlighted_run()
        if len(self.runs) < 2 or rec is None:
            self.notify(
                "compare needs two runs: mark one (space), highlight another, press c",
                severity="warning",
            )
            return
        other = next((r for r in self.runs if r.number == self.marked), None)
        if other is None or other is rec:
            other = self.runs[-2] if rec is self.runs[-1] else self.runs[-1]
        a, b = sorted((other, rec), key=lambda r: r.number)
        self.clear_notifications()  # a toast would cover the comparison's header
        self.push_screen(CompareScreen(a, b))

    def action_view_figure(self) -> None:
        rec = self._highlighted_run() or (self.runs[-1] if self.runs else None)
        pngs = [p for p in (rec.figures if rec else []) if p.suffix == ".png" and p.exists()]
        if not pngs:
            self.notify(
                "no saved figure for this run (output off, or not finished)", severity="warning"
            )
            return
        try:
            import textual_image.widget  # noqa: F401
        except ImportError:
            self.notify(
                f"the figure is {pngs[0]}; install sphframe[images] to see it here",
                severity="warning",
            )
            return
        self.push_screen(ImageScreen(pngs[0]))
