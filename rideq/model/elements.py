"""Force elements of the generic assembler.

Every element writes ("stamps") its contribution into the global matrices
through a :class:`Stamp`.  Elements see points only through their
displacement rows T (u = T q), so rigid and flexible bodies are treated alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

__all__ = ["Point", "Stamp", "Element", "SpringDamper", "Contact", "PointMass", "AXES", "ROLES"]

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}

#: Declared roles of force elements.  Effects and analyses select elements by
#: role, never by the names one vehicle family happens to use.
ROLES: tuple[str, ...] = (
    "primary_vertical",
    "primary_lateral",
    "primary_longitudinal",
    "secondary_vertical",
    "secondary_lateral",
    "secondary_longitudinal",
    "carbody_bolster",
    "wheel_rail_contact",
    "track",
    "creep",
    "attachment",
)


@dataclass(frozen=True)
class Point:
    """A point fixed to a body, at vehicle coordinates (x, y, z) [m]."""

    body: str
    x: float
    y: float = 0.0
    z: float = 0.0
    name: str = ""


class Stamp(Protocol):
    """What elements may write into during assembly (see Model.assemble)."""

    speed: float

    def row(
        self, point: Point | None, direction: str | tuple[float, float, float]
    ) -> np.ndarray: ...

    def add_stiffness(self, a: np.ndarray, b: np.ndarray, value: float) -> None: ...

    def add_damping(self, a: np.ndarray, b: np.ndarray, value: float) -> None: ...

    def add_mass(self, a: np.ndarray, b: np.ndarray, value: float) -> None: ...

    def add_input(
        self, wheel: int, kind: str, force_row: np.ndarray, k: float, c: float
    ) -> None: ...


class Element:
    """Base class: override :meth:`stamp`.  ``role`` is one of :data:`ROLES` (or
    empty) and tells effects what the element is.  ``symmetric`` is False for elements
    (creep) whose matrices are legitimately non-symmetric.  The assembler
    caches the stamps of elements that declare ``speed_dependent = False``
    between speeds; the default (True) is the safe choice for a new element.
    ``rows_only = True`` declares that the element's vectors are formed from
    ``st.row`` rows alone (sums and multiples of them): inside
    :func:`rideq.model.assembler.reuse_stamps` its recorded stamps are then
    re-used by models holding it on the same bodies (default False: re-stamped)."""

    name: str = ""
    role: str = ""
    symmetric: bool = True
    speed_dependent = True
    rows_only = False

    def stamp(self, st: Stamp) -> None:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class SpringDamper(Element):
    """Linear spring k [N/m] and viscous damper c [N s/m] in parallel, acting
    along ``direction`` between point ``a`` and point ``b`` (``None`` = ground).

    Contributes k·(T_a − T_b)ᵀ(T_a − T_b) to K and likewise c to C.
    """

    speed_dependent = False
    rows_only = True

    a: Point
    b: Point | None
    direction: str | tuple[float, float, float]
    k: float
    c: float = 0.0
    name: str = ""
    role: str = ""
    symmetric: bool = field(default=True, init=False)

    def stamp(self, st: Stamp) -> None:
        t = st.row(self.a, self.direction) - st.row(self.b, self.direction)
        st.add_stiffness(t, t, self.k)
        st.add_damping(t, t, self.c)


@dataclass
class Contact(Element):
    """Wheel–rail contact: a spring k [N/m] and damper c [N s/m] along
    ``direction`` from a point on a wheelset to the rail, whose displacement is
    the track input  r = Σ_kind gain_kind · r_kind(wheel).

    ``gains`` maps irregularity types (``"vertical"``, ``"cross_level"``, …) to
    the rail displacement per unit irregularity [m/m or m/rad].  The element
    adds k TᵀT to K, c TᵀT to C and input columns k·gain·Tᵀ (displacement) and
    c·gain·Tᵀ (velocity) for each (wheel, kind) channel.
    """

    speed_dependent = False
    rows_only = True

    point: Point
    direction: str | tuple[float, float, float]
    k: float
    c: float
    wheel: int
    gains: dict[str, float]
    name: str = ""
    role: str = ""
    symmetric: bool = field(default=True, init=False)

    def stamp(self, st: Stamp) -> None:
        t = st.row(self.point, self.direction)
        st.add_stiffness(t, t, self.k)
        st.add_damping(t, t, self.c)
        for kind, g in self.gains.items():
            st.add_input(self.wheel, kind, t, self.k * g, self.c * g)


@dataclass
class PointMass(Element):
    """A mass m [kg] rigidly attached at ``point``, moving with it along ``directions``.

    Adds m·TᵀT to M for each direction (the kinetic energy ½m u̇² of the
    point), so it loads the body's rigid and flexible DOFs exactly.
    """

    speed_dependent = False
    rows_only = True

    point: Point
    mass: float
    directions: tuple[str, ...] = ("z",)
    name: str = ""
    role: str = ""
    symmetric: bool = field(default=True, init=False)

    def stamp(self, st: Stamp) -> None:
        for d in self.directions:
            t = st.row(self.point, d)
            st.add_mass(t, t, self.mass)
