"""Faults (issue 8): signals, stale temporary folders, output errors, hostile config files."""

from __future__ import annotations

import contextlib
import errno
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sphframe.cli import main

SMALL = [
    "--set",
    "scene.n=8",
    "--set",
    "scene.t_end=0.002",
    "--set",
    "scene.steady_tol=0",
    "--set",
    "time_step.dt=1e-4",
    "--quiet",
]


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


# ---- signals ----------------------------------------------------------------------------------
def _start(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sphframe.cli",
            "run",
            "diffusion",
            "--set",
            "scene.n=10",
            "--set",
            "scene.t_end=100",
            "--set",
            "scene.steady_tol=0",
            "--set",
            "output.vtk=false",
            "--set",
            "output.plots=false",
            "--out",
            str(out),
            "--quiet",
            *extra,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for(cond, proc, limit=120.0):
    t0 = time.monotonic()
    while not cond():
        if proc.poll() is not None:
            raise AssertionError(f"the run ended early: {proc.communicate()}")
        if time.monotonic() - t0 > limit:
            proc.kill()
            raise AssertionError("timed out waiting for the run")
        time.sleep(0.05)


@pytest.mark.parametrize(
    "sig,code",
    [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)],
    ids=["TERM", "HUP", "INT"],
)
def test_a_signal_mid_run_exits_128_plus_n_and_leaves_no_folder(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = _start(out)
    tmp = tmp_path / f".run.tmp-{proc.pid}"
    _wait_for(lambda: (tmp / "snapshots").is_dir(), proc)
    time.sleep(0.5)  # well inside the stepping loop
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "interrupted at step" in err and signal.Signals(sig).name in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_with_checkpoints_writes_a_final_checkpoint_and_keeps_the_folder(tmp_path):
    from sphframe.io import checkpoint

    out = tmp_path / "run"
    proc = _start(out, "--set", 'output.checkpoint_every="100000 steps"')
    tmp = tmp_path / f".run.tmp-{proc.pid}"
    _wait_for(lambda: (tmp / "snapshots").is_dir(), proc)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "checkpoint written" in err and "--resume" in err
    data = checkpoint.load(tmp)  # the final checkpoint: the state at the interrupt
    assert data["sim"]["step"] > 0 and not out.exists()


# ---- stale temporary folders --------------------------------------------------------------------
def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_temporary_folders_are_swept_or_reported(tmp_path):
    dead = _dead_pid()
    stale = tmp_path / f".old.tmp-{dead}"
    (stale / "snapshots").mkdir(parents=True)
    resumable = tmp_path / f".other.tmp-{dead}"
    (resumable / "checkpoint").mkdir(parents=True)
    (resumable / "checkpoint" / "checkpoint.pkl").write_bytes(b"x")
    alive = tmp_path / f".busy.tmp-{os.getpid()}"  # a live process: left alone
    alive.mkdir()
    unrelated = tmp_path / ".notes.tmp-abc"
    unrelated.mkdir()
    rc, _, err = _main(["run", "diffusion", *SMALL, "--out", str(tmp_path / "new")])
    assert rc == 0, err
    assert not stale.exists()
    assert f"removed the temporary folder of a dead run: {stale}" in err
    assert resumable.exists() and "--resume" in err
    assert alive.exists() and unrelated.exists()


# ---- output errors ----------------------------------------------------------------------------
def test_out_under_a_regular_file_is_refused_before_the_run(tmp_path):
    (tmp_path / "afile").write_text("")
    rc, out, err = _main(["run", "diffusion", *SMALL, "--out", str(tmp_path / "afile" / "x")])
    assert rc == 2 and "is a file, not a folder" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("out", ["afile/s", "afile"])
def test_study_out_at_or_under_a_regular_file_is_refused_before_any_run(tmp_path, out):
    (tmp_path / "afile").write_text("")
    rc, _, err = _main(
        ["study", "diffusion", "--sweep", "scene.n=10", "--quiet", "--out", str(tmp_path / out)]
    )
    assert rc == 2 and "--out" in err and "Traceback" not in err
    assert "is a file, not a folder" in err or "is not a folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("length", [250, 300])
def test_an_output_name_too_long_for_its_temporary_sibling_is_refused(tmp_path, length):
    # issue 18, item 8: .NAME.tmp-PID must fit in the file system's 255 bytes too
    out = tmp_path / ("x" * length)
    rc, _, err = _main(["run", "diffusion", *SMALL, "--out", str(out)])
    assert rc == 2 and "--out" in err and "bytes" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
    rc, _, err = _main(["run", "--resume", str(out)])
    assert rc == 2 and "Traceback" not in err


def test_out_in_an_unwritable_place_is_refused(tmp_path, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access
    monkeypatch.setattr(
        os, "access", lambda p, mode, **kw: False if Path(p) == ro else real(p, mode, **kw)
    )
    rc, _, err = _main(["run", "diffusion", *SMALL, "--out", str(ro / "x" / "y")])
    assert rc == 2 and f"{ro} is not writable" in err
    assert list(ro.iterdir()) == []


def test_out_where_creating_fails_at_run_time_exits_4(tmp_path):
    """/sys refuses mkdir even to root, though access() says it is writable."""
    target = Path("/sys/sphframe-test-run/x")
    if target.parent.exists() or not Path("/sys").is_dir():
        pytest.skip("needs a /sys that refuses new folders")
    rc, _, err = _main(["run", "diffusion", *SMALL, "--out", str(target)])
    assert rc == 4 and "cannot write the output" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("where", ["first", "last"])
def test_a_full_disk_exits_4_with_one_line_and_no_folder(tmp_path, monkeypatch, where):
    from sphframe.io import output

    real = output.write_npz
    calls = []

    def full(path, *a, **kw):
        calls.append(path)
        if where == "first" or "0002" in path.name:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(output, "write_npz", full)
    rc, _, err = _main(
        ["run", "diffusion", *SMALL, "--set", "output.snapshots=3", "--out", str(tmp_path / "run")]
    )
    assert rc == 4, err
    assert "No space left on device" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


# ---- reading the config -------------------------------------------------------------------------
def test_a_deeply_nested_config_is_refused(tmp_path):
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 500 + "]" * 500 + "\n")
    rc, _, err = _main(["run", str(f)])
    assert rc == 2 and "nested more than 32 levels" in err


def test_a_symlink_loop_is_refused(tmp_path):
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    rc, _, err = _main(["run", str(tmp_path / "a.toml")])
    assert rc == 2 and "symbolic link loop" in err


def test_a_fifo_is_refused_without_blocking(tmp_path):
    f = tmp_path / "cfg.toml"
    os.mkfifo(f)
    proc = subprocess.run(
        [sys.executable, "-m", "sphframe.cli", "run", str(f)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and "FIFO" in proc.stderr


def test_an_unreadable_config_is_refused(tmp_path, monkeypatch):
    f = tmp_path / "cfg.toml"
    f.write_text('scene = "diffusion"\n')
    real = os.open

    def denied(path, *a, **kw):
        if Path(path) == f:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(os, "open", denied)
    rc, _, err = _main(["run", str(f)])
    assert rc == 2 and "cannot read (Permission denied)" in err


def test_a_broken_or_binary_config_is_refused(tmp_path):
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00")
    rc, _, err = _main(["run", str(f)])
    assert rc == 2 and "not UTF-8" in err
    g = tmp_path / "broken.toml"
    g.symlink_to(tmp_path / "nowhere.toml")
    rc, _, err = _main(["run", str(g)])
    assert rc == 2 and "symbolic link to a missing file" in err


def test_a_deep_override_value_is_refused():
    rc, _, err = _main(["run", "diffusion", "--set", "scene.x=" + "[" * 600 + "]" * 600])
    assert rc == 2 and "nested too deeply" in err


# ---- found by the hostile-command catalogue (issue 18) ----------------------------------------
def test_a_fixed_dt_that_would_never_end_is_refused(tmp_path):
    rc, _, err = _main(
        ["run", "dam_break", "--set", "scene.n=8", "--set", "time_step.kind=fixed"]
        + ["--set", "time_step.dt=1e-300", "--out", str(tmp_path / "r"), "--quiet"]
    )
    assert rc == 2
    assert "time_step.dt: dt = 1e-300 s takes 1.89e+299 steps" in err
    assert list(tmp_path.iterdir()) == []


def test_dump_config_to_an_unwritable_place_is_one_line_exit_4(tmp_path, monkeypatch):
    import sphframe.config.pipeline as pipeline

    def full(self, text, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pipeline.Path, "write_text", full)
    dest = tmp_path / "cfg.toml"
    rc, _, err = _main(["run", "dam_break", "--dump-config", str(dest)])
    assert rc == 4
    assert (
        err.strip()
        == f"sphframe: cannot write the config: No space left on device: {dest}; nothing written"
    )
    assert list(tmp_path.iterdir()) == []


def test_the_tui_without_a_terminal_is_refused():
    """`sphframe tui < /dev/null` spun at 35 % of a core, drawing to nothing."""
    proc = subprocess.run(
        [sys.executable, "-m", "sphframe.cli", "tui", "dam_break"],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "the terminal UI needs a terminal" in proc.stderr


def test_a_preview_that_cannot_be_written_is_one_line_exit_4(tmp_path):
    dest = tmp_path / "file" / "p.png"
    (tmp_path / "file").write_text("a file, not a folder")
    case = Path(__file__).parents[2] / "examples" / "cases" / "dam_break.toml"
    rc, _, err = _main(["preview", str(case), "--out", str(dest)])
    assert rc == 4
    assert err.startswith("sphframe: cannot write the preview: ") and str(dest) in err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
