"""The tracked quantity of the live plot, computed from the particles and the scene's
parameters (no Textual involved)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.reference import dam_break as ref
from sphframe.reference import heat_square
from sphframe_tui.tracked import TrackedQuantity


def test_dam_break_front_starts_at_one_column_width_and_moves_with_the_particles() -> None:
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 8}})
    sim.setup()  # the initial particles, no step taken
    scene, particles = sim.scene, sim.state.particles
    tq = TrackedQuantity()
    tq.on_start(sim)
    # the column [0, a]: the last particle sits dx/2 inside, the water ends dx/2 beyond it
    T0, Z0 = tq.last()
    assert T0 == 0.0 and Z0 == pytest.approx(1.0, abs=1e-12)
    # move the front particle by a; at t the front is at Z = 2, T = t sqrt(2g/a)
    fluid = particles.group("fluid")
    x = particles["x"][fluid]
    x[np.argmax(x[:, 0]), 0] += scene.a
    sim.state.t = 0.05
    tq.on_end(sim, None)
    T1, Z1 = tq.last()
    assert Z1 == pytest.approx(2.0, abs=1e-12)
    assert T1 == pytest.approx(0.05 * math.sqrt(2 * scene.g / scene.a), rel=1e-12)
    fig = tq.figure()
    Tr, Zr = ref.front(ref.DEFAULT_DATASET)
    [mm] = [c for c in fig.curves if c.label.startswith("Martin & Moyce")]
    assert mm.x == list(Tr) and mm.y == list(Zr) and mm.style == "points"


def test_diffusion_centre_temperature_against_the_series_and_sampling_is_sparse() -> None:
    sim = Simulation.from_config(
        {"scene": {"kind": "diffusion", "n": 10, "t_end": 0.05, "steady_tol": 0}}
    )
    tq = TrackedQuantity(every=10.0, marks=20)  # wall-clock sampling off: only the marks
    result = sim.run([tq])
    fig = tq.figure()
    series, sph = fig.curves
    assert tq.name.startswith("centre temperature T(0.5, 0.5)")
    p = sim.state.particles
    centre = int(np.argmin(((p["x"] - 0.5) ** 2).sum(axis=1)))
    assert sph.x[-1] == result.t and sph.y[-1] == p["T"][centre]
    # a sample per mark (plus start and end), not one per step
    assert result.steps == 5000 and len(sph.x) <= 20 + 3
    # the reference curve is the Fourier series at the same point and times
    assert series.y[-1] == pytest.approx(
        heat_square.transient(np.array([0.5]), np.array([0.5]), result.t, 1.0, 100.0)[0]
    )
    # the centre is an interior particle: its error is within the largest one the scene
    # itself reports against the same series at that time (L-infinity, in units of T_b)
    assert abs(sph.y[-1] - series.y[-1]) <= result.errors["Linf@t=0.05"] * 100.0
    assert series.y[-1] > 5.0  # the heat has reached the centre: the comparison means something


def test_a_scene_of_its_own_is_tracked_as_it_declares_with_no_name_known_to_the_ui() -> None:
    from sphframe.interfaces import ReferenceCurve, Scene, Tracked
    from sphframe_plugins.scenes.diffusion import Diffusion

    class MeanHeat(Diffusion):
        def tracked(self, state, t_end):
            def mean_T(st):
                return 2.0 * st.t, float(st.particles["T"][st.free].mean())

            return Tracked(
                "mean temperature",
                mean_T,
                "mean T",
                "2t [s]",
                "T [K]",
                label="mine",
                references=(
                    ReferenceCurve("bound", (0.0, 2.0 * t_end), (0.0, 100.0)),
                    ReferenceCurve("half", at=lambda x: 0.5 * x, colour="grey50"),
                ),
                legend="topright",
            )

    class Untracked(Diffusion):
        def tracked(self, state, t_end):
            return Scene.tracked(self, state, t_end)  # the default: no velocity, nothing

    sim = Simulation(MeanHeat(n=6, t_end=1e-3, steady_tol=0), **_parts())
    tq = TrackedQuantity(every=0.0)
    sim.run([tq])
    fig = tq.figure()
    assert tq.name == "mean temperature" and (fig.title, fig.xlabel, fig.legend) == (
        "mean T",
        "2t [s]",
        "topright",
    )
    bound, half, mine = fig.curves
    assert bound.x == [0.0, 2e-3] and mine.label == "mine" and mine.x[-1] == 2.0 * sim.state.t
    assert half.x == mine.x and half.y == [0.5 * x for x in mine.x] and half.colour == "grey50"

    quiet = TrackedQuantity()
    Simulation(Untracked(n=6, t_end=1e-4, steady_tol=0), **_parts()).run([quiet])
    assert quiet.name == "(nothing to track)" and quiet.last() is None


def _parts() -> dict:
    """The diffusion scene's default components, as objects."""
    cfg = Simulation.from_config({"scene": {"kind": "diffusion", "n": 6}}).config
    return {
        k: getattr(cfg, k)
        for k in (
            "kernel",
            "neighbour_search",
            "equations",
            "boundaries",
            "integrator",
            "time_step",
        )
    }


def test_a_scene_with_velocities_and_nothing_of_its_own_tracks_the_kinetic_energy() -> None:
    sim = Simulation.from_config({"scene": {"kind": "hydrostatic", "n": 6}})
    st = sim.setup()
    spec = sim.scene.tracked(st, sim.t_end)
    assert (spec.name, spec.title, spec.legend) == (
        "kinetic energy E_k [J/m]",
        "hydrostatic: kinetic energy",
        "topright",
    )
    st.particles["v"][st.free] = 2.0  # |v|^2 = 8 in 2D
    assert spec.measure(st) == (0.0, pytest.approx(4.0 * st.particles["m"][st.free].sum()))
