"""The fenced code blocks of the Markdown docs, each with how the tests check it.

A block is checked by what its info string says (``toml``: a whole config; ``python``: run;
``console``, ``bash`` or none: each ``sphframe …`` command parsed), unless the line just above
its fence is a marker that says otherwise (CONTRIBUTING.md, "Docs", lists them)::

    <!-- check: fragment diffusion -->        TOML sections merged into that scene's config
    <!-- check: toml -->                      TOML parsed; entry-point groups must exist
    <!-- check: file PKG/MODULE.py -->        a file of an example package (imported)
    <!-- check: python; small A => B -->      run with each A replaced by B (a small size)
    <!-- check: python; prelude NAME -->      run after the setup NAME of the test
    <!-- check: python; argv 10 0.05 -->      run as a script with these arguments
    <!-- check: commands REASON -->           console: commands checked, output not (REASON)
    <!-- check: synopsis -->                  a usage line: each --option it names exists
    <!-- check: session -->                   each `$ sphframe …` run, its output compared
    <!-- check: output sphframe … -->         the block is that command's output, exactly
    <!-- check: excerpt PATH -->              TOML whose tables and list items are all in the
                                              config file PATH, which must validate
    <!-- check: skip REASON -->               not run here; REASON says why, or which test does

Options join with ``;``; ``small`` may be given several times.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: the pages whose examples are checked
PAGES = sorted(
    [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "examples").glob("*/README.md")]
)

_FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.S | re.M)
_MARKER = re.compile(r"<!--\s*check:\s*(.*?)\s*-->\s*$")

KINDS = (
    "config",
    "fragment",
    "excerpt",
    "toml",
    "file",
    "python",
    "commands",
    "synopsis",
    "session",
    "output",
    "skip",
)


@dataclass
class Block:
    """One fenced block: where it is, its info string, its text and how it is checked."""

    page: Path
    line: int
    info: str
    text: str
    kind: str
    arg: str = ""
    #: each ``; key value`` option of the marker (a key may repeat: ``small`` does)
    options: dict[str, list[str]] = field(default_factory=dict)

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def _default_kind(info: str) -> str:
    lang = info.split()[0] if info.split() else ""
    if lang.startswith("{"):
        return "skip"  # a MyST directive (toctree, include): Sphinx checks it
    return {"toml": "config", "python": "python"}.get(lang, "commands")


def blocks(page: Path) -> list[Block]:
    """Every fenced block of ``page``, in order."""
    text = page.read_text()
    out = []
    for m in _FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        info, body = m.group(1).strip(), m.group(2)
        above = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = _MARKER.search(above)
        if marker is None:
            out.append(Block(page, line, info, body, _default_kind(info)))
            continue
        first, *rest = [p.strip() for p in marker.group(1).split(";")]
        kind, _, arg = first.partition(" ")
        options: dict[str, list[str]] = {}
        for opt in rest:
            key, _, value = opt.partition(" ")
            options.setdefault(key, []).append(value.strip())
        out.append(Block(page, line, info, body, kind, arg.strip(), options))
    return out


def all_blocks() -> list[Block]:
    return [b for page in PAGES for b in blocks(page)]


def small(block: Block) -> str:
    """The block's text with its ``small A => B`` replacements made (each must apply)."""
    text = block.text
    for pair in block.options.get("small", []):
        a, sep, b = pair.partition("=>")
        a, b = a.strip(), b.strip()
        assert sep and a in text, f"{block.where}: small {a!r} is not in the block"
        text = text.replace(a, b)
    return text
