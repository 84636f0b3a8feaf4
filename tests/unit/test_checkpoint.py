"""Checkpoint and resume (issue 8): a dam break killed with SIGKILL and resumed reaches the
same final state as an uninterrupted run."""

from __future__ import annotations

import contextlib
import io
import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sphframe.cli import main
from sphframe.io import checkpoint
from sphframe.io.folder import has_checkpoint

DAM = [
    "dam_break",
    "--set",
    "scene.n=12",
    "--set",
    "scene.T_end=3.0",
    "--set",
    'output.checkpoint_every="50 steps"',
    "--set",
    "output.vtk=false",
    "--set",
    "neighbour_search.reorder=3",  # re-sorted: ids and work arrays resume too
    "--set",
    "output.plots=false",
    "--set",
    "output.snapshots=5",
    "--quiet",
]


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _killed_run(folder: Path, cwd: Path | None = None) -> Path:
    """Start the dam break in a process (in ``cwd``, where ``folder`` may be relative), SIGKILL
    it after its first checkpoints; return the temporary folder it leaves."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sphframe.cli", "run", *DAM, "--out", str(folder)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=cwd,
    )
    where = folder if cwd is None else cwd / folder
    tmp = where.with_name(f".{where.name}.tmp-{proc.pid}")
    t0 = time.monotonic()
    while not has_checkpoint(tmp):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < 120
        time.sleep(0.02)
    time.sleep(0.05)  # a little after the first checkpoint, well before the end
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not where.exists() and tmp.is_dir()
    return tmp


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("ck")
    rc, _, err = _main(["run", *DAM, "--out", str(base / "full")])
    assert rc == 0, err
    tmp = _killed_run(base / "killed")
    data = checkpoint.load(tmp)
    return {"base": base, "tmp": tmp, "killed_at": data["sim"]["step"]}


def test_a_killed_run_resumes_to_the_same_final_state(runs):
    base = runs["base"]
    full = base / "full"
    assert not (full / "checkpoint").exists()  # a finished run keeps no checkpoint
    steps = json.loads((full / "manifest.json").read_text())["result"]["steps"]
    assert 0 < runs["killed_at"] < steps  # killed in the middle
    rc, _, err = _main(["run", "--resume", str(base / "killed"), "--quiet"])
    assert rc == 0, err
    resumed = base / "killed"
    assert not runs["tmp"].exists()  # the temporary folder became the output folder
    a, b = (json.loads((f / "manifest.json").read_text()) for f in (full, resumed))
    assert a["result"]["steps"] == b["result"]["steps"]
    assert a["result"]["errors"] == b["result"]["errors"]  # the scene's history too
    assert [s["t"] for s in a["snapshots"]] == [s["t"] for s in b["snapshots"]]
    for s in a["snapshots"]:
        x, y = np.load(full / s["npz"]), np.load(resumed / s["npz"])
        # the particles were re-sorted at rebuilds (neighbour_search.reorder): the same order
        np.testing.assert_array_equal(y["id"], x["id"])
        for k in x.files:
            if x[k].dtype.kind == "f":
                # round-off at most; in practice bit for bit (the same operations in order)
                np.testing.assert_allclose(y[k], x[k], rtol=1e-13, atol=1e-13, err_msg=k)


def test_resume_with_a_changed_config_is_refused(tmp_path):
    tmp = _fake_killed(tmp_path)
    rc, _, err = _main(
        ["run", DAM[0], *DAM[1:2], "scene.n=14", *DAM[3:], "--resume", str(tmp_path / "run")]
    )
    assert rc == 2
    assert "--resume: config changed: scene.n: 12 in the checkpoint, 14 now" in err
    assert tmp.exists()


def test_resume_with_other_plugin_versions_is_refused(tmp_path):
    tmp = _fake_killed(tmp_path)
    path = tmp / "checkpoint" / "checkpoint.pkl"
    data = pickle.loads(path.read_bytes())
    data["plugins"]["kernel"]["version"] = "0.0.1"
    path.write_bytes(pickle.dumps(data))
    rc, _, err = _main(["run", "--resume", str(tmp)])
    assert rc == 2 and "plugin changed: kernel.version: '0.0.1' in the checkpoint" in err


def test_resume_without_a_checkpoint_is_refused(tmp_path):
    rc, _, err = _main(["run", "--resume", str(tmp_path / "nothing")])
    assert rc == 2 and "no checkpoint for" in err and "checkpoint_every" in err


@pytest.mark.parametrize(
    "value", ["-1", '"3 parsecs"', "inf", '"0 steps"', "0", "0.0", '"0 s"', "true", "false"]
)
def test_a_bad_checkpoint_interval_is_refused(value):
    rc, _, err = _main(
        ["run", "diffusion", "--set", f"output.checkpoint_every={value}", "--no-output"]
    )
    assert rc == 2 and "output.checkpoint_every" in err


def test_checkpoints_in_simulated_time_are_written_atomically(tmp_path, monkeypatch):
    from sphframe.io.checkpoint import Checkpointer

    seen = []
    real = Checkpointer.write

    def spy(self, sim):
        path = real(self, sim)
        seen.append((sim.state.t, sorted(p.name for p in path.parent.iterdir())))
        return path

    monkeypatch.setattr(Checkpointer, "write", spy)
    rc, _, err = _main(
        [
            "run",
            "diffusion",
            "--set",
            "scene.n=8",
            "--set",
            "scene.t_end=0.01",
            "--set",
            "scene.steady_tol=0",
            "--set",
            "time_step.dt=1e-4",
            "--set",
            "output.checkpoint_every=0.0025",
            "--out",
            str(tmp_path / "run"),
            "--quiet",
        ]
    )
    assert rc == 0, err
    assert [round(t, 6) for t, _ in seen] == [0.0025, 0.005, 0.0075, 0.01]
    assert all(names == ["checkpoint.pkl"] for _, names in seen)  # no .part left


def _fake_killed(tmp_path: Path) -> Path:
    """A temporary folder with a checkpoint, as a killed run leaves it (made in-process by
    interrupting at step 60 with a checkpoint every 50 steps, then renaming it to a dead
    process's name)."""
    from sphframe.io.output import OutputWriter

    real = OutputWriter.discard
    OutputWriter.discard = lambda self: None  # keep the folder as SIGKILL would
    try:
        from sphframe.solver import simulation

        real_step = simulation.Simulation.step

        def step(self):
            if self.state is not None and self.state.step == 60:
                raise RuntimeError("killed")
            return real_step(self)

        simulation.Simulation.step = step
        try:
            with pytest.raises(RuntimeError, match="killed"):
                _main(["run", *DAM, "--out", str(tmp_path / "run")])
        finally:
            simulation.Simulation.step = real_step
    finally:
        OutputWriter.discard = real
    [tmp] = [p for p in tmp_path.iterdir() if p.name.startswith(".run.tmp-")]
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    dead = tmp.with_name(f".run.tmp-{p.pid}")
    tmp.rename(dead)
    assert has_checkpoint(dead)
    return dead


def test_a_resume_from_another_working_folder_writes_where_the_run_was_going(tmp_path, monkeypatch):
    # issue 18, item 1: the run was started in a/ with a relative --out; resumed from a/'s
    # parent, its result (and its temporary folder) must stay in a/run, not land in ./run
    (tmp_path / "a").mkdir()
    _killed_run(Path("run"), cwd=tmp_path / "a")
    monkeypatch.chdir(tmp_path)
    rc, _, err = _main(["run", "--resume", "a/run", "--quiet"])
    assert rc == 0, err
    assert (tmp_path / "a" / "run" / "manifest.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["run"]


def test_a_second_resume_of_the_same_run_is_refused_up_front(tmp_path):
    # issue 18, item 2: the first resume takes the dead run's folder up at once; the second
    # finds a live run's folder and is refused (exit 2, naming the process) before any work
    tmp = _killed_run(tmp_path / "run")
    first = checkpoint.Resume.find(tmp_path / "run").claim()
    assert first.folder.name == f".run.tmp-{os.getpid()}" and not tmp.exists()
    rc, _, err = _main(["run", "--resume", str(tmp_path / "run"), "--quiet"])
    assert rc == 2 and f"process {os.getpid()}" in err and "Traceback" not in err
    assert first.folder.is_dir()  # the first one's folder is untouched


def test_a_refused_resume_is_headed_as_such_not_as_an_invalid_configuration(tmp_path):
    # issue 18, item 9: "invalid configuration:" over "no checkpoint for ..." misled
    rc, _, err = _main(["run", "--resume", str(tmp_path / "nothing")])
    assert rc == 2 and err.startswith("sphframe: cannot resume:\n")
    assert "invalid configuration" not in err


def test_a_checkpoint_from_before_a_field_was_added_resumes(tmp_path):
    """A checkpoint written by a version without a field added since (output.frames and
    output.animation came after some runs were checkpointed) resumes: the field takes its
    default, which is what that run did. Found resuming a 3D case checkpointed an hour earlier
    ('config changed: output.frames: not in the checkpoint, 0 now')."""
    import pickle

    tmp = _fake_killed(tmp_path)
    path = tmp / "checkpoint" / "checkpoint.pkl"
    data = pickle.loads(path.read_bytes())
    for key in ("frames", "animation"):
        data["config"]["output"].pop(key, None)
    path.write_bytes(pickle.dumps(data))
    rc, _, err = _main(["run", "--resume", str(tmp_path / "run"), "--quiet"])
    assert rc == 0, err
    assert (tmp_path / "run" / "manifest.json").is_file()


def test_a_checkpoint_whose_existing_field_differs_is_still_refused(tmp_path):
    import pickle

    tmp = _fake_killed(tmp_path)
    path = tmp / "checkpoint" / "checkpoint.pkl"
    data = pickle.loads(path.read_bytes())
    data["config"]["output"].pop("frames", None)
    data["config"]["scene"]["n"] = 13  # as if the run had been another
    path.write_bytes(pickle.dumps(data))
    rc, _, err = _main(["run", *DAM, "--resume", str(tmp_path / "run")])
    assert rc == 2
    assert "--resume: config changed: scene.n: 13 in the checkpoint, 12 now" in err
    assert "output.frames" not in err
