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
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["main", "parse_speeds", "atomic_write", "build_parser", "COMMANDS"]

from ._fileio import atomic_write  # noqa: E402  (re-exported)
from ._progress import set_quiet  # noqa: E402
from .commands import (  # noqa: E402
    UsageError,  # noqa: E402
    calibrate,
    critical_speeds,
    listing,
    report,
    sweep,
)
from .commands.sweep import MAX_SPEEDS, parse_speeds  # noqa: E402, F401  (re-exported)

#: the commands, one module each (rideq/commands/), in the order of ``rideq --help``
COMMANDS = (listing, sweep, critical_speeds, report, calibrate)

#: argparse destinations that name output files: declared to the output layer
#: (:class:`rideq._fileio.OutputSet`), never overwritten without --force
OUTPUT_OPTIONS = ("out", "report", "json", "scan_out")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _version() -> str:
    from . import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="rideq", description="Frequency-domain railway ride comfort.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True
    p.add_argument("--version", action="version", version=f"rideq {_version()}")
    for command in COMMANDS:  # one module per command, in rideq/commands/
        command.add_parser(sub)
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
    from ._fileio import USER_ERRNOS, Terminated, os_error_message
    from .errors import InputError

    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    set_quiet(getattr(args, "quiet", False))
    outputs = None
    try:
        outputs = _declare_outputs(args)
        with outputs:
            if args.command == "sweep" and args.out:
                args.out = str(outputs.path_of("--out"))  # a default name may have moved on
            code = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except (InputError, UsageError) as exc:
        return _user_error(str(exc))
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


def _user_error(msg: str) -> int:
    sys.stderr.write(f"rideq: error: {' '.join(msg.split())}\n")
    return 2


def _silence_stdout() -> None:
    """After EPIPE: point stdout at /dev/null so the exit flush does not fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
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
