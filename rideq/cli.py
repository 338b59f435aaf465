"""The ``rideq`` command.

User errors — bad arguments and files, and operating-system errors of the
user's environment — print one line on stderr and exit with code 2, without a
traceback and without leaving a partial output file.  Every command declares its
outputs to the output layer (:class:`rideq._fileio.OutputSet`) before it
computes: they are checked, reserved against concurrent runs, written to
temporaries and renamed together at the end.
"""

from __future__ import annotations

import argparse
import io
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["main", "parse_speeds", "atomic_write"]

from ._fileio import (  # noqa: E402  (atomic_write re-exported)
    atomic_write,
    commit_outputs,
    write_text_atomic,
)
from ._progress import callback, set_quiet, task  # noqa: E402

#: most speeds one ``rideq sweep`` accepts (use parameter studies for more)
MAX_SPEEDS = 10_000

#: argparse destinations that name output files: declared to the output layer
#: (:class:`rideq._fileio.OutputSet`), never overwritten without --force
OUTPUT_OPTIONS = ("out", "report", "json", "scan_out")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


class UsageError(Exception):
    """A command-line mistake reported as one line (exit 2)."""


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
    if vals.size == 0 or np.any(~np.isfinite(vals)) or np.any(vals <= 0):
        raise UsageError(f"--speeds {text!r}: speeds must be positive km/h")
    if vals.size > MAX_SPEEDS:
        raise UsageError(f"--speeds {text!r}: {vals.size} speeds; at most {MAX_SPEEDS} per sweep")
    return vals


def _cmd_list(args) -> int:
    from .track import list_tracks, load_track
    from .vehicles import list_vehicles, load_vehicle

    print("vehicles:")
    for n in list_vehicles():
        print(f"  {n:<16} {load_vehicle(n).title}")
    print("tracks:")
    for n in list_tracks():
        t = load_track(n)
        print(f"  {n:<16} {t.title}  [{', '.join(t.types)}]")
    return 0


def _cmd_sweep(args) -> int:
    from .speedsweep import default_frequency, sweep

    speeds = parse_speeds(args.speeds)
    f = default_frequency(args.fmax, args.df)
    locations = None
    if args.locations:
        locations = []
        for item in args.locations.split(","):
            item = item.strip()
            try:
                locations.append(float(item))
            except ValueError:
                locations.append(item)
    progress = callback("sweeping", "speeds")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # reported in the table instead
        ds = sweep(
            args.vehicle,
            args.track,
            speed_kmh=speeds,
            frequency=f,
            locations=locations,
            progress=progress,
        )
    ds.attrs["command"] = "rideq " + " ".join(getattr(args, "argv", sys.argv[1:]))
    if args.out:
        atomic_write(args.out, lambda tmp: ds.to_netcdf(tmp, format="NETCDF4"))
    if args.report:
        from .report.command import write_sweep_report

        with task("report", "figures"):
            write_sweep_report(ds, None, args.report)  # the stored definitions
    commit_outputs()  # every output succeeded: rename them all, then print
    _print_sweep_table(ds)
    from .report.stability import stability_note
    from .vehicles import load_vehicle

    for line in stability_note(load_vehicle(args.vehicle)):  # a reading that changes stability
        print(line)
    for path in (args.out, args.report):
        if path:
            print(f"wrote {path}")
    return 0


def _print_sweep_table(ds) -> None:
    """The sweep table on stdout, each flag on stderr and as a footnote under the table."""
    from ._stored import stored_vehicle
    from .analysis.stability import sweep_flags

    try:
        vehicle = stored_vehicle(ds.attrs)
    except Exception:  # noqa: BLE001  (the flags are shown even if the description is not)
        vehicle = None
    flags = sweep_flags(ds, vehicle)
    for fl in flags:
        sys.stderr.write(f"rideq: warning: {fl.text}\n")
    from .report.console import n_mv_label, sweep_table_text

    comfort = "wz" in ds and "n_mv" in ds
    print(
        f"{ds.attrs['vehicle']} on {ds.attrs['track']}, "
        f"{float(ds.frequency[0]):g}-{float(ds.frequency[-1]):g} Hz: r.m.s. acceleration [m/s2]"
        + (f", Sperling Wz and {n_mv_label(ds, standard=True)} (P95 basis)" if comfort else "")
    )
    print(sweep_table_text(ds, flags=flags))
    for fl in flags:
        print(f"  {fl.mark}: {fl.text}")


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
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (value > 0 and np.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite positive number of seconds ({text})")
    return value


def _cmd_calibrate(args) -> int:
    import json

    from .measure.calibrate import calibrate
    from .measure.measurement import load_measurement
    from .track import load_track
    from .vehicles import load_vehicle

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
        from .measure.residual import floor_density

        floor = load_measurement(args.input, segment_s=args.segment, require_model=False)
        base_psd = floor_density(floor.spectrum.estimate)

    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    with task("calibrating", "hypotheses"):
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
        from .report.calibration import calibration_report

        calibration_report(res, args.report)
    commit_outputs()
    from .report.calibration import calibration_console

    print("\n".join(calibration_console(res)))
    for path in (args.json, args.report):
        if path:
            print(f"wrote {path}")
    return 0


def _calibrate_fleet(args, meas, band) -> int:
    """``calibrate --fleet``: every record fitted on its own (on Dask with --scheduler)."""
    import json

    from .measure.calibrate import calibrate_fleet
    from .track import load_track
    from .vehicles import load_vehicle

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
    client = None
    if args.scheduler:
        from .analysis.study import connect_scheduler

        client = connect_scheduler(args.scheduler)
    try:
        results = calibrate_fleet(jobs, client)
    finally:
        if client is not None:
            client.close()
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


def _version() -> str:
    from . import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="rideq", description="Frequency-domain railway ride comfort.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True
    p.add_argument("--version", action="version", version=f"rideq {_version()}")
    sl = sub.add_parser("list", help="list shipped vehicles and track spectra")
    sl.set_defaults(func=_cmd_list)
    ss = sub.add_parser("sweep", help="carbody acceleration PSDs over a range of speeds")
    ss.add_argument("--vehicle", default="shinkansen100", help="vehicle name or TOML path")
    ss.add_argument("--track", default="german-low", help="track spectrum name or path")
    ss.add_argument("--speeds", default="100:300:10", help="km/h: start:stop:step or a,b,c")
    ss.add_argument("--fmax", type=float, default=80.0, help="highest frequency [Hz]")
    ss.add_argument("--df", type=float, default=0.05, help="frequency step [Hz]")
    ss.add_argument("--locations", default=None, help="comma list of names or positions x [m]")
    ss.add_argument(
        "--out",
        default=None,
        help="netCDF output file (default sweep.nc, or sweep-N.nc if that exists; '' for none)",
    )
    ss.add_argument("--report", default=None, metavar="HTML", help="also write the HTML report")
    ss.set_defaults(func=_cmd_sweep)
    from .analysis import command as critical_command

    critical_command.add_parser(sub)
    from .report import command as report_command

    report_command.add_parser(sub)
    sc = sub.add_parser("calibrate", help="explain a measurement: residual, effect, before/after")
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
        help="measured floor record: transmissibility mode (seat vs floor)",
    )
    sc.add_argument("--json", default=None, help="write the result as JSON (docs/design.md §5)")
    sc.add_argument("--report", default=None, help="write an HTML report")
    sc.add_argument("--band", default="0.5:20", help="analysis band f_lo:f_hi [Hz]")
    sc.add_argument("--effects", default=None, help="comma list of candidate effects (default all)")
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
        help="with --fleet: dask.distributed scheduler to fit the records on in parallel",
    )
    sc.set_defaults(func=_cmd_calibrate)
    try:
        from .measure import comfort_command
    except ImportError:  # comfort CLI not available
        comfort_command = None
    if comfort_command is not None and hasattr(comfort_command, "add_parser"):
        sc = comfort_command.add_parser(sub)
        if sc is not None and sc.get_default("func") is None:
            sc.set_defaults(func=comfort_command.run)
    for name, sp in sub.choices.items():
        if name != "list":
            sp.add_argument("--force", action="store_true", help="replace existing output files")
        sp.add_argument(
            "--quiet", action="store_true", help="no progress bars (they show on a terminal only)"
        )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code (0 ok, 2 user error, 1 internal error).

    User errors — bad arguments or files (:class:`rideq.errors.InputError`) and
    errors of the operating system that describe the user's environment
    (permissions, a read-only or full disk, a name too long, …) — print one
    line on stderr and exit 2 with no output file written.  A closed stdout
    (``rideq list | head -1``) ends quietly.  Anything else is a bug in rideq.
    """
    from ._fileio import reset_inputs

    streams = sys.stdout, sys.stderr
    _prepare_streams()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)
        set_quiet(getattr(args, "quiet", False))
        reset_inputs()  # every file the command reads from here on is an input
        return _run(args)
    finally:
        reset_inputs(recording=False)
        if isinstance(sys.stdout, _ReaderMayLeave):
            sys.stdout.flush()
        if streams[0] is not None:
            sys.stdout, sys.stderr = streams


def _run(args) -> int:
    """Run the parsed command inside its output set; map errors to exit codes."""
    from ._fileio import USER_ERRNOS, Terminated, os_error_message
    from .errors import InputError
    from .model import ModelError

    outputs = None
    try:
        outputs = _declare_outputs(args)
        with outputs:
            if args.command == "sweep" and args.out:
                args.out = str(outputs.path_of("--out"))  # a default name may have moved on
            code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except (InputError, UsageError, ModelError) as exc:  # ModelError: a physically invalid
        return _user_error(str(exc))  # vehicle the user described, not a bug of rideq
    except BrokenPipeError:  # the reader of stdout has gone (`rideq list | head -1`)
        _silence_stdout()
        # quiet; but if outputs were discarded because of it, say so by the exit code
        return 0 if outputs is None or outputs.committed or not outputs.declared else 141
    except OSError as exc:
        if exc.errno in USER_ERRNOS:
            return _user_error(os_error_message(exc))
        return _internal_error()
    except Terminated as exc:
        name = signal_name(exc.signum)
        sys.stderr.write(f"rideq: terminated by {name} (no output file was written)\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("rideq: interrupted (no output file was written)\n")
        return 130
    except Exception:  # an internal error: show the cause, say where to report it
        return _internal_error()


def signal_name(signum: int) -> str:
    """``"SIGTERM"`` for 15 (the number if unknown)."""
    import signal

    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _prepare_streams() -> None:
    """The standard streams are part of the environment: a stream closed before the
    start (``rideq list >&-``, ``2>&-``: Python then has no ``sys.stdout``) is replaced by
    the null device, and text a narrow encoding cannot show (``PYTHONIOENCODING=ascii``
    and "±") is escaped rather than failing after the results were written."""
    import os

    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        if stream is None:
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))  # noqa: SIM115
            continue
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass
    if not isinstance(sys.stdout, _ReaderMayLeave):
        sys.stdout = _ReaderMayLeave(sys.stdout)


#: control characters (ESC sequences, backspace, bell, C1) in names a user gave would
#: act on the terminal: shown as "?" (newline, tab and carriage return kept)
_CONTROL = {c: "?" for c in [*range(0x00, 0x20), 0x7F, *range(0x80, 0xA0)] if c not in (9, 10, 13)}


class _ReaderMayLeave:
    """stdout whose reader may leave (``rideq critical-speeds --out t.csv | head -c 10``):
    a broken pipe sends the rest of the text to the null device and the command goes on
    to write its files, instead of ending with nothing written."""

    def __init__(self, stream) -> None:
        self._stream = stream
        self.reader_left = False

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text.translate(_CONTROL))
        except BrokenPipeError:
            self._left()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._left()
        except ValueError:  # closed
            pass

    def _left(self) -> None:
        self.reader_left = True
        _silence_stdout(self._stream)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _user_error(msg: str) -> int:
    sys.stderr.write(f"rideq: error: {' '.join(msg.split())}\n".translate(_CONTROL))
    return 2



def _silence_stdout(stream=None) -> None:
    """After EPIPE: point stdout at /dev/null so the exit flush does not fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, (stream or sys.stdout).fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
        pass


def _internal_error() -> int:
    import traceback

    from . import __version__

    traceback.print_exc()
    sys.stderr.write(
        f"rideq: internal error (a bug in rideq {__version__}, not in your input): please "
        "report it to the rideq issue tracker with the command line and the input files\n"
    )
    return 1


#: argparse destinations that name input files, with their option text
INPUT_OPTIONS = {
    "vehicle": "--vehicle",
    "track": "--track",
    "sweep": "SWEEP.nc",
    "measurement": "MEAS.csv",
    "measurements": "MEAS.csv",
    "meta": "--meta",
    "input": "--input",
}


def _declare_outputs(args):
    """The command's :class:`~rideq._fileio.OutputSet`: every output and input file."""
    from ._fileio import OutputSet

    fresh = args.command == "sweep" and args.out is None
    if fresh:  # the first free sweep[-N].nc, chosen when it is reserved
        args.out = "sweep.nc"
    if args.command == "report" and not args.out:
        args.out = str(Path(args.sweep).with_suffix(".html"))
    outputs = OutputSet(force=getattr(args, "force", False))
    for dest, option in INPUT_OPTIONS.items():
        values = getattr(args, dest, None)
        for v in values if isinstance(values, list) else [values]:
            if isinstance(v, str) and not v.strip():
                raise UsageError(f"{option}: empty name; give a file name or a shipped name")
            if isinstance(v, str):
                outputs.add_input(option, v)
                if dest.startswith("measurement") and Path(v).name:  # its default sidecar
                    outputs.add_input("sidecar", Path(v).with_suffix(".toml"))
    for dest in OUTPUT_OPTIONS:
        fresh_out = fresh and dest == "out"
        outputs.add("--" + dest.replace("_", "-"), getattr(args, dest, None), fresh=fresh_out)
    if args.command == "report":
        outputs.add_folder("--figures", getattr(args, "figures", None))
    return outputs


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
