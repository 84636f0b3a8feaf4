"""The scene contract: built from a BuildContext (the composed kernel and equation of state),
per-run records in a Recorder, figures as data drawn by sphframe.io.plotting."""

from __future__ import annotations

import ast
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Literal

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.config.pipeline import load_config
from sphframe.errors import ConfigError
from sphframe.interfaces import BuildContext, Recorder, Scene
from sphframe.interfaces.recorder import TimeSamples
from sphframe.io.plotting import Curve, FieldPanel, Figure, LinePanel, draw
from sphframe_plugins.boundaries.adami_wall import AdamiWall
from sphframe_plugins.equations.continuity import Continuity
from sphframe_plugins.equations.eos import LinearEOS, Tait
from sphframe_plugins.equations.momentum import Momentum
from sphframe_plugins.scenes import _tank
from sphframe_plugins.scenes.dam_break import DamBreak
from sphframe_plugins.scenes.hydrostatic import Hydrostatic

SCENES_DIR = Path(__file__).resolve().parents[2] / "plugins" / "scenes"
LINEAR_EQUATIONS = [
    {"kind": "continuity", "form": 3},
    {"kind": "linear_eos"},
    {"kind": "momentum", "viscosity": True, "gravity": True},
]


class StiffEOS(LinearEOS):
    """A third-party equation of state: linear with twice the stiffness (sound speed sqrt 2 c0),
    under a kind no scene knows."""

    kind: Literal["stiff_eos"] = "stiff_eos"

    def pressure(self, rho, rho0, c0):
        return 2.0 * c0 * c0 * (np.asarray(rho, float) - rho0)

    def density(self, p, rho0, c0):
        return rho0 + np.asarray(p, float) / (2.0 * c0 * c0)


def _fluid_rho(particles) -> np.ndarray:
    return particles["rho"][particles.group("fluid")]


# ---- the build context ------------------------------------------------------------------------
def test_the_same_scene_object_builds_with_each_composed_equation_of_state():
    # the column's rows are rho(p_k) with the composition's inverse: Tait's under 'tait',
    # rho0 + p / c0^2 under 'linear_eos' -- for one scene object, validated with either
    tait_cfg = load_config({"scene": {"kind": "hydrostatic", "n": 8}})
    scene = tait_cfg.scene
    linear_cfg = load_config({"scene": scene.parameters(), "equations": LINEAR_EQUATIONS})
    # built directly, from the same scene object (validated last with linear_eos)
    ctx_t = Simulation(
        scene,
        **{
            k: getattr(tait_cfg, k)
            for k in (
                "kernel",
                "neighbour_search",
                "equations",
                "boundaries",
                "integrator",
                "time_step",
            )
        },
    ).build_context()
    ctx_l = Simulation.from_config(linear_cfg).build_context()
    assert isinstance(ctx_t.eos, Tait) and isinstance(ctx_l.eos, LinearEOS)
    assert ctx_t.dx == scene.spacing() and ctx_t.h == tait_cfg.kernel.h_factor * ctx_t.dx
    p = _tank.hydrostatic_rows(scene.n, ctx_t.dx, scene.rho0, scene.g, lambda q: q)[2]
    rho_t = _fluid_rho(scene.build(ctx_t))[: scene.n]  # the first column, bottom to top
    rho_l = _fluid_rho(scene.build(ctx_l))[: scene.n]
    assert np.allclose(rho_l, scene.rho0 + p / scene.c0**2, rtol=1e-14)
    assert np.allclose(rho_t, Tait().density(p, scene.rho0, scene.c0), rtol=1e-14)
    assert np.abs(rho_t - rho_l).max() > 1e-3 * (rho_l.max() - scene.rho0)


@pytest.mark.parametrize("scene_cls", [DamBreak, Hydrostatic], ids=["dam_break", "hydrostatic"])
def test_any_equation_of_state_plugin_is_accepted_and_used(scene_cls):
    # no kind strings: a third-party EquationOfState is composed and its inverse builds the rows
    scene = scene_cls(n=8)
    scene.validate_composition(
        SimpleNamespace(equations=[Continuity(), StiffEOS(), Momentum()], boundaries=[AdamiWall()])
    )
    kernel = load_config({"scene": {"kind": scene.kind, "n": 8}}).kernel
    rho = _fluid_rho(scene.build(BuildContext.for_scene(scene, kernel, StiffEOS())))
    rho_lin = _fluid_rho(scene.build(BuildContext.for_scene(scene, kernel, LinearEOS())))
    # twice the stiffness: half the compression at every row
    assert np.allclose(rho - scene.rho0, 0.5 * (rho_lin - scene.rho0), rtol=1e-12)


@pytest.mark.parametrize("kind", ["dam_break", "hydrostatic"])
def test_a_scene_that_needs_an_equation_of_state_says_so(kind):
    with pytest.raises(ConfigError, match="needs an equation of state"):
        load_config(
            {
                "scene": {"kind": kind, "n": 8},
                "equations": [{"kind": "continuity"}, {"kind": "momentum"}],
            }
        )
    cfg = load_config({"scene": {"kind": kind, "n": 8}})
    with pytest.raises(ValueError, match="needs an equation of state"):
        cfg.scene.build(BuildContext.for_scene(cfg.scene, cfg.kernel, None))


@pytest.mark.parametrize(
    "eos", [Tait(gamma=7.0), Tait(gamma=3.0), LinearEOS()], ids=["tait7", "tait3", "linear"]
)
def test_weakly_compressible_column_matches_the_closed_forms(eos):
    # dp/dd = rho(p) g integrated with the EOS's inverse against the closed forms:
    # Tait p = B[(1 + (gamma-1)/gamma rho0 g d / B)^(gamma/(gamma-1)) - 1],
    # linear p = rho0 c0^2 (exp(g d / c0^2) - 1); c0 = 10 sqrt(g H) as in the scene
    rho0, g, H = 1000.0, 9.81, 1.0
    c0 = 10.0 * math.sqrt(g * H)
    d = np.linspace(0.0, H, 57)
    p = _tank.hydrostatic_pressure(d, lambda q: eos.density(q, rho0, c0), g, rho0 * g * H)
    if isinstance(eos, Tait):
        b, gm = eos.stiffness(rho0, c0), eos.gamma
        exact = b * ((1 + (gm - 1) / gm * rho0 * g * d / b) ** (gm / (gm - 1)) - 1)
    else:
        exact = rho0 * c0**2 * np.expm1(g * d / c0**2)
    assert np.abs(p - exact).max() < 1e-9 * rho0 * g * H
    assert p[0] == 0.0 and np.all(np.diff(p) > 0)
    # and it is not the incompressible profile (the test can tell them apart)
    assert np.abs(exact - rho0 * g * d).max() > 1e-3 * rho0 * g * H


# ---- records ------------------------------------------------------------------------------------
def test_each_run_gets_a_fresh_record():
    cfg = load_config(
        {
            "scene": {
                "kind": "diffusion",
                "n": 8,
                "t_end": 1e-4,
                "steady_tol": 0,
                "report_times": [5e-5],
            }
        }
    )
    assert cfg.scene.recorder() is not cfg.scene.recorder()
    sims = [Simulation.from_config(cfg) for _ in range(2)]
    for sim in sims:
        sim.run()
    a, b = (sim.recorder for sim in sims)
    assert a is not b and a.at_times.values.keys() == b.at_times.values.keys() == {5e-5}
    assert not hasattr(cfg.scene, "__pydantic_private__") or not cfg.scene.__pydantic_private__


def test_the_default_record_is_empty_and_an_observer():
    from sphframe.interfaces.observer import Observer

    assert isinstance(Scene.recorder(DamBreak()), Recorder)
    assert isinstance(Recorder(), Observer)


def test_time_samples_take_each_time_once_at_the_first_step_that_reaches_it():
    taken = TimeSamples([0.2, 0.1], take=lambda st: st.step)
    for step, t in enumerate([0.05, 0.1 * (1 - 1e-12), 0.15, 0.25, 0.3], start=1):
        taken.update(SimpleNamespace(t=t, step=step))
    assert taken.items() == [(0.1, 2), (0.2, 4)]


def test_scenes_keep_no_run_state_draw_nothing_and_name_no_equation_of_state():
    # scene modules: no private attributes (per-run state), no matplotlib, and no kind string
    # of an equation of state outside their default composition (a scene's defaults(), or the
    # tank scenes' shared _tank.tank_defaults)
    for path in sorted(SCENES_DIR.glob("*.py")):
        src = path.read_text()
        assert "PrivateAttr" not in src, path.name
        assert "matplotlib" not in src, path.name
        tree = ast.parse(src)
        skip = {
            id(n)
            for f in ast.walk(tree)
            if isinstance(f, ast.FunctionDef) and f.name in ("defaults", "tank_defaults")
            for n in ast.walk(f)
        }
        kinds = [
            n.value
            for n in ast.walk(tree)
            if isinstance(n, ast.Constant)
            and n.value in ("tait", "linear_eos")
            and id(n) not in skip
        ]
        assert not kinds, (path.name, kinds)


# ---- figures as data ----------------------------------------------------------------------------
FIGURES = {
    "diffusion": ({"n": 8}, ["diffusion_field", "diffusion_profile"]),
    "dam_break": ({"n": 6}, ["dam_break_front", "dam_break_particles"]),
    "hydrostatic": ({"n": 8}, ["hydrostatic_profile", "hydrostatic_particles"]),
    "poiseuille": ({"n": 8, "report_times": [1e-9]}, ["poiseuille_profiles"]),
    "taylor_green": ({"n": 8}, ["taylor_green_decay", "taylor_green_speed_error"]),
}


@pytest.mark.parametrize("kind", sorted(FIGURES))
def test_every_scene_returns_figure_data_that_draws(kind, tmp_path):
    params, names = FIGURES[kind]
    sim = Simulation.from_config({"scene": {"kind": kind, **params}})
    sim.run(max_steps=3)
    figures = sim.scene.figures(sim.state, sim.recorder)
    assert [f.name for f in figures] == names
    for fig in figures:
        assert isinstance(fig, Figure) and fig.panels
        assert all(isinstance(p, (LinePanel, FieldPanel)) for p in fig.panels)
        lines = [c for p in fig.panels if isinstance(p, LinePanel) for c in p.curves]
        if lines:  # a comparison: the simulation against a reference
            assert any(c.reference for c in lines) and any(not c.reference for c in lines)
        path = draw(fig, tmp_path)
        assert path == tmp_path / f"{fig.name}.png" and path.read_bytes()[:4] == b"\x89PNG"


def test_draw_refuses_a_figure_it_cannot_write(tmp_path):
    curve = Curve([0, 1], [0, 1], label="a")
    with pytest.raises(ValueError, match="plain file name"):
        draw(Figure("../escape", [LinePanel([curve])]), tmp_path)
    with pytest.raises(ValueError, match="no panels"):
        draw(Figure("empty", []), tmp_path)
    with pytest.raises(TypeError, match="unknown panel"):
        draw(Figure("odd", [curve]), tmp_path)
    assert list(tmp_path.iterdir()) == []
