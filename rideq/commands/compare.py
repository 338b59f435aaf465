"""``rideq compare A.nc B.nc [--out T.csv] [--report R.html]``: two saved sweeps side by side.

Thin: opens both sweeps (validated like any input), calls
:func:`rideq.analysis.compare.compare_sweeps`, prints the worst values and changes
(:func:`rideq.report.compare.comparison_lines`) and writes the tidy table and the HTML
page through the output layer (:mod:`rideq._fileio`): all outputs or none.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from . import example_epilog

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``compare`` on an argparse sub-parser collection; returns the parser."""
    p = subparsers.add_parser(
        "compare",
        help="compare the comfort indices of two saved sweeps (a design change, before/after)",
        description=(
            "Put the comfort indices (N_MV, Sperling Wz, weighted and unweighted r.m.s.) of "
            "two sweeps written by `rideq sweep --out` side by side on their common speeds, "
            "locations and directions: the worst value of each, the change B - A and where "
            "it is largest.  Speeds not certified in either sweep are not compared."
        ),
        epilog=example_epilog(
            "rideq compare base.nc softer.nc --out changes.csv --report changes.html"
        ),
    )
    p.add_argument("a", metavar="A.nc", help="the reference sweep (netCDF from rideq sweep)")
    p.add_argument("b", metavar="B.nc", help="the sweep compared with it")
    p.add_argument(
        "--out",
        default=None,
        help="tidy table (.csv, or .parquet with pyarrow): one row per index, speed, "
        "location and direction with both values and the change",
    )
    p.add_argument("--report", default=None, help="self-contained HTML page with figures")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Run ``compare``; returns the exit code (0)."""
    from .._progress import task
    from ..analysis.compare import compare_sweeps
    from ..report.command import open_sweep
    from ..report.compare import compare_report, comparison_lines
    from .outputs import FORMATS, write_frame

    a, b = open_sweep(args.a), open_sweep(args.b)
    table = compare_sweeps(a, b, names=(Path(args.a).name, Path(args.b).name))
    for line in comparison_lines(table):
        print(line)
    if args.out:
        write_frame(table, args.out, "--out", allowed=FORMATS[("compare", "out")])
    if args.report:
        with task("compare", "report"):
            compare_report(a, b, table, args.report)
    for path in (args.out, args.report):
        if path:
            print(f"wrote {path}")
    return 0
