"""Stability results that hinge on a documented modelling choice, shown both ways.

Some vehicle files carry a switch between two readings of a source whose text
admits both.  When the reading changes whether (or where) the vehicle hunts,
a single "stable" is not an honest answer: :func:`stability_by_choice` computes
the linear critical speed for every reading and :func:`choice_lines` words the
result for the terminal and the report.

:func:`hunting_speed` is :func:`rideq.analysis.critical_speed` computed once per
vehicle definition in a process: the report's critical-velocity table, every
reading here and the terminal note of ``rideq sweep --report`` share one scan
per (vehicle, reading) instead of repeating it.

:data:`MODELLING_CHOICES` lists the switches (a parameter of the vehicle
family, its readings and the source of the ambiguity).
"""

from __future__ import annotations

import json
import math
from collections import OrderedDict
from dataclasses import dataclass

__all__ = [
    "MODELLING_CHOICES",
    "ModellingChoice",
    "choice_lines",
    "hunting_speed",
    "stability_by_choice",
    "stability_note",
]


@dataclass(frozen=True)
class ModellingChoice:
    """A vehicle parameter that selects between readings of an ambiguous source.

    Attributes
    ----------
    parameter : the vehicle parameter (a flag)
    title : what it decides
    readings : value → name of each reading
    source : where the ambiguity is
    """

    parameter: str
    title: str
    readings: dict
    source: str


MODELLING_CHOICES = (
    ModellingChoice(
        "lateral_track",
        "lateral track flexibility",
        {0: "literal (parallel to creep)", 1: "series (rail node under each wheel)"},
        "Sharma (2014) eqs (5)-(6): the lateral track stiffness and damping can be read "
        "as acting in parallel with creep or in series with it",
    ),
)


_HUNTING: OrderedDict = OrderedDict()
_HUNTING_SIZE = 16  # vehicle definitions kept (each entry: one scan's modal results)


def _definition_key(vehicle, speeds) -> tuple | None:
    """A key naming the vehicle's full definition and the scan grid (None: not keyable)."""
    try:
        text = json.dumps(vehicle.to_dict(), sort_keys=True)
    except (AttributeError, TypeError, ValueError):
        return None
    grid = None if speeds is None else tuple(float(v) for v in speeds)
    return (id(vehicle.family), text, grid)  # the family object too: a re-registered name


def hunting_speed(vehicle, speeds=None):
    """:func:`rideq.analysis.critical_speed` of ``vehicle``, memoised per definition.

    Parameters
    ----------
    vehicle : a :class:`~rideq.vehicles.Vehicle`
    speeds : scan grid [m/s] (default that of :func:`~rideq.analysis.critical_speed`)

    Returns
    -------
    rideq.analysis.CriticalSpeed
        The same (frozen) object for every vehicle with the same full definition
        (:meth:`~rideq.vehicles.Vehicle.to_dict`: parameters, attachments,
        changes) and grid in this process; the last 16 definitions are kept.
    """
    from ..analysis import critical_speed

    key = _definition_key(vehicle, speeds)
    if key is None:
        return critical_speed(vehicle, speeds)
    hit = _HUNTING.get(key)
    if hit is None:
        hit = _HUNTING[key] = critical_speed(vehicle, speeds)
        while len(_HUNTING) > _HUNTING_SIZE:
            _HUNTING.popitem(last=False)
    else:
        _HUNTING.move_to_end(key)
    return hit


def stability_by_choice(vehicle, speeds=None) -> list[dict]:
    """The linear critical (hunting) speed of ``vehicle`` under every reading.

    Parameters
    ----------
    vehicle : a :class:`~rideq.vehicles.Vehicle`
    speeds : scan grid [m/s] (default that of :func:`rideq.analysis.critical_speed`,
        5–200 m/s)

    Returns
    -------
    list of dict
        One per (choice the vehicle has, reading): ``choice`` (the
        :class:`ModellingChoice`), ``value``, ``reading``, ``used`` (the vehicle's
        own value), ``speed_kmh`` [km/h] (NaN: no instability in the scan),
        ``frequency_hz`` [Hz], ``label``, ``scan_kmh`` (low, high) [km/h].
        Empty for a vehicle without lateral dynamics or without such a choice.
    """
    if "y" not in getattr(vehicle, "directions", ()):
        return []
    out: list[dict] = []
    for choice in MODELLING_CHOICES:
        if choice.parameter not in vehicle.params:
            continue
        used = vehicle.params[choice.parameter]
        for value, reading in choice.readings.items():
            veh = vehicle if value == used else vehicle.with_changes(**{choice.parameter: value})
            cs = hunting_speed(veh, speeds)
            out.append(
                {
                    "choice": choice,
                    "value": value,
                    "reading": reading,
                    "used": value == used,
                    "speed_kmh": cs.speed_kmh if cs.found else float("nan"),
                    "frequency_hz": cs.frequency if cs.found else float("nan"),
                    "label": cs.label if cs.found else "",
                    "scan_kmh": (float(cs.scan_speeds[0]) * 3.6, float(cs.scan_speeds[-1]) * 3.6),
                }
            )
    return out


def _result(r: dict) -> str:
    if math.isfinite(r["speed_kmh"]):
        return f"hunts at {r['speed_kmh']:.1f} km/h ({r['frequency_hz']:.2f} Hz, {r['label']})"
    lo, hi = r["scan_kmh"]
    return f"no linear instability in {lo:.0f}–{hi:.0f} km/h"


def choice_lines(results: list[dict]) -> list[str]:
    """One line per choice whose readings disagree on stability, naming both results.

    Choices whose readings agree (both stable, or critical speeds within 1 %) give
    a line saying the result does not depend on them.
    """
    lines = []
    by: dict[str, list[dict]] = {}
    for r in results:
        by.setdefault(r["choice"].parameter, []).append(r)
    for param, rs in by.items():
        c = rs[0]["choice"]
        speeds = [r["speed_kmh"] for r in rs]
        finite = [v for v in speeds if math.isfinite(v)]
        agree = (not finite) or (len(finite) == len(speeds) and max(finite) <= 1.01 * min(finite))
        parts = "; ".join(
            f"{r['reading']}{' [used]' if r['used'] else ''}: {_result(r)}" for r in rs
        )
        if agree:
            lines.append(f"Stability does not depend on the {c.title} ({param}): {parts}.")
        else:
            lines.append(
                f"Stability depends on a modelling choice, the {c.title} ({param}; "
                f"{c.source}): {parts}."
            )
    return lines


def stability_note(vehicle, speeds=None) -> list[str]:
    """Lines for the terminal: the stability result under every documented reading.

    Empty when the vehicle has no such choice (or no lateral dynamics); otherwise
    one line per choice (:func:`choice_lines`), prefixed ``"note: "``.
    """
    return [f"note: {ln}" for ln in choice_lines(stability_by_choice(vehicle, speeds))]
