"""A scene is a builder: the same config built and run twice in one process gives identical
results, whether the runs follow each other or advance in lockstep on one scene object.

The scene holds no per-run state (what a run records lives in the recorder that
``Simulation.setup`` makes for it), so runs can share the scene object. Two runs of *different*
compositions stepped alternately on one scene object catch a record kept on the scene: each
would read the other's samples (identical runs would not show it, their samples being equal).
"""

import math

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.config.pipeline import load_config

# per scene: a small config and a second composition of the same scene (another time step)
CASES = {
    # 10 x 10 diffusion to t = 0.01, a report time inside the run (1000 steps; 2000 for B)
    "diffusion": (
        {
            "scene": {
                "kind": "diffusion",
                "n": 10,
                "t_end": 0.01,
                "steady_tol": 1e-12,
                "report_times": [0.005],
            }
        },
        {"time_step": {"kind": "fixed", "dt": 5e-6}},
    ),
    # the dam break at a/dx = 10 to T = 1 (about 450 steps, 700 particles)
    "dam_break": (
        {"scene": {"kind": "dam_break", "n": 10, "T_end": 1.0}},
        {"time_step": {"kind": "adaptive", "cfl": 0.1, "force": 0.125}},
    ),
}
SECTIONS = ("kernel", "neighbour_search", "equations", "boundaries", "integrator", "time_step")


def _configs(kind):
    base, variant = CASES[kind]
    return load_config(base), load_config({**base, **variant})


def _components(cfg):
    return {name: getattr(cfg, name) for name in SECTIONS if name in type(cfg).model_fields}


def _same_errors(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        (math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a
    )


def _assert_identical(sim_a, res_a, sim_b, res_b):
    assert _same_errors(res_a.errors, res_b.errors), (res_a.errors, res_b.errors)
    assert res_a.steps == res_b.steps and res_a.t == res_b.t
    pa, pb = sim_a.state.particles, sim_b.state.particles
    assert pa.fields.keys() == pb.fields.keys()
    for name in pa.fields:
        assert np.array_equal(pa[name], pb[name]), name  # bit-identical, not close


@pytest.fixture(scope="module", params=sorted(CASES))
def solo(request):
    """Each composition run alone: (config, simulation, result) for A and B."""
    out = []
    for cfg in _configs(request.param):
        sim = Simulation.from_config(cfg)
        out.append((cfg, sim, sim.run()))
    assert not _same_errors(out[0][2].errors, out[1][2].errors)  # B is another run
    return out


def test_the_same_config_run_twice_gives_identical_results(solo):
    # a second Simulation from the same validated config shares its scene (and component)
    # objects with the first, and gets a record of its own
    cfg, sim_a, res_a = solo[0]
    sim_b = Simulation.from_config(cfg)
    assert sim_b.scene is sim_a.scene
    res_b = sim_b.run()
    assert sim_b.recorder is not sim_a.recorder
    _assert_identical(sim_a, res_a, sim_b, res_b)


def test_one_scene_object_runs_two_compositions_in_lockstep(solo):
    # one scene object, two runs (A and B) whose steps alternate: each gives what it gave alone
    scene = solo[0][0].scene
    runs = [Simulation(scene, **_components(cfg)) for cfg in _configs(scene.kind)]
    for sim in runs:
        sim.setup()
    while not all(sim.done() for sim in runs):
        for sim in runs:
            if not sim.done():
                sim.step()
    for (_, sim_alone, res_alone), sim in zip(solo, runs, strict=True):
        _assert_identical(sim_alone, res_alone, sim, sim.result())
