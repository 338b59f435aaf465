"""Loading a measurement (any of the three CSV forms) as a measured spectrum.

docs/design.md §5 forms (header names exact):

* time series ``time_s,az_m_s2[,ay_m_s2,ax_m_s2]`` → Welch estimate (Hann,
  50 % overlap, ``segment_s`` long segments) of the sidecar's direction;
* PSD ``frequency_hz,psd_m2_s4_hz`` → taken as given (the estimator is unknown:
  the model is compared line by line; degrees of freedom per line 2·Δf·T from
  the sidecar's ``duration_s``, or its ``dof``, default 32);
* one-third-octave ``centre_hz,rms_m_s2`` → band powers (2·B·T per band of
  width B = 0.2316·f_c, or ``dof``, default 32).

The sidecar (same stem, ``.toml``) gives vehicle, track, speed_kmh,
position_m, direction and lateral_offset_m; missing ones raise an error that
names the key and the file.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _validate as V
from .._fileio import input_path
from ..errors import InputError
from .artefacts import clean_estimate
from .estimate import WelchEstimate, welch
from .io import (
    MAX_ACCELERATION,
    MeasurementMeta,
    find_sidecar,
    read_csv_columns,
    read_sidecar,
    read_time_series,
)
from .residual import MeasuredSpectrum

__all__ = ["PSD_HEADERS", "BAND_HEADERS", "Measurement", "load_measurement", "DEFAULT_DOF"]

PSD_HEADERS = (("frequency_hz", "psd_m2_s4_hz"),)
BAND_HEADERS = (("centre_hz", "rms_m_s2"),)
DEFAULT_DOF = 32.0
_TIME_HEADS = {"time_s", "az_m_s2", "ay_m_s2", "ax_m_s2", "speed_kmh"}
#: Speed bins of a run at varying speed: relative width, and the fewest Welch
#: segments a quasi-stationary piece must hold.
SPEED_BIN_REL = 0.06
MIN_SEGMENTS = 3


@dataclass
class Measurement:
    """A loaded measurement: its spectrum, sidecar and (for time series) the record."""

    spectrum: MeasuredSpectrum
    meta: MeasurementMeta
    path: Path
    form: str
    series: object | None = None
    spectra: list = None  # one per quasi-stationary speed bin (a run at varying speed)

    def __post_init__(self) -> None:
        if self.spectra is None:
            self.spectra = [self.spectrum]


def _meta(path: Path, meta) -> MeasurementMeta:
    if isinstance(meta, MeasurementMeta):
        return meta
    side = Path(meta) if meta is not None else find_sidecar(path)
    if side is None:
        raise InputError(
            f"{path}: no sidecar {path.with_suffix('.toml').name} (give --meta): it must state "
            "vehicle, track, speed_kmh and position_m"
        )
    return read_sidecar(side)


def _require(meta: MeasurementMeta, path: Path, *keys: str) -> None:
    where = meta.path or path
    for k in keys:
        if getattr(meta, k) is None:
            raise InputError(f"{where}: sidecar key {k!r} is required for calibration")


def _header(path: Path) -> tuple[str, ...]:
    try:
        with open(input_path(path, "measurement file"), encoding="utf-8-sig") as fh:
            for line in fh:
                if line.strip():
                    return tuple(c.strip() for c in line.split(","))
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    raise InputError(f"{path}: empty file")


def load_measurement(
    path: str | Path,
    meta=None,
    segment_s: float = 8.0,
    floor_height: float | None = None,
    require_model: bool = True,
) -> Measurement:
    """Load a measurement CSV (+ sidecar) as a :class:`MeasuredSpectrum`.

    Parameters
    ----------
    path : CSV in one of the three forms
    meta : sidecar path or :class:`MeasurementMeta` (default: same stem ``.toml``)
    segment_s : Welch segment length for time series [s]
    floor_height : sensor height z above the carbody c.g. [m] (None: the vehicle's floor)
    require_model : the sidecar must name vehicle and track (False in
        transmissibility mode, where neither is needed)

    A time series with a ``speed_kmh`` column is cut into quasi-stationary
    pieces (speed within ±3 % of the piece's mean, at least three segments
    long), one spectrum each in ``Measurement.spectra``.
    """
    p = Path(path)
    md = _meta(p, meta)
    direction = md.direction or "z"
    head = set(_header(p))
    series = None
    speed_col = "speed_kmh" in head and head <= _TIME_HEADS
    # seat over floor (transmissibility) needs neither vehicle, track nor position
    _require(md, p, *(("vehicle", "track", "position_m") if require_model else ()))
    if not speed_col:
        _require(md, p, "speed_kmh")
        if md.speed_kmh <= 0:
            raise InputError(f"{md.path or p}: speed_kmh must be > 0 for calibration")
    pieces = None
    artefacts: list[dict] = []
    if head <= _TIME_HEADS:
        series, est, pieces, artefacts = _time_series(p, md, direction, segment_s)
        form = "time series"
    elif head == set(PSD_HEADERS[0]):
        f, g = _read_spectrum(p, PSD_HEADERS, "PSD")
        df = float(np.median(np.diff(f))) if f.size > 1 else 1.0
        est = WelchEstimate(f, g, _dof(md, np.full(f.shape, df)), float("nan"), 0, 0, 0, "none")
        form = "psd"
    elif head == set(BAND_HEADERS[0]):
        f, a = _read_spectrum(p, BAND_HEADERS, "r.m.s.")
        _check_third_octave(p, f)
        if np.any(a > MAX_ACCELERATION):
            i = int(np.argmax(a > MAX_ACCELERATION))
            raise InputError(
                f"{p}: band {f[i]:g} Hz: {a[i]:g} m/s² is not an acceleration r.m.s. "
                f"(<= {MAX_ACCELERATION:g})"
            )
        est = WelchEstimate(f, a**2, _dof(md, 0.2316 * f), float("nan"), 0, 0, 0, window="bands")
        form = "one-third-octave"
    else:
        raise InputError(
            f"{p}, line 1: header {','.join(sorted(head))!r} is not a measurement form "
            "(time_s,az_m_s2[,ay_m_s2,ax_m_s2][,speed_kmh] | frequency_hz,psd_m2_s4_hz | "
            "centre_hz,rms_m_s2)"
        )
    if not np.all(np.isfinite(est.psd)) or not np.any(est.psd > 0):
        raise InputError(f"{p}: the spectrum of the record is zero or not finite: no signal")
    pos = (float(md.position_m or 0.0), float(md.lateral_offset_m or 0.0), floor_height)

    def spectrum(e, kmh, label, span=None):
        attrs = md.as_attrs()
        if artefacts:  # instrument artefacts of the record (rideq.measure.artefacts)
            attrs["artefacts"] = artefacts
        if span is not None:  # the speeds a piece spans: its lines are spread over them
            attrs["speed_range_m_s"] = (span[0] / 3.6, span[1] / 3.6)
        return MeasuredSpectrum(e, kmh / 3.6, pos, direction, label, attrs)

    if pieces:
        spectra = [spectrum(e, v, f"{p.name}@{v:.0f}km/h", span) for e, v, span in pieces]
    else:
        spectra = [spectrum(est, float(md.speed_kmh), p.name)]
    return Measurement(spectra[0], md, p, form, series, spectra)


def _time_series(p: Path, md: MeasurementMeta, direction: str, segment_s: float):
    """(series, estimate, speed pieces or None, instrument artefacts) of a time-series
    CSV: one Welch estimate with the artefacts handled
    (:func:`rideq.measure.artefacts.clean_estimate`), or one per quasi-stationary
    piece of a run at varying speed."""
    pieces, artefacts = None, []
    series = read_time_series(p, md)
    if direction not in series.channels:
        raise InputError(
            f"{p}: the sidecar asks for direction {direction!r} but the file has "
            f"columns for {sorted(series.channels)}"
        )
    x = series.channels[direction]
    fs = series.sample_rate
    segment_s = V.number(segment_s, "segment_s", kind="positive", unit="s", where=str(p))
    try:
        if series.speed_kmh is not None:
            pieces = [
                (
                    welch(x[a:b], fs, segment_s),
                    float(np.mean(series.speed_kmh[a:b])),
                    (float(series.speed_kmh[a:b].min()), float(series.speed_kmh[a:b].max())),
                )
                for a, b in speed_pieces(series.speed_kmh, int(round(segment_s * fs)))
            ]
            _warn_not_quasi_stationary(p, [(lo, hi) for *_, (lo, hi) in pieces], segment_s)
            est = pieces[0][0]
        else:
            est, artefacts = clean_estimate(x, fs, segment_s)
    except InputError as exc:  # too short a record for the segment: name the file
        raise InputError(f"{p}: {exc}") from None
    return series, est, pieces, artefacts


def _dof(md: MeasurementMeta, bandwidth: np.ndarray) -> np.ndarray:
    """Degrees of freedom per line or band: ν = 2·B·T (Bendat & Piersol, *Random
    Data*, 4th ed., eq. 8.158) from the sidecar's ``duration_s``, else ``dof``."""
    if md.dof is not None:
        return np.full(bandwidth.shape, md.dof)
    if md.duration_s is not None:
        return np.maximum(2.0 * bandwidth * md.duration_s, 2.0)
    return np.full(bandwidth.shape, DEFAULT_DOF)


def speed_pieces(speed_kmh: np.ndarray, nperseg: int) -> list[tuple[int, int]]:
    """Contiguous pieces [a, b) of a record where the speed stays within
    ±SPEED_BIN_REL/2 of the piece's first value and that hold at least
    MIN_SEGMENTS half-overlapping segments (shorter pieces are merged forward)."""
    v = np.asarray(speed_kmh, dtype=float)
    need = nperseg * (MIN_SEGMENTS + 1) // 2
    out, a = [], 0
    while a < v.size:
        ref = v[a]
        off = np.abs(v[a:] / ref - 1) > SPEED_BIN_REL / 2
        b = a + (int(np.argmax(off)) if off.any() else v.size - a)
        b = max(b, min(a + need, v.size))
        out.append((a, b))
        a = b
    if len(out) > 1 and out[-1][1] - out[-1][0] < need:
        (a0, _), (_, b1) = out[-2], out.pop()
        out[-1] = (a0, b1)
    if out[0][1] - out[0][0] < need:
        raise InputError(
            f"the record is shorter than {MIN_SEGMENTS} half-overlapping segments of "
            f"{nperseg} samples"
        )
    return out


#: widest speed range within one piece still called quasi-stationary (relative)
QUASI_STATIONARY_REL = 3 * SPEED_BIN_REL


def _warn_not_quasi_stationary(path: Path, ranges, segment_s: float) -> None:
    """Warn when a piece of a run at varying speed spans more than
    :data:`QUASI_STATIONARY_REL`: a speed that swings within MIN_SEGMENTS segments
    cannot be binned, and its spectrum mixes speeds."""
    wide = [(lo, hi) for lo, hi in ranges if lo > 0 and hi / lo - 1 > QUASI_STATIONARY_REL]
    if wide:
        lo, hi = max(wide, key=lambda r: r[1] / r[0])
        warnings.warn(
            f"{path}: the speed varies from {lo:.4g} to {hi:.4g} km/h within "
            f"{MIN_SEGMENTS} segments of {segment_s:g} s: not quasi-stationary, the spectra "
            f"of {len(wide)} piece(s) mix speeds (shorten --segment or split the record)",
            RuntimeWarning,
            stacklevel=3,
        )


def _check_third_octave(path: Path, centres: np.ndarray) -> None:
    """Band centres must be one third of an octave apart (nominal centres are rounded:
    the ratio 10^0.1 = 1.259 is allowed 5 % less); closer ones would overlap."""
    ratio = centres[1:] / centres[:-1]
    bad = np.flatnonzero(ratio < 10**0.1 * 0.95)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{path}: band centres {centres[i]:g} and {centres[i + 1]:g} Hz are closer than "
            "one third of an octave: one-third-octave bands cannot overlap"
        )


def _read_spectrum(path: Path, headers, what: str) -> tuple[np.ndarray, np.ndarray]:
    """(frequency, value) columns of a PSD or band CSV, validated (positive, increasing)."""
    (fname, vname), v, lines = read_csv_columns(path, headers)
    f, g = v[:, 0], v[:, 1]
    _check_axis(path, f, lines, fname)
    if np.any(g <= 0):
        i = int(np.argmax(g <= 0))
        raise InputError(f"{path}, line {lines[i]}, field {vname}: {what} must be > 0")
    return f, g


def _check_axis(path: Path, f: np.ndarray, lines: np.ndarray, field: str) -> None:
    if np.any(f <= 0):
        i = int(np.argmax(f <= 0))
        raise InputError(f"{path}, line {lines[i]}, field {field}: frequencies must be > 0")
    d = np.diff(f)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0)) + 1
        raise InputError(f"{path}, line {lines[i]}, field {field}: must increase")
