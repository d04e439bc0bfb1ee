"""The settings study in the crew's terms (``[design] kind = "limiting_heave"``,
model-spec-rig R5, R6): per row (water depth × mud density) at its operating tension, per
setting of the anti-recoil system (the crew's levers: trigger and delay, throttle opening, end
state) and per heave period, the largest heave amplitude that passes every check at every
heave phase.

The design (:func:`limiting_heave_design`) runs

    rows      (depth, mud, …: what the rig is in)  →  T_op per row (:func:`operating_tensions`)
  × settings  (ars_delay, ars_orifice_diameter, ars_end_state, …: what the crew sets)
  × periods   (the heave period T swept, ω = 2π/T)
  × amplitudes A_j = 0.5, 0.75, … up to A_max(ω) (R6, the bounded heave), A_max the last
  × phases    (the heave phase at the disconnection, a deterministic grid)

and :func:`~recoil_uq.study.analysis.limiting_heave.limiting_heave_analysis` turns the runs
into ``OUT/limiting_heave.nc``: A_lim per (row, T_op, setting, period) by the grid rule of R5.1.

Operating tension (R5.1): ``T_op = ⌈T_min / 10 kips⌉ · 10 kips``, ``T_min`` the RP 16Q minimum
with one unit out (R2.1, the output ``minimum_tension``: :func:`reference_tension` with
``"rp16q"``), computed from the row's factors without any dynamics. The runs set it as
``top_tension_ratio = T_op / T_ref`` of the study's ``tension_basis`` (T_ref = T_min for the
force balance's default ``"rp16q"``). A row whose ``T_op`` exceeds ``setting_dtl_fraction ·
DTL`` has no admissible setting on the rig and is not run. Further levels ``T_op + k · 100
kips`` up to ``setting_dtl_fraction · DTL`` are optional (``tension_levels``).

Rows of the sample table are in C order over (condition, setting, period, amplitude, phase):
the condition (an admissible row at one T_op level) outermost, the phase fastest; the labels
give the five indices. The solver options among the settings (``ars_end_state``, the trigger,
:data:`SETTING_OPTIONS`) are columns of the sample table named in ``Design.run_options``
(:mod:`recoil_uq.study.run_options`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from recoil_uq.model.factors import FACTORS
from recoil_uq.model.options import ResolvedOptions, dynamic_tension_limit_of
from recoil_uq.model.params import INCH, KIP, RecoilParameters
from recoil_uq.model.physics.riser import riser_properties
from recoil_uq.model.physics.tension import reference_top_tension, weights
from recoil_uq.study.designs import Design, HeaveBound
from recoil_uq.study.run_options import plain_value

__all__ = [
    "LIMITING_HEAVE_KIND",
    "LIMITING_HEAVE_FILE",
    "TENSION_ROUNDING",
    "DEFAULT_TENSION_STEP",
    "DEFAULT_BOUND",
    "DEFAULT_AMPLITUDE_START",
    "DEFAULT_AMPLITUDE_STEP",
    "DEFAULT_ROWS",
    "DEFAULT_SETTINGS",
    "DEFAULT_PERIODS",
    "DEFAULT_PHASES",
    "SETTING_FACTORS",
    "SETTING_OPTIONS",
    "DESIGN_SET",
    "reference_tension",
    "operating_tensions",
    "amplitude_grid",
    "limiting_heave_design",
    "cell_count",
    "conditions",
]

LIMITING_HEAVE_KIND = "limiting_heave"
#: The analysis file of a limiting-heave study (beside results.nc).
LIMITING_HEAVE_FILE = "limiting_heave.nc"
#: T_op is T_min rounded up to this [N] (10 kips, R5.1).
TENSION_ROUNDING = 10.0 * KIP
#: Step between the T_op levels [N] (100 kips, R5.1 [G]).
DEFAULT_TENSION_STEP = 100.0 * KIP
#: The realistic heave of R6: A_cap 4.0 m (Hs_x 8 m), v_max 4.0 m/s, a_max 2.8 m/s².
DEFAULT_BOUND = HeaveBound(max_velocity=4.0, max_acceleration=2.8, max_amplitude=4.0)
#: The amplitude grid of R5.1: from 0.5 m in steps of 0.25 m [G].
DEFAULT_AMPLITUDE_START = 0.5
DEFAULT_AMPLITUDE_STEP = 0.25
#: R5.1's rows [G]: water depth [m] × mud density [kg/m³].
DEFAULT_ROWS = {"water_depth": (1500.0, 3000.0), "mud_density": (1400.0, 1800.0)}
#: R5.1's settings: ARS delay [s], orifice 2, 3, 4, 6 in (11, 25, 44, 100 % of a 6 in full
#: bore) [m], end state.
DEFAULT_SETTINGS = {
    "ars_delay": (-1.0, 0.0, 1.0, 2.0),
    "ars_orifice_diameter": tuple(d * INCH for d in (2.0, 3.0, 4.0, 6.0)),
    "ars_end_state": ("none", "isolate", "lock"),
}
#: R5.1's sweep of the heave period [s] [G].
DEFAULT_PERIODS = (8.0, 10.0, 12.0, 14.0, 16.0, 20.0)
#: R5.1's phase grid (regular heave): 12 phases, 0, 30, ..., 330 deg.
DEFAULT_PHASES = 12
#: The factors a setting may vary: the anti-recoil system's.
SETTING_FACTORS = ("ars_delay", "ars_ramp_time", "ars_orifice_diameter")
#: The solver options a setting may vary (one value per model call, run per combination),
#: the end state first.
SETTING_OPTIONS = (
    "ars_end_state",
    "ars_end_delay",
    "ars_trigger",
    "ars_trigger_velocity",
    "ars_trigger_stroke",
    "units_lost_at_eds",
)
#: The factors that the design sets in every run; neither a row nor [fixed] may hold them.
DESIGN_SET = ("top_tension_ratio", "heave_frequency", "heave_amplitude", "phase_deg")
_ROW_FRAME = ("water_depth", "mud_density", "riser_outer_diameter", "riser_wall_thickness")


def reference_tension(
    factors: Mapping[str, np.ndarray], basis: str | float, parameters: RecoilParameters
) -> np.ndarray:
    """The reference top tension T_ref of a tension basis for rows of factor values [N]
    (model-spec-engineering E2.2, :func:`~recoil_uq.model.physics.tension.reference_top_tension`),
    without any dynamics. With ``basis="rp16q"`` it is ``T_min`` of model-spec-rig R2.1 (the
    output ``minimum_tension``), whatever basis the runs use.

    ``factors`` holds ``water_depth``, ``mud_density``, ``riser_outer_diameter`` and
    ``riser_wall_thickness`` [SI], arrays of one length.

    >>> from recoil_uq.model.factors import base_values
    >>> from recoil_uq.model.params import wang_gao_2019
    >>> base = {k: np.array([v]) for k, v in base_values().items()}
    >>> round(float(reference_tension(base, "rp16q", wang_gao_2019)[0]) / KIP, 1)
    3545.1
    """
    p = parameters
    depth = np.asarray(factors["water_depth"], dtype=float)
    outer = np.asarray(factors["riser_outer_diameter"], dtype=float)
    inner = outer - 2.0 * np.asarray(factors["riser_wall_thickness"], dtype=float)
    density = np.asarray(factors["mud_density"], dtype=float)
    riser = riser_properties(depth, outer, inner, p)
    weight = weights(riser.line_mass, p)
    return np.asarray(
        reference_top_tension(basis, weight, density, inner, depth, riser.top_tension, p),
        dtype=float,
    )


def operating_tensions(
    minimum_tension: float,
    setting_limit: float,
    levels: int | None = 1,
    step: float = DEFAULT_TENSION_STEP,
) -> tuple[float, list[float]]:
    """``T_op`` of a row and the operating tensions studied in it [N] (model-spec-rig R5.1).

    ``T_op = ⌈T_min / 10 kips⌉ · 10 kips``, then ``T_op + k · step`` for ``k < levels``
    (``levels=None``: every level), all at most ``setting_limit``
    (``setting_dtl_fraction · DTL``); the list is empty when even ``T_op`` is above it: the
    row has no admissible setting on this rig.

    >>> top, levels = operating_tensions(3545.1 * KIP, 4050 * KIP, 3)
    >>> round(top / KIP), [round(t / KIP) for t in levels]
    (3550, [3550, 3650, 3750])
    >>> [round(t / KIP) for t in operating_tensions(3545.1 * KIP, 4050 * KIP, None)[1]][-1]
    4050
    >>> round(operating_tensions(4190.6 * KIP, 4050 * KIP)[0] / KIP), operating_tensions(
    ...     4190.6 * KIP, 4050 * KIP)[1]
    (4200, [])
    """
    # a T_min that is a multiple of 10 kips to within round-off is its own T_op
    lowest = math.ceil(minimum_tension / TENSION_ROUNDING * (1.0 - 1e-12)) * TENSION_ROUNDING
    tolerance = 1e-12 * setting_limit
    tensions = []
    while levels is None or len(tensions) < levels:
        tension = lowest + len(tensions) * step
        if tension > setting_limit + tolerance:
            break
        tensions.append(tension)
    return lowest, tensions


def amplitude_grid(
    frequency: float,
    bound: HeaveBound = DEFAULT_BOUND,
    start: float = DEFAULT_AMPLITUDE_START,
    step: float = DEFAULT_AMPLITUDE_STEP,
) -> np.ndarray:
    """The heave amplitudes of one period [m] (model-spec-rig R5.1, R6): ``start``,
    ``start + step``, … up to ``A_max(ω)`` of the bounded heave (seastate-spec Eq. 7.2),
    ``A_max`` itself the last point; empty when ``A_max < start``.

    >>> amplitude_grid(2 * np.pi / 10).tolist()[-3:], amplitude_grid(2 * np.pi / 10).size
    ([3.5, 3.75, 4.0], 15)
    >>> amplitude_grid(2 * np.pi / 6).round(3).tolist()[-2:]
    [2.5, 2.553]
    """
    top = float(bound.limit(np.asarray(frequency, dtype=float)))
    if top < start:
        return np.zeros(0)
    count = int(math.floor((top - start) / step * (1.0 + 1e-12))) + 1
    points = start + step * np.arange(count)
    if top - points[-1] > 1e-9 * max(top, 1.0):
        points = np.append(points, top)
    else:
        points[-1] = top
    return points


def cell_count(
    frequencies: Sequence[float],
    bound: HeaveBound = DEFAULT_BOUND,
    start: float = DEFAULT_AMPLITUDE_START,
    step: float = DEFAULT_AMPLITUDE_STEP,
) -> int:
    """The amplitude grid points over all periods: runs per (condition, setting, phase)."""
    return sum(amplitude_grid(w, bound, start, step).size for w in frequencies)


def limiting_heave_design(
    rows: Mapping[str, Sequence[float]],
    settings: Mapping[str, Sequence[Any]],
    frequencies: Sequence[float],
    phases: Sequence[float],
    *,
    base: Mapping[str, float],
    options: ResolvedOptions,
    parameters: RecoilParameters,
    units: Mapping[str, str] | None = None,
    tension_levels: int | None = 1,
    tension_step: float = DEFAULT_TENSION_STEP,
    bound: HeaveBound = DEFAULT_BOUND,
    amplitude_start: float = DEFAULT_AMPLITUDE_START,
    amplitude_step: float = DEFAULT_AMPLITUDE_STEP,
) -> Design:
    """The runs of a limiting-heave study (the module docstring).

    Parameters
    ----------
    rows : mapping
        Factor -> its distinct values [SI]: the grid of rows (C order), e.g. water depth and
        mud density; empty: one row, the base.
    settings : mapping
        Setting -> its distinct values: a factor of :data:`SETTING_FACTORS` [SI] or a solver
        option of :data:`SETTING_OPTIONS` (run per combination, ``Design.run_options``). The
        grid of settings is in C order.
    frequencies : sequence of float
        The heave frequencies of the periods swept [rad/s].
    phases : sequence of float
        The heave phases at the disconnection [deg].
    base : mapping
        The value of every design column [SI] (the base case and ``[fixed]``).
    options : ResolvedOptions
        The runs' solver options: their ``tension_basis`` and ``dynamic_tension_limit``.
    parameters : RecoilParameters
        The riser and the rig (T_min, DTL, ``setting_dtl_fraction``, full bore).
    tension_levels, tension_step
        The T_op levels of a row (:func:`operating_tensions`).
    bound, amplitude_start, amplitude_step
        The amplitude grid of each period (:func:`amplitude_grid`).

    ``labels`` has ``condition``, ``setting``, ``period``, ``step`` and ``phase``;
    ``settings`` (JSON-able) the rows with their T_min, T_op, DTL and limit, the conditions
    (every admissible row at each T_op level, and each inadmissible row once, not run), the
    settings grid, the periods with their amplitudes, and the phases.
    """
    grids = {"rows": _grid("row", rows), "settings": _grid("setting", settings)}
    if not grids["settings"]:
        raise ValueError("give at least one setting")
    taken = set(grids["rows"]) & set(grids["settings"])
    if taken:
        raise ValueError(f"rows and settings must name different factors, got {sorted(taken)}")
    unknown = set(grids["settings"]) - set(SETTING_FACTORS) - set(SETTING_OPTIONS)
    if unknown:
        raise ValueError(f"settings {sorted(unknown)}: allowed {SETTING_FACTORS + SETTING_OPTIONS}")
    frequencies = np.asarray(frequencies, dtype=float).ravel()
    phases = np.asarray(phases, dtype=float).ravel()
    if frequencies.size == 0 or phases.size == 0:
        raise ValueError("give at least one heave period and one phase")
    amplitudes = [amplitude_grid(w, bound, amplitude_start, amplitude_step) for w in frequencies]
    for w, points in zip(frequencies, amplitudes):
        if points.size == 0:
            raise ValueError(
                f"heave period {2 * np.pi / w:.4g} s: A_max {float(bound.limit(w)):.3g} m of "
                f"the heave bound is below the first amplitude {amplitude_start:g} m"
            )
    row_info, table = conditions(
        grids["rows"], base, options, parameters, tension_levels, tension_step
    )
    run = [c for c in table if c["admissible"]]
    setting_cells = list(itertools.product(*grids["settings"].values()))
    counts = [len(a) for a in amplitudes]
    n_phase = phases.size
    # one block of (period, step, phase) per (condition, setting)
    period_index = np.repeat(np.arange(frequencies.size), [c * n_phase for c in counts])
    step_index = np.concatenate([np.repeat(np.arange(c), n_phase) for c in counts])
    phase_index = np.tile(np.arange(n_phase), sum(counts))
    block = period_index.size
    n_c, n_s = len(run), len(setting_cells)
    n = n_c * n_s * block
    condition = np.repeat(np.array([c["index"] for c in run], dtype=int), n_s * block)
    setting = np.tile(np.repeat(np.arange(n_s), block), n_c)
    period = np.tile(period_index, n_c * n_s)

    columns: dict[str, Any] = {name: np.full(n, float(value)) for name, value in base.items()}
    row_of = np.array([c["row"] for c in table], dtype=int)
    for j, name in enumerate(grids["rows"]):
        values = np.array([float(cell["values"][j]) for cell in row_info])
        columns[name] = values[row_of][condition]
    ratio = np.array([c["top_tension_ratio"] for c in table], dtype=float)
    columns["top_tension_ratio"] = ratio[condition]
    run_options = tuple(name for name in grids["settings"] if name in SETTING_OPTIONS)
    for j, name in enumerate(grids["settings"]):
        values = np.array([cell[j] for cell in setting_cells], dtype=object)[setting]
        columns[name] = values if name in run_options else values.astype(float)
    columns["heave_frequency"] = frequencies[period]
    amplitude_block = np.concatenate([np.repeat(points, n_phase) for points in amplitudes])
    columns["heave_amplitude"] = np.tile(amplitude_block, n_c * n_s)
    columns["phase_deg"] = phases[np.tile(phase_index, n_c * n_s)]
    order = [*base, *(name for name in columns if name not in base)]
    samples = pd.DataFrame({name: columns[name] for name in order})
    samples.index = pd.RangeIndex(n, name="sample")
    labels = pd.DataFrame(
        {
            "condition": condition,
            "setting": setting,
            "period": period,
            "step": np.tile(step_index, n_c * n_s),
            "phase": np.tile(phase_index, n_c * n_s),
        }
    )
    labels.index = pd.RangeIndex(n, name="sample")
    info = {
        "rows": {name: [float(v) for v in values] for name, values in grids["rows"].items()},
        "row_cells": row_info,
        "conditions": table,
        "settings": {
            name: [plain_value(v) for v in values] for name, values in grids["settings"].items()
        },
        "run_options": list(run_options),
        "heave_frequency": frequencies.tolist(),
        "heave_period": (2.0 * np.pi / frequencies).tolist(),
        "amplitudes": [a.tolist() for a in amplitudes],
        "max_amplitude": [float(bound.limit(w)) for w in frequencies],
        "heave_bound": bound.describe(),
        "amplitude_start": float(amplitude_start),
        "amplitude_step": float(amplitude_step),
        "phase_deg": phases.tolist(),
        "tension_basis": plain_value(options.tension_basis),
        "tension_levels": tension_levels,
        "tension_step": float(tension_step),
        "full_bore_diameter": float(parameters.full_bore_diameter),
    }
    units = {col: dict(units or {}).get(col, "") for col in samples.columns}
    return Design(
        LIMITING_HEAVE_KIND,
        samples,
        (*grids["rows"], *grids["settings"], *DESIGN_SET),
        None,
        labels,
        info,
        units,
        run_options,
    )


def conditions(
    rows: Mapping[str, Sequence[float]],
    base: Mapping[str, float],
    options: ResolvedOptions,
    parameters: RecoilParameters,
    levels: int | None = 1,
    step: float = DEFAULT_TENSION_STEP,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Each row of the grid ``rows`` (C order; the other factors at ``base`` or their base
    value) with its T_min, T_op, DTL and setting limit [N], and the conditions: every
    admissible (row, T_op level) (:func:`operating_tensions`), and each row without an
    admissible setting once, at its T_op (not run)."""
    cells = list(itertools.product(*rows.values()))
    frame = {}
    for name in _ROW_FRAME:
        if name in rows:
            j = list(rows).index(name)
            frame[name] = np.array([float(cell[j]) for cell in cells])
        else:
            frame[name] = np.full(len(cells), float(base.get(name, FACTORS[name].base())))
    minimum = reference_tension(frame, "rp16q", parameters)
    reference = reference_tension(frame, options.tension_basis, parameters)
    dtl = dynamic_tension_limit_of(options, reference, reference, parameters)
    limit = parameters.setting_dtl_fraction * dtl
    row_info, conditions = [], []
    for r, cell in enumerate(cells):
        lowest, tensions = operating_tensions(float(minimum[r]), float(limit[r]), levels, step)
        row_info.append(
            {
                "values": [float(v) for v in cell],
                "minimum_tension": float(minimum[r]),
                "reference_tension": float(reference[r]),
                "dynamic_tension_limit": float(dtl[r]),
                "setting_limit": float(limit[r]),
                "operating_tension": lowest,
                "operating_tensions": tensions,
                "admissible": bool(tensions),
            }
        )
        for k, tension in enumerate(tensions or [lowest]):
            conditions.append(
                {
                    "index": len(conditions),
                    "row": r,
                    "level": k,
                    "operating_tension": tension,
                    "top_tension_ratio": tension / float(reference[r]),
                    "admissible": bool(tensions),
                }
            )
    return row_info, conditions


def _grid(part: str, values: Mapping[str, Sequence[Any]]) -> dict[str, list[Any]]:
    grid = {}
    for name, v in values.items():
        levels = [plain_value(x) for x in v]
        if not levels or len(set(levels)) != len(levels):
            raise ValueError(f"{part} {name!r}: give distinct values, got {levels}")
        grid[name] = levels
    return grid
