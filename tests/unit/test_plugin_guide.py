"""The plugin guide's example kernel works as the guide says (the docs cannot rot silently).

The example package's files are the page's ``file`` blocks (``<!-- check: file PATH -->``,
read by ``tests/helpers/docblocks.py``, as ``test_docs_examples.py`` reads them to import them);
here they are put to work: the kernel through conformance and a run, the scene twice.
"""

import re
import sys
from pathlib import Path

import pytest
from helpers import docblocks

from sphframe import registry

DOC = Path(__file__).parents[2] / "docs" / "plugins.md"


def _blocks(package: str = "sph_wendland4") -> list[tuple[str, str]]:
    """(path, code) of the guide's files of ``package``."""
    files = [b for b in docblocks.blocks(DOC) if b.kind == "file"]
    return [(b.arg, b.text) for b in files if b.arg.startswith(package + "/")]


@pytest.fixture
def guide_package(tmp_path, monkeypatch):
    pkg = tmp_path / "sph_wendland4"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    blocks = _blocks()
    assert {name for name, _ in blocks} == {"sph_wendland4/shapes.py", "sph_wendland4/kernel.py"}
    for name, code in blocks:
        (tmp_path / name).write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))
    from sph_wendland4.kernel import WendlandC4  # noqa: E402

    registry.register("kernels", WendlandC4)
    yield WendlandC4
    registry.unregister("kernels", "wendland_c4")
    for mod in [m for m in sys.modules if m.startswith("sph_wendland4")]:
        del sys.modules[mod]


def test_guide_kernel_passes_conformance(guide_package):
    from sphframe.testing.kernels import check_kernel

    failures = [c for c in check_kernel(guide_package()) if not c.passed]
    assert not failures, failures


def test_guide_kernel_runs_a_simulation_and_rejects_1d(guide_package):
    from sphframe import Simulation

    sim = Simulation.from_config(
        {
            "scene": {"kind": "diffusion", "n": 8, "t_end": 1e-3, "steady_tol": 0},
            "kernel": {"kind": "wendland_c4", "h_factor": 1.25},
        }
    )
    r = sim.run()
    assert r.steps == 100 and all(v == v for v in r.errors.values())
    assert registry.get("kernels", "wendland_c4") is guide_package
    with pytest.raises(ValueError, match="no form in 1D"):
        guide_package().check_dimension(1)


def test_guide_scene_runs_twice_and_draws_its_figure(tmp_path, monkeypatch):
    # the guide's scene: built from the context, recorded by its Recorder, figures as data
    ((_, code),) = _blocks("sph_heatmode")
    pkg = tmp_path / "sph_heatmode"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "scene.py").write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))
    from sph_heatmode.scene import HeatMode  # noqa: E402

    from sphframe import Simulation
    from sphframe.io.plotting import draw

    registry.register("scenes", HeatMode)
    try:
        cfg = {"scene": {"kind": "heat_mode", "n": 20}}
        sims = [Simulation.from_config(cfg) for _ in range(2)]
        errors = [sim.run().errors for sim in sims]
        # the amplitude decays as exp(-4 pi^2 D t) (measured error 0.08 % at n = 20; with D
        # off by 10 % in the run it would be 4 %)
        assert errors[0] == errors[1] and errors[0]["amplitude"] < 0.005, errors
        (fig,) = sims[0].scene.figures(sims[0].state, sims[0].recorder)
        assert draw(fig, tmp_path).name == "heat_mode_decay.png"
        # what studies plot and the terminal UI tracks, declared by the scene
        from sphframe.study.errors import primary_error

        assert primary_error("heat_mode") == "amplitude"
        sim, rec = sims[0], sims[0].recorder
        spec = sim.scene.tracked(sim.state, sim.t_end)
        (exact,) = spec.references
        assert spec.measure(sim.state) == (rec.t[-1], rec.a[-1])
        assert exact.at(rec.t[-1]) == pytest.approx(rec.a[-1], rel=0.005)
    finally:
        registry.unregister("scenes", "heat_mode")
        for mod in [m for m in sys.modules if m.startswith("sph_heatmode")]:
            del sys.modules[mod]


# ---- the equation example: the code of examples/sphframe-scalar, shown verbatim -------------
EXAMPLE = Path(__file__).parents[2] / "examples" / "sphframe-scalar"


def _section(title: str) -> str:
    text = DOC.read_text()
    start = text.index(f"## {title}")
    end = text.find("\n## ", start + 3)
    return text[start : end if end > 0 else None]


def test_guide_equation_shows_the_example_packages_code():
    sec = _section("An equation")
    blocks = re.findall(r"```python\n(.*?)```", sec, re.S)
    assert len(blocks) == 2
    pairs = (EXAMPLE / "sphframe_scalar" / "_pairs.py").read_text()
    equation = (EXAMPLE / "sphframe_scalar" / "equation.py").read_text()
    assert blocks[0] in pairs and "def scalar_pair(" in blocks[0]
    assert blocks[1] in equation and "class PassiveScalar(Equation):" in blocks[1]
    (entry,) = [b for b in re.findall(r"```toml\n(.*?)```", sec, re.S) if "entry-points" in b]
    assert entry in (EXAMPLE / "pyproject.toml").read_text()


def test_guide_equation_configs_validate():
    pytest.importorskip("sphframe_scalar", reason="pip install -e examples/sphframe-scalar")
    import tomllib

    from sphframe import load_config
    from sphframe.config.pipeline import resolve_config

    sec = _section("An equation")
    (toml_cfg,) = [b for b in re.findall(r"```toml\n(.*?)```", sec, re.S) if "scene" in b]
    from_file = load_config(tomllib.loads(toml_cfg))
    (cmd,) = re.findall(r"```console\n\$ (.*?)```", sec, re.S)
    import shlex

    argv = shlex.split(cmd.replace("\\\n", " "))
    assert argv[:3] == ["sphframe", "run", "dam_break"]
    sets = [argv[k + 1] for k, a in enumerate(argv) if a == "--set"]
    from_cli = resolve_config("dam_break", sets)
    assert from_cli.equations == from_file.equations
    assert [e.kind for e in from_cli.equations][-1] == "passive_scalar"
    assert from_cli.equations[-1].initial.width == 0.006
