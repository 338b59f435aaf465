"""Frequency weightings of whole-body vibration (EN 12299, ISO 2631-1, ISO 2631-4).

Every weighting is the analytic product of four building blocks,

    H(s) = K · H_h(s) · H_l(s) · H_t(s) · H_s(s),    s = j2πf,

evaluated exactly at the requested frequencies (no discretisation).  The
parameters live in ``data/comfort/weightings.toml`` with standard, edition,
parameter-set name, source and confidence; :func:`weighting_parameters` picks
one entry.

Notes
-----
Forms: ISO 2631-1:1997 Annex A and ISO 8041 (as written in public codes).  The
upward step has two equivalent writings; a gain ``K`` belongs to one of them:
``K = 0.4`` with the DC-normalised step equals ``K = 1.024`` with the ISO form
(for f5 = 2.5 Hz, f6 = 4 Hz, since (f6/f5)² = 2.56) [D].

The EN 12299 Wb parameter set is disputed and not verified against the EN text.
The default, ``"en12299-analyzer-fit"`` (Q4 = 0.55, Q5 = Q6 = 0.8), is the only
set that reproduces a commercial ride-vibration analyzer's EN Wb output on six
measured light-rail spectra (within 1.4 %); the set printed in two public codes
(Q4 = 0.63) stays selectable as ``"en12299-public-codes"`` and
``parameter_set="iso8041"`` evaluates EN indices with the ISO 2631-4 Wb.
"""

from __future__ import annotations

import math
import re
import sys
import tomllib
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rideq._data import data_dir
from rideq.comfort._spectral import (
    ComfortArray,
    as_frequency_grid,
    as_psd,
    check_rule,
    integrate,
)
from rideq.errors import InputError, file_context

__all__ = [
    "STANDARDS",
    "WeightingParameters",
    "normalize_standard",
    "high_pass",
    "low_pass",
    "transition",
    "upward_step",
    "load_weightings",
    "list_weightings",
    "weighting_parameters",
    "weighting",
    "weighted_psd",
    "weighted_rms",
    "DIRECTION_WEIGHTINGS",
    "floor_weighting",
]

STANDARDS = ("EN 12299", "ISO 2631-1", "ISO 2631-4")
DIRECTION_WEIGHTINGS: dict[str, dict[str, str]] = {
    "EN 12299": {"x": "Wd", "y": "Wd", "z": "Wb"},
    "ISO 2631-4": {"x": "Wd", "y": "Wd", "z": "Wb"},
    "ISO 2631-1": {"x": "Wd", "y": "Wd", "z": "Wk"},
}
"""Floor (seated / standing passenger) weighting per standard and direction: EN 12299
§6 and Annex A and ISO 2631-4:2001 weight vertical floor acceleration with Wb, ISO
2631-1:1997 Table 1 with Wk; horizontal with Wd in all three.  The one such map in
rideq (:func:`floor_weighting`)."""

_Q_BUTTERWORTH = 1.0 / math.sqrt(2.0)
_ALIASES = {
    "en12299": "EN 12299",
    "iso26311": "ISO 2631-1",
    "iso26314": "ISO 2631-4",
    "iso8041": "ISO 2631-4",
}


def normalize_standard(standard: str) -> tuple[str, str | None]:
    """Canonical standard name and the edition year asked for, if any.

    Accepts ``"EN 12299"``, ``"EN12299"``, ``"en 12299:2009"``, ``"ISO 2631-1"``,
    ``"iso2631-4"``, ``"ISO 8041"`` (→ ISO 2631-4) and similar spellings.

    Returns
    -------
    (name, year)
        ``name`` is one of :data:`STANDARDS`; ``year`` is the edition year
        written after a colon, or None.
    """
    if not isinstance(standard, str):
        raise InputError(f"standard: expected a name such as 'EN 12299' (got {standard!r})")
    text = standard.strip()
    year = None
    m = re.fullmatch(r"(.*?)\s*:\s*(\d{4})", text)
    if m:
        text, year = m.group(1), m.group(2)
    key = re.sub(r"[\s\-_.]", "", text).lower()
    if key not in _ALIASES:
        raise InputError(f"standard: unknown standard {standard!r} (expected one of {STANDARDS})")
    return _ALIASES[key], year


def floor_weighting(direction: str, standard: str = "EN 12299") -> str:
    """Name of the floor weighting of ``direction`` (``"x"``, ``"y"``, ``"z"``) under
    ``standard`` (any spelling :func:`normalize_standard` accepts): Wb or Wk for z, Wd
    for x and y (:data:`DIRECTION_WEIGHTINGS`)."""
    std, _ = normalize_standard(standard)
    names = DIRECTION_WEIGHTINGS[std]
    if direction not in names:
        raise InputError(
            f"direction: expected one of {', '.join(map(repr, names))}, got {direction!r}"
        )
    return names[direction]


# --------------------------------------------------------------- building blocks
def _s(f: ArrayLike) -> NDArray[np.complex128]:
    return 2j * np.pi * np.asarray(f, dtype=float)


def high_pass(f: ArrayLike, f1: float, q1: float = _Q_BUTTERWORTH) -> NDArray[np.complex128]:
    """Band-limiting high-pass H_h = s²/(s² + ω1 s/Q1 + ω1²).

    Parameters
    ----------
    f
        Frequencies. [Hz]
    f1
        Corner frequency; 0 gives H_h = 1. [Hz]
    q1
        Quality factor. [-]

    Notes
    -----
    ISO 2631-1:1997 Annex A form.
    """
    s = _s(f)
    if f1 == 0:
        return np.ones_like(s)
    w1 = 2 * np.pi * f1
    return s**2 / (s**2 + w1 * s / q1 + w1**2)


def low_pass(f: ArrayLike, f2: float, q2: float = _Q_BUTTERWORTH) -> NDArray[np.complex128]:
    """Band-limiting low-pass H_l = ω2²/(s² + ω2 s/Q2 + ω2²).

    Parameters
    ----------
    f
        Frequencies. [Hz]
    f2
        Corner frequency. [Hz]
    q2
        Quality factor. [-]
    """
    s = _s(f)
    w2 = 2 * np.pi * f2
    return w2**2 / (s**2 + w2 * s / q2 + w2**2)


def transition(f: ArrayLike, f3: float | None, f4: float, q4: float) -> NDArray[np.complex128]:
    """Acceleration–velocity transition H_t = (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²).

    Parameters
    ----------
    f
        Frequencies. [Hz]
    f3
        Numerator corner; None or inf gives numerator 1. [Hz]
    f4
        Denominator corner. [Hz]
    q4
        Quality factor. [-]
    """
    s = _s(f)
    w4 = 2 * np.pi * f4
    num = 1.0 if f3 is None or math.isinf(f3) else 1.0 + s / (2 * np.pi * f3)
    return num / (1.0 + s / (q4 * w4) + s**2 / w4**2)


def upward_step(
    f: ArrayLike, f5: float, q5: float, f6: float, q6: float, form: str = "iso"
) -> NDArray[np.complex128]:
    """Upward step H_s in the ISO or the DC-normalised writing.

    Parameters
    ----------
    f
        Frequencies. [Hz]
    f5, f6
        Numerator and denominator corners. [Hz]
    q5, q6
        Quality factors. [-]
    form
        ``"iso"``: (s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²), DC gain (f5/f6)²;
        ``"dc-normalised"``: (1 + s/(Q5ω5) + s²/ω5²)/(1 + s/(Q6ω6) + s²/ω6²), DC gain 1.

    Notes
    -----
    The two writings differ by the constant (f5/f6)²; never combine the K of
    one with the other.
    """
    s = _s(f)
    w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
    if form == "iso":
        return (s**2 + w5 * s / q5 + w5**2) / (s**2 + w6 * s / q6 + w6**2)
    if form == "dc-normalised":
        return (1 + s / (q5 * w5) + s**2 / w5**2) / (1 + s / (q6 * w6) + s**2 / w6**2)
    raise InputError(f"form: unknown upward-step form {form!r} (expected 'iso' or 'dc-normalised')")


# --------------------------------------------------------------- parameter sets
@dataclass(frozen=True)
class WeightingParameters:
    """One weighting's analytic parameters and provenance.

    Attributes
    ----------
    name, standard, edition, parameter_set
        Identification recorded in results (e.g. ``"Wb"``, ``"EN 12299"``,
        ``"EN 12299:2009"``, ``"en12299-analyzer-fit"``).
    f1, f2, f3, f4, f5, f6
        Corner frequencies; ``f1 = 0`` means no high-pass, ``f3 = None`` a
        transition numerator of 1, ``f5 = f6 = None`` no upward step. [Hz]
    q1, q2, q4, q5, q6
        Quality factors. [-]
    k
        Gain belonging to ``form``. [-]
    form
        Writing of the upward step: ``"iso"`` or ``"dc-normalised"``.
    confidence, source, assumption, description
        Provenance as in the data file.
    default
        Whether this is the set used when none is requested.
    """

    name: str
    standard: str
    edition: str
    parameter_set: str
    f1: float
    f2: float
    f3: float | None
    f4: float
    q4: float
    f5: float | None = None
    q5: float | None = None
    f6: float | None = None
    q6: float | None = None
    k: float = 1.0
    form: str = "iso"
    q1: float = _Q_BUTTERWORTH
    q2: float = _Q_BUTTERWORTH
    confidence: str = "U"
    source: str = ""
    assumption: str = ""
    description: str = ""
    default: bool = False

    @property
    def has_step(self) -> bool:
        """Whether the weighting has an upward step H_s."""
        return self.f5 is not None

    def response(self, f: ArrayLike) -> NDArray[np.complex128]:
        """Complex weighting H(j2πf) at frequencies ``f`` [Hz]."""
        h = high_pass(f, self.f1, self.q1) * low_pass(f, self.f2, self.q2)
        h = h * transition(f, self.f3, self.f4, self.q4)
        if self.has_step:
            h = h * upward_step(f, self.f5, self.q5, self.f6, self.q6, self.form)
        return self.k * h

    def in_form(self, form: str) -> WeightingParameters:
        """The same curve written with the other upward-step form (K rescaled)."""
        if not self.has_step or form == self.form:
            return replace(self, form=form)
        ratio = (self.f6 / self.f5) ** 2  # K_iso = K_dc · (f6/f5)²
        if form == "iso" and self.form == "dc-normalised":
            return replace(self, form="iso", k=self.k * ratio)
        if form == "dc-normalised" and self.form == "iso":
            return replace(self, form="dc-normalised", k=self.k / ratio)
        raise InputError(f"form: unknown upward-step form {form!r}")

    def slowest_decay_rate(self) -> float:
        """Smallest |Re(pole)| of H(s) [1/s]: how slowly the impulse response dies out."""
        stages = [(self.f2, self.q2), (self.f4, self.q4)]
        if self.f1 > 0:
            stages.append((self.f1, self.q1))
        if self.has_step:
            stages.append((self.f6, self.q6))
        rates = []
        for fc, q in stages:
            w = 2 * np.pi * fc
            roots = np.roots([1.0, w / q, w**2])
            rates.append(float(np.min(np.abs(roots.real))))
        return min(rates)

    def attrs(self) -> dict[str, Any]:
        """Metadata recorded with every result computed with this weighting."""
        return {
            "weighting": self.name,
            "standard": self.standard,
            "edition": self.edition,
            "parameter_set": self.parameter_set,
            "weighting_confidence": self.confidence,
        }


_NUMERIC = ("f1", "f2", "f3", "f4", "q4", "f5", "q5", "f6", "q6", "k", "q1", "q2")
_TEXT = (
    "name",
    "standard",
    "edition",
    "parameter_set",
    "confidence",
    "source",
    "assumption",
    "description",
    "form",
    "same_as",
)
_REQUIRED = ("name", "standard", "edition", "parameter_set", "confidence", "source")


def _entry_error(path: Path, index: int, key: str | None, msg: str) -> InputError:
    where = file_context(path, key) if key else str(path)
    return InputError(f"{where}: weighting entry {index + 1}: {msg}")


@lru_cache(maxsize=8)
def _load(path_str: str) -> tuple[WeightingParameters, ...]:
    path = Path(path_str)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{path}: cannot read weighting table ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML ({exc})") from None
    entries = data.get("weighting")
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{path}: no [[weighting]] entries")
    raw: dict[str, dict[str, Any]] = {}
    out: list[WeightingParameters] = []
    pending: list[tuple[int, dict[str, Any]]] = []
    for i, e in enumerate(entries):
        for key in e:
            if key not in _NUMERIC and key not in _TEXT and key != "default":
                raise _entry_error(path, i, key, f"unknown key {key!r}")
        for key in _REQUIRED:
            if not isinstance(e.get(key), str) or not e.get(key):
                raise _entry_error(path, i, None, f"missing text field {key!r}")
        for key in _NUMERIC:
            if key in e:
                v = e[key]
                if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                    raise _entry_error(path, i, key, f"{key} must be a finite number (got {v!r})")
                if v < 0 or (v == 0 and key != "f1"):
                    raise _entry_error(path, i, key, f"{key} must be positive (got {v!r})")
        raw[f"{e['standard']}/{e['name']}"] = e
        pending.append((i, e))
    for i, e in pending:
        base = dict(e)
        if "same_as" in e:
            ref = raw.get(e["same_as"])
            if ref is None or "same_as" in ref:
                raise _entry_error(path, i, "same_as", f"same_as {e['same_as']!r} not found")
            base = {k: v for k, v in ref.items() if k in _NUMERIC or k == "form"}
            base.update({k: v for k, v in e.items() if k != "same_as"})
        for key in ("f1", "f2", "f4", "q4"):
            if key not in base:
                raise _entry_error(path, i, None, f"missing parameter {key!r}")
        step = [k in base for k in ("f5", "q5", "f6", "q6")]
        if any(step) and not all(step):
            raise _entry_error(path, i, None, "an upward step needs all of f5, q5, f6, q6")
        form = base.get("form", "iso")
        if form not in ("iso", "dc-normalised"):
            raise _entry_error(path, i, "form", f"unknown form {form!r}")
        kwargs = {k: float(base[k]) for k in _NUMERIC if k in base}
        out.append(
            WeightingParameters(
                name=base["name"],
                standard=base["standard"],
                edition=base["edition"],
                parameter_set=base["parameter_set"],
                form=form,
                f3=kwargs.pop("f3", None),
                confidence=base["confidence"],
                source=base["source"],
                assumption=base.get("assumption", ""),
                description=base.get("description", ""),
                default=bool(base.get("default", False)),
                **kwargs,
            )
        )
    return tuple(out)


def load_weightings(path: str | Path | None = None) -> tuple[WeightingParameters, ...]:
    """All weighting entries of a table (default: the shipped ``weightings.toml``).

    Parameters
    ----------
    path
        A TOML file in the form of ``data/comfort/weightings.toml``.
    """
    p = data_dir("comfort", "weightings.toml") if path is None else Path(path)
    return _load(str(p))


def list_weightings() -> list[dict[str, Any]]:
    """Shipped weightings as a list of dicts (name, standard, edition, parameter set, ...)."""
    return [asdict(w) for w in load_weightings()]


def weighting_parameters(
    name: str,
    standard: str = "EN 12299",
    parameter_set: str | WeightingParameters | None = None,
) -> WeightingParameters:
    """Select one weighting's parameters.

    Parameters
    ----------
    name
        ``"Wb"``, ``"Wc"``, ``"Wd"``, ``"Wk"``, ``"Wp"`` (case-insensitive).
    standard
        ``"EN 12299"``, ``"ISO 2631-1"`` or ``"ISO 2631-4"`` (aliases accepted,
        optionally with ``":YYYY"`` edition, which must match the table).
    parameter_set
        Name of a parameter set (default: the entry marked ``default``), or a
        :class:`WeightingParameters` to use as given.
    """
    if isinstance(parameter_set, WeightingParameters):
        return parameter_set
    std, year = normalize_standard(standard)
    table = load_weightings()
    same_std = [w for w in table if w.standard == std]
    hits = [w for w in same_std if w.name.lower() == str(name).lower()]
    if not hits:
        names = sorted({w.name for w in same_std})
        raise InputError(f"weighting: {std} has no weighting {name!r} (available: {names})")
    if parameter_set is None:
        chosen = [w for w in hits if w.default] or hits[:1]
    else:
        chosen = [w for w in hits if w.parameter_set == parameter_set]
        if not chosen:
            sets = [w.parameter_set for w in hits]
            raise InputError(
                f"parameter_set: {std} {hits[0].name} has no parameter set {parameter_set!r} "
                f"(available: {sets})"
            )
    w = chosen[0]
    if year is not None and not w.edition.endswith(year):
        raise InputError(f"standard: edition {year} of {std} is not available (have {w.edition})")
    return w


def weighting(
    f: ArrayLike,
    name: str,
    standard: str = "EN 12299",
    *,
    parameter_set: str | WeightingParameters | None = None,
) -> NDArray[np.complex128]:
    """Complex frequency weighting W(j2πf).

    Parameters
    ----------
    f
        Frequencies, any shape. [Hz]
    name
        Weighting name, e.g. ``"Wb"`` (vertical), ``"Wd"`` (horizontal),
        ``"Wc"`` (seat back), ``"Wk"`` (ISO 2631-1 vertical), ``"Wp"`` (roll).
    standard
        ``"EN 12299"`` (default), ``"ISO 2631-1"`` or ``"ISO 2631-4"``.
    parameter_set
        Parameter-set name (see ``data/comfort/weightings.toml``) or a
        :class:`WeightingParameters`; default: the standard's default set.

    Returns
    -------
    ndarray of complex
        Same shape as ``f``; |W| is dimensionless. [-]

    Notes
    -----
    Exact analytic evaluation at s = j2πf of K·H_h·H_l·H_t·H_s.
    EN 12299 Wb uses the set ``"en12299-analyzer-fit"`` (V1, not verified
    against the EN text) unless another is chosen.
    """
    params = weighting_parameters(name, standard, parameter_set)
    arr = np.asarray(f, dtype=float)
    if not np.isfinite(arr).all():
        raise InputError("f: frequencies must be finite")
    return params.response(arr)


def weighted_psd(
    f: ArrayLike,
    psd: ArrayLike,
    name: str,
    standard: str = "EN 12299",
    *,
    parameter_set: str | WeightingParameters | None = None,
) -> ComfortArray:
    """Frequency-weighted PSD |W(f)|²·G(f).

    Parameters
    ----------
    f
        Frequency grid, strictly increasing. [Hz]
    psd
        One-sided acceleration PSD, frequency on the last axis. [m² s⁻⁴ Hz⁻¹]
    name, standard, parameter_set
        As for :func:`weighting`.

    Returns
    -------
    ComfortArray
        Same shape as ``psd`` [m² s⁻⁴ Hz⁻¹], attrs naming the weighting.
    """
    fa = as_frequency_grid(f)
    g = as_psd(fa, psd)
    params = weighting_parameters(name, standard, parameter_set)
    out = np.abs(params.response(fa)) ** 2 * g
    return ComfortArray(
        out, {**params.attrs(), "units": "m2 s-4 Hz-1", "psd_convention": "one-sided"}
    )


def weighted_rms(
    f: ArrayLike,
    psd: ArrayLike,
    name: str,
    standard: str = "EN 12299",
    *,
    parameter_set: str | WeightingParameters | None = None,
    fmin: float | None = None,
    fmax: float | None = None,
    rule: str = "trapezoid",
) -> ComfortArray | Any:
    """Frequency-weighted r.m.s. acceleration a_w = √∫|W|²G df.

    Parameters
    ----------
    f
        Frequency grid, strictly increasing, any spacing. [Hz]
    psd
        One-sided acceleration PSD, frequency on the last axis; leading axes
        broadcast (e.g. speed, location, direction). [m² s⁻⁴ Hz⁻¹]
        An :class:`xarray.DataArray` may hold frequency on any dimension: the
        dimension of ``f`` when ``f`` is a 1-D DataArray, else ``"frequency"``,
        else its last dimension.
    name, standard, parameter_set
        As for :func:`weighting`.
    fmin, fmax
        Integration limits (default: the whole grid). [Hz]
    rule
        ``"trapezoid"`` (piecewise-linear PSD, default) or ``"bins"`` (line ×
        bin width), see :mod:`rideq.comfort._spectral`.

    Returns
    -------
    ComfortArray or xarray.DataArray
        Shape ``psd.shape[:-1]`` [m/s²]; attrs record weighting, standard,
        edition, parameter set and rule.  A DataArray ``psd`` gives a DataArray
        with its dimensions and coordinates except the frequency dimension.

    Notes
    -----
    EN 12299:2009 / ISO 2631-1:1997 r.m.s. of the weighted acceleration,
    computed in the frequency domain (Parseval: mean square = ∫ one-sided PSD df).
    """
    psd, relabel = _frequency_last(f, psd)
    fa = as_frequency_grid(f)
    check_rule(rule)
    wp = weighted_psd(fa, psd, name, standard, parameter_set=parameter_set)
    ms = integrate(fa, np.asarray(wp), rule, fmin, fmax)
    attrs = {
        **wp.attrs,
        "units": "m s-2",
        "long_name": f"{wp.attrs['weighting']}-weighted r.m.s.",
        "integration": rule,
    }
    return relabel(ComfortArray(np.sqrt(ms), attrs))


def _frequency_last(f: ArrayLike, psd: ArrayLike) -> tuple[ArrayLike, Any]:
    """An xarray PSD with its frequency dimension last, and a function relabelling a result.

    For anything but an :class:`xarray.DataArray` returns ``(psd, identity)``.
    For a DataArray the frequency dimension is that of a 1-D DataArray ``f``,
    else ``"frequency"``, else the last; the relabelling function turns a
    :class:`ComfortArray` of the remaining shape into a DataArray with the
    remaining dimensions, the coordinates not on the frequency dimension and
    the ComfortArray's attrs.
    """
    xr = sys.modules.get("xarray")  # a DataArray implies xarray is imported
    if xr is None or not isinstance(psd, xr.DataArray):
        return psd, lambda r: r
    f_dims = getattr(f, "dims", ())
    if len(f_dims) == 1 and f_dims[0] in psd.dims:
        fdim = f_dims[0]
    elif "frequency" in psd.dims:
        fdim = "frequency"
    elif psd.ndim:
        fdim = psd.dims[-1]
    else:
        return psd, lambda r: r  # 0-d: as_psd reports it
    moved = psd.transpose(..., fdim)
    dims = moved.dims[:-1]
    coords = {k: c for k, c in moved.coords.items() if fdim not in c.dims}

    def relabel(r: ComfortArray) -> Any:
        return xr.DataArray(
            np.asarray(r), dims=dims, coords=coords, attrs=dict(r.attrs), name="weighted_rms"
        )

    return moved.values, relabel
