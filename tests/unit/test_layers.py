"""The package's layers, read from the source: no import cycle, and no layer imports a higher one.

The graph is built with :mod:`ast` from every ``import`` in ``sphframe/``, ``plugins/`` and
``tui/``, the ones inside functions included (a function-level import is still a dependency: it
only moves the failure to run time), except those under ``if TYPE_CHECKING:``, which annotations
alone see. ``from package import name`` counts as an import of ``package.name`` when that is a
module, else of ``package``.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: import name -> source folder
PACKAGES = {"sphframe": "sphframe", "sphframe_plugins": "plugins", "sphframe_tui": "tui"}

#: bottom to top; a module may import its own layer's modules and those of lower layers only
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("sphframe.errors", "sphframe.version", "sphframe.text", "sphframe.reference")),
    ("data", ("sphframe.data",)),
    ("compile", ("sphframe.compile",)),
    ("ops", ("sphframe.ops",)),
    ("interfaces", ("sphframe.interfaces",)),
    ("registry", ("sphframe.registry",)),
    ("config", ("sphframe.config",)),
    ("solver", ("sphframe.solver",)),
    ("io", ("sphframe.io",)),
    ("session", ("sphframe.session",)),
    ("plugins", ("sphframe_plugins", "sphframe.testing")),
    ("public API", ("sphframe.api", "sphframe")),
    (
        "front ends",
        ("sphframe.cli", "sphframe.study", "sphframe.bench", "sphframe.sphinxext", "sphframe_tui"),
    ),
]


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for name, folder in PACKAGES.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = [name, *path.relative_to(ROOT / folder).with_suffix("").parts]
            is_package = parts[-1] == "__init__"
            if is_package:
                parts.pop()
            out[".".join(parts)] = (path, is_package)
    return out


class _Imports(ast.NodeVisitor):
    def __init__(self) -> None:
        self.nodes: list[ast.Import | ast.ImportFrom] = []

    def visit_If(self, node: ast.If) -> None:
        test = node.test
        if (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
            isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
        ):
            for child in node.orelse:
                self.visit(child)
            return
        self.generic_visit(node)

    def visit_Import(self, node: ast.Import) -> None:
        self.nodes.append(node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        self.nodes.append(node)


def _targets(
    module: str, is_package: bool, node: ast.Import | ast.ImportFrom, modules: dict
) -> list[str]:
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:
        parts = module.split(".") if is_package else module.split(".")[:-1]
        parts = parts[: len(parts) - (node.level - 1)]
        base = ".".join(parts + ([node.module] if node.module else []))
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]


def import_graph() -> dict[str, set[str]]:
    """module -> the project modules it imports."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, (path, is_package) in modules.items():
        visitor = _Imports()
        visitor.visit(ast.parse(path.read_text(), str(path)))
        for node in visitor.nodes:
            for target in _targets(module, is_package, node, modules):
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != module:
                    graph[module].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
    return found


def layer_of(module: str) -> int:
    best, rank = -1, None
    for r, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, rank = len(p), r
    if rank is None:
        raise AssertionError(f"{module} is in no layer: add it to LAYERS")
    return rank


def test_cycle_finder_finds_a_planted_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_graph_sees_imports_inside_functions_but_not_type_checking(tmp_path: Path) -> None:
    source = (
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import sphframe.cli\n"
        "def f():\n    from sphframe.io import output\n"
    )
    visitor = _Imports()
    visitor.visit(ast.parse(source))
    names = [t for n in visitor.nodes for t in _targets("m", False, n, {"sphframe.io.output"})]
    assert "sphframe.io.output" in names and "sphframe.cli" not in names


def test_no_import_cycle() -> None:
    found = cycles(import_graph())
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_no_layer_imports_a_higher_one() -> None:
    graph = import_graph()
    upward = [
        f"{a} ({LAYERS[layer_of(a)][0]}) imports {b} ({LAYERS[layer_of(b)][0]})"
        for a, targets in sorted(graph.items())
        for b in sorted(targets)
        if layer_of(b) > layer_of(a)
    ]
    assert not upward, "imports that reach up a layer:\n" + "\n".join(upward)


def test_no_module_getattr_shims() -> None:
    """A moved name moves for every caller: only the public surface loads names lazily."""
    lazy = {"sphframe", "sphframe.api"}
    shims = [
        m
        for m, (path, _) in _modules().items()
        if m not in lazy
        and any(
            isinstance(n, ast.FunctionDef) and n.name == "__getattr__"
            for n in ast.parse(path.read_text()).body
        )
    ]
    assert not shims, f"module-level __getattr__ in {shims}"
