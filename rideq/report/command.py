"""``rideq report SWEEP.nc --out sweep.html``: the speed-sweep report of a saved sweep.

The lead's :mod:`rideq.cli` registers the sub-command with::

    from .report import command as report_command
    report_command.add_parser(sub)

and ``rideq sweep --report sweep.html`` calls :func:`write_sweep_report` on the
Dataset it has just computed.  User errors raise
:class:`rideq.errors.InputError` (one line on stderr, exit 2); the HTML is
written through the output layer (:mod:`rideq._fileio`), so a failed run leaves
no partial file.

The report is rebuilt from the vehicle and track definitions stored in the
sweep (:mod:`rideq._stored`), never from their names: a modified vehicle file
that keeps a shipped name is reported with its own parameters.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .._fileio import input_path
from ..errors import InputError

if TYPE_CHECKING:
    import xarray as xr

    from ..vehicles import Vehicle

__all__ = ["add_parser", "run", "write_sweep_report", "open_sweep", "parse_speed_list"]


def parse_speed_list(text: str | None) -> list[float] | None:
    """Parse ``"100,200,300"`` [km/h] into a list (None for None or empty text)."""
    if not text:
        return None
    try:
        vals = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise InputError(f"--psd-speeds {text!r}: expected a comma list of km/h") from None
    if not vals or any(not v > 0 for v in vals):
        raise InputError(f"--psd-speeds {text!r}: speeds must be positive km/h")
    return vals


def open_sweep(path: str | Path) -> xr.Dataset:
    """Read a sweep Dataset written by ``rideq sweep --out`` (netCDF).

    Raises
    ------
    InputError
        Missing or unreadable file, or a Dataset that is not a rideq sweep.
    """
    import xarray as xr

    p = input_path(path, "sweep file")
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


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``report`` on an argparse sub-parser collection; returns the parser."""
    p = subparsers.add_parser(
        "report",
        help="self-contained HTML report of a saved speed sweep",
        description=(
            "Write one HTML file (figures embedded, no network needed) with the vehicle and "
            "track summary, PSD map with geometric-filter and critical-velocity lines, PSDs at "
            "chosen speeds, comfort indices vs speed, one-third-octave bands against the ISO 2631 "
            "boundaries, critical-velocity and eigenvalue tables, and warnings."
        ),
    )
    p.add_argument("sweep", metavar="SWEEP.nc", help="netCDF file written by rideq sweep --out")
    p.add_argument("--out", default=None, help="HTML report (default: SWEEP.html)")
    p.add_argument(
        "--vehicle", default=None, help="vehicle name or TOML path (default: the sweep's)"
    )
    p.add_argument("--figures", default=None, metavar="DIR", help="also save the figures in DIR")
    p.add_argument(
        "--format", default="png", choices=("png", "svg"), help="figure format for --figures"
    )
    p.add_argument("--psd-speeds", default=None, help="speeds of the PSD figure, comma list [km/h]")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``report``; returns the exit code (0)."""
    out = Path(args.out) if args.out else Path(args.sweep).with_suffix(".html")
    if not (out.parent if str(out.parent) else Path(".")).is_dir():
        raise InputError(f"--out {out}: output folder does not exist: {out.parent}")
    if out.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--out {out}: the report is HTML; use a .html file name")
    if out.exists() and not getattr(args, "force", False):
        raise InputError(f"{out} exists; use --force to replace it or --out to choose another name")
    speeds = parse_speed_list(args.psd_speeds)
    ds = open_sweep(args.sweep)
    from .._progress import task

    with task("report", "figures"):
        write_sweep_report(
            ds,
            args.vehicle,
            out,
            figures_dir=args.figures,
            figure_format=args.format,
            psd_speeds_kmh=speeds,
        )
    print(f"wrote {out}")
    if args.figures:
        print(f"figures in {args.figures} ({args.format})")
    return 0
