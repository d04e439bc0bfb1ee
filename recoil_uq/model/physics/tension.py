"""Force balance: weights, the tension setting and the tensioner given by it (model-spec-engineering E2-E5).

Pure per-sample functions of numpy arrays (they broadcast over samples), so a compiled kernel
can take them over. Forces upward positive, tensions positive, ``xp`` the piston displacement
from mid-stroke (positive: the rod-end gas volume grows, the riser rises relative to the
cylinder).

References
----------
.. [1] API RP 16Q, "Design, selection, operation and maintenance of marine drilling riser
   systems" (minimum top tension; quoted from memory, see docs/engineering.md).
.. [2] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from recoil_uq.model.params import RecoilParameters

__all__ = ["Weights", "weights", "bore_area", "reference_top_tension", "rod_end_precharge",
           "gas_force", "gas_stiffness", "GasSpring", "connected_state", "equilibrium_piston",
           "BISECTIONS"]

#: Bisection steps of the monotone root finders (E5): the bracket shrinks by 2**-100.
BISECTIONS = 100


class Weights(NamedTuple):
    """Submerged weights of the force balance, E2.1 [N], arrays over samples."""

    line: np.ndarray      #: w·L, the riser line
    lmrp: np.ndarray      #: W_LMRP = MLMRP·g
    blocks: np.ndarray    #: (W1, W2, W3), shape (3, n)
    total: np.ndarray     #: W_tot = w·L + W_LMRP


def weights(line_mass, parameters: RecoilParameters) -> Weights:
    """Block weights from the submerged line mass ``M_line = ms·L + mb·Lb`` [kg] (E2.1)."""
    line = np.asarray(line_mass, dtype=float) * parameters.gravity
    lmrp = np.full_like(line, parameters.lmrp_mass * parameters.gravity)
    third = line / 3.0
    return Weights(line, lmrp, np.stack([third, third, third + lmrp]), line + lmrp)


def bore_area(riser_inner_diameter):
    """Internal area of the riser ``A_i = π/4·Dri²`` [m²] (E2.2, E7.1)."""
    return 0.25 * np.pi * np.asarray(riser_inner_diameter, dtype=float) ** 2


def reference_top_tension(basis, weight: Weights, mud_density, riser_inner_diameter,
                          water_depth, top_tension_paper, parameters: RecoilParameters):
    """Reference top tension ``T_ref`` [N] of the ``tension_basis`` (E2.2).

    ``"rp16q"``: ``[f_wt·(w·L + W_LMRP) + (ρm − ρw)·g·A_i·L]·N_u/(R_f·(N_u − n))`` [1]_;
    ``"wang_gao_2019"``: the paper's ``F0 = (1+γ)·w·L`` (``top_tension_paper``); a number:
    that tension.
    """
    p = parameters
    if basis == "wang_gao_2019":
        return np.asarray(top_tension_paper, dtype=float)
    if basis == "rp16q":
        mud = ((np.asarray(mud_density) - p.seawater_density) * p.gravity
               * bore_area(riser_inner_diameter) * np.asarray(water_depth))
        minimum = p.weight_tolerance_factor * weight.total + mud
        units = p.tensioner_units
        return minimum * units / (p.ring_reduction_factor * (units - p.tensioners_out_of_service))
    return np.full(np.shape(weight.total), float(basis))


def rod_end_precharge(setting, parameters: RecoilParameters):
    """Rod-end pressure ``p_h0 = (T_set/N_u + p_l0·Ap)/Ar`` that delivers the setting [Pa] (E3.1)."""
    p = parameters
    return (np.asarray(setting) / p.tensioner_units + p.rear_end_pressure * p.rear_end_area) \
        / p.rod_end_area


def gas_force(xp, precharge, parameters: RecoilParameters):
    """Gas law of the units at the setting, ``G(xp)`` [N] (E3.2); NaN where a volume is ≤ 0."""
    p = parameters
    rod = p.rod_end_volume + p.rod_end_area * xp
    rear = p.rear_end_volume - p.rear_end_area * xp
    with np.errstate(invalid="ignore", divide="ignore"):
        force = p.tensioner_units * (
            precharge * (p.rod_end_volume / rod) ** p.polytropic_exponent * p.rod_end_area
            - p.rear_end_pressure * (p.rear_end_volume / rear) ** p.polytropic_exponent
            * p.rear_end_area)
    return np.where((rod > 0) & (rear > 0), force, np.nan)


def gas_stiffness(xp, precharge, parameters: RecoilParameters):
    """``K_G(xp) = −dG/dxp`` [N/m] (E3.2); NaN where a volume is ≤ 0."""
    p = parameters
    n = p.polytropic_exponent
    rod = p.rod_end_volume + p.rod_end_area * xp
    rear = p.rear_end_volume - p.rear_end_area * xp
    with np.errstate(invalid="ignore", divide="ignore"):
        stiffness = p.tensioner_units * n * (
            precharge * p.rod_end_area**2 * p.rod_end_volume**n / rod ** (n + 1)
            + p.rear_end_pressure * p.rear_end_area**2 * p.rear_end_volume**n / rear ** (n + 1))
    return np.where((rod > 0) & (rear > 0), stiffness, np.nan)


class GasSpring(NamedTuple):
    """The spring force ``F_gas(xp)`` of the tensioner given by its setting (E3.2).

    Linear: ``T_set − K·xp``. Nonlinear: ``T_set + k·[G_c(xp) − T_set]`` with ``G_c`` the gas
    law inside the stroke limits and its tangent beyond them (C¹, E4.4). Arrays over samples.
    """

    setting: np.ndarray       #: T_set [N]
    stiffness: np.ndarray     #: k·K0, the stiffness at the setting [N/m]
    factor: np.ndarray        #: k, dat_stiffness_factor [-]
    precharge: np.ndarray     #: p_h0 [Pa]
    low: np.ndarray           #: s_down [m]
    high: np.ndarray          #: s_up [m]
    nonlinear: bool

    def force_and_stiffness(self, xp, parameters: RecoilParameters):
        """``(F_gas(xp), K(xp) = −dF_gas/dxp)`` [N, N/m]."""
        if not self.nonlinear:
            return self.setting - self.stiffness * xp, self.stiffness
        edge = np.clip(xp, self.low, self.high)           # xp inside, the limit beyond it
        stiffness = gas_stiffness(edge, self.precharge, parameters)
        law = gas_force(edge, self.precharge, parameters) - stiffness * (xp - edge)
        return (self.setting + self.factor * (law - self.setting), self.factor * stiffness)

    def force(self, xp, parameters: RecoilParameters):
        return self.force_and_stiffness(xp, parameters)[0]


def _bisect(function, low, high):
    """Root of a function increasing in ``x`` over ``[low, high]`` per sample (vectorised)."""
    low, high = np.array(low, dtype=float), np.array(high, dtype=float)
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        above = function(middle) > 0.0
        high = np.where(above, middle, high)
        low = np.where(above, low, middle)
    return 0.5 * (low + high)


class ConnectedState(NamedTuple):
    """The connected, quasi-static state at the disconnection instant (E5), arrays over samples."""

    piston: np.ndarray          #: xp0 [m]
    tensioner_force: np.ndarray  #: F_T0 = F_gas(xp0) [N]
    displacement: np.ndarray    #: u(0), (3, n) [m]
    velocity: np.ndarray        #: u̇(0), (3, n) [m/s]
    bop: np.ndarray             #: u_BOP, the LMRP block while connected [m]


def connected_state(spring: GasSpring, weight: Weights, riser_stiffness, heave, heave_rate,
                    parameters: RecoilParameters) -> ConnectedState:
    """Positions and velocities of the connected riser at the heave phase (E5).

    ``xp0`` solves ``xp0 + x0(0) = 2·[F_gas(xp0) − T_set]/Kr`` (``|xp0| ≤ |x0|``); the
    velocities follow the heave quasi-statically.
    """
    kr = np.asarray(riser_stiffness, dtype=float)
    w1, w2, _ = weight.blocks
    bop = -(2.0 * spring.setting - weight.line) / kr
    if spring.nonlinear:
        bound = np.abs(heave) + 1e-9
        xp0 = _bisect(lambda x: x + heave - 2.0 * (spring.force(x, parameters) - spring.setting) / kr,
                      -bound, bound)
    else:
        xp0 = -heave / (1.0 + 2.0 * spring.stiffness / kr)
    force, stiffness = spring.force_and_stiffness(xp0, parameters)
    t1, t2 = force - w1, force - w1 - w2
    u3 = bop
    u2 = u3 + t2 / kr
    u1 = u2 + t1 / kr
    rate = -heave_rate / (1.0 + 2.0 * stiffness / kr)
    tension_rate = -stiffness * rate
    zero = np.zeros_like(u1)
    return ConnectedState(xp0, force, np.stack([u1, u2, u3]),
                          np.stack([2.0 * tension_rate / kr, tension_rate / kr, zero]), bop)


def equilibrium_piston(spring: GasSpring, weight: Weights, parameters: RecoilParameters):
    """``xp_eq`` with ``F_gas(xp_eq) = W_tot`` (no heave, no mud; E5) [m]."""
    if not spring.nonlinear:
        return (spring.setting - weight.total) / spring.stiffness
    reach = 10.0 * (np.abs(spring.low) + np.abs(spring.high)) + np.abs(
        (spring.setting - weight.total) / spring.stiffness)
    return _bisect(lambda x: weight.total - spring.force(x, parameters), -reach, reach)
