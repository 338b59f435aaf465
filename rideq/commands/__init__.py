"""The command-line commands, one module per command (the ``cli`` layer).

Each module registers its sub-parser (``add_parser``) and runs it (``run``),
thin: it parses and checks options, calls the library and prints.  Printing words
come from :mod:`rideq.report`.  :mod:`rideq.cli` wires them up.
"""


class UsageError(Exception):
    """A command-line mistake reported as one line (exit 2)."""
