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
from textual.widgets import Label, OptionList
from textual.widgets.option_list import Option

from sphframe import registry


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


def time_step_entries() -> list[Entry]:
    import sphframe
    from sphframe.config.models import AdaptiveTimeStep, FixedTimeStep

    return [
        Entry(
            cls.model_fields["kind"].default,
            (cls.__doc__ or "").strip().splitlines()[0],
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


class PluginPicker(ModalScreen[str | None]):
    """Pick one plugin; returns its name, or ``None`` when dismissed."""

    BINDINGS = [Binding("escape", "dismiss_none", "Close")]
    DEFAULT_CSS = """
    PluginPicker { align: center middle; }
    PluginPicker > Vertical { width: 90%; max-width: 100; height: auto; max-height: 90%;
                              border: thick $accent; background: $surface; padding: 0 1; }
    PluginPicker Label { width: 1fr; padding: 0 0 1 0; }
    PluginPicker OptionList { height: auto; max-height: 100%; }
    """

    def __init__(self, title: str, entries: list[Entry], current: str | None = None):
        super().__init__()
        self.title_text, self.entries, self.current = title, entries, current

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(
                f"[b]{self.title_text}[/]  (enter: pick, escape: close; greyed: cannot be used)"
            )
            yield OptionList(
                *[
                    Option(
                        entry_text(e, e.name == self.current), id=e.name, disabled=bool(e.problem)
                    )
                    for e in self.entries
                ],
                id="picker-options",
            )

    def on_mount(self) -> None:
        ol = self.query_one(OptionList)
        for i, e in enumerate(self.entries):
            if e.name == self.current:
                ol.highlighted = i
                break
        ol.focus()

    @on(OptionList.OptionSelected)
    def _picked(self, event: OptionList.OptionSelected) -> None:
        self.dismiss(event.option.id)

    def action_dismiss_none(self) -> None:
        self.dismiss(None)
