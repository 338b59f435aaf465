"""Instrument artefacts: named, excluded from the fit, never modelled as the vehicle.

A data-acquisition chain adds things no vehicle model should explain:

* **lines** at electrical frequencies — the 16.7 Hz traction supply (16⅔ Hz,
  DB/ÖBB/SBB/SJ/NSB), 50 and 60 Hz mains — and their harmonics
  (:data:`KNOWN_LINES`).  A line is a peak as narrow as the Welch window's
  kernel, far above the local background (:func:`spectrum_lines`).  On one
  speed such a line cannot be told from a track periodicity λ = V/f: both
  readings are listed and the line is excluded from the fit.  With several
  speeds a line at the same frequency at every speed is an instrument line;
  one that is not is left to the fit;
* **clipping** (:func:`time_series_artefacts`): samples piled on the extreme
  values (flat tops; a histogram spike at the ends, which a continuous
  amplitude distribution does not have);
* **DC offset** and **drift**: the mean, and the linear trend over the record
  tested against the low-frequency scatter of the signal itself.

:func:`clean_estimate` is the Welch estimate of a time series with these
handled: the segments that hold a clipped sample are left out of the average
(if at least three clean segments remain), and a drift is removed segment by
segment (linear detrending) — the DC offset always is.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .estimate import WelchEstimate, welch

__all__ = [
    "KNOWN_LINES",
    "spectrum_lines",
    "exclusion_mask",
    "time_series_artefacts",
    "clean_estimate",
]

#: Electrical lines an instrument may pick up: base frequency [Hz] → source.
KNOWN_LINES = {
    50.0: "mains 50 Hz",
    60.0: "mains 60 Hz",
    50.0 / 3.0: "traction supply 16.7 Hz",
}
#: Harmonics of each known line that are looked for.
N_HARMONICS = 6
#: Lines (bins) either side of an artefact line excluded from the fit: the Hann
#: kernel's main lobe is ±2 bins, one more for a line between two bins.
EXCLUDE_BINS = 3
#: A line: its peak bin above the local background by this factor, and the
#: bins 3–5 away at the background level (a resonance is wider than the kernel).
LINE_FACTOR = 10.0
SKIRT_FACTOR = 2.5


def _is_line(est: WelchEstimate, f0: float) -> tuple[bool, float]:
    """(is there a window-kernel-narrow line at f0, its power above background [unit²])."""
    f, g, df = est.frequency, est.psd, est.resolution
    k = int(round(f0 / df))
    if k < 14 or k + 14 >= f.size:
        return False, 0.0
    peak = float(np.max(g[k - 1 : k + 2]))
    kp = k - 1 + int(np.argmax(g[k - 1 : k + 2]))
    bg = float(np.median(np.r_[g[kp - 14 : kp - 5], g[kp + 6 : kp + 15]]))
    skirt = float(np.max(np.r_[g[kp - 5 : kp - 2], g[kp + 3 : kp + 6]]))
    ok = peak > LINE_FACTOR * bg and skirt < SKIRT_FACTOR * bg
    return ok, float(np.sum(g[kp - 2 : kp + 3] - bg) * df) if ok else 0.0


def _line_train(est: WelchEstimate, f0: float, n_max: int = 8) -> int:
    """n if at least two of the sub-harmonics j·f0/n (j < n) are lines too (f0 is then
    harmonic n of a line train, a periodic track's signature), else 0."""
    for n in range(2, n_max + 1):
        hits = sum(_is_line(est, j * f0 / n)[0] for j in range(1, n))
        if hits >= 2:
            return n
    return 0


def spectrum_lines(meas, band, others=()) -> list[dict]:
    """Electrical lines (:data:`KNOWN_LINES` and harmonics) in a Welch estimate.

    ``others``: the other measurements of the same calibration.  Returns dicts
    (kind "line", frequency_hz, source, power [unit²], excluded, readings,
    ambiguous).  A line inside ``band`` is excluded from the fit unless another
    measurement at a different speed lacks it (then it may be the track's)."""
    est = meas.estimate
    if est.window != "hann" or est.nperseg <= 0:
        return []
    out = []
    nyq = est.fs / 2
    for base, source in KNOWN_LINES.items():
        for n in range(1, N_HARMONICS + 1):
            f0 = n * base
            if f0 >= nyq:
                break
            if any(abs(o["frequency_hz"] - f0) < est.resolution for o in out):
                continue  # 50 Hz is also harmonic 3 of 16.7 Hz: named once, as mains
            ok, power = _is_line(est, f0)
            if not ok:
                continue
            train = _line_train(est, f0)
            if train:  # a harmonic of a train of lines: the track's, not an instrument's
                out.append(
                    {
                        "kind": "line",
                        "frequency_hz": round(f0, 4),
                        "source": f"{source} or harmonic {train} of a line train",
                        "power": power,
                        "in_band": band[0] <= f0 <= band[1],
                        "ambiguous": True,
                        "readings": [
                            f"harmonic {train} of a line train of spacing {f0 / train:.4g} Hz "
                            f"(track periodicity of wavelength {train * meas.speed / f0:.3g} m)",
                            f"instrument line ({source})",
                        ],
                        "note": "lines at its sub-harmonics too: left to the fit",
                        "excluded": False,
                    }
                )
                continue
            speeds_other = [o for o in others if abs(o.speed - meas.speed) > 1e-6 * meas.speed]
            same = [o for o in speeds_other if _is_line(o.estimate, f0)[0]]
            inside = band[0] <= f0 <= band[1]
            src = source if n == 1 else f"{source}, harmonic {n}"
            d = {
                "kind": "line",
                "frequency_hz": round(f0, 4),
                "source": src,
                "power": power,
                "in_band": inside,
            }
            if not speeds_other:
                lam = meas.speed / f0
                d["ambiguous"] = True
                d["readings"] = [
                    f"instrument line ({src})",
                    f"track periodicity of wavelength V/f = {lam:.3g} m",
                ]
                d["note"] = (
                    "one speed cannot tell an instrument line from a track periodicity; "
                    "excluded from the fit"
                )
                d["excluded"] = inside
            elif len(same) == len(speeds_other):
                d["ambiguous"] = False
                d["note"] = "the same frequency at every speed: an instrument line"
                d["excluded"] = inside
            else:
                d["ambiguous"] = True
                d["note"] = "not at every speed: may scale with speed (track); left to the fit"
                d["excluded"] = False
            out.append(d)
    return out


def exclusion_mask(est: WelchEstimate, freqs) -> np.ndarray:
    """True for the lines of ``est`` farther than :data:`EXCLUDE_BINS` from every
    frequency of ``freqs`` [Hz]."""
    f = est.frequency
    keep = np.ones(f.shape, dtype=bool)
    df = est.resolution
    for f0 in freqs:
        keep &= np.abs(f - f0) > EXCLUDE_BINS * df
    return keep


def time_series_artefacts(x: np.ndarray, fs: float, segment_s: float = 8.0) -> list[dict]:
    """Clipping, DC offset and drift of a record [m/s²] sampled at ``fs`` [Hz].

    * clipping: at least max(3, 1e-4·N) samples within 1e-6 of the range of the
      record's maximum (or minimum) *and* two of them consecutive — a continuous
      amplitude distribution puts one sample at its extreme;
    * DC offset: |mean| > 5·SE, SE = √(G₀/(2T)), G₀ the PSD at the lowest lines
      (the standard error of the mean of a process of PSD G₀ near 0 Hz);
    * drift: the linear trend's change over the record Δ, |Δ| > 5·√(6·G₀/T)
      (its standard error for the same process: 12·var(mean)).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    T = n / fs
    out = []
    rng = float(np.max(x) - np.min(x))
    if rng > 0:
        tol = 1e-6 * rng
        hits = []
        for ext in (np.max(x), np.min(x)):
            at = np.abs(x - ext) <= tol
            runs = bool(np.any(at[1:] & at[:-1]))
            if at.sum() >= max(3, 1e-4 * n) and runs:
                hits.append((float(ext), at))
        if hits:
            mask = np.zeros(n, dtype=bool)
            for _, at in hits:
                mask |= at
            out.append(
                {
                    "kind": "clipping",
                    "fraction": float(mask.mean()),
                    "levels_m_s2": [h[0] for h in hits],
                    "note": "samples piled on the extreme values (flat tops)",
                }
            )
    try:
        est = welch(x, fs, min(segment_s, T / 2))
        g0 = float(np.median(est.psd[1:4]))
    except Exception:  # noqa: BLE001 - too short a record: no DC/drift test
        return out
    mean = float(np.mean(x))
    se = math.sqrt(g0 / (2 * T))
    if abs(mean) > 5 * se:
        out.append({"kind": "dc_offset", "value_m_s2": mean, "note": "removed per segment"})
    t = np.arange(n) / fs
    slope = float(np.polyfit(t - t.mean(), x, 1)[0])
    delta = slope * T
    if abs(delta) > 5 * math.sqrt(6 * g0 / T):
        out.append(
            {
                "kind": "drift",
                "change_m_s2": delta,
                "note": "a linear trend over the record; removed per segment",
            }
        )
    return out


def clean_estimate(x: np.ndarray, fs: float, segment_s: float = 8.0):
    """(Welch estimate, artefacts) of a record with its artefacts handled.

    A drift is removed as the record's linear trend before the estimate (the DC
    offset is removed per segment by the estimator itself).  Clipped samples:
    rideq's one Welch estimator (:func:`rideq.measure.estimate.welch`) is run on
    every clean stretch at least one segment long and the stretches' PSDs are
    averaged weighted by their segment counts, ν the sum of theirs — if at
    least three segments are clean; otherwise the whole record is used and the
    clipping artefact says so (``excluded`` False)."""
    x = np.asarray(x, dtype=float)
    arts = time_series_artefacts(x, fs, segment_s)
    kinds = {a["kind"]: a for a in arts}
    if "drift" in kinds:
        t = np.arange(x.size) / fs
        x = x - np.polyval(np.polyfit(t, x, 1), t) + float(np.mean(x))
    clip = kinds.get("clipping")
    if clip is None:
        return welch(x, fs, segment_s), arts
    at = np.zeros(x.size, dtype=bool)
    span = float(np.max(x) - np.min(x))
    for lev in clip["levels_m_s2"]:
        at |= np.abs(x - lev) <= 1e-6 * span
    nper = int(round(segment_s * fs))
    edges = np.flatnonzero(np.diff(np.r_[1, at.astype(int), 1]))  # clean runs [a, b)
    runs = [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= nper]
    parts = [welch(x[a:b], fs, segment_s) for a, b in runs]
    k = sum(p.segments for p in parts)
    if k < 3:
        clip["excluded"] = False
        clip["note"] += f"; only {k} clean segments: the whole record is used"
        return welch(x, fs, segment_s), arts
    psd = sum(p.psd * p.segments for p in parts) / k
    dof = sum(p.dof for p in parts)
    e0 = parts[0]
    clip["excluded"] = True
    clip["segments_used"] = k
    return replace(e0, psd=psd, dof=dof, segments=k), arts
