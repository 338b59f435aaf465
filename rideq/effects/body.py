"""Carbody-side effects: a suspended mass, passengers, a seat, flexible modes."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..vehicles.attachments import Passengers, SuspendedMass
from ..vehicles.modifiers import ExtraMode, ModeUpdate
from .registry import Effect, FitContext, FitParam, _mode_choices, _needs, register


def _apply_suspended_mass(vehicle, track, p, ctx):
    att = SuspendedMass(
        "effect_mass",
        float(p["position_m"]),
        float(p["mass_kg"]),
        float(p["frequency_hz"]),
        float(p["damping_ratio"]),
        0.0,
        vehicle.floor_height(),
    )
    return vehicle.with_attachment(att), track, None


def _half_length(ctx: FitContext, fixed=None) -> dict:
    h = ctx.geometry.length / 2
    return {"position_m": (-h, h)}


def _starts_suspended_mass(ctx: FitContext, fixed) -> list[dict]:
    L = ctx.geometry.length
    return [
        dict(position_m=x, mass_kg=m, frequency_hz=f, damping_ratio=0.1)
        for x in sorted({ctx.position_m, 0.0, 0.3 * L, -0.3 * L})
        for m in (400.0, 2500.0)
        for f in ctx.start_frequencies()
    ]


register(
    Effect(
        "suspended_mass",
        {
            "position_m": FitParam("m", -15.0, 15.0, log=False),
            "mass_kg": FitParam("kg", 50.0, 2e4),
            "frequency_hz": FitParam("Hz", 2.0, 40.0),
            "damping_ratio": FitParam("-", 0.01, 0.6),
        },
        _apply_suspended_mass,
        "a local oscillator on the carbody floor (equipment, a seat frame)",
        applies=_needs("z"),
        bounds=_half_length,
        starts=_starts_suspended_mass,
    )
)


def _apply_passengers(vehicle, track, p, ctx):
    L = vehicle.geometry().length
    if vehicle.seating is not None:
        plan = vehicle.seating
        xs = [plan.row_x(r) for r in range(1, plan.rows + 1)]
    else:
        xs = list(np.linspace(-0.38 * L, 0.38 * L, 16))
    m = float(p["total_mass_kg"]) / len(xs)
    z = vehicle.floor_height()
    places = tuple((f"row{i}", x, 0.0, z, m) for i, x in enumerate(xs, start=1))
    att = Passengers(
        places,
        model="carlbom-b",
        name="effect_passengers",
        frequency=float(p["frequency_hz"]),
        damping=float(p["damping_ratio"]),
    )
    return vehicle.with_attachment(att), track, None


register(
    Effect(
        "passengers",
        {
            "total_mass_kg": FitParam("kg", 200.0, 2e4),
            "frequency_hz": FitParam("Hz", 3.0, 9.0),
            "damping_ratio": FitParam("-", 0.15, 0.8),
        },
        _apply_passengers,
        "seated passengers, Carlbom model B (alpha 0.1) spread over the seats",
        applies=_needs("z"),
        starts=lambda ctx, fixed: [
            dict(total_mass_kg=m, frequency_hz=f, damping_ratio=0.45)
            for m in (1500.0, 5000.0)
            for f in (4.5, 6.0)
        ],
    )
)


def _apply_seat(vehicle, track, p, ctx):
    att = SuspendedMass(
        "effect_seat",
        float(ctx.get("position_m", 0.0)),
        float(p["mass_kg"]),
        float(p["frequency_hz"]),
        float(p["damping_ratio"]),
        float(ctx.get("lateral_offset_m", 0.0)),
        vehicle.floor_height(),
    )
    return vehicle.with_attachment(att), track, "effect_seat.z"


register(
    Effect(
        "seat",
        {
            "frequency_hz": FitParam("Hz", 2.0, 20.0),
            "damping_ratio": FitParam("-", 0.05, 0.8),
        },
        _apply_seat,
        "the sensor is on a seat (seat and occupant as one oscillator at the sensor); the "
        "occupant mass barely loads the floor and cannot be identified from the seat signal, "
        "so it is fixed at 75 kg and reported",
        applies=_needs("z", track=False),
        choices=lambda ctx: [{"mass_kg": 75.0}],
        starts=lambda ctx, fixed: [
            dict(frequency_hz=f, damping_ratio=z)
            for f in ctx.start_frequencies() + [5.0]
            for z in (0.15, 0.4)
        ],
        fixed_keys=("mass_kg",),
    )
)


def _apply_carbody_mode(vehicle, track, p, ctx):
    shape = str(p.get("shape", "symmetric"))
    if shape not in ("symmetric", "antisymmetric"):
        raise InputError(
            f"carbody_mode shape must be 'symmetric' or 'antisymmetric', got {shape!r}"
        )
    L = vehicle.geometry().length
    att = ExtraMode(float(p["frequency_hz"]), float(p["damping_ratio"]), shape, L)
    return vehicle.with_attachment(att), track, None


register(
    Effect(
        "carbody_mode",
        {"frequency_hz": FitParam("Hz", 3.0, 30.0), "damping_ratio": FitParam("-", 0.005, 0.2)},
        _apply_carbody_mode,
        "an extra flexible carbody mode with a free-free beam shape",
        applies=_needs("z"),
        choices=lambda ctx: [{"shape": "symmetric"}, {"shape": "antisymmetric"}],
        starts=lambda ctx, fixed: [
            dict(frequency_hz=f, damping_ratio=z)
            for f in ctx.start_frequencies()
            for z in (0.02, 0.06)
        ],
    )
)


def _apply_modal_damping(vehicle, track, p, ctx):
    att = ModeUpdate(str(p.get("mode", "vertical_bending_1")), damping=float(p["damping_ratio"]))
    return vehicle.with_attachment(att), track, None


def _apply_modal_frequency(vehicle, track, p, ctx):
    att = ModeUpdate(str(p.get("mode", "vertical_bending_1")), frequency=float(p["frequency_hz"]))
    return vehicle.with_attachment(att), track, None


def _has_modes(ctx: FitContext) -> str | None:
    if ctx.transmissibility:
        return "transmissibility mode compares seat with floor: only the seat applies"
    if not _mode_choices(ctx):
        return "the carbody has no declared flexible mode in the measured direction"
    return None


register(
    Effect(
        "modal_damping",
        {"damping_ratio": FitParam("-", 0.002, 0.3)},
        _apply_modal_damping,
        "a different damping ratio of an existing carbody mode",
        applies=_has_modes,
        choices=_mode_choices,
        starts=lambda ctx, fixed: [dict(damping_ratio=z) for z in (0.004, 0.01, 0.03, 0.08)],
    )
)
register(
    Effect(
        "modal_frequency",
        {"frequency_hz": FitParam("Hz", 2.0, 40.0)},
        _apply_modal_frequency,
        "a different frequency of an existing carbody mode",
        applies=_has_modes,
        choices=_mode_choices,
        starts=lambda ctx, fixed: [dict(frequency_hz=f) for f in ctx.start_frequencies()],
    )
)
