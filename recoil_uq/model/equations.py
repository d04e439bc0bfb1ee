"""The equations of the recoil model for one batch: constants per sample and the forcing.

:class:`Batch` assembles, from the factors of the valid samples, everything the time loop
needs: masses, the tensioner at its setting, the modes of ``(K, M)``, the initial state (the
paper's Eq. 18, or the connected quasi-static state of the force balance, E5), drag, mud
columns and the heave generator. :class:`Forcing` is the modal forcing ``g = Φᵀ f(t, u, u̇)``
of everything that is not the linear spring chain (model-spec §5; model-spec-engineering E4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoil_uq.model.heave import build_heave
from recoil_uq.model.integrator import sum3, to_modal, to_physical
from recoil_uq.model.options import ResolvedOptions, dynamic_tension_limit_of
from recoil_uq.model.params import RecoilParameters
from recoil_uq.model.physics.anti_recoil import (
    closure,
    delivered_force,
    valve_coefficient,
    valve_force,
)
from recoil_uq.model.physics.hydrodynamics import block_drag_coefficient, drag_force
from recoil_uq.model.physics.mud import MudColumn
from recoil_uq.model.physics.riser import inertia_masses, riser_properties, stiffness_matrix
from recoil_uq.model.physics.tension import (
    GasSpring,
    bore_area,
    connected_state,
    equilibrium_piston,
    gas_stiffness,
    reference_top_tension,
    rod_end_precharge,
    weights,
)
from recoil_uq.model.physics.tensioner import (
    continued_gas_law,
    dat_force,
    dat_stiffness,
    linear_dat_stiffness,
)

__all__ = [
    "Batch",
    "FormulationConstants",
    "Forcing",
    "Tensioner",
    "subset_batch",
    "normal_modes",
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
    frequencies: np.ndarray  # ω_k of the modes, (3, n) ascending [rad/s]
    modes: np.ndarray  # Φ[i, k, n]: u_i = Σ_k Φ_ik q_k, Φᵀ M Φ = I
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
    fixed: dict  # per-sample outputs known before integration (E2, E5, E7.4)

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
        start = vessel.summary()
        heave, heave_rate = start["heave_at_disconnect"], start["heave_velocity_at_disconnect"]
        zeros = np.zeros_like(depth)
        low, high = options.stroke_limits or (-np.inf, np.inf)
        low, high = np.full_like(depth, low), np.full_like(depth, high)
        kr = riser.spring_stiffness
        if options.force_balance:
            start = force_balance_constants(
                factors, riser, masses, inner, kr, heave, heave_rate, low, high, parameters, options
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
        frequencies, modes = normal_modes(stiffness_matrix(start.top_stiffness, kr), masses)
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
            frequencies=frequencies,
            modes=modes,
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
        )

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
    fixed: dict  # per-sample outputs known before integration (E2, E5, E7.4)


def force_balance_constants(
    factors,
    riser,
    masses,
    inner,
    kr,
    heave,
    heave_rate,
    low,
    high,
    parameters: RecoilParameters,
    options: ResolvedOptions,
) -> FormulationConstants:
    """Setting, tensioner, connected initial state and the outputs known before integration."""
    p = parameters
    depth, density = factors["water_depth"], factors["mud_density"]
    weight = weights(riser.line_mass, p)
    reference = reference_top_tension(
        options.tension_basis, weight, density, inner, depth, riser.top_tension, p
    )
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
    state = connected_state(spring, weight, kr, heave, heave_rate, p)
    overpull = setting - weight.total
    equilibrium = equilibrium_piston(spring, weight, p)
    mud_term = (density - p.seawater_density) * p.gravity * bore_area(inner) * depth
    fixed = {
        "top_tension": setting,
        "reference_top_tension": reference,
        "dynamic_tension_limit": dynamic_tension_limit_of(options, reference, setting),
        "overpull": overpull,
        "release_force": state.tensioner_force - weight.total,
        "equilibrium_piston_displacement": equilibrium,
        "equilibrium_clearance": equilibrium + 2.0 * overpull / kr,
        "connected_effective_tension": state.tensioner_force - weight.line - mud_term,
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
    )


def subset_batch(batch: Batch, index) -> Batch:
    """The constants of the samples ``index`` only."""
    fields = {
        name: value[..., index]
        for name, value in batch.__dict__.items()
        if isinstance(value, np.ndarray) and name != "mud_index"
    }
    columns, mud_index = np.unique(batch.mud_index[index], return_inverse=True)
    if columns.size == len(index):
        columns, mud_index = batch.mud_index[index], np.arange(len(index))
    fixed = {name: value[index] for name, value in batch.fixed.items()}
    return Batch(
        size=len(index),
        mud=batch.mud.subset(columns),
        mud_index=mud_index,
        heave=batch.heave.subset(index),
        fixed=fixed,
        **fields,
    )


def normal_modes(stiffness: np.ndarray, masses: np.ndarray):
    """Natural frequencies (3, n) and mass-normalised mode shapes Φ (3, 3, n) of (K, M).

    With ``D = M^(-1/2)``, ``D K D = Q Λ Qᵀ`` (batched symmetric eigensolver) and ``Φ = D Q``.
    """
    scale = 1.0 / np.sqrt(masses.T)  # (n, 3)
    symmetric = stiffness * scale[:, :, None] * scale[:, None, :]
    eigenvalues, vectors = np.linalg.eigh(symmetric)  # ascending
    modes = vectors * scale[:, :, None]
    return np.sqrt(eigenvalues).T, np.ascontiguousarray(modes.transpose(1, 2, 0))


class Tensioner:
    """The force-balance tensioner at one stage: gas spring, valve and floor (E3, E6).

    Attributes are per-sample arrays: ``rate`` ẋp, ``gas`` F_gas, ``stiffness`` −dF_gas/dxp,
    ``raw`` F_gas + F_v (before the floor), ``delivered`` F_T, and for the valve
    ``coefficient`` c_v(t), ``coefficient_rate`` ċ_v, ``unit_force``/``unit_slope`` F_v and
    dF_v/dẋp per unit c_v.
    """

    def __init__(
        self, batch: Batch, spring: GasSpring, parameters, both_ways: bool, t, u1, v1, x0, dx0
    ):
        xp = u1 - x0
        self.rate = v1 - dx0
        self.gas, self.stiffness = spring.force_and_stiffness(xp, parameters)
        if batch.valve.any():
            schedule, schedule_rate = closure(t, batch.valve_delay, batch.valve_ramp)
            self.coefficient = batch.valve * schedule
            self.coefficient_rate = batch.valve * schedule_rate
            self.unit_force, self.unit_slope = valve_force(self.rate, 1.0, both_ways)
            self.raw = self.gas + self.coefficient * self.unit_force
        else:
            self.coefficient = None
            self.raw = self.gas
        self.delivered = delivered_force(self.raw)

    def rate_of_raw(self, acceleration_xp):
        """d(F_gas + F_v)/dt from ẍp [N/s] (E11)."""
        slope = -self.stiffness * self.rate
        if self.coefficient is not None:
            slope = (
                slope
                + self.coefficient_rate * self.unit_force
                + self.coefficient * self.unit_slope * acceleration_xp
            )
        return slope

    def stiffness_rate(self, batch: Batch):
        """max(ω of the gas spring beyond the modal one, λ_v of the valve) [1/s] (E11)."""
        floored = self.raw <= 0.0
        excess = np.where(
            floored, batch.top_stiffness, np.abs(self.stiffness - batch.top_stiffness)
        )
        rate = np.sqrt(excess / batch.masses[0])
        if self.coefficient is not None:
            valve = np.abs(self.coefficient * self.unit_slope) / batch.masses[0]
            rate = np.maximum(rate, np.where(floored, 0.0, valve))
        return rate


class Forcing:
    """Modal forcing g = Φᵀ f(t, u, u̇) of everything that is not the linear spring chain."""

    def __init__(self, batch: Batch, parameters: RecoilParameters, options: ResolvedOptions):
        self.batch = batch
        self.parameters = parameters
        modes = batch.modes
        self.on_top = modes[0]  # Φᵀ e1, (3, n)
        self.on_friction = options.mud_friction_sign / 3.0 * (modes[0] + modes[1] + modes[2])
        self.on_frontal = options.frontal_force_sign * modes[2]
        self.drag = options.drag
        self.nonlinear = options.dat_model == "nonlinear"
        self.force_balance = options.force_balance
        self.both_ways = options.ars_direction == "both"
        self.gravity = -to_modal(modes, batch.weights)  # −Φᵀ W
        self.spring = batch.spring(self.nonlinear) if options.force_balance else None
        self.preload = float(dat_force(0.0, parameters))
        self.stiffness_ratio = np.zeros(batch.size)  # max rate of the explicit stiff terms [1/s]

    def tensioner(self, t: float, q, p, x0, dx0) -> Tensioner:
        """The force-balance tensioner in modal state (q, p) at time t."""
        return Tensioner(
            self.batch,
            self.spring,
            self.parameters,
            self.both_ways,
            t,
            sum3(self.on_top, q),
            sum3(self.on_top, p),
            x0,
            dx0,
        )

    def top_force(self, t: float, q, p, x0, dx0):
        """Tensioner force on block 1 beyond the linear spring ``−Kt·u1`` of the chain [N].

        Records how stiff the part of the tensioner left to the explicit stages is (see
        :func:`~recoil_uq.model.solver._refine_stiff_samples`).
        """
        b = self.batch
        if self.force_balance:
            tensioner = self.tensioner(t, q, p, x0, dx0)
            np.maximum(self.stiffness_ratio, tensioner.stiffness_rate(b), out=self.stiffness_ratio)
            return tensioner.delivered + b.top_stiffness * sum3(self.on_top, q)
        if not self.nonlinear:
            return b.top_stiffness * x0  # F_top = −Kt (u1 − x0)
        u1 = sum3(self.on_top, q)
        xp = u1 - x0
        # Beyond the stroke limits the gas law is continued by its tangent (E4.4).
        force, stiffness = continued_gas_law(
            xp,
            b.stroke_low,
            b.stroke_high,
            self.parameters.tensioner_count,
            self.parameters.rod_end_pressure,
            self.parameters,
        )
        excess = np.abs(b.dat_factor * stiffness - b.top_stiffness)
        np.maximum(self.stiffness_ratio, np.sqrt(excess / b.masses[0]), out=self.stiffness_ratio)
        return b.dat_factor * (force - self.preload) + b.top_stiffness * u1

    def __call__(self, t: float, q, p, friction, frontal, x0, dx0):
        g = (
            self.on_top * self.top_force(t, q, p, x0, dx0)
            + self.on_friction * friction
            + self.on_frontal * frontal
        )
        if self.force_balance:
            g += self.gravity
        if self.drag:
            velocity = to_physical(self.batch.modes, p)
            g += to_modal(self.batch.modes, drag_force(velocity, self.batch.drag_coefficient))
        return g
