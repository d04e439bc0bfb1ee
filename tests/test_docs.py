"""Docs that stay true: every name and path the docs give exists in the code.

Read from the text, with ``importlib`` and ``getattr`` (nothing of the docs is run but the
worked example):

- every dotted ``recoil_uq.`` name (``recoil_uq.model.metrics.METRICS``,
  ``:func:`~recoil_uq.model.options.stored_options```) in a docstring or comment of the
  package, the tests and the benchmarks, and anywhere in the Markdown files (docs/*.md,
  README.md) resolves: the longest prefix that imports as a module, then ``getattr`` for the
  rest (a dataclass field counts as an attribute of its class);
- every short Sphinx cross-reference of the package's docstrings (``:func:`build_design```)
  names something of its own module, a class of it or an importable library, as Sphinx
  would look it up;
- every ``from recoil_uq... import name`` of a Markdown ``python`` code block imports;
- every backticked repository path (``recoil_uq/study/kinds/``,
  ``model/physics/spectrum.py``, ``tests/support/``) or module file name (``cli.py``)
  exists, and a path with a name (``report/sections.KIND_REPORTS``,
  ``physics/tension.py: weights``) names one of its module;
- every logger the docs name is a logger the package creates;
- the worked example "Adding a design kind" of docs/architecture.md runs as written;
- a module of the package over 600 lines is named in the "Large modules" section of
  docs/architecture.md, which says why it is one idea.

Each failure lists every problem as ``file:line: name``; each check is shown to fail on a
planted bad name.
"""

from __future__ import annotations

import ast
import functools
import importlib
import importlib.util
import io
import re
import textwrap
import tokenize
from collections.abc import Iterable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "recoil_uq"

#: Python files whose docstrings and comments are read: the package, tests, benchmarks.
PYTHON_FILES = sorted(
    [*PACKAGE.rglob("*.py"), *(ROOT / "tests").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py")]
)
#: Markdown files, read whole: the docs, the README and the tests' notes.
MARKDOWN_FILES = sorted(
    [*(ROOT / "docs").glob("*.md"), ROOT / "README.md", *(ROOT / "tests").rglob("*.md")]
)

#: A module of the package longer than this needs a sentence in LARGE_MODULES_SECTION.
LARGE_MODULE_LINES = 600
ARCHITECTURE = ROOT / "docs" / "architecture.md"
LARGE_MODULES_SECTION = "Large modules"

#: Paths the docs name on purpose that do not exist: the new module of the worked example
#: "Adding a design kind" of docs/architecture.md.
EXAMPLE_PATHS = frozenset({"recoil_uq/study/kinds/two_level.py"})
#: Where a backticked relative path is looked for: the repository, the package, the model
#: (``physics/tension.py``).
PATH_BASES = (ROOT, PACKAGE, PACKAGE / "model")
#: Endings of file names, never attributes of a module.
FILE_ENDINGS = frozenset({"py", "md", "toml", "nc", "json", "html", "csv", "png", "txt", "cfg"})

DOTTED = re.compile(r"(?<![\w/.])recoil_uq(?:\.[A-Za-z_]\w*)+")
ROLE = re.compile(r":(?:py:)?(?:func|class|data|mod|meth|attr|exc|obj|const):`([^`]+)`")
BACKTICKED = re.compile(r"`+([^`]+)`+")
PATH = re.compile(r"(?<![\w./<>*{}-])((?:[\w.-]+/)+[\w.-]*)(?![\w<*{])")
BARE_MODULE = re.compile(r"(?<![\w./-])(\w+\.py)\b")  # `cli.py`
NAMED_PATH = re.compile(r"([\w/]+\.py): ([\w.]+)")  # `physics/tension.py: weights`
DOC_LOGGER = re.compile(r"\blogger\s+`+([\w.]+)`+")
#: A "#" followed on its line by what any check reads: a dotted name, a backtick, a logger.
COMMENT_HINT = re.compile(r"#[^\n]*(?:recoil_uq\.|`|logger)")
FENCE = re.compile(r"^( *)```python\n(.*?)^\1```", re.MULTILINE | re.DOTALL)  # maybe indented


# --- resolving a name -----------------------------------------------------------------------

_FIELD = object()  # a dataclass field or annotated attribute: its value is per instance


def _attribute(obj, name: str):
    if obj is _FIELD:
        return _FIELD
    if hasattr(obj, name):
        return getattr(obj, name)
    if isinstance(obj, type):
        annotated = {key for klass in obj.__mro__ for key in vars(klass).get("__annotations__", {})}
        if name in getattr(obj, "__dataclass_fields__", {}) or name in annotated:
            return _FIELD
    raise AttributeError(name)


def _attributes(obj, names: Iterable[str]) -> bool:
    try:
        for name in names:
            obj = _attribute(obj, name)
    except AttributeError:
        return False
    return True


@functools.cache
def resolves(name: str) -> bool:
    """Whether a dotted name exists: its longest prefix that imports as a module, then
    ``getattr`` for the remaining parts."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:end]))
        except ImportError:
            continue
        return _attributes(module, parts[end:])
    return False


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def short_target_resolves(target: str, module_name: str) -> bool:
    """Whether a cross-reference target without the package prefix exists as Sphinx would
    look it up from ``module_name``: in that module, on a class of it, or an importable
    library's name (``matplotlib.axes.Axes``)."""
    module = importlib.import_module(module_name)
    parts = target.split(".")
    if _attributes(module, parts):
        return True
    classes = [v for v in vars(module).values() if isinstance(v, type)]
    if any(v.__module__ == module_name and _attributes(v, parts) for v in classes):
        return True
    return importlib.util.find_spec(parts[0]) is not None and resolves(target)


# --- what the docs say ----------------------------------------------------------------------


@functools.cache
def _text_lines(path: Path) -> tuple[tuple[int, str], ...]:
    """The lines that are documentation, in order: every line of a Markdown file; the
    docstrings (and other bare string statements) and comments of a Python file."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".md":
        return tuple(enumerate(text.splitlines(), 1))
    lines = text.splitlines()
    found = {
        (number, lines[number - 1])
        for node in ast.walk(ast.parse(text))
        if isinstance(node, ast.Expr)
        and isinstance(node.value, ast.Constant)
        and isinstance(node.value.value, str)
        for number in range(node.lineno, node.end_lineno + 1)
    }
    if COMMENT_HINT.search(text):  # tokenize (slow) only where a comment could matter
        for token in tokenize.generate_tokens(io.StringIO(text).readline):
            if token.type == tokenize.COMMENT:
                found.add((token.start[0], token.string))
    return tuple(sorted(found))


def _where(path: Path, line: int) -> str:
    return f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}:{line}"


def unresolved_dotted_names(paths: Iterable[Path]) -> list[str]:
    """``file:line: name`` of every dotted ``recoil_uq.`` name of the docs that does not
    resolve."""
    found = []
    for path in paths:
        for number, line in _text_lines(path):
            for match in DOTTED.finditer(line):
                if not resolves(match.group()):
                    found.append(f"{_where(path, number)}: {match.group()}")
    return found


def unresolved_short_targets(paths: Iterable[Path], module_of=_module_name) -> list[str]:
    """``file:line: :role:`target``` of every short cross-reference of a package module's
    docstrings that its module (``module_of(path)``) does not resolve."""
    found = []
    for path in paths:
        module_name = module_of(path)
        for number, line in _text_lines(path):
            for match in ROLE.finditer(line):
                target = match.group(1)
                target = target.partition("<")[2].rstrip(">") if "<" in target else target
                target = target.strip().lstrip("~.").removesuffix("()")
                if target.startswith("recoil_uq"):
                    continue  # a dotted name: unresolved_dotted_names
                if not short_target_resolves(target, module_name):
                    found.append(f"{_where(path, number)}: {match.group()}")
    return found


def unresolved_code_imports(paths: Iterable[Path]) -> list[str]:
    """``file:line: module.name`` of every ``from recoil_uq... import name`` (and ``import
    recoil_uq...``) of a Markdown ``python`` code block that would not import."""
    found = []
    for path in paths:
        text = path.read_text(encoding="utf-8")
        for block in FENCE.finditer(text):
            first = text.count("\n", 0, block.start(2))  # lines before the block's code
            try:
                tree = ast.parse(textwrap.dedent(block.group(2)))
            except SyntaxError:
                continue
            for node in ast.walk(tree):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("recoil_uq"):
                    names = [f"{node.module}.{alias.name}" for alias in node.names]
                elif isinstance(node, ast.Import):
                    names = [a.name for a in node.names if a.name.startswith("recoil_uq.")]
                else:
                    continue
                found += [
                    f"{_where(path, first + node.lineno)}: {name}"
                    for name in names
                    if not resolves(name)
                ]
    return found


def _path_problem(path: str) -> str | None:
    """Why a backticked path does not hold (None when it does, or is not ours)."""
    path = path.rstrip(".")
    bases = [base for base in PATH_BASES if (base / path.split("/")[0]).exists()]
    if not bases or path in EXAMPLE_PATHS:
        return None  # not a path of this repository (OUT/chunks/, reports/), or an example
    folder, _, last = path.rpartition("/")
    stem, dot, attributes = last.partition(".")
    if dot and attributes.split(".")[0] not in FILE_ENDINGS:  # report/sections.KIND_REPORTS
        for base in bases:
            module = base / folder / f"{stem}.py"
            if module.exists():
                name = f"{_module_name(module)}.{attributes}"
                return None if resolves(name) else f"{path} ({name} does not resolve)"
    if any((base / path).exists() for base in bases):
        return None
    return f"{path} (no such file or folder)"


def _named_problem(file: str, name: str) -> str | None:
    """Why ``file: name`` (a module's path, or its file name alone, and a name in it) does
    not hold (None when it does)."""
    if "/" in file:
        modules = [base / file for base in PATH_BASES if (base / file).exists()]
    else:
        modules = sorted(PACKAGE.rglob(file))
    if not modules:
        return f"{file}: {name} (no such module)"
    if any(resolves(f"{_module_name(module)}.{name}") for module in modules):
        return None
    return f"{file}: {name} (not in {', '.join(_module_name(m) for m in modules)})"


@functools.cache
def _repository_modules() -> frozenset[str]:
    """The file names of the repository's Python modules, and of the docs' examples."""
    found = {path.name for path in PYTHON_FILES}
    return frozenset(found | {Path(path).name for path in EXAMPLE_PATHS})


def missing_paths(paths: Iterable[Path]) -> list[str]:
    """``file:line: path`` of every backticked repository path of the docs that does not
    exist: a path, a module's file name alone (``cli.py``), or a module and a name in it
    (``physics/tension.py: weights``)."""
    found = []
    for path in paths:
        for number, line in _text_lines(path):
            for span in BACKTICKED.finditer(line):
                named = NAMED_PATH.fullmatch(span.group(1).strip())
                if named:
                    problems = [_named_problem(*named.groups())]
                else:
                    problems = [_path_problem(m.group(1)) for m in PATH.finditer(span.group(1))]
                    problems += [
                        f"{m.group(1)} (no module of that name)"
                        for m in BARE_MODULE.finditer(span.group(1))
                        if m.group(1) not in _repository_modules()
                    ]
                found += [f"{_where(path, number)}: {problem}" for problem in problems if problem]
    return found


def package_loggers() -> set[str]:
    """The names of the loggers the package creates (``logging.getLogger("...")`` or
    ``getLogger(__name__)``)."""
    names = set()
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (
                isinstance(node, ast.Call)
                and getattr(node.func, "attr", getattr(node.func, "id", None)) == "getLogger"
                and node.args
            ):
                argument = node.args[0]
                if isinstance(argument, ast.Constant):
                    names.add(argument.value)
                elif isinstance(argument, ast.Name) and argument.id == "__name__":
                    names.add(_module_name(path))
    return names


def unknown_loggers(paths: Iterable[Path], loggers: set[str]) -> list[str]:
    """``file:line: name`` of every logger the docs name (the word logger, then a name in
    backticks, also across a line break) that is not one of ``loggers``."""
    found = []
    for path in paths:
        numbers = [number for number, _ in _text_lines(path)]
        text = "\n".join(line for _, line in _text_lines(path))
        for match in DOC_LOGGER.finditer(text):
            if match.group(1) not in loggers:
                line = numbers[text.count("\n", 0, match.start(1))]
                found.append(f"{_where(path, line)}: logger {match.group(1)}")
    return found


def section(markdown: str, title: str) -> str:
    """The text of the ``## title`` section of a Markdown page (empty when it has none)."""
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", markdown, re.M | re.S)
    return match.group(1) if match else ""


def unexplained_large_modules(sizes: dict[str, int], text: str) -> list[str]:
    """The modules (paths under recoil_uq/, with their line counts) longer than
    LARGE_MODULE_LINES that ``text`` does not name in backticks."""
    named = set(BACKTICKED.findall(text))
    return [
        f"recoil_uq/{module}: {lines} lines"
        for module, lines in sorted(sizes.items())
        if lines > LARGE_MODULE_LINES and module not in named
    ]


def _report(problems: list[str], what: str) -> str:
    return f"{len(problems)} {what}:\n" + "\n".join(problems)


# --- the docs as they are -------------------------------------------------------------------

PACKAGE_FILES = [path for path in PYTHON_FILES if path.is_relative_to(PACKAGE)]
DOCS = [*PYTHON_FILES, *MARKDOWN_FILES]


def test_the_scan_sees_the_docs():
    assert {ROOT / "docs" / "architecture.md", ROOT / "README.md"} <= set(MARKDOWN_FILES)
    assert PACKAGE / "study" / "analysis" / "__init__.py" in PACKAGE_FILES
    names = {m.group() for _, line in _text_lines(ARCHITECTURE) for m in DOTTED.finditer(line)}
    assert {"recoil_uq.model", "recoil_uq.study", "recoil_uq.cli"} <= names


def test_every_dotted_name_resolves():
    problems = unresolved_dotted_names(DOCS)
    assert not problems, _report(problems, "dotted recoil_uq. names that do not resolve")


def test_every_short_cross_reference_resolves_in_its_module():
    problems = unresolved_short_targets(PACKAGE_FILES)
    assert not problems, _report(problems, "cross-references their module does not resolve")


def test_every_import_of_a_code_block_imports():
    problems = unresolved_code_imports(MARKDOWN_FILES)
    assert not problems, _report(problems, "imports of the docs' code blocks that fail")


def test_every_backticked_path_exists():
    problems = missing_paths(DOCS)
    assert not problems, _report(problems, "backticked paths that do not exist")


def test_every_logger_the_docs_name_exists():
    loggers = package_loggers()
    assert "recoil_uq.study.analysis" in loggers
    problems = unknown_loggers(DOCS, loggers)
    assert not problems, _report(problems, f"loggers that are not the package's {loggers}")


def test_every_large_module_is_explained():
    sizes = {
        path.relative_to(PACKAGE).as_posix(): len(path.read_text(encoding="utf-8").splitlines())
        for path in PACKAGE_FILES
    }
    text = section(ARCHITECTURE.read_text(encoding="utf-8"), LARGE_MODULES_SECTION)
    assert text, f"docs/architecture.md has no section '## {LARGE_MODULES_SECTION}'"
    problems = unexplained_large_modules(sizes, text)
    assert not problems, _report(
        problems, f"modules over {LARGE_MODULE_LINES} lines not named in '{LARGE_MODULES_SECTION}'"
    )


TWO_LEVEL_STUDY = """
[study]
name = "two level"
outputs = ["max_clearance"]

[design]
kind = "two_level"

[factors.water_depth]
low = 1000
high = 3000

[factors.heave_amplitude]
low = 1.0
high = 3.0
"""


def test_the_worked_example_of_a_design_kind_runs_as_written(monkeypatch):
    """The module of "Adding a design kind" (docs/architecture.md), taken from the page,
    registered by its one line, parses, builds and analyses a study of its kind."""
    import numpy as np
    import xarray as xr

    from recoil_uq.study.analysis import analyze
    from recoil_uq.study.kinds import KINDS
    from recoil_uq.study.parser import parse_study
    from recoil_uq.study.plan import build_design

    text = section(ARCHITECTURE.read_text(encoding="utf-8"), "Adding a design kind")
    (code,) = [textwrap.dedent(block.group(2)) for block in FENCE.finditer(text)]
    module: dict = {}
    exec(compile(code, "docs/architecture.md (two_level.py)", "exec"), module)
    monkeypatch.setitem(KINDS, "two_level", module["KIND"])  # the registration line
    study = parse_study(TWO_LEVEL_STUDY)
    design = build_design(study)
    assert study.varied_factors == ("water_depth", "heave_amplitude") and len(design) == 4
    y = 0.1 * design.samples["water_depth"].to_numpy() + design.samples["heave_amplitude"]
    results = xr.Dataset({"max_clearance": ("sample", y.to_numpy(), {"units": "m"})})
    effects = analyze(design, results, study.outputs, **study.analysis_options).main_effect
    np.testing.assert_allclose(effects.sel(output="max_clearance"), [200.0, 2.0])


# --- each check fails on a planted bad name -------------------------------------------------


def test_the_resolver_rejects_a_stale_name():
    assert resolves("recoil_uq.model.factors.FACTORS")
    assert resolves("recoil_uq.study.analysis.analyze")
    assert resolves("recoil_uq.study.designs.Design.samples")  # a dataclass field
    assert not resolves("recoil_uq.factors.FACTORS")  # the module before the redesign
    assert not resolves("recoil_uq.model.factors.NO_SUCH_TABLE")
    assert not resolves("recoil_uq.study.designs.Design.no_such_field")


PLANTED_MODULE = '''"""A module of :mod:`recoil_uq.model.metrics` (fine) and
:func:`recoil_uq.analysis.analyze` (stale)."""

# recoil_uq.store: a stale name in a comment
NAME = "recoil_uq.not.checked"  # a string of code is no documentation


def f():
    """Calls :func:`build_design` and :func:`parse_study`, see ``tests/test_faults.py``."""
'''

PLANTED_PAGE = """# A page

`recoil_uq.designs.Design` is stale, `recoil_uq.study.designs.Design` is not; the
logger `recoil_uq.analysis` does not exist. Paths: `recoil_uq/study/kinds/`,
`tests/system/test_faults.py`, `model/physics/waves.py`, `report/sections.KIND_REPORTS`,
`report/sections.NO_SUCH_TABLE`, `OUT/chunks/`, `study/kinds/<kind>.py`, `cli.py`,
`analysis.py`, `physics/tension.py: weights`, `equations.py: force_balance_constants`,
`physics/tension.py: no_such_function`, `solver.py: force_balance_constants`.

```python
from recoil_uq.study.pipeline import run_study
from recoil_uq.pipeline import run_study
```

1. In a list:

   ```python
   from recoil_uq.study.kinds import KINDS, no_such_kind
   ```
"""


def _planted(tmp_path: Path) -> tuple[Path, Path]:
    module, page = tmp_path / "planted.py", tmp_path / "planted.md"
    module.write_text(PLANTED_MODULE, encoding="utf-8")
    page.write_text(PLANTED_PAGE, encoding="utf-8")
    return module, page


def test_dotted_names_report_file_and_line(tmp_path):
    module, page = _planted(tmp_path)
    assert unresolved_dotted_names([module, page]) == [
        f"{module}:2: recoil_uq.analysis.analyze",
        f"{module}:4: recoil_uq.store",
        f"{page}:3: recoil_uq.designs.Design",
        f"{page}:4: recoil_uq.analysis",
        f"{page}:12: recoil_uq.pipeline",  # also in the code block
    ]


def test_short_cross_references_are_read_in_their_module(tmp_path):
    module, _ = _planted(tmp_path)
    # read as recoil_uq/study/plan.py, which has build_design, not parse_study (study.parser)
    as_plan = unresolved_short_targets([module], module_of=lambda path: "recoil_uq.study.plan")
    assert as_plan == [f"{module}:9: :func:`parse_study`"]
    assert short_target_resolves("matplotlib.axes.Axes.plot", "recoil_uq.study.plan")


def test_code_block_imports_are_checked(tmp_path):
    _, page = _planted(tmp_path)
    assert unresolved_code_imports([page]) == [
        f"{page}:12: recoil_uq.pipeline.run_study",
        f"{page}:18: recoil_uq.study.kinds.no_such_kind",
    ]


def test_missing_paths_are_reported(tmp_path):
    module, page = _planted(tmp_path)
    assert missing_paths([module, page]) == [
        f"{module}:9: tests/test_faults.py (no such file or folder)",
        f"{page}:5: model/physics/waves.py (no such file or folder)",
        f"{page}:6: report/sections.NO_SUCH_TABLE "
        "(recoil_uq.report.sections.NO_SUCH_TABLE does not resolve)",
        f"{page}:7: analysis.py (no module of that name)",
        f"{page}:8: physics/tension.py: no_such_function (not in recoil_uq.model.physics.tension)",
        f"{page}:8: solver.py: force_balance_constants (not in recoil_uq.model.solver)",
    ]


def test_unknown_loggers_are_reported(tmp_path):
    _, page = _planted(tmp_path)
    loggers = {"recoil_uq.study.analysis"}
    assert unknown_loggers([page], loggers) == [f"{page}:4: logger recoil_uq.analysis"]


def test_an_unexplained_large_module_is_reported():
    page = "# A page\n\n## Large modules\n\n`study/designs.py` is one idea.\n\n## Next\n"
    text = section(page, "Large modules")
    assert text == "\n`study/designs.py` is one idea.\n\n"
    sizes = {"study/designs.py": 1000, "report/sections.py": 1100, "cli.py": 550}
    assert unexplained_large_modules(sizes, text) == ["recoil_uq/report/sections.py: 1100 lines"]
