"""HTML reports of stored studies, and the index page of the nightly runs.

:func:`write_report` turns the output directory of a study (``results.nc`` and
``indices.nc`` written by :func:`recoil_uq.pipeline.run_study`) into ``OUT/report.html``:
one self-contained file (figures embedded as base64 PNG, CSS and a few lines of JavaScript
inline, no network resource) with the study's summary and provenance, the figures and
(sortable) tables that fit its design kind, and the failed runs. For a study holding the
runs of the paper's Section 4.4 (``studies/section_4_4.toml``) the report has a reproduction
section, also written on its own as ``OUT/reproduction.html``: every published number and
claim of Wang & Gao (2019) beside ours (:mod:`recoil_uq.reproduction`).

:func:`render_index` renders the nightly history (:mod:`recoil_uq.nightly`) as HTML.

The pages are Jinja2 templates in ``recoil_uq/report/templates``. Figures are drawn by
:mod:`recoil_uq.report.figures` from data prepared by :mod:`recoil_uq.curves`,
:mod:`recoil_uq.analysis` and :mod:`recoil_uq.reproduction`; nothing is computed here that
the engine does not store, except re-solving a sweep's runs with their time series for the
families of clearance curves (checked against the stored metrics).
"""

from __future__ import annotations

import base64
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import xarray as xr
from jinja2 import Environment, PackageLoader, StrictUndefined

from recoil_uq._version import __version__

from recoil_uq.study import store
from recoil_uq.model.metrics import ANALYSABLE_METRICS, label_of
from recoil_uq.model.factors import FACTORS, FACTOR_NAMES
from recoil_uq.report.figures import (figure_to_png_bytes, plot_cdf, plot_clearance_history,
                                      plot_collision_probability, plot_envelope, plot_histogram,
                                      plot_morris, plot_sobol_indices, plot_sobol_s2,
                                      plot_sweep_clearance, plot_sweep_extremes)
from recoil_uq.study.pipeline import INDICES_FILE, RESULTS_FILE
from recoil_uq.study.study_file import parse_study
from recoil_uq.study.rerun import rerun
from recoil_uq.study.analysis import sweep_tables
from recoil_uq.study.rerun import sweep_samples
from recoil_uq.report import paper
from recoil_uq.report.reproduction import (NOT_IN_STUDY, compare_values, evaluate_claims, paper_sweep_reference, significance_threshold, summary_counts, sweep_table)
from recoil_uq.report.reproduction import find_run
from recoil_uq.errors import ReportError

__all__ = ["write_report", "render_report", "render_index", "ReportError", "REPORT_FILE",
           "REPRODUCTION_FILE", "Cell", "Table", "FigureImage"]

REPORT_FILE = "report.html"
REPRODUCTION_FILE = "reproduction.html"
#: Resolution of the embedded figures [dots per inch].
FIGURE_DPI = 110
#: A reproduction section is added when the results hold at least this share of the runs of
#: the published numbers (all of them for studies/section_4_4.toml).
REPRODUCTION_MIN_SHARE = 0.5
_MAX_TABLE_ROWS = 2000  # longer run tables are cut (the data is in results.nc)

_KIND_TITLES = {"sweep": "one-at-a-time sweeps", "grid": "full-factorial grid",
                "morris": "Morris screening", "sobol": "Sobol' variance-based sensitivity",
                "monte_carlo": "Monte Carlo uncertainty propagation",
                "latin_hypercube": "Latin hypercube uncertainty propagation"}


# --- page building blocks ---------------------------------------------------------------

@dataclass(frozen=True)
class Cell:
    """One table cell: its text, the key it sorts by (numbers sort as numbers) and a CSS
    class (``num``, ``ok``, ``bad``, ``na``, ...)."""

    text: str
    sort: "str | None" = None
    cls: str = ""
    href: str = ""  # the text links there (only anchors of the page: self-contained)


@dataclass(frozen=True)
class Table:
    """A sortable table: caption, column headers, rows of cells, and a note below."""

    caption: str
    columns: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    note: str = ""
    id: str = ""
    keys: tuple[str, ...] = ()  # one per row (the rows' data-key attribute), optional


@dataclass(frozen=True)
class FigureImage:
    """A figure embedded as a data URI, with its caption (and the error, if it failed)."""

    caption: str
    data_uri: str = ""
    error: str = ""
    id: str = ""


def _number(value: Any, digits: int = 4, unit: str = "", *, strip: bool = False) -> Cell:
    """A number with ``digits`` significant digits (fixed notation unless very large or
    small; integers as integers; ``strip``: no trailing zeros), sorting by its value."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return Cell(str(value))
    if not math.isfinite(number):
        return Cell("–", sort="", cls="na")
    if number == int(number) and abs(number) < 1e9:
        text = str(int(number))
    elif abs(number) >= 10 ** (digits + 2) or abs(number) < 10 ** -(digits - 1):
        text = f"{number:.{digits - 1}e}"
    else:
        decimals = max(0, digits - 1 - int(math.floor(math.log10(abs(number)))))
        text = f"{number:.{decimals}f}"
        if strip and "." in text:
            text = text.rstrip("0").rstrip(".")
    return Cell(f"{text} {unit}".strip(), sort=repr(number), cls="num")


def _printed(value: float, unit: str) -> Cell:
    """A published number as the paper prints it."""
    return Cell(f"{value:g} {unit}".strip(), sort=repr(float(value)), cls="num")


def _text(value: Any, cls: str = "") -> Cell:
    return Cell(str(value), cls=cls)


def _verdict(text: str) -> Cell:
    cls = {"reproduced": "ok", "not reproduced": "bad"}.get(text, "na")
    return Cell(text, cls=f"verdict {cls}")


def _factor_text(name: str, value: float) -> str:
    if name in ("riser_outer_diameter", "riser_wall_thickness"):
        return f"{value * 1000:.4g} mm"
    if name == "heave_frequency":
        return f"{value:.4g} rad/s"
    unit = FACTORS[name].unit if name in FACTORS else ""
    return f"{value:.4g}" + ("°" if unit == "deg" else f" {unit}" if unit not in ("1", "")
                             else "")


def _factor_header(name: str) -> str:
    if name in ("riser_outer_diameter", "riser_wall_thickness"):
        return f"{FACTORS[name].long_name} [mm]"
    if name in FACTORS:
        unit = FACTORS[name].unit
        return f"{FACTORS[name].long_name} [{'–' if unit == '1' else unit}]"
    return name


def _factor_cell(name: str, value: float) -> Cell:
    scale = 1000.0 if name in ("riser_outer_diameter", "riser_wall_thickness") else 1.0
    return _number(value * scale, 5, strip=True)


def _metric_header(ds: xr.Dataset, name: str) -> str:
    unit = str(ds[name].attrs.get("units", "")) if name in ds.variables else ""
    label = label_of(name)
    return f"{label} [{unit}]" if unit and unit != "1" else label


# --- figures ----------------------------------------------------------------------------

def _figure(caption: str, draw: Callable[[], Any], figure_id: str = "") -> FigureImage:
    """Draw one figure (a callable returning an Axes or a Figure) and embed it as PNG; a
    figure that cannot be drawn becomes a note with the error, not a broken report."""

    try:
        png = figure_to_png_bytes(draw(), dpi=FIGURE_DPI)
    except Exception as error:  # a figure must not take the report down
        return FigureImage(caption, error=f"{type(error).__name__}: {error}", id=figure_id)
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    return FigureImage(caption, data_uri=uri, id=figure_id)


# --- loading ----------------------------------------------------------------------------

def _load(out_dir: Path) -> tuple[xr.Dataset, xr.Dataset]:

    datasets = []
    for name in (RESULTS_FILE, INDICES_FILE):
        path = out_dir / name
        if not path.is_file():
            raise ReportError(f"{path}: missing; run the study first "
                              f"(recoil-uq run STUDY.toml --out {out_dir})")
        try:
            datasets.append(store.load_dataset(path))
        except (OSError, ValueError) as error:
            raise ReportError(f"{path}: cannot read it ({error})") from None
    results, indices = datasets
    if "study_text" not in results.attrs:
        raise ReportError(f"{out_dir / RESULTS_FILE}: study_text: missing: not a results "
                          "file of recoil-uq run")
    return results, indices


def _solver_options(results: xr.Dataset) -> dict[str, Any]:
    options = results.attrs.get("solver_options", {})
    return json.loads(options) if isinstance(options, str) and options else dict(options or {})


def _collision_margin(results: xr.Dataset) -> float:
    if "collision_margin" in results.attrs:
        return float(results.attrs["collision_margin"])
    return float(_solver_options(results).get("collision_margin", 0.0))


# --- sections ---------------------------------------------------------------------------

def _provenance(results: xr.Dataset, indices: xr.Dataset, out_dir: Path) -> dict[str, Any]:
    attrs = results.attrs
    options = _solver_options(results)
    effective = [(key, attrs[key]) for key in ("duration", "time_step", "dat_model", "drag",
                                                "mud_friction", "mud_friction_sign",
                                                "frontal_force_sign", "collision_margin")
                 if key in attrs]
    parameters = []
    text = str(attrs.get("parameters", ""))
    for item in filter(None, (part.strip() for part in text.split(";"))):
        name, _, value = item.partition("=")
        parameters.append((name.strip(), value.strip()))
    design_settings = attrs.get("design_settings", "")
    return {
        "study_name": str(attrs.get("study_name", out_dir.name)),
        "study_source": str(attrs.get("study_source", "")),
        "study_text": str(attrs.get("study_text", "")),
        "study_sha256": str(attrs.get("study_sha256", "")),
        "seed": str(attrs.get("seed", "none")),
        "version": str(attrs.get("recoil_uq_version", "?")),
        "report_version": __version__,
        "model": str(attrs.get("model", "")),
        "results_created": str(attrs.get("created", "")),
        "indices_created": str(indices.attrs.get("created", "")),
        "report_created": store.utc_timestamp(),
        "design_fingerprint": str(attrs.get("design_fingerprint", "")),
        "solver_options": sorted(options.items()),
        "effective_options": [(k, _option_text(k, _plain(v))) for k, v in effective],
        "option_rows": [(k, _option_text(k, options[k]) if k in options else "(default)",
                         _option_text(k, _plain(v))) for k, v in effective],
        "parameters": parameters,
        "design_settings": (json.dumps(json.loads(design_settings), indent=1, sort_keys=True)
                            if isinstance(design_settings, str) and design_settings else ""),
        "out_dir": str(out_dir),
    }


def _option_text(name: str, value: Any) -> Any:
    """A solver option as the study file writes it (netCDF stores booleans as integers)."""
    if isinstance(value, bool) or (name in ("drag", "keep_time_series") and value in (0, 1)):
        return "true" if value else "false"
    return value


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def _status_counts(results: xr.Dataset) -> tuple[int, int, np.ndarray]:
    n = results.sizes["sample"]
    status = (np.asarray(results["status"].values).astype(str) if "status" in results
              else np.full(n, "ok"))
    return n, int((status != "ok").sum()), status


def _failed_table(results: xr.Dataset) -> "Table | None":
    n, failed, status = _status_counts(results)
    if not failed:
        return None
    positions = np.flatnonzero(status != "ok")
    factors = [name for name in FACTOR_NAMES if name in results.variables]
    rows = []
    for i in positions[:_MAX_TABLE_ROWS]:
        rows.append((_number(int(results["sample"].values[i]), 6),
                     *(_factor_cell(name, float(results[name].values[i])) for name in factors),
                     _text(status[i], "bad")))
    note = (f"{failed} of {n} runs failed" +
            (f"; the first {_MAX_TABLE_ROWS} are listed" if failed > _MAX_TABLE_ROWS else ""))
    return Table("Failed runs (status ≠ ok)",
                 ("sample", *(_factor_header(n) for n in factors), "status"), tuple(rows),
                 note, id="failed")


def _run_table(results: xr.Dataset, factors: Sequence[str], outputs: Sequence[str],
               caption: str, positions: "Sequence[int] | None" = None, table_id: str = ""
               ) -> Table:
    n = results.sizes["sample"]
    positions = np.arange(n) if positions is None else np.asarray(positions, dtype=int)
    _, _, status = _status_counts(results)
    collide = (np.asarray(results["collision"].values, dtype=bool)
               if "collision" in results else None)
    rows = []
    for i in positions[:_MAX_TABLE_ROWS]:
        row = [_number(int(results["sample"].values[i]), 6)]
        row += [_factor_cell(name, float(results[name].values[i])) for name in factors]
        row += [_number(results[name].values[i], 4) for name in outputs]
        if collide is not None:
            row.append(_text("yes" if collide[i] else "no", "bad" if collide[i] else "ok"))
        row.append(_text(status[i], "ok" if status[i] == "ok" else "bad"))
        rows.append(tuple(row))
    columns = ("sample", *(_factor_header(f) for f in factors),
               *(_metric_header(results, o) for o in outputs),
               *(("collision",) if collide is not None else ()), "status")
    note = (f"first {_MAX_TABLE_ROWS} of {len(positions)} runs; all are in results.nc"
            if len(positions) > _MAX_TABLE_ROWS else "")
    return Table(caption, columns, tuple(rows), note, id=table_id)


def _outputs(results: xr.Dataset, indices: xr.Dataset) -> list[str]:
    if "output" in indices.coords:
        return [str(o) for o in indices["output"].values]
    study = results.attrs.get("study_text", "")

    try:
        return list(parse_study(study).outputs)
    except ValueError:
        return [name for name in ANALYSABLE_METRICS if name in results.data_vars]


class _Reruns:
    """Runs of the study solved again with their time series, on first use, checked against
    the stored metrics. With ``batch_all`` (sweeps) every run is solved in one batched
    solver call; otherwise only the runs asked for."""

    def __init__(self, results: xr.Dataset):
        self.results = results
        self.batch_all = False
        self._series: dict[tuple[int, ...], "xr.Dataset | Exception"] = {}

    def of(self, positions: Sequence[int], **attrs: Any) -> xr.Dataset:

        positions = tuple(int(i) for i in positions)
        key = () if self.batch_all else positions
        if key not in self._series:
            try:
                self._series[key] = rerun(self.results, list(key) or None)
            except ValueError as error:  # remembered: every figure of these runs says it
                self._series[key] = error
        solved = self._series[key]
        if isinstance(solved, Exception):
            raise solved
        part = solved.isel(sample=list(positions)) if self.batch_all else solved.copy()
        part.attrs.update(attrs)
        return part


def _sweep_section(results, indices, outputs, reruns) -> tuple[list, list]:

    figures, tables = [], []
    reruns.batch_all = True  # every run of a sweep is drawn
    clearance_outputs = [o for o in ("max_clearance", "min_clearance") if o in indices]
    for name, table in sweep_tables(indices).items():
        factor = table.attrs["swept_factor"]
        positions = [int(i) for i in sweep_samples(indices, name)]
        group: list[FigureImage] = []
        figures.append((f"Sweep “{name}”", group))
        group.append(_figure(
            f"Sweep “{name}”: clearance LMRP–BOP against time, one curve per "
            f"{FACTORS[factor].long_name if factor in FACTORS else factor} "
            "(▲ maximum, ▼ minimum; the runs solved again with their time series)",
            lambda positions=positions, name=name, factor=factor: plot_sweep_clearance(
                reruns.of(positions, sweep=name, swept_factor=factor)),
            f"sweep-{_slug(name)}-curves"))
        if clearance_outputs:
            group.append(_figure(
                f"Sweep “{name}”: clearance extremes against "
                f"{FACTORS[factor].long_name if factor in FACTORS else factor}",
                lambda table=table: plot_sweep_extremes(table, clearance_outputs),
                f"sweep-{_slug(name)}-extremes"))
        tables.append(_run_table(results, [factor], outputs, f"Sweep “{name}”",
                                 positions, f"sweep-{_slug(name)}"))
    return figures, tables


def _grid_section(results, indices, outputs, reruns) -> tuple[list, list]:

    dims = [d for d in indices["sample_index"].dims] if "sample_index" in indices else []
    group: list[FigureImage] = []
    figures = [("Operability envelope", group)] if len(dims) == 2 else []
    if len(dims) == 2:
        for output in ("min_clearance", "max_clearance", "time_of_min_clearance"):
            if output in indices:
                group.append(_figure(
                    f"Operability envelope: {label_of(output)} over "
                    f"{' × '.join(FACTORS[d].long_name if d in FACTORS else d for d in dims)}"
                    " (each cell one run; the black line bounds the runs without collision)",
                    lambda output=output: plot_envelope(indices, output),
                    f"envelope-{output}"))
    tables = [_run_table(results, dims, outputs, "Runs of the grid", table_id="grid")]
    return figures, tables


def _indices_table(indices, measure_columns, caption, output, table_id) -> Table:
    part = indices.sel(output=output)
    factors = [str(f) for f in part["factor"].values]
    members = ([str(m) for m in part["factor_members"].values]
               if "factor_members" in part.coords else factors)
    rows = []
    for k, factor in enumerate(factors):
        row = [_text(factor), _text(members[k])]
        for variable, _ in measure_columns:
            row.append(_number(part[variable].values[k], 3) if variable in part else
                       Cell("–", "", "na"))
        rows.append(tuple(row))
    return Table(caption, ("factor or group", "members", *(h for _, h in measure_columns)),
                 tuple(rows), id=table_id)


def _morris_section(results, indices, outputs, reruns) -> tuple[list, list]:

    group: list[FigureImage] = []
    figures, tables = [("Elementary effects", group)], []
    for output in outputs:
        unit = str(indices["output_units"].sel(output=output).values) \
            if "output_units" in indices.coords else ""
        figure = _figure(f"Morris screening of {label_of(output)}: σ "
                         "against μ* (bars: bootstrap interval of μ*)",
                         lambda output=output: plot_morris(indices, output),
                         f"morris-{output}")
        group.append(figure)
        tables.append(_indices_table(
            indices, [("mu", f"μ [{unit}]"), ("mu_star", f"μ* [{unit}]"),
                      ("mu_star_conf", f"± μ* [{unit}]"), ("sigma", f"σ [{unit}]")],
            f"Morris elementary effects of {label_of(output)} "
            "(an effect is the output change over the factor's whole range, linearly "
            "extrapolated)", output, f"morris-{output}"))
    return figures, tables


def _sobol_section(results, indices, outputs, reruns) -> tuple[list, list]:

    figures, tables = [], []
    for output in outputs:
        group = []
        figures.append((label_of(output), group))
        group.append(_figure(f"Sobol' indices of {label_of(output)}: "
                               "first order S1 and total ST with bootstrap intervals",
                               lambda output=output: plot_sobol_indices(indices,
                                                                                 output),
                               f"sobol-{output}"))
        if "S2" in indices:
            group.append(_figure(f"Second-order Sobol' indices of "
                                   f"{label_of(output)}",
                                   lambda output=output: plot_sobol_s2(indices, output),
                                   f"sobol-s2-{output}"))
        tables.append(_indices_table(
            indices, [("S1", "S1"), ("S1_conf", "± S1"), ("ST", "ST"), ("ST_conf", "± ST")],
            f"Sobol' indices of {label_of(output)}", output,
            f"sobol-{output}"))
    return figures, tables


def _uncertainty_section(results, indices, outputs, reruns) -> tuple[list, list]:

    group: list[FigureImage] = []
    figures = [("Distributions of the outputs", group)]
    if "collision_probability" in indices:
        group.append(_figure("Probability of collision P(min clearance < margin) with its "
                               "Wilson score interval",
                               lambda: plot_collision_probability(indices),
                               "collision-probability"))
    for output in outputs:
        group.append(_figure(f"Distribution of {label_of(output)} over "
                               "the runs (mean and quantiles marked)",
                               lambda output=output: plot_histogram(
                                   results, output, statistics=indices), f"hist-{output}"))
        if output == "min_clearance":
            group.append(_figure("Empirical CDF of the minimum clearance; P(collision) at "
                                   "the collision margin",
                                   lambda: plot_cdf(results, output,
                                                             statistics=indices),
                                   "cdf-min_clearance"))
    quantiles = [float(q) for q in indices["quantile"].values] if "quantile" in indices else []
    rows = []
    for output in outputs:
        part = indices.sel(output=output)
        unit = (str(indices["output_units"].sel(output=output).values)
                if "output_units" in indices.coords else "")
        rows.append((_text(label_of(output)), _text(unit),
                     _number(part["mean"].values, 4), _number(part["mean_conf"].values, 2),
                     _number(part["std"].values, 3), _number(part["minimum"].values, 4),
                     *(_number(v, 4) for v in np.atleast_1d(part["quantiles"].values)),
                     _number(part["maximum"].values, 4)))
    columns = ("output", "unit", "mean", "± mean", "std", "minimum",
               *(f"{q:.0%} quantile" if q * 100 == int(q * 100) else f"q {q:g}"
                 for q in quantiles), "maximum")
    tables = [Table("Statistics of the outputs", columns, tuple(rows),
                    f"{indices.attrs.get('n_used', '?')} runs used; ± mean is the half-width "
                    f"of the {float(indices.attrs.get('conf_level', 0.95)):.0%} interval of "
                    "the mean", id="statistics")]
    if "collision_probability" in indices:
        p = float(indices["collision_probability"].values)
        tables.append(Table(
            "Probability of collision",
            ("margin [m]", "collisions", "runs", "P(collision)", "Wilson low", "Wilson high"),
            ((_number(indices.attrs.get("collision_margin", 0.0), 3),
              _number(int(indices["n_collisions"].values), 6),
              _number(indices.attrs.get("n_used", float("nan")), 6), _number(p, 4),
              _number(indices["collision_probability_low"].values, 4),
              _number(indices["collision_probability_high"].values, 4)),),
            f"{float(indices.attrs.get('conf_level', 0.95)):.0%} Wilson score interval",
            id="collision"))
    varied = [name for name in FACTOR_NAMES if name in results.variables
              and np.ptp(np.asarray(results[name].values, dtype=float)) > 0]
    tables.append(_run_table(results, varied, outputs, "Runs", table_id="runs"))
    return figures, tables


_SECTIONS = {"sweep": _sweep_section, "grid": _grid_section, "morris": _morris_section,
             "sobol": _sobol_section, "monte_carlo": _uncertainty_section,
             "latin_hypercube": _uncertainty_section}


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in text.lower()).strip("-")


# --- the reproduction of Section 4.4 ----------------------------------------------------

def _reproduction(results: xr.Dataset) -> "dict[str, Any] | None":

    values = compare_values(results)
    found = float((values["verdict"] != NOT_IN_STUDY).mean())
    if found < REPRODUCTION_MIN_SHARE:
        return None
    claims = evaluate_claims(results)
    value_rows = []
    for row in values.itertuples():
        factor = _factor_text(row.factor, row.factor_value)
        digits = 5 if row.output == "discharge_time" else 4
        value_rows.append((
            _text(row.source), _text(row.quantity), Cell(factor, sort=repr(row.factor_value)),
            _printed(row.paper, row.unit), _number(row.ours, digits, row.unit),
            _number(row.difference, 3, row.unit), _number(row.tolerance, 2, row.unit,
                                                          strip=True),
            _verdict(row.verdict), _reason_cell(row.reason_key, row.reason_title, row.note),
        ))
    claim_rows = []
    for row in claims.itertuples():
        claim_rows.append((_text(row.source), _text(row.claim), _text(row.rule, "rule"),
                           _text(row.ours, "evidence"), _verdict(row.verdict),
                           _reason_cell(row.reason_key, row.reason_title, row.note)))
    used = list(dict.fromkeys([*values["reason_key"], *claims["reason_key"]]))
    reasons = [(key, *paper.REASONS[key]) for key in used if key]
    value_table = Table(
        "Published numbers (model-spec §8) beside ours",
        ("source", "quantity", "run", "paper", "ours", "ours − paper", "tolerance", "verdict",
         "reason / note"), tuple(value_rows), id="published-values",
        keys=tuple(values["key"]))
    claim_table = Table(
        "Qualitative claims (Secs. 4.3–4.4.6, Conclusion 2) checked by explicit rules",
        ("source", "claim", "rule", "ours", "verdict", "reason / note"), tuple(claim_rows),
        id="claims", keys=tuple(claims["key"]))

    # figures: our sweeps with the published values as open markers
    figures = []
    for factor, outputs, caption in (
            ("phase_deg", ("max_clearance", "min_clearance"),
             "Clearance extremes against the phase at disconnection: ours (lines) and "
             "Table 3 (open markers)"),
            ("water_depth", ("discharge_time",),
             "Mud discharge time against water depth: ours (line) and Table 2 (open markers)"),
            ("heave_amplitude", ("max_clearance", "min_clearance"),
             "Clearance extremes against heave amplitude: ours and Sec. 4.4.3 (open markers)"),
            ("dat_stiffness_factor", ("max_clearance", "min_clearance"),
             "Clearance extremes against DAT stiffness: ours and Sec. 4.4.5 / Fig. 9 (open "
             "markers)")):
        table = sweep_table(results, factor)
        if table is None or any(o not in table for o in outputs):
            continue
        reference = paper_sweep_reference(factor, outputs)
        figures.append(_figure(caption, lambda table=table, outputs=outputs,
                               reference=reference: plot_sweep_extremes(
                                   table, outputs, reference=reference),
                               f"reproduction-{factor}"))
    tolerance_text = ", ".join(
        f"{name} {amount:g}{' m' if name == 'clearance' else ' s' if name == 'time' else ''}"
        + (" (relative)" if kind == "relative" else "")
        for name, (kind, amount) in paper.TOLERANCES.items())
    return {
        "value_table": value_table, "claim_table": claim_table, "figures": figures,
        "reasons": reasons,
        "value_counts": summary_counts(values), "claim_counts": summary_counts(claims),
        "reference": paper.REFERENCE, "tolerances": tolerance_text,
        "significant_fraction": paper.SIGNIFICANT_FRACTION,
        "threshold": significance_threshold(results),
    }


def _reason_cell(key: str, title: str, note: str) -> Cell:
    """The reason of a non-reproduction as a short title (the full text is listed below the
    tables, anchor ``reason-<key>``), with the transcription note."""
    parts = [f"→ {title}" if key else "", note]
    return Cell(" · ".join(p for p in parts if p), sort=key or note, cls="reason",
                href=f"#reason-{key}" if key else "")


# --- rendering --------------------------------------------------------------------------

def _environment() -> Environment:
    env = Environment(loader=PackageLoader("recoil_uq.report", "templates"), autoescape=True,
                      undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["number"] = lambda value, digits=4: _number(value, digits).text
    return env


def render_report(results: xr.Dataset, indices: xr.Dataset, out_dir: "str | os.PathLike[str]"
                  = ".", *, reproduction: "bool | None" = None) -> tuple[str, "str | None"]:
    """The HTML of the report of a study, and that of its reproduction page (None when the
    study holds no Section 4.4 runs, or ``reproduction=False``).

    ``reproduction=None`` adds the reproduction when the results hold at least
    :data:`REPRODUCTION_MIN_SHARE` of the runs of the published numbers.
    """
    out_dir = Path(out_dir)
    kind = str(results.attrs.get("design_kind", indices.attrs.get("kind", "")))
    outputs = _outputs(results, indices)
    n, failed, _ = _status_counts(results)
    section = _SECTIONS.get(kind)
    reruns = _Reruns(results)
    figures, tables = section(results, indices, outputs, reruns) if section else ([], [])
    base = _base_case_figure(results, reruns) if kind in ("sweep", "grid") else None
    if base is not None:
        figures.insert(0, ("Base case", [base]))
    repro = None if reproduction is False else _reproduction(results)
    if reproduction and repro is None:
        raise ReportError("the results hold too few of the Section 4.4 runs for a "
                          "reproduction of the paper's numbers")
    provenance = _provenance(results, indices, out_dir)
    notes = [str(indices.attrs.get("notes", ""))] if indices.attrs.get("notes") else []
    context = {
        "title": f"recoil_uq report: {provenance['study_name']}",
        "p": provenance, "kind": kind, "kind_title": _KIND_TITLES.get(kind, kind),
        "description": _study_description(results),
        "n_runs": n, "n_failed": failed, "n_collisions": _collisions(results),
        "margin": _collision_margin(results),
        "outputs": [(label_of(o), o) for o in outputs],
        "figures": figures, "tables": tables, "failed": _failed_table(results),
        "notes": notes, "reproduction": repro, "reproduction_file": REPRODUCTION_FILE,
        "factor_summary": _factor_summary(results),
    }
    env = _environment()
    html = env.get_template("report.html.j2").render(**context)
    page = (env.get_template("reproduction.html.j2").render(
        **{**context, "title": f"Wang & Gao (2019) Section 4.4: reproduction "
                               f"({provenance['study_name']})"})
            if repro is not None else None)
    return html, page


def _base_case_figure(results: xr.Dataset, reruns: _Reruns) -> "FigureImage | None":

    position = find_run(results, "phase_deg", 0.0)
    if position is None:
        return None
    return _figure("Base case (Table 1, phase 0°): clearance LMRP–BOP against time, the "
                   "paper's Fig. 9 (run solved again with its time series)",
                   lambda: plot_clearance_history(reruns.of([position]), 0),
                   "base-case")


def _study_description(results: xr.Dataset) -> str:

    try:
        return parse_study(str(results.attrs.get("study_text", ""))).description
    except ValueError:
        return ""


def _collisions(results: xr.Dataset) -> "int | None":
    if "collision" not in results:
        return None
    return int(np.asarray(results["collision"].values, dtype=bool).sum())


def _factor_summary(results: xr.Dataset) -> Table:
    rows = []
    for name in FACTOR_NAMES:
        if name not in results.variables:
            continue
        values = np.asarray(results[name].values, dtype=float)
        distinct = np.unique(np.round(values, 12))  # 25.4 mm and the base 0.0254 m agree
        rows.append((_text(FACTORS[name].long_name), _text(name),
                     _factor_cell(name, float(values.min())),
                     _factor_cell(name, float(values.max())), _number(distinct.size, 6)))
    return Table("Factors over the runs", ("factor", "name in files",
                                           "smallest", "largest", "distinct values"),
                 tuple(rows), "riser diameter and wall in mm, phase in degrees, the rest SI",
                 id="factors")


def write_report(out_dir: "str | os.PathLike[str]", *, reproduction: "bool | None" = None
                 ) -> Path:
    """Write ``out_dir/report.html`` for the study stored in ``out_dir``; return its path.

    Also writes ``out_dir/reproduction.html`` when the study holds the Section 4.4 runs
    (see :func:`render_report` for ``reproduction``).

    Raises
    ------
    ReportError
        ``out_dir`` holds no readable ``results.nc`` and ``indices.nc`` of a study.
    """
    out_dir = Path(out_dir)
    results, indices = _load(out_dir)
    html, page = render_report(results, indices, out_dir, reproduction=reproduction)
    path = store.save_text(html, out_dir / REPORT_FILE)
    if page is not None:
        store.save_text(page, out_dir / REPRODUCTION_FILE)
    else:
        store.remove_files([out_dir / REPRODUCTION_FILE])  # a stale page of an older run
    return path


# --- the nightly index ------------------------------------------------------------------

def render_index(history: Mapping[str, Any]) -> str:
    """HTML of the nightly index page for a history of nights (:mod:`recoil_uq.nightly`)."""
    nights = sorted(history.get("nights", []), key=lambda n: n.get("date", ""), reverse=True)
    headline_keys: dict[tuple[str, str], str] = {}
    for night in nights:
        for study, record in night.get("studies", {}).items():
            for key, figure in record.get("figures", {}).items():
                if figure.get("headline"):
                    headline_keys.setdefault((study, key), figure.get("label", key))
    columns = [f"{study}: {label}" for (study, _), label in headline_keys.items()]
    drifted = {(night["date"], flag.get("study"), flag.get("figure"))
               for night in nights for flag in night.get("drift", [])}
    rows = []
    for night in nights:
        row = [Cell(night["date"], sort=night["date"], cls="nowrap")]
        flags = night.get("drift", [])
        row.append(Cell(f"{len(flags)} flag{'s' if len(flags) != 1 else ''}" if flags
                        else "none", sort=str(len(flags)), cls="bad" if flags else "ok"))
        for (study, key) in headline_keys:
            record = night.get("studies", {}).get(study, {})
            figure = record.get("figures", {}).get(key)
            cls = "bad" if (night["date"], study, key) in drifted else ""
            if figure is None:
                row.append(Cell("–", sort="", cls="na"))
            elif isinstance(figure.get("value"), list):
                row.append(Cell(" > ".join(figure["value"][:3]), cls=cls))
            else:
                cell = _number(figure.get("value"), 4, figure.get("unit", ""))
                row.append(Cell(cell.text, cell.sort, f"num {cls}".strip()))
        rows.append(tuple(row))
    overview = Table("Key figures per night (a red cell moved beyond its tolerance)",
                     ("night", "drift", *columns), tuple(rows), id="key-figures")
    env = _environment()
    return env.get_template("index.html.j2").render(
        title="recoil_uq nightly runs", nights=nights, overview=overview,
        version=__version__, created=store.utc_timestamp(),
        latest=nights[0] if nights else None)
