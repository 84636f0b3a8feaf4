"""Issue 17's defects of config editing, each as a new user met it in tmux, driven with the Pilot:
nothing discarded or overwritten without asking, every independent problem shown at once (in
the CLI too), a misspelled key that can be removed, a Run key that says why it does not run,
plugin descriptions in plain text."""

from __future__ import annotations

import re

from textual.widgets import OptionList, Static

from sphframe import cli
from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft
from sphframe_tui.screens.dialogs import ConfirmDialog, OpenDialog, SaveDialog
from sphframe_tui.widgets.form import FieldRow
from sphframe_tui.widgets.picker import PluginPicker

from .conftest import SIZE, goto_section, open_picker, press, run, type_into


def messages(app) -> list[str]:
    """Title and text of every notification the app has shown."""
    return [f"{n.title}: {n.message}" for n in app._notifications]


def test_open_and_new_config_ask_before_discarding_unsaved_edits(tmp_path) -> None:
    other = tmp_path / "other.toml"
    other.write_text('[scene]\nkind = "diffusion"\nn = 14\n')

    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await type_into(pilot, "f-scene-n", "31")
            assert app.draft.dirty
            await pilot.press("ctrl+o")
            await pilot.pause()
            assert isinstance(app.screen, OpenDialog)
            app.screen.query_one("#open-path").value = str(other)
            await pilot.press("enter")
            await pilot.pause()
            # asked first; staying keeps the edit
            assert isinstance(app.screen, ConfirmDialog)
            await pilot.press("escape")
            await pilot.pause()
            assert app.draft.scene == "dam_break" and app.draft.value("scene.n") == 31
            # the palette's "New ... config" asks too
            [new] = [
                c for c in app.get_system_commands(app.screen) if c.title == "New diffusion config"
            ]
            new.callback()
            await pilot.pause()
            assert isinstance(app.screen, ConfirmDialog)
            await pilot.press("escape")
            await pilot.pause()
            assert app.draft.scene == "dam_break" and app.draft.value("scene.n") == 31
            # discarding opens the file
            await pilot.press("ctrl+o")
            await pilot.pause()
            app.screen.query_one("#open-path").value = str(other)
            await pilot.press("enter")
            await pilot.pause()
            assert isinstance(app.screen, ConfirmDialog)
            await pilot.press("d")
            await pilot.pause()
            await pilot.pause()
            assert app.draft.scene == "diffusion" and app.draft.value("scene.n") == 14
            # with nothing unsaved, no question
            new.callback()
            await pilot.pause()
            await pilot.pause()
            assert not isinstance(app.screen, ConfirmDialog)
            assert app.draft.path is None and app.draft.value("scene.n") != 14

    run(body)


def test_ctrl_r_on_an_invalid_config_says_why() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE, notifications=True) as pilot:
            await type_into(pilot, "f-scene-n", "2")
            assert not app.draft.valid
            await pilot.press("ctrl+r")
            await pilot.pause()
            assert app.job is None and not app.runs
            return messages(app)

    shown = run(body)
    assert any(m.startswith("the config is invalid: scene.n: ") for m in shown), shown


def test_every_sections_problems_at_once_in_the_tui_and_the_cli(tmp_path, capsys) -> None:
    path = tmp_path / "two.toml"
    path.write_text('[scene]\nkind = "dam_break"\nn = 2\n\n[kernel]\nh_factor = -1.0\n')

    async def body():
        app = SphApp(Draft.open(path), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.pause()
            problems = list(app.draft.problems)
            marks = {
                s: "✗" in str(app.query_one(f"#sec-{s}").query_one("Label").render())
                for s in ("scene", "kernel", "equations")
            }
            status = str(app.query_one("#validity").render())
            return problems, marks, status

    problems, marks, status = run(body)
    assert [p.split(":")[0] for p in problems] == ["scene.n", "kernel.h_factor"], problems
    assert marks == {"scene": True, "kernel": True, "equations": False}
    assert "(+1 more)" in status
    assert cli.main(["run", str(path), "--dump-config", "-"]) == 2
    err = capsys.readouterr().err
    assert "invalid configuration:" in err
    assert "  scene.n: Input should be greater than or equal to 4" in err
    assert "  kernel.h_factor: Input should be greater than 0" in err


def test_save_asks_before_overwriting_another_file(tmp_path) -> None:
    target = tmp_path / "keep.toml"
    target.write_text("# someone's notes\n")

    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await type_into(pilot, "f-scene-n", "13")
            for answer in ("escape", "o"):
                await pilot.press("ctrl+s")
                await pilot.pause()
                assert isinstance(app.screen, SaveDialog)
                app.screen.query_one("#save-path").value = str(target)
                await pilot.press("enter")
                await pilot.pause()
                assert isinstance(app.screen, ConfirmDialog)
                if answer == "escape":
                    await pilot.press("escape")
                    await pilot.pause()
                    assert target.read_text() == "# someone's notes\n"
                    assert app.draft.dirty
                else:
                    await pilot.press("o")  # overwrite
                    await pilot.pause()
            assert not app.draft.dirty and app.draft.path == target
            # saving again to its own file does not ask
            await type_into(pilot, "f-scene-n", "14")
            await pilot.press("ctrl+s")
            await pilot.pause()
            await pilot.press("enter")
            await pilot.pause()
            assert not isinstance(app.screen, ConfirmDialog) and not app.draft.dirty

    run(body)
    assert "n = 14" in target.read_text()


def test_a_misspelled_key_has_a_control_that_removes_it(tmp_path) -> None:
    path = tmp_path / "typo.toml"
    path.write_text(
        '[scene]\nkind = "dam_break"\nn = 27\n\n[kernel]\nkind = "quintic_spline"\nh_facter = 1.5\n'
    )

    async def body():
        app = SphApp(Draft.open(path), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            assert app.draft.problems == ["kernel.h_facter: Extra inputs are not permitted"]
            await goto_section(pilot, "kernel")
            await press(pilot, app.query_one("#unknown-kernel-h_facter"))
            assert app.draft.valid, app.draft.problems
            assert not app.query("#unknown-kernel-h_facter")
            # the other edits are kept
            assert app.draft.cfg.kernel.kind == "quintic_spline"
            assert app.draft.cfg.scene.n == 27
            assert app.draft.dirty

    run(body)


GARBLE = re.compile(r":math:|mathbf|\\")


def test_pickers_and_forms_show_plain_text_descriptions() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            seen, rows = [], 0
            for section in app.draft.sections():
                await goto_section(pilot, section)
                texts = [str(s.render()) for s in app.query_one("#form").query(Static)]
                rows += len(app.query_one("#form").query(FieldRow))
                seen.extend(texts)
                kinds = [
                    b.id.removeprefix("kind-")
                    for b in app.query("#form OpButton")
                    if b.id and b.id.startswith("kind-")
                ]
                if kinds:  # one picker per section (a list's items share their group's)
                    await open_picker(pilot, kinds[0].replace("-", ".", 1))
                    assert isinstance(app.screen, PluginPicker)
                    ol = app.screen.query_one(OptionList)
                    seen.extend(
                        str(ol.get_option_at_index(i).prompt) for i in range(ol.option_count)
                    )
                    await pilot.press("escape")
                    await pilot.pause()
            assert rows > 20  # every section's form was read
            return seen

    seen = run(body)
    assert any("ρ" in s for s in seen)  # the continuity equation's summary, rendered
    bad = [s for s in seen if GARBLE.search(s)]
    assert not bad, bad
