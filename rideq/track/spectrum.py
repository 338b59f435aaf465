"""The :class:`TrackSpectrum` object: a set of irregularity spectra with a band."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rideq.errors import InputError
from rideq.track.conversion import check_speed, spatial_to_temporal
from rideq.track.spectra import TYPES

__all__ = [
    "Component",
    "PeriodicComponent",
    "WheelPolygon",
    "TrackSpectrum",
    "CONFIDENCE_MARKS",
    "QUANTITIES",
]

#: Confidence marks (docs/design.md): V2 two sources agree, V1 one source,
#: D derived and checked, U not confirmed, provisional = chosen by rideq (see file).
CONFIDENCE_MARKS: tuple[str, ...] = ("V2", "V1", "D", "U", "provisional")

#: Quantity of an irregularity and the unit of its spatial PSD.
QUANTITIES: Mapping[str, str] = MappingProxyType(
    {"displacement": "m2 (rad/m)-1", "angle": "rad2 (rad/m)-1"}
)

_TWO_PI = 2.0 * math.pi
# Band edges are inclusive; this relative slack keeps Ω = 2π/λ computed by a
# different route (e.g. 2πf/V with f = V/λ) inside the band.
_EDGE_RTOL = 1e-12


@dataclass(frozen=True, eq=False)
class Component:
    """One irregularity type of a track spectrum.

    Attributes
    ----------
    kind
        Irregularity type (``"vertical"``, ``"alignment"``, ``"cross_level"``, ``"gauge"``).
    psd
        Callable S_Ω(Ω) for Ω > 0 without band limits or track factor. [m² or rad² (rad/m)⁻¹]
    quantity
        ``"displacement"`` [m] or ``"angle"`` [rad].
    confidence
        One of :data:`CONFIDENCE_MARKS`.
    source, assumption
        Provenance text from the data file.
    parameters
        The constants the PSD was built from (as given in the file, units noted there).
    breakpoints
        Wavenumbers where the PSD is not smooth (piecewise forms), used to split
        the variance quadrature. [rad/m]
    """

    kind: str
    psd: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    quantity: str
    confidence: str
    source: str = ""
    assumption: str = ""
    parameters: Mapping[str, Any] = field(default_factory=dict)
    breakpoints: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in TYPES:
            raise InputError(f"unknown irregularity type {self.kind!r}; expected one of {TYPES}")
        if self.quantity not in QUANTITIES:
            raise InputError(
                f"{self.kind}: unknown quantity {self.quantity!r}; expected one of "
                f"{tuple(QUANTITIES)}"
            )
        if self.confidence not in CONFIDENCE_MARKS:
            raise InputError(
                f"{self.kind}: unknown confidence mark {self.confidence!r}; expected one of "
                f"{CONFIDENCE_MARKS}"
            )

    @property
    def units(self) -> str:
        """Unit of the spatial PSD."""
        return QUANTITIES[self.quantity]


@dataclass(frozen=True)
class PeriodicComponent:
    """A periodic irregularity of one type: a dip repeated every ``wavelength``.

    Each dip is a raised cosine of length d and depth h,
    z(x) = −(h/2)(1 + cos 2πx/d) for |x| ≤ d/2 (rail joints, welds), repeated
    every λ.  Its Fourier series is z = c₀ + Σ 2c_n cos(2πnx/λ) with

        c_n = −(h d / 2λ) · sinc(u) / (1 − u²),   u = n d/λ,  sinc(u) = sin πu/(πu),

    so harmonic n is a line at f = nV/λ of mean square 2c_n² [m²].  d = λ is a
    pure sinusoid of amplitude h/2 (c_n = 0 for n ≥ 2).

    Attributes
    ----------
    kind : irregularity type (``"vertical"``, …)
    wavelength : period λ [m]
    depth : dip depth h [m]
    dip_length : dip length d, 0 < d ≤ λ [m]
    """

    kind: str
    wavelength: float
    depth: float
    dip_length: float

    def __post_init__(self) -> None:
        if self.kind not in TYPES:
            raise InputError(f"unknown irregularity type {self.kind!r}; expected one of {TYPES}")
        vals = (self.wavelength, self.depth, self.dip_length)
        if not all(math.isfinite(v) and v > 0 for v in vals) or self.dip_length > self.wavelength:
            raise InputError(
                "periodic irregularity needs finite wavelength, depth, dip length > 0 [m] and "
                f"dip_length <= wavelength, got {vals}"
            )

    @classmethod
    def sinusoid(cls, kind: str, wavelength: float, amplitude: float) -> PeriodicComponent:
        """A sinusoid a·cos(2πx/λ): the dip with d = λ and h = 2a."""
        return cls(kind, float(wavelength), 2.0 * float(amplitude), float(wavelength))

    def coefficients(self, n: NDArray) -> NDArray[np.float64]:
        """Fourier coefficients c_n of the dip train (class doc) [m]."""
        u = np.asarray(n, dtype=float) * self.dip_length / self.wavelength
        den = 1.0 - u**2
        near = np.abs(den) < 1e-9
        ratio = np.where(near, 0.5, np.sinc(u) / np.where(near, 1.0, den))
        return -0.5 * self.depth * self.dip_length / self.wavelength * ratio

    def lines(self, speed: float, f_max: float) -> list[tuple[float, float]]:
        """(frequency [Hz], mean square [m²]) of the harmonics n·V/λ ≤ ``f_max``."""
        V = check_speed(speed)
        n = np.arange(1, int(f_max * self.wavelength / V) + 1)
        c = self.coefficients(n)
        lam = self.wavelength
        return [(float(k * V / lam), float(2 * ck**2)) for k, ck in zip(n, c, strict=True)]

    def profile(self, x: ArrayLike, phase: float = 0.0, derivative: bool = False):
        """z(x) (or dz/dx) of the dip train, a dip centred at x = φλ/2π + mλ [m or m/m]."""
        xs = np.asarray(x, dtype=float) - phase * self.wavelength / _TWO_PI
        s = (xs + 0.5 * self.wavelength) % self.wavelength - 0.5 * self.wavelength
        inside = np.abs(s) <= 0.5 * self.dip_length
        q = _TWO_PI / self.dip_length
        if derivative:
            return np.where(inside, 0.5 * self.depth * q * np.sin(q * s), 0.0)
        return np.where(inside, -0.5 * self.depth * (1.0 + np.cos(q * s)), 0.0)

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "wavelength_m": self.wavelength,
            "depth_m": self.depth,
            "dip_length_m": self.dip_length,
            "amplitude_m": float(2 * abs(self.coefficients(np.array([1]))[0])),
        }


@dataclass(frozen=True)
class WheelPolygon:
    """An out-of-round (polygonal) wheel: a displacement a·sin(n·θ + φ) at its contact.

    A wheel of diameter D rolling at speed V turns at θ̇ = 2V/D, so order n
    gives one line at f = n·V/(π·D) [Hz] of mean square a²/2 [m²] in the input
    of each affected wheel.  Wheels have independent phases: unlike the
    track's components the line is *not* coherent between wheels, so its power
    at an output is Σ_j |H_j(f)|²·a²/2 over the affected wheels j, with H_j
    the per-wheel response (no track delay) — see e.g. Nielsen & Johansson,
    Proc. IMechE F 214 (2000), "Out-of-round railway wheels — a literature
    survey", for the order–frequency relation.

    Attributes
    ----------
    kind : irregularity type of the input (``"vertical"``)
    order : polygon order n (number of lobes), integer >= 1 [-]
    amplitude : lobe amplitude a [m]
    diameter : wheel diameter D [m]
    wheels : affected wheel numbers (1 = leading), ``()`` = every wheel
    """

    kind: str
    order: int
    amplitude: float
    diameter: float
    wheels: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in TYPES:
            raise InputError(f"unknown irregularity type {self.kind!r}; expected one of {TYPES}")
        n = self.order
        if not isinstance(n, int | float) or isinstance(n, bool) or int(n) != n or n < 1:
            raise InputError(
                f"wheel out-of-round order must be an integer >= 1, got {self.order!r}"
            )
        vals = (self.amplitude, self.diameter)
        if not all(math.isfinite(v) and v > 0 for v in vals):
            raise InputError(
                f"wheel out-of-round needs finite amplitude and diameter > 0 [m], got {vals}"
            )
        if any(int(w) != w or w < 1 for w in self.wheels):
            raise InputError(f"wheel numbers start at 1, got {self.wheels!r}")

    def frequency(self, speed: float) -> float:
        """Line frequency n·V/(π·D) at ``speed`` [m/s]. [Hz]"""
        return self.order * check_speed(speed) / (math.pi * self.diameter)

    def acts_on(self, wheel: int) -> bool:
        """Whether wheel number ``wheel`` is out of round."""
        return not self.wheels or wheel in self.wheels

    def lines(self, speed: float, f_max: float) -> list[tuple[float, float]]:
        """(frequency [Hz], mean square per wheel [m²]) if the line is ≤ ``f_max``."""
        f = self.frequency(speed)
        return [(f, 0.5 * self.amplitude**2)] if f <= f_max else []

    def displacement(self, x: ArrayLike, phase: float = 0.0, derivative: bool = False):
        """a·sin(2n·x/D + φ) at distance rolled x [m] (or its x-derivative [m/m])."""
        q = 2.0 * self.order / self.diameter
        arg = q * np.asarray(x, dtype=float) + phase
        return self.amplitude * (q * np.cos(arg) if derivative else np.sin(arg))

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "order": int(self.order),
            "amplitude_m": self.amplitude,
            "diameter_m": self.diameter,
            "wheelset": list(self.wheels) if self.wheels else "all",
        }


def _check_limits(lambda_min: Any, lambda_max: Any) -> tuple[float, float]:
    """The wavelength band (λ_min, λ_max) [m]: numbers (not booleans or strings, the
    shared :func:`rideq._validate.number`), finite, 0 < λ_min < λ_max, and λ_min
    within :data:`rideq._validate.MAGNITUDE` (a subnormal λ_min has an infinite
    wavenumber 2π/λ_min)."""
    from rideq._validate import number

    lo = number(lambda_min, "lambda_min", kind="positive", unit="m", magnitude=True)
    hi = number(lambda_max, "lambda_max (> lambda_min)", kind="positive", unit="m")
    if hi <= lo:
        raise InputError(
            "wavelength limits must satisfy 0 < lambda_min < lambda_max (finite, in m), "
            f"got lambda_min={lambda_min!r}, lambda_max={lambda_max!r}"
        )
    return lo, hi


def _factor(value: Any, name: str) -> float:
    """A track-level factor: finite, > 0 and within :data:`rideq._validate.MAGNITUDE`,
    so that factor × PSD keeps full precision (no subnormal or overflowing PSDs)."""
    from rideq._validate import number

    return number(value, name, kind="positive", magnitude=True)


class TrackSpectrum:
    """Spatial PSDs of the irregularity types of one track, limited to a wavelength band.

    Usually obtained from :func:`rideq.track.load_track`.

    Parameters
    ----------
    name
        Short name (shipped name or file stem).
    title
        Human-readable description.
    source
        Overall source of the spectrum (each component has its own too).
    components
        One :class:`Component` per irregularity type defined.
    wavelength_limits
        (λ_min, λ_max): the PSDs are zero outside 2π/λ_max <= Ω <= 2π/λ_min. [m]
    factor
        Track-level factor multiplying every PSD (1 for the published level). [-]
    assumption
        Notes on choices made where the sources are silent.
    path
        File the spectrum was read from, if any.
    model
        Name of the analytic form (``"ore_b176"``, ``"fra"``, ``"chinese_hsr"``,
        ``"power_law"``, ``"tabulated"``).

    Notes
    -----
    Conventions (rideq DESIGN §3): one-sided PSDs; spatial PSDs per rad/m, wavenumber
    Ω in rad/m; temporal PSDs per Hz, S_f(f) = (2π/V)·S_Ω(2πf/V) (docs/design.md §2).
    """

    def __init__(
        self,
        name: str,
        title: str,
        source: str,
        components: Mapping[str, Component],
        wavelength_limits: tuple[float, float],
        *,
        factor: float = 1.0,
        assumption: str = "",
        path: str | None = None,
        model: str = "",
    ) -> None:
        if not components:
            raise InputError(f"track {name!r} defines no irregularity type")
        for kind, comp in components.items():
            if kind != comp.kind:
                raise InputError(f"track {name!r}: component {kind!r} is labelled {comp.kind!r}")
        self.name = str(name)
        self.title = str(title)
        self.source = str(source)
        self.assumption = str(assumption)
        self.path = path
        self.model = model
        self._components = MappingProxyType({k: components[k] for k in TYPES if k in components})
        self._limits = _check_limits(*wavelength_limits)
        self.factor = _factor(factor, "track factor")
        self.periodic: tuple[PeriodicComponent, ...] = ()
        self.wheel_periodic: tuple[WheelPolygon, ...] = ()

    # ------------------------------------------------------------------ metadata
    @property
    def types(self) -> tuple[str, ...]:
        """Irregularity types this spectrum defines, in the order of ``TYPES``."""
        return tuple(self._components)

    @property
    def wavelength_limits(self) -> tuple[float, float]:
        """(λ_min, λ_max) of the band. [m]"""
        return self._limits

    @property
    def wavenumber_limits(self) -> tuple[float, float]:
        """(2π/λ_max, 2π/λ_min) of the band. [rad/m]"""
        lo, hi = self._limits
        return _TWO_PI / hi, _TWO_PI / lo

    def frequency_limits(self, speed: float) -> tuple[float, float]:
        """Time-frequency band (V/λ_max, V/λ_min) seen at ``speed`` [m/s]. [Hz]"""
        V = check_speed(speed)
        lo, hi = self._limits
        return V / hi, V / lo

    def component(self, kind: str) -> Component:
        """The :class:`Component` of irregularity type ``kind``."""
        try:
            return self._components[kind]
        except (KeyError, TypeError):
            raise InputError(
                f"track {self.name!r} has no irregularity type {kind!r}; "
                f"it defines: {', '.join(self.types)}"
            ) from None

    def quantity(self, kind: str) -> str:
        """``"displacement"`` (m) or ``"angle"`` (rad) for type ``kind``."""
        return self.component(kind).quantity

    def units(self, kind: str) -> str:
        """Unit of the spatial PSD of ``kind``: ``"m2 (rad/m)-1"`` or ``"rad2 (rad/m)-1"``."""
        return self.component(kind).units

    def temporal_units(self, kind: str) -> str:
        """Unit of the temporal PSD of ``kind``: ``"m2 Hz-1"`` or ``"rad2 Hz-1"``."""
        return "m2 Hz-1" if self.quantity(kind) == "displacement" else "rad2 Hz-1"

    def confidence(self, kind: str) -> str:
        """Confidence mark of ``kind``: ``"V2"``, ``"V1"``, ``"D"``, ``"U"``, ``"provisional"``."""
        return self.component(kind).confidence

    # ------------------------------------------------------------------ values
    def spatial(self, kind: str, Omega: ArrayLike) -> NDArray[np.float64]:
        """One-sided spatial PSD of ``kind``, zero outside the band.

        Parameters
        ----------
        kind
            Irregularity type.
        Omega
            Wavenumbers, >= 0. [rad/m]

        Returns
        -------
        ndarray
            S_Ω(Ω), same shape as ``Omega``. [m² (rad/m)⁻¹] or [rad² (rad/m)⁻¹]
        """
        comp = self.component(kind)
        O = np.asarray(Omega, dtype=float)
        if not np.all(np.isfinite(O)):
            raise InputError("wavenumber Omega contains non-finite values")
        if np.any(O < 0.0):
            raise InputError(f"wavenumber Omega must be >= 0 rad/m, got minimum {O.min()!r}")
        lo, hi = self.wavenumber_limits
        inside = (O >= lo * (1.0 - _EDGE_RTOL)) & (O <= hi * (1.0 + _EDGE_RTOL))
        out = np.zeros(O.shape)
        if np.any(inside):
            out[inside] = self.factor * np.asarray(comp.psd(O[inside]), dtype=float)
        return out

    def temporal(self, kind: str, f: ArrayLike, speed: float) -> NDArray[np.float64]:
        """One-sided temporal PSD per Hz of ``kind`` seen at ``speed``.

        Parameters
        ----------
        kind
            Irregularity type.
        f
            Time frequencies, >= 0 (0 gives 0). [Hz]
        speed
            Vehicle speed, > 0. [m/s]

        Returns
        -------
        ndarray
            S_f(f) = (2π/V)·S_Ω(2πf/V). [m² Hz⁻¹] or [rad² Hz⁻¹]

        Notes
        -----
        docs/design.md §2, verified in ``tests/track/test_conversion.py``: the
        integral over V/λ_max..V/λ_min equals :meth:`variance`.
        """
        self.component(kind)
        return spatial_to_temporal(lambda O: self.spatial(kind, O), f, speed)

    def variance(
        self, kind: str, lambda_min: float | None = None, lambda_max: float | None = None
    ) -> float:
        """Variance ∫ S_Ω dΩ of ``kind`` over a wavelength range.

        Parameters
        ----------
        kind
            Irregularity type.
        lambda_min, lambda_max
            Wavelength range [m]; default the spectrum's band.  The PSD is zero
            outside the band, so a wider range integrates only the band.

        Returns
        -------
        float
            Variance. [m²] or [rad²]

        Notes
        -----
        Adaptive Gauss–Kronrod quadrature (``scipy.integrate.quad``) in ln Ω,
        split at the breakpoints of piecewise forms; relative tolerance 1e-11.
        """
        comp = self.component(kind)
        band_lo, band_hi = self._limits
        lam_lo = band_lo if lambda_min is None else lambda_min
        lam_hi = band_hi if lambda_max is None else lambda_max
        lam_lo, lam_hi = _check_limits(lam_lo, lam_hi)
        O_lo = _TWO_PI / min(lam_hi, band_hi)
        O_hi = _TWO_PI / max(lam_lo, band_lo)
        if O_lo >= O_hi:
            return 0.0
        edges = [O_lo, *sorted(b for b in comp.breakpoints if O_lo < b < O_hi), O_hi]

        def integrand(u: float) -> float:
            O = math.exp(u)
            return float(comp.psd(np.array([O]))[0]) * O

        from scipy import integrate  # (not at import: keeps the CLI start-up light)

        total = 0.0
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            val, _err = integrate.quad(
                integrand, math.log(a), math.log(b), epsabs=0.0, epsrel=1e-11, limit=200
            )
            total += val
        return self.factor * total

    def rms(
        self, kind: str, lambda_min: float | None = None, lambda_max: float | None = None
    ) -> float:
        """Standard deviation √variance over the band (see :meth:`variance`). [m] or [rad]"""
        return math.sqrt(self.variance(kind, lambda_min, lambda_max))

    # ------------------------------------------------------------------ derived
    def with_limits(
        self, lambda_min: float | None = None, lambda_max: float | None = None
    ) -> TrackSpectrum:
        """A new spectrum with another wavelength band [m] (``None`` keeps the current limit)."""
        lo, hi = self._limits
        new = self._copy()
        new._limits = _check_limits(
            lo if lambda_min is None else lambda_min, hi if lambda_max is None else lambda_max
        )
        return new

    def scaled(self, factor: float) -> TrackSpectrum:
        """A new spectrum with every PSD multiplied by ``factor`` (> 0) [-].

        Factors compound: ``trk.scaled(2).scaled(3).factor == 6 * trk.factor``.
        The factor, and the compounded one, must lie within
        :data:`rideq._validate.MAGNITUDE` (1e-100 … 1e100): a subnormal factor
        (e.g. 1e-316) would silently lose the PSDs' precision, or zero them.
        """
        f = _factor(factor, "scale factor")
        new = self._copy()
        new.factor = _factor(self.factor * f, f"track factor {self.factor:g} × scale factor")
        return new

    def with_periodic(self, *components: PeriodicComponent) -> TrackSpectrum:
        """A new spectrum with periodic irregularities added (joints, welds, sinusoids).

        The random part is unchanged; each :class:`PeriodicComponent` adds its
        harmonics as deterministic lines (:meth:`lines`) and its profile to the
        simulator's input."""
        for c in components:
            if not isinstance(c, PeriodicComponent):
                raise InputError(f"not a periodic track component: {c!r}")
            self.component(c.kind)
        new = self._copy()
        new.periodic = self.periodic + tuple(components)
        return new

    def with_wheel_periodic(self, *components: WheelPolygon) -> TrackSpectrum:
        """A new spectrum with per-wheel periodic inputs added (out-of-round wheels).

        Each :class:`WheelPolygon` adds one line per affected wheel, incoherent
        between wheels (:meth:`wheel_lines`), and its displacement to those
        wheels' inputs in the simulator."""
        for c in components:
            if not isinstance(c, WheelPolygon):
                raise InputError(f"not a wheel periodic component: {c!r}")
            self.component(c.kind)
        new = self._copy()
        new.wheel_periodic = self.wheel_periodic + tuple(components)
        return new

    def without_periodic(self) -> TrackSpectrum:
        """The random part alone (no track or wheel periodic component)."""
        new = self._copy()
        new.periodic = ()
        new.wheel_periodic = ()
        return new

    def wheel_lines(
        self, kind: str, speed: float, f_max: float
    ) -> list[tuple[float, float, WheelPolygon]]:
        """Per-wheel lines (frequency [Hz], mean square per wheel [m²], component) of
        type ``kind`` up to ``f_max`` [Hz] at ``speed`` [m/s]; the component tells
        which wheels (:meth:`WheelPolygon.acts_on`)."""
        return [
            (f, p, c)
            for c in self.wheel_periodic
            if c.kind == kind
            for f, p in c.lines(speed, f_max)
        ]

    def lines(self, kind: str, speed: float, f_max: float) -> list[tuple[float, float]]:
        """Deterministic lines (frequency [Hz], mean square [m²]) of type ``kind`` up to
        ``f_max`` [Hz] at ``speed`` [m/s]: the harmonics of the periodic components."""
        out: list[tuple[float, float]] = []
        for c in self.periodic:
            if c.kind == kind:
                out += c.lines(speed, f_max)
        return out

    def _copy(self) -> TrackSpectrum:
        new = object.__new__(TrackSpectrum)
        new.__dict__.update(self.__dict__)
        new._components = MappingProxyType({k: replace(c) for k, c in self._components.items()})
        return new

    def __repr__(self) -> str:
        lo, hi = self._limits
        fac = "" if self.factor == 1.0 else f", factor={self.factor:g}"
        per = f", periodic={len(self.periodic)}" if self.periodic else ""
        per += f", wheel_periodic={len(self.wheel_periodic)}" if self.wheel_periodic else ""
        return (
            f"TrackSpectrum({self.name!r}, types={self.types}, "
            f"wavelength_limits=({lo:g}, {hi:g}) m{fac}{per})"
        )
