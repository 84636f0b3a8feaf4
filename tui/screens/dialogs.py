"""Modal dialogs: save (with a TOML preview and the diff against the scene's defaults), open,
the unsaved-changes prompt on quit, the side-by-side comparison of two runs, a PNG viewer."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from rich.syntax import Syntax
from rich.table import Table
from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Button, DirectoryTree, Input, Label, Static, TabbedContent, TabPane
from textual_plot import PlotWidget

from sphframe.config.pipeline import diff_toml

from ..tracked import overlay
from ..widgets.plot import draw
from ..workers import RunRecord


def run_name(rec: RunRecord) -> str:
    """A run in a legend: its number and kernel (what two runs of a scene most often differ
    by)."""
    k = rec.config.get("kernel", {}).get("kind", "")
    return f"#{rec.number} {k}".strip()


_BOX = """
    align: center middle;
    & > Vertical { width: 94%; max-width: 110; height: 90%; border: thick $accent;
                   background: $surface; padding: 0 1; }
    Label { width: 1fr; }
    Input { width: 1fr; }
    .buttons { height: auto; align-horizontal: right; }
    .buttons Button { margin-left: 1; }
    TabbedContent { height: 1fr; }
    .error { color: $error; }
"""


class SaveDialog(ModalScreen[Path | None]):
    """Where to save; the TOML that will be written and its difference from the defaults."""

    BINDINGS = [Binding("escape", "dismiss_none", "Cancel")]
    DEFAULT_CSS = "SaveDialog {" + _BOX + "}"

    def __init__(self, path: str, toml_text: str, diff_text: str):
        super().__init__()
        self.path, self.toml_text, self.diff_text = path, toml_text, diff_text

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(
                "[b]Save config as TOML[/] (the file `sphframe run FILE` takes; written atomically)"
            )
            yield Input(self.path, id="save-path", placeholder="path/to/config.toml")
            with TabbedContent(initial="tab-diff"):
                with TabPane("Diff vs scene defaults", id="tab-diff"):
                    with VerticalScroll():
                        yield Static(
                            Syntax(
                                self.diff_text or "(same as the scene's defaults)",
                                "diff",
                                theme="ansi_dark",
                            ),
                            id="save-diff",
                        )
                with TabPane("TOML preview", id="tab-toml"):
                    with VerticalScroll():
                        yield Static(
                            Syntax(self.toml_text, "toml", theme="ansi_dark"), id="save-toml"
                        )
            with Horizontal(classes="buttons"):
                yield Button("Save", id="save-ok", variant="primary", compact=True)
                yield Button("Cancel", id="save-cancel", compact=True)

    def on_mount(self) -> None:
        self.query_one("#save-path", Input).focus()

    @on(Input.Submitted, "#save-path")
    @on(Button.Pressed, "#save-ok")
    def _ok(self) -> None:
        text = self.query_one("#save-path", Input).value.strip()
        if text:
            self.dismiss(Path(text).expanduser())

    @on(Button.Pressed, "#save-cancel")
    def action_dismiss_none(self) -> None:
        self.dismiss(None)


class _TomlTree(DirectoryTree):
    def filter_paths(self, paths: Iterable[Path]) -> Iterable[Path]:
        return [
            p
            for p in paths
            if not p.name.startswith(".") and (p.is_dir() or p.suffix.lower() == ".toml")
        ]


class OpenDialog(ModalScreen[str | None]):
    """A TOML file (type a path, or pick one in the tree) or a scene name."""

    BINDINGS = [Binding("escape", "dismiss_none", "Cancel")]
    DEFAULT_CSS = "OpenDialog {" + _BOX + "} OpenDialog DirectoryTree { height: 1fr; }"

    def __init__(self, start: str = "."):
        super().__init__()
        self.start = start

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label("[b]Open a TOML config[/] (or type a scene name); enter opens")
            yield Input("", id="open-path", placeholder="path/to/config.toml")
            yield _TomlTree(self.start, id="open-tree")
            with Horizontal(classes="buttons"):
                yield Button("Open", id="open-ok", variant="primary", compact=True)
                yield Button("Cancel", id="open-cancel", compact=True)

    def on_mount(self) -> None:
        self.query_one("#open-path", Input).focus()

    @on(DirectoryTree.FileSelected)
    def _file(self, event: DirectoryTree.FileSelected) -> None:
        self.dismiss(str(event.path))

    @on(Input.Submitted, "#open-path")
    @on(Button.Pressed, "#open-ok")
    def _ok(self) -> None:
        text = self.query_one("#open-path", Input).value.strip()
        if text:
            self.dismiss(text)

    @on(Button.Pressed, "#open-cancel")
    def action_dismiss_none(self) -> None:
        self.dismiss(None)


class ConfirmDialog(ModalScreen[str]):
    """A question with a few answers, each with a key; escape stays (returns ``stay``).

    ``choices``: ``(key, label, answer, variant)``; the dialog returns the answer picked."""

    BINDINGS = [Binding("escape", "answer('stay')", "Stay")]
    DEFAULT_CSS = """
    ConfirmDialog { align: center middle; }
    ConfirmDialog > Vertical { width: 64; max-width: 100%; height: auto; border: thick $warning;
                               background: $surface; padding: 1 2; }
    ConfirmDialog .buttons { height: auto; margin-top: 1; }
    ConfirmDialog .buttons Button { margin-right: 1; }
    """

    def __init__(self, message: str, choices: list[tuple[str, str, str, str]]):
        super().__init__()
        self.message, self.choices = message, choices
        for key, label, answer, _ in choices:
            self._bindings.bind(key, f"answer('{answer}')", label)

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Static(self.message)
            with Horizontal(classes="buttons"):
                for key, label, answer, variant in self.choices:
                    yield Button(
                        f"{label} ({key})", id=f"q-{answer}", variant=variant, compact=True
                    )
                yield Button("Stay (esc)", id="q-stay", compact=True)

    def on_mount(self) -> None:
        self.query_one("#q-stay", Button).focus()

    @on(Button.Pressed)
    def _pressed(self, event: Button.Pressed) -> None:
        self.dismiss((event.button.id or "q-stay").removeprefix("q-"))

    def action_answer(self, answer: str) -> None:
        self.dismiss(answer)


#: the answers to "unsaved changes": save them first, or discard them
UNSAVED = [("s", "Save", "save", "primary"), ("d", "Discard", "discard", "error")]


class QuitDialog(ConfirmDialog):
    """Unsaved changes on quitting: returns ``save``, ``quit`` or ``stay``."""

    def __init__(self, message: str):
        super().__init__(
            message,
            [("s", "Save", "save", "primary"), ("d", "Discard and quit", "quit", "error")],
        )


def _num(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, (int, float)) and math.isfinite(v):
        # counts (front points, crossings) as integers, as the end table prints them
        return f"{int(v):,}" if float(v).is_integer() and abs(v) < 1e9 else f"{v:.4g}"
    return str(v)


def compare_table(a: RunRecord, b: RunRecord) -> Table:
    """Errors and costs of two runs side by side (ratio b/a where both are numbers)."""
    t = Table(
        title=f"run #{a.number} vs run #{b.number}", title_justify="left", header_style="bold"
    )
    t.add_column("quantity")
    t.add_column(f"#{a.number}", justify="right")
    t.add_column(f"#{b.number}", justify="right")
    t.add_column(f"#{b.number}/#{a.number}", justify="right", style="dim")

    def row(name: str, va: Any, vb: Any) -> None:
        ratio = ""
        if (
            isinstance(va, (int, float))
            and isinstance(vb, (int, float))
            and va
            and math.isfinite(va)
            and math.isfinite(vb)
        ):
            ratio = f"{vb / va:.3g}"
        t.add_row(name, _num(va), _num(vb), ratio)

    row("status", a.status, b.status)
    ea = a.result.errors if a.result is not None else {}
    eb = b.result.errors if b.result is not None else {}
    for name in list(dict.fromkeys([*ea, *eb])):
        row(f"error {name}", ea.get(name), eb.get(name))
    for label, attr in (
        ("wall time [s]", "wall_time"),
        ("startup [s]", "startup_time"),
        ("steps", "steps"),
        ("particles", "n_particles"),
        ("particle-steps/s", "particle_steps_per_second"),
    ):
        row(label, getattr(a.result, attr, None), getattr(b.result, attr, None))
    return t


class CompareScreen(ModalScreen[None]):
    """Two runs side by side: errors and times, and the difference of their configs."""

    BINDINGS = [Binding("escape", "dismiss", "Close")]
    DEFAULT_CSS = (
        "CompareScreen {"
        + _BOX
        + """
        & > Vertical { max-width: 100%; width: 100%; height: 100%; }
        #compare-body { height: 1fr; }
        #compare-left { max-width: 60%; height: 1fr; }
        #compare-left.-narrow { max-width: 100%; width: 1fr; }
        #compare-plot { width: 1fr; min-width: 30; }
        #compare-left.-narrow #compare-plot { height: 18; }
        }"""
    )

    def __init__(self, a: RunRecord, b: RunRecord):
        super().__init__()
        self.a, self.b = a, b

    def compose(self) -> ComposeResult:
        a, b = self.a, self.b
        self.diff_text = diff_toml(
            a.config_toml, b.config_toml, f"run #{a.number}", f"run #{b.number}"
        )
        self.table = compare_table(a, b)
        self.figure = overlay([a.figure, b.figure], [run_name(a), run_name(b)])
        # side by side where the table leaves the plot room; else the plot under the table
        wide = self.app.size.width >= 120
        with Vertical():
            yield Label(f"[b]Compare[/] {a.label}  |  {b.label}   (escape: close)")
            if wide:
                with Horizontal(id="compare-body"):
                    with VerticalScroll(id="compare-left"):
                        yield from self._numbers()
                    yield PlotWidget(id="compare-plot")
            else:
                with VerticalScroll(id="compare-left", classes="-narrow"):
                    yield Static(self.table, id="compare-table")
                    yield PlotWidget(id="compare-plot")
                    yield self._diff()

    def _numbers(self) -> ComposeResult:
        yield Static(self.table, id="compare-table")
        yield self._diff()

    def _diff(self) -> Static:
        return Static(
            Syntax(self.diff_text or "(identical configs)", "diff", theme="ansi_dark"),
            id="compare-diff",
        )

    def on_mount(self) -> None:
        need = self.app.console.measure(self.table).maximum
        self.query_one("#compare-table").styles.width = need
        left = self.query_one("#compare-left")
        if not left.has_class("-narrow"):
            left.styles.width = need + 2
        draw(self.query_one("#compare-plot", PlotWidget), self.figure, self.app.legend_shown())  # type: ignore[attr-defined]


class ImageScreen(ModalScreen[None]):
    """The saved PNG, through textual-image (Kitty / Sixel graphics, or coloured half cells)."""

    BINDINGS = [Binding("escape", "dismiss", "Close")]
    DEFAULT_CSS = "ImageScreen {" + _BOX + "} ImageScreen .img { height: 1fr; width: 1fr; }"

    def __init__(self, path: Path):
        super().__init__()
        self.path = path

    def compose(self) -> ComposeResult:
        from textual_image.widget import Image

        with Vertical():
            yield Label(f"[b]{self.path.name}[/]  {self.path.parent}  (escape: close)")
            yield Image(self.path, classes="img")


class HelpScreen(ModalScreen[None]):
    """Every key that works where the focus is: the focused widget's, its containers' and the
    app's (``rows``: key, what it does, where it is bound, enabled)."""

    BINDINGS = [Binding("escape,f1,question_mark,q", "dismiss", "Close")]
    DEFAULT_CSS = "HelpScreen {" + _BOX + "}"

    def __init__(self, rows: list[tuple[str, str, str, bool]]):
        super().__init__()
        self.rows = rows

    def compose(self) -> ComposeResult:
        t = Table(box=None, header_style="bold", pad_edge=False)
        t.add_column("key", style="bold", no_wrap=True)
        t.add_column("does")
        t.add_column("where", style="dim", no_wrap=True)
        for key, desc, where, enabled in self.rows:
            t.add_row(key, desc if enabled else f"{desc} (not now)", where)
        t.add_row("tab / shift+tab", "next / previous control", "everywhere")
        t.add_row("ctrl+p", "command palette: every action by name", "everywhere")
        with Vertical():
            yield Label("[b]Keys here[/] (escape, F1 or ? closes)")
            with VerticalScroll():
                yield Static(t, id="help-table")


#: at most this many points drawn per part in the terminal preview (evenly taken)
PREVIEW_POINTS = 3000


def preview_figure(cfg: Any) -> tuple[Any, dict[str, int]]:
    """The initial particles of ``cfg`` as a figure of points, one curve per part (the case's
    parts, else the particle groups), x against y (a 3D case from the side: the lattice layer
    through the middle of its depth, as ``sphframe preview`` draws it, since a projection shows
    only the tank's side walls), and the count of each part (all its particles). Built, not
    run."""
    import numpy as np

    from sphframe.io.preview import initial_particles, labels, lattice_slice

    from ..tracked import Curve, Figure

    particles = initial_particles(cfg)
    lab, names = labels(cfg.scene, particles)
    x = particles["x"]
    title = f"{cfg.scene.kind}: {particles.n:,} particles"
    shown = np.ones(len(x), dtype=bool)
    if x.shape[1] == 3 and len(x):
        mid_z = 0.5 * (float(x[:, 2].min()) + float(x[:, 2].max()))
        shown, layer = lattice_slice(x, 2, mid_z, float(cfg.scene.spacing()))
        title += f", side view: slice z = {layer:.4g} m"
    colours = ["cyan", "grey50", "red", "yellow", "green", "magenta", "blue", "white"]
    markers = "o#x+*%@&"  # told apart in a capture without colours too
    curves, counts = [], {}
    for i, name in enumerate(names):
        counts[name] = int((lab == i).sum())
        rows = np.flatnonzero((lab == i) & shown)
        if rows.size > PREVIEW_POINTS:
            rows = rows[:: -(-rows.size // PREVIEW_POINTS)]
        curves.append(
            Curve(
                f"{name} ({counts[name]:,})",
                x[rows, 0].tolist(),
                x[rows, 1].tolist(),
                style="points",
                colour=colours[i % len(colours)],
                marker=markers[i % len(markers)],
            )
        )
    lo, hi = x.min(axis=0), x.max(axis=0)
    pad = 0.05 * float(max(hi[0] - lo[0], hi[1] - lo[1]))
    fig = Figure(
        title,
        "x [m]",
        "y [m]",
        curves,
        xlim=(float(lo[0]) - pad, float(hi[0]) + pad),
        ylim=(float(lo[1]) - pad, float(hi[1]) + pad),
        legend="topright",
    )
    return fig, counts


class PreviewScreen(ModalScreen[None]):
    """The particles a run would start from, coloured by part, drawn in the terminal before
    running (what ``sphframe preview`` writes as a PNG)."""

    BINDINGS = [Binding("escape,f5,q", "dismiss", "Close")]
    DEFAULT_CSS = "PreviewScreen {" + _BOX + "} PreviewScreen PlotWidget { height: 1fr; }"

    def __init__(self, fig: Any, counts: dict[str, int]):
        super().__init__()
        self.fig, self.counts = fig, counts

    def compose(self) -> ComposeResult:
        parts = ", ".join(f"{k} {v:,}" for k, v in self.counts.items())
        with Vertical():
            yield Label(f"[b]{self.fig.title}[/]  ({parts}; escape closes)", id="preview-title")
            yield PlotWidget(id="preview-plot")

    def on_mount(self) -> None:
        draw(self.query_one("#preview-plot", PlotWidget), self.fig)
