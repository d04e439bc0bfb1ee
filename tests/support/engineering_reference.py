"""Independent reference implementation of the force-balance ("engineering") recoil model.

Test oracle written from ``/work/shared/model-spec-engineering.md`` (sections E1-E11) and the
base spec ``/work/shared/model-spec.md`` (§1-§6) only. It shares no code with the product
(``recoil_uq``) and imports nothing from it: the point is that the two implementations agree
independently. It reuses the base oracle ``reference_model`` (itself independent of the
product) for Table 1, the riser quantities of base spec §2 and the whole-fluid-column mud
machinery of base spec §4 (Haaland, regime switching, Filippov sliding).

Public functions
----------------
``reference_force_balance``    one sample of the force-balance formulation, scalar Python +
                               ``scipy.integrate.solve_ivp(DOP853)`` on the state
                               [u1, u2, u3, v1, v2, v3, Lm, vm, E_ars]; every output of E9.4.
``ForceBalanceModel``          the derived quantities (E2-E7), the right-hand side and the
                               connected initial state (E5) of one sample.
``rigid_riser_limit``          closed-form 1-DOF rigid-riser response (E10.4 oracle 4).
``modal_exact_force_balance``  exact modal solution of the undamped linear force balance
                               with heave (E10.4 oracle 3).
``ars_terminal_velocity``      closed-form 1-DOF velocity under a quadratic valve (E10.4.6).
``ENG_TABLE``                  Table 1 plus the E9.3 parameter fields.

Numerical treatment of kinks and jumps
--------------------------------------
The integration is split into segments with a frozen *mode*; within a segment the
right-hand side is smooth, and terminal events at the switch points restart DOP853:

- mud regime (laminar/turbulent jump of base spec §4; ``reference_model`` machinery);
- cavitation floor ``F_T = max(0, F_gas + F_v)`` (E6.4, a C0 kink): floored / not floored;
- valve branch (E6.3): the sign of the piston velocity (``F_v`` is C1 at ``dxp/dt = 0``);
- valve schedule (E6.2): before the delay, ramp, closed (the smoothstep is C1 in time);
- nonlinear gas law (E3.2): inside the stroke, tangent beyond ``s_up`` / ``s_down`` (C1).

Extremes are located with passive events on the analytic derivative (dense output + Brent,
solve_ivp's event machinery), plus every segment boundary (both sides).

All quantities SI.
"""

from __future__ import annotations

import math
from collections import namedtuple
from types import SimpleNamespace

import numpy as np
import reference_model as rm
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = [
    "ENG_TABLE",
    "ForceBalanceModel",
    "reference_force_balance",
    "rigid_riser_limit",
    "modal_exact_force_balance",
    "ars_terminal_velocity",
    "CHECKS",
]

#: Table 1 (base spec §1) plus the new parameter fields of E9.3 with their defaults.
ENG_TABLE = SimpleNamespace(
    **vars(rm.TABLE1),
    tensioner_units=6.0,
    tensioners_out_of_service=1.0,
    ring_reduction_factor=0.90,
    weight_tolerance_factor=1.05,
    oil_density=870.0,
    orifice_discharge_coefficient=0.61,
)

#: The acceptance checks of E8, in table order (this order makes ``failed_checks``).
CHECKS = (
    "clearance",
    "stroke_up",
    "stroke_down",
    "max_tension",
    "min_tension",
    "effective_tension",
    "connected_tension",
    "lmrp_velocity",
)

#: Frozen integration mode of one segment (see the module docstring).
_Mode = namedtuple("_Mode", "mud floor vsign branch sched")


def _merge_params(params, mud_density) -> SimpleNamespace:
    """ENG_TABLE overridden by ``params`` (a dict of overrides or an object with the
    ``RecoilParameters`` field names) and by the ``mud_density`` factor (E9.1)."""
    p = dict(vars(ENG_TABLE))
    if isinstance(params, dict):
        unknown = set(params) - set(p)
        if unknown:
            raise ValueError(f"unknown parameter field(s): {sorted(unknown)}")
        p.update({k: float(v) for k, v in params.items()})
    elif params is not None:
        p.update({k: float(getattr(params, k)) for k in p if hasattr(params, k)})
    if mud_density is not None:
        p["mud_density"] = float(mud_density)
    return SimpleNamespace(**p)


def _smoothstep(s: float) -> tuple[float, float]:
    """S(s) = 3s^2 - 2s^3 and dS/ds on the ramp (E6.2); the caller freezes the branch."""
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


# --------------------------------------------------------------------------------------
# One sample: derived quantities, gas law, valve, mud, contents pressure, RHS
# --------------------------------------------------------------------------------------
class ForceBalanceModel:
    """Derived quantities and equations of one force-balance sample (E2-E7).

    Parameters are those of :func:`reference_force_balance` (physical ones only).
    Attributes carry the spec symbols: ``T_ref``, ``T_set``, ``DTL``, ``R`` [N]; ``p_h0``
    [Pa]; ``K`` (stiffness at the setting) and ``Kr`` [N/m]; ``m`` (m1, m2, m3) [kg];
    ``W`` (W1, W2, W3), ``W_tot``, ``wL`` [N]; ``u_BOP`` [m]; ``c_res`` [N s^2/m^2]; ...
    """

    def __init__(
        self,
        params=None,
        *,
        phase_deg=0.0,
        water_depth=None,
        heave_amplitude=None,
        heave_frequency=None,
        dat_stiffness_factor=1.0,
        riser_outer_diameter=None,
        riser_wall_thickness=None,
        top_tension_ratio=1.0,
        mud_density=None,
        ars_delay=0.0,
        ars_ramp_time=1.0,
        ars_orifice_diameter=0.0762,
        dat_model="linear",
        drag=True,
        mud_friction="printed",
        mud_friction_sign=-1.0,
        frontal_force_sign=-1.0,
        inertia="dry",
        stroke_limits=(-8.0, 8.0),
        tension_basis="rp16q",
        tensioner_stiffness=None,
        dynamic_tension_limit=None,
        anti_recoil=False,
        ars_direction="up",
    ):
        # ---- option validation (E9.2) -------------------------------------------------
        if dat_model not in ("linear", "nonlinear"):
            raise ValueError(f"dat_model must be 'linear' or 'nonlinear', got {dat_model!r}")
        if inertia not in ("submerged", "dry", "dry_contents"):
            raise ValueError(
                f"inertia must be 'submerged', 'dry' or 'dry_contents', got {inertia!r}"
            )
        if ars_direction not in ("up", "both"):
            raise ValueError(f"ars_direction must be 'up' or 'both', got {ars_direction!r}")
        s_down, s_up = (float(v) for v in stroke_limits)
        if not s_down < 0.0 < s_up:
            raise ValueError(f"stroke_limits must satisfy s_down < 0 < s_up, got {stroke_limits!r}")
        if tensioner_stiffness is not None:
            if dat_model == "nonlinear":
                raise ValueError("tensioner_stiffness is not allowed with dat_model='nonlinear'")
            if not tensioner_stiffness > 0.0:
                raise ValueError("tensioner_stiffness must be > 0")
        if not top_tension_ratio > 0.0:
            raise ValueError("top_tension_ratio must be > 0")
        if ars_delay < 0.0 or not ars_ramp_time > 0.0 or not ars_orifice_diameter > 0.0:
            raise ValueError("ars_delay must be >= 0, ars_ramp_time and ars_orifice_diameter > 0")

        p = _merge_params(params, mud_density)
        if not p.mud_density > p.seawater_density:
            raise ValueError("mud_density must exceed seawater_density")
        self.params = p
        # Riser, heave and mud column of the base spec (§2, §4) from the base oracle.
        s = rm._build_sample(
            p,
            phase_deg=phase_deg,
            water_depth=water_depth,
            heave_amplitude=heave_amplitude,
            heave_frequency=heave_frequency,
            dat_stiffness_factor=dat_stiffness_factor,
            riser_outer_diameter=riser_outer_diameter,
            riser_wall_thickness=riser_wall_thickness,
            mud_friction=mud_friction,
        )
        self.s = s
        self.L, self.Kr, self.g = s.L, s.Kr, s.g
        self.A, self.omega, self.phase = s.A, s.omega, s.phase
        self.c_drag = s.c_drag if drag else 0.0
        self.s_f, self.s_e = float(mud_friction_sign), float(frontal_force_sign)
        self.linear = dat_model == "linear"
        self.k = float(dat_stiffness_factor)
        self.s_down, self.s_up = s_down, s_up
        g, L = s.g, s.L
        rho_s, rho_w, rho_m = p.steel_density, p.seawater_density, p.mud_density

        # ---- E2.1 weights -------------------------------------------------------------
        self.wL = s.w * L  # = M_line g
        self.W_LMRP = p.lmrp_mass * g
        self.W = (self.wL / 3.0, self.wL / 3.0, self.wL / 3.0 + self.W_LMRP)
        self.W_tot = self.wL + self.W_LMRP

        # ---- E2.2 reference tension, E2.3 setting, E2.4 DTL, E2.5 overpull -------------
        self.A_i = math.pi / 4.0 * s.Dri**2  # whole bore
        self.A_e = math.pi / 4.0 * s.Dro**2
        self.mud_term = (rho_m - rho_w) * g * self.A_i * L  # A_i (rho_m g H_m - rho_w g H_w)
        Nu, n_out = p.tensioner_units, p.tensioners_out_of_service
        if isinstance(tension_basis, str):
            if tension_basis == "rp16q":
                self.T_SRmin = p.weight_tolerance_factor * self.W_tot + self.mud_term
                self.T_ref = self.T_SRmin * Nu / (p.ring_reduction_factor * (Nu - n_out))
            elif tension_basis == "wang_gao_2019":
                self.T_ref = (1.0 + p.over_tension_coefficient) * self.wL  # paper's F0
            else:
                raise ValueError(
                    f"tension_basis must be 'rp16q', 'wang_gao_2019' or a "
                    f"number > 0, got {tension_basis!r}"
                )
        else:
            if not float(tension_basis) > 0.0:
                raise ValueError("tension_basis must be > 0 when a number")
            self.T_ref = float(tension_basis)
        self.T_set = float(top_tension_ratio) * self.T_ref
        self.DTL = (
            self.T_ref / 0.9 if dynamic_tension_limit is None else float(dynamic_tension_limit)
        )
        self.R = self.T_set - self.W_tot

        # ---- E3.1 / E3.2 tensioner at the setting ------------------------------------
        self.Nu = Nu
        self.Ar, self.Ap = p.rod_end_area, p.rear_end_area
        self.Vh0, self.Vl0 = p.rod_end_volume, p.rear_end_volume
        self.pl0, self.n = p.rear_end_pressure, p.polytropic_exponent
        self.p_h0 = (self.T_set / Nu + self.pl0 * self.Ap) / self.Ar
        if not self.linear and (
            self.Vh0 + self.Ar * s_down <= 0.0 or self.Vl0 - self.Ap * s_up <= 0.0
        ):
            raise ValueError("stroke_limits leave a gas volume <= 0 for the nonlinear law")
        self.K_G0 = self._K_G(0.0)
        if self.linear:
            K0 = self.K_G0 if tensioner_stiffness is None else float(tensioner_stiffness)
            self.K = self.k * K0
        else:
            self.K = self.k * self.K_G0
            # tangent continuation data at both stroke limits (E3.2 / E4.4)
            self._lim = {
                1: (s_up, self._G(s_up), self._K_G(s_up)),
                -1: (s_down, self._G(s_down), self._K_G(s_down)),
            }

        # ---- E4.3 inertia -------------------------------------------------------------
        A_s = math.pi / 4.0 * (s.Dro**2 - s.Dri**2)
        mbLb = p.buoyancy_mass_per_length * p.buoyancy_length
        if inertia == "submerged":
            M_in, M_LI = s.M_line, p.lmrp_mass
        else:
            M_in = rho_s * A_s * L + mbLb
            M_LI = p.lmrp_mass * rho_s / (rho_s - rho_w)
            if inertia == "dry_contents":
                M_in += rho_m * s.A_col * L
        self.m = (M_in / 3.0 + p.tensioner_mass, M_in / 3.0, M_in / 3.0 + M_LI)
        Kmat = np.array([[self.K + s.Kr, -s.Kr, 0.0], [-s.Kr, 2 * s.Kr, -s.Kr], [0.0, -s.Kr, s.Kr]])
        lam, modes = scipy.linalg.eigh(Kmat, np.diag(self.m))
        # (a vanishing top spring leaves a rigid-body mode: infinite period)
        self.natural_periods = tuple(
            2.0 * math.pi / math.sqrt(x) if x > 0.0 else math.inf for x in lam
        )
        self.mode_shapes = modes
        self.stiffness_matrix = Kmat

        # ---- E5 statics ---------------------------------------------------------------
        W1, W2, _ = self.W
        self.u_BOP = -(2.0 * self.T_set - self.wL) / s.Kr  # -(T1s + T2s)/Kr
        self.xp_eq = self._solve_decreasing(
            lambda x: self.f_gas(x)[0] - self.W_tot, self.R / self.K
        )
        self.c_eq = self.xp_eq + 2.0 * self.R / s.Kr

        # ---- E6.1 valve ---------------------------------------------------------------
        self.anti_recoil = bool(anti_recoil)
        self.ars_both = ars_direction == "both"
        self.t_d, self.t_r = float(ars_delay), float(ars_ramp_time)
        A_o = math.pi / 4.0 * float(ars_orifice_diameter) ** 2
        self.c_res = (
            (Nu * p.oil_density * self.Ar**3 / (2.0 * p.orifice_discharge_coefficient**2 * A_o**2))
            if self.anti_recoil
            else 0.0
        )

        # ---- E7 effective tension -------------------------------------------------------
        self.x_ref = (L / 3.0, 2.0 * L / 3.0)  # E7.2 reference depths of springs 1, 2

        # ---- hoisted mud-term constants (see _wall_forces) ------------------------------
        # term: force = area rho f(Re) v|v| L_fluid / (div D), Re = |v| D / nu
        self._terms = tuple(
            (area * rho / (div * D), 64.0 * nu / D, D / nu, (eps / 3.7) ** 1.11, fluid, on_riser)
            for area, rho, nu, fluid, D, eps, div, vc, on_riser in s.terms
        )
        # interval k: a term is turbulent iff its switching velocity <= v_switch[k-1]
        self._turbulent = tuple(
            tuple(vc <= (s.v_switch[k - 1] if k > 0 else -math.inf) for *_, vc, _ in s.terms)
            for k in range(len(s.v_switch) + 1)
        )
        self._fend_coef = 0.5 * s.rho_m * s.A_col
        self._cache_key = None
        # the column acts on the riser only through the signed mud forces (E4.2)
        self.column = None  # separate column solution, see solve_column
        self.mud_on_riser = self.s_f != 0.0 or self.s_e != 0.0

    # ---- gas law (E3.2) ----------------------------------------------------------------
    def _G(self, xp: float) -> float:
        """Gas-law force of the N_u units at the setting, G(xp) [N]."""
        vh, vl = self.Vh0 + self.Ar * xp, self.Vl0 - self.Ap * xp
        return self.Nu * (
            self.p_h0 * (self.Vh0 / vh) ** self.n * self.Ar
            - self.pl0 * (self.Vl0 / vl) ** self.n * self.Ap
        )

    def _K_G(self, xp: float) -> float:
        """Gas-law stiffness K_G(xp) = -dG/dxp [N/m]."""
        vh, vl = self.Vh0 + self.Ar * xp, self.Vl0 - self.Ap * xp
        n = self.n
        return (
            self.Nu
            * n
            * (
                self.p_h0 * self.Ar**2 * self.Vh0**n / vh ** (n + 1)
                + self.pl0 * self.Ap**2 * self.Vl0**n / vl ** (n + 1)
            )
        )

    def branch_of(self, xp: float) -> int:
        """Branch of the continued gas law: 0 inside the stroke, +1 / -1 beyond s_up / s_down."""
        if self.linear:
            return 0
        return 1 if xp > self.s_up else (-1 if xp < self.s_down else 0)

    def f_gas(self, xp: float, branch: int | None = None) -> tuple[float, float]:
        """Spring force ``F_gas(xp)`` [N] and its stiffness ``K(xp) = -dF_gas/dxp`` [N/m]
        (E3.2). ``branch`` None picks the branch of ``xp`` (the C1 law ``G_c``); an int
        freezes it (smooth extension inside one integration segment)."""
        if self.linear:
            return self.T_set - self.K * xp, self.K
        b = self.branch_of(xp) if branch is None else branch
        if b == 0:
            G, KG = self._G(xp), self._K_G(xp)
        else:
            sl, Gs, Ks = self._lim[b]
            G, KG = Gs - Ks * (xp - sl), Ks
        return self.T_set + self.k * (G - self.T_set), self.k * KG

    def gas_potential(self, xp: float) -> float:
        """``int_0^xp F_gas dx`` [J] (analytic; used by the energy invariant of E10.4.5)."""
        if self.linear:
            return self.T_set * xp - 0.5 * self.K * xp * xp
        n, Nu = self.n, self.Nu

        def intG(x):  # int_0^x G for x inside the stroke
            hi = (
                self.p_h0
                * self.Vh0**n
                * ((self.Vh0 + self.Ar * x) ** (1 - n) - self.Vh0 ** (1 - n))
                / (1 - n)
            )
            lo = (
                self.pl0
                * self.Vl0**n
                * ((self.Vl0 - self.Ap * x) ** (1 - n) - self.Vl0 ** (1 - n))
                / (n - 1)
            )
            return Nu * (hi - lo)

        b = self.branch_of(xp)
        if b == 0:
            IG = intG(xp)
        else:
            sl, Gs, Ks = self._lim[b]
            d = xp - sl
            IG = intG(sl) + Gs * d - 0.5 * Ks * d * d
        return self.T_set * xp + self.k * (IG - self.T_set * xp)

    @staticmethod
    def _solve_decreasing(fun, guess: float) -> float:
        """Root of a decreasing function by an expanding bracket + brentq."""
        lo, hi = guess - 1.0, guess + 1.0
        step = 1.0
        while fun(lo) < 0.0:
            step *= 2.0
            lo -= step
        step = 1.0
        while fun(hi) > 0.0:
            step *= 2.0
            hi += step
        return brentq(fun, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=500)

    # ---- heave ---------------------------------------------------------------------------
    def x0(self, t: float) -> float:
        """Heave x0(t) = A sin(omega t + phi) [m] (E4.1)."""
        return self.A * math.sin(self.omega * t + self.phase)

    def x0dot(self, t: float) -> float:
        return self.A * self.omega * math.cos(self.omega * t + self.phase)

    def x0ddot(self, t: float) -> float:
        return -self.A * self.omega**2 * math.sin(self.omega * t + self.phase)

    # ---- valve (E6.1-E6.3) ----------------------------------------------------------------
    def c_v(self, t: float, sched: int | None = None) -> tuple[float, float]:
        """Valve coefficient c_v(t) [N s^2/m^2] and its rate [N s/m^2] (E6.2), on the frozen
        schedule phase ``sched`` (0 before the delay, 1 ramp, 2 closed; None: from t)."""
        if not self.anti_recoil:
            return 0.0, 0.0
        if sched is None:
            sc = (t - self.t_d) / self.t_r
            sched = 0 if sc <= 0.0 else (1 if sc < 1.0 else 2)
        if sched == 0:
            return 0.0, 0.0
        if sched == 2:
            return self.c_res, 0.0
        S, dS = _smoothstep((t - self.t_d) / self.t_r)
        return self.c_res * S, self.c_res * dS / self.t_r

    def valve_gain(self, vsign: int) -> float:
        """F_v = -c_v * gain * xpdot^2 on the frozen velocity branch ``vsign`` (E6.3)."""
        if not self.anti_recoil:
            return 0.0
        if vsign > 0:
            return 1.0
        return -1.0 if self.ars_both else 0.0

    # ---- mud column (base spec §4) and contents pressure (E7.3) -------------------------
    def mud(self, Lm: float, v: float, mud_mode: tuple):
        """(dLm/dt, dv/dt, Ff, Fend, F_w, F_m) of the column in ``mud_mode`` [m/s, m/s^2, N].
        F_w / F_m are all seawater / all mud wall forces (E7.3)."""
        s = self.s
        kind = mud_mode[0]
        if kind == "done":
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        if kind == "interval":
            ff, fw, fm, fend = self._wall_forces(Lm, v, mud_mode[1])
            drive = (s.rho_m - s.rho_w) * s.g * Lm * s.A_col
            mass = (s.rho_w * (s.L - Lm) + s.rho_m * Lm) * s.A_col
            return -v, (drive - fw - fm - fend) / mass, ff, fend, fw, fm
        # Filippov sliding on switch k: blend the two regimes so that dv/dt = 0 (as rm does)
        k = mud_mode[1]
        vc = s.v_switch[k]
        am = rm._mud_accel(s, Lm, vc, k)[0]
        ap = rm._mud_accel(s, Lm, vc, k + 1)[0]
        lam = ap / (ap - am)
        lo, hi = self._wall_forces(Lm, vc, k), self._wall_forces(Lm, vc, k + 1)
        ff, fw, fm, fend = (lam * a + (1.0 - lam) * b for a, b in zip(lo, hi))
        return -vc, 0.0, ff, fend, fw, fm

    def _wall_forces(self, Lm: float, v: float, k: int):
        """(Ff, F_w, F_m, Fend) with the flow regime of velocity interval k (base spec §4,
        the terms and formulas of ``reference_model._mud_forces``, split by fluid and with
        the per-term constants hoisted: this loop is most of the run time)."""
        Lw = self.L - Lm
        av = abs(v)
        ff = fw = fm = 0.0
        for (coef, lam, D_nu, rough, fluid, on_riser), turb in zip(self._terms, self._turbulent[k]):
            if turb:  # Haaland: f = (-1.8 log10(6.9/Re + (eps/3.7)^1.11))^-2
                fv = v * av * (-1.8 * math.log10(6.9 / (av * D_nu) + rough)) ** -2
            else:  # laminar 64/Re, written without 1/Re (v = 0 at the start)
                fv = lam * v
            if fluid:
                force = coef * fv * Lm
                fm += force
            else:
                force = coef * fv * Lw
                fw += force
            if on_riser:
                ff += force
        return ff, fw, fm, self._fend_coef * v * av

    def contents_force(self, Lm: float, v: float, mud_mode: tuple, x: float) -> float:
        """``A_i * dp(x)`` [N]: contents excess pressure times the bore area (E7.3)."""
        if mud_mode[0] == "done" or Lm <= 0.0:
            return 0.0
        s = self.s
        _, a, _, _, fw, fm = self.mud(Lm, v, mud_mode)
        Lw = s.L - Lm
        Pw = s.rho_w * s.A_col * Lw * a + fw
        if x <= Lw:
            ApA = -(x / Lw) * Pw if Lw > 0.0 else 0.0
        else:
            D = (s.rho_m - s.rho_w) * s.g * Lm * s.A_col
            ApA = -Pw + ((x - Lw) / Lm) * (D - s.rho_m * s.A_col * Lm * a - fm)
        return self.A_i * ApA / s.A_col

    def contents_force_rate(self, Lm: float, v: float, mud_mode: tuple, x: float) -> float:
        """d/dt of :meth:`contents_force` [N/s], by a central difference along the column's
        own flow (Lm, v) -> (Lm - v h, v + a h): the column is independent of the riser."""
        key = (Lm, v, mud_mode, x)
        if key == getattr(self, "_rate_key", None):
            return self._rate_val
        dlm, dv = self.mud(Lm, v, mud_mode)[:2]
        h = 1e-4
        val = (
            self.contents_force(Lm + dlm * h, v + dv * h, mud_mode, x)
            - self.contents_force(Lm - dlm * h, v - dv * h, mud_mode, x)
        ) / (2.0 * h)
        self._rate_key, self._rate_val = key, val
        return val

    # ---- E5 connected initial state ---------------------------------------------------------
    def initial_state(self):
        """Connected quasi-static state at the disconnection instant (E5).

        Returns ``(y0, info)`` with y0 = [u1, u2, u3, v1, v2, v3, Lm, vm, E] and info the
        piston displacement ``xp0`` [m], velocity ``xpd0`` [m/s], ``F_T0`` and ``R0`` [N]."""
        Kr = self.Kr
        W1, W2, _ = self.W
        x00, x0d0 = self.x0(0.0), self.x0dot(0.0)
        if self.linear:
            xp0 = -x00 / (1.0 + 2.0 * self.K / Kr)
        else:  # monotone increasing: bracket [-|x0|-1, |x0|+1] holds the root
            h = lambda x: x + x00 - 2.0 * (self.f_gas(x)[0] - self.T_set) / Kr  # noqa: E731
            b = abs(x00) + 1.0
            xp0 = brentq(h, -b, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
        F_T0, K0 = self.f_gas(xp0)
        T1, T2 = F_T0 - W1, F_T0 - W1 - W2
        u3 = self.u_BOP
        u2 = u3 + T2 / Kr
        u1 = u2 + T1 / Kr
        xpd0 = -x0d0 / (1.0 + 2.0 * K0 / Kr)
        Td = -K0 * xpd0
        y0 = np.array([u1, u2, u3, 2.0 * Td / Kr, Td / Kr, 0.0, self.L, 0.0, 0.0])
        # E5: F_T0 = F_gas(xp0) (valve open at t = 0, E6.2), R0 = F_T0 - W_tot
        info = dict(xp0=xp0, xpd0=xpd0, F_T0=F_T0, R0=F_T0 - self.W_tot, x00=x00)
        return y0, info

    def initial_mode(self, y0: np.ndarray) -> _Mode:
        """Integration mode at t = 0: mud at rest (laminar), floor iff F_gas(xp0) < 0,
        valve branch from the sign of the piston velocity, gas-law branch from xp0."""
        xp0 = y0[0] - self.x0(0.0)
        xpd0 = y0[3] - self.x0dot(0.0)
        Fg = self.f_gas(xp0)[0]
        if xpd0 > 0.0:
            vsign = 1
        elif xpd0 < 0.0:
            vsign = -1
        else:  # at rest relative to the cylinder: the sign of the acceleration decides
            vsign = (
                1
                if self.rhs(_Mode(("interval", 0), Fg < 0.0, 1, self.branch_of(xp0), 0))(0.0, y0)[3]
                - self.x0ddot(0.0)
                >= 0.0
                else -1
            )
        sched = (0 if self.t_d > 0.0 else 1) if self.anti_recoil else 0
        return _Mode(("interval", 0), Fg < 0.0, vsign, self.branch_of(xp0), sched)

    # ---- E4.2 equations of motion --------------------------------------------------------------
    def forces(self, mode: _Mode, t: float, y) -> tuple:
        """Everything the RHS needs at (t, y) in ``mode``: returns
        (acc (3,), F_gas, F_v, F_T, K(xp), c_v, dc_v/dt, xp, xpd, mud rates (dLm, dv)).
        The event functions ask for the same point several times: one-entry cache."""
        u1, u2, u3, v1, v2, v3, Lm, vm = y[:8].tolist()
        key = (mode, t, u1, u2, u3, v1, v2, v3, Lm, vm)
        if key == self._cache_key:
            return self._cache_val
        xp = u1 - self.x0(t)
        xpd = v1 - self.x0dot(t)
        Fg, Kx = self.f_gas(xp, mode.branch)
        cv, cvd = self.c_v(t, mode.sched)
        Fv = -cv * self.valve_gain(mode.vsign) * xpd * xpd
        FT = 0.0 if mode.floor else Fg + Fv  # E6.4 floor, frozen per segment
        dlm, dvm, ff, fend, _, _ = self.mud(Lm, vm, mode.mud)
        fm = self.s_f * ff / 3.0
        cd = self.c_drag
        T1 = self.Kr * (u1 - u2)
        T2 = self.Kr * (u2 - u3)
        W1, W2, W3 = self.W
        m1, m2, m3 = self.m
        a1 = (FT - T1 - W1 - cd * v1 * abs(v1) + fm) / m1
        a2 = (T1 - T2 - W2 - cd * v2 * abs(v2) + fm) / m2
        a3 = (T2 - W3 - cd * v3 * abs(v3) + fm + self.s_e * fend) / m3
        val = (a1, a2, a3), Fg, Fv, FT, Kx, cv, cvd, xp, xpd, (dlm, dvm)
        self._cache_key, self._cache_val = key, val
        return val

    def rhs(self, mode: _Mode):
        """f(t, y) of the 9-state system in a frozen mode (E4.2 + base spec §4 + E6.6)."""
        # the same equations as forces(), inlined: this is the integrator's inner loop
        A, om, ph = self.A, self.omega, self.phase
        Kr, cd, s_f, s_e = self.Kr, self.c_drag, self.s_f, self.s_e
        W1, W2, W3 = self.W
        m1, m2, m3 = self.m
        gain = self.valve_gain(mode.vsign)
        floor, branch, sched, mud_mode = mode.floor, mode.branch, mode.sched, mode.mud
        with_mud = mud_mode[0] != "done"

        def f(t, y):
            u1, u2, u3, v1, v2, v3, Lm, vm, _ = y.tolist()
            arg = om * t + ph
            xp = u1 - A * math.sin(arg)
            xpd = v1 - A * om * math.cos(arg)
            Fg = self.f_gas(xp, branch)[0]
            FT = 0.0 if floor else Fg - (self.c_v(t, sched)[0] * gain * xpd * xpd if gain else 0.0)
            if with_mud:
                dlm, dvm, ff, fend, _, _ = self.mud(Lm, vm, mud_mode)
            else:
                dlm = dvm = ff = fend = 0.0
            fm = s_f * ff / 3.0
            T1 = Kr * (u1 - u2)
            T2 = Kr * (u2 - u3)
            return np.array(
                [
                    v1,
                    v2,
                    v3,
                    (FT - T1 - W1 - cd * v1 * abs(v1) + fm) / m1,
                    (T1 - T2 - W2 - cd * v2 * abs(v2) + fm) / m2,
                    (T2 - W3 - cd * v3 * abs(v3) + fm + s_e * fend) / m3,
                    dlm,
                    dvm,
                    (Fg - FT) * xpd,
                ]
            )

        return f

    def tension_force_rate(self, mode: _Mode, t: float, y) -> float:
        """d/dt (F_gas + F_v) [N/s] (E11): -K xpd - dc_v xpd|xpd| - 2 c_v |xpd| xpdd."""
        (a1, _, _), _, _, _, Kx, cv, cvd, _, xpd, _ = self.forces(mode, t, y)
        gain = self.valve_gain(mode.vsign)
        xpdd = a1 - self.x0ddot(t)
        return -Kx * xpd - gain * (cvd * xpd * xpd + 2.0 * cv * xpd * xpdd)

    def mud_state(self, t: float, y, mode: _Mode) -> tuple:
        """(Lm, v, mud mode) of the column at t: from the riser state, or from the separate
        column solution when the column does not act on the riser (see ``solve_column``)."""
        if self.column is None:
            return y[6], y[7], mode.mud
        ends = self._column_ends
        i = min(int(np.searchsorted(ends, t, side="left")), len(ends) - 1)
        t0, t1, dense, mud_mode = self.column[i]
        Lm, v = dense(t)
        return Lm, v, mud_mode

    def solve_column(self, t_end: float, rtol: float, atol: float) -> None:
        """Integrate the mud column alone on [0, t_end] (base spec §4 with the base oracle's
        piecewise machinery). Used when both mud signs are 0: the column then acts on the
        effective tension (E7.3) only, and the riser RHS can skip it (half the cost)."""
        s = self.s

        def rhs_factory(mode):
            def f(t, y):
                dlm, dv, _, _ = rm._mud_rates(s, y[0], y[1], mode)
                return np.array([dlm, dv])

            return f

        segs, _, _, status = rm._integrate_pieces(
            rhs_factory,
            lambda mode: (rm._mud_events(s, mode, 0, 1), []),
            lambda tag, y: rm._next_mud_mode(s, tag, y[0]),
            [s.L, 0.0],
            t_end,
            ("interval", 0),
            1,
            rtol,
            atol,
        )
        if status != "ok":
            raise RuntimeError(f"mud column: {status}")
        self.column = segs
        self._column_ends = np.array([seg[1] for seg in segs])

    def effective_tension(self, t: float, y, mode: _Mode, j: int) -> float:
        """T_eff,j = Tj - A_i dp(x_j) [N] (E7.2), j = 0 (top spring) or 1 (bottom)."""
        Lm, v, mud_mode = self.mud_state(t, y, mode)
        return self.Kr * (y[j] - y[j + 1]) - self.contents_force(Lm, v, mud_mode, self.x_ref[j])

    def effective_tension_rate(self, t: float, y, mode: _Mode, j: int) -> float:
        """d T_eff,j / dt [N/s] (E11: dTj/dt = Kr (u_j' - u_j+1'))."""
        Lm, v, mud_mode = self.mud_state(t, y, mode)
        return self.Kr * (y[3 + j] - y[4 + j]) - self.contents_force_rate(
            Lm, v, mud_mode, self.x_ref[j]
        )


# --------------------------------------------------------------------------------------
# Piecewise integration with compound modes
# --------------------------------------------------------------------------------------
def _events(mdl: ForceBalanceModel, mode: _Mode, locate_force_extremes: bool = True):
    """(terminal [(fun, direction, tag)], passive [(fun, direction, name)]) of one mode.
    ``locate_force_extremes`` False drops the events of the u3-velocity, tensioner-force and
    effective-tension extremes (then taken at the steps only): a speed knob for stiff
    diagnostics whose high-frequency ringing puts thousands of roots there."""
    term = [(fun, d, ("mud",) + tag) for fun, d, tag in rm._mud_events(mdl.s, mode.mud, 6, 7)]

    def xpd(t, y):
        return y[3] - mdl.x0dot(t)

    def xp(t, y):
        return y[0] - mdl.x0(t)

    def gsum(t, y):  # unfloored tensioner force F_gas + F_v (no mud needed)
        xpd_ = y[3] - mdl.x0dot(t)
        return (
            mdl.f_gas(y[0] - mdl.x0(t), mode.branch)[0]
            - mdl.c_v(t, mode.sched)[0] * mdl.valve_gain(mode.vsign) * xpd_ * xpd_
        )

    term.append((gsum, 1.0 if mode.floor else -1.0, ("floor",)))
    if mdl.anti_recoil:
        term.append((xpd, -float(mode.vsign), ("vsign",)))
        if mode.sched == 0:
            term.append((lambda t, y: t - mdl.t_d, 1.0, ("sched",)))
        elif mode.sched == 1:
            term.append((lambda t, y: t - (mdl.t_d + mdl.t_r), 1.0, ("sched",)))
    up = lambda t, y: xp(t, y) - mdl.s_up  # noqa: E731
    down = lambda t, y: xp(t, y) - mdl.s_down  # noqa: E731
    passive = []
    if mdl.linear:  # stroke limits are flags only (E4.4): passive crossings
        passive += [(up, 0.0, "stroke"), (down, 0.0, "stroke")]
    else:  # the continued law changes branch there (E3.2): restart
        if mode.branch == 0:
            term += [(up, 1.0, ("branch", 1)), (down, -1.0, ("branch", -1))]
        elif mode.branch == 1:
            term.append((up, -1.0, ("branch", 0)))
        else:
            term.append((down, 1.0, ("branch", 0)))
    c0 = mdl.u_BOP
    passive += [
        (lambda t, y: y[5], -1.0, "c_max"),  # dc/dt = 0, turning down (E8 t_fall)
        (lambda t, y: y[5], 1.0, "c_min"),
        (lambda t, y: y[2] - c0, -1.0, "c_zero"),  # re-contact (E8)
    ]
    if locate_force_extremes:
        passive += [
            (lambda t, y: mdl.forces(mode, t, y)[0][2], 0.0, "v3_ext"),
            (lambda t, y: mdl.tension_force_rate(mode, t, y), 0.0, "g_ext"),
            (lambda t, y: mdl.effective_tension_rate(t, y, mode, 0), 0.0, "te0_ext"),
            (lambda t, y: mdl.effective_tension_rate(t, y, mode, 1), 0.0, "te1_ext"),
        ]
    if not mdl.anti_recoil:
        passive.append((xpd, 0.0, "xp_ext"))  # with ARS the terminal "vsign" event does it
    return term, passive


def _next_mode(mdl: ForceBalanceModel, mode: _Mode, tags: list, y: np.ndarray):
    """Mode after the terminal events ``tags`` (physics of the crossing, not the sign at the
    located point) and the state to restart from."""
    y = y.copy()
    mud, floor, vsign, branch, sched = mode
    for tag in tags:
        if tag[0] == "mud":  # the base oracle's regime logic (incl. Filippov sliding)
            mud, v_snap = rm._next_mud_mode(mdl.s, tag[1:], y[6])
            if v_snap is not None:
                y[7] = v_snap
        elif tag[0] == "floor":
            floor = not floor
        elif tag[0] == "vsign":
            vsign = -vsign
        elif tag[0] == "sched":
            sched += 1
        elif tag[0] == "branch":
            branch = tag[1]
    return _Mode(mud, floor, vsign, branch, sched), y


def _integrate(mdl: ForceBalanceModel, y0, mode0, t_end, rtol, atol, locate=True, max_pieces=20000):
    """Integrate 0..t_end, restarting at terminal events. Returns (segments, records) with
    segments [(t0, t1, OdeSolution, mode)] and records [(name, t, y, mode)] of every event
    (passive ones by name, terminal ones by their tag's first word)."""
    t, y, mode = 0.0, np.asarray(y0, float), mode0
    segments, records = [], []
    for _ in range(max_pieces):
        term, passive = _events(mdl, mode, locate)
        evs = []
        for fun, direction, _ in term:
            fun.terminal, fun.direction = True, direction
            evs.append(fun)
        for fun, direction, _ in passive:
            ev = (lambda fun: lambda t, y: fun(t, y))(fun)  # own object: own attributes  # noqa: B023
            ev.terminal, ev.direction = False, direction
            evs.append(ev)
        sol = solve_ivp(
            mdl.rhs(mode),
            (t, t_end),
            y,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            dense_output=True,
            events=evs,
        )
        if sol.status == -1:
            raise RuntimeError(f"integration failed at t = {t}: {sol.message}")
        t_new = float(sol.t[-1])
        segments.append((t, t_new, sol.sol, mode))
        nterm = len(term)
        for j, ev in enumerate(evs):  # noqa: B007
            name = passive[j - nterm][2] if j >= nterm else term[j][2][0]
            for te, ye in zip(sol.t_events[j], sol.y_events[j]):
                records.append((name, float(te), np.array(ye), mode))
        if sol.status == 0:
            return segments, records
        hit = [
            term[j][2]
            for j in range(nterm)
            if sol.t_events[j].size and sol.t_events[j][-1] == t_new
        ]
        mode, y = _next_mode(mdl, mode, hit, np.array(sol.y[:, -1]))
        t = t_new
        if t >= t_end:
            return segments, records
    raise RuntimeError("too many mode switches")


class _Solution:
    """Dense output over the segments: ``sol(t)`` -> state (9,) and ``mode_at(t)``."""

    def __init__(self, segments):
        self.segments = segments
        self._ends = np.array([seg[1] for seg in segments])

    def _index(self, t):
        return min(int(np.searchsorted(self._ends, t, side="left")), len(self.segments) - 1)

    def __call__(self, t):
        tt = np.atleast_1d(np.asarray(t, float))
        out = np.empty((9, tt.size))
        idx = np.minimum(np.searchsorted(self._ends, tt, side="left"), len(self.segments) - 1)
        for i in np.unique(idx):
            sel = idx == i
            out[:, sel] = self.segments[i][2](tt[sel])
        return out[:, 0] if np.ndim(t) == 0 else out

    def mode_at(self, t):
        return self.segments[self._index(t)][3]


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------
def reference_force_balance(
    params=None,
    *,
    phase_deg=0.0,
    water_depth=None,
    heave_amplitude=None,
    heave_frequency=None,
    dat_stiffness_factor=1.0,
    riser_outer_diameter=None,
    riser_wall_thickness=None,
    top_tension_ratio=1.0,
    mud_density=None,
    ars_delay=0.0,
    ars_ramp_time=1.0,
    ars_orifice_diameter=0.0762,
    duration=30.0,
    dat_model="linear",
    drag=True,
    mud_friction="printed",
    mud_friction_sign=-1.0,
    frontal_force_sign=-1.0,
    inertia="dry",
    stroke_limits=(-8.0, 8.0),
    tension_basis="rp16q",
    tensioner_stiffness=None,
    dynamic_tension_limit=None,
    anti_recoil=False,
    ars_direction="up",
    clearance_margin=1.0,
    tensioner_force_limit=0.0,
    effective_tension_limit=0.0,
    lmrp_velocity_limit=5.0,
    rtol=1e-9,
    atol=None,
    locate_force_extremes=True,
) -> dict:
    """Integrate one sample of the force-balance recoil model (E1-E8) and evaluate E9.4.

    Parameters
    ----------
    params : None, dict or object
        Parameter values with the ``RecoilParameters`` field names (E9.3 included); a dict
        overrides :data:`ENG_TABLE`; None is :data:`ENG_TABLE`.
    phase_deg, water_depth, heave_amplitude, heave_frequency, dat_stiffness_factor,
    riser_outer_diameter, riser_wall_thickness
        The seven base study factors (base spec §7) [deg, m, m, rad/s, -, m, m]; None takes
        the parameter value (wall thickness: (Dro - Dri)/2).
    top_tension_ratio, mud_density, ars_delay, ars_ramp_time, ars_orifice_diameter
        The E9.1 factors [-, kg/m^3 (None: parameter), s, s, m].
    duration : float
        Simulated time T [s].
    dat_model, drag, mud_friction, mud_friction_sign, frontal_force_sign
        As in the base spec (§3-§5).
    inertia, stroke_limits, tension_basis, tensioner_stiffness, dynamic_tension_limit,
    anti_recoil, ars_direction, clearance_margin, tensioner_force_limit,
    effective_tension_limit, lmrp_velocity_limit
        The E9.2 keywords at their force-balance defaults ([m], [N/m], [N], [N], [N], [m/s]).
    rtol, atol : float
        DOP853 tolerances; ``atol`` None is 1e-11 on the riser and mud states and 1e-3 J on
        the absorbed energy.
    locate_force_extremes : bool
        False takes the extremes of the LMRP velocity, tensioner force and effective
        tension at the integrator's steps only (no events); for stiff diagnostics.

    Returns
    -------
    dict
        Every E9.4 output of the force-balance formulation (SI units), the base spec §6
        clearance outputs, ``natural_periods`` [s] and diagnostics: ``model``
        (:class:`ForceBalanceModel`), ``solution`` (dense output of the 9 states),
        ``floor_time`` (total time with the floor active [s]). With both mud signs 0 the
        column is integrated on its own (``model.column``) and the solution's Lm, vm
        entries stay at their initial values.
    """
    mdl = ForceBalanceModel(
        params,
        phase_deg=phase_deg,
        water_depth=water_depth,
        heave_amplitude=heave_amplitude,
        heave_frequency=heave_frequency,
        dat_stiffness_factor=dat_stiffness_factor,
        riser_outer_diameter=riser_outer_diameter,
        riser_wall_thickness=riser_wall_thickness,
        top_tension_ratio=top_tension_ratio,
        mud_density=mud_density,
        ars_delay=ars_delay,
        ars_ramp_time=ars_ramp_time,
        ars_orifice_diameter=ars_orifice_diameter,
        dat_model=dat_model,
        drag=drag,
        mud_friction=mud_friction,
        mud_friction_sign=mud_friction_sign,
        frontal_force_sign=frontal_force_sign,
        inertia=inertia,
        stroke_limits=stroke_limits,
        tension_basis=tension_basis,
        tensioner_stiffness=tensioner_stiffness,
        dynamic_tension_limit=dynamic_tension_limit,
        anti_recoil=anti_recoil,
        ars_direction=ars_direction,
    )
    T = float(duration)
    if atol is None:
        atol = np.array([1e-11] * 8 + [1e-3])
    y0, info = mdl.initial_state()
    mode0 = mdl.initial_mode(y0)
    if not mdl.mud_on_riser:  # column on its own; the riser carries a frozen copy
        mdl.solve_column(T, rtol, 1e-11)
        mode0 = mode0._replace(mud=("done",))
    segments, records = _integrate(mdl, y0, mode0, T, rtol, atol, locate_force_extremes)
    sol = _Solution(segments)
    nan = math.nan

    # candidate points: both ends of every segment (its own mode), then event records
    # (the steps themselves too: harmless, and the only candidates of the extremes whose
    # events are off with locate_force_extremes=False)
    bounds = []
    for t0, t1, dense, mode in segments:  # noqa: B007
        ys = dense(dense.ts)
        bounds += [(float(t), ys[:, i], mode) for i, t in enumerate(dense.ts)]

    def cands(*names):
        return bounds + [(t, y, m) for nm, t, y, m in records if nm in names]

    def extreme(points, value, largest):
        vals = [(value(t, y, m), t) for t, y, m in points]
        v, t = (max if largest else min)(vals, key=lambda p: p[0])
        return float(v), float(t)

    c = lambda t, y, m: y[2] - mdl.u_BOP  # noqa: E731  clearance, E4.5
    xp = lambda t, y, m: y[0] - mdl.x0(t)  # noqa: E731
    out = {}

    # ---- clearance (base spec §6, E8) ----------------------------------------------------
    y_end = sol(T)
    final_c = float(y_end[2] - mdl.u_BOP)
    cmax, t_cmax = extreme(cands("c_max"), c, True)
    falls = [t for nm, t, y, m in records if nm == "c_max"]
    if info["R0"] <= 0.0:
        falls.append(0.0)  # no lift-off: dc/dt < 0 right after t = 0
    t_fall = min(falls) if falls else nan
    if falls:
        pts = [p for p in cands("c_min") if p[0] >= t_fall]
        pts.append((t_fall, sol(t_fall), sol.mode_at(t_fall)))
        cmin, t_cmin = extreme(pts, c, False)
    else:
        cmin, t_cmin = final_c, T
    t_rc, v_rc = nan, nan
    if falls:
        if c(t_fall, sol(t_fall), None) <= 0.0:
            t_rc = t_fall
        else:
            zs = [t for nm, t, y, m in records if nm == "c_zero" and t >= t_fall]
            t_rc = min(zs) if zs else nan
        if not math.isnan(t_rc):
            v_rc = 0.0 - float(sol(t_rc)[5])  # (0.0 - : no signed zero)
    out.update(
        max_clearance=cmax,
        time_of_max_clearance=t_cmax,
        min_clearance=cmin,
        time_of_min_clearance=t_cmin,
        final_clearance=final_c,
        time_of_first_fall=t_fall,
        time_of_recontact=t_rc,
        recontact_speed=v_rc,
    )

    # ---- piston (E9.4, E4.4) ---------------------------------------------------------------
    xnames = ("xp_ext", "vsign")
    xpmax, t_xpmax = extreme(cands(*xnames), xp, True)
    xpmin, t_xpmin = extreme(cands(*xnames), xp, False)
    xp0 = info["xp0"]
    if xp0 >= mdl.s_up or xp0 <= mdl.s_down:
        t_so = 0.0
    else:
        hits = [t for nm, t, y, m in records if nm in ("stroke", "branch")]
        t_so = min(hits) if hits else nan
    stroke_out = not math.isnan(t_so)
    so_speed = float(abs(sol(t_so)[3] - mdl.x0dot(t_so))) if stroke_out else nan
    out.update(
        highest_piston_displacement=xpmax,
        time_of_highest_piston_displacement=t_xpmax,
        lowest_piston_displacement=xpmin,
        time_of_lowest_piston_displacement=t_xpmin,
        initial_piston_displacement=xp0,
        stroke_out=stroke_out,
        time_of_stroke_out=t_so,
        stroke_out_speed=so_speed,
    )

    # ---- LMRP velocity --------------------------------------------------------------------
    v3max, t_v3max = extreme(cands("v3_ext"), lambda t, y, m: y[5], True)
    out.update(max_lmrp_up_velocity=v3max, time_of_max_lmrp_up_velocity=t_v3max)

    # ---- tensioner force (E8 max_tension, min_tension) -----------------------------------
    def ft(t, y, m):
        return mdl.forces(m, t, y)[3]

    def gsum(t, y, m):
        r = mdl.forces(m, t, y)
        return r[1] + r[2]

    ftmax, t_ftmax = extreme(cands("g_ext"), ft, True)
    gmin, t_gmin = extreme(cands("g_ext"), gsum, False)
    out.update(
        max_tensioner_force=ftmax,
        time_of_max_tensioner_force=t_ftmax,
        min_tensioner_force=gmin,
        time_of_min_tensioner_force=t_gmin,
    )

    # ---- effective tension (E7) -------------------------------------------------------------
    best = None
    for j in (0, 1):
        vals = [(mdl.effective_tension(t, y, m, j), t) for t, y, m in cands(f"te{j}_ext")]
        if mdl.column is not None:  # the contents term jumps at the column's regime switches
            for t0, t1, dense, mud_mode in mdl.column:
                for tb in (t0, t1):
                    y = sol(tb)
                    vals.append(
                        (
                            mdl.Kr * (y[j] - y[j + 1])
                            - mdl.contents_force(*dense(tb), mud_mode, mdl.x_ref[j]),
                            tb,
                        )
                    )
        v, t = min(vals, key=lambda p: p[0])
        if best is None or v < best[0]:
            best = (v, t, mdl.x_ref[j])
    conn = info["F_T0"] - mdl.wL - mdl.mud_term  # E7.4
    out.update(
        min_effective_tension=best[0],
        time_of_min_effective_tension=best[1],
        depth_of_min_effective_tension=best[2],
        connected_effective_tension=conn,
    )

    # ---- settings, statics, valve (E2, E3, E5, E6) ------------------------------------------
    out.update(
        top_tension=mdl.T_set,
        reference_top_tension=mdl.T_ref,
        dynamic_tension_limit=mdl.DTL,
        overpull=mdl.R,
        release_force=info["R0"],
        lift_off=info["R0"] > 0.0,
        equilibrium_piston_displacement=mdl.xp_eq,
        equilibrium_clearance=mdl.c_eq,
        ars_coefficient=mdl.c_res,
        ars_energy=float(y_end[8]),
        static_elongation=-mdl.u_BOP,
        tensioner_stiffness=mdl.K,
        natural_periods=mdl.natural_periods,
        rod_end_precharge=mdl.p_h0,
        floor_time=sum(t1 - t0 for t0, t1, _, m in segments if m.floor),
    )

    # ---- checks (E8) --------------------------------------------------------------------------
    checks = {
        "clearance": (cmin, clearance_margin, cmin - clearance_margin),
        "stroke_up": (xpmax, mdl.s_up, mdl.s_up - xpmax),
        "stroke_down": (xpmin, mdl.s_down, xpmin - mdl.s_down),
        "max_tension": (ftmax, mdl.DTL, mdl.DTL - ftmax),
        "min_tension": (gmin, tensioner_force_limit, gmin - tensioner_force_limit),
        "effective_tension": (best[0], effective_tension_limit, best[0] - effective_tension_limit),
        "connected_tension": (conn, effective_tension_limit, conn - effective_tension_limit),
        "lmrp_velocity": (v3max, lmrp_velocity_limit, lmrp_velocity_limit - v3max),
    }
    failed = []
    for k in CHECKS:
        _, limit, margin = checks[k]
        out[f"limit_{k}"] = float(limit)
        out[f"margin_{k}"] = float(margin)
        out[f"pass_{k}"] = bool(margin >= 0.0)
        if margin < 0.0:
            failed.append(k)
    out.update(
        safe=not failed,
        failed_checks=",".join(failed),
        status="ok",
        model=mdl,
        solution=sol,
        n_segments=len(segments),
    )
    return out


# --------------------------------------------------------------------------------------
# Closed-form oracles (E10.4)
# --------------------------------------------------------------------------------------
def rigid_riser_limit(model: ForceBalanceModel, t=None, stroke: float | None = None) -> dict:
    """Rigid-riser 1-DOF limit (E10.4 oracle 4): no heave, mud or drag, Kr -> infinity,
    linear law. ``c(t) = (R/K)(1 - cos(w t))`` with ``w = sqrt(K/sum m)``.

    Returns ``omega`` [rad/s], ``max_clearance`` = 2R/K [m] at ``time_of_max`` = pi/w [s],
    ``clearance`` c(t) [m] if ``t`` is given, and, with ``stroke`` [m],
    ``time_of_stroke_out`` = arccos(1 - stroke K/R)/w [s] and ``stroke_out_speed``
    = (R/K) w sin(w t_so) [m/s]."""
    R, K = model.R, model.K
    w = math.sqrt(K / sum(model.m))
    out = dict(omega=w, max_clearance=2.0 * R / K, time_of_max=math.pi / w)
    if t is not None:
        out["clearance"] = (R / K) * (1.0 - np.cos(w * np.asarray(t, float)))
    if stroke is not None:
        t_so = math.acos(1.0 - stroke * K / R) / w
        out.update(time_of_stroke_out=t_so, stroke_out_speed=(R / K) * w * math.sin(w * t_so))
    return out


def modal_exact_force_balance(model: ForceBalanceModel, t) -> np.ndarray:
    """Exact states u(t) (3, len(t)) [m] of the linear, undamped, mud-free force balance with
    heave and the floor inactive (E10.4 oracle 3):
    ``M u'' + K u = f0 + e1 K A sin(omega t + phi)``, f0 = [T_set - W1, -W2, -W3], started
    from the connected state of E5. Modal coordinates q = Phi^T M (u - K^-1 f0) obey
    ``q'' + W^2 q = p sin(omega t + phi)`` with p = Phi[0] K A: particular harmonic part plus
    the homogeneous part fitted to q(0), q'(0) (off resonance)."""
    t = np.asarray(t, float)
    Kmat, M = model.stiffness_matrix, np.diag(model.m)
    W1, W2, W3 = model.W
    f0 = np.array([model.T_set - W1, -W2, -W3])
    u_eq = np.linalg.solve(Kmat, f0)
    lam, phi = scipy.linalg.eigh(Kmat, M)
    W = np.sqrt(lam)
    y0, _ = model.initial_state()
    q0 = phi.T @ M @ (y0[:3] - u_eq)
    qd0 = phi.T @ M @ y0[3:6]
    p = phi[0, :] * model.K * model.A
    om, ph = model.omega, model.phase
    P = p / (W**2 - om**2)
    a = q0 - P * math.sin(ph)
    b = (qd0 - P * om * math.cos(ph)) / W
    tt = t[..., None]
    q = P * np.sin(om * tt + ph) + a * np.cos(W * tt) + b * np.sin(W * tt)
    return (u_eq + q @ phi.T).T


def ars_terminal_velocity(t, force: float, c_v: float, mass: float, v0: float = 0.0):
    """1-DOF ``m v' = F - c_v v|v|`` from v(0) = v0 >= 0 (E10.4 oracle 6) [m/s].

    ``v_t = sqrt(F/c_v)``; below v_t: ``v = v_t tanh(t/tau + atanh(v0/v_t))``, above it:
    ``v = v_t coth(t/tau + acoth(v0/v_t))``, with ``tau = m/sqrt(F c_v)`` [s]."""
    t = np.asarray(t, float)
    vt = math.sqrt(force / c_v)
    tau = mass / math.sqrt(force * c_v)
    r = v0 / vt
    if r < 1.0:
        return vt * np.tanh(t / tau + math.atanh(r))
    if r == 1.0:
        return np.full_like(t, vt)
    return vt / np.tanh(t / tau + math.atanh(1.0 / r))
