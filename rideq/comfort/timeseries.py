"""Comfort evaluation of measured acceleration time series.

Method
------
1. **Mean (gravity) removal** -- each channel's mean over the record is
   subtracted (removes the 9.81 m/s² offset of a vertical accelerometer and any
   sensor bias; the weightings' high-pass would remove it too, but only after a
   start-up transient).
2. **Frequency weighting, single pass, in the frequency domain**
   (:func:`weight_series`).  The whole record is zero-padded, transformed with
   one real FFT, multiplied once by the exact complex W(j2πf) of
   :mod:`rideq.comfort.weighting` at every FFT line, and transformed back;
   the padded tail is dropped.  This applies W with its phase exactly once
   -- never a two-pass (``filtfilt``) filter, which would square |W| -- and
   has no discretisation error: a bilinear IIR at fs = 200 Hz would lose ~6 dB
   at 63 Hz (docs/design.md §7), here the gain equals |W(f)| up to Nyquist.
   Record ends: the record is treated as preceded and followed by rest
   (zeros), like an instrument switched on at the first sample; the padding is
   at least 25 time constants of the weighting's slowest pole (≥ 14 s for Wb),
   so the response to the end of the record cannot wrap around onto its start
   (residual < e⁻²⁵).  The first seconds carry the weighting's start-up
   transient as any causal filter would; it is small because the mean has been
   removed.  The result is the sampled output of the analog weighting driven
   by the band-limited signal the samples represent; because that signal is
   band-limited (sinc interpolation), the equivalent discrete kernel is very
   slightly non-causal -- a ringing at fs/2 before the impulse holding less
   than 0.1 % of the kernel's energy.  Measured gain error for sines between
   the FFT lines, 0.3 Hz to 0.4·fs: below 1e-8 for Wb, Wk, Wd, Wc and below
   1e-3 for Wp (which passes DC) (tests/comfort/test_comfort_timeseries.py).
3. **5-s block r.m.s.** over consecutive non-overlapping blocks (an
   incomplete last block is dropped); **Cc(t)** is the 5-s running r.m.s.
   sampled every ``cc_step_s``; percentiles P50/P95 of the block values use
   linear interpolation between order statistics (numpy's default; the EN
   text's convention is not checked [U]).  N_MV is evaluated per 5-min zone
   (60 blocks); a record shorter than 5 min gives one incomplete zone, flagged.
4. **Spectra** -- the one-sided periodogram of the whole (mean-removed)
   record, rectangular window, normalised so that Σ P·Δf equals the mean
   square (Parseval); Sperling Wz and one-third-octave bands use it with the
   "line × bin width" rule with partial bins at band edges.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import fft as sp_fft

from rideq.comfort.en12299 import BLOCK_S, n_mv_index
from rideq.comfort.iso2631 import vibration_total_value
from rideq.comfort.octave import ThirdOctaveResult, third_octave_rms
from rideq.comfort.sperling import sperling_wz
from rideq.comfort.weighting import (
    DIRECTION_WEIGHTINGS,
    WeightingParameters,
    normalize_standard,
    weighting_parameters,
)
from rideq.errors import InputError

__all__ = [
    "DIRECTION_WEIGHTINGS",
    "ZONE_S",
    "check_sample_rate",
    "weight_series",
    "block_rms",
    "running_rms",
    "periodogram",
    "SeriesComfort",
    "evaluate_series",
]

ZONE_S = 300.0
"""EN 12299 evaluation zone for percentiles (5 min). [s]"""


_PAD_TIME_CONSTANTS = 25.0

CONVENTIONS = "CF-1.10"
"""Metadata convention of :meth:`SeriesComfort.to_dataset` (as the sweep Dataset's)."""


def check_sample_rate(fs: float, fmax: float = 80.0) -> float:
    """Validate a sample rate [Hz] for evaluating weightings up to ``fmax`` [Hz].

    Raises InputError unless fs is finite, positive and fs/2 ≥ fmax.
    """
    if isinstance(fs, bool) or not isinstance(fs, Real) or not math.isfinite(fs) or fs <= 0:
        raise InputError(f"sample rate must be a positive number of Hz (got {fs!r})")
    if fs / 2.0 < fmax:
        raise InputError(
            f"sample rate {fs:g} Hz is too low for the weighting band up to {fmax:g} Hz: "
            f"need at least {2 * fmax:g} Hz (Nyquist >= fmax); evaluate a narrower band with "
            f"a lower fmax"
        )
    return float(fs)


def _as_series(x: ArrayLike, name: str = "x") -> NDArray[np.float64]:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] < 2:
        raise InputError(f"{name}: a time series needs at least two samples")
    if not np.isfinite(a).all():
        i = int(np.argmax(~np.isfinite(a).ravel()))
        raise InputError(f"{name}: sample {i} is not finite")
    return a


def weight_series(
    x: ArrayLike,
    fs: float,
    name: str,
    standard: str = "EN 12299",
    *,
    parameter_set: str | WeightingParameters | None = None,
    remove_mean: bool = True,
) -> NDArray[np.float64]:
    """Frequency-weighted acceleration signal (single pass, exact W, FFT).

    Parameters
    ----------
    x
        Acceleration samples, time on the last axis. [m/s²]
    fs
        Sample rate. [Hz]
    name, standard, parameter_set
        Weighting selection as for :func:`rideq.comfort.weighting`.
    remove_mean
        Subtract each channel's mean first (gravity, bias).

    Returns
    -------
    ndarray
        Weighted acceleration, same shape as ``x``. [m/s²]

    Notes
    -----
    Zero-padded FFT multiplication by the exact W(j2πf), applied once (module
    docstring, step 2).
    """
    a = _as_series(x)
    if isinstance(fs, bool) or not isinstance(fs, Real) or not math.isfinite(fs) or fs <= 0:
        raise InputError(f"fs: sample rate must be a positive number of Hz (got {fs!r})")
    params = weighting_parameters(name, standard, parameter_set)
    if remove_mean:
        a = a - a.mean(axis=-1, keepdims=True)
    n = a.shape[-1]
    pad = int(math.ceil(_PAD_TIME_CONSTANTS / params.slowest_decay_rate() * fs))
    nfft = sp_fft.next_fast_len(n + pad, real=True)
    spec = sp_fft.rfft(a, nfft, axis=-1)
    f = sp_fft.rfftfreq(nfft, 1.0 / fs)
    return sp_fft.irfft(spec * params.response(f), nfft, axis=-1)[..., :n]


def _block_len(fs: float, block_s: float) -> int:
    if not (math.isfinite(block_s) and block_s > 0):
        raise InputError(f"block_s: block length must be positive (got {block_s!r})")
    return max(1, int(round(block_s * fs)))


def block_rms(x: ArrayLike, fs: float, block_s: float = BLOCK_S) -> NDArray[np.float64]:
    """r.m.s. over consecutive non-overlapping blocks (incomplete last block dropped).

    Parameters
    ----------
    x
        Signal, time on the last axis. [m/s²]
    fs
        Sample rate. [Hz]
    block_s
        Block length (rounded to whole samples). [s]

    Returns
    -------
    ndarray
        Shape (..., n_blocks). [m/s²]
    """
    a = _as_series(x)
    nb = _block_len(fs, block_s)
    count = a.shape[-1] // nb
    if count == 0:
        raise InputError(
            f"time series lasts {a.shape[-1] / fs:g} s, shorter than one {block_s:g}-s block"
        )
    blocks = a[..., : count * nb].reshape(a.shape[:-1] + (count, nb))
    return np.sqrt(np.mean(blocks**2, axis=-1))


def running_rms(
    x: ArrayLike, fs: float, window_s: float = BLOCK_S, step_s: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Running r.m.s. over the preceding ``window_s`` (EN 12299 Cc(t)).

    Parameters
    ----------
    x
        Signal, time on the last axis. [m/s²]
    fs
        Sample rate. [Hz]
    window_s
        Averaging window. [s]
    step_s
        Output spacing (rounded to whole samples). [s]

    Returns
    -------
    (t, value)
        Window end times from the first full window [s], and r.m.s. (..., n_t) [m/s²].
    """
    a = _as_series(x)
    nw = _block_len(fs, window_s)
    step = max(1, int(round(step_s * fs)))
    if a.shape[-1] < nw:
        raise InputError(
            f"time series lasts {a.shape[-1] / fs:g} s, shorter than the {window_s:g}-s window"
        )
    c = np.concatenate((np.zeros(a.shape[:-1] + (1,)), np.cumsum(a * a, axis=-1)), axis=-1)
    ends = np.arange(nw, a.shape[-1] + 1, step)
    ms = (c[..., ends] - c[..., ends - nw]) / nw
    return ends / fs, np.sqrt(np.clip(ms, 0.0, None))


def periodogram(x: ArrayLike, fs: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided periodogram of the whole record (rectangular window).

    Parameters
    ----------
    x
        Signal, time on the last axis. [m/s²]
    fs
        Sample rate. [Hz]

    Returns
    -------
    (f, psd)
        Lines k·fs/N [Hz] and PSD [m² s⁻⁴ Hz⁻¹], normalised so that
        Σ psd·Δf = mean square (DC and Nyquist lines not doubled).
    """
    a = _as_series(x)
    n = a.shape[-1]
    spec = np.fft.rfft(a, axis=-1)
    p = np.abs(spec) ** 2 / (n * fs)
    p[..., 1:] *= 2.0
    if n % 2 == 0:
        p[..., -1] /= 2.0
    return np.fft.rfftfreq(n, 1.0 / fs), p


@dataclass
class SeriesComfort:
    """Comfort indices of a measured time series (:func:`evaluate_series`).

    Attributes
    ----------
    fs, duration_s
        Sample rate [Hz] and record length [s].
    standard, edition
        Standard of the weightings.
    weighting
        Weighting per direction (``"z"``: ``"Wb"`` ...).
    rms, weighted_rms
        Unweighted (mean removed) and weighted r.m.s. of the whole record per
        direction. [m/s²]
    block_rms
        Weighted r.m.s. of consecutive blocks per direction. [m/s²]
    p50, p95
        Percentiles of the block values over the whole record. [m/s²]
    zone_blocks
        (start, stop) block indices of each evaluation zone.
    n_mv
        EN 12299 N_MV per zone from the measured P95 (None for ISO standards). [-]
    n_mv_stationary
        N_MV from the whole-record weighted r.m.s. (no percentile). [-]
    missing
        Directions absent from the record (counted as 0 in N_MV).
    cc_time, cc
        Cc(t): window end times [s] and 5-s running weighted r.m.s. [m/s²].
    wz
        Sperling Wz, ``"vertical"`` from z, ``"lateral"`` from y. [-]
    bands
        One-third-octave band r.m.s. (unweighted) per direction.
    vibration_total
        ISO 2631-1 total value √(a_x² + a_y² + a_z²) of the weighted r.m.s. [m/s²]
    attrs
        Provenance (parameter sets, method, block and zone lengths).
    """

    fs: float
    duration_s: float
    standard: str
    edition: str
    weighting: dict[str, str]
    rms: dict[str, float]
    weighted_rms: dict[str, float]
    block_rms: dict[str, NDArray[np.float64]]
    p50: dict[str, float]
    p95: dict[str, float]
    zone_blocks: list[tuple[int, int]]
    n_mv: NDArray[np.float64] | None
    n_mv_stationary: float | None
    missing: tuple[str, ...]
    cc_time: NDArray[np.float64]
    cc: dict[str, NDArray[np.float64]]
    wz: dict[str, float]
    bands: dict[str, ThirdOctaveResult]
    vibration_total: float
    attrs: dict[str, Any] = field(default_factory=dict)

    @property
    def directions(self) -> tuple[str, ...]:
        """Directions present, in z, y, x order."""
        return tuple(d for d in ("z", "y", "x") if d in self.weighted_rms)

    @property
    def n_mv_label(self) -> str:
        """``"N_MV"``, or ``"N_MV (y only)"`` ... naming the axes it was computed from."""
        from rideq.comfort.labels import n_mv_label

        return n_mv_label({"missing_directions": ",".join(self.missing)})

    def _partial_note(self) -> str:
        """``""``, or ``"; y only"`` for a sum over fewer than three axes."""
        present = [d for d in ("x", "y", "z") if d not in self.missing]
        return f"; {', '.join(present)} only" if self.missing else ""

    def summary_lines(self) -> list[str]:
        """Human-readable lines with the indices (what ``rideq comfort`` prints)."""
        a = self.attrs
        lines = [
            f"record: {self.duration_s:g} s at {self.fs:g} Hz; directions: "
            f"{', '.join(self.directions)}"
            + (
                f" (missing {', '.join(self.missing)}: counted as 0 in "
                f"{'N_MV and ' if self.n_mv is not None else ''}a_v)"
                if self.missing
                else ""
            ),
            f"standard: {self.edition}; weightings: "
            + ", ".join(f"{d} {a[f'parameter_set_{d}']}" for d in self.directions),
        ]
        lines.append("direction  weighting  rms[m/s2]  weighted_rms[m/s2]  P50[m/s2]  P95[m/s2]")
        for d in self.directions:
            lines.append(
                f"{d:<9}  {self.weighting[d]:<9}  {self.rms[d]:9.4f}  {self.weighted_rms[d]:18.4f}"
                f"  {self.p50[d]:9.4f}  {self.p95[d]:9.4f}"
            )
        if self.n_mv is not None:
            label = self.n_mv_label
            zone_note = "" if a["zones_complete"] else " (record shorter than one 5-min zone)"
            for i, ((b0, b1), v) in enumerate(zip(self.zone_blocks, self.n_mv, strict=True)):
                t0 = b0 * a["block_s"]
                t1 = b1 * a["block_s"]
                lines.append(
                    f"{label}, P95 of 5-s r.m.s., zone {i + 1} [{t0:g}-{t1:g} s]: "
                    f"{v:.3f}{zone_note}"
                )
            lines.append(f"{label}, stationary r.m.s.: {self.n_mv_stationary:.3f}")
        lines.append(
            f"vibration total value a_v (k = 1{self._partial_note()}): "
            f"{self.vibration_total:.4f} m/s2"
        )
        for k, v in self.wz.items():
            lines.append(f"Sperling Wz {k}: {v:.3f}")
        return lines

    def to_dataset(self):
        """The results as an :class:`xarray.Dataset` (units and provenance in attrs;
        variables as in :data:`rideq.schema.SERIES`)."""
        import xarray as xr

        from rideq.schema import SERIES, attrs

        dirs = list(self.directions)
        nblk = min(v.size for v in self.block_rms.values())
        bands = self.bands[dirs[0]]
        block_s = self.attrs["block_s"]
        ds = xr.Dataset(
            coords={
                "direction": dirs,
                "block": np.arange(nblk),
                "block_start_s": (
                    "block",
                    np.arange(nblk) * block_s,
                    attrs("block_start_s", SERIES),
                ),
                "time_cc": ("time_cc", self.cc_time, attrs("time_cc", SERIES)),
                "band": ("band", bands.nominal, attrs("band", SERIES)),
                "band_exact_hz": ("band", bands.exact, attrs("band_exact_hz", SERIES)),
            }
        )

        def per_dir(values: Mapping[str, float]) -> NDArray:
            return np.array([values.get(d, np.nan) for d in dirs], dtype=float)

        wattrs = {
            "weighting": ",".join(f"{d}:{self.weighting[d]}" for d in dirs),
            "standard": self.edition,
        }
        wz = {"z": self.wz.get("vertical", np.nan), "y": self.wz.get("lateral", np.nan)}
        for name, dims, data, extra in (
            ("rms", "direction", per_dir(self.rms), {}),
            ("weighted_rms", "direction", per_dir(self.weighted_rms), wattrs),
            ("p50", "direction", per_dir(self.p50), wattrs),
            ("p95", "direction", per_dir(self.p95), wattrs),
            ("block_rms", ("direction", "block"),
             np.array([self.block_rms[d][:nblk] for d in dirs]), wattrs),
            ("cc", ("direction", "time_cc"), np.array([self.cc[d] for d in dirs]), wattrs),
            ("wz", "direction", per_dir(wz), {}),
            ("third_octave_rms", ("direction", "band"),
             np.array([self.bands[d].values for d in dirs]), {"bands": bands.attrs["bands"]}),
            ("band_coverage", "band", bands.coverage, {}),
            ("vibration_total_value", (), self.vibration_total,
             {"long_name": f"ISO 2631-1 vibration total value (k = 1{self._partial_note()})",
              "missing_directions": ",".join(self.missing)}),
        ):  # fmt: skip
            ds[name] = (dims, data, attrs(name, SERIES, **extra))
        if self.n_mv is not None:
            zone_start = [b0 * block_s for b0, _ in self.zone_blocks]
            ds = ds.assign_coords(zone_start_s=("zone", zone_start, attrs("zone_start_s", SERIES)))
            ds["n_mv"] = (
                "zone",
                np.asarray(self.n_mv),
                attrs(
                    "n_mv",
                    SERIES,
                    long_name=f"EN 12299 mean comfort {self.n_mv_label}, floor",
                    missing_directions=",".join(self.missing),
                    zones_complete=int(self.attrs["zones_complete"]),
                ),
            )
            ds["n_mv_stationary"] = (
                (),
                float(self.n_mv_stationary),
                attrs(
                    "n_mv_stationary",
                    SERIES,
                    long_name=f"{self.n_mv_label} from whole-record weighted r.m.s.",
                    missing_directions=",".join(self.missing),
                ),
            )
        ds.attrs.update(
            {
                k: (int(v) if isinstance(v, bool) else v)
                for k, v in self.attrs.items()
                if v is not None
            }
        )
        ds.attrs["psd_convention"] = "one-sided"
        ds.attrs["Conventions"] = CONVENTIONS
        ds.attrs["title"] = (
            f"{self.edition or self.standard} comfort indices of a measured record "
            f"({', '.join(self.directions)})"
        )
        return ds


def _channels(acc) -> dict[str, NDArray[np.float64]]:
    """The given directions' series (any non-empty subset; 1-D, equal lengths)."""
    given = {d: acc[d] for d in ("z", "y", "x") if acc.get(d) is not None}
    unknown = set(acc) - {"x", "y", "z"}
    if unknown:
        raise InputError(f"acc: unknown direction(s) {sorted(unknown)} (expected x, y, z)")
    if not given:
        raise InputError("acc: no acceleration channel (expected some of x, y, z)")
    series = {d: _as_series(v, f"a{d}") for d, v in given.items()}
    lengths = {d: s.shape for d, s in series.items()}
    if len({s for s in lengths.values()}) != 1 or any(len(s) != 1 for s in lengths.values()):
        raise InputError(f"acc: channels must be 1-D with equal lengths (got {lengths})")
    return series


def _zones(nblocks: int, zone_s: float, block_s: float) -> tuple[list[tuple[int, int]], bool]:
    """(first block, end block) of each complete evaluation zone, and whether the zones
    are complete (else one short zone of every block)."""
    per_zone = max(1, int(round(zone_s / block_s)))
    if nblocks >= per_zone:
        return [(i, i + per_zone) for i in range(0, nblocks - per_zone + 1, per_zone)], True
    return [(0, nblocks)], False


def _direction(d, s, fs, name, std, parameter_set, block_s, cc_step_s, fmin, fmax) -> dict:
    """The statistics of direction ``d``'s series ``s`` [m/s²] weighted with ``name``."""
    pset = parameter_set if name in ("Wb", "Wk") else None
    params = weighting_parameters(name, std, pset)
    centred = s - s.mean()
    w = weight_series(centred, fs, name, std, parameter_set=params, remove_mean=False)
    blocks = block_rms(w, fs, block_s)
    cc_time, cc = running_rms(w, fs, block_s, cc_step_s)
    f, p = periodogram(centred, fs)
    return {
        "params": params,
        "rms": float(np.sqrt(np.mean(centred**2))),
        "wrms": float(np.sqrt(np.mean(w**2))),
        "blocks": blocks,
        "p50": float(np.percentile(blocks, 50)),
        "p95": float(np.percentile(blocks, 95)),
        "cc_time": cc_time,
        "cc": cc,
        "bands": third_octave_rms(f, p, fmin, fmax, rule="bins"),
        # Sperling: vertical for z, lateral for y (x has none)
        "wz": (
            float(sperling_wz(f, p, {"z": "vertical", "y": "lateral"}[d], rule="bins"))
            if d in ("z", "y")
            else float("nan")
        ),
    }


_METHODS = {
    "weighting_method": "single-pass FFT multiplication by exact W(f), "
    "zero-padded (rideq.comfort.timeseries)",
    "percentile_method": "measured 5-s blocks, linear interpolation",
}


def _n_mv(blocks: dict, wrms: dict, zones) -> tuple[np.ndarray, float]:
    """EN 12299 N_MV per zone from the P95 of the measured 5-s blocks, and from the
    whole-record weighted r.m.s. (stationary)."""
    vals = []
    for b0, b1 in zones:
        pz = {d: float(np.percentile(b[b0:b1], 95)) for d, b in blocks.items()}
        vals.append(float(n_mv_index(pz.get("x"), pz.get("y"), pz.get("z"))))
    return np.asarray(vals), float(n_mv_index(wrms.get("x"), wrms.get("y"), wrms.get("z")))


def evaluate_series(
    acc: Mapping[str, ArrayLike | None],
    fs: float,
    *,
    standard: str = "EN 12299",
    parameter_set: str | WeightingParameters | None = None,
    block_s: float = BLOCK_S,
    zone_s: float = ZONE_S,
    fmin: float = 0.5,
    fmax: float = 80.0,
    cc_step_s: float = 1.0,
) -> SeriesComfort:
    """Comfort indices of floor acceleration time series.

    Parameters
    ----------
    acc
        Acceleration per direction ``"x"``, ``"y"``, ``"z"``: any non-empty
        subset, equal lengths; missing or None directions count as 0 in N_MV
        and a_v, and the results say so (``missing``, labels "N_MV (y only)").
        [m/s²]
    fs
        Sample rate; fs/2 must reach ``fmax``. [Hz]
    standard
        ``"EN 12299"`` (Wb/Wd, N_MV), ``"ISO 2631-4"`` (ISO Wb) or
        ``"ISO 2631-1"`` (Wk); N_MV only for EN 12299.
    parameter_set
        Parameter set of the vertical weighting (EN Wb: default
        ``"en12299-analyzer-fit"``; also ``"en12299-public-codes"`` or ``"iso8041"``).
    block_s, zone_s
        Block length for r.m.s. values and zone length for percentiles. [s]
    fmin, fmax
        One-third-octave band range; fmax also sets the required sample rate. [Hz]
    cc_step_s
        Spacing of the Cc(t) output. [s]

    Returns
    -------
    SeriesComfort

    Notes
    -----
    Method in the module docstring.  N_MV = 6·√(a_XP95² + a_YP95² + a_ZP95²)
    (EN 12299, EN 12299:2009 [V2]).
    """
    std, _ = normalize_standard(standard)
    check_sample_rate(fs, fmax)
    series = _channels(acc)
    first = next(iter(series))
    n = series[first].size
    duration = n / fs
    if duration < block_s:
        raise InputError(
            f"time series lasts {duration:g} s, shorter than one {block_s:g}-s block needed "
            "for the 5-s r.m.s. values, percentiles and N_MV"
        )
    names = DIRECTION_WEIGHTINGS[std]
    attrs: dict[str, Any] = {"standard": std, "block_s": float(block_s), "zone_s": float(zone_s),
                             "sample_rate_hz": float(fs), **_METHODS}  # fmt: skip
    per = {
        d: _direction(d, s, fs, names[d], std, parameter_set, block_s, cc_step_s, fmin, fmax)
        for d, s in series.items()
    }
    edition = next(iter(per.values()))["params"].edition
    for d, r in per.items():
        attrs[f"parameter_set_{d}"] = f"{r['params'].name}:{r['params'].parameter_set}"
    rms, wrms, blocks, p50, p95, cc, bands = (
        {d: r[k] for d, r in per.items()}
        for k in ("rms", "wrms", "blocks", "p50", "p95", "cc", "bands")
    )
    cc_time = per[first]["cc_time"]
    wz = {"vertical": per["z"]["wz"]} if "z" in series else {}
    if "y" in series:
        wz["lateral"] = per["y"]["wz"]
    missing = tuple(d for d in ("x", "y", "z") if d not in series)
    zones, attrs["zones_complete"] = _zones(blocks[first].size, zone_s, block_s)
    n_mv, n_mv_stat = _n_mv(blocks, wrms, zones) if std == "EN 12299" else (None, None)
    total = float(vibration_total_value(wrms.get("x"), wrms.get("y"), wrms.get("z")))
    return SeriesComfort(
        fs=float(fs),
        duration_s=float(duration),
        standard=std,
        edition=edition,
        weighting={d: names[d] for d in series},
        rms=rms,
        weighted_rms=wrms,
        block_rms=blocks,
        p50=p50,
        p95=p95,
        zone_blocks=zones,
        n_mv=n_mv,
        n_mv_stationary=n_mv_stat,
        missing=missing,
        cc_time=cc_time,
        cc=cc,
        wz=wz,
        bands=bands,
        vibration_total=total,
        attrs=attrs,
    )
