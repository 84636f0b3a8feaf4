"""Helpers for driving the TUI with Textual's Pilot (``App.run_test``), without pytest-asyncio."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from typing import Any

import pytest

pytest.importorskip("textual")

SIZE = (100, 30)


def run(body: Callable[[], Awaitable[Any]]) -> Any:
    return asyncio.run(body())


async def pick(pilot: Any, name: str) -> None:
    """In an open plugin picker, move to ``name`` with the arrow keys and press enter."""
    from textual.widgets import OptionList

    ol = pilot.app.screen.query_one(OptionList)
    ids = [ol.get_option_at_index(i).id for i in range(ol.option_count)]
    assert name in ids, ids
    for _ in range(ol.option_count + 1):
        if ol.get_option_at_index(ol.highlighted).id == name:
            break
        await pilot.press("down")
    await pilot.press("enter")
    await pilot.pause()


async def goto_section(pilot: Any, section: str) -> None:
    """Select a section in the list on the left with the keyboard."""
    lv = pilot.app.query_one("#sections")
    lv.focus()
    ids = [item.id for item in lv.children]
    target = ids.index(f"sec-{section}")
    while lv.index != target:
        await pilot.press("down" if lv.index < target else "up")
    await pilot.pause()
    await pilot.pause()


async def type_into(pilot: Any, widget_id: str, text: str) -> None:
    """Focus an input, erase what it holds and type ``text`` key by key."""
    inp = pilot.app.screen.query_one(f"#{widget_id}")
    inp.focus()
    await pilot.press("end", *["backspace"] * len(inp.value))
    await pilot.press(*text)
    await pilot.pause()


async def open_picker(pilot: Any, path: str) -> None:
    pilot.app.query_one(f"#kind-{path.replace('.', '-')}").focus()
    await pilot.press("enter")
    await pilot.pause()


async def press(pilot: Any, widget: Any) -> None:
    """Activate a button from the keyboard (focus scrolls it into view)."""
    widget.focus()
    await pilot.pause()
    await pilot.press("enter")
    await pilot.pause()
