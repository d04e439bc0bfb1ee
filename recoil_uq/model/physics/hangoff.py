"""Hang-off after the disconnection: the isolated gas spring, unit loss and the settled state.

model-spec-rig R2.3 (units lost at the EDS), R3.3 (APV isolation), R3.5 and R4.2 (the settled,
analytic hang-off state). Pure per-sample functions of numpy arrays (they broadcast over
samples), so a compiled kernel or the solver can take them over.

Signs as model-spec-engineering E4: displacements and forces upward positive, ``xp = u1 − x0``
the piston (stroke) position from mid-stroke, positive when the tension ring has risen
relative to the vessel; the clearance ``c = u3 − u_BOP`` is 0 at the disconnection. ``φ`` is
the active fraction ``N_act/N_u`` of the tensioner units after the EDS (R2.3).

References
----------
.. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R2.3, R3.3, R3.5, R4.2.
.. [2] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E2-E6.
.. [3] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
   doi:10.1016/j.oceaneng.2019.106406
.. [4] A. H. Nayfeh, D. T. Mook, "Nonlinear Oscillations", Wiley (1979), ch. 4 (equivalent
   linearisation / harmonic balance of a quadratic damper), doi:10.1002/9783527617586
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from recoil_uq.model.params import RecoilParameters
from recoil_uq.model.physics.riser import natural_periods, stiffness_matrix
from recoil_uq.model.physics.tension import GasSpring, Weights
from recoil_uq.model.physics.tensioner import continued_gas_law

__all__ = [
    "END_STATES",
    "DIRECTIONS",
    "NEAR_RESONANCE_BAND",
    "isolated_stiffness",
    "IsolatedSpring",
    "UnitLoss",
    "unit_loss_statics",
    "free_periods",
    "fixed_top_periods",
    "SettledState",
    "settled_state",
]

#: Settled end states of R4.2 (``ars_end_state``; "lock armed but never engaged" is "none").
END_STATES = ("none", "isolate", "lock")
#: Valve directions of E6.3 (``ars_direction``).
DIRECTIONS = ("up", "both")
#: ``settled_near_resonance`` when ``|1 − (T_n/T)²|`` is below this (R4.2).
NEAR_RESONANCE_BAND = 0.2
#: Equivalent-linear damping factors of the quadratic valve, ``c_eq = f·c_v·ω·a_p`` (R4.2).
_HARMONIC_BALANCE = {"both": 8.0 / (3.0 * np.pi), "up": 4.0 / (3.0 * np.pi)}
#: Connected gas volume below which the isolated law continues by its tangent (R3.3).
_VOLUME_FLOOR = 0.1


def isolated_stiffness(stiffness, precharge, accumulator_volume, parameters: RecoilParameters):
    r"""Stiffness of the linear gas spring after APV isolation, K_iso (model-spec-rig R3.3).

    Isolation closes the APV bottles; the rod ends keep only the accumulator's gas side
    ``V_acc`` per unit, so the rod-end part of the stiffness grows by ``V_h0/V_acc`` and the
    rear-end part is unchanged.

    Parameters
    ----------
    stiffness : array_like
        Stiffness of the setting's law K = k·K0 (``GasSpring.stiffness``, the output
        ``tensioner_stiffness``; a user ``tensioner_stiffness`` included) [N/m].
    precharge : array_like
        Rod-end gas pressure p_h0 at mid-stroke, ``tension.rod_end_precharge`` [Pa].
    accumulator_volume : array_like
        Rod-end gas volume V_acc of one unit's accumulator at mid-stroke
        (``accumulator_gas_volume``), 0 < V_acc < V_h0 [m³].
    parameters : RecoilParameters
        Tensioner units N_u [-], areas Ar, Ap [m²], gas volumes V_h0, V_l0 [m³], rear-end
        pressure p_l0 [Pa], polytropic exponent n [-].

    Returns
    -------
    numpy.ndarray
        K_iso, positive (the force falls as ``xp`` grows) [N/m].

    Notes
    -----
    The tangent split of the gas law at the setting (E3.2 at ``xp = 0``) scales K (R3.3):

    .. math::

       K_{iso} = K\,\frac{K_{rod} V_{h0}/V_{acc} + K_{rear}}{K_{rod} + K_{rear}}, \qquad
       K_{rod} = \frac{N_u\,n\,p_{h0} A_r^2}{V_{h0}}, \qquad
       K_{rear} = \frac{N_u\,n\,p_{l0} A_p^2}{V_{l0}}

    With K = K_G(0) = K_rod + K_rear this is the tangent at ``xp = 0`` of the nonlinear
    isolated law of :class:`IsolatedSpring` isolated at mid-stroke. Base case (R8.1):
    K = 727.3373 kN/m, K_iso = 2139.9516 kN/m, K_iso/K = 2.942172 at V_acc = 2.0 m³
    (2846.259 kN/m at 1.5 m³).

    References
    ----------
    .. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R3.3, R8.1.

    Examples
    --------
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.tension import gas_stiffness, rod_end_precharge
    >>> precharge = rod_end_precharge(15.769599381751213e6, p)
    >>> k = gas_stiffness(0.0, precharge, p)
    >>> round(float(isolated_stiffness(k, precharge, 2.0, p)) / 1e3, 4)
    2139.9516
    """
    p = parameters
    units_n = p.tensioner_units * p.polytropic_exponent
    rod = units_n * np.asarray(precharge, dtype=float) * p.rod_end_area**2 / p.rod_end_volume
    rear = units_n * p.rear_end_pressure * p.rear_end_area**2 / p.rear_end_volume
    ratio = (rod * p.rod_end_volume / np.asarray(accumulator_volume, dtype=float) + rear) / (
        rod + rear
    )
    return np.asarray(stiffness, dtype=float) * ratio


class IsolatedSpring(NamedTuple):
    r"""Spring force F_gas,iso(xp) of all units after APV isolation (model-spec-rig R3.3).

    Built from the setting's law ``spring`` and the stroke ``x_i = xp(t_i)`` at isolation;
    fields are arrays over samples. The force is continuous at ``x_i``.

    Notes
    -----
    Linear law:

    .. math::

       F_{gas,iso}(x_p) = F_{gas}(x_i) - K_{iso}\,(x_p - x_i)

    with K_iso of :func:`isolated_stiffness`. Nonlinear law, with
    :math:`x_{ic}` = ``x_i`` clamped to the stroke limits,
    :math:`p_i = p_{h0}\,(V_{h0}/(V_{h0} + A_r x_{ic}))^n` and
    :math:`V_{ai} = V_{acc} + A_r x_{ic}`:

    .. math::

       G_{iso}(x_p) = N_u\left[p_i\left(\frac{V_{ai}}{V_{ai} + A_r (x_p - x_i)}\right)^n A_r
                      - p_{l0}\left(\frac{V_{l0}}{V_{l0} - A_p x_p}\right)^n A_p\right]

       F_{gas,iso}(x_p) = F_{gas}(x_i) + k\left[G_{iso}(x_p) - G_c(x_i)\right]

    ``G_iso`` is continued by its tangent beyond the stroke limits (as E3.2) and below
    :math:`x_i - 0.9 V_{ai}/A_r`, where the connected gas volume falls below 10 % of
    :math:`V_{ai}`; :math:`G_c` is the setting's continued gas law. Inside the stroke limits
    :math:`G_{iso}(x_i) = G(x_i)`, so the force is continuous at the isolation; for an
    ``x_i`` beyond a limit the spec's formula (kept here as written) is continuous only up to
    the two tangent continuations.

    References
    ----------
    .. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R3.3.
    .. [2] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E3.2.

    Examples
    --------
    Oracle F of R8.4: linear law isolated at x_i = 0.804969 m, V_acc = 2.0 m³:

    >>> import numpy as np
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.tension import gas_stiffness, rod_end_precharge
    >>> precharge = rod_end_precharge(15.769599381751213e6, p)
    >>> k0 = gas_stiffness(0.0, precharge, p)
    >>> spring = GasSpring(*np.atleast_1d(15.769599381751213e6, k0, 1.0, precharge, -8.0, 8.0),
    ...                    nonlinear=False)
    >>> isolated = IsolatedSpring(spring, np.array([0.804969]), np.array([2.0]))
    >>> force, stiffness = isolated.force_and_stiffness(np.array([0.804969, 1.804969]), p)
    >>> round(float(force[0] - force[1]) / 1e3, 4), round(float(stiffness[0]) / 1e3, 4)
    (2139.9516, 2139.9516)
    """

    spring: GasSpring  #: the setting's law (linear or nonlinear, its stroke limits)
    stroke: np.ndarray  #: x_i, the stroke at isolation [m]
    accumulator_volume: np.ndarray  #: V_acc per unit at mid-stroke [m³]

    def force_and_stiffness(self, xp, parameters: RecoilParameters):
        r"""Isolated spring force and stiffness at ``xp`` (model-spec-rig R3.3).

        Parameters
        ----------
        xp : array_like
            Piston displacement from mid-stroke, positive when the ring has risen relative
            to the vessel [m].
        parameters : RecoilParameters
            The tensioner hardware, as for :func:`isolated_stiffness`.

        Returns
        -------
        force : numpy.ndarray
            F_gas,iso(xp) of all N_u units, positive upward [N].
        stiffness : numpy.ndarray
            −dF_gas,iso/dxp [N/m].

        Examples
        --------
        The nonlinear law isolated at mid-stroke has the linear law's K_iso as its tangent
        there (2139.9516 kN/m, V_acc = 2.0 m³):

        >>> import numpy as np
        >>> from recoil_uq.model.params import wang_gao_2019 as p
        >>> from recoil_uq.model.physics.tension import gas_stiffness, rod_end_precharge
        >>> precharge = rod_end_precharge(15.769599381751213e6, p)
        >>> k0 = gas_stiffness(0.0, precharge, p)
        >>> spring = GasSpring(*np.atleast_1d(15.769599381751213e6, k0, 1.0, precharge,
        ...                                   -8.0, 8.0), nonlinear=True)
        >>> isolated = IsolatedSpring(spring, np.array([0.0]), np.array([2.0]))
        >>> round(float(isolated.force_and_stiffness(np.array([0.0]), p)[1][0]) / 1e3, 4)
        2139.9516
        """
        s = self.spring
        x_i = np.asarray(self.stroke, dtype=float)
        at_isolation = s.force(x_i, parameters)
        if not s.nonlinear:
            k_iso = isolated_stiffness(
                s.stiffness, s.precharge, self.accumulator_volume, parameters
            )
            return at_isolation - k_iso * (np.asarray(xp, dtype=float) - x_i), k_iso
        p = parameters
        n = p.polytropic_exponent
        x_ic = np.clip(x_i, s.low, s.high)
        pressure = (
            s.precharge * (p.rod_end_volume / (p.rod_end_volume + p.rod_end_area * x_ic)) ** n
        )
        volume = np.asarray(self.accumulator_volume, dtype=float) + p.rod_end_area * x_ic
        low = np.maximum(s.low, x_i - (1.0 - _VOLUME_FLOOR) * volume / p.rod_end_area)
        xp = np.asarray(xp, dtype=float)
        edge = np.clip(xp, low, s.high)
        rod = volume + p.rod_end_area * (edge - x_i)
        rear = p.rear_end_volume - p.rear_end_area * edge
        rod_pressure = pressure * (volume / rod) ** n
        rear_pressure = p.rear_end_pressure * (p.rear_end_volume / rear) ** n
        law = p.tensioner_units * (rod_pressure * p.rod_end_area - rear_pressure * p.rear_end_area)
        slope = (
            p.tensioner_units
            * n
            * (rod_pressure * p.rod_end_area**2 / rod + rear_pressure * p.rear_end_area**2 / rear)
        )
        law = law - slope * (xp - edge)
        setting_law, _ = continued_gas_law(
            x_i, s.low, s.high, p.tensioner_units, s.precharge, parameters
        )
        return at_isolation + s.factor * (law - setting_law), s.factor * slope

    def force(self, xp, parameters: RecoilParameters):
        """Isolated spring force F_gas,iso(xp), positive upward [N]; see
        :meth:`force_and_stiffness`."""
        return self.force_and_stiffness(xp, parameters)[0]


class UnitLoss(NamedTuple):
    """Statics after the EDS with units lost (R2.3), arrays over samples."""

    overpull: np.ndarray  #: R' = φ·T_set − W_tot (output ``overpull_after_eds``) [N]
    piston_displacement: np.ndarray  #: xp_eq' = R'/(φK), linear law [m]


def unit_loss_statics(setting, weight_total, stiffness, active_fraction) -> UnitLoss:
    r"""Overpull and equilibrium stroke after the EDS with units lost (model-spec-rig R2.3).

    Parameters
    ----------
    setting : array_like
        Tension setting T_set of all N_u units at mid-stroke, positive upward [N].
    weight_total : array_like
        Total hanging weight W_tot = w·L + W_LMRP, ``Weights.total`` [N].
    stiffness : array_like
        Stiffness of the setting's law with all units, K [N/m].
    active_fraction : array_like
        φ = N_act/N_u = (N_u − ``units_lost_at_eds``)/N_u, in (0, 1] [-].

    Returns
    -------
    UnitLoss
        ``overpull`` R' [N] and ``piston_displacement`` xp_eq' of the linear law [m] (the
        nonlinear law's is ``settled_state(...).piston_displacement`` without heave).

    Notes
    -----
    The active units carry ``φ·F_gas(xp)`` with stiffness ``φ·K`` (R2.3):

    .. math::

       R' = \varphi\,T_{set} - W_{tot}, \qquad x'_{p,eq} = \frac{R'}{\varphi K}

    Base case, one unit of six lost (R8.1): R' = 3.799968 MN, xp_eq' = 6.269391 m.

    References
    ----------
    .. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R2.3, R8.1.

    Examples
    --------
    >>> statics = unit_loss_statics(15.769599381751213e6, 9.341364986732293e6,
    ...                             727337.2602995738, 5.0 / 6.0)
    >>> round(float(statics.overpull) / 1e6, 6), round(float(statics.piston_displacement), 6)
    (3.799968, 6.269391)
    """
    phi = np.asarray(active_fraction, dtype=float)
    overpull = phi * np.asarray(setting, dtype=float) - np.asarray(weight_total, dtype=float)
    return UnitLoss(overpull, overpull / (phi * np.asarray(stiffness, dtype=float)))


def free_periods(top_stiffness, riser_stiffness, masses) -> np.ndarray:
    r"""Free periods of the soft hang-off: the three-mass chain on a top spring (R4.2).

    Parameters
    ----------
    top_stiffness : array_like
        Top spring k_top = φ·K_end(xp_set) of the end state's gas spring [N/m].
    riser_stiffness : array_like
        Stiffness Kr of each of the two riser springs [N/m].
    masses : array_like
        Block masses (m1, m2, m3), shape (3, n), of the inertia option [kg].

    Returns
    -------
    numpy.ndarray
        Undamped periods, shape (3, n), the fundamental first [s].

    Notes
    -----
    Eigenvalues of :math:`M^{-1}K` with K of :func:`~recoil_uq.model.physics.riser.stiffness_matrix`
    (top spring k_top), :math:`T_j = 2\pi/\omega_j`. Base case, dry inertia (R4.2): 8.118 s
    with all units (E10.2: 8.1176, 1.5315, 0.8451 s), 8.840 s with one unit out, 4.537 s
    isolated with V_acc = 1.5 m³.

    References
    ----------
    .. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R4.2.
    .. [2] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406

    Examples
    --------
    >>> masses = [[363383.2955], [324541.2955], [443303.4567]]
    >>> [round(float(t), 4) for t in free_periods([727337.26], [6329693.98], masses)[:, 0]]
    [8.1176, 1.5315, 0.8451]
    """
    masses = np.asarray(masses, dtype=float).reshape(3, -1)
    return natural_periods(stiffness_matrix(top_stiffness, riser_stiffness), masses)


def fixed_top_periods(riser_stiffness, masses) -> np.ndarray:
    r"""Periods of the locked hang-off: blocks 2-3 under a prescribed top (R3.5, R4.2).

    Parameters
    ----------
    riser_stiffness : array_like
        Stiffness Kr of each of the two riser springs [N/m].
    masses : array_like
        Block masses (m1, m2, m3), shape (3, n); m1 moves with the vessel and is not used
        [kg].

    Returns
    -------
    numpy.ndarray
        Undamped periods, shape (2, n), the fundamental first [s].

    Notes
    -----
    .. math::

       K_2 = \begin{pmatrix} 2K_r & -K_r \\ -K_r & K_r \end{pmatrix}, \qquad
       M_2 = \operatorname{diag}(m_2, m_3)

    Base case (R3.5): 2.59 s and 0.913 s with dry m2, m3 = 324 541, 443 303 kg.

    References
    ----------
    .. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R3.5, R4.2.

    Examples
    --------
    >>> masses = [[363383.3], [324541.3], [443303.5]]
    >>> [round(float(t), 3) for t in fixed_top_periods([6329693.98], masses)[:, 0]]
    [2.593, 0.913]
    """
    masses = np.asarray(masses, dtype=float).reshape(3, -1)
    return natural_periods(_fixed_top_stiffness(riser_stiffness), masses[1:])


def _fixed_top_stiffness(riser_stiffness) -> np.ndarray:
    kr = np.atleast_1d(np.asarray(riser_stiffness, dtype=float))
    return np.einsum("n,ij->nij", kr, np.array([[2.0, -1.0], [-1.0, 1.0]]))


class SettledState(NamedTuple):
    """The settled (hang-off) state of R4.2, arrays over samples (outputs ``settled_*``)."""

    piston_displacement: np.ndarray  #: xp_set [m]
    stroke_amplitude: np.ndarray  #: a_p, damped (harmonic balance); 0 locked [m]
    stroke_amplitude_undamped: np.ndarray  #: a_p with c_eq = 0 [m]
    clearance_mean: np.ndarray  #: c_set [m]
    clearance_amplitude: np.ndarray  #: a_c = |U3| [m]
    reaction_min: np.ndarray  #: lower edge of the lock reaction band; NaN unless locked [N]
    reaction_max: np.ndarray  #: upper edge of the lock reaction band; NaN unless locked [N]
    near_resonance: np.ndarray  #: |1 − (T_n/T)²| < 0.2 (bool)
    natural_period: np.ndarray  #: T_n, the fundamental period of the settled system [s]
    top_stiffness: np.ndarray  #: k_top = φ·K_end(xp_set); NaN locked (fixed top) [N/m]


def _harmonic_response(top_stiffness, damping, riser_stiffness, masses, amplitude, frequency):
    """U (3, n) of (K + iωC − ω²M)·U = [k_top + iωc_eq, 0, 0]ᵀ·A, C = diag(c_eq, 0, 0)."""
    omega = frequency
    system = stiffness_matrix(top_stiffness, riser_stiffness).astype(complex)
    system[:, 0, 0] += 1j * omega * damping
    system -= omega[:, None, None] ** 2 * np.einsum("in,ij->nij", masses, np.eye(3))
    load = np.zeros((omega.size, 3, 1), dtype=complex)
    load[:, 0, 0] = (top_stiffness + 1j * omega * damping) * amplitude
    return np.linalg.solve(system, load)[:, :, 0].T


def _decreasing_root(function, guess):
    """Root of a function decreasing in ``x`` per sample: bracket grown around ``guess``
    (the linear estimate), then bisection to 2**-100 of it (vectorised)."""
    half = 1.0 + np.abs(guess)
    for _ in range(64):
        grow = (function(guess - half) < 0.0) | (function(guess + half) > 0.0)
        if not grow.any():
            break
        half = np.where(grow, 2.0 * half, half)
    low, high = guess - half, guess + half
    for _ in range(100):
        middle = 0.5 * (low + high)
        above = function(middle) > 0.0
        low, high = np.where(above, middle, low), np.where(above, high, middle)
    return 0.5 * (low + high)


def settled_state(
    end_state,
    masses,
    riser_stiffness,
    weight: Weights,
    bop,
    amplitude,
    frequency,
    *,
    spring: GasSpring | None = None,
    parameters: RecoilParameters | None = None,
    active_fraction=1.0,
    ars_coefficient=0.0,
    direction="up",
    isolation_stroke=None,
    accumulator_volume=None,
    lock_stroke=None,
    tolerance=1e-6,
) -> SettledState:
    r"""Analytic settled (hang-off) state of an end state (model-spec-rig R4.2).

    After the recoil the riser hangs from the tensioners: softly on the gas spring
    (``"none"``: the setting's law with the valve at ``c_res``; ``"isolate"``: the isolated
    law of R3.3) or hard from the locked ring (``"lock"``), the vessel heaving at
    ``A·sin ωt``. No mud (after the discharge), no drag.

    Parameters
    ----------
    end_state : {"none", "isolate", "lock"}
        The settled end state. A lock armed but never engaged settles as ``"none"``; a
        trigger that never fired as ``"none"`` with ``ars_coefficient=0`` (valve open).
    masses : array_like
        Block masses (m1, m2, m3), shape (3, n), of the inertia option [kg].
    riser_stiffness : array_like
        Stiffness Kr of each of the two riser springs [N/m].
    weight : Weights
        ``tension.weights``: the blocks' (W1, W2, W3) and W_tot [N].
    bop : array_like
        u_BOP, the LMRP block's position while connected (E5,
        ``tension.connected_state(...).bop``), upward positive [m].
    amplitude : array_like
        Heave amplitude A, ≥ 0 (irregular heave: max|x0| over the run) [m].
    frequency : array_like
        Heave circular frequency ω, > 0 (irregular heave: 2π/Tp) [rad/s].
    spring : GasSpring, optional
        The setting's law of all N_u units (linear or nonlinear); required for ``"none"`` and
        ``"isolate"``.
    parameters : RecoilParameters, optional
        The tensioner hardware; required for ``"none"`` and ``"isolate"``.
    active_fraction : array_like, default 1.0
        φ = N_act/N_u after the EDS (R2.3); scales the spring force, its stiffness and the
        valve [-].
    ars_coefficient : array_like, default 0.0
        Residual valve coefficient c_res of all N_u units (E6.1, output ``ars_coefficient``);
        the end state's valve is ``c_v,end = φ·c_res``, formed here. 0 without ARS or with
        an open valve [N·s²/m²].
    direction : {"up", "both"}, default "up"
        ``ars_direction`` (E6.3).
    isolation_stroke : array_like, optional
        x_i = xp(t_i), the stroke at APV isolation; required for ``"isolate"`` [m].
    accumulator_volume : array_like, optional
        V_acc per unit (``accumulator_gas_volume``); required for ``"isolate"`` [m³].
    lock_stroke : array_like, optional
        x_L, the stroke of the (last) engagement (``lock_piston_displacement_last``);
        required for ``"lock"`` [m].
    tolerance : float, default 1e-6
        Bracket width at which the bisection for a_p stops [m].

    Returns
    -------
    SettledState
        Per sample: ``piston_displacement`` xp_set, ``stroke_amplitude`` a_p (damped),
        ``stroke_amplitude_undamped``, ``clearance_mean`` c_set, ``clearance_amplitude`` a_c
        [m]; ``reaction_min``/``reaction_max`` the lock's reaction band (NaN otherwise) [N];
        ``near_resonance`` (bool); ``natural_period`` T_n [s]; ``top_stiffness`` k_top (NaN
        locked) [N/m].

    Raises
    ------
    ValueError
        For an unknown ``end_state`` or ``direction``, or a missing input of the end state.

    Notes
    -----
    **Soft hang-off** (``"none"``, ``"isolate"``). With the end state's law ``F_end``
    (``none``: :class:`~recoil_uq.model.physics.tension.GasSpring`, linear
    :math:`T_{set} - K x_p`; ``isolate``: :class:`IsolatedSpring`, linear
    :math:`F_{gas}(x_i) - K_{iso}(x_p - x_i)`) the stroke solves
    :math:`\varphi F_{end}(x_{p,set}) = W_{tot}`; for a linear law

    .. math::

       x_{p,set} = \frac{\varphi F_{end}(0) - W_{tot}}{\varphi K_{end}}, \qquad
       k_{top} = \varphi K_{end}(x_{p,set})

    and for a nonlinear law by bisection (the law decreases in ``xp``, continued by its
    tangents). The heave amplitudes follow from harmonic balance of the quadratic valve [4]_:

    .. math::

       c_{eq} = \tfrac{8}{3\pi} c_{v,end}\,\omega\,a_p \ (\text{both}), \quad
       \tfrac{4}{3\pi} c_{v,end}\,\omega\,a_p \ (\text{up}), \quad c_{v,end} = \varphi c_{res}

       (K + i\omega C - \omega^2 M)\,U = [k_{top} + i\omega c_{eq}, 0, 0]^T A, \quad
       C = \operatorname{diag}(c_{eq}, 0, 0)

    :math:`a_p = g(a_p) = |U_1 - A|`, :math:`a_c = |U_3|`. ``a_p`` is the root of
    :math:`a_p - g(a_p)` on :math:`[0, a_{p,undamped}]` (:math:`g(0) = a_{p,undamped}`),
    found by bisection to ``tolerance`` (R4.2: the fixed-point iteration oscillates near
    resonance). If damping were to raise ``g`` above :math:`a_{p,undamped}` the bisection
    returns :math:`a_{p,undamped}`.

    **Clearance of the soft hang-off** [D here]. R4.2 gives ``c_set`` for the lock only
    ("as above" for the rest). In statics (vessel at its mean, ``u1 = xp_set``) the spring
    carries W_tot whatever the law, so the riser tensions are those of E5's equilibrium,
    :math:`T_1 = W_2 + W_3`, :math:`T_2 = W_3`, and
    :math:`u_3 = x_{p,set} - (W_2 + 2W_3)/K_r`:

    .. math::

       c_{set} = x_{p,set} - \frac{W_2 + 2W_3}{K_r} - u_{BOP}
               = x_{p,set} + \frac{2R}{K_r}, \qquad R = T_{set} - W_{tot}

    the lock's formula; the second form uses E5's :math:`u_{BOP} = -(2T_{set} - wL)/K_r`
    and :math:`W_2 + 2W_3 = wL + 2W_{LMRP}`, and is E5's :math:`c_{eq} = x_{p,eq} + 2R/K_r` for
    ``"none"`` with the linear law and all units. ``R`` is the overpull with all units (the
    BOP was landed with all of them), also when units are lost, and the mean is that of the
    linearised state (harmonic balance does not shift it).

    **Lock**: :math:`x_{p,set} = x_L`, :math:`a_p = 0`, ``c_set`` as above and

    .. math::

       (K_2 - \omega^2 M_2)\,U = [K_r A, 0]^T, \qquad a_c = |U_3|, \qquad
       R_L \in W_{tot} \pm |m_1\omega^2 A - K_r (A - U_2)|

    with :math:`K_2`, :math:`M_2` of :func:`fixed_top_periods` (U = (U2, U3)).

    ``near_resonance``: :math:`|1 - (T_n/T)^2| < 0.2`, :math:`T = 2\pi/\omega`, T_n the
    fundamental of :func:`free_periods` (soft, top spring k_top) or :func:`fixed_top_periods`
    (lock).

    Base case (R8.2, 3000 m, A 4.42 m, ω π/10, dry, linear, valve "up"): ``"none"``
    8.838 ± 0.802 m (undamped 0.812), c_set − a_c = 10.869 − 5.314 m; lock at x_L 7.895 m:
    9.926 − 4.505 m, reaction band 8.8424 .. 9.8403 MN.

    References
    ----------
    .. [1] recoil_uq model-spec-rig (/work/shared/model-spec-rig.md), R2.3, R3.3, R3.5, R4.2,
       R8.2.
    .. [2] recoil_uq model-spec-engineering (/work/shared/model-spec-engineering.md), E2.1, E5.
    .. [3] Y. Wang, D. Gao, Ocean Engineering 189 (2019) 106406,
       doi:10.1016/j.oceaneng.2019.106406
    .. [4] A. H. Nayfeh, D. T. Mook, "Nonlinear Oscillations", Wiley (1979), ch. 4,
       doi:10.1002/9783527617586

    Examples
    --------
    Base case, damper only (``"none"``, 3 in, valve "up"):

    >>> import numpy as np
    >>> from recoil_uq.model.params import wang_gao_2019 as p
    >>> from recoil_uq.model.physics.riser import inertia_masses, riser_properties
    >>> from recoil_uq.model.physics.tension import (GasSpring, gas_stiffness,
    ...     reference_top_tension, rod_end_precharge, weights)
    >>> geometry = (p.water_depth, p.riser_outer_diameter, p.riser_inner_diameter)
    >>> riser = riser_properties(*geometry, p)
    >>> masses = inertia_masses(riser, *geometry, p.mud_density, p, inertia="dry")
    >>> weight = weights(riser.line_mass, p)
    >>> t_set = reference_top_tension("rp16q", weight, p.mud_density, p.riser_inner_diameter,
    ...                               p.water_depth, riser.top_tension, p)
    >>> precharge = rod_end_precharge(t_set, p)
    >>> spring = GasSpring(*np.atleast_1d(t_set, gas_stiffness(0.0, precharge, p), 1.0,
    ...                                   precharge, -8.0, 8.0), nonlinear=False)
    >>> bop = -(2.0 * t_set - weight.line) / riser.spring_stiffness
    >>> state = settled_state("none", masses, riser.spring_stiffness, weight, bop, 4.42,
    ...                       np.pi / 10, spring=spring, parameters=p,
    ...                       ars_coefficient=2.897150e6)
    >>> [round(float(v[0]), 3) for v in state[:5]]
    [8.838, 0.802, 0.812, 10.869, 5.314]
    >>> bool(state.near_resonance[0]), round(float(state.natural_period[0]), 3)
    (False, 8.118)
    """
    if end_state not in END_STATES:
        raise ValueError(f"end_state {end_state!r}: allowed: {', '.join(map(repr, END_STATES))}")
    if direction not in DIRECTIONS:
        raise ValueError(f"direction {direction!r}: allowed: {', '.join(map(repr, DIRECTIONS))}")
    required = {
        "none": {"spring": spring, "parameters": parameters},
        "isolate": {
            "spring": spring,
            "parameters": parameters,
            "isolation_stroke": isolation_stroke,
            "accumulator_volume": accumulator_volume,
        },
        "lock": {"lock_stroke": lock_stroke},
    }[end_state]
    missing = [name for name, value in required.items() if value is None]
    if missing:
        raise ValueError(f"end_state {end_state!r} needs {', '.join(missing)}")

    masses = np.asarray(masses, dtype=float).reshape(3, -1)
    size = masses.shape[1]

    def per_sample(value):
        return np.broadcast_to(np.asarray(value, dtype=float), (size,)).astype(float)

    kr, bop, amplitude, omega = map(per_sample, (riser_stiffness, bop, amplitude, frequency))
    _, w2, w3 = (per_sample(w) for w in weight.blocks)
    total = per_sample(weight.total)
    period = 2.0 * np.pi / omega

    if end_state == "lock":
        piston = per_sample(lock_stroke)
        m1, m2, m3 = masses
        dynamic = _fixed_top_stiffness(kr).astype(float)
        dynamic[:, 0, 0] -= omega**2 * m2
        dynamic[:, 1, 1] -= omega**2 * m3
        load = np.stack([kr * amplitude, np.zeros(size)], axis=-1)[:, :, None]
        u2, u3 = np.linalg.solve(dynamic, load)[:, :, 0].T
        swing = np.abs(m1 * omega**2 * amplitude - kr * (amplitude - u2))
        zero = np.zeros(size)
        natural = fixed_top_periods(kr, masses)[0]
        return SettledState(
            piston,
            zero,
            zero.copy(),
            piston - (w2 + 2.0 * w3) / kr - bop,
            np.abs(u3),
            total - swing,
            total + swing,
            np.abs(1.0 - (natural / period) ** 2) < NEAR_RESONANCE_BAND,
            natural,
            np.full(size, np.nan),
        )

    phi = per_sample(active_fraction)
    if end_state == "isolate":
        law = IsolatedSpring(spring, per_sample(isolation_stroke), per_sample(accumulator_volume))
    else:
        law = spring
    at_zero, slope_at_zero = (
        per_sample(v) for v in law.force_and_stiffness(np.zeros(size), parameters)
    )
    piston = (phi * at_zero - total) / (phi * slope_at_zero)
    if spring.nonlinear:
        piston = _decreasing_root(
            lambda x: phi * law.force_and_stiffness(x, parameters)[0] - total, piston
        )
    top = phi * per_sample(law.force_and_stiffness(piston, parameters)[1])
    valve = _HARMONIC_BALANCE[direction] * phi * per_sample(ars_coefficient) * omega

    def stroke_amplitude(estimate):
        response = _harmonic_response(top, valve * estimate, kr, masses, amplitude, omega)
        return np.abs(response[0] - amplitude), response

    undamped, _ = stroke_amplitude(np.zeros(size))
    low, high = np.zeros(size), undamped.copy()
    for _ in range(200):  # each sample stops at its own width: the same alone or in a batch
        active = high - low > tolerance
        if not active.any():
            break
        middle = 0.5 * (low + high)
        above = middle - stroke_amplitude(middle)[0] > 0.0
        low = np.where(active & ~above, middle, low)
        high = np.where(active & above, middle, high)
    damped = 0.5 * (low + high)
    response = stroke_amplitude(damped)[1]
    natural = free_periods(top, kr, masses)[0]
    nan = np.full(size, np.nan)
    return SettledState(
        piston,
        damped,
        undamped,
        piston - (w2 + 2.0 * w3) / kr - bop,
        np.abs(response[2]),
        nan,
        nan.copy(),
        np.abs(1.0 - (natural / period) ** 2) < NEAR_RESONANCE_BAND,
        natural,
        top,
    )
