"""Key figures of a night's studies and the drift flags between two nights.

:func:`key_figures` extracts what the nightly history tracks of one study (base-case
clearances, extremes, P(collision), the sensitivity rankings, ...); :func:`compare_figures`
flags every figure that moved beyond its tolerance since the previous night, and
:func:`night_drift` does so for all studies of a night (a study that did not finish is
drift too).

Sobol' indices carry their confidence intervals (half-widths ``c``) into the history, and
a change is drift only where the intervals say it is real: an S1 or ST that moved by
|Δ| drifts when |Δ| > ``index`` *and* |Δ| > sqrt(c_before² + c_now²) (the half-width, at
the same level, of the difference of two independent estimates); so a change inside both
intervals (|Δ| <= min(c_before, c_now)) is never drift. A changed ST ranking drifts only
when two factors that swapped places are told apart by their intervals in one of the two
nights (|ST_a - ST_b| > sqrt(c_a² + c_b²)). Figures without intervals (history written
before) are compared by their tolerance alone (docs/nightly.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.model.metrics import METRICS, succeeded
from recoil_uq.report.figures.limiting_heave import row_text, setting_text
from recoil_uq.report.reproduction import find_run
from recoil_uq.study.settings import factor_names_of

__all__ = ["key_figures", "compare_figures", "night_drift", "DEFAULT_TOLERANCES", "KEY_FIGURES"]

#: Drift tolerances when the configuration does not set them (recoil_uq.nightly.config).
DEFAULT_TOLERANCES: dict[str, float] = {
    "clearance": 0.005,
    "time": 0.05,
    "probability": 0.01,
    "index": 0.02,
    "effect": 0.02,
    "ranking": 3,
    "failed": 0,
}


def _number(value: Any) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _figure(
    label: str, value: Any, unit: str, tolerance: str, *, headline: bool = False, **extra: Any
) -> dict[str, Any]:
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
    return {
        "label": label,
        "value": value,
        "unit": unit,
        "tolerance": tolerance,
        "headline": headline,
        **extra,
    }


def _ranking(values: np.ndarray, factors: list[str]) -> list[str]:
    order = sorted(
        range(len(factors)), key=lambda i: (-values[i] if np.isfinite(values[i]) else math.inf, i)
    )
    return [factors[i] for i in order]


def _headline_output(outputs: list[str]) -> str | None:
    for name in ("min_clearance", "max_clearance"):
        if name in outputs:
            return name
    return outputs[0] if outputs else None


def key_figures(results: xr.Dataset, indices: xr.Dataset) -> dict[str, dict[str, Any]]:
    """The figures of one study that the nightly history tracks, by key.

    Each is ``{"label", "value", "unit", "tolerance", "headline"}``: ``tolerance`` names the
    drift tolerance that applies (:data:`DEFAULT_TOLERANCES`), ``headline`` marks the few
    shown in the overview of ``index.html``; a ranking's value is the list of factors (or
    groups) from the most to the least influential. The runs and failed runs of every study,
    then the figures of its design kind (:data:`KEY_FIGURES`; the base case alone for a kind
    without an entry).
    """
    figures: dict[str, dict[str, Any]] = {}
    n = results.sizes["sample"]
    ok = succeeded(results)
    figures["n_runs"] = _figure("runs", n, "", "runs")
    figures["n_failed"] = _figure("failed runs", int((~ok).sum()), "", "failed")
    kind = str(indices.attrs.get("kind", results.attrs.get("design_kind", "")))
    figures.update(KEY_FIGURES.get(kind, _base_only)(results, indices, ok))
    return figures


def _base_case(results: xr.Dataset, headline: bool = False) -> dict[str, dict[str, Any]]:
    """The clearances of the base case (every factor at its base), when the study ran it;
    ``headline``: its max and min clearance are headlines."""
    figures = {}
    base = find_run(results, "phase_deg", 0.0)
    if base is not None:
        for name, label in (
            ("max_clearance", "base case: max clearance"),
            ("time_of_max_clearance", "base case: time of max clearance"),
            ("min_clearance", "base case: min clearance"),
            ("time_of_min_clearance", "base case: time of min clearance"),
        ):
            if name in results.data_vars:
                figures[f"base.{name}"] = _figure(
                    label,
                    results[name].values[base],
                    METRICS[name].unit,
                    "time" if "time" in name else "clearance",
                    headline=headline and name in ("max_clearance", "min_clearance"),
                )
    return figures


def _base_only(results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray) -> dict[str, Any]:
    return _base_case(results)


def _extremes(results: xr.Dataset, ok: np.ndarray, headline: bool) -> dict[str, Any]:
    """The extremes over the runs of a sweep or grid, and the shares of colliding and unsafe
    runs; ``headline``: the lowest min clearance and the unsafe share are headlines."""
    figures: dict[str, dict[str, Any]] = {}
    if not ok.any():
        return figures
    for name, label, pick in (
        ("max_clearance", "largest max clearance", np.nanmax),
        ("min_clearance", "lowest min clearance", np.nanmin),
    ):
        if name in results.data_vars:
            values = np.asarray(results[name].values, dtype=float)[ok]
            figures[f"extreme.{name}"] = _figure(
                label,
                pick(values),
                "m",
                "clearance",
                headline=headline and name == "min_clearance",
            )
    if "collision" in results.data_vars:
        share = float(np.mean(np.asarray(results["collision"].values, dtype=bool)[ok]))
        figures["collision_share"] = _figure("share of runs that collide", share, "", "probability")
    if "safe" in results.data_vars:  # force balance: the acceptance checks (E8)
        share = float(np.mean(~np.asarray(results["safe"].values, dtype=bool)[ok]))
        figures["unsafe_share"] = _figure(
            "share of runs failing an acceptance check",
            share,
            "",
            "probability",
            headline=headline,
        )
    return figures


def _sweep_figures(results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray) -> dict[str, Any]:
    return {**_base_case(results, headline=True), **_extremes(results, ok, headline=False)}


def _grid_figures(results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray) -> dict[str, Any]:
    return {**_base_case(results), **_extremes(results, ok, headline=True)}


def _outputs(indices: xr.Dataset) -> list[str]:
    return [str(o) for o in indices["output"].values] if "output" in indices.coords else []


def _morris_figures(results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray) -> dict[str, Any]:
    """The ranking by mu* of each output and each mu*, relative to the largest."""
    figures = _base_case(results)
    outputs = _outputs(indices)
    headline = _headline_output(outputs)
    factors = [str(f) for f in indices["factor"].values]
    for output in outputs:
        values = np.asarray(indices["mu_star"].sel(output=output).values, dtype=float)
        figures[f"ranking.mu_star.{output}"] = _figure(
            f"ranking by mu* of {output}",
            _ranking(values, factors),
            "",
            "ranking",
            headline=output == headline,
        )
        scale = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 1.0
        for factor, value in zip(factors, values):
            figures[f"mu_star.{output}.{factor}"] = _figure(
                f"mu* of {output}: {factor}",
                value / scale if scale > 0 else value,
                "of the largest",
                "effect",
            )
    return figures


def _sobol_figures(results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray) -> dict[str, Any]:
    """The ranking by ST of each output with its intervals, each ST and each S1 with theirs."""
    figures = _base_case(results)
    outputs = _outputs(indices)
    headline = _headline_output(outputs)
    factors = [str(f) for f in indices["factor"].values]
    for output in outputs:
        values = np.asarray(indices["ST"].sel(output=output).values, dtype=float)
        confs = {
            name: np.asarray(indices[f"{name}_conf"].sel(output=output).values, dtype=float)
            for name in ("S1", "ST")
        }
        figures[f"ranking.ST.{output}"] = _figure(
            f"ranking by ST of {output}",
            _ranking(values, factors),
            "",
            "ranking",
            headline=output == headline,
            intervals={
                f: [_number(v), _number(c)] for f, v, c in zip(factors, values, confs["ST"])
            },
        )
        for j, (factor, value) in enumerate(zip(factors, values)):
            figures[f"ST.{output}.{factor}"] = _figure(
                f"ST of {output}: {factor}",
                value,
                "",
                "index",
                conf=_number(confs["ST"][j]),
            )
        first = np.asarray(indices["S1"].sel(output=output).values, dtype=float)
        for j, (factor, value) in enumerate(zip(factors, first)):
            figures[f"S1.{output}.{factor}"] = _figure(
                f"S1 of {output}: {factor}",
                value,
                "",
                "index",
                conf=_number(confs["S1"][j]),
            )
    return figures


def _uncertainty_figures(
    results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray
) -> dict[str, Any]:
    """P(collision), P(unsafe) and P(fail) per check, the mean and the 5 % and 95 % quantiles
    of each output in m or s."""
    figures = _base_case(results)
    if "collision_probability" in indices:
        figures["collision_probability"] = _figure(
            "P(collision)",
            indices["collision_probability"].values,
            "",
            "probability",
            headline="unsafe_probability" not in indices,
        )
    if "unsafe_probability" in indices:  # force balance: P(unsafe), P(fail) per check
        figures["unsafe_probability"] = _figure(
            "P(unsafe)", indices["unsafe_probability"].values, "", "probability", headline=True
        )
        for check in (str(c) for c in indices["check"].values):
            figures[f"fail_probability.{check}"] = _figure(
                f"P(fail {check})",
                indices["fail_probability"].sel(check=check).values,
                "",
                "probability",
            )
    quantiles = indices["quantile"].values if "quantile" in indices.coords else []
    for output in _outputs(indices):
        unit = str(results[output].attrs.get("units", "")) if output in results else ""
        tolerance = "time" if unit == "s" else "clearance" if unit == "m" else "probability"
        if unit not in ("m", "s"):
            continue  # e.g. velocities: no declared tolerance
        figures[f"mean.{output}"] = _figure(
            f"mean {output}", indices["mean"].sel(output=output).values, unit, tolerance
        )
        for q in quantiles:
            if float(q) in (0.05, 0.95):
                figures[f"quantile_{float(q):g}.{output}"] = _figure(
                    f"{float(q):.0%} quantile of {output}",
                    indices["quantiles"].sel(output=output, quantile=q).values,
                    unit,
                    tolerance,
                )
    return figures


def _settings_figures(results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray) -> dict[str, Any]:
    return {**_base_case(results), **_recommendations(indices)}


def _recommendations(ds: xr.Dataset) -> dict[str, dict[str, Any]]:
    """A settings study's recommendation per condition, as text: any change is drift."""
    conditions, settings = factor_names_of(ds, "condition"), factor_names_of(ds, "setting")
    figures = {}
    for c in range(ds.sizes["condition"]):
        where = ", ".join(f"{n}={float(ds[n].values[c]):g}" for n in conditions) or "base"
        if int(ds["recommended_setting"].values[c]) >= 0:
            value = ", ".join(f"{n}={float(ds[f'recommended_{n}'].values[c]):g}" for n in settings)
        else:
            value = f"none feasible ({ds['blocking_check'].values[c]})"
        figures[f"recommendation.{where}"] = _figure(
            f"recommended setting at {where}", value, "", "recommendation"
        )
    figures["feasible_conditions"] = _figure(
        "conditions with a feasible setting",
        int((ds["n_feasible"].values > 0).sum()),
        "",
        "recommendation",
        headline=True,
    )
    return figures


def _limiting_heave_figures(
    results: xr.Dataset, indices: xr.Dataset, ok: np.ndarray
) -> dict[str, dict[str, Any]]:
    """A limiting-heave study (rig R5): per row its recommended setting and that setting's
    A_lim per heave period (grid values: any change is drift), and the admissible rows."""
    figures = _base_case(results)
    for c in range(indices.sizes["condition"]):
        where = row_text(indices, c)
        best = int(indices["recommended_setting"].values[c])
        if not bool(indices["admissible"].values[c]):
            value = "no admissible setting"
        elif best < 0:
            value = "none holds the first amplitude at every period"
        else:
            limits = indices["limiting_amplitude"].values[c, best]
            value = f"{setting_text(indices, best)}: A_lim " + ", ".join(
                f"{a:g}" for a in np.asarray(limits, dtype=float)
            )
        figures[f"recommendation.{where}"] = _figure(
            f"recommended setting and its A_lim per period at {where}", value, "", "recommendation"
        )
    figures["admissible_rows"] = _figure(
        "rows with an admissible tension setting",
        int(np.asarray(indices["admissible"].values, dtype=bool).sum()),
        "",
        "recommendation",
        headline=True,
    )
    return figures


#: The key figures of each design kind, one function per kind ``(results, indices, ok) ->
#: figures``, each beginning with the base case (:func:`key_figures` adds the run counts).
KEY_FIGURES: dict[str, Callable[[xr.Dataset, xr.Dataset, np.ndarray], dict[str, Any]]] = {
    "sweep": _sweep_figures,
    "grid": _grid_figures,
    "morris": _morris_figures,
    "sobol": _sobol_figures,
    "monte_carlo": _uncertainty_figures,
    "latin_hypercube": _uncertainty_figures,
    "sea_state_grid": _base_only,
    "settings": _settings_figures,
    "limiting_heave": _limiting_heave_figures,
}


def compare_figures(
    previous: Mapping[str, Mapping[str, Any]],
    current: Mapping[str, Mapping[str, Any]],
    tolerances: Mapping[str, float],
) -> list[dict[str, Any]]:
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
                list(old or []), list(new or []), top, before.get("intervals"), now.get("intervals")
            ):
                message = (
                    f"top {top} changed: {', '.join(list(old or [])[:top])} → "
                    f"{', '.join(list(new or [])[:top])}"
                )
        elif kind == "runs":
            if old != new:
                message = f"{old} → {new} runs"
        elif kind == "recommendation":  # a settings study: any change of a recommendation
            if old != new:
                message = f"{_show(old)} → {_show(new)}"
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
                message = (
                    f"{_show(old)} → {_show(new)} {unit} (change "
                    f"{float(new) - float(old):+.4g}, tolerance {allowed:g}{beyond})"
                ).replace("  ", " ")
        if message:
            flags.append(
                {
                    "figure": key,
                    "label": now.get("label", key),
                    "previous": old,
                    "current": new,
                    "tolerance": kind,
                    "message": message,
                }
            )
    return flags


def _interval_of_difference(before: float | None, now: float | None) -> float | None:
    """Half-width of the interval of the difference of two independent estimates with
    half-widths ``before`` and ``now`` (same level): sqrt(before² + now²); None if either is
    unknown."""
    if before is None or now is None:
        return None
    return math.hypot(float(before), float(now))


def _real_reorder(
    old: list[str],
    new: list[str],
    top: int,
    before: Mapping[str, Any] | None,
    now: Mapping[str, Any] | None,
) -> bool:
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


def night_drift(
    previous: Mapping[str, Any] | None, entry: Mapping[str, Any], tolerances: Mapping[str, float]
) -> tuple[list[dict[str, Any]], list[str]]:
    """The drift flags of a night ``entry`` against the ``previous`` one (None: the first
    night; only studies that did not finish are flagged), and notes (new studies, changed
    study texts, another recoil_uq version)."""
    flags: list[dict[str, Any]] = []
    notes: list[str] = []
    for name, record in entry["studies"].items():
        if record["status"] != "ok":
            flags.append(
                {
                    "study": name,
                    "figure": "status",
                    "label": "study",
                    "previous": None,
                    "current": record["status"],
                    "tolerance": "",
                    "message": f"the study did not finish: {record['status']}",
                }
            )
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
        notes.append(
            f"recoil_uq {previous.get('recoil_uq_version')} → {entry['recoil_uq_version']}"
        )
    return flags, notes
