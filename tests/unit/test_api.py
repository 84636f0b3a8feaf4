"""sphframe.api: the public API for plugin authors is complete, typed, cheap to import, and the
example third-party package (examples/sphframe-scalar) uses nothing else."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import sphframe.api as api

ROOT = Path(__file__).parents[2]
EXAMPLE = ROOT / "examples" / "sphframe-scalar"


@pytest.mark.parametrize("name", api.__all__)
def test_every_public_name_imports(name):
    value = getattr(api, name)
    assert value is not None
    exec(f"from sphframe.api import {name}", {})


def test_api_lists_the_interfaces_and_the_plugin_building_blocks():
    from sphframe import interfaces

    for name in interfaces.__all__:
        assert name in api.__all__, name
    for name in (
        "FieldSpec",
        "PairTerm",
        "ParticleSet",
        "NeighbourList",
        "SolverState",
        "Simulation",
        "terms",
        "run_terms",
        "check_kernel",
    ):
        assert name in api.__all__
    assert api.terms.brookshaw_weight.py_func.__name__ == "brookshaw_weight"
    assert len(set(api.__all__)) == len(api.__all__)


def test_importing_the_api_imports_neither_numba_nor_matplotlib():
    code = (
        "import sys, sphframe.api; print(sorted(m for m in ('numba', 'matplotlib', "
        "'hypothesis', 'textual') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_package_is_typed():
    assert (Path(api.__file__).parent / "py.typed").is_file()
    text = (ROOT / "pyproject.toml").read_text()
    assert 'sphframe = ["py.typed"]' in text


def _sphframe_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] == "sphframe":
                out.append(node.module)
        elif isinstance(node, ast.Import):
            out += [a.name for a in node.names if a.name.split(".")[0] == "sphframe"]
    return out


def test_the_example_package_imports_only_the_public_api():
    files = sorted(EXAMPLE.glob("sphframe_scalar/*.py")) + sorted(EXAMPLE.glob("tests/*.py"))
    assert len(files) >= 5
    used = {f.name: _sphframe_imports(f) for f in files}
    assert any(used.values())
    bad = {name: mods for name, mods in used.items() if set(mods) - {"sphframe.api"}}
    assert not bad, f"imports from outside sphframe.api: {bad}"


def test_a_private_import_is_caught(tmp_path):
    f = tmp_path / "m.py"
    f.write_text(
        "from sphframe.compile.fusion import PairTerm\nimport sphframe.solver.state\n"
        "from sphframe.api import Equation\n"
    )
    assert _sphframe_imports(f) == [
        "sphframe.compile.fusion",
        "sphframe.solver.state",
        "sphframe.api",
    ]
