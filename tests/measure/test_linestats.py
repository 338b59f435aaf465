"""rideq.measure.linestats against brute-force Monte Carlo and closed forms.

The Monte Carlo process is made here with numpy alone: a Gaussian process of
period M ≫ the record (random complex Fourier amplitudes on the rfft bins of
M samples, E|c_m|² = G(f_m)·fs·M/4 per real and imaginary part), its Welch
estimates taken with ``scipy.signal.welch`` (Hann, 50 % overlap).  Its
spectrum is the line spectrum G(f_m)·fs/M, so the statistics computed from G
on the same grid are exact for it: the Monte-Carlo estimates must agree within
their standard errors (jackknife over 50 groups; |z| < 5 for every line and
statistic, a family-wise false-failure probability below 0.2 %).
"""

import numpy as np
import pytest
from scipy import signal

from rideq.measure.linestats import (
    deviance_nuisances,
    line_statistics,
    white_line_correlation,
    window_transform,
)

FS, N, K = 64.0, 64, 12  # 1-Hz lines, 12 segments of 64 samples, step 32
STEP = N // 2
M = 2**14  # period of the synthetic process: 256 grid points per line
NREC = STEP * (K + 1)


def coloured_psd(f):
    """A lightly damped resonance (10.3 Hz, ζ = 0.4 %: half-power width 0.08 Hz,
    a twelfth of a line) on a steep low-pass slope (f⁻¹² above 3 Hz) [unit²/Hz]."""
    r = f / 10.3
    res = 1.0 / ((1 - r**2) ** 2 + (2 * 0.004 * r) ** 2)
    slope = 1e4 / (1 + (f / 3.0) ** 2) ** 6
    return 2e-3 * res + slope + 1e-2


def monte_carlo(psd, reps=6000, groups=50, seed=1):
    """Welch estimates of ``reps`` records; per line the estimates of (mean, dof,
    ρ₁, ρ₂) and their jackknife standard errors over ``groups`` groups."""
    rng = np.random.default_rng(seed)
    fm = np.fft.rfftfreq(M, 1 / FS)
    G = psd(fm)
    G[0] = G[-1] = 0.0
    amp = np.sqrt(G * FS * M) / 2
    P = []
    for _ in range(reps // 500):
        c = (rng.standard_normal((500, fm.size)) + 1j * rng.standard_normal((500, fm.size))) * amp
        x = np.fft.irfft(c, M, axis=1)[:, :NREC]
        _, p = signal.welch(x, FS, window="hann", nperseg=N, noverlap=N - STEP, axis=1)
        P.append(p)
    P = np.concatenate(P)

    def stats(Q):
        mu = Q.mean(0)
        var = Q.var(0)
        z = (Q - mu) / np.sqrt(var)
        r1 = np.mean(z[:, :-1] * z[:, 1:], axis=0)
        r2 = np.mean(z[:, :-2] * z[:, 2:], axis=0)
        return np.concatenate([mu, 2 * mu**2 / var, r1, r2])

    full = stats(P)
    idx = np.arange(P.shape[0]) % groups
    jack = np.array([stats(P[idx != g]) for g in range(groups)])
    se = np.sqrt((groups - 1) / groups * np.sum((jack - jack.mean(0)) ** 2, axis=0))
    n = P.shape[1]
    split = np.split(np.arange(full.size), [n, 2 * n, 3 * n - 1])
    return fm, G, [(full[s], se[s]) for s in split]


def exact(fm, G, lines):
    st = line_statistics(fm, G, FS, N, K, lines=lines, span_bins=None)
    return [st.expected, st.dof, st.rho[:, 0], st.rho[:, 1]]


@pytest.fixture(scope="module")
def coloured():
    return monte_carlo(coloured_psd)


def test_coloured_spectrum_matches_monte_carlo(coloured):
    """Mean, effective dof and the next-two-line correlations of every line from
    2 Hz to 30 Hz (the mean-removed lines 0, 1 excluded) within 5 standard errors."""
    fm, G, mc = coloured
    lines = np.arange(2, 31)
    ex = exact(fm, G, lines)
    for name, (val, se), want in zip(("mean", "dof", "rho1", "rho2"), mc, ex, strict=True):
        z = (val[lines] - want) / se[lines]
        assert np.max(np.abs(z)) < 5, (name, lines[np.argmax(np.abs(z))], np.max(np.abs(z)))


def test_resonance_is_far_from_the_white_noise_values(coloured):
    """The check can fail: at the resonance line the white-noise values (Welch's
    equivalent dof, the white line correlations) are many standard errors off the
    Monte Carlo, and the exact values are not."""
    fm, G, mc = coloured
    k = 10
    (_, _), (dof, dof_se), (r1, r1_se), (_, _) = mc
    nu_white = 2 * K / (1 + 2 * (1 - 1 / K) / 36)  # 50 %-overlap Hann, ρ_time = 1/6
    assert abs(dof[k] - nu_white) > 10 * dof_se[k]
    assert abs(r1[k] - white_line_correlation(K)[0]) > 10 * r1_se[k]
    ex = exact(fm, G, np.array([k]))
    assert abs(dof[k] - ex[1][0]) < 5 * dof_se[k]


def test_white_noise_closed_forms():
    """White noise: ν = 2K/(1 + 2(1 − 1/K)/36) (Welch 1967, ρ = 1/6 at 50 % Hann
    overlap), ρ_j = (|c₀(j)|² + 2(1 − 1/K)|c₁(j)|²)/(1 + 2(1 − 1/K)/36) with
    c₀ = (−2/3, 1/6), |c₁| = (4/(9π), 1/12); without overlap ν = 2K, ρ = (4/9, 1/36)."""
    h = FS / N / 8  # fs/h = 512 samples ≥ (K − 1)·32 + 64
    f = np.arange(0, FS / 2 + h / 2, h)
    G = np.full(f.size, 3.0)
    st = line_statistics(f, G, FS, N, K, lines=np.arange(3, 29))
    g = 2 * (1 - 1 / K)
    den = 1 + g / 36
    assert np.allclose(st.expected, 3.0, rtol=1e-4)  # span-truncated tails: < 1e-4
    assert np.allclose(st.dof, 2 * K / den, rtol=1e-4)
    assert np.allclose(st.rho[:, 0], (4 / 9 + g * (4 / (9 * np.pi)) ** 2) / den, rtol=1e-4)
    assert np.allclose(st.rho[:, 1], (1 / 36 + g / 144) / den, rtol=1e-3)
    st0 = line_statistics(f, G, FS, N, K, noverlap=0, lines=np.arange(3, 29), max_lag=3)
    assert np.allclose(st0.dof, 2 * K, rtol=1e-4)
    assert np.allclose(st0.rho, [4 / 9, 1 / 36], rtol=1e-3)
    with pytest.raises(ValueError, match="too coarse"):
        line_statistics(f[::2], G[::2], FS, N, K)
    # the 0-Hz line is real: half the degrees of freedom
    full = line_statistics(f, G, FS, N, K, lines=[0], span_bins=None)
    assert full.dof[0] == pytest.approx(K / den, rel=1e-6)


def test_window_transform_is_the_direct_sum():
    """Closed-form Hann transform = Σ w[n] e^{−i2πΔf n/fs} of scipy's periodic window."""
    offs = np.linspace(-7.3, 5.1, 57)
    w = signal.get_window("hann", N)
    direct = np.exp(-2j * np.pi * np.outer(offs, np.arange(N)) / FS) @ w
    assert np.allclose(window_transform(offs, N, FS), direct, atol=1e-9 * N)


def test_deviance_fit_absorbs_two_per_parameter():
    """Level, slope and noise floor fitted by deviance_nuisances on Welch lines of a
    numpy-synthesised process (a steep spectrum on a white floor, 112 lines, ν ≈ 23):
    the parameters are recovered, and the deviance drops below its value at the true
    expectation by 3·(1 + 2(ρ₁ + ρ₂)) ≈ 6.0 on average, not by 3 as for independent
    lines (Wilks) — the correlated lines move together (within 4 standard errors of
    800 records; 3 is more than 10 away)."""
    fs, n, k_seg = 64.0, 256, 12
    step = n // 2
    m = 2**15
    rng = np.random.default_rng(5)
    fm = np.fft.rfftfreq(m, 1 / fs)
    shape = np.where(fm > 0, 1e3 / (1 + (fm / 2.0) ** 4), 0.0)
    G = shape + 0.05
    G[0] = G[-1] = 0.0
    amp = np.sqrt(G * fs * m) / 2
    k = np.arange(8, 120)
    f = k * fs / n
    st = line_statistics(fm, G, fs, n, k_seg, lines=k)
    model = line_statistics(fm, shape, fs, n, k_seg, lines=k).expected
    nu = st.dof
    x = np.log(f) - np.mean(np.log(f))
    out = []
    for _ in range(800):
        c = (rng.standard_normal(fm.size) + 1j * rng.standard_normal(fm.size)) * amp
        y = np.fft.irfft(c, m)[: step * (k_seg + 1)]
        _, p = signal.welch(y, fs, window="hann", nperseg=n, noverlap=n - step)
        S = p[k]
        mu, level, beta, floor = deviance_nuisances(S, model, nu, x, start=(1.0, 0.0, 0.05))
        dev_true = np.sum(nu * (S / st.expected - 1 - np.log(S / st.expected)))
        out.append((dev_true - np.sum(nu * (S / mu - 1 - np.log(S / mu))), level, beta, floor))
    out = np.array(out)
    mean, se = out.mean(0), out.std(0) / np.sqrt(len(out))
    assert np.all(np.abs(mean[1:] - (1.0, 0.0, 0.05)) < 4 * se[1:])
    want = 3 * (1 + 2 * sum(white_line_correlation(k_seg)))
    assert abs(mean[0] - want) < 4 * se[0]
    assert mean[0] - 3 > 10 * se[0]
