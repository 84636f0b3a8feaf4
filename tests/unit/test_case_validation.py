"""The case scene refuses each geometry mistake before any particle is built: exit 2, a
message naming the part by index and name and the rule broken, nothing written."""

from __future__ import annotations

import copy

import meshio
import numpy as np
import pytest
import tomli_w

from sphframe.cli import main

DX = 0.01


def tank_case(**scene) -> dict:
    """A small 2D dam break: a tank 0.4 x 0.3 m open at the top, a column 0.1 x 0.2 m."""
    base = {
        "kind": "case",
        "dim": 2,
        "dx": DX,
        "t_end": 0.001,
        "domain": {"lo": [0.0, 0.0], "hi": [0.4, 0.3]},
        "geometry": [
            {"kind": "wall_box", "name": "tank", "lo": [0.0, 0.0], "hi": [0.4, 0.3]},
            {"kind": "fluid_box", "name": "water", "lo": [0.0, 0.0], "hi": [0.1, 0.2]},
        ],
    }
    base.update(scene)
    return {"scene": base}


def refused(tmp_path, capsys, data: dict) -> str:
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(data))
    out = tmp_path / "out"
    rc = main(["run", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert not out.exists(), "a refused case must write nothing"
    assert "invalid configuration" in err
    return err


def with_part(part: dict, index: int | None = None, **scene) -> dict:
    data = tank_case(**scene)
    geo = data["scene"]["geometry"]
    geo.insert(len(geo) if index is None else index, part)
    return data


def test_part_outside_the_domain(tmp_path, capsys):
    data = with_part({"kind": "obstacle_box", "name": "rock", "lo": [0.3, 0.0], "hi": [0.5, 0.1]})
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[2] 'rock' (obstacle_box): lies outside the domain" in err


def test_empty_fluid_region(tmp_path, capsys):
    # inside the domain, but narrower than a lattice cell centre: no point in it
    data = with_part({"kind": "fluid_box", "name": "film", "lo": [0.2, 0.011], "hi": [0.3, 0.0149]})
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[2] 'film' (fluid_box)" in err
    # the thinness rule fires first for this one; an empty region of normal size:
    data = with_part({"kind": "fluid_box", "name": "dry", "lo": [0.2, 0.0], "hi": [0.3, 0.1]})
    data["scene"]["geometry"].insert(
        0, {"kind": "obstacle_box", "name": "block", "lo": [0.2, 0.0], "hi": [0.3, 0.1]}
    )
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[3] 'dry' (fluid_box): the fluid region is empty" in err


def test_part_thinner_than_dx(tmp_path, capsys):
    data = with_part(
        {"kind": "obstacle_box", "name": "plate", "lo": [0.2, 0.0], "hi": [0.205, 0.1]}
    )
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[2] 'plate' (obstacle_box): is 0.005 m thin, thinner than dx" in err


def test_fluid_overlapping_a_wall_is_refused_or_removed(tmp_path, capsys):
    data = with_part(
        {"kind": "wall_polygon", "name": "step", "points": [[0.05, 0], [0.2, 0], [0.2, 0.06]]}
    )
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[1] 'water' (fluid_box): overlaps a wall" in err
    assert "remove_overlap" in err
    # with remove_overlap the case runs and says how many were removed
    data["scene"]["remove_overlap"] = True
    path = tmp_path / "ok.toml"
    path.write_text(tomli_w.dumps(data))
    rc = main(["run", str(path), "--no-output", "--quiet", "--set", "scene.t_end=1e-5"])
    err = capsys.readouterr().err
    assert rc == 0, err
    # the triangle (0.05,0)-(0.2,0)-(0.2,0.06) covers the column's lattice points (x < 0.1)
    # with y <= 0.4 (x - 0.05): on the row y = 0.005 those at x >= 0.0625 (0.065 ... 0.095),
    # on the row y = 0.015 those at x >= 0.0875 (0.095): 4 + 1 = 5
    assert "removed 5 fluid particles inside walls" in err


def test_fluid_open_to_the_domain_edge(tmp_path, capsys):
    data = tank_case()
    data["scene"]["geometry"][0]["open"] = ["top", "x+"]
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[1] 'water' (fluid_box): the walls leave this fluid open" in err
    assert "at x+" in err
    # periodic along x closes it (with a periodic boundary and a tank open at both ends)
    data["scene"]["geometry"][0]["open"] = ["top", "x+", "x-"]
    data["scene"]["periodic"] = [0]
    path = tmp_path / "ok.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["run", str(path), "--dump-config", str(tmp_path / "dump.toml")]) == 0


def test_open_mesh_is_refused(tmp_path, capsys):
    # a tetrahedron with one face missing
    pts = np.array([[0.1, 0.05, 0.1], [0.2, 0.05, 0.1], [0.1, 0.15, 0.1], [0.1, 0.05, 0.2]])
    mesh = tmp_path / "open.obj"
    meshio.write_points_cells(str(mesh), pts, [("triangle", np.array([[0, 2, 1], [0, 1, 3]]))])
    data = {
        "scene": {
            "kind": "case",
            "dim": 3,
            "dx": 0.02,
            "t_end": 0.001,
            "domain": {"lo": [0, 0, 0], "hi": [0.3, 0.3, 0.3]},
            "geometry": [
                {"kind": "wall_box", "name": "tank", "lo": [0, 0, 0], "hi": [0.3, 0.3, 0.3]},
                {"kind": "fluid_box", "name": "water", "lo": [0, 0, 0], "hi": [0.3, 0.04, 0.3]},
                {"kind": "obstacle_mesh", "name": "rock", "file": str(mesh)},
            ],
        }
    }
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[2] 'rock' (obstacle_mesh): the mesh" in err
    assert "is not closed" in err


def test_a_part_in_the_wrong_dimension(tmp_path, capsys):
    data = with_part(
        {"kind": "obstacle_sphere", "name": "ball", "centre": [0.2, 0.1], "radius": 0.03}
    )
    err = refused(tmp_path, capsys, data)
    assert "scene.geometry[2] 'ball' (obstacle_sphere): exists only in 3D" in err


def test_several_mistakes_are_all_named(tmp_path, capsys):
    data = tank_case()
    bad = copy.deepcopy(data["scene"]["geometry"])
    bad.append({"kind": "obstacle_box", "name": "a", "lo": [0.3, 0.0], "hi": [0.5, 0.1]})
    bad.append({"kind": "obstacle_box", "name": "b", "lo": [0.2, 0.0], "hi": [0.201, 0.1]})
    data["scene"]["geometry"] = bad
    err = refused(tmp_path, capsys, data)
    assert "'a' (obstacle_box): lies outside" in err
    assert "'b' (obstacle_box): is 0.001 m thin" in err


def test_martin_moyce_needs_a_column_at_the_corner(tmp_path, capsys):
    data = tank_case(reference="martin_moyce")
    data["scene"]["geometry"][1]["lo"] = [0.1, 0.0]
    data["scene"]["geometry"][1]["hi"] = [0.2, 0.2]
    err = refused(tmp_path, capsys, data)
    assert "scene.reference: 'martin_moyce' needs" in err


@pytest.mark.parametrize("open_sides", [["top"], ["top", "x-"]])
def test_valid_cases_load(tmp_path, open_sides):
    data = tank_case()
    data["scene"]["geometry"][0]["open"] = open_sides
    if "x-" in open_sides:  # the column then stands away from the open end, behind a wall
        data["scene"]["geometry"].insert(
            0,
            {"kind": "wall_polyline", "name": "gate", "points": [[0.15, 0.3], [0.15, 0.0]]},
        )
        data["scene"]["geometry"][2]["lo"] = [0.2, 0.0]
        data["scene"]["geometry"][2]["hi"] = [0.3, 0.2]
        data["scene"]["geometry"][0]["side"] = "right"  # layers at x < 0.15
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(data))
    assert main(["run", str(path), "--dump-config", str(tmp_path / "d.toml")]) == 0


def test_no_sound_speed_without_gravity_or_velocity(tmp_path, capsys):
    err = refused(tmp_path, capsys, tank_case(gravity=[0.0, 0.0]))
    assert "scene.c0: without gravity" in err
