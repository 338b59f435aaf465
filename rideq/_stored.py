"""The vehicle and track definitions stored in a result, and rebuilt from it.

A sweep Dataset carries, as JSON text attributes, the full definition of the
vehicle it was computed with (:meth:`rideq.vehicles.Vehicle.to_dict`:
parameters, locations, seating, attachments, changes) and of the track
(:func:`rideq.track.loader.track_definition`: the file text, factor and band),
so a report or a later analysis uses exactly what was computed — never a file
of the same name found elsewhere.
"""

from __future__ import annotations

import json

from .errors import InputError

__all__ = ["VEHICLE_ATTR", "TRACK_ATTR", "definition_attrs", "stored_vehicle", "stored_track"]

VEHICLE_ATTR = "vehicle_definition"
TRACK_ATTR = "track_definition"


def definition_attrs(vehicle, track) -> dict[str, str]:
    """``{VEHICLE_ATTR: json, TRACK_ATTR: json}`` for a Dataset's attrs ('' if not storable)."""
    from .track.loader import track_definition

    tdef = track_definition(track)
    return {
        VEHICLE_ATTR: json.dumps(vehicle.to_dict(), allow_nan=False),
        TRACK_ATTR: json.dumps(tdef, allow_nan=False) if tdef is not None else "",
    }


def _load(attrs, key: str):
    text = attrs.get(key, "")
    if not isinstance(text, str):
        raise InputError(f"stored {key} must be JSON text, not {type(text).__name__}")
    if not text:
        return None
    try:
        return json.loads(text)
    except RecursionError:
        raise InputError(f"stored {key} is nested too deeply") from None
    except (TypeError, ValueError) as exc:
        raise InputError(f"stored {key} is not valid JSON: {exc}") from None


def stored_vehicle(attrs):
    """The Vehicle stored in ``attrs`` (a Dataset's), or None if there is none."""
    from .vehicles import Vehicle

    doc = _load(attrs, VEHICLE_ATTR)
    return None if doc is None else _rebuild(Vehicle.from_dict, doc, VEHICLE_ATTR)


def stored_track(attrs):
    """The TrackSpectrum stored in ``attrs``, or None if there is none."""
    from .track.loader import track_from_definition

    doc = _load(attrs, TRACK_ATTR)
    return None if doc is None else _rebuild(track_from_definition, doc, TRACK_ATTR)


def _rebuild(build, doc, key: str):
    """``build(doc)``; a tampered definition (wrong types or keys anywhere inside) is an
    InputError naming the attribute, never a traceback."""
    try:
        return build(doc)
    except InputError as exc:
        raise InputError(f"stored {key}: {exc}") from None
    except (KeyError, TypeError, ValueError, AttributeError, IndexError, RecursionError) as exc:
        raise InputError(
            f"stored {key} is not a valid definition ({type(exc).__name__}: {exc})"
        ) from None
