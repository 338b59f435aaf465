"""Vehicles: parameter sets of a registered family, loaded from TOML files.

A vehicle file (``data/vehicles/NAME.toml``) has top-level ``name``, ``title``,
``family`` and ``source``, then parameter groups (tables) such as
``[carbody]``, each with its own ``source`` and optional ``assumption`` text,
holding the family's parameters in SI units.  Parameter names are unique
across groups, so ``Vehicle.with_changes(cs=50e3)`` addresses them flat.
An optional ``[assumptions]`` table holds free-text notes, ``[locations]``
named carbody positions x [m].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import _validate as V
from .._data import data_dir, read_toml, resolve_data_file
from ..errors import InputError, file_context
from ..model import LinearSystem, Model
from ..model.assembler import shared_build
from .attachments import Attachment, Passengers, Seat, SeatingPlan, SuspendedMass
from .families import Family, get_family

__all__ = [
    "Vehicle",
    "load_vehicle",
    "list_vehicles",
    "vehicle_from_dict",
    "encode_attachment",
    "decode_attachment",
]

_META_KEYS = {"source", "assumption", "assumptions", "notes", "confidence", "units"}


@dataclass(frozen=True)
class Vehicle:
    """A vehicle of a registered family with its parameters (SI).

    Attributes
    ----------
    name, title : identification
    family : the :class:`~rideq.vehicles.families.Family`
    params : parameter name → value (SI units, see ``family.params``)
    groups : parameter name → group (table) it came from
    sources : group → source text
    assumptions : key → assumption note
    locations : named carbody points, x or (x, y, z) [m] (``front``, ``centre``, ``rear``
        by default; see :meth:`resolve_locations`)
    path : file it was loaded from (None if built in code)
    """

    name: str
    title: str
    family: Family
    params: dict
    groups: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)
    assumptions: dict = field(default_factory=dict)
    locations: dict = field(default_factory=dict)
    path: Path | None = None
    changes: dict = field(default_factory=dict)
    attachments: tuple = ()
    seating: SeatingPlan | None = None

    # -- model ------------------------------------------------------------------
    def model(self) -> Model:
        """The generic-assembler model of this vehicle with its attachments.

        Carbody floor outputs are added by :meth:`assemble`; attachments add
        their own outputs (``"passengers.row9.z"``, ``"converter1.z"``, …).
        """
        # inside rideq.model.assembler.reuse_stamps (calibration trials) vehicles with
        # the same parameters share the built bodies and elements
        m = shared_build(
            self.family, _params_key(self.params), lambda: self.family.build(self.params)
        )
        for a in self.attachments:
            a.apply(m, self.family.carbody)
        return m

    # -- attachments -------------------------------------------------------------
    def with_attachment(self, *attachments: Attachment) -> Vehicle:
        """A new vehicle with attachments added (passengers, equipment, effects)."""
        return replace(self, attachments=self.attachments + tuple(attachments))

    def with_passengers(
        self,
        rows="all",
        model: str = "carlbom-b",
        *,
        positions: Sequence | None = None,
        masses: Sequence[float] | float | None = None,
        mass: float | None = None,
        seat: Seat | dict | None = None,
        name: str = "passengers",
        frequency: float | None = None,
        damping: float | None = None,
        alpha: float | None = None,
    ) -> Vehicle:
        """A new vehicle with seated passengers.

        Parameters
        ----------
        rows : rows of the vehicle file's seating plan: ``"all"``, ``"middle"``,
            ``"ends"``, a row number or an iterable of them (e.g. ``range(8, 12)``)
        model : passenger model: ``"carlbom-b"``, ``"carlbom-a"``, ``"nagai"``,
            ``"tomioka-takigami"``
        positions : explicit floor positions instead of rows: x, (x, y) or
            (x, y, z) [m]; ``masses`` gives the mass per position [kg]
        mass : passenger mass per seat for the seating plan [kg] (default: plan's)
        seat : a :class:`Seat` or dict(stiffness=, damping=, mass=) under each passenger
        frequency, damping, alpha : override the passenger model's parameters
        """
        seat = Seat.coerce(seat)
        if mass is not None:
            mass = V.number(mass, "mass", kind="positive", unit="kg", magnitude=True)
        if positions is not None:
            if isinstance(positions, str) or not isinstance(positions, Sequence | np.ndarray):
                raise InputError(f"positions must be a list of x, (x, y) or (x, y, z) [m], "
                                 f"got {positions!r}")  # fmt: skip
            pts = [self._point(f"passenger {i}", p) for i, p in enumerate(positions, start=1)]
            if masses is None:
                ms = [mass or 75.0] * len(pts)
            else:
                ms = V.numbers(masses, "masses", kind="positive", unit="kg", allow_scalar=True)
                if len(ms) == 1:
                    ms = ms * len(pts)
                if len(ms) != len(pts):
                    raise InputError(
                        f"masses: {len(ms)} values for {len(pts)} positions (give one or one each)"
                    )
            places = tuple(
                (f"p{i}", x, y, z, float(m))
                for i, ((x, y, z), m) in enumerate(zip(pts, ms, strict=True), 1)
            )
        else:
            if self.seating is None:
                raise InputError(
                    f"vehicle {self.name!r} has no [seating] plan; "
                    "give positions=[...] instead of rows"
                )
            places = self.seating.places(rows, mass)
        att = Passengers(
            places,
            model=model,
            seat=seat,
            name=name,
            frequency=frequency,
            damping=damping,
            alpha=alpha,
        )
        return self.with_attachment(att)

    def with_equipment(
        self,
        position: float,
        mass: float,
        frequency: float,
        damping: float,
        *,
        lateral: float = 0.0,
        height: float | None = None,
        name: str | None = None,
    ) -> Vehicle:
        """A new vehicle with a rigid mass on an elastic mount under the floor.

        Parameters
        ----------
        position : mount position x along the carbody [m]
        mass : equipment mass [kg]
        frequency : mount frequency on a rigid foundation [Hz]
        damping : mount damping ratio [-]
        lateral, height : mount y [m] and z relative to the carbody c.g. [m]
            (default: the floor height)
        name : body name (default ``equipment1``, ``equipment2``, …)
        """
        x, y, z = self._point(
            "equipment", (position, lateral) if height is None else (position, lateral, height)
        )
        names = {a.name for a in self.attachments} | set(self.model().bodies)
        if name is not None and (not isinstance(name, str) or not name or name in names):
            raise InputError(f"name {name!r}: give a new, non-empty body name (taken: "
                             f"{', '.join(sorted(names))})")  # fmt: skip
        n = sum(isinstance(a, SuspendedMass) for a in self.attachments) + 1
        return self.with_attachment(
            SuspendedMass(name or f"equipment{n}", x, mass, frequency, damping, y, z)
        )

    @property
    def directions(self) -> tuple[str, ...]:
        """Response directions the family models (``"z"``, ``"y"``)."""
        return self.family.directions

    def floor_height(self) -> float:
        """Height of the floor points above the carbody centre of gravity [m]."""
        return float(self.family.floor_height(self.params)) if self.family.floor_height else 0.0

    def geometry(self):
        """The family's declared :class:`~rideq.vehicles.families.Geometry` of this vehicle."""
        return self.family.geometry(self.params)

    def _point(self, name: str, value) -> tuple[float, float, float]:
        """(x, y, z) of a location given as x, (x, y) or (x, y, z) [m], within the carbody."""
        vals = V.numbers(value, f"location {name!r} (x, (x, y) or (x, y, z))", unit="m",
                         allow_scalar=True)  # fmt: skip
        if len(vals) > 3:
            raise InputError(
                f"location {name!r}: give x, (x, y) or (x, y, z) in metres, got {value!r}"
            )
        x = vals[0]
        y = vals[1] if len(vals) > 1 else 0.0
        z = vals[2] if len(vals) > 2 else self.floor_height()
        _within_carbody(f"location {name!r}", x, y, z, _length(self.family, self.params))
        return (x, y, z)

    def resolve_locations(
        self, locations: Mapping[str, object] | Sequence[object] | None = None
    ) -> dict[str, tuple[float, float, float]]:
        """Named carbody floor points (x, y, z) [m] for outputs.

        ``None`` → the vehicle's locations; a sequence may mix location names and
        positions (x, (x, y) or (x, y, z) in metres; named ``"x=+3.00m"`` etc.);
        a mapping gives names directly.  x is along the carbody from its centre
        (+ forward), y the lateral offset (+ left), z the height above the carbody
        centre of gravity (default: the family's floor height).  An empty
        sequence or mapping is refused: a result without output points is empty.
        """
        if locations is None:
            return {k: self._point(k, v) for k, v in self.locations.items()}
        if isinstance(locations, np.ndarray):  # positions as an array: a list of them
            locations = locations.tolist() if locations.ndim else [locations.item()]
        if isinstance(locations, str | bytes) or not isinstance(locations, Mapping | Sequence):
            raise InputError(
                f"locations must be a list of names and positions [m] or a mapping name -> "
                f"position, got {locations!r}"
            )
        if len(locations) == 0:
            raise InputError(
                f"locations is empty ({locations!r}): give at least one carbody point (a "
                f"name among {sorted(self.locations)} or a position x [m]), or None for the "
                "vehicle's own"
            )
        if isinstance(locations, Mapping):
            return {str(k): self._point(str(k), v) for k, v in locations.items()}
        names, given, points = [], [], []
        positions = [item for item in locations if not isinstance(item, str)]
        digits = _location_digits(positions)
        for item in locations:
            if isinstance(item, str):
                if item not in self.locations:
                    raise InputError(
                        f"unknown location {item!r}; known: {sorted(self.locations)} "
                        "(or give a position in metres)"
                    )
                name, point = item, self._point(item, self.locations[item])
            else:
                point = self._point(repr(item), item)
                vals = V.numbers(item, "location", unit="m", allow_scalar=True)
                name = f"x={vals[0]:+.{digits}f}m" + "".join(
                    f",{c}={v:+.{digits}f}m" for c, v in zip("yz", vals[1:], strict=False)
                )
            names.append(name)
            given.append(item)
            points.append(point)
        V.unique_names(names, "locations", given)
        return dict(zip(names, points, strict=True))

    def output_model(
        self, locations: Mapping[str, object] | Sequence[object] | None = None
    ) -> Model:
        """The model with the carbody floor outputs ``"carbody.<location>.<dir>"`` added.

        Assemble it at several speeds with ``model.assemble(speed)``: the
        speed-independent stamps are then computed once.
        """
        m = self.model()
        body = self.family.carbody
        for loc, (x, y, z) in self.resolve_locations(locations).items():
            for d in self.directions:
                m.add_output(f"{body}.{loc}.{d}", m.point(body, x, y, z), d)
        return m

    def assemble(
        self, speed: float, locations: Mapping[str, object] | Sequence[object] | None = None
    ) -> LinearSystem:
        """Assemble the LinearSystem at ``speed`` [m/s].

        Outputs are the carbody floor displacements ``"carbody.<location>.<dir>"``
        for each location (see :meth:`resolve_locations`) and modelled direction.
        """
        if not (V.is_number(speed) and math.isfinite(speed) and speed > 0):
            raise InputError(f"speed must be a positive number of m/s, got {speed!r}")
        lin = self.output_model(locations).assemble(float(speed))
        lin.meta.update({"vehicle": self.name, "family": self.family.name})
        return lin

    # -- parameters ---------------------------------------------------------------
    def with_changes(self, **params) -> Vehicle:
        """A new vehicle with parameters overridden (validated like file values).

        ``None`` removes an optional parameter (e.g. ``mode_frequencies=None``
        to derive the bending frequencies from EI instead).
        """
        new = dict(self.params)
        for k, v in params.items():
            if k not in self.family.params:
                raise InputError(
                    f"unknown parameter {k!r} for family {self.family.name!r}; "
                    f"parameters: {sorted(self.family.params)}"
                )
            if v is None:
                if self.family.params[k].required:
                    raise InputError(f"parameter {k!r} is required and cannot be removed")
                new.pop(k, None)
            else:
                new[k] = _check_value(k, v, self.family.params[k], where="with_changes()")
        _family_check(self.family, new, "with_changes()")
        return Vehicle(
            name=self.name,
            title=self.title,
            family=self.family,
            params=new,
            groups=self.groups,
            sources=self.sources,
            assumptions=self.assumptions,
            locations=dict(self.family.locations(new)) | _user_locations(self),
            path=self.path,
            changes={**self.changes, **params},
            attachments=self.attachments,
            seating=self.seating,
        )

    def describe(self):
        """Parameters as a pandas DataFrame: value, unit, description, group, source."""
        import pandas as pd

        rows = []
        for k, spec in self.family.params.items():
            if k not in self.params:
                continue
            g = self.groups.get(k, "")
            rows.append(
                {
                    "parameter": k,
                    "value": self.params[k],
                    "unit": spec.unit,
                    "description": spec.description,
                    "group": g,
                    "source": self.sources.get(g, ""),
                }
            )
        return pd.DataFrame(rows).set_index("parameter")

    def __repr__(self) -> str:
        return f"Vehicle({self.name!r}, family={self.family.name!r})"

    # -- definition round trip ------------------------------------------------------
    def to_dict(self) -> dict:
        """The full definition as plain data (JSON-able): ``Vehicle.from_dict(v.to_dict())``
        rebuilds the same vehicle — parameters, groups and sources, assumptions,
        locations, seating plan, attachments and recorded changes.

        The layout is the vehicle-file layout (top-level ``name``, ``title``,
        ``family``, ``source``; one table per parameter group) plus
        ``attachments`` (list of ``{"type": class name, ...fields}``) and ``changes``.
        """
        doc: dict = {
            "name": self.name,
            "title": self.title,
            "family": self.family.name,
            "source": self.sources.get("vehicle", ""),
        }
        for key, value in self.params.items():
            group = self.groups.get(key, _UNGROUPED)
            table = doc.setdefault(group, {})
            if group in self.sources and "source" not in table:
                table["source"] = self.sources[group]
            table[key] = _plain(value)
        doc["assumptions"] = {str(k): str(v) for k, v in self.assumptions.items()}
        doc["locations"] = {str(k): _plain(v) for k, v in self.locations.items()}
        if self.seating is not None:
            doc["seating"] = {
                k: _plain(getattr(self.seating, k))
                for k in ("rows", "pitch", "first_row_x", "seats_per_row", "seat_y", "height",
                          "passenger_mass", "source")
            }  # fmt: skip
            if not doc["seating"]["seat_y"]:
                del doc["seating"]["seat_y"]
        doc["attachments"] = [encode_attachment(a) for a in self.attachments]
        doc["changes"] = {str(k): _plain(v) for k, v in self.changes.items()}
        if self.path is not None:
            doc["origin"] = str(self.path)
        return doc

    @classmethod
    def from_dict(cls, doc: Mapping) -> Vehicle:
        """Rebuild a vehicle from :meth:`to_dict` output (validated like a vehicle file)."""
        if not isinstance(doc, Mapping):
            raise InputError(f"vehicle definition must be a mapping, got {type(doc).__name__}")
        doc = dict(doc)
        attachments = doc.pop("attachments", [])
        changes = doc.pop("changes", {})
        origin = doc.pop("origin", None)
        if not isinstance(attachments, list) or not isinstance(changes, Mapping):
            raise InputError("vehicle definition: 'attachments' must be a list, 'changes' a table")
        groups_in_doc = {k for k, v in doc.items() if isinstance(v, dict)}
        veh = vehicle_from_dict(doc)
        groups = {k: g for k, g in veh.groups.items() if g != _UNGROUPED}
        sources = {g: s for g, s in veh.sources.items() if g in groups_in_doc - {_UNGROUPED}}
        n = len(veh.attachments)  # (equipment of a vehicle-file layout come first)
        labels = [f"vehicle definition: attachment {i}" for i in range(1, n + len(attachments) + 1)]
        decoded = tuple(
            decode_attachment(a, w) for a, w in zip(attachments, labels[n:], strict=True)
        )
        veh = replace(
            veh,
            groups=groups,
            sources={"vehicle": veh.sources.get("vehicle", ""), **sources},
            attachments=veh.attachments + decoded,
            changes=dict(changes),
            path=Path(origin) if origin else None,
        )
        _check_attachments(veh, labels)  # names, points and apply, at load time
        return veh


#: table of Vehicle.to_dict() holding parameters that no file group gave
_UNGROUPED = "parameters"


def _plain(value):
    """JSON-able copy: tuples → lists, numpy scalars/arrays → Python numbers/lists."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _attachment_types() -> dict[str, type]:
    from . import modifiers  # noqa: F401  (registers the model-modifier attachments)

    todo, out = [Attachment], {"Seat": Seat}
    while todo:
        for sub in todo.pop().__subclasses__():
            out[sub.__name__] = sub
            todo.append(sub)
    return out


def encode_attachment(obj) -> dict:
    """An attachment (a frozen dataclass) as ``{"type": class name, field: value, ...}``."""
    import dataclasses

    if not dataclasses.is_dataclass(obj):
        raise InputError(f"attachment {obj!r} cannot be stored: not a dataclass")
    out = {"type": type(obj).__name__}
    for f in dataclasses.fields(obj):
        if f.init and f.compare:
            v = getattr(obj, f.name)
            out[f.name] = encode_attachment(v) if dataclasses.is_dataclass(v) else _plain(v)
    return out


#: number fields of the attachments, by field name: (kind, unit) for the shared
#: validator; any other number field is any finite number
_ATTACHMENT_NUMBERS = {
    "mass": ("positive", "kg"),
    "frequency": ("positive", "Hz"),
    "length": ("positive", "m"),
    "stiffness": ("positive", "N/m"),
    "damping": ("nonnegative", ""),
    "alpha": ("nonnegative", ""),
    "conicity": ("nonnegative", ""),
    "stiffness_scale": ("nonnegative", ""),
    "damping_scale": ("nonnegative", ""),
    "x": ("any", "m"),
    "y": ("any", "m"),
    "z": ("any", "m"),
}
#: per attachment type: a number field whose kind differs from the table above, and
#: text fields that take one of a few words
_ATTACHMENT_OVERRIDES = {("Seat", "mass"): ("nonnegative", "kg")}
_ATTACHMENT_CHOICES = {("ExtraMode", "shape"): ("symmetric", "antisymmetric")}


def _stored_fields(cls) -> dict:
    """The fields :func:`encode_attachment` stores: name → (annotation text, required)."""
    import dataclasses

    out = {}
    for f in dataclasses.fields(cls):
        if f.init and f.compare:
            t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
            required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
            out[f.name] = (t.replace(" ", ""), required)
    return out


def _attachment_field(kind: str, key: str, value, annotation: str, ctx: str):
    """One stored field of an attachment of type ``kind``, checked by its annotation."""
    if annotation.endswith("|None"):
        return None if value is None else _attachment_field(kind, key, value, annotation[:-5], ctx)
    if annotation == "float":
        k, unit = _ATTACHMENT_OVERRIDES.get((kind, key), _ATTACHMENT_NUMBERS.get(key, ("any", "")))
        return V.number(value, key, kind=k, unit=unit, where=ctx, magnitude=True)
    if annotation == "int":
        return V.integer(value, key, where=ctx)
    if annotation == "str":
        if (kind, key) in _ATTACHMENT_CHOICES:
            return V.choice(value, key, _ATTACHMENT_CHOICES[kind, key], where=ctx)
        if not isinstance(value, str) or not value.strip():
            raise InputError(f"{ctx}: {key} must be a non-empty string, got {value!r}")
        return value
    if key == "places":  # Passengers: (label, x, y, z, mass) per place
        if not isinstance(value, list | tuple) or not value:
            raise InputError(f"{ctx}: places must be a non-empty list of [label, x, y, z, mass]")
        out = []
        for j, place in enumerate(value, start=1):
            where = f"{ctx}, place {j}"
            if not isinstance(place, list | tuple) or len(place) != 5:
                raise InputError(f"{where}: must be [label, x, y, z, mass], got {place!r}")
            label = _attachment_field(kind, "label", place[0], "str", where)
            xyz = [
                V.number(v, c, unit="m", where=where)
                for c, v in zip("xyz", place[1:4], strict=True)
            ]
            mass = V.number(place[4], "mass", kind="positive", unit="kg", where=where,
                            magnitude=True)  # fmt: skip
            out.append((label, *xyz, mass))
        return tuple(out)
    types = _attachment_types()
    if annotation in types:  # a nested attachment (a Passengers' Seat)
        inner = decode_attachment(value, f"{ctx}, {key}")
        if not isinstance(inner, types[annotation]):
            raise InputError(f"{ctx}: {key} must be a {annotation}, got {type(inner).__name__}")
        return inner
    return value


def decode_attachment(doc, where: str = "stored attachment") -> Attachment:
    """Inverse of :func:`encode_attachment`, validated: a known type, its stored fields
    only, every required one given, numbers finite (positive where physical: masses,
    frequencies, stiffnesses, lengths; damping and scale factors ≥ 0), text fields
    non-empty strings — an :class:`InputError` naming ``where``, the attachment and the
    field otherwise."""
    types = _attachment_types()
    if not isinstance(doc, Mapping) or doc.get("type") not in types:
        shown = doc.get("type") if isinstance(doc, Mapping) else doc
        raise InputError(
            f"{where}: {shown!r} is not a known attachment type; known: {', '.join(sorted(types))}"
        )
    kind = doc["type"]
    name = doc.get("name")
    ctx = f"{where} ({kind}" + (f" {name!r})" if isinstance(name, str) else ")")
    fields = _stored_fields(types[kind])
    unknown = sorted(str(k) for k in doc if k != "type" and k not in fields)
    if unknown:
        raise InputError(f"{ctx}: unknown field {unknown[0]!r}; fields: {', '.join(fields)}")
    missing = [k for k, (_, required) in fields.items() if required and k not in doc]
    if missing:
        raise InputError(f"{ctx}: missing field {missing[0]!r}")
    kw = {
        k: _attachment_field(kind, k, v, fields[k][0], ctx) for k, v in doc.items() if k != "type"
    }
    try:
        return types[kind](**kw)
    except (InputError, TypeError, ValueError) as exc:
        raise InputError(f"{ctx}: {exc}") from None


def _check_attachments(veh: Vehicle, labels: Sequence[str]) -> None:
    """Each attachment of ``veh`` applied in turn to the vehicle's model, at load time:
    names of its own (not a body of the vehicle nor of an earlier attachment), mount
    and passenger points on the carbody, and whatever its ``apply`` refuses (a mode
    or an element role the vehicle lacks), as an InputError naming ``labels[i]``."""
    from ..model.system import ModelError

    if not veh.attachments:
        return
    model = veh.family.build(veh.params)
    owner = {b: "a body of the vehicle" for b in model.bodies}
    length = _length(veh.family, veh.params)
    for i, (a, label) in enumerate(zip(veh.attachments, labels, strict=True), start=1):
        name = getattr(a, "name", None)
        ctx = f"{label} ({type(a).__name__} {name!r})"
        if not isinstance(a, Attachment):
            raise InputError(f"{ctx}: not an attachment (a Seat goes inside a Passengers)")
        if name in owner:
            raise InputError(
                f"{ctx}: duplicate body name {name!r}, taken by {owner[name]}: give it a name "
                "of its own"
            )
        points = [(a.x, a.y, a.z)] if isinstance(a, SuspendedMass) else []
        points += [p[1:4] for p in a.places] if isinstance(a, Passengers) else []
        for x, y, z in points:
            _within_carbody(f"{ctx}: point", x, y, z, length)
        before = set(model.bodies)
        try:
            a.apply(model, veh.family.carbody)
        except (InputError, ModelError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"{ctx}: {exc}") from None
        for body in set(model.bodies) - before:
            owner[body] = f"attachment {i} ({name!r})"


def _location_digits(positions) -> int:
    """Decimals (2 to 6) that print every given position with a name of its own."""
    try:
        distinct = {
            tuple(V.numbers(item, "location", unit="m", allow_scalar=True)) for item in positions
        }
    except InputError:
        return 2  # reported by _point with the location's own words
    for digits in range(2, 7):
        if len({tuple(f"{v:+.{digits}f}" for v in p) for p in distinct}) == len(distinct):
            return digits
    return 6


def _user_locations(v: Vehicle) -> dict:
    default = v.family.locations(v.params)
    return {k: x for k, x in v.locations.items() if k not in default}


#: largest lateral offset |y| of a point on a carbody [m]: half the widest loading
#: gauges (about 3.5 m body width, e.g. the Russian 1520 mm gauge T profile)
MAX_HALF_WIDTH = 2.0
#: largest height |z| of a point relative to the carbody c.g. [m] (loading gauges
#: reach about 5.3 m above rail; a carbody c.g. is 1.5-2 m above rail)
MAX_HEIGHT = 5.0


def _length(family, params) -> float | None:
    """Carbody length [m] from the family's declared geometry (None if it declares none)."""
    return float(family.geometry(params).length) if family.geometry is not None else None


def _within_carbody(what: str, x: float, y: float, z: float, length: float | None) -> None:
    """Refuse a point outside the carbody: |x| <= L/2, |y| <= MAX_HALF_WIDTH, |z| <= MAX_HEIGHT."""
    half = 0.5 * float(length) if length is not None else math.inf
    if abs(x) > half + 1e-9:
        raise InputError(f"{what} at x = {x} m is outside the carbody (|x| <= {half:g} m)")
    if abs(y) > MAX_HALF_WIDTH:
        raise InputError(
            f"{what} at y = {y} m is outside the carbody (|y| <= {MAX_HALF_WIDTH:g} m)"
        )
    if abs(z) > MAX_HEIGHT:
        raise InputError(
            f"{what} at z = {z} m is outside the carbody (|z| <= {MAX_HEIGHT:g} m from its c.g.)"
        )


def _check_value(key: str, value, spec, where: str):
    """A parameter value checked against its spec (the shared validator)."""
    name = f"parameter {key!r} ({where})"
    if spec.kind == "list":
        vals = value if isinstance(value, list | tuple | np.ndarray) else [value]
        return V.numbers(vals, name, kind="nonnegative", unit=spec.unit, magnitude=True)
    if spec.kind == "int":
        return V.integer(value, name, minimum=1)
    kind = spec.kind if spec.kind in ("positive", "nonnegative") else "any"
    return V.number(value, name, kind=kind, unit=spec.unit, magnitude=True)


def _family_check(family: Family, params: dict, where: str) -> None:
    if family.check is None:
        return
    try:
        family.check(params)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None


def vehicle_from_dict(doc: dict, path: Path | None = None, name: str | None = None) -> Vehicle:
    """Build a Vehicle from a parsed vehicle document (the TOML structure)."""
    where = str(path) if path else "<dict>"
    fam_name = doc.get("family")
    if fam_name is None:
        raise InputError(f"{file_context(path, 'family') or where}: missing top-level key 'family'")
    try:
        family = get_family(str(fam_name))
    except ValueError as exc:
        raise InputError(f"{file_context(path, 'family') or where}: {exc}") from None
    params, groups, sources, assumptions = {}, {}, {}, {}
    top_source = str(doc.get("source", ""))
    for gname in ("assumptions", "locations", "seating"):
        if gname in doc and not isinstance(doc[gname], dict):
            raise InputError(
                f"{file_context(path, gname) or where}: '{gname}' must be a table [{gname}]"
            )
    for gname, table in doc.items():
        if not isinstance(table, dict) or gname in (
            "assumptions",
            "locations",
            "seating",
            "equipment",
            "changes",
        ):
            continue
        sources[gname] = str(table.get("source", top_source))
        if "assumption" in table:
            assumptions[gname] = str(table["assumption"])
        for key, value in table.items():
            if key in _META_KEYS:
                continue
            if key not in family.params:
                raise InputError(
                    f"{file_context(path, key, gname) or where}: unknown parameter {key!r} in "
                    f"[{gname}] for family {family.name!r}; parameters: {sorted(family.params)}"
                )
            if key in params:
                raise InputError(
                    f"{file_context(path, key, gname) or where}: parameter {key!r} given twice"
                )
            try:
                params[key] = _check_value(key, value, family.params[key], where="file")
            except InputError as exc:
                raise InputError(f"{file_context(path, key, gname) or where}: {exc}") from None
            groups[key] = gname
    for key, spec in family.params.items():
        if key not in params and spec.required:
            raise InputError(
                f"{where}: missing parameter {key!r} [{spec.unit}] ({spec.description})"
            )
        if key not in params and spec.default is not None:
            params[key] = spec.default
    try:
        family.check and family.check(params)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None
    for k, v in (doc.get("assumptions") or {}).items():
        assumptions[k] = str(v)
    locs = dict(family.locations(params))
    for k, v in (doc.get("locations") or {}).items():
        ctx = file_context(path, k, "locations") or where
        vals = V.numbers(v, f"location {k!r} (x or [x, y, z] in metres)", unit="m", where=ctx,
                         allow_scalar=True)  # fmt: skip
        if len(vals) > 3:
            raise InputError(f"{ctx}: location {k!r} must be x or [x, y, z] in metres")
        locs[str(k)] = vals[0] if not isinstance(v, list) else tuple(vals)
    veh = Vehicle(
        name=str(doc.get("name", name or (path.stem if path else "vehicle"))),
        title=str(doc.get("title", "")),
        family=family,
        params=params,
        groups=groups,
        sources={"vehicle": top_source, **sources},
        assumptions=assumptions,
        locations=locs,
        path=path,
        seating=_seating(doc.get("seating"), path, where),
        attachments=_equipment(doc.get("equipment"), path, where, _length(family, params)),
    )
    _check_attachments(veh, [f"{where}, [[equipment]] #{i + 1}"
                             for i in range(len(veh.attachments))])  # fmt: skip
    return veh


def _seating(table, path, where) -> SeatingPlan | None:
    """The optional [seating] table: rows, pitch, first_row_x, seats_per_row, ..."""
    if table is None:
        return None
    spec = {
        "rows": "int",
        "pitch": "positive",
        "first_row_x": "any",
        "seats_per_row": "int",
        "seat_y": "list",
        "height": "any",
        "passenger_mass": "positive",
    }
    kw = {}
    for key, value in table.items():
        if key in _META_KEYS:
            continue
        if key not in spec:
            raise InputError(
                f"{file_context(path, key, 'seating') or where}: unknown key {key!r} in [seating]; "
                f"keys: {sorted(spec)}"
            )
        kind = spec[key]
        ctx = file_context(path, key, "seating") or where
        name = f"seating {key!r}"
        if kind == "list":
            if not isinstance(value, list):
                raise InputError(f"{ctx}: seating {key!r} must be a list of metres")
            kw[key] = tuple(V.numbers(value, name, unit="m", where=ctx))
        elif kind == "int":
            kw[key] = V.integer(value, name, minimum=1, where=ctx)
        else:
            kw[key] = V.number(value, name, kind=kind, where=ctx, magnitude=True)
    for key in ("rows", "pitch", "first_row_x"):
        if key not in kw:
            raise InputError(f"{where}: [seating] needs {key!r}")
    if kw.get("seat_y") and kw.setdefault("seats_per_row", len(kw["seat_y"])) != len(kw["seat_y"]):
        raise InputError(
            f"{where}: [seating] seat_y has {len(kw['seat_y'])} values for "
            f"{kw['seats_per_row']} seats per row"
        )
    return SeatingPlan(source=str(table.get("source", "")), **kw)


_EQUIPMENT_KEYS = {"name", "position", "mass", "frequency", "damping", "lateral", "height"}


def _equipment(items, path, where, length=None) -> tuple:
    """The optional [[equipment]] array of suspended masses.

    Keys: name, position, mass, frequency, damping, and optional lateral, height;
    ``length`` is the carbody length L [m] the positions must lie within.
    """
    if items is None:
        return ()
    if not isinstance(items, list):
        raise InputError(f"{where}: 'equipment' must be an array of tables ([[equipment]])")
    out = []
    for i, item in enumerate(items, start=1):
        ctx = f"{where}, [[equipment]] #{i}"
        if not isinstance(item, dict):
            raise InputError(f"{ctx}: must be a table of position, mass, frequency, damping")
        unknown = sorted(set(item) - _EQUIPMENT_KEYS - _META_KEYS)
        if unknown:
            raise InputError(
                f"{ctx}: unknown key {unknown[0]!r}; keys: {', '.join(sorted(_EQUIPMENT_KEYS))}"
            )
        missing = [k for k in ("position", "mass", "frequency", "damping") if k not in item]
        if missing:
            raise InputError(
                f"{ctx}: missing key {missing[0]!r} (position, mass, frequency, damping)"
            )
        pos = {
            k: V.number(item.get(k, 0.0), k, unit="m", where=ctx)
            for k in ("position", "lateral", "height")
        }
        _within_carbody(f"{ctx}: position", pos["position"], pos["lateral"], pos["height"],
                        length)  # fmt: skip
        out.append(
            SuspendedMass(
                name=str(item.get("name", f"equipment{i}")),
                x=pos["position"],
                mass=V.number(
                    item["mass"], "mass", kind="positive", unit="kg", where=ctx, magnitude=True
                ),  # fmt: skip
                frequency=V.number(
                    item["frequency"],
                    "frequency",
                    kind="positive",
                    unit="Hz",
                    where=ctx,
                    magnitude=True,
                ),  # fmt: skip
                damping=V.number(
                    item["damping"], "damping", kind="nonnegative", where=ctx, magnitude=True
                ),  # fmt: skip
                y=pos["lateral"],
                z=pos["height"],
            )
        )
    return tuple(out)


def list_vehicles() -> list[str]:
    """Names of the shipped vehicles (files in data/vehicles)."""
    return sorted(p.stem for p in data_dir("vehicles").glob("*.toml"))


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load a shipped vehicle by name, or a vehicle TOML file by path.

    Raises
    ------
    InputError
        Unknown name (the message lists the shipped names), unreadable file,
        or a missing / negative / non-finite / unknown parameter (the message
        names the parameter, the file and the line).
    """
    if isinstance(name_or_path, Vehicle):
        return name_or_path
    path = resolve_data_file(name_or_path, "vehicles", "vehicle", list_vehicles)
    doc = read_toml(path, "vehicle")
    return vehicle_from_dict(doc, path=path)


def _params_key(params: Mapping) -> tuple | None:
    """A hashable exact key of a parameter dict (None if a value cannot be keyed)."""

    def freeze(v):
        if v is None or isinstance(v, (bool, int, float, str)):
            return (type(v).__name__, v)
        if isinstance(v, np.generic):
            return ("np", v.dtype.str, v.tobytes())
        if isinstance(v, np.ndarray):
            return ("nd", v.dtype.str, v.shape, v.tobytes())
        if isinstance(v, (list, tuple)):
            return (type(v).__name__, tuple(freeze(x) for x in v))
        if isinstance(v, Mapping):
            return ("map", tuple(sorted((str(k), freeze(x)) for k, x in v.items())))
        raise TypeError

    try:
        return freeze(dict(params))
    except TypeError:
        return None
