"""Hydrodynamic drag on the riser blocks (Eq. 8 of [1]_).

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

import numpy as np

__all__ = ["block_drag_coefficient", "drag_force"]


def block_drag_coefficient(
    water_depth, riser_outer_diameter, seawater_density, tangential_drag_coefficient
):
    r"""Quadratic drag coefficient of one riser block of length L/3, Eq. (8) of [1]_.

    The tangential (skin) drag on the outer surface ``π·Dro·L/3`` of a block, with dynamic
    pressure ``½·ρw·u̇²``, written as ``fD = −c·u̇·|u̇|`` (see :func:`drag_force`).

    Parameters
    ----------
    water_depth : array_like
        Riser length L, equal to the water depth; each block is L/3 long [m].
    riser_outer_diameter : array_like
        Riser outer diameter Dro [m].
    seawater_density : float
        Seawater density ρw [kg/m³].
    tangential_drag_coefficient : float
        Tangential (skin-friction) drag coefficient Ct, 0.015 in [1]_ [-].

    Returns
    -------
    numpy.ndarray
        Drag coefficient c of one block, the broadcast shape of ``water_depth`` and
        ``riser_outer_diameter`` [N·s²/m²].

    Notes
    -----
    .. math::

       c = \frac{\pi}{2}\,\rho_w\,D_{ro}\,C_t\,\frac{L}{3}

    Eq. (8) of [1]_ prints the drag per block without the length; model-spec §5 integrates
    it over the block length L/3.

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> c = block_drag_coefficient(p.water_depth, p.riser_outer_diameter,
    ...                            p.seawater_density, p.tangential_drag_coefficient)
    >>> round(float(c), 1)
    12882.1
    """
    return (
        0.5
        * np.pi
        * seawater_density
        * np.asarray(riser_outer_diameter)
        * tangential_drag_coefficient
        * np.asarray(water_depth)
        / 3.0
    )


def drag_force(velocity, coefficient):
    r"""Quadratic drag force on a riser block, Eq. (8) of [1]_.

    Parameters
    ----------
    velocity : array_like
        Block velocity u̇, positive upward [m/s].
    coefficient : array_like
        Drag coefficient c of the block, from :func:`block_drag_coefficient` [N·s²/m²].

    Returns
    -------
    numpy.ndarray
        Drag force fD, positive upward, so always opposing ``velocity`` [N].

    Notes
    -----
    .. math::

       f_D = -c\,\dot u\,|\dot u|

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    Base-case block (c = 12882.1 N·s²/m²) rising at 1 m/s:

    >>> round(float(drag_force(1.0, 12882.14)), 2)
    -12882.14
    """
    velocity = np.asarray(velocity)
    return -coefficient * velocity * np.abs(velocity)
