"""``rideq report SWEEP.nc --out sweep.html``: the speed-sweep report of a saved sweep.

Thin: checks the options, opens the sweep and calls
:func:`rideq.report.command.write_sweep_report`.  User errors raise
:class:`rideq.errors.InputError` (one line on stderr, exit 2); the HTML is
written through the output layer (:mod:`rideq._fileio`), so a failed run leaves
no partial file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .._progress import task
from ..errors import InputError
from ..report.command import open_sweep, parse_speed_list, write_sweep_report
from ..schema import location_points
from . import example_epilog
from .sweep import add_parameter_set, check_parameter_set

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``report`` on an argparse sub-parser collection; returns the parser."""
    p = subparsers.add_parser(
        "report",
        help="self-contained HTML report of a saved speed sweep",
        description=(
            "Write one HTML file (figures embedded, no network needed) with the vehicle and "
            "track summary, PSD map with geometric-filter and critical-velocity lines, PSDs at "
            "chosen speeds, comfort indices vs speed, one-third-octave bands against the ISO 2631 "
            "boundaries, critical-velocity and eigenvalue tables, and warnings.  "
            "--parameter-set recomputes the weighted r.m.s. and N_MV of the saved spectra "
            "with another EN 12299 parameter set of Wb (the report's warning on the disputed "
            "default set points here)."
        ),
        epilog=example_epilog(
            "rideq report sweep.nc --out sweep.html --psd-speeds 200,300",
            "rideq report sweep.nc --out sweep-iso8041.html --parameter-set iso8041",
        ),
    )
    p.add_argument("sweep", metavar="SWEEP.nc", help="netCDF file written by rideq sweep --out")
    p.add_argument("--out", default=None, help="HTML report (default: SWEEP.html)")
    p.add_argument(
        "--vehicle",
        default=None,
        help="vehicle name or TOML path (default: the one stored in the sweep)",
    )
    p.add_argument(
        "--figures",
        default=None,
        metavar="DIR",
        help="also save the figures in DIR (default: none)",
    )
    p.add_argument(
        "--format", default="png", choices=("png", "svg"), help="figure format for --figures"
    )
    p.add_argument(
        "--psd-speeds",
        default=None,
        help="speeds of the PSD figure, comma list [km/h] (default: a few chosen from the sweep)",
    )
    add_parameter_set(p)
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
    parameter_set = getattr(args, "parameter_set", None)
    check_parameter_set(parameter_set)
    ds = open_sweep(args.sweep)
    if parameter_set is not None:
        ds = _recompute_comfort(ds, parameter_set)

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


def _recompute_comfort(ds, parameter_set: str):
    """The sweep computed again from its stored vehicle and track definitions, on its
    own speeds, locations and frequencies, with another parameter set of the vertical
    weighting (:func:`rideq.sweep`, the library's one entry to the comfort variables).

    Raises
    ------
    InputError
        A sweep without stored definitions, or one whose stored spectra this rideq
        does not reproduce (rtol 1e-6; then the comfort numbers would describe
        another computation than the file's).
    """
    import warnings

    import numpy as np

    from .._stored import stored_track, stored_vehicle
    from ..speedsweep import sweep

    veh, trk = stored_vehicle(ds.attrs), stored_track(ds.attrs)
    if veh is None or trk is None:
        raise InputError(
            "--parameter-set: the sweep file does not store its vehicle and track "
            "definitions; run `rideq sweep --parameter-set NAME` instead"
        )
    locations = location_points(ds)
    with warnings.catch_warnings(), task("sweep again (--parameter-set)", "speeds") as bar:
        warnings.simplefilter("ignore", RuntimeWarning)  # the saved sweep's own flags
        new = sweep(
            veh,
            trk,
            speed=ds.speed.values,
            frequency=ds.frequency.values,
            locations=locations,
            progress=bar,
            parameter_set=parameter_set,
        )
    if not np.allclose(new.psd.values, ds.psd.values, rtol=1e-6, atol=0.0, equal_nan=True):
        raise InputError(
            "--parameter-set: this rideq does not reproduce the spectra stored in the sweep "
            "file (another version?); run `rideq sweep --parameter-set NAME` instead"
        )
    standard = new.attrs.get("comfort_standard", "")
    new.attrs = dict(ds.attrs)  # the saved run's provenance (command, history, definitions)
    new.attrs["comfort_standard"] = standard
    new.attrs["comfort_recomputed"] = f"rideq report --parameter-set {parameter_set}"
    return new
