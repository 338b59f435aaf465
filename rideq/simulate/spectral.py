"""Spectral estimates of simulated (or measured) time series.

:func:`welch` is rideq's one Welch estimator, with the equivalent degrees of
freedom of the average (Welch 1967; Bendat & Piersol, *Random Data*, 4th ed.,
§11.5): the simulator's records (:func:`welch_psd`, ``Simulation.welch``) and
the measurements (:mod:`rideq.measure.estimate` re-exports it) use it alike,
so that model and records are compared like with like.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from rideq import _validate as V
from rideq.errors import InputError

__all__ = [
    "WelchEstimate",
    "welch",
    "equivalent_dof",
    "welch_psd",
    "band_rms",
    "psd_rms",
    "window_values",
    "chi2_ppf",
]


def chi2_ppf(p, nu) -> np.ndarray:
    """Quantile of the χ² distribution with ν degrees of freedom, 2·P⁻¹(ν/2, p)
    (P the regularised lower incomplete gamma function; what ``scipy.stats.chi2.ppf``
    computes, without importing ``scipy.stats``)."""
    return 2 * special.gammaincinv(np.asarray(nu, dtype=float) / 2, p)


def window_values(window: str, nperseg: int) -> np.ndarray:
    """Samples of a periodic (DFT-even) window of ``nperseg`` points [-].

    ``"hann"`` is w[n] = ½ − ½ cos(2πn/N) (Harris 1978), formed here; any other
    name is ``scipy.signal.get_window(window, N)`` (imported on that first use:
    ``scipy.signal`` costs a calibration ~0.3 s of start-up)."""
    if window == "hann":
        return 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nperseg) / nperseg)
    from scipy import signal

    return signal.get_window(window, nperseg)


def _welch_mean(x: np.ndarray, fs: float, w: np.ndarray, step: int) -> np.ndarray:
    """One-sided density-scaled Welch average of the full segments of ``x`` (each
    segment's mean removed, windowed by ``w``, step ``step`` samples) [unit²/Hz]."""
    n = w.size
    segs = np.lib.stride_tricks.sliding_window_view(x, n)[::step]
    acc = np.zeros(n // 2 + 1)
    for i in range(0, segs.shape[0], 64):  # bounded memory
        s = segs[i : i + 64]
        acc += np.sum(np.abs(np.fft.rfft((s - s.mean(axis=1, keepdims=True)) * w)) ** 2, axis=0)
    acc *= 2 / (fs * np.sum(w * w) * segs.shape[0])
    acc[0] /= 2  # the mean line and (even N) the Nyquist line are not doubled
    if n % 2 == 0:
        acc[-1] /= 2
    return acc


@dataclass(frozen=True)
class WelchEstimate:
    """A Welch PSD estimate.

    Attributes
    ----------
    frequency : line frequencies k·fs/nperseg [Hz]
    psd : one-sided PSD [unit²/Hz]
    dof : equivalent degrees of freedom ν of every line (0 and Nyquist lines: ν/2) [-]
    fs : sample rate [Hz]
    nperseg, noverlap : segment length and overlap [samples]
    segments : number of averaged segments
    window : window name
    """

    frequency: np.ndarray
    psd: np.ndarray
    dof: np.ndarray
    fs: float
    nperseg: int
    noverlap: int
    segments: int
    window: str = "hann"

    @property
    def resolution(self) -> float:
        """Line spacing fs/nperseg [Hz] (median spacing for a given PSD)."""
        if self.nperseg > 0:
            return self.fs / self.nperseg
        return float(np.median(np.diff(self.frequency))) if self.frequency.size > 1 else 1.0

    @property
    def is_bands(self) -> bool:
        """True for one-third-octave band powers (``psd`` holds r.m.s.² per band)."""
        return self.window == "bands"

    def confidence(self, level: float = 0.90) -> tuple[np.ndarray, np.ndarray]:
        """χ² confidence interval (lower, upper) of the true PSD at each line."""
        a = (1 - level) / 2
        nu = self.dof
        return nu * self.psd / chi2_ppf(1 - a, nu), nu * self.psd / chi2_ppf(a, nu)

    def db_sigma(self) -> np.ndarray:
        """Standard deviation of 10·log10 of the estimate, ≈ 4.343·√(2/ν) [dB]."""
        return 10 / np.log(10) * np.sqrt(2.0 / self.dof)


def equivalent_dof(window: np.ndarray, step: int, segments: int) -> float:
    """Equivalent degrees of freedom of a Welch average of overlapping segments.

    ν = 2K / (1 + 2 Σ_{j=1}^{K−1} (1 − j/K) ρ_j²),  ρ_j = Σ w[n] w[n + jS] / Σ w²
    (Welch 1967; Bendat & Piersol §11.5.2), K segments, step S samples.
    """
    w2 = np.sum(window**2)
    n = window.size
    acc = 0.0
    for j in range(1, segments):
        lag = j * step
        if lag >= n:
            break
        rho = np.sum(window[: n - lag] * window[lag:]) / w2
        acc += (1 - j / segments) * rho**2
    return 2 * segments / (1 + 2 * acc)


def welch(
    x: np.ndarray,
    fs: float,
    segment_s: float = 8.0,
    overlap: float = 0.5,
    window: str = "hann",
    *,
    nperseg: int | None = None,
) -> WelchEstimate:
    """Welch PSD of a record with its degrees of freedom: rideq's one Welch estimator.

    Parameters
    ----------
    x : samples (mean removed per segment) [unit]
    fs : sample rate [Hz]
    segment_s : segment length [s] (resolution 1/segment_s Hz): a finite number > 0
        (not a boolean or a string: :func:`rideq._validate.number`)
    overlap : fraction of overlap between segments, in [0, 1) [-]
    window : scipy window name
    nperseg : segment length [samples], a whole number, instead of ``segment_s``

    Notes
    -----
    What ``scipy.signal.welch`` computes with ``detrend="constant"``,
    ``scaling="density"``, ``return_onesided=True`` (tested equal), in numpy.
    The estimate is the true PSD convolved with the window's spectral kernel
    (main lobe ±2/T_seg for Hann): at a resonance narrower than that it
    underestimates the peak and overestimates the flanks
    (:func:`rideq.measure.estimate.expected_welch` predicts it exactly).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise InputError("the record must be a 1-D series")
    fs = V.number(fs, "sample rate fs", kind="positive", unit="Hz")
    if nperseg is None:
        segment_s = V.number(segment_s, "segment_s", kind="positive", unit="s")
        if segment_s * fs > x.size:  # (before rounding: also a product beyond any int)
            raise InputError(
                f"record of {x.size / fs:.1f} s is shorter than one {segment_s:g}-s segment"
            )
        nper = int(round(segment_s * fs))
    else:
        nper = V.integer(nperseg, "nperseg")
        segment_s = nper / fs
    if nper < 16:
        raise InputError(f"segment of {segment_s:g} s at {fs:g} Hz is too short (< 16 samples)")
    if x.size < nper:
        raise InputError(
            f"record of {x.size / fs:.1f} s is shorter than one {segment_s:g}-s segment"
        )
    overlap = V.number(overlap, "overlap", minimum=0.0)
    if not overlap < 1:
        raise InputError(f"overlap must be in [0, 1), got {overlap!r}")
    nover = int(round(overlap * nper))
    step = nper - nover
    k = 1 + (x.size - nper) // step
    win = window_values(window, nper)
    f = np.fft.rfftfreq(nper, 1 / fs)
    p = _welch_mean(x, fs, win, step)
    nu = equivalent_dof(win, step, k)
    dof = np.full(f.shape, nu)
    dof[0] = nu / 2  # the mean line is real: half the degrees of freedom
    if nper % 2 == 0:
        dof[-1] = nu / 2  # so is the Nyquist line
    return WelchEstimate(f, p, dof, float(fs), nper, nover, k, window)


def welch_psd(
    x: ArrayLike,
    fs: float,
    segment: float | None = None,
    nperseg: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided Welch PSD (Hann window, 50 % overlap, density scaling) as arrays.

    The frequencies and PSD of :func:`welch` (the one estimator); ``segment``
    [s] defaults to 8 s (0.125 Hz resolution), ``nperseg`` [samples] overrides it.

    Returns
    -------
    f : frequencies [Hz]
    psd : one-sided PSD [u² Hz⁻¹]
    """
    est = welch(x, fs, 8.0 if segment is None else segment, nperseg=nperseg)
    return est.frequency, est.psd


def band_rms(x: ArrayLike, fs: float, fmin: float = 0.0, fmax: float = math.inf) -> float:
    """R.m.s. of the part of ``x`` with frequencies in [fmin, fmax] [u].

    Parameters
    ----------
    x : (N,) time series [u]
    fs : sample rate [Hz]
    fmin, fmax : band edges [Hz]

    Notes
    -----
    Parseval over the discrete Fourier transform of the whole record (an
    ideal, zero-phase band-pass): mean square = Σ_band c_k |X_k|²/N², with
    c_k = 2 for the one-sided bins other than 0 and Nyquist.  With the full
    band this is the r.m.s. of ``x`` itself.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 1:
        raise ValueError("x must be a non-empty 1-D series")
    if not fmin <= fmax:
        raise ValueError(f"band must have fmin ≤ fmax, got [{fmin}, {fmax}] Hz")
    N = x.size
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(N, d=1.0 / fs)
    w = np.full(f.size, 2.0)
    w[0] = 1.0
    if N % 2 == 0:
        w[-1] = 1.0
    sel = (f >= fmin) & (f <= fmax)
    return float(np.sqrt(np.sum(w[sel] * np.abs(X[sel]) ** 2) / N**2))


def psd_rms(f: ArrayLike, psd: ArrayLike, fmin: float = -math.inf, fmax: float = math.inf) -> float:
    """R.m.s. from a one-sided PSD by trapezoidal integration over [fmin, fmax] [u].

    Parameters
    ----------
    f : increasing frequencies [Hz]
    psd : one-sided PSD at ``f`` [u² Hz⁻¹]
    fmin, fmax : band edges [Hz]; the band is clipped to the grid, and the
        PSD is interpolated linearly at edges that fall between grid points
    """
    f = np.asarray(f, dtype=float)
    p = np.asarray(psd, dtype=float)
    if f.ndim != 1 or f.shape != p.shape or f.size < 2 or np.any(np.diff(f) <= 0):
        raise ValueError("f must be increasing and match psd")
    lo, hi = max(fmin, f[0]), min(fmax, f[-1])
    if hi <= lo:
        return 0.0
    inner = (f > lo) & (f < hi)
    fg = np.concatenate([[lo], f[inner], [hi]])
    pg = np.interp(fg, f, p)
    return float(np.sqrt(np.trapezoid(pg, fg)))
