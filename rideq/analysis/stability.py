"""Stability of a vehicle and of a sweep, as data: the one stability module.

* :func:`unstable_modes` — which modes have Re λ ≥ 0 at a speed (frequency, real
  part, dominant DOFs, and whether it is *hunting*: a creep mode of a model with
  wheel–rail creep, :func:`is_creep_mode`; linear creep acts in the lateral plane
  only, so a vertical model never hunts);
* :func:`sweep_flags` — every flag of a sweep Dataset as a :class:`Flag` (kind,
  one-letter mark, the rows it marks, its numbers): unstable, undecidable,
  undamped, inaccurate, unresolved, and speeds with no track input on the band;
* :func:`hunting_speed` — :func:`rideq.analysis.critical_speed` memoised per
  vehicle definition, used by ``rideq critical-speeds``, the report's
  critical-velocity table and :func:`stability_by_choice` alike, so that a
  vehicle with one documented choice costs one scan per reading;
* :func:`stability_by_choice` — the critical speed under every reading of a
  parameter that declares readings (:class:`rideq.vehicles.families.Param`
  ``readings``: the family knows its ambiguous sources);
* :func:`hunting_readings` — the hunting speed of every reading the figures and
  tables show (the readings of :func:`stability_by_choice`, or the vehicle's
  one scan), and :func:`stable_at`, a reading's stability at given speeds read
  from its scan (no new eigen-analysis).

The words the user reads are :mod:`rideq.report.stability`'s.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "has_creep",
    "is_creep_mode",
    "unstable_modes",
    "Flag",
    "sweep_flags",
    "modelling_choices",
    "hunting_speed",
    "stability_by_choice",
    "hunting_readings",
    "stable_at",
]


#: DOF kinds of the lateral plane, the only one linear wheel-rail creep acts in
_LATERAL_DOFS = ("y", "yaw", "roll")


def has_creep(vehicle) -> bool:
    """True if the vehicle's model has linear wheel-rail creep elements."""
    from ..model.creep import KalkerCreep

    return any(isinstance(e, KalkerCreep) for e in vehicle.model().elements)


def is_creep_mode(modes, index: int, creep: bool) -> bool:
    """True for a mode of a creep model whose kinetic energy is mostly lateral-plane
    (y, yaw, roll): the kind of mode linear creep can destabilise (hunting)."""
    if not creep:
        return False
    share = sum(
        float(modes.shares[index, j])
        for j, d in enumerate(modes.dofs)
        if d.rsplit(".", 1)[-1] in _LATERAL_DOFS
    )
    return share > 0.5


def unstable_modes(vehicle, speed: float) -> list[dict]:
    """The modes of ``vehicle`` with Re λ ≥ 0 at ``speed`` [m/s], most unstable first.

    Returns
    -------
    list of dict
        ``frequency`` (damped, [Hz]), ``real`` (Re λ [1/s]), ``label`` (dominant
        DOFs), ``hunting`` (a creep mode of a model with creep, see
        :func:`is_creep_mode`).  Empty if no eigenvalue has Re λ ≥ 0 (a speed
        flagged unstable within the numerical tolerance of the check).
    """
    from .eigen import modal_analysis

    res = modal_analysis(vehicle.assemble(float(speed)))
    creep = has_creep(vehicle)
    order = np.argsort(-res.eigenvalues.real)
    return [
        {
            "frequency": float(res.damped_frequency[i]),
            "real": float(res.eigenvalues[i].real),
            "label": res.labels[i],
            "hunting": is_creep_mode(res, int(i), creep),
        }
        for i in order
        if res.eigenvalues[i].real >= 0
    ]


@dataclass(frozen=True)
class Flag:
    """A flag of a sweep, as data.

    Attributes
    ----------
    kind : ``"unstable"``, ``"undecidable"``, ``"undamped"``, ``"inaccurate"``,
        ``"unresolved"`` or ``"unexcited"``
    mark : one letter for table rows (``U``, ``?``, ``D``, ``A``, ``R``, ``N``)
    rows : bool per speed, the rows it marks
    data : its numbers: ``speeds_kmh`` (the flagged speeds), and by kind
        ``modes`` / ``error`` (unstable: :func:`unstable_modes` at the lowest),
        ``modes_hz`` (undamped, unresolved), ``residual`` and ``limit``
        (inaccurate), ``accurate_checked`` (the Dataset has ``accurate``)
    """

    kind: str
    mark: str
    rows: np.ndarray
    data: dict = field(default_factory=dict)


def _unstable_flag(vehicle, kmh, rows) -> Flag:
    data: dict = {"speeds_kmh": kmh[rows].tolist()}
    if vehicle is not None:
        try:
            data["modes"] = unstable_modes(vehicle, float(kmh[rows].min()) / 3.6)
        except Exception as exc:  # noqa: BLE001  (the description must not hide the flag)
            data["error"] = str(exc)
    return Flag("unstable", "U", rows, data)


def _bool(ds, name: str, default: np.ndarray) -> np.ndarray:
    return np.asarray(ds[name].values, dtype=bool) if name in ds.variables else default


def sweep_flags(ds, vehicle=None) -> list[Flag]:
    """Every flag of a sweep Dataset, most serious first.

    Parameters
    ----------
    ds : sweep Dataset (``stable``; ``accurate``, ``excited``, ``residual`` and the
        attrs ``undamped_modes_hz``, ``unresolved_modes_hz`` where the engine writes them)
    vehicle : the sweep's Vehicle, to find which modes are unstable (None: not found)

    Returns
    -------
    list of Flag
        ``U`` linearly unstable, ``?`` stability undecidable, ``D`` undamped mode
        (PSD peak unbounded, grid-dependent), ``A`` failed accuracy check, ``R``
        modes narrower than the frequency step, ``N`` no track input on the band.
    """
    kmh = np.asarray(ds.speed_kmh.values, dtype=float)
    stable = np.asarray(ds.stable.values, dtype=bool)
    has_acc = "accurate" in ds.variables
    acc = _bool(ds, "accurate", np.ones_like(stable))
    out: list[Flag] = []
    if (~stable & acc).any():
        out.append(_unstable_flag(vehicle, kmh, ~stable & acc))
    if (~stable & ~acc).any():
        out.append(
            Flag("undecidable", "?", ~stable & ~acc, {"speeds_kmh": kmh[~stable & ~acc].tolist()})
        )
    # the error bound (files written before it carry the residual and its limit)
    key = "error_bound" if "error_bound" in ds.variables else "residual"
    attrs = ds["accurate"].attrs if has_acc else {}
    limit = float(attrs.get("error_bound_limit", attrs.get("residual_limit", np.inf)))
    residual = (
        np.asarray(ds[key].values, dtype=float) if key in ds.variables else np.zeros(kmh.size)
    )
    failed = stable & ~acc
    undamped = str(ds.attrs.get("undamped_modes_hz", "")).strip()
    if undamped:
        rows = failed & ~(residual > limit) if has_acc else stable
        out.append(Flag("undamped", "D", rows, {"modes_hz": undamped, "accurate_checked": has_acc}))
    bad = failed & (residual > limit)
    if bad.any():
        data = {"speeds_kmh": kmh[bad].tolist(), "error_bound": float(np.nanmax(residual[bad]))}
        out.append(Flag("inaccurate", "A", bad, {**data, "limit": limit}))
    unresolved = str(ds.attrs.get("unresolved_modes_hz", "")).strip()
    if unresolved:
        rows = np.zeros(kmh.size, dtype=bool)
        out.append(Flag("unresolved", "R", rows, {"modes_hz": unresolved}))
    quiet = stable & acc & ~_bool(ds, "excited", np.ones_like(stable))
    if quiet.any():
        out.append(Flag("unexcited", "N", quiet, {"speeds_kmh": kmh[quiet].tolist()}))
    return out


# --------------------------------------------------------------------- the hunting speed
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
    from . import eigen

    key = _definition_key(vehicle, speeds)
    if key is None:
        return eigen.critical_speed(vehicle, speeds)
    hit = _HUNTING.get(key)
    if hit is None:
        hit = _HUNTING[key] = eigen.critical_speed(vehicle, speeds)
        while len(_HUNTING) > _HUNTING_SIZE:
            _HUNTING.popitem(last=False)
    else:
        _HUNTING.move_to_end(key)
    return hit


def modelling_choices(vehicle) -> list[tuple[str, object]]:
    """(name, :class:`~rideq.vehicles.families.Param`) of the vehicle's parameters that
    declare readings (documented modelling choices), in declaration order."""
    return [
        (name, p)
        for name, p in vehicle.family.params.items()
        if getattr(p, "readings", None) and name in vehicle.params
    ]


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
        One per (parameter with readings, reading): ``parameter``, ``title`` and
        ``source`` (from the family's declaration), ``value``, ``reading``,
        ``used`` (the vehicle's own value), ``speed_kmh`` [km/h] (NaN: no
        instability in the scan), ``frequency_hz`` [Hz], ``label``, ``scan_kmh``
        (low, high) [km/h], ``scan_speeds_kmh`` and ``scan_damping`` (the scan's
        speeds [km/h] and least damping ratio ζ_min [-] at each, for
        :func:`stable_at`).  Empty for a vehicle without lateral dynamics or
        without such a parameter.
    """
    if "y" not in getattr(vehicle, "directions", ()):
        return []
    out: list[dict] = []
    for name, p in modelling_choices(vehicle):
        used = vehicle.params[name]
        for value, reading in p.readings.items():
            veh = vehicle if value == used else vehicle.with_changes(**{name: value})
            cs = hunting_speed(veh, speeds)
            out.append(
                _reading_result(
                    cs,
                    parameter=name,
                    title=p.reading_title or p.description,
                    source=p.reading_source,
                    value=value,
                    reading=reading,
                    used=value == used,
                )
            )
    return out


def _reading_result(cs, **fields) -> dict:
    """The dict of one reading (:func:`stability_by_choice`) from its CriticalSpeed."""
    return {
        **fields,
        "speed_kmh": cs.speed_kmh if cs.found else float("nan"),
        "frequency_hz": cs.frequency if cs.found else float("nan"),
        "label": cs.label if cs.found else "",
        "scan_kmh": (float(cs.scan_speeds[0]) * 3.6, float(cs.scan_speeds[-1]) * 3.6),
        "scan_speeds_kmh": tuple(float(v) * 3.6 for v in cs.scan_speeds),
        "scan_damping": tuple(float(z) for z in cs.scan_damping),
    }


def hunting_readings(vehicle, speeds=None) -> list[dict]:
    """The linear hunting speed of every reading a figure or table shows.

    Parameters
    ----------
    vehicle : a :class:`~rideq.vehicles.Vehicle`
    speeds : scan grid [m/s] (default that of :func:`rideq.analysis.critical_speed`)

    Returns
    -------
    list of dict
        :func:`stability_by_choice` when the vehicle has a documented modelling
        choice; else one dict of the same keys for the vehicle as it is
        (``parameter``, ``title``, ``source`` and ``reading`` empty, ``used``
        True); empty for a vehicle without lateral dynamics (linear creep acts
        in the lateral plane only: a vertical model never hunts).  The scans are
        :func:`hunting_speed`'s, memoised: the report's critical-velocity table,
        its figures and tables and the terminal note share them.
    """
    if "y" not in getattr(vehicle, "directions", ()):
        return []
    choices = stability_by_choice(vehicle, speeds)
    if choices:
        return choices
    return [
        _reading_result(
            hunting_speed(vehicle, speeds),
            parameter="",
            title="",
            source="",
            value=None,
            reading="",
            used=True,
        )
    ]


def stable_at(result: dict, speed_kmh) -> list[bool | None]:
    """Whether a reading is linearly stable at each of ``speed_kmh`` [km/h], from its scan.

    Parameters
    ----------
    result : one dict of :func:`stability_by_choice` / :func:`hunting_readings`
    speed_kmh : speed or speeds [km/h]

    Returns
    -------
    list of (bool or None)
        True below the critical speed; False from the critical speed to the next
        scan speed (where ζ_min is known to be ≤ 0) and beyond it where ζ_min,
        interpolated linearly between the scan speeds, is ≤ 0 (a mode that
        recovers counts as stable again at the scan's resolution); None outside
        the scanned range.  No eigen-analysis is repeated.
    """
    grid = np.asarray(result["scan_speeds_kmh"], dtype=float)
    zeta = np.asarray(result["scan_damping"], dtype=float)
    crit = float(result["speed_kmh"])
    out: list[bool | None] = []
    for v in np.atleast_1d(np.asarray(speed_kmh, dtype=float)):
        v = float(v)
        if not grid[0] <= v <= grid[-1] * (1 + 1e-12):
            out.append(None)
        elif not np.isfinite(crit) or v < crit:
            out.append(True)
        else:
            after = grid[grid > crit]
            bracket_end = float(after[0]) if after.size else float(grid[-1])
            out.append(bool(v > bracket_end and np.interp(v, grid, zeta) > 0))
    return out
