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
import os
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "main",
    "parse_speeds",
    "atomic_write",
    "build_parser",
    "COMMANDS",
    "HelpFormatter",
    "example_epilog",
]

#: BLAS threads of a command, unless the user sets them: rideq's products are thin and its
#: factorisations small, where BLAS threads bring no wall time and spin the other cores
#: (measured, alternating in one loop: a coach calibration 5.6-6.5 s wall either way, 5.8-6.3 s
#: of CPU on one thread, 10.5-11.6 s on two); commands parallelise over records and speeds
#: instead (fleets, studies).  Set before numpy is first imported (OpenBLAS reads it when it
#: loads).
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _name, _value in BLAS_THREADS.items():
    os.environ.setdefault(_name, _value)

from ._fileio import atomic_write  # noqa: E402  (re-exported)
from ._progress import set_quiet  # noqa: E402
from .commands import (  # noqa: E402
    HelpFormatter,
    UsageError,  # noqa: E402
    calibrate,
    comfort,
    compare,
    critical_speeds,
    example_epilog,
    listing,
    report,
    sweep,
)
from .commands.sweep import MAX_SPEEDS, parse_speeds  # noqa: E402, F401  (re-exported)

#: the commands, one module each (rideq/commands/), in the order of ``rideq --help``
COMMANDS = (listing, sweep, critical_speeds, comfort, report, compare, calibrate)

QUIET_HELP = (
    "no progress: neither the bar (on a terminal) nor the line per long stage with its "
    "elapsed time (on a pipe or log file)"
)

#: argparse destinations that name output files: declared to the output layer
#: (:class:`rideq._fileio.OutputSet`), never overwritten without --force
OUTPUT_OPTIONS = ("out", "report", "json", "scan_out")


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # one line, exit 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _version() -> str:
    from . import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="rideq",
        description="Frequency-domain railway ride comfort.",
        epilog=example_epilog("rideq list", "rideq sweep --vehicle icf_gs --out icf.csv")
        + "\n`rideq COMMAND --help` shows each command's options, defaults and an example.",
    )
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    sub.required = True
    p.add_argument("--version", action="version", version=f"rideq {_version()}")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    for command in COMMANDS:  # one module per command, in rideq/commands/
        command.add_parser(sub)
    for name, sp in sub.choices.items():
        sp.formatter_class = HelpFormatter  # one look: defaults shown, examples kept whole
        if name != "list":
            sp.add_argument("--force", action="store_true", help="replace existing output files")
        # SUPPRESS: a sub-command's unset --quiet leaves a global `rideq --quiet` in force
        sp.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS, help=QUIET_HELP)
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
    from .commands.outputs import check_formats
    from .errors import InputError
    from .model import ModelError

    outputs = None
    try:
        outputs = _declare_outputs(args)
        with outputs:
            check_formats(args)  # the format follows the extension, or one line (exit 2)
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
