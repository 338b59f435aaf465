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
from scipy import signal, stats
from scipy.integrate import trapezoid

from rideq import _validate as V
from rideq.errors import InputError

__all__ = ["WelchEstimate", "welch", "equivalent_dof", "welch_psd", "band_rms", "psd_rms"]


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
        return nu * self.psd / stats.chi2.ppf(1 - a, nu), nu * self.psd / stats.chi2.ppf(a, nu)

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
    ``scipy.signal.welch`` with ``detrend="constant"``, ``scaling="density"``,
    ``return_onesided=True``.  The estimate is the true PSD convolved with the
    window's spectral kernel (main lobe ±2/T_seg for Hann): at a resonance
    narrower than that it underestimates the peak and overestimates the flanks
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
    f, p = signal.welch(
        x,
        fs,
        window=window,
        nperseg=nper,
        noverlap=nover,
        detrend="constant",
        scaling="density",
        return_onesided=True,
    )
    step = nper - nover
    k = 1 + (x.size - nper) // step
    nu = equivalent_dof(signal.get_window(window, nper), step, k)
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
    return float(np.sqrt(trapezoid(pg, fg)))
