"""The config reference, generated from the pydantic models: a Sphinx extension and a command.

sphframe's own docs (``docs/config.rst``) and a third-party package's docs document plugins the
same way, from the installed models at build time, so the reference cannot drift from the code.
In the package's Sphinx ``conf.py``::

    extensions = ["sphframe.sphinxext"]

and in a page (reStructuredText, or a MyST page inside an ``{eval-rst}`` block)::

    .. sphframe-plugins::
       :distribution: sphframe-scalar

    .. sphframe-scenes::

(``sphframe-api`` writes sphframe's own API reference, from :data:`sphframe.api.__all__`.)

``sphframe-plugins`` writes one section per plugin (optionally only those of ``:group:`` and
of ``:distribution:``): its summary and a table of its fields with type, default, unit, bounds
and description; ``sphframe-scenes`` writes each scene's config sections with the plugin each
section defaults to, and the fields of the core sections (``time_step``, ``output``).

Without Sphinx, ``python -m sphframe.sphinxext [--distribution NAME] [--group GROUP]`` prints
the same reStructuredText.

Units and bounds come from the fields themselves: the unit is the description's trailing
``[...]`` (``"time step [s]"``), the bounds are the field's ``gt``/``ge``/``lt``/``le``.
"""

from __future__ import annotations

import abc
import argparse
import enum
import re
import sys
import types
import typing
from collections.abc import Iterable
from typing import Any, Literal

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from sphframe import registry

_UNIT = re.compile(r"\s*\[([^\[\]]*)\]\s*$")


def split_unit(description: str | None) -> tuple[str, str]:
    """A field description and its unit: ``"time step [s]"`` gives ``("time step", "s")``;
    ``[-]`` (dimensionless) gives ``"-"``; no brackets give ``""``."""
    text = description or ""
    m = _UNIT.search(text)
    if not m:
        return text.strip(), ""
    return text[: m.start()].strip(), m.group(1).strip()


def bounds_text(fi: FieldInfo) -> str:
    """The field's numeric bounds as ``> 0, <= 10`` (empty when it has none)."""
    out = []
    for m in fi.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                out.append(f"{sym} {v:g}" if isinstance(v, (int, float)) else f"{sym} {v}")
    return ", ".join(out)


def type_text(annotation: Any) -> str:
    """A field's type as a reader writes it in TOML terms: ``float``, ``int | None``,
    ``"a" | "b"`` for a literal, ``list[float]``."""
    if annotation is None or annotation is type(None):
        return "None"
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is Literal:
        return " | ".join(_literal(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        return " | ".join(type_text(a) for a in args)
    if origin is typing.Annotated:
        return type_text(args[0])
    if origin in (list, tuple, dict, set):
        inner = ", ".join(type_text(a) for a in args if a is not Ellipsis)
        return f"{origin.__name__}[{inner}]" if inner else origin.__name__
    if isinstance(annotation, type):
        if issubclass(annotation, enum.Enum):
            return " | ".join(_literal(e.value) for e in annotation)
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def _literal(value: Any) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


def default_text(fi: FieldInfo) -> str:
    """The default as TOML would write it (``required`` when there is none)."""
    if fi.is_required():
        return "required"
    value = fi.get_default(call_default_factory=True)
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, BaseModel):
        return "(its fields' defaults)"
    if isinstance(value, enum.Enum):
        return _literal(value.value)
    if value is PydanticUndefined:  # pragma: no cover - is_required() covers it
        return "required"
    return repr(value)


_QUOTED = re.compile(r"(:[a-z:]+:`[^`]*`|``[^`]*``|`[^`]*`)")


def _cell(text: str) -> str:
    """A description as one line of reStructuredText: roles and literals kept as they are,
    and outside them the characters that would start markup by accident escaped (``|dv|``
    is not a substitution, ``a*b`` no emphasis). An empty cell is written ``-``."""
    parts = _QUOTED.split(" ".join(text.split()))
    for i in range(0, len(parts), 2):  # the text between roles and literals
        parts[i] = re.sub(r"([|*_\\])", r"\\\1", parts[i])
    return "".join(parts) or "\\-"


def _literal_cell(text: str) -> str:
    return f"``{text}``" if text else "\\-"


def fields_table(model: type[BaseModel], *, skip: Iterable[str] = ("kind",)) -> list[str]:
    """A ``list-table`` of a model's fields: name, type, default, unit, bounds, description."""
    rows = [
        (name, fi) for name, fi in model.model_fields.items() if name not in skip and not fi.exclude
    ]
    if not rows:
        return ["No parameters.", ""]
    lines = [
        ".. list-table::",
        "   :header-rows: 1",
        "   :widths: 14 14 12 8 10 42",
        "",
        "   * - field",
        "     - type",
        "     - default",
        "     - unit",
        "     - bounds",
        "     - description",
    ]
    for name, fi in rows:
        description, unit = split_unit(fi.description)
        lines += [
            f"   * - ``{fi.alias or name}``",
            f"     - {_literal_cell(type_text(fi.annotation))}",
            f"     - {_literal_cell(default_text(fi))}",
            f"     - {_literal_cell(unit)}",
            f"     - {_literal_cell(bounds_text(fi))}",
            f"     - {_cell(description)}",
        ]
    return [*lines, ""]


def _heading(text: str, char: str) -> list[str]:
    return [text, char * max(len(text), 3), ""]


def _first_paragraph(doc: str | None) -> str:
    """A docstring's first paragraph, and the block after it when the paragraph introduces it
    (ends with a colon: a formula)."""
    import inspect

    paragraphs = inspect.cleandoc(doc or "").split("\n\n")
    text = paragraphs[0]
    if text.rstrip().endswith(":") and len(paragraphs) > 1:
        text += "\n\n" + paragraphs[1]
    return text


def plugins_rst(
    distribution: str | None = None, groups: Iterable[str] | None = None, level: str = "-"
) -> list[str]:
    """One section per plugin (of ``distribution``, of ``groups``): the first paragraph of its
    docstring and its fields table; broken plugins are listed with their error."""
    lines: list[str] = []
    for group in groups or registry.GROUPS:
        found = [
            pi
            for _, pi in sorted(registry.discover(group).items())
            if distribution is None or pi.distribution == distribution
        ]
        if not found:
            continue
        lines += _heading(f"{group} (``{registry.GROUPS[group]}``)", level)
        for pi in found:
            lines += [f".. _sphframe-{group}-{pi.name}:", ""]
            lines += _heading(f"``{pi.name}``", _SUBLEVEL[level])
            lines += [f"*{pi.distribution} {pi.version}*, ``{pi.value}``", ""]
            if pi.cls is None:
                lines += [f"Not usable: {_cell(pi.error or pi.status)}", ""]
                continue
            lines += [_first_paragraph(pi.cls.__doc__), ""]
            lines += fields_table(pi.cls)
    return lines


_SUBLEVEL = {"=": "-", "-": "~", "~": "^", "^": '"'}


def scenes_rst(level: str = "-") -> list[str]:
    """Each scene's config sections, the plugin each defaults to, then the core sections'
    fields (``time_step``'s two policies and ``output``)."""
    from sphframe.config.models import AdaptiveTimeStep, FixedTimeStep, OutputConfig
    from sphframe.config.pipeline import defaults_for

    lines: list[str] = []
    for name in registry.available("scenes"):
        cls = registry.get("scenes", name)
        defaults = defaults_for(name)
        lines += _heading(f"Scene ``{name}``", level)
        lines += [_first_paragraph(cls.__doc__), ""]
        lines += [
            ".. list-table::",
            "   :header-rows: 1",
            "   :widths: 20 80",
            "",
            "   * - section",
            "     - default",
            "   * - ``scene``",
            f"     - its fields: :ref:`sphframe-scenes-{name}`",
        ]
        for section in (*cls.sections, "output"):
            value = defaults.get(section)
            if isinstance(value, list):
                shown = ", ".join(f"``{v.get('kind')}``" for v in value) or "(none)"
            elif isinstance(value, dict) and "kind" in value:
                shown = f"``{value['kind']}``"
            else:
                shown = "(its fields' defaults)"
            lines += [f"   * - ``{section}``", f"     - {shown}"]
        lines.append("")
    lines += _heading("Section ``time_step``", level)
    for model in (FixedTimeStep, AdaptiveTimeStep):
        kind = model.model_fields["kind"].default
        lines += _heading(f'``kind = "{kind}"``', _SUBLEVEL[level])
        lines += [_first_paragraph(model.__doc__), ""]
        lines += fields_table(model)
    lines += _heading("Section ``output``", level)
    lines += [_first_paragraph(OutputConfig.__doc__), ""]
    lines += fields_table(OutputConfig, skip=())
    return lines


def api_rst(level: str = "-") -> list[str]:
    """The API reference as autodoc directives, derived from :data:`sphframe.api.__all__` at
    build time (so a moved module moves here too): the plugin interfaces where they are
    defined, then the rest of :mod:`sphframe.api`, then each module it names."""
    import types as _types

    from sphframe import api, interfaces

    in_interfaces = [n for n in api.__all__ if n in interfaces.__all__]
    modules = [(n, getattr(api, n)) for n in api.__all__]
    modules = [(n, m) for n, m in modules if isinstance(m, _types.ModuleType)]
    lines = _heading("The plugin interfaces", level)
    lines += [
        ".. automodule:: sphframe.interfaces",
        "   :members:",
        "   :imported-members:",
        "",
        f".. autoclass:: {interfaces.PluginSpec.__module__}.PluginSpec",
        "   :members:",
        "",
    ]
    # autodoc does not list data (a tuple of names) imported into a module: named one by one
    data = [
        n
        for n in api.__all__
        if n not in in_interfaces
        and not isinstance(getattr(api, n), (type, _types.ModuleType))
        and not callable(getattr(api, n))
    ]
    lines += _heading("``sphframe.api``", level)
    lines += [
        ".. automodule:: sphframe.api",
        "   :members:",
        "   :undoc-members:",
        "   :imported-members:",
        f"   :exclude-members: {', '.join(in_interfaces + data)}",
        "",
    ]
    for name in data:
        lines += [f".. autodata:: sphframe.api.{name}", ""]
    lines += _heading("The modules it names", level)
    for name, module in modules:
        lines += _heading(f"``{name}`` (:mod:`{module.__name__}`)", _SUBLEVEL[level])
        lines += [f".. automodule:: {module.__name__}", "   :members:", "   :undoc-members:", ""]
    return lines


# ---- Sphinx ---------------------------------------------------------------------------------
def _directives() -> tuple[type, type, type]:
    from docutils import nodes
    from docutils.parsers.rst import directives
    from docutils.statemachine import StringList
    from sphinx.util.docutils import SphinxDirective
    from sphinx.util.nodes import nested_parse_with_titles

    class _Generated(SphinxDirective, abc.ABC):
        has_content = False

        @abc.abstractmethod
        def lines(self) -> list[str]:
            """The reStructuredText the directive stands for, an item a line."""

        def run(self) -> list[Any]:
            node = nodes.section()
            node.document = self.state.document
            source = f"<{self.name} directive>"
            # one item a line: a docstring's paragraph spans several
            lines = [ln for item in self.lines() for ln in item.split("\n")]
            content = StringList(lines, source=source)
            nested_parse_with_titles(self.state, content, node)
            return list(node.children)

    class PluginsDirective(_Generated):
        option_spec = {
            "distribution": directives.unchanged,
            "group": directives.unchanged,
            "level": directives.single_char_or_unicode,
        }

        def lines(self) -> list[str]:
            group = self.options.get("group")
            return plugins_rst(
                self.options.get("distribution"),
                [group] if group else None,
                self.options.get("level", "-"),
            )

    class ScenesDirective(_Generated):
        option_spec = {"level": directives.single_char_or_unicode}

        def lines(self) -> list[str]:
            return scenes_rst(self.options.get("level", "-"))

    class ApiDirective(_Generated):
        option_spec = {"level": directives.single_char_or_unicode}

        def lines(self) -> list[str]:
            return api_rst(self.options.get("level", "-"))

    return PluginsDirective, ScenesDirective, ApiDirective


def setup(app: Any) -> dict[str, Any]:
    """Sphinx entry point: registers the ``sphframe-plugins``, ``sphframe-scenes`` and
    ``sphframe-api`` directives."""
    from sphframe.version import __version__

    plugins, scenes, api = _directives()
    app.add_directive("sphframe-plugins", plugins)
    app.add_directive("sphframe-scenes", scenes)
    app.add_directive("sphframe-api", api)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m sphframe.sphinxext",
        description="Print the config reference of the installed plugins as reStructuredText.",
    )
    p.add_argument("--distribution", default=None, help="only this distribution's plugins")
    p.add_argument("--group", choices=list(registry.GROUPS), default=None)
    p.add_argument("--scenes", action="store_true", help="each scene's sections instead")
    args = p.parse_args(argv)
    if args.scenes:
        lines = scenes_rst()
    else:
        lines = plugins_rst(args.distribution, [args.group] if args.group else None)
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
