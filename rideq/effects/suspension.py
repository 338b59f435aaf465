"""Suspension-side effects: dampers in series with a bushing, a track stiffness
in series with the contacts, worn or misprinted elements, wheel conicity."""

from __future__ import annotations

from ..model import Contact, SpringDamper
from ..vehicles.modifiers import ScaleElements, SeriesStiffness, SetConicity, TrackStiffness
from .registry import Effect, FitContext, FitParam, _needs, _no_track_mode, _role_choices, register


def _apply_series(vehicle, track, p, ctx):
    role = str(p.get("element", "secondary_vertical"))
    return vehicle.with_attachment(SeriesStiffness(float(p["stiffness_n_m"]), role)), track, None


register(
    Effect(
        "damper_series_stiffness",
        {"stiffness_n_m": FitParam("N/m", 2e4, 1e8)},
        _apply_series,
        "secondary dampers in series with a bushing stiffness",
        applies=_no_track_mode,
        choices=lambda ctx: _role_choices(ctx, ("secondary_vertical", "secondary_lateral"), True),
        starts=lambda ctx, fixed: [dict(stiffness_n_m=k) for k in (1e5, 4e5, 1.5e6, 6e6, 2.5e7)],
        required=("stiffness_n_m",),
    )
)


def _apply_track_stiffness(vehicle, track, p, ctx):
    return vehicle.with_attachment(TrackStiffness(float(p["stiffness_n_m"]))), track, None


def _has_vertical_contacts(ctx: FitContext) -> str | None:
    why = _needs("z")(ctx)
    if why:
        return why
    m = ctx.vehicle.model()
    if not any(
        isinstance(e, Contact) and e.role == "wheel_rail_contact" and e.direction == "z"
        for e in m.elements
    ):
        return "the vehicle has no vertical wheel-rail contact elements"
    return None


register(
    Effect(
        "track_stiffness",
        {"stiffness_n_m": FitParam("N/m", 5e6, 5e9)},
        _apply_track_stiffness,
        "vertical track stiffness in series with the wheel-rail contact",
        applies=_has_vertical_contacts,
        starts=lambda ctx, fixed: [dict(stiffness_n_m=k) for k in (1e7, 4e7, 1.5e8, 6e8)],
    )
)


def _direction_of_role(role: str) -> str:
    return "y" if role.endswith("lateral") else "z"


def _nominal(vehicle, role: str, attr: str, direction: str | None = None) -> float:
    els = [e for e in vehicle.model().elements if isinstance(e, SpringDamper) and e.role == role]
    if direction is not None:
        els = [e for e in els if e.direction == direction] or els
    return float(getattr(els[0], attr)) if els else float("nan")


# suspension elements -------------------------------------------------------------------
def _apply_scale_damping(vehicle, track, p, ctx):
    att = ScaleElements(str(p["element"]), damping_scale=float(p["scale"]))
    return vehicle.with_attachment(att), track, None


def _apply_scale_stiffness(vehicle, track, p, ctx):
    att = ScaleElements(str(p["element"]), stiffness_scale=float(p["scale"]))
    return vehicle.with_attachment(att), track, None


def _scale_starts(ctx, fixed) -> list[dict]:
    return [dict(scale=s) for s in (0.15, 0.4, 2.0, 5.0)]


register(
    Effect(
        "suspension_damping",
        {"scale": FitParam("-", 0.02, 20.0)},
        _apply_scale_damping,
        "the dampers of one suspension role worn, failed or misprinted (all scaled alike)",
        applies=_no_track_mode,
        choices=lambda ctx: _role_choices(ctx, damped=True),
        starts=_scale_starts,
        report=lambda veh, p: (
            p
            | {
                "damping_n_s_m": p["scale"]
                * _nominal(veh, p["element"], "c", _direction_of_role(p["element"]))
            }
        ),
        required=("element", "scale"),
    )
)
register(
    Effect(
        "suspension_stiffness",
        {"scale": FitParam("-", 0.05, 20.0)},
        _apply_scale_stiffness,
        "the springs of one suspension role softer or stiffer than declared",
        applies=_no_track_mode,
        choices=lambda ctx: _role_choices(ctx),
        starts=_scale_starts,
        report=lambda veh, p: (
            p
            | {
                "stiffness_n_m": p["scale"]
                * _nominal(veh, p["element"], "k", _direction_of_role(p["element"]))
            }
        ),
        required=("element", "scale"),
    )
)


# conicity ------------------------------------------------------------------------------
def _apply_conicity(vehicle, track, p, ctx):
    return vehicle.with_attachment(SetConicity(float(p["conicity"]))), track, None


def _has_creep(ctx: FitContext) -> str | None:
    why = _no_track_mode(ctx)
    if why:
        return why
    if not any(e.role == "creep" for e in ctx.vehicle.model().elements):
        return "the vehicle has no wheel-rail creep (no kinematic motion, no conicity)"
    if "y" not in ctx.directions:
        return "conicity acts laterally; the measurements are vertical only"
    return None


register(
    Effect(
        "conicity",
        {"conicity": FitParam("-", 0.01, 1.0)},
        _apply_conicity,
        "equivalent conicity of worn wheels (kinematic frequency V/(2π)·√(λ/(r₀ e)))",
        applies=_has_creep,
        starts=lambda ctx, fixed: [dict(conicity=c) for c in (0.03, 0.08, 0.2, 0.45)],
    )
)
