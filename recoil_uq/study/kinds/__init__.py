"""The design kinds: one module per kind, each building one :class:`DesignKind`, listed here.

A kind's module holds what is particular to it: the keys of its ``[design]`` and
``[analysis]`` tables and their parse (through the typed :class:`~recoil_uq.study.checker.
Checker`), its sampler call, its analysis, the factors it varies, its heave rule and its
analysis file. The parser, the plan, the pipeline and ``analyze`` read :data:`KINDS`; nothing
else compares a kind's name (``tests/test_architecture.py`` checks it). Adding a kind: its
module here and its line in :data:`KINDS` (``docs/architecture.md`` shows an example).
"""

from __future__ import annotations

from recoil_uq.errors import StudyError
from recoil_uq.study.kinds import (
    grid,
    latin_hypercube,
    limiting_heave,
    monte_carlo,
    morris,
    sea_state_grid,
    settings,
    sobol,
    sweep,
)
from recoil_uq.study.kinds.record import (
    INDICES_FILE,
    DesignColumns,
    DesignKind,
    DesignParts,
    StudyTables,
)

__all__ = [
    "KINDS",
    "kind_of",
    "DesignKind",
    "DesignParts",
    "DesignColumns",
    "StudyTables",
    "INDICES_FILE",
]

#: Every design kind by name, in the order the docs present them: one line per kind.
KINDS: dict[str, DesignKind] = {
    kind.name: kind
    for kind in (
        sweep.KIND,
        grid.KIND,
        morris.KIND,
        sobol.KIND,
        monte_carlo.KIND,
        latin_hypercube.KIND,
        sea_state_grid.KIND,
        settings.KIND,
        limiting_heave.KIND,
    )
}


def kind_of(name: str) -> DesignKind:
    """The record of the design kind ``name``."""
    if name not in KINDS:
        raise StudyError(f"unknown design kind {name!r}; allowed: {', '.join(KINDS)}")
    return KINDS[name]
