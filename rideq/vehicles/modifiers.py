"""Model modifiers: attachments that change a declared vehicle model.

These are the building blocks of the effect library (:mod:`rideq.effects`): an
extra or changed carbody mode, a bushing in series with the dampers of a role,
a track stiffness in series with the wheel-rail contacts, scaled elements of a
role, a set conicity.  Each is an :class:`~rideq.vehicles.attachments.Attachment`
of the generic assembler, selected by declared roles and mode kinds, so a
vehicle holding them is stored and reloaded like any other (``Vehicle.to_dict``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..errors import InputError
from ..model import Body, Contact, Model, SpringDamper, beam_mode
from .attachments import Attachment

__all__ = [
    "NODE_FREQUENCY",
    "ExtraMode",
    "ModeUpdate",
    "SeriesStiffness",
    "TrackStiffness",
    "ScaleElements",
    "SetConicity",
]

#: Node mass per unit bushing stiffness for a damper in series with a bushing:
#: the internal node's own frequency is 2 kHz, so the frequency-domain error of
#: the massive-node representation is ≈ (f/2 kHz)², < 1e-4 below 20 Hz.
NODE_FREQUENCY = 2000.0


@dataclass(frozen=True)
class ExtraMode(Attachment):
    """An additional flexible carbody mode with a free–free beam shape.

    ``shape="symmetric"`` uses the first symmetric free–free bending shape of a
    beam of ``length`` [m], ``"antisymmetric"`` the first antisymmetric one;
    modal mass = carbody mass (the scaling of :func:`rideq.model.beam_mode`).
    """

    frequency: float
    damping: float
    shape: str
    length: float
    name: str = "extra_mode"

    def apply(self, model: Model, carbody: str = "carbody") -> None:
        body = model.bodies[carbody]
        n = 1 if self.shape == "symmetric" else 2
        mode = replace(
            beam_mode(n, self.length, self.frequency, self.damping, body.mass),
            name=self.name,
            role="",
        )
        model.bodies[carbody] = replace(body, modes=body.modes + (mode,))

    def describe(self) -> dict:
        return {"frequency_hz": self.frequency, "damping_ratio": self.damping, "shape": self.shape}


@dataclass(frozen=True)
class ModeUpdate(Attachment):
    """Change the frequency [Hz] and/or damping ratio [-] of an existing carbody
    mode, selected by its declared kind (``Mode.role``) or, failing that, its name."""

    mode: str
    frequency: float | None = None
    damping: float | None = None
    name: str = "mode_update"

    def apply(self, model: Model, carbody: str = "carbody") -> None:
        body = model.bodies[carbody]
        hit = [m for m in body.modes if m.role == self.mode] or [
            m for m in body.modes if m.name == self.mode
        ]
        if not hit:
            kinds = [m.role or m.name for m in body.modes]
            raise InputError(f"carbody has no mode {self.mode!r}; modes: {kinds}")
        modes = tuple(
            replace(
                m,
                frequency=self.frequency if self.frequency is not None else m.frequency,
                damping=self.damping if self.damping is not None else m.damping,
            )
            if m is hit[0]
            else m
            for m in body.modes
        )
        model.bodies[carbody] = replace(body, modes=modes)


def _with_role(model: Model, role: str, cls=SpringDamper, damped: bool = False) -> list[int]:
    """Indices of the elements of ``model`` of type ``cls`` with a declared role."""
    return [
        i
        for i, e in enumerate(model.elements)
        if isinstance(e, cls) and e.role == role and (not damped or e.c > 0)
    ]


@dataclass(frozen=True)
class SeriesStiffness(Attachment):
    """Put a bushing stiffness k_b [N/m] in series with the dampers of the
    elements of a role (default the secondary vertical suspension).

    The spring of each element stays in parallel; the damper acts through an
    internal node of mass k_b/(2π·2 kHz)² joined to the lower point by k_b.
    The force through damper and bushing in series is F = k_b·iωc/(k_b + iωc)·Δ.
    """

    stiffness: float
    role: str = "secondary_vertical"
    name: str = "series_stiffness"

    def apply(self, model: Model, carbody: str = "carbody") -> None:
        idx = _with_role(model, self.role, damped=True)
        if not idx:
            raise InputError(f"no damped {self.role} elements to put a stiffness in series with")
        m_node = self.stiffness / (2 * math.pi * NODE_FREQUENCY) ** 2
        for i in idx:
            e = model.elements[i]
            node = f"{e.name}.node"
            bp = e.b if e.b is not None else e.a
            d = e.direction if isinstance(e.direction, str) else "z"
            model.add_body(Body(node, m_node, (d,), position=(bp.x, bp.y, bp.z)))
            p_node = model.point(node, bp.x, bp.y, bp.z)
            model.elements[i] = replace(e, c=0.0)
            model.add(
                SpringDamper(e.a, p_node, e.direction, 0.0, e.c, name=f"{e.name}.damper"),
                SpringDamper(
                    p_node, e.b, e.direction, self.stiffness, 0.0, name=f"{e.name}.bushing"
                ),
            )


@dataclass(frozen=True)
class TrackStiffness(Attachment):
    """Track support stiffness k_t [N/m] per contact in series with each vertical
    wheel–rail contact: k = k_h k_t / (k_h + k_t) (the track's mass is neglected)."""

    stiffness: float
    name: str = "track_stiffness"

    def apply(self, model: Model, carbody: str = "carbody") -> None:
        idx = [i for i in _with_role(model, "wheel_rail_contact", Contact)]
        idx = [i for i in idx if model.elements[i].direction == "z"]
        if not idx:
            raise InputError("no vertical wheel-rail contacts to put a track stiffness in series")
        for i in idx:
            e = model.elements[i]
            model.elements[i] = replace(e, k=e.k * self.stiffness / (e.k + self.stiffness))


@dataclass(frozen=True)
class ScaleElements(Attachment):
    """Multiply the stiffness and/or damping of every element of a role by factors [-]
    (a damper worn or failed, a spring misprinted)."""

    role: str
    stiffness_scale: float = 1.0
    damping_scale: float = 1.0
    name: str = "scale_elements"

    def apply(self, model: Model, carbody: str = "carbody") -> None:
        idx = _with_role(model, self.role)
        if not idx:
            raise InputError(f"the vehicle has no {self.role} elements")
        for i in idx:
            e = model.elements[i]
            model.elements[i] = replace(e, k=e.k * self.stiffness_scale, c=e.c * self.damping_scale)


@dataclass(frozen=True)
class SetConicity(Attachment):
    """Set the equivalent conicity λ [-] of every creep element (worn wheels)."""

    conicity: float
    name: str = "conicity"

    def apply(self, model: Model, carbody: str = "carbody") -> None:
        idx = [i for i, e in enumerate(model.elements) if e.role == "creep"]
        if not idx:
            raise InputError("the vehicle has no wheel-rail creep elements (no conicity)")
        for i in idx:
            model.elements[i] = replace(model.elements[i], conicity=self.conicity)
