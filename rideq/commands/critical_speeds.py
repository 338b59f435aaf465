"""``rideq critical-speeds``: critical velocities of the carbody modes, and the linear
hunting speed and least-damped modes of vehicles with lateral dynamics.

The command prints, for a vehicle with lateral dynamics, the hunting speed and
the least-damped modes (as before), and for every vehicle the critical-velocity
table of :func:`rideq.analysis.critical.critical_velocity_table` (bogie-base
maxima and zeros, wheelbase-filter zeros, hunting).  ``--out`` writes that
table as CSV, Markdown or HTML by the file extension; ``--scan-out`` writes the
hunting scan (speed, stability, least damping ratio, mode) as CSV.

:mod:`rideq.cli` registers it with::

    from .commands import critical_speeds
    critical_speeds.add_parser(sub)

The hunting scan is :func:`rideq.analysis.stability.hunting_speed` (memoised):
the scan printed, the stability note under every documented reading and the
table share it, so a vehicle with one two-way choice costs two scans.

User errors raise :class:`rideq.errors.InputError` (one line on stderr, exit 2);
tables are written to a temporary file and renamed, so a failed run leaves no
partial file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..analysis.stability import has_creep, hunting_speed, is_creep_mode
from ..errors import InputError
from . import example_epilog
from .outputs import FORMATS, output_format, write_frame

__all__ = ["add_parser", "run", "parse_scan", "TABLE_EXTENSIONS"]

#: File extensions ``--out`` accepts (``.parquet`` where pyarrow is installed).
TABLE_EXTENSIONS = FORMATS[("critical-speeds", "out")]
#: File extensions ``--scan-out`` accepts.
SCAN_EXTENSIONS = FORMATS[("critical-speeds", "scan_out")]

DEFAULT_SCAN = "18:720:9"  # km/h
MAX_SCAN_SPEEDS = 10_000
"""Most speeds of a hunting scan grid."""


def parse_scan(text: str) -> np.ndarray:
    """Parse a scan grid ``start:stop:step`` [km/h] (inclusive) into speeds [m/s]."""
    try:
        a, b, step = (float(p) for p in text.split(":"))
    except ValueError:
        raise InputError(f"--speeds {text!r}: expected start:stop:step in km/h") from None
    if not (np.isfinite([a, b, step]).all() and a > 0 and b > a and step > 0):
        raise InputError(f"--speeds {text!r}: need 0 < start < stop and step > 0 (km/h)")
    n = int(np.floor((b - a) / step + 1e-9)) + 1
    if n < 2:
        raise InputError(f"--speeds {text!r}: the grid needs at least two speeds")
    if n > MAX_SCAN_SPEEDS:  # one eigen-analysis per speed: 1:1e7:1 would run for hours
        raise InputError(
            f"--speeds {text!r}: {n} speeds, more than {MAX_SCAN_SPEEDS}; use a larger step"
        )
    return (a + step * np.arange(n)) / 3.6


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``critical-speeds`` on an argparse sub-parser collection; returns the parser."""
    p = subparsers.add_parser(
        "critical-speeds",
        help="critical velocities of the carbody modes; hunting speed where there is one",
        description=(
            "Tabulate, for each carbody mode of the eigen-analysis, the speeds of maximal and "
            "zero bogie-base excitation (symmetric modes V = p f/m, antisymmetric "
            "V = p f/(m - 1/2)) and the wheelbase-filter zeros.  For a vehicle with lateral "
            "dynamics, also scan the eigenvalues over speed, find the first speed at which a "
            "mode's damping ratio crosses zero (root bracketing) and list the least-damped "
            "modes there."
        ),
        epilog=example_epilog(
            "rideq critical-speeds --vehicle icf_gs --out icf-critical.csv --scan-out icf-scan.csv"
        ),
    )
    p.add_argument("--vehicle", required=True, help="vehicle name or TOML path")
    p.add_argument(
        "--speeds",
        default=DEFAULT_SCAN,
        help=f"hunting scan grid and table speed window start:stop:step [km/h] "
        f"(default {DEFAULT_SCAN})",
    )
    p.add_argument(
        "--modes", type=int, default=6, help="number of least-damped modes to list (default 6)"
    )
    p.add_argument(
        "--orders",
        type=int,
        default=5,
        help="orders m = 1..N of each family of critical velocities (default 5)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="write the critical-velocity table, format by extension: .csv, .md, .html or "
        ".parquet (needs pyarrow) (default: none)",
    )
    p.add_argument(
        "--scan-out",
        default=None,
        help="table of the hunting scan (speed, stability, least damping ratio, mode): .csv "
        "or .parquet (default: none)",
    )
    p.set_defaults(func=run)
    return p


def _output_folder(path: str, option: str = "--out") -> Path:
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{option} {path}: output folder does not exist: {folder}")
    return folder


def _check_out(path: str) -> None:
    output_format(path, TABLE_EXTENSIONS)  # (the CLI checked it already; the API did not)
    _output_folder(path)


def _print_hunting(veh, cs, grid, modes: int) -> None:
    lo, hi = grid[0] * 3.6, grid[-1] * 3.6
    if cs.found and cs.scan_damping[0] <= 0:
        print(f"{veh.name}: UNSTABLE already at {lo:.1f} km/h, the lowest scanned speed")
    elif cs.found:
        kind = "hunting" if is_creep_mode(cs.modes, cs.mode, has_creep(veh)) else "not a creep mode"
        print(
            f"{veh.name}: linear critical ({kind}) speed {cs.speed_kmh:.1f} km/h "
            f"({cs.speed:.2f} m/s); mode at {cs.frequency:.3f} Hz, {cs.label}"
        )
        print(
            f"  speeds above {cs.speed_kmh:.1f} km/h are linearly unstable: "
            "sweeps mark them stable=False with NaN spectra"
        )
    else:
        print(
            f"{veh.name}: no linear instability between {lo:.1f} and {hi:.1f} km/h "
            f"(least damping ratio {cs.scan_damping.min():.4f})"
        )
    where = f"{cs.modes.speed * 3.6:.1f} km/h"
    from ..analysis.critical import FREQUENCY_DEFINITIONS

    print(f"least-damped modes at {where} (f_d: {FREQUENCY_DEFINITIONS['f_d']}):")
    print(f"  {'f_d [Hz]':>8} {'zeta':>9}  label")
    for i in cs.modes.least_damped(modes):
        m = cs.modes
        print(f"  {m.damped_frequency[i]:8.3f} {m.damping_ratio[i]:9.4f}  {m.labels[i]}")


def run(args) -> int:
    """Run ``critical-speeds``; returns the exit code (0)."""
    from .._progress import task
    from ..analysis.critical import critical_velocity_table, format_table_text
    from ..report.stability import stability_note
    from ..vehicles import load_vehicle

    if args.modes < 1:
        raise InputError(f"--modes must be >= 1, got {args.modes}")
    orders = getattr(args, "orders", 5)
    if orders < 1:
        raise InputError(f"--orders must be >= 1, got {orders}")
    grid = parse_scan(args.speeds)
    scan_out = getattr(args, "scan_out", None)
    # fail before the scan, not after
    if args.out:
        _check_out(args.out)
    if scan_out:
        _output_folder(scan_out, "--scan-out")
    veh = load_vehicle(args.vehicle)
    lateral = "z" in veh.directions and "y" in veh.directions
    if scan_out and not lateral:
        raise InputError(
            f"--scan-out: vehicle {veh.name!r} (family {veh.family.name!r}) has no lateral "
            "dynamics, so there is no hunting scan to write"
        )
    cs = None
    if lateral:
        with task("hunting scan", "speeds"):
            cs = hunting_speed(veh, grid)
        _print_hunting(veh, cs, grid, args.modes)
        for line in stability_note(veh, grid):  # a documented reading that changes the answer
            print(line)
    else:
        print(
            f"{veh.name}: no lateral dynamics (family {veh.family.name!r}): no hunting speed; "
            "critical velocities of the vertical carbody modes only"
        )
    table = critical_velocity_table(
        veh,
        orders=orders,
        speed_range_kmh=(grid[0] * 3.6, grid[-1] * 3.6),
        hunting=cs if cs is not None else False,
    )
    a = table.attrs
    print(
        f"critical velocities ({a['speed_range_kmh'][0]:.1f}-{a['speed_range_kmh'][1]:.1f} "
        f"km/h; p = {a['bogie_distance_m']:.3f} m, w = {a['wheelbase_m']:.3f} m):"
    )
    print(format_table_text(table))
    if scan_out:
        df = cs.to_pandas()
        df.insert(0, "vehicle", veh.name)
        write_frame(df, scan_out, "--scan-out", SCAN_EXTENSIONS, float_format="%.6g")
    if args.out:
        write_frame(table, args.out, "--out", TABLE_EXTENSIONS, float_format="%.6g")
    from .._fileio import commit_outputs

    commit_outputs()  # both tables, or neither
    for path in (scan_out, args.out):
        if path:
            print(f"wrote {path}")
    return 0
