"""The statistics of the measurement loop against what they claim, on synthetic
arrays (no vehicle model): the goodness-of-fit test's size on white noise through
the same Welch estimator, the comb scan's choice between λ, 2λ and λ/2, the
instrument-artefact detectors, and Welch with clipped segments left out."""

import numpy as np
import pytest
from scipy import signal

from rideq.measure.artefacts import spectrum_lines, time_series_artefacts
from rideq.measure.estimate import welch
from rideq.measure.residual import MeasuredSpectrum, comb_scan, comb_wavelengths, goodness_of_fit

FS = 100.0


@pytest.mark.parametrize("duration", [60.0, 300.0])
def test_goodness_of_fit_size_on_white_noise(duration):
    """White noise of known PSD 2σ²/fs through Welch: the test rejects the true PSD
    at the 5 % level in 5 % of records.  Over 300 records the rejection count is
    binomial(300, 0.05): mean 15, sd 3.8, so [4, 28] is a ±3.4σ acceptance."""
    rng = np.random.default_rng(7)
    rej = 0
    for _ in range(300):
        e = welch(rng.standard_normal(int(duration * FS)), FS, 8.0)
        sel = (e.frequency >= 0.5) & (e.frequency <= 20.0)
        g = goodness_of_fit(e.psd[sel], np.full(sel.sum(), 2 / FS), e.dof[sel])
        rej += g["p_value"] < 0.05
    assert 4 <= rej <= 28


def test_goodness_of_fit_rejects_a_half_db_error_on_long_records_only_if_real():
    """A model 1 dB low everywhere is rejected on 300 s of white noise; the true
    model is not (p well above 5 %: the deviance sits at its expectation)."""
    rng = np.random.default_rng(3)
    e = welch(rng.standard_normal(int(300 * FS)), FS, 8.0)
    sel = (e.frequency >= 0.5) & (e.frequency <= 20.0)
    mu = np.full(sel.sum(), 2 / FS)
    assert goodness_of_fit(e.psd[sel], mu * 10**-0.1, e.dof[sel])["p_value"] < 1e-6
    g = goodness_of_fit(e.psd[sel], mu, e.dof[sel])
    assert abs(g["deviance"] - g["expected"]) < 4 * g["sd"]


def _train(lam, V, f, harmonics, height_db=8.0):
    """A residual [dB] with lines at the given harmonics n of V/λ (nearest line)."""
    r = np.zeros(f.size)
    for n in harmonics:
        i = int(np.argmin(np.abs(f - n * V / lam)))
        if f.min() < n * V / lam < f.max():
            r[i] = height_db
    return r


def test_comb_scan_finds_the_spacing_of_a_line_train():
    """Joints every 18 m at 70 km/h: lines every 1.08 Hz over 0.5-20 Hz; the scan's
    best wavelength is within half a line of 18 m, and its 2λ and λ/2 are offered."""
    V, df = 70 / 3.6, 0.125
    f = np.arange(0.5, 20.0 + 1e-9, df)
    rng = np.random.default_rng(1)
    r = _train(18.0, V, f, range(1, 20)) + 0.7 * rng.standard_normal(f.size)
    lams = comb_wavelengths([(V, f, r, 0.7)], 0.9 * V / 20.0, 80.0)
    assert abs(lams[0] / 18.0 - 1) < 0.5 * df / 20.0 * 20  # within one grid step of λ·Δf/f
    assert any(abs(x / 36.0 - 1) < 0.01 for x in lams) and any(abs(x / 9.0 - 1) < 0.01
                                                               for x in lams)


def test_comb_scan_tells_lambda_from_half_lambda_by_the_odd_harmonics():
    """With odd harmonics present λ scores above λ/2; with only even harmonics (the
    train really has period λ/2) λ/2 scores above λ."""
    V, df = 200 / 3.6, 0.125
    f = np.arange(0.5, 20.0 + 1e-9, df)
    lam, Z = comb_scan([(V, f, _train(25.0, V, f, range(1, 10)), 0.7)], 3.0, 80.0)
    z = lambda x: Z[np.argmin(np.abs(lam - x))]  # noqa: E731
    assert z(25.0) > z(12.5) and z(25.0) > z(50.0)
    lam, Z = comb_scan([(V, f, _train(25.0, V, f, range(2, 10, 2)), 0.7)], 3.0, 80.0)
    assert z(12.5) > z(25.0)


def test_time_series_artefacts_clipping_dc_drift_and_a_clean_record():
    rng = np.random.default_rng(5)
    x = signal.lfilter([1.0], [1.0, -0.9], rng.standard_normal(20000)) * 0.05
    assert time_series_artefacts(x, FS) == []  # Gaussian, zero mean, no trend
    s = float(np.std(x))
    kinds = {a["kind"]: a for a in time_series_artefacts(np.clip(x, -2 * s, 2 * s), FS)}
    # P(|N| > 2) = 4.55 %: the clipped fraction, within its binomial scatter
    # (correlated samples: a few times the independent sd 0.15 %)
    assert abs(kinds["clipping"]["fraction"] - 0.0455) < 0.015
    t = np.arange(x.size) / FS
    kinds = {a["kind"]: a for a in time_series_artefacts(x + 0.3 + 0.2 * t / t[-1], FS)}
    assert set(kinds) == {"dc_offset", "drift"}
    assert kinds["dc_offset"]["value_m_s2"] == pytest.approx(0.4, abs=0.02)  # 0.3 + mean drift
    assert kinds["drift"]["change_m_s2"] == pytest.approx(0.2, abs=0.02)


def test_a_16_7_hz_line_is_named_with_both_readings_on_one_speed():
    rng = np.random.default_rng(2)
    t = np.arange(int(100 * FS)) / FS
    x = 0.05 * rng.standard_normal(t.size)
    clean = MeasuredSpectrum(welch(x, FS, 8.0), 300 / 3.6, (0.0, 0.0, None))
    assert spectrum_lines(clean, (0.5, 20.0)) == []
    y = x + 0.03 * np.sin(2 * np.pi * 50 / 3 * t)  # 9e-4 peak PSD vs 5e-5 noise
    m = MeasuredSpectrum(welch(y, FS, 8.0), 300 / 3.6, (0.0, 0.0, None))
    (line,) = spectrum_lines(m, (0.5, 20.0))
    assert line["frequency_hz"] == pytest.approx(16.667, abs=0.01) and line["excluded"]
    assert line["ambiguous"] and "5 m" in line["readings"][1]  # λ = V/f = 83.3/16.7
    # the same line at a second speed: an instrument line, no longer ambiguous
    m2 = MeasuredSpectrum(welch(y, FS, 8.0), 200 / 3.6, (0.0, 0.0, None))
    (line,) = spectrum_lines(m, (0.5, 20.0), [m, m2])
    assert not line["ambiguous"] and line["excluded"]


def test_clean_estimate_leaves_clipped_stretches_out():
    """Clipped samples in the first 10 s of a 200-s record: the estimate is that of
    the clean rest (same PSD, its ν), and the clipping artefact says it was excluded."""
    from rideq.measure.artefacts import clean_estimate

    rng = np.random.default_rng(4)
    x = rng.standard_normal(20000)
    x[:1000] = np.clip(x[:1000], -1.0, 1.0)
    x[1000:] *= 0.2  # the record's extremes are the clipping levels
    est, arts = clean_estimate(x, FS, 8.0)
    (clip,) = [a for a in arts if a["kind"] == "clipping"]
    assert clip["excluded"]
    i = int(np.flatnonzero(np.abs(x) >= 1.0)[-1]) + 1
    ref = welch(x[i:], FS, 8.0)
    np.testing.assert_allclose(est.psd, ref.psd, rtol=1e-12)
    np.testing.assert_allclose(est.dof, ref.dof, rtol=1e-12)


def test_hann_kernel_closed_form_equals_the_window_sum():
    """The O(1) Dirichlet form of the Hann kernel against Σ w[n] e^{−iθn} summed over
    the periodic Hann window (to rounding, relative to the main-lobe peak)."""
    from rideq.measure.estimate import kernel

    N, fs = 800, 100.0
    off = np.linspace(-40.0, 40.0, 4001)
    w = signal.get_window("hann", N)
    ref = np.abs(np.exp(-2j * np.pi * np.outer(off, np.arange(N)) / fs) @ w) ** 2
    ref /= fs * np.sum(w**2)
    np.testing.assert_allclose(kernel(off, N, fs), ref, rtol=0, atol=1e-12 * ref.max())
