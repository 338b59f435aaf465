"""The spectral estimators used by the cross-check."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import trapezoid

from rideq.simulate import band_rms, psd_rms, welch_psd
from rideq.simulate.spectral import welch


def test_welch_of_white_noise_has_the_one_sided_density():
    fs, sigma = 200.0, 0.3
    x = np.random.default_rng(1).normal(0.0, sigma, 400_000)
    f, p = welch_psd(x, fs, segment=4.0)
    assert f[1] - f[0] == pytest.approx(0.25)
    inner = (f > 1) & (f < fs / 2 - 1)
    # one-sided density of white noise: 2σ²/fs; ~390 averages → 5 % scatter per line
    assert np.mean(p[inner]) == pytest.approx(2 * sigma**2 / fs, rel=0.01)
    assert trapezoid(p, f) == pytest.approx(sigma**2, rel=0.01)


def test_band_rms_separates_two_tones():
    fs = 100.0
    t = np.arange(20_000) / fs
    x = 2.0 * np.sin(2 * np.pi * 3.0 * t) + 0.5 * np.cos(2 * np.pi * 17.0 * t)
    assert band_rms(x, fs) == pytest.approx(np.sqrt(np.mean(x**2)), rel=1e-12)
    assert band_rms(x, fs, 1.0, 10.0) == pytest.approx(2.0 / np.sqrt(2), rel=1e-9)
    assert band_rms(x, fs, 10.0, 50.0) == pytest.approx(0.5 / np.sqrt(2), rel=1e-9)


def test_psd_rms_integrates_over_the_band():
    f = np.linspace(0.0, 10.0, 101)
    p = np.full_like(f, 4.0)
    assert psd_rms(f, p) == pytest.approx(np.sqrt(40.0))
    assert psd_rms(f, p, 2.05, 3.05) == pytest.approx(2.0)  # edges between lines
    assert psd_rms(f, 3 * f**2, 0.0, 2.0) == pytest.approx(np.sqrt(8.0), rel=1e-3)
    with pytest.raises(ValueError):
        psd_rms(f[::-1], p)
    with pytest.raises(ValueError):
        welch_psd(np.zeros(10), 10.0, nperseg=20)


def test_one_welch_estimator():
    """Issue 20 item 3: records and measurements share one Welch estimator, checked
    against a periodogram average written out here (Hann, 50 % overlap, density)."""
    from rideq.measure import estimate
    from rideq.simulate import spectral

    assert estimate.welch is spectral.welch and estimate.WelchEstimate is spectral.WelchEstimate
    fs, nper = 50.0, 100
    x = np.random.default_rng(2).normal(size=1000)
    f, p = welch_psd(x, fs, nperseg=nper)
    est = spectral.welch(x, fs, nperseg=nper)
    np.testing.assert_array_equal(f, est.frequency)
    np.testing.assert_array_equal(p, est.psd)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nper) / nper)  # periodic Hann
    segs = [x[i : i + nper] for i in range(0, x.size - nper + 1, nper // 2)]
    P = np.mean([np.abs(np.fft.rfft(w * (s - s.mean()))) ** 2 for s in segs], axis=0)
    P = P / (fs * np.sum(w**2))
    P[1:-1] *= 2  # one-sided (nper even: Nyquist line single)
    np.testing.assert_allclose(p, P, rtol=1e-10)
    assert est.segments == len(segs)


@pytest.mark.parametrize(
    "n, nper, overlap, window",
    [
        (10_000, 256, 0.5, "hann"),
        (10_001, 255, 0.3, "hann"),
        (4_096, 4_096, 0.5, "hann"),
        (5_000, 512, 0.0, "hamming"),
        (7_777, 300, 0.75, "boxcar"),
    ],
)
def test_welch_equals_scipy(n, nper, overlap, window):
    """rideq's numpy Welch average is scipy.signal.welch (detrend constant, density,
    one-sided), even and odd segment lengths, any overlap, any window."""
    from scipy import signal

    x = np.random.default_rng(n).normal(size=n) + 3.0 + np.linspace(0, 1, n)
    est = welch(x, 100.0, window=window, nperseg=nper, overlap=overlap)
    f, p = signal.welch(
        x,
        100.0,
        window=window,
        nperseg=nper,
        noverlap=est.noverlap,
        detrend="constant",
        scaling="density",
        return_onesided=True,
    )
    np.testing.assert_array_equal(est.frequency, f)
    # both are sums of the same squares: rounding ~ segments × eps of the largest line (the
    # mean line of a boxcar is itself rounding after the mean is removed)
    tol = 1e-12 * max(est.segments, 1)
    np.testing.assert_allclose(est.psd, p, rtol=tol, atol=tol * p.max())


def test_chi2_ppf_is_scipy_stats():
    from scipy import stats

    from rideq.simulate.spectral import chi2_ppf

    nu = np.array([0.5, 1, 2, 7.3, 40, 1e4])
    for p in (0.05, 0.5, 0.95):
        np.testing.assert_allclose(chi2_ppf(p, nu), stats.chi2.ppf(p, nu), rtol=1e-12)
