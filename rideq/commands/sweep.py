"""``rideq sweep``: carbody acceleration PSDs over a range of speeds, the table, the files.

Thin: parses the options, calls :func:`rideq.sweep`, writes the netCDF file and
the report (:func:`rideq.report.command.write_sweep_report`) and prints the
per-speed table with the flags worded by :mod:`rideq.report.stability`.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from .._fileio import commit_outputs
from .._progress import task
from .._validate import speeds
from . import UsageError, example_epilog
from .outputs import write_dataset

__all__ = [
    "add_parser",
    "run",
    "parse_speeds",
    "MAX_SPEEDS",
    "add_parameter_set",
    "check_parameter_set",
    "speed_range",
    "default_speeds",
]

#: most speeds one ``rideq sweep`` accepts (use parameter studies for more)
from .._validate import MAX_SPEEDS  # noqa: E402  (the one speed limit, re-exported)


def parse_speeds(text: str) -> np.ndarray:
    """Parse ``"100:300:10"`` (start:stop:step, inclusive), ``"100,200"`` or ``"300"`` [km/h]."""
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            a, b, step = parts
            if step <= 0 or b < a:
                raise UsageError(f"--speeds {text!r}: need start <= stop and step > 0 (km/h)")
            vals = np.arange(a, b + step * 1e-9 + step / 2, step)
            vals = vals[vals <= b + 1e-9 * max(1.0, abs(b))]
        else:
            vals = np.array([float(p) for p in text.split(",") if p.strip()])
    except ValueError:
        raise UsageError(
            f"--speeds {text!r}: expected start:stop:step or a comma list of km/h"
        ) from None
    if vals.size == 0:
        raise UsageError(f"--speeds {text!r}: speeds must be positive km/h")
    vals = speeds(vals, f"--speeds {text!r}: speeds", increasing=False)  # the one check
    if vals.size > MAX_SPEEDS:
        raise UsageError(f"--speeds {text!r}: {vals.size} speeds; at most {MAX_SPEEDS} per sweep")
    return vals


#: the speeds of a vehicle file without a range [km/h] (:func:`rideq.sweep`'s default)
FALLBACK_SPEEDS = "100:300:10"


def speed_range(vehicle) -> tuple[float, float, float, str] | None:
    """The default sweep speeds a vehicle's data file declares, or None.

    Parameters
    ----------
    vehicle : a vehicle name or TOML path (as ``--vehicle``), or a loaded Vehicle

    Returns
    -------
    (start, stop, step, source)
        From the file's top-level ``speed_range_kmh = [start, stop]``,
        ``speed_step_kmh`` and ``speed_range_source`` [km/h]; None if it has none.

    Raises
    ------
    InputError
        A range that is not two increasing positive speeds with a positive step.
    """
    from .._data import read_toml
    from ..errors import InputError
    from ..vehicles import Vehicle, load_vehicle

    loaded = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    path = getattr(loaded, "path", None)
    if path is None:
        return None
    doc = read_toml(path, "vehicle")
    rng, step = doc.get("speed_range_kmh"), doc.get("speed_step_kmh", 10.0)
    if rng is None:
        return None
    try:
        lo, hi = (float(x) for x in rng)
        step = float(step)
    except (TypeError, ValueError):
        lo = hi = step = float("nan")
    if not (0 < lo < hi and step > 0 and np.isfinite([lo, hi, step]).all()):
        raise InputError(
            f"{path}: speed_range_kmh = {rng!r}, speed_step_kmh = {step!r}: need two "
            "increasing positive speeds [km/h] and a positive step"
        )
    return lo, hi, step, str(doc.get("speed_range_source", ""))


def default_speeds(vehicle) -> np.ndarray:
    """The speeds of ``rideq sweep`` without ``--speeds`` [km/h]: the vehicle file's range
    (:func:`speed_range`) or :data:`FALLBACK_SPEEDS`."""
    rng = speed_range(vehicle)
    text = FALLBACK_SPEEDS if rng is None else f"{rng[0]:g}:{rng[1]:g}:{rng[2]:g}"
    return parse_speeds(text)


def add_parser(subparsers):
    """Register ``sweep``; returns the parser."""
    ss = subparsers.add_parser(
        "sweep",
        help="carbody acceleration PSDs over a range of speeds",
        description="Compute the carbody floor acceleration PSDs of a vehicle on a track "
        "spectrum over a range of speeds, with the r.m.s., weighted r.m.s., Sperling Wz and "
        "EN 12299 N_MV at each location; print the per-speed table and write the results.",
        epilog=example_epilog(
            "rideq sweep --vehicle icf_gs --track indian --speeds 20:160:10 --out icf.csv",
            "rideq sweep --speeds 200,300 --parameter-set iso8041 --report sweep.html",
        ),
    )
    ss.add_argument("--vehicle", default="shinkansen100", help="vehicle name or TOML path")
    ss.add_argument("--track", default="german-low", help="track spectrum name or path")
    ss.add_argument(
        "--speeds",
        default=None,
        help="km/h: start:stop:step or a,b,c (default: the vehicle's range from its data "
        "file, `rideq list vehicles`; 100:300:10 for a vehicle file without one)",
    )
    ss.add_argument("--fmax", type=float, default=80.0, help="highest frequency [Hz]")
    ss.add_argument("--df", type=float, default=0.05, help="frequency step [Hz]")
    ss.add_argument(
        "--locations",
        default=None,
        help="comma list of names or positions x [m] (default: the vehicle's named "
        "locations, see `rideq list vehicles --vehicle NAME`)",
    )
    add_parameter_set(ss)
    ss.add_argument(
        "--out",
        default=None,
        help="output file, format by extension: .nc netCDF (everything), .csv a table of the "
        "indices per speed and location, .parquet the same table (needs pyarrow) "
        "(default: sweep.nc, or sweep-N.nc if that exists; '' for none)",
    )
    ss.add_argument(
        "--report", default=None, metavar="HTML", help="also write the HTML report (default: none)"
    )
    ss.set_defaults(func=run)
    return ss


def add_parameter_set(parser) -> None:
    """The ``--parameter-set`` option (``sweep``, ``report``): the EN 12299 Wb set."""
    parser.add_argument(
        "--parameter-set",
        dest="parameter_set",
        default=None,
        metavar="NAME",
        help="EN 12299 parameter set of the vertical weighting Wb for the weighted r.m.s. "
        "and N_MV, e.g. en12299-public-codes or iso8041 (default: the standard's default "
        "set; `rideq list parameter-sets` lists them)",
    )


def check_parameter_set(name: str | None, standard: str = "EN 12299") -> None:
    """Refuse an unknown ``--parameter-set`` before anything is computed (one line)."""
    if name is None:
        return
    from .listing import parameter_sets

    known = [w["parameter_set"] for w in parameter_sets(standard)]
    if name not in known:
        raise UsageError(
            f"--parameter-set {name!r}: {standard} has no such parameter set of the vertical "
            f"weighting Wb; known: {', '.join(known)} (`rideq list parameter-sets`)"
        )


def run(args) -> int:
    """Run ``sweep``: the Dataset, its file and report, the table; returns 0."""
    from .._validate import default_frequency
    from ..speedsweep import sweep

    speeds = parse_speeds(args.speeds) if args.speeds is not None else default_speeds(args.vehicle)
    f = default_frequency(args.fmax, args.df)
    check_parameter_set(getattr(args, "parameter_set", None))
    locations = None
    if args.locations:
        locations = []
        for item in args.locations.split(","):
            item = item.strip()
            try:
                locations.append(float(item))
            except ValueError:
                locations.append(item)
    with warnings.catch_warnings(), task("sweep", "speeds") as progress:
        warnings.simplefilter("ignore", RuntimeWarning)  # reported in the table instead
        ds = sweep(
            args.vehicle,
            args.track,
            speed_kmh=speeds,
            frequency=f,
            locations=locations,
            progress=progress,
            parameter_set=getattr(args, "parameter_set", None),
        )
    ds.attrs["command"] = "rideq " + " ".join(getattr(args, "argv", sys.argv[1:]))
    if args.out:
        write_dataset(ds, args.out)  # .nc, .csv or .parquet by the extension
    if args.report:
        from ..report.command import write_sweep_report

        with task("report", "figures"):
            write_sweep_report(ds, None, args.report)  # the stored definitions
    commit_outputs()  # every output succeeded: rename them all, then print
    _print_sweep_table(ds)
    from ..report.stability import stability_note
    from ..vehicles import load_vehicle

    for line in stability_note(load_vehicle(args.vehicle)):  # a reading that changes stability
        print(line)
    for path in (args.out, args.report):
        if path:
            print(f"wrote {path}")
    return 0


def _print_sweep_table(ds) -> None:
    """The sweep table on stdout, each flag on stderr and as a footnote under the table."""
    from .._stored import stored_vehicle
    from ..report.stability import flag_lines

    try:
        vehicle = stored_vehicle(ds.attrs)
    except Exception:  # noqa: BLE001  (the flags are shown even if the description is not)
        vehicle = None
    lines = flag_lines(ds, vehicle)
    flags = [fl for fl, _ in lines]
    for _, text in lines:
        sys.stderr.write(f"rideq: warning: {text}\n")
    from ..report.console import n_mv_label, sweep_table_text

    comfort = "wz" in ds and "n_mv" in ds
    print(
        f"{ds.attrs['vehicle']} on {ds.attrs['track']}, "
        f"{float(ds.frequency[0]):g}-{float(ds.frequency[-1]):g} Hz: r.m.s. acceleration [m/s2]"
        + (f", Sperling Wz and {n_mv_label(ds, standard=True)} (P95 basis)" if comfort else "")
    )
    print(sweep_table_text(ds, flags=flags))
    for fl, text in lines:
        print(f"  {fl.mark}: {text}")
