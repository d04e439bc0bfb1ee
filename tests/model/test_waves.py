"""Sea-state heave (recoil_uq.model.physics: spectrum, rao, realisation, heave_statistics):
seastate-spec §8 items that need no solver.

Each test names its spec item; tolerances are the spec's unless a comment says otherwise.
Seeds are 0, 1, ...; the measured figures of the spec were reproduced with these seeds.
"""

import functools
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from recoil_uq.errors import ModelError
from recoil_uq.model.physics.heave_statistics import (
    autocorrelation,
    heave_at_disconnect,
    heave_motion,
    heave_zero_crossing_period,
    significant_heave,
    spectral_moment,
)
from recoil_uq.model.physics.rao import (
    GENERIC_DRILLSHIP_BEAM,
    GENERIC_DRILLSHIP_HEAD,
    HeaveRAO,
    SdofRAO,
    UnityRAO,
    rao_from_columns,
    read_rao_csv,
    resolve_rao,
)
from recoil_uq.model.physics.realisation import (
    HeaveComponents,
    heave_components,
    regular_components,
    sea_state_violations,
    wave_uniforms,
)
from recoil_uq.model.physics.spectrum import (
    SpectrumTable,
    dnv_peak_enhancement,
    jonswap_spectrum,
)

HS, TP, GAMMA = 6.0, 12.0, 3.3  # the sea state of §8 V2-V8
PEAK = 2 * np.pi / TP
BAND = (0.5 * PEAK, 4.0 * PEAK)


@functools.cache
def sea(
    seeds: int, amplitudes: str = "rayleigh", n: int = 256, rao: str = "sdof"
) -> HeaveComponents:
    """Components of seeds 0 .. seeds-1 (cached: several items share the ensembles)."""
    return heave_components(
        wave_seed=np.arange(seeds),
        significant_wave_height=HS,
        peak_period=TP,
        peak_enhancement=GAMMA,
        rao=rao,
        wave_components=n,
        component_amplitudes=amplitudes,
    )


def band_integral(rao="sdof", order=0, lag=None, low=BAND[0], high=BAND[1]):
    """∫ |H|²·S·ω^order [·cos(ω·lag)] dω over (low, high), by adaptive quadrature."""
    response = resolve_rao(rao)
    f = lambda w: response(w)[0] ** 2 * jonswap_spectrum(w, HS, TP, GAMMA) * w**order  # noqa: E731
    kinks = [PEAK] + list(getattr(response, "frequency", []))
    edges = sorted({low, high, *(k for k in kinks if low < k < high)})
    weight = {} if lag is None else {"weight": "cos", "wvar": lag}
    return sum(
        quad(f, a, b, epsabs=0, epsrel=1e-11, limit=400, **weight)[0]
        for a, b in zip(edges[:-1], edges[1:])
    )


def jonswap_m0(gamma, normalisation="dnv", hs=4.0, tp=2 * np.pi):
    f = lambda w: jonswap_spectrum(w, hs, tp, gamma, normalisation)  # noqa: E731
    wp = 2 * np.pi / tp
    return sum(
        quad(f, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]
        for a, b in ((0, wp), (wp, 3 * wp), (3 * wp, np.inf))
    )


# ------------------------------------------------------------------------ spectrum (V1)


@pytest.mark.parametrize(
    "gamma, ratio, hm0",
    [
        (1, 1.000000, 1.00000),
        (1.5, 0.996724, 0.99836),
        (2, 0.997828, 0.99891),
        (3.3, 1.002416, 1.00121),
        (5, 1.000003, 1.00000),
        (7, 0.982465, 0.99119),
    ],
)
def test_dnv_normalisation_recovers_hs_as_tabulated(gamma, ratio, hm0):
    # seastate-spec §8 V1: 16 m0/Hs² equals the §1.1 table to 1e-5 (quadrature over (0, ∞));
    # Hm0/Hs = 4√m0/Hs, RAO unity, within −0.9 % / +0.12 % of Hs over γ ∈ [1, 7].
    m0 = jonswap_m0(gamma, hs=6.0, tp=11.0)
    assert 16 * m0 / 6.0**2 == pytest.approx(ratio, abs=1e-5)
    assert 4 * np.sqrt(m0) / 6.0 == pytest.approx(hm0, abs=1e-5)
    assert -0.009 < 4 * np.sqrt(m0) / 6.0 - 1 < 0.00125  # the spec's rounded bounds


@pytest.mark.parametrize("gamma", [1.0, 1.5, 3.3, 7.0])
def test_exact_normalisation_gives_hs_squared_over_16(gamma):
    # seastate-spec §8 V1: "exact" gives 1 ± 1e-10.
    assert 16 * jonswap_m0(gamma, "exact", hs=2.5, tp=7.0) / 2.5**2 == pytest.approx(1.0, abs=1e-10)


def test_third_party_check_value():
    # seastate-spec §8 V1 / §1.1: the jonswap crate, Hs 2.5 m, Tp 7 s: γ 1.9323, m0 0.3897 m²,
    # Hm0 2.4970 m.
    gamma = dnv_peak_enhancement(2.5, 7.0)
    m0 = jonswap_m0(gamma, hs=2.5, tp=7.0)
    assert round(float(gamma), 4) == 1.9323
    assert round(m0, 4) == 0.3897
    assert round(4 * math.sqrt(m0), 4) == 2.4970


def test_dnv_peak_enhancement_rule():
    # seastate-spec Eq. (1.5): 5 for r <= 3.6, exp(5.75 − 1.15 r) between, 1 for r >= 5.
    hs = np.array([1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(
        dnv_peak_enhancement(hs, [3.0, 3.6, 4.2, 5.0]),
        [5.0, 5.0, math.exp(5.75 - 1.15 * 4.2), 1.0],
        rtol=1e-15,
    )


def test_spectrum_is_zero_at_and_below_zero_frequency():
    assert np.all(jonswap_spectrum([-1.0, 0.0], HS, TP) == 0.0)


@pytest.mark.parametrize("gamma, above", [(1.0, 4.9e-3), (3.3, 3.2e-3), (7.0, 2.2e-3)])
def test_band_loses_the_tabulated_share_of_wave_m0(gamma, above):
    # seastate-spec §8 V1 / §3.1: share of wave m0 outside [0.5, 4]ωp (2 significant figures);
    # below 0.5 ωp it is < 3e-9.
    f = lambda w: jonswap_spectrum(w, 4.0, 2 * np.pi, gamma)  # noqa: E731
    total = jonswap_m0(gamma)
    assert quad(f, 4.0, np.inf, epsabs=0, epsrel=1e-12)[0] / total == pytest.approx(above, abs=5e-5)
    assert quad(f, 0.0, 0.5, epsabs=0, epsrel=1e-12)[0] / total < 3e-9


@pytest.mark.parametrize("rao, lost", [("sdof", 1.3e-5), ("generic_drillship_beam", 1.7e-9)])
def test_band_loses_the_tabulated_share_of_heave_m0(rao, lost):
    # seastate-spec §3.1: heave m0 lost outside the band, Hs 6 m, Tp 12 s (2 significant figures).
    total = band_integral(rao, low=0.0, high=np.inf)
    assert 1 - band_integral(rao) / total == pytest.approx(lost, rel=0.04)


def test_band_target_moments():
    # seastate-spec §8 V2: target ∫_band |H|²S = 2.32319 m² (m0), 0.73596 m²/s² (m2), SDOF.
    assert band_integral() == pytest.approx(2.32319, abs=5e-6)
    assert band_integral(order=2) == pytest.approx(0.73596, abs=5e-6)


# ---------------------------------------------------------------------------- RAO (§2)


def test_sdof_rao_table():
    # seastate-spec §2.3 table (3 decimals); phase in (−π, 0].
    period = np.array([40, 20, 14.1, 12, 10, 8, 6, 4])
    gain, phase = SdofRAO()(2 * np.pi / period)
    np.testing.assert_allclose(
        gain, [1.031, 1.109, 1.155, 1.127, 1.000, 0.730, 0.410, 0.172], atol=5e-4
    )
    assert np.all((phase > -np.pi) & (phase <= 0))
    assert phase[4] == pytest.approx(-np.pi / 2, abs=1e-15)  # resonance: 90° lag


def test_generic_drillship_tables_follow_eq_2_5():
    # seastate-spec §2.4: Table 2.1 is Eq. (2.5) rounded to 4 decimals (Jensen et al. 2004).
    g, length, breadth, draught = 9.81, 219.0, 0.8 * 42.0, 12.0
    omega = GENERIC_DRILLSHIP_BEAM.frequency
    k = omega**2 / g
    a = 2 * np.sin(k * breadth / 2) * np.exp(-k * draught)
    f = np.sqrt((1 - k * draught) ** 2 + (a**2 / (k * breadth)) ** 2)
    eta = ((1 - 2 * k * draught) ** 2 + (a**2 / (k * breadth)) ** 2) ** -0.5
    for rao, beta in ((GENERIC_DRILLSHIP_HEAD, np.pi), (GENERIC_DRILLSHIP_BEAM, np.pi / 2)):
        ke = np.abs(k * np.cos(beta))
        sinc = np.sinc(ke * length / 2 / np.pi)
        expected = eta * np.abs(np.exp(-k * draught) * f * sinc)
        np.testing.assert_allclose(rao.amplitude, expected, atol=5.1e-5)
        assert np.all(rao.phase == 0.0)
    np.testing.assert_allclose(omega[[0, -1]], [2 * np.pi / 40, 2 * np.pi / 3], rtol=1e-15)


def test_rao_interpolation_rule():
    # seastate-spec Eqs. (2.2)-(2.3): hold the first row below ω₁, numpy.interp of |H| and the
    # unwrapped phase inside, |H| = 0 above ω_M.
    rao = HeaveRAO([0.2, 0.4, 0.8], [1.0, 0.6, 0.2], [3.0, -3.0, -2.0])
    unwrapped = [3.0, 2 * np.pi - 3.0, 2 * np.pi - 2.0]  # −3 follows 3 across π
    gain, phase = rao([0.1, 0.2, 0.3, 0.6, 0.8, 0.81])
    np.testing.assert_array_equal(
        gain,
        [
            1.0,
            1.0,
            np.interp(0.3, [0.2, 0.4], [1.0, 0.6]),
            np.interp(0.6, [0.4, 0.8], [0.6, 0.2]),
            0.2,
            0.0,
        ],
    )
    np.testing.assert_allclose(
        phase[:5],
        [
            3.0,
            3.0,
            np.interp(0.3, [0.2, 0.4], unwrapped[:2]),
            np.interp(0.6, [0.4, 0.8], unwrapped[1:]),
            unwrapped[2],
        ],
        rtol=1e-15,
    )


def test_unwrap_sends_a_step_of_exactly_pi_to_minus_pi():
    # Eq. (2.2): d − 2π·floor((d + π)/2π) maps d = π to −π (numpy.unwrap would keep +π).
    _, phase = HeaveRAO([1.0, 2.0], [1.0, 1.0], [0.0, np.pi])(2.0)
    assert phase == -np.pi


def test_unity_rao():
    gain, phase = resolve_rao("unity")(np.array([0.01, 1.0, 100.0]))
    assert np.all(gain == 1.0) and np.all(phase == 0.0)
    assert isinstance(resolve_rao("unity"), UnityRAO)


def test_resolve_rao():
    assert resolve_rao("generic_drillship_head") is GENERIC_DRILLSHIP_HEAD
    custom = SdofRAO(8.0, 0.3)
    assert resolve_rao(custom) is custom
    assert resolve_rao("sdof") == SdofRAO(10.0, 0.5)
    with pytest.raises(ModelError, match=r"^option 'rao' = 'raft' is not one of 'sdof', 'unity'"):
        resolve_rao("raft")


@pytest.mark.parametrize(
    "rows, message",
    [
        (
            ([0.5, 0.55, 0.58, 0.6, 0.61, 0.63, 0.62], [1] * 7, [0] * 7),
            "option 'rao': table frequency must be strictly increasing "
            "(row 7: 0.62 after 0.63 rad/s)",
        ),
        (
            ([0.0, 1.0], [1, 1], [0, 0]),
            "option 'rao': table frequency must be > 0 rad/s (row 1: 0)",
        ),
        (
            ([0.5, 1.0], [1, -0.1], [0, 0]),
            "option 'rao': table amplitude must be >= 0 m/m (row 2: -0.1)",
        ),
        (
            ([0.5, 1.0], [1, 1], [0, np.nan]),
            "option 'rao': table phase must be finite (row 2: nan)",
        ),
        (([0.5], [1], [0]), "option 'rao': table needs at least 2 rows (got 1)"),
        (
            ([0.5, 1.0], [1, 1, 1], [0, 0]),
            "option 'rao': table frequency, amplitude, phase must be 1-D "
            "of one length (got [2, 3, 2])",
        ),
    ],
)
def test_rao_table_errors(rows, message):
    # seastate-spec §4.4: one line naming the option, the bad value and what is allowed.
    with pytest.raises(ModelError) as error:
        HeaveRAO(*rows)
    assert str(error.value) == message


def test_sdof_rao_errors():
    with pytest.raises(
        ModelError,
        match=r"^option 'rao': sdof damping_ratio = 0.0 must be a finite "
        r"number > 0$",
    ):
        SdofRAO(10.0, 0.0)
    with pytest.raises(ModelError, match="natural_period"):
        SdofRAO(float("nan"))


def test_rao_csv_rows_in_any_order_are_sorted_by_frequency():
    # seastate-spec §4.5: header with columns and units; period_s or frequency_rad_s,
    # amplitude, phase_deg or phase_rad; rows in any order, sorted by ω.
    rao = read_rao_csv(
        "# vessel X, moonpool\nperiod_s, amplitude, phase_deg\n8, 0.5, -45\n\n"
        "20, 1.0, 0\n4, 0.05, -170\n"
    )
    np.testing.assert_allclose(rao.frequency, 2 * np.pi / np.array([20.0, 8.0, 4.0]), rtol=1e-15)
    np.testing.assert_array_equal(rao.amplitude, [1.0, 0.5, 0.05])
    np.testing.assert_allclose(rao.phase, np.deg2rad([0.0, -45.0, -170.0]), rtol=1e-15)
    same = read_rao_csv("frequency_rad_s,phase_rad,amplitude\n0.5,-0.1,0.9\n0.2,0,1\n")
    np.testing.assert_array_equal(same.frequency, [0.2, 0.5])
    np.testing.assert_array_equal(same.phase, [0.0, -0.1])
    inline = rao_from_columns(
        {"frequency": [1.0, 0.3], "amplitude": [0.1, 1.0], "phase_deg": [-90, 0]}
    )
    np.testing.assert_array_equal(inline.amplitude, [1.0, 0.1])


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "period,amplitude,phase_deg\n10,1,0\n5,0.1,0\n",
            "option 'rao': table column 'period' is not one of frequency_rad_s, frequency, "
            "period_s, amplitude, phase_rad, phase, phase_deg",
        ),
        (
            "period_s,amplitude\n10,1\n5,0.1\n",
            "option 'rao': table has no phase column (columns: period_s, amplitude)",
        ),
        (
            "period_s,frequency_rad_s,amplitude,phase_deg\n10,0.6,1,0\n",
            "option 'rao': table gives frequency twice ('period_s' and 'frequency_rad_s')",
        ),
        (
            "period_s,amplitude,phase_deg\n10,1,0\n5,x,0\n",
            "option 'rao': CSV row 2, column 'amplitude': 'x' is not a number",
        ),
        (
            "period_s,amplitude,phase_deg\n10,1\n",
            "option 'rao': CSV row 1 has 2 values, the header names 3 "
            "columns (period_s, amplitude, phase_deg)",
        ),
        (
            "period_s,amplitude,phase_deg\n10,1,0\n0,0.1,0\n",
            "option 'rao': table period_s must be finite and > 0 s (row 2: 0)",
        ),
        (
            "period_s,amplitude,phase_deg\n10,1,0\n5,0.1,0\n10,0.9,0\n",
            "option 'rao': table frequency 0.628319 rad/s appears twice (rows 1 and 3)",
        ),
        (
            "period_s,amplitude,phase_deg\n10,1,0\n",
            "option 'rao': table needs at least 2 rows (got 1)",
        ),
        ("# nothing\n", "option 'rao': CSV table is empty (it needs a header and at least 2 rows)"),
        (
            "period_s,amplitude,amplitude\n10,1,1\n",
            "option 'rao': CSV header names a column twice (period_s, amplitude, amplitude)",
        ),
    ],
)
def test_rao_csv_errors(text, message):
    with pytest.raises(ModelError) as error:
        read_rao_csv(text)
    assert str(error.value) == message


def test_spectrum_table_interpolates_and_scales():
    # seastate-spec §1.2: linear in ω between rows, 0 outside; band = table range; scaled by
    # (Hs/Hm0_table)² when significant_wave_height is given.
    table = SpectrumTable([0.4, 0.6, 1.0], [0.0, 4.0, 0.0])
    np.testing.assert_allclose(table([0.3, 0.5, 0.8, 1.1]), [0.0, 2.0, 2.0, 0.0], rtol=1e-15)
    assert table.significant_wave_height == pytest.approx(4 * math.sqrt(0.4 + 0.8), rel=1e-15)
    c = heave_components(
        wave_seed=np.arange(3),
        wave_spectrum=table,
        rao="unity",
        component_amplitudes="deterministic",
        wave_components=64,
    )
    assert np.all((c.frequency >= 0.4) & (c.frequency < 1.0))
    assert significant_heave(c) == pytest.approx(table.significant_wave_height, rel=0.02)
    scaled = heave_components(
        wave_seed=np.arange(3),
        wave_spectrum=table,
        rao="unity",
        significant_wave_height=2.0,
        component_amplitudes="deterministic",
        wave_components=64,
    )
    np.testing.assert_allclose(
        scaled.amplitude, c.amplitude * 2.0 / table.significant_wave_height, rtol=1e-14
    )
    with pytest.raises(
        ModelError,
        match=r"^wave_spectrum=SpectrumTable does not use factor\(s\) "
        r"\['peak_period'\]$",
    ):
        heave_components(wave_seed=0, wave_spectrum=table, peak_period=10.0)
    with pytest.raises(
        ModelError,
        match=r"^option 'wave_spectrum': table frequency must be > 0 rad/s "
        r"\(row 1: 0\)$",
    ):
        SpectrumTable([0.0, 1.0], [1.0, 1.0])


# ---------------------------------------------------------------- realisation (V2-V8)


def test_ensemble_moments_match_the_band_integral():
    # seastate-spec §8 V2: 2000 seeds; |ensemble mean/target − 1| <= 4 s.e. in both modes,
    # for the SDOF and the unity RAO.
    for rao in ("sdof", "unity"):
        for mode in ("rayleigh", "deterministic"):
            c = sea(2000, mode, rao=rao)
            for order in (0, 2):
                m = spectral_moment(c, order)
                standard_error = m.std(ddof=1) / math.sqrt(m.size)
                assert abs(m.mean() - band_integral(rao, order)) <= 4 * standard_error, (
                    rao,
                    mode,
                    order,
                )


def test_ensemble_moments_reproduce_the_reference_figures():
    # seastate-spec §8 V2 table: m0 means 2.32654 (rayleigh) and 2.32346 m² (deterministic) over
    # 2000 seeds, CV per realisation 0.174 / 0.005. Same seeds, same pinned draw: the means
    # agree to the printed digits; the CV within one unit of its last digit (measured 0.1733
    # for rayleigh, with ddof 0 or 1, against the printed 0.174).
    for mode, mean, cv in (("rayleigh", 2.32654, 0.174), ("deterministic", 2.32346, 0.005)):
        m0 = spectral_moment(sea(2000, mode), 0)
        assert m0.mean() == pytest.approx(mean, abs=5e-6)
        assert m0.std() / m0.mean() == pytest.approx(cv, abs=1e-3 if mode == "rayleigh" else 5e-4)


def test_deterministic_amplitudes_fix_m0_of_one_seed():
    # seastate-spec §8 V2: deterministic, Σc²/2 of one seed within 3 % of the target.
    assert spectral_moment(sea(1, "deterministic"), 0)[0] == pytest.approx(
        band_integral(), rel=0.03
    )


def test_record_variance_is_the_realisation_m0():
    # seastate-spec §8 V2: the variance of 3-h records sampled at 0.5 s equals Σc²/2 within ±1 %
    # (5 seeds).
    c = sea(5)
    record = heave_motion(c, np.arange(0.0, 3 * 3600.0, 0.5))
    np.testing.assert_allclose(record.var(axis=1), spectral_moment(c, 0), rtol=0.01)


def test_rate_and_acceleration_are_the_derivatives():
    # seastate-spec §8 V2: rate and acceleration equal the central differences of x to 2e-5
    # (dt 0.01 s): (x₊ − x₋)/2dt and (x₊ − 2x + x₋)/dt².
    c, dt = sea(3), 0.01
    t = np.arange(0.0, 120.0, dt)
    x, v, a = (heave_motion(c, t, derivative=n) for n in (0, 1, 2))
    assert np.max(np.abs((x[:, 2:] - x[:, :-2]) / (2 * dt) - v[:, 1:-1])) <= 2e-5
    assert np.max(np.abs((x[:, 2:] - 2 * x[:, 1:-1] + x[:, :-2]) / dt**2 - a[:, 1:-1])) <= 2e-5


def test_grid_evaluation_equals_the_direct_sum():
    # heave_motion's evenly spaced path (angle addition) against the direct sum (< 256 times):
    # round-off only, including at t + t_d = 3600 s (§3.4: ≤ 1e-12 m).
    c = sea(4)
    t = np.arange(0.0, 90.0, 0.05)
    for td in (0.0, 3600.0):
        grid = heave_motion(c, t, disconnect_time=td)
        direct = np.hstack(
            [heave_motion(c, t[i : i + 200], disconnect_time=td) for i in range(0, t.size, 200)]
        )
        assert np.max(np.abs(grid - direct)) <= 1e-12


def crests(record):
    """Zero-crossing crests: the maximum between consecutive zero up-crossings."""
    found = []
    for row in record:
        up = np.flatnonzero((row[:-1] < 0) & (row[1:] >= 0)) + 1
        found.append(np.maximum.reduceat(row[up[0] : up[-1]], up[:-1] - up[0]))
    return np.concatenate(found)


@pytest.mark.parametrize("mode", ["rayleigh", "deterministic"])
def test_crests_are_rayleigh(mode):
    # seastate-spec §8 V3: 400 seeds × 1800 s at dt 0.1 s (~64 000 crests); P(C > a) against
    # exp(−a²/2σ²), σ the target √m0 = 1.5242 m: ratio in [0.95, 1.05] for a <= 2.5σ; rayleigh
    # also in [0.85, 1.15] at 3σ (the deterministic tail is light: 0.93 at 3σ, 0.78 at 3.5σ).
    sigma = math.sqrt(band_integral())
    c = crests(heave_motion(sea(400, mode), np.arange(0.0, 1800.0, 0.1))) / sigma
    assert c.size > 60_000
    for a in (0.5, 1.0, 1.5, 2.0, 2.5):
        assert 0.95 <= np.mean(c > a) / math.exp(-a * a / 2) <= 1.05, a
    ratio_3 = np.mean(c > 3.0) / math.exp(-4.5)
    if mode == "rayleigh":
        assert 0.85 <= ratio_3 <= 1.15
    else:
        assert ratio_3 < 0.97


def test_heave_at_a_disconnect_instant_is_gaussian_with_the_target_variance():
    # seastate-spec §8 V3: at t_d = 250 s over 4000 seeds (rayleigh): |mean| <= 4 s.e.,
    # std within 4 s.e. of √m0; the rate likewise against √m2, and uncorrelated with the heave.
    c = sea(4000)
    x, v = heave_at_disconnect(c, 250.0)
    n = x.size
    for values, target in ((x, band_integral()), (v, band_integral(order=2))):
        assert abs(values.mean()) <= 4 * values.std() / math.sqrt(n)
        kurtosis = np.mean(values**4) / np.mean(values**2) ** 2
        error_of_std = values.std() * math.sqrt((kurtosis - 1) / (4 * n))
        assert abs(values.std() - math.sqrt(target)) <= 4 * error_of_std
    assert abs(np.corrcoef(x, v)[0, 1]) <= 4 / math.sqrt(n)


def kurtosis_with_error(x):
    """Sample kurtosis m4/m2² and its delta-method standard error."""
    y = x - x.mean()
    m2, m4 = np.mean(y**2), np.mean(y**4)
    influence = (y**4 - m4) / m2**2 - 2 * m4 / m2**3 * (y**2 - m2)
    return m4 / m2**2, influence.std() / math.sqrt(y.size)


@pytest.mark.parametrize("n", [16, 256])
def test_kurtosis_converges_in_n(n):
    # seastate-spec §8 V4: kurtosis of x0(0) over 4000 seeds within 4 s.e. of 3 (rayleigh) and of
    # Eq. (3.6) (deterministic), for N = 16 and 256. Eq. (3.6), κ = 3 − 1.5 Σc⁴/(Σc²)², is
    # averaged over the frequency draws as
    # E[x⁴]/E[x²]² = 3E[(Σc²)²]/E[Σc²]² − 1.5E[Σc⁴]/E[Σc²]².
    rayleigh, _ = heave_at_disconnect(sea(4000, "rayleigh", n))
    kurtosis, error = kurtosis_with_error(rayleigh)
    assert abs(kurtosis - 3.0) <= 4 * error
    c = sea(4000, "deterministic", n)
    deterministic, _ = heave_at_disconnect(c)
    s2, s4 = np.sum(c.amplitude**2, axis=1), np.sum(c.amplitude**4, axis=1)
    expected = 3 * np.mean(s2**2) / np.mean(s2) ** 2 - 1.5 * np.mean(s4) / np.mean(s2) ** 2
    kurtosis, error = kurtosis_with_error(deterministic)
    assert abs(kurtosis - expected) <= 4 * error
    if n == 256:  # §3.3: N_eff = 34 and κ = 2.956 for this sea state
        assert expected == pytest.approx(2.956, abs=0.005)


@pytest.mark.parametrize(
    "lag, measured, digits",
    [(0.0, 2.3265, 5e-5), (10.0, 0.980, 5e-4), (30.0, -0.582, 5e-4), (877.7, 0.006, 5e-4)],
)
def test_ensemble_autocovariance_is_the_target_at_every_lag(lag, measured, digits):
    # seastate-spec §8 V5: over 2000 seeds the ensemble mean of the realisation autocovariance
    # ½Σc_k² cos(ω_k s) matches ∫|H|²S cos(ωs) dω within the sampling error (here: 4 s.e.), also
    # at 2π/Δω = 877.7 s; the spec's figures are reproduced to their printed digits. So does
    # E[x(0)·x(s)] (§3.2: the ensemble autocovariance is the target at every τ and s).
    c = sea(2000)
    target = band_integral(lag=lag)
    realisation = 0.5 * np.sum(c.amplitude**2 * np.cos(c.frequency * lag), axis=1)
    product = np.prod(heave_motion(c, [0.0, lag]), axis=1)
    for values in (realisation, product):
        assert abs(values.mean() - target) <= 4 * values.std() / math.sqrt(values.size)
    assert realisation.mean() == pytest.approx(measured, abs=digits)


@pytest.mark.parametrize(
    "mode, at_period, maximum", [("deterministic", 0.10, 0.45), ("rayleigh", 0.12, 0.56)]
)
def test_a_record_does_not_repeat(mode, at_period, maximum):
    # seastate-spec §8 V5 (20 seeds): |ρ| at 2π/Δω = 877.7 s is 0.10 / 0.12 (fixed bin centres:
    # 0.90) and max|ρ| over 100-20 000 s is 0.45 / 0.56 (fixed centres: 1.000). The spec gives
    # no tolerance: we ask ±0.02 and ±0.03 on the means (their s.e. is ~0.02), and max|ρ| < 0.8
    # for every seed. Lags every 0.25 s.
    c = sea(20, mode)
    repeat = 2 * np.pi / ((BAND[1] - BAND[0]) / 256)
    assert repeat == pytest.approx(877.7, abs=0.05)
    assert np.mean(np.abs(autocorrelation(c, repeat))) == pytest.approx(at_period, abs=0.02)
    largest = np.max(np.abs(autocorrelation(c, np.arange(100.0, 20000.0, 0.25))), axis=1)
    assert largest.mean() == pytest.approx(maximum, abs=0.03)
    assert np.all(largest < 0.8)


def test_window_maximum_is_stationary():
    # seastate-spec §8 V8: max|x0| over 90 s is 3.459 m at t_d = 0 and 3.480 m at 5000 s (3000
    # seeds, −0.99 s.e.). Here 1000 seeds at dt 0.1 s: the paired difference within 4 s.e., and
    # each mean within 4 s.e. of 3.47 m.
    c = sea(1000)
    t = np.arange(0.0, 90.05, 0.1)
    first, late = (
        np.abs(heave_motion(c, t, disconnect_time=td)).max(axis=1) for td in (0.0, 5000.0)
    )
    difference = first - late
    assert abs(difference.mean()) <= 4 * difference.std() / math.sqrt(difference.size)
    for window in (first, late):
        assert abs(window.mean() - 3.47) <= 4 * window.std() / math.sqrt(window.size)


# ------------------------------------------------------------- generator and components (V6)


def test_pinned_generator_is_default_rng_random():
    # seastate-spec §8 V6 / Eq. (3.9): equals default_rng(seed).random(2N) for seeds 0-199 and
    # random(3N) for seeds 0-49; the first two blocks are unchanged.
    n = 256
    two = wave_uniforms(np.arange(200), 2 * n)
    three = wave_uniforms(np.arange(50), 3 * n)
    for seed in range(200):
        np.testing.assert_array_equal(two[seed], np.random.default_rng(seed).random(2 * n))
    for seed in range(50):
        np.testing.assert_array_equal(three[seed], np.random.default_rng(seed).random(3 * n))
    np.testing.assert_array_equal(three[:, : 2 * n], two[:50])


def test_pinned_generator_example():
    # seastate-spec §3.5: seed 12345, N = 4, the first two blocks (exact decimals).
    x = wave_uniforms(12345, 12)[0]
    assert x[:4].tolist() == [
        0.22733602246716966,
        0.31675833970975287,
        0.7973654573327341,
        0.6762546707509746,
    ]
    assert x[4:8].tolist() == [
        0.391109550601909,
        0.33281392786638453,
        0.5983087535871898,
        0.18673418560371335,
    ]


def test_components_follow_the_call_order_of_section_3_5():
    # seastate-spec §3.5: u → ω (3.2), S, a, |H| and φ_H by (2.3) → c̄, c (3.4), ψ (3.5); the
    # deterministic mode draws 2N and uses the same u, v.
    seeds, n = np.array([7, 8]), 8
    c = heave_components(
        wave_seed=seeds, significant_wave_height=HS, peak_period=TP, wave_components=n
    )
    x = wave_uniforms(seeds, 3 * n)
    u, v, w = x[:, :n], x[:, n : 2 * n], x[:, 2 * n :]
    low, step = BAND[0], (BAND[1] - BAND[0]) / n
    omega = low + (np.arange(n) + u) * step
    gain, phase = SdofRAO()(omega)
    np.testing.assert_array_equal(c.frequency, omega)
    mean_amplitude = gain * np.sqrt(2 * jonswap_spectrum(omega, HS, TP, 3.3) * step)
    np.testing.assert_array_equal(c.amplitude, mean_amplitude * np.sqrt(-np.log1p(-w)))
    np.testing.assert_array_equal(c.phase, 2 * np.pi * v + phase)
    d = heave_components(
        wave_seed=seeds,
        significant_wave_height=HS,
        peak_period=TP,
        wave_components=n,
        component_amplitudes="deterministic",
    )
    np.testing.assert_array_equal(d.frequency, c.frequency)
    np.testing.assert_array_equal(d.phase, c.phase)
    np.testing.assert_array_equal(d.amplitude, mean_amplitude)


def test_samples_are_independent_of_their_batch():
    # Every sample its own Hs, Tp, γ and seed: a batch row equals the sample computed alone.
    hs, tp, gamma, seed = [2.0, 6.0, 9.0], [8.0, 12.0, 16.0], [1.0, 3.3, 7.0], [3, 3, 11]
    batch = heave_components(
        wave_seed=seed, significant_wave_height=hs, peak_period=tp, peak_enhancement=gamma
    )
    for i in range(3):
        alone = heave_components(
            wave_seed=seed[i],
            significant_wave_height=hs[i],
            peak_period=tp[i],
            peak_enhancement=gamma[i],
        )
        for name in ("frequency", "amplitude", "phase"):
            np.testing.assert_array_equal(getattr(batch, name)[i], getattr(alone, name)[0])


def test_json_round_trip_is_bit_identical():
    # seastate-spec §8 V6: components through a JSON round trip are bit-identical.
    for c in (sea(3), HeaveComponents([0.1, 1e-300, 2.0], [0.0, 1e-17, 3.3], [-7.5, 0.1, 1e5])):
        back = HeaveComponents.from_json(json.dumps(json.loads(c.to_json())))
        for name in ("frequency", "amplitude", "phase"):
            assert getattr(back, name).tobytes() == getattr(c, name).tobytes()
        assert HeaveComponents.from_dict(c.to_dict()).phase.shape == c.phase.shape


def test_disconnect_instant_shifts_the_phase():
    # seastate-spec §8 V6 / §3.4: t_d = 40 s equals ψ_k + 40 ω_k at t_d = 0, and x0(t) = x(t + t_d).
    c = sea(3)
    shifted = c.at_disconnect(40.0)
    np.testing.assert_array_equal(shifted.phase, c.phase + 40.0 * c.frequency)
    t = np.linspace(0.0, 5.0, 11)
    np.testing.assert_allclose(
        heave_motion(c, t, disconnect_time=40.0), heave_motion(c, t + 40.0), rtol=0, atol=1e-12
    )
    per_sample = c.at_disconnect([0.0, 40.0, 80.0])
    np.testing.assert_array_equal(per_sample.phase[2], c.phase[2] + 80.0 * c.frequency[2])
    shared = HeaveComponents([0.5, 0.6], [1.0, 2.0], [0.0, 0.0]).at_disconnect([0.0, 10.0])
    assert shared.phase.shape == (2, 2) and shared.subset([1]).phase.shape == (1, 2)


def test_components_validation():
    with pytest.raises(
        ModelError,
        match=r"^option 'heave_components': frequency must be > 0 rad/s "
        r"\(sample 1, component 0: -1\)$",
    ):
        HeaveComponents([[1.0, 2.0], [-1.0, 2.0]], np.ones((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ModelError, match=r"amplitude must be >= 0 m \(component 1: -0.5\)"):
        HeaveComponents([1.0, 2.0], [1.0, -0.5], [0.0, 0.0])
    with pytest.raises(ModelError, match=r"phase must be finite \(component 0: inf\)"):
        HeaveComponents([1.0], [1.0], [np.inf])
    with pytest.raises(ModelError, match="share one shape"):
        HeaveComponents([1.0, 2.0], [1.0], [0.0, 0.0])
    with pytest.raises(ModelError, match="K >= 1"):
        HeaveComponents([], [], [])
    with pytest.raises(ModelError, match=r"keys must be \['amplitude', 'frequency', 'phase'\]"):
        HeaveComponents.from_dict({"frequency": [1.0], "amplitude": [1.0]})


# -------------------------------------------------------------------- regular limit (V7)


@pytest.mark.parametrize(
    "amplitude, frequency, phase_deg",
    [(4.42, np.pi / 10, 0.0), (4.42, np.pi / 10, 90.0), (2.21, np.pi / 5, 250.0)],
)
@pytest.mark.parametrize("disconnect_time", [0.0, 37.3])
def test_regular_limit_reproduces_the_sinusoid(amplitude, frequency, phase_deg, disconnect_time):
    # seastate-spec §3.9 / §8 V7: one component c = A, ω, ψ = φ − ω t_d gives A sin(ωt + φ);
    # to 1e-12 m (the brief), bit for bit at t_d = 0 on the direct path.
    phi = np.deg2rad(phase_deg)
    c = regular_components(amplitude, frequency, phi, disconnect_time)
    for t in (np.arange(0.0, 30.0, 0.05), np.linspace(0.0, 30.0, 101)):
        x = heave_motion(c, t, disconnect_time=disconnect_time)[0]
        np.testing.assert_allclose(x, amplitude * np.sin(frequency * t + phi), rtol=0, atol=1e-12)
        v = heave_motion(c, t, derivative=1, disconnect_time=disconnect_time)[0]
        np.testing.assert_allclose(
            v, amplitude * frequency * np.cos(frequency * t + phi), rtol=0, atol=1e-12
        )
    if disconnect_time == 0.0:
        t = np.linspace(0.0, 30.0, 101)
        assert np.array_equal(heave_motion(c, t)[0], amplitude * np.sin(frequency * t + phi))
    # seastate-spec §4.3, regular column: 2√2·A, 2π/ω, A sin φ, Aω cos φ.
    assert significant_heave(c)[0] == pytest.approx(2 * math.sqrt(2) * amplitude, rel=1e-15)
    assert heave_zero_crossing_period(c)[0] == pytest.approx(2 * np.pi / frequency, rel=1e-15)
    x0, v0 = heave_at_disconnect(c, disconnect_time)
    assert x0[0] == pytest.approx(amplitude * math.sin(phi), abs=1e-12)
    assert v0[0] == pytest.approx(amplitude * frequency * math.cos(phi), abs=1e-12)


# --------------------------------------------------------------------- options and status


@pytest.mark.parametrize(
    "options, message",
    [
        ({"wave_components": 0}, "option 'wave_components' = 0 is outside [1, 4096]"),
        (
            {"wave_components": 2.5},
            "option 'wave_components' = 2.5 must be an integer in [1, 4096]",
        ),
        (
            {"frequency_band": (4.0, 0.5)},
            "option 'frequency_band' = (4.0, 0.5) must satisfy 0 < low < high (finite)",
        ),
        (
            {"component_amplitudes": "gaussian"},
            "option 'component_amplitudes' = 'gaussian' is not one of 'rayleigh', 'deterministic'",
        ),
        (
            {"spectrum_normalisation": "wafo"},
            "option 'spectrum_normalisation' = 'wafo' is not one of 'dnv', 'exact'",
        ),
        ({"wave_spectrum": "pm"}, "option 'wave_spectrum' = 'pm' is not one of 'jonswap'"),
        ({"peak_period": None}, "wave_spectrum='jonswap' needs factor(s) ['peak_period']"),
        (
            {"significant_wave_height": [6.0, -1.0]},
            "heave_components: sample 1 has invalid input: significant_wave_height must be "
            "> 0 m; flag such samples with sea_state_violations and leave them out",
        ),
    ],
)
def test_option_errors(options, message):
    # seastate-spec §4.4: one-line messages naming the option, the bad value and what is allowed.
    arguments = {"wave_seed": 0, "significant_wave_height": HS, "peak_period": TP, **options}
    with pytest.raises(ModelError) as error:
        heave_components(**arguments)
    assert str(error.value) == message


def test_sea_state_violations_are_flagged_per_sample():
    # seastate-spec §4.2: Hs <= 0, Tp <= 0, γ ∉ [1, 7], a non-integer or negative seed, t_d < 0
    # are flagged in status as "invalid input: ...", not raised.
    status = sea_state_violations(
        significant_wave_height=[6.0, 0.0, 6.0, 6.0, 6.0, 6.0, 6.0, np.nan],
        peak_period=[12.0, 12.0, -1.0, 12.0, 12.0, 12.0, 12.0, 12.0],
        peak_enhancement=[3.3, 3.3, 3.3, 7.5, 3.3, 3.3, 3.3, 3.3],
        wave_seed=[0, 0, 0, 0, 1.5, 2.0**53, 0, 0],
        disconnect_time=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0],
    )
    invalid = "invalid input: "
    assert status.tolist() == [""] + [
        invalid + text
        for text in (
            "significant_wave_height must be > 0 m",
            "peak_period must be > 0 s",
            "peak_enhancement must be in [1, 7]",
            "wave_seed must be an integer in [0, 2**53)",
            "wave_seed must be an integer in [0, 2**53)",
            "disconnect_time must be in [0, 3600] s",
            "significant_wave_height must be > 0 m",
        )
    ]
    assert sea_state_violations(wave_seed=2**53 - 1).tolist() == ""
    late = sea_state_violations(disconnect_time=3600.5).tolist()
    assert late == invalid + "disconnect_time must be in [0, 3600] s"
    with pytest.raises(
        ModelError,
        match=r"^wave_uniforms: wave_seed = -1 is not an integer in "
        r"\[0, 2\*\*53\)$",
    ):
        wave_uniforms([3, -1], 4)


def test_heave_motion_rejects_a_third_derivative():
    with pytest.raises(ModelError, match=r"^heave_motion: derivative = 3 is not one of 0, 1, 2$"):
        heave_motion(sea(1), 0.0, derivative=3)
