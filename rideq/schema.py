"""The one schema of every Dataset rideq writes: variables, units, long names, CF attributes.

Each Dataset kind has a table here, name → attributes (CF-1.10: ``units`` in UDUNITS
syntax, ``long_name``, ``standard_name`` where CF has one; rideq adds
``psd_convention`` and method notes).  Writers take their attributes from it with
:func:`variable` (or :func:`attrs`), so that a variable means the same in a sweep,
a study of sweeps and a measured-record evaluation, and a new variable is declared
once.  Tables: :data:`SWEEP` (:func:`rideq.sweep` and the parameter studies that
stack sweeps, :mod:`rideq.analysis.study`), :data:`SERIES` (a measured record's
comfort, :meth:`rideq.comfort.SeriesComfort.to_dataset`), :data:`STUDY` (the study's
own coordinates), :data:`SIMULATION` (a time-domain record,
:meth:`rideq.simulate.Simulation.to_dataset`).

This module imports nothing from rideq: every layer may use it.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = [
    "CONVENTIONS",
    "SWEEP",
    "SERIES",
    "STUDY",
    "SIMULATION",
    "TABLES",
    "attrs",
    "variable",
    "index_speed_kmh",
    "location_points",
]

CONVENTIONS = "CF-1.10"
"""The ``Conventions`` attribute of the Datasets rideq writes."""

SWEEP: dict[str, dict[str, str]] = {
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
    "excited": {
        "long_name": "the track has content on the frequency band at this speed",
        "flag_meaning": "False: no input on the band (the declared wavelength range of the "
        "spectrum maps outside the grid); the response there is NaN, not a comfort result",
    },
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
        "long_name": "frequency-weighted r.m.s. acceleration (floor weighting per direction)",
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
"""Sweep Dataset (:func:`rideq.sweep`), by variable name."""

SERIES: dict[str, dict[str, str]] = {
    "block_start_s": {"units": "s", "long_name": "start of the 5-s block"},
    "time_cc": {"units": "s", "long_name": "end of the running r.m.s. window"},
    "band": {"units": "Hz", "long_name": "one-third-octave nominal centre"},
    "band_exact_hz": {"units": "Hz", "long_name": "exact base-10 band centre"},
    "rms": {"units": "m s-2", "long_name": "r.m.s. acceleration (mean removed)"},
    "weighted_rms": {"units": "m s-2", "long_name": "frequency-weighted r.m.s."},
    "p50": {"units": "m s-2", "long_name": "P50 of 5-s weighted r.m.s."},
    "p95": {"units": "m s-2", "long_name": "P95 of 5-s weighted r.m.s."},
    "block_rms": {"units": "m s-2", "long_name": "5-s weighted r.m.s."},
    "cc": {"units": "m s-2", "long_name": "continuous comfort Cc(t), 5-s running weighted r.m.s."},
    "wz": {
        "units": "1",
        "long_name": "Sperling ride index Wz",
        "method": "spectral from the record periodogram",
    },
    "third_octave_rms": {
        "units": "m s-2",
        "long_name": "one-third-octave band r.m.s. (unweighted)",
    },
    "band_coverage": {
        "units": "1",
        "long_name": "fraction of band inside the record's frequency range",
    },
    "vibration_total_value": {
        "units": "m s-2",
        "long_name": "ISO 2631-1 vibration total value, k = 1",
    },
    "zone_start_s": {"units": "s", "long_name": "start of the 5-min evaluation zone"},
    "n_mv": {
        "units": "1",
        "long_name": "EN 12299 mean comfort N_MV (floor)",
        "n_mv_basis": "P95 of measured 5-s r.m.s. per 5-min zone",
    },
    "n_mv_stationary": {
        "units": "1",
        "long_name": "N_MV from whole-record weighted r.m.s.",
        "n_mv_basis": "stationary r.m.s.",
    },
}
"""Comfort of a measured record (:meth:`rideq.comfort.SeriesComfort.to_dataset`)."""

STUDY: dict[str, dict[str, str]] = {
    "variant": {"long_name": "variant number (row of the study design)"},
}
"""The parameter study's own coordinates (its variables are :data:`SWEEP`'s; the varied
parameters take their unit and description from the vehicle family's declaration)."""

SIMULATION: dict[str, dict[str, str]] = {
    "acceleration": {"units": "m s-2", "long_name": "simulated acceleration"},
    "velocity": {"units": "m s-1", "long_name": "simulated velocity"},
    "displacement": {"units": "m", "long_name": "simulated displacement"},
    "output": {"long_name": "output of the linear system (body.dof or attachment)"},
    "time": {"units": "s", "long_name": "time after settling", "standard_name": "time"},
}
"""A time-domain record (:meth:`rideq.simulate.Simulation.to_dataset`)."""

TABLES: dict[str, Mapping[str, Mapping[str, str]]] = {
    "sweep": SWEEP,
    "series": SERIES,
    "study": STUDY,
    "simulation": SIMULATION,
}
"""Every table, by Dataset kind."""


def index_speed_kmh(ds):
    """``ds`` (an xarray Dataset) with its ``speed_kmh`` coordinate indexed, so
    ``ds.sel(speed_kmh=300)`` works.

    The ``speed`` index stays in m/s (SI inside).  netCDF does not store indexes:
    apply this again to a sweep read back with ``xarray.open_dataset``.
    """
    if "speed_kmh" in ds.coords and "speed_kmh" not in ds.indexes:
        ds = ds.set_xindex("speed_kmh")
    return ds


def location_points(ds) -> dict[str, tuple[float, float, float]]:
    """The carbody point (x, y, z) [m] of every ``location`` of a sweep Dataset."""
    return {
        str(n): (float(x), float(y), float(z))
        for n, x, y, z in zip(
            ds.location.values,
            ds.location_x.values,
            ds.location_y.values,
            ds.location_z.values,
            strict=True,
        )
    }


def attrs(name: str, table: Mapping[str, Mapping[str, str]] = SWEEP, **extra) -> dict:
    """The attributes of variable ``name`` in ``table`` (a copy), updated with ``extra``."""
    return {**table[name], **extra}


def variable(name: str, dims, data, table: Mapping[str, Mapping[str, str]] = SWEEP, **extra):
    """``(dims, data, attrs)`` of a Dataset variable, its attributes from ``table``."""
    return (dims, data, attrs(name, table, **extra))
