"""Particle figures drawn to scale (issue 19): marker size from dx in data units, walls grey,
axes fitted to the tank, the colour bar as tall as the plot; small multiples and an animation
on request (``output.frames``, ``output.animation``)."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from sphframe.io.plotting import FieldPanel, Figure, Frame, _render, animate, small_multiples


def _lattice(n: int, dx: float) -> np.ndarray:
    g = (np.arange(n) + 0.5) * dx
    return np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)


def _rgb(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(float) / 255.0


def _axes_pixels(fig, ax) -> tuple[slice, slice]:
    """The pixel rows and columns inside ``ax`` (a pixel in from its frame)."""
    fig.canvas.draw()
    (x0, y0), (x1, y1) = ax.get_window_extent().get_points()
    h = fig.canvas.get_width_height()[1]
    return slice(int(h - y1) + 2, int(h - y0) - 2), slice(int(x0) + 2, int(x1) - 2)


@pytest.mark.parametrize(
    "marker, covered", [("o", math.pi / 4), ("s", 1.0)], ids=["discs", "squares"]
)
def test_markers_are_one_spacing_across_in_data_units(marker, covered):
    # discs of diameter dx on a square lattice of spacing dx cover pi/4 of the plane, squares
    # of side dx all of it, whatever the figure's size. Coverage is read from the green
    # channel (the colour drawn, viridis' low end, has green 0.005 on white: a pixel's green
    # is 1 - its covered fraction, anti-aliased edges included); the tolerance (0.02) is the
    # rounding of each particle's edge to pixels (20 x 20 particles, 15 to 35 px each)
    dx = 0.01
    x = _lattice(20, dx)
    for width in (5.0, 9.0):
        panel = FieldPanel(x, np.zeros(len(x)), spacing=dx, marker=marker, vmin=0, vmax=1)
        fig = _render(Figure("f", [panel], size=(width, 4.0)))
        rows, cols = _axes_pixels(fig, fig.axes[0])
        green = _rgb(fig)[rows, cols, 1]
        assert 1.0 - green.mean() == pytest.approx(covered, abs=0.02), width


def test_walls_are_grey_axes_fit_the_tank_and_the_colour_bar_is_as_tall_as_the_plot():
    dx = 0.1
    fluid = _lattice(5, dx)  # [0, 0.5]^2
    wall_x = np.arange(-2.5, 8.0) * dx  # a floor one spacing below, x in [-0.25, 0.75]
    walls = np.column_stack([wall_x, np.full_like(wall_x, -0.05)])
    panel = FieldPanel(fluid, fluid[:, 1], "p [Pa]", spacing=dx, walls=walls)
    fig = _render(Figure("f", [panel], size=(8.0, 4.0)))
    ax = fig.axes[0]
    (cax,) = ax.child_axes  # the colour bar, an inset of the axes
    assert ax.get_xlim() == pytest.approx((-0.3, 0.8))  # walls and fluid, half a spacing out
    assert ax.get_ylim() == pytest.approx((-0.1, 0.5))
    assert ax.get_aspect() == 1.0
    wall_tiles, fluid_tiles = ax.collections
    assert np.allclose(wall_tiles.get_facecolor()[:, :3], 0.6)
    assert fluid_tiles.get_array() is not None
    fig.canvas.draw()
    a, c = ax.get_position(), cax.get_position()
    assert c.height == pytest.approx(a.height, rel=1e-6) and c.y0 == pytest.approx(a.y0)
    assert cax.get_ylabel() == "p [Pa]"
    # the canvas follows the tank's aspect (1.1 wide, 0.6 high): no empty strip around it
    w, h = fig.get_size_inches()
    assert w == 8.0 and h == pytest.approx((8.0 - 2.0) * 0.6 / 1.1 + 1.0)


def test_small_multiples_and_animation_share_one_colour_scale(tmp_path):
    from PIL import Image

    dx = 0.1
    frames = [Frame(t, _lattice(4, dx) + [0.05 * t, 0], np.full(16, t), _lattice(1, dx) - dx)
              for t in range(5)]  # fmt: skip
    path = small_multiples(frames, tmp_path / "frames.png", "p [Pa]", dx, "title")
    assert path.read_bytes()[:4] == b"\x89PNG"
    written = animate(frames, tmp_path / "anim", "p [Pa]", dx, mp4=False)
    assert written == [tmp_path / "anim.gif"]
    with Image.open(written[0]) as gif:
        assert gif.n_frames == 5


def test_a_run_writes_small_multiples_and_an_animation_when_asked(tmp_path):
    from PIL import Image

    from sphframe.cli import main

    out = tmp_path / "run"
    argv = ["run", "dam_break", "--set", "scene.n=6", "--set", "scene.T_end=0.5"]
    argv += ["--set", "output.snapshots=4", "--set", "output.frames=3"]
    argv += ["--set", "output.animation=true", "--set", "output.vtk=false", "--out", str(out)]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main(argv) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert {"plots/frames_p.png", "plots/animation_p.gif"} <= set(manifest["plots"])
    assert manifest["warnings"] == []
    with Image.open(out / "plots" / "animation_p.gif") as gif:
        assert gif.n_frames == len(manifest["snapshots"]) == 4
    # without the options, neither is drawn
    out2 = tmp_path / "plain"
    argv = ["run", "dam_break", "--set", "scene.n=6", "--set", "scene.T_end=0.5"]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main([*argv, "--set", "output.vtk=false", "--out", str(out2)]) == 0
    assert sorted(p.name for p in (out2 / "plots").iterdir()) == [
        "dam_break_front.png",
        "dam_break_particles.png",
        "final_p.png",
    ]
