"""The sections of a study report, one function per design kind, and the reproduction of
Section 4.4.

A section function ``(results, indices, outputs, reruns, extra) -> (figures, tables)`` gives
the figure groups (``[(title, [FigureImage, ...]), ...]``) and the tables
(:class:`~recoil_uq.report.page.Table`) of its design kind; :data:`KIND_REPORTS` holds, per
design kind, one :class:`KindReport`: its title, its section, its summary findings and
whether the base case is drawn first. ``extra`` holds the study's other datasets by name
(``"convergence"``: ``convergence.nc`` of a Sobol' study, ``"regional"``: ``regional.nc`` of
an uncertainty study), when they exist. Figures are drawn by :mod:`recoil_uq.report.figures`
from data prepared by :mod:`recoil_uq.study.rerun`, :mod:`recoil_uq.study.analysis` and
:mod:`recoil_uq.report.reproduction`.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import CHECK_TABLES, METRICS, label_of, succeeded
from recoil_uq.model.options import stored_options
from recoil_uq.report import paper
from recoil_uq.report.figures import (
    plot_cdf,
    plot_clearance_history,
    plot_collision_probability,
    plot_envelope,
    plot_failing_check,
    plot_histogram,
    plot_morris,
    plot_operability,
    plot_rsa_cdfs,
    plot_sobol_convergence,
    plot_sobol_indices,
    plot_sobol_s2,
    plot_sweep_clearance,
    plot_sweep_extremes,
)
from recoil_uq.report.figures.common import factor_name, sentence, unit_text
from recoil_uq.report.governing import LEGACY_CRITERIA, stored_criteria
from recoil_uq.report.lead import KindLead, sweep_lead
from recoil_uq.report.limiting_heave import limiting_heave_findings, limiting_heave_section
from recoil_uq.report.page import (
    MAX_TABLE_ROWS,
    Cell,
    FigureImage,
    Table,
    embed_figure,
    factor_cell,
    factor_header,
    factor_text,
    metric_header,
    number_cell,
    printed_cell,
    slug,
    text_cell,
    verdict_cell,
)
from recoil_uq.report.reproduction import (
    NOT_IN_STUDY,
    compare_values,
    evaluate_claims,
    find_run,
    paper_sweep_reference,
    significance_threshold,
    summary_counts,
    sweep_table,
)
from recoil_uq.report.settings import settings_findings, settings_section
from recoil_uq.study.analysis import sweep_tables
from recoil_uq.study.rerun import rerun, sweep_samples

__all__ = [
    "KIND_REPORTS",
    "KindReport",
    "kind_report",
    "REPRODUCTION_MIN_SHARE",
    "Reruns",
    "sweep_section",
    "grid_section",
    "morris_section",
    "sobol_section",
    "uncertainty_section",
    "reproduction_section",
    "base_case_figure",
    "failed_table",
    "run_table",
    "factor_summary",
    "status_counts",
    "ranking_sentences",
    "summary_findings",
    "SETTLED_SHARE",
    "formulation_statement",
    "acceptance_tables",
    "MAX_CHECK_PANELS",
    "CRITERIA_WORDS",
]

#: A reproduction section is added when the results hold at least this share of the runs of
#: the published numbers (all of them for studies/section_4_4.toml).
REPRODUCTION_MIN_SHARE = 0.5
#: A Sobol' ranking counts as settled when at least this share of the bootstrap resamples
#: keeps its top order.
SETTLED_SHARE = 0.95
Extra = Mapping[str, xr.Dataset]
#: A grid of more than two factors gets one first-failing-check figure per combination of
#: the other factors' values, up to this many.
MAX_CHECK_PANELS = 12


def status_counts(results: xr.Dataset) -> tuple[int, int, np.ndarray]:
    """Number of runs, number of failed runs, and the status of each run."""
    n, ok = results.sizes["sample"], succeeded(results)
    status = (
        np.asarray(results["status"].values).astype(str)
        if "status" in results
        else np.full(n, "ok")
    )
    return n, int((~ok).sum()), status


def failed_table(results: xr.Dataset) -> Table | None:
    """The failed runs with their factors and status; None when every run succeeded."""
    n, failed, status = status_counts(results)
    if not failed:
        return None
    positions = np.flatnonzero(~succeeded(results))
    factors = [name for name in FACTORS if name in results.variables]
    rows = []
    for i in positions[:MAX_TABLE_ROWS]:
        rows.append(
            (
                number_cell(int(results["sample"].values[i]), 6),
                *(factor_cell(name, float(results[name].values[i])) for name in factors),
                text_cell(status[i], "bad"),
            )
        )
    note = f"{failed} of {n} runs failed" + (
        f"; the first {MAX_TABLE_ROWS} are listed" if failed > MAX_TABLE_ROWS else ""
    )
    return Table(
        "Failed runs (status ≠ ok)",
        ("sample", *(factor_header(n) for n in factors), "status"),
        tuple(rows),
        note,
        id="failed",
    )


def run_table(
    results: xr.Dataset,
    factors: Sequence[str],
    outputs: Sequence[str],
    caption: str,
    positions: Sequence[int] | None = None,
    table_id: str = "",
) -> Table:
    """The runs at ``positions`` (default all): factors, outputs, collision and status."""
    n = results.sizes["sample"]
    positions = np.arange(n) if positions is None else np.asarray(positions, dtype=int)
    _, _, status = status_counts(results)
    collide = (
        np.asarray(results["collision"].values, dtype=bool) if "collision" in results else None
    )
    rows = []
    for i in positions[:MAX_TABLE_ROWS]:
        row = [number_cell(int(results["sample"].values[i]), 6)]
        row += [factor_cell(name, float(results[name].values[i])) for name in factors]
        row += [number_cell(results[name].values[i], 4) for name in outputs]
        if collide is not None:
            row.append(text_cell("yes" if collide[i] else "no", "bad" if collide[i] else "ok"))
        row.append(text_cell(status[i], "ok" if status[i] == "ok" else "bad"))
        rows.append(tuple(row))
    columns = (
        "sample",
        *(factor_header(f) for f in factors),
        *(metric_header(results, o) for o in outputs),
        *(("collision",) if collide is not None else ()),
        "status",
    )
    note = (
        f"first {MAX_TABLE_ROWS} of {len(positions)} runs; all are in results.nc"
        if len(positions) > MAX_TABLE_ROWS
        else ""
    )
    return Table(caption, columns, tuple(rows), note, id=table_id)


class Reruns:
    """Runs of the study solved again with their time series, on first use, checked against
    the stored metrics. With ``batch_all`` (sweeps) every run is solved in one batched
    solver call; otherwise only the runs asked for. A force-balance study is solved again
    under the acceptance criteria its results were judged by
    (:func:`~recoil_uq.report.governing.stored_criteria`: results older than the
    ``criteria`` option are "engineering", whatever the solver's default is now)."""

    def __init__(self, results: xr.Dataset):
        self.results = results
        self.batch_all = False
        self._series: dict[tuple[int, ...], xr.Dataset | Exception] = {}
        criteria = stored_criteria(results.attrs)
        options = stored_options(results.attrs)
        self._source = (
            results
            if criteria is None or options.get("criteria") == criteria
            else results.assign_attrs(
                solver_options=json.dumps({**options, "criteria": criteria}, sort_keys=True)
            )
        )

    def of(self, positions: Sequence[int], **attrs: Any) -> xr.Dataset:
        positions = tuple(int(i) for i in positions)
        key = () if self.batch_all else positions
        if key not in self._series:
            try:
                self._series[key] = rerun(self._source, list(key) or None)
            except ValueError as error:  # remembered: every figure of these runs says it
                self._series[key] = error
        solved = self._series[key]
        if isinstance(solved, Exception):
            raise solved
        part = solved.isel(sample=list(positions)) if self.batch_all else solved.copy()
        part.attrs.update(attrs)
        return part


def sweep_section(results, indices, outputs, reruns, extra: Extra) -> tuple[list, list]:
    """One-at-a-time sweeps: per sweep the family of clearance curves (runs solved again),
    the clearance extremes against the swept value, and the runs."""
    figures, tables = [], []
    reruns.batch_all = True  # every run of a sweep is drawn
    clearance_outputs = [o for o in ("max_clearance", "min_clearance") if o in indices]
    for name, table in sweep_tables(indices).items():
        factor = table.attrs["swept_factor"]
        positions = [int(i) for i in sweep_samples(indices, name)]
        group: list[FigureImage] = []
        figures.append((f"Sweep “{name}”", group))
        group.append(
            embed_figure(
                f"Sweep “{name}”: clearance LMRP–BOP against time, one curve per "
                f"{FACTORS[factor].long_name if factor in FACTORS else factor} "
                "(▲ maximum, ▼ minimum; the runs solved again with their time series)",
                lambda positions=positions, name=name, factor=factor: plot_sweep_clearance(
                    reruns.of(positions, sweep=name, swept_factor=factor)
                ),
                f"sweep-{slug(name)}-curves",
            )
        )
        if clearance_outputs:
            group.append(
                embed_figure(
                    f"Sweep “{name}”: clearance extremes against "
                    f"{FACTORS[factor].long_name if factor in FACTORS else factor}",
                    lambda table=table: plot_sweep_extremes(table, clearance_outputs),
                    f"sweep-{slug(name)}-extremes",
                )
            )
        tables.append(
            run_table(
                results, [factor], outputs, f"Sweep “{name}”", positions, f"sweep-{slug(name)}"
            )
        )
    return figures, tables


def grid_section(results, indices, outputs, reruns, extra: Extra) -> tuple[list, list]:
    """A full-factorial grid: the operability envelopes (two-factor grids), for the force
    balance the cells coloured by their first failing check (one figure per value of the
    other factors when the grid has more than two), and the runs."""
    dims = [d for d in indices["sample_index"].dims] if "sample_index" in indices else []
    group: list[FigureImage] = []
    figures = [("Operability envelope", group)] if len(dims) == 2 else []
    if len(dims) == 2:
        for output in ("min_clearance", "max_clearance", "time_of_min_clearance"):
            if output in indices:
                group.append(
                    embed_figure(
                        f"Operability envelope: {label_of(output)} over "
                        f"{' × '.join(FACTORS[d].long_name if d in FACTORS else d for d in dims)}"
                        " (each cell one run; the black line bounds the runs without collision)",
                        lambda output=output: plot_envelope(indices, output),
                        f"envelope-{output}",
                    )
                )
    if "failed_checks" in indices and len(dims) >= 2:
        criteria = stored_criteria(results.attrs) or LEGACY_CRITERIA
        figures.append(_failing_check_figures(indices, dims, CRITERIA_WORDS[criteria][0]))
    tables = [run_table(results, dims, outputs, "Runs of the grid", table_id="grid")]
    return figures, tables


def _failing_check_figures(
    indices: xr.Dataset, dims: Sequence[str], table: str
) -> tuple[str, list]:
    """The heading and the :func:`plot_failing_check` figures over two grid factors (the
    tension ratio on x and the heave amplitude on y when the grid has them), one per
    combination of the other factors' values (the first :data:`MAX_CHECK_PANELS`); ``table``
    names the check table whose order ``failed_checks`` follows."""
    x = "top_tension_ratio" if "top_tension_ratio" in dims else dims[0]
    y = (
        "heave_amplitude"
        if "heave_amplitude" in dims and x != "heave_amplitude"
        else next(d for d in dims if d != x)
    )
    others = [d for d in dims if d not in (x, y)]
    combos = [
        dict(zip(others, values))
        for values in itertools.product(*(indices[d].values for d in others))
    ]
    images = []
    for where in combos[:MAX_CHECK_PANELS]:
        fixed = ", ".join(
            f"{factor_name(d)} = {factor_text(d, float(v))}" for d, v in where.items()
        )
        part = indices.sel(where)
        images.append(
            embed_figure(
                f"First failing acceptance check of each run over {factor_name(x)} × "
                f"{factor_name(y)}{' at ' + fixed if fixed else ''} (checks in the order of "
                f"{table}; green: every check passes)",
                lambda part=part: plot_failing_check(part, x=x, y=y),
                "failing-check" + "".join(f"-{d}-{float(v):g}" for d, v in where.items()),
            )
        )
    heading = "Which acceptance check bounds the safe region"
    if len(combos) > MAX_CHECK_PANELS:
        heading += (
            f" (the first {MAX_CHECK_PANELS} of {len(combos)} combinations of "
            f"{', '.join(factor_name(d) for d in others)})"
        )
    return heading, images


def _indices_table(indices, measure_columns, caption, output, table_id) -> Table:
    part = indices.sel(output=output)
    factors = [str(f) for f in part["factor"].values]
    members = (
        [str(m) for m in part["factor_members"].values]
        if "factor_members" in part.coords
        else factors
    )
    rows = []
    for k, factor in enumerate(factors):
        row = [text_cell(factor), text_cell(members[k])]
        for variable, _ in measure_columns:
            row.append(
                number_cell(part[variable].values[k], 3)
                if variable in part
                else Cell("–", "", "na")
            )
        rows.append(tuple(row))
    return Table(
        caption,
        ("factor or group", "members", *(h for _, h in measure_columns)),
        tuple(rows),
        id=table_id,
    )


def morris_section(results, indices, outputs, reruns, extra: Extra) -> tuple[list, list]:
    """Morris screening: sigma against mu* and the elementary effects of each output."""
    group: list[FigureImage] = []
    figures, tables = [("Elementary effects", group)], []
    for output in outputs:
        unit = (
            str(indices["output_units"].sel(output=output).values)
            if "output_units" in indices.coords
            else ""
        )
        group.append(
            embed_figure(
                f"Morris screening of {label_of(output)}: σ against μ* "
                "(bars: bootstrap interval of μ*)",
                lambda output=output: plot_morris(indices, output),
                f"morris-{output}",
            )
        )
        tables.append(
            _indices_table(
                indices,
                [
                    ("mu", f"μ [{unit}]"),
                    ("mu_star", f"μ* [{unit}]"),
                    ("mu_star_conf", f"± μ* [{unit}]"),
                    ("sigma", f"σ [{unit}]"),
                ],
                f"Morris elementary effects of {label_of(output)} "
                "(an effect is the output change over the factor's whole range, linearly "
                "extrapolated)",
                output,
                f"morris-{output}",
            )
        )
    return figures, tables


def sobol_section(results, indices, outputs, reruns, extra: Extra) -> tuple[list, list]:
    """Sobol' indices of each output: S1 and ST (and S2 when computed) as figures and tables."""
    figures, tables = [], []
    for output in outputs:
        group = []
        figures.append((label_of(output), group))
        group.append(
            embed_figure(
                f"Sobol' indices of {label_of(output)}: first order S1 and "
                "total ST with bootstrap intervals",
                lambda output=output: plot_sobol_indices(indices, output),
                f"sobol-{output}",
            )
        )
        if "S2" in indices:
            group.append(
                embed_figure(
                    f"Second-order Sobol' indices of {label_of(output)}",
                    lambda output=output: plot_sobol_s2(indices, output),
                    f"sobol-s2-{output}",
                )
            )
        convergence = extra.get("convergence")
        if convergence is not None:
            stop = convergence.attrs.get("stop_message")
            single = convergence.sizes.get("n_base", 0) < 2  # the figure says so, no bands
            group.append(
                embed_figure(
                    (
                        f"Convergence of the Sobol' indices of {label_of(output)}: the design "
                        "has a single power-of-two prefix, so there is no convergence to show. "
                        if single
                        else f"Convergence of the Sobol' indices of {label_of(output)} over "
                        "the prefixes of the design (bands: bootstrap intervals). "
                    )
                    + f"{ranking_sentences(convergence)[output]}"
                    + (f" The study {stop}." if stop else ""),
                    lambda output=output: plot_sobol_convergence(convergence, output),  # noqa: B023
                    f"sobol-convergence-{output}",
                )
            )
        tables.append(
            _indices_table(
                indices,
                [("S1", "S1"), ("S1_conf", "± S1"), ("ST", "ST"), ("ST_conf", "± ST")],
                f"Sobol' indices of {label_of(output)}",
                output,
                f"sobol-{output}",
            )
        )
    return figures, tables


def uncertainty_section(results, indices, outputs, reruns, extra: Extra) -> tuple[list, list]:
    """Uncertainty propagation: P(collision), the distributions and statistics of the
    outputs, and the runs."""
    group: list[FigureImage] = []
    figures = [("Distributions of the outputs", group)]
    if "collision_probability" in indices:
        group.append(
            embed_figure(
                "Probability of collision P(min clearance < margin) with its Wilson score interval",
                lambda: plot_collision_probability(indices),
                "collision-probability",
            )
        )
    for output in outputs:
        group.append(
            embed_figure(
                f"Distribution of {label_of(output)} over the runs (mean and quantiles marked)",
                lambda output=output: plot_histogram(results, output, statistics=indices),
                f"hist-{output}",
            )
        )
        if output == "min_clearance":
            group.append(
                embed_figure(
                    "Empirical CDF of the minimum clearance; P(collision) at the collision margin",
                    lambda: plot_cdf(results, output, statistics=indices),  # noqa: B023
                    "cdf-min_clearance",
                )
            )
    quantiles = [float(q) for q in indices["quantile"].values] if "quantile" in indices else []
    rows = []
    for output in outputs:
        part = indices.sel(output=output)
        unit = (
            str(indices["output_units"].sel(output=output).values)
            if "output_units" in indices.coords
            else ""
        )
        rows.append(
            (
                text_cell(label_of(output)),
                text_cell(unit),
                number_cell(part["mean"].values, 4),
                number_cell(part["mean_conf"].values, 2),
                number_cell(part["std"].values, 3),
                number_cell(part["minimum"].values, 4),
                *(number_cell(v, 4) for v in np.atleast_1d(part["quantiles"].values)),
                number_cell(part["maximum"].values, 4),
            )
        )
    columns = (
        "output",
        "unit",
        "mean",
        "± mean",
        "std",
        "minimum",
        *(f"{q:.0%} quantile" if q * 100 == int(q * 100) else f"q {q:g}" for q in quantiles),
        "maximum",
    )
    tables = [
        Table(
            "Statistics of the outputs",
            columns,
            tuple(rows),
            f"{indices.attrs.get('n_used', '?')} runs used; ± mean is the half-width "
            f"of the {float(indices.attrs.get('conf_level', 0.95)):.0%} interval of "
            "the mean",
            id="statistics",
        )
    ]
    if "collision_probability" in indices:
        p = float(indices["collision_probability"].values)
        tables.append(
            Table(
                "Probability of collision",
                ("margin [m]", "collisions", "runs", "P(collision)", "Wilson low", "Wilson high"),
                (
                    (
                        number_cell(indices.attrs.get("collision_margin", 0.0), 3),
                        number_cell(int(indices["n_collisions"].values), 6),
                        number_cell(indices.attrs.get("n_used", float("nan")), 6),
                        number_cell(p, 4),
                        number_cell(indices["collision_probability_low"].values, 4),
                        number_cell(indices["collision_probability_high"].values, 4),
                    ),
                ),
                f"{float(indices.attrs.get('conf_level', 0.95)):.0%} Wilson score interval",
                id="collision",
            )
        )
    tables.extend(acceptance_tables(indices))
    regional = extra.get("regional")
    if regional is not None:
        _regional_parts(regional, figures, tables)
    varied = [
        name
        for name in FACTORS
        if name in results.variables and np.ptp(np.asarray(results[name].values, dtype=float)) > 0
    ]
    tables.append(run_table(results, varied, outputs, "Runs", table_id="runs"))
    return figures, tables


def _regional_parts(regional: xr.Dataset, figures: list, tables: list) -> None:
    """The RSA figures (safe and unsafe CDFs per factor) and tables, and the delta table."""
    factors = [str(f) for f in regional["factor"].values]
    if "ks_statistic" in regional:
        rule = regional.attrs.get("rsa_rule", "")
        group = [
            embed_figure(
                f"Regional sensitivity: empirical CDFs of "
                f"{factor_name(factor)} over the safe and the unsafe runs "
                f"(unsafe: {rule})",
                lambda factor=factor: plot_rsa_cdfs(regional, factor),
                f"rsa-{factor}",
            )
            for factor in factors
        ]
        figures.append(("Which factors decide safe or unsafe (regional sensitivity)", group))
        strongest = regional["rsa"].max("rsa_bin")
        tables.append(
            Table(
                f"Regional sensitivity of {rule}",
                (
                    "factor",
                    "Smirnov distance safe/unsafe",
                    "p-value",
                    f"largest Cramér-von Mises statistic over {regional.attrs.get('rsa_bins')} "
                    f"quantile bins of {regional.attrs.get('rsa_output')}",
                ),
                tuple(
                    (
                        text_cell(factor_name(f)),
                        number_cell(regional["ks_statistic"].sel(factor=f).values, 3),
                        number_cell(regional["ks_pvalue"].sel(factor=f).values, 2),
                        number_cell(strongest.sel(factor=f).values, 3),
                    )
                    for f in factors
                ),
                f"{regional.attrs.get('n_unsafe')} unsafe and {regional.attrs.get('n_safe')} safe "
                "runs; a distance near 1 means the factor alone separates them, near 0 that it "
                "does not (SALib.analyze.rsa; scipy.stats.ks_2samp)",
                id="rsa",
            )
        )
    if "delta" in regional:
        outputs = [str(o) for o in regional["output"].values]
        tables.append(
            Table(
                "Moment-independent delta indices",
                ("factor", *(f"{label_of(o)} {h}" for o in outputs for h in ("δ", "± δ"))),
                tuple(
                    (
                        text_cell(factor_name(f)),
                        *(
                            number_cell(regional[v].sel(factor=f, output=o).values, 3)
                            for o in outputs
                            for v in ("delta", "delta_conf")
                        ),
                    )
                    for f in factors
                ),
                "Borgonovo's δ (SALib.analyze.delta, delta_raw), in [0, 1]: the expected shift of "
                "the output's distribution when the factor is known",
                id="delta",
            )
        )


def ranking_sentences(convergence: xr.Dataset) -> dict[str, str]:
    """Per output, a plain sentence saying whether its ranking by ST is settled at the
    study's N (share of bootstrap resamples keeping the top order >= :data:`SETTLED_SHARE`)."""
    last = convergence.isel(n_base=-1)
    n = int(last["n_base"].values)
    top = int(convergence.attrs.get("ranking_top", 3))
    resamples = convergence.attrs.get("num_resamples", "?")
    sentences = {}
    for output in (str(o) for o in convergence["output"].values):
        share = float(last["top_order_probability"].sel(output=output).values)
        values = np.asarray(last["ST"].sel(output=output).values, dtype=float)
        if not np.isfinite(share):
            sentences[output] = f"{sentence(label_of(output))}: no ranking (no indices)."
            continue
        order = [str(convergence["factor"].values[i]) for i in np.argsort(-values)[:top]]
        verdict = (
            "settled"
            if share >= SETTLED_SHARE
            else "not settled yet: more runs would be needed to trust it"
        )
        sentences[output] = (
            f"{sentence(label_of(output))}: the top-{top} order by ST "
            f"({' > '.join(factor_name(f) for f in order)}) holds in "
            f"{100 * share:.0f} % of the {resamples} bootstrap resamples at "
            f"N = {n}: {verdict}."
        )
    return sentences


def skipped_findings(design_settings: Mapping[str, Any]) -> list[str]:
    """A sentence on the grid or sweep points a heave bound skipped (seastate-spec §7.3)."""
    skipped = design_settings.get("skipped")
    if not skipped:
        return []
    rule = design_settings.get("heave_bound") or next(
        (s["heave_bound"] for s in design_settings.get("sweeps", []) if "heave_bound" in s), ""
    )
    points = "; ".join(
        f"A {p['heave_amplitude']:g} m at ω {p['heave_frequency']:g} rad/s "
        f"(A_max {p['heave_amplitude_limit']:.3g} m)"
        for p in skipped[:8]
    )
    more = f" and {len(skipped) - 8} more" if len(skipped) > 8 else ""
    return [
        f"{len(skipped)} point{'s' if len(skipped) > 1 else ''} of the design lie outside "
        f"the physically bounded heave ({rule}) and {'were' if len(skipped) > 1 else 'was'}"
        f" not run: {points}{more}."
    ]


def summary_findings(
    kind: str,
    extra: Extra,
    indices: xr.Dataset | None = None,
    design_settings: Mapping[str, Any] | None = None,
) -> list[str]:
    """Sentences for the summary: the points a heave bound skipped; how an automatically
    stopped Sobol' study stopped, and whether each output's ranking is settled; what a
    settings study found (the ``findings`` of the kind's :class:`KindReport`)."""
    return kind_report(kind).findings(extra, indices, design_settings or {})


def _skipped_findings(
    extra: Extra, indices: xr.Dataset | None, design_settings: Mapping[str, Any]
) -> list[str]:
    return skipped_findings(design_settings)


def _sobol_findings(
    extra: Extra, indices: xr.Dataset | None, design_settings: Mapping[str, Any]
) -> list[str]:
    """How an automatically stopped study stopped, and whether each ranking is settled."""
    convergence = extra.get("convergence")
    if convergence is None:
        return skipped_findings(design_settings)
    stop = convergence.attrs.get("stop_message")
    return ([f"The study {stop}."] if stop else []) + list(ranking_sentences(convergence).values())


def _findings_of(findings: Callable[[xr.Dataset], list[str]]) -> Findings:
    """The summary findings of a kind read from its analysis file (``findings(indices)``), or,
    without one, the points a heave bound skipped."""

    def found(
        extra: Extra, indices: xr.Dataset | None, design_settings: Mapping[str, Any]
    ) -> list[str]:
        return skipped_findings(design_settings) if indices is None else findings(indices)

    return found


def sea_state_section(results, indices, outputs, reruns, extra: Extra) -> tuple[list, list]:
    """The operability table of a sea-state grid (seastate-spec §7.1): the cell map and the
    Hs × Tp table of P(unsafe) with its Wilson interval, and the limiting Hs per Tp."""
    limit = float(indices.attrs.get("unsafe_probability_limit", float("nan")))
    level = float(indices.attrs.get("conf_level", 0.95))
    criterion = indices.attrs.get("unsafe_criterion", "collision")
    figures = [
        (
            "Operability",
            [
                embed_figure(
                    f"P(unsafe) per sea state with its {level:.0%} Wilson interval; hatched "
                    "cells are steeper than the limit and not run; the black step is the "
                    "limiting Hs",
                    lambda: plot_operability(indices),
                    "operability",
                )
            ],
        )
    ]
    grid = indices.sortby(["significant_wave_height", "peak_period"])
    periods = [float(v) for v in grid["peak_period"].values]
    rows, keys = [], []
    for hs in grid["significant_wave_height"].values:
        cell = grid.sel(significant_wave_height=hs)
        row = [number_cell(float(hs), 4, strip=True)]
        for tp in periods:
            c = cell.sel(peak_period=tp)
            if not bool(c["admissible"].values):
                row.append(Cell("not run (too steep)", "", "na"))
                continue
            p = float(c["unsafe_probability"].values)
            text = (
                f"{p:.3f} [{float(c['unsafe_probability_low'].values):.3f}, "
                f"{float(c['unsafe_probability_high'].values):.3f}]"
            )
            row.append(Cell(text, repr(p), "ok" if bool(c["operable"].values) else "bad"))
        rows.append(tuple(row))
        keys.append(f"hs-{float(hs):g}")
    rows.append(
        (
            text_cell("limiting Hs [m]"),
            *(
                number_cell(float(v), 4, strip=True)
                for v in grid["limiting_significant_wave_height"].values
            ),
        )
    )
    keys.append("limiting")
    n = int(np.nanmax(np.asarray(indices["n_runs"].values, dtype=float)))
    table = Table(
        "Sea-state table: P(unsafe) [Wilson interval] per significant wave height (rows) and "
        "peak period (columns)",
        ("Hs [m]", *(f"Tp {tp:g} s" for tp in periods)),
        tuple(rows),
        f"Unsafe: {criterion}. Each cell is the share of its {n} wave realisations (the same "
        f"seeds in every cell) in which the disconnection was unsafe, with the {level:.0%} "
        f"Wilson score interval; a cell is operable (green) when the upper end is below "
        f"P* = {limit:g}. The limiting Hs is the largest Hs up to which every cell at that Tp "
        "is operable (0: none). The probabilities hold for this window, RAO and heading only.",
        id="operability",
        keys=tuple(keys),
    )
    return figures, [table]


Section = Callable[..., tuple[list, list]]
Findings = Callable[[Extra, xr.Dataset | None, Mapping[str, Any]], list[str]]


@dataclass(frozen=True)
class KindReport:
    """How the report presents one design kind.

    Attributes
    ----------
    title : str
        The kind in words, under the study's name.
    section : callable or None
        ``(results, indices, outputs, reruns, extra) -> (figures, tables)``; None: the report
        has no section of its own for the kind.
    findings : callable
        ``(extra, indices, design settings) -> sentences`` of the summary.
    base_case : bool
        The base-case figure opens the figures (the designs that hold the base run) when the
        study has no governing run (the paper's formulation); a force-balance study opens
        with its governing run's time history instead (:mod:`recoil_uq.report.governing`).
    lead : callable or None
        ``(results, indices) -> Lead``: the sentences that open the report and the ids of
        the figures that follow them (:mod:`recoil_uq.report.lead`); None: the first
        findings.
    """

    title: str
    section: Section | None = None
    findings: Findings = _skipped_findings
    base_case: bool = False
    lead: KindLead | None = None


#: How the report presents each design kind: one entry per kind.
KIND_REPORTS: dict[str, KindReport] = {
    "sweep": KindReport("one-at-a-time sweeps", sweep_section, base_case=True, lead=sweep_lead),
    "grid": KindReport("full-factorial grid", grid_section, base_case=True),
    "morris": KindReport("Morris screening", morris_section),
    "sobol": KindReport("Sobol' variance-based sensitivity", sobol_section, _sobol_findings),
    "monte_carlo": KindReport("Monte Carlo uncertainty propagation", uncertainty_section),
    "latin_hypercube": KindReport("Latin hypercube uncertainty propagation", uncertainty_section),
    "sea_state_grid": KindReport("sea-state operability: P(unsafe) per Hs × Tp", sea_state_section),
    "settings": KindReport(
        "recoil settings: conditions × settings × uncertainty",
        settings_section,
        _findings_of(settings_findings),
    ),
    "limiting_heave": KindReport(
        "recoil settings in the crew's terms: limiting heave amplitude per setting and period",
        limiting_heave_section,
        _findings_of(limiting_heave_findings),
    ),
}


def kind_report(kind: str) -> KindReport:
    """The :class:`KindReport` of ``kind``; for a kind without one, its name as the title and
    no section."""
    return KIND_REPORTS.get(kind) or KindReport(kind)


def reproduction_section(results: xr.Dataset) -> dict[str, Any] | None:
    """The reproduction of Section 4.4 (tables of published numbers and claims beside ours,
    sweep figures with the published values) as the templates' context; None when the
    results hold fewer than :data:`REPRODUCTION_MIN_SHARE` of the published runs, or ran
    irregular heave or another formulation than the paper's (the paper's runs are all regular
    heave on its own formulation: a force-balance study of the same factors is not a
    reproduction)."""
    options = stored_options(results.attrs)
    if (
        options.get("heave", "regular") != "regular"
        or options.get("formulation", "wang_gao_2019") != "wang_gao_2019"
    ):
        return None
    values = compare_values(results)
    found = float((values["verdict"] != NOT_IN_STUDY).mean())
    if found < REPRODUCTION_MIN_SHARE:
        return None
    claims = evaluate_claims(results)
    value_rows = []
    for row in values.itertuples():
        factor = factor_text(row.factor, row.factor_value)
        digits = 5 if row.output == "discharge_time" else 4
        value_rows.append(
            (
                text_cell(row.source),
                text_cell(row.quantity),
                Cell(factor, sort=repr(row.factor_value)),
                printed_cell(row.paper, row.unit),
                number_cell(row.ours, digits, row.unit),
                number_cell(row.difference, 3, row.unit),
                number_cell(row.tolerance, 2, row.unit, strip=True),
                verdict_cell(row.verdict),
                _reason_cell(row.reason_key, row.reason_title, row.note),
            )
        )
    claim_rows = []
    for row in claims.itertuples():
        claim_rows.append(
            (
                text_cell(row.source),
                text_cell(row.claim),
                text_cell(row.rule, "rule"),
                text_cell(row.ours, "evidence"),
                verdict_cell(row.verdict),
                _reason_cell(row.reason_key, row.reason_title, row.note),
            )
        )
    used = list(dict.fromkeys([*values["reason_key"], *claims["reason_key"]]))
    reasons = [(key, *paper.REASONS[key]) for key in used if key]
    value_table = Table(
        "Published numbers (model-spec §8) beside ours",
        (
            "source",
            "quantity",
            "run",
            "paper",
            "ours",
            "ours − paper",
            "tolerance",
            "verdict",
            "reason / note",
        ),
        tuple(value_rows),
        id="published-values",
        keys=tuple(values["key"]),
    )
    claim_table = Table(
        "Qualitative claims (Secs. 4.3–4.4.6, Conclusion 2) checked by explicit rules",
        ("source", "claim", "rule", "ours", "verdict", "reason / note"),
        tuple(claim_rows),
        id="claims",
        keys=tuple(claims["key"]),
    )

    # figures: our sweeps with the published values as open markers
    figures = []
    for factor, outputs, caption in (
        (
            "phase_deg",
            ("max_clearance", "min_clearance"),
            "Clearance extremes against the phase at disconnection: ours (lines) and "
            "Table 3 (open markers)",
        ),
        (
            "water_depth",
            ("discharge_time",),
            "Mud discharge time against water depth: ours (line) and Table 2 (open markers)",
        ),
        (
            "heave_amplitude",
            ("max_clearance", "min_clearance"),
            "Clearance extremes against heave amplitude: ours and Sec. 4.4.3 (open markers)",
        ),
        (
            "dat_stiffness_factor",
            ("max_clearance", "min_clearance"),
            "Clearance extremes against DAT stiffness: ours and Sec. 4.4.5 / Fig. 9 (open markers)",
        ),
    ):
        table = sweep_table(results, factor)
        if table is None or any(o not in table for o in outputs):
            continue
        reference = paper_sweep_reference(factor, outputs)
        figures.append(
            embed_figure(
                caption,
                lambda table=table, outputs=outputs, reference=reference: plot_sweep_extremes(
                    table, outputs, reference=reference
                ),
                f"reproduction-{factor}",
            )
        )
    tolerance_text = ", ".join(
        f"{name} {amount:g}{' m' if name == 'clearance' else ' s' if name == 'time' else ''}"
        + (" (relative)" if kind == "relative" else "")
        for name, (kind, amount) in paper.TOLERANCES.items()
    )
    return {
        "value_table": value_table,
        "claim_table": claim_table,
        "figures": figures,
        "reasons": reasons,
        "value_counts": summary_counts(values),
        "claim_counts": summary_counts(claims),
        "reference": paper.REFERENCE,
        "tolerances": tolerance_text,
        "significant_fraction": paper.SIGNIFICANT_FRACTION,
        "threshold": significance_threshold(results),
    }


def _reason_cell(key: str, title: str, note: str) -> Cell:
    """The reason of a non-reproduction as a short title (the full text is listed below the
    tables, anchor ``reason-<key>``), with the transcription note."""
    parts = [f"→ {title}" if key else "", note]
    return Cell(
        " · ".join(p for p in parts if p),
        sort=key or note,
        cls="reason",
        href=f"#reason-{key}" if key else "",
    )


def base_case_figure(results: xr.Dataset, reruns: Reruns) -> FigureImage | None:
    """Fig. 9 for the base case run (phase 0°) when the study has one, else None."""
    position = find_run(results, "phase_deg", 0.0)
    if position is None:
        return None
    return embed_figure(
        "Base case (Table 1, phase 0°): clearance LMRP–BOP against time, the "
        "paper's Fig. 9 (run solved again with its time series)",
        lambda: plot_clearance_history(reruns.of([position]), 0),
        "base-case",
    )


def factor_summary(results: xr.Dataset) -> Table:
    """Smallest, largest and number of distinct values of each factor over the runs."""
    rows = []
    for name in FACTORS:
        if name not in results.variables:
            continue
        values = np.asarray(results[name].values, dtype=float)
        distinct = np.unique(np.round(values, 12))  # 25.4 mm and the base 0.0254 m agree
        rows.append(
            (
                text_cell(FACTORS[name].long_name),
                text_cell(name),
                factor_cell(name, float(values.min())),
                factor_cell(name, float(values.max())),
                number_cell(distinct.size, 6),
            )
        )
    return Table(
        "Factors over the runs",
        ("factor", "name in files", "smallest", "largest", "distinct values"),
        tuple(rows),
        _factor_units_note(results),
        id="factors",
    )


def _factor_units_note(results: xr.Dataset) -> str:
    """The unit of each factor row as the table shows it (the factor's display unit)."""
    shown = [
        f"{FACTORS[name].long_name} [{unit_text(FACTORS[name].display_unit or FACTORS[name].unit)}]"
        for name in FACTORS
        if name in results.variables
    ]
    return "units as shown: " + ", ".join(shown)


def acceptance_tables(indices: xr.Dataset) -> list[Table]:
    """P(unsafe) and P(fail) per acceptance check with their Wilson intervals (the
    ``indices.nc`` of an uncertainty study of the force balance); none otherwise."""
    if "unsafe_probability" not in indices:
        return []
    level = float(indices.attrs.get("conf_level", 0.95))
    n = indices.attrs.get("n_used", float("nan"))
    rows = [
        (
            text_cell("unsafe (any check fails)"),
            number_cell(int(indices["n_unsafe"]), 6),
            number_cell(n, 6),
            number_cell(indices["unsafe_probability"].values, 4),
            number_cell(indices["unsafe_probability_low"].values, 4),
            number_cell(indices["unsafe_probability_high"].values, 4),
        )
    ]
    for check in (str(c) for c in indices["check"].values):
        part = indices.sel(check=check)
        rows.append(
            (
                text_cell(f"fails {check}"),
                number_cell(int(part["n_fail"]), 6),
                number_cell(n, 6),
                number_cell(part["fail_probability"].values, 4),
                number_cell(part["fail_probability_low"].values, 4),
                number_cell(part["fail_probability_high"].values, 4),
            )
        )
    return [
        Table(
            "Probability of an unsafe disconnect and of failing each acceptance check",
            ("event", "runs with it", "runs", "probability", "Wilson low", "Wilson high"),
            tuple(rows),
            f"{level:.0%} Wilson score intervals; a run can fail several checks, so the "
            "P(fail) do not add up to P(unsafe). The limits of the checks are listed at "
            "the top of the report.",
            id="acceptance",
            keys=("unsafe", *(str(c) for c in indices["check"].values)),
        )
    ]


#: What each table of acceptance criteria judges, in plain words: (its source, the words).
CRITERIA_WORDS: dict[str, tuple[str, str]] = {
    "rig": (
        "model-spec-rig R4.3",
        "The rig's checks: the tension setting between the RP 16Q minimum with one unit "
        "out and 90 % of the rig's dynamic tension limit; over the result window (the "
        "recoil window, up to the first stroke-limit arrival) the clearance, no top-out "
        "faster than the speed limit, the stroke above its lower limit, each active unit's "
        "force within its rating, no slack tensioner, positive effective tension down to "
        "the LMRP connector (and at the LMRP before the release) and the LMRP speed; then "
        "the settled hang-off: its stroke, clearance and lock band.",
    ),
    "engineering": (
        "model-spec-engineering E8",
        "The engineering formulation's checks, over the whole simulated duration: the "
        "clearance, the stroke positions against both limits (so a slow creep into the "
        "stroke limit fails), the total tensioner force against the dynamic tension limit, "
        "slack tensioners, the effective tension of the two riser springs (and at the LMRP "
        "before the release) and the LMRP speed; no settled state is judged.",
    ),
}


def _limit_cell(values: np.ndarray, unit: str) -> Cell:
    """The limit of a check over the runs (a range when it varies), forces in kN; "–" where
    no run has one (a check that does not apply)."""
    scale, shown = (1e-3, "kN") if unit == "N" else (1.0, "" if unit == "1" else unit)
    if not np.isfinite(values).any():
        return Cell("–", sort="", cls="na")
    low, high = float(np.nanmin(values)) * scale, float(np.nanmax(values)) * scale
    if low == high:
        return number_cell(low, 5, shown, strip=True)
    return Cell(f"{low:.5g} – {high:.5g} {shown}".strip(), sort=repr(low), cls="num")


def formulation_statement(results: xr.Dataset) -> dict[str, Any]:
    """Which formulation the study ran and, in plain words, what it can and cannot say
    (issue 10; model-spec-engineering): ``{"name", "title", "can", "cannot", "limits",
    "criteria", "criteria_text"}`` with ``limits`` the table of the acceptance checks of the
    results' criteria and the limits the runs used, ``criteria`` those criteria ("rig" or
    "engineering", :func:`~recoil_uq.report.governing.stored_criteria`) and
    ``criteria_text`` what they judge, in plain words (force balance; None, None and "" for
    the paper's formulation, whose one check is the collision margin)."""
    options = stored_options(results.attrs)
    formulation = str(options.get("formulation", "wang_gao_2019"))
    margin = float(results.attrs.get("collision_margin", options.get("collision_margin", 0.0)))
    if formulation != "force_balance":
        return {
            "name": formulation,
            "title": "Formulation: the paper's (Wang & Gao 2019)",
            "can": (
                "It reproduces the paper's model: clearance histories, their extremes and "
                "how they depend on the factors, to compare with the published numbers."
            ),
            "cannot": (
                "It cannot say whether a disconnect is safe. The tensioner preload "
                "cancels by construction (no overpull lifts the riser), there is no "
                "anti-recoil system, raising the tension setting changes only the "
                "spring stiffness, and the one check is downward clearance (minimum "
                f'clearance below {margin:g} m). A "collision" in this report, even '
                "in every run, is an artefact of the formulation, not a finding about "
                'the riser: run formulation = "force_balance" for that.'
            ),
            "limits": None,
            "criteria": None,
            "criteria_text": "",
        }
    ars = bool(options.get("anti_recoil", False))
    criteria = stored_criteria(results.attrs) or LEGACY_CRITERIA
    source, words = CRITERIA_WORDS[criteria]
    rows, keys = [], []
    for check, record in CHECK_TABLES[criteria].items():
        if f"limit_{check}" not in results:
            continue
        value, unit = record.value, record.unit
        passes = np.asarray(results[f"pass_{check}"].values, dtype=bool)
        rows.append(
            (
                text_cell(check),
                text_cell(METRICS[value].long_name),
                text_cell(value),
                _limit_cell(np.asarray(results[f"limit_{check}"].values, dtype=float), unit),
                number_cell(int((~passes & succeeded(results)).sum()), 6),
            )
        )
        keys.append(check)
    limits = Table(
        f"Acceptance checks ({source}, the {criteria} criteria) and the limits these runs used",
        ("check", "quantity", "output", "limit", "runs failing"),
        tuple(rows),
        "A run is safe when every check passes; margins ≥ 0 pass. "
        "The limits are the solver's defaults unless the study's [solver] table "
        "sets them; docs/engineering.md says which are guesses to replace with "
        "project data.",
        id="limits",
        keys=tuple(keys),
    )
    return {
        "name": formulation,
        "title": "Formulation: force balance (model-spec-engineering)",
        "can": (
            "The tensioner is given by its tension setting (overpull, stroke limits, "
            "the gas law at the setting)"
            + (
                ", with the anti-recoil valve closing after the disconnect"
                if ars
                else ", without an anti-recoil system"
            )
            + f"; every run is judged by the {len(rows)} acceptance checks of the "
            f"{criteria} criteria below, so the report can say which disconnects are safe "
            "under these limits and which check fails first."
        ),
        "criteria": criteria,
        "criteria_text": f"Acceptance criteria: {criteria} ({source}). {words}"
        + (
            ""
            if "criteria" in results.attrs or "criteria" in options
            else " These results predate the choice of criteria (they carry no "
            "criteria attribute), so they were judged by E8's checks."
        ),
        "cannot": (
            "Its verdicts are only as good as the limits and the rig data: the "
            "defaults are generic (RP 16Q practice and guesses, see "
            "docs/engineering.md), not a particular rig's tensioners, valve or riser. "
            "It has no BOP contact model: after a re-contact the motion is not "
            "physical, only the re-contact time and speed are."
        ),
        "limits": limits,
    }
