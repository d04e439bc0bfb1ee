"""Hydrodynamic drag on the riser blocks (Eq. 8 of [1]_).

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

import numpy as np

__all__ = ["block_drag_coefficient", "drag_force"]


def block_drag_coefficient(water_depth, riser_outer_diameter, seawater_density,
                           tangential_drag_coefficient):
    """Quadratic drag coefficient of one block of length L/3, Eq. (8) of [1]_ [N·s²/m²].

    ``c = (π/2)·ρw·Dro·Ct·(L/3)``, so that the block drag is ``fD = −c·u̇·|u̇|``: tangential
    (skin) drag on the outer surface ``π·Dro·L/3`` with dynamic pressure ``½·ρw·u̇²``.
    """
    return (0.5 * np.pi * seawater_density * np.asarray(riser_outer_diameter)
            * tangential_drag_coefficient * np.asarray(water_depth) / 3.0)


def drag_force(velocity, coefficient):
    """Drag force ``−c·u̇·|u̇|`` on a block moving at ``velocity`` (upward positive) [N]."""
    velocity = np.asarray(velocity)
    return -coefficient * velocity * np.abs(velocity)
