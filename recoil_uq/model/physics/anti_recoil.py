"""Anti-recoil valve (ARS) of the tensioner: orifice law, closing schedule, cavitation floor.

model-spec-engineering E6. Pure per-sample functions of numpy arrays, so a compiled kernel
can take them over. ``xp`` is the piston displacement (positive: the riser rises relative to
the cylinder), ``rate`` its time derivative ẋp [m/s].
"""

from __future__ import annotations

import numpy as np

from recoil_uq.model.params import RecoilParameters

__all__ = [
    "valve_coefficient",
    "closure",
    "valve_force",
    "delivered_force",
    "ars_opening",
    "orifice_of_opening",
]


def ars_opening(orifice_diameter, full_bore_diameter):
    """The crew's throttle setting: the opening ``100·(d_o/d_full)²`` [%] of a full-bore
    valve ``d_full`` (model-spec-rig R1.4; 3 in of 6 in is 25 %).

    >>> float(ars_opening(0.0762, 0.1524))
    25.0
    """
    return 100.0 * (np.asarray(orifice_diameter, dtype=float) / full_bore_diameter) ** 2


def orifice_of_opening(opening, full_bore_diameter):
    """The orifice diameter [m] of an opening [%] of the full bore (:func:`ars_opening`
    inverted).

    >>> round(float(orifice_of_opening(44.44444444444444, 0.1524)), 6)
    0.1016
    """
    return full_bore_diameter * np.sqrt(np.asarray(opening, dtype=float) / 100.0)


def valve_coefficient(orifice_diameter, parameters: RecoilParameters):
    r"""Residual (fully closed) quadratic coefficient of the anti-recoil valve (E6.1).

    Each unit's rod-end oil flow ``Q = Ar·ẋp`` crosses a sharp-edged orifice of area
    ``A_o = π/4·d_o²``; the pressure drop on the N_u rod ends acts on the ring.

    Parameters
    ----------
    orifice_diameter : array_like
        Orifice diameter d_o (factor ``ars_orifice_diameter``), > 0 [m].
    parameters : RecoilParameters
        Tensioner units N_u [-], oil density ρ_oil [kg/m³], rod-end area Ar [m²] and orifice
        discharge coefficient Cd [-].

    Returns
    -------
    numpy.ndarray
        c_res, such that the valve force is ``−c_res·ẋp·|ẋp|`` once closed [N·s²/m²].

    Notes
    -----
    .. math::

       \Delta p = \frac{\rho_{oil}\,Q|Q|}{2 C_d^2 A_o^2}, \qquad
       c_{res} = \frac{N_u\,\rho_{oil}\,A_r^3}{2 C_d^2 A_o^2}, \qquad
       A_o = \frac{\pi}{4} d_o^2

    Base case (3 in orifice): 2.897150e6 N·s²/m², so a 1.5 m/s up-stroke costs 6.5 MN (E6.1).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E6.1.

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019
    >>> round(float(valve_coefficient(0.0762, wang_gao_2019)) / 1e6, 6)
    2.89715
    """
    p = parameters
    area = 0.25 * np.pi * np.asarray(orifice_diameter, dtype=float) ** 2
    return (
        p.tensioner_units
        * p.oil_density
        * p.rod_end_area**3
        / (2.0 * p.orifice_discharge_coefficient**2 * area**2)
    )


def closure(t, delay, ramp):
    r"""Closing schedule of the anti-recoil valve, a smoothstep in time (E6.2).

    Parameters
    ----------
    t : array_like
        Time since disconnection [s].
    delay : array_like
        Closure delay t_d (factor ``ars_delay``), ≥ 0 [s].
    ramp : array_like
        Closure ramp time t_r (factor ``ars_ramp_time``), > 0 [s].

    Returns
    -------
    fraction : numpy.ndarray
        S, 0 while open, 1 when closed to the residual orifice [-].
    rate : numpy.ndarray
        dS/dt [1/s].

    Notes
    -----
    .. math::

       c_v(t) = c_{res}\,S\!\left(\frac{t - t_d}{t_r}\right), \qquad
       S(s) = \begin{cases} 0 & s \le 0 \\ 3s^2 - 2s^3 & 0 < s < 1 \\ 1 & s \ge 1
              \end{cases}

    S is C¹ in time, so a fixed-step integrator keeps its order across the schedule.

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E6.2.

    Examples
    --------
    Half-way through a 1 s ramp:

    >>> fraction, rate = closure(0.5, 0.0, 1.0)
    >>> float(fraction), float(rate)
    (0.5, 1.5)
    """
    s = np.clip((t - np.asarray(delay)) / np.asarray(ramp), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / np.asarray(ramp)


def valve_force(rate, coefficient, both_ways: bool):
    r"""Anti-recoil valve force on the tension ring and its derivative (E6.1, E6.3).

    Parameters
    ----------
    rate : array_like
        Piston velocity ẋp relative to the cylinder, positive on the up-stroke (the riser
        rising relative to the cylinder) [m/s].
    coefficient : array_like
        Valve coefficient c_v(t) = c_res·S at this time, see :func:`valve_coefficient` and
        :func:`closure` [N·s²/m²].
    both_ways : bool
        ``ars_direction="both"``: act on both strokes; otherwise (``"up"``) only while
        ẋp > 0.

    Returns
    -------
    force : numpy.ndarray
        F_v, positive upward; ≤ 0 on the up-stroke [N].
    derivative : numpy.ndarray
        dF_v/dẋp [N·s/m].

    Notes
    -----
    .. math::

       F_v = -c_v\,\dot x_p\,|\dot x_p| \quad \text{("both")}, \qquad
       F_v = -c_v\,\dot x_p \max(\dot x_p, 0) \quad \text{("up")}

    Both F_v and dF_v/dẋp are continuous at ẋp = 0 (F_v is C¹ there).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E6.1, E6.3.

    Examples
    --------
    Base-case residual coefficient, 1.5 m/s up-stroke (E6.1: 6.5 MN):

    >>> force, derivative = valve_force(1.5, 2.89715e6, both_ways=False)
    >>> round(float(force) / 1e6, 2)
    -6.52
    """
    rate = np.asarray(rate)
    speed = np.abs(rate)
    active = speed if both_ways else np.maximum(rate, 0.0)
    force = -coefficient * rate * active
    return force, -2.0 * coefficient * active


def delivered_force(spring_and_valve):
    r"""Tensioner force with the cavitation floor of the rod end (E6.4).

    On the up-stroke the throttle lowers the rod-end pressure, which cannot go below zero, so
    the tensioner cannot push the ring down.

    Parameters
    ----------
    spring_and_valve : array_like
        F_gas(xp) + F_v, the spring force plus the valve force, positive upward [N].

    Returns
    -------
    numpy.ndarray
        Delivered tensioner force F_T, ≥ 0, positive upward [N].

    Notes
    -----
    .. math::

       F_T = \max\left(0,\ F_{gas}(x_p) + F_v\right)

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E6.4.

    Examples
    --------
    >>> delivered_force([-2.919e6, 7.6468e6]).tolist()
    [0.0, 7646800.0]
    """
    return np.maximum(spring_and_valve, 0.0)
