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

__all__ = [
    "RiserProperties",
    "riser_properties",
    "inertia_masses",
    "INERTIAS",
    "stiffness_matrix",
    "mass_matrix",
    "natural_periods",
]

#: The inertia options of model-spec-engineering E4.3.
INERTIAS = ("submerged", "dry", "dry_contents")


class RiserProperties(NamedTuple):
    """Derived riser quantities (model-spec §2); each an array over samples."""

    steel_area: np.ndarray  #: A_s = π/4 (Dro² − Dri²) [m²]
    axial_rigidity: np.ndarray  #: EA [N]
    line_mass: np.ndarray  #: M_line = ms·L + mb·Lb, in seawater [kg]
    wet_weight_per_length: np.ndarray  #: w = M_line·g / L [N/m]
    top_tension: np.ndarray  #: F0 = (1 + γ)·w·L [N]
    static_elongation: np.ndarray  #: ΔL = (F0·L − w·L²/2) / EA, Eq. (C-3) [m]
    equivalent_stiffness: np.ndarray  #: Ke, Eq. (C-5) [N/m]
    spring_stiffness: np.ndarray  #: Kr = 2·Ke, each of the two riser springs, Eq. (C-8) [N/m]
    block_masses: np.ndarray  #: (m1, m2, m3), Eq. (6), shape (3, n) [kg]


def riser_properties(
    water_depth, riser_outer_diameter, riser_inner_diameter, parameters: RecoilParameters
) -> RiserProperties:
    r"""Masses, axial stiffness and static stretch of the riser for each sample.

    Eq. (6) and Appendix C of [1]_ as model-spec §2 reads them. All arguments broadcast, so
    one call serves a whole batch of samples.

    Parameters
    ----------
    water_depth : array_like
        Riser length L, equal to the water depth [m].
    riser_outer_diameter : array_like
        Riser outer diameter Dro [m].
    riser_inner_diameter : array_like
        Riser inner diameter Dri [m].
    parameters : RecoilParameters
        Densities ρs, ρw [kg/m³], steel modulus E [Pa], over-tension coefficient γ [-],
        buoyancy section mb [kg/m] and Lb [m], gravity g [m/s²], and the tensioner and LMRP
        masses [kg].

    Returns
    -------
    RiserProperties
        ``steel_area`` A_s [m²], ``axial_rigidity`` EA [N], ``line_mass`` M_line [kg],
        ``wet_weight_per_length`` w [N/m], ``top_tension`` F0 [N], ``static_elongation`` ΔL
        [m], ``equivalent_stiffness`` Ke [N/m], ``spring_stiffness`` Kr [N/m] and
        ``block_masses`` (m1, m2, m3) of shape (3, n) [kg].

    Notes
    -----
    .. math::

       A_s = \tfrac{\pi}{4}(D_{ro}^2 - D_{ri}^2), \qquad
       M_{line} = (\rho_s - \rho_w) A_s L + m_b L_b, \qquad
       w = M_{line}\,g/L, \qquad F_0 = (1 + \gamma)\,w L

       \Delta L = \int_0^L \frac{F_0 - w x}{EA}\,dx
                = \frac{F_0 L - w L^2/2}{EA} \quad \text{(C-2), (C-3)}

       K_e = \frac{\gamma^2 + \gamma + 1/3}{\gamma^2 + \gamma + 1/4}\,\frac{EA}{L}
       \quad \text{(C-5)}, \qquad K_r = 2 K_e \quad \text{(C-8)}

       m_1 = M_{line}/3 + M_{tensioner}, \quad m_2 = M_{line}/3, \quad
       m_3 = M_{line}/3 + M_{LMRP} \quad \text{(6)}

    The buoyancy section ``mb·Lb`` is kept as given at every water depth (Lb is not clipped
    to L), as model-spec §2 prescribes. Base case: ΔL ≈ 2.4948 m (model-spec §5).

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> riser = riser_properties(p.water_depth, p.riser_outer_diameter,
    ...                          p.riser_inner_diameter, p)
    >>> round(float(riser.static_elongation), 6)
    2.494807
    >>> round(float(riser.spring_stiffness) / 1e6, 4)
    6.3297
    """
    p = parameters
    length = np.asarray(water_depth, dtype=float)
    steel_area = (
        0.25
        * np.pi
        * (np.asarray(riser_outer_diameter) ** 2 - np.asarray(riser_inner_diameter) ** 2)
    )
    axial_rigidity = p.steel_modulus * steel_area
    mass_per_length = (p.steel_density - p.seawater_density) * steel_area
    line_mass = mass_per_length * length + p.buoyancy_mass_per_length * p.buoyancy_length
    weight_per_length = line_mass * p.gravity / length
    gamma = p.over_tension_coefficient
    top_tension = (1.0 + gamma) * weight_per_length * length
    elongation = (top_tension * length - 0.5 * weight_per_length * length**2) / axial_rigidity
    equivalent = (
        (gamma**2 + gamma + 1.0 / 3.0) / (gamma**2 + gamma + 0.25) * axial_rigidity / length
    )
    third = line_mass / 3.0
    masses = np.stack([third + p.tensioner_mass, third, third + p.lmrp_mass])
    return RiserProperties(
        steel_area,
        axial_rigidity,
        line_mass,
        weight_per_length,
        top_tension,
        elongation,
        equivalent,
        2.0 * equivalent,
        masses,
    )


def inertia_masses(
    riser: RiserProperties,
    water_depth,
    riser_outer_diameter,
    riser_inner_diameter,
    mud_density,
    parameters: RecoilParameters,
    inertia: str = "submerged",
) -> np.ndarray:
    r"""Block masses (m1, m2, m3) of an ``inertia`` option (model-spec-engineering E4.3).

    ``"submerged"`` is the paper's Eq. (6) of [1]_, ``riser.block_masses``. ``"dry"`` carries
    the steel, not the water it displaces (buoyancy is a pressure force, not inertia).
    ``"dry_contents"`` adds the mud in the bore (an upper bound: the mud also acts through the
    wall friction, so its momentum is counted twice).

    Parameters
    ----------
    riser : RiserProperties
        From :func:`riser_properties` for the same samples.
    water_depth : array_like
        Riser length L, equal to the water depth [m].
    riser_outer_diameter : array_like
        Riser outer diameter Dro [m].
    riser_inner_diameter : array_like
        Riser inner diameter Dri [m].
    mud_density : array_like
        Mud density ρm per sample; only ``"dry_contents"`` uses it [kg/m³].
    parameters : RecoilParameters
        ρs, ρw [kg/m³], mb [kg/m], Lb [m], drill-pipe diameters Dso, Dsi [m], and the
        tensioner and LMRP masses [kg].
    inertia : {"submerged", "dry", "dry_contents"}, default "submerged"
        The inertia option, see :data:`INERTIAS`.

    Returns
    -------
    numpy.ndarray
        (m1, m2, m3), shape (3, n) [kg].

    Raises
    ------
    ValueError
        For an ``inertia`` not in :data:`INERTIAS`.

    Notes
    -----
    .. math::

       m_1 = M_{in}/3 + M_{tensioner}, \quad m_2 = M_{in}/3, \quad m_3 = M_{in}/3 + M_{LI}

    with, for ``"dry"``, :math:`M_{in} = \rho_s A_s L + m_b L_b` and
    :math:`M_{LI} = M_{LMRP}\,\rho_s/(\rho_s - \rho_w)`; ``"dry_contents"`` adds
    :math:`\rho_m (A_a + A_{in}) L` to :math:`M_{in}`, with the annulus
    :math:`A_a = \tfrac{\pi}{4}(D_{ri}^2 - D_{so}^2)` and the pipe bore
    :math:`A_{in} = \tfrac{\pi}{4} D_{si}^2`. Base case m1: 321 833.3 (submerged),
    363 383.3 (dry), 614 711.4 kg (dry_contents) (E4.3).

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406
    .. [2] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E4.3.

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> geometry = (p.water_depth, p.riser_outer_diameter, p.riser_inner_diameter)
    >>> riser = riser_properties(*geometry, p)
    >>> masses = inertia_masses(riser, *geometry, p.mud_density, p, inertia="dry")
    >>> [round(float(m), 1) for m in masses]
    [363383.3, 324541.3, 443303.5]
    """
    if inertia == "submerged":
        return riser.block_masses
    p = parameters
    length = np.asarray(water_depth, dtype=float)
    line = (
        p.steel_density * riser.steel_area * length + p.buoyancy_mass_per_length * p.buoyancy_length
    )
    if inertia == "dry_contents":
        flow_area = (
            0.25
            * np.pi
            * (
                np.asarray(riser_inner_diameter) ** 2
                - p.drill_pipe_outer_diameter**2
                + p.drill_pipe_inner_diameter**2
            )
        )
        line = line + np.asarray(mud_density) * flow_area * length
    elif inertia != "dry":
        raise ValueError(f"inertia {inertia!r}: allowed: {', '.join(map(repr, INERTIAS))}")
    lmrp = p.lmrp_mass * p.steel_density / (p.steel_density - p.seawater_density)
    third = line / 3.0
    return np.stack([third + p.tensioner_mass, third, third + lmrp])


def natural_periods(stiffness: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Undamped natural periods (longest first), shape (d, n), of the stiffness matrices K
    (n, d, d) and the block masses (d, n) [s] (batched symmetric eigensolver on
    ``M^(-1/2) K M^(-1/2)``)."""
    scale = 1.0 / np.sqrt(masses.T)
    eigenvalues = np.linalg.eigvalsh(stiffness * scale[:, :, None] * scale[:, None, :])
    return (2.0 * np.pi / np.sqrt(eigenvalues)).T


def stiffness_matrix(top_stiffness, spring_stiffness) -> np.ndarray:
    r"""Stiffness matrix K of the three-mass chain, Eqs. (5) and (9) of [1]_.

    Tensioner spring ``Kt`` from block 1 to the heaving piston, riser springs ``Kr`` between
    blocks 1-2 and 2-3; block 3 (the LMRP end) is free after disconnection.

    Parameters
    ----------
    top_stiffness : array_like
        Top (tensioner) spring stiffness Kt per sample [N/m].
    spring_stiffness : array_like
        Stiffness Kr of each of the two riser springs per sample, Eq. (C-8) [N/m].

    Returns
    -------
    numpy.ndarray
        K, shape ``shape + (3, 3)`` with ``shape`` the broadcast shape of the arguments:
        (n, 3, 3) for n samples [N/m].

    Notes
    -----
    The equations of motion (5) in the matrix form (9), :math:`M\ddot x + C\dot x + K x = F`,
    have

    .. math::

       K = \begin{pmatrix} K_t + K_r & -K_r & 0 \\
                           -K_r & 2K_r & -K_r \\
                           0 & -K_r & K_r \end{pmatrix}

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    Base case, Kt = 449 027.2 N/m and Kr = 6 329 694.0 N/m:

    >>> k = stiffness_matrix([449027.2], [6329694.0])
    >>> k.shape, float(k[0, 0, 0]), float(k[0, 1, 1])
    ((1, 3, 3), 6778721.2, 12659388.0)
    """
    kt, kr = np.broadcast_arrays(
        np.asarray(top_stiffness, float), np.asarray(spring_stiffness, float)
    )
    k = np.zeros(kt.shape + (3, 3))
    k[..., 0, 0] = kt + kr
    k[..., 0, 1] = k[..., 1, 0] = -kr
    k[..., 1, 1] = 2.0 * kr
    k[..., 1, 2] = k[..., 2, 1] = -kr
    k[..., 2, 2] = kr
    return k


def mass_matrix(block_masses) -> np.ndarray:
    r"""Diagonal mass matrix M of the three-mass chain, Eq. (9) of [1]_.

    Parameters
    ----------
    block_masses : array_like
        (m1, m2, m3) per sample, shape (3, n), e.g. :func:`inertia_masses` [kg].

    Returns
    -------
    numpy.ndarray
        M = diag(m1, m2, m3), shape (n, 3, 3) [kg].

    Notes
    -----
    .. math::

       M = \operatorname{diag}(m_1, m_2, m_3) \quad \text{(Eq. (6) masses, matrix form (9))}

    References
    ----------
    .. [1] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> mass_matrix([[321833.3], [282991.3], [386246.3]]).diagonal(axis1=1, axis2=2).tolist()
    [[321833.3, 282991.3, 386246.3]]
    """
    masses = np.asarray(block_masses, dtype=float)
    return np.einsum("in,ij->nij", masses, np.eye(3))
