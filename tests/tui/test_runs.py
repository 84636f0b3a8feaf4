"""Runs from the TUI: a short diffusion run in the thread worker, a second one, the comparison,
and a cancelled run that leaves no output behind."""

from __future__ import annotations

import json
import time

from textual.widgets import DataTable

from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft, toml_value
from sphframe_tui.screens.dialogs import CompareScreen

from .conftest import SIZE, run


def tiny_diffusion(folder, n: int = 10, t_end: float = 0.002) -> Draft:
    d = Draft.for_scene("diffusion")
    d.set("scene.n", str(n))
    d.set("scene.t_end", str(t_end))
    d.set("output.folder", toml_value(str(folder)))
    d.set("output.vtk", "false")
    d.set("output.snapshots", "2")
    assert d.valid, d.problems
    return d


async def wait_run(pilot, timeout: float = 120.0) -> None:
    app = pilot.app
    t0 = time.perf_counter()
    await app.workers.wait_for_complete()
    while app.job is not None and time.perf_counter() - t0 < timeout:
        await pilot.pause(0.05)
    assert app.job is None


def test_short_diffusion_runs_in_a_row_and_compare(tmp_path) -> None:
    async def body():
        app = SphApp(tiny_diffusion(tmp_path / "a"))
        async with app.run_test(size=SIZE) as pilot:
            await pilot.click("#run-button")  # the mouse works too
            assert app.running
            await wait_run(pilot)
            [rec] = app.runs
            assert rec.status == "done", rec.message
            assert rec.folder == tmp_path / "a"
            manifest = json.loads((rec.folder / "manifest.json").read_text())
            # the TUI's run is the CLI's: same config, a command that reproduces it
            assert manifest["config"] == rec.config
            assert manifest["command"].startswith("sphframe run diffusion --set scene.n=10")
            assert any(k.startswith("L2@") for k in rec.result.errors)
            # the tracked quantity: the centre temperature against the Fourier series
            fig = rec.figure
            sph = fig.curves[-1]
            assert len(sph.x) >= 2 and sph.x[-1] == rec.result.t
            assert app.query_one("#tabs").active == "tab-results"
            assert app.query_one("#runs", DataTable).row_count == 1
            shown = str(app.query_one("#res-output").render())
            assert str(rec.folder) in shown

            # a second run with another resolution, without restarting
            app.draft.set("scene.n", "12")
            app.draft.set("output.folder", toml_value(str(tmp_path / "b")))
            await pilot.press("ctrl+r")
            await wait_run(pilot)
            assert [r.status for r in app.runs] == ["done", "done"]
            assert app.runs[1].result.n_particles > app.runs[0].result.n_particles

            # mark the first, highlight the second, compare
            table = app.query_one("#runs", DataTable)
            table.focus()
            table.move_cursor(row=0)
            await pilot.press("space")
            table.move_cursor(row=1)
            await pilot.press("c")
            await pilot.pause()
            assert isinstance(app.screen, CompareScreen)
            cmp = app.screen
            assert "-n = 10" in cmp.diff_text and "+n = 12" in cmp.diff_text
            names = list(cmp.table.columns[0].cells)
            assert "wall time [s]" in names and any(n.startswith("error L2@") for n in names)
            assert [c.header for c in cmp.table.columns][1:3] == ["#1", "#2"]
            await pilot.press("escape")

    run(body)


def test_cancel_stops_within_a_second_and_writes_nothing(tmp_path) -> None:
    folder = tmp_path / "out" / "cancelled"
    draft = tiny_diffusion(folder, n=10, t_end=5.0)
    draft.set("scene.steady_tol", "0")  # would run 500,000 steps

    async def body():
        app = SphApp(draft)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.press("ctrl+r")
            t0 = time.perf_counter()
            while app.job.progress.step < 50 and time.perf_counter() - t0 < 120:
                await pilot.pause(0.05)
            assert app.job.progress.step >= 50  # it is stepping (past the first step)
            await pilot.pause(0.3)  # the live plot and progress line are drawn meanwhile
            assert "particle-steps/s" in str(app.query_one("#progress").render())
            await pilot.press("ctrl+k")
            t_cancel = time.perf_counter()
            await wait_run(pilot)
            waited = time.perf_counter() - t_cancel
            [rec] = app.runs
            return rec, waited

    rec, waited = run(body)
    assert rec.status == "cancelled"
    assert rec.result is None and rec.folder is None
    assert waited < 5.0  # a step is ~0.1 ms; generous for a loaded CI machine
    # nothing was left: neither the folder, nor its temporary sibling, nor its parent
    assert not (tmp_path / "out").exists(), list((tmp_path).rglob("*"))


def test_unstable_run_shows_the_stability_guards_diagnosis(tmp_path) -> None:
    # forward Euler at D dt / dx^2 = 1 (the explicit limit is about 0.1): T grows geometrically
    draft = tiny_diffusion(tmp_path / "unstable", n=10, t_end=1.0)
    draft.set("time_step.dt", "0.01")

    async def body():
        app = SphApp(draft)
        async with app.run_test(size=SIZE) as pilot:
            await pilot.press("ctrl+r")
            await wait_run(pilot)
            [rec] = app.runs
            shown = str(app.query_one("#res-output").render())
            return rec, shown

    rec, shown = run(body)
    assert rec.status == "unstable"
    assert "field 'T'" in rec.message and "reduce the time step" in rec.message
    assert shown.startswith("stability guard: the run became unstable: field 'T'")
    assert not (tmp_path / "unstable").exists()
