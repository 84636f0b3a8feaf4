"""The generated-module cache: last use recorded, stale modules removed with their numba
files, the rest kept (sphframe.compile.cache, ``sphframe cache``)."""

from __future__ import annotations

import os
import uuid

import pytest

from sphframe import cli
from sphframe.compile import jit
from sphframe.compile.cache import clear, entries

DAY = 86400.0


def _fake_module(root, name, used_days_ago, now):
    """A generated module with a stamp and two numba cache files, last used that long ago."""
    src = root / f"{name}.py"
    src.write_text("x = 1\n")
    stamp = root / f"{name}.used"
    stamp.touch()
    cache = root / "__pycache__"
    cache.mkdir(exist_ok=True)
    extra = [cache / f"{name}.fused-12.py311.nbi", cache / f"{name}.fused-12.py311.1.nbc"]
    for f in extra:
        f.write_bytes(b"0" * 100)
    t = now - used_days_ago * DAY
    for f in (src, stamp, *extra):
        os.utime(f, (t, t))
    return [src, stamp, *extra]


def test_clear_removes_only_what_was_not_used_and_all_its_files(tmp_path):
    now = 1.8e9
    old = _fake_module(tmp_path, "fused_2d_old", 40, now)
    new = _fake_module(tmp_path, "fused_2d_new", 1, now)
    found = entries(tmp_path)
    assert [e.name for e in found] == ["fused_2d_old", "fused_2d_new"]  # oldest first
    assert found[0].size == 6 + 200
    done = clear(tmp_path, older_than_days=30, now=now)
    assert (done.removed, done.freed, done.failed) == (1, 206, [])
    assert not any(f.exists() for f in old)
    assert all(f.exists() for f in new)
    assert clear(tmp_path, now=now).removed == 1  # everything
    assert entries(tmp_path) == []


def test_a_module_without_a_stamp_counts_from_its_source(tmp_path):
    now = 1.8e9
    files = _fake_module(tmp_path, "fused_1d_legacy", 10, now)
    files[1].unlink()  # written before stamps existed
    assert clear(tmp_path, older_than_days=20, now=now).removed == 0
    assert clear(tmp_path, older_than_days=5, now=now).removed == 1


@pytest.mark.parametrize("days", [-1.0, float("nan")])
def test_a_bad_age_is_refused(tmp_path, days):
    with pytest.raises(ValueError, match="older_than_days"):
        clear(tmp_path, older_than_days=days)


def test_importing_a_generated_module_records_its_use(tmp_path, monkeypatch):
    jit._ensure_package(jit.cache_dir())  # the package of generated modules stays where it is
    monkeypatch.setenv("SPHFRAME_CACHE_DIR", str(tmp_path))
    name = f"test_module_{uuid.uuid4().hex}"
    mod = jit.import_generated(name, "VALUE = 42\n")
    assert mod.VALUE == 42
    assert (tmp_path / f"{name}.used").exists()
    assert [e.name for e in entries(tmp_path)] == [name]


def test_cache_command_reports_and_clears(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SPHFRAME_CACHE_DIR", str(tmp_path))
    import time

    _fake_module(tmp_path, "fused_3d_stale", 100, time.time())
    assert cli.main(["cache"]) == 0
    assert "1 generated modules" in capsys.readouterr().out
    assert cli.main(["cache", "clear", "--older-than", "30"]) == 0
    assert "removed 1 generated modules (not used for 30 days)" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main(["cache", "clear", "--older-than", "-3"])
    assert exc.value.code == 2
    assert "must be a finite number of days >= 0" in capsys.readouterr().err


def test_a_file_that_cannot_be_removed_is_reported_and_its_module_kept(tmp_path, monkeypatch):
    import sphframe.compile.cache as jc

    now = 1.8e9
    files = _fake_module(tmp_path, "fused_2d_locked", 40, now)
    real_unlink = os.unlink

    def unlink(path):
        if str(path).endswith(".nbc"):
            raise PermissionError(13, "Permission denied")
        real_unlink(path)

    monkeypatch.setattr(jc.os, "unlink", unlink)
    done = clear(tmp_path, now=now)
    assert done.removed == 0 and done.failed[0][1] == "Permission denied"
    assert files[0].exists()  # the source stays: the module is still importable


def test_a_sized_loop_and_its_serial_twin_keep_apart_in_the_cache(tmp_path, monkeypatch):
    # numba keys its on-disk cache by module, name and line, not by the options: compiled from
    # one function, the parallel loop found the serial one's entry and ran without threads
    import importlib

    import numba
    import numpy as np

    if numba.get_num_threads() < 2:
        pytest.skip("needs two threads")
    name = f"twin_{uuid.uuid4().hex}"
    (tmp_path / f"{name}.py").write_text(
        "import numba\nfrom sphframe.compile.jit import sized_loop\n\n\n@sized_loop()\n"
        "def thread_ids(a):\n    for i in numba.prange(a.shape[0]):\n"
        "        a[i] = numba.get_thread_id()\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    loop = importlib.import_module(name).thread_ids
    a = np.zeros(100_000)
    loop.serial(a)
    assert a.max() == 0.0
    loop.parallel(a)
    assert a.max() > 0.0
    assert loop(np.zeros(10)) is None and loop.pick(10) is loop.serial
