"""Issue 17's defects and expectations of the monitor and the results, driven with the Pilot:
the monitor before the first step, end tables that take the width they need, the comparison's
counts as integers and its plot of both runs against Martin & Moyce."""

from __future__ import annotations

import threading
import time

from textual.geometry import Region

from sphframe.session.session import RunSession
from sphframe_tui.app import SphApp
from sphframe_tui.draft import Draft
from sphframe_tui.screens.dialogs import CompareScreen
from sphframe_tui.workers import COMPILING

from .conftest import run
from .test_runs import tiny_diffusion, wait_run


def text_of(widget) -> str:
    """What a widget shows on screen, as plain text (a capture without colours)."""
    return "\n".join(s.text for s in widget.render_lines(Region(0, 0, *widget.size)))


async def until(pilot, cond, timeout: float = 60.0) -> None:
    t0 = time.perf_counter()
    while not cond():
        assert time.perf_counter() - t0 < timeout, "timed out"
        await pilot.pause(0.05)


def test_monitor_shows_this_runs_end_time_before_the_first_step(tmp_path, monkeypatch) -> None:
    built, compiled = threading.Event(), threading.Event()
    prepare, execute = RunSession.prepare, RunSession.execute

    def slow_prepare(self):
        assert built.wait(60)
        return prepare(self)

    def slow_execute(self, observers):
        assert compiled.wait(60)
        return execute(self, observers)

    async def body():
        app = SphApp(tiny_diffusion(tmp_path / "a", t_end=0.002), write_output=False)
        async with app.run_test(size=(100, 30)) as pilot:
            built.set(), compiled.set()
            await pilot.press("ctrl+r")
            await wait_run(pilot)  # a first run: its axes end at 0.002 s
            built.clear(), compiled.clear()
            monkeypatch.setattr(RunSession, "prepare", slow_prepare)
            monkeypatch.setattr(RunSession, "execute", slow_execute)
            app.draft.set("scene.t_end", "0.005")
            await pilot.press("ctrl+r")
            await pilot.pause()
            plot = app.query_one("#live-plot")
            progress = text_of(app.query_one("#progress"))
            assert "t = 0 / 0.005 s" in progress and "building the particles" in progress
            assert "starting" not in progress
            assert (plot._x_min, plot._x_max) == (0.0, 0.005)  # not the previous run's 0.002
            titles = {c.title for c in app.get_system_commands(app.screen)}
            assert "Cancel run" in titles  # the palette offers it while a run goes on
            built.set()  # the particles exist: the first step compiles
            await until(pilot, lambda: app.job.progress.phase == COMPILING)
            await pilot.pause(0.3)  # a monitor tick
            progress = text_of(app.query_one("#progress"))
            assert "compiling…" in progress and "t = 0 / 0.005 s" in progress
            compiled.set()
            await wait_run(pilot)
            assert app.runs[-1].status == "done"

    run(body)


def tiny_dam_break(kernel: str) -> Draft:
    d = Draft.for_scene("dam_break")
    for item in ("scene.n=6", "scene.T_end=1.0", f"kernel.kind={kernel}"):
        d.set(*item.split("="))
    assert d.valid, d.problems
    return d


def test_results_fit_and_compare_draws_both_runs_against_the_experiment() -> None:
    async def body():
        app = SphApp(tiny_dam_break("cubic_spline"), write_output=False)
        out = {}
        async with app.run_test(size=(100, 30)) as pilot:
            await pilot.press("ctrl+r")
            await wait_run(pilot)
            await pilot.pause(0.2)  # laid out at the table's width
            out["end"] = text_of(app.query_one("#res-table"))
            app.draft = tiny_dam_break("quintic_spline")
            await pilot.press("ctrl+r")
            await wait_run(pilot)
            assert [r.status for r in app.runs] == ["done", "done"]
            app.query_one("#runs").focus()
            await pilot.press("c")
            await pilot.pause(0.2)
            cmp = app.screen
            assert isinstance(cmp, CompareScreen)
            out["table"] = text_of(cmp.query_one("#compare-table"))
            figure = getattr(cmp, "figure", None)
            out["labels"] = [c.label for c in figure.curves] if figure else []
            out["sph"] = [c.y for c in figure.curves[-2:]] if figure else []
            out["runs"] = [r.figure.curves[-1].y for r in app.runs]
        return out

    out = run(body)
    # counts are integers in the comparison, as in the end table
    rows = [ln.replace("│", " ").replace("┃", " ").split() for ln in out["table"].splitlines()]
    for count in ("front_points", "wall_crossings", "ritter_violations"):
        [row] = [r for r in rows if count in r]
        values = row[row.index(count) + 1 : row.index(count) + 3]
        assert all(v.lstrip("-").replace(",", "").isdigit() for v in values), (count, row)
    # the end table takes the width it needs: whole names, whole dt rows
    for name in ("ritter_violations", "wall_crossings", "simulated time", "particle-steps/s"):
        assert name in out["end"], out["end"]
    assert "…" not in out["end"], out["end"]
    # both runs' fronts over the experiment's points, each labelled by its run
    assert any("Martin" in lb for lb in out["labels"][:-2]), out["labels"]
    assert out["labels"][-2:] == ["#1 cubic_spline", "#2 quintic_spline"]
    assert out["sph"] == out["runs"]
