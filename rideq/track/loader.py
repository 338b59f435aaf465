"""Reading track spectra from ``data/tracks/*.toml`` and user TOML/CSV files.

File formats (see also ``docs/tracks.md``)
-----------------------------------------
A spectrum file is TOML with top-level keys ``name`` (optional, default the file
stem), ``title``, ``model``, ``source`` and optional ``assumption``/``notes``;
a ``[band]`` table with ``lambda_min`` and ``lambda_max`` [m]; an optional
``[constants]`` table; and one table per irregularity type defined
(``[vertical]``, ``[alignment]``, ``[cross_level]``, ``[gauge]``), each with its
constants, ``confidence`` (``"V2"``, ``"V1"``, ``"D"``, ``"U"`` or
``"provisional"``), ``source`` and optional ``assumption``/``quantity``.

``model`` selects the form and the keys it needs:

``ore_b176``
    ``[constants]``: ``A_units``, ``Omega_c``, ``Omega_r``, and ``Omega_s``
    (cross-level, gauge), ``b`` (cross-level).  ``[vertical]``, ``[alignment]``,
    ``[gauge]``: ``A``.  ``[cross_level]`` uses the ``A`` of ``[vertical]``.
``fra``
    ``[constants]``: ``A_units``, ``Omega_c``, ``k``.  ``[vertical]``,
    ``[alignment]``: ``A``.  ``[cross_level]``: ``Omega_s``; uses the ``A`` of
    ``[vertical]``.
``chinese_hsr``
    ``[constants]``: ``spatial_frequency_units = "cycle/m"``,
    ``psd_units = "mm2 (cycle/m)-1"``.  Each type: ``breaks`` [cycle/m], ``A``,
    ``k`` (lists, ``len(A) == len(k) == len(breaks) + 1``).
``power_law``
    Each type: ``C`` [m² (rad/m)^(N−1)] and ``N`` [-].
``tabulated``
    Each type: ``file``, a CSV path relative to the TOML file.  ``[band]`` is
    optional (default: from the lowest to the highest tabulated wavenumber).

``A_units`` is one of ``"m2 rad/m"``, ``"cm2 rad/m"``, ``"mm2 rad/m"``; the
loader converts to SI.  Unknown keys and tables are errors (they are usually
typing mistakes).

CSV spectra
-----------
A CSV file holds one spectrum in two columns.  The header names the convention,
exactly one of::

    wavenumber_rad_m,psd_m2_per_rad_m
    spatial_frequency_cycle_m,psd_m2_per_cycle_m
    wavenumber_rad_m,psd_rad2_per_rad_m          (cross-level angle)
    spatial_frequency_cycle_m,psd_rad2_per_cycle_m

Lines starting with ``#`` and blank lines are ignored (use them for the
source).  Abscissae must be positive and strictly increasing, PSD values
positive and finite.  Per-cycle/m tables are converted exactly:
Ω = 2πn, S_Ω = S_n/(2π).  Between points the PSD is interpolated linearly on
log–log axes; it is zero outside the tabulated range and outside the band.
``load_track("my.csv")`` reads such a file as a vertical spectrum whose band is
the tabulated range and whose confidence is ``"U"``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import re
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rideq import _validate as V
from rideq._data import data_dir
from rideq._fileio import input_path
from rideq.errors import InputError, file_context
from rideq.track import spectra
from rideq.track.conversion import psd_per_cycle_to_per_rad
from rideq.track.spectra import TYPES
from rideq.track.spectrum import CONFIDENCE_MARKS, Component, TrackSpectrum

__all__ = [
    "load_track",
    "list_tracks",
    "read_psd_csv",
    "CSV_HEADERS",
    "track_definition",
    "track_from_definition",
]

_TWO_PI = 2.0 * math.pi

#: Accepted CSV headers → (abscissa convention, quantity).
CSV_HEADERS: dict[tuple[str, str], tuple[str, str]] = {
    ("wavenumber_rad_m", "psd_m2_per_rad_m"): ("rad", "displacement"),
    ("spatial_frequency_cycle_m", "psd_m2_per_cycle_m"): ("cycle", "displacement"),
    ("wavenumber_rad_m", "psd_rad2_per_rad_m"): ("rad", "angle"),
    ("spatial_frequency_cycle_m", "psd_rad2_per_cycle_m"): ("cycle", "angle"),
}

_A_UNITS = {"m2 rad/m": 1.0, "cm2 rad/m": 1e-4, "mm2 rad/m": 1e-6}
_TOP_KEYS = {"name", "title", "model", "source", "assumption", "notes"}
_INFO_KEYS = {"confidence", "source", "assumption", "notes", "quantity"}
_MISSING = object()


# ---------------------------------------------------------------------------- names
def list_tracks() -> list[str]:
    """Sorted names of the spectra shipped in ``data/tracks``."""
    return sorted(p.stem for p in data_dir("tracks").glob("*.toml"))


def load_track(track: str | os.PathLike[str] | TrackSpectrum) -> TrackSpectrum:
    """Load a track spectrum by shipped name or from a file.

    Parameters
    ----------
    track
        A shipped name (see :func:`list_tracks`, e.g. ``"german-low"``); a path to
        a ``.toml`` spectrum file; or a path to a ``.csv`` table of one vertical
        spectrum (header ``wavenumber_rad_m,psd_m2_per_rad_m`` or
        ``spatial_frequency_cycle_m,psd_m2_per_cycle_m``).  A
        :class:`TrackSpectrum` is returned unchanged.

    Returns
    -------
    TrackSpectrum

    Raises
    ------
    InputError
        Unknown name (the message lists the shipped names), missing file, or a
        file with a missing or invalid parameter (the message names the
        parameter, the file and its line).

    Notes
    -----
    The file formats are described in the module docstring of
    :mod:`rideq.track.loader` and in ``docs/tracks.md``.
    """
    if isinstance(track, TrackSpectrum):
        return track
    if not isinstance(track, str | os.PathLike):
        raise InputError(f"track must be a shipped name, a path or a TrackSpectrum, got {track!r}")
    text = os.fspath(track)
    looks_like_path = (
        isinstance(track, os.PathLike)
        or "/" in text
        or os.sep in text
        or text.lower().endswith((".toml", ".csv"))
    )
    if not looks_like_path:
        names = list_tracks()
        if text not in names:
            raise InputError(
                f"unknown track {text!r}; available tracks: {', '.join(names)} "
                "(or give a path to a .toml or .csv file)"
            )
        return _load_toml(data_dir("tracks", f"{text}.toml"))
    path = Path(text)
    if not path.is_file():
        raise InputError(f"track file not found: {path}")
    if path.suffix.lower() == ".csv":
        return _load_csv_track(path)
    return _load_toml(path)


# ---------------------------------------------------------------------------- CSV
def read_psd_csv(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray, str]:
    """Read a two-column spatial PSD table.

    Parameters
    ----------
    path
        CSV file; header exactly one of :data:`CSV_HEADERS` (see module docstring).

    Returns
    -------
    Omega, S_Omega, quantity
        Wavenumbers [rad/m], one-sided PSD per rad/m [m² or rad² (rad/m)⁻¹]
        (per-cycle/m tables are converted: Ω = 2πn, S_Ω = S_n/2π), and
        ``"displacement"`` or ``"angle"``.

    Raises
    ------
    InputError
        Wrong header (the message gives the expected headers); a non-numeric,
        non-finite or non-positive entry, or non-increasing abscissae (the message
        gives the file and line number); fewer than two rows.
    """
    p = input_path(path, "spectrum table")
    try:
        lines = p.read_text(encoding="utf-8-sig").splitlines()
    except OSError as exc:
        raise InputError(f"cannot read spectrum table {p}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    expected = " or ".join(",".join(h) for h in CSV_HEADERS)
    header: tuple[str, str] | None = None
    convention = quantity = ""
    xs: list[float] = []
    ss: list[float] = []
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [c.strip() for c in line.split(",")]
        if header is None:
            key = tuple(fields)
            if key not in CSV_HEADERS:
                raise InputError(
                    f"{p}, line {lineno}: unexpected header {line!r}; expected {expected}"
                )
            header = (fields[0], fields[1])
            convention, quantity = CSV_HEADERS[header]
            continue
        if len(fields) != 2:
            raise InputError(f"{p}, line {lineno}: expected 2 columns, found {len(fields)}")
        values = []
        for name, cell in zip(header, fields, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{p}, line {lineno}: {name} {cell!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{p}, line {lineno}: {name} {cell!r} is not finite")
            if v <= 0.0:
                raise InputError(f"{p}, line {lineno}: {name} must be > 0, got {cell!r}")
            values.append(v)
        if xs and values[0] <= xs[-1]:
            raise InputError(
                f"{p}, line {lineno}: {header[0]} must be strictly increasing "
                f"({values[0]!r} after {xs[-1]!r})"
            )
        xs.append(values[0])
        ss.append(values[1])
    if header is None:
        raise InputError(f"{p}: empty spectrum table; expected header {expected}")
    if len(xs) < 2:
        raise InputError(f"{p}: a spectrum table needs at least 2 data rows, found {len(xs)}")
    x = np.array(xs)
    s = np.array(ss)
    if convention == "cycle":
        x, s = psd_per_cycle_to_per_rad(x, s)
    return x, s, quantity


def _tabulated_component(
    kind: str, csv_path: Path, confidence: str, source: str, assumption: str = ""
) -> Component:
    Omega, S, quantity = read_psd_csv(csv_path)
    if quantity == "angle" and kind != "cross_level":
        raise InputError(
            f"{csv_path}: an angle PSD (psd_rad2_...) is only meaningful for cross_level, "
            f"not {kind}"
        )
    return Component(
        kind=kind,
        psd=functools.partial(spectra.tabulated, Omega_table=Omega, S_table=S),
        quantity=quantity,
        confidence=confidence,
        source=source,
        assumption=assumption,
        parameters={"file": str(csv_path), "points": int(Omega.size)},
        breakpoints=tuple(float(o) for o in Omega[1:-1]),
    )


def _load_csv_track(path: Path) -> TrackSpectrum:
    comp = _tabulated_component(
        "vertical",
        path,
        "U",
        f"user-tabulated file {path}",
        "confidence 'U': a bare CSV carries no provenance",
    )
    Omega = np.asarray(comp.psd.keywords["Omega_table"])  # type: ignore[attr-defined]
    limits = (_TWO_PI / Omega[-1], _TWO_PI / Omega[0])
    return TrackSpectrum(
        name=path.stem,
        title=f"tabulated vertical spectrum from {path.name}",
        source=f"user-tabulated file {path}",
        components={"vertical": comp},
        wavelength_limits=limits,
        assumption="band = tabulated range",
        path=str(path),
        model="tabulated",
    )


# ---------------------------------------------------------------------------- TOML
def _header_line(path: Path, table: str) -> int | None:
    pat = re.compile(rf"^\s*\[\s*{re.escape(table)}\s*\]")
    try:
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if pat.match(line):
                return i
    except OSError:
        return None
    return None


class _File:
    """A parsed TOML spectrum file with error messages that point into it."""

    def __init__(self, path: Path, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data

    # locations ------------------------------------------------------------
    def where(self, key: str | None = None, table: str | None = None) -> str:
        return file_context(self.path, key, table)

    def where_table(self, table: str | None) -> str:
        if table is None:
            return str(self.path)
        line = _header_line(self.path, table)
        return f"{self.path}, line {line}" if line else str(self.path)

    def fail(self, key: str, table: str | None, message: str) -> InputError:
        name = f"{table}.{key}" if table else key
        return InputError(f"{self.where(key, table)}: parameter '{name}' {message}")

    # access ---------------------------------------------------------------
    def table(self, name: str, *, required: bool = True) -> dict[str, Any] | None:
        val = self.data.get(name, _MISSING)
        if val is _MISSING:
            if required:
                raise InputError(f"{self.path}: missing table [{name}]")
            return None
        if not isinstance(val, dict):
            raise InputError(f"{self.where(name)}: '{name}' must be a table [{name}]")
        return val

    def raw(self, table: str | None, key: str) -> Any:
        tab = self.data if table is None else self.table(table)
        assert tab is not None
        if key not in tab:
            where = self.where_table(table)
            what = f"in [{table}]" if table else "at top level"
            raise InputError(f"{where}: missing parameter '{key}' {what}")
        return tab[key]

    def has(self, table: str | None, key: str) -> bool:
        tab = self.data if table is None else self.data.get(table, {})
        return isinstance(tab, dict) and key in tab

    def number(self, table: str | None, key: str, *, positive: bool = True) -> float:
        return self._check_number(table, key, self.raw(table, key), positive)

    def _check_number(self, table: str | None, key: str, v: Any, positive: bool) -> float:
        name = f"parameter '{table}.{key}'" if table else f"parameter '{key}'"
        kind = "positive" if positive else "any"
        return V.number(v, name, kind=kind, where=self.where(key, table))

    def numbers(
        self, table: str, key: str, *, positive: bool = True, increasing: bool = False
    ) -> list[float]:
        v = self.raw(table, key)
        if not isinstance(v, list) or not v:
            raise self.fail(key, table, f"must be a non-empty list of numbers, got {v!r}")
        out = [self._check_number(table, key, x, positive) for x in v]
        if increasing and any(b <= a for a, b in zip(out[:-1], out[1:], strict=True)):
            raise self.fail(key, table, f"must be strictly increasing, got {out!r}")
        return out

    def text(self, table: str | None, key: str, *, default: Any = _MISSING) -> str:
        tab = self.data if table is None else (self.table(table) or {})
        if key not in tab:
            if default is _MISSING:
                self.raw(table, key)  # raises "missing parameter"
            return str(default)
        v = tab[key]
        if isinstance(v, list) and all(isinstance(s, str) for s in v):
            return " ".join(v)
        if not isinstance(v, str):
            raise self.fail(key, table, f"must be a string, got {v!r}")
        return v

    def confidence(self, table: str) -> str:
        c = self.text(table, "confidence")
        if c not in CONFIDENCE_MARKS:
            raise self.fail(
                "confidence", table, f"must be one of {', '.join(CONFIDENCE_MARKS)}; got {c!r}"
            )
        return c

    def check_keys(self, table: str | None, allowed: set[str]) -> None:
        tab = self.data if table is None else (self.table(table) or {})
        for key, val in tab.items():
            if table is None and isinstance(val, dict):
                continue
            if key not in allowed:
                what = f"[{table}]" if table else "top level"
                raise InputError(
                    f"{self.where(key, table)}: unknown key '{key}' in {what}; "
                    f"allowed: {', '.join(sorted(allowed))}"
                )

    def a_scale(self) -> float:
        units = self.text("constants", "A_units")
        if units not in _A_UNITS:
            raise self.fail(
                "A_units",
                "constants",
                f"must be one of {', '.join(map(repr, _A_UNITS))}; got {units!r}",
            )
        return _A_UNITS[units]

    def info(self, kind: str, quantity: str) -> dict[str, Any]:
        if self.has(kind, "quantity") and self.text(kind, "quantity") != quantity:
            raise self.fail(
                "quantity",
                kind,
                f"is {self.text(kind, 'quantity')!r} but model "
                f"{self.data.get('model')!r} defines {kind} as {quantity!r}",
            )
        return {
            "confidence": self.confidence(kind),
            "source": self.text(kind, "source", default=self.text(None, "source", default="")),
            "assumption": self.text(kind, "assumption", default=""),
        }


def _load_toml(path: Path) -> TrackSpectrum:
    try:
        with open(input_path(path, "track file"), "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    except RecursionError:  # e.g. x = [[[...]]] thousands deep
        raise InputError(f"{path}: invalid TOML: arrays or tables nested too deeply") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise InputError(f"cannot read track file {path}: {exc.strerror}") from None
    f = _File(path, data)
    model = f.text(None, "model")
    builders = {
        "ore_b176": _build_ore_b176,
        "fra": _build_fra,
        "chinese_hsr": _build_chinese_hsr,
        "power_law": _build_power_law,
        "tabulated": _build_tabulated,
    }
    if model not in builders:
        raise InputError(
            f"{f.where('model')}: unknown model {model!r}; expected one of {', '.join(builders)}"
        )
    f.check_keys(None, _TOP_KEYS)
    allowed_tables = {"band", "constants", "fit", *TYPES}
    for key, val in data.items():
        if isinstance(val, dict) and key not in allowed_tables:
            raise InputError(
                f"{f.where_table(key)}: unknown table [{key}]; allowed: "
                f"{', '.join(sorted(allowed_tables))}"
            )
    kinds = [k for k in TYPES if k in data]
    if not kinds:
        raise InputError(
            f"{path}: no irregularity type defined; add one of {', '.join(f'[{k}]' for k in TYPES)}"
        )
    components = builders[model](f, kinds)
    band = f.table("band", required=model != "tabulated")
    if band is not None:
        f.check_keys("band", {"lambda_min", "lambda_max", "source", "assumption", "notes"})
        lo = f.number("band", "lambda_min")
        hi = f.number("band", "lambda_max")
        if hi <= lo:
            raise f.fail("lambda_max", "band", f"must be > lambda_min = {lo!r}, got {hi!r}")
        limits = (lo, hi)
    else:
        tables = [np.asarray(c.psd.keywords["Omega_table"]) for c in components.values()]
        limits = (
            _TWO_PI / max(float(t[-1]) for t in tables),
            _TWO_PI / min(float(t[0]) for t in tables),
        )
    assumption = f.text(None, "assumption", default="")
    if band is not None and f.has("band", "assumption"):
        assumption = (assumption + " Band: " + f.text("band", "assumption")).strip()
    try:
        trk = TrackSpectrum(
            name=f.text(None, "name", default=path.stem),
            title=f.text(None, "title", default=path.stem),
            source=f.text(None, "source"),
            components=components,
            wavelength_limits=limits,
            assumption=assumption,
            path=str(path),
            model=model,
        )
    except InputError as exc:
        raise InputError(f"{f.where_table('band')}: {exc}") from None
    _check_finite(trk, f)
    return trk


def _check_finite(trk: TrackSpectrum, f: _File) -> None:
    """Every PSD finite and >= 0 over the band, every variance finite: constants that are
    valid numbers but overflow (e.g. Omega_c = 1e300) are reported, not propagated."""
    lo, hi = trk.wavenumber_limits
    Omega = np.geomspace(lo, hi, 256)
    for kind in trk.types:
        try:
            with np.errstate(all="ignore"):
                s = trk.spatial(kind, Omega)
                # finiteness only: the variance on the log grid (no quadrature, which would
                # import scipy.integrate at every load, e.g. for `rideq list`)
                var = float(np.trapezoid(s * Omega, np.log(Omega)))
            ok = bool(np.all(np.isfinite(s)) and np.all(s >= 0.0) and math.isfinite(var))
        except (OverflowError, ZeroDivisionError, FloatingPointError):
            ok = False
        if not ok:
            raise InputError(
                f"{f.where_table(kind)}: the [{kind}] spectrum is not finite over the band "
                f"{trk.wavelength_limits[0]:g}-{trk.wavelength_limits[1]:g} m: check its "
                "constants and the band for values out of range"
            )


def _build_ore_b176(f: _File, kinds: list[str]) -> dict[str, Component]:
    f.table("constants")
    f.check_keys(
        "constants",
        {
            "A_units",
            "Omega_c",
            "Omega_r",
            "Omega_s",
            "b",
            "source",
            "confidence",
            "assumption",
            "notes",
        },
    )
    scale = f.a_scale()
    Oc = f.number("constants", "Omega_c")
    Or = f.number("constants", "Omega_r")
    out: dict[str, Component] = {}
    for kind in kinds:
        f.check_keys(kind, _INFO_KEYS | ({"A"} if kind != "cross_level" else set()))
        params: dict[str, Any] = {"Omega_c": Oc, "Omega_r": Or}
        quantity = "angle" if kind == "cross_level" else "displacement"
        if kind == "cross_level":
            if "vertical" not in kinds:
                raise InputError(
                    f"{f.where_table('cross_level')}: ore_b176 cross_level uses A of "
                    "[vertical]; add [vertical]"
                )
            A = f.number("vertical", "A")
            params |= {
                "A_v": A,
                "Omega_s": f.number("constants", "Omega_s"),
                "b": f.number("constants", "b"),
            }
            kw = {"Omega_s": params["Omega_s"], "b": params["b"]}
        else:
            A = f.number(kind, "A")
            params["A"] = A
            kw = {}
            if kind == "gauge":
                params["Omega_s"] = f.number("constants", "Omega_s")
                kw = {"Omega_s": params["Omega_s"]}
        psd = functools.partial(
            spectra.ore_b176, A=A * scale, Omega_c=Oc, Omega_r=Or, kind=kind, **kw
        )
        out[kind] = Component(
            kind=kind, psd=psd, quantity=quantity, parameters=params, **f.info(kind, quantity)
        )
    return out


def _build_fra(f: _File, kinds: list[str]) -> dict[str, Component]:
    f.table("constants")
    f.check_keys(
        "constants",
        {"A_units", "Omega_c", "k", "source", "confidence", "assumption", "notes"},
    )
    scale = f.a_scale()
    Oc = f.number("constants", "Omega_c")
    k = f.number("constants", "k")
    out: dict[str, Component] = {}
    for kind in kinds:
        if kind == "gauge":
            raise InputError(f"{f.where_table('gauge')}: the fra model defines no gauge spectrum")
        params: dict[str, Any] = {"Omega_c": Oc, "k": k}
        if kind == "cross_level":
            f.check_keys(kind, _INFO_KEYS | {"Omega_s"})
            if "vertical" not in kinds:
                raise InputError(
                    f"{f.where_table('cross_level')}: fra cross_level uses A of [vertical]; "
                    "add [vertical]"
                )
            A = f.number("vertical", "A")
            Os = f.number(kind, "Omega_s")
            params |= {"A_v": A, "Omega_s": Os}
            psd = functools.partial(
                spectra.fra, A=A * scale, Omega_c=Oc, kind=kind, Omega_s=Os, k=k
            )
        else:
            f.check_keys(kind, _INFO_KEYS | {"A"})
            A = f.number(kind, "A")
            params["A"] = A
            psd = functools.partial(spectra.fra, A=A * scale, Omega_c=Oc, kind=kind, k=k)
        out[kind] = Component(
            kind=kind,
            psd=psd,
            quantity="displacement",
            parameters=params,
            **f.info(kind, "displacement"),
        )
    return out


def _build_chinese_hsr(f: _File, kinds: list[str]) -> dict[str, Component]:
    f.table("constants")
    f.check_keys(
        "constants",
        {"spatial_frequency_units", "psd_units", "source", "confidence", "assumption", "notes"},
    )
    for key, want in (("spatial_frequency_units", "cycle/m"), ("psd_units", "mm2 (cycle/m)-1")):
        got = f.text("constants", key)
        if got != want:
            raise f.fail(key, "constants", f"must be {want!r} for model chinese_hsr, got {got!r}")
    out: dict[str, Component] = {}
    for kind in kinds:
        f.check_keys(kind, _INFO_KEYS | {"breaks", "A", "k"})
        breaks = f.numbers(kind, "breaks", increasing=True)
        A = f.numbers(kind, "A")
        k = f.numbers(kind, "k", positive=False)
        for key, vals in (("A", A), ("k", k)):
            if len(vals) != len(breaks) + 1:
                raise f.fail(
                    key,
                    kind,
                    f"must have len(breaks) + 1 = {len(breaks) + 1} entries, got {len(vals)}",
                )
        psd = functools.partial(spectra.chinese_hsr, breaks=breaks, A=A, k=k)
        out[kind] = Component(
            kind=kind,
            psd=psd,
            quantity="displacement",
            parameters={"breaks": breaks, "A": A, "k": k},
            breakpoints=tuple(_TWO_PI * b for b in breaks),
            **f.info(kind, "displacement"),
        )
    return out


def _build_power_law(f: _File, kinds: list[str]) -> dict[str, Component]:
    out: dict[str, Component] = {}
    for kind in kinds:
        f.check_keys(kind, _INFO_KEYS | {"C", "N"})
        C = f.number(kind, "C")
        N = f.number(kind, "N", positive=False)
        out[kind] = Component(
            kind=kind,
            psd=functools.partial(spectra.power_law, C=C, N=N),
            quantity="displacement",
            parameters={"C": C, "N": N},
            **f.info(kind, "displacement"),
        )
    return out


def _build_tabulated(f: _File, kinds: list[str]) -> dict[str, Component]:
    out: dict[str, Component] = {}
    for kind in kinds:
        f.check_keys(kind, _INFO_KEYS | {"file"})
        name = f.text(kind, "file")
        csv_path = (f.path.parent / name).resolve()
        if not csv_path.is_file():
            raise InputError(f"{f.where('file', kind)}: spectrum table not found: {csv_path}")
        comp = _tabulated_component(kind, csv_path, f.confidence(kind), "", "")
        out[kind] = Component(
            kind=kind,
            psd=comp.psd,
            quantity=comp.quantity,
            parameters=comp.parameters,
            breakpoints=comp.breakpoints,
            **f.info(kind, comp.quantity),
        )
    return out


# ------------------------------------------------------------ stored definitions
def track_definition(track: TrackSpectrum) -> dict | None:
    """The definition of a track as plain data, for storing with a result.

    A track read from a file is stored as that file's text (and, for a
    ``tabulated`` TOML file, the text of every table it names), so
    :func:`track_from_definition` rebuilds it with the same loader and checks.

    Returns
    -------
    dict or None
        ``{"name", "file", "origin", "text", "tables": {file value: text}, "factor",
        "wavelength_limits"}`` (factor and band as in use, e.g. after
        :meth:`~TrackSpectrum.scaled` or :meth:`~TrackSpectrum.with_limits`); None
        for a spectrum built in code (no file to store).
    """
    if track.path is None:
        return None
    path = Path(track.path)
    try:
        text = input_path(path, "track file").read_text(encoding="utf-8")
        tables = {}
        if path.suffix.lower() == ".toml":
            data = tomllib.loads(text)
            for kind in TYPES:
                name = data.get(kind, {}).get("file") if isinstance(data.get(kind), dict) else None
                if isinstance(name, str):
                    table = input_path(path.parent / name, "spectrum table")
                    tables[name] = table.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return None  # the file changed since it was loaded: nothing reliable to store
    return {
        "name": track.name,
        "file": path.name,
        "origin": str(path),
        "text": text,
        "tables": tables,
        "factor": track.factor,
        "wavelength_limits": list(track.wavelength_limits),
    }


def _user_paths(main: Path, folder: Path, origin: Path) -> Callable[[str], str]:
    """A function writing the temporary ``main`` file and its ``folder`` as ``origin``'s.

    Longest first: the main file's path, then the folder (tables beside it), in
    both the given and the resolved spelling of the temporary paths.
    """
    beside = "" if origin.parent == Path(".") else str(origin.parent) + os.sep
    pairs = []
    for m, d in ((main, folder), (main.resolve(), folder.resolve())):
        pairs += [(str(m), str(origin)), (str(d) + os.sep, beside)]
    pairs.sort(key=lambda p: -len(p[0]))

    def user(text: str) -> str:
        for old, new in pairs:
            text = text.replace(old, new)
        return text

    return user


def _write_stored(path: Path, text: str, what: str) -> None:
    """Write a stored file into the temporary folder; a name that cannot be written
    there is an InputError naming the stored ``what``, never the temporary path."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except (OSError, ValueError) as exc:  # too long, a folder, a NUL byte, …
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise InputError(f"stored track definition: {what} cannot be used ({reason})") from None


def track_from_definition(doc) -> TrackSpectrum:
    """Rebuild a track from :func:`track_definition` output.

    The stored text is loaded from a temporary folder, and every provenance
    string that names a file (the track's ``source``, each component's
    ``source`` and ``parameters["file"]``) is written back in terms of the file
    the user gave (``origin``, or the stored file name), so a report never
    names the temporary folder.

    Raises
    ------
    InputError
        A malformed definition, or one the track loader refuses.
    """
    import tempfile

    if not isinstance(doc, dict) or not all(
        isinstance(doc.get(k), str) for k in ("name", "file", "text")
    ):
        raise InputError("stored track definition: needs 'name', 'file' and 'text' strings")
    tables = doc.get("tables") or {}
    if not isinstance(tables, dict):
        raise InputError("stored track definition: 'tables' must be a mapping")
    depth = max([Path(n).parts.count("..") for n in tables] + [0])
    with tempfile.TemporaryDirectory(prefix="rideq-track-") as tmp:
        folder = Path(tmp).joinpath(*(["d"] * depth))
        main = folder / Path(doc["file"]).name
        _write_stored(main, doc["text"], f"file name {doc['file']!r}")
        for name, text in tables.items():
            target = (folder / name).resolve()
            if not str(target).startswith(str(Path(tmp).resolve())):
                raise InputError(f"stored track definition: table name {name!r} leaves its folder")
            _write_stored(target, str(text), f"table name {name!r}")
        origin = doc.get("origin") if isinstance(doc.get("origin"), str) else doc["file"]
        user = _user_paths(main, folder, Path(origin))
        try:
            trk = _load_csv_track(main) if main.suffix.lower() == ".csv" else _load_toml(main)
        except InputError as exc:  # named as the user's files, never the temporary folder
            raise InputError(
                f"stored track definition of {doc['name']!r}: {user(str(exc))}"
            ) from None
    factor = doc.get("factor", 1.0)  # (checked by TrackSpectrum: a number, not a boolean)
    limits = doc.get("wavelength_limits") or trk.wavelength_limits
    components = {
        k: dataclasses.replace(
            c,
            source=user(c.source),
            parameters={n: (user(v) if isinstance(v, str) else v) for n, v in c.parameters.items()},
        )
        for k in trk.types
        for c in (trk.component(k),)
    }
    return TrackSpectrum(
        name=doc["name"],
        title=user(trk.title),
        source=user(trk.source),
        components=components,
        wavelength_limits=tuple(limits),
        factor=factor,
        assumption=trk.assumption,
        path=doc.get("origin"),
        model=trk.model,
    )
