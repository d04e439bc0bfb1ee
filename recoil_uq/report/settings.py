"""The report section of a recoil-settings study: the recommended-settings table (one row per
condition), the settings plane of each condition, and every setting's numbers."""

from __future__ import annotations

import numpy as np
import xarray as xr

from recoil_uq.model.metrics import CHECK_TABLES
from recoil_uq.report.figures.settings import condition_text, plot_settings_plane
from recoil_uq.report.governing import LEGACY_CRITERIA
from recoil_uq.report.page import (
    Cell,
    Table,
    embed_figure,
    factor_cell,
    factor_header,
    number_cell,
    text_cell,
)
from recoil_uq.study.settings import factor_names_of

__all__ = ["settings_section", "settings_findings", "limit_text", "checks_text"]


def _margin_cell(value: float, unit: str) -> Cell:
    """A margin in its unit, forces in MN."""
    if unit == "N":
        return number_cell(value / 1e6, 3, "MN")
    return number_cell(value, 3, unit)


def checks_text(checks: list[str], criteria: str) -> str:
    """The sentence of a note on the acceptance checks among ``checks``: each with what
    passing means (its record's ``meaning`` in the table of ``criteria``; E8's for results
    older than the choice); "" when there is none."""
    table = CHECK_TABLES.get(criteria) or CHECK_TABLES[LEGACY_CRITERIA]
    known = [f"{k} = {table[k].meaning}" for k in checks if k in table]
    return f" The checks: {'; '.join(known)}." if known else ""


def _criterion_text(ds: xr.Dataset) -> str:
    level = f"{float(ds.attrs.get('conf_level', 0.95)):.0%}"
    if ds.attrs.get("criterion") == "probability":
        return (
            f"a setting is feasible when the upper end of the {level} Wilson interval of "
            f"P(unsafe) is below {float(ds.attrs['unsafe_probability_limit']):g}"
        )
    return "a setting is feasible when every check passes in every run"


def limit_text(ds: xr.Dataset, condition: int) -> str:
    """What limits the condition's recommendation, or why nothing is feasible, in words."""
    part = ds.isel(condition=condition)
    n_settings = ds.sizes["setting"]
    if int(part["recommended_setting"].values) >= 0:
        check = str(part["recommended_limiting_check"].values)
        share = float(part["recommended_normalised_margin"].values)
        scale = (
            str(ds["check_scale"].sel(check=check).values)
            if "check_scale" in ds.coords
            else "its limit"
        )
        return f"{check} is the closest to failing: {share:.1%} of {scale} left"
    check = str(part["blocking_check"].values)
    blocked = int(part["blocked_settings"].values)
    if check == "combined":
        return (
            "none feasible: no single check rules a setting out, but together they "
            "exceed the criterion at every setting"
        )
    if blocked == n_settings:
        return f"none feasible: {check} fails at every setting"
    return (
        f"none feasible: {check} rules out {blocked} of {n_settings} settings, other "
        "checks the rest"
    )


def settings_findings(ds: xr.Dataset) -> list[str]:
    """Sentences for the report's summary: how many conditions have a feasible setting, the
    tightest recommendation, and every condition where none is feasible, with the reason."""
    n = ds.sizes["condition"]
    rec = np.asarray(ds["recommended_setting"].values)
    runs = int(ds.attrs.get("runs_per_setting", 0))
    lines = [
        f"{int((rec >= 0).sum())} of {n} conditions have a feasible setting "
        f"({_criterion_text(ds)}, over {runs} runs per setting)."
    ]
    if (rec >= 0).any():
        margins = np.where(rec >= 0, np.asarray(ds["recommended_normalised_margin"].values), np.inf)
        c = int(np.argmin(margins))
        lines.append(
            f"The tightest recommendation is at {condition_text(ds, c)}: {limit_text(ds, c)}."
        )
    for c in np.flatnonzero(rec < 0):
        lines.append(f"At {condition_text(ds, int(c))}: {limit_text(ds, int(c))}.")
    return lines


def _recommendation_table(ds: xr.Dataset) -> Table:
    conditions, settings = factor_names_of(ds, "condition"), factor_names_of(ds, "setting")
    checks = [str(k) for k in ds["check"].values]
    units = [str(u) for u in ds["check_units"].values]
    rows = []
    for c in range(ds.sizes["condition"]):
        part = ds.isel(condition=c)
        rec = int(part["recommended_setting"].values)
        row = [factor_cell(n, float(part[n].values)) for n in conditions]
        row.append(
            text_cell(
                f"{int(part['n_feasible'].values)} of {ds.sizes['setting']}",
                "ok" if rec >= 0 else "bad",
            )
        )
        if rec >= 0:
            row += [factor_cell(n, float(part[f"recommended_{n}"].values)) for n in settings]
            row.append(number_cell(part["recommended_normalised_margin"].values, 3))
            s = part.isel(setting=rec)
            row.append(
                text_cell(
                    f"{float(s['unsafe_probability'].values):.3g} "
                    f"[{float(s['unsafe_probability_low'].values):.3g}, "
                    f"{float(s['unsafe_probability_high'].values):.3g}]"
                )
            )
        else:
            row += [Cell("–", "", "na") for _ in settings] + [Cell("–", "", "na")] * 2
        row.append(text_cell(limit_text(ds, c), "ok" if rec >= 0 else "bad"))
        row += [
            _margin_cell(v, u)
            for v, u in zip(np.asarray(part["recommended_worst_margin"].values), units)
        ]
        rows.append(tuple(row))
    columns = (
        *(factor_header(n) for n in conditions),
        "feasible settings",
        *(f"recommended {factor_header(n)}" for n in settings),
        "smallest margin / limit",
        "P(unsafe) [interval]",
        "what limits it",
        *(f"{k} margin" for k in checks),
    )
    note = (
        f"{_criterion_text(ds)}; of the feasible settings the one with the largest "
        "smallest margin is recommended, each margin divided by its check's limit (for a "
        "limit of 0 N by the largest force limit, the dynamic tension limit), ties going "
        "to the next smallest margin. Margins are the worst over the "
        f"{int(ds.attrs.get('runs_per_setting', 0))} runs of each setting "
        f"({ds.attrs.get('uncertainty_factors', '')}); ≥ 0 passes."
        + checks_text(checks, str(ds.attrs.get("criteria", "")))
    )
    return Table(
        "Recommended settings, one row per condition",
        columns,
        tuple(rows),
        note,
        id="recommended-settings",
    )


def _all_settings_table(ds: xr.Dataset) -> Table:
    conditions, settings = factor_names_of(ds, "condition"), factor_names_of(ds, "setting")
    rows = []
    for c in range(ds.sizes["condition"]):
        part = ds.isel(condition=c)
        for s in range(ds.sizes["setting"]):
            cell = part.isel(setting=s)
            feasible = bool(cell["feasible"].values)
            rows.append(
                (
                    *(factor_cell(n, float(part[n].values)) for n in conditions),
                    *(factor_cell(n, float(cell[n].values)) for n in settings),
                    number_cell(int(cell["n_unsafe"].values), 6),
                    number_cell(cell["unsafe_probability"].values, 3),
                    number_cell(cell["unsafe_probability_high"].values, 3),
                    text_cell(str(cell["first_failing_check"].values) or "–"),
                    number_cell(cell["smallest_normalised_margin"].values, 3),
                    text_cell(str(cell["limiting_check"].values)),
                    text_cell("yes" if feasible else "no", "ok" if feasible else "bad"),
                )
            )
    columns = (
        *(factor_header(n) for n in conditions),
        *(factor_header(n) for n in settings),
        "unsafe runs",
        "P(unsafe)",
        "Wilson high",
        "first failing check",
        "smallest margin / limit",
        "limiting check",
        "feasible",
    )
    return Table(
        "Every setting of every condition",
        columns,
        tuple(rows),
        f"{int(ds.attrs.get('runs_per_setting', 0))} runs per setting; the first "
        "failing check is the one that most often fails first in the unsafe runs",
        id="all-settings",
    )


def settings_section(results, indices, outputs, reruns, extra) -> tuple[list, list]:
    """A recoil-settings study: the table of recommended settings, the settings plane of each
    condition and every setting's P(unsafe) and margins."""
    group = []
    for c in range(indices.sizes["condition"]):
        group.append(
            embed_figure(
                f"Settings at {condition_text(indices, c)}: colour = the check that fails first, "
                "black outline = feasible settings, ★ = recommended; each cell gives its unsafe "
                "runs out of all",
                lambda c=c: plot_settings_plane(indices, c),
                f"settings-plane-{c}",
            )
        )
    return (
        [("Settings plane per condition", group)],
        [_recommendation_table(indices), _all_settings_table(indices)],
    )
