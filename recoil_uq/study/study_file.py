"""Study files: a TOML description of one study, validated into a frozen :class:`Study`.

A study file says which model runs to make (the design), with which solver options, and how
to analyse them. Every key is checked: unknown keys are rejected at every level, and every
error is a :class:`StudyError` whose one-line message names the file, the key path, the bad
value and what is allowed, e.g. ::

    studies/sobol.toml: design.n = 1000: the number of Sobol' base samples must be a power
    of two >= 2 (e.g. 512, 1024, 2048)

Schema (``docs/studies.md`` has the full reference with examples)::

    [study]                      # required
    name = "sobol"               # required, non-empty string
    description = "..."          # optional
    seed = 20190406              # int >= 0; required for morris, sobol, monte_carlo,
                                 # latin_hypercube
    chunk_size = 512             # runs per chunk for the runner, int >= 1
    outputs = ["max_clearance", "min_clearance", "time_of_min_clearance"]  # metrics analysed

    [solver]                     # optional; keyword options of recoil_uq.simulate
    duration = 30.0              # s, > 0
    time_step = 0.01             # s, spacing of the time series, > 0 and <= duration
    tolerance = 3e-6             # step control of the integration (omit for the default)
    criteria = "rig"             # force balance: "rig" | "engineering" (E8's checks)
    dat_model = "linear"         # "linear" | "nonlinear"
    drag = true
    mud_friction = "printed"     # "printed" | "darcy"
    mud_friction_sign = -1       # -1 | 0 | 1
    frontal_force_sign = -1      # -1 | 0 | 1
    collision_margin = 0.0       # m, in [-1000, 1000]; also the margin of P(collision)
    keep_time_series = false

    [design]                     # required
    kind = "sobol"               # sweep | grid | morris | sobol | monte_carlo | latin_hypercube
                                 # | settings ([design.conditions], [design.settings],
                                 # [design.uncertainty]: recoil_uq.study.kinds.settings)
                                 # | limiting_heave ([design.rows], [design.settings],
                                 # heave_period, heave_amplitude, phases:
                                 # recoil_uq.study.kinds.limiting_heave)
    n = 1024                     # sobol: power of two; monte_carlo/latin_hypercube: >= 2
    second_order = true          # sobol only (default false)
    stop = { ci_width = 0.05, max_n = 65536 }  # sobol only, optional: double n until every
                                 # S1/ST interval is <= ci_width wide, or n = max_n
    trajectories = 40            # morris only, >= 2
    levels = 4                   # morris only, even >= 2 (default 4)
    optimal_trajectories = 10    # morris only, optional, 2 <= r < trajectories

    [[sweeps]]                   # sweep designs: one table per sweep, in order
    name = "phase"               # optional, default the factor key; unique
    phase_deg = [0, 30, 60]      # exactly one factor key: a list, or "section 4.4"
    fixed = { water_depth = 1500 }   # optional, this sweep only

    [factors]                    # every other kind: the varied factors
    phase_deg = [0, 90, 180]     # grid: a list of distinct values, or "section 4.4"
    heave_amplitude = { values = [0.5, 3.0, 7.0], max_velocity = 4.0, max_acceleration = 2.8 }
                                 # grid or sweep list on heave_amplitude or heave_frequency:
                                 # skip the runs above A_max(w) (seastate-spec Eq. 7.2;
                                 # optional max_amplitude [m], the 7 m cap)
    peak_enhancement = [1.0, 3.3, "dnv"]   # grid list (irregular heave): "dnv" is the
                                 # DNV-RP-C205 rule per run, also allowed in [fixed]
    [factors.water_depth]        # morris/sobol: uniform range, default the §7 range
    low = 1000
    high = 3000
    group = "riser geometry"     # optional: grouped factors move together, one index
                                 # (morris/sobol need >= 2 factors or groups)
    [factors.heave_amplitude]    # monte_carlo/latin_hypercube: a distribution
    distribution = "truncnormal" # uniform | normal | truncnormal | lognormal | triangular
    mean = 4.42
    std = 1.0
    low = 2.21
    high = 8.84
    max_velocity = 4.0           # heave_amplitude of morris/sobol (uniform range) and of
    max_acceleration = 2.8       # monte_carlo/latin_hypercube (a distribution with low and
                                 # high): the physically bounded box, A = low + u (A_max(w) -
                                 # low) with u the sampled fraction (seastate-spec §7.3)

    [fixed]                      # optional: factors held at a non-base value in every run
    water_depth = 1500

    [analysis]                   # optional, kind-specific (see below)

Factor keys are the names of :data:`recoil_uq.model.factors.FACTORS` (SI units;
``phase_deg`` in degrees) or a millimetre alias with the unit in the key
(``riser_outer_diameter_mm``, ``riser_wall_thickness_mm``), converted to metres by the
checker (:class:`recoil_uq.study.checker.Checker`) and nowhere else. A value given in
metres under a metre key that only makes sense in millimetres (``riser_outer_diameter =
533.4``) is rejected with a hint to use the ``_mm`` key. All values must lie in the global
range of model-spec §7; range bounds (``low``, ``high``) may equal the ends of that range.

``[analysis]`` keys:

- sobol: ``calc_second_order`` (default ``design.second_order``; true needs second-order
  sampling), ``conf_level`` (0.95), ``num_resamples`` (100), ``failed`` = ``"refuse"``
  (default: any failed run is an error that lists them) or ``"drop_blocks"`` (drop every
  Saltelli block that holds a failed run; unbiased only when failures do not depend on the
  inputs);
- morris: ``conf_level``, ``num_resamples``, ``failed`` = ``"drop_trajectories"`` (default)
  or ``"refuse"``;
- monte_carlo / latin_hypercube: ``quantiles`` (default [0.05, 0.25, 0.5, 0.75, 0.95]),
  ``conf_level`` (of the P(collision) interval, 0.95), ``failed`` = ``"refuse"`` (default) or
  ``"drop"`` (statistics of the successful runs only); ``rsa`` (false) with ``rsa_output``
  (a metric, default ``"min_clearance"``), ``rsa_threshold`` (in its unit; default the
  collision margin for min_clearance), ``rsa_unsafe`` (``"below"`` or ``"above"`` the
  threshold), ``rsa_bins`` (10); ``delta`` (false) with ``delta_resamples`` (10): regional
  and delta indices (``Study.regional_options``, ``OUT/regional.nc``);
- settings: ``criterion``, ``unsafe_probability_limit``, ``conf_level``, ``failed``,
  ``margin_scale`` (:func:`recoil_uq.study.kinds.settings.parse_analysis`);
- sweep / grid: none.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from recoil_uq.errors import StudyError
from recoil_uq.model.factors import FACTORS
from recoil_uq.model.metrics import ANALYSABLE_METRICS
from recoil_uq.model.options import ResolvedOptions, SolverOptions
from recoil_uq.model.params import wang_gao_2019
from recoil_uq.study.designs import Distribution, FactorRange, HeaveBound, Sweep

__all__ = [
    "Study",
    "StudyError",
    "METRICS",
    "DEFAULT_OUTPUTS",
    "DEFAULT_CHUNK_SIZE",
    "FACTOR_KEYS",
    "DNV_PEAK_ENHANCEMENT",
]


#: Per-sample scalar metrics of :func:`recoil_uq.simulate` that a study may analyse.
METRICS = ANALYSABLE_METRICS
DEFAULT_OUTPUTS = ("max_clearance", "min_clearance", "time_of_min_clearance")
DEFAULT_CHUNK_SIZE = 512

#: Keys that name a factor in a study file -> (factor name, file units per SI unit, unit in
#: the file).
FACTOR_KEYS: dict[str, tuple[str, float, str]] = {
    **{name: (name, 1.0, f.unit) for name, f in FACTORS.items()},
    **{
        f"{name}_{f.display_unit}": (name, f.display_scale, f.display_unit)
        for name, f in FACTORS.items()
        if f.display_unit
    },
}

#: ``peak_enhancement = "dnv"`` in [fixed] or in a grid list: the DNV-RP-C205 rule per run
#: (seastate-spec §4.5, Eq. 1.5).
DNV_PEAK_ENHANCEMENT = "dnv"


def _unpack(pairs: tuple[tuple[str, Any], ...]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in pairs}


@dataclass(frozen=True)
class Study:
    """A validated study (build it with :func:`~recoil_uq.study.parser.load_study` or
    :func:`~recoil_uq.study.parser.parse_study`).

    All values are SI (``phase_deg`` in degrees) and immutable; the ``*_options`` properties
    return fresh plain dicts (JSON-able) each time.

    Attributes
    ----------
    name, description : str
    kind : str
        Design kind, a key of :data:`recoil_uq.study.kinds.KINDS`.
    seed : int or None
        Seed of random designs and of bootstrap confidence intervals.
    chunk_size : int
        Runs per chunk for the runner.
    outputs : tuple of str
        Metrics analysed (:data:`METRICS`).
    sweeps : tuple of Sweep
        Sweep designs only.
    grid : tuple of (factor, values)
        Grid designs only, in FACTOR_NAMES order.
    ranges : tuple of FactorRange
        Morris / Sobol' designs only, in FACTOR_NAMES order.
    distributions : tuple of (factor, Distribution)
        Uncertainty designs only, in FACTOR_NAMES order.
    heave_bound : HeaveBound or None
        Grid and uncertainty designs: the physically bounded heave (seastate-spec §7.3) that
        skips grid cells or maps the sampled amplitude. Sweeps carry their own, Morris and
        Sobol' ranges theirs.
    fixed : tuple of (factor, value)
        Factors held at a non-base value in every run.
    varied_factors : tuple of str
        The factors the design varies, in FACTORS order (what the kind's record,
        :data:`recoil_uq.study.kinds.KINDS`, says of the parsed study).
    force : bool
        ``[study] force = true``: run the study past the work caps
        (:mod:`recoil_uq.model.guards`), as ``recoil-uq run --force`` does.
    source : str
        File the study was read from (``"<string>"`` for
        :func:`~recoil_uq.study.parser.parse_study`).
    text : str
        The TOML text, for provenance.
    """

    name: str
    kind: str
    description: str = ""
    seed: int | None = None
    chunk_size: int = DEFAULT_CHUNK_SIZE
    outputs: tuple[str, ...] = DEFAULT_OUTPUTS
    solver: tuple[tuple[str, Any], ...] = ()
    design: tuple[tuple[str, Any], ...] = ()
    sweeps: tuple[Sweep, ...] = ()
    grid: tuple[tuple[str, tuple[float, ...]], ...] = ()
    ranges: tuple[FactorRange, ...] = ()
    distributions: tuple[tuple[str, Distribution], ...] = ()
    heave_bound: HeaveBound | None = None
    fixed: tuple[tuple[str, float], ...] = ()
    analysis: tuple[tuple[str, Any], ...] = ()
    regional: tuple[tuple[str, Any], ...] = ()
    varied_factors: tuple[str, ...] = ()
    force: bool = False
    source: str = "<string>"
    text: str = field(default="", repr=False, compare=False)

    @property
    def solver_options(self) -> dict[str, Any]:
        """Keyword options for ``recoil_uq.simulate`` (only those the file sets)."""
        return _unpack(self.solver)

    def resolved_options(self) -> ResolvedOptions:
        """The solver options of the runs, every default resolved (base parameters)."""
        return SolverOptions.from_mapping(self.solver_options).resolve(wang_gao_2019)

    @property
    def design_options(self) -> dict[str, Any]:
        """Kind-specific design settings with defaults filled in (``n``, ``levels``, ...)."""
        return _unpack(self.design)

    @property
    def analysis_options(self) -> dict[str, Any]:
        """Keyword options for :func:`recoil_uq.study.analysis.analyze`, defaults filled in."""
        return _unpack(self.analysis)

    @property
    def regional_options(self) -> dict[str, Any]:
        """Uncertainty designs: what ``[analysis]`` asks of regional (``rsa``) and delta
        indices, defaults filled in (``rsa`` and ``delta`` False when not asked for)."""
        return _unpack(self.regional)

    @property
    def heave(self) -> str:
        """The heave mode of the study's solver ("regular" or "irregular")."""
        return dict(self.solver).get("heave", "regular")
