"""The TUI opens the case scene and a case file (its form shows the default geometry)."""

from __future__ import annotations

from pathlib import Path

from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft

from .conftest import SIZE, run

CASES = Path(__file__).resolve().parents[2] / "examples" / "cases"


def test_tui_opens_the_case_scene_and_a_case_file() -> None:
    async def body(draft: Draft) -> None:
        app = SphApp(draft, write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause()
            names = [i.id for i in app.query_one("#sections").children]
            assert names[0] == "sec-scene"
            assert app.draft.valid

    run(lambda: body(Draft.for_scene("case")))
    run(lambda: body(Draft.open(CASES / "dam_break_obstacle.toml")))
