"""``rideq comfort MEAS.csv``: comfort indices of a measured time series.

Thin, like every command: reads the record (:mod:`rideq.measure.io`), evaluates it
(:func:`rideq.comfort.timeseries.evaluate_series`), prints the indices and optionally
writes them by the extension of ``--out`` (:func:`rideq.commands.outputs.write_dataset`:
``.nc`` the Dataset, ``.csv``/``.parquet`` one row per N_MV zone) through the output
layer, so an error leaves no partial file.  Bad input raises
:class:`rideq.errors.InputError`, which the CLI turns into one line on stderr and exit
code 2.  :mod:`rideq.comfort` stays a leaf that knows nothing of files.
"""

from __future__ import annotations

import argparse
import datetime
import shlex
import sys
from pathlib import Path
from typing import TextIO

from ..comfort.weighting import STANDARDS, normalize_standard
from ..errors import InputError
from . import example_epilog

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``comfort`` subcommand on an argparse subparsers object."""
    p = subparsers.add_parser(
        "comfort",
        help="comfort indices (N_MV, Wz, weighted r.m.s.) of a measured time series",
        description="Evaluate floor acceleration time series (CSV: time_s and any of az_m_s2, "
        "ay_m_s2, ax_m_s2, + optional TOML sidecar) with EN 12299, ISO 2631 and Sperling Wz; "
        "an index computed from fewer than three axes is labelled, e.g. 'N_MV (y only)'.",
        epilog=example_epilog(
            "rideq comfort data/measured/floor_mode_aalrt_100.csv --out floor.nc"
        ),
    )
    p.add_argument("measurement", metavar="MEAS.csv", help="time-series CSV (docs/design.md §5)")
    p.add_argument(
        "--meta",
        metavar="MEAS.toml",
        default=None,
        help="sidecar (default: MEAS.toml beside the CSV, if present)",
    )
    p.add_argument(
        "--out",
        metavar="result.nc",
        default=None,
        help="write the results: .nc the Dataset, .csv (or .parquet) one row per N_MV zone",
    )
    p.add_argument(
        "--report",
        metavar="comfort.html",
        default=None,
        help="self-contained HTML report: indices, N_MV per zone, Cc(t), band r.m.s.",
    )
    p.add_argument(
        "--standard",
        default="EN 12299",
        help=f"standard of the weightings: {', '.join(STANDARDS)} (default EN 12299)",
    )
    p.add_argument(
        "--parameter-set",
        dest="parameter_set",
        default=None,
        help="vertical weighting parameter set, e.g. 'en12299-analyzer-fit' "
        "(EN default), 'en12299-public-codes' or 'iso8041'",
    )
    p.add_argument(
        "--fmax",
        type=float,
        default=80.0,
        help="highest frequency evaluated [Hz]; the sample rate must be at least "
        "2*fmax (default 80)",
    )
    p.set_defaults(func=run)
    return p


def _command_line(args: argparse.Namespace) -> str:
    """The ``rideq comfort`` command line equivalent to ``args`` (defaults written out)."""
    argv = ["rideq", "comfort", str(args.measurement)]
    if args.meta is not None:
        argv += ["--meta", str(args.meta)]
    argv += ["--standard", str(args.standard)]
    if getattr(args, "parameter_set", None) is not None:
        argv += ["--parameter-set", str(args.parameter_set)]
    argv += ["--fmax", f"{getattr(args, 'fmax', 80.0):g}"]
    if args.out:
        argv += ["--out", str(args.out)]
    if getattr(args, "report", None):
        argv += ["--report", str(args.report)]
    return shlex.join(argv)


def run(args: argparse.Namespace, stream: TextIO | None = None) -> int:
    """Run ``rideq comfort``; returns the exit code (0).

    Parameters
    ----------
    args
        Parsed arguments: ``measurement``, ``meta``, ``out``, ``standard``,
        ``parameter_set``, ``fmax``.
    stream
        Where to print (default: stdout).

    Raises
    ------
    InputError
        Bad file, too short or too slowly sampled record, unknown standard.
    """
    from ..comfort.timeseries import evaluate_series  # (scipy: not at CLI start-up)
    from ..measure.io import read_time_series
    from .outputs import write_dataset

    out_stream = sys.stdout if stream is None else stream
    normalize_standard(args.standard)
    fmax = getattr(args, "fmax", 80.0)
    series = read_time_series(args.measurement, args.meta)
    try:
        result = evaluate_series(
            series.channels,
            series.sample_rate,
            standard=args.standard,
            parameter_set=getattr(args, "parameter_set", None),
            fmax=fmax,
        )
    except InputError as exc:  # too short or too slowly sampled: name the file
        raise InputError(f"{series.path}: {exc}") from None
    print(f"measurement: {series.path}", file=out_stream)
    for line in result.summary_lines():
        print(line, file=out_stream)
    if args.out:
        version = str(getattr(sys.modules.get("rideq"), "__version__", "unknown"))
        ds = result.to_dataset()
        ds.attrs["title"] = f"rideq comfort: {series.path.name}, {ds.attrs['title']}"
        ds.attrs["measurement"] = str(series.path)
        ds.attrs.update({f"meta_{k}": v for k, v in series.meta.as_attrs().items()})
        ds.attrs["rideq_version"] = version
        now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        ds.attrs["history"] = f"{now} rideq {version}: {_command_line(args)}"
        write_dataset(ds, Path(args.out))
        print(f"wrote {args.out}", file=out_stream)
    if getattr(args, "report", None):
        from ..report.comfort import comfort_report

        comfort_report(result, series.path.name, args.report)
        print(f"wrote {args.report}", file=out_stream)
    return 0
