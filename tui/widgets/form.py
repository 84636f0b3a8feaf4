"""A parameter form generated from a pydantic model: one row per field, one widget per type.

* ``bool`` -> :class:`~textual.widgets.Switch`;
* ``Literal[...]`` or an ``Enum`` -> :class:`~textual.widgets.Select`;
* ``int`` / ``float`` (optionally ``| None``) -> a number or integer :class:`Input` whose help
  line gives the range from the field's constraints (``> 0, <= 10``);
* anything else (``str``, ``list[float]``, ...) -> a text input whose value is TOML, as the
  VALUE of ``--set PATH=VALUE`` (``[0.01, 0.05]`` for a list).

Each row shows the field's description (units in brackets), its default and its range, and
under it the validation problems at its path in the ``path: message`` form the CLI prints.
Rows post :class:`FieldEdited` with the override to apply; the form never edits the config.
"""

from __future__ import annotations

import enum
import types
import typing
from dataclasses import dataclass
from typing import Any, Literal

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Input, Label, Select, Static, Switch

from sphframe.text import plain_text

from ..draft import toml_value


def widget_id(prefix: str, dotted: str) -> str:
    """A DOM id for a path: ``f-equations-2-gamma``."""
    return f"{prefix}-" + dotted.replace(".", "-")


@dataclass
class FieldSpec:
    """How one pydantic field is edited."""

    name: str  # the key in the config (the alias, if the field has one)
    kind: str  # bool, int, float, choice, text
    optional: bool
    choices: tuple[Any, ...]
    default: Any
    description: str
    bounds: str

    @property
    def help(self) -> str:
        bits = []
        if self.default is not None and self.default is not ...:
            bits.append(f"default {_show(self.default)}")
        elif self.optional:
            bits.append("empty: derived")
        if self.bounds:
            bits.append(self.bounds)
        tail = f" ({'; '.join(bits)})" if bits else ""
        return f"{self.description or ''}{tail}".strip()


def _show(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    if isinstance(v, (list, dict)):
        return toml_value(v)
    return repr(v) if isinstance(v, float) else str(v)  # repr: the shortest exact float


def _show_derived(v: Any) -> str:
    """A derived value as a hint: six significant digits for a float (the dam break's t_end,
    0.18889769572321755 s, is not to be read to 17 digits; it is not typed back in)."""
    return f"{v:.6g}" if isinstance(v, float) else _show(v)


def _bounds(metadata: list[Any]) -> str:
    out = []
    for m in metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                out.append(f"{sym} {v:g}" if isinstance(v, (int, float)) else f"{sym} {v}")
    return ", ".join(out)


def field_spec(name: str, fi: Any) -> FieldSpec:
    """The editing widget for a pydantic ``FieldInfo``."""
    ann = fi.annotation
    optional = False
    origin = typing.get_origin(ann)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(ann) if a is not type(None)]
        optional = len(args) < len(typing.get_args(ann))
        ann = args[0] if len(args) == 1 else ann
        origin = typing.get_origin(ann)
    choices: tuple[Any, ...] = ()
    if origin is Literal:
        kind, choices = "choice", typing.get_args(ann)
    elif isinstance(ann, type) and issubclass(ann, enum.Enum):
        kind, choices = "choice", tuple(e.value for e in ann)
    elif ann is bool:
        kind = "bool"
    elif ann is int:
        kind = "int"
    elif ann is float:
        kind = "float"
    else:
        kind = "text"
    default = fi.get_default(call_default_factory=True) if not fi.is_required() else ...
    return FieldSpec(
        fi.alias or name,
        kind,
        optional,
        choices,
        default,
        plain_text(fi.description or ""),
        _bounds(list(fi.metadata)),
    )


def editable_fields(model: type) -> list[FieldSpec]:
    """The fields a user edits: all but ``kind`` and those excluded from dumps."""
    out = []
    for name, fi in model.model_fields.items():
        if name == "kind" or fi.exclude:
            continue
        out.append(field_spec(name, fi))
    return out


class FieldEdited(Message):
    """A row's value changed: apply ``path=raw`` (``raw`` None: remove the value); ``reset``:
    the user asked for the default back (the form shows it again)."""

    def __init__(self, path: str, raw: str | None, reset: bool = False):
        super().__init__()
        self.path, self.raw, self.reset = path, raw, reset


def _text_of(spec: FieldSpec, value: Any) -> str:
    if value is None or value is ...:  # ...: a required field not set yet (a gauge's name)
        return ""
    if spec.kind in ("int", "float"):
        return _show(value) if not isinstance(value, str) else value
    if spec.kind == "text" and isinstance(value, str):
        return value
    return toml_value(value)


#: the marks beside a field's name, visible in a capture without colours
FOCUS_MARK, CHANGED_MARK = "▸", "•"


class FieldRow(Vertical):
    """One parameter: name, editor, help line, problems.

    The name is marked ``▸`` while the row has focus and ``•`` while its value differs from the
    default (the scene's, or the plugin's own after a kind change); ctrl+z puts the default back.
    """

    BINDINGS = [Binding("ctrl+z", "reset", "Reset to default")]

    DEFAULT_CSS = """
    FieldRow { height: auto; margin: 0 0 1 0; }
    FieldRow > Horizontal { height: auto; }
    FieldRow .name { width: 18; padding: 0 1 0 0; text-style: bold; }
    FieldRow.-focus .name { text-style: bold reverse; }
    FieldRow .help { color: $text-muted; padding-left: 2; }
    FieldRow .error { color: $error; padding-left: 2; display: none; }
    FieldRow.-invalid .error { display: block; }
    FieldRow Input { width: 1fr; }
    FieldRow Select { width: 1fr; }
    """

    def __init__(
        self,
        path: str,
        spec: FieldSpec,
        value: Any,
        default: Any = ...,
        derived: Any = None,
        name_width: int = 18,
    ):
        super().__init__(id=widget_id("row", path))
        self.path, self.spec, self.value = path, spec, value
        #: the value the field has when the user sets nothing (``...``: the model's default)
        self.default = spec.default if default is ... else default
        self.derived, self.name_width = derived, name_width
        self._shown: str | None = None

    @property
    def changed(self) -> bool:
        """Whether the value differs from the default."""
        return self.value != self.default and not (self.value is None and self.spec.optional)

    def _name_text(self, focused: bool = False) -> str:
        mark = FOCUS_MARK if focused else " "
        return f"{mark}{self.spec.name}" + (f" {CHANGED_MARK}" if self.changed else "")

    def set_value(self, value: Any) -> None:
        """The config's value now (after an edit): updates the changed mark, not the editor."""
        if value is None and self.value is not None and self.spec.kind == "text":
            return  # a text being typed that does not parse yet
        self.value = value
        for name in self.query(".name"):
            name.update(self._name_text(self.has_class("-focus")))  # type: ignore[attr-defined]

    def _placeholder(self) -> str:
        """What an empty editor shows: "required", the value the config derives, or nothing."""
        if self.value is ...:
            return "required"
        if not self.spec.optional:
            return ""
        return "derived" if self.derived is None else f"derived: {_show_derived(self.derived)}"

    def set_derived(self, derived: Any) -> None:
        """The value the config now derives for this field (another field changed it: the dam
        break's t_end follows T_end): the empty editor's hint follows."""
        if derived == self.derived:
            return
        self.derived = derived
        for editor in self.query(Input):
            editor.placeholder = self._placeholder()

    def on_descendant_focus(self) -> None:
        self.set_class(True, "-focus")
        self.query_one(".name", Label).update(self._name_text(True))

    def on_descendant_blur(self) -> None:
        self.set_class(False, "-focus")
        self.query_one(".name", Label).update(self._name_text(False))

    def action_reset(self) -> None:
        self.post_message(FieldEdited(self.path, None, reset=True))

    def compose(self) -> ComposeResult:
        spec, value, wid = self.spec, self.value, widget_id("f", self.path)
        with Horizontal():
            name = Label(self._name_text(), classes="name", markup=False)
            name.styles.width = self.name_width
            yield name
            if spec.kind == "bool":
                yield Switch(value=bool(value), id=wid)
            elif spec.kind == "choice":
                options = [(_show(c), c) for c in spec.choices]
                yield Select(
                    options,
                    value=value if value in spec.choices else Select.BLANK,
                    allow_blank=value not in spec.choices,
                    id=wid,
                    compact=True,
                )
            else:
                text = _text_of(spec, value)
                self._shown = text
                kind = {"int": "integer", "float": "number"}.get(spec.kind, "text")
                yield Input(
                    text,
                    type=kind,
                    valid_empty=spec.optional,
                    id=wid,
                    placeholder=self._placeholder(),
                    select_on_focus=False,
                    compact=True,
                )
        yield Static(spec.help, classes="help", markup=False)
        yield Static("", classes="error", markup=False)

    def show_problems(self, lines: list[str]) -> None:
        self.set_class(bool(lines), "-invalid")
        self.query_one(".error", Static).update("\n".join(lines))

    # ---- edits -> FieldEdited -------------------------------------------------------------
    @on(Input.Changed)
    def _input(self, event: Input.Changed) -> None:
        event.stop()
        text = event.value.strip()
        if text == self._shown:
            return
        self._shown = text
        if not text and self.spec.optional:
            self.post_message(FieldEdited(self.path, None))
            return
        raw = text
        if self.spec.kind == "text" and isinstance(self.spec.default, str):
            raw = toml_value(text)  # a string field takes the text as it is
        self.post_message(FieldEdited(self.path, raw))

    @on(Switch.Changed)
    def _switch(self, event: Switch.Changed) -> None:
        event.stop()
        if event.value == bool(self.value) and self._shown is None:
            return
        self._shown = "set"
        self.post_message(FieldEdited(self.path, "true" if event.value else "false"))

    @on(Select.Changed)
    def _select(self, event: Select.Changed) -> None:
        event.stop()
        if event.value is Select.BLANK or (event.value == self.value and self._shown is None):
            return
        self._shown = "set"
        self.post_message(FieldEdited(self.path, toml_value(event.value)))


def model_rows(
    model: type,
    values: dict[str, Any],
    prefix: str,
    defaults: dict[str, Any] | None = None,
    derived: dict[str, Any] | None = None,
) -> list[FieldRow]:
    """A row per editable field of ``model``, showing ``values`` (the effective config);
    ``defaults``: the values when the user sets nothing (else the model's own); ``derived``:
    the values a validated config derived for fields left empty (dam break's ``t_end``)."""
    specs = editable_fields(model)
    # the longest name, its marks and a space: names never wrap
    width = max([18, *(len(sp.name) + 4 for sp in specs)])
    rows = []
    for spec in specs:
        default = (defaults or {}).get(spec.name, spec.default)
        rows.append(
            FieldRow(
                f"{prefix}.{spec.name}",
                spec,
                values.get(spec.name, spec.default),
                default,
                (derived or {}).get(spec.name),
                width,
            )
        )
    return rows
