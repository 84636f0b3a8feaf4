"""The case scene's particles: the preview, the pre-run checks, the parts hook, the walls of
an open tank, meshes, and the geometric properties of a fill (hypothesis)."""

from __future__ import annotations

import math
from pathlib import Path

import meshio
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphframe import Simulation
from sphframe.cli import main
from sphframe.config.pipeline import load_config
from sphframe.config.read import read_toml
from sphframe.io.preview import initial_particles

CASES = Path(__file__).resolve().parents[2] / "examples" / "cases"
EXAMPLES = sorted(p.stem for p in CASES.glob("*.toml"))


def case2d(geometry, dx=0.01, hi=(0.4, 0.3), **scene):
    return {
        "scene": {
            "kind": "case",
            "dx": dx,
            "t_end": 1e-4,
            "domain": {"lo": [0.0, 0.0], "hi": list(hi)},
            "geometry": geometry,
            **scene,
        }
    }


TANK = {"kind": "wall_box", "name": "tank", "lo": [0.0, 0.0], "hi": [0.4, 0.3]}


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_example_previews(tmp_path, capsys, name):
    out = tmp_path / f"{name}.png"
    coarse = ["--set", "scene.dx=0.02"] if name == "dam_break_3d_building" else []  # 38k, not 184k
    assert main(["preview", str(CASES / f"{name}.toml"), "--out", str(out), *coarse]) == 0
    assert out.stat().st_size > 1000
    text = capsys.readouterr().out
    assert "particles" in text and f"wrote {out}" in text


def test_preview_of_a_bad_case_writes_nothing(tmp_path, capsys):
    import tomli_w

    bad = case2d([TANK, {"kind": "fluid_box", "name": "w", "lo": [0.3, 0], "hi": [0.5, 0.1]}])
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(bad))
    out = tmp_path / "bad.png"
    assert main(["preview", str(path), "--out", str(out)]) == 2
    assert not out.exists()
    assert "scene.geometry[1] 'w' (fluid_box): lies outside the domain" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["dam_break", "hydrostatic"])
def test_pre_run_checks_pass_on_the_cases(name):
    sim = Simulation.from_config(read_toml(CASES / f"{name}.toml"))
    findings = sim.check()
    assert not [f for f in findings if f.severity == "error"], findings


def test_open_tank_walls_are_the_built_in_tank_walls():
    from sphframe_plugins.scenes._tank import tank_walls

    cfg = load_config(
        case2d([TANK, {"kind": "fluid_box", "name": "w", "lo": [0, 0], "hi": [0.1, 0.2]}])
    )
    lay = cfg.scene.layout(3)
    mine = lay.points[lay.wall[0]]
    ref = tank_walls(0.01, 40, 30, 3)
    assert len(mine) == len(ref)
    ka, kb = np.lexsort(mine.T[::-1]), np.lexsort(ref.T[::-1])
    np.testing.assert_allclose(mine[ka], ref[kb], atol=1e-15)


def test_parts_hook_gives_each_solid_part_its_rows():
    cfg = load_config(
        case2d(
            [
                TANK,
                {"kind": "obstacle_box", "name": "block", "lo": [0.25, 0.0], "hi": [0.3, 0.05]},
                {"kind": "fluid_box", "name": "water", "lo": [0, 0], "hi": [0.1, 0.2]},
            ]
        )
    )
    p = initial_particles(cfg)
    parts = cfg.scene.parts(p)
    assert list(parts) == ["tank", "block"]
    w = p.group("wall")
    assert parts["tank"].start == w.start and parts["block"].stop == w.stop
    assert parts["tank"].stop == parts["block"].start
    blk = p["x"][parts["block"]]
    # the block's particles lie inside it (5 x 5 cells: it is 3 layers from the fluid)
    assert np.all((blk[:, 0] > 0.25) & (blk[:, 0] < 0.3) & (blk[:, 1] > 0) & (blk[:, 1] < 0.05))
    assert len(blk) == 25
    tank = p["x"][parts["tank"]]
    assert np.all((tank[:, 0] < 0) | (tank[:, 0] > 0.4) | (tank[:, 1] < 0))


def cube_mesh(path: Path, lo, hi) -> None:
    """A closed, outward-oriented cube of 12 triangles."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = np.array([[(i >> 0) & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], float)
    pts = lo + c * (hi - lo)
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    tri = [[q[0], q[1], q[2]] for q in quads] + [[q[0], q[2], q[3]] for q in quads]
    meshio.write_points_cells(str(path), pts, [("triangle", np.array(tri))])


def test_mesh_obstacle_is_filled_like_the_same_box(tmp_path):
    # an OBJ cube read with meshio must take the lattice points an obstacle_box of the same
    # corners takes (the winding number is 1 inside, 0 outside: no point is ambiguous here)
    mesh = tmp_path / "cube.obj"
    cube_mesh(mesh, [0.1, 0.0, 0.1], [0.2, 0.1, 0.2])
    base = {
        "kind": "case",
        "dim": 3,
        "dx": 0.02,
        "t_end": 1e-4,
        "domain": {"lo": [0, 0, 0], "hi": [0.3, 0.2, 0.3]},
    }
    geo = [
        {"kind": "wall_box", "name": "tank", "lo": [0, 0, 0], "hi": [0.3, 0.2, 0.3]},
        {"kind": "fluid_box", "name": "water", "lo": [0, 0, 0], "hi": [0.3, 0.15, 0.3]},
    ]
    a = load_config(
        {"scene": {**base, "geometry": [*geo, {"kind": "obstacle_mesh", "file": str(mesh)}]}}
    )
    b = load_config(
        {
            "scene": {
                **base,
                "geometry": [
                    *geo,
                    {"kind": "obstacle_box", "lo": [0.1, 0, 0.1], "hi": [0.2, 0.1, 0.2]},
                ],
            }
        }
    )
    la, lb = a.scene.layout(2), b.scene.layout(2)
    np.testing.assert_array_equal(la.wall[2], lb.wall[2])
    np.testing.assert_array_equal(la.fluid[1], lb.fluid[1])
    # 0.1 m = 5 cells a side, standing on the floor: with walls 2 layers thick, all but the
    # 3 points of its central column below the top 2 rows (3 cells from the nearest fluid)
    assert la.wall[2].sum() == 5 * 5 * 5 - 3


# ---- hypothesis: the fill's geometry ----------------------------------------------------------
DX = 0.01
coord = st.floats(0.0, 0.38, allow_nan=False).map(lambda v: round(v, 4))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x0=coord, y0=st.floats(0.0, 0.25), w=st.floats(0.02, 0.2), h=st.floats(0.02, 0.2))
def test_filled_box_has_area_over_dx2_particles(x0, y0, w, h):
    # A box of area A filled on the lattice holds A / dx^2 particles, up to one boundary
    # layer: the cells its edges cut, at most (perimeter / dx + 4) of them.
    w, h = min(w, 0.4 - x0), min(h, 0.3 - y0)
    if w < DX or h < DX:
        return
    data = case2d(
        [
            {
                "kind": "fluid_box",
                "name": "f",
                "lo": [x0, y0],
                "hi": [x0 + w, y0 + h],
                "compress": False,
            }
        ],
        periodic=[0, 1],
        gravity=[0.0, 0.0],
        c0=10.0,
    )
    from sphframe_plugins.scenes.case.scene import Case

    sc = Case.model_validate(data["scene"])
    n = int(sc.layout(3).fluid[0].sum())
    bound = 2 * (w + h) / DX + 4
    assert abs(n - w * h / DX**2) <= bound, (n, w * h / DX**2, bound)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    r=st.floats(0.03, 0.12),
    k=st.integers(3, 9),
    phase=st.floats(0, math.pi),
    cx=st.floats(0.15, 0.25),
    cy=st.floats(0.13, 0.17),
)
def test_filled_polygon_has_area_over_dx2_particles(r, k, phase, cx, cy):
    import shapely

    ang = phase + 2 * math.pi * np.arange(k) / k
    pts = np.column_stack([cx + r * np.cos(ang), cy + r * np.sin(ang)])
    from sphframe_plugins.scenes.case.scene import Case

    sc = Case.model_validate(
        case2d(
            [{"kind": "fluid_polygon", "name": "f", "points": pts.tolist()}],
            periodic=[0, 1],
            gravity=[0.0, 0.0],
            c0=10.0,
        )["scene"]
    )
    poly = shapely.Polygon(pts)
    n = int(sc.layout(3).fluid[0].sum())
    bound = poly.length / DX + 4
    assert abs(n - poly.area / DX**2) <= bound, (n, poly.area / DX**2, bound)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    bx=st.floats(0.15, 0.3),
    bw=st.floats(0.02, 0.08),
    bh=st.floats(0.02, 0.1),
    cr=st.floats(0.015, 0.05),
    slope=st.floats(0.05, 0.6),
    layers=st.integers(1, 4),
)
def test_no_fluid_inside_a_solid_and_walls_a_support_thick(bx, bw, bh, cr, slope, layers):
    # A tank with a sloped polygon wall and a polyline ramp (removing the fluid they
    # overlap), a box and a disc obstacle, all under one fluid box: no fluid particle lies
    # inside any wall or obstacle, and every fluid particle has wall particles all the way
    # out to `layers` cells wherever a solid is within that distance (its kernel support is
    # full of wall).
    from scipy.spatial import cKDTree

    from sphframe_plugins.scenes.case.scene import Case

    geo = [
        TANK,
        {
            "kind": "wall_polygon",
            "name": "beach",
            "points": [[0.25, 0.0], [0.4, 0.0], [0.4, 0.15 * slope / 0.6 + 0.01]],
        },
        {"kind": "obstacle_box", "name": "b", "lo": [bx - 0.1, 0.0], "hi": [bx - 0.1 + bw, bh]},
        {"kind": "obstacle_circle", "name": "c", "centre": [0.15, 0.2], "radius": cr},
        {
            "kind": "wall_polyline",
            "name": "ramp",
            "points": [[0.02, 0.0], [0.12, 0.04 + 0.1 * slope]],
            "side": "right",
        },
        {"kind": "fluid_box", "name": "w", "lo": [0.0, 0.0], "hi": [0.4, 0.25], "compress": False},
    ]
    nf = len(geo) - 1
    sc = Case.model_validate(case2d(geo, remove_overlap=True)["scene"])
    lay = sc.layout(layers)
    x = lay.points
    fluid = x[lay.fluid[nf]]
    solids = np.zeros(len(x), dtype=bool)
    for k in range(nf):
        solid_k = sc.geometry[k].covers(x, layers * DX)
        assert not (solid_k & lay.fluid[nf]).any(), sc.geometry[k].name
        solids |= solid_k
    walls = np.concatenate([x[m] for m in lay.wall.values()])
    tree = cKDTree(walls)
    # every solid lattice point within `layers` cells (Chebyshev) of a fluid particle is a
    # wall particle: the wall is at least `layers` spacings (the support) thick
    near_fluid = cKDTree(fluid).query(
        x, k=1, p=np.inf, distance_upper_bound=layers * DX * (1 + 1e-9)
    )[0]
    need = solids & np.isfinite(near_fluid)
    d, _ = tree.query(x[need], k=1)
    assert np.all(d < 1e-12)


def test_study_runs_on_a_case_file(tmp_path):
    # `sphframe study CASE.toml --sweep scene.dx=...` works on a user's case unchanged: the
    # dam-break case's primary error is its front against Martin & Moyce
    import csv

    out = tmp_path / "study"
    rc = main(
        [
            "study",
            str(CASES / "dam_break.toml"),
            "--sweep",
            "scene.dx=0.01143,0.005715",
            "--set",
            "scene.t_end=0.12",
            "--out",
            str(out),
            "--jobs",
            "1",
        ]
    )
    assert rc == 0
    rows = list(csv.DictReader((out / "study.csv").open()))
    assert len(rows) == 2
    assert all(r["outcome"] == "ok" and r["error_name"] == "front_rms" for r in rows), rows
    assert all(float(r["errors.front_rms"]) > 0 for r in rows), rows
    assert (out / "work_precision.png").exists()


def test_study_of_a_case_on_a_gauges_error(tmp_path):
    # `sphframe study CASE.toml --sweep scene.dx=... --error NAME.rel_rms`: the error a study
    # plots is a gauge's against its measured series (the Koshizuka & Oka front against the
    # measured tips, the reference file found relative to the case file from any folder),
    # coarse and short here (a/dx = 5 and 10, to t = 0.3 s: the three tips measured before then)
    import csv

    out = tmp_path / "study"
    rc = main(
        [
            "study",
            str(CASES / "koshizuka_oka.toml"),
            "--sweep",
            "scene.dx=0.2,0.1",
            "--set",
            "scene.t_end=0.3",
            "--error",
            "tip.rel_rms",
            "--out",
            str(out),
            "--jobs",
            "1",
        ]
    )
    assert rc == 0
    rows = list(csv.DictReader((out / "study.csv").open()))
    assert len(rows) == 2
    assert all(r["outcome"] == "ok" and r["error_name"] == "tip.rel_rms" for r in rows), rows
    assert all(float(r["errors.tip.points"]) == 3 for r in rows), rows
    # the front of a column 1 m wide against tips measured at 1.128 to 1.464 m: a relative
    # error of a few percent, not 0 (a gauge compared with itself) nor order 1 (no surge)
    assert all(1e-3 < float(r["errors.tip.rel_rms"]) < 0.3 for r in rows), rows
    assert all(float(r["error"]) == float(r["errors.tip.rel_rms"]) for r in rows), rows
    assert (out / "work_precision.png").exists()


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    r=st.floats(0.04, 0.09),
    length=st.floats(0.03, 0.15),
    shape=st.sampled_from(["sphere", "cylinder"]),
)
def test_filled_sphere_and_cylinder_have_volume_over_dx3_particles(r, length, shape):
    # 3D: V / dx^3 particles, within one boundary layer (the surface area over dx^2)
    from sphframe_plugins.scenes.case.scene import Case

    dx = 0.02
    c = [0.1, 0.1, 0.1]
    if shape == "sphere":
        part = {"kind": "fluid_sphere", "name": "f", "centre": c, "radius": r}
        vol, area = 4 / 3 * math.pi * r**3, 4 * math.pi * r**2
    else:
        part = {"kind": "fluid_cylinder", "name": "f", "centre": [0.1, 0.02, 0.1], "radius": r}
        part.update(axis=1, length=length)
        vol, area = math.pi * r * r * length, 2 * math.pi * r * (r + length)
    sc = Case.model_validate(
        {
            "kind": "case",
            "dim": 3,
            "dx": dx,
            "domain": {"lo": [0, 0, 0], "hi": [0.2, 0.2, 0.2]},
            "periodic": [0, 1, 2],
            "gravity": [0.0, 0.0, 0.0],
            "c0": 10.0,
            "geometry": [part],
        }
    )
    n = int(sc.layout(2).fluid[0].sum())
    assert abs(n - vol / dx**3) <= area / dx**2 + 8, (n, vol / dx**3, area / dx**2)


def test_mesh_container_walls_lie_outside_it(tmp_path):
    # a closed cube mesh with solid = 'outside' is a closed tank: walls outside every face,
    # the fluid inside, nothing left open
    mesh = tmp_path / "box.obj"
    cube_mesh(mesh, [0.0, 0.0, 0.0], [0.2, 0.2, 0.2])
    cfg = load_config(
        {
            "scene": {
                "kind": "case",
                "dim": 3,
                "dx": 0.02,
                "domain": {"lo": [0, 0, 0], "hi": [0.2, 0.2, 0.2]},
                "geometry": [
                    {"kind": "wall_mesh", "name": "box", "file": str(mesh), "solid": "outside"},
                    {"kind": "fluid_box", "name": "w", "lo": [0, 0, 0], "hi": [0.2, 0.1, 0.2]},
                ],
            }
        }
    )
    p = initial_particles(cfg)
    xw = p["x"][cfg.scene.parts(p)["box"]]
    outside = np.any((xw < 0) | (xw > 0.2), axis=1)
    assert outside.all() and len(xw) == 16**3 - 10**3  # 3 layers around a 10-cell cube
    assert p.count("fluid") == 10 * 5 * 10


def test_initial_state_hydrostatic_from_each_surface_and_velocity():
    # two regions: a polygon (uncompressed lattice: p = rho0 g (s - y), s its particles' top
    # plus dx/2) and a moving box; densities from the composed equation of state's inverse
    cfg = load_config(
        case2d(
            [
                TANK,
                {"kind": "fluid_polygon", "name": "tri", "points": [[0, 0], [0.1, 0], [0, 0.1]]},
                {
                    "kind": "fluid_box",
                    "name": "jet",
                    "lo": [0.2, 0.0],
                    "hi": [0.3, 0.05],
                    "velocity": [0.5, 0.0],
                    "compress": False,
                },
            ]
        )
    )
    p = initial_particles(cfg)
    lab, names = cfg.scene.part_labels(p)
    assert names[:2] == ["tri", "jet"]
    eos = next(e for e in cfg.equations if e.kind == "tait")
    c0 = cfg.scene.constants()["c0"]
    for i, top in ((0, 0.095 + 0.005), (1, 0.045 + 0.005)):
        m = lab == i
        y = p["x"][m, 1]
        np.testing.assert_allclose(p["p"][m], 1000 * 9.81 * (top - y), rtol=1e-12)
        np.testing.assert_allclose(p["rho"][m], eos.density(p["p"][m], 1000.0, c0), rtol=1e-12)
    np.testing.assert_array_equal(p["v"][lab == 1], np.tile([0.5, 0.0], ((lab == 1).sum(), 1)))
    assert not p["v"][lab == 0].any()


@pytest.mark.parametrize("name", EXAMPLES)
def test_particle_count_is_the_built_count_on_the_examples(name):
    # the memory check's count (Scene.particle_count, from the layout without the particles'
    # fields) is the built count exactly while the lattice is small, as on every example
    cfg = load_config(read_toml(CASES / f"{name}.toml"))
    sim = Simulation.from_config(cfg)
    ctx = sim.build_context()
    assert sim.scene.particle_count(ctx) == sim.scene.build(ctx).n


@pytest.mark.parametrize(("name", "dx"), [("dam_break_obstacle", 0.0025), ("beach", 0.005)])
@pytest.mark.parametrize("k", [2, 3])
def test_particle_count_of_a_fine_case_is_scaled_from_a_coarser_lattice(monkeypatch, name, dx, k):
    # above COUNT_LATTICE_POINTS the count is taken on the lattice k dx and scaled (fluid k^d,
    # walls k^(d-1)): within 3 % of the built count (measured: 0.07 to 2.5 %; the beach's
    # slope, off the coarse lattice, is the worst), which is what the memory check needs (its
    # bytes-per-particle fit is itself good to 3 %); counting a fluid area as a wall shell
    # (k^(d-1) for both) would be off by a factor near k
    import sphframe_plugins.scenes.case.scene as case_scene
    from sphframe_plugins.scenes._lattice import wall_layers

    data = read_toml(CASES / f"{name}.toml")
    data["scene"]["dx"] = dx
    sim = Simulation.from_config(data)
    ctx = sim.build_context()
    built = sim.scene.build(ctx).n
    lo, hi = sim.scene.box()
    cells = np.ceil((hi - lo) / (k * dx) - 1e-9) + 2 * (wall_layers(ctx) + 1)
    coarse = int(np.prod(cells))
    monkeypatch.setattr(case_scene, "COUNT_LATTICE_POINTS", coarse)
    assert sim.scene.particle_count(ctx) == pytest.approx(built, rel=0.03)
    monkeypatch.setattr(case_scene, "COUNT_LATTICE_POINTS", coarse - 1)  # k + 1: coarser still
    assert sim.scene.particle_count(ctx) != pytest.approx(built, rel=1e-9)
