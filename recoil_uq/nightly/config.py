"""The nightly configuration: :func:`load_config` reads and checks it, and every study it
names with its overrides merged in.

A nightly configuration (TOML, ``studies/nightly.toml``) lists the studies to run (each a
study file, optionally with small overrides of its tables, e.g. a smaller Sobol' ``n``) and
the drift tolerances::

    [nightly]
    description = "..."          # optional
    n_jobs = 2                   # worker processes for each study (default 1)

    [drift]                      # tolerances (defaults: nightly.drift.DEFAULT_TOLERANCES)
    clearance = 0.005            # m: clearances (base case, extremes, mean, quantiles)
    time = 0.05                  # s: times of the extremes
    probability = 0.01           # P(collision), absolute
    index = 0.02                 # Sobol' S1 / ST, absolute
    effect = 0.02                # Morris mu*, relative to the largest mu* of the output
    ranking = 3                  # the order of the top N factors must not change
    failed = 0                   # allowed growth of the number of failed runs

    [[studies]]
    name = "sobol"               # unique; the folder of the study in each night
    file = "sobol.toml"          # relative to the configuration file
    [studies.design]             # optional overrides of the study file's tables:
    n = 256                      # study (seed, chunk_size, outputs), solver, design,
                                 # fixed, factors (a factor's whole entry, e.g. a
                                 # coarser grid), analysis

A study with overrides is run from the study text with the overrides merged in and written
back as TOML by ``tomli_w`` (comments are lost); the text that ran is the ``study.toml`` of
the night and in the provenance.
"""

from __future__ import annotations

import copy
import json
import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

from recoil_uq.errors import NightlyError
from recoil_uq.nightly.drift import DEFAULT_TOLERANCES
from recoil_uq.study import store
from recoil_uq.study.parser import parse_study
from recoil_uq.study.study_file import StudyError

__all__ = ["load_config", "apply_overrides", "NightlyConfig", "NightlyStudy"]

#: The tables of a study file that a nightly entry may override, with the keys allowed
#: (None: any key).
_OVERRIDABLE = {
    "study": ("seed", "chunk_size", "outputs", "description"),
    "solver": None,
    "design": None,
    "fixed": None,
    "factors": None,
    "analysis": None,
}


@dataclass(frozen=True)
class NightlyStudy:
    """One study of the nightly set: its name, file and the overrides of its tables."""

    name: str
    file: Path
    overrides: Mapping[str, Mapping[str, Any]]
    text: str  # the study text that runs (overrides merged in)


@dataclass(frozen=True)
class NightlyConfig:
    """A checked nightly configuration: its file and text, the tolerances and the studies."""

    source: Path
    text: str
    description: str
    n_jobs: int
    tolerances: Mapping[str, float]
    studies: tuple[NightlyStudy, ...]


def load_config(path: str | os.PathLike[str]) -> NightlyConfig:
    """Read and check a nightly configuration, and every study it names (with its
    overrides); raises :class:`NightlyError` or :class:`~recoil_uq.errors.StudyError`."""
    path = Path(path)
    try:
        text = store.read_text(path)
    except FileNotFoundError:
        raise NightlyError(f"{path}: no such nightly configuration file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise NightlyError(f"{path}: cannot read the nightly configuration ({error})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise NightlyError(f"{path}: not valid TOML: {error}") from None

    def fail(key: str, value: Any, problem: str) -> NightlyError:
        return NightlyError(f"{path}: {key} = {value!r}: {problem}")

    for key, value in data.items():
        if key not in ("nightly", "drift", "studies"):
            raise fail(key, value, "unknown key; allowed keys: nightly, drift, studies")
    nightly = data.get("nightly", {})
    if not isinstance(nightly, dict):
        raise fail("nightly", nightly, "expected a table")
    for key, value in nightly.items():
        if key not in ("description", "n_jobs"):
            raise fail(f"nightly.{key}", value, "unknown key; allowed keys: description, n_jobs")
    description = nightly.get("description", "")
    if not isinstance(description, str):
        raise fail("nightly.description", description, "expected a string")
    n_jobs = nightly.get("n_jobs", 1)
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs == 0:
        raise fail("nightly.n_jobs", n_jobs, "expected a non-zero integer (1 serial, -1 all cores)")

    drift = data.get("drift", {})
    if not isinstance(drift, dict):
        raise fail("drift", drift, "expected a table")
    tolerances = dict(DEFAULT_TOLERANCES)
    for key, value in drift.items():
        if key not in DEFAULT_TOLERANCES:
            raise fail(
                f"drift.{key}",
                value,
                f"unknown tolerance; allowed: {', '.join(DEFAULT_TOLERANCES)}",
            )
        integer = key in ("ranking", "failed")
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or (integer and not isinstance(value, int))
            or not math.isfinite(value)
            or value < (1 if key == "ranking" else 0)
        ):
            raise fail(
                f"drift.{key}",
                value,
                "expected an integer >= 1"
                if key == "ranking"
                else "expected an integer >= 0"
                if integer
                else "expected a number >= 0",
            )
        tolerances[key] = value

    entries = data.get("studies")
    if not isinstance(entries, list) or not entries:
        raise NightlyError(f"{path}: studies is missing: give at least one [[studies]] table")
    studies: list[NightlyStudy] = []
    for number, entry in enumerate(entries, start=1):
        where = f"studies[{number}]"
        if not isinstance(entry, dict):
            raise fail(where, entry, "expected a table")
        allowed = ("name", "file", *_OVERRIDABLE)
        for key, value in entry.items():
            if key not in allowed:
                raise fail(
                    f"{where}.{key}", value, f"unknown key; allowed keys: {', '.join(allowed)}"
                )
        name, file = entry.get("name"), entry.get("file")
        if (
            not isinstance(name, str)
            or not name
            or any(c in name for c in "/\\")
            or name.startswith(".")
        ):
            raise fail(f"{where}.name", name, "expected a non-empty folder name (no '/')")
        if name in {s.name for s in studies}:
            raise fail(f"{where}.name", name, "two studies have this name")
        if not isinstance(file, str) or not file:
            raise fail(
                f"{where}.file",
                file,
                "expected the path of a study file, relative to the configuration file",
            )
        study_path = path.parent / file
        overrides = {}
        for table, keys in _OVERRIDABLE.items():
            if table not in entry:
                continue
            if not isinstance(entry[table], dict):
                raise fail(f"{where}.{table}", entry[table], "expected a table of overrides")
            for key in entry[table]:
                if keys is not None and key not in keys:
                    raise fail(
                        f"{where}.{table}.{key}",
                        entry[table][key],
                        f"cannot be overridden; allowed: {', '.join(keys)}",
                    )
            overrides[table] = dict(entry[table])
        try:
            base_text = store.read_text(study_path)
        except OSError:
            raise fail(f"{where}.file", file, f"no such study file ({study_path})") from None
        except UnicodeDecodeError as error:
            raise fail(
                f"{where}.file", file, f"not a UTF-8 text file ({study_path}: {error.reason})"
            ) from None
        study_text = apply_overrides(base_text, overrides, study_path) if overrides else base_text
        source = f"{study_path}" + (
            f" (with the overrides of {path}: {where})" if overrides else ""
        )
        parse_study(study_text, source=source)  # StudyError names the file and key
        studies.append(NightlyStudy(name, study_path, overrides, study_text))
    return NightlyConfig(path, text, description, int(n_jobs), tolerances, tuple(studies))


def apply_overrides(text: str, overrides: Mapping[str, Mapping[str, Any]], source: Path) -> str:
    """The study ``text`` with ``overrides`` (table -> key -> value) merged into its tables,
    as TOML text headed by a comment naming ``source`` and the overrides.

    Raises
    ------
    StudyError
        ``text`` is not valid TOML, or an overridden name is not a table in it.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise StudyError(f"{source}: not valid TOML: {error}") from None
    merged = copy.deepcopy(data)
    for table, values in overrides.items():
        target = merged.setdefault(table, {})
        if not isinstance(target, dict):
            raise StudyError(f"{source}: {table}: not a table, cannot override it")
        target.update(copy.deepcopy(dict(values)))
    header = f"# {source.name} with the nightly overrides {json.dumps(overrides, sort_keys=True)}\n"
    return header + tomli_w.dumps(merged)
