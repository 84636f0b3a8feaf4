"""The field tables of docs/cases.md, generated from the models (so the page cannot drift).

::

    python -m sphframe_plugins.scenes.case.docs            # print the tables
    python -m sphframe_plugins.scenes.case.docs --write docs/cases.md

``--write`` replaces what stands between the page's ``<!-- fields: begin -->`` and
``<!-- fields: end -->`` markers; ``tests/unit/test_case_docs.py`` fails when the page's
tables differ from the models'.
"""

from __future__ import annotations

import sys
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel

BEGIN, END = "<!-- fields: begin -->", "<!-- fields: end -->"


def _type(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Literal:
        return " \\| ".join(f"`{a!r}`".replace("'", '"') for a in args)
    if origin is list:
        inner = args[0] if args else Any
        if typing.get_origin(inner) is typing.Annotated:
            inner = typing.get_args(inner)[0]
        return "list of points" if typing.get_origin(inner) is list else f"list of {_type(inner)}"
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        names = [_type(a) for a in args if a is not type(None)]
        return " \\| ".join(names) + (" or none" if type(None) in args else "")
    if annotation is float:
        return "number"
    if annotation is int:
        return "integer"
    if annotation is bool:
        return "true \\| false"
    if annotation is str:
        return "string"
    return getattr(annotation, "__name__", str(annotation))


def _default(field) -> str:
    if field.is_required():
        return "required"
    if field.default_factory is not None:
        return "(see below)"
    value = field.default
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"`{value!r}`".replace("'", '"')


def field_rows(model: type[BaseModel]) -> list[tuple[str, str, str, str]]:
    """``(field, type, default, description)`` of each field of ``model`` but ``kind``."""
    rows = []
    for name, f in model.model_fields.items():
        if name == "kind":
            continue
        ann = str(f.annotation)
        if name in getattr(model, "vectors", ()) or model.__name__ == "Domain":
            typ = "point"
        elif ann.startswith("list[float]"):
            typ = "vector" + (" or none" if "None" in ann else "")
        elif name == "geometry":
            typ = "list of parts (the kinds below)"
        else:
            typ = _type(f.annotation)
        rows.append((name, typ, _default(f), (f.description or "").replace("|", "\\|")))
    return rows


def table(model: type[BaseModel]) -> str:
    lines = ["| field | type | default | meaning [unit] |", "|---|---|---|---|"]
    lines += [f"| `{a}` | {b} | {c} | {d} |" for a, b, c, d in field_rows(model)]
    return "\n".join(lines)


def tables() -> str:
    """The Markdown of the case's own fields and of every part kind's."""
    from .models import PART_MODELS
    from .scene import Case, Domain

    out = ['### The case (`[scene]`, `kind = "case"`)', "", table(Case), ""]
    out += ["### `[scene.domain]`", "", table(Domain), ""]
    for model in PART_MODELS:
        kind = model.model_fields["kind"].default
        dims = " and ".join(f"{d}D" for d in model.dims)
        doc = " ".join((model.__doc__ or "").split()).replace("``", "`")
        out += [f"### `{kind}` ({model.role}, {dims})", "", doc, "", table(model), ""]
    return "\n".join(out).rstrip() + "\n"


def replace_block(text: str, block: str) -> str:
    """``text`` with the part between the markers replaced by ``block``."""
    i, j = text.index(BEGIN), text.index(END)
    return text[: i + len(BEGIN)] + "\n" + block + text[j:]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--write"] and len(argv) == 2:
        path = Path(argv[1])
        path.write_text(replace_block(path.read_text(), tables()))
        print(f"wrote {path}")
        return 0
    sys.stdout.write(tables())
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
