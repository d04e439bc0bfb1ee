"""First, total and second-order Sobol' indices (``SALib.analyze.sobol``).

References
----------
.. [1] A. Saltelli et al., "Variance based sensitivity analysis of model output. Design and
   estimator for the total sensitivity index", Comput. Phys. Commun. 181 (2010) 259-270,
   doi:10.1016/j.cpc.2009.09.018
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
import xarray as xr
from SALib.analyze import sobol as _salib_sobol

from recoil_uq.study.analysis.common import (
    AnalysisError,
    FailedPolicy,
    apply_failed_policy,
    check_kind,
    check_policy,
    check_results,
    factor_coords,
    failed_runs,
    index_list,
    labelled_variable,
    note_dropped,
    output_coords,
    select_outputs,
)
from recoil_uq.study.designs import Design, as_generator

__all__ = ["sobol_indices", "FAILED"]

#: Failed runs of a Sobol' analysis: refuse them (default), or drop their Saltelli blocks.
FAILED = FailedPolicy(
    "Sobol'",
    ("refuse", "drop_blocks"),
    "drop every Saltelli block that holds one; unbiased only if failures do not depend on "
    "the factor values",
)


def sobol_indices(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    calc_second_order: bool | None = None,
    conf_level: float = 0.95,
    num_resamples: int = 100,
    failed: str = "refuse",
    seed: int | np.random.SeedSequence | None = None,
    keep_resamples: bool = False,
) -> xr.Dataset:
    """First, total and (optionally) second-order Sobol' indices (``SALib.analyze.sobol``).

    Estimators: Saltelli et al. 2010 [1]_ for S1 and the Jansen form for ST, Saltelli 2002 for
    S2, each normalised by the sample variance of A and B; ``*_conf`` are half-widths of the
    ``conf_level`` bootstrap intervals (``num_resamples`` resamples of the base samples,
    normal approximation).

    Parameters
    ----------
    calc_second_order : bool, optional
        Default: what the design sampled. True on a design without the BA matrices raises;
        False on one with them analyses only the A, AB and B rows.
    failed : {"refuse", "drop_blocks"}
        ``"refuse"`` raises a ValueError listing the failed runs. ``"drop_blocks"`` drops every
        Saltelli block (the G + 2 or 2 G + 2 runs built from one base pair) that holds a failed
        run and analyses the rest; the estimators stay valid for the kept blocks, which are an
        unbiased subsample only when failures do not depend on the factor values.
    seed : int, SeedSequence or None
        Seed of the bootstrap (the same for every output).
    keep_resamples : bool
        Also return ``S1_resamples`` and ``ST_resamples`` (``resample`` x ``factor`` x
        ``output``): the estimates on each bootstrap resample (SALib's ``keep_resamples``;
        the same resampled base samples for every factor, so a resample gives a whole
        ranking). The indices and intervals are the same either way.
    """
    check_kind(design, "sobol_indices", "sobol")
    check_results(design, results)
    outputs = select_outputs(results, outputs)
    sampled = bool(design.settings["second_order"])
    calc = sampled if calc_second_order is None else bool(calc_second_order)
    if calc and not sampled:
        raise AnalysisError(
            "calc_second_order=True but the design has no second-order samples "
            "(build it with second_order=True)"
        )
    check_policy(failed, FAILED.policies)
    groups = design.settings["groups"]
    step = 2 * len(groups) + 2 if sampled else len(groups) + 2
    n_blocks = len(design) // step
    bad = failed_runs(results, outputs)
    keep_block = np.ones(n_blocks, dtype=bool)
    notes = []
    described = apply_failed_policy(FAILED, failed, results, bad)
    if described:
        keep_block = ~bad.reshape(n_blocks, step).any(axis=1)
        if keep_block.sum() < 2:
            raise AnalysisError(f"{described}; fewer than 2 Saltelli blocks are left")
        note_dropped(
            FAILED,
            f"{described}; dropped {n_blocks - keep_block.sum()} of {n_blocks} Saltelli blocks",
            notes,
        )
    rows = np.repeat(keep_block, step)
    if sampled and not calc:
        rows &= design.labels["matrix"].to_numpy() != "BA"
    n_used = int(keep_block.sum())

    g, m = len(groups), len(outputs)
    s1, s1c, st, stc = (np.full((g, m), np.nan) for _ in range(4))
    s2, s2c = np.full((g, g, m), np.nan), np.full((g, g, m), np.nan)
    s1r, str_ = (np.full((int(num_resamples), g, m), np.nan) for _ in range(2))
    for k, name in enumerate(outputs):
        y = np.asarray(results[name].values, dtype=float)[rows]
        if np.ptp(y) == 0.0:
            notes.append(f"{name} is constant: its indices are undefined (NaN)")
            continue
        si = _salib_sobol.analyze(
            copy.deepcopy(design.problem),
            y,
            calc_second_order=calc,
            num_resamples=int(num_resamples),
            conf_level=conf_level,
            print_to_console=False,
            seed=as_generator(seed),
            keep_resamples=bool(keep_resamples),
        )
        s1[:, k], s1c[:, k] = si["S1"], si["S1_conf"]
        st[:, k], stc[:, k] = si["ST"], si["ST_conf"]
        if keep_resamples:
            s1r[:, :, k], str_[:, :, k] = si["S1_conf_all"], si["ST_conf_all"]
        if calc:
            upper = np.triu(np.ones((g, g), dtype=bool), 1)
            for target, key in ((s2, "S2"), (s2c, "S2_conf")):
                values = np.where(upper, np.asarray(si[key], dtype=float), np.nan)
                target[:, :, k] = np.where(upper, values, values.T)

    level = f"{conf_level:.0%}"
    data = {
        "S1": labelled_variable(("factor", "output"), s1, "1", "first-order Sobol' index"),
        "S1_conf": labelled_variable(
            ("factor", "output"),
            s1c,
            "1",
            f"half-width of the {level} bootstrap confidence interval of S1",
        ),
        "ST": labelled_variable(("factor", "output"), st, "1", "total-order Sobol' index"),
        "ST_conf": labelled_variable(
            ("factor", "output"),
            stc,
            "1",
            f"half-width of the {level} bootstrap confidence interval of ST",
        ),
    }
    coords = {**factor_coords(design), **output_coords(results, outputs)}
    if calc:
        data["S2"] = labelled_variable(
            ("factor", "factor_j", "output"), s2, "1", "second-order Sobol' index (symmetric)"
        )
        data["S2_conf"] = labelled_variable(
            ("factor", "factor_j", "output"),
            s2c,
            "1",
            f"half-width of the {level} bootstrap confidence interval of S2",
        )
        coords["factor_j"] = (
            "factor_j",
            list(groups),
            {"long_name": "second factor or group of a pair"},
        )
    if keep_resamples:
        for key, values in (("S1", s1r), ("ST", str_)):
            data[f"{key}_resamples"] = labelled_variable(
                ("resample", "factor", "output"), values, "1", f"{key} on each bootstrap resample"
            )
    attrs = {
        "kind": "sobol",
        "method": "Saltelli 2010 / Jansen estimators (SALib.analyze.sobol)",
        "n_runs": len(design),
        "n_base_samples": int(design.settings["n"]),
        "n_blocks_used": n_used,
        "n_failed": int(bad.sum()),
        "failed_samples": index_list(bad),
        "failed_policy": failed,
        "second_order_sampled": int(sampled),
        "second_order_analysed": int(calc),
        "conf_level": float(conf_level),
        "num_resamples": int(num_resamples),
        "notes": "; ".join(notes),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
