"""Config editing: the scene's sections on the left, the selected section's form on the right.

Only the sections the chosen scene uses are listed (the diffusion scene has no equation of
state, gravity or velocity). A section with a plugin has a picker (its ``kind``) above the
form generated from that plugin's model; list sections (equations, boundaries) have one block
per item with buttons to move it up or down or remove it, and an *add* button. Every change
is validated at once; problems appear at their field and in the status line, and Run is
disabled while there are any.
"""

from __future__ import annotations

import typing
from typing import Any

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.message import Message
from textual.widget import Widget
from textual.widgets import Button, Label, ListItem, ListView, OptionList, Static

from sphframe import registry
from sphframe.config.models import SECTION_GROUPS
from sphframe.text import first_sentence

from ..draft import Draft, raw_name, toml_value
from ..widgets.form import FOCUS_MARK, FieldEdited, FieldRow, model_rows, widget_id
from ..widgets.picker import (
    Entry,
    PluginPicker,
    gauge_entries,
    group_entries,
    time_step_entries,
)

LIST_SECTIONS = ("equations", "boundaries", "gauges")


def union_kinds(annotation: Any) -> dict[str, type] | None:
    """``{kind: model}`` of a field annotated ``list[A | B | ...]`` of pydantic models told
    apart by a ``kind`` literal (the case scene's ``geometry``), else None."""
    if typing.get_origin(annotation) is not list:
        return None
    (item,) = typing.get_args(annotation) or (None,)
    while typing.get_origin(item) is typing.Annotated:
        item = typing.get_args(item)[0]
    members = typing.get_args(item)
    out: dict[str, type] = {}
    for m in members:
        field = getattr(m, "model_fields", {}).get("kind")
        if field is None or not isinstance(field.default, str):
            return None
        out[field.default] = m
    return out or None


def scene_lists(scene: str) -> dict[str, dict[str, type]]:
    """The scene's own list fields of kinds (``geometry`` of the case scene), by name."""
    if scene not in registry.available("scenes"):
        return {}
    cls = registry.get("scenes", scene)
    out = {}
    for name, fi in cls.model_fields.items():
        kinds = union_kinds(fi.annotation)
        if kinds:
            out[fi.alias or name] = kinds
    return out


def list_section(path: str) -> str:
    """The list a path's item belongs to: ``equations.2`` in ``equations``,
    ``scene.geometry.1`` in ``scene.geometry``; a section's own path otherwise."""
    keys = path.split(".")
    if keys[0] == "scene" and len(keys) > 1 and not keys[1].isdigit():
        return f"scene.{keys[1]}"
    return keys[0]


class OpButton(Button):
    """A button that carries what it does: ``(op, section, index)``."""

    def __init__(self, label: str, op: str, section: str, index: int = -1, **kw: Any):
        super().__init__(label, compact=True, **kw)
        self.op, self.section, self.index = op, section, index


def model_for(section: str, kind: str) -> type | None:
    """The pydantic model of one section's plugin (``None`` when ``kind`` is not usable)."""
    from sphframe.config.models import AdaptiveTimeStep, FixedTimeStep, OutputConfig

    if section == "output":
        return OutputConfig
    if section == "time_step":
        return {"fixed": FixedTimeStep, "adaptive": AdaptiveTimeStep}.get(kind)
    if section == "gauges":
        from sphframe.config.gauges import GAUGE_KINDS

        return GAUGE_KINDS.get(kind)
    if section.startswith("scene."):
        return _nested_kinds(section).get(kind)
    group = "scenes" if section == "scene" else SECTION_GROUPS.get(section)
    if group is None or kind not in registry.available(group):
        return None
    return registry.get(group, kind)


def entries_for(section: str) -> list[Entry]:
    if section == "time_step":
        return time_step_entries()
    if section == "gauges":
        return gauge_entries()
    if section.startswith("scene."):
        import sphframe

        return [
            Entry(k, first_sentence(m.__doc__ or ""), "sphframe", sphframe.__version__, "")
            for k, m in _nested_kinds(section).items()
        ]
    return group_entries("scenes" if section == "scene" else SECTION_GROUPS[section])


_CURRENT_SCENE: list[str] = [""]


def _nested_kinds(section: str) -> dict[str, type]:
    return scene_lists(_CURRENT_SCENE[0]).get(section.split(".", 1)[1], {})


def _info_line(section: str, kind: str) -> str:
    for e in entries_for(section):
        if e.name == kind:
            where = f"  [{e.distribution} {e.version}]".rstrip() if e.distribution else ""
            return (e.problem or e.summary) + where
    return f"{kind!r} is not installed"


def unknown_rows(model: type, values: dict[str, Any], prefix: str) -> list[Widget]:
    """A row per key that ``model`` does not have (a misspelled ``h_facter``): its value, the
    problem, and a button that removes the key (the other edits stay)."""
    known = {"kind"} | {fi.alias or name for name, fi in model.model_fields.items()}
    out: list[Widget] = []
    for key, value in values.items():
        if key in known:
            continue
        path = f"{prefix}.{key}"
        out.append(
            Horizontal(
                Label(key, classes="name", markup=False),
                Static(f"= {toml_value(value)}  (not a parameter here)", markup=False),
                OpButton(
                    "✕ remove",
                    "unset",
                    path,
                    id=widget_id("unknown", path),
                    variant="error",
                    tooltip=f"remove {path} from the config",
                ),
                classes="unknown-key",
            )
        )
    return out


class KindRow(Vertical):
    """The plugin picker of one section or list item: a button showing the kind."""

    DEFAULT_CSS = """
    KindRow { height: auto; margin: 0 0 1 0; }
    KindRow > Horizontal { height: auto; }
    KindRow .name { width: 18; text-style: bold; }
    KindRow .info { color: $text-muted; padding-left: 2; }
    """

    def __init__(
        self,
        path: str,
        section: str,
        kind: str,
        extra: list[Widget] | None = None,
        label: str = "kind",
    ):
        super().__init__(id=widget_id("kindrow", path))
        self.path, self.section, self.kind, self.extra, self.label = (
            path,
            section,
            kind,
            extra or [],
            label,
        )

    def on_descendant_focus(self) -> None:
        self.query_one(".name", Label).update(f"{FOCUS_MARK}{self.label}")

    def on_descendant_blur(self) -> None:
        self.query_one(".name", Label).update(f" {self.label}")

    def compose(self) -> ComposeResult:
        with Horizontal():
            yield Label(f" {self.label}", classes="name", markup=False)
            yield OpButton(
                f"{self.kind} ▾",
                "kind",
                self.path,
                id=widget_id("kind", self.path),
                tooltip="pick another plugin (enter)",
            )
            yield from self.extra
        yield Static(_info_line(self.section, self.kind), classes="info", markup=False)


class FormScroll(VerticalScroll):
    """The form: up and down move between its rows, escape goes back to the section list."""

    BINDINGS = [
        Binding("down", "row(1)", "Next field", show=False, priority=True),
        Binding("up", "row(-1)", "Previous field", show=False, priority=True),
        Binding("escape", "sections", "Back to the sections", show=False),
    ]

    @staticmethod
    def _row_of(w: Widget) -> Widget:
        for a in w.ancestors_with_self:
            if isinstance(a, (FieldRow, KindRow)) or a.has_class("unknown-key"):
                return a
        return w

    def action_row(self, by: int) -> None:
        focused = self.app.focused
        if isinstance(focused, OptionList):  # an open Select's menu keeps its arrows
            focused.action_cursor_down() if by > 0 else focused.action_cursor_up()
            return
        chain = [w for w in self.screen.focus_chain if self in w.ancestors]
        firsts: list[Widget] = []  # the first control of each row, in order
        rows: list[Widget] = []
        for w in chain:
            row = self._row_of(w)
            if row not in rows:
                rows.append(row)
                firsts.append(w)
        if not firsts:
            return
        here = self._row_of(focused) if focused is not None else None
        i = rows.index(here) if here in rows else (-1 if by > 0 else len(rows))
        j = min(max(i + by, 0), len(rows) - 1)
        firsts[j].focus()

    def action_sections(self) -> None:
        self.app.query_one("#sections").focus()


class ConfigPane(Vertical):
    """The editor of one :class:`~sphframe_tui.draft.Draft` (``app.draft``)."""

    class Changed(Message):
        """The draft changed (an edit, a new scene, a file)."""

    def __init__(self, **kw: Any):
        super().__init__(**kw)
        self.section = "scene"

    @property
    def draft(self) -> Draft:
        return self.app.draft  # type: ignore[attr-defined]

    def compose(self) -> ComposeResult:
        with Horizontal(id="cfg-body"):
            yield ListView(id="sections")
            form = FormScroll(id="form")
            form.can_focus = False  # tab goes from the section list to the first field
            yield form
        with Horizontal(id="cfg-status"):
            yield Static("", id="validity", markup=False)
            yield Button(
                "Run ▶",
                id="run-button",
                variant="success",
                compact=True,
                tooltip="run this config (ctrl+r)",
            )

    async def on_mount(self) -> None:
        await self.reload()

    # ---- building -----------------------------------------------------------------------
    async def reload(self, section: str | None = None) -> None:
        """Rebuild the section list and the form (after a new draft or a structural edit)."""
        sections = self.draft.sections()
        if section is not None:
            self.section = section
        if self.section not in sections:
            self.section = "scene"
        lv = self.query_one("#sections", ListView)
        await lv.clear()
        await lv.extend(ListItem(Label(s, markup=False), id=f"sec-{s}") for s in sections)
        lv.index = sections.index(self.section)
        await self.build_form()

    async def build_form(self, focus: str | None = None) -> None:
        form = self.query_one("#form", VerticalScroll)
        with self.app.batch_update():
            await form.remove_children()
            await form.mount_all(self._section_widgets(self.section))
        self.refresh_validation()
        if focus:
            for w in form.query(f"#{focus}"):
                w.focus()
                break

    def _section_widgets(self, section: str) -> list[Widget]:
        d = self.draft
        _CURRENT_SCENE[0] = d.scene  # what model_for / entries_for of scene.NAME look in
        eff = d.effective()
        out: list[Widget] = [Static("", id="section-problems", markup=False)]
        if section in LIST_SECTIONS:
            return [*out, *self._list_block(section, eff.get(section) or [])]
        values = eff.get(section) or {}
        kind = str(values.get("kind", ""))
        if section != "output":
            out.append(
                KindRow(section, section, kind, label="scene" if section == "scene" else "kind")
            )
        model = model_for(section, kind)
        lists = scene_lists(kind) if section == "scene" else {}
        if model is not None:
            rows = model_rows(
                model, values, section, d.defaults_at(section, kind), d.derived_at(section)
            )
            # a scene's own list of kinds (the case's geometry) is edited as a list below
            out.extend(r for r in rows if r.spec.name not in lists)
            out.extend(unknown_rows(model, values, section))
        for name in lists:
            out.append(Static(f"{name}", classes="hint", markup=False))
            out.extend(self._list_block(f"scene.{name}", values.get(name) or []))
        return out

    def _list_block(self, section: str, items: list[dict[str, Any]]) -> list[Widget]:
        """One block per item of a list section (``equations``, ``gauges``, the case's
        ``scene.geometry``): its kind picker, up, down, remove, its fields; then + add."""
        d = self.draft
        kinds = len(entries_for(section))
        what = section.split(".")[-1]
        out: list[Widget] = [
            Static(
                f"{len(items)} {what} ({kinds} "
                + ("installed" if section in ("equations", "boundaries") else "kinds")
                + ": + add at the end); "
                + (
                    "evaluated by stage, then in this order"
                    if section == "equations"
                    else "each recorded at its own interval (every)"
                    if section == "gauges"
                    else "applied in this order"
                ),
                classes="hint",
                markup=False,
            )
        ]
        for i, item in enumerate(items):
            kind = str(item.get("kind", ""))
            path = f"{section}.{i}"
            extra = [
                OpButton("↑", "up", section, i, tooltip="move up"),
                OpButton("↓", "down", section, i, tooltip="move down"),
                OpButton("✕", "remove", section, i, tooltip="remove", variant="error"),
            ]
            out.append(KindRow(path, section, kind, extra, label=f"[{i}]"))
            model = model_for(section, kind)
            if model is not None:
                out.extend(
                    model_rows(model, item, path, d.defaults_at(path, kind), d.derived_at(path))
                )
                out.extend(unknown_rows(model, item, path))
        out.append(
            OpButton(
                f"+ add to {what}",
                "add",
                section,
                id=f"add-{section.replace('.', '-')}",
                variant="primary",
            )
        )
        return out

    async def goto_problem(self) -> None:
        """Show the section of the first problem and focus its field (after opening a file)."""
        d = self.draft
        if not d.problems:
            return
        where = d.problems[0].partition(": ")[0]
        dotted = where.replace("[", ".").replace("]", "")
        section = dotted.split(".")[0]
        if section not in d.sections():
            return
        if section != self.section:
            self.section = section
            self.query_one("#sections", ListView).index = d.sections().index(section)
            await self.build_form()
        form = self.query_one("#form")
        for wid in (
            widget_id("f", dotted),
            widget_id("unknown", dotted),
            widget_id("kind", section),
        ):
            for w in form.query(f"#{wid}"):
                w.focus()
                return

    # ---- validation ---------------------------------------------------------------------
    def refresh_validation(self) -> None:
        d = self.draft
        shown: set[str] = set()
        eff = d.effective()
        for row in self.query(FieldRow):
            row.set_value(d.value(row.path, eff))  # its changed mark follows
            lines = d.problems_at(row.path)
            shown.update(lines)
            row.show_problems(lines)
        rest = [ln for ln in d.problems_in(self.section) if ln not in shown]
        for sp in self.query("#section-problems"):
            sp.update("\n".join(rest))
            sp.display = bool(rest)
        for s in d.sections():
            for item in self.query(f"#sec-{s}"):
                item.set_class(bool(d.problems_in(s)), "-invalid")
                lab = item.query_one(Label)
                mark = "✗" if d.problems_in(s) else " "
                lab.update(("▸" if s == self.section else " ") + mark + " " + s)
        v = self.query_one("#validity", Static)
        running = bool(getattr(self.app, "running", False))
        if d.valid:
            v.update("✓ valid" + ("  (a run is going on)" if running else "  ctrl+r: run"))
            v.set_class(False, "-invalid")
        else:
            more = f"  (+{len(d.problems) - 1} more)" if len(d.problems) > 1 else ""
            v.update(f"✗ {d.problems[0]}{more}")
            v.set_class(True, "-invalid")
        self.query_one("#run-button", Button).disabled = not d.valid or running

    # ---- events -------------------------------------------------------------------------
    @on(ListView.Highlighted, "#sections")
    async def _section_picked(self, event: ListView.Highlighted) -> None:
        if event.item is None or event.item.id is None:
            return
        section = event.item.id.removeprefix("sec-")
        if section != self.section:
            self.section = section
            await self.build_form()  # also marks the section in the list

    @on(FieldEdited)
    def _edited(self, event: FieldEdited) -> None:
        event.stop()
        if event.raw is None:
            self.draft.unset(event.path)
        else:
            self.draft.set(event.path, event.raw)
        if event.reset:  # the form shows the default (or the derived value) again
            self.run_worker(self._structural(widget_id("f", event.path)))
            return
        self.refresh_validation()
        self._refresh_derived()
        self.post_message(self.Changed())

    def _refresh_derived(self) -> None:
        """The hints of the fields the config derives (t_end from T_end) after an edit; a
        config that does not validate derives nothing and leaves the last hints."""
        if not self.draft.valid:
            return
        for row in self.query(FieldRow):
            if row.spec.optional:
                parent = row.path.rpartition(".")[0]
                row.set_derived(self.draft.derived_at(parent).get(row.spec.name))

    @on(OpButton.Pressed)
    async def _op(self, event: Button.Pressed) -> None:
        b = event.button
        if not isinstance(b, OpButton):
            return
        event.stop()
        d = self.draft
        if b.op == "kind":
            self.pick_kind(b.section)
        elif b.op == "add":
            self.pick_kind(b.section, add=True)
        elif b.op == "unset":  # a key the plugin does not have
            d.unset(b.section)
            await self._structural(None)
        elif b.op == "remove":
            d.remove_item(b.section, b.index)
            await self._structural(f"add-{b.section.replace('.', '-')}")
        elif b.op in ("up", "down"):
            j = d.move_item(b.section, b.index, -1 if b.op == "up" else 1)
            await self._structural(widget_id("kind", f"{b.section}.{j}"))

    async def _structural(self, focus: str | None) -> None:
        await self.build_form(focus=focus)
        self.post_message(self.Changed())

    def pick_kind(self, path: str, add: bool = False) -> None:
        """Open the plugin picker for ``path`` (a section or ``equations.2``)."""
        section = list_section(path)
        current = None if add else self.draft.value(f"{path}.kind")
        title = f"add to {section}" if add else "scene" if section == "scene" else f"{path}: plugin"

        async def done(kind: str | None) -> None:
            if kind is None:
                return
            if add:
                self.draft.add_item(section, kind)
                n = len(self.draft.list_items(section)) - 1
                await self._structural(widget_id("kind", f"{section}.{n}"))
            elif section == "scene":
                if kind != self.draft.scene:
                    await self.app.new_scene(kind)  # type: ignore[attr-defined]
            elif kind != current:
                self.draft.set(f"{path}.kind", raw_name(kind))
                await self._structural(widget_id("kind", path))

        self.app.push_screen(PluginPicker(title, entries_for(section), current), done)
