"""Parsing and validating study files: TOML text -> :class:`~recoil_uq.study.study_file.Study`.

Every check names the file, the key path, the value and what is allowed, in one line
(:class:`~recoil_uq.errors.StudyError`), before any work starts. The file format itself is
documented in :mod:`recoil_uq.study.study_file` and docs/studies.md.

This module reads what every study has (``[study]``, ``[solver]``, ``[fixed]``, the heave
mode of the factors named) and hands the rest to the study's design kind
(:data:`recoil_uq.study.kinds.KINDS`): its ``[design]`` keys, what it varies and its
``[analysis]``, all read through one :class:`~recoil_uq.study.checker.Checker`.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from recoil_uq.errors import ModelError, StudyError
from recoil_uq.model.factors import FACTORS, factor_names
from recoil_uq.model.options import OPTION_RULES, OptionError, SolverOptions
from recoil_uq.model.physics.rao import read_rao_csv
from recoil_uq.study.checker import Checker
from recoil_uq.study.kinds import KINDS, StudyTables
from recoil_uq.study.study_file import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_OUTPUTS,
    FACTOR_KEYS,
    METRICS,
    Study,
)

__all__ = ["load_study", "parse_study"]

_TOP_KEYS = ("study", "solver", "design", "factors", "sweeps", "fixed", "analysis")
_STUDY_KEYS = ("name", "description", "seed", "chunk_size", "outputs", "force")


def _pairs(mapping: Mapping[str, Any]) -> tuple[tuple[str, Any], ...]:
    return tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in mapping.items())


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and validate the study file at ``path`` (TOML); raises :class:`StudyError`."""
    source = os.fspath(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise StudyError(f"{source}: no such study file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise StudyError(f"{source}: cannot read the study file ({error})") from None
    return parse_study(text, source=source)


def parse_study(text: str, source: str = "<string>") -> Study:
    """Validate the TOML ``text`` of a study; ``source`` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise StudyError(f"{source}: not valid TOML: {error}") from None
    return _study(Checker(source), data, text)


def _study(check: Checker, data: dict[str, Any], text: str) -> Study:
    check.check_keys(data, "", _TOP_KEYS, " (top-level table)")
    head = check.table(data, "study", "study", required=True)
    check.check_keys(head, "study", _STUDY_KEYS)
    if "name" not in head:
        raise check.fail_missing("study.name", "give the study a name")
    name = check.string(head["name"], "study.name")
    if not name.strip():
        raise check.fail("study.name", name, "must not be empty")
    description = check.string(head.get("description", ""), "study.description")
    seed = None
    if "seed" in head:
        seed = check.integer(head["seed"], "study.seed", 0, "must be an integer >= 0")
    chunk_size = check.integer(head.get("chunk_size", DEFAULT_CHUNK_SIZE), "study.chunk_size", 1)
    outputs = _outputs(check, head.get("outputs", list(DEFAULT_OUTPUTS)))
    force = check.boolean(head.get("force", False), "study.force")

    design_table = check.table(data, "design", "design", required=True)
    if "kind" not in design_table:
        raise check.fail_missing("design.kind", f"allowed kinds: {', '.join(KINDS)}")
    kind = KINDS[check.string(design_table["kind"], "design.kind", tuple(KINDS), "design kind")]
    if kind.random and seed is None:
        raise check.fail_missing(
            "study.seed",
            f"a {kind.name} design is random; give an integer >= 0 so that it can be reproduced",
        )
    check.check_keys(design_table, "design", kind.design_keys, f" for a {kind.name} design")
    design = kind.parse_design(check, design_table)
    solver = _solver(check, check.table(data, "solver", "solver"))
    heave = solver.get("heave", "regular")
    kind.check_heave(check, heave, seed)
    _check_heave_factors(check, heave, data)
    fixed = check.fixed_table(check.table(data, "fixed", "fixed"), "fixed")
    tables = StudyTables(data, design_table, solver, fixed, seed)
    parts = kind.parse_factors(check, tables, design)

    analysis_table = check.table(data, "analysis", "analysis")
    check.check_keys(analysis_table, "analysis", kind.analysis_keys, f" for a {kind.name} design")
    analysis = kind.parse_analysis(check, analysis_table, tables, parts.design)
    regional = (
        {} if kind.parse_regional is None else kind.parse_regional(check, analysis_table, tables)
    )
    varied = set(kind.varied_factors(parts, seed))
    return Study(
        name=name,
        kind=kind.name,
        description=description,
        seed=seed,
        chunk_size=chunk_size,
        outputs=outputs,
        solver=_pairs(solver),
        design=_pairs(parts.design),
        sweeps=parts.sweeps,
        grid=parts.grid,
        ranges=parts.ranges,
        distributions=parts.distributions,
        heave_bound=parts.heave_bound,
        fixed=tuple(fixed.items()),
        analysis=_pairs(analysis),
        regional=_pairs(regional),
        varied_factors=tuple(name for name in FACTORS if name in varied),
        force=force,
        source=check.source,
        text=text,
    )


def _check_heave_factors(check: Checker, heave: str, data: Mapping[str, Any]) -> None:
    """Every factor named in [factors], [fixed] and [[sweeps]] belongs to the heave mode
    (seastate-spec §4.2, §7.1)."""
    allowed = factor_names(heave)
    tables = [("fixed", data.get("fixed")), ("factors", data.get("factors"))]
    tables += [
        (f"sweeps[{i}]", {k: v for k, v in sweep.items() if k not in ("name", "fixed")})
        for i, sweep in enumerate(data.get("sweeps") or [], start=1)
        if isinstance(sweep, dict)
    ]
    for path, table in tables:
        for key, value in (table or {}).items() if isinstance(table, dict) else ():
            name = FACTOR_KEYS.get(key, (key,))[0]
            if name in FACTORS and name not in allowed:
                raise check.fail(
                    f"{path}.{key}",
                    value,
                    f"heave = {heave!r} does not use "
                    f"this factor; its factors: {', '.join(allowed)}",
                )


def _outputs(check: Checker, value: Any) -> tuple[str, ...]:
    key = "study.outputs"
    if not isinstance(value, list) or not value:
        raise check.fail(
            key,
            value,
            f"expected a non-empty array of metric names; allowed: {', '.join(METRICS)}",
        )
    for i, item in enumerate(value):
        check.string(item, f"{key}[{i}]", METRICS, "metric")
    if len(set(value)) != len(value):
        raise check.fail(key, value, "metric names must be distinct")
    return tuple(value)


def _solver(check: Checker, table: Mapping[str, Any]) -> dict[str, Any]:
    """The ``[solver]`` table: TOML types checked here, values by the solver's own rules
    (:class:`~recoil_uq.model.options.SolverOptions`), so a study fails before any work
    exactly where ``simulate`` would."""
    check.check_keys(table, "solver", tuple(OPTION_RULES))
    options: dict[str, Any] = {}
    for key, value in table.items():
        path, rule = f"solver.{key}", OPTION_RULES[key]
        if rule.kind == "rao" and isinstance(value, dict) and set(value) == {"file"}:
            options[key] = _rao_file(check, value["file"], f"{path}.file")
        else:
            options[key] = check.option_value(key, value, path)
    try:
        checked = SolverOptions.from_mapping(options)
    except OptionError as error:
        raise check.fail(
            f"solver.{error.option}", table[error.option], f"allowed: {error.allowed}"
        ) from None
    # tables stay as the file gives them (JSON-able provenance); simulate reads them
    return {
        key: value if OPTION_RULES[key].kind in ("rao", "spectrum") else getattr(checked, key)
        for key, value in options.items()
    }


def _rao_file(check: Checker, value: Any, key: str) -> dict[str, list[float]]:
    """An RAO CSV (seastate-spec §4.5), relative to the study file, as its columns."""
    name = check.string(value, key)
    base = Path(check.source).parent if check.source != "<string>" else Path.cwd()
    path = Path(name) if Path(name).is_absolute() else base / name
    try:
        rao = read_rao_csv(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise check.fail(key, value, f"cannot read the RAO table ({error})") from None
    except ModelError as error:
        raise check.fail(key, value, str(error)) from None
    return {
        "frequency_rad_s": rao.frequency.tolist(),
        "amplitude": rao.amplitude.tolist(),
        "phase_rad": rao.phase.tolist(),
    }
