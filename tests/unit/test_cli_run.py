"""``sphframe run``, in process: what it writes, what it prints, and how it fails.

One small diffusion run (8 x 8 intervals, 100 steps) is shared by the tests that read its
output folder.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from sphframe import registry
from sphframe.cli import main
from sphframe.config.pipeline import apply_overrides, load_toml, resolve_config, to_dict

SMALL = [
    "--set",
    "scene.n=8",
    "--set",
    "scene.t_end=0.01",
    "--set",
    "scene.steady_tol=0",
    "--set",
    "time_step.dt=1e-4",
]  # 100 steps; stable (dx^2 / D = 0.016)


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli") / "run"
    rc, out, err = _main(["run", "diffusion", *SMALL, "--out", str(folder)])
    return {"rc": rc, "out": out, "err": err, "folder": folder}


# ---- a successful run ---------------------------------------------------------------------
def test_run_succeeds_and_prints_the_end_table(run_dir):
    assert run_dir["rc"] == 0, run_dir["err"]
    out = run_dir["out"]
    assert out.startswith("running diffusion: 225 particles (49 free)")
    for row in (
        "error L2@t=0.01",
        "error Linf_vs_steady",
        "wall time",
        "startup",
        "steps",
        "particles",
        "particle-steps/s",
        "dt limit",
        "fixed 100%",
    ):
        assert row in out
    assert f"output: {run_dir['folder']}" in out
    assert "Traceback" not in run_dir["err"]


def test_manifest_has_errors_config_plugins_and_environment(run_dir):
    m = json.loads((run_dir["folder"] / "manifest.json").read_text())
    res = m["result"]
    assert set(res["errors"]) >= {"L2@t=0.01", "Linf@t=0.01", "L2_vs_steady"}
    assert all(math.isfinite(v) for v in res["errors"].values())
    assert res["steps"] == 100 and res["particles"] == 225 and res["free_particles"] == 49
    assert res["dt_limits"] == {"fixed": 100}
    assert res["wall_time_s"] > 0 and res["startup_time_s"] > 0
    assert m["config"]["scene"]["n"] == 8 and m["config"]["kernel"]["kind"] == "cubic_spline"
    assert m["plugins"]["kernel"]["distribution"] == "sphframe"
    assert m["plugins"]["equations"][0]["kind"] == "diffusion"
    assert set(m["versions"]) >= {"sphframe", "numba", "numpy", "python"}
    assert m["machine"]["cpu_count"] >= 1
    assert m["command"].startswith("sphframe run diffusion --set scene.n=8")
    assert m["warnings"] == []


def test_npz_snapshots_hold_fields_time_and_step(run_dir):
    files = sorted((run_dir["folder"] / "snapshots").glob("snapshot_*.npz"))
    assert len(files) == 10  # output.snapshots default, both ends included
    times = []
    for f in files:
        with np.load(f, allow_pickle=False) as z:
            assert {"x", "T", "m", "rho", "t", "step", "group", "group_names"} <= set(z.files)
            assert z["x"].shape == (225, 2) and z["T"].shape == (225,)
            assert list(z["group_names"]) == ["fluid", "boundary"]
            assert (z["group"] == 0).sum() == 49
            times.append(float(z["t"]))
    assert times[0] == 0.0 and times[-1] == pytest.approx(0.01)
    assert np.all(np.diff(times) > 0)
    with np.load(files[-1]) as z:
        assert int(z["step"]) == 100
        assert z["T"][49:].max() == pytest.approx(100.0)  # the hot boundary
        assert 0 < z["T"][:49].max() < 100.0


def test_vtu_files_open_with_meshio_and_match_the_npz(run_dir):
    import meshio

    folder = run_dir["folder"]
    vtus = sorted((folder / "vtk").glob("*.vtu"))
    assert len(vtus) == 10
    mesh = meshio.read(vtus[-1])
    with np.load(folder / "snapshots" / "snapshot_0009.npz") as z:
        np.testing.assert_allclose(mesh.points[:, :2], z["x"])
        np.testing.assert_allclose(mesh.point_data["T"], z["T"])
    assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == 225
    assert np.all(mesh.points[:, 2] == 0.0)

    pvd = ET.parse(folder / "snapshots.pvd").getroot()
    sets = pvd.find("Collection").findall("DataSet")
    assert [d.get("file") for d in sets] == [f"vtk/{v.name}" for v in vtus]
    assert float(sets[-1].get("timestep")) == pytest.approx(0.01)


def test_pngs_and_config_toml_are_written(run_dir):
    folder = run_dir["folder"]
    pngs = {p.name for p in (folder / "plots").glob("*.png")}
    assert pngs == {"diffusion_field.png", "diffusion_profile.png", "final_T.png"}
    for p in (folder / "plots").glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    m = json.loads((folder / "manifest.json").read_text())
    assert sorted(m["plots"]) == sorted(f"plots/{n}" for n in pngs)
    # the folder's config.toml is the run's resolved config
    assert to_dict(load_toml(folder / "config.toml")) == m["config"]


def test_no_temporary_folder_is_left_next_to_the_output(run_dir):
    parent = run_dir["folder"].parent
    assert [p.name for p in parent.iterdir()] == ["run"]


def test_existing_output_folder_is_refused_before_running(run_dir):
    before = sorted(p.name for p in run_dir["folder"].iterdir())
    rc, out, err = _main(["run", "diffusion", *SMALL, "--out", str(run_dir["folder"])])
    assert rc == 2
    assert "exists and is not empty" in err and "--out" in err
    assert sorted(p.name for p in run_dir["folder"].iterdir()) == before


def test_no_output_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _main(
        [
            "run",
            "diffusion",
            "--set",
            "scene.n=8",
            "--set",
            "scene.t_end=1e-4",
            "--set",
            "scene.steady_tol=0",
            "--no-output",
            "--quiet",
        ]
    )
    assert rc == 0, err
    assert "output: none" in out and "running" not in out  # --quiet: no start line
    assert list(tmp_path.iterdir()) == []


# ---- config resolution --------------------------------------------------------------------
@pytest.mark.parametrize("scene", registry.available("scenes"))
def test_dump_config_round_trips(scene, tmp_path):
    f = tmp_path / "c.toml"
    rc, out, err = _main(["run", scene, "--dump-config", str(f)])
    assert rc == 0, err
    assert not list(tmp_path.glob("*.tmp"))
    again = tmp_path / "again.toml"
    rc, _, err = _main(["run", str(f), "--dump-config", str(again)])
    assert rc == 0, err
    assert again.read_text() == f.read_text()
    assert to_dict(load_toml(f)) == to_dict(resolve_config(scene))


def test_dump_config_to_stdout_has_every_default_and_the_overrides(capsys):
    rc = main(
        [
            "run",
            "diffusion",
            "--set",
            "kernel.kind=quintic_spline",
            "--set",
            "scene.n=12",
            "--dump-config",
        ]
    )
    assert rc == 0
    data = tomllib.loads(capsys.readouterr().out)
    assert data["scene"]["n"] == 12 and data["scene"]["D"] == 1.0
    assert data["kernel"]["kind"] == "quintic_spline" and "h_factor" in data["kernel"]
    assert set(data) >= {
        "scene",
        "kernel",
        "neighbour_search",
        "equations",
        "boundaries",
        "integrator",
        "time_step",
        "output",
    }


def test_kind_overrides_apply_first_whatever_the_order():
    cfg = resolve_config("diffusion", ["kernel.h_factor=1.5", "kernel.kind=quintic_spline"])
    assert cfg.kernel.kind == "quintic_spline" and cfg.kernel.h_factor == 1.5


def test_an_override_into_a_list_starts_from_the_default_list():
    data = {"scene": {"kind": "diffusion"}}
    apply_overrides(data, ["boundaries.0.field=T"])
    assert data["boundaries"][0]["kind"] == "dirichlet"
    cfg = resolve_config("diffusion", ["boundaries.0.field=T", "scene.n=10"])
    assert len(cfg.boundaries) == 1 and len(cfg.equations) == 1 and cfg.scene.n == 10


def test_out_is_recorded_as_the_output_folder():
    assert resolve_config("diffusion", [], out="res/a").output.folder == "res/a"


# ---- failures are messages, not tracebacks ------------------------------------------------
def test_bad_value_names_the_field_and_writes_nothing(tmp_path):
    out_dir = tmp_path / "out"
    rc, out, err = _main(["run", "diffusion", "--set", "kernel.h_factor=-1", "--out", str(out_dir)])
    assert rc == 2
    assert "kernel.h_factor: Input should be greater than 0" in err
    assert "Traceback" not in err and not out_dir.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["run", "dambreak"], "scene: unknown scene 'dambreak'"),
        (["run", "diffusoin"], "did you mean 'diffusion'?"),
        (["run", "nowhere/run.toml"], "nowhere/run.toml: no such file"),
        (["run", "diffusion", "--set", "scene.n"], "expected PATH=VALUE"),
        (
            ["run", "diffusion", "--set", "kernel.hfactor=2"],
            "kernel.hfactor: Extra inputs are not permitted",
        ),
        (["run", "diffusion", "--set", "equations.3.kind=diffusion"], "equations.3.kind:"),
        (["run", "diffusion", "--set", "scene.n=2"], "scene.n: Input should be greater than"),
        (["run", "diffusion", "--set", "time_step.kind=sometimes"], "time_step: kind 'sometimes'"),
    ],
)
def test_user_errors_exit_2_with_a_message(argv, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _main(argv)
    assert rc == 2
    assert expected in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_unknown_scene_lists_the_available_ones():
    rc, _, err = _main(["run", "dambreak"])
    assert rc == 2 and "available: " in err and "diffusion" in err


def test_invalid_toml_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[scene\nkind = 'diffusion'\n")
    rc, _, err = _main(["run", str(f)])
    assert rc == 2 and "not valid TOML" in err


def test_toml_file_with_a_sparse_config_gets_the_scene_defaults(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text("[scene]\nkind = 'diffusion'\nn = 10\n\n[kernel]\nkind = 'wendland_c2'\n")
    cfg = resolve_config(str(f), ["scene.t_end=0.5"])
    assert cfg.scene.n == 10 and cfg.scene.t_end == 0.5 and cfg.kernel.kind == "wendland_c2"
    assert cfg.time_step.dt == 1e-5  # the scene's default


def test_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for opt in ("--set", "--dump-config", "--out", "--no-output", "--quiet", "TARGET"):
        assert opt in text
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0 and "run" in capsys.readouterr().out
