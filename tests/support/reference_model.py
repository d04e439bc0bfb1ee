"""Independent reference implementation of the riser recoil model (test oracle).

Written from ``/work/shared/model-spec.md`` §1-§6 only (Wang & Gao 2019, Ocean Eng. 189,
106406; equation numbers are the paper's). It shares no code with ``recoil_uq.model``
(``recoil_uq.model.solver``, ``recoil_uq.model.physics``): the point is that the two
implementations agree independently.

Public functions
----------------
``reference_solve``      one sample, scalar Python + ``scipy.integrate.solve_ivp(DOP853)`` on the
                         full state [u1, u2, u3, v1, v2, v3, Lm, vm] (riser + mud column).
``modal_exact_linear``   closed-form (modal) solution of the linear, drag-free, mud-free model.
``TABLE1``               the spec §1 parameter values, hard-coded (tests check they equal
                         ``recoil_uq.model.params.wang_gao_2019``).

Numerical treatment of the mud column (spec §4)
-----------------------------------------------
The Darcy factor jumps at Re = 2300. Re depends on the column velocity v only, so the four
switching velocities v_c = 2300 nu / D (seawater/mud x annulus/pipe) split v into five
intervals. The column is integrated piecewise with the regime frozen in each piece (smooth
right-hand side) and terminal events at the interval ends; integration restarts in the new
regime. Where the acceleration points back towards the switch from both sides (a sliding
mode) the Filippov solution is used: v held at v_c, forces blended so that dv/dt = 0.
This does occur inside the spec §7 ranges (Dro = 0.4826 m, L >= 1750 m, printed friction:
at the mud/pipe switch v ~ 2.1 m/s, t ~ 480-830 s, for 0.2-2 s), so it matters for the
discharge time only; a naive integration chatters there (millions of steps) but converges
to the same discharge time within 1e-7 s. Lm = 0 ends the discharge; afterwards all mud
forces are zero (spec §4).

All quantities SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

__all__ = ["TABLE1", "reference_solve", "modal_exact_linear"]

#: Spec §1 (Table 1 reconstructed), field names as in ``recoil_uq.model.params.RecoilParameters``.
TABLE1 = SimpleNamespace(
    water_depth=3000.0,
    riser_outer_diameter=0.5334,
    riser_inner_diameter=0.4826,
    drill_pipe_outer_diameter=0.127,
    drill_pipe_inner_diameter=0.10862,
    riser_inner_roughness=9.37e-5,
    drill_pipe_outer_roughness=2.06e-4,
    drill_pipe_inner_roughness=3.84e-4,
    rod_end_pressure=11.2e6,
    rear_end_pressure=1.0e5,
    rod_end_volume=6.0,
    rear_end_volume=2.25,
    tensioner_count=3.0,
    rod_end_area=0.2048,
    rear_end_area=0.2463,
    polytropic_exponent=1.3,
    over_tension_coefficient=0.35,
    tensioner_mass=38842.0,
    lmrp_mass=103255.0,
    buoyancy_length=2024.2,
    buoyancy_mass_per_length=9.38,
    steel_density=7850.0,
    seawater_density=1025.0,
    mud_density=1400.0,
    steel_modulus=2.1e11,
    mud_viscosity=1e-4,
    seawater_viscosity=1.15e-6,
    heave_amplitude=4.42,
    heave_frequency=math.pi / 10.0,
    stiffness_piston_range=4.42,
    tangential_drag_coefficient=0.015,
    gravity=9.81,
)

_RE_CRIT = 2300.0  # laminar below, Haaland at and above (spec §4)


class _GasVolumeEmptied(Exception):
    """A DAT gas volume reached zero or below (nonlinear DAT, spec §3)."""


# --------------------------------------------------------------------------------------
# Derived quantities of one sample (spec §2-§4)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Sample:
    # riser (spec §2)
    L: float
    Dro: float
    Dri: float
    EA: float
    M_line: float
    w: float
    F0: float
    dL: float
    Ke: float
    Kr: float
    m: tuple  # (m1, m2, m3), Eq. 6
    c_drag: float  # fDi = -c_drag * v|v|, Eq. 8
    # heave x0 = A sin(omega t + phase)
    A: float
    omega: float
    phase: float
    # DAT (spec §3)
    N: float
    phi: float
    pli: float
    Vhi: float
    Vli: float
    Ar: float
    Ap: float
    n: float
    k_factor: float
    Kt: float  # k_factor * max |xp|<=Sp K_DAT
    K0: float  # k_factor * K_DAT(0)
    F_DAT0: float
    # mud column (spec §4)
    rho_w: float
    rho_m: float
    g: float
    Aa: float
    Ain: float
    A_col: float
    Dh: float
    Dsi: float
    terms: tuple  # wall-force terms, see _mud_terms
    v_switch: tuple  # sorted switching velocities


def _get(params: Any, name: str) -> float:
    return float(getattr(params if params is not None else TABLE1, name))


def _f_dat(s: _Sample | SimpleNamespace, xp: float) -> float:
    """Total DAT force of N tensioners, Eq. 3 / spec §3 [N]. Raises if a gas volume <= 0."""
    vh = s.Vhi + s.Ar * xp
    vl = s.Vli - s.Ap * xp
    if vh <= 0.0 or vl <= 0.0:
        raise _GasVolumeEmptied("rod end" if vh <= 0.0 else "rear end")
    return s.N * (s.phi * (s.Vhi / vh) ** s.n * s.Ar - s.pli * (s.Vli / vl) ** s.n * s.Ap)


def _k_dat(s: _Sample | SimpleNamespace, xp: float) -> float:
    """DAT stiffness K_DAT = -dF_DAT/dxp, Eq. 4 / App. B / spec §3 [N/m]."""
    vh = s.Vhi + s.Ar * xp
    vl = s.Vli - s.Ap * xp
    return (
        s.N
        * s.n
        * (
            s.phi * s.Ar**2 * s.Vhi**s.n / vh ** (s.n + 1)
            + s.pli * s.Ap**2 * s.Vli**s.n / vl ** (s.n + 1)
        )
    )


def _mud_terms(
    p: Any, Dri: float, Dso: float, Dsi: float, Aa: float, Ain: float, annulus_divisor: float
) -> tuple:
    """The six wall-force terms of App. A (A-1, A-2), each as a tuple
    ``(area, rho, nu, fluid, D, eps, divisor, v_crit, on_riser)`` with
    ``force = area * rho * f(Re) * v|v| * L_fluid / (divisor * D)``, Re = |v| D / nu.
    fluid 0 = seawater (L_fluid = Lw), 1 = mud (L_fluid = Lm)."""
    Dh = Dri - Dso
    rw, rm = _get(p, "seawater_density"), _get(p, "mud_density")
    nw, nm = _get(p, "seawater_viscosity"), _get(p, "mud_viscosity")
    e1 = _get(p, "riser_inner_roughness")
    e2 = _get(p, "drill_pipe_outer_roughness")
    e3 = _get(p, "drill_pipe_inner_roughness")
    terms = []
    for fluid, rho, nu in ((0, rw, nw), (1, rm, nm)):
        terms.append((Aa, rho, nu, fluid, Dh, e1, annulus_divisor, _RE_CRIT * nu / Dh, True))  # fr
        terms.append((Aa, rho, nu, fluid, Dh, e2, annulus_divisor, _RE_CRIT * nu / Dh, False))  # fd
        terms.append((Ain, rho, nu, fluid, Dsi, e3, 2.0, _RE_CRIT * nu / Dsi, False))  # fp
    return tuple(terms)


def _build_sample(
    params,
    *,
    phase_deg,
    water_depth,
    heave_amplitude,
    heave_frequency,
    dat_stiffness_factor,
    riser_outer_diameter,
    riser_wall_thickness,
    mud_friction,
) -> _Sample:
    p = params
    L = _get(p, "water_depth") if water_depth is None else float(water_depth)
    Dro0, Dri0 = _get(p, "riser_outer_diameter"), _get(p, "riser_inner_diameter")
    Dro = Dro0 if riser_outer_diameter is None else float(riser_outer_diameter)
    wall = (Dro0 - Dri0) / 2.0 if riser_wall_thickness is None else float(riser_wall_thickness)
    Dri = Dro - 2.0 * wall  # spec §7
    Dso, Dsi = _get(p, "drill_pipe_outer_diameter"), _get(p, "drill_pipe_inner_diameter")
    rho_s, rho_w, rho_m = (_get(p, k) for k in ("steel_density", "seawater_density", "mud_density"))
    g = _get(p, "gravity")
    gam = _get(p, "over_tension_coefficient")

    # Spec §2: riser, App. C
    A_s = math.pi / 4.0 * (Dro**2 - Dri**2)
    EA = _get(p, "steel_modulus") * A_s
    ms = (rho_s - rho_w) * A_s
    M_line = ms * L + _get(p, "buoyancy_mass_per_length") * _get(p, "buoyancy_length")
    w = M_line * g / L
    F0 = (1.0 + gam) * w * L
    dL = (F0 * L - w * L**2 / 2.0) / EA  # C-3
    Ke = (gam**2 + gam + 1.0 / 3.0) / (gam**2 + gam + 0.25) * EA / L  # C-5
    Kr = 2.0 * Ke  # C-8
    m = (
        M_line / 3.0 + _get(p, "tensioner_mass"),
        M_line / 3.0,
        M_line / 3.0 + _get(p, "lmrp_mass"),
    )  # Eq. 6
    c_drag = math.pi / 2.0 * rho_w * Dro * _get(p, "tangential_drag_coefficient") * L / 3.0

    # Spec §3: DAT
    dat = SimpleNamespace(
        N=_get(p, "tensioner_count"),
        phi=_get(p, "rod_end_pressure"),
        pli=_get(p, "rear_end_pressure"),
        Vhi=_get(p, "rod_end_volume"),
        Vli=_get(p, "rear_end_volume"),
        Ar=_get(p, "rod_end_area"),
        Ap=_get(p, "rear_end_area"),
        n=_get(p, "polytropic_exponent"),
    )
    Sp = _get(p, "stiffness_piston_range")
    k_factor = float(dat_stiffness_factor)
    # K_DAT is a sum of two convex functions of xp, so its maximum over |xp| <= Sp is at an
    # end point; the grid contains both end points (and guards the argument).
    Kt = k_factor * max(_k_dat(dat, x) for x in np.linspace(-Sp, Sp, 2001))
    K0 = k_factor * _k_dat(dat, 0.0)

    # Spec §4: mud column
    Aa = math.pi * ((Dri / 2.0) ** 2 - (Dso / 2.0) ** 2)
    Ain = math.pi * (Dsi / 2.0) ** 2
    if mud_friction == "printed":
        ann_div = 1.0  # dp = rho v^2 f L / Dh (A-2 as printed)
    elif mud_friction == "darcy":
        ann_div = 2.0  # dp = rho v^2 f L / (2 Dh) (textbook)
    else:
        raise ValueError(f"mud_friction must be 'printed' or 'darcy', got {mud_friction!r}")
    terms = _mud_terms(p, Dri, Dso, Dsi, Aa, Ain, ann_div)
    v_switch = tuple(sorted({t[7] for t in terms}))

    return _Sample(
        L=L,
        Dro=Dro,
        Dri=Dri,
        EA=EA,
        M_line=M_line,
        w=w,
        F0=F0,
        dL=dL,
        Ke=Ke,
        Kr=Kr,
        m=m,
        c_drag=c_drag,
        A=_get(p, "heave_amplitude") if heave_amplitude is None else float(heave_amplitude),
        omega=_get(p, "heave_frequency") if heave_frequency is None else float(heave_frequency),
        phase=math.radians(float(phase_deg)),
        N=dat.N,
        phi=dat.phi,
        pli=dat.pli,
        Vhi=dat.Vhi,
        Vli=dat.Vli,
        Ar=dat.Ar,
        Ap=dat.Ap,
        n=dat.n,
        k_factor=k_factor,
        Kt=Kt,
        K0=K0,
        F_DAT0=_f_dat(dat, 0.0),
        rho_w=rho_w,
        rho_m=rho_m,
        g=g,
        Aa=Aa,
        Ain=Ain,
        A_col=Aa + Ain,
        Dh=Dri - Dso,
        Dsi=Dsi,
        terms=terms,
        v_switch=v_switch,
    )


def _stiffness_mass(s: _Sample, k_top: float) -> tuple[np.ndarray, np.ndarray]:
    """K and M of the linear three-mass system (Eq. 5-7) with top spring ``k_top``."""
    Kr = s.Kr
    K = np.array([[k_top + Kr, -Kr, 0.0], [-Kr, 2.0 * Kr, -Kr], [0.0, -Kr, Kr]])
    return K, np.diag(s.m)


# --------------------------------------------------------------------------------------
# Mud column (spec §4, Eq. 1, App. A)
# --------------------------------------------------------------------------------------
def _haaland(Re: float, eps: float) -> float:
    """Darcy friction factor, Haaland (A-3): 1/sqrt f = -1.8 log10[6.9/Re + (eps/3.7)^1.11]."""
    return (-1.8 * math.log10(6.9 / Re + (eps / 3.7) ** 1.11)) ** -2


def _mud_forces(s: _Sample, Lm: float, v: float, k: int) -> tuple[float, float, float]:
    """(Ff, total wall friction, Fend) [N] with the flow regime of velocity interval ``k``
    (term turbulent iff its switching velocity <= v_switch[k-1]). Positive = opposing v >= 0."""
    Lw = s.L - Lm
    vthr = s.v_switch[k - 1] if k > 0 else -math.inf  # k = 0: all laminar
    av = abs(v)
    ff = tot = 0.0
    for area, rho, nu, fluid, D, eps, div, vc, on_riser in s.terms:
        Lf = Lm if fluid else Lw
        if vc <= vthr:  # turbulent: f(Re) v|v|
            fv = _haaland(av * D / nu, eps) * v * av
        else:  # laminar: (64/Re) v|v| = 64 nu v / D, written without 1/Re (v = 0 at start)
            fv = 64.0 * nu * v / D
        force = area * rho * fv * Lf / (div * D)
        tot += force
        if on_riser:
            ff += force
    fend = 0.5 * s.rho_m * s.A_col * v * av
    return ff, tot, fend


def _mud_accel(s: _Sample, Lm: float, v: float, k: int) -> tuple[float, float, float]:
    """(dv/dt, Ff, Fend) of the whole fluid column, Eq. 1 / A-4 / A-5."""
    ff, tot, fend = _mud_forces(s, Lm, v, k)
    drive = (s.rho_m - s.rho_w) * s.g * Lm * s.A_col
    mass = (s.rho_w * (s.L - Lm) + s.rho_m * Lm) * s.A_col
    return (drive - tot - fend) / mass, ff, fend


def _mud_rates(s: _Sample, Lm: float, v: float, mode: tuple) -> tuple[float, float, float, float]:
    """(dLm/dt, dv/dt, Ff, Fend) in a mud mode: ("interval", k), ("slide", k) or ("done",)."""
    kind = mode[0]
    if kind == "interval":
        a, ff, fend = _mud_accel(s, Lm, v, mode[1])
        return -v, a, ff, fend
    if kind == "slide":  # Filippov: v pinned to v_switch[k], blend so that dv/dt = 0
        k = mode[1]
        vc = s.v_switch[k]
        am, ffm, fe = _mud_accel(s, Lm, vc, k)
        ap, ffp, _ = _mud_accel(s, Lm, vc, k + 1)
        lam = ap / (ap - am)
        return -vc, 0.0, lam * ffm + (1.0 - lam) * ffp, fe
    return 0.0, 0.0, 0.0, 0.0  # discharged: no mud forces (spec §4)


def _mud_events(s: _Sample, mode: tuple, i_lm: int, i_v: int) -> list:
    """Terminal events that end a mud mode: [(fun, direction, tag), ...]."""
    out = []
    if mode[0] == "done":
        return out
    out.append((lambda t, y: y[i_lm], -1.0, ("discharged",)))
    if mode[0] == "interval":
        k = mode[1]
        if k < len(s.v_switch):
            vc = s.v_switch[k]
            out.append((lambda t, y, vc=vc: y[i_v] - vc, 1.0, ("up", k)))
        if k > 0:
            vc = s.v_switch[k - 1]
            out.append((lambda t, y, vc=vc: y[i_v] - vc, -1.0, ("down", k - 1)))
    else:  # sliding on switch k: ends when either side stops pushing towards it
        k = mode[1]
        vc = s.v_switch[k]
        out.append((lambda t, y: _mud_accel(s, y[i_lm], vc, k)[0], -1.0, ("leave_down", k)))
        out.append((lambda t, y: _mud_accel(s, y[i_lm], vc, k + 1)[0], 1.0, ("leave_up", k)))
    return out


def _next_mud_mode(s: _Sample, tag: tuple, Lm: float) -> tuple[tuple, float | None]:
    """Mode after a terminal mud event and the velocity to snap to (None = keep)."""
    if tag[0] == "discharged":
        return ("done",), None
    if tag[0] in ("leave_down", "leave_up"):
        k = tag[1]
        return ("interval", k if tag[0] == "leave_down" else k + 1), s.v_switch[k]
    k = tag[1]  # switch velocity index crossed
    vc = s.v_switch[k]
    am = _mud_accel(s, Lm, vc, k)[0]
    ap = _mud_accel(s, Lm, vc, k + 1)[0]
    if am > 0.0 and ap < 0.0:
        return ("slide", k), vc
    if am >= 0.0 and ap >= 0.0:
        return ("interval", k + 1), vc
    if am <= 0.0 and ap <= 0.0:
        return ("interval", k), vc
    return ("interval", k + 1 if tag[0] == "up" else k), vc  # repulsive switch: keep going


# --------------------------------------------------------------------------------------
# Piecewise integration
# --------------------------------------------------------------------------------------
class PiecewiseSolution:
    """Dense output over consecutive solve_ivp segments (restarts at regime switches).

    ``sol(t)`` -> state (8,) or (8, len(t)); ``segments`` = [(t0, t1, OdeSolution, mode)];
    ``t``, ``y``: all accepted steps (segment boundaries appear twice)."""

    def __init__(self, segments: list):
        self.segments = segments
        self.t = np.concatenate([seg[2].ts for seg in segments])
        self.y = np.concatenate([seg[2](seg[2].ts) for seg in segments], axis=1)
        self._ends = np.array([seg[1] for seg in segments])

    @property
    def t_min(self) -> float:
        return self.segments[0][0]

    @property
    def t_max(self) -> float:
        return self.segments[-1][1]

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        scalar = t.ndim == 0
        tt = np.atleast_1d(t)
        idx = np.minimum(np.searchsorted(self._ends, tt, side="left"), len(self.segments) - 1)
        out = np.empty((self.segments[0][2](self.segments[0][0]).shape[0], tt.size))
        for i in np.unique(idx):
            sel = idx == i
            out[:, sel] = self.segments[i][2](tt[sel])
        return out[:, 0] if scalar else out


def _integrate_pieces(
    rhs_factory, event_factory, next_mode, y0, t_end, mode0, i_v, rtol, atol, max_pieces=10000
):
    """Integrate from t = 0 to t_end, restarting at terminal (mode-changing) events.

    rhs_factory(mode) -> f(t, y); event_factory(mode) -> (terminal [(fun, dir, tag)],
    passive [fun]); next_mode(tag, y) -> (new mode or None = stop, velocity to snap y[i_v]
    to or None). Returns (segments, passive event records [(index, t, y)], final t, status)."""
    t, y, mode = 0.0, np.asarray(y0, float), mode0
    segments, records = [], []
    for _ in range(max_pieces):
        term, passive = event_factory(mode)
        evs = []
        for fun, direction, _tag in term:
            fun.terminal, fun.direction = True, direction
            evs.append(fun)
        for fun in passive:
            fun.terminal, fun.direction = False, 0.0
            evs.append(fun)
        try:
            sol = solve_ivp(
                rhs_factory(mode),
                (t, t_end),
                y,
                method="DOP853",
                rtol=rtol,
                atol=atol,
                dense_output=True,
                events=evs or None,
            )
        except _GasVolumeEmptied as exc:
            return segments, records, t, f"gas volume emptied ({exc}) after t = {t:.6g} s"
        if sol.status == -1:
            return segments, records, t, f"integration failed: {sol.message}"
        segments.append((t, float(sol.t[-1]), sol.sol, mode))
        nterm = len(term)
        for j in range(nterm, len(evs)):
            for te, ye in zip(sol.t_events[j], sol.y_events[j]):
                records.append((j - nterm, float(te), np.array(ye)))
        if sol.status == 0:
            return segments, records, float(sol.t[-1]), "ok"
        # which terminal event ended the piece
        t_new = float(sol.t[-1])
        hit = [j for j in range(nterm) if sol.t_events[j].size and sol.t_events[j][-1] == t_new]
        j = hit[0]
        tag = term[j][2]
        y = np.array(sol.y_events[j][-1])
        if tag[0] == "gas":
            return segments, records, t_new, f"gas volume emptied ({tag[1]}) at t = {t_new:.6g} s"
        mode, v_snap = next_mode(tag, y)
        t = t_new
        if mode is None or t >= t_end:
            return segments, records, t, "ok"
        if v_snap is not None:
            y[i_v] = v_snap
    return segments, records, t, "too many regime switches"


# --------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------
def _discharge(s: _Sample, rtol: float, atol: float) -> tuple[float, list]:
    """Time for Lm to reach 0 (spec §4), mud ODE [Lm, v] alone, no time limit; also the
    solution pieces [(t0, t1, OdeSolution, mode)]."""

    def rhs_factory(mode):
        def f(t, y):
            dlm, dv, _, _ = _mud_rates(s, y[0], y[1], mode)
            return np.array([dlm, dv])

        return f

    def event_factory(mode):
        return _mud_events(s, mode, 0, 1), []

    def next_mode(tag, y):
        if tag[0] == "discharged":
            return None, None  # stop: Lm = 0 reached
        return _next_mud_mode(s, tag, y[0])

    t_end = 1e3 * s.L  # a bound only; the terminal event Lm = 0 ends the integration
    segments, _, t, status = _integrate_pieces(
        rhs_factory, event_factory, next_mode, [s.L, 0.0], t_end, ("interval", 0), 1, rtol, atol
    )
    return (t if status == "ok" and t < t_end else math.nan), segments


def reference_solve(
    params=None,
    *,
    phase_deg=0.0,
    water_depth=None,
    heave_amplitude=None,
    heave_frequency=None,
    dat_stiffness_factor=1.0,
    riser_outer_diameter=None,
    riser_wall_thickness=None,
    duration=30.0,
    dat_model="linear",
    drag=True,
    mud_friction="printed",
    mud_friction_sign=-1.0,
    frontal_force_sign=-1.0,
    rtol=1e-9,
    atol=1e-11,
    compute_discharge_time=True,
    heave_sum=None,
) -> dict:
    """Integrate one sample of the three-mass recoil model (spec §5, Eqs. 5-8, 18) coupled
    with the whole-fluid-column mud discharge (spec §4, Eq. 1, App. A).

    ``params``: object with the ``RecoilParameters`` field names (None: :data:`TABLE1`).
    Factor arguments None take the base value (wall thickness base = (Dro - Dri)/2).
    ``heave_sum``: ``(omega, c, psi)`` arrays; the heave is then the sum of sinusoids
    ``x0(t) = Σ c_k sin(omega_k t + psi_k)`` in model time (seastate-spec Eq. 3.7 with the
    disconnect instant folded into psi), instead of A sin(ωt + φ).
    Returns a dict of the spec §6 metrics plus ``status``, ``Kt``, ``F_DAT0``,
    ``mode_shapes`` and ``solution`` (a :class:`PiecewiseSolution` of
    [u1, u2, u3, v1, v2, v3, Lm, vm]; None on failure). Extremes are located with events.
    """
    if dat_model not in ("linear", "nonlinear"):
        raise ValueError(f"dat_model must be 'linear' or 'nonlinear', got {dat_model!r}")
    s = _build_sample(
        params,
        phase_deg=phase_deg,
        water_depth=water_depth,
        heave_amplitude=heave_amplitude,
        heave_frequency=heave_frequency,
        dat_stiffness_factor=dat_stiffness_factor,
        riser_outer_diameter=riser_outer_diameter,
        riser_wall_thickness=riser_wall_thickness,
        mud_friction=mud_friction,
    )
    s_f, s_e = float(mud_friction_sign), float(frontal_force_sign)
    m1, m2, m3 = s.m
    Kr, Kt, A, om, ph = s.Kr, s.Kt, s.A, s.omega, s.phase
    cd = s.c_drag if drag else 0.0
    linear = dat_model == "linear"

    def x0(t):
        return A * math.sin(om * t + ph)

    def x0dot(t):
        return A * om * math.cos(om * t + ph)

    if heave_sum is not None:
        w_k, c_k, psi_k = (np.asarray(a, dtype=float).ravel() for a in heave_sum)

        def x0(t):  # noqa: F811  (the sea-state heave replaces the sinusoid)
            return float(np.dot(c_k, np.sin(w_k * t + psi_k)))

        def x0dot(t):  # noqa: F811
            return float(np.dot(c_k * w_k, np.cos(w_k * t + psi_k)))

    def f_top(xp):
        if linear:
            return -Kt * xp
        return s.k_factor * (_f_dat(s, xp) - s.F_DAT0)

    def rhs_factory(mode):
        def f(t, y):
            u1, u2, u3, v1, v2, v3, Lm, vm = y.tolist()
            dlm, dvm, ff, fend = _mud_rates(s, Lm, vm, mode)
            fm = s_f * ff / 3.0  # riser-wall friction, shared by the blocks (Eq. 2)
            a1 = (f_top(u1 - x0(t)) - Kr * (u1 - u2) - cd * v1 * abs(v1) + fm) / m1
            a2 = (Kr * (u1 - u2) - Kr * (u2 - u3) - cd * v2 * abs(v2) + fm) / m2
            a3 = (Kr * (u2 - u3) - cd * v3 * abs(v3) + fm + s_e * fend) / m3
            return np.array([v1, v2, v3, a1, a2, a3, dlm, dvm])

        return f

    def event_factory(mode):
        term = _mud_events(s, mode, 6, 7)
        if not linear:
            term.append((lambda t, y: s.Vhi + s.Ar * (y[0] - x0(t)), -1.0, ("gas", "rod end")))
            term.append((lambda t, y: s.Vli - s.Ap * (y[0] - x0(t)), -1.0, ("gas", "rear end")))
        f = rhs_factory(mode)
        passive = [
            lambda t, y: y[5],  # 0: dc/dt = v3 = 0 (clearance extremes)
            lambda t, y: y[3] - x0dot(t),  # 1: dxp/dt = 0 (piston extremes)
            lambda t, y: f(t, y)[5],  # 2: dv3/dt = 0 (LMRP velocity extremes)
        ]
        return term, passive

    def next_mode(tag, y):
        return _next_mud_mode(s, tag, y[6])

    K, M = _stiffness_mass(s, Kt if linear else s.K0)
    lam, modes = scipy.linalg.eigh(K, M)
    periods = 2.0 * math.pi / np.sqrt(lam)  # ascending frequency: longest period first

    y0 = [0.0, -s.dL / 2.0, -s.dL, 0.0, 0.0, 0.0, s.L, 0.0]  # Eq. 18, mud at rest
    xp0 = -x0(0.0)
    if not linear and (s.Vhi + s.Ar * xp0 <= 0.0 or s.Vli - s.Ap * xp0 <= 0.0):
        end = "rod end" if s.Vhi + s.Ar * xp0 <= 0.0 else "rear end"
        segments, records, t_stop = [], [], 0.0
        status = f"gas volume emptied ({end}) at t = 0 s: initial xp = {xp0:.6g} m"
    else:
        segments, records, t_stop, status = _integrate_pieces(
            rhs_factory,
            event_factory,
            next_mode,
            y0,
            float(duration),
            ("interval", 0),
            7,
            rtol,
            atol,
        )
    t_dis = _discharge(s, rtol, atol)[0] if compute_discharge_time else math.nan

    out = dict(
        status=status,
        static_elongation=s.dL,
        discharge_time=t_dis,
        natural_periods=periods,
        mode_shapes=modes,
        Kt=Kt,
        F_DAT0=s.F_DAT0,
        n_segments=len(segments),
    )
    nan = math.nan
    if status != "ok":
        out.update(
            max_clearance=nan,
            time_of_max_clearance=nan,
            min_clearance=nan,
            time_of_min_clearance=nan,
            final_clearance=nan,
            max_piston_displacement=nan,
            max_lmrp_velocity=nan,
            solution=None,
            t_stop=t_stop,
            xp_max=nan,
            xp_min=nan,
            min_rod_end_volume=nan,
            min_rear_end_volume=nan,
        )
        return out

    sol = PiecewiseSolution(segments)
    t_end = float(duration)
    y_end = sol(t_end)
    # candidate points: ends of the interval, segment boundaries, and event roots
    cand = [(0.0, np.array(y0))] + [(seg[1], seg[2](seg[1])) for seg in segments]
    c_t = [(t, s.dL + y[2]) for t, y in cand] + [(t, s.dL + y[2]) for j, t, y in records if j == 0]
    xp_c = [y[0] - x0(t) for t, y in cand] + [y[0] - x0(t) for j, t, y in records if j == 1]
    v3_c = [abs(y[5]) for t, y in cand] + [abs(y[5]) for j, t, y in records if j == 2]
    i_max = max(range(len(c_t)), key=lambda i: c_t[i][1])
    # Minimum: the fall-back, i.e. from the first stationary point of c (the first peak:
    # c starts at 0 and rises) to the end; the start itself is no minimum.
    peaks = [t for j, t, y in records if j == 0 and t > 0.0]
    first_peak = min(peaks) if peaks else t_end
    i_min = min((i for i in range(len(c_t)) if c_t[i][0] >= first_peak), key=lambda i: c_t[i][1])
    out.update(
        max_clearance=c_t[i_max][1],
        time_of_max_clearance=c_t[i_max][0],
        min_clearance=c_t[i_min][1],
        time_of_min_clearance=c_t[i_min][0],
        final_clearance=s.dL + y_end[2],
        max_piston_displacement=max(max(xp_c), -min(xp_c)),
        max_lmrp_velocity=max(v3_c),
        solution=sol,
        t_stop=t_stop,
        # signed piston extremes and the smallest gas volumes they imply (spec §3)
        xp_max=max(xp_c),
        xp_min=min(xp_c),
        min_rod_end_volume=s.Vhi + s.Ar * min(xp_c),
        min_rear_end_volume=s.Vli - s.Ap * max(xp_c),
    )
    return out


def modal_exact_linear(
    params=None,
    *,
    t,
    phase_deg=0.0,
    heave_amplitude=None,
    heave_frequency=None,
    dat_stiffness_factor=1.0,
    water_depth=None,
    riser_outer_diameter=None,
    riser_wall_thickness=None,
) -> np.ndarray:
    """Exact clearance dL + u3(t) of the linear, drag-free, mud-free model (spec §5):
    M u'' + K u = [Kt x0(t), 0, 0], x0 = A sin(omega t + phi), u(0) = [0, -dL/2, -dL],
    u'(0) = 0 (Eq. 18).

    Modal decomposition with scipy.linalg.eigh(K, M) (Phi^T M Phi = I): each modal
    coordinate obeys q'' + W^2 q = p sin(omega t + phi), q(0) = q0, q'(0) = 0, whose exact
    solution is q0 cos Wt + p/(W^2 - omega^2) [sin(omega t + phi) - sin(phi) cos Wt
    - (omega/W) cos(phi) sin Wt] (particular harmonic response + homogeneous correction).
    The bracket is evaluated in a form that is regular at resonance (omega = W)."""
    s = _build_sample(
        params,
        phase_deg=phase_deg,
        water_depth=water_depth,
        heave_amplitude=heave_amplitude,
        heave_frequency=heave_frequency,
        dat_stiffness_factor=dat_stiffness_factor,
        riser_outer_diameter=riser_outer_diameter,
        riser_wall_thickness=riser_wall_thickness,
        mud_friction="printed",
    )
    t = np.asarray(t, dtype=float)
    K, M = _stiffness_mass(s, s.Kt)
    lam, phi_m = scipy.linalg.eigh(K, M)
    W = np.sqrt(lam)
    u0 = np.array([0.0, -s.dL / 2.0, -s.dL])
    q0 = phi_m.T @ M @ u0
    p = phi_m[0, :] * s.Kt * s.A  # modal load amplitude
    om, ph = s.omega, s.phase
    tt = t[..., None]  # broadcast over modes
    # Forced part F(t) = [sin(om t+ph) - sin ph cos Wt - (om/W) cos ph sin Wt] / (W^2 - om^2)
    # rewritten with d = om - W, S = sin(d t/2)/d (-> t/2 at d = 0), sg = om + W:
    # F = [2 S (sin ph sin(sg t/2) - cos ph cos(sg t/2)) + cos(ph) sin(Wt)/W] / sg
    d, sg = om - W, om + W
    S = 0.5 * tt * np.sinc(d * tt / (2.0 * np.pi))  # np.sinc(x) = sin(pi x)/(pi x)
    F = (
        2.0 * S * (math.sin(ph) * np.sin(sg * tt / 2.0) - math.cos(ph) * np.cos(sg * tt / 2.0))
        + math.cos(ph) * np.sin(W * tt) / W
    ) / sg
    q = q0 * np.cos(W * tt) + p * F
    u3 = q @ phi_m[2, :]
    return s.dL + u3
