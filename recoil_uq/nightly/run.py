"""Nightly runs: a set of studies run every night, their reports, and drift flags.

A nightly configuration (TOML, ``studies/nightly.toml``) lists the studies to run (each a
study file, optionally with small overrides of its tables, e.g. a smaller Sobol' ``n``) and
the drift tolerances. :func:`run_nightly` runs every study into
``OUT/YYYY-MM-DD/<study>/`` (``results.nc``, ``indices.nc``, ``study.toml``, ``report.html``),
extracts the *key figures* of each (base-case clearances, extremes, P(collision), the
sensitivity rankings, ...), compares them with the previous night in ``OUT/history.json``
and rewrites ``OUT/index.html``: the history of the nights, their key figures, and a
**drift flag** wherever a night differs from the previous one by more than the declared
tolerances (a changed ranking, a moved metric, more failed runs, a study that failed).

Configuration::

    [nightly]
    description = "..."          # optional
    n_jobs = 2                   # worker processes for each study (default 1)

    [drift]                      # tolerances (defaults in DEFAULT_TOLERANCES)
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
                                 # fixed, analysis

A study with overrides is run from the study text with the overrides merged in (comments
are lost); the text that ran is the ``study.toml`` of the night and in the provenance.

Sobol' indices carry their confidence intervals (half-widths ``c``) into the history, and
a change is drift only where the intervals say it is real: an S1 or ST that moved by
|Δ| drifts when |Δ| > ``index`` *and* |Δ| > sqrt(c_before² + c_now²) (the half-width, at
the same level, of the difference of two independent estimates); so a change inside both
intervals (|Δ| <= min(c_before, c_now)) is never drift. A changed ST ranking drifts only
when two factors that swapped places are told apart by their intervals in one of the two
nights (|ST_a - ST_b| > sqrt(c_a² + c_b²)). Figures without intervals (history written
before) are compared by their tolerance alone.
"""

from __future__ import annotations

import copy
import json
import math
import os
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from datetime import date as Date, datetime, timezone
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import xarray as xr

from recoil_uq.study import store
from recoil_uq.model.factors import FACTOR_NAMES, base_values
from recoil_uq.study.study_file import StudyError, parse_study
from recoil_uq.study.pipeline import STUDY_FILE, run_study
from recoil_uq.report.html import write_report
from recoil_uq._version import __version__
from recoil_uq.study.pipeline import CHUNK_DIR
from recoil_uq.nightly.index import render_index
from recoil_uq.errors import NightlyError

__all__ = ["run_nightly", "load_config", "NightlyConfig", "NightlyStudy", "NightlyResult",
           "NightlyError", "key_figures", "compare_figures", "DEFAULT_TOLERANCES",
           "HISTORY_FILE", "INDEX_FILE", "update_index"]

HISTORY_FILE = "history.json"
INDEX_FILE = "index.html"
HISTORY_FORMAT = 1

#: Drift tolerances when the configuration does not set them (see the module docstring).
DEFAULT_TOLERANCES: dict[str, float] = {
    "clearance": 0.005, "time": 0.05, "probability": 0.01, "index": 0.02, "effect": 0.02,
    "ranking": 3, "failed": 0,
}
_OVERRIDABLE = {"study": ("seed", "chunk_size", "outputs", "description"),
                "solver": None, "design": None, "fixed": None, "analysis": None}


@dataclass(frozen=True)
class NightlyStudy:
    """One study of the nightly set: its name, file and the overrides of its tables."""

    name: str
    file: Path
    overrides: Mapping[str, Mapping[str, Any]]
    text: str  # the study text that runs (overrides merged in)


@dataclass(frozen=True)
class NightlyConfig:
    source: Path
    text: str
    description: str
    n_jobs: int
    tolerances: Mapping[str, float]
    studies: tuple[NightlyStudy, ...]


@dataclass
class NightlyResult:
    """What :func:`run_nightly` did."""

    date: str
    night_dir: Path
    index_path: Path
    history_path: Path
    entry: dict[str, Any]
    drift: list[dict[str, Any]] = field(default_factory=list)

    @property
    def drifted(self) -> bool:
        return bool(self.drift)


# --- configuration ----------------------------------------------------------------------

def load_config(path: "str | os.PathLike[str]") -> NightlyConfig:
    """Read and check a nightly configuration, and every study it names (with its
    overrides); raises :class:`NightlyError` or :class:`~recoil_uq.study.StudyError`."""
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
        raise fail("nightly.n_jobs", n_jobs, "expected a non-zero integer (1 serial, -1 all "
                                             "cores)")

    drift = data.get("drift", {})
    if not isinstance(drift, dict):
        raise fail("drift", drift, "expected a table")
    tolerances = dict(DEFAULT_TOLERANCES)
    for key, value in drift.items():
        if key not in DEFAULT_TOLERANCES:
            raise fail(f"drift.{key}", value,
                       f"unknown tolerance; allowed: {', '.join(DEFAULT_TOLERANCES)}")
        integer = key in ("ranking", "failed")
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or (integer and not isinstance(value, int)) or not math.isfinite(value)
                or value < (1 if key == "ranking" else 0)):
            raise fail(f"drift.{key}", value,
                       "expected an integer >= 1" if key == "ranking" else
                       "expected an integer >= 0" if integer else "expected a number >= 0")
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
                raise fail(f"{where}.{key}", value,
                           f"unknown key; allowed keys: {', '.join(allowed)}")
        name, file = entry.get("name"), entry.get("file")
        if not isinstance(name, str) or not name or any(c in name for c in "/\\") \
                or name.startswith("."):
            raise fail(f"{where}.name", name, "expected a non-empty folder name (no '/')")
        if name in {s.name for s in studies}:
            raise fail(f"{where}.name", name, "two studies have this name")
        if not isinstance(file, str) or not file:
            raise fail(f"{where}.file", file, "expected the path of a study file, relative "
                                              "to the configuration file")
        study_path = (path.parent / file)
        overrides = {}
        for table, keys in _OVERRIDABLE.items():
            if table not in entry:
                continue
            if not isinstance(entry[table], dict):
                raise fail(f"{where}.{table}", entry[table], "expected a table of overrides")
            for key in entry[table]:
                if keys is not None and key not in keys:
                    raise fail(f"{where}.{table}.{key}", entry[table][key],
                               f"cannot be overridden; allowed: {', '.join(keys)}")
            overrides[table] = dict(entry[table])
        try:
            base_text = store.read_text(study_path)
        except OSError:
            raise fail(f"{where}.file", file, f"no such study file ({study_path})") from None
        study_text = _with_overrides(base_text, overrides, study_path) if overrides \
            else base_text
        source = f"{study_path}" + (f" (with the overrides of {path}: {where})"
                                    if overrides else "")
        parse_study(study_text, source=source)  # StudyError names the file and key
        studies.append(NightlyStudy(name, study_path, overrides, study_text))
    return NightlyConfig(path, text, description, int(n_jobs), tolerances, tuple(studies))


def _with_overrides(text: str, overrides: Mapping[str, Mapping[str, Any]], source: Path) -> str:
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
    header = (f"# {source.name} with the nightly overrides "
              f"{json.dumps(overrides, sort_keys=True)}\n")
    return header + _toml(merged)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def _toml_key(key: str) -> str:
    bare = key and all(c.isalnum() or c in "-_" for c in key) and key.isascii()
    return key if bare else json.dumps(key)


def _toml(data: Mapping[str, Any]) -> str:
    """TOML text of a study (tables of scalars, lists and inline tables; arrays of tables)."""
    lines: list[str] = []
    for key, value in data.items():
        if isinstance(value, dict):
            lines.append(f"\n[{_toml_key(key)}]")
            for name, item in value.items():
                lines.append(f"{_toml_key(name)} = {_toml_value(item)}")
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for item in value:
                lines.append(f"\n[[{_toml_key(key)}]]")
                for name, entry in item.items():
                    lines.append(f"{_toml_key(name)} = {_toml_value(entry)}")
        else:
            lines.insert(0, f"{_toml_key(key)} = {_toml_value(value)}")
    return "\n".join(lines).lstrip("\n") + "\n"


# --- key figures ------------------------------------------------------------------------

def _number(value: Any) -> "float | None":
    value = float(value)
    return value if math.isfinite(value) else None


def _figure(label: str, value: Any, unit: str, tolerance: str, *, headline: bool = False,
            **extra: Any) -> dict[str, Any]:
    """A key figure; ``extra`` adds fields (``conf``: half-width of the value's interval,
    ``intervals``: factor -> [ST, half-width] of a Sobol' ranking)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, (bool, np.bool_)):
        value = bool(value)
    elif isinstance(value, (int, np.integer)):
        value = int(value)
    elif isinstance(value, (float, np.floating)):
        value = float(value) if math.isfinite(float(value)) else None
    return {"label": label, "value": value, "unit": unit, "tolerance": tolerance,
            "headline": headline, **extra}


def _base_run(results: xr.Dataset) -> "int | None":
    base = base_values()
    keep = np.ones(results.sizes["sample"], dtype=bool)
    for name in FACTOR_NAMES:
        if name not in results.variables:
            return None
        keep &= np.isclose(np.asarray(results[name].values, dtype=float), base[name],
                           rtol=1e-9, atol=1e-12)
    if "status" in results.variables:
        keep &= np.asarray(results["status"].values).astype(str) == "ok"
    hits = np.flatnonzero(keep)
    return int(hits[0]) if hits.size else None


def _ranking(values: np.ndarray, factors: list[str]) -> list[str]:
    order = sorted(range(len(factors)),
                   key=lambda i: (-values[i] if np.isfinite(values[i]) else math.inf, i))
    return [factors[i] for i in order]


def _headline_output(outputs: list[str]) -> "str | None":
    for name in ("min_clearance", "max_clearance"):
        if name in outputs:
            return name
    return outputs[0] if outputs else None


def key_figures(results: xr.Dataset, indices: xr.Dataset) -> dict[str, dict[str, Any]]:
    """The figures of one study that the nightly history tracks, by key.

    Each is ``{"label", "value", "unit", "tolerance", "headline"}``: ``tolerance`` names the
    drift tolerance that applies (:data:`DEFAULT_TOLERANCES`), ``headline`` marks the few
    shown in the overview of ``index.html``; a ranking's value is the list of factors (or
    groups) from the most to the least influential.
    """
    figures: dict[str, dict[str, Any]] = {}
    n = results.sizes["sample"]
    status = (np.asarray(results["status"].values).astype(str) if "status" in results
              else np.full(n, "ok"))
    ok = status == "ok"
    figures["n_runs"] = _figure("runs", n, "", "runs")
    figures["n_failed"] = _figure("failed runs", int((~ok).sum()), "", "failed")
    kind = str(indices.attrs.get("kind", results.attrs.get("design_kind", "")))

    base = _base_run(results)
    if base is not None:
        for name, label in (("max_clearance", "base case: max clearance"),
                            ("time_of_max_clearance", "base case: time of max clearance"),
                            ("min_clearance", "base case: min clearance"),
                            ("time_of_min_clearance", "base case: time of min clearance")):
            if name in results.data_vars:
                figures[f"base.{name}"] = _figure(
                    label, results[name].values[base], "s" if "time" in name else "m",
                    "time" if "time" in name else "clearance",
                    headline=kind == "sweep" and name in ("max_clearance", "min_clearance"))
    if kind in ("sweep", "grid") and ok.any():
        for name, label, pick in (("max_clearance", "largest max clearance", np.nanmax),
                                  ("min_clearance", "lowest min clearance", np.nanmin)):
            if name in results.data_vars:
                values = np.asarray(results[name].values, dtype=float)[ok]
                figures[f"extreme.{name}"] = _figure(
                    label, pick(values), "m", "clearance",
                    headline=kind == "grid" and name == "min_clearance")
        if "collision" in results.data_vars:
            share = float(np.mean(np.asarray(results["collision"].values, dtype=bool)[ok]))
            figures["collision_share"] = _figure("share of runs that collide", share, "",
                                                 "probability")

    outputs = [str(o) for o in indices["output"].values] if "output" in indices.coords else []
    headline = _headline_output(outputs)
    if kind in ("morris", "sobol"):
        factors = [str(f) for f in indices["factor"].values]
        measure, label, tolerance = (("mu_star", "mu*", "effect") if kind == "morris"
                                     else ("ST", "ST", "index"))
        for output in outputs:
            values = np.asarray(indices[measure].sel(output=output).values, dtype=float)
            confs = {name: (np.asarray(indices[f"{name}_conf"].sel(output=output).values,
                                       dtype=float) if kind == "sobol" else None)
                     for name in ("S1", "ST")}
            ranked = {}
            if kind == "sobol":
                ranked["intervals"] = {f: [_number(v), _number(c)]
                                       for f, v, c in zip(factors, values, confs["ST"])}
            figures[f"ranking.{measure}.{output}"] = _figure(
                f"ranking by {label} of {output}", _ranking(values, factors), "", "ranking",
                headline=output == headline, **ranked)
            scale = (float(np.nanmax(np.abs(values))) if kind == "morris"
                     and np.isfinite(values).any() else 1.0)
            for j, (factor, value) in enumerate(zip(factors, values)):
                extra = {"conf": _number(confs["ST"][j])} if kind == "sobol" else {}
                figures[f"{measure}.{output}.{factor}"] = _figure(
                    f"{label} of {output}: {factor}",
                    value / scale if scale > 0 else value,
                    "of the largest" if kind == "morris" else "", tolerance, **extra)
            if kind == "sobol":
                first = np.asarray(indices["S1"].sel(output=output).values, dtype=float)
                for j, (factor, value) in enumerate(zip(factors, first)):
                    figures[f"S1.{output}.{factor}"] = _figure(
                        f"S1 of {output}: {factor}", value, "", "index",
                        conf=_number(confs["S1"][j]))
    if kind in ("monte_carlo", "latin_hypercube"):
        if "collision_probability" in indices:
            figures["collision_probability"] = _figure(
                "P(collision)", indices["collision_probability"].values, "", "probability",
                headline=True)
        quantiles = indices["quantile"].values if "quantile" in indices.coords else []
        for output in outputs:
            unit = str(results[output].attrs.get("units", "")) if output in results else ""
            tolerance = "time" if unit == "s" else "clearance" if unit == "m" else "probability"
            if unit not in ("m", "s"):
                continue  # e.g. velocities: no declared tolerance
            figures[f"mean.{output}"] = _figure(f"mean {output}",
                                                indices["mean"].sel(output=output).values,
                                                unit, tolerance)
            for q in quantiles:
                if float(q) in (0.05, 0.95):
                    figures[f"quantile_{float(q):g}.{output}"] = _figure(
                        f"{float(q):.0%} quantile of {output}",
                        indices["quantiles"].sel(output=output, quantile=q).values,
                        unit, tolerance)
    return figures


def compare_figures(previous: Mapping[str, Mapping[str, Any]],
                    current: Mapping[str, Mapping[str, Any]],
                    tolerances: Mapping[str, float]) -> list[dict[str, Any]]:
    """The drift flags between two nights' key figures of one study: every figure of both
    whose change exceeds its tolerance (a ranking whose top ``tolerances["ranking"]``
    entries changed order, a number that moved by more than its tolerance or became
    missing, more failed runs than allowed)."""
    flags = []
    for key, now in current.items():
        if key not in previous:
            continue
        before = previous[key]
        kind = now.get("tolerance", "")
        old, new = before.get("value"), now.get("value")
        message = None
        if kind == "ranking":
            top = int(tolerances.get("ranking", DEFAULT_TOLERANCES["ranking"]))
            if list(old or [])[:top] != list(new or [])[:top] and _real_reorder(
                    list(old or []), list(new or []), top, before.get("intervals"),
                    now.get("intervals")):
                message = (f"top {top} changed: {', '.join(list(old or [])[:top])} → "
                           f"{', '.join(list(new or [])[:top])}")
        elif kind == "runs":
            if old != new:
                message = f"{old} → {new} runs"
        elif kind == "failed":
            allowed = tolerances.get("failed", 0)
            if (new or 0) - (old or 0) > allowed:
                message = f"{old} → {new} failed runs (allowed growth {allowed})"
        elif old is None or new is None:
            if old != new:
                message = f"{_show(old)} → {_show(new)}: a value became undefined"
        else:
            allowed = float(tolerances.get(kind, 0.0))
            change = abs(float(new) - float(old))
            noise = _interval_of_difference(before.get("conf"), now.get("conf"))
            if change > allowed and (noise is None or change > noise):
                unit = now.get("unit", "")
                beyond = "" if noise is None else f", beyond the intervals ±{noise:.4g}"
                message = (f"{_show(old)} → {_show(new)} {unit} (change "
                           f"{float(new) - float(old):+.4g}, tolerance {allowed:g}{beyond})"
                           ).replace("  ", " ")
        if message:
            flags.append({"figure": key, "label": now.get("label", key), "previous": old,
                          "current": new, "tolerance": kind, "message": message})
    return flags


def _interval_of_difference(before: "float | None", now: "float | None") -> "float | None":
    """Half-width of the interval of the difference of two independent estimates with
    half-widths ``before`` and ``now`` (same level): sqrt(before² + now²); None if either is
    unknown."""
    if before is None or now is None:
        return None
    return math.hypot(float(before), float(now))


def _real_reorder(old: list[str], new: list[str], top: int,
                  before: "Mapping[str, Any] | None", now: "Mapping[str, Any] | None") -> bool:
    """Whether a change of the top-``top`` order is real: some pair of factors that swapped
    places (one of them in a top ``top``) is told apart by its ST intervals in one of the two
    nights. Without intervals every change is real."""
    if not before or not now:
        return True
    for a in old:
        for b in old:
            if old.index(a) >= old.index(b) or a not in new or b not in new:
                continue
            if new.index(a) < new.index(b) or min(old.index(a), new.index(b)) >= top:
                continue  # same order, or a swap below the top
            for intervals in (before, now):
                (va, ca), (vb, cb) = (intervals.get(f, (None, None)) for f in (a, b))
                if None in (va, ca, vb, cb) or abs(va - vb) > math.hypot(ca, cb):
                    return True
    return False


def _show(value: Any) -> str:
    if value is None:
        return "undefined"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


# --- running ----------------------------------------------------------------------------

def _night(date: "str | Date | datetime | None") -> str:
    if date is None:
        return datetime.now(timezone.utc).date().isoformat()
    if isinstance(date, datetime):
        return date.date().isoformat()
    if isinstance(date, Date):
        return date.isoformat()
    try:
        return Date.fromisoformat(str(date)).isoformat()
    except ValueError:
        raise NightlyError(f"date = {date!r}: expected YYYY-MM-DD") from None


def load_history(out_root: "str | os.PathLike[str]") -> dict[str, Any]:
    """The nightly history in ``out_root/history.json`` (empty when there is none)."""
    path = Path(out_root) / HISTORY_FILE
    if not path.is_file():
        return {"format": HISTORY_FORMAT, "nights": []}
    try:
        history = json.loads(store.read_text(path))
    except (OSError, ValueError) as error:
        raise NightlyError(f"{path}: cannot read the nightly history ({error}); move it "
                           "away to start a new history") from None
    if not isinstance(history, dict) or not isinstance(history.get("nights"), list):
        raise NightlyError(f"{path}: not a nightly history file (no 'nights' list)")
    return history


def run_nightly(config: "str | os.PathLike[str] | NightlyConfig",
                out_root: "str | os.PathLike[str]", date: "str | Date | None" = None, *,
                n_jobs: "int | None" = None, progress: bool = False) -> NightlyResult:
    """Run the nightly studies of ``config`` for the night ``date`` (default: today, UTC).

    Writes ``out_root/DATE/<study>/`` (results, indices, the study that ran and its
    ``report.html``) for every study, updates ``out_root/history.json`` (the entry of
    ``date`` is replaced when it exists) and rewrites ``out_root/index.html``. A study that
    fails while running is recorded (with its error) and flagged as drift; the others still
    run. Everything that can be checked (the configuration, every study file with its
    overrides, the history file) is checked before any study runs.

    Returns
    -------
    NightlyResult
        ``drift`` holds the drift flags against the previous night (the latest earlier date
        in the history); empty when there was none or nothing moved.
    """

    if not isinstance(config, NightlyConfig):
        config = load_config(config)
    night = _night(date)
    out_root = Path(out_root)
    history = load_history(out_root)  # checked before any work
    jobs = config.n_jobs if n_jobs is None else n_jobs
    night_dir = store.ensure_directory(out_root / night)
    started = time.monotonic()
    entry: dict[str, Any] = {
        "date": night, "started": store.utc_timestamp(), "recoil_uq_version": __version__,
        "config": str(config.source), "config_sha256": store.sha256_text(config.text),
        "description": config.description, "tolerances": dict(config.tolerances),
        "studies": {},
    }
    for study in config.studies:
        out_dir = store.ensure_directory(night_dir / study.name)
        # the study file itself, or (with overrides) the merged text, written where
        # run_study keeps its copy of the study
        study_file = (store.save_text(study.text, out_dir / STUDY_FILE) if study.overrides
                      else study.file)
        record: dict[str, Any] = {"dir": f"{night}/{study.name}", "file": str(study.file),
                                  "overrides": json.loads(json.dumps(study.overrides)),
                                  "study_sha256": store.sha256_text(study.text)}
        clock = time.monotonic()
        try:
            result = run_study(study_file, out_dir, n_jobs=jobs, fresh=True, progress=progress)
            record["report"] = f"{night}/{study.name}/" + write_report(out_dir).name
            if (out_dir / "reproduction.html").is_file():
                record["reproduction"] = f"{night}/{study.name}/reproduction.html"
            record["kind"] = str(result.results.attrs.get("design_kind", ""))
            record["figures"] = key_figures(result.results, result.indices)
            record["status"] = "ok"
            _remove_chunks(out_dir)
        except Exception as error:  # a nightly goes on with the other studies
            record["status"] = f"failed: {type(error).__name__}: {error}"
            record["traceback"] = traceback.format_exc(limit=8)
            record["figures"] = {}
        record["elapsed_s"] = round(time.monotonic() - clock, 2)
        entry["studies"][study.name] = record
    entry["elapsed_s"] = round(time.monotonic() - started, 2)
    entry["finished"] = store.utc_timestamp()

    nights = [n for n in history["nights"] if n.get("date") != night]
    earlier = sorted((n for n in nights if str(n.get("date", "")) < night),
                     key=lambda n: n["date"])
    previous = earlier[-1] if earlier else None
    drift, notes = _drift(previous, entry, config.tolerances)
    entry["compared_with"] = previous["date"] if previous else None
    entry["drift"] = drift
    entry["notes"] = notes
    nights.append(entry)
    nights.sort(key=lambda n: n["date"])
    history = {"format": HISTORY_FORMAT, "nights": nights}
    history_path = store.save_text(json.dumps(history, indent=1, sort_keys=True) + "\n",
                                   out_root / HISTORY_FILE)
    index_path = update_index(out_root, history)
    return NightlyResult(night, night_dir, index_path, history_path, entry, drift)


def _drift(previous: "Mapping[str, Any] | None", entry: Mapping[str, Any],
           tolerances: Mapping[str, float]) -> tuple[list[dict[str, Any]], list[str]]:
    flags: list[dict[str, Any]] = []
    notes: list[str] = []
    for name, record in entry["studies"].items():
        if record["status"] != "ok":
            flags.append({"study": name, "figure": "status", "label": "study",
                          "previous": None, "current": record["status"], "tolerance": "",
                          "message": f"the study did not finish: {record['status']}"})
            continue
        if previous is None:
            continue
        before = previous.get("studies", {}).get(name)
        if before is None:
            notes.append(f"{name}: new in this night, nothing to compare with")
            continue
        if before.get("study_sha256") != record["study_sha256"]:
            notes.append(f"{name}: the study text differs from {previous['date']}")
        for flag in compare_figures(before.get("figures", {}), record["figures"], tolerances):
            flags.append({"study": name, **flag})
    if previous is not None and previous.get("recoil_uq_version") != entry["recoil_uq_version"]:
        notes.append(f"recoil_uq {previous.get('recoil_uq_version')} → "
                     f"{entry['recoil_uq_version']}")
    return flags, notes


def _remove_chunks(out_dir: Path) -> None:
    """The chunk files duplicate results.nc once a night's study has finished."""

    chunk_dir = out_dir / CHUNK_DIR
    store.remove_files(store.list_files(chunk_dir, "*"))
    try:
        chunk_dir.rmdir()
    except OSError:
        pass


def update_index(out_root: "str | os.PathLike[str]",
                 history: "Mapping[str, Any] | None" = None) -> Path:
    """Rewrite ``out_root/index.html`` from the history (read from ``out_root`` unless
    given); return its path."""

    out_root = Path(out_root)
    if history is None:
        history = load_history(out_root)
    return store.save_text(render_index(history), out_root / INDEX_FILE)
