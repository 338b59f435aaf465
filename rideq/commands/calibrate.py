"""``rideq calibrate``: explain a measurement — residual, effect, before/after.

Thin: loads the measurements (:mod:`rideq.measure.measurement`), calls
:func:`rideq.measure.calibrate.calibrate` (or ``calibrate_fleet``) and prints
the result; ``--json`` is the format of docs/design.md §5.
"""

from __future__ import annotations

import numpy as np

from .._fileio import commit_outputs, write_text_atomic
from .._progress import task
from . import UsageError, example_epilog

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``calibrate``; returns the parser."""
    sc = subparsers.add_parser(
        "calibrate",
        help="explain a measurement: residual, effect, before/after",
        description="Compare measured floor (or seat) spectra with the model their sidecar "
        "names, find the effect of the library (`rideq list effects`) that explains the "
        "residual, fit it and report the error before and after.",
        epilog=example_epilog(
            "rideq calibrate data/measured/equipment_shinkansen100_300.csv --json out.json "
            "--report out.html"
        ),
    )
    sc.add_argument(
        "measurements",
        nargs="+",
        metavar="MEAS.csv",
        help="measurement CSV(s) (time series, PSD or one-third-octave) with sidecars",
    )
    sc.add_argument("--meta", default=None, help="sidecar TOML (default: same stem as the CSV)")
    sc.add_argument(
        "--input",
        default=None,
        metavar="FLOOR.csv",
        help="measured floor record: transmissibility mode (seat vs floor) (default: none)",
    )
    sc.add_argument(
        "--json", default=None, help="write the result as JSON (docs/design.md §5) (default: none)"
    )
    sc.add_argument("--report", default=None, help="write an HTML report (default: none)")
    sc.add_argument("--band", default="0.5:20", help="analysis band f_lo:f_hi [Hz]")
    sc.add_argument(
        "--effects",
        default=None,
        help="comma list of candidate effects (`rideq list effects`; default: all)",
    )
    sc.add_argument(
        "--segment", type=_positive_seconds, default=8.0, help="Welch segment length [s]"
    )
    sc.add_argument(
        "--fleet",
        action="store_true",
        help="fit every record on its own (default: all records jointly, one vehicle)",
    )
    sc.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="with --fleet: dask.distributed scheduler address (tcp://host:8786) to fit "
        "the records on in parallel, or 'local' for one worker process per core here "
        "(default: none, one after the other in this process)",
    )
    sc.set_defaults(func=run)
    return sc


def _parse_band(text: str) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in text.split(":"))
    except ValueError:
        raise UsageError(f"--band {text!r}: expected f_lo:f_hi in Hz, e.g. 0.5:20") from None
    if not (0 < a < b):
        raise UsageError(f"--band {text!r}: need 0 < f_lo < f_hi")
    return a, b


def _refuse_repeated(paths) -> None:
    """One record given twice would count twice (its uncertainties shrink by 1/√2)."""
    import os

    seen: dict[str, str] = {}
    for p in paths:
        key = os.path.realpath(p)
        if key in seen:
            raise UsageError(f"MEAS.csv: {p} and {seen[key]} are the same record; give it once")
        seen[key] = p


def _positive_seconds(text: str) -> float:
    """argparse type: a finite positive number of seconds."""
    import argparse

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (value > 0 and np.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite positive number of seconds ({text})")
    return value


def run(args) -> int:
    """Run ``calibrate``; returns the exit code (0)."""
    import json

    from ..measure.calibrate import calibrate
    from ..measure.measurement import load_measurement
    from ..track import load_track
    from ..vehicles import load_vehicle

    if args.meta and len(args.measurements) > 1:
        raise UsageError("--meta applies to a single measurement; give each CSV its own sidecar")
    band = _parse_band(args.band)
    trans = bool(args.input)
    _refuse_repeated(args.measurements)
    meas = [
        load_measurement(p, args.meta, segment_s=args.segment, require_model=not trans)
        for p in args.measurements
    ]
    if args.fleet:
        return _calibrate_fleet(args, meas, band)
    vehicles = {m.meta.vehicle for m in meas}
    if len(vehicles) > 1:
        raise UsageError(
            f"measurements name different vehicles {sorted(vehicles)}: calibrate one "
            "vehicle at a time"
        )
    # transmissibility mode: seat over floor does not depend on the vehicle carrying
    # the floor point, so a vehicle-less sidecar uses a shipped one as the carrier
    veh = load_vehicle(meas[0].meta.vehicle or "shinkansen100")
    trk = load_track(meas[0].meta.track) if meas[0].meta.track or not trans else None
    base_psd = None
    if trans:
        from ..measure.residual import floor_density

        floor = load_measurement(args.input, segment_s=args.segment, require_model=False)
        base_psd = floor_density(floor.spectrum.estimate)

    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    with task("calibrate", "hypotheses"):
        res = calibrate(
            [s for m in meas for s in m.spectra],
            veh,
            trk,
            band=band,
            effects=effects,
            base_psd=base_psd,
            vehicle_label=None if meas[0].meta.vehicle else "no vehicle (transmissibility)",
        )
    d = res.as_dict()
    if args.json:
        text = json.dumps(d, indent=2, default=_json_default)
        write_text_atomic(args.json, text)
    if args.report:
        from ..report.calibration import calibration_report

        calibration_report(res, args.report)
    commit_outputs()
    from ..report.calibration import calibration_console

    print("\n".join(calibration_console(res)))
    for path in (args.json, args.report):
        if path:
            print(f"wrote {path}")
    return 0


def _calibrate_fleet(args, meas, band) -> int:
    """``calibrate --fleet``: every record fitted on its own (on Dask with --scheduler)."""
    import json

    from ..measure.calibrate import calibrate_fleet
    from ..track import load_track
    from ..vehicles import load_vehicle

    if args.input:
        raise UsageError("--fleet fits records against their own declared model, not --input")
    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    jobs = [
        dict(
            spectra=m.spectra,
            vehicle=load_vehicle(m.meta.vehicle),
            track=load_track(m.meta.track),
            band=band,
            effects=effects,
        )
        for m in meas
    ]
    from .._cluster import resolve_client

    client, close = resolve_client(args.scheduler)  # None, "local" or an address
    try:
        with task(f"calibrate --fleet ({len(jobs)} records)", "hypotheses"):
            results = calibrate_fleet(jobs, client)
    finally:
        close()
    docs = [r.as_dict() for r in results]
    if args.json:
        write_text_atomic(args.json, json.dumps(docs, indent=2, default=_json_default))
    for d in docs:
        eff = d["effect"]["name"] if d["effect"] else "no effect"
        b, a = d["error_before"]["log_spectral_db"], d["error_after"]["log_spectral_db"]
        print(
            f"{d['measurement']}: {d['verdict']}, {eff}; log-spectral {b:.2f} -> {a:.2f} dB "
            f"(floor {d['noise_floor_db']:.2f} dB)"
        )
    if args.json:
        print(f"wrote {args.json}")
    return 0


def _json_default(o):
    if isinstance(o, np.floating | np.integer):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)
