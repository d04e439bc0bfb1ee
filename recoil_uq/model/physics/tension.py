"""Force balance: weights, the tension setting and the tensioner given by it.

model-spec-engineering E2-E5.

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
from recoil_uq.model.physics.tensioner import continued_gas_law, gas_law_force, gas_law_stiffness

__all__ = [
    "Weights",
    "weights",
    "bore_area",
    "reference_top_tension",
    "rod_end_precharge",
    "gas_force",
    "gas_stiffness",
    "GasSpring",
    "connected_state",
    "equilibrium_piston",
    "BISECTIONS",
]

#: Bisection steps of the monotone root finders (E5): the bracket shrinks by 2**-100.
BISECTIONS = 100


class Weights(NamedTuple):
    """Submerged weights of the force balance, E2.1 [N], arrays over samples."""

    line: np.ndarray  #: w·L, the riser line
    lmrp: np.ndarray  #: W_LMRP = MLMRP·g
    blocks: np.ndarray  #: (W1, W2, W3), shape (3, n)
    total: np.ndarray  #: W_tot = w·L + W_LMRP


def weights(line_mass, parameters: RecoilParameters) -> Weights:
    r"""Submerged block weights of the force balance (model-spec-engineering E2.1).

    Parameters
    ----------
    line_mass : array_like
        Submerged line mass M_line = ms·L + mb·Lb per sample, ``RiserProperties.line_mass``
        [kg].
    parameters : RecoilParameters
        Gravity g [m/s²] and the LMRP mass in seawater MLMRP [kg].

    Returns
    -------
    Weights
        ``line`` w·L, ``lmrp`` W_LMRP, ``blocks`` (W1, W2, W3) of shape (3, n) and ``total``
        W_tot, all positive downward loads [N].

    Notes
    -----
    .. math::

       w L = M_{line}\,g, \quad W_{LMRP} = M_{LMRP}\,g, \quad
       W_1 = W_2 = \frac{wL}{3}, \quad W_3 = \frac{wL}{3} + W_{LMRP}, \quad
       W_{tot} = wL + W_{LMRP}

    The tensioner's moving mass has no weight term: the setting is the net force at the ring.
    Base case: w·L = 8.328433 MN, W_tot = 9.341365 MN (E2.1).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E2.1.
    .. [2] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.riser import riser_properties
    >>> riser = riser_properties(p.water_depth, p.riser_outer_diameter,
    ...                          p.riser_inner_diameter, p)
    >>> round(float(weights(riser.line_mass, p).total) / 1e6, 6)
    9.341365
    """
    line = np.asarray(line_mass, dtype=float) * parameters.gravity
    lmrp = np.full_like(line, parameters.lmrp_mass * parameters.gravity)
    third = line / 3.0
    return Weights(line, lmrp, np.stack([third, third, third + lmrp]), line + lmrp)


def bore_area(riser_inner_diameter):
    r"""Internal (bore) area of the riser (model-spec-engineering E2.2, E7.1).

    Parameters
    ----------
    riser_inner_diameter : array_like
        Riser inner diameter Dri [m].

    Returns
    -------
    numpy.ndarray
        A_i, the whole bore whatever the drill pipe [m²].

    Notes
    -----
    .. math::

       A_i = \frac{\pi}{4} D_{ri}^2

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E2.2, E7.1.

    Examples
    --------
    >>> round(float(bore_area(0.4826)), 6)
    0.182921
    """
    return 0.25 * np.pi * np.asarray(riser_inner_diameter, dtype=float) ** 2


def reference_top_tension(
    basis,
    weight: Weights,
    mud_density,
    riser_inner_diameter,
    water_depth,
    top_tension_paper,
    parameters: RecoilParameters,
):
    r"""Reference top tension T_ref of a tension basis (model-spec-engineering E2.2).

    Parameters
    ----------
    basis : {"rp16q", "wang_gao_2019"} or float
        ``"rp16q"``: the API RP 16Q minimum tension to disconnect with the LMRP [1]_;
        ``"wang_gao_2019"``: the paper's F0 [3]_; a number: that tension [N].
    weight : Weights
        From :func:`weights` [N].
    mud_density : array_like
        Mud density ρm per sample [kg/m³].
    riser_inner_diameter : array_like
        Riser inner diameter Dri [m].
    water_depth : array_like
        Riser length L = water depth [m].
    top_tension_paper : array_like
        The paper's top tension F0 = (1 + γ)·w·L, ``RiserProperties.top_tension`` [N].
    parameters : RecoilParameters
        Weight tolerance factor f_wt, ring reduction factor R_f [-], tensioner units N_u
        and units out of service n [-], ρw [kg/m³], g [m/s²].

    Returns
    -------
    numpy.ndarray
        T_ref per sample, positive upward at the tension ring [N].

    Notes
    -----
    For ``"rp16q"``, with W_s = w·L + W_LMRP and H_m = H_w = L (E2.2):

    .. math::

       T_{ref} = \left[f_{wt}(wL + W_{LMRP}) + (\rho_m - \rho_w)\,g\,A_i L\right]
                 \frac{N_u}{R_f (N_u - n)}

    Base case: 15.769599 MN (``"rp16q"``), 11.243385 MN (``"wang_gao_2019"``).

    References
    ----------
    .. [1] API RP 16Q, "Design, selection, operation and maintenance of marine drilling
       riser systems" (minimum top tension; quoted from memory, see docs/engineering.md).
    .. [2] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E2.2.
    .. [3] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.riser import riser_properties
    >>> riser = riser_properties(p.water_depth, p.riser_outer_diameter,
    ...                          p.riser_inner_diameter, p)
    >>> weight = weights(riser.line_mass, p)
    >>> t_ref = reference_top_tension("rp16q", weight, p.mud_density, p.riser_inner_diameter,
    ...                               p.water_depth, riser.top_tension, p)
    >>> round(float(t_ref) / 1e6, 6)
    15.769599
    """
    p = parameters
    if basis == "wang_gao_2019":
        return np.asarray(top_tension_paper, dtype=float)
    if basis == "rp16q":
        mud = (
            (np.asarray(mud_density) - p.seawater_density)
            * p.gravity
            * bore_area(riser_inner_diameter)
            * np.asarray(water_depth)
        )
        minimum = p.weight_tolerance_factor * weight.total + mud
        units = p.tensioner_units
        return minimum * units / (p.ring_reduction_factor * (units - p.tensioners_out_of_service))
    return np.full(np.shape(weight.total), float(basis))


def rod_end_precharge(setting, parameters: RecoilParameters):
    r"""Rod-end precharge that delivers the tension setting (model-spec-engineering E3.1).

    Parameters
    ----------
    setting : array_like
        Tension setting T_set of all units at mid-stroke, positive upward [N].
    parameters : RecoilParameters
        Tensioner units N_u [-], rear-end pressure p_l0 [Pa], areas Ar, Ap [m²].

    Returns
    -------
    numpy.ndarray
        Rod-end gas pressure p_h0 at mid-stroke; Table 1's 11.2 MPa is not used [Pa].

    Notes
    -----
    .. math::

       p_{h0} = \frac{T_{set}/N_u + p_{l0} A_p}{A_r}

    Base case: 12.953597 MPa at T_set = 15.769599 MN (E3.1).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E3.1.

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> round(float(rod_end_precharge(15.769599381751213e6, p)) / 1e6, 6)
    12.953597
    """
    p = parameters
    return (
        np.asarray(setting) / p.tensioner_units + p.rear_end_pressure * p.rear_end_area
    ) / p.rod_end_area


def gas_force(xp, precharge, parameters: RecoilParameters):
    r"""Gas law of the tensioner units at the setting, G(xp) (model-spec-engineering E3.2).

    Eq. (3) of [2]_ with the N_u units of E3.1 and the precharge p_h0 instead of Table 1's.

    Parameters
    ----------
    xp : array_like
        Piston displacement from mid-stroke, positive when the rod-end gas volume grows (the
        riser rises relative to the cylinder) [m].
    precharge : array_like
        Rod-end gas pressure p_h0 at mid-stroke, from :func:`rod_end_precharge` [Pa].
    parameters : RecoilParameters
        Tensioner units N_u [-], areas Ar, Ap [m²], gas volumes V_h0, V_l0 [m³], rear-end
        pressure p_l0 [Pa], polytropic exponent n [-].

    Returns
    -------
    numpy.ndarray
        Upward force G of all units; NaN where a gas volume is ≤ 0 [N].

    Notes
    -----
    .. math::

       G(x_p) = N_u\left[p_{h0}\left(\frac{V_{h0}}{V_{h0} + A_r x_p}\right)^n A_r
                - p_{l0}\left(\frac{V_{l0}}{V_{l0} - A_p x_p}\right)^n A_p\right],
       \qquad G(0) = T_{set}

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E3.2.
    .. [2] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    At mid-stroke the gas law gives the setting back (15.769599 MN in the base case):

    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> precharge = rod_end_precharge(15.769599e6, p)
    >>> round(float(gas_force(0.0, precharge, p)) / 1e6, 6)
    15.769599
    """
    return gas_law_force(xp, parameters.tensioner_units, precharge, parameters)


def gas_stiffness(xp, precharge, parameters: RecoilParameters):
    r"""Stiffness of the gas law, K_G = −dG/dxp (model-spec-engineering E3.2).

    Eq. (4) of [2]_ with the N_u units and the precharge p_h0 of E3.1.

    Parameters
    ----------
    xp : array_like
        Piston displacement from mid-stroke, positive when the rod-end gas volume grows (the
        riser rises relative to the cylinder) [m].
    precharge : array_like
        Rod-end gas pressure p_h0 at mid-stroke, from :func:`rod_end_precharge` [Pa].
    parameters : RecoilParameters
        As for :func:`gas_force`.

    Returns
    -------
    numpy.ndarray
        K_G, positive (the force falls as ``xp`` grows); NaN where a gas volume is ≤ 0
        [N/m].

    Notes
    -----
    .. math::

       K_G(x_p) = N_u n\left[\frac{p_{h0} A_r^2 V_{h0}^n}{(V_{h0} + A_r x_p)^{n+1}}
                  + \frac{p_{l0} A_p^2 V_{l0}^n}{(V_{l0} - A_p x_p)^{n+1}}\right]

    Base case: K0 = K_G(0) = 727.3373 kN/m, 2951.161 kN/m at the +8 m stroke limit (E10.2,
    E10.4).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md),
       E3.2, E10.2, E10.4.
    .. [2] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> precharge = rod_end_precharge(15.769599381751213e6, p)
    >>> round(float(gas_stiffness(0.0, precharge, p)) / 1e3, 4)
    727.3373
    """
    return gas_law_stiffness(xp, parameters.tensioner_units, precharge, parameters)


class GasSpring(NamedTuple):
    r"""Spring force F_gas(xp) of the tensioner given by its setting (E3.2).

    Linear: ``T_set − K·xp``. Nonlinear: ``T_set + k·[G_c(xp) − T_set]`` with ``G_c`` the gas
    law inside the stroke limits and its tangent beyond them (C¹, E4.4). Fields are arrays
    over samples, except ``nonlinear``.

    Notes
    -----
    .. math::

       F_{gas}(x_p) = T_{set} - K x_p \quad \text{(linear)}, \qquad
       F_{gas}(x_p) = T_{set} + k\left[G_c(x_p) - T_{set}\right] \quad \text{(nonlinear)}

       G_c(x_p) = G(s) - K_G(s)\,(x_p - s), \qquad s = \min(\max(x_p, s_{down}), s_{up})

    with G and K_G of :func:`gas_force` and :func:`gas_stiffness`.

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E3.2, E4.4.

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.riser import riser_properties
    >>> riser = riser_properties(p.water_depth, p.riser_outer_diameter,
    ...                          p.riser_inner_diameter, p)
    >>> weight = weights(riser.line_mass, p)
    >>> t_ref = reference_top_tension("rp16q", weight, p.mud_density, p.riser_inner_diameter,
    ...                               p.water_depth, riser.top_tension, p)
    >>> import numpy as np
    >>> precharge = rod_end_precharge(t_ref, p)
    >>> k0 = gas_stiffness(0.0, precharge, p)
    >>> spring = GasSpring(*np.atleast_1d(t_ref, k0, 1.0, precharge, -8.0, 8.0),
    ...                    nonlinear=False)
    >>> round(float(spring.force(1.0, p)[0]) / 1e6, 6)
    15.042262
    """

    setting: np.ndarray  #: T_set [N]
    stiffness: np.ndarray  #: k·K0, the stiffness at the setting [N/m]
    factor: np.ndarray  #: k, dat_stiffness_factor [-]
    precharge: np.ndarray  #: p_h0 [Pa]
    low: np.ndarray  #: s_down [m]
    high: np.ndarray  #: s_up [m]
    nonlinear: bool

    def force_and_stiffness(self, xp, parameters: RecoilParameters):
        r"""Spring force and stiffness at ``xp`` (model-spec-engineering E3.2, E4.4).

        Parameters
        ----------
        xp : array_like
            Piston displacement from mid-stroke, positive when the rod-end gas volume grows
            [m].
        parameters : RecoilParameters
            The tensioner hardware, as for :func:`gas_force`.

        Returns
        -------
        force : numpy.ndarray
            F_gas(xp), positive upward [N].
        stiffness : numpy.ndarray
            K(xp) = −dF_gas/dxp [N/m].

        Notes
        -----
        .. math::

           K(x_p) = K \quad \text{(linear)}, \qquad
           K(x_p) = k\,K_G(s), \; s = \min(\max(x_p, s_{down}), s_{up}) \quad \text{(nonlinear)}

        Beyond a stroke limit the nonlinear law continues along its tangent (C¹, E4.4), so
        its stiffness there is that at the limit.

        Examples
        --------
        The nonlinear law 1 m beyond the +8 m limit keeps the stiffness at the limit,
        2951.161 kN/m (E10.4):

        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> import numpy as np
        >>> precharge = rod_end_precharge(15.769599381751213e6, p)
        >>> spring = GasSpring(*np.atleast_1d(15.769599381751213e6,
        ...                                   gas_stiffness(0.0, precharge, p), 1.0, precharge,
        ...                                   -8.0, 8.0), nonlinear=True)
        >>> force, stiffness = spring.force_and_stiffness(np.array([9.0]), p)
        >>> round(float(stiffness[0]) / 1e3, 3)
        2951.161
        """
        if not self.nonlinear:
            return self.setting - self.stiffness * xp, self.stiffness
        law, stiffness = continued_gas_law(
            xp, self.low, self.high, parameters.tensioner_units, self.precharge, parameters
        )
        return (self.setting + self.factor * (law - self.setting), self.factor * stiffness)

    def force(self, xp, parameters: RecoilParameters):
        """Spring force F_gas(xp), positive upward [N]; see :meth:`force_and_stiffness`."""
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

    piston: np.ndarray  #: xp0 [m]
    tensioner_force: np.ndarray  #: F_T0 = F_gas(xp0) [N]
    displacement: np.ndarray  #: u(0), (3, n) [m]
    velocity: np.ndarray  #: u̇(0), (3, n) [m/s]
    bop: np.ndarray  #: u_BOP, the LMRP block while connected [m]


def connected_state(
    spring: GasSpring,
    weight: Weights,
    riser_stiffness,
    heave,
    heave_rate,
    parameters: RecoilParameters,
) -> ConnectedState:
    r"""Connected, quasi-static state of the riser at the disconnection instant (E5).

    The riser was tensioned with the vessel at its mean position and the piston at
    mid-stroke, which places the BOP at u_BOP; at t = 0 the vessel is at x0(0). Drag, valve
    (open) and mud forces are neglected.

    Parameters
    ----------
    spring : GasSpring
        The tensioner given by its setting.
    weight : Weights
        From :func:`weights` [N].
    riser_stiffness : array_like
        Stiffness Kr of each of the two riser springs, Eq. (C-8) of [2]_ [N/m].
    heave : array_like
        Heave of the piston at disconnection x0(0) = A·sin φ, positive upward [m].
    heave_rate : array_like
        Its rate ẋ0(0) = A·ω·cos φ, positive upward [m/s].
    parameters : RecoilParameters
        The tensioner hardware, as for :func:`gas_force`.

    Returns
    -------
    ConnectedState
        ``piston`` xp0 [m], ``tensioner_force`` F_T0 [N], ``displacement`` u(0) and
        ``velocity`` u̇(0) of the three blocks, shape (3, n), positive upward [m, m/s], and
        ``bop`` u_BOP [m].

    Notes
    -----
    .. math::

       u_{BOP} = -\frac{2T_{set} - wL}{K_r}, \qquad
       x_{p0} + x_0(0) = \frac{2\left[F_{gas}(x_{p0}) - T_{set}\right]}{K_r}

    (linear law: :math:`x_{p0} = -x_0(0)/(1 + 2K/K_r)`; nonlinear: bisection, as the
    function is monotone). Then :math:`T_1 = F_{T0} - W_1`, :math:`T_2 = T_1 - W_2`,
    :math:`u_3 = u_{BOP}`, :math:`u_2 = u_3 + T_2/K_r`, :math:`u_1 = u_2 + T_1/K_r`, and
    :math:`\dot x_{p0} = -\dot x_0(0)/(1 + 2K(x_{p0})/K_r)`,
    :math:`\dot T = -K(x_{p0})\,\dot x_{p0}`, :math:`\dot u = (2\dot T, \dot T, 0)/K_r`.
    Base case at φ = 90° (linear): xp0 = −3.594029 m, release force
    :math:`R_0 = F_{T0} - W_{tot}` = 9.0423 MN (E5).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E5.
    .. [2] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    Base case, phase 90° (x0(0) = A = 4.42 m, at rest):

    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.riser import riser_properties
    >>> riser = riser_properties(p.water_depth, p.riser_outer_diameter,
    ...                          p.riser_inner_diameter, p)
    >>> weight = weights(riser.line_mass, p)
    >>> t_ref = reference_top_tension("rp16q", weight, p.mud_density, p.riser_inner_diameter,
    ...                               p.water_depth, riser.top_tension, p)
    >>> import numpy as np
    >>> precharge = rod_end_precharge(t_ref, p)
    >>> k0 = gas_stiffness(0.0, precharge, p)
    >>> spring = GasSpring(*np.atleast_1d(t_ref, k0, 1.0, precharge, -8.0, 8.0),
    ...                    nonlinear=False)
    >>> state = connected_state(spring, weight, riser.spring_stiffness, np.array([4.42]),
    ...                         np.array([0.0]), p)
    >>> round(float(state.piston[0]), 6), round(float(state.bop[0]), 6)
    (-3.594029, -3.666965)
    >>> round(float(state.tensioner_force[0] - weight.total) / 1e6, 4)
    9.0423
    """
    kr = np.asarray(riser_stiffness, dtype=float)
    w1, w2, _ = weight.blocks
    bop = -(2.0 * spring.setting - weight.line) / kr
    if spring.nonlinear:
        bound = np.abs(heave) + 1e-9
        xp0 = _bisect(
            lambda x: x + heave - 2.0 * (spring.force(x, parameters) - spring.setting) / kr,
            -bound,
            bound,
        )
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
    return ConnectedState(
        xp0,
        force,
        np.stack([u1, u2, u3]),
        np.stack([2.0 * tension_rate / kr, tension_rate / kr, zero]),
        bop,
    )


def equilibrium_piston(spring: GasSpring, weight: Weights, parameters: RecoilParameters):
    r"""Piston displacement at the equilibrium after disconnection (E5).

    No heave, no mud: the spring carries the whole hanging weight.

    Parameters
    ----------
    spring : GasSpring
        The tensioner given by its setting.
    weight : Weights
        From :func:`weights` [N].
    parameters : RecoilParameters
        The tensioner hardware, as for :func:`gas_force`.

    Returns
    -------
    numpy.ndarray
        xp_eq, positive when the rod-end gas volume grows [m].

    Notes
    -----
    .. math::

       F_{gas}(x_{p,eq}) = W_{tot}, \qquad x_{p,eq} = \frac{T_{set} - W_{tot}}{K} = \frac{R}{K}
       \quad \text{(linear law)}

    The nonlinear law is solved by bisection. Base case: 8.838038 m (linear), 8.022081 m
    (nonlinear), beyond the +8 m stroke (E5).

    References
    ----------
    .. [1] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E5.

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.riser import riser_properties
    >>> riser = riser_properties(p.water_depth, p.riser_outer_diameter,
    ...                          p.riser_inner_diameter, p)
    >>> weight = weights(riser.line_mass, p)
    >>> t_ref = reference_top_tension("rp16q", weight, p.mud_density, p.riser_inner_diameter,
    ...                               p.water_depth, riser.top_tension, p)
    >>> import numpy as np
    >>> precharge = rod_end_precharge(t_ref, p)
    >>> k0 = gas_stiffness(0.0, precharge, p)
    >>> spring = GasSpring(*np.atleast_1d(t_ref, k0, 1.0, precharge, -8.0, 8.0),
    ...                    nonlinear=False)
    >>> round(float(equilibrium_piston(spring, weight, p)[0]), 6)
    8.838038
    >>> round(float(equilibrium_piston(spring._replace(nonlinear=True), weight, p)[0]), 6)
    8.022081
    """
    if not spring.nonlinear:
        return (spring.setting - weight.total) / spring.stiffness
    reach = 10.0 * (np.abs(spring.low) + np.abs(spring.high)) + np.abs(
        (spring.setting - weight.total) / spring.stiffness
    )
    return _bisect(lambda x: weight.total - spring.force(x, parameters), -reach, reach)
