"""Progress of long steps: a bar on a terminal, one line per stage elsewhere.

The command line opens a :func:`task` around each long step (a *stage*); library
loops call :func:`report` (``done``, ``total``) as they go, which updates the
innermost open task and costs nothing when none is open.  So the library stays
silent when used from Python.  On stderr the CLI shows:

* on a terminal, a one-line bar ``label [####....] done/total unit`` once a stage
  has run for half a second (``_DELAY``), finished with its elapsed time;
* anywhere else (a pipe, a log file), one line when a stage ends, e.g.
  ``rideq: sweep 71 speeds … 3.2 s``, for stages that ran at least five seconds
  (``_LINE_AFTER``: not a one-speed sweep, imports included) and succeeded — a
  failed stage is told by the error line;
* nothing with ``--quiet`` (:func:`set_quiet`).

A loop of library code that counts something else than the stage it runs in
(the hunting scan inside ``rideq report``) names itself with :func:`stage`, so
that its counts are not shown as the outer stage's (``79/79 figures``).

Example (a loop in the library)::

    from .._progress import report, stage
    with stage("hunting scan", "speeds"):
        for k, item in enumerate(items):
            ...
            report(k + 1, len(items))

and in a command::

    with task("critical-speed scan", unit="speeds"):
        critical_speed(vehicle)
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = ["Bar", "report", "set_quiet", "task", "stage", "callback"]

_QUIET = False
_STACK: list[Bar] = []
_DELAY = 0.5  # seconds before a bar appears on a terminal: short steps print nothing
_LINE_AFTER = 5.0  # seconds a stage must last for its line on a non-terminal stream
_SINGULAR = {"speeds": "speed", "figures": "figure", "hypotheses": "hypothesis"}
_WIDTH = [0]  # width of the bar text last drawn (a shorter one is padded over it)


def set_quiet(quiet: bool) -> None:
    """Silence every progress bar and stage line (``--quiet``)."""
    global _QUIET
    _QUIET = bool(quiet)


def _mode(stream) -> str:
    """``"bar"`` on a terminal, ``"line"`` on any other stream, ``"off"`` when quiet."""
    if _QUIET:
        return "off"
    try:
        return "bar" if stream.isatty() else "line"
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return "line"


class Bar:
    """The progress of one stage: a bar on a terminal, one line on other streams.

    Parameters
    ----------
    label : what is running, e.g. ``"sweep"``
    unit : what is counted, e.g. ``"speeds"``
    stream : where to write (default stderr)

    Calling the bar with ``(done, total)`` records the count and, on a terminal,
    redraws it; :meth:`end` finishes the stage.
    """

    def __init__(self, label: str, unit: str = "", stream=None) -> None:
        self.label = label
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.mode = _mode(self.stream)
        self.enabled = self.mode == "bar"  # (kept: a bar is drawn)
        self.t0 = time.perf_counter()
        self.done = 0
        self.total = 0
        self.shown = False
        self.ended = False
        self.managed = False  # ended by task() (else when the count is complete)

    def __call__(self, done: int, total: int) -> None:
        self.done, self.total = int(done), int(total)
        if total <= 0 or self.ended:
            return
        if self.mode == "line" and not self.managed and done >= total:
            self.end()  # a bare callback (rideq.sweep(progress=...)): complete is the end
        if self.mode != "bar":
            return
        if not self.shown and time.perf_counter() - self.t0 < _DELAY and done < total:
            return
        self.shown = True
        width = 30
        n = int(width * min(done, total) / total)
        text = f"  {self.label} [{'#' * n}{'.' * (width - n)}] {done}/{total}{self._unit()}"
        pad = " " * max(_WIDTH[0] - len(text), 0)
        _WIDTH[0] = len(text)
        self.stream.write(f"\r{text}{pad}")
        if done >= total and not self.managed:
            self.end()
        self.stream.flush()

    def _unit(self) -> str:
        return f" {self.unit}" if self.unit else ""

    def line(self, elapsed: float) -> str:
        """The stage line, e.g. ``"rideq: sweep 71 speeds … 3.2 s"``."""
        unit = _SINGULAR.get(self.unit, self.unit) if self.total == 1 else self.unit
        count = (f" {self.total} {unit}" if unit else f" {self.total}") if self.total > 0 else ""
        return f"rideq: {self.label}{count} … {elapsed:.1f} s\n"

    def end(self, failed: bool = False) -> None:
        """Finish the stage (once): the bar's elapsed time if it was drawn; on a
        non-terminal stream the stage line, unless it failed or was short."""
        if self.ended:
            return
        self.ended = True
        elapsed = time.perf_counter() - self.t0
        try:
            if self.mode == "bar" and self.shown:
                self.stream.write(f"  {elapsed:.1f} s\n")
                _WIDTH[0] = 0
            elif self.mode == "line" and not failed and elapsed >= _LINE_AFTER:
                self.stream.write(self.line(elapsed))
            else:
                return
            self.stream.flush()
        except (OSError, ValueError):  # stderr gone: progress is never worth an error
            pass


@contextmanager
def task(label: str, unit: str = "", stream=None) -> Iterator[Bar]:
    """Open a stage that :func:`report` calls inside the block update; its line
    (non-terminal stream) is written when the block ends without an error."""
    bar = Bar(label, unit, stream)
    bar.managed = True
    _STACK.append(bar)
    failed = True
    try:
        yield bar
        failed = False
    finally:
        _STACK.remove(bar)
        bar.end(failed=failed)


@contextmanager
def stage(label: str, unit: str = "") -> Iterator[Bar | None]:
    """A named loop of library code inside the command's open stage.

    Without an open :func:`task` (the library used from Python) it does nothing.
    A loop that counts the open stage's own unit *is* that stage's loop (the
    ``critical-speeds`` command's hunting scan) and reports to it; one that counts
    something else (the hunting scan of ``rideq report``, inside the figures) gets
    a bar and line of its own, labelled ``"report: hunting scan"``.
    """
    if not _STACK or _STACK[-1].unit == unit:
        yield None
        return
    outer = _STACK[-1]
    with task(f"{outer.label}: {label}", unit, outer.stream) as bar:
        yield bar


def report(done: int, total: int) -> None:
    """Tell the innermost open :func:`task` how far a loop is (no-op without one)."""
    if _STACK:
        _STACK[-1](done, total)


def callback(label: str, unit: str = "", stream=None) -> Callable[[int, int], None]:
    """A ``progress(done, total)`` callable for APIs that take one (e.g. :func:`rideq.sweep`);
    it ends when the count is complete.  In a command prefer ``with task(...) as bar``
    and pass ``bar``: the stage then ends with the block."""
    return Bar(label, unit, stream)
