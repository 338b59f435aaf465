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
