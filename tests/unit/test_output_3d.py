"""Output of 3D runs: .vtu snapshots with 3D points and 3-component vectors (read back with
meshio), npz snapshots, the ParaView collection, and figures (a projection on x-y for the
generic scatter, the scenes' mid-depth slices)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sphframe.data.particles import ParticleSet
from sphframe.io.output import OutputWriter, write_npz, write_vtu
from sphframe.io.plotting import FieldPanel, Figure, _render, scatter_field


def _particles_3d():
    rng = np.random.default_rng(5)
    fluid = {"x": rng.random((20, 3)), "v": rng.normal(size=(20, 3)), "p": rng.random(20)}
    wall = {"x": rng.random((7, 3)) - 1.0, "v": np.zeros((7, 3)), "p": np.zeros(7)}
    return ParticleSet.from_groups(3, {"fluid": fluid, "wall": wall})


def test_vtu_of_3d_particles_reads_back(tmp_path):
    import meshio

    p = _particles_3d()
    path = write_vtu(tmp_path / "s.vtu", p, 0.5, 7)
    mesh = meshio.read(path)
    assert np.array_equal(mesh.points, p["x"])  # all three coordinates, nothing padded
    assert np.array_equal(mesh.point_data["v"], p["v"])
    assert np.array_equal(mesh.point_data["p"], p["p"])
    assert mesh.point_data["group"].tolist() == [0] * 20 + [1] * 7
    assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == 27


def test_npz_of_3d_particles_reads_back(tmp_path):
    p = _particles_3d()
    with np.load(write_npz(tmp_path / "s.npz", p, 0.5, 7)) as z:
        assert z["x"].shape == (27, 3) and np.array_equal(z["v"], p["v"])
        assert z["group_names"].tolist() == ["fluid", "wall"]


def test_3d_scatter_is_a_projection_on_x_y(tmp_path):
    p = _particles_3d()
    path = scatter_field(p["x"], p["p"], tmp_path / "proj.png", title="t", label="p")
    assert path.read_bytes()[:4] == b"\x89PNG"
    fig = _render(Figure("f", [FieldPanel(p["x"], p["p"], title="t")]))
    ax = fig.axes[0]
    assert ax.get_title() == "t (projected on x-y)"
    # the scatter shows x against y: the points' offsets are the first two columns
    offsets = ax.collections[0].get_offsets()
    assert np.allclose(offsets, p["x"][:, :2])


@pytest.mark.parametrize("kind", ["hydrostatic", "dam_break"])
def test_a_3d_run_writes_a_complete_folder(kind, tmp_path):
    import meshio

    from sphframe.config.pipeline import load_config
    from sphframe.solver.simulation import Simulation

    scene = (
        {"kind": "hydrostatic", "n": 6, "width": 0.5, "depth": 0.5, "t_end": 2e-3}
        if kind == "hydrostatic"
        else {
            "kind": "dam_break",
            "n": 5,
            "depth": 0.6,
            "tank_length": 2.0,
            "tank_height": 2.0,
            "t_end": 1e-3,
        }
    )
    cfg = load_config({"scene": {**scene, "dim": 3}})
    target = tmp_path / "run"
    writer = OutputWriter(target, config=cfg, snapshots=2, vtk=True, plots=True)
    sim = Simulation.from_config(cfg)
    sim.run([writer])
    manifest = json.loads((target / "manifest.json").read_text())
    vtus = sorted((target / "vtk").glob("*.vtu"))
    assert len(vtus) == 2 and (target / "snapshots.pvd").exists()
    last = meshio.read(vtus[-1])
    x = sim.state.particles["x"]
    assert last.points.shape == (len(x), 3) and np.allclose(last.points, x)
    assert np.ptp(last.points[:, 2]) > 0  # a real depth
    assert last.point_data["v"].shape == (len(x), 3)
    pngs = sorted(q.name for q in (target / "plots").glob("*.png"))
    assert f"{kind}_particles.png" in pngs and "final_p.png" in pngs, pngs
    assert all((target / "plots" / q).read_bytes()[:4] == b"\x89PNG" for q in pngs)
    assert manifest and not writer.warnings
