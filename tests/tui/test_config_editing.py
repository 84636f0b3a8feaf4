"""Config editing in the TUI, driven with the Pilot: the same config as the CLI's, errors at
their fields, TOML round trips, third-party plugins from entry points."""

from __future__ import annotations

import tomllib
from typing import Literal

from pydantic import Field
from textual.widgets import Button, OptionList, Static

from sphframe import cli
from sphframe.config.pipeline import load_toml, to_dict
from sphframe_plugins.kernels.cubic_spline import CubicSpline
from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft
from sphframe_tui.screens.dialogs import QuitDialog, SaveDialog
from sphframe_tui.widgets.picker import PluginPicker

from .conftest import SIZE, goto_section, open_picker, pick, press, run, type_into


def cli_dump(tmp_path, *args: str) -> str:
    out = tmp_path / "cli.toml"
    assert cli.main(["run", *args, "--dump-config", str(out)]) == 0
    return out.read_text()


def test_pick_dam_break_switch_to_quintic_change_resolution_equals_cli(tmp_path) -> None:
    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            # the diffusion scene has no equation of state, gravity or velocity: its sections
            names = [i.id for i in app.query_one("#sections").children]
            assert names == [
                "sec-scene",
                "sec-kernel",
                "sec-neighbour_search",
                "sec-equations",
                "sec-boundaries",
                "sec-integrator",
                "sec-time_step",
                "sec-output",
            ]
            assert not app.query("#f-scene-g")
            await open_picker(pilot, "scene")
            assert isinstance(app.screen, PluginPicker)
            await pick(pilot, "dam_break")
            assert app.draft.scene == "dam_break"
            assert app.query("#f-scene-g")  # the dam break's gravity is a scene parameter

            await goto_section(pilot, "kernel")
            assert app.query_one("#f-kernel-h_factor").value == "1.3"
            await open_picker(pilot, "kernel")
            await pick(pilot, "quintic_spline")
            # a kind change swaps in that plugin's form with its own defaults
            assert app.query_one("#kind-kernel").label.plain.startswith("quintic_spline")
            assert app.query_one("#f-kernel-h_factor").value == "1.0"

            await goto_section(pilot, "scene")
            await type_into(pilot, "f-scene-n", "30")
            assert app.draft.valid
            assert not app.query_one("#run-button", Button).disabled
            return app.draft.toml(), app.draft.command_line()

    toml_text, command = run(body)
    assert toml_text == cli_dump(
        tmp_path, "dam_break", "--set", "kernel.kind=quintic_spline", "--set", "scene.n=30"
    )
    assert command == "sphframe run dam_break --set kernel.kind=quintic_spline --set scene.n=30"


def test_invalid_value_is_marked_at_its_field_with_the_cli_message(tmp_path, capsys) -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await type_into(pilot, "f-scene-n", "2")
            row = app.query_one("#row-scene-n")
            msg = str(row.query_one(".error", Static).render())
            assert row.has_class("-invalid")
            assert app.query_one("#run-button", Button).disabled
            await pilot.press("ctrl+r")
            assert app.job is None and not app.runs
            # fixing it enables Run again
            await type_into(pilot, "f-scene-n", "20")
            assert not row.has_class("-invalid")
            assert not app.query_one("#run-button", Button).disabled
            return msg

    msg = run(body)
    assert cli.main(["run", "dam_break", "--set", "scene.n=2", "--dump-config", "-"]) == 2
    err = capsys.readouterr().err
    assert msg.startswith("scene.n: ") and msg in err, (msg, err)


def test_equations_list_add_remove_reorder_and_composition_errors() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await goto_section(pilot, "equations")
            kinds = [e["kind"] for e in app.draft.list_items("equations")]
            i = kinds.index("momentum")
            app.query_one(f"#kind-equations-{i}")  # one block per item
            # remove momentum: the scene refuses the composition, at the section
            [rm] = [
                b for b in app.query(Button) if getattr(b, "op", "") == "remove" and b.index == i
            ]
            await press(pilot, rm)
            assert not app.draft.valid
            shown = str(app.query_one("#section-problems", Static).render())
            assert "the dam break needs 'momentum'" in shown
            assert "✗" in str(app.query_one("#sec-equations").query_one("Label").render())
            # add it back at the end, then move it up one place
            await press(pilot, app.query_one("#add-equations"))
            await pick(pilot, "momentum")
            assert app.draft.valid
            n = len(app.draft.list_items("equations"))
            [up] = [
                b for b in app.query(Button) if getattr(b, "op", "") == "up" and b.index == n - 1
            ]
            await press(pilot, up)
            kinds = [e["kind"] for e in app.draft.list_items("equations")]
            assert kinds[-2] == "momentum" and kinds[-1] == "artificial_viscosity"
            # the added item has the plugin's own defaults (not the scene's wall_suction=false)
            assert app.draft.cfg.equations[-2].wall_suction is True

    run(body)


def test_save_with_preview_and_diff_then_reload(tmp_path) -> None:
    path = tmp_path / "dam.toml"

    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await type_into(pilot, "f-scene-n", "32")
            assert app.draft.dirty and app.sub_title.endswith("*")
            await pilot.press("ctrl+s")
            await pilot.pause()
            dlg = app.screen
            assert isinstance(dlg, SaveDialog)
            assert "+n = 32" in dlg.diff_text and "-n = 25" in dlg.diff_text
            assert dlg.toml_text == app.draft.toml()
            dlg.query_one("#save-path").value = str(path)
            await pilot.press("enter")
            await pilot.pause()
            assert not app.draft.dirty and app.draft.path == path
            saved = app.draft.toml()
            # reopen in a fresh app: the same config
            app2_draft = Draft.open(str(path))
            assert app2_draft.toml() == saved
            assert await app.open_target(str(path))
            assert app.draft.toml() == saved
            return saved

    saved = run(body)
    assert path.read_text() == saved
    assert not list(tmp_path.glob("*.tmp"))  # the atomic save left no temporary file
    assert to_dict(load_toml(path))["scene"]["n"] == 32
    assert tomllib.loads(saved)["scene"]["n"] == 32


def test_quit_with_unsaved_changes_asks_first() -> None:
    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await type_into(pilot, "f-scene-n", "12")
            await pilot.press("ctrl+q")
            await pilot.pause()
            assert isinstance(app.screen, QuitDialog)
            await pilot.press("escape")  # stay
            await pilot.pause()
            assert not isinstance(app.screen, QuitDialog) and app.is_running
            await pilot.press("ctrl+q")
            await pilot.pause()
            await pilot.press("d")  # discard and quit
            await pilot.pause()
            assert not app.is_running

    run(body)


class AcmeKernel(CubicSpline):
    """Acme's sharpened cubic (a third-party kernel)."""

    kind: Literal["acme_sharp"] = "acme_sharp"
    sharpness: float = Field(1.5, gt=1, le=4, description="sharpening exponent s [-]")
    mode: Literal["fast", "exact"] = Field("fast", description="evaluation mode")


def test_third_party_kernel_from_an_entry_point_shows_with_its_parameters(fake_plugins) -> None:
    fake_plugins.add("kernels", "acme_sharp", AcmeKernel, dist="acme-sph", version="2.3")
    fake_plugins.add(
        "kernels", "acme_broken", value="acme_sph_not_installed:K", dist="acme-sph", version="2.3"
    )

    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await goto_section(pilot, "kernel")
            await open_picker(pilot, "kernel")
            ol = app.screen.query_one(OptionList)
            options = {
                ol.get_option_at_index(i).id: ol.get_option_at_index(i)
                for i in range(ol.option_count)
            }
            good, bad = options["acme_sharp"], options["acme_broken"]
            assert not good.disabled and bad.disabled
            assert "acme-sph 2.3" in str(good.prompt) and "sharpened cubic" in str(good.prompt)
            assert "ModuleNotFoundError" in str(bad.prompt)
            await pick(pilot, "acme_sharp")
            assert app.draft.cfg.kernel.kind == "acme_sharp"
            assert app.query_one("#f-kernel-sharpness").value == "1.5"
            assert app.query_one("#f-kernel-mode").value == "fast"  # a Literal: a select
            assert "sharpening exponent s [-]" in str(
                app.query_one("#row-kernel-sharpness").query_one(".help").render()
            )
            await type_into(pilot, "f-kernel-sharpness", "5")
            assert app.draft.problems == [
                "kernel.sharpness: Input should be less than or equal to 4"
            ]
            assert app.query_one("#row-kernel-sharpness").has_class("-invalid")

    run(body)


def test_every_bound_action_is_in_the_command_palette() -> None:
    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause()
            titles = {c.title for c in app.get_system_commands(app.screen)}
            footer_keys = {b.key for b in app.BINDINGS}
            return titles, footer_keys

    titles, keys = run(body)
    assert "Cancel run" not in titles  # only while a run goes on
    assert {
        "Run",
        "Help",
        "Save config",
        "Open config",
        "Config tab",
        "Monitor tab",
        "Results tab",
        "Mark run",
        "Compare runs",
        "View figure",
        "Quit",
    } <= titles
    assert {"ctrl+r", "ctrl+k", "ctrl+s", "ctrl+o", "f1", "f2", "f3", "f4", "ctrl+q"} <= keys
    assert {"New dam_break config", "New diffusion config"} <= titles
