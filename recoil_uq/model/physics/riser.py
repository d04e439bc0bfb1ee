"""Riser axial properties: masses, stiffness and static stretch (Eq. 6, App. C of [1]_).

All functions broadcast over numpy arrays of water depth and riser diameters, so one call
serves a whole batch of samples.

References
----------
.. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406, doi:10.1016/j.oceaneng.2019.106406
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from recoil_uq.model.params import RecoilParameters

__all__ = ["RiserProperties", "riser_properties", "inertia_masses", "INERTIAS",
           "stiffness_matrix", "mass_matrix"]

#: The inertia options of model-spec-engineering E4.3.
INERTIAS = ("submerged", "dry", "dry_contents")


class RiserProperties(NamedTuple):
    """Derived riser quantities (model-spec §2); each an array over samples."""

    steel_area: np.ndarray            #: A_s = π/4 (Dro² − Dri²) [m²]
    axial_rigidity: np.ndarray        #: EA [N]
    line_mass: np.ndarray             #: M_line = ms·L + mb·Lb, in seawater [kg]
    wet_weight_per_length: np.ndarray  #: w = M_line·g / L [N/m]
    top_tension: np.ndarray           #: F0 = (1 + γ)·w·L [N]
    static_elongation: np.ndarray     #: ΔL = (F0·L − w·L²/2) / EA, Eq. (C-3) [m]
    equivalent_stiffness: np.ndarray  #: Ke, Eq. (C-5) [N/m]
    spring_stiffness: np.ndarray      #: Kr = 2·Ke, each of the two riser springs, Eq. (C-8) [N/m]
    block_masses: np.ndarray          #: (m1, m2, m3), Eq. (6), shape (3, n) [kg]


def riser_properties(water_depth, riser_outer_diameter, riser_inner_diameter,
                     parameters: RecoilParameters) -> RiserProperties:
    """Masses, stiffness and static stretch of the riser for each sample.

    Parameters
    ----------
    water_depth : array_like
        Riser length L, equal to the water depth [m].
    riser_outer_diameter, riser_inner_diameter : array_like
        Dro and Dri [m].
    parameters : RecoilParameters
        Densities, modulus, over-tension, buoyancy and the tensioner and LMRP masses.

    Notes
    -----
    The buoyancy section ``mb·Lb`` is kept as given at every water depth (Lb is not clipped
    to L), as model-spec §2 prescribes. ``Ke = (γ²+γ+1/3)/(γ²+γ+1/4)·EA/L`` (C-5).
    """
    p = parameters
    length = np.asarray(water_depth, dtype=float)
    steel_area = 0.25 * np.pi * (np.asarray(riser_outer_diameter) ** 2
                                 - np.asarray(riser_inner_diameter) ** 2)
    axial_rigidity = p.steel_modulus * steel_area
    mass_per_length = (p.steel_density - p.seawater_density) * steel_area
    line_mass = mass_per_length * length + p.buoyancy_mass_per_length * p.buoyancy_length
    weight_per_length = line_mass * p.gravity / length
    gamma = p.over_tension_coefficient
    top_tension = (1.0 + gamma) * weight_per_length * length
    elongation = (top_tension * length - 0.5 * weight_per_length * length**2) / axial_rigidity
    equivalent = ((gamma**2 + gamma + 1.0 / 3.0) / (gamma**2 + gamma + 0.25)
                  * axial_rigidity / length)
    third = line_mass / 3.0
    masses = np.stack([third + p.tensioner_mass, third, third + p.lmrp_mass])
    return RiserProperties(steel_area, axial_rigidity, line_mass, weight_per_length,
                           top_tension, elongation, equivalent, 2.0 * equivalent, masses)


def inertia_masses(riser: RiserProperties, water_depth, riser_outer_diameter,
                   riser_inner_diameter, mud_density, parameters: RecoilParameters,
                   inertia: str = "submerged") -> np.ndarray:
    """Block masses (m1, m2, m3) of an ``inertia`` option (model-spec-engineering E4.3) [kg].

    ``"submerged"``: the paper's Eq. (6), ``riser.block_masses``. ``"dry"``: line inertia
    ``ρs·A_s·L + mb·Lb`` and the LMRP's dry mass ``MLMRP·ρs/(ρs − ρw)`` (buoyancy is a
    pressure force, not inertia). ``"dry_contents"``: dry plus the mud in the bore
    ``ρm·(Aa + Ain)·L`` (an upper bound: the mud also acts through the wall friction).
    """
    if inertia == "submerged":
        return riser.block_masses
    p = parameters
    length = np.asarray(water_depth, dtype=float)
    line = p.steel_density * riser.steel_area * length + p.buoyancy_mass_per_length * p.buoyancy_length
    if inertia == "dry_contents":
        flow_area = 0.25 * np.pi * (np.asarray(riser_inner_diameter) ** 2
                                    - p.drill_pipe_outer_diameter**2 + p.drill_pipe_inner_diameter**2)
        line = line + np.asarray(mud_density) * flow_area * length
    elif inertia != "dry":
        raise ValueError(f"inertia {inertia!r}: allowed: {', '.join(map(repr, INERTIAS))}")
    lmrp = p.lmrp_mass * p.steel_density / (p.steel_density - p.seawater_density)
    third = line / 3.0
    return np.stack([third + p.tensioner_mass, third, third + lmrp])


def stiffness_matrix(top_stiffness, spring_stiffness) -> np.ndarray:
    """Stiffness matrix K of the three-mass chain, shape (n, 3, 3) [N/m] (Eq. 7 of [1]_).

    Tensioner spring ``Kt`` from block 1 to the heaving piston, riser springs ``Kr`` between
    blocks 1-2 and 2-3; block 3 (the LMRP end) is free after disconnection.
    """
    kt, kr = np.broadcast_arrays(np.asarray(top_stiffness, float), np.asarray(spring_stiffness, float))
    k = np.zeros(kt.shape + (3, 3))
    k[..., 0, 0] = kt + kr
    k[..., 0, 1] = k[..., 1, 0] = -kr
    k[..., 1, 1] = 2.0 * kr
    k[..., 1, 2] = k[..., 2, 1] = -kr
    k[..., 2, 2] = kr
    return k


def mass_matrix(block_masses) -> np.ndarray:
    """Diagonal mass matrix M from ``block_masses`` of shape (3, n), shape (n, 3, 3) [kg]."""
    masses = np.asarray(block_masses, dtype=float)
    return np.einsum("in,ij->nij", masses, np.eye(3))
