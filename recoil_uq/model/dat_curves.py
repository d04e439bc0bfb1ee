"""DAT force and stiffness against the piston displacement (the paper's Figs. 5-6)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from recoil_uq.errors import ModelError
from recoil_uq.model.params import RecoilParameters, wang_gao_2019
from recoil_uq.model.physics.tensioner import dat_force, dat_stiffness, linear_dat_stiffness

__all__ = ["dat_curves"]


def dat_curves(
    parameters: RecoilParameters | None = None, piston_displacement=None, *, points: int = 401
) -> xr.Dataset:
    """DAT force and stiffness of all tensioners against the piston displacement.

    Parameters
    ----------
    parameters : RecoilParameters, optional
        Default :data:`~recoil_uq.model.params.wang_gao_2019`.
    piston_displacement : array_like, optional
        Piston displacements relative to the cylinder, positive when the rod-end gas volume
        grows [m]. Default ``points`` values evenly over ``|xp| <= Sp``
        (``parameters.stiffness_piston_range``, the range of the linear model).
    points : int
        Number of displacements of the default range.

    Returns
    -------
    xarray.Dataset
        Coordinate ``piston_displacement`` [m]; ``dat_force`` [N] (Eq. 3), ``dat_stiffness``
        [N/m] (Eq. 4), both NaN where a gas volume is not positive; scalars
        ``static_tension`` (the force at xp = 0) [N] and ``linear_stiffness`` (Kt of the
        linear model, the largest stiffness over ``|xp| <= Sp``) [N/m].
    """
    p = wang_gao_2019 if parameters is None else parameters
    if piston_displacement is None:
        if points < 2:
            raise ModelError(f"points = {points!r}: need at least 2")
        xp = np.linspace(-p.stiffness_piston_range, p.stiffness_piston_range, int(points))
    else:
        xp = np.asarray(piston_displacement, dtype=float)
        if xp.ndim != 1 or xp.size < 2 or not np.all(np.isfinite(xp)):
            raise ModelError(
                "piston_displacement must be a 1-D array of at least 2 finite values [m]"
            )
    range_text = f"|xp| <= {p.stiffness_piston_range:g} m"
    return xr.Dataset(
        {
            "dat_force": (
                "piston_displacement",
                dat_force(xp, p),
                {"units": "N", "long_name": "DAT tension force (all tensioners, Eq. 3)"},
            ),
            "dat_stiffness": (
                "piston_displacement",
                dat_stiffness(xp, p),
                {"units": "N/m", "long_name": "DAT stiffness −dF/dxp (all tensioners, Eq. 4)"},
            ),
            "static_tension": (
                (),
                float(dat_force(0.0, p)),
                {"units": "N", "long_name": "DAT tension force at xp = 0"},
            ),
            "linear_stiffness": (
                (),
                linear_dat_stiffness(p),
                {
                    "units": "N/m",
                    "long_name": "linear DAT stiffness Kt "
                    f"(largest stiffness over {range_text}, Sec. 4.4.5)",
                },
            ),
        },
        coords={
            "piston_displacement": (
                "piston_displacement",
                xp,
                {"units": "m", "long_name": "tensioner piston displacement xp"},
            )
        },
        attrs={
            "stiffness_piston_range": float(p.stiffness_piston_range),
            "polytropic_exponent": float(p.polytropic_exponent),
            "tensioner_count": float(p.tensioner_count),
        },
    )
