"""The command-line commands, one module per command (the ``cli`` layer).

Each module registers its sub-parser (``add_parser``) and runs it (``run``),
thin: it parses and checks options, calls the library and prints.  Printing words
come from :mod:`rideq.report`.  :mod:`rideq.cli` wires them up.
"""

from __future__ import annotations

import argparse

__all__ = ["UsageError", "HelpFormatter", "example_epilog"]


class UsageError(Exception):
    """A command-line mistake reported as one line (exit 2)."""


class HelpFormatter(argparse.HelpFormatter):
    """``--help`` that teaches: every option's default, and the example kept as written.

    An option's help gets ``(default: X)`` unless its text already names the default
    or it has none (``None``, a flag that is off); text lines indented by two spaces
    or starting with ``example`` (the epilog of each command) are printed as they are,
    so that a command line is never broken; the rest is wrapped to the terminal.
    """

    def _get_help_string(self, action) -> str:
        text = action.help or ""
        if (
            not action.option_strings  # a positional argument: required, no default
            or "default" in text.lower()
            or action.default in (None, False, "", argparse.SUPPRESS)
        ):
            return text
        return f"{text} (default: %(default)s)"

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        import textwrap

        out = []
        for line in text.splitlines():
            if line.startswith(("  ", "example")) or not line.strip():  # command lines
                out.append(indent + line)
            else:
                out.append(
                    textwrap.fill(line, width, initial_indent=indent, subsequent_indent=indent)
                )
        return "\n".join(out)


def example_epilog(*lines: str) -> str:
    """The ``example:`` epilog of a command's ``--help`` (one command line per line)."""
    return "example:\n" + "\n".join(f"  {line}" for line in lines)
