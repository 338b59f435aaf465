"""Registry of vehicle families.

A family turns a flat set of named parameters (SI units) into a
:class:`~rideq.model.Model` with the generic assembler.  Each family declares
its parameters once — unit, meaning, whether required, allowed range — and
that declaration drives file validation, ``Vehicle.with_changes`` and reports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..model import Model

__all__ = ["Param", "Geometry", "Family", "FAMILIES", "register_family", "get_family"]


@dataclass(frozen=True)
class Geometry:
    """What consumers outside the family may know of a vehicle's layout, declared by
    every family (:meth:`rideq.vehicles.Vehicle.geometry`): effects, critical
    velocities, figures and the location checks read these, never the family's
    parameter names.

    Attributes
    ----------
    length : carbody length [m]
    pivots : x of the bogie pivots, leading first [m]
    wheels : x of the wheelsets, leading first [m]
    floor_height : floor height above the carbody centre of gravity [m]
    wheel_radius : nominal rolling radius [m] (None when the family has none)
    """

    length: float
    pivots: tuple[float, ...]
    wheels: tuple[float, ...]
    floor_height: float = 0.0
    wheel_radius: float | None = None

    @property
    def bogie_distance(self) -> float:
        """Distance p between the leading and the trailing pivot [m] (2 l_b; 0 with
        fewer than two pivots): the bogie-base filter |cos(πfp/V)| of Diana et al.
        (2002) eq. 13."""
        return float(self.pivots[0] - self.pivots[-1]) if len(self.pivots) > 1 else 0.0

    @property
    def wheelbase(self) -> float:
        """Bogie wheelbase w [m] (2 l_w): the spread of the wheelsets nearest the
        leading pivot (0 for a single wheelset per pivot, or no pivots)."""
        if not self.pivots or not self.wheels:
            return 0.0
        lead = [
            x
            for x in self.wheels
            if min(range(len(self.pivots)), key=lambda i: abs(x - self.pivots[i])) == 0
        ]
        return float(max(lead) - min(lead)) if lead else 0.0


@dataclass(frozen=True)
class Param:
    """Declaration of one vehicle parameter.

    ``kind`` is ``"positive"`` (> 0), ``"nonnegative"`` (≥ 0), ``"list"``
    (non-empty list of numbers ≥ 0), ``"int"`` (integer ≥ 1) or ``"any"``.

    A parameter that switches between readings of a source whose text admits
    several (a documented modelling choice) declares them: ``readings`` value →
    name of each reading, ``reading_title`` what the choice decides and
    ``reading_source`` where the ambiguity is.  Stability is then computed under
    every reading (:func:`rideq.analysis.stability.stability_by_choice`).
    """

    unit: str
    description: str
    required: bool = True
    kind: str = "positive"
    default: object = None
    readings: dict | None = None
    reading_title: str = ""
    reading_source: str = ""


@dataclass(frozen=True)
class Family:
    """A vehicle family: parameter declarations, a model builder and locations.

    ``locations(params)`` gives the default named floor points (x, or (x, y, z))
    [m]; ``floor_height(params)`` the default height z of floor points above the
    carbody centre of gravity [m]; ``directions`` the response directions output.
    """

    name: str
    description: str
    params: dict[str, Param]
    build: Callable[[dict], Model]
    locations: Callable[[dict], dict[str, float]]
    directions: tuple[str, ...]
    carbody: str = "carbody"
    check: Callable[[dict], None] | None = None
    floor_height: Callable[[dict], float] | None = None  # floor above carbody c.g. [m]
    geometry: Callable[[dict], Geometry] | None = None  # the layout effects select by


FAMILIES: dict[str, Family] = {}


def register_family(family: Family) -> Family:
    """Register a family under its name (used by the vehicle-file loader)."""
    FAMILIES[family.name] = family
    return family


def get_family(name: str) -> Family:
    """Look up a family; ValueError listing the known names if unknown."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(
            f"unknown vehicle family {name!r}; known families: {sorted(FAMILIES)}"
        ) from None
