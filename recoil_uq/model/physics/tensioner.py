"""Direct-acting tensioner (DAT): gas-spring force and stiffness (Eqs. 3-4, App. B of [1]_).

The piston displacement ``xp`` is measured relative to the cylinder, positive when the
rod-end gas volume grows (model-spec §3). All functions take numpy arrays and broadcast.

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

import numpy as np

from recoil_uq.errors import ModelError
from recoil_uq.model.params import RecoilParameters

__all__ = [
    "gas_volumes",
    "dat_force",
    "dat_stiffness",
    "gas_law_force",
    "gas_law_stiffness",
    "continued_gas_law",
    "linear_dat_stiffness",
]


def gas_volumes(piston_displacement, parameters: RecoilParameters):
    r"""Rod-end and rear-end gas volumes of one tensioner, Eqs. (B-1), (B-2) of [1]_.

    A volume at or below zero means the piston has stroked out: the sample is physically
    impossible (:func:`dat_force` and :func:`dat_stiffness` return NaN there).

    Parameters
    ----------
    piston_displacement : array_like
        Piston displacement xp relative to the cylinder, positive when the rod-end gas volume
        grows (the riser rises relative to the cylinder) [m].
    parameters : RecoilParameters
        Tensioner count N, rod- and rear-end areas Ar, Ap [m²], initial gas volumes Vhi,
        Vli [m³], initial pressures phi, pli [Pa] and polytropic exponent n [-].

    Returns
    -------
    rod_end : numpy.ndarray
        Rod-end gas volume Vh, the shape of ``piston_displacement`` [m³].
    rear_end : numpy.ndarray
        Rear-end gas volume Vl, the shape of ``piston_displacement`` [m³].

    Notes
    -----
    .. math::

       V_h = V_{hi} + A_r x_p \quad \text{(B-1)}, \qquad
       V_l = V_{li} - A_p x_p \quad \text{(B-2)}

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019
    >>> rod, rear = gas_volumes(4.42, wang_gao_2019)
    >>> round(float(rod), 6), round(float(rear), 6)
    (6.905216, 1.161354)
    """
    xp = np.asarray(piston_displacement, dtype=float)
    p = parameters
    return p.rod_end_volume + p.rod_end_area * xp, p.rear_end_volume - p.rear_end_area * xp


def dat_force(piston_displacement, parameters: RecoilParameters):
    r"""Tension force of all N direct-acting tensioners, Eq. (3) of [1]_.

    Polytropic gas springs on both sides of each piston (B-3), force on the rod (B-4), N units
    in parallel (model-spec §3).

    Parameters
    ----------
    piston_displacement : array_like
        Piston displacement xp relative to the cylinder, positive when the rod-end gas volume
        grows (the riser rises relative to the cylinder) [m].
    parameters : RecoilParameters
        Tensioner count N, rod- and rear-end areas Ar, Ap [m²], initial gas volumes Vhi,
        Vli [m³], initial pressures phi, pli [Pa] and polytropic exponent n [-].

    Returns
    -------
    numpy.ndarray
        Total upward tensioner force F_DAT, the shape of ``piston_displacement``; NaN where a
        gas volume is not positive (see :func:`gas_volumes`) [N].

    Notes
    -----
    .. math::

       F_{DAT}(x_p) = N\left[p_{hi}\left(\frac{V_{hi}}{V_{hi} + A_r x_p}\right)^n A_r
                      - p_{li}\left(\frac{V_{li}}{V_{li} - A_p x_p}\right)^n A_p\right]

    The force falls as ``xp`` grows: it is largest at negative ``xp`` (the paper's Fig. 5).
    About 6.81 MN at ``xp = 0`` for :data:`~recoil_uq.model.params.wang_gao_2019`
    (model-spec §3).

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019
    >>> round(float(dat_force(0.0, wang_gao_2019)) / 1e6, 5)
    6.80739
    """
    return gas_law_force(
        piston_displacement, parameters.tensioner_count, parameters.rod_end_pressure, parameters
    )


def gas_law_force(piston_displacement, units, rod_end_pressure, parameters: RecoilParameters):
    """Eq. (3) for ``units`` tensioners whose rod-end gas is at ``rod_end_pressure`` [Pa] at
    xp = 0: :func:`dat_force` with the paper's N and p_hi, the force balance's gas law
    (:func:`~recoil_uq.model.physics.tension.gas_force`) with N_u and the precharge [N]."""
    p = parameters
    rod, rear = gas_volumes(piston_displacement, p)
    with np.errstate(invalid="ignore", divide="ignore"):
        rod_term = rod_end_pressure * (p.rod_end_volume / rod) ** p.polytropic_exponent
        rear_term = p.rear_end_pressure * (p.rear_end_volume / rear) ** p.polytropic_exponent
    force = units * (rod_term * p.rod_end_area - rear_term * p.rear_end_area)
    return np.where((rod > 0) & (rear > 0), force, np.nan)


def dat_stiffness(piston_displacement, parameters: RecoilParameters):
    r"""Stiffness of all N tensioners, ``K = −dF/dxp``, Eq. (4) of [1]_.

    Parameters
    ----------
    piston_displacement : array_like
        Piston displacement xp relative to the cylinder, positive when the rod-end gas volume
        grows (the riser rises relative to the cylinder) [m].
    parameters : RecoilParameters
        Tensioner count N, rod- and rear-end areas Ar, Ap [m²], initial gas volumes Vhi,
        Vli [m³], initial pressures phi, pli [Pa] and polytropic exponent n [-].

    Returns
    -------
    numpy.ndarray
        Total tensioner stiffness K_DAT (positive: the force falls as ``xp`` grows), the shape
        of ``piston_displacement``; NaN where a gas volume is not positive [N/m].

    Notes
    -----
    .. math::

       K_{DAT}(x_p) = -\frac{dF_{DAT}}{dx_p}
                    = N n\left[\frac{p_{hi} A_r^2 V_{hi}^n}{(V_{hi} + A_r x_p)^{n+1}}
                    + \frac{p_{li} A_p^2 V_{li}^n}{(V_{li} - A_p x_p)^{n+1}}\right]

    N units in parallel add their stiffnesses, Eqs. (B-5), (B-6). Convex in ``xp``: it falls,
    then rises (the paper's Fig. 6).

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019
    >>> round(float(dat_stiffness(0.0, wang_gao_2019)) / 1e3, 3)
    315.86
    """
    return gas_law_stiffness(
        piston_displacement, parameters.tensioner_count, parameters.rod_end_pressure, parameters
    )


def gas_law_stiffness(piston_displacement, units, rod_end_pressure, parameters: RecoilParameters):
    """Eq. (4), −d/dxp of :func:`gas_law_force`, for ``units`` tensioners [N/m]."""
    p = parameters
    n = p.polytropic_exponent
    rod, rear = gas_volumes(piston_displacement, p)
    with np.errstate(invalid="ignore", divide="ignore"):
        rod_term = rod_end_pressure * p.rod_end_area**2 * p.rod_end_volume**n / rod ** (n + 1)
        rear_term = (
            p.rear_end_pressure * p.rear_end_area**2 * p.rear_end_volume**n / rear ** (n + 1)
        )
    stiffness = units * n * (rod_term + rear_term)
    return np.where((rod > 0) & (rear > 0), stiffness, np.nan)


def continued_gas_law(
    piston_displacement, low, high, units, rod_end_pressure, parameters: RecoilParameters
):
    """Force [N] and stiffness [N/m] of :func:`gas_law_force` inside the stroke limits
    ``[low, high]`` [m], continued beyond them by its tangent at the limit (C¹;
    model-spec-engineering E4.4)."""
    xp = np.asarray(piston_displacement, dtype=float)
    edge = np.clip(xp, low, high)
    stiffness = gas_law_stiffness(edge, units, rod_end_pressure, parameters)
    return gas_law_force(edge, units, rod_end_pressure, parameters) - stiffness * (
        xp - edge
    ), stiffness


def linear_dat_stiffness(parameters: RecoilParameters) -> float:
    r"""Spring stiffness Kt of the linear DAT model: the maximum of K over ``|xp| <= Sp``.

    Sec. 4.4.5 of [1]_: "the maximum spring stiffness is chosen" (model-spec §3). The range
    ``Sp`` is ``parameters.stiffness_piston_range``, whatever the sample's heave amplitude; the
    study factor ``dat_stiffness_factor`` scales the result elsewhere.

    Parameters
    ----------
    parameters : RecoilParameters
        Tensioner count N, rod- and rear-end areas Ar, Ap [m²], initial gas volumes Vhi,
        Vli [m³], initial pressures phi, pli [Pa] and polytropic exponent n [-].
        ``stiffness_piston_range`` is Sp [m].

    Returns
    -------
    float
        Kt, the largest :func:`dat_stiffness` over ``−Sp <= xp <= Sp`` [N/m].

    Raises
    ------
    ModelError
        When ``xp = ±Sp`` strokes a gas volume out.

    Notes
    -----
    .. math::

       K_t = \max_{|x_p| \le S_p} K_{DAT}(x_p) = \max\{K_{DAT}(-S_p),\ K_{DAT}(S_p)\}

    K_DAT of Eq. (4) is convex in ``xp``, so the maximum over the interval is at one of its
    ends: ≈ 449 kN/m at ``xp = −Sp`` for the base case (model-spec §3).

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019
    >>> round(linear_dat_stiffness(wang_gao_2019) / 1e3, 3)
    449.027
    """
    ends = np.array([-1.0, 1.0]) * parameters.stiffness_piston_range
    stiffness = dat_stiffness(ends, parameters)
    if not np.all(np.isfinite(stiffness)):
        raise ModelError(
            f"stiffness_piston_range = {parameters.stiffness_piston_range} m strokes "
            "a DAT gas volume out; choose a range inside the cylinder"
        )
    return float(stiffness.max())
