"""HTML reports of stored studies: :func:`write_report` and :func:`render_report`.

:func:`write_report` turns the output directory of a study (``results.nc`` and
``indices.nc`` written by :func:`recoil_uq.study.pipeline.run_study`) into ``OUT/report.html``:
one self-contained file (figures embedded as base64 PNG, CSS and a few lines of JavaScript
inline, no network resource) with the study's summary and provenance, the figures and
(sortable) tables that fit its design kind, and the failed runs. For a study holding the
runs of the paper's Section 4.4 (``studies/section_4_4.toml``) the report has a reproduction
section, also written on its own as ``OUT/reproduction.html``: every published number and
claim of Wang & Gao (2019) beside ours (:mod:`recoil_uq.report.reproduction`).

This module loads the results and orchestrates; the sections of each design kind are in
:mod:`recoil_uq.report.sections`, the page building blocks (cells, tables, embedded figures,
the Jinja2 environment of ``recoil_uq/report/templates``) in :mod:`recoil_uq.report.page`.
Nothing is computed here that the engine does not store, except re-solving a sweep's runs
with their time series for the families of clearance curves, and the governing run for its
time history (:mod:`recoil_uq.report.governing`, model-spec-rig R7), both checked against
the stored metrics. A study with acceptance checks (the force balance) opens its figures
with the governing run's time history; one without (the paper's formulation) with the base
case, when its design holds it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq._version import __version__
from recoil_uq.errors import ReportError
from recoil_uq.model.metrics import ANALYSABLE_METRICS, label_of
from recoil_uq.model.options import OPTION_RULES, SEA_STATE_OPTIONS, stored_options
from recoil_uq.model.params import stored_parameters
from recoil_uq.report.figures.common import collision_margin
from recoil_uq.report.governing import governing_figure
from recoil_uq.report.lead import failing_runs, lead
from recoil_uq.report.page import FigureImage, environment
from recoil_uq.report.sections import (
    Reruns,
    base_case_figure,
    factor_summary,
    failed_table,
    formulation_statement,
    kind_report,
    reproduction_section,
    status_counts,
    summary_findings,
)
from recoil_uq.study import store
from recoil_uq.study.parser import parse_study
from recoil_uq.study.pipeline import (
    CONVERGENCE_FILE,
    REGIONAL_FILE,
    RunError,
    analysis_file,
    check_same_study,
    load_results,
    stored_design_settings,
)

__all__ = ["write_report", "render_report", "ReportError", "REPORT_FILE", "REPRODUCTION_FILE"]

REPORT_FILE = "report.html"
REPRODUCTION_FILE = "reproduction.html"


def _read(path: Path, out_dir: Path) -> xr.Dataset:
    if not path.is_file():
        raise ReportError(
            f"{path}: missing; run the study first (recoil-uq run STUDY.toml --out {out_dir})"
        )
    try:
        return store.load_dataset(path)
    except (OSError, ValueError) as error:
        raise ReportError(f"{path}: cannot read it ({error})") from None


def _load(out_dir: Path) -> tuple[xr.Dataset, xr.Dataset]:
    """``results.nc`` and the analysis file of its design kind (:func:`analysis_file`)."""
    try:
        results = load_results(out_dir)
        check_same_study(out_dir, results)  # every file of one study
    except RunError as error:  # a report function raises ReportError
        raise ReportError(str(error)) from None
    kind = str(results.attrs.get("design_kind", ""))
    return results, _read(out_dir / analysis_file(kind), out_dir)


def _load_extra(out_dir: Path) -> dict[str, xr.Dataset]:
    """The study's convergence.nc and regional.nc, those that exist and can be read."""
    extra = {}
    for name, file in (("convergence", CONVERGENCE_FILE), ("regional", REGIONAL_FILE)):
        path = out_dir / file
        if path.is_file():
            try:
                extra[name] = store.load_dataset(path)
            except (OSError, ValueError) as error:
                raise ReportError(f"{path}: cannot read it ({error})") from None
    return extra


def _provenance(results: xr.Dataset, indices: xr.Dataset, out_dir: Path) -> dict[str, Any]:
    attrs = results.attrs
    options = stored_options(results.attrs)
    # what the solver used, as its dataset records it (the sea-state options with irregular
    # heave only: a regular run records their unused defaults)
    skip = SEA_STATE_OPTIONS if attrs.get("heave", "regular") == "regular" else ()
    effective = [(key, attrs[key]) for key in OPTION_RULES if key in attrs and key not in skip]
    parameters = [(name, str(value)) for name, value in stored_parameters(attrs).items()]
    design_settings = stored_design_settings(results.attrs)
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
        "option_rows": [
            (
                k,
                _option_text(k, options[k]) if k in options else "(default)",
                _option_text(k, _plain(v)),
            )
            for k, v in effective
        ],
        "parameters": parameters,
        "design_settings": (
            json.dumps(design_settings, indent=1, sort_keys=True) if design_settings else ""
        ),
        "out_dir": str(out_dir),
    }


def _option_text(name: str, value: Any) -> Any:
    """A solver option as the study file writes it (netCDF stores booleans as integers)."""
    if isinstance(value, bool) or (OPTION_RULES[name].kind == "bool" and value in (0, 1)):
        return "true" if value else "false"
    return value


def _plain(value: Any) -> Any:
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    return value


def _outputs(results: xr.Dataset, indices: xr.Dataset) -> list[str]:
    if "output" in indices.coords:
        return [str(o) for o in indices["output"].values]
    study = results.attrs.get("study_text", "")
    try:
        return list(parse_study(study).outputs)
    except ValueError:
        return [name for name in ANALYSABLE_METRICS if name in results.data_vars]


def render_report(
    results: xr.Dataset,
    indices: xr.Dataset,
    out_dir: str | os.PathLike[str] = ".",
    *,
    reproduction: bool | None = None,
    extra: Mapping[str, xr.Dataset] | None = None,
) -> tuple[str, str | None]:
    """The HTML of the report of a study, and that of its reproduction page (None when the
    study holds no Section 4.4 runs, or ``reproduction=False``).

    ``extra`` holds the study's ``convergence.nc`` (``"convergence"``, Sobol' studies: the
    convergence figures, the stop reason and whether each ranking is settled) and
    ``regional.nc`` (``"regional"``, uncertainty studies: the regional sensitivity figures
    and the delta indices), when they exist.

    ``reproduction=None`` adds the reproduction when the results hold at least
    :data:`~recoil_uq.report.sections.REPRODUCTION_MIN_SHARE` of the runs of the published
    numbers.
    """
    out_dir = Path(out_dir)
    kind = str(results.attrs.get("design_kind", indices.attrs.get("kind", "")))
    outputs = _outputs(results, indices)
    n, failed, _ = status_counts(results)
    presented = kind_report(kind)
    reruns = Reruns(results)
    extra = dict(extra or {})
    figures, tables = (
        presented.section(results, indices, outputs, reruns, extra)
        if presented.section
        else ([], [])
    )
    governing = governing_figure(results, reruns.of)
    if governing is not None:
        figures.insert(0, ("Governing run", [governing]))
    elif presented.base_case and (base := base_case_figure(results, reruns)) is not None:
        figures.insert(0, ("Base case", [base]))
    repro = None if reproduction is False else reproduction_section(results)
    if reproduction and repro is None:
        raise ReportError(
            "the results hold too few of the Section 4.4 runs for a "
            "reproduction of the paper's numbers"
        )
    provenance = _provenance(results, indices, out_dir)
    notes = [str(indices.attrs.get("notes", ""))] if indices.attrs.get("notes") else []
    findings = summary_findings(kind, extra, indices, stored_design_settings(results.attrs))
    opening = lead(presented.lead, results, indices, findings)
    lead_figures = _lead_figures(figures, opening.figures)
    context = {
        "title": f"recoil_uq report: {provenance['study_name']}",
        "p": provenance,
        "kind": kind,
        "kind_title": presented.title,
        "description": _study_description(results),
        "n_runs": n,
        "n_failed": failed,
        "n_collisions": _collisions(results),
        "margin": collision_margin(results),
        "outputs": [(label_of(o), o) for o in outputs],
        "figures": figures,
        "tables": tables,
        "failed": failed_table(results),
        "notes": notes,
        "lead": opening.sentences,
        "lead_figures": lead_figures,
        "findings": [line for line in findings if line not in opening.sentences],
        "reproduction": repro,
        "reproduction_file": REPRODUCTION_FILE,
        "factor_summary": factor_summary(results),
        "formulation": formulation_statement(results),
        "n_unsafe": int(failing_runs(results).sum()) if "safe" in results else None,
    }
    env = environment()
    html = env.get_template("report.html.j2").render(**context)
    page = (
        env.get_template("reproduction.html.j2").render(
            **{
                **context,
                "title": f"Wang & Gao (2019) Section 4.4: reproduction "
                f"({provenance['study_name']})",
            }
        )
        if repro is not None
        else None
    )
    return html, page


def _lead_figures(figures: list, ids: tuple[str, ...]) -> list[FigureImage]:
    """The figures that open the report: the first figure group (moved out of the Figures
    section: the base case, or the kind's first figure), then a copy of each figure named
    by ``ids`` (it also stays in its group)."""
    if not figures:
        return []
    first = list(figures.pop(0)[1])
    for _, items in figures:
        for item in items:
            if item.id in ids:
                first.append(
                    FigureImage(item.caption, item.data_uri, item.error, f"lead-{item.id}")
                )
    return first


def _study_description(results: xr.Dataset) -> str:
    try:
        return parse_study(str(results.attrs.get("study_text", ""))).description
    except ValueError:
        return ""


def _collisions(results: xr.Dataset) -> int | None:
    if "collision" not in results:
        return None
    return int(np.asarray(results["collision"].values, dtype=bool).sum())


def write_report(out_dir: str | os.PathLike[str], *, reproduction: bool | None = None) -> Path:
    """Write ``out_dir/report.html`` for the study stored in ``out_dir``; return its path.

    Also writes ``out_dir/reproduction.html`` when the study holds the Section 4.4 runs
    (see :func:`render_report` for ``reproduction``).

    Raises
    ------
    ReportError
        ``out_dir`` holds no readable ``results.nc`` and ``indices.nc`` of a study.
    recoil_uq.study.store.WriteError
        ``out_dir`` cannot be written (an ``OSError`` too).
    """
    out_dir = Path(out_dir)
    results, indices = _load(out_dir)
    store.check_writable(out_dir)  # before the figures are drawn, not after
    html, page = render_report(
        results, indices, out_dir, reproduction=reproduction, extra=_load_extra(out_dir)
    )
    path = store.save_text(html, out_dir / REPORT_FILE)
    if page is not None:
        store.save_text(page, out_dir / REPRODUCTION_FILE)
    else:
        store.remove_files([out_dir / REPRODUCTION_FILE])  # a stale page of an older run
    return path
