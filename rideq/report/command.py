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
    """Read a sweep Dataset written by ``rideq sweep --out`` (netCDF).

    Raises
    ------
    InputError
        Missing or unreadable file, or a Dataset that is not a rideq sweep.
    """
    import xarray as xr

    p = Path(path)
    if not p.is_file():
        raise InputError(f"sweep file not found: {path}")
    try:
        ds = xr.load_dataset(p)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the sweep as netCDF: {exc}") from None
    for name in ("psd", "stable", "speed_kmh"):
        if name not in ds.variables:
            raise InputError(f"{path}: not a rideq sweep (variable {name!r} is missing)")
    ds["stable"] = ds.stable.astype(bool)
    return ds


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
