"""Output meant for pipes and scripts: ``sphframe plugins --format``, ``--version`` and
``sphframe run --json`` (issue 19)."""

from __future__ import annotations

import contextlib
import io
import json
import re
from typing import Literal

import pytest
from rich.console import Console

from sphframe import cli
from sphframe_plugins.kernels.cubic_spline import CubicSpline

# 30 characters each: longer than any column rich would give them at 80 columns
LONG_NAME = "reactive_tracer_with_long_name"
LONG_DIST = "hidden-reactive-tracer-plugins"
assert len(LONG_NAME) == len(LONG_DIST) == 30


class LongNamed(CubicSpline):
    """A third-party kernel with a long name: :math:`W(q) = \\sigma_d (1 - q)^3`."""

    kind: Literal["reactive_tracer_with_long_name"] = "reactive_tracer_with_long_name"


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def long_plugin(fake_plugins):
    fake_plugins.add("kernels", LONG_NAME, LongNamed, dist=LONG_DIST, version="2.10.3")
    return fake_plugins


MARKUP = re.compile(r":math:|mathbf|\\|:class:|:meth:|``")


def test_plain_format_in_a_pipe_keeps_every_name_whole(long_plugin):
    # stdout is a StringIO, not a terminal: the plain columns are the default
    rc, out, err = _main(["plugins"])
    assert rc == 0 and err == ""
    lines = out.splitlines()
    header = lines[0].split()
    assert header == ["group", "name", "status", "distribution", "version", "summary"]
    rows = {line.split()[1]: line.split() for line in lines[1:]}
    assert rows[LONG_NAME][:5] == ["kernels", LONG_NAME, "ok", LONG_DIST, "2.10.3"]
    assert rows["cubic_spline"][:4] == ["kernels", "cubic_spline", "ok", "sphframe"]
    # aligned: every column starts at its header's offset on every line
    for col in header[1:]:
        at = lines[0].index(col)
        assert all(line[at - 2 : at] == "  " and line[at] != " " for line in lines), col
    assert not MARKUP.search(out), MARKUP.search(out)
    assert "long name: W(q) = σ_d (1 − q)³" in out


def test_table_format_at_80_columns_never_wraps_a_name(long_plugin, monkeypatch):
    monkeypatch.setattr(cli, "_console", lambda: Console(width=80, force_terminal=False))
    rc, out, _ = _main(["plugins", "--format", "table", "--group", "kernels"])
    assert rc == 0
    assert max(len(line) for line in out.splitlines()) <= 80
    assert LONG_NAME in out and LONG_DIST in out  # whole, on one line each
    (line,) = [ln for ln in out.splitlines() if LONG_NAME in ln]
    assert LONG_DIST in line
    assert not MARKUP.search(out)


def test_json_format_lists_every_plugin_with_its_distribution(long_plugin):
    rc, out, _ = _main(["plugins", "--format", "json"])
    assert rc == 0
    rows = json.loads(out)
    mine = [r for r in rows if r["name"] == LONG_NAME]
    assert mine == [
        {
            "group": "kernels",
            "name": LONG_NAME,
            "status": "ok",
            "distribution": LONG_DIST,
            "version": "2.10.3",
            "summary": mine[0]["summary"],
        }
    ]
    assert mine[0]["summary"].startswith("A third-party kernel with a long name: W(q) = σ")
    assert {r["group"] for r in rows} == {
        "kernels",
        "neighbour_search",
        "equations",
        "boundaries",
        "integrators",
        "scenes",
    }
    assert not any(MARKUP.search(r["summary"]) for r in rows)


def test_broken_plugin_is_counted_on_stderr_in_plain_format(fake_plugins):
    fake_plugins.add("kernels", "missing_module", value="acme_sph_not_installed.kernels:K")
    rc, out, err = _main(["plugins", "--group", "kernels"])
    assert rc == 0
    (line,) = [ln for ln in out.splitlines() if ln.split()[1] == "missing_module"]
    assert line.split()[2] == "broken" and "ModuleNotFoundError" in line
    assert err == "sphframe: 1 plugin(s) unusable; see status\n"


def test_version_lists_sphframe_and_each_plugin_distribution(long_plugin, capsys):
    from sphframe.version import __version__

    with pytest.raises(SystemExit) as exit_:
        cli.main(["--version"])
    assert exit_.value.code == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"sphframe {__version__}"
    mine = [ln.split() for ln in lines if LONG_DIST in ln]
    assert mine == [[LONG_DIST, "2.10.3", "kernels"]]
    (own,) = [ln.split(None, 2) for ln in lines[1:] if ln.split()[0] == "sphframe"]
    assert own[1] == __version__ and "scenes" in own[2]


def test_version_is_the_installed_distributions():
    # one place: pyproject.toml's version, read back from the installed metadata
    import tomllib
    from importlib.metadata import version
    from pathlib import Path

    from sphframe.version import __version__

    project = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    assert __version__ == version("sphframe") == project["project"]["version"]


SMALL = ["--set", "scene.n=8", "--set", "scene.t_end=0.01", "--set", "scene.steady_tol=0"]
SMALL += ["--set", "time_step.dt=1e-4"]  # 100 steps


def test_run_json_prints_the_record_alone_on_stdout(tmp_path):
    folder = tmp_path / "run"
    rc, out, err = _main(["run", "diffusion", *SMALL, "--out", str(folder), "--json"])
    assert rc == 0, err
    record = json.loads(out)  # stdout is one JSON document and nothing else
    assert record["status"] == "done" and record["exit_status"] == 0
    assert record["output"] == str(folder) and folder.is_dir()
    assert record["steps"] == 100 and record["scene"] == "diffusion"
    manifest = json.loads((folder / "manifest.json").read_text())
    assert record["errors"] == pytest.approx(manifest["result"]["errors"])
    assert record["wall_time_s"] > 0
    # the human report still goes somewhere: stderr
    assert "running diffusion" in err and "wall time" in err


def test_run_json_without_output_and_unstable_run(tmp_path):
    rc, out, _ = _main(["run", "diffusion", *SMALL, "--no-output", "--json"])
    assert rc == 0 and json.loads(out)["output"] is None
    # a step 6 times the explicit diffusion limit (test_guard.py's hostile command): the
    # guard stops it, exit 3, and the record says so
    unstable = ["--set", "scene.n=10", "--set", "time_step.dt=0.006", "--set", "scene.t_end=0.5"]
    unstable += ["--set", "scene.steady_tol=0", "--no-output", "--json", "--no-checks"]
    rc, out, err = _main(["run", "diffusion", *unstable])
    record = json.loads(out)
    assert rc == 3 and record["status"] == "unstable" and record["exit_status"] == 3
    assert "errors" not in record and record["step"] > 0
    assert "became unstable" in err
