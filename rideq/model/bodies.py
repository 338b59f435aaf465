"""Bodies, their degrees of freedom and flexible modes.

A body has a reference point (its centre of gravity) at vehicle coordinates
(x, y, z): x along the vehicle from the carbody centre, positive forward
(towards wheelset 1), y to the left, z up.  Rigid-body DOFs are chosen from
``x, y, z`` (translations of the reference point [m]) and ``roll, pitch, yaw``
(small rotations about the x, y and z axes [rad], right-handed).  A point at
arm r = (rx, ry, rz) from the reference point moves by

    u = (x, y, z) + (roll, pitch, yaw) × r,  i.e.
    ux = x + pitch·rz − yaw·ry,   uy = y + yaw·rx − roll·rz,   uz = z + roll·ry − pitch·rx

so a positive pitch lowers the front (rx > 0) of a body.  Flexible modes add
modal DOFs q_k with a shape giving the displacement of a point in one
direction: u_dir += Φ_k(point)·q_k.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .beam import free_free_shape

__all__ = ["RIGID_DOFS", "Body", "Mode", "beam_mode", "tabulated_mode"]

RIGID_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
DIRECTIONS = ("x", "y", "z")


@dataclass(frozen=True)
class Mode:
    """A flexible mode of a body with modal mass, frequency and damping.

    Parameters
    ----------
    name : DOF name suffix, e.g. ``"bend1"``
    frequency : undamped natural frequency [Hz]
    damping : modal damping ratio [-]
    modal_mass : generalised mass ∫ρΦ² [kg]
    direction : direction of the modal displacement, ``"x"``, ``"y"`` or ``"z"``
    shape : callable Φ(rx, ry, rz) → displacement per unit modal coordinate [-],
        with the arm measured from the body reference point [m]
    kind : free text (``"free-free Euler-Bernoulli"``, ``"tabulated"``) for reports
    role : the mode's declared kind, e.g. ``"vertical_bending_1"``, ``"torsion_1"``,
        ``"lateral_bending_1"`` (empty when unknown); effects select modes by it
    """

    name: str
    frequency: float
    damping: float
    modal_mass: float
    direction: str
    shape: Callable[[float, float, float], float]
    kind: str = ""
    role: str = ""

    @property
    def stiffness(self) -> float:
        """Modal stiffness m_q ω² [N/m]."""
        return self.modal_mass * (2 * np.pi * self.frequency) ** 2

    @property
    def damping_coefficient(self) -> float:
        """Modal damping coefficient 2ζω m_q [N s/m]."""
        return 2 * self.damping * 2 * np.pi * self.frequency * self.modal_mass


_BEND_WORD = {"z": "vertical", "y": "lateral", "x": "longitudinal"}


def beam_mode(
    n: int, length: float, frequency: float, damping: float, modal_mass: float, direction: str = "z"
) -> Mode:
    """The n-th free–free Euler–Bernoulli bending mode of a beam body.

    The shape is :func:`rideq.model.beam.free_free_shape` of the longitudinal
    arm rx, normalised to (1/L)∫Φ² = 1, so ``modal_mass`` is the beam mass [kg]
    for a uniform beam.  ``frequency`` [Hz] and ``damping`` [-] are given (they
    may come from EI or from measurement).
    """

    def shape(rx: float, ry: float = 0.0, rz: float = 0.0, _n=n, _L=length) -> float:
        return float(free_free_shape(_n, _L, rx))

    return Mode(
        name=f"bend{n}",
        frequency=frequency,
        damping=damping,
        modal_mass=modal_mass,
        direction=direction,
        shape=shape,
        kind="free-free Euler-Bernoulli",
        role=f"{_BEND_WORD[direction]}_bending_{n}",
    )


def tabulated_mode(
    name: str,
    positions: Sequence[float],
    values: Sequence[float],
    frequency: float,
    damping: float,
    modal_mass: float,
    direction: str = "z",
) -> Mode:
    """A mode given by its shape tabulated along the body (cubic interpolation).

    Parameters
    ----------
    positions : longitudinal arms rx of the tabulated points, increasing [m]
    values : shape values at those points [-]
    """
    from scipy.interpolate import CubicSpline

    xs = np.asarray(positions, dtype=float)
    ys = np.asarray(values, dtype=float)
    if xs.ndim != 1 or xs.size != ys.size or xs.size < 2 or np.any(np.diff(xs) <= 0):
        raise ValueError(f"mode {name!r}: positions must be increasing and match values")
    spline = CubicSpline(xs, ys, bc_type="natural" if xs.size > 2 else "not-a-knot")

    def shape(rx: float, ry: float = 0.0, rz: float = 0.0) -> float:
        return float(spline(rx))

    return Mode(name, frequency, damping, modal_mass, direction, shape, kind="tabulated")


@dataclass(frozen=True)
class Body:
    """A rigid or flexible body.

    Parameters
    ----------
    name : unique body name, used as DOF prefix (``"carbody.z"``)
    mass : [kg]
    dofs : rigid DOFs of the body, a subset of ``RIGID_DOFS``
    inertia : principal moments of inertia about the reference point,
        keys ``roll``, ``pitch``, ``yaw`` [kg m²]; required for each rotational DOF
    position : (x, y, z) of the reference point in vehicle coordinates [m]
    modes : flexible modes (modal DOFs appended after the rigid DOFs)
    """

    name: str
    mass: float
    dofs: tuple[str, ...] = ("z",)
    inertia: dict[str, float] = field(default_factory=dict)
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    modes: tuple[Mode, ...] = ()

    def __post_init__(self) -> None:
        for d in self.dofs:
            if d not in RIGID_DOFS:
                raise ValueError(f"body {self.name!r}: unknown DOF {d!r}; use {RIGID_DOFS}")
            if d in ("roll", "pitch", "yaw") and not self.inertia.get(d, 0.0) > 0:
                raise ValueError(f"body {self.name!r}: DOF {d!r} needs a positive inertia")
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"body {self.name!r}: mass must be positive and finite")
        for m in self.modes:
            if m.direction not in DIRECTIONS:
                raise ValueError(f"body {self.name!r}, mode {m.name!r}: bad direction")

    @functools.cached_property
    def dof_names(self) -> tuple[str, ...]:
        """Qualified DOF names: rigid DOFs then modes (computed once per body)."""
        return tuple(f"{self.name}.{d}" for d in self.dofs) + tuple(
            f"{self.name}.{m.name}" for m in self.modes
        )

    def mass_diagonal(self) -> np.ndarray:
        """Diagonal of the body mass matrix in DOF order [kg, kg m²]."""
        vals = [self.mass if d in DIRECTIONS else self.inertia[d] for d in self.dofs]
        vals += [m.modal_mass for m in self.modes]
        return np.asarray(vals, dtype=float)

    def displacement_coefficients(
        self, arm: tuple[float, float, float], direction: str
    ) -> np.ndarray:
        """Coefficients c such that u_direction(point) = c · q_body.

        Parameters
        ----------
        arm : (rx, ry, rz) of the point from the body reference point [m]
        direction : ``"x"``, ``"y"`` or ``"z"``
        """
        rx, ry, rz = arm
        # rows: d u_dir / d dof, from u = t + θ × r
        table = {
            "x": {"x": 1.0, "pitch": rz, "yaw": -ry},
            "y": {"y": 1.0, "yaw": rx, "roll": -rz},
            "z": {"z": 1.0, "roll": ry, "pitch": -rx},
        }[direction]
        coeffs = [table.get(d, 0.0) for d in self.dofs]
        coeffs += [m.shape(rx, ry, rz) if m.direction == direction else 0.0 for m in self.modes]
        return np.asarray(coeffs, dtype=float)
