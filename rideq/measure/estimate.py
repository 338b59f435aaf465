"""PSD estimation of measured records and the estimator's exact expectation.

Welch's method (Hann windows, 50 % overlap by default, mean removal per
segment, one-sided density) with the equivalent degrees of freedom ν of the
averaged periodogram and χ² confidence intervals: :func:`welch`, rideq's one
Welch estimator, defined in :mod:`rideq.simulate.spectral` (which the
simulator's records use too) and re-exported here.  :func:`expected_welch`
puts a model PSD through the *same* estimator — the true PSD smeared by the
window's spectral kernel — so model and measurement are compared like with
like (docs/design.md §7: a Welch PSD of a sharp, lightly damped peak is biased
low; a sinusoid appears as the kernel's shape).

References: Welch (1967); Bendat & Piersol, *Random Data*, 4th ed., §11.5
(overlap, equivalent degrees of freedom); Harris (1978) for window kernels.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..simulate.spectral import WelchEstimate, equivalent_dof, welch, window_values

__all__ = [
    "WelchEstimate",
    "welch",
    "equivalent_dof",
    "kernel",
    "expected_welch",
    "welch_grid",
    "welch_smear",
    "expected_bands",
    "band_edges",
]


def window_transform(offsets, nperseg: int, fs: float, window: str = "hann") -> np.ndarray:
    """Complex spectral window W(Δf) = Σ_{n<N} w[n] e^{−i2πΔf n/fs} [-].

    For the periodic Hann window in closed form, ½D(θ) − ¼D(θ − 2π/N) −
    ¼D(θ + 2π/N), θ = 2πΔf/fs, with the Dirichlet sum
    D(φ) = Σ_{n<N} e^{−iφn} = (1 − e^{−iφN})/(1 − e^{−iφ}) (Harris 1978);
    other windows (:func:`rideq.simulate.spectral.window_values`) are summed directly.
    |W|²/(fs Σw²) is :func:`rideq.measure.estimate.kernel`.
    """
    offs = np.asarray(offsets, dtype=float)
    N = int(nperseg)
    if window == "hann":
        th = 2 * np.pi * offs / fs

        def dirichlet(phi):
            den = 1 - np.exp(-1j * phi)
            small = np.abs(den) < 1e-9
            val = (1 - np.exp(-1j * phi * N)) / np.where(small, 1.0, den)
            return np.where(small, N, val)

        step = 2 * np.pi / N
        return 0.5 * dirichlet(th) - 0.25 * dirichlet(th - step) - 0.25 * dirichlet(th + step)
    w = window_values(window, N)
    n = np.arange(N)
    flat = offs.reshape(-1)
    out = np.empty(flat.size, dtype=complex)
    for i in range(0, flat.size, 4096):  # bounded memory
        ph = np.exp(-2j * np.pi * np.multiply.outer(flat[i : i + 4096], n) / fs)
        out[i : i + 4096] = ph @ w
    return out.reshape(offs.shape)


def kernel(offsets: np.ndarray, nperseg: int, fs: float, window: str = "hann") -> np.ndarray:
    """Spectral kernel of a Welch estimate, K(Δf) = |Σ w[n] e^{−i2πΔf n/fs}|² / (fs Σ w²).

    ∫K dΔf = 1 (Parseval), so E[Ŝ(f)] = ∫ G(ν) K(f − ν) dν for a stationary
    process of one-sided PSD G (aliasing and the negative-frequency image
    ignored) and a line of power P at f₀ contributes P·K(f − f₀).  [1/Hz]

    The sum is :func:`window_transform` (for the periodic Hann window in closed
    form: O(1) per offset instead of O(N)); other windows are summed.
    """
    if window == "hann":
        w2 = 0.375 * nperseg  # Σ w² = 3N/8 for the periodic Hann
    else:
        w2 = float(np.sum(window_values(window, nperseg) ** 2))
    return np.abs(window_transform(offsets, nperseg, fs, window)) ** 2 / (fs * w2)


@lru_cache(maxsize=32)
def _sampled_kernel(nperseg: int, fs: float, window: str, span_bins: int, oversample: int):
    """Kernel × grid step on the ±span grid used by :func:`expected_welch` (cached)."""
    h = fs / nperseg / oversample
    offs = np.arange(-span_bins * oversample, span_bins * oversample + 1) * h
    k = kernel(offs, nperseg, fs, window) * h
    k.setflags(write=False)
    return k


def expected_welch(
    model_psd,
    lines: np.ndarray,
    est: WelchEstimate,
    span_bins: int = 6,
    oversample: int = 4,
    line_components: list[tuple[float, float]] | None = None,
) -> np.ndarray:
    """Expected Welch estimate at ``lines`` of a process with PSD ``model_psd``.

    Parameters
    ----------
    model_psd : callable f [Hz] → one-sided PSD (vectorised), evaluated on a grid
        ``oversample`` points per bin spanning ±``span_bins`` bins around the lines
    lines : the estimate's line frequencies to predict [Hz]
    est : the measurement's estimate (fs, nperseg, window)
    line_components : deterministic lines (f₀ [Hz], power [unit²]) added as P·K(f − f₀)

    Returns
    -------
    ndarray: expected PSD at ``lines`` [unit²/Hz]

    Notes
    -----
    For a PSD given as a file (``est.window == "none"``, estimator unknown) the
    model PSD is taken at the lines themselves and a deterministic line adds
    its power over one line width; for one-third-octave bands
    (``"bands"``) see :func:`expected_bands`.
    """
    if est.window == "bands":
        return expected_bands(model_psd, lines, line_components)
    lines = np.asarray(lines, dtype=float)
    grid = welch_grid(lines, est, span_bins, oversample)
    out = welch_smear(np.asarray(model_psd(grid), dtype=float), lines, est, span_bins, oversample)
    df = est.resolution
    if est.window == "none":
        for f0, power in line_components or []:
            i = int(np.argmin(np.abs(lines - f0)))
            if abs(lines[i] - f0) <= df / 2:
                out[i] += power / df
        return out
    if line_components:
        f0 = np.array([c[0] for c in line_components], dtype=float)
        pw = np.array([c[1] for c in line_components], dtype=float)
        out = out + pw @ kernel(lines[None, :] - f0[:, None], est.nperseg, est.fs, est.window)
    return out


def welch_grid(
    lines: np.ndarray, est: WelchEstimate, span_bins: int = 6, oversample: int = 4
) -> np.ndarray | None:
    """The frequencies [Hz] at which :func:`expected_welch` evaluates the model PSD
    (``oversample`` points per bin over ±``span_bins`` bins around the lines; the
    lines themselves for ``window == "none"``; None for one-third-octave bands)."""
    lines = np.asarray(lines, dtype=float)
    if est.window == "bands":
        return None
    if est.window == "none":
        return lines
    df = est.resolution
    h = df / oversample
    lo = h * max(1, int(round((lines.min() - span_bins * df) / h)))  # on the h lattice
    return lo + h * np.arange(int(round((lines.max() + span_bins * df - lo) / h)) + 1)


def welch_smear(
    g: np.ndarray, lines: np.ndarray, est: WelchEstimate, span_bins: int = 6, oversample: int = 4
) -> np.ndarray:
    """Expected Welch estimate at ``lines`` of the model PSD ``g`` given on
    :func:`welch_grid` (the window's kernel applied; ``g`` itself for ``"none"``)."""
    if est.window == "none":
        return np.array(g, dtype=float, copy=True)
    grid = welch_grid(lines, est, span_bins, oversample)
    k = _sampled_kernel(est.nperseg, est.fs, est.window, span_bins, oversample)
    conv = np.convolve(g, k[::-1], mode="same")
    out = np.interp(lines, grid, conv)
    # correct the truncation of the kernel's tails (|Δf| > span) for the flat part
    return out / k.sum()


def band_edges(centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact base-10 one-third-octave edges of nominal centres [Hz] (IEC 61260-1)."""
    c = np.asarray(centres, dtype=float)
    n = np.round(10 * np.log10(c))
    exact = 10 ** (n / 10)
    return exact * 10 ** (-1 / 20), exact * 10 ** (1 / 20)


def expected_bands(model_psd, centres: np.ndarray, line_components=None, points: int = 48):
    """Band powers ∫ G df over exact one-third-octave bands of nominal ``centres``,
    plus the deterministic lines inside each band [unit²]."""
    lo, hi = band_edges(centres)
    out = np.empty(lo.size)
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        x = np.linspace(a, b, points)
        out[i] = np.trapezoid(np.asarray(model_psd(x), dtype=float), x)
        for f0, power in line_components or []:
            if a <= f0 < b:
                out[i] += power
    return out
