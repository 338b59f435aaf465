"""Speed sweeps: the vehicle × track response as an xarray Dataset.

``sweep(vehicle, track, speed_kmh, frequency)`` validates its arguments, runs the
one-speed kernel (:func:`rideq.excitation.track_response`) at every speed and
returns a Dataset with dimensions ``speed`` [m/s] (with coordinate
``speed_kmh``), ``location``, ``direction``, ``frequency`` [Hz]; variables
``psd``, ``rms``, ``stable``, ``accurate``, ``excited`` (metadata:
:data:`rideq.schema.SWEEP`).  Validate → loop over speeds → Dataset: the
engine (:mod:`rideq.excitation`, :mod:`rideq.response`), the mode diagnostics
(:mod:`rideq.model.modes`), the weightings (:func:`rideq.comfort.floor_weighting`)
and the schema (:mod:`rideq.schema`) live elsewhere; other modules take only
:func:`sweep` from here.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__
from . import _validate as V
from ._stored import definition_attrs
from ._validate import memory_limit
from .errors import InputError
from .excitation import has_input, input_psds, track_response
from .model.modes import UNDAMPED_ZETA, least_damped, undamped_in_band, unresolved_modes
from .response import FORWARD_ERROR_LIMIT
from .schema import CONVENTIONS, SWEEP, index_speed_kmh, variable
from .track import TrackSpectrum, load_track
from .vehicles import Vehicle, load_vehicle

__all__ = ["sweep"]


def _speeds(speed_kmh, speed) -> np.ndarray:
    """Speeds [m/s] from ``speed_kmh`` or ``speed`` (:func:`rideq._validate.speeds`)."""
    if speed_kmh is not None and speed is not None:
        raise InputError("give speed_kmh or speed (m/s), not both")
    if speed is not None:
        return V.speeds(speed, "speed", unit="m/s")
    if speed_kmh is None:
        return V.default_speeds_kmh() / 3.6
    return V.speeds(speed_kmh, "speed_kmh") / 3.6


def _var(name: str, dims, data, **extra) -> tuple:
    return variable(name, dims, data, SWEEP, **extra)


@dataclass
class _Run:
    """What the loop over speeds produces (arrays over speed; mode lists by frequency)."""

    g: np.ndarray
    stable: np.ndarray
    accurate: np.ndarray
    excited: np.ndarray
    error_bound: np.ndarray
    zeta: np.ndarray
    f_zeta: np.ndarray
    undamped_at: np.ndarray
    undamped: dict = field(default_factory=dict)
    unresolved: dict = field(default_factory=dict)
    kinds: list = field(default_factory=list)

    @classmethod
    def empty(cls, shape) -> _Run:
        n = shape[0]
        nan = np.full(n, np.nan)
        no = np.zeros(n, dtype=bool)
        return cls(np.empty(shape), no.copy(), no.copy(), no.copy(), nan.copy(), nan.copy(),
                   nan.copy(), no.copy())  # fmt: skip


def _run_speeds(model, lin0, trk, v, f, rows, progress) -> _Run:
    """The loop over speeds: the kernel, then the diagnostics of each speed."""
    run = _Run.empty((v.size, rows.shape[0], f.size))
    for i, vi in enumerate(v):
        lin = lin0 if i == 0 else model.assemble(float(vi))
        S = input_psds(lin, trk, f)
        r = track_response(lin, trk, f, rows=rows, out=run.g[i], inputs=S)
        run.stable[i], run.error_bound[i], run.accurate[i] = r.stable, r.error_bound, r.accurate
        run.excited[i] = has_input(lin, trk, f, S)
        run.zeta[i], run.f_zeta[i] = least_damped(r.eigenvalues)
        for fu in undamped_in_band(r.eigenvalues, f[0], f[-1]) if r.stable else ():
            run.undamped.setdefault(round(fu, 3), []).append(float(vi * 3.6))
            run.undamped_at[i], run.accurate[i] = True, False
        if run.stable[i] and run.accurate[i]:
            for fu in unresolved_modes(r.eigenvalues, f):
                run.unresolved.setdefault(round(fu, 3), []).append(float(vi * 3.6))
        if not (run.stable[i] and run.accurate[i] and run.excited[i]):
            run.g[i] = np.nan
        run.kinds += [k for k in r.kinds if k not in run.kinds]
        if progress is not None:
            progress(i + 1, v.size)
    return run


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
    speed_kmh : speeds [km/h], strictly increasing, at most
        :data:`rideq._validate.MAX_SPEEDS` (default 100:300:10); a list, an array
        (0-d: one speed) or a DataArray, of real numbers (not booleans or strings)
    frequency : increasing frequency grid [Hz] of real numbers, at least two lines and at
        most :data:`rideq._validate.MAX_LINES` (default 0.05:0.05:80)
    speed : speeds [m/s], instead of ``speed_kmh``
    locations : carbody points: names and/or positions x, (x, y) or (x, y, z)
        [m] (see :meth:`Vehicle.resolve_locations`); default ``front``, ``centre``, ``rear``
    progress : optional callback ``progress(done, total)`` after each speed
    comfort : add the comfort variables (:func:`add_comfort`)
    standard, parameter_set : standard for the weightings (``"EN 12299"`` by
        default, ``"ISO 2631-4"``, ``"ISO 2631-1"``: :func:`rideq.comfort.floor_weighting`)
        and the parameter set of the vertical weighting; N_MV is EN 12299's

    Returns
    -------
    xarray.Dataset
        ``psd`` (speed, location, direction, frequency) one-sided acceleration
        PSD [m2 s-4 Hz-1]; ``rms`` (speed, location, direction) r.m.s.
        acceleration over the grid (trapezoidal) [m s-2]; ``stable``,
        ``accurate``, ``excited``, ``error_bound``, ``min_damping_ratio`` and
        ``min_damping_frequency`` (speed); with ``comfort``: ``weighted_rms``,
        ``wz``, ``third_octave_rms``, ``n_mv`` and ``n_mv_stationary`` (see
        :func:`add_comfort`).  Speeds where the vehicle is linearly unstable get
        ``stable = False``, speeds whose solve fails its accuracy check or that
        have an undamped mode ``accurate = False``, speeds where the track has
        no content on the band ``excited = False``: all have NaN results, never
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
    f = V.frequency_grid(V.default_frequency() if frequency is None else frequency, bounded=True)
    locs = veh.resolve_locations(locations)
    model = veh.output_model(locs)
    floor_names = [f"{veh.family.carbody}.{loc}.{d}" for loc in locs for d in veh.directions]
    lin0 = model.assemble(float(v[0]))
    extra_names = [n for n in lin0.output_names if n not in floor_names]
    order = [lin0.output_index(n) for n in floor_names + extra_names]
    check_memory(v.size, len(order), f.size)
    t0 = time.perf_counter()
    run = _run_speeds(model, lin0, trk, v, f, lin0.outputs[order], progress)
    _warn_flags(veh.name, v, run)
    ds = _dataset(veh, trk, v, f, locs, run, len(floor_names))
    ds.attrs["irregularities_missing_in_track"] = ", ".join(
        sorted(k for k in lin0.kinds if k not in trk.types)
    )
    ds.attrs["history"] = (
        f"rideq {__version__} sweep, {time.strftime('%Y-%m-%dT%H:%M:%S')}, "
        f"{time.perf_counter() - t0:.3f} s"
    )
    ds.attrs.update(definition_attrs(veh, trk))  # self-contained: what was computed
    ds = index_speed_kmh(ds)
    if comfort:
        ds = add_comfort(ds, standard=standard, parameter_set=parameter_set)
    if extra_names:
        extra = run.g[:, len(floor_names) :]
        ds["attachment_psd"] = _var("attachment_psd", ("speed", "point", "frequency"), extra)
        ds["attachment_rms"] = _var("attachment_rms", ("speed", "point"), _rms(extra, f))
        ds = ds.assign_coords(point=_var("point", "point", extra_names))
        ds.attrs["attachments"] = "; ".join(
            f"{type(a).__name__}({a.name}: {a.describe()})" for a in veh.attachments
        )
    return ds


def _kmh_list(values) -> str:
    return ", ".join(f"{x:g}" for x in np.round(np.asarray(values, dtype=float), 3))


def _dataset(veh, trk, v, f, locs, run: _Run, n_floor: int) -> xr.Dataset:
    """The sweep Dataset of the floor outputs (attributes from :data:`rideq.schema.SWEEP`)."""
    dirs = veh.directions
    psd = run.g[:, :n_floor].reshape(v.size, len(locs), len(dirs), f.size)
    pos = np.array(list(locs.values()), dtype=float).reshape(len(locs), 3)
    s = ("speed",)
    return xr.Dataset(
        {
            "psd": _var("psd", ("speed", "location", "direction", "frequency"), psd),
            "rms": _var("rms", ("speed", "location", "direction"), _rms(psd, f)),
            "stable": _var("stable", s, run.stable),
            "accurate": _var("accurate", s, run.accurate, error_bound_limit=FORWARD_ERROR_LIMIT),
            "excited": _var("excited", s, run.excited),
            "error_bound": _var("error_bound", s, run.error_bound),
            "min_damping_ratio": _var("min_damping_ratio", s, run.zeta),
            "min_damping_frequency": _var("min_damping_frequency", s, run.f_zeta),
        },
        coords={
            "speed": _var("speed", "speed", v),
            "speed_kmh": _var("speed_kmh", "speed", v * 3.6),
            "location": _var("location", "location", list(locs)),
            "location_x": _var("location_x", "location", pos[:, 0]),
            "location_y": _var("location_y", "location", pos[:, 1]),
            "location_z": _var("location_z", "location", pos[:, 2]),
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
            "irregularities": ", ".join(run.kinds),
            "conventions": (
                "SI units; one-sided PSDs per Hz; x along the carbody from its centre, + forward; "
                "y left, z up; wheelset 1 leads"
            ),
            "rideq_version": __version__,
            "undamped_modes_hz": ", ".join(f"{k:g}" for k in sorted(run.undamped)),
            "unresolved_modes_hz": ", ".join(f"{k:g}" for k in sorted(run.unresolved)),
            "inaccurate_speeds_kmh": _kmh_list(v[~run.accurate] * 3.6),
            "unexcited_speeds_kmh": _kmh_list(v[~run.excited] * 3.6),
        },
    )


def _rms(psd: np.ndarray, f: np.ndarray) -> np.ndarray:
    """r.m.s. over the grid by the trapezoidal rule, NaN where the PSD is NaN. [√(PSD·Hz)]"""
    return np.sqrt(np.trapezoid(psd, f, axis=-1))


def _warn_flags(name, v, run: _Run) -> None:
    """One RuntimeWarning per kind of flagged speed (the Dataset carries the flags)."""
    stable, accurate, bound = run.stable, run.accurate, run.error_bound
    undamped, undamped_at = run.undamped, run.undamped_at
    if run.unresolved:
        warnings.warn(
            f"{name}: lightly damped mode(s) at "
            + ", ".join(f"{k:g} Hz" for k in sorted(run.unresolved))
            + " are narrower (2 zeta f) than the line spacing: the PSD peak falls between "
            "lines and the r.m.s. depends on the grid; use a smaller df",
            RuntimeWarning,
            stacklevel=3,
        )
    quiet = stable & accurate & ~run.excited
    if quiet.any():
        warnings.warn(
            f"{name}: no track input on the frequency band at {_kmh_list(v[quiet] * 3.6)} km/h "
            "(the spectrum's wavelength range maps outside the grid there); those speeds are "
            "NaN with excited=False: a zero response there is not a comfort result",
            RuntimeWarning,
            stacklevel=3,
        )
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
            f"to {np.nanmax(bound[bad]):.1e} > {FORWARD_ERROR_LIMIT:g}: extreme parameters?); "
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


_SPERLING_DIRECTION = {"z": "vertical", "y": "lateral"}


def _evaluated(ds: xr.Dataset) -> np.ndarray:
    """Speeds with a result: stable, accurate and excited (bool per speed)."""
    ok = np.asarray(ds.stable.values, dtype=bool)
    for flag in ("accurate", "excited"):
        if flag in ds:
            ok = ok & np.asarray(ds[flag].values, dtype=bool)
    return ok


def add_comfort(
    ds: xr.Dataset, standard: str = "EN 12299", parameter_set: str | None = None
) -> xr.Dataset:
    """Add the comfort variables to a sweep Dataset.

    ``weighted_rms`` (the floor weighting of each direction under ``standard``,
    :func:`rideq.comfort.floor_weighting`: Wb or Wk for z, Wd for x and y), ``wz`` (Sperling,
    vertical for z, lateral for y), ``third_octave_rms`` (ISO 2631 one-third-
    octave band r.m.s., dimension ``band``), ``n_mv`` (EN 12299 N_MV on the
    floor from the P95 of 5-s r.m.s. values, estimated from the stationary PSD
    by the χ² method of :func:`rideq.comfort.n_mv`; directions the model lacks
    count as 0 and are listed in its attrs) and ``n_mv_stationary`` (the same
    index from the stationary weighted r.m.s.).  Unstable, inaccurate or
    unexcited speeds stay NaN.
    """
    from . import comfort as rc
    from .comfort.labels import n_mv_label

    f = ds.frequency.values
    psd = ds.psd.values
    ok = _evaluated(ds)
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
                rc.floor_weighting(d, standard),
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
                **SWEEP["weighted_rms"],
                "weighting": ",".join(f"{d}:{rc.floor_weighting(d, standard)}" for d in dirs),
                "standard": z.get("standard", standard),
                "edition": z.get("edition", ""),
                "parameter_set_z": z.get("parameter_set", ""),
                "weighting_confidence_z": z.get("weighting_confidence", ""),
            },
        ),
        wz=(
            ("speed", "location", "direction"),
            wz,
            SWEEP["wz"],
        ),
        third_octave_rms=(
            ("speed", "location", "direction", "band"),
            third,
            SWEEP["third_octave_rms"],
        ),
        n_mv=(
            ("speed", "location"),
            nmv,
            {
                **attrs_n,
                **SWEEP["n_mv"],
                # the axes used: "EN 12299 N_MV (z only)" for a vertical model
                "long_name": f"{n_mv_label(attrs_n, standard=True)} (floor), P95 basis",
            },
        ),
        n_mv_stationary=(
            ("speed", "location"),
            nmv_st,
            SWEEP["n_mv_stationary"],
        ),
    )
    out = out.assign_coords(
        band=_var("band", "band", bands.nominal),
        band_exact=_var("band_exact", "band", bands.exact),
        band_coverage=_var("band_coverage", "band", bands.coverage),
    )
    out.attrs["comfort_standard"] = z.get("edition", standard)
    return out
