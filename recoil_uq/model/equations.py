"""The equations of the recoil model for one batch: the constants of every sample.

:class:`Batch` assembles, from the factors of the valid samples, everything the compiled
kernel (:mod:`recoil_uq.model.kernel`) needs: masses, the tensioner at its setting, the
natural periods of ``(K, M)``, the initial state (the paper's Eq. 18, or the
connected quasi-static state of the force balance, E5), drag, mud columns and the heave.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoil_uq.model.heave import build_heave
from recoil_uq.model.options import ResolvedOptions, dynamic_tension_limit_of
from recoil_uq.model.params import RecoilParameters
from recoil_uq.model.physics.anti_recoil import (
    valve_coefficient,
)
from recoil_uq.model.physics.hydrodynamics import block_drag_coefficient
from recoil_uq.model.physics.mud import MudColumn
from recoil_uq.model.physics.riser import (
    inertia_masses,
    natural_periods,
    riser_properties,
    stiffness_matrix,
)
from recoil_uq.model.physics.tension import (
    GasSpring,
    Weights,
    bore_area,
    connected_state,
    equilibrium_piston,
    gas_stiffness,
    reference_top_tension,
    rod_end_precharge,
    weights,
)
from recoil_uq.model.physics.tensioner import (
    dat_stiffness,
    linear_dat_stiffness,
)
from recoil_uq.model.rig import RigConstants, rig_constants

__all__ = [
    "Batch",
    "FormulationConstants",
    "force_balance_constants",
]


@dataclass(frozen=True)
class Batch:
    """Per-sample constants of the integration, arrays over the valid samples.

    Force-balance fields (E2-E6) hold zeros in the paper's formulation.
    """

    size: int
    elongation: np.ndarray  # clearance offset: ΔL (paper), −u_BOP (force balance) [m]
    masses: np.ndarray  # (3, n) [kg]
    top_stiffness: np.ndarray  # Kt or k·K0, the tensioner spring of the modes [N/m]
    dat_factor: np.ndarray  # k_factor [-]
    natural_periods: np.ndarray  # T_k of the modes, (3, n), longest first [s]
    heave: object  # RegularHeave or IrregularHeave (recoil_uq.model.heave)
    drag_coefficient: np.ndarray  # c of Eq. (8) per block [N s²/m²]
    mud: MudColumn  # one column per distinct (depth, inner diameter, density)
    mud_index: np.ndarray  # the column of each sample
    initial_displacement: np.ndarray  # u(0), (3, n) [m]
    initial_velocity: np.ndarray  # u̇(0), (3, n) [m/s]
    initial_piston: np.ndarray  # xp(0) [m]
    stroke_low: np.ndarray  # s_down [m] (−inf: none)
    stroke_high: np.ndarray  # s_up [m] (+inf: none)
    weights: np.ndarray  # (W1, W2, W3), (3, n) [N]
    setting: np.ndarray  # T_set [N]
    precharge: np.ndarray  # p_h0 [Pa]
    riser_stiffness: np.ndarray  # Kr [N/m]
    bore_share: np.ndarray  # A_i / (Aa + Ain): contents force on the wall per A·Δp [-]
    valve: np.ndarray  # c_res [N s²/m²]
    valve_delay: np.ndarray  # t_d [s]
    valve_ramp: np.ndarray  # t_r [s]
    water_depth: np.ndarray  # L [m]
    fixed: dict  # per-sample outputs known before integration (E2, E5, E7.4, R1-R2)
    weight: Weights | None  # the blocks' weights and W_tot (force balance; None: paper)
    rig: RigConstants | None  # the rig step's constants (force balance; None: paper)
    settled_frequency: np.ndarray  # ω of the settled state: the heave's, or 2π/Tp [rad/s]

    @classmethod
    def build(
        cls,
        factors: dict[str, np.ndarray],
        parameters: RecoilParameters,
        options: ResolvedOptions,
        components=None,
    ) -> Batch:
        p = parameters
        depth = factors["water_depth"]
        outer = factors["riser_outer_diameter"]
        inner = outer - 2.0 * factors["riser_wall_thickness"]
        density = factors["mud_density"]
        riser = riser_properties(depth, outer, inner, parameters)
        masses = inertia_masses(riser, depth, outer, inner, density, parameters, options.inertia)
        dat_factor = factors["dat_stiffness_factor"]
        vessel = build_heave(factors, options, components)
        heave = vessel.summary()["heave_at_disconnect"]
        zeros = np.zeros_like(depth)
        settled_frequency = _settled_frequency(vessel, factors)
        low, high = options.stroke_limits or (-np.inf, np.inf)
        low, high = np.full_like(depth, low), np.full_like(depth, high)
        kr = riser.spring_stiffness
        if options.force_balance:
            start = force_balance_constants(
                factors, riser, masses, inner, kr, vessel, low, high, parameters, options
            )
        else:
            base_stiffness = (
                dat_stiffness(0.0, parameters)
                if options.dat_model == "nonlinear"
                else linear_dat_stiffness(parameters)
            )
            elongation = riser.static_elongation
            initial_u = np.stack([zeros, -0.5 * elongation, -elongation])  # Eq. (18)
            start = FormulationConstants(
                top_stiffness=dat_factor * float(base_stiffness),
                elongation=elongation,
                initial_displacement=initial_u,
                initial_velocity=np.zeros_like(initial_u),
                initial_piston=-heave,
                weights=np.zeros_like(initial_u),
                setting=zeros,
                precharge=zeros,
                fixed={},
            )
        periods = natural_periods(stiffness_matrix(start.top_stiffness, kr), masses)
        drag = (
            block_drag_coefficient(depth, outer, p.seawater_density, p.tangential_drag_coefficient)
            if options.drag
            else np.zeros_like(depth)
        )
        # Sweeps, grids and Morris designs share few mud columns: drain each one once.
        key = np.stack([depth, inner, density])
        columns, mud_index = np.unique(key, axis=1, return_inverse=True)
        if columns.shape[1] == depth.size:  # nothing shared: keep sample order
            columns, mud_index = key, np.arange(depth.size)
        mud_index = mud_index.ravel()
        mud = MudColumn.build(
            columns[0], columns[1], parameters, options.mud_friction, mud_density=columns[2]
        )
        anti = options.force_balance and options.anti_recoil
        valve = valve_coefficient(factors["ars_orifice_diameter"], p) if anti else zeros
        return cls(
            size=depth.size,
            elongation=start.elongation,
            masses=masses,
            top_stiffness=start.top_stiffness,
            dat_factor=dat_factor,
            natural_periods=periods,
            heave=vessel,
            drag_coefficient=drag,
            mud=mud,
            mud_index=mud_index,
            initial_displacement=start.initial_displacement,
            initial_velocity=start.initial_velocity,
            initial_piston=start.initial_piston,
            stroke_low=low,
            stroke_high=high,
            weights=start.weights,
            setting=start.setting,
            precharge=start.precharge,
            riser_stiffness=kr,
            bore_share=bore_area(inner) / mud.area[mud_index],
            valve=valve,
            valve_delay=factors["ars_delay"],
            valve_ramp=factors["ars_ramp_time"],
            water_depth=depth,
            fixed=start.fixed,
            weight=start.weight,
            rig=start.rig,
            settled_frequency=settled_frequency,
        )

    def settled_amplitude(self) -> np.ndarray:
        """A of the settled state (R4.2) [m]: the regular heave's amplitude; for irregular
        heave the significant single amplitude of the realisation, ``Hs_x/2 = 2σ``.

        R4.2 [G] reads ``max|x0|`` over the run, which grows with the run's length, so a
        settled verdict changed when ``duration`` was doubled (24 of 600 runs of the
        operability study, measured); ``2σ`` is a property of the sea state (over a 90 s run
        the expected ``max|x0|`` is about ``2.1σ``)."""
        amplitude = self.heave.amplitude
        if amplitude.ndim == 1:
            return amplitude
        return 0.5 * self.heave.summary()["significant_heave"]

    def spring(self, nonlinear: bool) -> GasSpring:
        """The force-balance tensioner spring of these samples (E3.2)."""
        return GasSpring(
            self.setting,
            self.top_stiffness,
            self.dat_factor,
            self.precharge,
            self.stroke_low,
            self.stroke_high,
            nonlinear,
        )


@dataclass(frozen=True)
class FormulationConstants:
    """What a formulation hands to its :class:`Batch` (the fields of the same names), arrays
    over the samples: the tensioner spring of the modes, the initial state, and in force
    balance the weights, the setting and the outputs known before integration (E2-E5;
    :func:`force_balance_constants`). The paper's formulation gives its spring Kt, the state
    of Eq. (18) and zeros for the force-balance fields."""

    top_stiffness: np.ndarray  # Kt or k·K0, the tensioner spring of the modes [N/m]
    elongation: np.ndarray  # clearance offset: ΔL (paper), −u_BOP (force balance) [m]
    initial_displacement: np.ndarray  # u(0), (3, n) [m]
    initial_velocity: np.ndarray  # u̇(0), (3, n) [m/s]
    initial_piston: np.ndarray  # xp(0) [m]
    weights: np.ndarray  # (W1, W2, W3), (3, n) [N]
    setting: np.ndarray  # T_set [N]
    precharge: np.ndarray  # p_h0 [Pa]
    fixed: dict  # per-sample outputs known before integration (E2, E5, E7.4, R1-R2)
    weight: Weights | None = None  # force balance only
    rig: RigConstants | None = None  # force balance only


def _settled_frequency(vessel, factors) -> np.ndarray:
    """ω of the settled state (R4.2): the regular heave's frequency; for irregular heave
    2π/Tp, or without a peak period (a spectrum table, explicit components) the frequency of
    each sample's largest component [rad/s]."""
    if vessel.frequency.ndim == 1:
        return vessel.frequency
    if "peak_period" in factors:
        return 2.0 * np.pi / factors["peak_period"]
    largest = np.argmax(vessel.amplitude, axis=1)
    return vessel.frequency[np.arange(largest.size), largest]


def force_balance_constants(
    factors,
    riser,
    masses,
    inner,
    kr,
    vessel,
    low,
    high,
    parameters: RecoilParameters,
    options: ResolvedOptions,
) -> FormulationConstants:
    """Setting, tensioner, connected initial state (at the start of a pre-release interval,
    R3.1) and the outputs known before integration (E2, E5, E7.4, R1-R2)."""
    p = parameters
    depth, density = factors["water_depth"], factors["mud_density"]
    weight = weights(riser.line_mass, p)
    reference = reference_top_tension(
        options.tension_basis, weight, density, inner, depth, riser.top_tension, p
    )
    minimum = reference_top_tension("rp16q", weight, density, inner, depth, riser.top_tension, p)
    setting = factors["top_tension_ratio"] * reference
    precharge = rod_end_precharge(setting, p)
    if options.tensioner_stiffness is not None:
        base = np.full_like(setting, options.tensioner_stiffness)
    else:  # the default: the gas-law tangent at the setting (E3.2)
        base = gas_stiffness(0.0, precharge, p)
    top = factors["dat_stiffness_factor"] * base
    spring = GasSpring(
        setting,
        top,
        factors["dat_stiffness_factor"],
        precharge,
        low,
        high,
        options.dat_model == "nonlinear",
    )
    limit = dynamic_tension_limit_of(options, reference, setting, p)
    rig, rig_fixed = rig_constants(
        factors, setting, top, precharge, weight, minimum, limit, options, p
    )
    at_release = vessel.summary()
    heave = at_release["heave_at_disconnect"]
    heave_rate = at_release["heave_velocity_at_disconnect"]
    early = rig.start < 0.0
    if early.any():  # the connected state where the pre-release interval starts (R3.1)
        x0, rate = vessel.at(rig.start)
        heave, heave_rate = np.where(early, x0, heave), np.where(early, rate, heave_rate)
    state = connected_state(spring, weight, kr, heave, heave_rate, p)
    overpull = setting - weight.total
    equilibrium = equilibrium_piston(spring, weight, p)
    mud_term = (density - p.seawater_density) * p.gravity * bore_area(inner) * depth
    fixed = {
        "top_tension": setting,
        "reference_top_tension": reference,
        "dynamic_tension_limit": limit,
        "overpull": overpull,
        "release_force": state.tensioner_force - weight.total,
        "equilibrium_piston_displacement": equilibrium,
        "equilibrium_clearance": equilibrium + 2.0 * overpull / kr,
        "connected_effective_tension": state.tensioner_force - weight.line - mud_term,
        **rig_fixed,
    }
    return FormulationConstants(
        top_stiffness=top,
        elongation=-state.bop,
        initial_displacement=state.displacement,
        initial_velocity=state.velocity,
        initial_piston=state.piston,
        weights=weight.blocks,
        setting=setting,
        precharge=precharge,
        fixed=fixed,
        weight=weight,
        rig=rig,
    )
