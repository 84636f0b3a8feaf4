"""The output writer: atomic folders, snapshot schedule, file formats, figure helpers."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest

from sphframe.cli import main
from sphframe.config.pipeline import load_config
from sphframe.errors import ConfigError, SimulationUnstable
from sphframe.interfaces.observer import Observer
from sphframe.io.folder import expand_folder, resolve_folder
from sphframe.io.output import OutputWriter, snapshot_times


def _cfg(**scene):
    params = {"kind": "diffusion", "n": 8, "t_end": 1e-3, "steady_tol": 0.0, **scene}
    return load_config({"scene": params})


def _sim(cfg):
    from sphframe.solver.simulation import Simulation

    return Simulation.from_config(cfg)


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


class Bomb(Observer):
    """Raises ``exc`` at step ``at``."""

    def __init__(self, at: int, exc: BaseException):
        self.at, self.exc = at, exc

    def on_step(self, sim):
        if sim.state.step == self.at:
            raise self.exc


# ---- atomic folder ------------------------------------------------------------------------
@pytest.mark.parametrize(
    "exc", [SimulationUnstable("boom"), KeyboardInterrupt()], ids=["unstable", "ctrl-c"]
)
def test_a_failed_run_leaves_no_folder(tmp_path, exc):
    target = tmp_path / "deep" / "er" / "run"
    writer = OutputWriter(target, config=_cfg(), plots=False)
    with pytest.raises(type(exc)):
        _sim(_cfg()).run([writer, Bomb(at=30, exc=exc)])
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []  # the temporary folder and new parents are gone


def test_the_temporary_folder_is_a_hidden_sibling_until_the_end(tmp_path):
    target = tmp_path / "run"
    seen = {}

    class Look(Observer):
        def on_step(self, sim):
            if sim.state.step == 50:
                seen["during"] = sorted(p.name for p in tmp_path.iterdir())

    writer = OutputWriter(target, config=_cfg(), snapshots=3, vtk=False, plots=False)
    result = _sim(_cfg()).run([writer, Look()])
    assert seen["during"] == [f".run.tmp-{__import__('os').getpid()}"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
    assert result.output == str(target)
    assert not (target / "vtk").exists() and not (target / "plots").exists()
    files = sorted(p.name for p in (target / "snapshots").iterdir())
    assert files == ["snapshot_0000.npz", "snapshot_0001.npz", "snapshot_0002.npz"]
    times = [float(np.load(target / "snapshots" / f)["t"]) for f in files]
    assert times == pytest.approx([0.0, 5e-4, 1e-3], abs=1.1e-5)  # dt = 1e-5
    m = json.loads((target / "manifest.json").read_text())
    assert [s["npz"] for s in m["snapshots"]] == [f"snapshots/{f}" for f in files]
    assert m["pvd"] is None


def test_cli_unstable_run_exits_3_and_leaves_no_folder(tmp_path):
    # forward Euler at dt = 0.01 on an 8 x 8 lattice is far past its stability limit (the
    # pre-run check refuses it: --no-checks lets it start so that the guard must stop it)
    out = tmp_path / "a" / "b"
    rc, stdout, err = _main(
        [
            "run",
            "diffusion",
            "--set",
            "scene.n=8",
            "--set",
            "scene.t_end=1",
            "--set",
            "time_step.dt=0.01",
            "--out",
            str(out),
            "--no-checks",
        ]
    )
    assert rc == 3
    assert "became unstable" in err and "field 'T'" in err and "no output written" in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_cli_unstable_run_with_checkpoints_keeps_its_last_checkpoint(tmp_path):
    # the run of the test above, checkpointed every 2 steps: the guard stops it, and the folder
    # with the last checkpoint (the state before the blow-up, an hour's work in a real run)
    # stays, named in the message; resuming it reaches the same instability and keeps it again
    out = tmp_path / "a" / "b"
    args = ["--set", "scene.n=8", "--set", "scene.t_end=1", "--set", "time_step.dt=0.01"]
    args += ["--set", "output.checkpoint_every='2 steps'", "--out", str(out), "--no-checks"]
    rc, _, err = _main(["run", "diffusion", *args])
    assert rc == 3, err
    assert "became unstable" in err and "last checkpoint" in err and "Traceback" not in err
    assert not out.exists()
    (kept,) = (tmp_path / "a").iterdir()
    assert str(kept) in err.replace("\n", "")
    from sphframe.io.checkpoint import load

    data = load(kept)
    assert 0 < data["sim"]["step"] < 100
    # as after the process that wrote it has ended (here it has not: the folder's pid is ours)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    dead = kept.with_name(f".b.tmp-{gone.pid}")
    kept.rename(dead)
    rc, _, err = _main(["run", "--resume", str(dead)])
    assert rc == 3 and "became unstable" in err and "last checkpoint" in err, err
    (again,) = (tmp_path / "a").iterdir()
    assert load(again)["sim"]["step"] == data["sim"]["step"]
    assert not out.exists()


def test_cli_ctrl_c_exits_130_and_leaves_no_folder(tmp_path, monkeypatch):
    from sphframe.solver import simulation

    real_step = simulation.Simulation.step

    def step(self):
        if self.state is not None and self.state.step == 20:
            raise KeyboardInterrupt
        return real_step(self)

    monkeypatch.setattr(simulation.Simulation, "step", step)
    out = tmp_path / "run"
    rc, _, err = _main(["run", "diffusion", "--set", "scene.n=8", "--out", str(out)])
    assert rc == 130
    assert "interrupted at step 20" in err and "no output written" in err
    assert list(tmp_path.iterdir()) == []


def test_a_scene_that_stops_early_writes_its_final_state_last(tmp_path):
    cfg = _cfg(t_end=1.0, steady_tol=0.5)  # stops after a few hundred steps
    writer = OutputWriter(tmp_path / "run", config=cfg, snapshots=5, vtk=False, plots=False)
    result = _sim(cfg).run([writer])
    assert result.t < 1.0
    files = sorted((tmp_path / "run" / "snapshots").iterdir())
    assert 1 <= len(files) <= 5
    with np.load(files[-1]) as z:
        assert float(z["t"]) == pytest.approx(result.t) and int(z["step"]) == result.steps


def test_a_failing_scene_figure_is_a_warning_not_a_lost_run(tmp_path, monkeypatch):
    cfg = _cfg()
    sim = _sim(cfg)

    def broken_figures(self, state, record):
        raise RuntimeError("no figure today")

    monkeypatch.setattr(type(sim.scene), "figures", broken_figures)
    writer = OutputWriter(tmp_path / "run", config=cfg, snapshots=1, vtk=False)
    sim.run([writer])
    m = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert any("no figure today" in w for w in m["warnings"])
    assert m["plots"] == ["plots/final_T.png"]


def test_a_figure_that_fails_to_draw_costs_only_itself(tmp_path, monkeypatch):
    from sphframe.io.plotting import Curve, Figure, LinePanel

    cfg = _cfg()
    sim = _sim(cfg)
    good = Figure("good", [LinePanel([Curve([0.0, 1.0], [0.0, 1.0], label="SPH")])])
    bad = Figure("../outside", [LinePanel([Curve([0.0, 1.0], [0.0, 1.0])])])
    monkeypatch.setattr(type(sim.scene), "figures", lambda self, state, record: [bad, good])
    writer = OutputWriter(tmp_path / "run", config=cfg, snapshots=1, vtk=False)
    sim.run([writer])
    m = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert m["plots"] == ["plots/good.png", "plots/final_T.png"]
    assert any("'../outside'" in w and "plain file name" in w for w in m["warnings"])
    assert not (tmp_path / "outside.png").exists()


# ---- folder names and the schedule --------------------------------------------------------
def test_folder_template_expands_scene_and_time():
    when = datetime(2025, 3, 4, 5, 6, 7)
    assert expand_folder("runs/{scene}-{time}", "dam_break", when) == Path(
        "runs/dam_break-20250304-050607"
    )
    with pytest.raises(ConfigError, match="output.folder"):
        expand_folder("runs/{when}", "x")


def test_resolve_folder_uniquifies_templates_and_refuses_explicit_folders(tmp_path):
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "f").write_text("x")
    with pytest.raises(ConfigError, match="exists and is not empty"):
        resolve_folder(str(busy), "diffusion", explicit=True)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert resolve_folder(str(empty), "diffusion", explicit=True) == empty
    template = str(tmp_path / "{scene}-{time}")
    when = datetime(2025, 3, 4, 5, 6, 7)
    first = resolve_folder(template, "diffusion", now=when)
    assert first == tmp_path / "diffusion-20250304-050607"
    first.mkdir()
    (first / "f").write_text("x")
    assert resolve_folder(template, "diffusion", now=when) == tmp_path / (first.name + "-2")


@pytest.mark.parametrize(
    "n, expected", [(0, []), (1, [2.0]), (2, [0.0, 2.0]), (5, [0.0, 0.5, 1.0, 1.5, 2.0])]
)
def test_snapshot_times_include_both_ends(n, expected):
    assert snapshot_times(n, 2.0) == pytest.approx(expected)


# ---- figures ------------------------------------------------------------------------------
def test_plot_helpers_write_pngs(tmp_path):
    from sphframe.io.plotting import line_compare, main_field, scatter_field

    x = np.random.default_rng(0).random((50, 2))
    p = scatter_field(x, x[:, 0], tmp_path / "a" / "s.png", title="t", label="v")
    assert p.read_bytes()[:4] == b"\x89PNG"
    xs = np.linspace(0, 1, 11)
    q = line_compare(xs, xs**2, None, tmp_path / "l.png")
    r = line_compare(
        xs,
        xs**2,
        np.linspace(0, 1, 50) ** 2,
        tmp_path / "l2.png",
        xlabel="x",
        ylabel="y",
        title="t",
        labels=("a", "b"),
        xs_ref=np.linspace(0, 1, 50),
    )
    assert q.exists() and r.exists()
    s = scatter_field(np.linspace(0, 1, 9)[:, None], np.arange(9.0), tmp_path / "1d.png")
    assert s.exists()
    assert main_field({"x": x, "p": x[:, 0], "T": x[:, 1]})[0] == "p"
    assert main_field({"x": x, "T": x[:, 1]})[0] == "T"
    name, values, _ = main_field({"x": x, "v": np.ones((50, 2))})
    assert name == "speed" and np.allclose(values, np.sqrt(2))


def test_importing_output_and_plotting_does_not_import_matplotlib_or_meshio():
    code = (
        "import sys, sphframe.io.plotting, sphframe.io.output, sphframe.session.runner; "
        "print(sorted(m for m in ('matplotlib', 'meshio') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
