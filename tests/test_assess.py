"""pemtrack.assess against the standards' values, closed forms and Monte Carlo (docs/assess.md)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import pemtrack as pt
from pemtrack import assess
from pemtrack.plan import plan
from pemtrack.testing import reduced_case

# ISO 2631-1:1997 Table 3, Wk (factor x 1000) at the nominal one-third-octave frequencies 1..80 Hz
_WK_TABLE = {
    1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631, 3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036,
    10.0: 988, 12.5: 902, 16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246, 63.0: 186, 80.0: 132,
}  # fmt: skip


def test_wk_against_iso_2631_1_table() -> None:
    f = np.array(list(_WK_TABLE))
    tab = np.array(list(_WK_TABLE.values()), dtype=float)
    got = 1000 * assess.weighting("Wk", f)
    # the table's rounding (half a unit of its last digit) plus 0.1 %
    assert np.all(np.abs(got - tab) <= 0.5 + 1e-3 * tab), np.c_[f, got, tab]


def test_wb_at_iso_8041_reference_frequency() -> None:
    # ISO 8041: Wb at its reference frequency 100 rad/s is 0.8126 (four digits)
    assert assess.weighting("Wb", 100 / (2 * math.pi)) == pytest.approx(0.8126, abs=6e-5)


def test_digital_filter_is_the_bilinear_image_of_the_analog_weighting() -> None:
    from scipy import signal

    dt = 1e-3
    f = np.array([0.5, 1.0, 4.0, 10.0, 30.0, 80.0])
    for name in ("Wk", "Wb"):
        _, h = signal.sosfreqz(assess._digital_sos(name, dt), worN=f, fs=1 / dt)
        warped = np.tan(np.pi * f * dt) / (np.pi * dt)  # the bilinear map of each frequency
        np.testing.assert_allclose(np.abs(h), assess.weighting(name, warped), rtol=1e-6)


def test_erfc_against_math() -> None:
    x = np.linspace(-6, 6, 241)
    np.testing.assert_allclose(assess._erfc(x), [math.erfc(v) for v in x], rtol=1.3e-7)


def _synthetic(envelope: np.ndarray, omega_index: slice | np.ndarray) -> pt.PemResult:
    """A PemResult whose single output has the pseudo response ``envelope[k] e^{iω_k t}`` on the
    chosen frequency points (a stationary process), on the reduced case's axes."""
    case = reduced_case(n_freq=400, f_max=200.0)
    p = plan(case, ["car_body_acceleration"])
    u = np.zeros((len(p.time), len(p.frequency)), complex)
    k = np.arange(len(p.frequency))[omega_index]
    u[:, k] = envelope * np.exp(1j * np.outer(p.time, p.omega[k]))
    return pt.PemResult(plan=p, data=u[None])


def test_rice_and_sdof_under_white_noise() -> None:
    # SDOF oscillator under one-sided white noise G0 (per rad/s): σ² = π G0/(4ζω_n³),
    # σ_ẏ = ω_n σ, and Rice's up-crossing rate ν(b) = (ω_n/2π) exp(−b²/2σ²)
    fn, zeta, g0 = 20.0, 0.05, 1.0
    case = reduced_case(n_freq=4000, f_max=400.0)
    p = plan(case, ["car_body_acceleration"])
    wn = 2 * math.pi * fn
    h = 1 / (wn**2 - p.omega**2 + 2j * zeta * wn * p.omega)
    u = math.sqrt(g0) * h * np.exp(1j * np.outer(p.time, p.omega))
    res = pt.PemResult(plan=p, data=u[None])
    w = res.window
    sigma = math.sqrt(math.pi * g0 / (4 * zeta * wn**3))
    # band 0.5..400 Hz: the truncated tails hold 0.15 % of the variance and 0.3 % of the rate's;
    # in the crossing rate the variance's share is magnified by r²/2
    np.testing.assert_allclose(assess.sd(res, "car_body_acceleration")[w], sigma, rtol=2e-3)
    np.testing.assert_allclose(assess.sd(res, "car_body_acceleration_rate")[w], wn * sigma, rtol=4e-3)
    for r in (1.0, 2.0, 3.0):
        nu = assess.crossing_rate(res, "car_body_acceleration", r * sigma)[w]
        np.testing.assert_allclose(nu, fn * math.exp(-r * r / 2), rtol=4e-3 + r * r * 1e-3)


def test_single_harmonic_exceedance_is_rayleigh() -> None:
    # one frequency: y = A cos(ωt + φ) with Rayleigh A; a window of many periods sees max|y| = A,
    # so P(max|y| > b) = exp(−b²/2σ²) exactly; Vanmarcke's bandwidth q = 0 recovers it, and the
    # Poisson approximation (independent crossings) is far above
    res = _synthetic(np.array([1.0]), np.array([200]))
    n = "car_body_acceleration"
    assert assess.spectral_moments(res, n)["q"][res.window].max() < 1e-6
    sigma = float(assess.sd(res, n)[0])
    for r in (1.0, 2.0, 3.0):
        p = float(assess.exceedance_probability(res, n, r * sigma))
        assert p == pytest.approx(math.exp(-r * r / 2), rel=1e-5)
        assert float(assess.exceedance_probability(res, n, r * sigma, method="poisson")) > 1.5 * p


def test_rate_of_rate_of_displacement_is_the_acceleration() -> None:
    # the march's own acceleration against the displacement differentiated twice: the Newmark
    # steady state has a = s² x with s = i(2/Δt)tan(ωΔt/2), (ωΔt)²/12 = 0.2 % from −ω² x at 100 Hz
    case = reduced_case(n_freq=24)
    res = pt.pem(case, outputs=["wheelset_1_displacement", "wheelset_1_acceleration", "rail_displacement",
                                "rail_acceleration"])  # fmt: skip
    w = res.window
    # measured: wheelset 0.12 % median, 0.16 % max; the rail under the passing wheels changes on
    # the scale of the 1 ms output step: 1.4 % median, 18 % at a wheel passage (docs/assess.md)
    for body, median, worst in (("wheelset_1", 0.003, 0.005), ("rail", 0.03, 0.3)):
        acc = assess.pseudo(res, f"{body}_acceleration")[w]
        twice = assess.pseudo(res, f"{body}_displacement_rate_rate")[w]
        err = np.sqrt((np.abs(twice - acc) ** 2).sum(axis=1) / (np.abs(acc) ** 2).sum(axis=1))
        assert np.median(err) < median and err.max() < worst, (body, np.median(err), err.max())


def test_rates_from_the_newmark_states_are_exact() -> None:
    # average acceleration: x_{n+1} − x_n = Δt (v_n + v_{n+1})/2 and v_{n+1} − v_n = Δt (a_n + a_{n+1})/2
    # hold exactly, so a stored velocity (a force's stored rate) is the displacement's (the force's)
    # rate to round-off; a rate asked of assess is that stored output
    case = reduced_case(n_freq=8, output_every=1)
    outs = ["rail_displacement", "rail_velocity", "rail_acceleration", "pad_force", "pad_force_rate",
            "wheelset_1_displacement", "wheelset_1_velocity", "car_body_pitch_velocity"]  # fmt: skip
    res = pt.pem(case, outputs=outs)
    dt = case.analysis.dt
    for x, v in (("rail_displacement", "rail_velocity"), ("rail_velocity", "rail_acceleration"),
                 ("pad_force", "pad_force_rate"), ("wheelset_1_displacement", "wheelset_1_velocity")):  # fmt: skip
        ux, uv = res.pseudo(x), res.pseudo(v)
        lhs, rhs = (ux[1:] - ux[:-1]) / dt, (uv[1:] + uv[:-1]) / 2
        assert np.abs(lhs - rhs).max() < 1e-8 * np.abs(uv).max(), (x, np.abs(lhs - rhs).max() / np.abs(uv).max())
        assert assess.exact_rate(res, x) == v
        np.testing.assert_array_equal(assess.pseudo(res, x + "_rate"), uv)
    assert assess.unit(res, "pad_force_rate") == "N/s" and assess.unit(res, "rail_displacement_rate") == "m/s"
    assert res.describe("pad_force_rate").startswith("rail pad force rate at x")
    # an acceleration's and a wheel–rail force's rates are not states: differences
    assert assess.exact_rate(res, "rail_acceleration") is None
    assert assess.exact_rate(res, "car_body_pitch_displacement") == "car_body_pitch_velocity"  # held, not computed
    assert assess.exact_rate(res, "wheelset_1_acceleration") is None
    # a rate of a rate through the held states; a held rate has no further exact rate
    assert assess.exact_rate(res, "rail_displacement_rate") == "rail_acceleration"
    assert assess.exact_rate(res, "pad_force_rate") is None
    assert assess.unit(res, "pad_force_rate_rate") == "N/s/s" and assess.unit(res, "wheelset_1_velocity_rate") == "m/s²"
    with pytest.raises(ValueError, match="m/s²/s"):  # a jerk is not an acceleration to weight
        assess.weighted_rms(res, "rail_acceleration_rate")
    mc = pt.monte_carlo(case, 4, seed=1, outputs=outs, keep=["pad_force", "pad_force_rate"])
    y, yd = mc.samples("pad_force"), mc.samples("pad_force_rate")
    np.testing.assert_allclose((y[1:] - y[:-1]) / dt, (yd[1:] + yd[:-1]) / 2, atol=1e-8 * np.abs(yd).max())
    np.testing.assert_array_equal(assess.samples(mc, "pad_force_rate"), yd)


# Sperling's frequency correction F(f) of the vertical direction (Sperling & Betzhold 1956; Garg &
# Dukkipati 1984): 0.325 f² for 0.5-5.9 Hz, 400/f² for 5.9-20 Hz, 1 above
def _sperling_harmonic(amplitude_cm: float, f: float) -> float:
    correction = 0.325 * f * f if f < 5.9 else 400 / (f * f) if f < 20 else 1.0
    return 0.896 * (amplitude_cm**3 * correction / f) ** 0.1


def test_sperling_index_of_a_harmonic_against_sperlings_formula() -> None:
    # the weighted form Wz = (2·10⁴ a_B²)^0.15 against Sperling's amplitude formula: B_s is a fit
    # of 0.896^(10/3) (F/f)^(1/3); measured agreement 0.7 % at 2-5 Hz, 3.5 % at 0.5 Hz, 5.2 % at 20 Hz
    for f_target, tol in ((0.5, 0.04), (1.0, 0.02), (2.0, 0.01), (4.0, 0.01), (5.0, 0.01), (8.0, 0.015),
                          (12.0, 0.03), (20.0, 0.055)):  # fmt: skip
        probe = _synthetic(np.array([1.0]), np.array([0]))
        k = int(np.argmin(np.abs(probe.frequency - f_target)))
        f = float(probe.frequency[k])
        for amplitude in (0.1, 1.0):  # m/s²: a harmonic of amplitude A has σ² = A²/2 = |ũ|² Δω
            res = _synthetic(np.array([amplitude / math.sqrt(2 * probe.plan.d_omega)]), np.array([k]))
            wz = assess.sperling(res, "car_body_acceleration")
            assert wz.window == pytest.approx(_sperling_harmonic(100 * amplitude, f), rel=tol), (f, amplitude)
            np.testing.assert_allclose(wz.value[res.window], wz.window, rtol=1e-9)


def test_en12299_wb_is_the_standards_form_of_the_step() -> None:
    # EN 12299 writes the upward step as K (s²/ω5² + s/(Q ω5) + 1)/(s²/ω6² + s/(Q ω6) + 1), K = 0.4,
    # Q = 0.8, and the a-v transition with Q = 0.63: the same weighting built from those factors
    f = np.geomspace(0.1, 200, 60)
    s = 2j * np.pi * f
    w = {k: 2 * np.pi * v for k, v in {"1": 0.4, "2": 100.0, "3": 16.0, "4": 16.0, "5": 2.5, "6": 4.0}.items()}
    q1 = 1 / math.sqrt(2)
    hh = s**2 / (s**2 + w["1"] / q1 * s + w["1"] ** 2)
    hl = w["2"] ** 2 / (s**2 + w["2"] / q1 * s + w["2"] ** 2)
    ht = (1 + s / w["3"]) / (1 + s / (0.63 * w["4"]) + (s / w["4"]) ** 2)
    hs = 0.4 * (1 + s / (0.8 * w["5"]) + (s / w["5"]) ** 2) / (1 + s / (0.8 * w["6"]) + (s / w["6"]) ** 2)
    np.testing.assert_allclose(assess.weighting("Wb_en12299", f), np.abs(hh * hl * ht * hs), rtol=1e-12)
    # and it differs from ISO 2631-4's Wb by up to 13 % (near 16 Hz)
    ratio = assess.weighting("Wb_en12299", f) / assess.weighting("Wb", f)
    assert 0.1 < np.abs(ratio - 1).max() < 0.15


def test_en12299_vertical_contribution() -> None:
    # a stationary harmonic: every interval's RMS is the weighted RMS, the contribution 6 a_w
    probe = _synthetic(np.array([1.0]), np.array([0]))
    k = int(np.argmin(np.abs(probe.frequency - 4.0)))
    res = _synthetic(np.array([0.05]), np.array([k]))
    a_w = assess.weighted_rms(res, "car_body_acceleration", "Wb_en12299").window
    c = assess.en12299_vertical(res, "car_body_acceleration")
    assert c.short and c.intervals == 1  # the reduced case's window is shorter than 5 s
    assert c.value == pytest.approx(6 * a_w, rel=1e-12) and c.a_zp95 == pytest.approx(a_w, rel=1e-12)
    # an envelope growing along the run: the 95th percentile of the interval RMS values
    t = res.time
    grow = np.exp(1j * np.outer(t, res.omega[[k]])) * (0.01 + t[:, None])
    res = pt.PemResult(plan=res.plan, data=np.where(np.arange(len(res.frequency)) == k, grow, 0)[None])
    c = assess.en12299_vertical(res, "car_body_acceleration", interval=0.01)
    sq = assess.weighted_rms(res, "car_body_acceleration", "Wb_en12299").value[res.window] ** 2
    n = int(round(0.01 / float(t[1] - t[0])))
    blocks = np.sqrt(sq[: len(sq) // n * n].reshape(-1, n).mean(axis=1))
    assert c.intervals == len(blocks) > 5 and not c.short
    assert c.a_zp95 == pytest.approx(float(np.percentile(blocks, 95)), rel=1e-12)
    for bad in (0, -1.0, math.inf, math.nan, "5"):
        with pytest.raises(ValueError, match="interval: must be a finite number of seconds > 0"):
            assess.en12299_vertical(res, "car_body_acceleration", interval=bad)  # type: ignore[arg-type]


def test_bad_input_names_the_parameter() -> None:
    res = _synthetic(np.array([1.0]), np.array([10]))
    with pytest.raises(ValueError, match="weighting"):
        assess.weighted_rms(res, "car_body_acceleration", "Wz")
    with pytest.raises(ValueError, match="level"):
        assess.crossing_rate(res, "car_body_acceleration", -1.0)
    with pytest.raises(ValueError, match="method"):
        assess.exceedance_probability(res, "car_body_acceleration", 1.0, method="exact")
    with pytest.raises(ValueError, match="wheel"):
        assess.wheel_unloading(res, 5, 0.6)
    with pytest.raises(ValueError, match="ratio"):
        assess.wheel_unloading(res, 1, -0.1)
    with pytest.raises(ValueError, match="fractiles"):
        assess.expected_maximum(res, "car_body_acceleration", fractiles=(1.5,))
    with pytest.raises(TypeError, match="result"):
        assess.sd("pem", "car_body_acceleration")  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="floor"):
        assess.sd(res, "car_body_floor_acceleration@x")


# --------------------------------------------------------------------------- Monte Carlo

N_MC = 2000
_OUTS = ["wheel_rail_force_1", "car_body_acceleration", "car_body_pitch_acceleration", "rail_displacement"]


@pytest.fixture(scope="module")
def pem_mc() -> tuple[pt.PemResult, pt.MonteCarloResult]:
    case = reduced_case(n_freq=200)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the band's longest wavelength beyond the spectrum's
        return pt.pem(case, outputs=_OUTS), pt.monte_carlo(case, N_MC, seed=7, outputs=_OUTS, keep=_OUTS)


@pytest.mark.slow
def test_rates_and_floor_points_against_monte_carlo(pem_mc: tuple[pt.PemResult, pt.MonteCarloResult]) -> None:
    res, mc = pem_mc
    w = res.window
    se = 1 / math.sqrt(2 * N_MC)  # relative standard error of an SD estimate
    for n in ("wheel_rail_force_1_rate", "rail_displacement_rate", assess.floor_point(8.75),
              assess.floor_point(-8.75), assess.floor_point(8.75) + "_rate"):  # fmt: skip
        ratio = assess.sd(mc, n)[w] / assess.sd(res, n)[w]
        assert np.abs(ratio - 1).max() < 5 * se, (n, np.abs(ratio - 1).max())
        assert abs(ratio.mean() - 1) < 3 * se, (n, ratio.mean())
        # the correlation of y and ẏ (ρ of Rice's formula): standard error ~ 1/√N
        rho_p, rho_m = assess.correlation(res, n, n + "_rate")[w], assess.correlation(mc, n, n + "_rate")[w]
        assert np.abs(rho_p - rho_m).max() < 5 / math.sqrt(N_MC), n


@pytest.mark.slow
@pytest.mark.parametrize("weighting", ["Wk", "Wb"])
def test_weighted_rms_against_filtered_samples(
    pem_mc: tuple[pt.PemResult, pt.MonteCarloResult], weighting: str
) -> None:
    res, mc = pem_mc
    w = res.window
    n = assess.floor_point(8.75)
    p, m = assess.weighted_rms(res, n, weighting, method="time"), assess.weighted_rms(mc, n, weighting)
    assert np.abs(m.value[w] / p.value[w] - 1).max() < 5 / math.sqrt(2 * N_MC)
    assert abs(m.window - p.window) < 4 * m.sampling_error
    # the steady-state (spectral) weighting differs from the filter started from rest only by
    # the filter's start-up transient: a few per cent over this short run
    f = assess.weighted_rms(res, n, weighting)
    assert 0 < f.window / p.window - 1 < 0.1


@pytest.mark.slow
def test_sperling_and_en12299_against_filtered_samples(pem_mc: tuple[pt.PemResult, pt.MonteCarloResult]) -> None:
    res, mc = pem_mc
    n = assess.floor_point(8.75)
    p, m = assess.sperling(res, n, method="time"), assess.sperling(mc, n)
    assert abs(m.window - p.window) < 4 * m.sampling_error, (p.window, m.window, m.sampling_error)
    assert 0 < m.sampling_error < 0.01 * m.window
    ep, em = assess.en12299_vertical(res, n), assess.en12299_vertical(mc, n)
    # Monte Carlo's 95th percentile over the samples' window values lies above PEM's expected RMS
    # (its spread), by less than the spread of a window's mean square allows
    spread = assess.weighted_rms(mc, n, "Wb_en12299").sampling_error * math.sqrt(N_MC)
    assert ep.value < em.value < ep.value + 6 * 2 * spread, (ep.value, em.value, spread)


@pytest.mark.slow
def test_spectral_moments_against_monte_carlo(pem_mc: tuple[pt.PemResult, pt.MonteCarloResult]) -> None:
    res, mc = pem_mc
    w = res.window
    # the Hilbert transform needs a record of many periods of a slowly modulated response: the
    # reduced run (0.3 s) holds 10-20 of the wheel–rail force's; the car body's 1 Hz does not fit
    # (its λ1 is 25-100 % off) and the rail under the passing wheels is modulated as fast as it
    # oscillates (λ1 up to 2.6x off at a passage)
    for n in ("wheel_rail_force_1",):
        lp, lm = assess.spectral_moments(res, n), assess.spectral_moments(mc, n)
        # λ0, λ1: relative sampling error ~ sqrt(2/N) pointwise; λ2 against σ_ẏ² (which holds the
        # envelope's rate too)
        tol = 5 * math.sqrt(2 / N_MC)
        for key in ("lambda0", "lambda1"):
            rel = lm[key][w] / lp[key][w] - 1
            assert np.abs(rel).max() < tol and abs(rel.mean()) < tol / 2, (n, key, np.abs(rel).max(), rel.mean())
        rel = lm["lambda2"][w] / assess.sd(res, n + "_rate")[w] ** 2 - 1
        assert np.abs(rel).max() < tol, (n, np.abs(rel).max())

        # q = sqrt(1 − λ1²/(λ0 λ2)) magnifies the moments' sampling errors where it is small
        # (pointwise it scatters by up to 0.3 here); from the window means it agrees within 0.03
        # (measured 0.290 / 0.293, wheel–rail force)
        def q(m: dict[str, np.ndarray]) -> float:
            return math.sqrt(1 - m["lambda1"][w].mean() ** 2 / (m["lambda0"][w].mean() * m["lambda2"][w].mean()))

        assert abs(q(lm) - q(lp)) < 0.03, (n, q(lm), q(lp))


@pytest.mark.slow
def test_coherence_of_the_window_transforms_against_monte_carlo(
    pem_mc: tuple[pt.PemResult, pt.MonteCarloResult],
) -> None:
    # PEM's exact expectation of the tapered window transforms' cross-spectra against the same
    # estimator on 2000 samples: standard error √2 γ (1 − γ²)/√N, bias (1 − γ²)²/N; measured
    # |z| ≤ 2.5 over the 200 frequencies
    res, mc = pem_mc
    for a, b in (("wheel_rail_force_1", "rail_displacement"), ("wheel_rail_force_1", "car_body_acceleration")):
        gp, gm = assess.coherence(res, a, b, method="fourier"), assess.coherence(mc, a, b)
        assert gp.shape == gm.shape == res.frequency.shape
        se = math.sqrt(2) * np.sqrt(gp) * (1 - gp) / math.sqrt(N_MC)
        assert np.all(np.abs(gm - gp) < 4.5 * se + 3 / N_MC), (a, b, np.abs((gm - gp) / se).max())
    np.testing.assert_allclose(assess.coherence(res, "rail_displacement", "rail_displacement", method="fourier"), 1.0,
                               rtol=1e-12)  # fmt: skip
    with pytest.raises(ValueError, match="method"):
        assess.coherence(mc, "wheel_rail_force_1", "rail_displacement", method="evolutionary")


def _count_se(mc: pt.MonteCarloResult, n: str, b: float) -> tuple[float, float]:
    """Window crossings of b per sample (Hermite-interpolated) and the standard error of the mean."""
    y = assess.samples(mc, n)
    dt = float(mc.time[1] - mc.time[0])
    top = assess._interval_max(y, assess._ddt(y, dt), dt)
    inside = mc.window[:-1] & mc.window[1:]
    k = ((y[:-1] < b) & ((y[1:] >= b) | (top > b)))[inside].sum(axis=0)
    return float(k.mean()), float(k.std(ddof=1) / math.sqrt(len(k)))


@pytest.mark.slow
def test_crossings_exceedance_and_maximum_against_monte_carlo(
    pem_mc: tuple[pt.PemResult, pt.MonteCarloResult],
) -> None:
    res, mc = pem_mc
    n = "wheel_rail_force_1"
    w = res.window
    sigma = float(assess.sd(res, n)[w].mean())
    t = res.time[w]
    for r in (2.0, 2.5, 3.0, 3.5, 4.0):
        b = r * sigma
        expected = float(np.sum(0.5 * (assess.crossing_rate(res, n, b)[w][1:] + assess.crossing_rate(res, n, b)[w][:-1])
                                * np.diff(t)))  # fmt: skip
        got, se = _count_se(mc, n, b)
        # crossings: the count's own sampling error (clumped crossings included) and 3 % of the
        # mean for the 0.8 % scatter of the ensemble's σ, magnified ~r² in the tail
        assert abs(got - expected) < 4 * se + 0.01 * r * r * expected, (r, got, expected, se)
        p_mc = float(assess.exceedance_probability(mc, n, b))
        binom = math.sqrt(max(p_mc * (1 - p_mc), 1e-4) / N_MC)
        p_v = float(assess.exceedance_probability(res, n, b))
        p_p = float(assess.exceedance_probability(res, n, b, method="poisson"))
        # Vanmarcke: within 4 binomial errors plus 15 % (its approximation error on this
        # 11-cycle window at 2-2.5σ); Poisson overestimates by more than that everywhere below 4σ
        assert abs(p_v - p_mc) < 4 * binom + 0.15 * p_mc, (r, p_v, p_mc)
        if r < 4:
            assert p_p - p_mc > abs(p_v - p_mc), (r, p_p, p_v, p_mc)
    em_p, em_m = assess.expected_maximum(res, n), assess.expected_maximum(mc, n)
    assert abs(em_p.expected / em_m.expected - 1) < 0.05
    assert abs(em_p.fractiles[0.95] / em_m.fractiles[0.95] - 1) < 0.03


@pytest.mark.slow
def test_wheel_unloading_against_monte_carlo(pem_mc: tuple[pt.PemResult, pt.MonteCarloResult]) -> None:
    res, mc = pem_mc
    for ratio in (0.3, 0.4, 0.5):
        p_mc = assess.wheel_unloading(mc, 1, ratio)
        binom = math.sqrt(max(p_mc * (1 - p_mc), 1e-4) / N_MC)
        assert abs(assess.wheel_unloading(res, 1, ratio) - p_mc) < 4 * binom + 0.1 * p_mc, ratio
    with pytest.warns(UserWarning, match="loss of contact"):
        assert assess.wheel_unloading(res, 1, 1.0) < 1e-3
