"""Reading measurement files (docs/design.md §5).

A measurement is a CSV file plus an optional TOML sidecar with the same stem
(``run.csv`` + ``run.toml``).  This module reads the **time-series** form

    time_s,az_m_s2[,ay_m_s2,ax_m_s2]        (header names exact)

or, when the sidecar gives ``sample_rate_hz``, the same columns without
``time_s``.  Every cell is validated; problems raise
:class:`rideq.errors.InputError` naming the file, the line and the field.

The CSV machinery (:func:`read_csv_columns`) takes the accepted headers as an
argument, so the PSD (``frequency_hz,psd_m2_s4_hz``) and one-third-octave
(``centre_hz,rms_m_s2``) forms can be added on the same footing.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rideq import _validate as V
from rideq._fileio import input_path
from rideq.errors import InputError, file_context

__all__ = [
    "TIME_SERIES_HEADERS",
    "SIDECAR_KEYS",
    "MeasurementMeta",
    "TimeSeries",
    "read_csv_columns",
    "read_sidecar",
    "find_sidecar",
    "read_time_series",
    "write_measurement",
    "toml_value",
]


def _time_series_headers() -> tuple[tuple[str, ...], ...]:
    from itertools import combinations, permutations

    chans = ("az_m_s2", "ay_m_s2", "ax_m_s2")
    forms = []
    for lead in (("time_s",), ()):
        for n in (1, 2, 3):
            for sub in combinations(chans, n):
                for order in permutations(sub):
                    forms.append(lead + order)
                    forms.append(lead + order + ("speed_kmh",))
    return tuple(forms)


TIME_SERIES_HEADERS: tuple[tuple[str, ...], ...] = _time_series_headers()
"""Accepted time-series headers: ``time_s`` then any subset, in any order, of
``az_m_s2``, ``ay_m_s2``, ``ax_m_s2`` (a lateral-only file is normal), optionally
followed by ``speed_kmh`` (a run at varying speed); the forms without ``time_s``
need ``sample_rate_hz``."""

#: Largest |acceleration| accepted in a record (1000 g) [m/s²] and largest speed [km/h].
MAX_ACCELERATION = 1e4
MAX_SPEED_KMH = 1000.0

_CHANNEL_DIRECTION = {"az_m_s2": "z", "ay_m_s2": "y", "ax_m_s2": "x"}

SIDECAR_KEYS: dict[str, str] = {
    "vehicle": "text (vehicle name or path)",
    "track": "text (track name or path)",
    "speed_kmh": "number >= 0 [km/h]",
    "position_m": "number [m] (s from carbody centre, + forward)",
    "direction": "'z' or 'y'",
    "lateral_offset_m": "number [m]",
    "sample_rate_hz": "number > 0 [Hz]",
    "duration_s": "number > 0 [s] (record length behind a PSD or band file)",
    "dof": "number > 0 (degrees of freedom per line or band of a PSD / band-r.m.s. file)",
    "notes": "text",
}
"""Sidecar keys of docs/design.md §5 and the values they take."""

_UNIFORM_RTOL = 0.01


@dataclass(frozen=True)
class MeasurementMeta:
    """Sidecar metadata of a measurement (all optional).

    Attributes
    ----------
    vehicle, track
        Names or paths.
    speed_kmh
        Vehicle speed. [km/h]
    position_m
        Measurement point s from the carbody centre, + forward. [m]
    direction
        ``"z"`` or ``"y"``.
    lateral_offset_m
        Lateral offset of the point. [m]
    sample_rate_hz
        Sample rate when the CSV has no time column. [Hz]
    duration_s
        Length of the record behind a PSD or band file: sets the χ² degrees of
        freedom of its lines / bands. [s]
    dof
        Equivalent degrees of freedom of each line (PSD form) or band (one-third-
        octave form), for the residual's uncertainty. [-]
    notes
        Free text.
    path
        The sidecar file, if one was read.
    """

    vehicle: str | None = None
    track: str | None = None
    speed_kmh: float | None = None
    position_m: float | None = None
    direction: str | None = None
    lateral_offset_m: float | None = None
    sample_rate_hz: float | None = None
    duration_s: float | None = None
    dof: float | None = None
    notes: str | None = None
    path: Path | None = None

    def as_attrs(self) -> dict[str, Any]:
        """Non-empty fields as a flat dict (for Dataset attrs)."""
        out: dict[str, Any] = {}
        for k in SIDECAR_KEYS:
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        if self.path is not None:
            out["sidecar"] = str(self.path)
        return out


@dataclass(frozen=True)
class TimeSeries:
    """A measured acceleration time series.

    Attributes
    ----------
    path
        The CSV file.
    time
        Sample times (from the file, or i/fs). [s]
    sample_rate
        Sample rate. [Hz]
    channels
        Acceleration per direction ``"z"``, ``"y"``, ``"x"`` (those present). [m/s²]
    speed_kmh
        Speed at each sample when the file has a ``speed_kmh`` column. [km/h]
    meta
        Sidecar metadata (empty if there was none).
    """

    path: Path
    time: NDArray[np.float64]
    sample_rate: float
    channels: dict[str, NDArray[np.float64]]
    meta: MeasurementMeta = field(default_factory=MeasurementMeta)
    speed_kmh: NDArray[np.float64] | None = None

    @property
    def duration(self) -> float:
        """Record length n/fs. [s]"""
        return self.time.size / self.sample_rate

    @property
    def az(self) -> NDArray[np.float64]:
        """Vertical acceleration. [m/s²]"""
        return self.channels.get("z")

    @property
    def ay(self) -> NDArray[np.float64] | None:
        """Lateral acceleration, if measured. [m/s²]"""
        return self.channels.get("y")

    @property
    def ax(self) -> NDArray[np.float64] | None:
        """Longitudinal acceleration, if measured. [m/s²]"""
        return self.channels.get("x")


def _format_forms(forms: tuple[tuple[str, ...], ...]) -> str:
    return " | ".join(",".join(h) for h in forms)


def read_csv_columns(
    path: str | Path, forms: tuple[tuple[str, ...], ...]
) -> tuple[tuple[str, ...], NDArray[np.float64], NDArray[np.int64]]:
    """Read a numeric CSV whose header must be one of ``forms``.

    Parameters
    ----------
    path
        The CSV file (UTF-8, optional BOM; blank lines are skipped).
    forms
        Accepted headers (exact names, in order).

    Returns
    -------
    (header, values, lines)
        The header found, a (rows, columns) float array, and the 1-based file
        line of every row.

    Raises
    ------
    InputError
        Unreadable file, wrong header, wrong number of cells, a non-numeric or
        non-finite cell -- naming file, line and field.
    """
    p = input_path(path, "measurement file")
    try:
        with open(p, encoding="utf-8-sig", newline=None) as fh:
            head_line, head = _first_nonblank(fh)
            if head is None:
                raise InputError(f"{p}: empty file (expected a header: {_format_forms(forms)})")
            header = tuple(c.strip() for c in head.split(","))
            if header not in forms:
                raise InputError(
                    f"{p}, line {head_line}: header {','.join(header)!r} is not an accepted "
                    f"form (expected one of: {_format_forms(forms)})"
                )
            # fast path: numpy's C parser straight from the file (read in chunks, so a
            # large record is held once, as floats, not as Python strings); blank lines
            # are skipped by it as by the checked loop below
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
                    fast = np.loadtxt(fh, delimiter=",", dtype=float, ndmin=2, comments=None)
            except ValueError:
                fast = None
    except FileNotFoundError:
        raise InputError(f"{p}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read ({exc})") from None
    ncol = len(header)
    if fast is not None and fast.size and fast.shape[1] == ncol and np.isfinite(fast).all():
        lines = _row_lines(p, head_line, fast.shape[0])
        if lines.size == fast.shape[0]:
            return header, fast, lines
    return (header, *_checked_rows(p, header, head_line))


def _first_nonblank(fh) -> tuple[int, str | None]:
    """(1-based line number, text) of the first non-blank line of ``fh``."""
    for i, line in enumerate(fh, start=1):
        if line.strip():
            return i, line.rstrip("\r\n")
    return 0, None


def _data_lines(p: Path, head_line: int):
    """(line number, text) of the non-blank lines after the header, streamed."""
    with open(p, encoding="utf-8-sig", newline=None) as fh:
        for i, line in enumerate(fh, start=1):
            if i > head_line and line.strip():
                yield i, line


def _row_lines(p: Path, head_line: int, nrows: int) -> NDArray[np.int64]:
    """1-based file line of each data row (a second, streamed pass only when the
    file has blank lines between rows)."""
    with open(p, "rb") as fh:
        total = sum(chunk.count(b"\n") for chunk in iter(lambda: fh.read(1 << 20), b""))
        fh.seek(max(0, fh.tell() - 1))
        total += fh.read(1) not in (b"\n", b"")  # a last line without a newline
    if total - head_line == nrows:
        return np.arange(head_line + 1, head_line + 1 + nrows, dtype=np.int64)
    return np.fromiter((n for n, _ in _data_lines(p, head_line)), dtype=np.int64)


def _checked_rows(p: Path, header: tuple[str, ...], head_line: int):
    """The rows parsed cell by cell, streamed, raising at the first bad cell."""
    ncol = len(header)
    values, lines = [], []
    for lineno, line in _data_lines(p, head_line):
        cells = line.rstrip("\r\n").split(",")
        if len(cells) != ncol:
            raise InputError(
                f"{p}, line {lineno}: expected {ncol} values ({','.join(header)}), got {len(cells)}"
            )
        row = []
        for c, cell in enumerate(cells):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(
                    f"{p}, line {lineno}, field {header[c]}: {cell.strip()!r} is not a number"
                ) from None
            if not math.isfinite(v):
                raise InputError(
                    f"{p}, line {lineno}, field {header[c]}: value {cell.strip()!r} is not finite"
                )
            row.append(v)
        values.append(row)
        lines.append(lineno)
    if not values:
        raise InputError(f"{p}: no data rows after the header")
    return np.asarray(values, dtype=float).reshape(-1, ncol), np.asarray(lines, dtype=np.int64)


def _number(
    path: Path, key: str, value: Any, *, minimum: float | None = None, strict: bool = False
) -> float:
    where = file_context(path, key)  # the shared validator (rideq._validate)
    v = V.number(value, key, where=where, minimum=minimum)
    if strict and v == minimum:
        raise InputError(f"{where}: {key} must be > {minimum:g}, got {value!r}")
    return v


def read_sidecar(path: str | Path) -> MeasurementMeta:
    """Read and validate a measurement sidecar (docs/design.md §5 keys).

    Parameters
    ----------
    path
        The TOML file.

    Raises
    ------
    InputError
        Invalid TOML, an unknown key, or a value of the wrong kind (with the
        line of the key).
    """
    p = input_path(path, "sidecar file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except RecursionError:  # e.g. x = [[[...]]] thousands deep
        raise InputError(f"{p}: invalid TOML: arrays or tables nested too deeply") from None
    except FileNotFoundError:
        raise InputError(f"{p}: sidecar file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: invalid TOML ({exc})") from None
    for key, value in data.items():
        if key not in SIDECAR_KEYS:
            raise InputError(
                f"{file_context(p, key)}: unknown key {key!r} (expected: {', '.join(SIDECAR_KEYS)})"
            )
        if isinstance(value, dict):
            raise InputError(f"{file_context(p, key)}: {key} must be a value, not a table")
    kw: dict[str, Any] = {}
    for key in ("vehicle", "track", "notes"):
        if key in data:
            if not isinstance(data[key], str) or (key != "notes" and not data[key].strip()):
                raise InputError(
                    f"{file_context(p, key)}: {key} must be non-empty text (got {data[key]!r})"
                )
            kw[key] = data[key]
    for key in ("vehicle", "track"):
        # a path is relative to the sidecar's folder (never the working folder), a bare
        # name without a suffix or a separator is a shipped one
        if key in kw:
            named = Path(kw[key])
            looks_like_path = named.suffix != "" or "/" in kw[key] or "\\" in kw[key]
            if (p.parent / named).is_file() or (looks_like_path and not named.is_absolute()):
                kw[key] = str(p.parent / named)
    if "speed_kmh" in data:
        kw["speed_kmh"] = _number(p, "speed_kmh", data["speed_kmh"], minimum=0.0)
        if kw["speed_kmh"] > MAX_SPEED_KMH:
            raise InputError(
                f"{file_context(p, 'speed_kmh')}: speed_kmh = {data['speed_kmh']!r} is not a "
                f"vehicle speed (at most {MAX_SPEED_KMH:g} km/h)"
            )
    if "duration_s" in data:
        kw["duration_s"] = _number(p, "duration_s", data["duration_s"], minimum=0.0, strict=True)
    for key in ("position_m", "lateral_offset_m"):
        if key in data:
            kw[key] = _number(p, key, data[key])
    if "sample_rate_hz" in data:
        kw["sample_rate_hz"] = _number(
            p, "sample_rate_hz", data["sample_rate_hz"], minimum=0.0, strict=True
        )
    if "dof" in data:
        kw["dof"] = _number(p, "dof", data["dof"], minimum=0.0, strict=True)
    if "direction" in data:
        if data["direction"] not in ("z", "y"):
            raise InputError(
                f"{file_context(p, 'direction')}: direction must be 'z' or 'y' "
                f"(got {data['direction']!r})"
            )
        kw["direction"] = data["direction"]
    return MeasurementMeta(path=p, **kw)


def find_sidecar(csv_path: str | Path) -> Path | None:
    """The sidecar with the same stem as ``csv_path`` (``run.csv`` → ``run.toml``), if present."""
    cand = Path(csv_path).with_suffix(".toml")
    return cand if cand.is_file() else None


def read_time_series(
    path: str | Path, meta: str | Path | MeasurementMeta | None = None
) -> TimeSeries:
    """Read a time-series measurement (CSV + optional sidecar).

    Parameters
    ----------
    path
        CSV in the form ``time_s,az_m_s2[,ay_m_s2,ax_m_s2]`` (or without
        ``time_s`` when the sidecar gives ``sample_rate_hz``).
    meta
        Sidecar path or already-read metadata; default: the ``.toml`` with the
        same stem if it exists.

    Returns
    -------
    TimeSeries

    Raises
    ------
    InputError
        Wrong header, bad cell, fewer than two samples, non-increasing or
        non-uniform time (naming file, line and field), missing or
        inconsistent sample rate.

    Notes
    -----
    Time must be strictly increasing with a uniform step: every step within
    1 % of the median step (covers timestamps rounded in the file).  The
    sample rate is (n − 1)/(t_last − t_first).
    """
    p = Path(path)
    if isinstance(meta, MeasurementMeta):
        md = meta
    else:
        side = Path(meta) if meta is not None else find_sidecar(p)
        md = read_sidecar(side) if side is not None else MeasurementMeta()
    header, values, lines = read_csv_columns(p, TIME_SERIES_HEADERS)
    if values.shape[0] < 2:
        raise InputError(f"{p}: need at least two samples (got {values.shape[0]})")
    if header[0] == "time_s":
        t, fs = _time_column(p, values[:, 0], lines, md)
        data, names = values[:, 1:], header[1:]
    else:
        if md.sample_rate_hz is None:
            raise InputError(
                f"{p}: no time_s column, so the sidecar must give sample_rate_hz"
                + (f" ({md.path})" if md.path else " (no sidecar found)")
            )
        fs = md.sample_rate_hz
        t = np.arange(values.shape[0]) / fs
        data, names = values, header
    channels, speed = _channels(p, data, names, lines)
    return TimeSeries(
        path=p, time=t, sample_rate=float(fs), channels=channels, meta=md, speed_kmh=speed
    )


def _time_column(p: Path, t: np.ndarray, lines, md: MeasurementMeta) -> tuple[np.ndarray, float]:
    """Check a ``time_s`` column (increasing, uniform within 1 %, agreeing with the
    sidecar's sample rate); (t [s], sample rate [Hz])."""
    dt = np.diff(t)
    bad = dt <= 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise InputError(
            f"{p}, line {lines[i]}, field time_s: time {t[i]:g} s does not increase "
            f"(previous {t[i - 1]:g} s on line {lines[i - 1]})"
        )
    step = float(np.median(dt))
    off = np.abs(dt - step) > _UNIFORM_RTOL * step
    if off.any():
        i = int(np.argmax(off)) + 1
        raise InputError(
            f"{p}, line {lines[i]}, field time_s: non-uniform sampling, step "
            f"{dt[i - 1]:g} s differs from the median step {step:g} s by more than 1 %"
        )
    fs = (t.size - 1) / (t[-1] - t[0])
    if md.sample_rate_hz is not None and abs(md.sample_rate_hz - fs) > 0.01 * fs:
        raise InputError(
            f"{file_context(md.path, 'sample_rate_hz')}: sample_rate_hz = "
            f"{md.sample_rate_hz:g} Hz disagrees with the time column of {p} ({fs:g} Hz)"
        )
    return t, fs


def _channels(p: Path, data: np.ndarray, names, lines) -> tuple[dict, np.ndarray | None]:
    """({direction: acceleration [m/s²]}, speed [km/h] or None) from the data columns,
    each value checked to be physical (naming file, line and field)."""
    channels, speed = {}, None
    for j, n in enumerate(names):
        col = np.ascontiguousarray(data[:, j])
        if n == "speed_kmh":
            if np.any(col <= 0) or np.any(col > MAX_SPEED_KMH):
                i = int(np.argmax((col <= 0) | (col > MAX_SPEED_KMH)))
                raise InputError(
                    f"{p}, line {lines[i]}, field speed_kmh: {col[i]:g} km/h is not a "
                    f"vehicle speed (0 < v <= {MAX_SPEED_KMH:g})"
                )
            speed = col
            continue
        big = np.abs(col) > MAX_ACCELERATION
        if big.any():
            i = int(np.argmax(big))
            raise InputError(
                f"{p}, line {lines[i]}, field {n}: {col[i]:g} m/s² is not an acceleration "
                f"(|a| <= {MAX_ACCELERATION:g} m/s², 1000 g)"
            )
        if np.ptp(col) == 0:
            raise InputError(f"{p}, field {n}: the record is constant ({col[0]:g} m/s²): no signal")
        channels[_CHANNEL_DIRECTION[n]] = col
    return channels, speed


_COLUMN = {"z": "az_m_s2", "y": "ay_m_s2", "x": "ax_m_s2"}


def toml_value(v: Any) -> str:
    """A Python value as a TOML value (strings escaped, non-finite numbers refused)."""
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        if not math.isfinite(float(v)):
            raise InputError(f"cannot write a non-finite number {v!r} to a sidecar")
        return repr(float(v))
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return json.dumps(str(v))  # a TOML basic string: \", \\, \n, \uXXXX escapes


def write_measurement(
    path: str | Path,
    time: NDArray[np.float64],
    channels: dict[str, NDArray[np.float64]],
    sidecar: dict[str, Any] | None = None,
    speed_kmh: NDArray[np.float64] | None = None,
    fmt: str = "%.9g",
) -> Path:
    """Write a time-series measurement CSV (and its sidecar) that
    :func:`read_time_series` reads back; both files atomically.

    Parameters
    ----------
    path : the CSV file
    time : sample times [s]
    channels : direction (``"z"``, ``"y"``, ``"x"``) → acceleration [m/s²]
    sidecar : keys of :data:`SIDECAR_KEYS` for ``<stem>.toml`` (None: no sidecar)
    speed_kmh : speed at each sample [km/h] (a run at varying speed)
    """
    from .._fileio import write_text_atomic

    p = Path(path)
    unknown = [d for d in channels if d not in _COLUMN]
    if unknown or not channels:
        raise InputError(f"channels must be some of {sorted(_COLUMN)}, got {sorted(channels)}")
    for k in sidecar or {}:
        if k not in SIDECAR_KEYS:
            raise InputError(f"unknown sidecar key {k!r} (expected: {', '.join(SIDECAR_KEYS)})")
    names = [_COLUMN[d] for d in channels] + (["speed_kmh"] if speed_kmh is not None else [])
    cols = [np.asarray(time, dtype=float)] + [np.asarray(v, dtype=float) for v in channels.values()]
    if speed_kmh is not None:
        cols.append(np.asarray(speed_kmh, dtype=float))
    data = np.column_stack(cols)
    if not np.all(np.isfinite(data)):
        raise InputError(f"{p}: non-finite samples cannot be written")
    import io as _io

    buf = _io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(["time_s", *names]), comments="", fmt=fmt)
    text = "".join(f"{k} = {toml_value(v)}\n" for k, v in (sidecar or {}).items())
    write_text_atomic(p, buf.getvalue())
    if sidecar is not None:
        write_text_atomic(p.with_suffix(".toml"), text)
    return p
