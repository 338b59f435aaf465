"""The effect library: named physical effects a model may lack.

Each effect is built from attachments of the generic assembler (or, for
track effects, a periodic component of the track spectrum) — never a special
case in the engine.  Effects select vehicle elements by their declared role
(:data:`rideq.model.ROLES`), carbody modes by their declared kind
(``Mode.role``, e.g. ``"vertical_bending_1"``) and positions through the
family's :class:`~rideq.vehicles.families.Geometry` — never by the names one
family happens to use.

The registry :data:`EFFECTS` is the single source of truth: every
:class:`Effect` carries its fitted parameters with bounds, its discrete
variants, its starting points from the residual features and its
applicability test on a vehicle and a set of measurements.

===========================  ==================================================
name                         parameters (JSON keys)
===========================  ==================================================
``suspended_mass``           position_m, mass_kg, frequency_hz, damping_ratio
``passengers``               total_mass_kg, frequency_hz, damping_ratio (model B)
``seat``                     frequency_hz, damping_ratio, mass_kg (sensor on a seat)
``carbody_mode``             frequency_hz, damping_ratio, shape (symmetric/antisym.)
``modal_damping``            mode (kind), damping_ratio
``modal_frequency``          mode (kind), frequency_hz
``damper_series_stiffness``  element (role), stiffness_n_m (bushing in series)
``track_stiffness``          stiffness_n_m (track in series with the contact)
``periodic_track``           wavelength_m, depth_m, dip_length_m, amplitude_m
``suspension_damping``       element (role), scale, damping_n_s_m
``suspension_stiffness``     element (role), scale, stiffness_n_m
``conicity``                 conicity (equivalent conicity of the wheelsets)
``wheel_out_of_round``       order, amplitude_m, wheelset (number or "all"), diameter_m
===========================  ==================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..model import Body, Contact, Model, SpringDamper, beam_mode
from ..track import PeriodicComponent, WheelPolygon
from .attachments import Attachment, Passengers, SuspendedMass

__all__ = [
    "EFFECTS",
    "Effect",
    "FitParam",
    "FitContext",
    "ExtraMode",
    "ModeUpdate",
    "SeriesStiffness",
    "TrackStiffness",
    "ScaleElements",
    "SetConicity",
    "apply_effect",
    "get_effect",
]

#: Node mass per unit bushing stiffness for a damper in series with a bushing:
#: the internal node's own frequency is 2 kHz, so the frequency-domain error of
#: the massive-node representation is ≈ (f/2 kHz)², < 1e-4 below 20 Hz.
NODE_FREQUENCY = 2000.0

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


# --------------------------------------------------------------------------- attachments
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


# --------------------------------------------------------------------------- registry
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


def _register(effect: Effect) -> Effect:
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


def _vertical_track(ctx: FitContext) -> str | None:
    return _needs("z")(ctx)


def _direction_of_role(role: str) -> str:
    return "y" if role.endswith("lateral") else "z"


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


# --------------------------------------------------------------------------- effects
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


_register(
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


_register(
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


_register(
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


_register(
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


_register(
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
_register(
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


def _apply_series(vehicle, track, p, ctx):
    role = str(p.get("element", "secondary_vertical"))
    return vehicle.with_attachment(SeriesStiffness(float(p["stiffness_n_m"]), role)), track, None


def _no_track_mode(ctx: FitContext) -> str | None:
    if ctx.transmissibility:
        return "transmissibility mode compares seat with floor: only the seat applies"
    return None


_register(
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


_register(
    Effect(
        "track_stiffness",
        {"stiffness_n_m": FitParam("N/m", 5e6, 5e9)},
        _apply_track_stiffness,
        "vertical track stiffness in series with the wheel-rail contact",
        applies=_has_vertical_contacts,
        starts=lambda ctx, fixed: [dict(stiffness_n_m=k) for k in (1e7, 4e7, 1.5e8, 6e8)],
    )
)


# periodic track ------------------------------------------------------------------------
_PERIODIC_KIND = {"z": "vertical", "y": "alignment"}


def periodic_component(p: dict, kind: str = "vertical") -> PeriodicComponent:
    """The track component of ``periodic_track`` parameters: a sinusoid
    (``amplitude_m``) or a dip (``depth_m`` with ``dip_length_m`` or ``dip_fraction``)."""
    lam = float(p["wavelength_m"])
    kind = str(p.get("kind", kind))
    if "depth_m" in p:
        d = float(p["dip_length_m"]) if "dip_length_m" in p else lam * float(p["dip_fraction"])
        return PeriodicComponent(kind, lam, float(p["depth_m"]), min(d, lam))
    if "amplitude_m" in p:
        return PeriodicComponent.sinusoid(kind, lam, float(p["amplitude_m"]))
    raise InputError("periodic_track needs amplitude_m (a sinusoid) or depth_m and dip_length_m")


def _apply_periodic(vehicle, track, p, ctx):
    if track is None:
        raise InputError("periodic_track needs a track spectrum")
    return vehicle, track.without_periodic().with_periodic(periodic_component(p)), None


def _periodic_applies(ctx: FitContext) -> str | None:
    if ctx.transmissibility or ctx.track is None:
        return "transmissibility mode compares seat with floor: only the seat applies"
    kinds = [_PERIODIC_KIND[d] for d in ctx.directions if _PERIODIC_KIND[d] in ctx.track.types]
    if not kinds:
        return "the declared track has no irregularity type in the measured direction"
    return None


def _periodic_bounds(ctx: FitContext, fixed) -> dict:
    V = min(ctx.speeds)
    fmax = max(ctx.band[1], 1.0)
    return {"wavelength_m": (0.9 * V / fmax, 1.1 * max(ctx.speeds) / ctx.band[0])}


def _periodic_starts(ctx: FitContext, fixed) -> list[dict]:
    """Wavelengths of the comb scan of the residual (a line train of spacing V/λ,
    with λ, 2λ and λ/2), the common period of speed-scaling families and n·V/f of
    the largest residual peaks; dip fractions from short dips to a sinusoid."""
    lo, hi = _periodic_bounds(ctx, fixed)["wavelength_m"]
    peaks = list(ctx.peaks) or [(ctx.speeds[0], f) for f in ctx.frequencies]
    # per measurement, the strongest peaks first; a peak may be harmonic n: λ = n·V/f
    seen = {}
    for V, f in peaks:
        seen.setdefault(V, [])
        if len(seen[V]) < 3:
            seen[V].append(f)
    cands = set()
    for V, fs in list(seen.items())[:3]:
        cands |= {n * V / f for f in fs for n in (1, 2, 3, 4)}
    lams = sorted(round(lam, 3) for lam in cands if lo <= lam <= hi)[:12]
    comb = [lam for lam in ctx.comb_wavelengths if lo <= lam <= hi]
    return [
        dict(wavelength_m=lam, depth_m=h, dip_fraction=q)
        for lam in list(dict.fromkeys(comb + _common_wavelengths(ctx.wavelengths, lo, hi) + lams))
        or [25.0]
        for h in (1e-3, 4e-3)
        for q in (0.06, 1.0)
    ]


def _common_wavelengths(wavelengths, lo: float, hi: float, n: int = 4) -> list[float]:
    """Wavelengths λ of which most speed-scaling families λ_i are harmonics λ/k
    (|λ/λ_i − k| < 3 % of k), most families explained first: the period of a
    line train whose harmonics were seen one by one."""
    ws = [w for w in wavelengths if w > 0]
    scored = {}
    for w in ws:
        for k in range(1, 13):
            lam = k * w
            if lo <= lam <= hi:
                hits = sum(
                    1 for v in ws if abs(lam / v - round(lam / v)) < 0.03 * max(round(lam / v), 1)
                )
                scored[round(lam, 2)] = max(scored.get(round(lam, 2), 0), hits)
    best = sorted(scored.items(), key=lambda kv: (-kv[1], kv[0]))
    return [lam for lam, _ in best[:n]]


def _periodic_report(vehicle, p: dict) -> dict:
    return periodic_component(p).describe() | {"kind": p.get("kind", "vertical")}


_register(
    Effect(
        "periodic_track",
        {
            "wavelength_m": FitParam("m", 1.0, 80.0),
            "depth_m": FitParam("m", 1e-5, 3e-2),
            "dip_fraction": FitParam("-", 0.005, 1.0),
        },
        _apply_periodic,
        "a periodic irregularity: a dip every wavelength (rail joints, welds) with all its "
        "harmonics n·V/λ; a sinusoid is the dip as long as the wavelength",
        applies=_periodic_applies,
        bounds=_periodic_bounds,
        starts=_periodic_starts,
        report=_periodic_report,
        required=("wavelength_m",),
    )
)


# suspension elements -------------------------------------------------------------------
def _apply_scale_damping(vehicle, track, p, ctx):
    att = ScaleElements(str(p["element"]), damping_scale=float(p["scale"]))
    return vehicle.with_attachment(att), track, None


def _apply_scale_stiffness(vehicle, track, p, ctx):
    att = ScaleElements(str(p["element"]), stiffness_scale=float(p["scale"]))
    return vehicle.with_attachment(att), track, None


def _scale_starts(ctx, fixed) -> list[dict]:
    return [dict(scale=s) for s in (0.15, 0.4, 2.0, 5.0)]


_register(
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
_register(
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


_register(
    Effect(
        "conicity",
        {"conicity": FitParam("-", 0.01, 1.0)},
        _apply_conicity,
        "equivalent conicity of worn wheels (kinematic frequency V/(2π)·√(λ/(r₀ e)))",
        applies=_has_creep,
        starts=lambda ctx, fixed: [dict(conicity=c) for c in (0.03, 0.08, 0.2, 0.45)],
    )
)


# out-of-round wheels ---------------------------------------------------------------------
#: Wheel diameter assumed when the vehicle declares no rolling radius (a mid-life
#: high-speed wheel, between ~0.91 m new and ~0.80-0.86 m at the wear limit).
#: Assumed by rideq, not from a source: reported as ``diameter_source``.
ASSUMED_WHEEL_DIAMETER = 0.86


def wheel_diameter(vehicle, p: dict | None = None) -> tuple[float, str]:
    """(D [m], where it came from): ``diameter_m`` if given, else 2·r₀ of the
    vehicle's geometry, else :data:`ASSUMED_WHEEL_DIAMETER`."""
    if p and p.get("diameter_m") is not None:
        return float(p["diameter_m"]), "parameter diameter_m"
    r = vehicle.geometry().wheel_radius
    if r:
        return 2.0 * float(r), "vehicle geometry (2 x rolling radius)"
    return ASSUMED_WHEEL_DIAMETER, (
        f"assumed {ASSUMED_WHEEL_DIAMETER} m: the vehicle declares no rolling radius"
    )


def wheel_polygon(vehicle, p: dict) -> WheelPolygon:
    """The per-wheel input of ``wheel_out_of_round`` parameters."""
    ws = p.get("wheelset", "all")
    if ws in ("all", None):
        wheels = ()
    elif isinstance(ws, int | float) and not isinstance(ws, bool) and int(ws) == ws >= 1:
        wheels = (int(ws),)
    else:
        raise InputError(f"wheel_out_of_round: wheelset must be a number >= 1 or 'all', got {ws!r}")
    n_wheels = len(vehicle.geometry().wheels)
    if any(w > n_wheels for w in wheels):
        raise InputError(f"wheel_out_of_round: wheelset {ws!r} but the vehicle has {n_wheels}")
    order = p["order"]
    if not isinstance(order, int | float) or isinstance(order, bool) or int(order) != order:
        raise InputError(f"wheel_out_of_round: order must be an integer, got {order!r}")
    return WheelPolygon(
        "vertical", int(order), float(p["amplitude_m"]), wheel_diameter(vehicle, p)[0], wheels
    )


def _apply_oor(vehicle, track, p, ctx):
    if track is None:
        raise InputError("wheel_out_of_round needs a track spectrum (the vertical input)")
    base = track.without_periodic().with_periodic(*track.periodic)
    return vehicle, base.with_wheel_periodic(wheel_polygon(vehicle, p)), None


def _oor_orders(ctx: FitContext, n_max: int = 2, rtol: float = 0.03) -> list[int]:
    """Orders n whose line n·V/(πD) stands out of the residual, strongest first.

    Every order whose line lies in the band is scanned (not only the largest
    residual peaks): the residual's largest of the lines within ``rtol`` of
    n·V/(πD), summed over the measurements in units of a line's σ, must exceed
    4 (as must its excess over the same statistic's bias).  Falls back to the
    residual peaks when no residual spectrum is known."""
    D = wheel_diameter(ctx.vehicle)[0]
    if ctx.residual_lines:
        score: dict[int, float] = {}
        for V, f, r, sigma in ctx.residual_lines:
            f1 = V / (math.pi * D)
            for n in range(1, int(f.max() / f1) + 1):
                fn = n * f1
                near = np.abs(f - fn) <= max(rtol * fn, 1.5 * float(np.median(np.diff(f))))
                if fn < f.min() or not near.any():
                    continue
                score[n] = score.get(n, 0.0) + float(np.max(r[near])) / sigma - 1.0
        ranked = sorted((s, n) for n, s in score.items() if s > 4.0)[::-1]
        return [n for _, n in ranked[:n_max]]
    peaks = list(ctx.peaks) or [(ctx.speeds[0], f) for f in ctx.frequencies]
    orders: list[int] = []
    for V, f in peaks:
        n = round(math.pi * D * f / V)
        if n >= 1 and abs(n * V / (math.pi * D) - f) <= rtol * f and n not in orders:
            orders.append(n)
    return orders[:n_max]


def _oor_applies(ctx: FitContext) -> str | None:
    why = _vertical_track(ctx)
    if why:
        return why
    if ctx.track is None or "vertical" not in ctx.track.types:
        return "the declared track has no vertical irregularity (the wheels' input)"
    if not _oor_orders(ctx):
        return "no residual peak at a wheel order n·V/(π·D)"
    return None


def _oor_choices(ctx: FitContext) -> list[dict]:
    sets = ["all", *range(1, len(ctx.geometry.wheels) + 1)]
    return [{"order": n, "wheelset": w} for n in _oor_orders(ctx) for w in sets]


def _oor_report(vehicle, p: dict) -> dict:
    D, src = wheel_diameter(vehicle, p)
    return dict(p) | {"diameter_m": D, "diameter_source": src, "order": int(p["order"])}


_register(
    Effect(
        "wheel_out_of_round",
        {"amplitude_m": FitParam("m", 2e-6, 3e-3)},
        _apply_oor,
        "an out-of-round (polygonal) wheel: a line at n·V/(π·D) in the vertical input of "
        "one wheelset or all, incoherent between wheels",
        applies=_oor_applies,
        choices=_oor_choices,
        starts=lambda ctx, fixed: [dict(amplitude_m=a) for a in (2e-5, 1e-4, 5e-4)],
        report=_oor_report,
        required=("order", "amplitude_m"),
    )
)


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
