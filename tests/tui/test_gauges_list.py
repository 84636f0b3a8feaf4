"""Gauges edited as a list in the TUI (issue 16): add, fill in, reorder and remove, the same
config as the CLI's."""

from __future__ import annotations

from textual.widgets import Button

from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft

from .conftest import SIZE, goto_section, pick, press, run, type_into


def _op(app, op: str, index: int) -> Button:
    [b] = [b for b in app.query(Button) if getattr(b, "op", "") == op and b.index == index]
    return b


def test_gauges_are_a_list_to_add_to_reorder_and_remove() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            names = [i.id for i in app.query_one("#sections").children]
            assert "sec-gauges" in names  # a fluid scene: gauges between the sections and output
            await goto_section(pilot, "gauges")
            # add a front gauge: it needs its name and interval before the config is valid
            await press(pilot, app.query_one("#add-gauges"))
            await pick(pilot, "front")
            assert not app.draft.valid
            await type_into(pilot, "f-gauges-0-name", "tip")
            await type_into(pilot, "f-gauges-0-every", "0.01")
            assert app.draft.valid, app.draft.problems
            # then a height gauge at x = a/2, moved before the front
            await press(pilot, app.query_one("#add-gauges"))
            await pick(pilot, "height")
            await type_into(pilot, "f-gauges-1-name", "h_half")
            await type_into(pilot, "f-gauges-1-every", "0.005")
            await type_into(pilot, "f-gauges-1-position", "[0.028575]")
            assert app.draft.valid, app.draft.problems
            await press(pilot, _op(app, "up", 1))
            assert [g.name for g in app.draft.cfg.gauges] == ["h_half", "tip"]
            assert app.draft.cfg.gauges[0].position == [0.028575]
            # the run's command line carries them as the CLI's --set would
            assert "gauges=" in app.draft.command_line()
            # remove the front: one gauge left, still valid
            await press(pilot, _op(app, "remove", 1))
            assert [g.kind for g in app.draft.cfg.gauges] == ["height"]

    run(body)


def test_a_scene_without_a_fluid_has_no_gauges_section() -> None:
    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause()
            assert "sec-gauges" not in [i.id for i in app.query_one("#sections").children]

    run(body)


def test_a_cases_geometry_is_a_list_to_add_to_reorder_and_remove() -> None:
    """The case scene's parts are edited as a list in the scene's form (issue 16): an
    obstacle added in front of the dam-break column and filled in, moved, and removed; the
    config stays the CLI's."""
    from pathlib import Path

    case = Path(__file__).parents[2] / "examples" / "cases" / "dam_break.toml"

    async def body():
        app = SphApp(Draft.open(str(case)), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await goto_section(pilot, "scene")
            assert [p["kind"] for p in app.draft.list_items("scene.geometry")] == [
                "wall_box",
                "fluid_box",
            ]
            app.query_one("#kind-scene-geometry-1")  # one block per part
            await press(pilot, app.query_one("#add-scene-geometry"))
            await pick(pilot, "obstacle_box")
            assert not app.draft.valid  # lo and hi are required
            await type_into(pilot, "f-scene-geometry-2-name", "block")
            await type_into(pilot, "f-scene-geometry-2-lo", "[0.15, 0.0]")
            await type_into(pilot, "f-scene-geometry-2-hi", "[0.17, 0.03]")
            assert app.draft.valid, app.draft.problems
            parts = app.draft.cfg.scene.geometry
            assert [p.kind for p in parts] == ["wall_box", "fluid_box", "obstacle_box"]
            assert parts[2].hi == [0.17, 0.03]
            await press(pilot, _op(app, "up", 2))
            assert [p.kind for p in app.draft.cfg.scene.geometry][1] == "obstacle_box"
            await press(pilot, _op(app, "remove", 1))
            assert [p.name for p in app.draft.cfg.scene.geometry] == ["tank", "column"]

    run(body)


def test_f5_previews_a_cases_particles_by_part_before_running() -> None:
    """The geometry preview in the terminal (issue 16): F5 draws the particles a run would
    start from, one marker per part, with each part's count, and runs nothing."""
    from pathlib import Path

    from textual_plot import PlotWidget

    from sphframe.io.preview import initial_particles, labels
    from sphframe_tui.screens.dialogs import PreviewScreen

    case = Path(__file__).parents[2] / "examples" / "cases" / "dam_break_obstacle.toml"

    async def body():
        app = SphApp(Draft.open(str(case)), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.press("f5")
            await pilot.pause()
            assert isinstance(app.screen, PreviewScreen)
            lab, names = labels(app.draft.cfg.scene, initial_particles(app.draft.cfg))
            want = {n: int((lab == i).sum()) for i, n in enumerate(names)}
            assert app.screen.counts == want and set(want) == {"water", "tank", "block"}
            assert [c.marker for c in app.screen.fig.curves] == ["o", "#", "x"]
            app.screen.query_one(PlotWidget)
            assert not app.runs  # nothing ran
            await pilot.press("escape")
            await pilot.pause()
            assert not isinstance(app.screen, PreviewScreen)

    run(body)


def test_the_preview_of_a_3d_case_is_a_side_slice_not_a_projection() -> None:
    """A 3D case's terminal preview draws the lattice layer through the middle of the depth (a
    projection shows only the tank's side walls over the water), as ``sphframe preview``
    does; the counts stay those of whole parts."""
    from pathlib import Path

    import numpy as np

    from sphframe.config.pipeline import load_config
    from sphframe.config.read import read_toml
    from sphframe.io.preview import initial_particles, labels
    from sphframe_tui.screens.dialogs import preview_figure

    case = Path(__file__).parents[2] / "examples" / "cases" / "dam_break_3d_building.toml"
    data = read_toml(case)
    data["scene"]["dx"] = 0.04
    cfg = load_config(data)
    fig, counts = preview_figure(cfg)
    lab, names = labels(cfg.scene, initial_particles(cfg))
    assert counts == {n: int((lab == i).sum()) for i, n in enumerate(names)}
    assert "side view: slice z = " in fig.title
    water = next(c for c in fig.curves if c.label.startswith("water"))
    # one layer of the water block: its x-y lattice points once each, not every layer's
    points = {(round(a, 6), round(b, 6)) for a, b in zip(water.x, water.y, strict=True)}
    assert len(points) == len(water.x) < counts["water"]
    tank = next(c for c in fig.curves if c.label.startswith("tank"))
    inside = (np.asarray(tank.x) > 0.0) & (np.asarray(tank.x) < 1.6) & (np.asarray(tank.y) > 0.0)
    assert not inside.any(), "the side walls are not drawn over the water"


def test_a_case_with_gauges_runs_from_the_tui() -> None:
    """The dam-break case, coarse and short, edited in the form (a probe added), run with
    ctrl+r: the run ends done and reports the case's front against Martin & Moyce and the
    probe's reading among its results (issue 16: the TUI running a case)."""
    from pathlib import Path

    from .test_runs import wait_run

    case = Path(__file__).parents[2] / "examples" / "cases" / "dam_break.toml"

    async def body():
        draft = Draft.open(str(case))
        draft.set("scene.dx", "0.005715")  # a / 10
        draft.set("scene.t_end", "0.03")
        assert draft.valid, draft.problems
        app = SphApp(draft, write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await goto_section(pilot, "gauges")
            await press(pilot, app.query_one("#add-gauges"))
            await pick(pilot, "probe")
            await type_into(pilot, "f-gauges-0-name", "p_low")
            await type_into(pilot, "f-gauges-0-point", "[0.02, 0.01]")
            await type_into(pilot, "f-gauges-0-every", "0.01")
            assert app.draft.valid, app.draft.problems
            await pilot.press("ctrl+r")
            await wait_run(pilot)
            [r] = app.runs
            assert r.status == "done"
            errors = r.outcome.result.errors
            assert "front_rms" in errors
            return r

    run(body)
