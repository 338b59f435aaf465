"""Figures of a speed sweep: PSD map, PSDs, comfort indices, one-third-octave bands.

Every function takes a sweep Dataset (:func:`rideq.sweep`, docs/design.md §3) and
returns a :class:`matplotlib.figure.Figure`, so a notebook can keep working
with it; :func:`save_figure` writes it as PNG or SVG.

* :func:`psd_map` — log PSD over speed × frequency with the geometric-filter
  zeros (wheelbase and bogie base, seed 002 eq. 16) and the critical velocities
  of the carbody modes (seed 003 eq. 13, :mod:`rideq.analysis.critical`);
* :func:`psd_at_speeds` — PSDs at chosen speeds and locations;
* :func:`comfort_vs_speed` — N_MV, Sperling Wz and weighted r.m.s. against
  speed over the bands of their comfort scales;
* both plots over speed mark, given ``hunting=``
  (:func:`rideq.analysis.stability.hunting_readings`), the linear hunting speed
  of each reading of a documented modelling choice as a labelled red line;
* :func:`third_octave_at_speed` — one-third-octave r.m.s. against the ISO 2631
  (1985) exposure boundaries, by default at the worst speed (:func:`worst_case`).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..vehicles import Vehicle

__all__ = [
    "FIGURE_FORMATS",
    "MIN_FONT_PT",
    "comfort_vs_speed",
    "default_psd_speeds",
    "modes_figure",
    "psd_at_speeds",
    "psd_map",
    "psd_with_iso2631",
    "response_band",
    "transmissibility",
    "save_figure",
    "sweep_vehicle",
    "third_octave_at_speed",
    "third_octave_table",
    "worst_case",
]

#: Formats :func:`save_figure` writes.
FIGURE_FORMATS = ("png", "svg")

_DIRECTION_WORD = {"z": "vertical", "y": "lateral", "x": "longitudinal"}


def _printable(text) -> str:
    """User text shown in a note: control characters replaced, at most 80 characters."""
    return "".join(c if c.isprintable() else "?" for c in str(text))[:80]


def _tx(text) -> str:
    """A name a user gave (vehicle, location), drawn as written: a ``$`` is escaped, so
    ``$\\undefinedmacro{$`` is text, not mathtext that crashes the layout."""
    return str(text).replace("$", r"\$")


def _figure(nrows: int = 1, ncols: int = 1, figsize=(8.0, 5.0), **kw) -> tuple[Figure, object]:
    """A figure and its axes without pyplot: no global state, no interactive backend.

    The figure gets a non-interactive Agg canvas at once (pyplot's backend
    choice is never consulted or changed, so a notebook keeps its own): layout
    and rendering then reuse one renderer and its text-metrics cache instead of
    making a throw-away renderer per ``tight_layout`` and ``savefig`` pass.  A
    notebook still displays the figure; ``savefig`` still writes any format.
    The figure and canvas classes (:func:`_classes`) only save repeated layout
    work: the pixels are those of a plain Figure on a plain Agg canvas.
    """
    figure_class, canvas_class = _classes()
    fig = figure_class(figsize=figsize)
    canvas_class(fig)
    return fig, fig.subplots(nrows, ncols, **kw)


_CLASSES: tuple = ()  # (figure class, canvas class), made on first use


def _classes() -> tuple[type, type]:
    """(figure class, canvas class) of rideq's figures: :mod:`rideq.report._agg`."""
    global _CLASSES
    if not _CLASSES:
        from ._agg import RideqCanvas, RideqFigure

        _CLASSES = (RideqFigure, RideqCanvas)
    return _CLASSES


# --------------------------------------------------------------------------- helpers
def sweep_vehicle(
    ds: xr.Dataset, vehicle: Vehicle | str | Path | None = None
) -> tuple[Vehicle | None, list[str]]:
    """The vehicle of a sweep: ``vehicle`` if given, else the one its attrs name.

    Parameters
    ----------
    ds : sweep Dataset
    vehicle : a Vehicle, a name / path, or None to use ``ds.attrs["vehicle"]``
        with ``ds.attrs["vehicle_changes"]`` re-applied

    Returns
    -------
    (Vehicle or None, list of str)
        The vehicle (None if it cannot be loaded) and notes on what could not
        be reproduced (a vehicle that is not shipped, attachments).
    """
    from ..vehicles import load_vehicle

    notes: list[str] = []
    if vehicle is not None:
        return load_vehicle(vehicle), notes
    from .._stored import stored_vehicle

    stored = stored_vehicle(ds.attrs)  # the definition the sweep was computed with
    if stored is not None:
        return stored, notes
    name = ds.attrs.get("vehicle", "")
    from ..vehicles import list_vehicles

    if name not in list_vehicles():  # a file named inside a Dataset is never read
        notes.append(
            f"the sweep stores no vehicle definition and {_printable(name)!r} is not a shipped "
            "vehicle (rideq never reads files named inside a sweep): vehicle parameters, "
            "filter lines, critical velocities and eigenvalues are omitted"
        )
        return None, notes
    try:
        veh = load_vehicle(name)
    except (InputError, OSError) as exc:
        notes.append(
            f"vehicle {name!r} of the sweep could not be loaded ({exc}); vehicle "
            "parameters, filter lines, critical velocities and eigenvalues are omitted"
        )
        return None, notes
    changes = ds.attrs.get("vehicle_changes", "")
    if changes:
        try:
            veh = veh.with_changes(**ast.literal_eval(changes))
        except (ValueError, SyntaxError, TypeError, InputError) as exc:
            notes.append(
                f"the sweep changed parameters {changes} which could not be re-applied "
                f"({exc}); the parameters shown are the file's"
            )
    if ds.attrs.get("attachments"):
        notes.append(
            "the sweep's vehicle carried attachments ("
            + ds.attrs["attachments"]
            + "); the eigenvalues and critical velocities are those of the vehicle file "
            "without them"
        )
    return veh, notes


def _stable(ds: xr.Dataset) -> np.ndarray:
    return np.asarray(ds.stable.values, dtype=bool)


def worst_case(ds: xr.Dataset) -> dict:
    """The stable speed and location with the largest comfort index.

    Uses ``n_mv`` (EN 12299 N_MV) when present, else ``weighted_rms``, else
    ``rms`` (largest over directions).

    Returns
    -------
    dict
        ``speed_kmh`` [km/h], ``speed`` [m/s], ``location``, ``variable`` and
        ``value`` of the index there.

    Raises
    ------
    InputError
        If no speed of the sweep is stable.
    """
    ok = _stable(ds)
    if not ok.any():
        raise InputError("no stable speed in the sweep: every speed is linearly unstable")
    for name in ("n_mv", "weighted_rms", "rms"):
        if name in ds:
            da = ds[name]
            break
    if "direction" in da.dims:
        da = da.max("direction")
    vals = np.where(ok[:, None], da.transpose("speed", "location").values, -np.inf)
    vals = np.where(np.isfinite(vals), vals, -np.inf)
    i, j = np.unravel_index(int(np.argmax(vals)), vals.shape)
    return {
        "speed_kmh": float(ds.speed_kmh.values[i]),
        "speed": float(ds.speed.values[i]),
        "location": str(ds.location.values[j]),
        "variable": name,
        "value": float(vals[i, j]),
    }


def default_psd_speeds(ds: xr.Dataset) -> list[float]:
    """Up to three distinct stable speeds of a sweep [km/h]: lowest, worst, highest.

    When the worst speed is the lowest or the highest, the stable speed nearest the
    middle of the range takes its place, so the figure shows three different curves
    whenever the sweep has three stable speeds.
    """
    ok = _stable(ds)
    kmh = ds.speed_kmh.values[ok]
    if kmh.size == 0:
        return []
    picks = sorted({float(kmh[0]), worst_case(ds)["speed_kmh"], float(kmh[-1])})
    if len(picks) < 3 and kmh.size >= 3:
        inner = kmh[1:-1]
        mid = float(inner[np.argmin(np.abs(inner - 0.5 * (kmh[0] + kmh[-1])))])
        picks = sorted({*picks, mid})
    return picks


def response_band(ds: xr.Dataset, floor: float = 1e-6) -> tuple[float, float]:
    """Frequency band where the sweep's PSDs are above ``floor`` × their maximum [Hz].

    The upper end is where the track input stops (the shortest wavelength of the
    spectrum at the highest speed, f = V/λ_min); the lower end is raised to at
    least 0.1 Hz so log axes do not spend decades below the body modes.

    Returns
    -------
    (f_lo, f_hi) [Hz]
    """
    f = ds.frequency.values
    ok = _stable(ds)
    p = np.nan_to_num(ds.psd.values[ok], nan=0.0)
    if p.size == 0 or not np.any(p > 0):
        return float(max(f[0], 0.1)), float(f[-1])
    top = p.max(axis=tuple(range(p.ndim - 1)))
    keep = np.nonzero(top > floor * top.max())[0]
    lo = max(float(f[keep[0]]), 0.1, float(f[0]))
    hi = float(f[keep[-1]])
    return lo, max(hi, lo * 10)


def _carbody_mode_marks(vehicle, fmax: float) -> list[tuple[str, float]]:
    """(label, frequency [Hz]) of the carbody modes of ``vehicle`` below ``fmax``."""
    if vehicle is None:
        return []
    from ..analysis.critical import carbody_modes

    try:
        modes = carbody_modes(vehicle, fmax=fmax)
    except (InputError, ValueError, KeyError):
        return []
    return [(m.label.split(" ")[1] if " " in m.label else m.label, m.frequency) for m in modes]


def _spread_labels(freqs: Sequence[float], min_ratio: float = 1.12) -> list[float]:
    """Label positions on a log axis, pushed apart to at least ``min_ratio`` apart."""
    order = np.argsort(freqs)
    pos = np.asarray(freqs, dtype=float).copy()
    last = None
    for k in order:
        if last is not None and pos[k] < last * min_ratio:
            pos[k] = last * min_ratio
        last = pos[k]
    return pos.tolist()


def _location(ds: xr.Dataset, location: str | None) -> str:
    names = [str(x) for x in ds.location.values]
    if location is None:
        return "centre" if "centre" in names else names[0]
    if location not in names:
        raise InputError(f"location {location!r} is not in the sweep (it has {names})")
    return location


def _direction(ds: xr.Dataset, direction: str | None) -> str:
    names = [str(x) for x in ds.direction.values]
    if direction is None:
        return names[0]
    if direction not in names:
        raise InputError(f"direction {direction!r} is not in the sweep (it has {names})")
    return direction


def _speed_index(ds: xr.Dataset, speed_kmh: float) -> int:
    kmh = ds.speed_kmh.values
    i = int(np.argmin(np.abs(kmh - float(speed_kmh))))
    if abs(kmh[i] - speed_kmh) > 1e-6 * max(1.0, abs(speed_kmh)):
        raise InputError(
            f"speed {speed_kmh:g} km/h is not in the sweep (it has "
            f"{', '.join(f'{v:g}' for v in kmh)} km/h)"
        )
    return i


def _stable_point(
    ds: xr.Dataset, speed_kmh: float | None, location: str | None
) -> tuple[float, str, int]:
    """(speed [km/h], location, speed index): the given ones or the worst; must be stable."""
    worst = worst_case(ds)
    v = worst["speed_kmh"] if speed_kmh is None else float(speed_kmh)
    loc = worst["location"] if location is None else _location(ds, location)
    i = _speed_index(ds, v)
    if not _stable(ds)[i]:
        raise InputError(f"{v:g} km/h is linearly unstable: no spectrum to compare")
    return v, loc, i


def _shade_unstable(ax, ds: xr.Dataset) -> None:
    ok = _stable(ds)
    if ok.all():
        return
    kmh = ds.speed_kmh.values
    step = float(np.median(np.diff(kmh))) if kmh.size > 1 else 1.0
    for v in kmh[~ok]:
        ax.axvspan(v - step / 2, v + step / 2, color="0.85", zorder=0, lw=0)


#: Smallest font of a figure meant for the report [pt]; the report page is 1100 px wide and
#: embeds figures at 110 dpi, so a figure up to 10 in wide is shown at full size.
MIN_FONT_PT = 8.0
_REPORT_WIDTH_IN = 10.0
_MODE_TEXT = "#333333"  # mode labels: dark grey on a white box, readable on any colour
_WHITE_BOX = {"facecolor": "white", "edgecolor": "none", "alpha": 0.75, "pad": 0.6}


# --------------------------------------------------------------------------- PSD map
MAX_FAN_LINES = 60
"""Most geometric-filter zero lines drawn per family on the PSD map."""


def _psd_image(fig, ax, kmh, f, p, decades: float) -> None:
    """The log-PSD image of ``p`` (speed, frequency) over speed [km/h] × frequency [Hz]
    (a column of dots for one speed), ``decades`` below its maximum."""
    import matplotlib

    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log10(np.where(p > 0, p, np.nan))
    top = float(np.nanmax(lg)) if np.isfinite(lg).any() else 0.0
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
    if kmh.size > 1:
        mesh = ax.pcolormesh(
            kmh,
            f,
            lg.T,
            shading="nearest",
            cmap=cmap,
            vmin=top - decades,
            vmax=top,
            rasterized=True,  # a dense image: keeps an SVG small
        )
        fig.colorbar(mesh, ax=ax, label="log₁₀ PSD [(m/s²)²/Hz]")
    else:
        ax.scatter(
            np.full(f.size, kmh[0]),
            f,
            c=lg[0],
            cmap=cmap,
            s=4,
            vmin=top - decades,
            vmax=top,
            rasterized=True,
        )


def _filter_fans(ax, geo, vlo: float, vhi: float, fmax: float, loc: str, orders: int) -> list:
    """Wheelbase and bogie-base filter zeros f = kV (k from ``geo``'s wheelbase w and bogie
    distance p [m]) as lines over [vlo, vhi] km/h; returns the legend handles."""
    handles: list = []
    pdist, w = geo.bogie_distance, geo.wheelbase
    vv = np.linspace(vlo, vhi, 64) / 3.6  # f = kV is a curve on the log axis

    def fan(step, offset, style, label, count=None):
        n0 = 0 if offset else 1
        n = n0
        # at most MAX_FAN_LINES lines: near V = 0 every line f = kV crosses the map
        count = MAX_FAN_LINES if count is None else min(count, MAX_FAN_LINES)
        while n < n0 + count:
            k = (n + offset) / step
            if k * vv[0] > fmax:
                break
            (ln,) = ax.plot(vv * 3.6, k * vv, **style, label=label if n == n0 else None)
            if n == n0:
                handles.append(ln)
            n += 1

    fan(w, 0.5, {"color": "w", "ls": "--", "lw": 1.1}, "wheelbase filter zeros")
    fan(
        pdist,
        0.5,
        {"color": "w", "ls": ":", "lw": 0.8},
        f"bogie-base zeros, symmetric (first {orders})",
        orders,
    )
    if loc != "centre":
        fan(
            pdist,
            0.0,
            {"color": "#bbbbbb", "ls": (0, (1, 3)), "lw": 0.8},
            f"bogie-base zeros, antisymmetric (first {orders})",
            orders,
        )
    return handles


def _critical_marks(ax, table, d: str, vlo: float, vhi: float, fmax: float) -> list:
    """The critical velocities of ``table`` in the map's direction ``d`` (circles, mode
    lines, hunting line); returns the legend handles."""
    handles: list = []
    mx = table[
        (table.condition == "bogie_base_maximum")
        & (table.frequency_hz <= fmax)
        & (table.speed_kmh >= vlo)
        & (table.speed_kmh <= vhi)
        & (table.direction == d)
    ]
    first = True
    for r in mx.itertuples(index=False):
        ax.axvline(r.speed_kmh, color="#ff8c00", lw=0.7, alpha=0.6)
        (ln,) = ax.plot(
            r.speed_kmh,
            r.frequency_hz,
            "o",
            mfc="none",
            mec="#ff8c00",
            ms=8,
            mew=1.6,
            zorder=6,  # above the mode labels' white boxes
            label="critical velocity (max. bogie-base excitation)" if first else None,
        )
        ax.annotate(
            f"m={r.order}",
            (r.speed_kmh, r.frequency_hz),
            textcoords="offset points",
            xytext=(4, 4),
            color=_MODE_TEXT,
            fontsize=MIN_FONT_PT,
            bbox=_WHITE_BOX,
            zorder=7,
        )
        if first:
            handles.append(ln)
        first = False
    # "mode 2 (bounce)": the table's name and the shape word of its label
    marks = {
        f"{m} ({lab.split(' ')[1]})" if " " in lab else m: fm
        for m, lab, fm in zip(mx["mode"], mx.label, mx.frequency_hz, strict=True)
    }
    spots = _spread_labels(list(marks.values()))
    for (name, fm), y in zip(marks.items(), spots, strict=True):
        ax.axhline(fm, color="#ff8c00", lw=0.5, ls=":", alpha=0.7)
        ax.annotate(
            f"{name}, {fm:.2f} Hz",
            (1.0, y),
            xycoords=("axes fraction", "data"),
            textcoords="offset points",
            xytext=(-3, 2),
            ha="right",
            va="bottom",
            color=_MODE_TEXT,
            fontsize=MIN_FONT_PT,
            bbox=_WHITE_BOX,
            zorder=4,
        )
    hunt = table[
        (table.condition == "hunting") & (table.speed_kmh >= vlo) & (table.speed_kmh <= vhi)
    ]
    for r in hunt.itertuples(index=False):
        handles.append(ax.axvline(r.speed_kmh, color="r", lw=1.6, label="hunting speed"))
    return handles


# --------------------------------------------------------------------------- hunting marks
#: Line styles of the hunting-speed lines, one per reading: the file's reading solid.
_HUNTING_STYLES = ((0, (5, 2)), (0, (1, 1.5)), "-.", (0, (8, 2, 1, 2)))


def _hunting_entries(hunting: Sequence[dict]) -> list[dict]:
    """The readings to mark, each once (the file's values appear once per parameter
    with readings: kept once), with their drawing style, short name and legend text."""
    from .stability import reading_result_text, short_reading

    seen_used = False
    readings = [r["reading"] for r in hunting]
    out = []
    k = 0
    for r in hunting:
        if r["used"]:
            if seen_used:
                continue
            seen_used = True
        short = short_reading(r["reading"], readings) if r["reading"] else ""
        if r["used"]:
            style = "-"
            name = f"{r['reading']}, the file's reading" if r["reading"] else ""
        else:
            style = _HUNTING_STYLES[k % len(_HUNTING_STYLES)]
            k += 1
            name = str(r["reading"])
        out.append(
            {**r, "style": style, "short": short, "name": name, "words": reading_result_text(r)}
        )
    return out


def _hunting_marks(
    axes, hunting: Sequence[dict], vlo: float, vhi: float, label_ax, top: bool = True
) -> list:
    """The linear hunting speed of every reading as a red vertical line on each of
    ``axes``, labelled with its speed (and reading) on ``label_ax`` (at its top, or
    at its bottom if not ``top``).

    ``hunting`` as :func:`rideq.analysis.stability.hunting_readings` returns it.  A
    reading that does not hunt inside [vlo, vhi] km/h gets a legend entry without a
    line saying so.  Lines carry ``gid="hunting"``; returns the legend handles (the
    lines of ``label_ax``, then the entries without a line).
    """
    from matplotlib.lines import Line2D

    drawn, absent = [], []
    for e in _hunting_entries(hunting):
        v = float(e["speed_kmh"])
        tail = f": {e['name']}" if e["name"] else ""
        if np.isfinite(v) and vlo <= v <= vhi:
            label = f"hunting speed {v:.1f} km/h ({e['frequency_hz']:.2f} Hz){tail}"
            for ax in axes:
                ln = ax.axvline(
                    v,
                    color="r",
                    lw=1.6,
                    ls=e["style"],
                    gid="hunting",
                    label=label if ax is label_ax else "_hunting",
                    zorder=5,
                )
                if ax is label_ax:
                    drawn.append(ln)
            label_ax.text(
                v,
                0.97 if top else 0.03,
                f"hunting {v:.1f} km/h" + (f", {e['short']}" if e["short"] else ""),
                transform=label_ax.get_xaxis_transform(),
                rotation=90,
                ha="right",
                va="top" if top else "bottom",
                color=_MODE_TEXT,
                fontsize=MIN_FONT_PT,
                bbox=_WHITE_BOX,
                zorder=7,
                gid="hunting",
            )
        else:
            where = " (outside the plotted speeds)" if np.isfinite(v) else ""
            words = e["words"] + where
            label = f"{e['name']}: {words}" if e["name"] else words
            absent.append(Line2D([], [], ls="none", label=label, gid="hunting"))
    return drawn + absent


def _map_marks(ax, veh, table, hunting, d: str, loc: str, span, fmax: float, orders: int):
    """The PSD map's marks: filter fans, critical speeds, hunting lines; legend handles."""
    vlo, vhi = span
    handles = []
    geo = veh.geometry() if veh is not None and veh.family.geometry is not None else None
    if geo is not None and geo.bogie_distance > 0 and geo.wheelbase > 0:
        handles += _filter_fans(ax, geo, vlo, vhi, fmax, loc, orders)
        if table is None:
            from ..analysis.critical import critical_velocity_table

            table = critical_velocity_table(
                veh, speed_range_kmh=(vlo, vhi), hunting=False, orders=orders
            )
    if table is not None and len(table):
        if hunting is not None:  # the readings' lines replace the table's hunting row
            table = table[table.condition != "hunting"]
        handles += _critical_marks(ax, table, d, vlo, vhi, fmax)
    if hunting:
        handles += _hunting_marks([ax], hunting, vlo, vhi, ax, top=False)
    return handles


def psd_map(
    ds: xr.Dataset,
    location: str | None = None,
    direction: str | None = None,
    *,
    vehicle: Vehicle | str | Path | None = None,
    table: pd.DataFrame | None = None,
    fmax: float = 30.0,
    decades: float = 5.0,
    orders: int = 5,
    fmin: float | None = None,
    hunting: Sequence[dict] | None = None,
) -> Figure:
    """Map of the acceleration PSD over speed × frequency with filter and critical lines.

    Parameters
    ----------
    ds : sweep Dataset
    location, direction : the PSD shown (default ``centre`` or the first
        location, the first direction)
    vehicle : vehicle for the geometry l_b, l_w and the carbody modes (default
        :func:`sweep_vehicle`); without one only the PSD is drawn
    table : critical-velocity table (default
        :func:`rideq.analysis.critical.critical_velocity_table` of the vehicle over
        the sweep's speeds)
    fmax : upper frequency of the map [Hz]
    fmin : lower frequency [Hz] (default the lower end of :func:`response_band`);
        the frequency axis is logarithmic, so the 0.5–2 Hz body modes and the
        bending modes get equal room
    decades : colour range below the maximum [decades]
    orders : bogie-base zero lines drawn per family (the table's orders)
    hunting : linear hunting speeds to mark, one red line per reading, as
        :func:`rideq.analysis.stability.hunting_readings` returns them (memoised
        scans; the report passes the ones it computed); default: the hunting row
        of ``table``, if it has one

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Lines f = k·V through the origin are the geometric-filter zeros: wheelbase
    f = (n + ½)V/w and bogie base f = (n + ½)V/p (symmetric response),
    f = nV/p (antisymmetric response; not drawn at the centre, where the
    antisymmetric modes have a node), w = 2 l_w, p = 2 l_b (seed 002 eq. 16).
    Vertical lines with circles mark the speeds of maximal bogie-base excitation
    of each carbody mode whose shape is in the map's direction, at its
    frequency (seed 003 eq. 13); red lines the linear
    hunting speed of each reading of a documented modelling choice (solid: the
    file's reading; a reading that does not hunt on the map is named in the
    legend).  Grey cells have no input (frequencies outside the track
    spectrum's wavelength band at that speed) or an unstable speed.
    """
    loc = _location(ds, location)
    d = _direction(ds, direction)
    if vehicle is None:
        veh, _ = sweep_vehicle(ds)
    else:
        from ..vehicles import load_vehicle

        veh = load_vehicle(vehicle)
    f = ds.frequency.values
    lo = response_band(ds)[0] if fmin is None else float(fmin)
    sel = (f <= fmax) & (f >= lo) & (f > 0)
    if not sel.any():
        raise InputError(f"no frequency of the sweep in {lo:g}-{fmax:g} Hz")
    kmh = ds.speed_kmh.values
    fig, ax = _figure(figsize=(9.0, 5.6))
    _psd_image(fig, ax, kmh, f[sel], ds.psd.sel(location=loc, direction=d).values[:, sel], decades)
    vlo, vhi = float(kmh.min()), float(kmh.max())
    if vhi == vlo:
        vlo, vhi = max(vlo - 5.0, 0.0), vhi + 5.0
    ax.set_xlim(vlo, vhi)
    ax.set_yscale("log")
    ax.set_ylim(float(f[sel][0]), float(f[sel][-1]))
    handles = _map_marks(ax, veh, table, hunting, d, loc, (vlo, vhi), fmax, orders)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(
        f"{_tx(ds.attrs.get('vehicle', ''))} on {_tx(ds.attrs.get('track', ''))}: "
        f"{_DIRECTION_WORD.get(d, d)} PSD at {_tx(loc)}"
    )
    if handles:
        ax.legend(
            handles=handles,
            fontsize=MIN_FONT_PT,
            loc="upper left",
            facecolor="0.2",
            framealpha=0.8,
            labelcolor="w",
        )
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- PSDs
_PSD_DECADES = 6.0  # PSD panels: from 3 × the row's maximum down by this many decades
#: A log PSD axis spanning more decades than this gets ticks (and grid lines) at the
#: decades only: eight minor ticks per decade over six to eight decades of a 2.7-inch panel
#: are a grey wash, not a scale (and measuring them was 16 % of a report's time).
MINOR_TICK_DECADES = 5


def _decades_only(ax) -> None:
    """No minor ticks or minor grid on a log y axis spanning > :data:`MINOR_TICK_DECADES`."""
    from matplotlib.ticker import NullLocator

    lo, hi = ax.get_ylim()
    if ax.get_yscale() == "log" and lo > 0 and math.log10(hi / lo) > MINOR_TICK_DECADES:
        ax.yaxis.set_minor_locator(NullLocator())


def _psd_lines(ax, f, psd, idx, speeds, ok, lw, band, handles: dict) -> None:
    """The PSDs (speed rows ``idx`` of ``psd`` on ``f`` [Hz]) of the stable speeds; the
    wheelbase-filter zeros f = (n + ½)V/(2 l_w) of each speed as triangles on the top frame
    (``lw`` = l_w [m]); a line stops where there is no input (no drop line)."""
    lo, hi = band
    for k, (i, v) in enumerate(zip(idx, speeds, strict=True)):
        if not ok[i]:
            continue
        p = psd[i]
        (ln,) = ax.loglog(
            f,
            np.where(p > 0, p, np.nan),  # no input: the curve stops, no drop line
            lw=1.0,
            color=f"C{k}",
            label=f"{v:g} km/h",
        )
        handles.setdefault(ln.get_label(), ln)
        if lw is None:
            continue
        zeros = (np.arange(0, 50) + 0.5) * (v / 3.6) / (2 * lw)
        zeros = zeros[(zeros >= lo) & (zeros <= hi)]
        if zeros.size:
            (tri,) = ax.plot(
                zeros,
                np.ones(zeros.size),
                "v",
                color=f"C{k}",
                ms=5,
                transform=ax.get_xaxis_transform(),
                clip_on=False,  # on the frame: a mark, not a data point
                label="_wheelbase",
            )
            handles.setdefault("wheelbase-filter zeros (top frame)", tri)


def _psd_legend(fig, handles: dict, width: float, skipped: list) -> None:
    """One legend for the PSD figure (speeds first), the unstable speeds left out named
    below, and the layout leaving room for the legend's rows."""
    ncol = max(1, min(len(handles), 3 if width < 8 else 5))
    handles = dict(sorted(handles.items(), key=lambda kv: not kv[0].endswith("km/h")))
    if handles:
        fig.legend(
            list(handles.values()),
            list(handles.keys()),
            loc="upper center",
            ncol=ncol,
            fontsize=MIN_FONT_PT,
            frameon=False,
        )
    if skipped:
        fig.text(
            0.01,
            0.005,
            "unstable, not shown: " + ", ".join(f"{v:g}" for v in skipped) + " km/h",
            fontsize=MIN_FONT_PT,
        )
    legend_in = 0.1 + 0.2 * -(-len(handles) // ncol)  # rows of 8-pt legend entries [in]
    fig.tight_layout(rect=(0, 0.03 if skipped else 0.0, 1, 1 - legend_in / fig.get_figheight()))


def _mode_lines(ax, modes, d: str, label: bool, handles: dict) -> None:
    """Dotted lines at the carbody modes of direction ``d`` (named, spread apart, dark on
    white boxes, when ``label``)."""
    named = [
        (name, fm)
        for name, fm in modes
        if not (d == "z" and name in ("lateral", "roll", "yaw"))
        and not (d == "y" and name in ("bounce", "pitch"))
    ]
    for _name, fm in named:
        mline = ax.axvline(fm, color="0.45", lw=0.8, ls=":", label="_mode")
        handles.setdefault("carbody modes (dotted)", mline)
    if label:
        spots = _spread_labels([fm for _, fm in named], min_ratio=1.25)
        for (name, _fm), x in zip(named, spots, strict=True):
            ax.text(
                x,
                0.03,
                f" {name}",
                rotation=90,
                fontsize=MIN_FONT_PT,
                color=_MODE_TEXT,
                transform=ax.get_xaxis_transform(),
                va="bottom",
                ha="center",
                bbox=_WHITE_BOX,
            )


def psd_at_speeds(
    ds: xr.Dataset,
    speeds_kmh: Sequence[float] | None = None,
    locations: Sequence[str] | None = None,
    directions: Sequence[str] | None = None,
    *,
    fmax: float | None = None,
    fmin: float | None = None,
    vehicle: Vehicle | str | Path | None = None,
) -> Figure:
    """PSDs at chosen speeds: one panel per (direction, location), one line per speed.

    Parameters
    ----------
    ds : sweep Dataset
    speeds_kmh : speeds of the sweep [km/h] (default :func:`default_psd_speeds`)
    locations, directions : panels (default all of the sweep)
    fmin, fmax : frequency band [Hz] (default :func:`response_band`); the axes are
        logarithmic in frequency and PSD
    vehicle : vehicle whose carbody-mode frequencies (grey dotted lines, named in
        the first panel of each row) and wheelbase-filter zeros f = (n + ½)V/(2 l_w)
        (triangles on the top frame in each speed's colour, seed 002 eq. 16) are
        marked (default :func:`sweep_vehicle`)

    Returns
    -------
    matplotlib.figure.Figure
        One row per direction sharing its PSD limits (3 × the row's maximum down
        by six decades), one column per location, one legend for the whole
        figure; at most 10 in wide (shown unscaled in the report) for up to four
        locations, no text below :data:`MIN_FONT_PT`.  A curve stops where the
        track input stops (PSD = 0 outside the spectrum's wavelength band at that
        speed): no line is drawn down to the axis there.
    """
    speeds = default_psd_speeds(ds) if speeds_kmh is None else [float(v) for v in speeds_kmh]
    idx = [_speed_index(ds, v) for v in speeds]
    locs = (
        [str(x) for x in ds.location.values]
        if locations is None
        else [_location(ds, x) for x in locations]
    )
    dirs = (
        [str(x) for x in ds.direction.values]
        if directions is None
        else [_direction(ds, x) for x in directions]
    )
    band = response_band(ds)
    lo = band[0] if fmin is None else float(fmin)
    hi = band[1] if fmax is None else float(fmax)
    f = ds.frequency.values
    sel = (f >= lo) & (f <= hi) & (f > 0)
    if vehicle is None:
        veh, _ = sweep_vehicle(ds)
    else:
        from ..vehicles import load_vehicle

        veh = load_vehicle(vehicle)
    modes = _carbody_mode_marks(veh, hi)
    geo = veh.geometry() if veh is not None and veh.family.geometry is not None else None
    lw = 0.5 * geo.wheelbase if geo is not None and geo.wheelbase > 0 else None
    width = max(5.0, 2.3 * len(locs) + 1.0)
    if len(locs) <= 4:
        width = min(width, _REPORT_WIDTH_IN)
    fig, axes = _figure(
        len(dirs),
        len(locs),
        figsize=(width, 2.7 * len(dirs) + 0.9),
        squeeze=False,
        sharex=True,
        sharey="row",
    )
    ok = _stable(ds)
    shown = [i for i in idx if ok[i]]
    handles: dict[str, object] = {}
    for a, d in enumerate(dirs):
        row = ds.psd.sel(direction=d, location=locs).values[np.array(shown, dtype=int)]
        row = row[..., sel]
        row_top = float(np.nanmax(row)) if row.size and np.nanmax(row) > 0 else None
        for b, loc in enumerate(locs):
            ax = axes[a, b]
            psd = ds.psd.sel(location=loc, direction=d).values[:, sel]
            _psd_lines(ax, f[sel], psd, idx, speeds, ok, lw, (lo, hi), handles)
            _mode_lines(ax, modes, d, b == 0, handles)
            ax.set_title(f"{_tx(loc)}, {_DIRECTION_WORD.get(d, d)}", fontsize=9, pad=6)
            ax.grid(True, which="both", alpha=0.25)
            ax.tick_params(labelsize=MIN_FONT_PT)
            ax.set_xlim(lo, hi)
            if b == 0:
                ax.set_ylabel("PSD [(m/s²)²/Hz]", fontsize=MIN_FONT_PT + 1)
            if a == len(dirs) - 1:
                ax.set_xlabel("frequency [Hz]", fontsize=MIN_FONT_PT + 1)
            if row_top is not None:
                ax.set_ylim(row_top * 3 * 10**-_PSD_DECADES, row_top * 3)
                _decades_only(ax)
    _psd_legend(fig, handles, width, [v for i, v in zip(idx, speeds, strict=True) if not ok[i]])
    return fig


def psd_with_iso2631(
    ds: xr.Dataset,
    speed_kmh: float | None = None,
    location: str | None = None,
    *,
    boundary: str = "reduced comfort",
    exposures: Sequence[str] = ("8 h", "1 h"),
) -> Figure:
    """Acceleration PSD against the ISO 2631 (1985) boundaries as equivalent PSD levels.

    Parameters
    ----------
    ds : sweep Dataset
    speed_kmh, location : default the worst (:func:`worst_case`)
    boundary, exposures : ISO 2631 (1985) boundary and exposure times

    Returns
    -------
    matplotlib.figure.Figure
        One panel per direction, log-log over 1–80 Hz (the standard's range).

    Notes
    -----
    ISO 2631 (1985) gives each boundary as an r.m.s. a_b per one-third-octave band.
    A PSD flat at G over a band of width Δf has band r.m.s. √(G Δf), so the level
    G_b = a_b²/Δf (exact base-10 band edges, Δf = f_c (10^0.05 − 10^−0.05)) is the
    flat PSD that just reaches the boundary: a PSD above G_b across a whole band
    exceeds it.  A narrow peak above G_b need not: the band r.m.s. figure
    (:func:`third_octave_at_speed`) is the comparison the standard makes.  The
    boundaries are [U] (not checked against the standard's text).
    """
    from ..comfort import exposure_boundary, third_octave_bands

    v, loc, i = _stable_point(ds, speed_kmh, location)
    f = ds.frequency.values
    bands = third_octave_bands(1.0, 80.0)
    nominal = bands.nominal
    width = bands.upper - bands.lower
    dirs = [str(x) for x in ds.direction.values]
    fig, axes = _figure(1, len(dirs), figsize=(5.6 * len(dirs), 4.2), squeeze=False)
    sel = (f >= 0.8) & (f <= 90.0) & (f > 0)
    for ax, d in zip(axes[0], dirs, strict=True):
        p = ds.psd.sel(location=loc, direction=d).values[i]
        ax.loglog(f[sel], p[sel], color="k", lw=0.9, label=f"PSD, {v:g} km/h, {_tx(loc)}")
        for k, e in enumerate(exposures):
            ab = exposure_boundary(nominal, "vertical" if d == "z" else "horizontal", boundary, e)
            level = ab**2 / width
            edges = np.column_stack([bands.lower, bands.upper]).ravel()
            ax.loglog(
                edges,
                np.repeat(level, 2),
                color=f"C{k + 1}",
                lw=1.1,
                ls="--",
                label=f"{boundary}, {e} (a_b²/Δf)",
            )
        ax.set_xlim(0.8, 90.0)
        # clipped like the other PSD figures: a numerical notch (1e-31) must not set
        # the scale; eight decades below the larger of the PSD and the boundaries
        shown = [*p[sel][np.isfinite(p[sel])], *np.ravel([ln.get_ydata() for ln in ax.lines[1:]])]
        top = max(shown) if shown and max(shown) > 0 else 1.0
        ax.set_ylim(top * 1e-8, top * 3)
        _decades_only(ax)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("PSD [(m/s²)²/Hz]")
        ax.set_title(f"{_DIRECTION_WORD.get(d, d)}", fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="upper center", ncol=len(lab), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    return fig


def transmissibility(
    vehicle: Vehicle | str | Path,
    speed_kmh: float,
    frequency: np.ndarray | None = None,
    location: str = "centre",
    quantity: str = "acceleration",
) -> Figure:
    """Carbody response per unit track irregularity |H(f)| at one speed, every path.

    Parameters
    ----------
    vehicle : the Vehicle (or name / path)
    speed_kmh : speed [km/h] (the wheel delays depend on it)
    frequency : frequencies [Hz] (default 0.1–80 Hz, logarithmic: the sweep's range)
    location : floor point (default ``centre``)
    quantity : ``"acceleration"`` — |H| in (m/s²)/m — or ``"displacement"`` — the
        dimensionless carbody/track displacement transmissibility engineers read from
        linear analyses (→ 1 for a vertical input as f → 0)

    Returns
    -------
    matplotlib.figure.Figure
        One line per input → output pair that is not identically zero (colour: the
        irregularity type, line style: the output direction) — cross-level → lateral,
        the roll-coupled lateral path, included; pairs below 1e-9 of the largest are
        left out and named in the title. Carbody modes marked (dotted).

    Notes
    -----
    H is the response to a unit harmonic irregularity of that type under every wheel,
    each wheel delayed by its distance behind wheel 1
    (:func:`rideq.response.frequency_response`); at f → 0 a vertical input moves the
    whole car, so the displacement transmissibility → 1 and the acceleration
    |H| → (2πf)².  The notches are the geometric-filter zeros at this speed.
    """
    from ..response import frequency_response
    from ..vehicles import load_vehicle

    units = {"acceleration": "[(m/s²)/m]", "displacement": "[m/m]"}
    if quantity not in units:
        raise InputError(f"quantity must be one of {sorted(units)}, got {quantity!r}")
    veh = load_vehicle(vehicle)
    f = np.geomspace(0.1, 80.0, 700) if frequency is None else np.asarray(frequency, float)
    lin = veh.assemble(float(speed_kmh) / 3.6)
    resp = frequency_response(lin, f, quantity=quantity)
    paths = transmissibility_paths(resp, list(lin.output_names), location)
    fig, ax = _figure(figsize=(8.4, 4.8))
    kinds = sorted({k for k, _d, _h in paths})
    for kind, d, h in paths:
        ax.loglog(
            f,
            h,
            color=f"C{kinds.index(kind)}",
            lw=1.1,
            ls={"z": "-", "y": "--", "x": ":"}.get(d, "-."),
            label=f"{kind} → {_tx(location)} {_DIRECTION_WORD.get(d, d)}",
        )
    for _name, fm in _carbody_mode_marks(veh, float(f[-1])):
        ax.axvline(fm, color="0.5", lw=0.6, ls=":")
    ax.set_xlabel("frequency [Hz]")
    what = "acceleration" if quantity == "acceleration" else "displacement transmissibility"
    ax.set_ylabel(f"|H| {units[quantity]}")
    ax.set_title(
        f"{_tx(veh.name)}: carbody {_tx(location)} {what} per unit irregularity, "
        f"{speed_kmh:g} km/h (dotted: carbody modes)",
        fontsize=10,
    )
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=9)
    fig.tight_layout()
    return fig


def transmissibility_paths(resp: dict, names: Sequence[str], location: str, floor: float = 1e-9):
    """[(kind, direction, |H|)] of the pairs at ``location`` that are not negligible.

    A pair is kept when its largest |H| exceeds ``floor`` × the largest of all pairs
    (exact zeros — an uncoupled direction — and round-off are left out).
    """
    pairs = []
    for kind, h in sorted(resp.items()):
        for j, name in enumerate(names):
            parts = name.split(".")
            if len(parts) >= 3 and parts[-2] == location:
                pairs.append((kind, parts[-1], np.abs(h[:, j])))
    top = max((float(np.max(a)) for *_, a in pairs), default=0.0)
    return [(k, d, a) for k, d, a in pairs if top > 0 and float(np.max(a)) > floor * top]


# --------------------------------------------------------------------------- comfort
def _scale_bands(
    ax, edges: Sequence[float], labels: Sequence[str], top: float, bottom: float = 0.0
) -> None:
    """Shade the bands of a comfort scale between ``bottom`` and ``top`` and label them."""
    colours = [
        "#e8f5e9",
        "#f1f8e9",
        "#fffde7",
        "#fff3e0",
        "#ffebee",
        "#fce4ec",
        "#f3e5f5",
        "#ede7f6",
    ]
    for k, lo in enumerate(edges):
        hi = edges[k + 1] if k + 1 < len(edges) else np.inf
        a, b = max(lo, bottom), min(hi, top)
        if b <= a:
            continue
        ax.axhspan(a, b, color=colours[k % len(colours)], zorder=0, lw=0)
        ax.text(
            1.005,
            0.5 * (a + b),
            labels[k],
            transform=ax.get_yaxis_transform(),
            fontsize=8,
            va="center",
            ha="left",
            clip_on=False,
        )


def _en12299_scale() -> tuple[list[float], list[str]]:
    from ..comfort._tables import load_table

    scale = load_table("en12299.toml")["scale"]
    return [float(v) for v in scale["lower"]], [str(s) for s in scale["label"]]


def _sperling_scale() -> tuple[list[float], list[str]]:
    from ..comfort._tables import load_table

    scale = load_table("sperling.toml")["scale"]
    return [0.0, *(float(v) for v in scale["value"])], [
        "below just noticeable",
        *(str(s) for s in scale["label"]),
    ]


def _plot_per_point(ax, da, kmh, locs, dirs, styles) -> None:
    """One line per location (colour) and direction (style) of a speed-location-direction array."""
    for k, loc in enumerate(locs):
        for d in dirs:
            ax.plot(
                kmh,
                da.sel(location=loc, direction=d).values,
                styles.get(d, "-"),
                marker="o",
                ms=3,
                color=f"C{k}",
                label=f"{_tx(loc)}, {_DIRECTION_WORD.get(d, d)}",
            )


def _hunting_legend(fig, axes, hunting, kmh) -> float:
    """Hunting lines on every panel of the comfort figure and their legend at the
    bottom; the height [figure fraction] the legend takes."""
    lo, hi = float(np.min(kmh)), float(np.max(kmh))
    marks = _hunting_marks(axes, hunting, lo, hi, axes[0])
    first = hunting[0]
    fig.legend(
        handles=marks,
        loc="lower center",
        fontsize=8,
        frameon=False,
        title="red: linear hunting speed"
        + (
            f", each reading of the {first['title']} ({first['parameter']})"
            if first["parameter"]
            else ""
        ),
        title_fontsize=8,
    )
    return 0.022 * (len(marks) + 1.5)


def comfort_vs_speed(
    ds: xr.Dataset,
    locations: Sequence[str] | None = None,
    *,
    hunting: Sequence[dict] | None = None,
) -> Figure:
    """N_MV, Sperling Wz and weighted r.m.s. against speed over their comfort-scale bands.

    Parameters
    ----------
    ds : sweep Dataset with the comfort variables (``n_mv``, ``wz``, ``weighted_rms``)
    locations : locations drawn (default all)
    hunting : linear hunting speeds to mark, as
        :func:`rideq.analysis.stability.hunting_readings` returns them (e.g.
        ``hunting_readings(sweep_vehicle(ds)[0])``; memoised scans): one red
        vertical line per reading on every panel, labelled with its speed on the
        top one, the readings named in a legend under the figure (a reading
        without hunting in the plotted speeds too); default none

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Bands: the EN 12299 comfort scale for N_MV (``data/comfort/en12299.toml``, [U]);
    the Sperling scale for Wz (``data/comfort/sperling.toml``); the per-axis weighted
    r.m.s. on its own axis without bands (EN 12299 scales N_MV, not one axis).
    Unstable speeds are shaded grey.
    """
    missing = [v for v in ("n_mv", "wz", "weighted_rms") if v not in ds]
    if missing:
        raise InputError(
            f"the sweep has no comfort variables {missing}: run rideq.sweep with comfort=True"
        )
    locs = (
        [str(x) for x in ds.location.values]
        if locations is None
        else [_location(ds, x) for x in locations]
    )
    dirs = [str(x) for x in ds.direction.values]
    kmh = ds.speed_kmh.values
    fig, axes = _figure(3, 1, figsize=(8.6, 9.0), sharex=True)
    styles = {"z": "-", "y": "--", "x": ":"}
    en_edges, en_labels = _en12299_scale()
    wz_edges, wz_labels = _sperling_scale()
    ax = axes[0]
    for k, loc in enumerate(locs):
        ax.plot(kmh, ds.n_mv.sel(location=loc).values, "o-", ms=3, color=f"C{k}", label=_tx(loc))
    top = float(np.nanmax(ds.n_mv.values)) * 1.15 if np.isfinite(ds.n_mv.values).any() else 1.0
    ax.set_ylim(0, top)
    _scale_bands(ax, en_edges, en_labels, top)
    ax.legend(title="N_MV: one value per location", fontsize=8, title_fontsize=8, loc="upper left")
    from .console import n_mv_label

    ax.set_ylabel(f"{n_mv_label(ds)}\n(EN 12299 formula, P95) [-]")
    ax = axes[1]
    _plot_per_point(ax, ds.wz, kmh, locs, dirs, styles)
    wz = ds.wz.values
    top = float(np.nanmax(wz)) * 1.1 if np.isfinite(wz).any() else 1.0
    bottom = max(0.0, float(np.nanmin(wz)) * 0.9) if np.isfinite(wz).any() else 0.0
    ax.set_ylim(bottom, top)
    _scale_bands(ax, wz_edges, wz_labels, top, bottom)
    ax.set_ylabel("Sperling Wz [-]")
    ax = axes[2]
    _plot_per_point(ax, ds.weighted_rms, kmh, locs, dirs, styles)
    wr = ds.weighted_rms.values
    top = float(np.nanmax(wr)) * 1.15 if np.isfinite(wr).any() else 1.0
    ax.set_ylim(0, top)  # per-axis values: EN 12299 defines no comfort scale for them
    ax.set_ylabel("weighted r.m.s. per axis [m/s²]\n(Wb z, Wd y)")
    ax.set_xlabel("speed [km/h]")
    for ax in axes:
        _shade_unstable(ax, ds)
        ax.grid(True, alpha=0.25)
    # N_MV has its own legend (one line per location); the per-axis panels share one:
    # colour = location, line style = direction, in location order
    handles, labels = axes[1].get_legend_handles_labels()
    # one column per location (its directions below each other)
    fig.legend(
        handles,
        labels,
        loc="upper center",
        ncol=max(1, len(locs)),
        fontsize=8,
        frameon=False,
        title="Sperling Wz and weighted r.m.s.: location, direction",
        title_fontsize=8,
    )
    rows = -(-len(labels) // max(1, len(locs)))
    bottom = _hunting_legend(fig, axes, hunting, kmh) if hunting else 0.0
    fig.tight_layout(rect=(0, bottom, 1, 1 - 0.022 * (rows + 1.5)))
    return fig


def modes_figure(vehicle, speeds_kmh: Sequence[float], fmax: float = 20.0) -> Figure:
    """Carbody mode shapes along the car and the damping ratio of every mode against speed.

    Parameters
    ----------
    vehicle : a :class:`~rideq.vehicles.Vehicle` (or a name / path)
    speeds_kmh : speeds of the damping-ratio panel [km/h] (e.g. a sweep's)
    fmax : highest mode frequency shown [Hz]

    Returns
    -------
    matplotlib.figure.Figure: top, the floor displacement u(x) of each carbody mode
    (:func:`rideq.analysis.carbody_modes`: undamped f_n of the coupled model, shape
    normalised to max |u| = 1) with the bogie pivots marked; bottom, ζ = −Re λ/|λ| of
    every oscillatory eigenvalue λ with |λ|/2π ≤ ``fmax``, followed from speed to speed
    (:func:`rideq.analysis.track_modes`): a branch crossing ζ = 0 is a linear
    instability (hunting).
    """
    from ..analysis.critical import carbody_modes
    from ..analysis.eigen import modes_vs_speed, track_modes
    from ..vehicles import load_vehicle

    veh = load_vehicle(vehicle)
    kmh = np.sort(np.asarray(speeds_kmh, dtype=float))
    if kmh.size == 0 or not np.all(np.isfinite(kmh)) or np.any(kmh <= 0):
        raise InputError(f"modes_figure: speeds must be positive km/h, got {speeds_kmh!r}")
    modes = carbody_modes(veh, fmax=fmax)
    fig, (top, bottom) = _figure(2, 1, figsize=(8.6, 8.6), height_ratios=(1.2, 1.0))
    drawn = [m for m in modes if m.shape]
    for k, m in enumerate(drawn):  # stacked: mode k on the baseline y = k
        top.axhline(k, color="0.8", lw=0.6)
        top.plot(m.shape_x, k + 0.4 * np.asarray(m.shape), color=f"C{k % 10}", lw=1.6)
        top.text(
            m.shape_x[0],
            k + 0.45,
            f"{m.name}: f_n {m.frequency:.2f} Hz, "
            f"{_DIRECTION_WORD.get(m.direction, m.direction)} — {_tx(m.label)}",
            fontsize=MIN_FONT_PT,
            va="bottom",
        )
    for x in veh.geometry().pivots:
        top.axvline(x, color="0.5", ls=":", lw=0.8)
    top.set_ylim(-0.6, max(len(drawn), 1) - 0.1 + 0.4)
    top.set_yticks([])
    top.set_xlabel("position along the carbody from its centre [m] (+ forward; dotted: pivots)")
    top.set_ylabel("floor displacement u(x), one mode per row")
    lam = track_modes(modes_vs_speed(veh, kmh / 3.6))
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = -lam.real / np.abs(lam)
        f = np.abs(lam) / (2 * np.pi)
    upper = np.where(lam.imag > 0, f, np.nan)  # one of each conjugate pair
    seen = np.isfinite(upper).any(axis=0)
    mean_f = [np.nanmean(upper[:, j]) if seen[j] else np.inf for j in range(f.shape[1])]
    keep = [j for j in range(lam.shape[1]) if mean_f[j] <= fmax]
    for j in keep:
        z = np.where(lam[:, j].imag > 0, zeta[:, j], np.nan)
        bottom.plot(kmh, z, "-", lw=1.0, color=_frequency_colour(float(np.nanmean(f[:, j])), fmax))
    z_all = np.where(lam[:, keep].imag > 0, zeta[:, keep], np.nan) if keep else np.zeros(1)
    zmin, zmax = float(np.nanmin(z_all)), float(np.nanmax(z_all))
    lo, hi = min(-0.05, 1.1 * zmin), min(1.02, 1.05 * zmax + 0.02)
    bottom.axhspan(lo, 0, color="C3", alpha=0.08)
    bottom.axhline(0, color="C3", lw=1.0)
    bottom.set_ylim(lo, hi)
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap, Normalize

    cmap = LinearSegmentedColormap.from_list(
        "viridis90", [_frequency_colour(x * fmax, fmax) for x in np.linspace(0, 1, 32)]
    )
    fig.colorbar(ScalarMappable(Normalize(0, fmax), cmap), ax=bottom, label="|λ|/2π [Hz]")
    bottom.set_xlabel("speed [km/h]")
    bottom.set_ylabel("damping ratio ζ = −Re λ/|λ| [-]")
    bottom.set_title(
        f"every oscillatory mode with |λ|/2π ≤ {fmax:g} Hz (colour: its frequency), "
        "below the red line: unstable",
        fontsize=9,
    )
    bottom.grid(True, alpha=0.25)
    fig.tight_layout()
    return fig


def _frequency_colour(f: float, fmax: float):
    """A colour for frequency f on a 0–fmax scale (viridis up to 90 %: no pale end)."""
    from matplotlib import colormaps

    return colormaps["viridis"](0.9 * min(max(f / fmax, 0.0), 1.0))


# --------------------------------------------------------------------------- 1/3 octave
def third_octave_table(
    ds: xr.Dataset,
    speed_kmh: float | None = None,
    location: str | None = None,
    *,
    boundary: str = "reduced comfort",
    exposures: Sequence[str] = ("8 h", "4 h", "2.5 h", "1 h"),
) -> pd.DataFrame:
    """One-third-octave r.m.s. at one speed and location against ISO 2631 (1985) boundaries.

    Parameters
    ----------
    ds : sweep Dataset with ``third_octave_rms``
    speed_kmh : speed of the sweep [km/h] (default the worst, :func:`worst_case`)
    location : location (default the worst)
    boundary : ISO 2631 (1985) boundary (see :func:`rideq.comfort.exposure_boundary`)
    exposures : exposure times compared

    Returns
    -------
    pandas.DataFrame
        One row per (direction, band) inside 1–80 Hz: ``direction``,
        ``centre_hz``, ``rms_m_s2`` and, per exposure, ``limit_<exposure>`` [m/s²]
        and ``ratio_<exposure>`` [-].  ``attrs``: speed, location, boundary,
        standard and ``confidence = "U"``.
    """
    from ..comfort import compare_exposure

    if "third_octave_rms" not in ds:
        raise InputError("the sweep has no third_octave_rms: run rideq.sweep with comfort=True")
    v, loc, i = _stable_point(ds, speed_kmh, location)
    centres = ds.band.values
    rows = []
    attrs: dict = {}
    for d in (str(x) for x in ds.direction.values):
        vals = ds.third_octave_rms.sel(location=loc, direction=d).values[i]
        keep = (centres >= 1.0) & (centres <= 80.0) & np.isfinite(vals)
        block = {"direction": d, "centre_hz": centres[keep], "rms_m_s2": vals[keep]}
        for e in exposures:
            cmp = compare_exposure(
                centres[keep],
                vals[keep],
                direction="vertical" if d == "z" else "horizontal",
                boundary=boundary,
                exposure=e,
            )
            block[f"limit_{e}"] = cmp.limit
            block[f"ratio_{e}"] = cmp.ratio
            attrs = cmp.attrs
        rows.append(pd.DataFrame(block))
    df = pd.concat(rows, ignore_index=True)
    df.attrs.update(
        {
            "speed_kmh": v,
            "location": loc,
            "boundary": attrs.get("boundary", boundary),
            "standard": attrs.get("standard", "ISO 2631:1985"),
            "confidence": attrs.get("confidence", "U"),
            "source": attrs.get("source", ""),
            "exposures": list(exposures),
        }
    )
    return df


def third_octave_at_speed(
    ds: xr.Dataset,
    speed_kmh: float | None = None,
    location: str | None = None,
    *,
    boundary: str = "reduced comfort",
    exposures: Sequence[str] = ("8 h", "4 h", "2.5 h", "1 h"),
) -> Figure:
    """One-third-octave r.m.s. against ISO 2631 (1985) boundaries, one panel per direction.

    Parameters as for :func:`third_octave_table` (default: the worst speed and
    location).  Bands above the strictest boundary drawn (the longest exposure) are
    marked in red.

    Returns
    -------
    matplotlib.figure.Figure
    """
    df = third_octave_table(ds, speed_kmh, location, boundary=boundary, exposures=exposures)
    a = df.attrs
    dirs = list(dict.fromkeys(df.direction))
    fig, axes = _figure(1, len(dirs), figsize=(5.6 * len(dirs), 4.2), squeeze=False)
    for ax, d in zip(axes[0], dirs, strict=True):
        g = df[df.direction == d]
        ax.loglog(g.centre_hz, g.rms_m_s2, "o-", color="k", ms=4, label="band r.m.s.")
        for k, e in enumerate(exposures):
            ax.loglog(
                g.centre_hz,
                g[f"limit_{e}"],
                "--",
                color=f"C{k}",
                lw=1.0,
                label=f"{a['boundary']}, {e}",
            )
        strict_e = max(exposures, key=lambda e: float(np.nanmax(g[f"ratio_{e}"])))
        ex = g[g[f"ratio_{strict_e}"] > 1.0]
        if len(ex):
            ax.loglog(ex.centre_hz, ex.rms_m_s2, "rs", ms=6, label=f"above the {strict_e} boundary")
        ax.set_xlabel("one-third-octave band centre [Hz]")
        ax.set_ylabel("r.m.s. acceleration [m/s²]")
        ax.set_title(
            f"{_DIRECTION_WORD.get(d, d)}, {_tx(a['location'])}, {a['speed_kmh']:g} km/h",
            fontsize=9,
        )
        ax.grid(True, which="both", alpha=0.25)
    handles: dict = {}
    for ax in axes[0]:  # one legend for the figure
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    fig.legend(
        list(handles.values()),
        list(handles.keys()),
        loc="lower center",
        ncol=min(len(handles), 6),
        fontsize=8,
        frameon=False,
    )
    fig.suptitle(
        f"{a['standard']} boundaries [{a['confidence']}: not checked against the standard's text]",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig


# --------------------------------------------------------------------------- saving
def save_figure(fig: Figure, path: str | Path, format: str | None = None, dpi: int = 130) -> Path:
    """Save a figure as PNG or SVG (format from ``format`` or the file extension).

    Raises
    ------
    InputError
        Unknown format or missing folder.
    """
    target = Path(path)
    fmt = (format or target.suffix.lstrip(".")).lower()
    if fmt not in FIGURE_FORMATS:
        raise InputError(f"{path}: figure format must be one of {FIGURE_FORMATS}, got {fmt!r}")
    if not target.parent.is_dir():
        raise InputError(f"{path}: output folder does not exist: {target.parent}")
    from .._fileio import atomic_write  # with the command's other outputs, or alone

    atomic_write(target, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight"))
    return target
