"""The library behind ``rideq report`` and ``rideq sweep --report``: open a saved sweep,
write its HTML report.

The command itself is :mod:`rideq.commands.report`; ``rideq sweep --report
sweep.html`` calls :func:`write_sweep_report` on the Dataset it has just computed.
User errors raise :class:`rideq.errors.InputError` (one line on stderr, exit 2); the HTML is
written through the output layer (:mod:`rideq._fileio`), so a failed run leaves
no partial file.

The report is rebuilt from the vehicle and track definitions stored in the
sweep (:mod:`rideq._stored`), never from their names: a modified vehicle file
that keeps a shipped name is reported with its own parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .._fileio import input_path
from ..errors import InputError

if TYPE_CHECKING:
    import xarray as xr

    from ..vehicles import Vehicle

__all__ = ["write_sweep_report", "open_sweep", "parse_speed_list"]


def parse_speed_list(text: str | None) -> list[float] | None:
    """Parse ``"100,200,300"`` [km/h] into a list (None for None or empty text)."""
    if not text:
        return None
    try:
        vals = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise InputError(f"--psd-speeds {text!r}: expected a comma list of km/h") from None
    if not vals:
        raise InputError(f"--psd-speeds {text!r}: speeds must be positive km/h")
    from .._validate import speeds

    return speeds(vals, f"--psd-speeds {text!r}: speeds", increasing=False).tolist()


def open_sweep(path: str | Path) -> xr.Dataset:
    """Read a sweep Dataset written by ``rideq sweep --out`` (netCDF), validated.

    A sweep file is an input like any other and may be foreign or tampered with: the
    sizes it declares are checked before anything is read into memory (a 9 KB file may
    declare an 8.9 GiB array), then its variables against the sweep schema (dimensions,
    types: ``stable`` must be boolean, not text), its speeds and frequencies (finite,
    positive, increasing) and its text attributes (strings without NUL bytes).

    Raises
    ------
    InputError
        Missing or unreadable file, or a Dataset that is not a valid rideq sweep.
    """
    import xarray as xr

    p = input_path(path, "sweep file")
    if not p.is_file():
        raise InputError(f"sweep file not found: {path}")
    try:
        with xr.open_dataset(p) as lazy:
            _check_declared_size(lazy, path)
            ds = lazy.load()
    except InputError:
        raise
    except (OSError, ValueError, RuntimeError, KeyError, TypeError, IndexError) as exc:
        raise InputError(f"{path}: cannot read the sweep as netCDF: {exc}") from None
    validate_sweep(ds, path)
    ds["stable"] = ds.stable.astype(bool)
    return ds


def _check_declared_size(ds: xr.Dataset, path) -> None:
    from .._validate import memory_limit

    need = sum(float(v.size) * v.dtype.itemsize for v in ds.variables.values())
    limit = memory_limit() / 4
    if need > limit:
        raise InputError(
            f"{path}: the file declares {need / 2**30:.3g} GiB of arrays, more than rideq "
            f"reads for a report ({limit / 2**30:.3g} GiB): not a sweep rideq wrote"
        )


_SWEEP_DIMS = {
    "psd": ("speed", "location", "direction", "frequency"),
    "stable": ("speed",),
    "speed_kmh": ("speed",),
}


def validate_sweep(ds: xr.Dataset, path) -> None:
    """InputError naming the variable or attribute unless ``ds`` has a sweep's form."""
    import numpy as np

    for name, dims in _SWEEP_DIMS.items():
        if name not in ds.variables:
            raise InputError(f"{path}: not a rideq sweep (variable {name!r} is missing)")
        if tuple(ds[name].dims) != dims:
            raise InputError(
                f"{path}: variable {name!r} has dimensions {tuple(ds[name].dims)}, a sweep's "
                f"has {dims}"
            )
    stable = ds["stable"]
    if stable.dtype.kind not in "bui" or not np.isin(stable.values, (0, 1)).all():
        raise InputError(
            f"{path}: variable 'stable' must hold booleans (stored as {stable.dtype}); "
            "the file was not written by rideq"
        )
    if ds["psd"].dtype.kind != "f":
        raise InputError(f"{path}: variable 'psd' must be floating point ({ds['psd'].dtype})")
    kmh = np.asarray(ds["speed_kmh"].values)
    if kmh.dtype.kind not in "fiu" or kmh.size == 0 or not (np.isfinite(kmh) & (kmh > 0)).all():
        raise InputError(f"{path}: variable 'speed_kmh' must hold finite positive speeds")
    f = np.asarray(ds["frequency"].values) if "frequency" in ds.variables else np.zeros(0)
    if f.dtype.kind not in "fiu" or f.size < 2 or not np.all(np.isfinite(f)) or f[0] < 0:
        raise InputError(f"{path}: coordinate 'frequency' must hold finite frequencies >= 0")
    if not np.all(np.diff(f) > 0):
        raise InputError(f"{path}: coordinate 'frequency' must be strictly increasing")
    for key, value in ds.attrs.items():
        if isinstance(value, str) and "\x00" in value:
            raise InputError(f"{path}: attribute {key!r} contains NUL bytes")
    for key in ("vehicle", "track", "vehicle_definition", "track_definition"):
        if key in ds.attrs and not isinstance(ds.attrs[key], str):
            raise InputError(
                f"{path}: attribute {key!r} must be text, not {type(ds.attrs[key]).__name__}"
            )
    from .._stored import stored_track, stored_vehicle

    try:  # the definitions the report is rebuilt from: checked now, named with the file
        stored_vehicle(ds.attrs)
        stored_track(ds.attrs)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def write_sweep_report(
    ds: xr.Dataset,
    vehicle: Vehicle | str | Path | None = None,
    path: str | Path = "sweep.html",
    *,
    figures_dir: str | Path | None = None,
    figure_format: str = "png",
    psd_speeds_kmh: Sequence[float] | None = None,
) -> Path:
    """Write the self-contained HTML report of a sweep Dataset.

    Parameters
    ----------
    ds : sweep Dataset (:func:`rideq.sweep`)
    vehicle : the Vehicle or its name / path (default: the definition stored in the
        sweep, ``ds.attrs["vehicle_definition"]``; the name only for older files)
    path : output HTML file (written atomically)
    figures_dir : also save the figures there (``NAME.png`` or ``NAME.svg``)
    figure_format : ``"png"`` or ``"svg"``
    psd_speeds_kmh : speeds of the PSD figure [km/h] (default lowest, worst, highest)

    Returns
    -------
    pathlib.Path
        The written report.
    """
    from .sweep import sweep_report

    sweep_report(
        ds,
        vehicle,
        path,
        figures_dir=figures_dir,
        figure_format=figure_format,
        psd_speeds_kmh=psd_speeds_kmh,
    )
    return Path(path)
