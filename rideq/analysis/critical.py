"""Critical velocities of carbody modes: bogie-base and wheelbase filtering (seed 003).

A carbody mode of frequency f_i is driven through the secondary suspensions at
the two bogie pivots, x = ±l_b (pivot distance p = 2 l_b).  A track wavelength
λ reaches the rear pivot p/V later than the front one, a phase shift
2π p/λ (seed 003 eqs 5–8).  At speed V the mode resonates with λ = V/f_i
(eq. 9), and its generalised force is largest when the pivots move in phase for
a symmetric mode and in antiphase for an antisymmetric one (eqs 10–13):

* symmetric modes (bounce, symmetric bending): maxima at V = p f_i / m,
  zeros at V = p f_i / (m − ½), m = 1, 2, … (critical wavelengths λ = p/m);
* antisymmetric modes (pitch, antisymmetric bending): maxima at
  V = p f_i / (m − ½), zeros at V = p f_i / m.

The zeros are those of the bogie-base filter of seed 002 eq. (16),
|cos(π f p/V)| (symmetric) and |sin(π f p/V)| (antisymmetric).  Each bogie's
two axles add the wheelbase filter |cos(π f w/V)| (w = 2 l_w), whose zeros at
V = w f_i / (n − ½) remove the excitation of the mode whatever its shape: the
*wheelbase-filter coincidences*.  Every row of the table carries both gains
at its speed, so a bogie-base maximum that falls near a wheelbase zero shows
up as a small ``wheelbase_gain``.

The carbody modes come from the eigen-analysis of the vehicle
(:func:`carbody_modes`): undamped modes of the suspension (creep removed, so
K is symmetric), kept where the carbody holds at least ``min_share`` of the
kinetic energy, and classified as symmetric or antisymmetric from the shape
of the carbody floor displacement along the car.  Vehicles with lateral
dynamics add their linear hunting speed (:func:`rideq.analysis.critical_speed`).

:func:`response_critical_speeds` finds the critical speeds from the model's
own response instead of the formula: the speeds at which the content of a
carbody point in a band around the mode, per unit of track input in that band,
peaks along a speed sweep.  It is an independent check of the V = p f/m
table, since the sweep knows only the exact wheel delays and the modes.

Tables are :class:`pandas.DataFrame` objects with the columns
:data:`TABLE_COLUMNS`; :func:`write_table` writes CSV, Markdown or HTML by the
file extension.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .._fileio import write_text_atomic
from ..errors import InputError
from .eigen import CriticalSpeed, modal_analysis, undamped_modes

if TYPE_CHECKING:
    from ..vehicles import Vehicle

__all__ = [
    "CONDITIONS",
    "FREQUENCY_DEFINITIONS",
    "TABLE_COLUMNS",
    "CarbodyMode",
    "bogie_base_speeds",
    "carbody_modes",
    "classify_shape",
    "critical_velocity_table",
    "ResponseCriticalSpeeds",
    "response_critical_speeds",
    "format_table_text",
    "table_to_html",
    "table_to_markdown",
    "wheelbase_zero_speeds",
    "write_table",
]

#: Conditions of a table row and their meaning.
CONDITIONS = {
    "bogie_base_maximum": "maximal bogie-base excitation (pivots in phase for symmetric, "
    "in antiphase for antisymmetric modes)",
    "bogie_base_zero": "bogie-base filter zero: no excitation through the pivots",
    "wheelbase_zero": "wheelbase filter zero at the mode frequency: no excitation",
    "hunting": "linear critical (hunting) speed: least damping ratio crosses zero",
}

#: The mode frequencies rideq shows, one definition each (issue 25 item 5: one mode had
#: three frequencies on three pages, none labelled).  Keys are the short labels used as
#: column headers; every table or listing names the one it shows.
FREQUENCY_DEFINITIONS = {
    "f_n": "undamped natural frequency of the coupled model, K φ = ω² M φ with the "
    "creep elements removed (independent of speed; hunting: the frequency at onset, "
    "where ζ = 0 and all definitions coincide)",
    "|λ|/2π": "modulus of the damped eigenvalue λ of the state matrix at speed V over 2π "
    "(the undamped frequency of that damped mode)",
    "f_d": "damped frequency Im λ/2π at speed V (the frequency the mode vibrates at; "
    "f_d = |λ|/2π·√(1 − ζ²))",
}

#: Columns of :func:`critical_velocity_table`, in order.
TABLE_COLUMNS = (
    "vehicle",
    "mode",
    "label",
    "origin",
    "direction",
    "symmetry",
    "symmetric_share",
    "pivot_ratio",
    "frequency_hz",
    "damping_ratio",
    "condition",
    "order",
    "wavelength_m",
    "speed_m_s",
    "speed_kmh",
    "bogie_base_gain",
    "wheelbase_gain",
)

_SYMMETRIES = ("symmetric", "antisymmetric")


@dataclass(frozen=True)
class CarbodyMode:
    """A carbody mode with its shape class.

    Attributes
    ----------
    name : short identifier, e.g. ``"mode 3"`` or a user label
    label : dominant DOFs, e.g. ``"carbody bend1 45% + bogie bounce 23%"``
    frequency : undamped natural frequency [Hz]
    symmetry : ``"symmetric"`` or ``"antisymmetric"`` about the carbody centre
    symmetric_share : share of the floor-displacement energy along the car in
        the symmetric part [-] (1 symmetric, 0 antisymmetric)
    pivot_ratio : floor displacement over the rear pivot divided by that over
        the front pivot [-] (+1 symmetric, −1 antisymmetric; NaN if the front
        pivot is a node)
    direction : floor displacement direction that dominates the shape, ``"z"``
        or ``"y"``
    damping_ratio : damping ratio of the matching damped mode [-] (NaN if not
        computed)
    carbody_share : kinetic-energy share of the carbody DOFs [-]
    origin : ``"eigen-analysis"`` or ``"given"`` (a frequency supplied by the user)
    shape_x, shape : the floor displacement u(x) in ``direction`` along the carbody,
        x [m] from its centre (+ forward) and u normalised to max |u| = 1 with its
        largest excursion positive (empty for a given mode)
    """

    name: str
    label: str
    frequency: float
    symmetry: str
    symmetric_share: float = float("nan")
    pivot_ratio: float = float("nan")
    direction: str = "z"
    damping_ratio: float = float("nan")
    carbody_share: float = float("nan")
    origin: str = "eigen-analysis"
    shape_x: tuple = field(default=(), repr=False, compare=False)
    shape: tuple = field(default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.symmetry not in _SYMMETRIES:
            raise InputError(
                f"mode {self.name!r}: symmetry must be 'symmetric' or 'antisymmetric', "
                f"got {self.symmetry!r}"
            )
        if not (math.isfinite(self.frequency) and self.frequency > 0):
            raise InputError(
                f"mode {self.name!r}: frequency must be > 0 Hz, got {self.frequency!r}"
            )


# --------------------------------------------------------------------------- formulas
def _orders(orders: int) -> np.ndarray:
    if isinstance(orders, bool) or int(orders) != orders or orders < 1:
        raise InputError(f"orders must be a whole number >= 1, got {orders!r}")
    return np.arange(1, int(orders) + 1, dtype=float)


def bogie_base_speeds(
    frequency: float, bogie_distance: float, symmetry: str, orders: int = 5
) -> dict[str, np.ndarray]:
    """Speeds of maximal and zero bogie-base excitation of one mode [m/s].

    Parameters
    ----------
    frequency : mode frequency f [Hz]
    bogie_distance : pivot distance p = 2 l_b [m]
    symmetry : ``"symmetric"`` or ``"antisymmetric"``
    orders : number of orders m = 1 … orders

    Returns
    -------
    dict
        ``"maximum"`` and ``"zero"``: arrays of speeds [m/s] for m = 1 … orders,
        decreasing.

    Notes
    -----
    Seed 003 eq. (13): symmetric V_cm = p f/m (maxima), p f/(m − ½) (zeros);
    antisymmetric the other way round.  The zeros are those of the bogie-base
    filter, seed 002 eq. (16).
    """
    if symmetry not in _SYMMETRIES:
        raise InputError(f"symmetry must be 'symmetric' or 'antisymmetric', got {symmetry!r}")
    if not (frequency > 0 and bogie_distance > 0):
        raise InputError("frequency [Hz] and bogie distance [m] must be > 0")
    m = _orders(orders)
    whole, half = bogie_distance * frequency / m, bogie_distance * frequency / (m - 0.5)
    if symmetry == "symmetric":
        return {"maximum": whole, "zero": half}
    return {"maximum": half, "zero": whole}


def wheelbase_zero_speeds(frequency: float, wheelbase: float, orders: int = 5) -> np.ndarray:
    """Speeds at which a wheelbase-filter zero falls on ``frequency`` [m/s].

    V_n = w f / (n − ½), n = 1 … orders, with w = 2 l_w the wheelbase [m] and f [Hz]:
    the zeros f = (2n − 1) V / (2w) of |cos(π f w / V)| (seed 002 eq. 16).
    """
    if not (frequency > 0 and wheelbase > 0):
        raise InputError("frequency [Hz] and wheelbase [m] must be > 0")
    return wheelbase * frequency / (_orders(orders) - 0.5)


def _gains(frequency: float, speed: float, p: float, w: float, symmetry: str):
    a = math.pi * frequency * p / speed
    bogie = abs(math.cos(a)) if symmetry == "symmetric" else abs(math.sin(a))
    wheel = abs(math.cos(math.pi * frequency * w / speed))
    # exact zeros evaluate to ~1e-16: report them as 0
    return (0.0 if bogie < 1e-12 else bogie), (0.0 if wheel < 1e-12 else wheel)


# --------------------------------------------------------------------------- modes
def classify_shape(x: np.ndarray, u: np.ndarray) -> tuple[str, float]:
    """Symmetric or antisymmetric: the larger part of a shape u(x) along the car.

    Parameters
    ----------
    x : positions along the carbody, symmetric about 0 (x == −x[::-1]) [m]
    u : displacement of the shape at x [any unit]

    Returns
    -------
    (symmetry, share) : ``"symmetric"`` if the symmetric part u_s = (u(x) + u(−x))/2
        holds at least half of Σu², else ``"antisymmetric"``; share = Σu_s²/Σu² [-].
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    if x.ndim != 1 or x.shape != u.shape or x.size < 2:
        raise ValueError("x and u must be 1-D arrays of the same length (at least 2)")
    if not np.allclose(x, -x[::-1], atol=1e-9 * max(1.0, float(np.max(np.abs(x))))):
        raise ValueError("x must be symmetric about 0 (x == -x[::-1])")
    us = 0.5 * (u + u[::-1])
    ua = 0.5 * (u - u[::-1])
    es, ea = float(np.sum(us**2)), float(np.sum(ua**2))
    if es + ea == 0:
        raise ValueError("the shape is zero along the car")
    share = es / (es + ea)
    return ("symmetric" if share >= 0.5 else "antisymmetric"), share


def _creep_free(model):
    from ..model import KalkerCreep, without_creep

    if any(isinstance(e, KalkerCreep) for e in model.elements):
        return without_creep(model)
    return model


def carbody_modes(
    vehicle: Vehicle | str | Path,
    *,
    min_share: float = 0.3,
    fmax: float = 30.0,
    fmin: float = 0.05,
    speed: float = 100.0 / 3.6,
) -> list[CarbodyMode]:
    """Carbody modes of a vehicle from its eigen-analysis, with their shape class.

    Parameters
    ----------
    vehicle : a :class:`~rideq.vehicles.Vehicle` or a name / path for
        :func:`rideq.load_vehicle`
    min_share : least kinetic-energy share of the carbody DOFs for a mode to count [-]
    fmax, fmin : frequency window of the modes [Hz]
    speed : speed of the damped analysis that supplies the damping ratios [m/s]

    Returns
    -------
    list of CarbodyMode
        Ordered by frequency; ``name`` is ``"mode k"`` with k counting from 1.

    Notes
    -----
    Frequencies are the undamped natural frequencies K φ = ω² M φ of the model
    without creep elements (:func:`rideq.analysis.undamped_modes`).  The damping
    ratio is that of the damped mode at ``speed`` (creep included) with the
    largest mass-weighted modal assurance criterion against φ.  The shape class
    comes from the floor displacement u(x) of the carbody in the direction
    where it is largest, on 201 points over the carbody length
    (:func:`classify_shape`); ``pivot_ratio`` is u(−l_b)/u(+l_b).  A mode whose
    matching damped mode is overdamped (a real root, no oscillation) is left
    out: it has no resonance for the track to excite, hence no critical speed.

    The eigen-analyses are kept per vehicle definition (the last 16, keyed as the
    hunting scans of :func:`rideq.analysis.stability.hunting_speed`): the figures and
    tables of one report ask for the modes below different ``fmax`` and get them from
    one analysis, filtered (the same modes and names as a fresh analysis).
    """
    from ..vehicles import load_vehicle
    from .stability import _definition_key

    veh = load_vehicle(vehicle)
    if not 0 < min_share <= 1:
        raise InputError(f"min_share must be in (0, 1], got {min_share!r}")
    key = _definition_key(veh, None)
    if key is not None:
        key = (key, float(min_share), float(fmin), float(speed))
    every = _CARBODY_MODES.get(key) if key is not None else None
    if every is None:
        every = _carbody_modes(veh, min_share, math.inf, fmin, speed)
        if key is not None:
            _CARBODY_MODES[key] = every
            while len(_CARBODY_MODES) > 16:
                _CARBODY_MODES.pop(next(iter(_CARBODY_MODES)))
    kept = [m for m in every if m.frequency <= fmax]  # "mode k" counts the modes kept
    return [replace(m, name=f"mode {k + 1}") for k, m in enumerate(kept)]


_CARBODY_MODES: dict = {}  # (definition, min_share, fmin, speed) -> every carbody mode


def _carbody_modes(veh, min_share: float, fmax: float, fmin: float, speed: float):
    """:func:`carbody_modes` of a loaded vehicle, computed (a tuple, for the memo)."""
    model = _creep_free(veh.model())
    lin = model.assemble(float(speed))
    und = undamped_modes(lin)
    body_name = veh.family.carbody
    body = model.bodies[body_name]
    cols = [lin.dofs.index(d) for d in body.dof_names]
    damped = modal_analysis(veh.assemble(float(speed)))
    mdiag = np.diag(lin.M)
    dq = damped.vectors
    dnorm = np.real(np.einsum("im,i,im->m", dq.conj(), mdiag, dq))
    geo = veh.geometry()
    half = 0.5 * geo.length
    xs = np.linspace(-half, half, 201)
    h = veh.floor_height()
    rows = _floor_coefficients(body, xs, h, veh.directions)
    pivots = _floor_coefficients(body, (geo.pivots[0], geo.pivots[-1]), h, veh.directions)
    out: list[CarbodyMode] = []
    for i in range(len(und)):
        f = float(und.frequency[i])
        share = float(und.shares[i, cols].sum())
        if not (fmin <= f <= fmax) or share < min_share:
            continue
        phi = und.vectors[cols, i].real
        energy = {d: float(np.sum((rows[d] @ phi) ** 2)) for d in rows}
        d = max(energy, key=energy.get)
        if energy[d] == 0:
            continue
        sym, s_share = classify_shape(xs, rows[d] @ phi)
        front, rear = pivots[d] @ phi
        scale = float(np.max(np.abs(rows[d] @ phi)))
        ratio = float(rear / front) if abs(front) > 1e-6 * scale else float("nan")
        full = und.vectors[:, i].real
        mac = np.abs(np.einsum("i,i,im->m", full, mdiag, dq)) ** 2 / (
            float(np.sum(mdiag * full**2)) * dnorm
        )
        j = int(np.argmax(mac))
        if damped.overdamped[j]:  # a real root does not vibrate: no critical speed
            continue
        out.append(
            CarbodyMode(
                name=f"mode {len(out) + 1}",
                label=und.labels[i],
                frequency=f,
                symmetry=sym,
                symmetric_share=s_share,
                pivot_ratio=ratio,
                direction=d,
                damping_ratio=float(damped.damping_ratio[j]),
                carbody_share=share,
                shape_x=tuple(xs.tolist()),
                shape=tuple((rows[d] @ phi / scale * np.sign(_peak(rows[d] @ phi))).tolist()),
            )
        )
    return tuple(out)


def _floor_coefficients(body, xs, h: float, directions) -> dict[str, np.ndarray]:
    """Direction → (len(xs), n_dof) rows giving the floor displacement at x ∈ ``xs``
    [m], height ``h`` above the c.g. [m], from the body's DOFs."""
    px, py, pz = body.position
    return {
        d: np.array([body.displacement_coefficients((x - px, -py, h - pz), d) for x in xs])
        for d in directions
    }


def _given_mode(item, k: int) -> CarbodyMode:
    if isinstance(item, CarbodyMode):
        return item if item.origin == "given" else replace(item, origin="given")
    try:
        label, freq, sym = item
    except (TypeError, ValueError):
        raise InputError(
            f"extra mode #{k}: give a CarbodyMode or (label, frequency [Hz], symmetry), "
            f"got {item!r}"
        ) from None
    return CarbodyMode(
        name=str(label), label=str(label), frequency=float(freq), symmetry=str(sym), origin="given"
    )


# --------------------------------------------------------------------------- table
def critical_velocity_table(
    vehicle: Vehicle | str | Path,
    *,
    modes: Sequence[CarbodyMode] | None = None,
    extra_modes: Sequence | None = None,
    orders: int = 5,
    speed_range_kmh: tuple[float, float] = (20.0, 720.0),
    hunting: bool | CriticalSpeed | None = None,
    hunting_speeds: Sequence[float] | None = None,
    min_share: float = 0.3,
    fmax: float = 30.0,
) -> pd.DataFrame:
    """Critical-velocity table of a vehicle's carbody modes (seed 003, seed 002 eq. 16).

    Parameters
    ----------
    vehicle : a Vehicle or a name / path for :func:`rideq.load_vehicle`
    modes : carbody modes to tabulate (default :func:`carbody_modes` of the vehicle)
    extra_modes : further modes, each a :class:`CarbodyMode` or a tuple
        ``(label, frequency [Hz], "symmetric" | "antisymmetric")``, tabulated with
        ``origin = "given"`` (e.g. a published frequency next to the model's)
    orders : orders m = 1 … ``orders`` of each family of speeds
    speed_range_kmh : only speeds in this window are listed [km/h]
    hunting : add the linear hunting speed: None → if the vehicle has lateral
        dynamics; True / False; or a :class:`~rideq.analysis.CriticalSpeed`
        already computed
    hunting_speeds : scan grid of the hunting search [m/s] (default that of
        :func:`~rideq.analysis.critical_speed`)
    min_share, fmax : passed to :func:`carbody_modes`

    Returns
    -------
    pandas.DataFrame
        One row per (mode, condition, order) with the columns
        :data:`TABLE_COLUMNS`: ``condition`` one of :data:`CONDITIONS`,
        ``order`` m (or n for the wheelbase), ``wavelength_m`` = V/f [m],
        ``speed_m_s`` [m/s], ``speed_kmh`` [km/h], ``bogie_base_gain`` and
        ``wheelbase_gain`` the filter magnitudes at the mode frequency and that
        speed [-].  A hunting row has the critical mode's label and frequency;
        if the scan finds no instability its speed is empty and the label says
        so.  ``attrs`` hold the vehicle, p, w, the window and the formulas.

    Notes
    -----
    Symmetric modes: maxima V = p f/m, zeros V = p f/(m − ½); antisymmetric:
    maxima V = p f/(m − ½), zeros V = p f/m (p = 2 l_b, seed 003 eq. 13);
    wheelbase zeros V = w f/(n − ½) (w = 2 l_w, seed 002 eq. 16).  Within each
    mode rows are ordered by condition, then by decreasing speed.
    """
    from ..vehicles import load_vehicle

    veh = load_vehicle(vehicle)
    lo, hi = (float(v) for v in speed_range_kmh)
    if not (0 <= lo < hi):
        raise InputError(
            f"speed_range_kmh must be (low, high) with 0 <= low < high, got {speed_range_kmh!r}"
        )
    _orders(orders)
    geo = veh.geometry()
    p, w = geo.bogie_distance, geo.wheelbase
    found = (
        list(carbody_modes(veh, min_share=min_share, fmax=fmax)) if modes is None else list(modes)
    )
    found += [_given_mode(m, k) for k, m in enumerate(extra_modes or (), start=1)]
    rows = [r for mode in found for r in _mode_rows(veh.name, mode, p, w, orders, lo, hi)]
    if hunting is None:
        hunting = "y" in veh.directions
    hunting_note = "not evaluated (the model has no lateral dynamics)"
    if hunting is not False:
        from .stability import hunting_speed  # memoised: shared with the CLI and the report

        cs = hunting if isinstance(hunting, CriticalSpeed) else hunting_speed(veh, hunting_speeds)
        row, hunting_note = _hunting_row(veh.name, cs)
        rows.append(row)
    df = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    df["order"] = df["order"].astype("Int64")
    df.attrs.update(
        {
            "vehicle": veh.name,
            "bogie_distance_m": p,
            "wheelbase_m": w,
            "speed_range_kmh": (lo, hi),
            "orders": int(orders),
            "hunting": hunting_note,
            "frequency": "frequency_hz is f_n, the " + FREQUENCY_DEFINITIONS["f_n"],
            "formulas": (
                "symmetric modes: maxima V = p f/m, zeros V = p f/(m - 1/2); antisymmetric "
                "modes: maxima V = p f/(m - 1/2), zeros V = p f/m (p = 2 lb, seed 003 eq. 13); "
                "wheelbase zeros V = w f/(n - 1/2) (w = 2 lw, seed 002 eq. 16)"
            ),
        }
    )
    return df


def _peak(u: np.ndarray) -> float:
    """The value of largest magnitude of u."""
    return float(u[int(np.argmax(np.abs(u)))])


def _mode_rows(vehicle: str, mode, p: float, w: float, orders: int, lo: float, hi: float):
    """Table rows of one carbody mode: every bogie-base maximum / zero and wheelbase zero
    of order ≤ ``orders`` with a speed in [lo, hi] km/h (p, w [m])."""
    base = {
        "vehicle": vehicle,
        "mode": mode.name,
        "label": mode.label,
        "origin": mode.origin,
        "direction": mode.direction,
        "symmetry": mode.symmetry,
        "symmetric_share": mode.symmetric_share,
        "pivot_ratio": mode.pivot_ratio,
        "frequency_hz": mode.frequency,
        "damping_ratio": mode.damping_ratio,
    }
    bb = bogie_base_speeds(mode.frequency, p, mode.symmetry, orders)
    families = (
        ("bogie_base_maximum", bb["maximum"]),
        ("bogie_base_zero", bb["zero"]),
        ("wheelbase_zero", wheelbase_zero_speeds(mode.frequency, w, orders)),
    )
    rows = []
    for cond, speeds in families:
        for m, v in enumerate(speeds, start=1):
            if not lo <= v * 3.6 <= hi:
                continue
            g_b, g_w = _gains(mode.frequency, float(v), p, w, mode.symmetry)
            rows.append(
                base
                | {
                    "condition": cond,
                    "order": m,
                    "wavelength_m": float(v) / mode.frequency,
                    "speed_m_s": float(v),
                    "speed_kmh": float(v) * 3.6,
                    "bogie_base_gain": g_b,
                    "wheelbase_gain": g_w,
                }
            )
    return rows


def _hunting_row(vehicle: str, cs: CriticalSpeed) -> tuple[dict, str]:
    """The hunting row of the table and its note for the attrs."""
    scan = f"{cs.scan_speeds[0] * 3.6:.0f}–{cs.scan_speeds[-1] * 3.6:.0f} km/h"
    row = dict.fromkeys(TABLE_COLUMNS, float("nan"))
    row.update(
        {
            "vehicle": vehicle,
            "mode": "hunting",
            "origin": "eigen-analysis",
            "direction": "y",
            "symmetry": "",
            "condition": "hunting",
            "order": pd.NA,
        }
    )
    if cs.found:
        row.update(
            {
                "label": cs.label,
                "frequency_hz": cs.frequency,
                "damping_ratio": 0.0,
                "speed_m_s": cs.speed,
                "speed_kmh": cs.speed_kmh,
                "wavelength_m": cs.speed / cs.frequency if cs.frequency > 0 else np.nan,
            }
        )
        return row, f"{cs.speed_kmh:.1f} km/h ({cs.label}, {cs.frequency:.3f} Hz)"
    row["label"] = (
        f"no linear instability in {scan} "
        f"(least damping ratio {float(np.min(cs.scan_damping)):.4f})"
    )
    return row, row["label"]


# --------------------------------------------------------------------------- output
_FORMATS = {
    "symmetric_share": "{:.3f}",
    "pivot_ratio": "{:+.3f}",
    "frequency_hz": "{:.3f}",
    "damping_ratio": "{:.4f}",
    "wavelength_m": "{:.3f}",
    "speed_m_s": "{:.2f}",
    "speed_kmh": "{:.1f}",
    "bogie_base_gain": "{:.3f}",
    "wheelbase_gain": "{:.3f}",
}


def _cell(col: str, value) -> str:
    if value is None or value is pd.NA:
        return ""
    if isinstance(value, float | np.floating):
        if not math.isfinite(float(value)):
            return ""
        return _FORMATS.get(col, "{:.6g}").format(float(value))
    return str(value)


def _summary_lines(df: pd.DataFrame) -> list[str]:
    a = df.attrs
    lines = []
    if "bogie_distance_m" in a:
        lo, hi = a.get("speed_range_kmh", (float("nan"), float("nan")))
        lines.append(
            f"Vehicle {a.get('vehicle', '')}: bogie-centre distance "
            f"p = {a['bogie_distance_m']:.3f} m, wheelbase w = {a['wheelbase_m']:.3f} m; "
            f"speeds {lo:g}–{hi:g} km/h, orders 1–{a.get('orders', '')}."
        )
    if "frequency" in a:
        lines.append(f"Frequencies: {a['frequency']}.")
    if "formulas" in a:
        lines.append(f"Formulas: {a['formulas']}.")
    if "hunting" in a:
        lines.append(f"Hunting (linear critical speed): {a['hunting']}.")
    return lines


def table_to_markdown(df: pd.DataFrame, title: str | None = None) -> str:
    """The table as GitHub-flavoured Markdown (a title, notes from ``attrs``, the table)."""
    cols = list(df.columns)
    esc = lambda s: s.replace("|", "\\|")  # noqa: E731
    out = [f"# {title or 'Critical velocities: ' + str(df.attrs.get('vehicle', ''))}", ""]
    out += [*(esc(line) for line in _summary_lines(df)), ""]
    out.append("| " + " | ".join(cols) + " |")
    out.append("|" + "|".join("---" for _ in cols) + "|")
    for rec in df.itertuples(index=False):
        out.append(
            "| " + " | ".join(esc(_cell(c, v)) for c, v in zip(cols, rec, strict=True)) + " |"
        )
    return "\n".join(out) + "\n"


def table_to_html(df: pd.DataFrame, title: str | None = None, full_page: bool = True) -> str:
    """The table as HTML: a complete self-contained page, or only the ``<table>`` element."""
    cols = list(df.columns)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join(
        "<tr>"
        + "".join(f"<td>{html.escape(_cell(c, v))}</td>" for c, v in zip(cols, rec, strict=True))
        + "</tr>"
        for rec in df.itertuples(index=False)
    )
    table = f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    if not full_page:
        return table
    t = html.escape(title or "Critical velocities: " + str(df.attrs.get("vehicle", "")))
    notes = "".join(f"<p>{html.escape(line)}</p>" for line in _summary_lines(df))
    css = (
        "body{font-family:system-ui,Helvetica,Arial,sans-serif;margin:2em}"
        "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:.2em .5em;"
        "text-align:right}th{background:#f0f0f0}"
    )
    return (
        f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>{t}</title>"
        f"<style>{css}</style></head><body><h1>{t}</h1>{notes}{table}</body></html>\n"
    )


def format_table_text(df: pd.DataFrame) -> str:
    """The table as plain text for a terminal: one block per mode, after a line that
    defines the frequency shown (f_n, :data:`FREQUENCY_DEFINITIONS`)."""
    lines = [f"f_n: {FREQUENCY_DEFINITIONS['f_n']}"]
    for name, g in df.groupby("mode", sort=False):
        first = g.iloc[0]
        if name == "hunting":
            if math.isfinite(float(first.speed_kmh)):
                lines.append(
                    f"hunting: {first.speed_kmh:.1f} km/h, {first.frequency_hz:.3f} Hz, "
                    f"{first.label}"
                )
            else:
                lines.append(f"hunting: {first.label}")
            continue
        share = (
            ""
            if not math.isfinite(float(first.symmetric_share))
            else (f", symmetric share {first.symmetric_share:.2f}")
        )
        zeta = (
            ""
            if not math.isfinite(float(first.damping_ratio))
            else (f", zeta {first.damping_ratio:.4f}")
        )
        origin = "" if first.origin == "eigen-analysis" else f" [{first.origin}]"
        lines.append(
            f"{name}{origin}: f_n {first.frequency_hz:.3f} Hz, {first.symmetry}{share}"
            f"{zeta} - {first.label}"
        )
        for r in g.itertuples(index=False):
            lines.append(
                f"  {r.condition:<19} m={r.order:<2} {r.speed_kmh:7.1f} km/h  "
                f"lambda = {r.wavelength_m:7.3f} m  gains: bogie base "
                f"{r.bogie_base_gain:.2f}, wheelbase {r.wheelbase_gain:.2f}"
            )
    return "\n".join(lines)


def write_table(df: pd.DataFrame, path: str | Path, title: str | None = None) -> Path:
    """Write the table by extension: ``.csv``, ``.md`` (Markdown) or ``.html`` / ``.htm``.

    The file is written atomically (no partial file on error).

    Raises
    ------
    InputError
        Unknown extension or missing output folder.
    """
    target = Path(path)
    ext = target.suffix.lower()
    if ext == ".csv":
        text = df.to_csv(index=False, float_format="%.6g")
    elif ext in (".md", ".markdown"):
        text = table_to_markdown(df, title)
    elif ext in (".html", ".htm"):
        text = table_to_html(df, title)
    else:
        raise InputError(
            f"{path}: unknown table format {ext or '(none)'!r}; use .csv, .md or .html"
        )
    write_text_atomic(target, text)
    return target


# --------------------------------------------------------------------------- from the response
@dataclass(frozen=True)
class ResponseCriticalSpeeds:
    """Critical speeds read from a speed sweep of the response.

    Attributes
    ----------
    speed_kmh : speeds of the local maxima of ``gain``, refined by a parabola
        through the three sweep points around each [km/h]
    gain : band content of the output per unit band content of the input at
        each maximum [(m/s²)² per (m/s²)², i.e. -]
    scan_kmh, scan_gain : the sweep itself [km/h], [-]
    band : (f_lo, f_hi) of the band around the mode [Hz]
    location, direction, input_kind : the output point and the track input used
    """

    speed_kmh: np.ndarray
    gain: np.ndarray
    scan_kmh: np.ndarray
    scan_gain: np.ndarray
    band: tuple[float, float]
    location: str
    direction: str
    input_kind: str


def response_critical_speeds(
    vehicle,
    track,
    speed_kmh: Sequence[float],
    band: tuple[float, float],
    *,
    location: str = "centre",
    direction: str = "z",
    input_kind: str = "vertical",
    df: float = 0.01,
    min_prominence: float = 0.2,
) -> ResponseCriticalSpeeds:
    """Critical speeds of a carbody mode from the model's response along a sweep.

    At each speed the acceleration PSD of ``location`` (from
    :func:`rideq.sweep`) is integrated over ``band`` and divided by the
    acceleration PSD of the track input ``input_kind`` integrated over the same
    band, which removes the track spectrum's own trend with speed; the local
    maxima of that gain along the speed grid are the critical speeds.

    Parameters
    ----------
    vehicle, track : as for :func:`rideq.sweep`
    speed_kmh : increasing speed grid, at least 3 speeds [km/h]
    band : frequency band around the mode [Hz]
    location, direction : output point and direction
    input_kind : track irregularity type used to normalise
    df : frequency step of the band grid [Hz]
    min_prominence : keep maxima whose gain exceeds the higher of the two
        neighbouring minima by this fraction of the maximum's own gain [-]

    Returns
    -------
    ResponseCriticalSpeeds

    Notes
    -----
    Diana et al. (2002, seed 003) eqs 9–13 predict maxima of a symmetric mode at
    V = p f/m; this function finds them without that formula.
    """
    from .._validate import speeds
    from ..excitation import input_psd
    from ..speedsweep import sweep
    from ..track import TrackSpectrum, load_track

    kmh = speeds(speed_kmh, "speed_kmh")
    if kmh.size < 3:
        raise InputError("speed_kmh: need at least 3 increasing speeds > 0")
    f_lo, f_hi = (float(b) for b in band)
    if not (0 < f_lo < f_hi and math.isfinite(f_hi)):
        raise InputError(f"band: need 0 < f_lo < f_hi (got {band!r})")
    trk = load_track(track) if not isinstance(track, TrackSpectrum) else track
    f = np.arange(f_lo, f_hi + 0.5 * df, df)
    ds = sweep(vehicle, trk, speed_kmh=kmh, frequency=f, locations=[location], comfort=False)
    out = ds.psd.sel(location=location, direction=direction).values
    w4 = (2 * np.pi * f) ** 4
    gain = np.array(
        [
            np.trapezoid(out[i], f) / np.trapezoid(w4 * input_psd(trk, input_kind, f, v / 3.6), f)
            for i, v in enumerate(kmh)
        ]
    )
    speeds, gains = [], []
    for i in range(1, kmh.size - 1):
        if not (gain[i] >= gain[i - 1] and gain[i] > gain[i + 1]):
            continue
        # lowest gain on each side before the gain rises above this maximum again
        lo_side = gain[: i + 1][::-1]
        hi_side = gain[i:]
        left = np.nanmin(lo_side[: np.argmax(lo_side > gain[i]) or None])
        right = np.nanmin(hi_side[: np.argmax(hi_side > gain[i]) or None])
        if gain[i] - max(left, right) < min_prominence * gain[i]:
            continue
        x, y = kmh[i - 1 : i + 2], gain[i - 1 : i + 2]
        a, b, c = np.polyfit(x, y, 2)
        xv = -b / (2 * a) if a < 0 else kmh[i]
        speeds.append(float(np.clip(xv, x[0], x[-1])))
        gains.append(float(np.polyval([a, b, c], speeds[-1])))
    return ResponseCriticalSpeeds(
        np.array(speeds),
        np.array(gains),
        kmh,
        gain,
        (f_lo, f_hi),
        location,
        direction,
        input_kind,
    )
