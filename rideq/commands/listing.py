"""``rideq list [SECTION]``: what rideq ships — vehicles, tracks, effects, parameter sets,
measurement records — and, with ``--vehicle NAME``, a vehicle's locations.

Each section is read from the library's own registry, never from a copy: the
vehicle and track files (:func:`rideq.list_vehicles`, :func:`rideq.list_tracks`),
the effect library's registry (imported in :func:`_effect_registry` only), the
weighting table of :mod:`rideq.comfort` (:func:`parameter_sets`) and the records
in ``data/measured/`` with their sidecars.
"""

from __future__ import annotations

from . import example_epilog

__all__ = ["add_parser", "run", "SECTIONS", "parameter_sets"]

#: the sections, in the order ``rideq list`` prints them
SECTIONS = ("vehicles", "tracks", "effects", "parameter-sets", "records")


def add_parser(subparsers):
    """Register ``list``; returns the parser."""
    p = subparsers.add_parser(
        "list",
        help="list shipped vehicles, tracks, effects, EN 12299 parameter sets and records",
        description="List what rideq ships: vehicles (with their modelled directions), track "
        "spectra, the effects `rideq calibrate --effects` can fit, the EN 12299 parameter "
        "sets of `--parameter-set`, and the measurement records in data/measured/.",
        epilog=example_epilog(
            "rideq list",
            "rideq list effects",
            "rideq list vehicles --vehicle icf_gs",
        ),
    )
    p.add_argument(
        "section",
        nargs="?",
        choices=SECTIONS,
        metavar="SECTION",
        help=f"one of {', '.join(SECTIONS)} (default: all, each under its heading)",
    )
    p.add_argument(
        "--vehicle",
        default=None,
        metavar="NAME",
        help="also list this vehicle's locations (name or TOML path) for `sweep --locations` "
        "(default: none)",
    )
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    """Print the chosen section (all without one); returns 0."""
    section = getattr(args, "section", None)
    vehicle = getattr(args, "vehicle", None)
    if section is None and vehicle is not None:
        chosen: tuple[str, ...] = ()  # `rideq list --vehicle X`: that vehicle only
    else:
        chosen = SECTIONS if section is None else (section,)
    printers = {
        "vehicles": _vehicles,
        "tracks": _tracks,
        "effects": _effects,
        "parameter-sets": _parameter_sets,
        "records": _records,
    }
    for k, name in enumerate(chosen):
        if k:
            print()
        print(f"{name}:")
        printers[name]()
    if vehicle is not None:
        if chosen:
            print()
        _locations(vehicle)
    return 0


def _vehicles() -> None:
    from ..vehicles import list_vehicles, load_vehicle
    from .sweep import speed_range

    names = list_vehicles()
    w = max(map(len, names), default=0)
    for n in names:
        v = load_vehicle(n)
        rng = speed_range(v)
        speeds = f"; sweep {rng[0]:g}-{rng[1]:g} km/h" if rng else ""
        print(f"  {n:<{w}}  {v.title}  [{', '.join(v.directions)}{speeds}]")


def _tracks() -> None:
    from ..track import list_tracks, load_track

    names = list_tracks()
    w = max(map(len, names), default=0)
    for n in names:
        t = load_track(n)
        print(f"  {n:<{w}}  {t.title}  [{', '.join(t.types)}]")


def _effect_registry() -> dict:
    """The effect library's registry, name → effect (the one import of the effect module)."""
    from ..effects import EFFECTS  # the effect library's own layer, rideq/effects/

    return EFFECTS


def _effects() -> None:
    for name, eff in _effect_registry().items():
        params = ", ".join(
            f"{k} [{p.unit}]" if p.unit not in ("", "-") else k for k, p in eff.params.items()
        )
        print(f"  {name:<24} {eff.description}")
        if params:
            print(f"  {'':<24} fitted: {params}")


def parameter_sets(standard: str = "EN 12299", weighting: str = "Wb") -> list[dict]:
    """The parameter sets of a weighting that :mod:`rideq.comfort` knows, default first.

    Each is the weighting table's entry (``parameter_set``, ``default``,
    ``confidence``, ``description``, ``assumption``, …).  ``--parameter-set``
    chooses among the EN 12299 sets of Wb, the vertical weighting (the horizontal
    Wd has one set).
    """
    from ..comfort import list_weightings, normalize_standard

    std, _ = normalize_standard(standard)
    sets = [w for w in list_weightings() if w["standard"] == std and w["name"] == weighting]
    return sorted(sets, key=lambda w: not w["default"])


def _parameter_sets() -> None:
    for w in parameter_sets():
        mark = "default, " if w["default"] else ""
        print(
            f"  {w['parameter_set']:<24} [{mark}{w['confidence']}] {w['name']}: {w['description']}"
        )
    print("  (sweep and report: --parameter-set NAME; comfort: --parameter-set NAME)")


def _records() -> None:
    from .._data import data_dir
    from ..measure.io import read_sidecar

    folder = data_dir("measured")
    print(f"  (in {folder})")
    for csv in sorted(folder.glob("*.csv")):
        side = csv.with_suffix(".toml")
        meta = read_sidecar(side) if side.is_file() else None
        if meta is None:
            print(f"  {csv.name:<40} columns {_header(csv)}")
            continue
        what = [meta.vehicle or "no vehicle", meta.track or "no track"]
        if meta.speed_kmh is not None:
            what.append(f"{_speed_text(meta.speed_kmh)} km/h")
        if getattr(meta, "position_m", None) is not None:
            what.append(f"x = {meta.position_m:g} m")
        if getattr(meta, "direction", None):
            what.append(f"direction {meta.direction}")
        print(f"  {csv.name:<40} {', '.join(what)}")
        print(f"  {'':<40} columns {_header(csv)}" + (f"; {meta.notes}" if meta.notes else ""))


def _header(csv) -> str:
    """The column names of a record (its first line)."""
    with open(csv, encoding="utf-8") as fh:
        return ", ".join(c.strip() for c in fh.readline().split(","))


def _speed_text(speed) -> str:
    try:
        return f"{float(speed):g}"
    except (TypeError, ValueError):  # a speed profile
        return "varying"


def _locations(name: str) -> None:
    from ..vehicles import load_vehicle

    v = load_vehicle(name)
    print(f"locations of {v.name} (x along the car, y to the left, z up; [m]):")
    for loc, (x, y, z) in v.resolve_locations(None).items():
        print(f"  {loc:<12} x = {x:8.3f}  y = {y:7.3f}  z = {z:7.3f}")
    print(f"  directions modelled: {', '.join(v.directions)}; any x [m] is also accepted")
    from .sweep import speed_range

    rng = speed_range(v)
    if rng is not None:
        print(f"speeds of `rideq sweep` without --speeds: {rng[0]:g}:{rng[1]:g}:{rng[2]:g} km/h")
        if rng[3]:
            print(f"  source: {rng[3]}")
