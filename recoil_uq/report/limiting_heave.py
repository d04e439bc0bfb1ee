"""The report section of the settings study in the crew's terms (model-spec-rig R5): the table
of A_lim per heave period for every row, T_op and setting, the recommended setting per row
with every margin, the margins at A_lim of every cell, and per row the A_lim map."""

from __future__ import annotations

import numpy as np
import xarray as xr

from recoil_uq.model.params import KIP
from recoil_uq.report.figures.limiting_heave import plot_limiting_heave, row_text, setting_text
from recoil_uq.report.page import Cell, Table, embed_figure, number_cell, text_cell
from recoil_uq.report.settings import checks_text
from recoil_uq.study.settings import factor_names_of

__all__ = ["limiting_heave_section", "limiting_heave_findings"]

_NA = Cell("–", "", "na")


def _margin_cell(value: float, unit: str) -> Cell:
    """A margin in its unit, forces in kN."""
    if unit == "N":
        return number_cell(value / 1e3, 4, "kN")
    return number_cell(value, 3, unit)


def _periods(ds: xr.Dataset) -> list[float]:
    return [float(t) for t in ds["heave_period"].values]


def _cell(ds: xr.Dataset, c: int, s: int, p: int) -> Cell:
    """``"1.25 · clearance @ 90° (3/12)"``: A_lim, then what fails first above it."""
    part = ds.isel(condition=c, setting=s, period=p)
    value = float(part["limiting_amplitude"].values)
    flags = str(part["flags"].values)
    text = f"{value:.2f}"
    if not bool(part["at_cap"].values):
        check = str(part["governing_check"].values)
        phase = float(part["governing_phase"].values)
        share = float(part["governing_failing_fraction"].values)
        text += (
            f" · {check} @ {phase:g}° ({round(share * ds.attrs['phases'])}/{ds.attrs['phases']})"
        )
    if flags:
        text += f" [{flags}]"
    return Cell(text, repr(value), "ok" if value > 0 else "bad")


def _row_cells(ds: xr.Dataset, c: int) -> list[Cell]:
    part = ds.isel(condition=c)
    cells = [number_cell(float(part[n].values), 5, strip=True) for n in factor_names_of(ds, "row")]
    top = float(part["operating_tension"].values)
    return [*cells, number_cell(top / 1e3, 5, strip=True), number_cell(top / KIP, 5, strip=True)]


def _row_headers(ds: xr.Dataset) -> list[str]:
    units = [str(ds[n].attrs.get("units", "")) for n in factor_names_of(ds, "row")]
    heads = [
        f"{n.replace('_', ' ')} [{u}]" if u else n.replace("_", " ")
        for n, u in zip(factor_names_of(ds, "row"), units)
    ]
    return [*heads, "T_op [kN]", "T_op [kips]"]


def _inadmissible_text(ds: xr.Dataset, c: int) -> str:
    part = ds.isel(condition=c)
    return (
        f"no admissible setting on this rig: T_min {float(part['minimum_tension_kips'].values):.1f}"
        f" kips rounds up to T_op {float(part['operating_tension_kips'].values):.0f} kips, above "
        f"setting_dtl_fraction·DTL {float(part['setting_limit'].values) / KIP:.0f} kips"
    )


def _crew_table(ds: xr.Dataset) -> Table:
    periods = _periods(ds)
    rows, keys = [], []
    for c in range(ds.sizes["condition"]):
        head = _row_cells(ds, c)
        if not bool(ds["admissible"].values[c]):
            rows.append(
                (*head, text_cell(_inadmissible_text(ds, c), "bad"), *([_NA] * len(periods)), _NA)
            )
            keys.append(f"c{c}")
            continue
        for s in range(ds.sizes["setting"]):
            smallest = float(np.min(ds["limiting_amplitude"].values[c, s]))
            rows.append(
                (
                    *head,
                    text_cell(setting_text(ds, s)),
                    *(_cell(ds, c, s, p) for p in range(len(periods))),
                    number_cell(smallest, 3),
                )
            )
            keys.append(f"c{c}-s{s}")
    n = int(ds.attrs.get("phases", 0))
    note = (
        "A_lim [m] per heave period by the grid rule (rig R5.1): the grid amplitudes "
        f"{ds.attrs.get('amplitude_grid', '')} ({ds.attrs.get('heave_bound', '')}) are run at "
        f"{n} heave phases each; A_lim is the largest amplitude up to which every amplitude "
        "passes every check at every phase (0: the first fails; 'cap': all pass, A_lim = "
        "A_max); Hs_x = 2·A_lim is the significant heave it stands for (R6). After A_lim: the "
        "check and phase of the worst phase at the first failing amplitude and the fraction "
        f"k/{n} of its failing phases, a share of a deterministic grid, not a probability. "
        "'not monotone': a larger amplitude passes again; 'near resonance': the settled "
        "(hang-off) verdicts of the cell are equivalent-linear estimates. T_op is T_min (RP 16Q "
        "with one unit out) rounded up to 10 kips."
    )
    return Table(
        "Limiting heave amplitude A_lim per heave period, every row and setting",
        (
            *_row_headers(ds),
            "setting",
            *(f"T {t:g} s: A_lim [m]" for t in periods),
            "smallest A_lim [m]",
        ),
        tuple(rows),
        note,
        id="limiting-heave",
        keys=tuple(keys),
    )


def _recommended_table(ds: xr.Dataset) -> Table:
    periods, checks = _periods(ds), [str(k) for k in ds["check"].values]
    units = [str(u) for u in ds["check_units"].values]
    rows = []
    for c in range(ds.sizes["condition"]):
        head = _row_cells(ds, c)
        part = ds.isel(condition=c)
        best = int(part["recommended_setting"].values)
        if not bool(part["admissible"].values):
            verdict = _inadmissible_text(ds, c)
        elif best < 0:
            verdict = "no setting holds the first grid amplitude at every period"
        if best < 0:
            rows.append(
                (*head, text_cell(verdict, "bad"), *([_NA] * (len(periods) + 2 + len(checks))))
            )
            continue
        cell = part.isel(setting=best)
        limits = np.asarray(cell["limiting_amplitude"].values, dtype=float)
        p = int(np.argmin(limits))
        at = cell.isel(period=p)
        rows.append(
            (
                *head,
                text_cell(setting_text(ds, best), "ok"),
                *(_cell(ds, c, best, q) for q in range(len(periods))),
                text_cell(f"T {periods[p]:g} s"),
                text_cell(
                    f"{at['limit_worst_check'].values} @ {float(at['limit_worst_phase'].values):g}°"
                ),
                *(
                    _margin_cell(v, u)
                    for v, u in zip(np.asarray(at["margin_at_limit"].values), units)
                ),
            )
        )
    return Table(
        "Recommended setting per row: the largest smallest A_lim over the periods",
        (
            *_row_headers(ds),
            "recommended setting",
            *(f"T {t:g} s: A_lim [m]" for t in periods),
            "governing period",
            "closest at A_lim (check @ worst phase)",
            *(f"{k} margin at A_lim" for k in checks),
        ),
        tuple(rows),
        "Of the settings of a row, the one whose smallest A_lim over the heave periods is the "
        "largest (ties: the larger sum over the periods, then the first listed). Its margins "
        "are the worst over the phases at A_lim of its governing period (the period with the "
        f"smallest A_lim); ≥ 0 passes.{checks_text(checks, str(ds.attrs.get('criteria', '')))}",
        id="recommended-limiting-heave",
    )


def _margins_table(ds: xr.Dataset) -> Table:
    periods, checks = _periods(ds), [str(k) for k in ds["check"].values]
    units = [str(u) for u in ds["check_units"].values]
    rows = []
    for c in np.flatnonzero(np.asarray(ds["admissible"].values, dtype=bool)):
        head = _row_cells(ds, int(c))
        for s in range(ds.sizes["setting"]):
            for p in range(len(periods)):
                at = ds.isel(condition=int(c), setting=s, period=p)
                margins = np.asarray(at["margin_at_limit"].values)
                rows.append(
                    (
                        *head,
                        text_cell(setting_text(ds, s)),
                        number_cell(periods[p], 3, strip=True),
                        number_cell(float(at["limiting_amplitude"].values), 3),
                        text_cell(str(at["limit_worst_check"].values) or "–"),
                        number_cell(float(at["limit_worst_phase"].values), 3, strip=True),
                        *(_margin_cell(v, u) for v, u in zip(margins, units)),
                    )
                )
    return Table(
        "Every margin at A_lim: the worst over the phases of each check",
        (
            *_row_headers(ds),
            "setting",
            "T [s]",
            "A_lim [m]",
            "closest check",
            "worst phase [°]",
            *(f"{k} margin" for k in checks),
        ),
        tuple(rows),
        "At A_lim of each cell (none where A_lim = 0): the smallest margin of each check over the "
        "phase grid, ≥ 0 passes; the closest check is the one with the smallest normalised "
        "margin, at its worst phase.",
        id="limiting-heave-margins",
    )


def limiting_heave_section(results, indices, outputs, reruns, extra) -> tuple[list, list]:
    """A limiting-heave study: per row the A_lim map, the crew's table, the recommendation per
    row and every margin at A_lim."""
    group = [
        embed_figure(
            f"A_lim per setting and heave period at {row_text(indices, c)}: the colour and number "
            "give A_lim [m] ('cap': every grid amplitude passed, '~' not monotone, 'r' near "
            "resonance); ★ the recommended setting",
            lambda c=c: plot_limiting_heave(indices, c),
            f"limiting-heave-{c}",
        )
        for c in np.flatnonzero(np.asarray(indices["admissible"].values, dtype=bool))
    ]
    return (
        [("Limiting heave per row", group)],
        [_crew_table(indices), _recommended_table(indices), _margins_table(indices)],
    )


def limiting_heave_findings(ds: xr.Dataset) -> list[str]:
    """Sentences of the report's summary: per row its recommended setting and smallest A_lim
    with what governs it, the rows with no admissible setting, and how the phases count."""
    lines = []
    periods = _periods(ds)
    for c in range(ds.sizes["condition"]):
        part = ds.isel(condition=c)
        where = row_text(ds, c)
        if not bool(part["admissible"].values):
            lines.append(f"{row_text(ds, c, tension=False)}: {_inadmissible_text(ds, c)}.")
            continue
        best = int(part["recommended_setting"].values)
        if best < 0:
            checks = [str(k) for k in np.asarray(part["governing_check"].values).ravel() if k]
            common = max(set(checks), key=checks.count) if checks else "–"
            lines.append(
                f"At {where} no setting holds A = {float(ds['heave_amplitude'].values[0, 0]):g} m "
                f"at every heave period; most often governing: {common}."
            )
            continue
        cell = part.isel(setting=best)
        limits = np.asarray(cell["limiting_amplitude"].values, dtype=float)
        p = int(np.argmin(limits))
        at = cell.isel(period=p)
        n_phi = int(ds.attrs.get("phases", 0))
        if bool(at["at_cap"].values):
            governs = "where every grid amplitude up to A_max passes"
        else:
            failing = round(float(at["governing_failing_fraction"]) * n_phi)
            governs = (
                f"above which {at['governing_check'].values} fails first, worst at "
                f"{float(at['governing_phase']):g}° ({failing}/{n_phi} phases)"
            )
        lines.append(
            f"At {where} the best setting is {setting_text(ds, best)}: A_lim ≥ {limits[p]:.2f} m "
            f"(Hs_x {2 * limits[p]:.2f} m) at every heave period {min(periods):g}–"
            f"{max(periods):g} s, smallest at T {periods[p]:g} s, {governs}."
        )
    lines.append(
        f"The {int(ds.attrs.get('phases', 0))} heave phases of each amplitude are a "
        "deterministic grid: each cell reports its worst phase and the fraction of failing "
        "phases, not a probability."
    )
    return lines
