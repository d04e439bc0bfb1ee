"""Direct-acting tensioner (DAT): gas-spring force and stiffness (Eqs. 3-4, App. B of [1]_).

The piston displacement ``xp`` is measured relative to the cylinder, positive when the
rod-end gas volume grows (model-spec §3). All functions take numpy arrays and broadcast.

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

import numpy as np

from recoil_uq.model.params import RecoilParameters
from recoil_uq.errors import ModelError

__all__ = ["gas_volumes", "dat_force", "dat_stiffness", "linear_dat_stiffness"]


def gas_volumes(piston_displacement, parameters: RecoilParameters):
    """Rod-end and rear-end gas volumes of one tensioner [m3].

    ``Vh = Vhi + Ar·xp`` and ``Vl = Vli − Ap·xp`` (App. B). A volume at or below zero means
    the piston has stroked out: the sample is physically impossible.

    Parameters
    ----------
    piston_displacement : array_like
        Piston displacement relative to the cylinder, positive when the rod-end volume grows [m].
    parameters : RecoilParameters
    """
    xp = np.asarray(piston_displacement, dtype=float)
    p = parameters
    return p.rod_end_volume + p.rod_end_area * xp, p.rear_end_volume - p.rear_end_area * xp


def dat_force(piston_displacement, parameters: RecoilParameters):
    """Tension force of all N tensioners, Eq. (3) of [1]_ [N].

    ``F = N·[phi·(Vhi/(Vhi + Ar·xp))^n·Ar − pli·(Vli/(Vli − Ap·xp))^n·Ap]``, polytropic gas.
    About 6.81 MN at ``xp = 0`` for :data:`~recoil_uq.params.wang_gao_2019`. Returns NaN where
    a gas volume is not positive (see :func:`gas_volumes`).
    """
    p = parameters
    rod, rear = gas_volumes(piston_displacement, p)
    with np.errstate(invalid="ignore", divide="ignore"):
        rod_term = p.rod_end_pressure * (p.rod_end_volume / rod) ** p.polytropic_exponent
        rear_term = p.rear_end_pressure * (p.rear_end_volume / rear) ** p.polytropic_exponent
    force = p.tensioner_count * (rod_term * p.rod_end_area - rear_term * p.rear_end_area)
    return np.where((rod > 0) & (rear > 0), force, np.nan)


def dat_stiffness(piston_displacement, parameters: RecoilParameters):
    """Stiffness of all N tensioners ``K = −dF/dxp``, Eq. (4) of [1]_ [N/m].

    ``K = N·n·[phi·Ar²·Vhi^n/(Vhi + Ar·xp)^(n+1) + pli·Ap²·Vli^n/(Vli − Ap·xp)^(n+1)]``.
    Convex in ``xp``: it falls, then rises (the paper's Fig. 6). NaN where a volume is not positive.
    """
    p = parameters
    n = p.polytropic_exponent
    rod, rear = gas_volumes(piston_displacement, p)
    with np.errstate(invalid="ignore", divide="ignore"):
        rod_term = p.rod_end_pressure * p.rod_end_area**2 * p.rod_end_volume**n / rod ** (n + 1)
        rear_term = p.rear_end_pressure * p.rear_end_area**2 * p.rear_end_volume**n / rear ** (n + 1)
    stiffness = p.tensioner_count * n * (rod_term + rear_term)
    return np.where((rod > 0) & (rear > 0), stiffness, np.nan)


def linear_dat_stiffness(parameters: RecoilParameters) -> float:
    """Spring stiffness Kt of the linear DAT model: max of K over ``|xp| <= Sp`` [N/m].

    Sec. 4.4.5 of [1]_: "the maximum spring stiffness is chosen". K is convex in ``xp``, so
    the maximum over the interval is at one of its ends (≈ 449 kN/m at ``xp = −Sp`` for the
    base case). The range ``Sp`` is ``parameters.stiffness_piston_range``, whatever the
    sample's heave amplitude. Raises ValueError when the range strokes a volume out.
    """
    ends = np.array([-1.0, 1.0]) * parameters.stiffness_piston_range
    stiffness = dat_stiffness(ends, parameters)
    if not np.all(np.isfinite(stiffness)):
        raise ModelError(f"stiffness_piston_range = {parameters.stiffness_piston_range} m strokes "
                         "a DAT gas volume out; choose a range inside the cylinder")
    return float(stiffness.max())
