"""Independent reference implementation of the rig step (test oracle, R1-R4 of the rig spec).

Written from ``/work/shared/model-spec-rig.md`` (R1-R10) on top of the force-balance oracle
``engineering_reference`` (E1-E11), itself written from ``model-spec-engineering.md`` and the
base spec. It shares no code with the product (``recoil_uq``) and imports nothing from it. It
reuses from ``engineering_reference`` the derived quantities of one sample
(:class:`engineering_reference.ForceBalanceModel`: weights, tension basis, gas law, inertia,
statics, orifice coefficient, mud column and its wall forces) and the base oracle's mud-regime
machinery; the rig physics (pre-release phase, trigger, schedule from ``t_c``, end states,
lock band, units lost, windows, checks, settled state) is written here.

Public functions
----------------
``reference_rig``         one sample: scipy ``solve_ivp(DOP853)`` segment-wise with terminal
                          events and restarts (R10.1); every output of R9 that the reference
                          can define, the E9.4 outputs, the chosen check table, and the
                          reference's own names (``t_trigger``, ``t_closure``, ``t_isolation``,
                          ``xp_isolation``, ``t_lock``, ``xp_lock``, ``xp_lock_last``) plus
                          diagnostics (``solution``, ``model``, ``locks``, ``slips``, the
                          tangency flags of R10.3).
``rig_model``             the :class:`RigModel` of one sample without integrating it.
``RigModel``              the derived rig quantities (R1-R3) and the equations of one sample.
``tension_setting``       the precondition check of R2.2 (value, governing limit, margin).
``settled_soft``          the analytic soft hang-off (R4.2: ``"none"``/``"isolate"``/open
                          valve) with the harmonic-balance amplitude by bisection.
``settled_lock``          the analytic hard hang-off of a locked riser (R4.2).
``locked_modal_exact``    exact modal solution of the locked riser (blocks 2-3 with the
                          prescribed top motion, no drag, no mud; R8.4 oracle D).
``RIG_TABLE``, ``RIG_CHECKS``, ``ENGINEERING_CHECKS``, ``MODE_NAMES``.

Numerics (R10.1)
----------------
DOP853, rtol 1e-9, atol 1e-9 on the riser and mud states (1e-3 J on the absorbed energy, which
feeds nothing back), ``max_step`` 0.02 s. Time events (``t = 0``, ``t_c``, ``t_c + t_r``, the
end state at ``max(t_e, 0)``, ``T_r``) end a segment exactly (its ``t_span`` ends there).
State events (trigger, floor, valve branch, gas-law branch, mud regime, engagement, band
edges, relock, first stroke-limit arrival) are terminal ``solve_ivp`` events, located on the
dense output; the integration restarts from the located state. Coincident events at one
instant are processed in the order of R3.4 (release, trigger, closure start, isolate/arm,
then state events). Metrics are taken on a 2 ms grid of the piecewise dense output (plus
both sides of every segment boundary), extremes refined by a bounded search within their
segment, crossings by brentq.

Readings where the spec leaves a choice (each also named in the test module)
---------------------------------------------------------------------------
1. ``"velocity"`` trigger with ``ẋp(0) ≥ v_trig`` already: ``t_v = 0``, as R3.1 says for
   ``"stroke"`` (the trigger is armed at ``t = 0``, and the event is "evaluated once" at the
   restart instant, R3.4).
2. ``lock_slips`` counts every entry into SLIP_UP/SLIP_DOWN (from LOCKED at a band edge, and
   an engagement or relock whose ``R_L`` is already outside the band) over ``[0, t_w]``.
3. ``ars_energy`` keeps E6.6's integrand ``(φ·F_gas − F_T)·ẋp`` in every mode (0 while
   LOCKED, where ``ẋp ≡ 0``; the relief's work while slipping) and E's window
   ``[0, duration]`` (R1.5); the pre-release interval is not counted (R3.1: "all other
   metrics start at t = 0"). R8.2's "ARS energy" of the lock rows is the energy over the
   result window: output here as ``ars_energy_rig`` (``lock d=+2``: 9.804 MJ over
   ``[0, 2.74 s]``, 16.838 MJ over ``[0, 30 s]``; equal where ``t_w = duration``).
4. Tensioner-force outputs of E (``max/min_tensioner_force``) include the pre-release
   interval like the rig's (R10.2: "their time_of_... outputs may be negative"); every other
   E output starts at ``t = 0``.
5. ``recoil_window=None`` is ``min(30 s, duration)`` (R9 says 30 s and ``T_r ≤ duration``).
6. APV isolation with ``x_i`` beyond the stroke limits: the isolated law is made force
   continuous with its own continued value at ``x_i`` (``G_iso,c(x_i)`` in place of
   ``G(x_i)``; identical inside the limits). The clamp ``x_ic`` uses ``stroke_limits`` (the
   cylinder), not the telescopic joint.
7. ``time_of_lock`` is the first engagement in the run (it can only precede ``t_arr``);
   the settled state is ``"lock"`` only for an engagement within ``[0, T_r]``.
8. Settled state with ``"isolate"`` and no isolation by ``T_r``, or ``"lock"`` not engaged by
   ``T_r``: the damper state (``settled_end_state`` ``"none"``), ``end_state_reached``
   False; a trigger that never fired gives the open-valve state (``c_eq = 0``). Notes:
   "stroke limit reached before the end state", "lock slipping at the end of the recoil
   window", "lock not engaged in the recoil window", "isolation after the recoil window",
   "trigger never fired".
9. A relock is armed 1 µs after each slip starts (``ẋp`` leaves 0 quadratically there): this
   keeps a root at the restart instant from counting as a relock; a physical relock that
   soon would be the tangency R10.3 excludes.
10. The default ``dtl_per_unit`` is 750 kips exactly (3 336 166.2 N): R8.1's DTL 20.016997 MN
    and ``F_hi`` 19.016147 MN are printed with it (R1.1's 3.336166e6 N gives 20.016996 and
    19.016146 MN).
11. R10.3's exclusions are reported as ``tangency`` flags: an arrival tangency is a local
    extremum of ``xp`` within 1 mm of a limit up to the first one after ``t_arr`` (plus an
    arrival within 0.05 s of ``T_r``); an engagement tangency a local extremum of ``ẋp``
    within 2 mm/s of 0 while armed, or a top within 1 mm of ``xp(0)``; a band tangency an
    extremum of ``R_L`` within 5 kN of an edge while LOCKED, or of ``ẋp`` within 2 mm/s of 0
    while slipping.

Outputs the spec does not name, kept for the tests: ``value_of_<k>`` (the value of check k),
``ars_energy_rig``, ``highest_piston_displacement_rig`` (max ``xp`` over ``[0, t_w]``,
R8.2's first column), ``time_of_first_up_arrival`` (``t_up``), ``settled_natural_period``,
``settled_periods``, ``check_tables`` (both tables), ``K_iso``, ``ars_opening``.

All quantities SI.
"""

from __future__ import annotations

import math
from collections import namedtuple
from types import SimpleNamespace

import engineering_reference as er
import numpy as np
import reference_model as rm
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

__all__ = [
    "RIG_TABLE",
    "RIG_CHECKS",
    "ENGINEERING_CHECKS",
    "MODE_NAMES",
    "RigModel",
    "reference_rig",
    "rig_model",
    "tension_setting",
    "settled_soft",
    "settled_lock",
    "locked_modal_exact",
]

KIPS = 4448.2216152605  # N per kip (R1.1: 750 kips per unit)

#: The rig fields of R1.1 with their defaults.
RIG_FIELDS = dict(
    dtl_per_unit=750.0 * KIPS,
    setting_dtl_fraction=0.90,
    accumulator_gas_volume=2.0,
    lock_relief_fraction=0.95,
    lock_floor_force=0.0,
    max_arm_time=5.0,
    full_bore_diameter=0.1524,
)
#: Table 1, the E9.3 fields and the rig fields of R1.1.
RIG_TABLE = SimpleNamespace(**vars(er.ENG_TABLE), **RIG_FIELDS)

#: R4.3's table (order = order in ``failed_checks``).
RIG_CHECKS = (
    "tension_setting",
    "clearance",
    "top_out",
    "stroke_down",
    "max_unit_tension",
    "min_tension",
    "effective_tension",
    "connected_tension",
    "lmrp_velocity",
    "settled_stroke",
    "settled_clearance",
    "settled_lock",
)
#: E8's table, evaluated with ``criteria="engineering"`` (R1.5).
ENGINEERING_CHECKS = er.CHECKS

FREE, FREE_ISO, LOCKED, SLIP_UP, SLIP_DOWN = range(5)  # R9 tensioner_mode codes
MODE_NAMES = ("FREE", "FREE_ISO", "LOCKED", "SLIP_UP", "SLIP_DOWN")

#: Frozen discrete state of one segment.
#: pre: t < 0, block 3 clamped (R3.1); mud: mud regime (base oracle); tmode: R9 code;
#: floor/vsign: cavitation floor and valve branch (E6); sched: 0 open, 1 ramp, 2 closed;
#: branch: gas-law branch (nonlinear, E3.2); armed: lock armed; arrived: t >= t_arr;
#: x_L: lock stroke (LOCKED); grace: relock not armed yet (reading 9).
Mode = namedtuple("Mode", "pre mud tmode floor vsign sched branch armed arrived x_L grace")

_GRACE = 1e-6  # s, reading 9
_CHOICES = dict(
    ars_trigger=("eds", "velocity", "stroke"),
    ars_end_state=("none", "isolate", "lock"),
    criteria=("rig", "engineering"),
)


def _split_params(params):
    """(engineering overrides, rig field values) from ``params`` (dict, object or None)."""
    rig = dict(RIG_FIELDS)
    if params is None:
        return None, SimpleNamespace(**rig)
    if isinstance(params, dict):
        eng = {k: v for k, v in params.items() if k not in rig}
        rig.update({k: float(v) for k, v in params.items() if k in rig})
        return eng or None, SimpleNamespace(**rig)
    rig.update({k: float(getattr(params, k)) for k in rig if hasattr(params, k)})
    return params, SimpleNamespace(**rig)


class RigModel:
    """Derived quantities and equations of one rig-step sample (R1-R3 on E2-E7).

    ``fb`` is the force-balance model of the sample (:class:`ForceBalanceModel`); the rig
    attributes carry the spec symbols: ``T_min``, ``DTL``, ``unit_dtl``, ``F_lo``, ``F_hi``,
    ``R_after`` (R') [N]; ``phi`` (N_act/N_u); ``x_up``, ``x_down`` (governing limits) [m];
    ``K_iso``, ``K_rod``, ``K_rear`` [N/m]; ``t_c``, ``t_e`` [s] once known.
    """

    def __init__(self, params=None, *, factors: dict, options: dict):
        o = SimpleNamespace(**options)
        for key, allowed in _CHOICES.items():
            if getattr(o, key) not in allowed:
                raise ValueError(f"{key} must be one of {allowed}, got {getattr(o, key)!r}")
        eng_params, self.rig = _split_params(params)
        delay = float(factors.get("ars_delay", 0.0))
        # the force-balance model sees E's delay rule (>= 0); the rig's rule is ours below
        self.fb = er.ForceBalanceModel(
            eng_params,
            **dict(factors, ars_delay=max(delay, 0.0)),
            **{k: options[k] for k in _FB_OPTIONS},
        )
        self.o = o
        self.anti_recoil = bool(o.anti_recoil)
        self._trigger_and_end_state(o, delay)
        self._units_and_ratings(o)
        self._stroke_limits(o)
        self._isolation()
        self._windows(o)
        d_o = float(factors.get("ars_orifice_diameter", 0.0762))
        self.ars_opening = 100.0 * (d_o / self.rig.full_bore_diameter) ** 2  # R1.4 [%]
        self.M_LI = self.fb.m[2] - self.fb.m[1]  # m3 = M_in/3 + M_LI, m2 = M_in/3 (E4.3)
        self.mud0 = ("interval", 0) if self.fb.mud_on_riser else ("done",)

    def _trigger_and_end_state(self, o, delay: float) -> None:
        """R3.1 trigger and delay (per-sample invalid inputs, R9), R3.3 end state."""
        if o.ars_end_state != "none" and not self.anti_recoil:
            raise ValueError("ars_end_state other than 'none' requires anti_recoil=True")
        self.trigger = o.ars_trigger
        self.delay, self.t_r = delay, self.fb.t_r
        if delay < -self.rig.max_arm_time:
            raise ValueError("invalid input: ars_delay < -max_arm_time")
        if delay < 0.0 and self.trigger != "eds":
            raise ValueError("invalid input: ars_delay < 0 needs ars_trigger='eds'")
        self.v_trig, self.x_trig = float(o.ars_trigger_velocity), float(o.ars_trigger_stroke)
        self.end_state, self.end_delay = o.ars_end_state, float(o.ars_end_delay)
        if self.end_delay < 0.0:
            raise ValueError("ars_end_delay must be >= 0")
        # t_c: known from the start with "eds", found by the trigger event otherwise
        self.t_c = delay if (self.anti_recoil and self.trigger == "eds") else None
        self.t_start = min(self.t_c, 0.0) if self.t_c is not None else 0.0

    def _units_and_ratings(self, o) -> None:
        """R2.3 units lost, R2.1 T_min, R1.2 DTL, R3.3 lock band."""
        fb, p, rig = self.fb, self.fb.params, self.rig
        self.Nu = fb.Nu
        self.n_lost = int(o.units_lost_at_eds)
        if not 0 <= self.n_lost < self.Nu:
            raise ValueError("units_lost_at_eds must satisfy 0 <= n < tensioner_units")
        self.N_act = self.Nu - self.n_lost
        self.phi = self.N_act / self.Nu
        self.T_SRmin = p.weight_tolerance_factor * fb.W_tot + fb.mud_term  # E2.2 "rp16q"
        n_out = p.tensioners_out_of_service
        self.T_min = self.T_SRmin * self.Nu / (p.ring_reduction_factor * (self.Nu - n_out))
        dtl = o.dynamic_tension_limit
        self.fallbacks = ""
        if dtl is None:
            self.DTL = rig.dtl_per_unit * self.Nu
        elif dtl == "derived":
            self.DTL, self.fallbacks = fb.T_ref / 0.9, "dtl"
        else:
            self.DTL = float(dtl)
        self.unit_dtl = self.DTL / self.Nu
        self.F_lo = rig.lock_floor_force
        self.F_hi = rig.lock_relief_fraction * self.unit_dtl * self.N_act
        self.R_after = self.phi * fb.T_set - fb.W_tot

    def _stroke_limits(self, o) -> None:
        """R1.3: the governing pair of the tensioner and telescopic-joint strokes."""
        fb, tj = self.fb, o.telescopic_joint_stroke
        tj_down, tj_up = (fb.s_down, fb.s_up) if tj is None else (float(v) for v in tj)
        if not tj_down < 0.0 < tj_up:
            raise ValueError("telescopic_joint_stroke must satisfy down < 0 < up")
        self.x_down, self.x_up = max(fb.s_down, tj_down), min(fb.s_up, tj_up)

    def _isolation(self) -> None:
        """R1.1 accumulator volume, R3.3 linear isolated stiffness (tangent split)."""
        fb = self.fb
        self.V_acc = self.rig.accumulator_gas_volume
        if not 0.0 < self.V_acc < fb.Vh0 or self.V_acc + fb.Ar * fb.s_down <= 0.0:
            raise ValueError("accumulator_gas_volume outside (0, V_h0) or V_acc + Ar s_down <= 0")
        self.K_rod = fb.Nu * fb.n * fb.p_h0 * fb.Ar**2 / fb.Vh0
        self.K_rear = fb.Nu * fb.n * fb.pl0 * fb.Ap**2 / fb.Vl0
        split = (self.K_rod * fb.Vh0 / self.V_acc + self.K_rear) / (self.K_rod + self.K_rear)
        self.K_iso = fb.K * split
        self.iso = None  # the isolated law, frozen at isolation (:meth:`isolate`)

    def _windows(self, o) -> None:
        """R4.1: duration and recoil window (reading 5)."""
        self.T = float(o.duration)
        T_r = min(30.0, self.T) if o.recoil_window is None else float(o.recoil_window)
        if not 0.0 < T_r <= self.T:
            raise ValueError("recoil_window must satisfy 0 < T_r <= duration")
        self.T_r = T_r

    # ---- heave --------------------------------------------------------------------------
    def heave(self, t: float) -> tuple[float, float, float]:
        fb = self.fb
        arg = fb.omega * t + fb.phase
        s, c = math.sin(arg), math.cos(arg)
        return fb.A * s, fb.A * fb.omega * c, -fb.A * fb.omega**2 * s

    # ---- end-state time ---------------------------------------------------------------------
    @property
    def t_e(self):
        """``t_e = t_c + t_r + ars_end_delay`` (R3.3), None while ``t_c`` is unknown."""
        return None if self.t_c is None else self.t_c + self.t_r + self.end_delay

    # ---- valve (R3.2) -------------------------------------------------------------------------
    def c_v(self, t: float, mode: Mode) -> float:
        """Schedule ``c_v(t) = φ c_res S((t - t_c)/t_r)`` on the frozen phase ``mode.sched``."""
        if mode.sched == 0:
            return 0.0
        c = self.fb.c_res * (1.0 if mode.pre else self.phi)
        if mode.sched == 2:
            return c
        return c * er._smoothstep((t - self.t_c) / self.t_r)[0]

    def sched_at(self, t: float) -> int:
        if not self.anti_recoil or self.t_c is None or t < self.t_c:
            return 0
        return 1 if t < self.t_c + self.t_r else 2

    def gain(self, vsign: int) -> float:
        """``F_v = -c_v gain ẋp²`` on the frozen valve branch (E6.3)."""
        if not self.anti_recoil:
            return 0.0
        return 1.0 if vsign > 0 else (-1.0 if self.fb.ars_both else 0.0)

    # ---- gas laws (E3.2, R3.3) ------------------------------------------------------------
    def gas(self, xp: float, mode: Mode) -> tuple[float, float]:
        """(F, K) of the gas law of ``mode`` for all N_u units (φ not applied)."""
        if mode.tmode == FREE_ISO:
            return self._gas_iso(xp, mode.branch)
        return self.fb.f_gas(xp, mode.branch)

    def branch_of(self, xp: float, tmode: int) -> int:
        if self.fb.linear:
            return 0
        if tmode == FREE_ISO:
            return 1 if xp > self.fb.s_up else (-1 if xp < self.iso.lo else 0)
        return self.fb.branch_of(xp)

    def branch_limits(self, tmode: int, branch: int):
        """[(limit, direction, new branch)] of the gas-law branch events."""
        if self.fb.linear:
            return []
        lo = self.iso.lo if tmode == FREE_ISO else self.fb.s_down
        up = self.fb.s_up
        if branch == 0:
            return [(up, 1.0, 1), (lo, -1.0, -1)]
        return [(up, -1.0, 0)] if branch == 1 else [(lo, 1.0, 0)]

    def _G_iso(self, xp: float) -> tuple[float, float]:
        """Isolated gas law G_iso and its stiffness inside its limits (R3.3)."""
        fb, iso = self.fb, self.iso
        n = fb.n
        va = iso.V_ai + fb.Ar * (xp - iso.x_i)
        vl = fb.Vl0 - fb.Ap * xp
        G = fb.Nu * (iso.p_i * (iso.V_ai / va) ** n * fb.Ar - fb.pl0 * (fb.Vl0 / vl) ** n * fb.Ap)
        KG = (
            fb.Nu
            * n
            * (
                iso.p_i * fb.Ar**2 * iso.V_ai**n / va ** (n + 1)
                + fb.pl0 * fb.Ap**2 * fb.Vl0**n / vl ** (n + 1)
            )
        )
        return G, KG

    def _G_iso_c(self, xp: float, branch: int) -> tuple[float, float]:
        if branch == 0:
            return self._G_iso(xp)
        b = self.fb.s_up if branch == 1 else self.iso.lo
        Gb, Kb = self._G_iso(b)
        return Gb - Kb * (xp - b), Kb

    def _gas_iso(self, xp: float, branch: int) -> tuple[float, float]:
        iso = self.iso
        if self.fb.linear:
            return iso.F_i - self.K_iso * (xp - iso.x_i), self.K_iso
        G, KG = self._G_iso_c(xp, branch)
        k = self.fb.k
        return iso.F_i + k * (G - iso.G_i), k * KG

    def isolate(self, x_i: float) -> None:
        """Freeze the isolated law at ``x_i`` (R3.3; readings 6)."""
        fb = self.fb
        x_ic = min(max(x_i, fb.s_down), fb.s_up)
        p_i = fb.p_h0 * (fb.Vh0 / (fb.Vh0 + fb.Ar * x_ic)) ** fb.n
        V_ai = self.V_acc + fb.Ar * x_ic
        lo = max(fb.s_down, x_i - 0.9 * V_ai / fb.Ar)
        F_i = fb.f_gas(x_i)[0]
        self.iso = SimpleNamespace(x_i=x_i, x_ic=x_ic, p_i=p_i, V_ai=V_ai, lo=lo, F_i=F_i, G_i=0.0)
        if not fb.linear:
            self.iso.G_i = self._G_iso_c(x_i, self.branch_of(x_i, FREE_ISO))[0]

    # ---- forces at a point ------------------------------------------------------------------
    def mud_forces(self, t: float, y, mode: Mode):
        """(Ff, Fend, column acceleration, F_w, F_m, Lm) on the riser [N, m/s^2, m]."""
        if mode.pre:
            return 0.0, 0.0, 0.0, 0.0, 0.0, self.fb.L
        if mode.mud[0] != "done":
            _, a, ff, fend, fw, fm = self.fb.mud(y[6], y[7], mode.mud)
            return ff, fend, a, fw, fm, y[6]
        return 0.0, 0.0, 0.0, 0.0, 0.0, y[6]

    def top(self, t: float, y, mode: Mode):
        """(u1, v1, xp, xpd) with the prescribed top motion while LOCKED (R3.3)."""
        x0, x0d, _ = self.heave(t)
        if mode.tmode == LOCKED:
            return x0 + mode.x_L, x0d, mode.x_L, 0.0
        return y[0], y[3], y[0] - x0, y[3] - x0d

    def reaction(self, t: float, y, mode: Mode, ff: float | None = None) -> float:
        """``R_L = m1 ẍ0 + T1 + W1 - fD1 - s_f Ff/3`` (R3.3), the constraint reaction."""
        fb = self.fb
        u1, v1, _, _ = self.top(t, y, mode)
        if ff is None:
            ff = self.mud_forces(t, y, mode)[0]
        x0dd = self.heave(t)[2]
        return (
            fb.m[0] * x0dd
            + fb.Kr * (u1 - y[1])
            + fb.W[0]
            + fb.c_drag * v1 * abs(v1)
            - fb.s_f * ff / 3.0
        )

    def free_force(self, t: float, xp: float, xpd: float, mode: Mode) -> tuple[float, float]:
        """(φ F_gas, unfloored φ F_gas + F_v) in a FREE mode (E6, R2.3)."""
        ph = 1.0 if mode.pre else self.phi
        Fg = ph * self.gas(xp, mode)[0]
        g = self.gain(mode.vsign)
        return Fg, Fg - (self.c_v(t, mode) * g * xpd * xpd if g else 0.0)

    def tensioner(self, t: float, y, mode: Mode, ff=None) -> tuple[float, float, float]:
        """(F_T delivered, the min_tension quantity of R4.3, φ F_gas) at (t, y)."""
        _, _, xp, xpd = self.top(t, y, mode)
        tm = mode.tmode
        if tm in (FREE, FREE_ISO):
            Fg, Fu = self.free_force(t, xp, xpd, mode)
            return (0.0 if mode.floor else Fu), Fu, Fg
        Fg = self.phi * self.gas(xp, mode)[0]
        if tm == LOCKED:
            RL = self.reaction(t, y, mode, ff)
            return RL, RL, Fg
        if tm == SLIP_UP:
            return self.F_lo, self.reaction(t, y, mode, ff), Fg
        return self.F_hi, self.F_hi, Fg

    # ---- equations of motion (E4.2 + R3) ---------------------------------------------------
    def rhs(self, mode: Mode):
        """f(t, y) of [u1, u2, u3, v1, v2, v3, Lm, vm, E] in a frozen mode."""
        fb = self.fb
        Kr, cd, s_f, s_e = fb.Kr, fb.c_drag, fb.s_f, fb.s_e
        W1, W2, W3 = fb.W
        m1, m2, m3 = fb.m
        tm, pre = mode.tmode, mode.pre
        with_mud = not pre and mode.mud[0] != "done"

        def f(t, y):
            u1, u2, u3, v1, v2, v3, Lm, vm, _ = y.tolist()
            if with_mud:
                dlm, dvm, ff, fend, _, _ = fb.mud(Lm, vm, mode.mud)
            else:
                dlm = dvm = ff = fend = 0.0
            fm = s_f * ff / 3.0
            x0, x0d, x0dd = self.heave(t)
            if tm == LOCKED:
                u1p = x0 + mode.x_L
                du1, dv1, dE = x0d, x0dd, 0.0
            else:
                u1p = u1
                xp, xpd = u1 - x0, v1 - x0d
                if tm == SLIP_UP or tm == SLIP_DOWN:
                    FT = self.F_lo if tm == SLIP_UP else self.F_hi
                    Fg = self.phi * self.gas(xp, mode)[0]
                else:
                    Fg, Fu = self.free_force(t, xp, xpd, mode)
                    FT = 0.0 if mode.floor else Fu
                du1 = v1
                dv1 = (FT - Kr * (u1 - u2) - W1 - cd * v1 * abs(v1) + fm) / m1
                dE = (Fg - FT) * xpd
            T1 = Kr * (u1p - u2)
            T2 = Kr * (u2 - u3)
            dv2 = (T1 - T2 - W2 - cd * v2 * abs(v2) + fm) / m2
            if pre:  # block 3 clamped at u_BOP (R3.1)
                du3 = dv3 = 0.0
            else:
                du3 = v3
                dv3 = (T2 - W3 - cd * v3 * abs(v3) + fm + s_e * fend) / m3
            return np.array([du1, v2, du3, dv1, dv2, dv3, dlm, dvm, dE])

        return f

    def xpdd(self, t: float, y, mode: Mode) -> float:
        """ẍp = ü1 - ẍ0 (0 while LOCKED)."""
        if mode.tmode == LOCKED:
            return 0.0
        return self.rhs(mode)(t, np.asarray(y, float))[3] - self.heave(t)[2]

    # ---- connected state at t_start (E5 at the phase φ + ω t_start) -------------------------
    def connected_state(self, t0: float) -> np.ndarray:
        """E5's quasi-static connected state at ``t0`` (valve open), as [u..., v..., Lm, vm, E]."""
        fb = self.fb
        Kr = fb.Kr
        W1, W2, _ = fb.W
        x00, x0d0, _ = self.heave(t0)
        if fb.linear:
            xp0 = -x00 / (1.0 + 2.0 * fb.K / Kr)
        else:

            def h(x):
                return x + x00 - 2.0 * (fb.f_gas(x)[0] - fb.T_set) / Kr

            b = abs(x00) + 1.0
            xp0 = brentq(h, -b, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
        F_T0, K0 = fb.f_gas(xp0)
        T1, T2 = F_T0 - W1, F_T0 - W1 - W2
        u3 = fb.u_BOP
        u2 = u3 + T2 / Kr
        u1 = u2 + T1 / Kr
        xpd0 = -x0d0 / (1.0 + 2.0 * K0 / Kr)
        Td = -K0 * xpd0
        return np.array([u1, u2, u3, 2.0 * Td / Kr, Td / Kr, 0.0, fb.L, 0.0, 0.0])


_FB_OPTIONS = (
    "dat_model",
    "drag",
    "mud_friction",
    "mud_friction_sign",
    "frontal_force_sign",
    "inertia",
    "stroke_limits",
    "tension_basis",
    "tensioner_stiffness",
    "anti_recoil",
    "ars_direction",
)


# --------------------------------------------------------------------------------------
# Quantities at one point (metrics, R4)
# --------------------------------------------------------------------------------------
#: Names of the per-point quantities of :func:`point`.
QUANTITIES = (
    "xp",  # stroke [m]
    "xpd",  # stroke rate [m/s]
    "c",  # clearance u3 - u_BOP [m]
    "v1",  # ring velocity [m/s]
    "v3",  # LMRP velocity [m/s]
    "FT",  # delivered tensioner force [N]
    "Fu",  # the min_tension quantity of R4.3 [N]
    "FTu",  # F_T per active unit [N]
    "Te1",  # T_eff at L/3 [N]
    "Te2",  # T_eff at 2L/3 [N]
    "TeL",  # T_eff at the LMRP connector [N]
    "RL",  # constraint reaction R_L [N]
)
_Q = {name: i for i, name in enumerate(QUANTITIES)}


def _contents(fb, Lm: float, a: float, fw: float, fm: float, x: float) -> float:
    """``A_i Δp(x)`` [N] from the column state (E7.3): acceleration ``a`` and the seawater /
    mud wall forces ``fw``, ``fm``."""
    if Lm <= 0.0:
        return 0.0
    s = fb.s
    A = s.A_col
    Lw = s.L - Lm
    Pw = s.rho_w * A * Lw * a + fw
    if x <= Lw:
        ApA = -(x / Lw) * Pw if Lw > 0.0 else 0.0
    else:
        D = (s.rho_m - s.rho_w) * s.g * Lm * A
        ApA = -Pw + ((x - Lw) / Lm) * (D - s.rho_m * A * Lm * a - fm)
    return fb.A_i * ApA / A


def point(m: RigModel, t: float, y, mode: Mode) -> tuple:
    """The :data:`QUANTITIES` at (t, y) in ``mode``."""
    fb = m.fb
    u1, v1, xp, xpd = m.top(t, y, mode)
    ff, fend, a, fw, fmud, Lm = m.mud_forces(t, y, mode)
    FT, Fu, _ = m.tensioner(t, y, mode, ff)
    RL = m.reaction(t, y, mode, ff)
    N = m.Nu if mode.pre else m.N_act
    T1 = fb.Kr * (u1 - y[1])
    T2 = fb.Kr * (y[1] - y[2])
    nan = math.nan
    Te1 = Te2 = TeL = nan
    if not mode.pre:
        if fb.column is not None:  # the column is solved on its own (both mud signs 0)
            Lm, vcol, mm = fb.mud_state(t, y, mode)
            _, a, _, _, fw, fmud = fb.mud(Lm, vcol, mm)
        elif mode.mud[0] == "done":
            Lm = 0.0
        v3 = y[5]
        a3 = (T2 - fb.W[2] - fb.c_drag * v3 * abs(v3) + fb.s_f * ff / 3.0 + fb.s_e * fend) / fb.m[2]
        Te1 = T1 - _contents(fb, Lm, a, fw, fmud, fb.x_ref[0])
        Te2 = T2 - _contents(fb, Lm, a, fw, fmud, fb.x_ref[1])
        TeL = m.M_LI * a3 + fb.W_LMRP - _contents(fb, Lm, a, fw, fmud, fb.L)
    return (xp, xpd, y[2] - fb.u_BOP, v1, y[5], FT, Fu, FT / N, Te1, Te2, TeL, RL)


# --------------------------------------------------------------------------------------
# Events, switching, integration (R3.4, R10.1)
# --------------------------------------------------------------------------------------
def _new_record() -> SimpleNamespace:
    nan = math.nan
    return SimpleNamespace(
        t_trigger=nan,
        t_arr=math.inf,
        arr_side="",
        arr_speed=nan,
        t_iso=nan,
        x_iso=nan,
        locks=[],  # [(t, x_L)] every (re)engagement
        slips=[],  # [(t, "up" | "down")] every entry into a slip mode
        end_done=False,
        y0=None,
        FT0m=nan,
        xp0=nan,
        grace_until=-math.inf,
        t_arm=nan,
    )


def _events(m: RigModel, mode: Mode) -> list:
    """Terminal events [(fun, direction, tag)] of one mode (R3.4)."""
    fb = m.fb
    ev = []
    if not mode.pre and mode.mud[0] != "done":
        ev += [(f, d, ("mud",) + tag) for f, d, tag in rm._mud_events(fb.s, mode.mud, 6, 7)]
    tm = mode.tmode

    def xp(t, y):
        return y[0] - m.heave(t)[0]

    def xpd(t, y):
        return y[3] - m.heave(t)[1]

    if tm in (FREE, FREE_ISO):

        def gsum(t, y):
            x0, x0d, _ = m.heave(t)
            return m.free_force(t, y[0] - x0, y[3] - x0d, mode)[1]

        ev.append((gsum, 1.0 if mode.floor else -1.0, ("floor",)))
        if m.anti_recoil:
            ev.append((xpd, -float(mode.vsign), ("vsign",)))
        if not mode.pre and m.anti_recoil and m.t_c is None:
            if m.trigger == "velocity":
                ev.append((lambda t, y: xpd(t, y) - m.v_trig, 1.0, ("trigger",)))
            elif m.trigger == "stroke":
                ev.append((lambda t, y: xp(t, y) - m.x_trig, 1.0, ("trigger",)))
    if tm != LOCKED:
        for lim, d, b in m.branch_limits(tm, mode.branch):
            ev.append((lambda t, y, lim=lim: xp(t, y) - lim, d, ("branch", b)))
        if not mode.pre and not mode.arrived:
            ev.append((lambda t, y: xp(t, y) - m.x_up, 1.0, ("arrive", "up")))
            ev.append((lambda t, y: xp(t, y) - m.x_down, -1.0, ("arrive", "down")))
    if tm == LOCKED:
        ev.append((lambda t, y: m.reaction(t, y, mode) - m.F_lo, -1.0, ("band", SLIP_UP)))
        ev.append((lambda t, y: m.reaction(t, y, mode) - m.F_hi, 1.0, ("band", SLIP_DOWN)))
    if tm in (SLIP_UP, SLIP_DOWN) and not mode.grace:
        ev.append((xpd, -1.0 if tm == SLIP_UP else 1.0, ("relock",)))
    return ev


def _next_time(m: RigModel, t: float, mode: Mode, rec) -> float:
    """The next time event after ``t`` (R10.2: time events are segment ends)."""
    cands = [m.T, m.T_r]
    if mode.pre:
        cands.append(0.0)
    if m.anti_recoil and m.t_c is not None:
        cands += [m.t_c, m.t_c + m.t_r]
    if m.end_state != "none" and m.t_e is not None and not rec.end_done:
        cands.append(max(m.t_e, 0.0))
    if mode.grace:
        cands.append(rec.grace_until)
    return min(c for c in cands if c > t)


def _signs(m: RigModel, t: float, y, mode: Mode) -> Mode:
    """Floor and valve branch from the state (release and start): ties by the derivative."""
    x0, x0d, _ = m.heave(t)
    xp, xpd = y[0] - x0, y[3] - x0d
    floor = m.free_force(t, xp, xpd, mode)[1] < 0.0
    mode = mode._replace(floor=floor, branch=m.branch_of(xp, mode.tmode))
    if xpd != 0.0:
        return mode._replace(vsign=1 if xpd > 0.0 else -1)
    up = mode._replace(vsign=1)
    return mode._replace(vsign=1 if m.xpdd(t, y, up) >= 0.0 else -1)


def _release(m: RigModel, y, mode: Mode, rec) -> tuple[Mode, np.ndarray]:
    """t = 0: block 3 released, φ from now on, trigger and arrival tested once (R3.1, R3.4)."""
    rec.y0 = y.copy()
    rec.FT0m = m.tensioner(0.0, y, mode)[0]  # F_T(0-): all units, the pre-phase valve
    y[8] = 0.0  # ars_energy counts from t = 0 (reading 3)
    mode = _signs(m, 0.0, y, mode._replace(pre=False, mud=m.mud0))
    x0, x0d, _ = m.heave(0.0)
    xp, xpd = y[0] - x0, y[3] - x0d
    rec.xp0 = xp
    if xp >= m.x_up or xp <= m.x_down:  # E4.4: already beyond a limit
        rec.t_arr, rec.arr_side, rec.arr_speed = 0.0, "up" if xp >= m.x_up else "down", abs(xpd)
        mode = mode._replace(arrived=True)
    if m.anti_recoil and m.t_c is None:
        if (m.trigger == "velocity" and xpd >= m.v_trig) or (
            m.trigger == "stroke" and xp >= m.x_trig
        ):
            _fire(m, 0.0, rec)
    return mode, y


def _fire(m: RigModel, t: float, rec) -> None:
    rec.t_trigger = t
    m.t_c = t + m.delay


def _slip(m: RigModel, t: float, y, mode: Mode, rec, tmode: int) -> Mode:
    rec.slips.append((t, "up" if tmode == SLIP_UP else "down"))
    rec.grace_until = t + _GRACE
    return mode._replace(tmode=tmode, grace=True, branch=m.branch_of(y[0] - m.heave(t)[0], FREE))


def _engage(m: RigModel, t: float, y, mode: Mode, rec) -> Mode:
    """(Re)engagement at ẋp = 0 (R3.3-R3.4): LOCKED, or a slip if R_L is outside the band."""
    x0, x0d, _ = m.heave(t)
    x_L = y[0] - x0
    y[3] = x0d  # ẋp = 0 exactly
    rec.locks.append((t, x_L))
    locked = mode._replace(tmode=LOCKED, x_L=x_L, armed=False, floor=False, grace=False)
    RL = m.reaction(t, y, locked)
    if RL <= m.F_lo:
        return _slip(m, t, y, locked, rec, SLIP_UP)
    if RL >= m.F_hi:
        return _slip(m, t, y, locked, rec, SLIP_DOWN)
    return locked


def _end_state(m: RigModel, t: float, y, mode: Mode, rec) -> Mode:
    """Isolation or arming at max(t_e, 0) (R3.3)."""
    rec.end_done = True
    x0, x0d, _ = m.heave(t)
    xp = y[0] - x0
    if m.end_state == "isolate":
        m.isolate(xp)
        rec.t_iso, rec.x_iso = t, xp
        return mode._replace(tmode=FREE_ISO, branch=m.branch_of(xp, FREE_ISO))
    rec.t_arm = t
    mode = mode._replace(armed=True)
    # a strict fall exactly at the arm time engages at once (R3.4)
    if y[3] - x0d == 0.0 and m.xpdd(t, y, mode) < 0.0 and not mode.arrived and xp >= rec.xp0:
        return _engage(m, t, y, mode, rec)
    return mode


def _state_event(m: RigModel, t: float, y, mode: Mode, tag: tuple, rec) -> Mode:
    kind = tag[0]
    if kind == "floor":
        return mode._replace(floor=not mode.floor)
    if kind == "vsign":
        if mode.armed and mode.vsign > 0 and not mode.arrived and y[0] - m.heave(t)[0] >= rec.xp0:
            return _engage(m, t, y, mode, rec)
        return mode._replace(vsign=-mode.vsign)
    if kind == "branch":
        return mode._replace(branch=tag[1])
    if kind == "mud":
        mud, v_snap = rm._next_mud_mode(m.fb.s, tag[1:], y[6])
        if v_snap is not None:
            y[7] = v_snap
        return mode._replace(mud=mud)
    if kind == "arrive":
        rec.t_arr, rec.arr_side = t, tag[1]
        rec.arr_speed = abs(y[3] - m.heave(t)[1])
        return mode._replace(arrived=True)
    if kind == "band":
        x0, x0d, _ = m.heave(t)
        y[0], y[3] = x0 + mode.x_L, x0d
        return _slip(m, t, y, mode, rec, tag[1])
    if kind == "relock":
        return _engage(m, t, y, mode, rec)
    raise AssertionError(tag)


def _switch(m: RigModel, t: float, y, mode: Mode, tags: list, rec) -> tuple[Mode, np.ndarray]:
    """Process every event due at ``t`` in the order of R3.4."""
    y = np.array(y, float)
    if mode.pre and t >= 0.0:
        mode, y = _release(m, y, mode, rec)
    if ("trigger",) in tags:
        _fire(m, t, rec)
    mode = mode._replace(sched=m.sched_at(t))
    if (
        m.end_state != "none"
        and not mode.pre
        and not rec.end_done
        and m.t_e is not None
        and t >= max(m.t_e, 0.0)
    ):
        mode = _end_state(m, t, y, mode, rec)
    if mode.grace and t >= rec.grace_until:
        mode = mode._replace(grace=False)
    for tag in tags:
        if tag != ("trigger",):
            mode = _state_event(m, t, y, mode, tag, rec)
    return mode, y


def _integrate(m: RigModel, rtol, atol, max_step, max_pieces=20000):
    """Segments [(t0, t1, OdeSolution, mode)] from t_start to T and the event record."""
    rec = _new_record()
    t = m.t_start
    y = m.connected_state(t)
    mode = Mode(True, ("done",), FREE, False, 1, m.sched_at(t), 0, False, False, math.nan, False)
    mode = _signs(m, t, y, mode)
    if t >= 0.0:
        mode, y = _switch(m, t, y, mode, [], rec)
    segments = []
    for _ in range(max_pieces):
        t_next = _next_time(m, t, mode, rec)
        evs = _events(m, mode)
        funs = []
        for fun, direction, _tag in evs:
            w = (lambda f: lambda tt, yy: f(tt, yy))(fun)
            w.terminal, w.direction = True, direction
            funs.append(w)
        sol = solve_ivp(
            m.rhs(mode),
            (t, t_next),
            y,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            dense_output=True,
            events=funs or None,
        )
        if sol.status == -1:
            raise RuntimeError(f"integration failed at t = {t}: {sol.message}")
        t1 = float(sol.t[-1])
        segments.append((t, t1, sol.sol, mode))
        tags = []
        if sol.status == 1:
            tags = [
                evs[j][2]
                for j in range(len(evs))
                if sol.t_events[j].size and sol.t_events[j][-1] == t1
            ]
        if t1 >= m.T:
            return segments, rec
        mode, y = _switch(m, t1, sol.y[:, -1], mode, tags, rec)
        t = t1
    raise RuntimeError("too many mode switches")


# --------------------------------------------------------------------------------------
# Piecewise solution, 2 ms tables, extremes and crossings (R10.1)
# --------------------------------------------------------------------------------------
class RigSolution:
    """Dense output over the segments (pre-release ones included, t < 0).

    ``sol(t)`` -> state (9,); ``mode_at(t)`` -> :class:`Mode` (left segment at a boundary);
    ``segments`` [(t0, t1, OdeSolution, mode)]; ``tables`` the 2 ms tables of
    :data:`QUANTITIES` per segment (``tab.t``, ``tab.q`` (n, 12))."""

    def __init__(self, model: RigModel, segments: list, dt: float):
        self.model = model
        self.segments = segments
        self._ends = np.array([seg[1] for seg in segments])
        self.tables = [self._table(seg, dt) for seg in segments]

    def _index(self, t: float) -> int:
        return min(int(np.searchsorted(self._ends, t, side="left")), len(self.segments) - 1)

    def __call__(self, t):
        tt = np.atleast_1d(np.asarray(t, float))
        out = np.empty((9, tt.size))
        for k, ti in enumerate(tt):
            out[:, k] = self.segments[self._index(ti)][2](ti)
        return out[:, 0] if np.ndim(t) == 0 else out

    def mode_at(self, t: float) -> Mode:
        return self.segments[self._index(t)][3]

    def point(self, t: float, seg: int | None = None) -> tuple:
        """:data:`QUANTITIES` at t (in segment ``seg``, default the left one)."""
        i = self._index(t) if seg is None else seg
        t0, t1, dense, mode = self.segments[i]
        return point(self.model, t, dense(t), mode)

    def _table(self, seg, dt: float) -> SimpleNamespace:
        t0, t1, dense, mode = seg
        k0, k1 = math.floor(t0 / dt) + 1, math.ceil(t1 / dt) - 1
        inner = np.arange(k0, k1 + 1) * dt
        ts = np.concatenate([[t0], inner[(inner > t0) & (inner < t1)], [t1]])
        ys = dense(ts)
        q = np.array([point(self.model, t, ys[:, k], mode) for k, t in enumerate(ts)])
        return SimpleNamespace(t0=t0, t1=t1, t=ts, y=ys, q=q, mode=mode)

    # ---- windows --------------------------------------------------------------------
    def window(self, lo: float, hi: float, keep=None):
        """[(segment index, times, rows)] of the table points in [lo, hi] (both ends
        evaluated in the segments that contain them); ``keep(mode)`` filters segments."""
        out = []
        for i, tab in enumerate(self.tables):
            if tab.t1 < lo or tab.t0 > hi or (keep is not None and not keep(tab.mode)):
                continue
            if tab.mode.pre and lo >= 0.0:  # t = 0 belongs to the released riser
                continue
            sel = (tab.t >= lo) & (tab.t <= hi)
            ts, qs = tab.t[sel], tab.q[sel]
            if tab.t0 < lo < tab.t1 and (ts.size == 0 or ts[0] > lo):
                ts, qs = np.r_[lo, ts], np.vstack([self.point(lo, i), qs])
            if tab.t0 < hi < tab.t1 and (ts.size == 0 or ts[-1] < hi):
                ts, qs = np.r_[ts, hi], np.vstack([qs, self.point(hi, i)])
            if ts.size:
                out.append((i, ts, qs))
        return out

    def extreme(self, name, lo: float, hi: float, largest: bool, keep=None, key=None):
        """(value, time) of the max/min of quantity ``name`` (or ``key(row)``) over [lo, hi]:
        grid extremes refined by a bounded search in their segment (R10.1)."""
        col = _Q.get(name)
        f = key if key is not None else (lambda row: row[col])
        sgn = 1.0 if largest else -1.0
        cands = []
        for i, ts, qs in self.window(lo, hi, keep):
            vs = np.array([sgn * f(r) for r in qs])
            n = vs.size
            for k in range(n):
                if (k == 0 or vs[k] >= vs[k - 1]) and (k == n - 1 or vs[k] >= vs[k + 1]):
                    cands.append((vs[k], ts[k], i, ts[max(k - 1, 0)], ts[min(k + 1, n - 1)]))
        if not cands:
            return math.nan, math.nan
        cands.sort(key=lambda c: -c[0])
        best_v, best_t = cands[0][0], cands[0][1]
        for v, t, i, a, b in cands[:4]:
            if b > a:
                res = minimize_scalar(
                    lambda tt, i=i: -sgn * f(self.point(tt, i)),
                    bounds=(a, b),
                    method="bounded",
                    options=dict(xatol=1e-10),
                )
                if -res.fun > best_v:
                    best_v, best_t = -res.fun, float(res.x)
            if v > best_v:
                best_v, best_t = v, t
        return sgn * float(best_v), float(best_t)

    def crossing(self, name, level: float, lo: float, hi: float, direction: int):
        """First time in [lo, hi] at which quantity ``name`` crosses ``level`` in
        ``direction`` (+1 upward, -1 downward); brentq on the dense output. NaN if none."""
        col = _Q[name]
        for i, ts, qs in self.window(lo, hi):
            g = direction * (qs[:, col] - level)
            for k in range(len(ts) - 1):
                if g[k] < 0.0 <= g[k + 1] and ts[k + 1] > ts[k]:
                    if g[k + 1] == 0.0:
                        return float(ts[k + 1])
                    return brentq(
                        lambda tt, i=i: direction * (self.point(tt, i)[col] - level),
                        ts[k],
                        ts[k + 1],
                        xtol=1e-13,
                    )
        return math.nan

    def local_extrema(self, name, lo: float, hi: float, keep=None):
        """[(time, value)] of the local extrema of ``name`` on the grid in (lo, hi),
        adjacent segments joined (an extremum of xp is a segment end: the valve-branch
        event); ``keep(mode)`` filters segments (a gap splits the sequence)."""
        col = _Q[name]
        runs, last = [], None
        for i, ts, qs in self.window(lo, hi, keep):
            if last is None or i != last + 1:
                runs.append(([], []))
            tt, vv = runs[-1]
            start = 1 if tt and ts[0] == tt[-1] else 0  # the shared boundary point once
            tt.extend(ts[start:])
            vv.extend(qs[start:, col])
            last = i
        out = []
        for tt, vv in runs:
            for k in range(1, len(vv) - 1):
                a, b = vv[k] - vv[k - 1], vv[k + 1] - vv[k]
                if a * b < 0.0 or (a != 0.0 and b == 0.0):
                    out.append((float(tt[k]), float(vv[k])))
        return out


# --------------------------------------------------------------------------------------
# Settled (hang-off) state, analytic (R4.2)
# --------------------------------------------------------------------------------------
def _near_resonance(T_n: float, omega: float) -> bool:
    return abs(1.0 - (T_n * omega / (2.0 * math.pi)) ** 2) < 0.2


def settled_soft(m: RigModel, gas, c_v_end: float) -> dict:
    """Soft hang-off on the gas spring (R4.2, ``"none"``/``"isolate"``/open valve).

    ``gas(xp) -> (F, K)`` is the end state's law for all units (φ applied here); ``c_v_end``
    [N s^2/m^2] the valve coefficient of the end state (0: open). ``xp_set`` solves
    ``φ F(xp) = W_tot``; the amplitudes come from the harmonic balance with
    ``c_eq = (8/3π | 4/3π) c_v,end ω a_p`` ("both" | "up"), ``a_p`` the root of
    ``a_p - g(a_p)`` on ``[0, a_p,undamped]`` by bisection to 1e-6 m."""
    fb = m.fb
    Kr, phi = fb.Kr, m.phi
    W1, W2, W3 = fb.W
    xp_set = fb._solve_decreasing(lambda x: phi * gas(x)[0] - fb.W_tot, fb.xp_eq)
    k_top = phi * gas(xp_set)[1]
    A, w = fb.A, fb.omega
    K = np.array([[k_top + Kr, -Kr, 0.0], [-Kr, 2.0 * Kr, -Kr], [0.0, -Kr, Kr]])
    M = np.diag(fb.m)
    coef = (8.0 if fb.ars_both else 4.0) / (3.0 * math.pi)

    def amplitudes(a_p: float) -> tuple[float, float]:
        c_eq = coef * c_v_end * w * a_p
        Z = K - w * w * M + 1j * w * np.diag([c_eq, 0.0, 0.0])
        U = np.linalg.solve(Z, np.array([(k_top + 1j * w * c_eq) * A, 0.0, 0.0]))
        return abs(U[0] - A), abs(U[2])

    a_u = amplitudes(0.0)[0]
    a_p = a_u
    if c_v_end > 0.0 and a_u > 0.0:
        lo, hi = 0.0, a_u
        if hi - amplitudes(hi)[0] < 0.0:  # no bracket: fixed-point iteration instead
            for _ in range(200):
                a_p = amplitudes(a_p)[0]
        else:
            while hi - lo > 1e-6:
                mid = 0.5 * (lo + hi)
                if mid - amplitudes(mid)[0] < 0.0:
                    lo = mid
                else:
                    hi = mid
            a_p = 0.5 * (lo + hi)
    periods = tuple(2.0 * math.pi / np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)))
    T_n = periods[0]
    return dict(
        periods=periods,
        xp_set=xp_set,
        k_top=k_top,
        a_p=a_p,
        a_p_undamped=a_u,
        c_set=xp_set - (W2 + 2.0 * W3) / Kr - fb.u_BOP,
        a_c=amplitudes(a_p)[1],
        T_n=T_n,
        near_resonance=_near_resonance(T_n, w),
        reaction_min=math.nan,
        reaction_max=math.nan,
    )


def settled_lock(m: RigModel, x_L: float) -> dict:
    """Hard hang-off from the locked ring at ``x_L`` (R4.2): ``c_set = x_L - (W2 + 2W3)/Kr -
    u_BOP``, ``(K2 - ω² M2) U = [Kr A, 0]``, ``a_c = |U3|``, reaction ``W_tot ± |m1 ω² A -
    Kr (A - U2)|``; fundamental period of the fixed-top 2-DOF."""
    fb = m.fb
    Kr = fb.Kr
    m1, m2, m3 = fb.m
    W1, W2, W3 = fb.W
    A, w = fb.A, fb.omega
    K2 = np.array([[2.0 * Kr, -Kr], [-Kr, Kr]])
    M2 = np.diag([m2, m3])
    U = np.linalg.solve(K2 - w * w * M2, np.array([Kr * A, 0.0]))
    half = abs(m1 * w * w * A - Kr * (A - U[0]))
    periods = tuple(2.0 * math.pi / np.sqrt(scipy.linalg.eigh(K2, M2, eigvals_only=True)))
    T_n = periods[0]
    return dict(
        periods=periods,
        xp_set=x_L,
        k_top=math.inf,
        a_p=0.0,
        a_p_undamped=0.0,
        c_set=x_L - (W2 + 2.0 * W3) / Kr - fb.u_BOP,
        a_c=abs(U[1]),
        T_n=T_n,
        near_resonance=_near_resonance(T_n, w),
        reaction_min=fb.W_tot - half,
        reaction_max=fb.W_tot + half,
    )


def locked_modal_exact(m: RigModel, t_L: float, y_L, x_L: float, t) -> dict:
    """Exact motion of the locked riser without drag and mud (R8.4 oracle D).

    Blocks 2-3 obey ``M2 ü + K2 u = [Kr u1(t) - W2, -W3]`` with ``u1 = x0(t) + x_L``
    prescribed: static part ``K2⁻¹[Kr x_L - W2, -W3]``, harmonic part ``(K2 - ω² M2)⁻¹
    [Kr A, 0] sin(ωt + φ)``, and the modes of ``(K2, M2)`` fitted to the state ``y_L`` at
    ``t_L``. Returns ``u2``, ``u3`` [m] and ``R_L = m1 ẍ0 + Kr (u1 - u2) + W1`` [N] at ``t``."""
    fb = m.fb
    Kr = fb.Kr
    m1, m2, m3 = fb.m
    W1, W2, W3 = fb.W
    A, w, ph = fb.A, fb.omega, fb.phase
    K2 = np.array([[2.0 * Kr, -Kr], [-Kr, Kr]])
    M2 = np.diag([m2, m3])
    u_s = np.linalg.solve(K2, np.array([Kr * x_L - W2, -W3]))
    U = np.linalg.solve(K2 - w * w * M2, np.array([Kr * A, 0.0]))
    lam, Phi = scipy.linalg.eigh(K2, M2)
    Om = np.sqrt(lam)
    y_L = np.asarray(y_L, float)
    d0 = y_L[1:3] - u_s - U * math.sin(w * t_L + ph)
    dd0 = y_L[4:6] - U * w * math.cos(w * t_L + ph)
    q0, qd0 = Phi.T @ M2 @ d0, Phi.T @ M2 @ dd0
    tt = np.asarray(t, float)[..., None] - t_L
    q = q0 * np.cos(Om * tt) + qd0 / Om * np.sin(Om * tt)
    arg = w * np.asarray(t, float) + ph
    u = u_s + (q @ Phi.T) + np.multiply.outer(np.sin(arg), U)
    u1 = A * np.sin(arg) + x_L
    RL = -m1 * A * w * w * np.sin(arg) + Kr * (u1 - u[..., 0]) + W1
    return dict(u2=u[..., 0], u3=u[..., 1], R_L=RL)


# --------------------------------------------------------------------------------------
# Outputs
# --------------------------------------------------------------------------------------
def _e_outputs(m: RigModel, sol: RigSolution, rec) -> dict:
    """E9.4's outputs with E's meaning and window (R1.5): [0, duration], the tensioner
    forces from the start of a pre-release phase (reading 4)."""
    fb, T = m.fb, m.T
    nan = math.nan
    y0 = rec.y0
    R0 = fb.Kr * (y0[1] - y0[2]) - fb.W[2]  # T2(0) - W3 (E5, R3.1)
    cmax, t_cmax = sol.extreme("c", 0.0, T, True)
    t_fall = 0.0 if R0 <= 0.0 else sol.crossing("v3", 0.0, 0.0, T, -1)
    final_c = sol.point(T)[_Q["c"]]
    if math.isnan(t_fall):
        cmin, t_cmin, t_rc = final_c, T, nan
    else:
        cmin, t_cmin = sol.extreme("c", t_fall, T, False)
        if sol.point(t_fall)[_Q["c"]] <= 0.0:
            t_rc = t_fall
        else:
            t_rc = sol.crossing("c", 0.0, t_fall, T, -1)
    v_rc = nan if math.isnan(t_rc) else 0.0 - sol.point(t_rc)[_Q["v3"]]
    xpmax, t_xpmax = sol.extreme("xp", 0.0, T, True)
    xpmin, t_xpmin = sol.extreme("xp", 0.0, T, False)
    stroke_out = math.isfinite(rec.t_arr)
    v3max, t_v3max = sol.extreme("v3", 0.0, T, True)
    ftmax, t_ftmax = sol.extreme("FT", m.t_start, T, True)
    fumin, t_fumin = sol.extreme("Fu", m.t_start, T, False)
    te = [sol.extreme(q, 0.0, T, False) + (x,) for q, x in zip(("Te1", "Te2"), fb.x_ref)]
    te_min = min(te, key=lambda r: r[0])
    return dict(
        max_clearance=cmax,
        time_of_max_clearance=t_cmax,
        min_clearance=cmin,
        time_of_min_clearance=t_cmin,
        final_clearance=final_c,
        time_of_first_fall=t_fall,
        time_of_recontact=t_rc,
        recontact_speed=v_rc,
        highest_piston_displacement=xpmax,
        time_of_highest_piston_displacement=t_xpmax,
        lowest_piston_displacement=xpmin,
        time_of_lowest_piston_displacement=t_xpmin,
        initial_piston_displacement=rec.xp0,
        stroke_out=stroke_out,
        time_of_stroke_out=rec.t_arr if stroke_out else nan,
        stroke_out_speed=rec.arr_speed if stroke_out else nan,
        max_lmrp_up_velocity=v3max,
        time_of_max_lmrp_up_velocity=t_v3max,
        max_tensioner_force=ftmax,
        time_of_max_tensioner_force=t_ftmax,
        min_tensioner_force=fumin,
        time_of_min_tensioner_force=t_fumin,
        min_effective_tension=te_min[0],
        time_of_min_effective_tension=te_min[1],
        depth_of_min_effective_tension=te_min[2],
        connected_effective_tension=rec.FT0m - fb.wL - fb.mud_term,  # E7.4, R3.1
        top_tension=fb.T_set,
        reference_top_tension=fb.T_ref,
        dynamic_tension_limit=m.DTL,
        overpull=fb.R,
        release_force=R0,
        lift_off=R0 > 0.0,
        equilibrium_piston_displacement=fb.xp_eq,
        equilibrium_clearance=fb.c_eq,
        ars_coefficient=fb.c_res,
        ars_energy=float(sol(T)[8]),
        static_elongation=-fb.u_BOP,
        tensioner_stiffness=fb.K,
        natural_periods=fb.natural_periods,
        rod_end_precharge=fb.p_h0,
    )


def _first_up_arrival(m: RigModel, sol: RigSolution, rec) -> float:
    """``t_up``: the first arrival at ``x_up`` (∞ if none), also after a bottom arrival."""
    if rec.arr_side == "up":
        return rec.t_arr
    if rec.arr_side == "down":
        t = sol.crossing("xp", m.x_up, rec.t_arr, m.T, 1)
        return math.inf if math.isnan(t) else t
    return math.inf


def _rig_outputs(m: RigModel, sol: RigSolution, rec, t_fall: float) -> dict:
    """The recoil-window outputs of R4.3-R4.5 over ``[0, t_w]``."""
    fb, T_r = m.fb, m.T_r
    nan = math.nan
    t_w = min(T_r, rec.t_arr)
    t_up = _first_up_arrival(m, sol, rec)
    if math.isnan(t_fall) or t_fall >= t_w:
        cmin_rig = sol.point(t_w)[_Q["c"]]
    else:
        cmin_rig = sol.extreme("c", t_fall, t_w, False)[0]
    top_out = rec.arr_side == "up" and rec.t_arr <= T_r
    v_top = rec.arr_speed if top_out else 0.0
    te = {
        name: sol.extreme(q, 0.0, t_w, False) + (x,)
        for name, q, x in zip(("L3", "2L3", "LMRP"), ("Te1", "Te2", "TeL"), fb.x_ref + (fb.L,))
    }
    te_min = min(te.values(), key=lambda r: r[0])
    if m.trigger == "velocity":
        tmc = m.v_trig - fb.A * fb.omega / (1.0 + 2.0 * fb.K / fb.Kr)
    elif m.trigger == "stroke":
        tmc = m.x_trig - fb.A / (1.0 + 2.0 * fb.K / fb.Kr)
    else:
        tmc = nan
    locks_w = [x for t, x in rec.locks if t <= t_w]
    first_lock = rec.locks[0] if rec.locks else (nan, nan)
    t_c = m.t_c if (m.anti_recoil and m.t_c is not None) else nan
    return dict(
        t_w=t_w,
        time_of_first_up_arrival=t_up,
        minimum_tension=m.T_min,
        overpull_after_eds=m.R_after,
        unit_dtl=m.unit_dtl,
        lock_relief_force=m.F_hi,
        active_units=m.N_act,
        stroke_limit_up=m.x_up,
        stroke_limit_down=m.x_down,
        rig_data_fallbacks=m.fallbacks,
        ars_opening=m.ars_opening,
        trigger_margin_connected=tmc,
        time_of_ars_trigger=rec.t_trigger,
        time_of_ars_closure=t_c,
        time_of_isolation=rec.t_iso,
        isolation_piston_displacement=rec.x_iso,
        time_of_lock=first_lock[0],
        lock_piston_displacement=first_lock[1],
        lock_piston_displacement_last=locks_w[-1] if locks_w else nan,
        lock_slips=sum(1 for t, _ in rec.slips if t <= t_w),
        top_out_arrival=top_out,
        time_of_top_out=rec.t_arr if top_out else nan,
        top_out_speed=v_top,
        top_out_energy=0.5 * sum(fb.m) * v_top**2,
        max_ring_up_velocity=sol.extreme("v1", 0.0, t_w, True)[0],
        max_unit_force=sol.extreme("FTu", m.t_start, t_w, True)[0],
        min_clearance_rig=cmin_rig,
        highest_piston_displacement_rig=sol.extreme("xp", 0.0, t_w, True)[0],
        lowest_piston_displacement_rig=sol.extreme("xp", 0.0, min(T_r, t_up), False)[0],
        min_tensioner_force_rig=sol.extreme("Fu", m.t_start, t_w, False)[0],
        max_lmrp_up_velocity_rig=sol.extreme("v3", 0.0, t_w, True)[0],
        ars_energy_rig=float(sol(t_w)[8]),
        min_effective_tension_L3=te["L3"][0],
        min_effective_tension_2L3=te["2L3"][0],
        min_effective_tension_LMRP=te["LMRP"][0],
        min_effective_tension_rig=te_min[0],
        time_of_min_effective_tension_rig=te_min[1],
        depth_of_min_effective_tension_rig=te_min[2],
    )


def _settled(m: RigModel, sol: RigSolution, rec) -> dict:
    """Settled state of R4.2 with ``settled_end_state``, ``end_state_reached`` and the note
    (readings 7, 8)."""
    fb, T_r = m.fb, m.T_r
    arrived = rec.t_arr <= T_r
    triggered = m.anti_recoil and m.t_c is not None
    c_v_end = m.phi * fb.c_res if triggered else 0.0
    note = "stroke limit reached before the end state" if arrived else ""
    engaged = m.end_state == "lock" and rec.locks and rec.locks[0][0] <= T_r
    if engaged:
        kind = "lock"
        t_w = min(T_r, rec.t_arr)
        if sol.mode_at(T_r).tmode == LOCKED and not arrived:
            st = settled_lock(m, [x for t, x in rec.locks if t <= t_w][-1])
        else:
            st = {k: math.nan for k in settled_lock(m, 0.0)}
            st["near_resonance"], st["periods"] = False, ()
            note = note or "lock slipping at the end of the recoil window"
        reached = not arrived and not math.isnan(st["xp_set"])
    elif m.end_state == "isolate" and rec.t_iso <= T_r:
        kind = "isolate"
        st = settled_soft(m, lambda x: m._gas_iso(x, m.branch_of(x, FREE_ISO)), c_v_end)
        reached = not arrived
    else:
        kind = "none"
        st = settled_soft(m, lambda x: fb.f_gas(x), c_v_end)
        reached = m.end_state == "none" and not arrived
        if not note and m.end_state != "none":
            if not triggered:
                note = "trigger never fired"
            elif m.end_state == "lock":
                note = "lock not engaged in the recoil window"
            else:
                note = "isolation after the recoil window"
    return dict(
        settled_end_state=kind,
        end_state_reached=bool(reached),
        end_state_note=note,
        settled_piston_displacement=st["xp_set"],
        settled_stroke_amplitude=st["a_p"],
        settled_stroke_amplitude_undamped=st["a_p_undamped"],
        settled_near_resonance=bool(st["near_resonance"]),
        settled_natural_period=st["T_n"],
        settled_periods=st["periods"],
        settled_clearance_mean=st["c_set"],
        settled_clearance_amplitude=st["a_c"],
        settled_reaction_min=st["reaction_min"],
        settled_reaction_max=st["reaction_max"],
    )


def _simulated_end_mean_xp(m: RigModel, sol: RigSolution) -> float:
    """Mean of xp over the last heave period of the run (R4.2 diagnostic), trapezoidal."""
    lo = max(0.0, m.T - 2.0 * math.pi / m.fb.omega)
    ts, xs = [], []
    for _, t, q in sol.window(lo, m.T):
        ts.append(t)
        xs.append(q[:, _Q["xp"]])
    t, x = np.concatenate(ts), np.concatenate(xs)
    return float(np.trapezoid(x, t) / (t[-1] - t[0]))


def _tangencies(m: RigModel, sol: RigSolution, rec) -> dict:
    """The near-tangencies that R10.3 excludes from a comparison (True = excluded)."""
    T, T_r = m.T, m.T_r
    free = (FREE, FREE_ISO)
    ext = sol.local_extrema("xp", 0.0, T)
    after = [e for e in ext if e[0] > rec.t_arr][:1]
    ext = [e for e in ext if e[0] <= rec.t_arr] + after
    arrival = any(abs(v - m.x_up) < 1e-3 or abs(v - m.x_down) < 1e-3 for _, v in ext)
    trigger = False
    if m.anti_recoil and m.trigger != "eds":
        hi = T if math.isnan(rec.t_trigger) else rec.t_trigger
        name, level, tol = (
            ("xpd", m.v_trig, 2e-3)
            if m.trigger == "velocity"
            else (
                "xp",
                m.x_trig,
                1e-3,
            )
        )
        trigger = any(abs(v - level) < tol for _, v in sol.local_extrema(name, 0.0, hi))
    engagement = band = False
    if not math.isnan(rec.t_arm):
        hi = min(rec.locks[0][0] if rec.locks else T, rec.t_arr, T)

        def armed(md):
            return md.tmode in free and md.armed

        engagement = any(abs(v) < 2e-3 for _, v in sol.local_extrema("xpd", rec.t_arm, hi, armed))
        tops = sol.local_extrema("xp", rec.t_arm, hi, armed)
        engagement |= any(abs(v - rec.xp0) < 1e-3 for _, v in tops)
        if rec.locks:
            engagement |= abs(rec.locks[0][1] - rec.xp0) < 1e-3
        band = any(
            abs(v - m.F_lo) < 5e3 or abs(v - m.F_hi) < 5e3
            for _, v in sol.local_extrema("RL", 0.0, T, lambda md: md.tmode == LOCKED)
        )
        band |= any(
            abs(v) < 2e-3
            for _, v in sol.local_extrema("xpd", 0.0, T, lambda md: md.tmode in (3, 4))
        )
    return dict(
        arrival=bool(arrival),
        arrival_near_window_end=abs(rec.t_arr - T_r) < 0.05,
        trigger=bool(trigger),
        engagement=bool(engagement),
        band=bool(band),
        lock_near_window_end=any(abs(t - T_r) < 0.05 for t, _ in rec.locks),
    )


# --------------------------------------------------------------------------------------
# Checks (R4.3, R1.5 / E8)
# --------------------------------------------------------------------------------------
def _settled_checks(m: RigModel, out: dict, clearance_margin: float, ssm: float) -> dict:
    """(value, limit, margin) of settled_stroke, settled_clearance, settled_lock."""
    nan = math.nan
    xs, ap = out["settled_piston_displacement"], out["settled_stroke_amplitude"]
    if out["end_state_reached"]:
        up, down = m.x_up - xs - ap, xs - ap - m.x_down
        if up <= down:
            stroke = (xs + ap, m.x_up - ssm, up - ssm)
        else:
            stroke = (xs - ap, m.x_down + ssm, down - ssm)
    else:
        stroke = (nan, nan, nan)
    cmin = out["settled_clearance_mean"] - out["settled_clearance_amplitude"]
    clearance = (cmin, clearance_margin, cmin - clearance_margin)
    if out["settled_end_state"] == "lock":
        rmin, rmax = out["settled_reaction_min"], out["settled_reaction_max"]
        lo, hi = rmin - m.F_lo, m.F_hi - rmax
        if math.isnan(lo):
            lock = (nan, nan, nan)
        elif lo <= hi:
            lock = (rmin, m.F_lo, lo)
        else:
            lock = (rmax, m.F_hi, hi)
    else:
        lock = None  # not applicable: passes with NaN value, limit and margin
    return dict(settled_stroke=stroke, settled_clearance=clearance, settled_lock=lock)


def tension_setting(m: RigModel) -> tuple[float, float, float]:
    """(value ``T_set``, governing limit, margin) of the precondition ``tension_setting``
    (R2.2): window ``[T_min, setting_dtl_fraction·DTL]``."""
    T_set, f_dtl = m.fb.T_set, m.rig.setting_dtl_fraction * m.DTL
    if T_set - m.T_min <= f_dtl - T_set:
        return T_set, m.T_min, T_set - m.T_min
    return T_set, f_dtl, f_dtl - T_set


def _rig_checks(m: RigModel, out: dict, lim: dict) -> dict:
    v = out
    checks = dict(
        tension_setting=tension_setting(m),
        clearance=(
            v["min_clearance_rig"],
            lim["clearance_margin"],
            v["min_clearance_rig"] - lim["clearance_margin"],
        ),
        top_out=(
            v["top_out_speed"],
            lim["top_out_speed_limit"],
            lim["top_out_speed_limit"] - v["top_out_speed"],
        ),
        stroke_down=(
            v["lowest_piston_displacement_rig"],
            m.x_down,
            v["lowest_piston_displacement_rig"] - m.x_down,
        ),
        max_unit_tension=(v["max_unit_force"], m.unit_dtl, m.unit_dtl - v["max_unit_force"]),
        min_tension=(
            v["min_tensioner_force_rig"],
            lim["tensioner_force_limit"],
            v["min_tensioner_force_rig"] - lim["tensioner_force_limit"],
        ),
        effective_tension=(
            v["min_effective_tension_rig"],
            lim["effective_tension_limit"],
            v["min_effective_tension_rig"] - lim["effective_tension_limit"],
        ),
        connected_tension=(
            v["connected_effective_tension"],
            lim["effective_tension_limit"],
            v["connected_effective_tension"] - lim["effective_tension_limit"],
        ),
        lmrp_velocity=(
            v["max_lmrp_up_velocity_rig"],
            lim["lmrp_velocity_limit"],
            lim["lmrp_velocity_limit"] - v["max_lmrp_up_velocity_rig"],
        ),
    )
    checks.update(_settled_checks(m, out, lim["clearance_margin"], lim["settled_stroke_margin"]))
    return checks


def _engineering_checks(m: RigModel, out: dict, lim: dict) -> dict:
    """E8's eight checks exactly as E8 defines them, on the governing stroke limits (R1.5)."""
    v = out
    return dict(
        clearance=(
            v["min_clearance"],
            lim["clearance_margin"],
            v["min_clearance"] - lim["clearance_margin"],
        ),
        stroke_up=(
            v["highest_piston_displacement"],
            m.x_up,
            m.x_up - v["highest_piston_displacement"],
        ),
        stroke_down=(
            v["lowest_piston_displacement"],
            m.x_down,
            v["lowest_piston_displacement"] - m.x_down,
        ),
        max_tension=(v["max_tensioner_force"], m.DTL, m.DTL - v["max_tensioner_force"]),
        min_tension=(
            v["min_tensioner_force"],
            lim["tensioner_force_limit"],
            v["min_tensioner_force"] - lim["tensioner_force_limit"],
        ),
        effective_tension=(
            v["min_effective_tension"],
            lim["effective_tension_limit"],
            v["min_effective_tension"] - lim["effective_tension_limit"],
        ),
        connected_tension=(
            v["connected_effective_tension"],
            lim["effective_tension_limit"],
            v["connected_effective_tension"] - lim["effective_tension_limit"],
        ),
        lmrp_velocity=(
            v["max_lmrp_up_velocity"],
            lim["lmrp_velocity_limit"],
            lim["lmrp_velocity_limit"] - v["max_lmrp_up_velocity"],
        ),
    )


def _check_columns(checks: dict, order: tuple) -> dict:
    """``limit_/margin_/pass_<k>``, ``safe``, ``failed_checks`` (a NaN margin fails; a
    not-applicable ``settled_lock`` (None) passes with NaN, R4.3)."""
    out, failed = {}, []
    for k in order:
        c = checks[k]
        if c is None:
            out[f"limit_{k}"], out[f"margin_{k}"], out[f"pass_{k}"] = math.nan, math.nan, True
            out[f"value_of_{k}"] = math.nan
            continue
        value, limit, margin = c
        ok = bool(margin >= 0.0)  # NaN -> False
        out[f"limit_{k}"], out[f"margin_{k}"], out[f"pass_{k}"] = float(limit), float(margin), ok
        out[f"value_of_{k}"] = float(value)
        if not ok:
            failed.append(k)
    out["safe"] = not failed
    out["failed_checks"] = ",".join(failed)
    return out


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------
#: The study factors of the reference (base spec §7, E9.1) and their defaults.
FACTOR_DEFAULTS = dict(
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
)
#: The options (E9.2 with R1.2's DTL, R9) at their force-balance defaults.
OPTION_DEFAULTS = dict(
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
    ars_trigger="eds",
    ars_trigger_velocity=2.0,
    ars_trigger_stroke=2.0,
    ars_end_state="none",
    ars_end_delay=0.0,
    units_lost_at_eds=0,
    telescopic_joint_stroke=None,
    recoil_window=None,
    criteria="rig",
)
#: The check limits (E8, R4.3) at their defaults.
LIMIT_DEFAULTS = dict(
    clearance_margin=1.0,
    tensioner_force_limit=0.0,
    effective_tension_limit=0.0,
    lmrp_velocity_limit=5.0,
    top_out_speed_limit=0.5,
    settled_stroke_margin=0.0,
)


def _split_keywords(kw: dict) -> tuple[dict, dict, dict]:
    unknown = set(kw) - set(FACTOR_DEFAULTS) - set(OPTION_DEFAULTS) - set(LIMIT_DEFAULTS)
    if unknown:
        raise TypeError(f"unknown keyword(s): {sorted(unknown)}")
    pick = lambda d: {k: kw.get(k, v) for k, v in d.items()}  # noqa: E731
    return pick(FACTOR_DEFAULTS), pick(OPTION_DEFAULTS), pick(LIMIT_DEFAULTS)


def rig_model(params=None, **kw) -> RigModel:
    """The :class:`RigModel` of one sample (derived values only, no integration); keywords
    as :func:`reference_rig`."""
    factors, options, _ = _split_keywords(kw)
    return RigModel(params, factors=factors, options=options)


def reference_rig(
    params=None, *, rtol=1e-9, atol=1e-9, max_step=0.02, grid_step=0.002, **kw
) -> dict:
    """Integrate one sample of the rig step (R1-R4 on E1-E8) and evaluate its outputs.

    Parameters
    ----------
    params : None, dict or object
        Parameter values with the ``RecoilParameters`` field names, the rig fields of R1.1
        included (``dtl_per_unit``, ``setting_dtl_fraction``, ``accumulator_gas_volume``,
        ``lock_relief_fraction``, ``lock_floor_force``, ``max_arm_time``,
        ``full_bore_diameter``); None is :data:`RIG_TABLE`.
    rtol, atol, max_step, grid_step
        DOP853 tolerances and maximum step [s], and the metric grid [s] (R10.1).
    **kw
        :data:`FACTOR_DEFAULTS` (the study factors, ``ars_delay`` in [-max_arm_time, ∞)
        with ``"eds"``, R9) [deg, m, m, rad/s, -, m, m, -, kg/m^3, s, s, m];
        :data:`OPTION_DEFAULTS` (as ``engineering_reference.reference_force_balance``
        except ``dynamic_tension_limit``: None = the rating ``dtl_per_unit·N_u``,
        ``"derived"`` = ``T_ref/0.9``, or a number [N], R1.2; the rig keywords of R9,
        ``recoil_window`` None: reading 5); :data:`LIMIT_DEFAULTS` (the check limits).

    Returns
    -------
    dict
        The R9 outputs the reference defines, E9.4's outputs (E's meaning and window), the
        chosen table's ``limit_/margin_/pass_<k>`` (plus ``value_of_<k>``), ``safe``,
        ``failed_checks``, ``criteria``, ``check_tables`` (both tables); the reference's
        own names (``t_trigger``, ``t_closure``, ``t_isolation``, ``xp_isolation``,
        ``t_lock``, ``xp_lock``, ``xp_lock_last``) and diagnostics: ``t_w``,
        ``t_arrival``, ``arrival_side``, ``ars_energy_rig`` (over ``[0, t_w]``), ``locks``
        [(t, x_L)], ``slips`` [(t, "up"|"down")], ``tangency`` (R10.3's exclusions,
        ``near_tangency`` any of them), ``model``, ``solution`` (:class:`RigSolution`),
        ``record``, ``n_segments``.
    """
    factors, options, limits = _split_keywords(kw)
    criteria = options["criteria"]
    m = RigModel(params, factors=factors, options=options)
    if not m.fb.mud_on_riser:  # the column acts on the effective tension only
        m.fb.solve_column(m.T, rtol, 1e-11)
    at = np.array([float(atol)] * 8 + [1e-3])
    segments, rec = _integrate(m, rtol, at, max_step)
    sol = RigSolution(m, segments, grid_step)
    out = _e_outputs(m, sol, rec)
    out.update(_rig_outputs(m, sol, rec, out["time_of_first_fall"]))
    out.update(_settled(m, sol, rec))
    limits = {k: float(v) for k, v in limits.items()}
    rig = _rig_checks(m, out, limits)
    nan = math.nan
    out["settled_stroke_extreme"] = rig["settled_stroke"][0]
    out["settled_clearance_min"] = rig["settled_clearance"][0]
    out["settled_reaction_extreme"] = nan if rig["settled_lock"] is None else rig["settled_lock"][0]
    tables = dict(
        rig=_check_columns(rig, RIG_CHECKS),
        engineering=_check_columns(_engineering_checks(m, out, limits), ENGINEERING_CHECKS),
    )
    out.update(tables[criteria])
    out["check_tables"] = tables  # both tables (R1.5: criteria selects the table only)
    tang = _tangencies(m, sol, rec)
    out.update(
        criteria=criteria,
        simulated_end_mean_xp=_simulated_end_mean_xp(m, sol),
        t_trigger=out["time_of_ars_trigger"],
        t_closure=out["time_of_ars_closure"],
        t_isolation=out["time_of_isolation"],
        xp_isolation=out["isolation_piston_displacement"],
        t_lock=out["time_of_lock"],
        xp_lock=out["lock_piston_displacement"],
        xp_lock_last=out["lock_piston_displacement_last"],
        t_arrival=rec.t_arr,
        arrival_side=rec.arr_side,
        locks=list(rec.locks),
        slips=list(rec.slips),
        tangency=tang,
        near_tangency=any(tang.values()),
        K_iso=m.K_iso,
        status="ok",
        model=m,
        solution=sol,
        n_segments=len(segments),
        record=rec,
    )
    return out
