"""Convergence of Sobol' indices along the nested prefixes of a Sobol' design, and the rule
that stops a study once every interval is short enough.

A Sobol' design (:func:`recoil_uq.study.designs.sobol_design`) is Saltelli's cross-sampling of
the first n points of one scrambled Sobol' sequence, laid out block by block (one block of
G + 2 or 2 G + 2 runs per point). SALib draws the points with ``scipy.stats.qmc.Sobol``,
whose scrambling depends on the seed only, so the first n blocks of the design at 2 n *are*
the design at n, bit for bit, and every power-of-two prefix is itself a balanced Saltelli
design (tested in ``tests/study/test_convergence.py``). Hence:

- :func:`sobol_convergence` re-analyses the prefixes N = 2^k of stored results: the indices
  and their bootstrap intervals against N, without a single new run;
- a study can grow its design from N to 2 N by running only the new blocks
  (:class:`StopRule`, used by :func:`recoil_uq.study.pipeline.run_study`).

The probability that a ranking holds is read from the bootstrap resamples of SALib: each
resample re-estimates every index from the same resampled base samples, so it gives a whole
ranking; :func:`top_order_probability` is the share of resamples whose top factors by ST come
in the same order as the point estimates'.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from recoil_uq.study.analysis.common import AnalysisError, check_kind
from recoil_uq.study.analysis.sobol import sobol_indices
from recoil_uq.study.designs import Design

__all__ = [
    "sobol_prefix",
    "prefix_sizes",
    "sobol_convergence",
    "top_order_probability",
    "widest_interval",
    "StopRule",
    "STOP_REASONS",
    "MIN_PREFIX",
    "TOP",
]

#: Smallest prefix re-analysed: fewer base samples give no useful bootstrap interval.
MIN_PREFIX = 16
#: Length of the ranking whose stability is reported (fewer when there are fewer factors).
TOP = 3
#: Why an automatically stopped study stopped: every interval short enough, or the budget.
STOP_REASONS = ("ci_width", "max_n")
_INDICES = ("S1", "S1_conf", "ST", "ST_conf")


def sobol_prefix(design: Design, n: int) -> Design:
    """The design of the first ``n`` base samples (Saltelli blocks) of a Sobol' design."""
    check_kind(design, "sobol_prefix", "sobol")
    total = int(design.settings["n"])
    if not 1 <= n <= total:
        raise ValueError(f"n = {n!r} must lie in [1, {total}]")
    rows = n * (len(design) // total)
    return Design(
        "sobol",
        design.samples.iloc[:rows],
        design.factors,
        design.problem,
        design.labels.iloc[:rows],
        {**design.settings, "n": int(n)},
        dict(design.units),
    )


def prefix_sizes(n: int, min_n: int = MIN_PREFIX) -> list[int]:
    """The powers of two from ``min_n`` (or ``n`` when smaller) up to ``n``."""
    sizes = [n]
    while sizes[-1] // 2 >= min_n:
        sizes.append(sizes[-1] // 2)
    return sizes[::-1]


def top_order_probability(indices: xr.Dataset, top: int = TOP) -> xr.DataArray:
    """Share of bootstrap resamples in which the ``top`` factors by ST come in the order of
    the point estimates (per output; NaN for an output without indices).

    ``indices`` must hold ``ST_resamples`` (:func:`sobol_indices` with
    ``keep_resamples=True``).
    """
    k = min(top, indices.sizes["factor"])
    point = indices["ST"].transpose("factor", "output").values
    samples = indices["ST_resamples"].transpose("resample", "factor", "output").values
    share = np.full(point.shape[1], np.nan)
    for j in range(point.shape[1]):
        if not np.all(np.isfinite(point[:, j])):
            continue
        order = np.argsort(-point[:, j], kind="stable")[:k]
        orders = np.argsort(-samples[:, :, j], axis=1, kind="stable")[:, :k]
        share[j] = float(np.mean(np.all(orders == order, axis=1)))
    return xr.DataArray(
        share,
        dims=("output",),
        coords={"output": indices["output"].values},
        attrs={
            "units": "1",
            "long_name": f"share of bootstrap resamples in which the top-{k} order by ST holds",
        },
    )


def sobol_convergence(
    design: Design,
    results: xr.Dataset,
    outputs: Sequence[str] | None = None,
    *,
    min_n: int = MIN_PREFIX,
    top: int = TOP,
    **options: Any,
) -> xr.Dataset:
    """S1, ST and their intervals on every power-of-two prefix of a Sobol' design.

    Parameters
    ----------
    design, results, outputs
        As for :func:`recoil_uq.study.analysis.sobol_indices`.
    min_n : int
        Smallest prefix analysed (:func:`prefix_sizes`).
    top : int
        Length of the ranking of ``top_order_probability``.
    **options
        Passed to :func:`sobol_indices` (``conf_level``, ``num_resamples``, ``failed``,
        ``seed``; ``calc_second_order`` is ignored: only S1 and ST are re-estimated).

    Returns
    -------
    xarray.Dataset
        ``S1, S1_conf, ST, ST_conf (n_base, factor, output)`` and
        ``top_order_probability (n_base, output)``; the row at the design's own N equals
        :func:`sobol_indices` of the whole design bit for bit. A shorter prefix that cannot
        be analysed (too few blocks left after dropping failed ones) is NaN, with a note; the
        whole design's :class:`AnalysisError` is raised.
    """
    options = {key: value for key, value in options.items() if key != "calc_second_order"}
    sizes = prefix_sizes(int(design.settings["n"]), min_n)
    rows, notes = [], []
    template = last = None  # the last prefix analysed is the whole design
    for n in sizes:
        part = sobol_prefix(design, n)
        try:
            indices = sobol_indices(
                part,
                results.isel(sample=slice(0, len(part))),
                outputs,
                calc_second_order=False,
                keep_resamples=True,
                **options,
            )
        except AnalysisError as error:
            if n == sizes[-1]:
                raise
            notes.append(f"N = {n}: {error}")
            rows.append(None)
            continue
        template = indices
        last = xr.Dataset(
            {
                **{name: indices[name] for name in _INDICES},
                "top_order_probability": top_order_probability(indices, top),
            }
        )
        rows.append(last)
    empty = xr.full_like(last, np.nan)
    ds = xr.concat(
        [empty if row is None else row for row in rows],
        dim="n_base",
        coords="minimal",
        compat="equals",
        join="exact",
    )
    ds = ds.assign_coords(
        n_base=(
            "n_base",
            np.asarray(sizes, dtype=np.int64),
            {"units": "1", "long_name": "number of base samples N"},
        )
    )
    ds = ds.assign_coords(
        n_runs=(
            "n_base",
            np.asarray(sizes) * (len(design) // int(design.settings["n"])),
            {"units": "1", "long_name": "model runs of the prefix"},
        )
    )
    ds.attrs = {
        "kind": "sobol_convergence",
        "method": template.attrs["method"],
        "conf_level": template.attrs["conf_level"],
        "num_resamples": template.attrs["num_resamples"],
        "ranking_index": "ST",
        "ranking_top": int(min(top, ds.sizes["factor"])),
        "n_base_samples": int(design.settings["n"]),
        "notes": "; ".join(notes),
    }
    return ds


def widest_interval(indices: xr.Dataset) -> tuple[float, str]:
    """Full width (2 x half-width) of the widest S1 or ST interval, and which one it is.

    Undefined intervals (NaN: a constant output) are skipped; ``(0.0, "")`` if none is
    defined.
    """
    widest, where = 0.0, ""
    for key in ("S1", "ST"):
        width = 2.0 * indices[f"{key}_conf"].transpose("factor", "output")
        if not np.any(np.isfinite(width.values)):
            continue
        i, j = np.unravel_index(np.nanargmax(width.values), width.shape)
        if width.values[i, j] > widest:
            widest = float(width.values[i, j])
            where = f"{key} of {indices['factor'].values[i]} for {indices['output'].values[j]}"
    return widest, where


@dataclass(frozen=True)
class StopRule:
    """Grow a Sobol' design N -> 2 N until every S1 and ST interval is at most ``ci_width``
    wide (full width at the analysis' ``conf_level``) or N reaches ``max_n``.

    Attributes
    ----------
    ci_width : float
        Largest accepted full width of an interval, in (0, 2).
    max_n : int
        Largest number of base samples, a power of two >= the design's initial N.
    """

    ci_width: float
    max_n: int

    def reason(self, indices: xr.Dataset, n: int) -> str | None:
        """Why to stop at ``n`` base samples with these ``indices`` (one of
        :data:`STOP_REASONS`), or None to double N."""
        if widest_interval(indices)[0] <= self.ci_width:
            return "ci_width"
        if n >= self.max_n:
            return "max_n"
        return None

    def describe(self, indices: xr.Dataset, n: int, reason: str) -> str:
        """One sentence: why the study stopped where it did."""
        width, where = widest_interval(indices)
        if reason == "ci_width":
            return (
                f"stopped at N = {n}: every S1 and ST interval is at most "
                f"{self.ci_width:g} wide (widest {width:.4f}, {where})"
            )
        return (
            f"stopped at max_n = {n} before the intervals converged: the widest, {where}, "
            f"is {width:.4f} > ci_width = {self.ci_width:g}"
        )

    def attrs(
        self, indices: xr.Dataset, n: int, reason: str, stages: Sequence[int]
    ) -> dict[str, Any]:
        """The attributes that record the stop in the datasets of a study."""
        return {
            "stop_ci_width": float(self.ci_width),
            "stop_max_n": int(self.max_n),
            "stop_reason": reason,
            "stop_message": self.describe(indices, n, reason),
            "stop_widest_interval": widest_interval(indices)[0],
            "stop_stages": ", ".join(str(s) for s in stages),
        }
