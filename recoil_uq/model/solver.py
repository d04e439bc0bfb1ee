"""Simulation of a batch of samples: the recoil model's public entry point (model-spec §5-6).

:func:`simulate` validates the options and the factors, assembles the batch
(:mod:`recoil_uq.model.equations`), hands it to the compiled kernel
(:mod:`recoil_uq.model.kernel`: every sample integrated on its own adaptive steps, with its
events and monitors), evaluates the acceptance checks of the force balance and packs the
dataset (:mod:`recoil_uq.model.dataset`).

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from recoil_uq.errors import ModelError
from recoil_uq.model import kernel
from recoil_uq.model.dataset import to_dataset
from recoil_uq.model.equations import Batch
from recoil_uq.model.factors import check_factor_scope, physical_violations
from recoil_uq.model.guards import before_solve
from recoil_uq.model.heave import resolve_heave_samples
from recoil_uq.model.metrics import METRICS, metrics_of
from recoil_uq.model.options import (
    DEFAULT_TIME_STEP,
    DEFAULT_TOLERANCE,
    ResolvedOptions,
    SolverOptions,
)
from recoil_uq.model.params import ParameterError, RecoilParameters, wang_gao_2019
from recoil_uq.model.rig import check_rig_inputs, rig_checks, rig_violations

__all__ = ["simulate", "DEFAULT_TIME_STEP"]


def simulate(
    samples,
    *,
    duration: float | None = None,
    time_step: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    dat_model: str = "linear",
    drag: bool = True,
    mud_friction: str = "printed",
    mud_friction_sign: float = -1.0,
    frontal_force_sign: float = -1.0,
    collision_margin: float = 0.0,
    keep_time_series: bool = False,
    parameters: RecoilParameters | Mapping[str, float] | None = None,
    formulation: str = "wang_gao_2019",
    inertia: str | None = None,
    stroke_limits: tuple[float, float] | None = None,
    tension_basis: str | float | None = None,
    tensioner_stiffness: float | None = None,
    dynamic_tension_limit: float | str | None = None,
    anti_recoil: bool | None = None,
    ars_direction: str | None = None,
    clearance_margin: float | None = None,
    tensioner_force_limit: float | None = None,
    effective_tension_limit: float | None = None,
    lmrp_velocity_limit: float | None = None,
    ars_trigger: str | None = None,
    ars_trigger_velocity: float | None = None,
    ars_trigger_stroke: float | None = None,
    ars_end_state: str | None = None,
    ars_end_delay: float | None = None,
    units_lost_at_eds: int | None = None,
    telescopic_joint_stroke: tuple[float, float] | None = None,
    recoil_window: float | None = None,
    top_out_speed_limit: float | None = None,
    settled_stroke_margin: float | None = None,
    criteria: str | None = None,
    heave: str | None = None,
    wave_spectrum="jonswap",
    spectrum_normalisation: str = "dnv",
    rao="sdof",
    wave_components: int = 256,
    frequency_band=(0.5, 4.0),
    component_amplitudes: str = "rayleigh",
    heave_components=None,
    keep_heave_components: bool = False,
    threads: int | None = None,
) -> xr.Dataset:
    """Recoil response of a batch of samples after an emergency disconnection.

    Parameters
    ----------
    samples : pandas.DataFrame or mapping of factor name to array
        Study factors per sample (model-spec §7, model-spec-engineering E9.1):
        ``phase_deg`` [deg], ``water_depth`` [m], ``heave_amplitude`` [m],
        ``heave_frequency`` [rad/s], ``dat_stiffness_factor`` [-], ``riser_outer_diameter``
        [m], ``riser_wall_thickness`` [m], ``mud_density`` [kg/m³]; force balance only:
        ``top_tension_ratio`` [-] and, with the valve, ``ars_delay`` [s], ``ars_ramp_time``
        [s], ``ars_orifice_diameter`` [m]. A missing factor takes the base case; an unknown
        name, or a force-balance factor off its base value where the run cannot use it,
        raises ValueError.
    duration : float, optional
        Simulated time after disconnection [s]; default
        :data:`~recoil_uq.model.options.DEFAULT_DURATION` (30 s), with ``heave="irregular"``
        :data:`~recoil_uq.model.options.DEFAULT_IRREGULAR_DURATION` (90 s).
    time_step : float, optional
        Spacing of the time series [s] (``keep_time_series``); default
        :data:`DEFAULT_TIME_STEP`, rounded down so that a whole number of intervals spans
        ``duration``. The integration takes its own steps (``tolerance``): no output depends
        on it.
    tolerance : float
        Tolerance of each sample's step control, relative and absolute in SI units (m, m/s);
        default :data:`~recoil_uq.model.options.DEFAULT_TOLERANCE`.
    dat_model : {"linear", "nonlinear"}
        Tensioner as a linear spring or the gas-spring force law (Eq. 3; E3.2).
    drag : bool
        Hydrodynamic drag on the blocks (Eq. 8).
    mud_friction : {"printed", "darcy"}
        Annulus pressure drop as printed (A-2) or the textbook Darcy-Weisbach form.
    mud_friction_sign, frontal_force_sign : {-1, 0, 1}
        Sign of the riser-wall friction ``Ff/3`` on each block and of the frontal force
        ``Fend`` on the LMRP block; -1 is downward, 0 switches the force off.
    collision_margin : float
        ``collision`` is true where the minimum clearance falls below this [m].
    keep_time_series : bool
        Also return ``clearance(sample, time)`` and the other time series.
    parameters : RecoilParameters or mapping, optional
        The parameter set (default :data:`~recoil_uq.model.params.wang_gao_2019`), or a mapping
        of field overrides applied to it.
    formulation : {"wang_gao_2019", "force_balance"}
        The paper's displacement model (default, model-spec §5) or the engineering force
        balance (model-spec-engineering E1-E8).
    inertia : {"submerged", "dry", "dry_contents"}, optional
        Block inertia (E4.3); None: "submerged" for the paper, "dry" for the force balance.
    stroke_limits : (float, float), optional
        Piston stroke limits ``(s_down, s_up)`` [m] (E4.4); None: (−8, 8) m in force
        balance, the 10 %-volume limits for the paper's nonlinear law, none for its linear one.
    tension_basis : {"rp16q", "wang_gao_2019"} or float, optional
        Reference top tension (E2.2) [N if a number]; None: "rp16q". Force balance only, as
        are all the keywords below.
    tensioner_stiffness : float, optional
        Linear tensioner stiffness K0 [N/m] (E3.2); None: the gas-law tangent at the setting.
    dynamic_tension_limit : float or "derived", optional
        The rig's dynamic tension limit, total [N] (R1.2); None: the rating
        ``dtl_per_unit · tensioner_units`` of the parameters; "derived": E2.4's T_ref/0.9,
        flagged in ``rig_data_fallbacks``.
    anti_recoil : bool, optional
        The anti-recoil valve (E6); None: off.
    ars_direction : {"up", "both"}, optional
        Strokes the valve throttles (E6.3); None: "up".
    clearance_margin, tensioner_force_limit : float, optional
        Limits of the clearance and min_tension checks (E8) [m, N]; None: 1 m, 0 N.
    effective_tension_limit, lmrp_velocity_limit : float, optional
        Limits of the effective tension and LMRP velocity checks (E8) [N, m/s]; None: 0 N,
        5 m/s.
    ars_trigger : {"eds", "velocity", "stroke"}, optional
        What arms the anti-recoil valve (R3.1): the EDS signal after ``ars_delay`` (which may
        be negative: armed before the unlatch, the LMRP clamped until t = 0), the stroke rate
        reaching ``ars_trigger_velocity`` [m/s] (None: 2 m/s) or the stroke reaching
        ``ars_trigger_stroke`` [m] (None: 2 m), each followed by ``ars_delay``. None: "eds".
    ars_trigger_velocity, ars_trigger_stroke : float, optional
        The levels of the "velocity" and "stroke" triggers.
    ars_end_state : {"none", "isolate", "lock"}, optional
        What follows the throttle (R3.3): nothing (the valve stays a damper), APV isolation
        ``ars_end_delay`` after the closure (the tensioners on the accumulator alone), or the
        cylinder lock, engaging at the top of the next up-stroke after ``ars_end_delay`` and
        slipping outside ``[lock_floor_force, lock_relief_force]``. None: "none".
    ars_end_delay : float, optional
        Delay of the isolation or the arming of the lock after the closure [s]; None: 0.
    units_lost_at_eds : int, optional
        Tensioner units lost at the disconnection (R2.3), ``0 <= n < tensioner_units``;
        None: 0.
    telescopic_joint_stroke : (float, float), optional
        The telescopic joint's stroke ``(down, up)`` [m] (R1.3); the tighter of it and
        ``stroke_limits`` governs. None: ``stroke_limits``.
    recoil_window : float, optional
        The recoil window T_r [s] (R4.1), ``0 < T_r <= duration``: the rig's checks read
        ``[0, min(T_r, first stroke-limit arrival)]``. None: 30 s (or ``duration`` if shorter).
    top_out_speed_limit : float, optional
        Largest speed of a first arrival at the upper stroke limit (``top_out``) [m/s];
        None: 0.5 m/s.
    settled_stroke_margin : float, optional
        Stroke the settled state must keep from each limit (``settled_stroke``) [m]; None: 0.
    criteria : {"rig", "engineering"}, optional
        The acceptance table (R4.3): the rig's ``RIG_CHECKS`` (default) or E8's ``CHECKS``
        as before the rig step.
    heave : {"regular", "irregular"}, optional
        ``"regular"`` (default): ``A sin(ωt + φ)`` from ``heave_amplitude``,
        ``heave_frequency``, ``phase_deg``. ``"irregular"``: a sea state (seastate-spec
        §3), from the factors ``significant_wave_height`` [m], ``peak_period`` [s],
        ``peak_enhancement``, ``wave_seed`` and ``disconnect_time`` [s]; every sample its own
        sea state, seed and instant. The default duration is then 90 s.
    wave_spectrum : "jonswap" or SpectrumTable
        JONSWAP (DNV-RP-C205 form, §1.1) or a table (§1.2; no ``peak_period`` or
        ``peak_enhancement`` then, ``significant_wave_height`` scales it when given).
    spectrum_normalisation : {"dnv", "exact"}
        JONSWAP ``A_γ = 1 − 0.287 ln γ``, or the exact ``m0 = Hs²/16``.
    rao : str, HeaveRAO, SdofRAO or mapping
        Heave RAO at the moonpool (§2): "sdof" (Tn 10 s, ζ 0.5), "unity",
        "generic_drillship_head", "generic_drillship_beam", a table or an SdofRAO.
    wave_components : int
        N components, in [1, 4096].
    frequency_band : (float, float)
        Band ``(b_lo, b_hi)`` as multiples of the peak frequency.
    component_amplitudes : {"rayleigh", "deterministic"}
        Rayleigh-distributed amplitudes (Eq. 3.4) or ``c_k = c̄_k``.
    heave_components : HeaveComponents, optional
        Explicit realisation-time components, (K,) shared or (n_samples, K) (§3.6); imply
        ``heave="irregular"`` and replace the spectrum factors (not ``disconnect_time``).
    keep_heave_components : bool
        Also return ``component_frequency`` [rad/s], ``component_amplitude`` [m] and
        ``component_phase`` [rad] (sample, component), in realisation time.
    threads : int, optional
        Share the samples of this call among so many numba threads (default 1: the studies
        take their parallelism from processes, ``--n-jobs``). The numbers do not change.

    Returns
    -------
    xarray.Dataset
        Dimension ``sample`` (and ``mode``, ``time``); the factors as coordinates; the
        metrics of :data:`recoil_uq.model.metrics.METRICS` of the formulation
        (:func:`~recoil_uq.model.metrics.metrics_of`), ``collision`` and ``status`` ("ok" or
        the reason a sample could not be solved; its metrics are then NaN). ``min_clearance``
        is the fall-back minimum: the clearance starts at 0 and rises, so the minimum is
        sought from the first time the LMRP stops rising (the clearance at the end if it
        never does). A stroke-out is an outcome, not a failure (E4.4).
    """
    parameters = _resolve_parameters(parameters)
    if heave is None:
        heave = "regular" if heave_components is None else "irregular"
    given = SolverOptions(
        duration=duration,
        time_step=time_step,
        tolerance=tolerance,
        dat_model=dat_model,
        drag=drag,
        mud_friction=mud_friction,
        mud_friction_sign=mud_friction_sign,
        frontal_force_sign=frontal_force_sign,
        collision_margin=collision_margin,
        keep_time_series=keep_time_series,
        formulation=formulation,
        inertia=inertia,
        stroke_limits=stroke_limits,
        tension_basis=tension_basis,
        tensioner_stiffness=tensioner_stiffness,
        dynamic_tension_limit=dynamic_tension_limit,
        anti_recoil=anti_recoil,
        ars_direction=ars_direction,
        clearance_margin=clearance_margin,
        tensioner_force_limit=tensioner_force_limit,
        effective_tension_limit=effective_tension_limit,
        lmrp_velocity_limit=lmrp_velocity_limit,
        ars_trigger=ars_trigger,
        ars_trigger_velocity=ars_trigger_velocity,
        ars_trigger_stroke=ars_trigger_stroke,
        ars_end_state=ars_end_state,
        ars_end_delay=ars_end_delay,
        units_lost_at_eds=units_lost_at_eds,
        telescopic_joint_stroke=telescopic_joint_stroke,
        recoil_window=recoil_window,
        top_out_speed_limit=top_out_speed_limit,
        settled_stroke_margin=settled_stroke_margin,
        criteria=criteria,
        heave=heave,
        wave_spectrum=wave_spectrum,
        spectrum_normalisation=spectrum_normalisation,
        rao=rao,
        wave_components=wave_components,
        frequency_band=frequency_band,
        component_amplitudes=component_amplitudes,
        keep_heave_components=keep_heave_components,
    )
    options = given.resolve(parameters)
    factors = resolve_heave_samples(samples, parameters, given, heave_components)
    check_factor_scope(samples, options.force_balance, options.anti_recoil, parameters)
    check_rig_inputs(options, parameters)
    before_solve(factors, options, parameters)  # ranges, work caps (model/guards.py)
    status = physical_violations(factors, parameters)
    rig = rig_violations(factors, options, parameters)
    status = np.where(status == "", rig, status)
    valid = np.flatnonzero(status == "")
    explicit = None if heave_components is None else heave_components.subset(valid)
    batch = Batch.build({k: v[valid] for k, v in factors.items()}, parameters, options, explicit)
    outputs, series = kernel.integrate(batch, parameters, options, threads=_threads(threads))
    _flag_non_finite(outputs, options)
    outputs.update(batch.heave.summary())  # properties of the input: not flagged above
    if options.keep_heave_components:
        components = batch.heave.components()
        series.update(
            component_frequency=components.frequency,
            component_amplitude=components.amplitude,
            component_phase=components.phase,
        )
    if options.force_balance:
        outputs.update(rig_checks(outputs, options, parameters))
    status[valid] = outputs.pop("status")
    return to_dataset(factors, valid, outputs, series, status, options, parameters)


def _threads(threads) -> int:
    """The ``threads`` keyword: None (one thread) or an integer ≥ 1."""
    if threads is None:
        return 1
    if (
        isinstance(threads, (bool, np.bool_))
        or not isinstance(threads, (int, np.integer))
        or (threads < 1)
    ):
        raise ModelError(f"threads = {threads!r}: allowed: None or an integer >= 1")
    return int(threads)


def _resolve_parameters(parameters) -> RecoilParameters:
    if parameters is None:
        return wang_gao_2019
    if isinstance(parameters, RecoilParameters):
        return parameters
    if isinstance(parameters, Mapping):
        return wang_gao_2019.replace(**dict(parameters))
    raise ParameterError(
        "parameters must be a RecoilParameters, a mapping of overrides or "
        f"None, got {type(parameters).__name__}"
    )


def _flag_non_finite(outputs, options: ResolvedOptions) -> None:
    """Last guard: an "ok" sample whose metrics are not all finite is reported, not returned."""
    for name in metrics_of(options.formulation, options.criteria):
        metric = METRICS[name]
        if metric.kind != "scalar" or metric.event or name not in outputs:
            continue
        bad = np.flatnonzero(~np.isfinite(outputs[name]) & (outputs["status"] == "ok"))
        for i in bad:
            outputs["status"][i] = (
                f"numerical failure: {name} is {outputs[name][i]} (the "
                "sample is beyond what the model can integrate)"
            )
