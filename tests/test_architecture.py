"""The package's import rules (docs/architecture.md), read from the source with ast.

Layers, imports pointing one way: model <- study <- report <- nightly <- cli. ``errors`` and
``_version`` sit under every layer; the package root (the public face) is imported by the
command line only; no import cycle between modules, imports inside functions included.

A design kind is one record (``recoil_uq.study.kinds``): no module compares a design kind by
its name (``kind == "sobol"``, ``design.kind in ("grid", "sweep")``, ``str(attrs.get(
"design_kind")) != "settings"``, ``kind in UNCERTAINTY_KINDS``) except that kind's own module
``recoil_uq/study/kinds/<kind>.py``; everything else reads the record or a table by kind.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from recoil_uq.study.kinds import KINDS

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


#: The module of each design kind, the one place that may compare a kind with its own name.
KIND_MODULES = {f"recoil_uq.study.kinds.{name}": name for name in KINDS}


def _is_kind_key(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and (node.value == "kind" or node.value.endswith("_kind"))
    )


def holds_a_kind(node: ast.AST) -> bool:
    """Whether an expression reads a design kind: ``kind``, ``x.kind``, ``design_kind``,
    ``attrs["kind"]``, ``attrs.get("design_kind", "")``, ``str(...)`` of one of those."""
    if isinstance(node, ast.Call) and node.args:
        if isinstance(node.func, ast.Name) and node.func.id == "str":
            return holds_a_kind(node.args[0])
        if isinstance(node.func, ast.Attribute) and node.func.attr == "get":
            return _is_kind_key(node.args[0])
    if isinstance(node, ast.Subscript):
        return _is_kind_key(node.slice)
    name = node.id if isinstance(node, ast.Name) else getattr(node, "attr", None)
    return isinstance(name, str) and (name == "kind" or name.endswith("_kind"))


def kind_names(node: ast.AST) -> set[str]:
    """The design-kind names an operand spells: a string, the strings of a tuple, list or set
    (starred ones too), or a ``*_KIND`` / ``*_KINDS`` constant (its name, as it hides them)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return {node.value} & set(KINDS)
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return set().union(*(kind_names(element) for element in node.elts))
    if isinstance(node, ast.Starred):
        return kind_names(node.value)
    name = node.id if isinstance(node, ast.Name) else getattr(node, "attr", None)
    if isinstance(name, str) and name.endswith(("_KIND", "_KINDS")):
        return {name}
    return set()


def kind_comparisons(tree: ast.AST, module: str) -> list[str]:
    """The comparisons (and ``match`` cases) of a design kind with a kind's name in ``tree``
    that are not in that kind's own module."""
    own = {KIND_MODULES[module]} if module in KIND_MODULES else set()
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            if any(holds_a_kind(o) for o in operands):
                named = set().union(*(kind_names(o) for o in operands))
                if named - own:
                    found.append(f"{module}:{node.lineno}: {ast.unparse(node)}")
        elif isinstance(node, ast.Match) and holds_a_kind(node.subject):
            for case in node.cases:
                for pattern in ast.walk(case.pattern):
                    if isinstance(pattern, ast.MatchValue) and kind_names(pattern.value) - own:
                        found.append(f"{module}:{pattern.lineno}: case {ast.unparse(pattern)}")
    return found


def test_every_design_kind_has_its_own_module():
    assert set(KIND_MODULES) <= set(MODULES), sorted(set(KIND_MODULES) - set(MODULES))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_compares_a_design_kind_by_its_name(module):
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    assert kind_comparisons(tree, module) == [], "read the kind's record (recoil_uq.study.kinds)"


def test_a_planted_kind_comparison_is_caught(tmp_path):
    planted = tmp_path / "planted.py"
    planted.write_text(
        "def f(design, kind, attrs, options):\n"
        "    if design.kind == 'sobol':\n"
        "        return 1\n"
        "    if kind in ('grid', 'sweep') or design.kind != 'settings':\n"
        "        return 2\n"
        "    if str(attrs.get('design_kind', '')) == 'morris' or attrs['kind'] in ['sobol']:\n"
        "        return 3\n"
        "    if options.kind in ('sea_state_grid', *UNCERTAINTY_KINDS):\n"
        "        return 4\n"
        "    match kind:\n"
        "        case 'latin_hypercube':\n"
        "            return 5\n"
        "    # not kind comparisons: a variable named after a kind, a registry lookup\n"
        "    return 'sweep' in attrs or kind in KINDS or options.method == 'monte_carlo'\n",
        encoding="utf-8",
    )
    tree = ast.parse(planted.read_text(encoding="utf-8"))
    found = kind_comparisons(tree, "recoil_uq.report.planted")
    assert sorted(int(line.split(":")[1]) for line in found) == [2, 4, 4, 6, 6, 8, 11], found
    # in its own kind's module a comparison with that kind's name is allowed, not another's
    own = ast.parse("if kind == 'sobol' or design.kind != 'morris': pass\n")
    assert len(kind_comparisons(own, "recoil_uq.study.kinds.sobol")) == 1
    assert len(kind_comparisons(own, "recoil_uq.study.kinds.grid")) == 2
    assert kind_comparisons(ast.parse("ok = kind == 'sobol'"), "recoil_uq.study.kinds.sobol") == []
