"""Morris elementary-effect statistics (``SALib.analyze.morris``).

References
----------
.. [2] F. Campolongo, J. Cariboni, A. Saltelli, "An effective screening design for sensitivity
   analysis of large models", Environ. Model. Softw. 22 (2007) 1509-1518,
   doi:10.1016/j.envsoft.2006.10.004
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
import xarray as xr
from SALib.analyze import morris as _salib_morris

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
    output_unit,
    select_outputs,
)
from recoil_uq.study.designs import Design, as_generator

__all__ = ["morris_indices", "FAILED"]

#: Failed runs of a Morris analysis: drop their trajectories (default), or refuse them.
FAILED = FailedPolicy(
    "Morris",
    ("drop_trajectories", "refuse"),
    "drop the trajectories that hold one; at least 2 must remain",
)


def morris_indices(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    conf_level: float = 0.95,
    num_resamples: int = 100,
    failed: str = "drop_trajectories",
    seed: int | np.random.SeedSequence | None = None,
) -> xr.Dataset:
    """Morris elementary-effect statistics (``SALib.analyze.morris``).

    An elementary effect is the change of the output when a factor (group) moves by
    Δ = levels / (2 (levels - 1)) of its range, divided by Δ: the output change over the
    factor's whole range, linearly extrapolated, in the output's unit. ``mu`` is its mean,
    ``mu_star`` the mean of its absolute value [2]_, ``sigma`` its standard deviation (NaN for
    groups of several factors, as SALib gives), ``mu_star_conf`` the half-width of the
    ``conf_level`` bootstrap interval of ``mu_star``.

    Parameters
    ----------
    failed : {"drop_trajectories", "refuse"}
        ``"drop_trajectories"`` drops the trajectories that hold a failed run (trajectories
        are independent, so the rest stay a valid Morris sample if failures do not depend on
        the factor values); at least 2 must remain. ``"refuse"`` raises.
    """
    check_kind(design, "morris_indices", "morris")
    check_results(design, results)
    outputs = select_outputs(results, outputs)
    check_policy(failed, FAILED.policies)
    size = len(design.settings["groups"]) + 1
    n_traj = len(design) // size
    bad = failed_runs(results, outputs)
    keep = np.ones(n_traj, dtype=bool)
    notes = []
    described = apply_failed_policy(FAILED, failed, results, bad)
    if described:
        keep = ~bad.reshape(n_traj, size).any(axis=1)
        if keep.sum() < 2:
            raise AnalysisError(f"{described}; fewer than 2 complete trajectories are left")
        note_dropped(
            FAILED, f"{described}; dropped {n_traj - keep.sum()} of {n_traj} trajectories", notes
        )
    rows = np.repeat(keep, size)
    # a bounded factor moves along its unbounded coordinate (designs.FactorRange)
    x = np.column_stack(
        [
            design.labels[f"{name} (unbounded)"]
            if name in design.settings.get("bounded", {})
            else design.samples[name]
            for name in design.factors
        ]
    ).astype(float)[rows]
    g, m = len(design.settings["groups"]), len(outputs)
    mu, mu_star, mu_star_conf, sigma = (np.full((g, m), np.nan) for _ in range(4))
    for k, name in enumerate(outputs):
        y = np.asarray(results[name].values, dtype=float)[rows]
        si = _salib_morris.analyze(
            copy.deepcopy(design.problem),
            x,
            y,
            num_resamples=int(num_resamples),
            conf_level=conf_level,
            print_to_console=False,
            num_levels=int(design.settings["levels"]),
            seed=as_generator(seed),
        )
        mu[:, k] = np.ma.filled(np.ma.asarray(si["mu"], dtype=float), np.nan)
        mu_star[:, k] = np.ma.filled(np.ma.asarray(si["mu_star"], dtype=float), np.nan)
        mu_star_conf[:, k] = np.ma.filled(np.ma.asarray(si["mu_star_conf"], dtype=float), np.nan)
        sigma[:, k] = np.ma.filled(np.ma.asarray(si["sigma"], dtype=float), np.nan)
    unit = output_unit(results, outputs)
    level = f"{conf_level:.0%}"
    data = {
        "mu": labelled_variable(("factor", "output"), mu, unit, "mean elementary effect"),
        "mu_star": labelled_variable(
            ("factor", "output"), mu_star, unit, "mean absolute elementary effect"
        ),
        "mu_star_conf": labelled_variable(
            ("factor", "output"),
            mu_star_conf,
            unit,
            f"half-width of the {level} bootstrap confidence interval of mu_star",
        ),
        "sigma": labelled_variable(
            ("factor", "output"), sigma, unit, "standard deviation of the elementary effects"
        ),
    }
    attrs = {
        "kind": "morris",
        "method": "Morris elementary effects, Campolongo mu_star (SALib.analyze.morris)",
        "n_runs": len(design),
        "n_trajectories": n_traj,
        "n_trajectories_used": int(keep.sum()),
        "n_trajectories_dropped": int(n_traj - keep.sum()),
        "levels": int(design.settings["levels"]),
        "n_failed": int(bad.sum()),
        "failed_samples": index_list(bad),
        "failed_policy": failed,
        "conf_level": float(conf_level),
        "num_resamples": int(num_resamples),
        "notes": "; ".join(notes),
    }
    return xr.Dataset(
        data, coords={**factor_coords(design), **output_coords(results, outputs)}, attrs=attrs
    )
