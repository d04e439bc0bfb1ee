"""The package's import rules (docs/architecture.md), read from the source with ast.

Layers, imports pointing one way: model <- study <- report <- nightly <- cli. ``errors`` and
``_version`` sit under every layer; the package root (the public face) is imported by the
command line only; no import cycle between modules, imports inside functions included.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "recoil_uq"

#: Rank of each layer: a module may import modules of its own rank or below.
RANKS = {
    "recoil_uq.errors": 0,
    "recoil_uq._version": 0,
    "recoil_uq.model": 1,
    "recoil_uq.study": 2,
    "recoil_uq.report": 3,
    "recoil_uq.nightly": 4,
    "recoil_uq.cli": 5,
    "recoil_uq": 5,
}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in PACKAGE.rglob("*.py")}


def rank(module: str) -> int:
    """The layer rank of a module: its longest prefix in RANKS."""
    while module not in RANKS:
        module = module.rpartition(".")[0]
    return RANKS[module]


def imports_of(module: str) -> set[str]:
    """The package modules that ``module`` imports, at module level or inside functions."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            names = [base] + [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        found.update(name for name in names if name in MODULES)
    found.discard(module)
    return found


GRAPH = {module: imports_of(module) for module in MODULES}


def test_the_walk_sees_the_package():
    assert {"recoil_uq.model.solver", "recoil_uq.study.pipeline", "recoil_uq.cli"} <= set(GRAPH)
    assert "recoil_uq.model.solver" in GRAPH["recoil_uq.study.pipeline"]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down_the_layers(module):
    upward = sorted(target for target in GRAPH[module] if rank(target) > rank(module))
    assert upward == [], f"{module} imports a layer above it: {upward}"


@pytest.mark.parametrize("module", sorted(set(MODULES) - {"recoil_uq.cli", "recoil_uq"}))
def test_only_the_command_line_imports_the_public_face(module):
    assert "recoil_uq" not in GRAPH[module]


def test_the_command_line_imports_only_the_public_face():
    allowed = {"recoil_uq", "recoil_uq.errors", "recoil_uq._version"}
    assert GRAPH["recoil_uq.cli"] <= allowed, sorted(GRAPH["recoil_uq.cli"] - allowed)


def test_no_import_cycle():
    """Tarjan's strongly connected components: every component is a single module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for target in GRAPH[node]:
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for module in sorted(GRAPH):
        if module not in index:
            visit(module)
    assert cycles == []


def test_a_planted_cycle_and_an_upward_import_are_caught(monkeypatch):
    monkeypatch.setitem(
        GRAPH,
        "recoil_uq.model.params",
        GRAPH["recoil_uq.model.params"] | {"recoil_uq.model.solver"},
    )
    with pytest.raises(AssertionError):
        test_no_import_cycle()
    monkeypatch.setitem(GRAPH, "recoil_uq.model.factors", {"recoil_uq.study.store"})
    with pytest.raises(AssertionError):
        test_imports_point_down_the_layers("recoil_uq.model.factors")
