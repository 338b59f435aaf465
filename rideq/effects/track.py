"""Track-side effects: a periodic track irregularity and out-of-round wheels.

Both change only the input of the model (a periodic component of the track
spectrum, a line in one wheel's input), never the vehicle."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..track import PeriodicComponent, WheelPolygon
from .registry import Effect, FitContext, FitParam, _needs, register

__all__ = ["ASSUMED_WHEEL_DIAMETER", "periodic_component", "wheel_diameter", "wheel_polygon"]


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


register(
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


def _vertical_track(ctx: FitContext) -> str | None:
    return _needs("z")(ctx)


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


register(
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
