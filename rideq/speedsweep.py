"""Speed sweeps: the vehicle × track response as an xarray Dataset.

``sweep(vehicle, track, speed_kmh, frequency)`` assembles the vehicle at each
speed, forms the pseudo-excitation FRFs of every carbody output to every
irregularity type (wheel delays exact), multiplies by the track's temporal
PSDs and returns a Dataset with dimensions ``speed`` [m/s]
(with coordinate ``speed_kmh``), ``location``, ``direction``, ``frequency``
[Hz]; variables ``psd``, ``rms``, ``stable``, ``accurate`` (metadata: :data:`VARIABLES`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__
from ._stored import definition_attrs
from .errors import InputError
from .response import (
    FORWARD_ERROR_LIMIT,
    PSDResult,
    channel_response,
    first_not_increasing,
    output_psd,
    validate_frequency,
)
from .track import TrackSpectrum, load_track
from .vehicles import Vehicle, load_vehicle

__all__ = [
    "sweep",
    "add_comfort",
    "default_frequency",
    "default_speeds_kmh",
    "input_psd",
    "track_response",
    "index_speed_kmh",
    "least_damped",
    "undamped_modes",
    "unresolved_modes",
    "VARIABLES",
]

DEFAULT_SPEEDS_KMH = (100.0, 300.0, 10.0)
UNDAMPED_ZETA = 1e-6
"""Modes with a damping ratio below this are reported as undamped (unbounded PSD peaks)."""
DEFAULT_FMAX = 80.0
DEFAULT_DF = 0.05
MAX_LINES = 10_000_000
"""Largest default grid accepted (fmax/df lines): beyond it the arrays overflow memory."""


def default_frequency(fmax: float = DEFAULT_FMAX, df: float = DEFAULT_DF) -> np.ndarray:
    """The default line grid df, 2df, …, fmax [Hz] (1600 lines for 80 Hz, 0.05 Hz)."""
    if not (np.isfinite(fmax) and np.isfinite(df) and fmax > 0 and df > 0):
        raise InputError(
            f"fmax and df must be positive numbers of Hz, got fmax={fmax!r}, df={df!r}"
        )
    lines = np.floor(fmax / df + 1e-9)
    if not lines <= MAX_LINES:  # also fmax/df = inf (fmax = 1e308, df = 0.5)
        raise InputError(
            f"fmax = {fmax:g} Hz and df = {df:g} Hz give {lines:g} frequency lines, more "
            f"than {MAX_LINES:,}: use a larger df or a smaller fmax"
        )
    n = int(lines)
    if n < 1:
        raise InputError(f"df = {df} Hz is larger than fmax = {fmax} Hz: empty frequency grid")
    return df * np.arange(1, n + 1)


def default_speeds_kmh() -> np.ndarray:
    """Default speeds 100, 110, …, 300 km/h."""
    a, b, step = DEFAULT_SPEEDS_KMH
    return np.arange(a, b + step / 2, step)


def input_psd(track: TrackSpectrum, kind: str, frequency: np.ndarray, speed: float) -> np.ndarray:
    """Temporal input PSD of one irregularity type in the vehicle models' convention.

    Vehicle contacts take every input as a rail displacement [m]; cross-level is
    the rail height difference Δh, left minus right.  A spectrum whose
    cross-level is an angle φ (ORE B176: rad, defined over 2b between the rails,
    b from the spectrum's own constants) is converted with Δh = 2b·φ, i.e. the
    PSD is multiplied by (2b)².

    Periodic components of the track (:class:`~rideq.track.PeriodicComponent`)
    add their lines n·V/λ as narrow bins of the frequency grid.

    Returns the one-sided PSD per Hz [m²/Hz].
    """
    g = track.temporal(kind, frequency, speed)
    if track.quantity(kind) == "angle":
        b = track.component(kind).parameters.get("b")
        if b is None:
            raise InputError(
                f"track {track.name!r}: {kind} is an angle but the spectrum gives no half "
                "distance b between the rails to convert it to a height difference"
            )
        g = g * (2.0 * float(b)) ** 2
    return _add_lines(track, kind, np.asarray(frequency, dtype=float), speed, g)


def _add_lines(track, kind, f, speed, g):
    """The periodic components' lines (joints, welds) on the frequency grid: a line
    of mean square P [m²] at f₀ becomes P/Δf_k in the bin k nearest f₀ (Δf_k its
    width), so Σ S·Δf keeps its variance."""
    lines = track.lines(kind, speed, float(f.max())) if f.size > 1 else []
    if not lines:
        return g
    edges = np.concatenate([[f[0]], 0.5 * (f[1:] + f[:-1]), [f[-1]]])
    width = np.diff(edges)
    g = np.array(g, dtype=float, copy=True)
    for f0, power in lines:
        if f[0] <= f0 <= f[-1]:
            k = int(np.argmin(np.abs(f - f0)))
            if width[k] > 0:
                g[k] += power / width[k]
    return g


VARIABLES: dict[str, dict[str, str]] = {
    # coordinates
    "speed": {
        "units": "m s-1",
        "long_name": "vehicle speed",
        "standard_name": "platform_speed_wrt_ground",
    },
    "speed_kmh": {
        "units": "km h-1",
        "long_name": "vehicle speed in km/h (selectable: ds.sel(speed_kmh=...))",
        "standard_name": "platform_speed_wrt_ground",
    },
    "location": {"long_name": "carbody output location (floor points, or the centre of gravity)"},
    "location_x": {
        "units": "m",
        "long_name": "position along the carbody from its centre, + forward",
    },
    "location_y": {
        "units": "m",
        "long_name": "lateral offset from the carbody centre line, + left",
    },
    "location_z": {"units": "m", "long_name": "height above the carbody centre of gravity"},
    "direction": {"long_name": "acceleration direction"},
    "frequency": {"units": "Hz", "long_name": "frequency"},
    "point": {"long_name": "attachment output"},
    "band": {"units": "Hz", "long_name": "one-third-octave nominal centre"},
    "band_exact": {"units": "Hz", "long_name": "exact base-10 band centre"},
    "band_coverage": {
        "units": "1",
        "long_name": "fraction of the band covered by the frequency grid",
    },
    # response
    "psd": {
        "units": "m2 s-4 Hz-1",
        "long_name": "carbody acceleration power spectral density",
        "psd_convention": "one-sided",
    },
    "rms": {
        "units": "m s-2",
        "long_name": "r.m.s. acceleration over the frequency grid (unweighted)",
        "integration": "trapezoidal over the frequency grid",
    },
    "stable": {"long_name": "linear stability at this speed (all eigenvalues Re < 0)"},
    "accurate": {
        "long_name": "the solve at this speed passed its accuracy check (else NaN results)",
        "check": "first-order bound on the error of every output PSD, relative to that "
        "output's peak, on the sampled lines (16 spread + one per mode) within "
        "error_bound_limit, and no undamped mode (whose PSD peak is unbounded and "
        "grid-dependent)",
    },
    "error_bound": {
        "units": "1",
        "long_name": "bound on the PSD error relative to each output's peak (sampled lines)",
    },
    "min_damping_ratio": {
        "units": "1",
        "long_name": "smallest damping ratio of the oscillatory modes",
    },
    "min_damping_frequency": {
        "units": "Hz",
        "long_name": "damped natural frequency of the least-damped oscillatory mode",
    },
    "attachment_psd": {
        "units": "m2 s-4 Hz-1",
        "long_name": "acceleration PSD of attachment bodies (passengers, seats, equipment)",
        "psd_convention": "one-sided",
    },
    "attachment_rms": {"units": "m s-2", "long_name": "r.m.s. acceleration of attachment bodies"},
    # comfort (add_comfort)
    "weighted_rms": {
        "units": "m s-2",
        "long_name": "frequency-weighted r.m.s. acceleration (Wb for z, Wd for y)",
    },
    "wz": {"units": "1", "long_name": "Sperling ride index Wz (spectral form)"},
    "third_octave_rms": {
        "units": "m s-2",
        "long_name": "one-third-octave band r.m.s. acceleration (unweighted)",
        "band_edges": "exact base-10 edges; nominal centre labels",
    },
    "n_mv": {"units": "1", "long_name": "EN 12299 N_MV (floor), P95 basis"},
    "n_mv_stationary": {
        "units": "1",
        "long_name": "N_MV from the stationary weighted r.m.s. (no percentile)",
    },
}
"""The one table of sweep Dataset metadata (CF-1.10 attributes), by variable name."""

CONVENTIONS = "CF-1.10"


def _var(name: str, dims, data, **extra) -> tuple:
    """(dims, data, attrs) of a Dataset variable with its attributes from :data:`VARIABLES`."""
    return (dims, data, {**VARIABLES[name], **extra})


def _speeds(speed_kmh, speed) -> np.ndarray:
    """Speeds [m/s] from ``speed_kmh`` or ``speed``: finite, > 0, sorted and unique."""
    if speed_kmh is not None and speed is not None:
        raise InputError("give speed_kmh or speed (m/s), not both")
    arg, given = ("speed", speed) if speed is not None else ("speed_kmh", speed_kmh)
    if given is None:
        return default_speeds_kmh() / 3.6
    vals = given if isinstance(given, Sequence | np.ndarray) else [given]
    flat = np.asarray(vals, dtype=object).ravel()
    for x in flat:
        number = isinstance(x, int | float | np.integer | np.floating)
        if isinstance(x, bool | np.bool_) or not number:
            raise InputError(f"{arg} must be numbers, got {x!r}")
    v = np.asarray(vals, dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise InputError(f"{arg}: no speeds given (give a number or a 1-D sequence)")
    v = v / 3.6 if arg == "speed_kmh" else v
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise InputError(f"{arg} must be > 0 and finite (got {np.round(v * 3.6, 3).tolist()} km/h)")
    i = first_not_increasing(v)
    if i >= 0:
        raise InputError(
            f"{arg} must be strictly increasing (no repeats): item {i + 1} is "
            f"{flat[i + 1]!r} after {flat[i]!r}"
        )
    return v


def track_response(
    lin,
    track: TrackSpectrum,
    frequency: np.ndarray,
    rows: np.ndarray | None = None,
    quantity: str = "acceleration",
    method: str = "auto",
    out: np.ndarray | None = None,
) -> PSDResult:
    """The sweep kernel at one speed: output PSDs of ``lin`` on ``track``.

    Forms the input PSD of every irregularity type the track has
    (:func:`input_psd`, the single place inputs are formed) and calls
    :func:`rideq.response.output_psd`.  Used by :func:`sweep`, the calibration
    prediction and parameter studies alike.

    Parameters
    ----------
    lin : the assembled system (its speed is used)
    track : the track spectrum
    frequency : strictly increasing grid [Hz]
    rows : (p, n) output rows (default ``lin.outputs``)
    quantity, method, out : see :func:`rideq.response.output_psd`

    Returns
    -------
    PSDResult
        ``psd`` (p, nf) [m² s⁻⁴ Hz⁻¹ for acceleration] with the stability and
        accuracy flags; ``kinds`` the types that contributed.
    """
    S = {k: input_psd(track, k, frequency, lin.speed) for k in lin.kinds if k in track.types}
    res = output_psd(lin, S, frequency, quantity=quantity, rows=rows, method=method, out=out)
    f = np.asarray(frequency, dtype=float)
    if track.wheel_periodic and f.size > 1:  # out-of-round wheels: per-wheel lines
        edges = np.concatenate([[f[0]], 0.5 * (f[1:] + f[:-1]), [f[-1]]])
        width = np.diff(edges)
        for f0, power in wheel_line_powers(lin, track, float(f[-1]), rows, quantity):
            k = int(np.argmin(np.abs(f - f0)))
            if f[0] <= f0 and width[k] > 0:
                res.psd[:, k] += power / width[k]
    return res


def wheel_line_powers(
    lin, track: TrackSpectrum, f_max: float, rows=None, quantity="acceleration", speed=None
) -> list[tuple[float, np.ndarray]]:
    """Lines (f [Hz], power per output row [unit²]) of the track's per-wheel
    components (out-of-round wheels, :class:`~rideq.track.WheelPolygon`).

    The wheels' phases are independent, so the powers add wheel by wheel with
    the per-wheel FRF and no track delay: P = Σ_j |(iω)^d D H_j(f)|²·a²/2 over
    the affected input channels j (not the pseudo-excitation of the random
    part).  ``speed`` [m/s] sets the line frequencies (default ``lin.speed``).
    """
    D = lin.outputs if rows is None else np.asarray(rows, dtype=float)
    d = {"displacement": 0, "velocity": 1, "acceleration": 2}[quantity]
    out = []
    for kind in lin.kinds:
        if kind not in track.types:
            continue
        v = lin.speed if speed is None else speed
        for f0, ms, comp in track.wheel_lines(kind, v, f_max):
            cols = [j for j, (w, k) in enumerate(lin.inputs) if k == kind and comp.acts_on(w)]
            if cols:
                h = channel_response(lin, np.array([f0]), rows=D)[0][:, cols]
                gain = (2 * np.pi * f0) ** (2 * d)
                out.append((f0, ms * gain * np.sum(np.abs(h) ** 2, axis=1)))
    return out


def least_damped(eigenvalues: np.ndarray) -> tuple[float, float]:
    """(damping ratio [-], damped natural frequency [Hz]) of the least-damped oscillatory mode.

    (1.0, NaN) if no mode oscillates.
    """
    lam = np.asarray(eigenvalues)
    osc = np.abs(lam.imag) > 1e-9 * np.maximum(1.0, np.abs(lam))
    if not osc.any():
        return 1.0, float("nan")
    zeta = -lam.real[osc] / np.abs(lam[osc])
    i = int(np.argmin(zeta))
    return float(zeta[i]), float(np.abs(lam[osc][i].imag) / (2 * np.pi))


def undamped_modes(eigenvalues: np.ndarray, fmin: float, fmax: float) -> list[float]:
    """Damped natural frequencies [Hz] in [fmin, fmax] of modes with ζ < :data:`UNDAMPED_ZETA`.

    Such a mode has an unbounded PSD peak: the response on a grid depends on how
    close a line falls to it.  Modes outside the band are harmless to it.
    """
    lam = np.asarray(eigenvalues)
    osc = np.abs(lam.imag) > 1e-9 * np.maximum(1.0, np.abs(lam))
    fd = np.abs(lam.imag[osc]) / (2 * np.pi)
    zeta = -lam.real[osc] / np.abs(lam[osc])
    sel = (zeta < UNDAMPED_ZETA) & (fd >= fmin) & (fd <= fmax)
    return sorted(set(np.round(fd[sel], 6).tolist()))


def unresolved_modes(eigenvalues: np.ndarray, frequency: np.ndarray) -> list[float]:
    """In-band damped natural frequencies [Hz] whose resonance the grid cannot resolve.

    A mode with damping ratio ζ at f_d has a half-power bandwidth 2ζf_d; below
    the local line spacing the PSD peak falls between lines and the r.m.s.
    depends on the grid (refine ``df``).  Undamped modes are not included (see
    :func:`undamped_modes`).
    """
    lam = np.asarray(eigenvalues)
    f = np.asarray(frequency)
    osc = np.abs(lam.imag) > 1e-9 * np.maximum(1.0, np.abs(lam))
    fd = np.abs(lam.imag[osc]) / (2 * np.pi)
    zeta = -lam.real[osc] / np.abs(lam[osc])
    inside = (fd >= f[0]) & (fd <= f[-1]) & (zeta >= UNDAMPED_ZETA)
    if f.size < 2 or not inside.any():
        return []
    spacing = np.interp(fd[inside], f[1:], np.diff(f))
    sel = 2 * zeta[inside] * fd[inside] < spacing
    return sorted(set(np.round(fd[inside][sel], 6).tolist()))


def sweep(
    vehicle: Vehicle | str | Path,
    track: TrackSpectrum | str | Path,
    speed_kmh: Sequence[float] | np.ndarray | float | None = None,
    frequency: Sequence[float] | np.ndarray | None = None,
    *,
    speed: Sequence[float] | np.ndarray | float | None = None,
    locations: Mapping[str, float] | Sequence[str | float] | None = None,
    progress: Callable[[int, int], None] | None = None,
    comfort: bool = True,
    standard: str = "EN 12299",
    parameter_set: str | None = None,
) -> xr.Dataset:
    """Carbody acceleration PSDs over speed × location × direction × frequency.

    Parameters
    ----------
    vehicle : a Vehicle, or a shipped name / path for :func:`rideq.load_vehicle`
    track : a TrackSpectrum, or a shipped name / path for :func:`rideq.load_track`
    speed_kmh : speeds [km/h], strictly increasing (default 100:300:10)
    frequency : increasing frequency grid [Hz] (default 0.05:0.05:80)
    speed : speeds [m/s], instead of ``speed_kmh``
    locations : carbody points: names and/or positions x, (x, y) or (x, y, z)
        [m] (see :meth:`Vehicle.resolve_locations`); default ``front``, ``centre``, ``rear``
    progress : optional callback ``progress(done, total)`` after each speed
    comfort : add the comfort variables (:func:`add_comfort`)
    standard, parameter_set : standard for the weightings and N_MV (``"EN 12299"``
        by default; see :mod:`rideq.comfort`)

    Returns
    -------
    xarray.Dataset
        ``psd`` (speed, location, direction, frequency) one-sided acceleration
        PSD [m2 s-4 Hz-1]; ``rms`` (speed, location, direction) r.m.s.
        acceleration over the grid (trapezoidal) [m s-2]; ``stable``,
        ``accurate``, ``error_bound``, ``min_damping_ratio`` and
        ``min_damping_frequency`` (speed); with ``comfort``: ``weighted_rms``,
        ``wz``, ``third_octave_rms``, ``n_mv`` and ``n_mv_stationary`` (see
        :func:`add_comfort`).  Speeds where the vehicle is linearly unstable get
        ``stable = False``, speeds whose solve fails its accuracy check or that
        have an undamped mode ``accurate = False``: both have NaN results, never
        a finite wrong number.  The index ``speed`` is in m/s; ``speed_kmh`` is
        indexed too, so ``ds.sel(speed_kmh=300)`` selects by km/h.

    Notes
    -----
    Irregularity types are uncorrelated and each fully coherent between the
    wheels, with exact delays (see :mod:`rideq.response`).  Types the vehicle
    has but the track lacks are skipped and listed in ``attrs``.
    """
    veh = load_vehicle(vehicle) if not isinstance(vehicle, Vehicle) else vehicle
    trk = load_track(track) if not isinstance(track, TrackSpectrum) else track
    v = _speeds(speed_kmh, speed)
    try:
        f = validate_frequency(default_frequency() if frequency is None else frequency)
    except ValueError as exc:
        raise InputError(f"frequency: {exc}") from None
    locs = veh.resolve_locations(locations)
    dirs = veh.directions
    model = veh.output_model(locs)
    body = veh.family.carbody
    floor_names = [f"{body}.{loc}.{d}" for loc in locs for d in dirs]
    lin0 = model.assemble(float(v[0]))
    extra_names = [n for n in lin0.output_names if n not in floor_names]
    order = [lin0.output_index(n) for n in floor_names + extra_names]
    check_memory(v.size, len(order), f.size)
    rows = lin0.outputs[order]
    g = np.empty((v.size, len(order), f.size))
    stable = np.zeros(v.size, dtype=bool)
    accurate = np.zeros(v.size, dtype=bool)
    bound = np.full(v.size, np.nan)  # the error bound of each speed's solve
    zeta = np.full(v.size, np.nan)
    f_zeta = np.full(v.size, np.nan)
    undamped: dict[float, list[float]] = {}
    undamped_at = np.zeros(v.size, dtype=bool)
    unresolved: dict[float, list[float]] = {}
    missing = {k for k in lin0.kinds if k not in trk.types}
    kinds_used: list[str] = []
    t0 = time.perf_counter()
    for i, vi in enumerate(v):
        lin = lin0 if i == 0 else model.assemble(float(vi))
        r = track_response(lin, trk, f, rows=rows, out=g[i])
        stable[i], bound[i] = r.stable, r.error_bound
        zeta[i], f_zeta[i] = least_damped(r.eigenvalues)
        accurate[i] = r.accurate
        for fu in undamped_modes(r.eigenvalues, f[0], f[-1]) if stable[i] else ():
            undamped.setdefault(round(fu, 3), []).append(float(vi * 3.6))
            undamped_at[i], accurate[i] = True, False
        for fu in unresolved_modes(r.eigenvalues, f) if stable[i] and accurate[i] else ():
            unresolved.setdefault(round(fu, 3), []).append(float(vi * 3.6))
        if not (stable[i] and accurate[i]):
            g[i] = np.nan
        kinds_used += [k for k in r.kinds if k not in kinds_used]
        if progress is not None:
            progress(i + 1, v.size)
    _warn_flags(veh.name, v, stable, accurate, bound, undamped, undamped_at)
    if unresolved:
        warnings.warn(
            f"{veh.name}: lightly damped mode(s) at "
            + ", ".join(f"{k:g} Hz" for k in sorted(unresolved))
            + " are narrower (2 zeta f) than the line spacing: the PSD peak falls between "
            "lines and the r.m.s. depends on the grid; use a smaller df",
            RuntimeWarning,
            stacklevel=2,
        )
    psd = g[:, : len(floor_names)].reshape(v.size, len(locs), len(dirs), f.size)
    extra = g[:, len(floor_names) :]
    ds = xr.Dataset(
        {
            "psd": _var("psd", ("speed", "location", "direction", "frequency"), psd),
            "rms": _var("rms", ("speed", "location", "direction"), _rms(psd, f)),
            "stable": _var("stable", ("speed",), stable),
            "accurate": _var(
                "accurate", ("speed",), accurate, error_bound_limit=FORWARD_ERROR_LIMIT
            ),
            "error_bound": _var("error_bound", ("speed",), bound),
            "min_damping_ratio": _var("min_damping_ratio", ("speed",), zeta),
            "min_damping_frequency": _var("min_damping_frequency", ("speed",), f_zeta),
        },
        coords={
            "speed": _var("speed", "speed", v),
            "speed_kmh": _var("speed_kmh", "speed", v * 3.6),
            "location": _var("location", "location", list(locs)),
            "location_x": _var("location_x", "location", np.array([p[0] for p in locs.values()])),
            "location_y": _var("location_y", "location", np.array([p[1] for p in locs.values()])),
            "location_z": _var("location_z", "location", np.array([p[2] for p in locs.values()])),
            "direction": _var("direction", "direction", list(dirs)),
            "frequency": _var("frequency", "frequency", f),
        },
        attrs={
            "Conventions": CONVENTIONS,
            "title": f"rideq sweep: {veh.name} on {trk.name}",
            "vehicle": veh.name,
            "vehicle_family": veh.family.name,
            "vehicle_changes": repr(veh.changes) if veh.changes else "",
            "track": trk.name,
            "track_source": getattr(trk, "source", ""),
            "irregularities": ", ".join(kinds_used),
            "irregularities_missing_in_track": ", ".join(sorted(missing)),
            "conventions": (
                "SI units; one-sided PSDs per Hz; x along the carbody from its centre, + forward; "
                "y left, z up; wheelset 1 leads"
            ),
            "rideq_version": __version__,
            "undamped_modes_hz": ", ".join(f"{k:g}" for k in sorted(undamped)),
            "unresolved_modes_hz": ", ".join(f"{k:g}" for k in sorted(unresolved)),
            "inaccurate_speeds_kmh": ", ".join(f"{x:g}" for x in np.round(v[~accurate] * 3.6, 3)),
            "history": f"rideq {__version__} sweep, {time.strftime('%Y-%m-%dT%H:%M:%S')}, "
            f"{time.perf_counter() - t0:.3f} s",
            **definition_attrs(veh, trk),  # self-contained: what was computed, not its name
        },
    )
    ds = index_speed_kmh(ds)
    if comfort:
        ds = add_comfort(ds, standard=standard, parameter_set=parameter_set)
    if extra_names:
        ds["attachment_psd"] = _var("attachment_psd", ("speed", "point", "frequency"), extra)
        ds["attachment_rms"] = _var("attachment_rms", ("speed", "point"), _rms(extra, f))
        ds = ds.assign_coords(point=_var("point", "point", extra_names))
        ds.attrs["attachments"] = "; ".join(
            f"{type(a).__name__}({a.name}: {a.describe()})" for a in veh.attachments
        )
    return ds


def index_speed_kmh(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with its ``speed_kmh`` coordinate indexed, so ``ds.sel(speed_kmh=300)`` works.

    The ``speed`` index stays in m/s (SI inside).  netCDF does not store indexes:
    apply this again to a sweep read back with ``xarray.open_dataset``.
    """
    if "speed_kmh" in ds.coords and "speed_kmh" not in ds.indexes:
        ds = ds.set_xindex("speed_kmh")
    return ds


def _rms(psd: np.ndarray, f: np.ndarray) -> np.ndarray:
    """r.m.s. over the grid by the trapezoidal rule, NaN where the PSD is NaN. [√(PSD·Hz)]"""
    return np.sqrt(np.trapezoid(psd, f, axis=-1))


def _warn_flags(name, v, stable, accurate, residual, undamped, undamped_at) -> None:
    """One RuntimeWarning per kind of flagged speed (the Dataset carries the flags)."""
    unstable = ~stable & accurate
    if unstable.any():
        bad = ", ".join(f"{x:g}" for x in np.round(v[unstable] * 3.6, 3))
        warnings.warn(
            f"{name}: linearly unstable at {bad} km/h; those speeds are NaN with stable=False",
            RuntimeWarning,
            stacklevel=3,
        )
    undecided = ~stable & ~accurate
    if undecided.any():
        bad = ", ".join(f"{x:g}" for x in np.round(v[undecided] * 3.6, 3))
        warnings.warn(
            f"{name}: stability undecidable at {bad} km/h (eigenvalues with Re > 0 lie within "
            "their numerical error: extreme parameters?); those speeds are NaN with "
            "stable=False, accurate=False",
            RuntimeWarning,
            stacklevel=3,
        )
    if undamped:
        fs_ = ", ".join(f"{k:g} Hz" for k in sorted(undamped))
        warnings.warn(
            f"{name}: undamped mode(s) at {fs_} (damping ratio < {UNDAMPED_ZETA:g}): the PSD "
            "there is unbounded and its value depends on the frequency grid; those speeds are "
            "NaN with accurate=False",
            RuntimeWarning,
            stacklevel=3,
        )
    bad = stable & ~accurate & ~undamped_at
    if bad.any():
        kmh = ", ".join(f"{x:g}" for x in np.round(v[bad] * 3.6, 3))
        warnings.warn(
            f"{name}: the solve failed its accuracy check at {kmh} km/h (PSD error bound up "
            f"to {np.nanmax(residual[bad]):.1e} > {FORWARD_ERROR_LIMIT:g}: extreme parameters?); "
            "those speeds are NaN with accurate=False",
            RuntimeWarning,
            stacklevel=3,
        )


_WORK_COPIES = 8
"""Arrays of the result's size alive at once: the PSDs and the comfort indices'
working copies (weighted PSDs, cumulative integrals); the engine itself works in
blocks of lines and adds only a bounded amount."""


def check_memory(n_speeds: int, n_outputs: int, n_lines: int) -> None:
    """Refuse a sweep whose arrays would not fit in memory (InputError naming the size).

    Estimated before anything is allocated: (speeds × outputs × lines) float64
    times :data:`_WORK_COPIES`, against :func:`memory_limit`.
    """
    need = 8.0 * n_speeds * n_outputs * n_lines * _WORK_COPIES
    limit = memory_limit()
    if need > limit:
        raise InputError(
            f"the sweep would need about {need / 2**30:,.1f} GiB ({n_speeds} speeds x "
            f"{n_outputs} outputs x {n_lines:,} lines) but {limit / 2**30:.1f} GiB is "
            "available: use fewer speeds (--speeds), a larger df (--df) or a smaller fmax (--fmax)"
        )


def memory_limit() -> float:
    """Bytes a sweep may allocate: half of ``MemAvailable`` (4 GiB if unknown)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return 0.5 * 1024 * float(line.split()[1])
    except OSError:
        pass
    return 4.0 * 2**30


_FREQUENCY_WEIGHTING = {"z": "Wb", "y": "Wd", "x": "Wd"}
_SPERLING_DIRECTION = {"z": "vertical", "y": "lateral"}


def add_comfort(
    ds: xr.Dataset, standard: str = "EN 12299", parameter_set: str | None = None
) -> xr.Dataset:
    """Add the comfort variables to a sweep Dataset.

    ``weighted_rms`` (Wb for z, Wd for y; ``standard``), ``wz`` (Sperling,
    vertical for z, lateral for y), ``third_octave_rms`` (ISO 2631 one-third-
    octave band r.m.s., dimension ``band``), ``n_mv`` (EN 12299 N_MV on the
    floor from the P95 of 5-s r.m.s. values, estimated from the stationary PSD
    by the χ² method of :func:`rideq.comfort.n_mv`; directions the model lacks
    count as 0 and are listed in its attrs) and ``n_mv_stationary`` (the same
    index from the stationary weighted r.m.s.).  Unstable or inaccurate speeds
    stay NaN.
    """
    from . import comfort as rc
    from .comfort.labels import n_mv_label

    f = ds.frequency.values
    psd = ds.psd.values
    ok = np.asarray(ds.stable.values, dtype=bool)
    if "accurate" in ds:
        ok = ok & np.asarray(ds.accurate.values, dtype=bool)
    dirs = [str(d) for d in ds.direction.values]
    shape = psd.shape[:3]
    wrms = np.full(shape, np.nan)
    wz = np.full(shape, np.nan)
    bands = rc.third_octave_rms(f, np.zeros_like(f))
    third = np.full(shape + (len(bands.nominal),), np.nan)
    nmv = np.full(shape[:2], np.nan)
    nmv_st = np.full(shape[:2], np.nan)
    attrs_w: dict = {}
    attrs_n: dict = {}
    if ok.any():
        good = psd[ok]
        for j, d in enumerate(dirs):
            w = rc.weighted_rms(
                f,
                good[:, :, j, :],
                _FREQUENCY_WEIGHTING[d],
                standard=standard,
                parameter_set=parameter_set if d == "z" else None,
            )
            wrms[ok, :, j] = np.asarray(w)
            attrs_w[d] = dict(w.attrs)
            wz[ok, :, j] = np.asarray(
                rc.sperling_wz(f, good[:, :, j, :], direction=_SPERLING_DIRECTION.get(d, "lateral"))
            )
            third[ok, :, j, :] = rc.third_octave_rms(f, good[:, :, j, :]).values
        kw = {f"psd_{d}": good[:, :, j, :] for j, d in enumerate(dirs)}
        r = rc.n_mv(f, parameter_set=parameter_set, **kw)  # an EN 12299 index by definition
        nmv[ok] = np.asarray(r.value)
        nmv_st[ok] = np.asarray(r.stationary)
        attrs_n = {k: v for k, v in r.attrs.items() if isinstance(v, str | int | float)}
    z = attrs_w.get("z", {})
    out = ds.assign(
        weighted_rms=(
            ("speed", "location", "direction"),
            wrms,
            {
                **VARIABLES["weighted_rms"],
                "standard": z.get("standard", standard),
                "edition": z.get("edition", ""),
                "parameter_set_z": z.get("parameter_set", ""),
                "weighting_confidence_z": z.get("weighting_confidence", ""),
            },
        ),
        wz=(
            ("speed", "location", "direction"),
            wz,
            VARIABLES["wz"],
        ),
        third_octave_rms=(
            ("speed", "location", "direction", "band"),
            third,
            VARIABLES["third_octave_rms"],
        ),
        n_mv=(
            ("speed", "location"),
            nmv,
            {
                **attrs_n,
                **VARIABLES["n_mv"],
                # the axes used: "EN 12299 N_MV (z only)" for a vertical model
                "long_name": f"{n_mv_label(attrs_n, standard=True)} (floor), P95 basis",
            },
        ),
        n_mv_stationary=(
            ("speed", "location"),
            nmv_st,
            VARIABLES["n_mv_stationary"],
        ),
    )
    out = out.assign_coords(
        band=_var("band", "band", bands.nominal),
        band_exact=_var("band_exact", "band", bands.exact),
        band_coverage=_var("band_coverage", "band", bands.coverage),
    )
    out.attrs["comfort_standard"] = z.get("edition", standard)
    return out
