"""The plugin picker: the installed plugins of one group, from the registry.

Each entry shows the plugin's name, its one-line summary, and the distribution and version
that provide it. Broken plugins (an import error, a bad class) and names claimed by two
distributions are listed too, disabled, with the reason, as ``sphframe plugins`` lists them.
"""

from __future__ import annotations

from dataclasses import dataclass

from rich.text import Text
from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Input, Label, OptionList
from textual.widgets.option_list import Option

from sphframe import registry
from sphframe.text import first_sentence


@dataclass
class Entry:
    name: str
    summary: str
    distribution: str = ""
    version: str = ""
    problem: str = ""  # why it cannot be picked (broken, clash); "" when usable


def group_entries(group: str) -> list[Entry]:
    """Every plugin of a registry group, usable ones first, each with its provenance."""
    out = []
    for name, pi in sorted(registry.discover(group).items()):
        problem = ""
        if pi.status == "broken":
            problem = f"broken: {pi.error}"
        elif pi.status == "clash":
            problem = f"also claimed by {', '.join(pi.clash_with)}"
        out.append(Entry(name, pi.summary, pi.distribution, pi.version, problem))
    return sorted(out, key=lambda e: (bool(e.problem), e.name))


def gauge_entries() -> list[Entry]:
    """The gauge kinds (``[[gauges]]``), each with its docstring's first sentence."""
    import sphframe
    from sphframe.config.gauges import GAUGE_KINDS

    return [
        Entry(kind, first_sentence(cls.__doc__ or ""), "sphframe", sphframe.__version__, "")
        for kind, cls in GAUGE_KINDS.items()
    ]


def time_step_entries() -> list[Entry]:
    import sphframe
    from sphframe.config.models import AdaptiveTimeStep, FixedTimeStep

    return [
        Entry(
            cls.model_fields["kind"].default,
            first_sentence(cls.__doc__ or ""),
            "sphframe",
            sphframe.__version__,
        )
        for cls in (FixedTimeStep, AdaptiveTimeStep)
    ]


def entry_text(e: Entry, current: bool = False) -> Text:
    t = Text()
    t.append(("● " if current else "  ") + e.name, style="bold" if not e.problem else "")
    where = f"{e.distribution} {e.version}".strip()
    if where:
        t.append(f"  {where}", style="dim")
    t.append("\n    ")
    if e.problem:
        t.append(e.problem, style="red")
    else:
        t.append(e.summary or "(no summary)")
    return t


def matches(e: Entry, text: str) -> bool:
    """Whether an entry is kept by the filter ``text``: every word in its name, summary or
    distribution (case ignored)."""
    hay = f"{e.name} {e.summary} {e.distribution}".lower()
    return all(w in hay for w in text.lower().split())


class PluginPicker(ModalScreen[str | None]):
    """Pick one plugin; returns its name, or ``None`` when dismissed. Typing filters the list
    (name, summary, distribution); up and down move in it, enter picks."""

    BINDINGS = [
        Binding("escape", "dismiss_none", "Close"),
        Binding("down", "move(1)", "Next", show=False, priority=True),
        Binding("up", "move(-1)", "Previous", show=False, priority=True),
    ]
    DEFAULT_CSS = """
    PluginPicker { align: center middle; }
    PluginPicker > Vertical { width: 90%; max-width: 100; height: auto; max-height: 90%;
                              border: thick $accent; background: $surface; padding: 0 1; }
    PluginPicker Label { width: 1fr; padding: 0 0 1 0; }
    PluginPicker Input { width: 1fr; margin: 0 0 1 0; }
    PluginPicker OptionList { height: auto; max-height: 100%; }
    """

    def __init__(self, title: str, entries: list[Entry], current: str | None = None):
        super().__init__()
        self.title_text, self.entries, self.current = title, entries, current
        self.shown: list[Entry] = list(entries)

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(
                f"[b]{self.title_text}[/]  (type to filter, enter: pick, escape: close; "
                "greyed: cannot be used)"
            )
            yield Input(placeholder="filter: type part of a name or summary", id="picker-filter")
            yield OptionList(*self._options(), id="picker-options")

    def _options(self) -> list[Option]:
        return [
            Option(entry_text(e, e.name == self.current), id=e.name, disabled=bool(e.problem))
            for e in self.shown
        ]

    def on_mount(self) -> None:
        ol = self.query_one(OptionList)
        for i, e in enumerate(self.entries):
            if e.name == self.current:
                ol.highlighted = i
                break
        self.query_one(Input).focus()

    @on(Input.Changed, "#picker-filter")
    def _filter(self, event: Input.Changed) -> None:
        self.shown = [e for e in self.entries if matches(e, event.value)]
        ol = self.query_one(OptionList)
        ol.clear_options()
        ol.add_options(self._options())
        usable = [i for i, e in enumerate(self.shown) if not e.problem]
        ol.highlighted = usable[0] if usable else None

    def action_move(self, by: int) -> None:
        ol = self.query_one(OptionList)
        ol.action_cursor_down() if by > 0 else ol.action_cursor_up()

    @on(Input.Submitted, "#picker-filter")
    def _submitted(self) -> None:
        ol = self.query_one(OptionList)
        if ol.highlighted is not None:
            option = ol.get_option_at_index(ol.highlighted)
            if not option.disabled:
                self.dismiss(option.id)

    @on(OptionList.OptionSelected)
    def _picked(self, event: OptionList.OptionSelected) -> None:
        self.dismiss(event.option.id)

    def action_dismiss_none(self) -> None:
        self.dismiss(None)
