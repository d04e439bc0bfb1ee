"""The record of a design kind, :class:`DesignKind`, and what its functions take and give.

A kind's module (``recoil_uq/study/kinds/<kind>.py``) builds one record; the registry
(:data:`recoil_uq.study.kinds.KINDS`) lists them. The parser, the plan, the pipeline and
``analyze`` read the record; none of them compares a kind's name.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import xarray as xr

from recoil_uq.study.checker import Checker
from recoil_uq.study.designs import Design, Distribution, FactorRange, HeaveBound, Sweep
from recoil_uq.study.study_file import Study

__all__ = [
    "DesignKind",
    "StudyTables",
    "DesignParts",
    "DesignColumns",
    "INDICES_FILE",
    "any_heave",
    "no_options",
]

#: The analysis file of a study in its output directory, unless its kind names another.
INDICES_FILE = "indices.nc"


@dataclass(frozen=True)
class StudyTables:
    """What a kind's parse functions read of a study file, the common tables checked.

    Attributes
    ----------
    data : mapping
        The whole TOML document (``[factors]``, ``[[sweeps]]`` as written).
    design : mapping
        Its ``[design]`` table, as written (its keys already checked against the kind's).
    solver : mapping
        The checked ``[solver]`` options (``recoil_uq.simulate`` keywords).
    fixed : mapping
        The checked ``[fixed]`` factor values, SI.
    seed : int or None
        ``study.seed``.
    """

    data: Mapping[str, Any]
    design: Mapping[str, Any]
    solver: Mapping[str, Any]
    fixed: Mapping[str, Any]
    seed: int | None

    @property
    def heave(self) -> str:
        """The heave mode of ``[solver]`` ("regular" or "irregular")."""
        return self.solver.get("heave", "regular")


@dataclass(frozen=True)
class DesignParts:
    """What a kind's parse gives the :class:`~recoil_uq.study.study_file.Study`: its design
    options and the tables of what it varies (those the kind takes; the rest empty)."""

    design: Mapping[str, Any] = field(default_factory=dict)
    sweeps: tuple[Sweep, ...] = ()
    grid: tuple[tuple[str, tuple[float, ...]], ...] = ()
    ranges: tuple[FactorRange, ...] = ()
    distributions: tuple[tuple[str, Distribution], ...] = ()
    heave_bound: HeaveBound | None = None


@dataclass(frozen=True)
class DesignColumns:
    """What :func:`~recoil_uq.study.plan.build_design` hands a kind's build.

    Attributes
    ----------
    names : tuple of str
        The design's columns, FACTORS order (:func:`~recoil_uq.study.plan.design_factors`).
    base : dict
        The value of each column where the design does not vary it (base case, [fixed]).
    units : dict
        The unit of each column.
    n : int or None
        Replaces ``design.n`` (a later stage of a resizable design); None: the study's.
    """

    names: tuple[str, ...]
    base: dict[str, Any]
    units: dict[str, str]
    n: int | None = None


def any_heave(check: Checker, heave: str, seed: int | None) -> None:
    """The heave rule of a kind that takes either heave mode: none."""


def no_options(check: Checker, table: Mapping[str, Any], *args: Any) -> dict[str, Any]:
    """The options of a kind whose ``[design]`` or ``[analysis]`` has no key of its own."""
    return {}


@dataclass(frozen=True)
class DesignKind:
    """One design kind, everything the engine needs to know of it.

    Attributes
    ----------
    name : str
        ``[design] kind`` in a study file, ``Design.kind``, ``design_kind`` of results.nc.
    design_keys, analysis_keys : tuple of str
        The keys its ``[design]`` (``kind`` among them) and ``[analysis]`` tables take.
    failed_policies : tuple of str
        Its ``[analysis] failed`` policies, the first the default (none: no such key).
    random : bool
        The design is drawn at random: the study needs ``study.seed``.
    parse_design : callable
        ``(checker, [design]) -> design options``: the kind's own ``[design]`` keys, read
        right after the kind is known.
    parse_factors : callable
        ``(checker, StudyTables, design options) -> DesignParts``: what the design varies
        (``[factors]``, ``[[sweeps]]`` or its own grids), read after ``[solver]`` and
        ``[fixed]``.
    parse_analysis : callable
        ``(checker, [analysis], StudyTables, design options) -> analysis options``: the
        keywords of ``analyse`` (``Study.analysis_options``).
    build : callable
        ``(Study, DesignColumns) -> Design``: the sampler, called by
        :func:`~recoil_uq.study.plan.build_design`.
    analyse : callable
        ``(design, results, outputs, **analysis options) -> xarray.Dataset``: what the
        analysis file holds.
    varied_factors : callable
        ``(DesignParts, seed) -> factor names``: the factors the design varies
        (``Study.varied_factors``).
    check_heave : callable
        ``(checker, heave, seed)``: the kind's rule on the heave mode (seastate-spec §4.2).
    parse_regional : callable or None
        ``(checker, [analysis], StudyTables) -> options`` of the regional and delta indices
        (``Study.regional_options``, ``OUT/regional.nc``); None: the kind has none.
    analysis_file : str
        The analysis file in the output directory.
    convergence : callable or None
        ``(design, results, outputs, **analysis options) -> xarray.Dataset``: the analysis on
        every power-of-two prefix of the design (``OUT/convergence.nc``); None: none.
    resizable : bool
        The design can be built at another ``n`` whose first rows are the design at ``n``
        (``design.stop`` doubles it; ``analyze_dir`` rebuilds the ``n`` a run reached).
    runs : callable or None
        ``(Study, n) -> int``: the runs ``build`` gives (at most; ``n`` as in
        :class:`DesignColumns`), counted from the study alone, before anything is built, for
        the work caps (:func:`~recoil_uq.study.plan.design_estimate`); None: the design is
        built first and its rows counted.
    """

    name: str
    design_keys: tuple[str, ...]
    analysis_keys: tuple[str, ...]
    failed_policies: tuple[str, ...]
    random: bool
    parse_design: Callable[[Checker, Mapping[str, Any]], dict[str, Any]]
    parse_factors: Callable[[Checker, StudyTables, dict[str, Any]], DesignParts]
    parse_analysis: Callable[
        [Checker, Mapping[str, Any], StudyTables, Mapping[str, Any]], dict[str, Any]
    ]
    build: Callable[[Study, DesignColumns], Design]
    analyse: Callable[..., xr.Dataset]
    varied_factors: Callable[[DesignParts, int | None], Iterable[str]]
    check_heave: Callable[[Checker, str, int | None], None] = any_heave
    parse_regional: Callable[[Checker, Mapping[str, Any], StudyTables], dict[str, Any]] | None = (
        None
    )
    analysis_file: str = INDICES_FILE
    convergence: Callable[..., xr.Dataset] | None = None
    resizable: bool = False
    runs: Callable[[Study, int | None], int] | None = None
