"""The effect registry: what an effect is, and how one is looked up and applied.

:data:`EFFECTS` is the single source of truth of the effect library: every
:class:`Effect` carries its fitted parameters with bounds, its discrete
variants, its starting points from the residual features and its
applicability test on a vehicle and a set of measurements.  The effects
themselves are declared in :mod:`rideq.effects.body`,
:mod:`rideq.effects.suspension` and :mod:`rideq.effects.track`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import InputError
from ..model import SpringDamper

__all__ = [
    "EFFECTS",
    "Effect",
    "FitContext",
    "FitParam",
    "applicable",
    "apply_effect",
    "get_effect",
    "register",
]

#: Roles of suspension elements an effect may scale or stiffen, by the
#: direction they act in.
SUSPENSION_ROLES = (
    "primary_vertical",
    "primary_lateral",
    "secondary_vertical",
    "secondary_lateral",
    "carbody_bolster",
)


@dataclass(frozen=True)
class FitParam:
    """A fitted parameter: unit, bounds and whether it is fitted in log space."""

    unit: str
    lower: float
    upper: float
    log: bool = True


@dataclass(frozen=True)
class FitContext:
    """What an effect may know when it is fitted to measurements.

    Attributes
    ----------
    vehicle : the declared vehicle
    track : the declared track spectrum (None in transmissibility mode)
    position_m, lateral_offset_m : sensor position on the carbody [m]
    directions : measured directions (``"z"``, ``"y"``)
    speeds : measurement speeds [m/s]
    band : analysis band [Hz]
    frequencies : residual-feature frequencies, largest excursion first [Hz]
    transmissibility : seat-over-floor mode (the track is not modelled)
    peaks : (speed [m/s], frequency [Hz]) of the residual peaks of each measurement
    wavelengths : wavelengths V/f of peaks that scale with speed across measurements [m]
    comb_wavelengths : wavelengths of line trains found by the comb scan of the
        residual (with their sub- and super-harmonics) [m]
    residual_lines : (speed [m/s], frequencies [Hz], residual about its median [dB],
        σ of a line [dB]) per measurement
    """

    vehicle: object
    track: object
    position_m: float = 0.0
    lateral_offset_m: float = 0.0
    directions: tuple[str, ...] = ("z",)
    speeds: tuple[float, ...] = (1.0,)
    band: tuple[float, float] = (0.5, 20.0)
    frequencies: tuple[float, ...] = ()
    transmissibility: bool = False
    peaks: tuple[tuple[float, float], ...] = ()
    wavelengths: tuple[float, ...] = ()
    comb_wavelengths: tuple[float, ...] = ()
    residual_lines: tuple = ()

    @property
    def geometry(self):
        return self.vehicle.geometry()

    def start_frequencies(self, default: float = 8.0, n: int = 4) -> list[float]:
        """The n residual-feature frequencies of largest excursion [Hz]."""
        fs = list(dict.fromkeys(round(f, 3) for f in self.frequencies))[:n]
        return fs or [default]


def _always(ctx: FitContext) -> str | None:
    return None


def _one(ctx: FitContext) -> list[dict]:
    return [{}]


@dataclass(frozen=True)
class Effect:
    """A registered effect.

    Attributes
    ----------
    name : stable name (DESIGN §8)
    params : fitted parameters with units and bounds
    apply : ``apply(vehicle, track, params, context) → (vehicle, track, output)``;
        ``output`` renames the measured output when the effect moves the sensor
        (``seat``), else None; ``context`` holds ``position_m``, ``lateral_offset_m``
    description : one line for reports
    applies : ``applies(ctx) → None`` or the reason why the effect cannot act on
        this vehicle / these measurements
    choices : ``choices(ctx) → [fixed-parameter dict, …]``, discrete variants fitted
        separately (mode shape, element role, …)
    bounds : ``bounds(ctx, fixed) → {param: (lo, hi)}`` overrides of ``params``
    starts : ``starts(ctx, fixed) → [start dict, …]`` from the residual features
    report : ``report(vehicle, params) → params`` with derived keys for the JSON
    required : keys :func:`apply_effect` demands (default: ``params``)
    """

    name: str
    params: dict[str, FitParam]
    apply: Callable
    description: str
    applies: Callable[[FitContext], str | None] = _always
    choices: Callable[[FitContext], list[dict]] = _one
    bounds: Callable | None = None
    starts: Callable | None = None
    report: Callable | None = None
    required: tuple[str, ...] | None = None
    fixed_keys: tuple[str, ...] = field(default=())

    def not_applicable(self, ctx: FitContext) -> str | None:
        """Reason the effect does not apply (None if it does)."""
        why = self.applies(ctx)
        if why is None and not self.choices(ctx):
            return "no element or mode of the vehicle it could act on"
        return why

    def fit_bounds(self, ctx: FitContext, fixed: dict) -> dict[str, tuple[float, float]]:
        b = {k: (p.lower, p.upper) for k, p in self.params.items()}
        if self.bounds is not None:
            for k, (lo, hi) in self.bounds(ctx, fixed).items():
                b[k] = (max(lo, b[k][0]), min(hi, b[k][1])) if k in b else (lo, hi)
        return b

    def fit_starts(self, ctx: FitContext, fixed: dict) -> list[dict]:
        if self.starts is None:
            return [{k: math.sqrt(p.lower * p.upper) for k, p in self.params.items()}]
        return self.starts(ctx, fixed)

    def reported(self, vehicle, params: dict) -> dict:
        return dict(self.report(vehicle, params)) if self.report else dict(params)


EFFECTS: dict[str, Effect] = {}


def register(effect: Effect) -> Effect:
    EFFECTS[effect.name] = effect
    return effect


def get_effect(name: str) -> Effect:
    """A registered effect by its stable name (InputError listing names if unknown)."""
    try:
        return EFFECTS[name]
    except KeyError:
        raise InputError(f"unknown effect {name!r}; effects: {sorted(EFFECTS)}") from None


# ----------------------------------------------------------------- applicability helpers
def _needs(direction: str, track: bool = True):
    def test(ctx: FitContext) -> str | None:
        if direction not in ctx.directions:
            return f"acts in {direction} only; the measurements are {'/'.join(ctx.directions)}"
        if track and ctx.transmissibility:
            return "transmissibility mode compares seat with floor: only the seat applies"
        return None

    return test


def _no_track_mode(ctx: FitContext) -> str | None:
    if ctx.transmissibility:
        return "transmissibility mode compares seat with floor: only the seat applies"
    return None


def _role_choices(ctx: FitContext, roles=SUSPENSION_ROLES, damped=False) -> list[dict]:
    """Element roles present in the vehicle (with a damper when ``damped``).

    Every role is tried whatever the measured direction: in a coupled family a
    vertical damper acts on the lateral response through roll."""
    m = ctx.vehicle.model()
    present = {
        e.role for e in m.elements if isinstance(e, SpringDamper) and (not damped or e.c > 0)
    }
    return [{"element": r} for r in roles if r in present]


def _nominal(vehicle, role: str, attr: str, direction: str | None = None) -> float:
    els = [e for e in vehicle.model().elements if isinstance(e, SpringDamper) and e.role == role]
    if direction is not None:
        els = [e for e in els if e.direction == direction] or els
    return float(getattr(els[0], attr)) if els else float("nan")


def _mode_choices(ctx: FitContext) -> list[dict]:
    body = ctx.vehicle.model().bodies[ctx.vehicle.family.carbody]
    return [{"mode": m.role} for m in body.modes if m.role and m.direction in ctx.directions]


def applicable(ctx: FitContext, names=None) -> tuple[list[str], list[dict]]:
    """(applicable effect names, [{"name", "reason"} of those that are not])."""
    ok, skipped = [], []
    for n in names if names is not None else list(EFFECTS):
        why = get_effect(n).not_applicable(ctx)
        if why is None:
            ok.append(n)
        else:
            skipped.append({"name": n, "reason": why})
    return ok, skipped


def apply_effect(vehicle, track, name: str, params: dict, context: dict | None = None):
    """Apply a registered effect: returns (vehicle, track, output_override)."""
    eff = get_effect(name)
    ctx = dict(context or {})
    need = eff.required if eff.required is not None else tuple(eff.params)
    missing = [k for k in need if k not in params]
    if missing:
        raise InputError(f"effect {name!r} needs parameters {missing}")
    return eff.apply(vehicle, track, params, ctx)
