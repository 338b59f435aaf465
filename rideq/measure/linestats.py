"""Exact second-order statistics of Welch lines for a coloured spectrum.

A Welch estimate averages K periodograms of windowed segments, S samples
apart.  For a zero-mean stationary Gaussian process of two-sided PSD S₂(ν)
(one-sided G = 2S₂) the windowed DFT of segment a at frequency f is
X_a(f) = ∫ e^{i2πνaS/fs} W(f − ν) dZ(ν), W(θ) = Σ_{n<N} w[n] e^{−i2πθn/fs}
the window's complex spectral window, so

    C_d(f, g) = E[X_a(f) X_b(g)*] = ∫ S₂(ν) W*(ν − f) W(ν − g) e^{i2πν dS/fs} dν,
    P_d(f, g) = E[X_a(f) X_b(g)]  = ∫ S₂(ν) W*(ν − f) W(ν + g) e^{i2πν dS/fs} dν,

d = a − b, and by Isserlis' theorem Cov(|X_a(f)|², |X_b(g)|²) = |C_d|² + |P_d|².
The one-sided density estimate Ŝ_k = c_k/K Σ_a |X_a(f_k)|²,
c_k = 2/(fs Σw²) (1/(fs Σw²) at 0 Hz and Nyquist), therefore has

    E[Ŝ_k] = c_k C_0(f_k, f_k) = ∫ G(ν) K(f_k − ν) dν,
    Cov(Ŝ_k, Ŝ_l) = c_k c_l / K² Σ_{|d|<K} (K − |d|) (|C_d(f_k, f_l)|² + |P_d(f_k, f_l)|²),

exactly (the integral taken as a sum over the given grid).  From them
:func:`line_statistics` returns per line the expected estimate, the effective
degrees of freedom ν_k = 2 E[Ŝ_k]²/Var Ŝ_k (Satterthwaite: the χ²_ν/ν law with
the same mean and variance) and the correlations of Ŝ_k with Ŝ_{k+1}, Ŝ_{k+2}.

For white noise they reduce to the textbook values: ν = 2K/(1 + 2Σ(1 − d/K)ρ_d²)
(Welch 1967, :func:`rideq.simulate.spectral.equivalent_dof`) and, for a single
Hann periodogram, line correlations 4/9 and 1/36 (Harris 1978); averaged over
50 %-overlapping segments the overlap adds cross-segment, cross-line terms and
the correlations of the Welch average are slightly higher, 0.459 and 0.039
(:func:`white_line_correlation`).
For a spectrum that changes within the kernel's width (a resonance narrower
than a few bins, a steep slope) all three differ from the white values; this
module computes them from the model PSD.

:func:`deviance_nuisances` is the maximum-likelihood (deviance-minimising) fit
of a level, slope and noise floor that the deviance test of
:func:`rideq.measure.residual.goodness_of_fit` assumes; on correlated lines each
such parameter absorbs about 1 + 2(ρ₁ + ρ₂) ≈ 2 of the deviance, not 1
(docs/calibration.md §9).

Segment mean removal (``detrend="constant"``) is not modelled: for the
periodic Hann window it changes only lines 0 and 1 (the window's DFT is zero
at every other bin).

References: Welch, IEEE Trans. Audio Electroacoust. 15 (1967) 70–73; Harris,
Proc. IEEE 66 (1978) 51–83; Bendat & Piersol, *Random Data*, 4th ed., §11.5;
Percival & Walden, *Spectral Analysis for Physical Applications* (1993) §6.17.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..simulate.spectral import window_values
from .estimate import window_transform

__all__ = [
    "LineStatistics",
    "window_transform",
    "line_statistics",
    "white_line_correlation",
    "deviance_nuisances",
]


class LineStatistics(NamedTuple):
    """Per-line statistics of a Welch estimate (:func:`line_statistics`).

    frequency : line frequencies k·fs/N [Hz]
    expected : E[Ŝ_k], the expected one-sided estimate [unit²/Hz]
    dof : effective degrees of freedom 2E²/Var [-]
    rho : (n, 2) correlations Corr(Ŝ_k, Ŝ_{k+1}), Corr(Ŝ_k, Ŝ_{k+2}) [-]
    """

    frequency: np.ndarray
    expected: np.ndarray
    dof: np.ndarray
    rho: np.ndarray


def _window_values(nperseg: int, window: str) -> np.ndarray:
    return window_values(window, nperseg)


def _checked_grid(f, psd, fs, nperseg, segments, noverlap, max_lag):
    """The arguments of :func:`line_statistics` checked: (f, G, N, K, S, h, Δf, q, lag)."""
    f = np.asarray(f, dtype=float)
    G = np.asarray(psd, dtype=float)
    if f.ndim != 1 or f.shape != G.shape or f.size < 2:
        raise ValueError("f and psd must be 1-D arrays of the same length (≥ 2)")
    if not np.all(np.isfinite(G)) or np.any(G < 0):
        raise ValueError("psd must be finite and non-negative")
    N = int(nperseg)
    K = int(segments)
    if N < 4 or K < 1:
        raise ValueError("nperseg must be ≥ 4 and segments ≥ 1")
    step = N // 2 if noverlap is None else N - int(noverlap)
    if not 0 < step:
        raise ValueError("noverlap must be smaller than nperseg")
    h = float(f[1] - f[0])
    df = fs / N
    q = int(round(df / h))
    if abs(f[0]) > 1e-9 * h or q < 1 or abs(q * h - df) > 1e-6 * h:
        raise ValueError("f must start at 0 with a spacing fs/(q·nperseg), q a whole number")
    if np.max(np.abs(np.diff(f) - h)) > 1e-6 * h:
        raise ValueError("f must be uniform")
    lag_max = K - 1 if max_lag is None else min(int(max_lag), K - 1)
    if q * N < lag_max * step + N:
        raise ValueError(
            f"grid step {h:g} Hz too coarse for lags up to {lag_max} segments: "
            f"need fs/h ≥ {lag_max * step + N} samples (q ≥ {(lag_max * step + N) / N:g})"
        )
    return f, G, N, K, step, h, df, q, lag_max


def line_statistics(
    f,
    psd,
    fs: float,
    nperseg: int,
    segments: int,
    noverlap: int | None = None,
    window: str = "hann",
    lines=None,
    span_bins: int | None = 32,
    max_lag: int | None = None,
) -> LineStatistics:
    """Expected estimate, effective dof and next-two-line correlations per Welch line.

    Parameters
    ----------
    f : uniform grid 0, h, 2h, … [Hz], h = fs/(q·nperseg) for a whole q with
        q·nperseg ≥ max_lag·S + nperseg: a PSD sampled every h is that of a
        process of period fs/h samples, which must exceed the span of the
        segments correlated (h ≲ 1/record length for all lags)
    psd : the process's one-sided PSD G on ``f`` [unit²/Hz]; zero beyond the grid
        (a discrete-time PSD: aliasing, if any, already folded in)
    fs : sample rate [Hz]
    nperseg : segment length N [samples]
    segments : number K of averaged segments
    noverlap : overlap [samples] (default N/2); the segment step is S = N − noverlap
    window : scipy window name (closed form for ``"hann"``)
    lines : line indices k (f_k = k·fs/N) to return (default: every line of the
        grid whose ±``span_bins`` neighbourhood lies in [−fs/2, fs/2])
    span_bins : the integrals run over ±``span_bins`` bins around each line
        (the kernel product decays as Δ⁻⁶ in power for Hann); None for the whole
        period [−fs/2, fs/2), exact for any spectrum
    max_lag : largest segment lag |a − b| included (default K − 1, all); lags whose
        segments do not overlap contribute only where the spectrum is narrower
        than a line (e.g. ⌈N/S⌉ is exact for a locally white spectrum)

    Returns
    -------
    LineStatistics(frequency [Hz], expected [unit²/Hz], dof [-], rho (n, 2) [-])
    """
    f, G, N, K, step, h, df, q, lag_max = _checked_grid(
        f, psd, fs, nperseg, segments, noverlap, max_lag
    )
    n_half = N // 2
    if span_bins is None:  # one whole period of grid points
        offs = np.arange(-(N * q // 2), N * q - N * q // 2)
    else:
        offs = np.arange(-int(span_bins) * q, int(span_bins) * q + 1)
    if lines is None:
        k_max = min(n_half, (f.size - 1) // q)
        lines = np.arange(0, k_max + 1)
    k = np.asarray(lines, dtype=int)
    if np.any(k < 0) or np.any(k > n_half):
        raise ValueError("line indices must be in [0, nperseg/2]")

    # two-sided, fs-periodic PSD × grid step on ν = f_k + o·h, folded onto the grid
    period = N * q  # grid points per fs
    s2h = G * h / 2

    def density(kk):
        idx = (kk[:, None] * q + offs[None, :]) % period
        idx = np.where(idx > period // 2, period - idx, idx)
        inside = idx < G.size
        return np.where(inside, s2h[np.minimum(idx, G.size - 1)], 0.0)

    W0 = window_transform(offs * h, N, fs, window)
    lags = np.arange(-lag_max, lag_max + 1)
    # e^{i2πν dS/fs}: the factor e^{i2π f_k dS/fs} has unit modulus and drops out of |C_d|²
    E = np.exp(2j * np.pi * np.multiply.outer(offs * h, lags) * step / fs)
    weight = (K - np.abs(lags)) / K**2
    w2 = float(np.sum(_window_values(N, window) ** 2))

    def scale(kk):
        c = np.full(kk.shape, 2.0 / (fs * w2))
        c[(kk == 0) | ((N % 2 == 0) & (kk == n_half))] = 1.0 / (fs * w2)
        return c

    def cov(kk, j):
        """Cov(Ŝ_k, Ŝ_{k+j}) and, for j = 0, E[Ŝ_k]."""
        a = density(kk) * np.conj(W0)[None, :]
        Wl = window_transform(offs * h - j * df, N, fs, window)
        nu = (kk[:, None] * q + offs[None, :]) * h  # ν [Hz]
        Wimg = window_transform(nu + (kk[:, None] + j) * df, N, fs, window)
        C = (a * Wl[None, :]) @ E
        P = (a * Wimg) @ E
        c = (np.abs(C) ** 2 + np.abs(P) ** 2) @ weight * scale(kk) * scale(kk + j)
        mean = (C[:, lag_max].real * scale(kk)) if j == 0 else None
        return c, mean

    var, mean = cov(k, 0)
    dof = 2 * mean**2 / np.where(var > 0, var, np.nan)
    rho = np.empty((k.size, 2))
    for j in (1, 2):
        ok = k + j <= n_half
        c, _ = cov(k, j)
        vj, _ = cov(np.minimum(k + j, n_half), 0)
        rho[:, j - 1] = np.where(ok, c / np.sqrt(var * vj), np.nan)
    return LineStatistics(k * df, mean, dof, rho)


def white_line_correlation(segments: int) -> tuple[float, float]:
    """Correlations of adjacent and next-but-one lines of a Hann Welch average with
    50 % overlap of K segments, for white noise (closed form) [-].

    With c_d(j) = Σ_n w[n] w[n + dN/2] e^{i2πjn/N} / Σw²: c_0 = (1, −2/3, 1/6),
    |c_{±1}| = (1/6, 4/(9π), 1/12), so
    ρ_j = (|c_0(j)|² + 2(1 − 1/K)|c_1(j)|²) / (1 + 2(1 − 1/K)/36):
    (4/9, 1/36) for one periodogram, (0.4590, 0.0395) for K → ∞.
    """
    g = 2 * (1 - 1 / segments)
    den = 1 + g / 36
    r1 = (4 / 9 + g * (4 / (9 * np.pi)) ** 2) / den
    r2 = (1 / 36 + g / 144) / den
    return float(r1), float(r2)


def deviance_nuisances(S, M, dof, x, shape=None, start=None, slope_max: float = np.inf):
    """Track level c, slope β and noise floor N that minimise the Gamma deviance.

    μ_k = c·e^{β x_k}·M_k + N·B_k, minimising D = Σ ν_k (Ŝ_k/μ_k − 1 − ln(Ŝ_k/μ_k))
    (the maximum-likelihood fit of lines Ŝ_k = μ_k χ²_ν/ν; the deviance test's
    parameter count assumes it) by L-BFGS-B on (ln c, β, ln N).

    Parameters
    ----------
    S : measured lines [unit²/Hz];  M : the model's expected estimate at them [unit²/Hz]
    dof : ν per line [-];  x : slope regressor per line, e.g. ln of the wavenumber [-]
    shape : noise-floor shape B per line (default 1: white) [-]
    start : (c, β, N) to start from (default: c from the mean ratio, β = 0, N small)
    slope_max : bound on |β| [-]

    Returns
    -------
    (μ [unit²/Hz], c [-], β [-], N [unit²/Hz])

    Each parameter fitted this way lowers the expected deviance by about
    1 + 2(ρ₁ + ρ₂) ≈ 2 (not 1) when it moves adjacent, correlated lines together
    (:func:`white_line_correlation`): tr(I⁻¹J), J the score's variance.
    """
    from scipy import optimize

    S = np.asarray(S, dtype=float)
    M = np.asarray(M, dtype=float)
    nu = np.broadcast_to(np.asarray(dof, dtype=float), S.shape)
    x = np.asarray(x, dtype=float)
    B = np.ones_like(S) if shape is None else np.asarray(shape, dtype=float)
    if start is None:
        start = (float(np.mean(S) / np.mean(M)), 0.0, 1e-3 * float(np.min(S / B)))
    u0 = np.array([np.log(start[0]), start[1], np.log(max(start[2], 1e-300))])

    def f(u):
        cg = np.exp(u[0] + u[1] * x) * M
        nb = np.exp(u[2]) * B
        mu = cg + nb
        r = S / mu
        g = nu * (mu - S) / mu**2
        val = float(np.sum(nu * (r - 1 - np.log(r))))
        return val, np.array([np.sum(g * cg), np.sum(g * cg * x), np.sum(g * nb)])

    lo = float(np.log(np.min(S / B))) - 40.0
    res = optimize.minimize(
        f,
        u0,
        jac=True,
        method="L-BFGS-B",
        bounds=[(None, None), (-slope_max, slope_max), (lo, None)],
    )
    u = res.x
    c, beta, n = float(np.exp(u[0])), float(u[1]), float(np.exp(u[2]))
    return c * np.exp(beta * x) * M + n * B, c, beta, n
