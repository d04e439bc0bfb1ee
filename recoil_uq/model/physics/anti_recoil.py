"""Anti-recoil valve (ARS) of the tensioner: orifice law, closing schedule, cavitation floor.

model-spec-engineering E6. Pure per-sample functions of numpy arrays, so a compiled kernel
can take them over. ``xp`` is the piston displacement (positive: the riser rises relative to
the cylinder), ``rate`` its time derivative ẋp [m/s].
"""

from __future__ import annotations

import numpy as np

from recoil_uq.model.params import RecoilParameters

__all__ = ["valve_coefficient", "closure", "valve_force", "delivered_force"]


def valve_coefficient(orifice_diameter, parameters: RecoilParameters):
    """Residual valve coefficient ``c_res = N_u·ρ_oil·Ar³/(2·Cd²·A_o²)`` [N·s²/m²] (E6.1).

    Each unit's rod-end oil flow ``Q = Ar·ẋp`` crosses a sharp-edged orifice of area
    ``A_o = π/4·d_o²``; 2.897e6 N·s²/m² for 3 in in the base case.
    """
    p = parameters
    area = 0.25 * np.pi * np.asarray(orifice_diameter, dtype=float) ** 2
    return (p.tensioner_units * p.oil_density * p.rod_end_area**3
            / (2.0 * p.orifice_discharge_coefficient**2 * area**2))


def closure(t, delay, ramp):
    """Smoothstep schedule ``S((t − t_d)/t_r)`` and its time derivative [-, 1/s] (E6.2)."""
    s = np.clip((t - np.asarray(delay)) / np.asarray(ramp), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / np.asarray(ramp)


def valve_force(rate, coefficient, both_ways: bool):
    """``F_v = −c_v·ẋp·|ẋp|`` [N], only on the up-stroke (ẋp > 0) unless ``both_ways`` (E6.3).

    Returns ``(F_v, dF_v/dẋp)``; both are continuous at ẋp = 0 (F_v is C¹ there).
    """
    rate = np.asarray(rate)
    speed = np.abs(rate)
    active = speed if both_ways else np.maximum(rate, 0.0)
    force = -coefficient * rate * active
    return force, -2.0 * coefficient * active


def delivered_force(spring_and_valve):
    """Cavitation floor ``F_T = max(0, F_gas + F_v)`` [N] (E6.4): the rod end cannot push down."""
    return np.maximum(spring_and_valve, 0.0)
