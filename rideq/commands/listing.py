"""``rideq list``: the shipped vehicles and track spectra."""

from __future__ import annotations

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``list``; returns the parser."""
    p = subparsers.add_parser("list", help="list shipped vehicles and track spectra")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Print the shipped vehicles and tracks; returns 0."""
    from ..track import list_tracks, load_track
    from ..vehicles import list_vehicles, load_vehicle

    print("vehicles:")
    for n in list_vehicles():
        print(f"  {n:<16} {load_vehicle(n).title}")
    print("tracks:")
    for n in list_tracks():
        t = load_track(n)
        print(f"  {n:<16} {t.title}  [{', '.join(t.types)}]")
    return 0
