"""Issue 17's expectations of a good TUI, driven with the Pilot: focus where the keys go, a help
screen of the keys in context, a form that helps editing, pickers that filter, messages in the
user's words, a footer and plots that fit 80x24."""

from __future__ import annotations

from textual.widgets import OptionList
from textual.widgets._footer import FooterKey

from sphframe import cli
from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft
from sphframe_tui.screens.dialogs import HelpScreen
from sphframe_tui.widgets.picker import PluginPicker

from .conftest import SIZE, goto_section, open_picker, run, type_into
from .test_monitor_and_results import text_of


def name_label(app, path: str) -> str:
    row = app.query_one(f"#row-{path.replace('.', '-')}")
    return str(row.query_one(".name").render())


def test_each_tab_key_focuses_its_pane_and_the_arrows_work_at_once() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            seen = {}
            for key in ("f3", "f4", "f2"):
                await pilot.press(key)
                await pilot.pause()
                seen[key] = (app.query_one("#tabs").active, getattr(app.focused, "id", None))
            before = app.query_one("#sections").index
            await pilot.press("down")  # no Tab needed first
            await pilot.pause()
            return seen, before, app.query_one("#sections").index

    seen, before, after = run(body)
    assert seen == {
        "f3": ("tab-run", "log"),
        "f4": ("tab-results", "runs"),
        "f2": ("tab-config", "sections"),
    }
    assert after == before + 1


def test_f1_and_question_mark_list_the_keys_that_work_where_the_focus_is() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            app.query_one("#f-scene-n").focus()
            await pilot.press("f1")
            await pilot.pause()
            assert isinstance(app.screen, HelpScreen)
            in_form = {(k, d) for k, d, _, _ in app.screen.rows}
            text = text_of(app.screen.query_one("#help-table"))
            await pilot.press("escape")
            await pilot.pause()
            assert not isinstance(app.screen, HelpScreen)
            app.query_one("#sections").focus()
            await pilot.press("question_mark")
            await pilot.pause()
            assert isinstance(app.screen, HelpScreen)
            in_list = {d for _, d, _, _ in app.screen.rows}
            return in_form, in_list, text

    in_form, in_list, text = run(body)
    assert {
        ("^r", "Run"),
        ("^z", "Reset to default"),
        ("↓", "Next field"),
        ("esc", "Back to the sections"),
        ("f4", "Results tab"),
    } <= in_form, in_form
    assert "Reset to default" in text and "Results tab" in text
    assert "Next field" not in in_list and "Run" in in_list  # in context: not the form's keys


def test_form_arrows_move_between_rows_escape_returns_and_focus_is_marked() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            app.query_one("#kind-scene").focus()
            ids = []
            for _ in range(2):
                await pilot.press("down")
                await pilot.pause()
                ids.append(app.focused.id)
            first = ids[0].removeprefix("f-scene-")
            unmarked = name_label(app, f"scene.{first}")
            await pilot.press("up")
            await pilot.pause()
            marked = name_label(app, f"scene.{first}")
            await pilot.press("up")
            await pilot.pause()
            back = app.focused.id
            await pilot.press("escape")
            await pilot.pause()
            return ids, first, marked, unmarked, back, app.focused.id

    ids, first, marked, unmarked, back, last = run(body)
    assert all(i.startswith("f-scene-") for i in ids) and ids[0] != ids[1], ids
    assert marked.startswith(f"▸{first}") and unmarked.startswith(f" {first}")
    assert back == "kind-scene" and last == "sections"


def test_changed_values_are_marked_reset_with_a_key_and_derived_values_shown() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            placeholder = app.query_one("#f-scene-t_end").placeholder
            assert "•" not in name_label(app, "scene.n")
            await type_into(pilot, "f-scene-n", "30")
            await pilot.press("tab")  # leave the field: the mark stays
            await pilot.pause()
            changed = name_label(app, "scene.n")
            app.query_one("#f-scene-n").focus()
            await pilot.press("ctrl+z")
            await pilot.pause()
            await pilot.pause()
            return placeholder, changed, app.draft.value("scene.n"), app

    placeholder, changed, n, app = run(body)
    t_end = Draft.for_scene("dam_break").cfg.scene.t_end
    assert placeholder == f"derived: {t_end:.6g}"  # a hint, not the 17 digits of repr
    assert len(placeholder) < len(f"derived: {t_end!r}")
    assert "•" in changed
    assert n == 25 and not app.draft.dirty


def test_long_field_names_are_whole_on_one_line() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=(80, 24)) as pilot:
            await goto_section(pilot, "equations")
            i = [e["kind"] for e in app.draft.list_items("equations")].index("delta_sph")
            label = app.query_one(f"#row-equations-{i}-hydrostatic_correction").query_one(".name")
            return text_of(label)

    shown = run(body)
    assert "hydrostatic_correction" in shown.splitlines()[0], shown


def test_pickers_filter_as_you_type() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            await goto_section(pilot, "kernel")
            await open_picker(pilot, "kernel")
            assert isinstance(app.screen, PluginPicker)
            await pilot.press(*"quin")
            await pilot.pause()
            ol = app.screen.query_one(OptionList)
            ids = [ol.get_option_at_index(i).id for i in range(ol.option_count)]
            await pilot.press("enter")
            await pilot.pause()
            return ids, app.draft.cfg.kernel.kind

    ids, kind = run(body)
    assert ids == ["quintic_spline"] and kind == "quintic_spline"


def test_an_opened_invalid_file_shows_its_first_problem_field(tmp_path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('[scene]\nkind = "dam_break"\n\n[kernel]\nh_factor = -1.0\n')

    async def body():
        app = SphApp(Draft.for_scene("diffusion"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            assert await app.open_target(str(path))
            await pilot.pause()
            return app.query_one("#config").section, app.focused.id

    assert run(body) == ("kernel", "f-kernel-h_factor")


def test_an_unknown_kernel_reads_as_the_cli_says_it_with_the_closest_name(capsys) -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            app.draft.set("kernel.kind", "quintic_splin")
            await goto_section(pilot, "kernel")
            return str(app.query_one("#section-problems").render())

    shown = run(body)
    assert cli.main(["run", "dam_break", "--set", "kernel.kind=quintic_splin"]) == 2
    err = capsys.readouterr().err
    assert shown.startswith("kernel: kind 'quintic_splin' is not installed; the kinds there are:")
    assert shown.endswith("; did you mean 'quintic_spline'?") and shown in err


def test_the_footer_fits_80_columns_and_the_legend_leaves_the_plot_there() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            keys = [(text_of(k).strip(), k.region.right) for k in app.query(FooterKey)]
            await pilot.press("f4")  # the results' own keys come first there
            await pilot.pause()
            results = [(text_of(k).strip(), k.region.right) for k in app.query(FooterKey)]
            narrow = app.legend_shown()
            await pilot.press("f3", "l")  # l shows the legends on demand
            await pilot.pause()
            return keys, results, narrow, app.legend_shown()

    keys, results, narrow, toggled = run(body)
    for footer, extra in ((keys, ()), (results, ("space Mark", "c Compare", "v Figure"))):
        shown = [k for k, _ in footer]
        for item in ("^r Run", "^s Save", "f1 Help", "^q Quit", "^p palette", *extra):
            assert item in shown, footer
        assert all(right <= 80 for _, right in footer), footer
    assert narrow is False and toggled is True


def test_a_derived_hint_follows_the_field_it_is_derived_from() -> None:
    async def body():
        app = SphApp(Draft.for_scene("dam_break"), write_output=False)
        async with app.run_test(size=SIZE) as pilot:
            before = app.query_one("#f-scene-t_end").placeholder
            await type_into(pilot, "f-scene-T_end", "1")
            await pilot.press("tab")
            await pilot.pause()
            return before, app.query_one("#f-scene-t_end").placeholder, app

    before, after, app = run(body)
    t_end = app.draft.cfg.scene.t_end  # T_end = 1: t_end = sqrt(a / 2g)
    assert after == f"derived: {t_end:.6g}" != before
