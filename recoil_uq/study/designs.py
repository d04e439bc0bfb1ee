"""Sampling designs: which factor values each model run gets (the only module using SALib samplers).

A *design* is a table of model runs, one row per run and one column per factor (SI values),
plus the bookkeeping that the analysis needs to read the results back (which sweep a row
belongs to, which Morris trajectory, which Saltelli block). Designs are built in two layers:

- generic builders that know nothing about the recoil model and take arbitrary factor
  specifications (tests push the Ishigami and Sobol' G functions through them):
  :func:`sweep_design`, :func:`grid_design`, :func:`morris_design`, :func:`sobol_design`,
  :func:`uncertainty_design`;
- :func:`recoil_uq.study.plan.build_design`, which turns a validated study into a design
  over all the recoil factors (:data:`recoil_uq.model.factors.FACTOR_NAMES`, in that column
  order), the factors the study does not vary held at the base case or at the study's
  ``[fixed]`` values.

Seeds are ``int | numpy.random.SeedSequence | None`` and become a ``numpy.random.Generator``
in one place, :func:`as_generator`; the same seed gives the identical design.

References
----------
.. [1] A. Saltelli et al., "Variance based sensitivity analysis of model output. Design and
   estimator for the total sensitivity index", Comput. Phys. Commun. 181 (2010) 259-270,
   doi:10.1016/j.cpc.2009.09.018
.. [2] F. Campolongo, J. Cariboni, A. Saltelli, "An effective screening design for sensitivity
   analysis of large models", Environ. Model. Softw. 22 (2007) 1509-1518,
   doi:10.1016/j.envsoft.2006.10.004
.. [3] M. D. McKay, R. J. Beckman, W. J. Conover, "A comparison of three methods for selecting
   values of input variables in the analysis of output from a computer code",
   Technometrics 21 (1979) 239-245, doi:10.2307/1268522
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from SALib.sample import morris as _salib_morris
from SALib.sample import sobol as _salib_sobol
from scipy import stats
from scipy.stats import qmc

from recoil_uq.errors import StudyError

__all__ = [
    "UNCERTAINTY_KINDS",
    "DISTRIBUTIONS",
    "Design",
    "FactorRange",
    "HeaveBound",
    "Distribution",
    "DistributionError",
    "Sweep",
    "as_generator",
    "sweep_design",
    "grid_design",
    "morris_design",
    "sobol_design",
    "uncertainty_design",
    "sea_state_grid_design",
    "study_wave_seeds",
    "wave_steepness",
    "SEED_STRIDE",
    "DNV_LEVEL",
]

#: Wave seeds of a study: ``study.seed·SEED_STRIDE + i`` for realisation i (seastate-spec §7.1).
SEED_STRIDE = 2**20
#: Gravity of the steepness filter [m/s²] (seastate-spec §1.3).
GRAVITY = 9.81
#: The grid level (and the design's placeholder value) that stands for ``peak_enhancement =
#: "dnv"``: a γ below the factor's range, so it cannot be mistaken for a number; the runs
#: get the DNV-RP-C205 γ of their Hs and Tp (seastate-spec §4.5, Eq. 1.5).
DNV_LEVEL = 0.0
#: The sampling methods of :func:`uncertainty_design`, each the name of its design kind.
UNCERTAINTY_KINDS = ("monte_carlo", "latin_hypercube")

#: Distribution kinds and their named parameters (all in the unit of the factor except
#: ``log_std``, the standard deviation of ln(x), which is dimensionless).
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "lognormal": ("median", "log_std"),
    "triangular": ("low", "mode", "high"),
}


def as_generator(seed: int | np.random.SeedSequence | None) -> np.random.Generator:
    """The one place where a seed becomes a ``numpy.random.Generator``.

    ``None`` draws fresh entropy (not reproducible); an ``int >= 0`` or a ``SeedSequence``
    gives the same stream every time it is passed (the caller's SeedSequence is not
    advanced). Generators are not accepted: sharing one between calls would make a design
    depend on what ran before it.
    """
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, (bool, np.bool_)):
        raise TypeError(
            f"seed must be an int >= 0, a numpy.random.SeedSequence or None, got {seed!r}"
        )
    if isinstance(seed, (int, np.integer)):
        if seed < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        return np.random.default_rng(int(seed))
    if isinstance(seed, np.random.SeedSequence):
        # A copy in the same state: samplers spawn children from the generator's seed
        # sequence, which would otherwise advance the caller's and change the next design.
        return np.random.default_rng(
            np.random.SeedSequence(
                seed.entropy,
                spawn_key=seed.spawn_key,
                pool_size=seed.pool_size,
                n_children_spawned=seed.n_children_spawned,
            )
        )
    raise TypeError(
        f"seed must be an int >= 0, a numpy.random.SeedSequence or None, got {type(seed).__name__}"
    )


@dataclass(frozen=True)
class HeaveBound:
    """The physically bounded regular heave of seastate-spec §7.3, Eq. 7.2.

    A harmonic heave of amplitude A [m] at frequency ω [rad/s] is kept when
    ``A <= A_max(ω) = min(max_amplitude, max_velocity/ω, max_acceleration/ω²)``; the bounds
    that are ``None`` do not apply. ``amplitude`` and ``frequency`` name the design columns
    (the recoil factors by default).

    >>> bound = HeaveBound(max_velocity=4.0, max_acceleration=2.8, max_amplitude=7.0)
    >>> [round(float(a), 2) for a in bound.limit(np.pi / np.array([4.0, 5.0, 10.0]))]
    [4.54, 6.37, 7.0]
    """

    max_velocity: float | None = None
    max_acceleration: float | None = None
    max_amplitude: float = math.inf
    amplitude: str = "heave_amplitude"
    frequency: str = "heave_frequency"

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "max_amplitude"):
            value = getattr(self, name)
            if value is not None and not float(value) > 0.0:
                raise ValueError(f"{name} = {value!r} must be > 0")
        if self.max_velocity is None and self.max_acceleration is None:
            raise ValueError("a heave bound needs max_velocity [m/s] or max_acceleration [m/s2]")

    def limit(self, frequency: np.ndarray) -> np.ndarray:
        """``A_max(ω)`` of Eq. 7.2 [unit of the amplitude] at ``frequency`` [rad/s]."""
        frequency = np.asarray(frequency, dtype=float)
        bound = np.full(frequency.shape, float(self.max_amplitude))
        if self.max_velocity is not None:
            bound = np.minimum(bound, self.max_velocity / frequency)
        if self.max_acceleration is not None:
            bound = np.minimum(bound, self.max_acceleration / frequency**2)
        return bound

    def inside(self, samples: pd.DataFrame) -> np.ndarray:
        """Rows of ``samples`` whose amplitude is at most ``A_max`` of their frequency; the
        relative 1e-12 forgives the rounding of a value written as its limit (4.54 m)."""
        for column in (self.amplitude, self.frequency):
            if column not in samples.columns:
                raise ValueError(f"the heave bound needs the column {column!r}")
        limit = self.limit(samples[self.frequency].to_numpy())
        return samples[self.amplitude].to_numpy() <= limit * (1.0 + 1e-12)

    def formula(self) -> str:
        """``A_max`` in words: ``"min(4/w, 2.8/w^2), w = heave_frequency"``."""
        terms = [f"{self.max_amplitude:g}"] if math.isfinite(self.max_amplitude) else []
        if self.max_velocity is not None:
            terms.append(f"{self.max_velocity:g}/w")
        if self.max_acceleration is not None:
            terms.append(f"{self.max_acceleration:g}/w^2")
        rule = terms[0] if len(terms) == 1 else f"min({', '.join(terms)})"
        return f"{rule}, w = {self.frequency}"

    def describe(self) -> str:
        """The rule in words, for ``design.settings``."""
        return f"{self.amplitude} <= {self.formula()} (seastate-spec Eq. 7.2)"


@dataclass(frozen=True)
class FactorRange:
    """A factor varied uniformly over ``[low, high]`` in a Morris or Sobol' design.

    ``group`` puts factors that share it into one group: they move together and get one
    index (e.g. ``"riser geometry"``). ``None`` means the factor is its own group.

    ``max_velocity`` [unit/s] and ``max_acceleration`` [unit/s²] make the factor the amplitude
    A of a harmonic motion at the frequency column ``frequency`` [rad/s], bounded by
    ``A_max(ω) = min(high, max_velocity/ω, max_acceleration/ω²)`` (seastate-spec Eq. 7.2,
    :class:`HeaveBound`): the design samples ``u`` uniform on [0, 1] and sets
    ``A = low + u·(A_max(ω) − low)``. The indices are then those of u ("bounded").
    """

    name: str
    low: float
    high: float
    group: str | None = None
    max_velocity: float | None = None
    max_acceleration: float | None = None
    frequency: str = "heave_frequency"

    @property
    def bounded(self) -> bool:
        return self.max_velocity is not None or self.max_acceleration is not None

    @property
    def heave_bound(self) -> HeaveBound:
        """The bound of a bounded factor, capped at ``high``."""
        return HeaveBound(
            self.max_velocity, self.max_acceleration, self.high, self.name, self.frequency
        )

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(
                f"factor {self.name!r}: range [{self.low!r}, {self.high!r}] must "
                "be finite with low < high"
            )


class DistributionError(StudyError):
    """A distribution parameter with a bad value; ``parameter`` names it."""

    def __init__(self, message: str, parameter: str | None = None):
        super().__init__(message)
        self.parameter = parameter


@dataclass(frozen=True)
class Distribution:
    """A probability distribution of one factor, with named parameters.

    ``Distribution("normal", {"mean": 3000.0, "std": 50.0})``. Kinds and parameters
    (:data:`DISTRIBUTIONS`):

    - ``uniform``: ``low``, ``high``;
    - ``normal``: ``mean``, ``std`` (> 0);
    - ``truncnormal``: ``mean``, ``std`` of the *parent* normal, truncated to ``[low, high]``
      (``low <= mean <= high``); the mean of the truncated distribution differs from ``mean``
      unless the truncation is symmetric;
    - ``lognormal``: ``median`` (> 0) and ``log_std`` (> 0), the standard deviation of ln(x):
      ln(x) ~ normal(ln(median), log_std);
    - ``triangular``: ``low``, ``mode``, ``high`` with ``low <= mode <= high``, ``low < high``.

    ``params`` may be given as a mapping; it is stored as a tuple of pairs in the order above.
    """

    kind: str
    params: Any

    def __post_init__(self) -> None:
        if self.kind not in DISTRIBUTIONS:
            raise DistributionError(
                f"unknown distribution {self.kind!r}; allowed: {', '.join(DISTRIBUTIONS)}",
                "distribution",
            )
        given = dict(self.params)
        expected = DISTRIBUTIONS[self.kind]
        missing = [p for p in expected if p not in given]
        extra = [p for p in given if p not in expected]
        if missing or extra:
            raise DistributionError(
                f"{self.kind} takes parameters {', '.join(expected)}"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(extra)}" if extra else ""),
                (missing or extra)[0],
            )
        values = {}
        for p in expected:
            v = given[p]
            if (
                isinstance(v, (bool, np.bool_))
                or not isinstance(v, (int, float, np.number))
                or not math.isfinite(float(v))
            ):
                raise DistributionError(f"{p} = {v!r} must be a finite real number", p)
            values[p] = float(v)
        _check_distribution(self.kind, values)
        object.__setattr__(self, "params", tuple((p, values[p]) for p in expected))

    @property
    def parameters(self) -> dict[str, float]:
        """The named parameters as a fresh dict."""
        return dict(self.params)

    def frozen(self) -> Any:
        """The equivalent frozen ``scipy.stats`` distribution."""
        p = self.parameters
        if self.kind == "uniform":
            return stats.uniform(loc=p["low"], scale=p["high"] - p["low"])
        if self.kind == "normal":
            return stats.norm(loc=p["mean"], scale=p["std"])
        if self.kind == "truncnormal":
            # scipy's a, b are the bounds in standard deviations of the parent normal.
            a = (p["low"] - p["mean"]) / p["std"]
            b = (p["high"] - p["mean"]) / p["std"]
            return stats.truncnorm(a, b, loc=p["mean"], scale=p["std"])
        if self.kind == "lognormal":
            return stats.lognorm(s=p["log_std"], scale=p["median"])
        width = p["high"] - p["low"]
        return stats.triang(c=(p["mode"] - p["low"]) / width, loc=p["low"], scale=width)

    def ppf(self, q: np.ndarray) -> np.ndarray:
        """Quantile function (inverse CDF) at probabilities ``q``."""
        return self.frozen().ppf(q)

    def describe(self) -> str:
        """``"normal(mean=3000, std=50)"``."""
        return f"{self.kind}({', '.join(f'{k}={v:g}' for k, v in self.params)})"


def _check_distribution(kind: str, p: Mapping[str, float]) -> None:
    for name in ("std", "log_std"):
        if name in p and not p[name] > 0.0:
            raise DistributionError(f"{name} = {p[name]:g} must be > 0", name)
    if kind == "lognormal" and not p["median"] > 0.0:
        raise DistributionError(f"median = {p['median']:g} must be > 0", "median")
    if "low" in p and not p["low"] < p["high"]:
        raise DistributionError(f"high = {p['high']:g} must be > low = {p['low']:g}", "high")
    if kind == "triangular" and not p["low"] <= p["mode"] <= p["high"]:
        raise DistributionError(
            f"mode = {p['mode']:g} must lie in [low, high] = [{p['low']:g}, {p['high']:g}]", "mode"
        )
    if kind == "truncnormal" and not p["low"] <= p["mean"] <= p["high"]:
        raise DistributionError(
            f"mean = {p['mean']:g} must lie in [low, high] = [{p['low']:g}, {p['high']:g}]", "mean"
        )


@dataclass(frozen=True)
class Sweep:
    """One-at-a-time sweep: ``factor`` takes ``values`` in turn, the rest stay at the base.

    ``fixed`` (pairs of factor name and value) overrides the base for this sweep only.
    ``heave_bound`` skips the values whose heave lies outside the physically bounded box
    (seastate-spec §7.3); :func:`sweep_design` lists them in ``settings["skipped"]``.
    """

    name: str
    factor: str
    values: tuple[float, ...]
    fixed: tuple[tuple[str, float], ...] = ()
    heave_bound: HeaveBound | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", tuple(float(v) for v in self.values))
        object.__setattr__(
            self, "fixed", tuple((str(k), float(v)) for k, v in dict(self.fixed).items())
        )
        if not self.values:
            raise ValueError(f"sweep {self.name!r}: give at least one value")
        if self.factor in dict(self.fixed):
            raise ValueError(f"sweep {self.name!r}: {self.factor!r} is both swept and fixed")


@dataclass(frozen=True, eq=False)
class Design:
    """The model runs of a study and what the analysis needs to read their results.

    Attributes
    ----------
    kind : str
        The name of its design kind, a key of :data:`recoil_uq.study.kinds.KINDS`.
    samples : pandas.DataFrame
        One row per model run (index ``sample`` = 0..n-1), one column per factor, SI values
        (``phase_deg`` in degrees). For :func:`~recoil_uq.study.plan.build_design` the
        columns are the study's :func:`~recoil_uq.study.plan.design_factors`, in
        :data:`~recoil_uq.model.factors.FACTORS` order.
    factors : tuple of str
        The varied factors, in the order of the SALib problem / the grid axes.
    problem : dict or None
        The SALib problem (``names``, ``bounds``, ``num_vars``, ``groups`` when grouped) for
        Morris and Sobol' designs. SALib mutates problems, so callers pass a copy.
    labels : pandas.DataFrame
        Per-row bookkeeping, same index as ``samples``: ``sweep``, ``factor``, ``value`` for
        sweeps; ``trajectory``, ``step`` for Morris; ``block``, ``matrix``, ``moved`` for
        Sobol' (``matrix`` is A, AB, BA or B of Saltelli's scheme, ``moved`` the factor or group
        taken from the other matrix); no columns for grids and uncertainty designs.
    settings : dict
        Kind-specific settings (``n``, ``second_order``, ``groups``, ``levels``,
        ``trajectories``, ``grid``, ``distributions``, ...). JSON-able.
    units : dict
        Unit of each column of ``samples`` ('' when unknown, e.g. for test functions).
    run_options : tuple of str
        Columns of ``samples`` that are not factors but solver options set per run (the
        anti-recoil end state of a limiting-heave study): each chunk is then one model call
        per distinct combination of them (:mod:`recoil_uq.study.run_options`).
    """

    kind: str
    samples: pd.DataFrame
    factors: tuple[str, ...]
    problem: dict | None = None
    labels: pd.DataFrame = field(default_factory=pd.DataFrame)
    settings: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    run_options: tuple[str, ...] = ()

    def __len__(self) -> int:
        return len(self.samples)


# --------------------------------------------------------------------------------------------
# generic builders


def _frame(columns: Mapping[str, np.ndarray], n: int) -> pd.DataFrame:
    frame = pd.DataFrame(
        {
            name: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            for name, v in columns.items()
        }
    )
    frame.index = pd.RangeIndex(n, name="sample")
    return frame


def _with_base(
    varied: Mapping[str, np.ndarray], base: Mapping[str, float] | None, n: int
) -> pd.DataFrame:
    """Columns of ``base`` in its order (varied ones replaced), then the other varied ones."""
    base = dict(base or {})
    columns = {name: varied.get(name, value) for name, value in base.items()}
    columns.update({name: v for name, v in varied.items() if name not in base})
    return _frame(columns, n)


def _labels(n: int, **columns: Any) -> pd.DataFrame:
    frame = pd.DataFrame(columns) if columns else pd.DataFrame(index=range(n))
    frame.index = pd.RangeIndex(n, name="sample")
    return frame


def sweep_design(
    sweeps: Sequence[Sweep], base: Mapping[str, float], *, units: Mapping[str, str] | None = None
) -> Design:
    """One-at-a-time sweeps, one after the other; every run not swept is at ``base``.

    Parameters
    ----------
    sweeps : sequence of Sweep
        Each sweep's factor must be a key of ``base``; names must be unique.
    base : mapping
        Value of every column for a run (the base case) [unit of each factor].
    units : mapping, optional
        Unit of each column, copied to :attr:`Design.units`.
    """
    if not sweeps:
        raise ValueError("give at least one sweep")
    names = [s.name for s in sweeps]
    if len(set(names)) != len(names):
        raise ValueError(f"sweep names must be unique, got {names}")
    base = dict(base)
    rows, sweep_col, factor_col, value_col = [], [], [], []
    skipped: list[dict[str, Any]] = []
    for s in sweeps:
        for key in (s.factor, *dict(s.fixed)):
            if key not in base:
                raise ValueError(
                    f"sweep {s.name!r}: {key!r} is not a column of base ({list(base)})"
                )
        own = pd.DataFrame([{**base, **dict(s.fixed), s.factor: value} for value in s.values])
        inside = np.ones(len(own), dtype=bool)
        if s.heave_bound is not None:
            inside = s.heave_bound.inside(own)
            skipped += [
                {"sweep": s.name, **point} for point in _outside_points(own[~inside], s.heave_bound)
            ]
            if not inside.any():
                raise ValueError(
                    f"sweep {s.name!r}: every value lies outside the heave bound "
                    f"{s.heave_bound.describe()}"
                )
        for value, row in zip(np.asarray(s.values)[inside], own[inside].itertuples(index=False)):
            rows.append(list(row))
            sweep_col.append(s.name)
            factor_col.append(s.factor)
            value_col.append(float(value))
    n = len(rows)
    array = np.array(rows, dtype=float)
    samples = _frame({c: array[:, j] for j, c in enumerate(base)}, n)
    labels = _labels(n, sweep=sweep_col, factor=factor_col, value=np.array(value_col))
    varied = tuple(dict.fromkeys(s.factor for s in sweeps))
    settings = {
        "sweeps": [
            {"name": s.name, "factor": s.factor, "values": list(s.values), "fixed": dict(s.fixed)}
            | ({"heave_bound": s.heave_bound.describe()} if s.heave_bound else {})
            for s in sweeps
        ]
    }
    if any(s.heave_bound for s in sweeps):
        settings["skipped"] = skipped
    return Design("sweep", samples, varied, None, labels, settings, _units(samples, units))


def grid_design(
    values: Mapping[str, Sequence[float]],
    base: Mapping[str, float] | None = None,
    *,
    units: Mapping[str, str] | None = None,
    heave_bound: HeaveBound | None = None,
) -> Design:
    """Full factorial grid over ``values`` (C order: the last factor varies fastest).

    Parameters
    ----------
    values : mapping
        Factor name -> its distinct levels [unit of the factor].
    base : mapping, optional
        Values of the columns not on the grid.
    heave_bound : HeaveBound, optional
        Cells whose heave lies outside the physically bounded box (seastate-spec §7.3) are
        not run: ``settings["skipped"]`` lists them (their grid values and A_max) and
        ``settings["skipped_cell_index"]`` gives their flat C-order positions, so that
        :func:`~recoil_uq.study.analysis.grid_summary` lays the runs out on the full grid.
    """
    if not values:
        raise ValueError("give at least one grid factor")
    levels = {}
    for name, v in values.items():
        array = np.asarray(v, dtype=float).ravel()
        if array.size == 0:
            raise ValueError(f"grid factor {name!r}: give at least one value")
        if np.unique(array).size != array.size:
            raise ValueError(f"grid factor {name!r}: values must be distinct, got {array.tolist()}")
        levels[name] = array
    cells = np.array(list(itertools.product(*levels.values())), dtype=float)
    samples = _with_base({name: cells[:, j] for j, name in enumerate(levels)}, base, len(cells))
    settings = {
        "grid": {name: a.tolist() for name, a in levels.items()},
        "shape": [a.size for a in levels.values()],
    }
    if heave_bound is not None:
        inside = heave_bound.inside(samples)
        if not inside.any():
            raise ValueError(
                f"every grid cell lies outside the heave bound {heave_bound.describe()}"
            )
        settings.update(
            heave_bound=heave_bound.describe(),
            skipped=_outside_points(samples[~inside], heave_bound, tuple(levels)),
            skipped_cell_index=np.flatnonzero(~inside).tolist(),
        )
        samples = samples[inside].reset_index(drop=True)
        samples.index = pd.RangeIndex(len(samples), name="sample")
    n = len(samples)
    return Design(
        "grid", samples, tuple(levels), None, _labels(n), settings, _units(samples, units)
    )


def _outside_points(
    rows: pd.DataFrame, bound: HeaveBound, factors: Sequence[str] = ()
) -> list[dict[str, float]]:
    """The rows a heave bound skips, for ``design.settings``: their ``factors``, amplitude,
    frequency and A_max."""
    columns = list(dict.fromkeys([*factors, bound.amplitude, bound.frequency]))
    limit = bound.limit(rows[bound.frequency].to_numpy())
    return [
        {**{c: float(row[c]) for c in columns}, f"{bound.amplitude}_limit": float(a)}
        for (_, row), a in zip(rows.iterrows(), limit)
    ]


def _problem(factors: Sequence[FactorRange]) -> tuple[dict, list[str]]:
    """SALib problem (uniform bounds only, so ``bounds`` has one meaning) and group names."""
    if not factors:
        raise ValueError("give at least one factor")
    names = [f.name for f in factors]
    if len(set(names)) != len(names):
        raise ValueError(f"factor names must be unique, got {names}")
    groups = [f.group if f.group is not None else f.name for f in factors]
    for f in factors:
        if f.group is not None and f.group in names and f.group != f.name:
            raise ValueError(
                f"group name {f.group!r} is also the name of a factor; "
                "choose a different group name"
            )
    if len(set(groups)) < 2:
        # One group (or one factor) has S1 = ST = 1 by definition; and SALib's Sobol'
        # sampler silently ignores a single group while its analyzer does not.
        raise ValueError(
            f"a sensitivity design needs at least 2 factors or groups, got "
            f"{len(set(groups))} ({', '.join(dict.fromkeys(groups))})"
        )
    problem = {
        "num_vars": len(factors),
        "names": names,
        "bounds": [[float(f.low), float(f.high)] for f in factors],
    }
    if any(f.group is not None for f in factors):
        problem["groups"] = groups
    return problem, list(dict.fromkeys(groups))


def _clipped(factors: Sequence[FactorRange], scaled: np.ndarray) -> dict[str, np.ndarray]:
    """SALib's scaled columns, clipped to their ranges.

    SALib scales by ``x (high - low) + low``, which can land one rounding step outside the
    range (1 -> 13.260000000000002 for [2.21, 13.26]); the clip undoes only that.
    """
    return {f.name: np.clip(scaled[:, j], f.low, f.high) for j, f in enumerate(factors)}


def _bounded(
    factors: Sequence[FactorRange], samples: pd.DataFrame, labels: pd.DataFrame
) -> dict[str, str]:
    """Map each bounded factor's column from [low, high] into its bound
    (:func:`_into_bound`); returns the ``bounded`` design setting: name -> the rule."""
    return {
        f.name: _into_bound(samples, labels, f.heave_bound, f.low, f.high)
        for f in factors
        if f.bounded
    }


def _into_bound(
    samples: pd.DataFrame, labels: pd.DataFrame, bound: HeaveBound, low: float, high: float
) -> str:
    """Map the amplitude column x from [low, high] to ``low + u·(A_max(ω) − low)`` with
    ``u = (x − low)/(high − low)`` and A_max capped at ``high`` (seastate-spec §7.3).

    The unmapped column (what the sampler drew) moves to ``labels["<name> (unbounded)"]``,
    the coordinate of the elementary effects and of the regional analysis. Returns the rule,
    in words.
    """
    name = bound.amplitude
    if name not in samples.columns or bound.frequency not in samples.columns:
        raise ValueError(
            f"factor {name!r}: its bound needs the columns {name!r} and {bound.frequency!r}"
        )
    capped = HeaveBound(
        bound.max_velocity,
        bound.max_acceleration,
        min(float(bound.max_amplitude), float(high)),
        name,
        bound.frequency,
    )
    sampled = samples[name].to_numpy()
    limit = capped.limit(samples[bound.frequency].to_numpy())
    if np.any(limit < low):
        raise ValueError(
            f"factor {name!r}: A_max(omega) falls below low = {low:g} for "
            f"{bound.frequency} up to {samples[bound.frequency].max():g}"
        )
    labels[f"{name} (unbounded)"] = sampled
    samples[name] = low + (sampled - low) / (high - low) * (limit - low)
    return (
        f"u = (x - {low:g})/({high:g} - {low:g}) on [0, 1], x as sampled; "
        f"{name} = {low:g} + u (A_max - {low:g}), A_max = {capped.formula()} "
        "(seastate-spec Eq. 7.2)"
    )


def _members(factors: Sequence[FactorRange]) -> dict[str, list[str]]:
    members: dict[str, list[str]] = {}
    for f in factors:
        members.setdefault(f.group if f.group is not None else f.name, []).append(f.name)
    return members


def sobol_design(
    factors: Sequence[FactorRange],
    n: int,
    *,
    second_order: bool = False,
    seed: int | np.random.SeedSequence | None = None,
    base: Mapping[str, float] | None = None,
    units: Mapping[str, str] | None = None,
) -> Design:
    """Saltelli's cross-sampling of a scrambled Sobol' sequence (``SALib.sample.sobol``).

    Gives ``n (G + 2)`` runs, or ``n (2 G + 2)`` with ``second_order``, G being the number of
    groups (the number of factors when none is grouped). Rows come in ``n`` blocks of
    A, AB_1..AB_G, [BA_1..BA_G,] B (see :attr:`Design.labels`), the layout that
    ``SALib.analyze.sobol`` expects [1]_.

    Parameters
    ----------
    factors : sequence of FactorRange
        Factors, each uniform on its range; ``group`` groups them.
    n : int
        Number of base samples, a power of two (the Sobol' sequence is balanced only then).
    second_order : bool
        Also sample the BA matrices needed by second-order indices.
    seed : int, SeedSequence or None
        Seed of the scrambling; the same seed gives the identical design.
    base : mapping, optional
        Values of the other columns of ``samples``.
    """
    if (
        isinstance(n, (bool, np.bool_))
        or not isinstance(n, (int, np.integer))
        or n < 2
        or n & (n - 1)
    ):
        raise ValueError(
            f"n = {n!r}: the number of Sobol' base samples must be a power of two "
            ">= 2 (e.g. 512, 1024, 2048)"
        )
    problem, group_names = _problem(factors)
    rng = as_generator(seed)
    unit_sample = _salib_sobol.sample(
        copy.deepcopy(problem),
        int(n),
        calc_second_order=bool(second_order),
        scramble=True,
        seed=rng,
    )
    g = len(group_names)
    step = 2 * g + 2 if second_order else g + 2
    rows = len(unit_sample)
    position = np.arange(rows) % step
    matrix = np.where(
        position == 0, "A", np.where(position == step - 1, "B", np.where(position <= g, "AB", "BA"))
    ).astype(object)
    moved_index = np.where(position <= g, position - 1, position - 1 - g)
    moved = np.array(
        [group_names[i] if m in ("AB", "BA") else "" for i, m in zip(moved_index, matrix)],
        dtype=object,
    )
    labels = _labels(rows, block=np.arange(rows) // step, matrix=matrix, moved=moved)
    samples = _with_base(_clipped(factors, unit_sample), base, rows)
    settings = {
        "n": int(n),
        "second_order": bool(second_order),
        "groups": group_names,
        "members": _members(factors),
        "bounded": _bounded(factors, samples, labels),
    }
    return Design(
        "sobol", samples, tuple(problem["names"]), problem, labels, settings, _units(samples, units)
    )


def morris_design(
    factors: Sequence[FactorRange],
    trajectories: int,
    *,
    levels: int = 4,
    optimal_trajectories: int | None = None,
    seed: int | np.random.SeedSequence | None = None,
    base: Mapping[str, float] | None = None,
    units: Mapping[str, str] | None = None,
) -> Design:
    """Morris elementary-effect trajectories on a ``levels``-level grid (``SALib.sample.morris``).

    Each trajectory has G + 1 runs (G groups) and moves each group once by
    Δ = levels / (2 (levels - 1)) of its range. With ``optimal_trajectories`` = r, r of the
    ``trajectories`` candidates are kept, chosen for spread (Campolongo et al. [2]_ with the
    local optimisation of Ruano et al.).

    Parameters
    ----------
    factors : sequence of FactorRange
    trajectories : int
        Number of trajectories (candidates when ``optimal_trajectories`` is given), >= 2.
    levels : int
        Number of grid levels, even and >= 2.
    optimal_trajectories : int, optional
        Number of trajectories kept, 2 <= r < ``trajectories``.
    seed : int, SeedSequence or None
    """

    def _is_int(v: object) -> bool:
        return not isinstance(v, (bool, np.bool_)) and isinstance(v, (int, np.integer))

    if not _is_int(trajectories) or trajectories < 2:
        raise ValueError(f"trajectories = {trajectories!r} must be an integer >= 2")
    if not _is_int(levels) or levels < 2 or levels % 2:
        raise ValueError(f"levels = {levels!r} must be an even integer >= 2")
    if optimal_trajectories is not None and (
        not _is_int(optimal_trajectories) or not 2 <= optimal_trajectories < trajectories
    ):
        raise ValueError(
            f"optimal_trajectories = {optimal_trajectories!r} must be an integer "
            f"in [2, trajectories - 1 = {trajectories - 1}]"
        )
    problem, group_names = _problem(factors)
    rng = as_generator(seed)
    unit_sample = _salib_morris.sample(
        copy.deepcopy(problem),
        int(trajectories),
        num_levels=int(levels),
        optimal_trajectories=(None if optimal_trajectories is None else int(optimal_trajectories)),
        local_optimization=True,
        seed=rng,
    )
    size = len(group_names) + 1
    rows = len(unit_sample)
    labels = _labels(rows, trajectory=np.arange(rows) // size, step=np.arange(rows) % size)
    samples = _with_base(_clipped(factors, unit_sample), base, rows)
    settings = {
        "trajectories": int(trajectories),
        "levels": int(levels),
        "optimal_trajectories": optimal_trajectories,
        "n_trajectories": rows // size,
        "groups": group_names,
        "members": _members(factors),
        "bounded": _bounded(factors, samples, labels),
    }
    return Design(
        "morris",
        samples,
        tuple(problem["names"]),
        problem,
        labels,
        settings,
        _units(samples, units),
    )


def uncertainty_design(
    distributions: Mapping[str, Any],
    n: int,
    *,
    method: str = "latin_hypercube",
    seed: int | np.random.SeedSequence | None = None,
    base: Mapping[str, float] | None = None,
    units: Mapping[str, str] | None = None,
    heave_bound: HeaveBound | None = None,
) -> Design:
    """Independent random factors by inverse-transform sampling of a unit hypercube.

    ``method="monte_carlo"`` draws the unit points i.i.d. uniform; ``"latin_hypercube"`` uses
    ``scipy.stats.qmc.LatinHypercube`` (one point per 1/n stratum of every factor [3]_). Each
    column is then mapped through its distribution's quantile function, so LHS stratifies
    every marginal distribution. Factors are independent (no correlation is modelled).

    Parameters
    ----------
    distributions : mapping
        Factor name -> :class:`Distribution` or any object with a ``ppf`` method (e.g. a frozen
        ``scipy.stats`` distribution).
    n : int
        Number of runs, >= 2.
    method : {"latin_hypercube", "monte_carlo"}
    seed : int, SeedSequence or None
    heave_bound : HeaveBound, optional
        Samples the amplitude in the physically bounded box (seastate-spec §7.3): its
        distribution must have a finite support [low, high]; a value x drawn from it becomes
        ``low + (x − low)/(high − low)·(A_max(ω) − low)`` with A_max capped at ``high`` (for a
        uniform x, A is uniform on [low, A_max(ω)]). x is kept in
        ``labels["<amplitude> (unbounded)"]``, the rule in ``settings["bounded"]``.
    """
    if method not in UNCERTAINTY_KINDS:
        raise ValueError(f"method = {method!r}; allowed: {', '.join(UNCERTAINTY_KINDS)}")
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"n = {n!r} must be an integer >= 2")
    if not distributions:
        raise ValueError("give at least one distribution")
    names = list(distributions)
    d = len(names)
    rng = as_generator(seed)
    if method == "monte_carlo":
        unit = rng.random((int(n), d))
    else:
        try:
            sampler = qmc.LatinHypercube(d=d, rng=rng)
        except TypeError:  # scipy < 1.15 calls it seed
            sampler = qmc.LatinHypercube(d=d, seed=rng)
        unit = sampler.random(int(n))
    # Keep away from exact 0 (possible for random(): multiples of 2**-53), where unbounded
    # distributions have an infinite quantile; the clip moves no point by more than 1e-300.
    unit = np.clip(unit, np.finfo(float).tiny, np.nextafter(1.0, 0.0))
    varied = {}
    for j, name in enumerate(names):
        values = np.asarray(distributions[name].ppf(unit[:, j]), dtype=float)
        if not np.all(np.isfinite(values)):
            raise ValueError(f"factor {name!r}: its distribution gave non-finite values")
        varied[name] = values
    samples = _with_base(varied, base, int(n))
    labels = _labels(int(n))
    settings = {
        "n": int(n),
        "method": method,
        "distributions": {
            name: (dist.describe() if isinstance(dist, Distribution) else repr(dist))
            for name, dist in distributions.items()
        },
    }
    if heave_bound is not None:
        name = heave_bound.amplitude
        if name not in distributions:
            raise ValueError(f"the heave bound needs a distribution of {name!r}")
        low, high = (float(distributions[name].ppf(q)) for q in (0.0, 1.0))
        if not (math.isfinite(low) and math.isfinite(high)):
            raise ValueError(
                f"factor {name!r}: a bounded amplitude needs a distribution with "
                f"finite low and high (uniform, triangular, truncnormal), got "
                f"support [{low:g}, {high:g}]"
            )
        settings["bounded"] = {name: _into_bound(samples, labels, heave_bound, low, high)}
    return Design(method, samples, tuple(names), None, labels, settings, _units(samples, units))


def _units(samples: pd.DataFrame, units: Mapping[str, str] | None) -> dict[str, str]:
    units = dict(units or {})
    return {c: units.get(c, "") for c in samples.columns}


def study_wave_seeds(seed: int, count: int) -> np.ndarray:
    """Wave seeds ``seed·2²⁰ + i``, i = 0..count−1 (seastate-spec §7.1, §4.2) [-].

    The same i gives the same seed in every cell of a sea-state grid: common random numbers.
    ``seed`` must lie in [0, 2³²) so that the seeds stay below 2⁵³ (exact in float64).
    """
    if (
        isinstance(seed, (bool, np.bool_))
        or not isinstance(seed, (int, np.integer))
        or not 0 <= seed < 2**32
    ):
        raise ValueError(f"seed = {seed!r} must be an integer in [0, 2**32) for wave seeds")
    if count >= SEED_STRIDE:
        raise ValueError(f"at most {SEED_STRIDE - 1} wave seeds per study, got {count}")
    return float(seed) * SEED_STRIDE + np.arange(count, dtype=float)


def wave_steepness(significant_wave_height, peak_period):
    """Significant steepness ``S_p = 2π·Hs/(g·Tp²)`` [-] (seastate-spec §1.3)."""
    return (
        2.0
        * np.pi
        * np.asarray(significant_wave_height, dtype=float)
        / (GRAVITY * np.asarray(peak_period, dtype=float) ** 2)
    )


def sea_state_grid_design(
    significant_wave_height: Sequence[float],
    peak_period: Sequence[float],
    *,
    realisations: int,
    disconnect_instants: int = 1,
    instant_spacing: float = 90.0,
    max_steepness: float = 1.0 / 15.0,
    seed: int = 0,
    base: Mapping[str, float] | None = None,
    units: Mapping[str, str] | None = None,
) -> Design:
    """Hs × Tp cells × realisations × disconnect instants (seastate-spec §7.1).

    Cell (Hs_a, Tp_b), realisation i, instant j gets ``wave_seed = seed·2²⁰ + i`` (the same
    seeds in every cell: common random numbers) and ``disconnect_time = j·instant_spacing``.
    Cells steeper than ``max_steepness`` (:func:`wave_steepness`) are not run. Rows are in C
    order over (Hs, Tp, i, j), admissible cells only.

    ``labels`` has ``height_index``, ``period_index``, ``realisation`` and ``instant`` per row;
    ``settings`` the grid, the ``admissible`` table (rows Hs, columns Tp) and the counts.
    """
    heights = np.asarray(significant_wave_height, dtype=float).ravel()
    periods = np.asarray(peak_period, dtype=float).ravel()
    for name, values in (("significant_wave_height", heights), ("peak_period", periods)):
        if values.size == 0 or np.unique(values).size != values.size or np.any(values <= 0):
            raise ValueError(f"{name}: give distinct values > 0, got {values.tolist()}")
    for name, value in (
        ("realisations", realisations),
        ("disconnect_instants", disconnect_instants),
    ):
        if (
            isinstance(value, (bool, np.bool_))
            or not isinstance(value, (int, np.integer))
            or value < 1
        ):
            raise ValueError(f"{name} = {value!r} must be an integer >= 1")
    if disconnect_instants > 1 and not instant_spacing > 0:
        raise ValueError(f"instant_spacing = {instant_spacing!r} must be > 0 s")
    seeds = study_wave_seeds(seed, int(realisations))
    instants = np.arange(int(disconnect_instants)) * float(instant_spacing)
    admissible = wave_steepness(heights[:, None], periods[None, :]) <= max_steepness
    a, b, i, j = (
        index.ravel()
        for index in np.meshgrid(
            np.arange(heights.size),
            np.arange(periods.size),
            np.arange(seeds.size),
            np.arange(instants.size),
            indexing="ij",
        )
    )
    run = admissible[a, b]
    a, b, i, j = a[run], b[run], i[run], j[run]
    n = a.size
    if n == 0:
        raise ValueError(f"no cell of the grid is at most max_steepness = {max_steepness:g} steep")
    varied = {
        "significant_wave_height": heights[a],
        "peak_period": periods[b],
        "wave_seed": seeds[i],
        "disconnect_time": instants[j],
    }
    samples = _with_base(varied, base, n)
    labels = _labels(n, height_index=a, period_index=b, realisation=i, instant=j)
    settings = {
        "grid": {"significant_wave_height": heights.tolist(), "peak_period": periods.tolist()},
        "admissible": admissible.tolist(),
        "realisations": int(realisations),
        "disconnect_instants": int(disconnect_instants),
        "instant_spacing": float(instant_spacing),
        "max_steepness": float(max_steepness),
        "skipped_cells": [
            [float(heights[r]), float(periods[c])] for r, c in zip(*np.nonzero(~admissible))
        ],
        "seed_stride": SEED_STRIDE,
    }
    return Design(
        "sea_state_grid",
        samples,
        ("significant_wave_height", "peak_period"),
        None,
        labels,
        settings,
        _units(samples, units),
    )
