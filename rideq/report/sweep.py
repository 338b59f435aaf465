"""The speed-sweep report: one self-contained HTML file (``rideq report``, ``sweep --report``).

The page leads with its results (:data:`SECTIONS`, in this order):

1. **Results** — one screen: the worst comfort index with its speed and
   location (N_MV labelled with the axes it was computed from), the largest
   Sperling Wz, stability (the linear hunting speed, and both results when a
   documented modelling choice changes it, :mod:`rideq.report.stability`), the
   critical velocities inside the sweep, and the number of warnings;
2. **Warnings** — unstable speeds, provisional or unconfirmed data;
3. **figures** — PSD map over speed × log frequency with the geometric-filter
   and critical-velocity lines; PSDs at chosen speeds (log axes over the
   response band, mode and filter frequencies marked); the PSD against the
   ISO 2631 (1985) boundaries; the carbody transmissibility; comfort indices
   against speed; one-third-octave r.m.s. at the worst speed; carbody mode
   shapes and damping against speed.  The map and the comfort indices carry
   the linear hunting speed of each reading of a documented modelling choice
   (:func:`rideq.analysis.stability.hunting_readings`, the scans the Results
   already ran);
4. **tables** — comfort per speed (its stability column names every reading,
   :func:`stability_cells`), one-third-octave bands, critical
   velocities, eigenvalues (overdamped roots as real roots with a time
   constant);
5. **Vehicle**, **Track**, **Run** — parameters, sources, assumptions and the
   run's settings, collapsed (click to open).

Figures are embedded as PNG data URIs and the CSS is inline, so the file needs
no network access.  The figures can also be written to a folder as PNG or SVG.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import InputError
from ..schema import location_points
from . import figures as F
from .html import escape, figure_data_uri, html_page, html_table

if TYPE_CHECKING:
    from ..track import TrackSpectrum
    from ..vehicles import Vehicle

__all__ = ["SECTIONS", "stability_cells", "sweep_report", "sweep_warnings"]

#: Section headings of the report, in order.
SECTIONS = (
    "Results",
    "Warnings",
    "PSD map over speed and frequency",
    "PSDs at chosen speeds and locations",
    "PSD against the ISO 2631 boundaries",
    "Carbody transmissibility",
    "Comfort indices vs speed",
    "One-third-octave r.m.s. at the worst speed",
    "Carbody modes and damping against speed",
    "Comfort indices per speed",
    "One-third-octave bands at the worst speed",
    "Critical velocities",
    "Eigenvalues",
    "Vehicle",
    "Track",
    "Run",
)

#: Sections shown collapsed (parameters and sources: last, one click away).
COLLAPSED = ("Vehicle", "Track", "Run")

_EXPOSURES = ("8 h", "4 h", "2.5 h", "1 h")


def _fmt(value, spec: str = "{:.4g}") -> str:
    """Text of a table cell: floats formatted, NaN and None empty."""
    if value is None or value is pd.NA:
        return ""
    if isinstance(value, float | np.floating):
        return "" if not math.isfinite(float(value)) else spec.format(float(value))
    if isinstance(value, list | tuple):
        return ", ".join(_fmt(v, spec) for v in value)
    return str(value)


def _table(
    header: Sequence[str], rows: Sequence[Sequence[object]], spec="{:.4g}", cls: str = ""
) -> str:
    return html_table(header, [[_fmt(v, spec) for v in r] for r in rows], cls=cls)


def _para(text: str, cls: str = "") -> str:
    c = f" class='{cls}'" if cls else ""
    return f"<p{c}>{escape(text)}</p>"


def _load_track(ds: xr.Dataset, track):
    from ..track import load_track

    if track is not None:
        return load_track(track), []
    from .._stored import stored_track

    stored = stored_track(ds.attrs)  # the definition the sweep was computed with
    if stored is not None:
        return stored, []
    name = ds.attrs.get("track", "")
    from ..track import list_tracks

    if name not in list_tracks():  # a file named inside a Dataset is never read
        shown = "".join(c if c.isprintable() else "?" for c in str(name))[:80]
        return None, [
            f"the sweep stores no track definition and {shown!r} is not a shipped track "
            "(rideq never reads files named inside a sweep): its data are not shown"
        ]
    try:
        return load_track(name), []
    except (InputError, OSError) as exc:
        return None, [
            f"track {name!r} of the sweep could not be loaded ({exc}): its data are not shown"
        ]


# --------------------------------------------------------------------------- warnings
def sweep_warnings(
    ds: xr.Dataset,
    vehicle: Vehicle | None = None,
    track: TrackSpectrum | None = None,
    table: pd.DataFrame | None = None,
) -> list[str]:
    """Warnings that belong with a sweep's results.

    Parameters
    ----------
    ds : sweep Dataset
    vehicle, track : the Vehicle and TrackSpectrum (None: not loaded)
    table : critical-velocity table (for the hunting speed)

    Returns
    -------
    list of str
        Unstable speeds (and the hunting speed); irregularity types of the
        track with provisional or unconfirmed ([U]) constants; types the vehicle
        takes but the track lacks; the ISO 2631 (1985) boundaries [U]; a
        disputed weighting parameter set; the EN 12299 comfort scale [U].
    """
    from ..comfort import weighting_parameters
    from ..comfort._tables import load_table

    out: list[str] = []
    from .stability import flag_lines

    for fl, text in flag_lines(ds, vehicle):  # unstable (which modes), undamped, inaccurate
        shaded = " (blank or shaded in the figures)" if fl.mark in "U?AN" else ""
        out.append(f"{text[0].upper()}{text[1:]}{shaded}.")
    if table is not None and len(table):
        hunt = table[table.condition == "hunting"]
        for r in hunt.itertuples(index=False):
            if math.isfinite(float(r.speed_kmh)):
                out.append(
                    f"Linear critical (hunting) speed {r.speed_kmh:.1f} km/h "
                    f"({r.frequency_hz:.3f} Hz, {r.label})."
                )
    if track is not None:
        used = [k for k in ds.attrs.get("irregularities", "").split(", ") if k]
        for kind in used or track.types:
            comp = track.component(kind)
            if comp.confidence == "provisional":
                out.append(
                    f"Track {track.name!r}, {kind}: PROVISIONAL constants (chosen by rideq, "
                    f"not published): {comp.source}"
                )
            elif comp.confidence == "U":
                out.append(
                    f"Track {track.name!r}, {kind}: constants not confirmed [U]: {comp.source}"
                )
    missing = ds.attrs.get("irregularities_missing_in_track", "")
    if missing:
        out.append(
            f"The vehicle takes irregularity types the track does not define ({missing}); "
            "they were left out of the response."
        )
    if "third_octave_rms" in ds:
        t = load_table("iso2631_1985_boundaries.toml")
        if t.get("confidence") == "U":
            out.append("ISO 2631 (1985) exposure boundaries [U]: " + str(t.get("source", "")))
    if "weighted_rms" in ds:
        a = ds.weighted_rms.attrs
        ps = a.get("parameter_set_z", "")
        if ps and "z" in [str(d) for d in ds.direction.values]:
            try:
                w = weighting_parameters("Wb", a.get("standard", "EN 12299"), ps)
            except InputError:
                w = None
            if w is not None and "DISPUTED" in w.assumption.upper():
                out.append(
                    f"Weighting {w.name} of {w.edition}, parameter set {w.parameter_set!r} "
                    f"(used for the weighted r.m.s. and N_MV): {w.assumption}"
                )
    if "n_mv" in ds:
        scale = load_table("en12299.toml")["scale"]
        if scale.get("confidence") == "U":
            out.append("EN 12299 comfort-scale labels [U]: " + str(scale.get("source", "")))
    return out


# --------------------------------------------------------------------------- sections
def _run_section(ds: xr.Dataset, vehicle, track) -> str:
    """The run's settings: vehicle, track, grids, locations, version, command."""
    kmh = ds.speed_kmh.values
    ok = np.asarray(ds.stable.values, dtype=bool)
    f = ds.frequency.values
    rows = [
        [
            "vehicle",
            f"{ds.attrs.get('vehicle', '')}"
            + (f" — {vehicle.title}" if vehicle is not None else ""),
        ],
        ["vehicle family", ds.attrs.get("vehicle_family", "")],
        ["track", f"{ds.attrs.get('track', '')}" + (f" — {track.title}" if track else "")],
        ["irregularities", ds.attrs.get("irregularities", "")],
        ["speeds", f"{kmh.size} speeds, {kmh.min():g}–{kmh.max():g} km/h ({ok.sum()} stable)"],
        [
            "frequency grid",
            f"{f.size} lines, {f[0]:g}–{f[-1]:g} Hz"
            + (f", step {f[1] - f[0]:.4g} Hz" if f.size > 1 else ""),
        ],
        [
            "locations",
            ", ".join(
                f"{n} (x = {x:+.2f} m)"
                for n, x in zip(ds.location.values, ds.location_x.values, strict=True)
            ),
        ],
        ["directions", ", ".join(str(d) for d in ds.direction.values)],
        ["comfort standard", ds.attrs.get("comfort_standard", "")],
        ["rideq", f"{ds.attrs.get('rideq_version', '')}; {ds.attrs.get('history', '')}"],
    ]
    if ds.attrs.get("command"):
        rows.append(["command", ds.attrs["command"]])
    return _table(["setting", "value"], rows, cls="kv")


def _results(
    ds: xr.Dataset,
    vehicle,
    worst: dict | None,
    table: pd.DataFrame | None,
    choices: list[dict],
    n_warnings: int,
) -> tuple[str, list[str]]:
    """The one-screen summary; returns its HTML and the choice lines (also warnings)."""
    from .console import n_mv_label
    from .stability import choice_lines

    kmh = ds.speed_kmh.values
    ok = np.asarray(ds.stable.values, dtype=bool)
    rows = [
        [
            "vehicle, track",
            f"{ds.attrs.get('vehicle', '')} on {ds.attrs.get('track', '')}, "
            f"{kmh.min():g}–{kmh.max():g} km/h ({kmh.size} speeds)",
        ]
    ]
    if worst is not None and "n_mv" in ds:
        from ..comfort import comfort_label

        rows.append(
            [
                f"worst {n_mv_label(ds)}",
                f"{worst['value']:.3f} ({comfort_label(worst['value'])}) at "
                f"{worst['speed_kmh']:g} km/h, {worst['location']}",
            ]
        )
    elif worst is not None:
        rows.append(
            [
                f"worst {worst['variable']}",
                f"{worst['value']:.4g} at {worst['speed_kmh']:g} km/h, {worst['location']}",
            ]
        )
    if "wz" in ds and np.isfinite(ds.wz.values).any():
        from ..comfort import sperling_label

        wz = ds.wz.where(ds.stable)
        i, j, k = np.unravel_index(int(np.nanargmax(wz.values)), wz.shape)
        v = float(wz.values[i, j, k])
        rows.append(
            [
                "largest Sperling Wz",
                f"{v:.3f} ({sperling_label(v)}) at "
                f"{kmh[i]:g} km/h, {ds.location.values[j]}, {ds.direction.values[k]}",
            ]
        )
    stab = (
        "stable at every speed of the sweep"
        if ok.all()
        else "linearly unstable at " + ", ".join(f"{v:g}" for v in kmh[~ok]) + " km/h"
    )
    if table is not None and len(table):
        hunt = table[table.condition == "hunting"]
        for r in hunt.itertuples(index=False):
            if math.isfinite(float(r.speed_kmh)):
                stab += f"; linear hunting at {r.speed_kmh:.1f} km/h ({r.frequency_hz:.2f} Hz)"
            else:
                stab += f"; {r.label}"
        if not len(hunt):
            stab += "; no lateral dynamics, no hunting"
    lines = choice_lines(choices)
    if any(ln.startswith("Stability depends") for ln in lines):
        stab += " — with the file's reading; see below"
    rows.append(["stability", stab])
    for ln in lines:
        rows.append(["modelling choice", ln])
    if table is not None:
        crit = table[
            (table.speed_kmh >= kmh.min())
            & (table.speed_kmh <= kmh.max())
            & (table.condition == "bogie_base_maximum")
        ]
        rows.append(
            [
                "critical velocities in the sweep",
                ", ".join(
                    f"{r.speed_kmh:.1f} km/h ({r.label.split(' ')[1] if ' ' in r.label else r.mode}"
                    f" {r.frequency_hz:.2f} Hz, m = {r.order})"
                    for r in crit.sort_values("speed_kmh").itertuples(index=False)
                )
                or "none",
            ]
        )
    rows.append(
        [
            "warnings",
            f"{n_warnings} (see Warnings)" if n_warnings else "none",
        ]
    )
    links = " · ".join(f"<a href='#sec-{n}'>{escape(h)}</a>" for n, h in enumerate(SECTIONS))
    return _table(["result", "value"], rows, cls="kv") + f"<p class='note'>{links}</p>", lines


def _vehicle_section(ds: xr.Dataset, vehicle, notes: list[str]) -> str:
    parts = []
    if vehicle is None:
        return _para("Vehicle not available: " + "; ".join(notes), "warn")
    parts.append(
        _para(
            f"{vehicle.name}: {vehicle.title} (family {vehicle.family.name}: "
            f"{vehicle.family.description})."
        )
    )
    if vehicle.sources.get("vehicle"):
        parts.append(_para("Source: " + vehicle.sources["vehicle"]))
    if vehicle.changes:
        parts.append(_para(f"Parameters changed from the file: {vehicle.changes}", "warn"))
    desc = vehicle.describe().reset_index()
    parts.append(
        _table(
            ["parameter", "value", "unit", "description", "group", "source"],
            desc[["parameter", "value", "unit", "description", "group", "source"]].values.tolist(),
            "{:.6g}",
        )
    )
    if vehicle.assumptions:
        items = "".join(
            f"<li><b>{escape(k)}</b>: {escape(v)}</li>" for k, v in vehicle.assumptions.items()
        )
        parts.append(f"<h3>Assumptions</h3><ul>{items}</ul>")
    locs = [[n, *p] for n, p in location_points(ds).items()]
    parts.append(
        "<h3>Output locations</h3>"
        + _table(["location", "x [m]", "y [m]", "z above c.g. [m]"], locs)
    )
    if ds.attrs.get("attachments"):
        parts.append(_para("Attachments in the sweep: " + ds.attrs["attachments"]))
    return "".join(parts)


def _track_section(track) -> str:
    if track is None:
        return _para("Track not available.", "warn")
    lo, hi = track.wavelength_limits
    parts = [
        _para(
            f"{track.name}: {track.title} (form {track.model or 'n/a'}); wavelength band "
            f"{lo:g}–{hi:g} m; level factor {track.factor:g}."
        ),
        _para("Source: " + track.source),
    ]
    if track.path:  # the file the user gave (a rebuilt track keeps its origin)
        parts.append(_para("File: " + str(track.path)))
    if track.assumption:
        parts.append(_para("Assumptions: " + track.assumption))
    rows = []
    for kind in track.types:
        c = track.component(kind)
        rows.append([kind, c.quantity, track.units(kind), c.confidence, c.source, c.assumption])
    parts.append(
        _table(["type", "quantity", "spatial PSD unit", "confidence", "source", "assumption"], rows)
    )
    parts.append(
        _para(
            "Confidence marks: V2 two sources agree, V1 one source, D derived, "
            "U not confirmed, provisional chosen by rideq.",
            "note",
        )
    )
    return "".join(parts)


_MAP_MARKS = (  # legend label of psd_map (start) -> what the caption says of it
    ("wheelbase filter zeros", "white dashed: wheelbase-filter zeros"),
    ("bogie-base zeros, symmetric", "white dotted: bogie-base zeros (symmetric response)"),
    ("bogie-base zeros, antisymmetric", "grey dotted: bogie-base zeros (antisymmetric response)"),
    (
        "critical velocity",
        "orange circles on orange lines: critical velocities (maximal bogie-base excitation) "
        "of the carbody modes, at the mode frequencies (dotted, labelled)",
    ),
    ("hunting speed", "red: linear hunting speed"),
)


def psd_map_caption(fig, direction: str) -> str:
    """The caption of a :func:`~rideq.report.figures.psd_map` figure: the marks it draws.

    Read from the figure itself (its legend entries and its grey cells), so the
    caption names exactly what is drawn and nothing else.
    """
    ax = fig.axes[0]
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()] if legend is not None else []
    said = [text for key, text in _MAP_MARKS if any(lab.startswith(key) for lab in labels)]
    # hunting lines (one per reading) are drawn; a reading that does not hunt inside
    # the map has a legend entry without a line (any label not of the marks above)
    drawn = [ln for ln in ax.get_lines() if ln.get_gid() == "hunting"]
    absent = [lab for lab in labels if not any(lab.startswith(k) for k, _ in _MAP_MARKS)]
    if absent or len(drawn) > 1:
        said = [t for t in said if not t.startswith("red:")]
        styles = [
            w
            for w, keep in (
                ("solid: the file's reading", any(ln.get_linestyle() == "-" for ln in drawn)),
                ("dashed: another reading", any(ln.get_linestyle() != "-" for ln in drawn)),
            )
            if keep
        ]
        if drawn:
            said.append(
                "red: linear hunting speed, one line per reading named in the legend ("
                + "; ".join(styles)
                + ")"
            )
        if absent:
            said.append("a reading named in the legend without a line does not hunt on the map")
    word = {"z": "vertical", "y": "lateral", "x": "longitudinal"}.get(direction, direction)
    if not labels:
        said.append("no filter or mode marks (no vehicle definition to draw them from)")
    elif not any(lab.startswith("critical velocity") for lab in labels):
        said.append(
            f"no carbody mode with a {word} shape has its maximal bogie-base excitation "
            "inside the map"
        )
    grey = any(
        np.ma.getmaskarray(c.get_array()).any() or np.isnan(np.ma.filled(c.get_array(), 0)).any()
        for c in ax.collections
        if c.get_array() is not None
    )
    if grey:
        said.append("grey: no input (outside the track spectrum's band) or an unstable speed")
    title = ax.get_title().split(": ", 1)[-1]
    return (
        f"{title[:1].upper()}{title[1:]} over speed and (logarithmic) frequency; "
        + "; ".join(said)
        + "."
    )


def _img(name: str, uri: str, caption: str) -> str:
    return (
        f"<figure id='fig-{escape(name)}'><img alt='{escape(name)}' src='{uri}' "
        f"style='max-width:100%'><figcaption>{escape(caption)}</figcaption></figure>"
    )


def _short_names(readings: list[dict]) -> dict[str, str]:
    """Reading → the name a table cell uses (``"series"`` for ``"series (rail node under
    each wheel)"``, when that stays unique)."""
    from .stability import short_reading

    names = [r["reading"] for r in readings]
    return {n: short_reading(n, names) for n in names}


def stability_cells(ds: xr.Dataset, readings: list[dict]) -> tuple[list[str], str]:
    """The stability of each speed of a sweep under every reading, in words.

    Parameters
    ----------
    ds : sweep Dataset (``stable``: the sweep's own eigenvalue check, made with the
        vehicle's reading)
    readings : :func:`rideq.analysis.stability.hunting_readings` of the sweep's vehicle

    Returns
    -------
    (cells, note)
        One cell per speed, e.g. ``"stable (literal, the file's reading); unstable above
        121.5 km/h with series"``, and the sentence naming the readings in full.  A
        reading other than the file's is judged from its memoised hunting scan
        (:func:`rideq.analysis.stability.stable_at`).  Without a documented choice
        (one reading, or none): ``"stable"`` / ``"unstable"`` and an empty note.
    """
    from ..analysis.stability import stable_at

    kmh = np.asarray(ds.speed_kmh.values, dtype=float)
    own = np.asarray(ds.stable.values, dtype=bool)
    choice = [r for r in readings if r["parameter"]]
    if not choice:
        return ["stable" if ok else "unstable" for ok in own], ""
    short = _short_names(choice)
    used = [r for r in choice if r["used"]][:1]
    others = [r for r in choice if not r["used"]]
    states = {id(r): stable_at(r, kmh) for r in others}
    cells = []
    for i, ok in enumerate(own):
        parts = [
            f"{'stable' if ok else 'UNSTABLE'} ({short[r['reading']]}, the file's reading)"
            for r in used
        ]
        for r in others:
            name, crit, st = short[r["reading"]], float(r["speed_kmh"]), states[id(r)][i]
            if st is None:
                parts.append(f"not scanned with {name}")
            elif not math.isfinite(crit):
                parts.append(f"stable with {name}")
            elif st:
                parts.append(f"stable with {name} (unstable above {crit:.1f} km/h)")
            else:
                parts.append(f"unstable above {crit:.1f} km/h with {name}")
        cells.append("; ".join(parts))
    by_param: dict[str, list[dict]] = {}
    for r in choice:
        by_param.setdefault(r["parameter"], []).append(r)
    note = " ".join(
        f"Stability under {'both' if len(rs) == 2 else 'every'} reading"
        f"{'s' if len(rs) > 1 else ''} of the {rs[0]['title']} ({p}; {rs[0]['source']}): "
        + "; ".join(
            f"{short[r['reading']]} = {r['reading']}"
            + (" (the file's reading, the sweep's own check)" if r["used"] else "")
            for r in rs
        )
        + "; a reading other than the file's is judged from its linear hunting scan "
        "(unstable from its critical speed on)."
        for p, rs in by_param.items()
    )
    return cells, note


def _comfort_table(ds: xr.Dataset, readings: list[dict] | None = None) -> str:
    """The comfort indices per speed; the stability column says every reading's result."""
    from ..comfort import comfort_label
    from .console import n_mv_label

    locs = [str(x) for x in ds.location.values]
    dirs = [str(x) for x in ds.direction.values]
    nl = n_mv_label(ds)
    cells, note = stability_cells(ds, list(readings or ()))
    header = ["speed [km/h]", "stability"] + [f"{nl} {loc} [-]" for loc in locs]
    header += [f"Wz {loc} {d} [-]" for loc in locs for d in dirs] + [f"worst {nl}: scale"]
    rows = []
    for i, v in enumerate(ds.speed_kmh.values):
        n = [float(ds.n_mv.values[i, j]) for j in range(len(locs))]
        wz = [float(ds.wz.values[i, j, k]) for j in range(len(locs)) for k in range(len(dirs))]
        finite = [x for x in n if math.isfinite(x)]
        label = comfort_label(max(finite)) if finite else "unstable"
        rows.append([f"{v:g}", cells[i], *n, *wz, label])
    return (_para(note, "note") if note else "") + _table(header, rows, "{:.3f}", cls="wide")


#: Columns of the critical-velocity table in the report: (column, header with unit, format).
_CRITICAL_COLUMNS = (
    ("mode", "mode", "{}"),
    ("label", "shape (kinetic-energy share)", "{}"),
    ("symmetry", "symmetry", "{}"),
    ("frequency_hz", "f_n [Hz]", "{:.3f}"),
    ("damping_ratio", "damping ratio ζ [-]", "{:.3f}"),
    ("condition", "condition", "{}"),
    ("order", "order m", "{}"),
    ("speed_kmh", "speed [km/h]", "{:.1f}"),
    ("wavelength_m", "wavelength [m]", "{:.2f}"),
    ("bogie_base_gain", "bogie-base gain [-]", "{:.2f}"),
    ("wheelbase_gain", "wheelbase gain [-]", "{:.2f}"),
)


def _critical_section(table: pd.DataFrame | None, ds: xr.Dataset) -> str:
    if table is None:
        return _para("No vehicle: no critical velocities.", "warn")
    a = table.attrs
    head = [
        _para(
            f"Bogie-centre distance p = {a['bogie_distance_m']:.3f} m, wheelbase "
            f"w = {a['wheelbase_m']:.3f} m; orders 1–{a['orders']}; speeds "
            f"{a['speed_range_kmh'][0]:g}–{a['speed_range_kmh'][1]:g} km/h.  Overdamped "
            "modes (real roots) do not vibrate and get no critical speed."
        ),
        _para("f_n: " + _frequency_definitions()["f_n"] + "."),
        _para("Formulas: " + a["formulas"] + "."),
        _para("Conditions: " + "; ".join(f"{k} = {v}" for k, v in _conditions().items()) + "."),
        _para("Hunting: " + a["hunting"] + "."),
    ]
    rows = []
    for r in table.itertuples(index=False):
        row = []
        for col, _, spec in _CRITICAL_COLUMNS:
            v = getattr(r, col)
            if v is None or v is pd.NA or (isinstance(v, float) and not math.isfinite(v)):
                row.append("")
            elif isinstance(v, float | np.floating):
                row.append(spec.format(float(v)))
            else:
                row.append(str(v).replace("_", " "))
        rows.append(row)
    return "".join(head) + html_table([h for _, h, _ in _CRITICAL_COLUMNS], rows, cls="wide")


def _frequency_definitions() -> dict:
    from ..analysis.critical import FREQUENCY_DEFINITIONS

    return FREQUENCY_DEFINITIONS


def _conditions() -> dict:
    from ..analysis.critical import CONDITIONS

    return CONDITIONS


def _modes_html(ds: xr.Dataset, veh, embed, max_speeds: int = 40) -> str:
    """The modes figure (carbody mode shapes, damping ratio against the sweep's speeds)."""
    if veh is None:
        return ""
    kmh = np.asarray(ds.speed_kmh.values, dtype=float)
    if kmh.size > max_speeds:
        kmh = kmh[np.unique(np.linspace(0, kmh.size - 1, max_speeds).round().astype(int))]
    fmax = min(20.0, float(ds.frequency.max()))
    return embed(
        "modes",
        F.modes_figure(veh, kmh, fmax=fmax),
        "Top: the floor displacement along the carbody of each carbody mode (undamped "
        "natural frequency f_n of the coupled model, one mode per row, largest excursion "
        f"up). Bottom: damping ratio of every oscillatory mode up to {fmax:g} Hz against "
        "the sweep's speeds, followed from speed to speed; a branch crossing zero is a "
        "linear instability.",
    )


def _eigen_section(vehicle, speed: float, fmax: float = 40.0) -> str:
    from ..analysis import modal_analysis

    if vehicle is None:
        return _para("No vehicle: no eigenvalues.", "warn")
    res = modal_analysis(vehicle.assemble(float(speed)))
    df = res.to_pandas()
    # real roots sort by |λ|/2π too: keep those faster than fmax's period
    df = df[res.frequency <= fmax]
    rows = []
    for i, r in df.iterrows():
        if r.kind == "real root":
            rows.append(
                [int(i), "real root", "", "", f"{r.time_constant_s:.4g}", r.real_part, r.label]
            )
        else:
            rows.append(
                [int(i), "oscillatory", r.frequency_hz, r.damping_ratio, "", r.real_part, r.label]
            )
    n_real = int((df.kind == "real root").sum())
    return _para(
        f"Eigenvalues λ of the state matrix at {speed * 3.6:g} km/h (the worst speed), "
        f"|λ| up to 2π·{fmax:g} Hz.  An oscillatory mode has the frequency |λ|/2π ("
        + _frequency_definitions()["|λ|/2π"]
        + ") and damping ratio ζ = −Re λ/|λ|; a real root (an overdamped motion, "
        f"{n_real} here) does not vibrate: it has no frequency, only a time constant "
        "τ = −1/λ.  Dominant DOFs by kinetic-energy share."
    ) + _table(
        [
            "mode",
            "kind",
            "|λ|/2π [Hz]",
            "damping ratio ζ [-]",
            "time constant τ [s]",
            "Re λ [1/s]",
            "dominant DOFs",
        ],
        rows,
        cls="wide",
    )


def _third_octave_section(ds: xr.Dataset, worst: dict, exposures: Sequence[str]) -> tuple[str, str]:
    """(text under the figure, band table) of the one-third-octave comparison."""
    from .console import n_mv_label

    df = F.third_octave_table(ds, worst["speed_kmh"], worst["location"], exposures=exposures)
    a = df.attrs
    lines = []
    for e in exposures:
        over = df[df[f"ratio_{e}"] > 1.0]
        ex = ", ".join(
            f"{c:g} Hz ({d}, ratio {q:.2f})"
            for c, d, q in zip(over.centre_hz, over.direction, over[f"ratio_{e}"], strict=True)
        )
        lines.append(f"{e}: {ex or 'none'}")
    cols = ["direction", "centre_hz", "rms_m_s2"] + [f"ratio_{e}" for e in exposures]
    body = _table(
        ["direction", "band centre [Hz]", "r.m.s. [m/s²]"]
        + [f"ratio to {a['boundary']} {e} [-]" for e in exposures],
        df[cols].astype(object).values.tolist(),
        "{:.3g}",
        cls="wide",
    )
    index = n_mv_label(ds) if "n_mv" in ds else worst["variable"]
    return (
        _para(
            f"At {a['speed_kmh']:g} km/h, {a['location']} (the largest {index} of the sweep), "
            f"against the {a['standard']} {a['boundary']} boundaries for "
            f"{', '.join(exposures)} (confidence {a['confidence']}: not checked against "
            "the standard's text)."
        )
        + _para("Bands above the boundary, per exposure time: " + "; ".join(lines) + "."),
        body,
    )


# --------------------------------------------------------------------------- report
def _findings(ds, veh, trk, notes: list[str]):
    """(critical-velocity table, worst case, warnings, results HTML, hunting speed of
    every reading) of a sweep: the analyses the report leads with."""
    kmh = ds.speed_kmh.values
    table = None
    if veh is not None:
        from ..analysis.critical import critical_velocity_table
        from ..analysis.stability import hunting_speed

        # the sweep's speeds widened by 20 % each way: near-misses show too; the
        # hunting scan is shared with the stability-by-choice note (one per reading)
        table = critical_velocity_table(
            veh,
            speed_range_kmh=(0.8 * float(kmh.min()), 1.2 * float(kmh.max())),
            hunting=hunting_speed(veh) if "y" in veh.directions else False,
        )
    ok = np.asarray(ds.stable.values, dtype=bool)
    for flag in ("accurate", "excited"):  # a speed that failed its check or had no input is NaN
        if flag in ds.variables:
            ok = ok & np.asarray(ds[flag].values, dtype=bool)
    worst = F.worst_case(ds) if ok.any() else None
    choices, readings = [], []
    if veh is not None:
        from ..analysis.stability import hunting_readings, stability_by_choice

        choices = stability_by_choice(veh)
        readings = hunting_readings(veh)  # = choices, or the table's one scan: no new scan
    warnings = notes + sweep_warnings(ds, veh, trk, table)
    results, choice_text = _results(ds, veh, worst, table, choices, 0)
    warnings += [ln for ln in choice_text if ln.startswith("Stability depends")]
    results, _ = _results(ds, veh, worst, table, choices, len(warnings))
    return table, worst, warnings, results, readings


def _check_report_args(ds, path, figures_dir, figure_format, psd_speeds_kmh) -> Path | None:
    """Refuse what :func:`sweep_report` cannot do before anything is drawn; returns the
    figures folder (None: none asked for)."""
    for name in ("psd", "stable", "speed_kmh"):
        if name not in ds.variables:
            raise InputError(f"not a rideq sweep Dataset: variable {name!r} is missing")
    if figure_format not in F.FIGURE_FORMATS:
        raise InputError(f"figure format must be one of {F.FIGURE_FORMATS}, got {figure_format!r}")
    fig_dir = None
    if figures_dir is not None:
        fig_dir = Path(figures_dir)
        if not fig_dir.parent.is_dir():
            raise InputError(f"figures folder {fig_dir}: its parent folder does not exist")
        if fig_dir.exists() and not fig_dir.is_dir():
            raise InputError(f"figures folder {fig_dir}: exists and is not a folder")
    if path is not None:
        folder = Path(path).parent
        if not folder.is_dir():
            raise InputError(f"{path}: output folder does not exist: {folder}")
    for v in psd_speeds_kmh or ():  # before any figure is drawn or folder made
        F._speed_index(ds, v)
    return fig_dir


def _figure_sections(
    ds, veh, worst, table, embed, psd_speeds_kmh, locations, fmax_map, exposures, readings=()
) -> dict[str, str]:
    """The HTML of the figure and table sections, by section title (``embed(name, fig,
    caption)`` draws and embeds one figure; ``readings`` the hunting speed of every
    reading, :func:`rideq.analysis.stability.hunting_readings`, drawn on the plots over
    speed and worded in the comfort table)."""
    dirs = [str(d) for d in ds.direction.values]
    none = _para("No stable speed that passed its accuracy check: nothing to show.", "warn")
    maps = psds = iso = frf = comfort = third = comfort_tab = third_tab = modes = none
    if worst is not None:
        maps = ""
        for d in dirs:
            fig = F.psd_map(
                ds, None, d, vehicle=veh, table=table, fmax=fmax_map, hunting=readings or None
            )
            maps += embed(f"psd_map_{d}", fig, psd_map_caption(fig, d))
        psds = embed(
            "psd_speeds",
            F.psd_at_speeds(ds, psd_speeds_kmh, locations, vehicle=veh),
            "Acceleration PSDs at the chosen speeds over the response band: one row per "
            "direction (one PSD scale per row), one column per location; dotted: carbody-mode "
            "frequencies, triangles on the top frame: wheelbase-filter zeros at each speed (in "
            "its colour); a curve ends where the track input ends (outside the spectrum's "
            "wavelength band at that speed).",
        )
        iso = embed(
            "psd_iso2631",
            F.psd_with_iso2631(ds),
            "PSD at the worst speed and location against the ISO 2631 (1985) reduced-comfort "
            "boundaries [U] as the flat PSD a_b²/Δf that reaches each one-third-octave band's "
            "boundary.",
        )
        if veh is not None:
            frf = embed(
                "transmissibility",
                F.transmissibility(
                    veh,
                    worst["speed_kmh"],
                    frequency=np.geomspace(0.1, max(float(ds.frequency.max()), 0.2), 700),
                ),
                f"Carbody centre acceleration per unit irregularity at {worst['speed_kmh']:g} "
                "km/h (the worst speed), every input → output path that is not zero (the "
                "roll-coupled cross-level → lateral path included), up to the sweep's highest "
                "frequency: the vehicle's filter between track and floor, wheel delays "
                "included.",
            )
        else:
            frf = _para("No vehicle: no transmissibility.", "warn")
        if "n_mv" in ds:
            from .console import n_mv_label

            comfort = embed(
                "comfort",
                F.comfort_vs_speed(ds, locations, hunting=readings or None),
                f"{n_mv_label(ds)} (EN 12299 formula, P95, one line per location) over the "
                "EN 12299 N_MV scale bands, Sperling Wz over the Sperling scale bands, and the "
                "per-axis weighted r.m.s. on its own axis (no scale: EN 12299 grades N_MV, "
                "not an axis) against speed; grey: unstable speeds"
                + (
                    "; red: the linear hunting speed of each reading named under the figure "
                    "(a reading that does not hunt in the plotted speeds is named without "
                    "a line)."
                    if readings
                    else "."
                ),
            )
            comfort_tab = _comfort_table(ds, readings)
        else:
            comfort = comfort_tab = _para("The sweep has no comfort variables.", "warn")
        if "third_octave_rms" in ds:
            text, third_tab = _third_octave_section(ds, worst, exposures)
            third = (
                embed(
                    "third_octave",
                    F.third_octave_at_speed(ds, exposures=exposures),
                    "One-third-octave band r.m.s. at the worst speed and location against the "
                    "ISO 2631 (1985) reduced-comfort boundaries [U].",
                )
                + text
            )
        else:
            third = third_tab = _para("The sweep has no one-third-octave bands.", "warn")
        modes = _modes_html(ds, veh, embed) or _para("No vehicle: no modes.", "warn")
        eig = _eigen_section(veh, worst["speed"])
    else:
        eig = _eigen_section(veh, float(ds.speed.values[0]))
    return {
        "PSD map over speed and frequency": maps,
        "PSDs at chosen speeds and locations": psds,
        "PSD against the ISO 2631 boundaries": iso,
        "Carbody transmissibility": frf,
        "Comfort indices vs speed": comfort,
        "One-third-octave r.m.s. at the worst speed": third,
        "Carbody modes and damping against speed": modes,
        "Comfort indices per speed": comfort_tab,
        "One-third-octave bands at the worst speed": third_tab,
        "Eigenvalues": eig,
    }


def sweep_report(
    ds: xr.Dataset,
    vehicle: Vehicle | str | Path | None = None,
    path: str | Path | None = None,
    *,
    track: TrackSpectrum | str | Path | None = None,
    psd_speeds_kmh: Sequence[float] | None = None,
    locations: Sequence[str] | None = None,
    figures_dir: str | Path | None = None,
    figure_format: str = "png",
    fmax_map: float = 30.0,
    exposures: Sequence[str] = _EXPOSURES,
) -> str:
    """Render the HTML report of a sweep; write it to ``path`` if given.

    Parameters
    ----------
    ds : sweep Dataset (:func:`rideq.sweep`, or read back from netCDF)
    vehicle : the Vehicle (or name / path); default the one ``ds.attrs`` names,
        with its recorded parameter changes (:func:`~rideq.report.figures.sweep_vehicle`)
    path : output HTML file, written atomically
    track : the TrackSpectrum (or name / path); default ``ds.attrs["track"]``
    psd_speeds_kmh : speeds of the PSD figure [km/h] (default lowest, worst, highest)
    locations : locations of the PSD and comfort figures (default all)
    figures_dir : also write every figure there as ``NAME.png`` / ``NAME.svg``
    figure_format : ``"png"`` or ``"svg"`` for ``figures_dir``
    fmax_map : upper frequency of the PSD map [Hz]
    exposures : ISO 2631 (1985) exposure times compared

    Returns
    -------
    str
        The HTML document.  It embeds its figures as PNG data URIs and has no
        external reference.

    Raises
    ------
    InputError
        A Dataset that is not a sweep (no ``psd``/``stable``), an unknown
        figure format, a missing output folder.
    """
    fig_dir = _check_report_args(ds, path, figures_dir, figure_format, psd_speeds_kmh)
    veh, notes = F.sweep_vehicle(ds, vehicle)
    trk, tnotes = _load_track(ds, track)
    notes += tnotes
    table, worst, warnings, results, readings = _findings(ds, veh, trk, notes)
    from .._progress import report

    n_figures = len(ds.direction) + 5 + (veh is not None)  # + the modes figure
    drawn = [0]

    def embed(name: str, fig, caption: str) -> str:
        drawn[0] += 1
        report(drawn[0], n_figures)  # progress on the terminal when the CLI opened a task
        if fig_dir is not None:
            fig_dir.mkdir(exist_ok=True)
            F.save_figure(fig, fig_dir / f"{name}.{figure_format}", figure_format)
        return _img(name, figure_data_uri(fig), caption)

    fig_html = _figure_sections(
        ds, veh, worst, table, embed, psd_speeds_kmh, locations, fmax_map, exposures, readings
    )
    warn_html = (
        "".join(f"<p class='warn'>{escape(w)}</p>" for w in warnings)
        if warnings
        else _para("None.")
    )
    bodies = {
        "Results": results,
        "Warnings": warn_html,
        **fig_html,
        "Critical velocities": _critical_section(table, ds),
        "Vehicle": _vehicle_section(ds, veh, notes),
        "Track": _track_section(trk),
        "Run": _run_section(ds, veh, trk),
    }
    sections = [
        (h, f"<span id='sec-{k}'></span>{bodies[h]}", h in COLLAPSED)
        for k, h in enumerate(SECTIONS)
    ]
    page = html_page(
        f"rideq speed sweep: {ds.attrs.get('vehicle', '')} on {ds.attrs.get('track', '')}",
        sections,
        subtitle=str(ds.attrs.get("title", "")),
    )
    if path is not None:
        from .._fileio import write_text_atomic

        write_text_atomic(path, page)
    return page
