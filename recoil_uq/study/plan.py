"""From a validated study to its design: the one place that joins study files and designs.

``parser`` parses and validates; ``designs`` builds sample tables from explicit arguments;
:func:`build_design` sets the columns and their base values and calls the ``build`` of the
study's design kind (:data:`recoil_uq.study.kinds.KINDS`), which calls its sampler.
"""

from __future__ import annotations

from recoil_uq.errors import ModelError, StudyError
from recoil_uq.model.factors import (
    ENGINEERING_FACTORS,
    FACTORS,
    base_values,
    factor_names,
    refuse_unphysical,
)
from recoil_uq.model.guards import (
    WorkEstimate,
    WorkLimitError,
    bytes_per_run,
    integration_steps,
)
from recoil_uq.model.physics.spectrum import dnv_peak_enhancement
from recoil_uq.study.designs import DNV_LEVEL, Design
from recoil_uq.study.kinds import KINDS, DesignColumns, kind_of
from recoil_uq.study.study_file import DNV_PEAK_ENHANCEMENT, Study

__all__ = ["build_design", "design_factors", "design_estimate", "check_design_size"]


def design_factors(study: Study) -> tuple[str, ...]:
    """The columns of a study's design, in FACTORS order: the factors of its heave mode
    (:func:`~recoil_uq.model.factors.factor_names`), the engineering factors
    (model-spec-engineering E9.1) only where the study varies or fixes them.

    So a study of the paper's factors keeps its seven-column design, and the result folders
    written before the engineering factors existed still resume.
    """
    named = set(study.varied_factors) | {name for name, _ in study.fixed}
    for sweep in study.sweeps:  # sweep designs only
        named |= {name for name, _ in sweep.fixed}
    return tuple(
        name
        for name in factor_names(study.heave)
        if name not in ENGINEERING_FACTORS or name in named
    )


#: How a study is forced past the work caps (:mod:`recoil_uq.model.guards`).
HOW_TO_FORCE = "recoil-uq run --force, or [study] force = true"


def design_estimate(study: Study, n: int | None = None) -> WorkEstimate | None:
    """The runs, steps per run and memory of the study's design at ``n`` (as
    :func:`build_design`), counted from the study alone (the kind's ``runs``); None for a kind
    that cannot count its runs before building them."""
    count = kind_of(study.kind).runs
    if count is None:
        return None
    return _estimate(study, count(study, n))


def _estimate(study: Study, runs: int) -> WorkEstimate:
    options = study.resolved_options()
    # the design table and the factor coordinates of the results: two floats per column
    per_run = bytes_per_run(options) + 16.0 * len(design_factors(study))
    return WorkEstimate(int(runs), integration_steps(options), runs * per_run)


def check_design_size(study: Study, estimate: WorkEstimate) -> None:
    """Refuse a design above the work caps in one line: the estimate, how to force it."""
    options = study.resolved_options()
    try:
        estimate.refuse(
            f"{study.source}: the {study.kind} design (runs of {options.duration:g} s at "
            f"time_step {options.time_step:g} s)",
            "narrow the design (fewer levels, runs or trajectories, a smaller n), or take a "
            "larger time_step or a shorter duration",
            HOW_TO_FORCE,
        )
    except WorkLimitError as error:  # a study's error
        raise StudyError(str(error)) from None


def build_design(study: Study, n: int | None = None, *, force: bool | None = None) -> Design:
    """The design of a validated study: the columns of :func:`design_factors`, SI, fixed
    order.

    Factors the study does not vary are at :func:`recoil_uq.model.factors.base_values` (phase 0)
    or at the study's ``[fixed]`` values. Random designs use ``study.seed``; with irregular
    heave a Monte Carlo or Latin hypercube run i gets ``wave_seed = seed·2²⁰ + i``
    (seastate-spec §4.2) unless the study fixes it, and ``peak_enhancement = "dnv"`` in
    [fixed] or as a grid level gives those runs the DNV-RP-C205 γ of their Hs and Tp
    (Eq. 1.5). A grid's or uncertainty design's ``study.heave_bound`` skips the grid cells
    outside the bounded heave box or maps the sampled amplitude into it (seastate-spec §7.3).
    ``n`` replaces
    ``design.n`` of a Sobol' study (a later stage of ``design.stop``: the same sequence,
    longer).

    Before anything is built, the design's size is estimated (:func:`design_estimate`) and a
    design above the work caps (:mod:`recoil_uq.model.guards`) is refused with a one-line
    :class:`~recoil_uq.errors.StudyError`, unless ``force`` (None: ``study.force``). A drawn
    value above a factor's physical ceiling (a distribution's far tail) is refused too.
    """
    force = study.force if force is None else force
    estimate = design_estimate(study, n)
    if estimate is not None and not force:
        check_design_size(study, estimate)
    kind = kind_of(study.kind)
    if n is not None and not kind.resizable:
        resizable = " or ".join(name for name, other in KINDS.items() if other.resizable)
        raise StudyError(f"n = {n!r}: only a {resizable} design can be built at another n")
    names = design_factors(study)
    base = base_values(heave=study.heave)
    base.update(dict(study.fixed))
    base = {name: base[name] for name in names}
    units = {name: FACTORS[name].unit for name in names}
    if base.get("peak_enhancement") == DNV_PEAK_ENHANCEMENT:
        base["peak_enhancement"] = DNV_LEVEL  # replaced per row below
    try:
        design = kind.build(study, DesignColumns(names, base, units, n))
    except StudyError:
        raise
    except ValueError as error:  # what only the drawn samples show (designs.py)
        raise StudyError(f"{study.source}: {error}") from None
    if "peak_enhancement" in design.samples:
        _apply_dnv_rule(design)
    if estimate is None and not force:  # a kind that cannot count its runs: now counted
        check_design_size(study, _estimate(study, len(design)))
    try:
        refuse_unphysical(
            {name: design.samples[name].to_numpy() for name in design.samples.columns},
            f"{study.source}: the drawn design: ",
        )
    except ModelError as error:
        raise StudyError(f"{error}; narrow the distribution") from None
    return design


def _apply_dnv_rule(design: Design) -> None:
    """The runs at ``DNV_LEVEL`` ([fixed] "dnv" or that grid level) get the DNV-RP-C205 γ of
    their Hs and Tp (seastate-spec Eq. 1.5)."""
    samples = design.samples
    rule = samples["peak_enhancement"] == DNV_LEVEL
    if not rule.any():
        return
    samples.loc[rule, "peak_enhancement"] = dnv_peak_enhancement(
        samples.loc[rule, "significant_wave_height"].to_numpy(),
        samples.loc[rule, "peak_period"].to_numpy(),
    )
    design.settings["peak_enhancement"] = (
        "dnv: DNV-RP-C205 rule from Hs and Tp per run"
        if rule.all()
        else f"dnv: level {DNV_LEVEL:g} of the grid stands for the DNV-RP-C205 rule from Hs and Tp "
        "per run"
    )
