"""Words, figures and the HTML page of a comparison of two sweeps (``rideq compare``).

The numbers come from :func:`rideq.analysis.compare.compare_sweeps`; this module only
shows them: a console summary, the indices of both sweeps against speed (A solid, B
dashed, one colour per location) and the PSDs of both at the speed of the largest
change, and a self-contained HTML page.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..analysis.compare import largest_changes
from .figures import _DIRECTION_WORD, _figure, _tx
from .html import escape, figure_data_uri, html_page, html_table

__all__ = ["comparison_lines", "comparison_vs_speed", "psd_comparison", "compare_report"]

_PANELS = (("n_mv", "N_MV (EN 12299) [-]"), ("wz", "Sperling Wz [-]"))


def _pct(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:+.1f} %"


def comparison_lines(table: pd.DataFrame) -> list[str]:
    """One console line per (index, location, direction): the worst value of A and of B
    over the common certified speeds and the change."""
    a_name, b_name = table.attrs["names"]
    worst = largest_changes(table)
    lines = [f"compare {a_name} (A) with {b_name} (B): worst value over common speeds"]
    for r in worst.itertuples(index=False):
        where = r.location if r.direction == "all" else f"{r.location} {r.direction}"
        lines.append(
            f"  {r.index:<13} {where:<14} A {r.a_max:8.4g}  B {r.b_max:8.4g}  "
            f"({_pct(r.relative_change_of_max)}; largest change {r.largest_change:+.3g} "
            f"at {r.at_speed_kmh:g} km/h)"
        )
    n_bad = int((~table.certified).sum())
    if n_bad:
        lines.append(f"  {n_bad} rows not compared: a speed not certified in A or B (NaN)")
    lines += [f"  note: {n}" for n in table.attrs.get("notes", [])]
    return lines


def comparison_vs_speed(table: pd.DataFrame):
    """N_MV and Wz of both sweeps against speed: A solid, B dashed, colour = location
    (Wz: the first direction in the table; line width 2 for A)."""
    a_name, b_name = table.attrs["names"]
    fig, axes = _figure(len(_PANELS), 1, figsize=(8.0, 6.4), sharex=True)
    for ax, (index, label) in zip(np.atleast_1d(axes), _PANELS, strict=True):
        t = table[table["index"] == index]
        if t.empty:
            ax.set_visible(False)
            continue
        d = t.direction.iloc[0]
        t = t[t.direction == d]
        for k, (loc, g) in enumerate(t.groupby("location", sort=False)):
            ax.plot(
                g.speed_kmh,
                g.a,
                "-o",
                ms=3,
                lw=2.0,
                color=f"C{k}",
                label=f"{_tx(loc)}: {_tx(a_name)}",
            )
            ax.plot(
                g.speed_kmh,
                g.b,
                "--s",
                ms=3,
                lw=1.2,
                color=f"C{k}",
                label=f"{_tx(loc)}: {_tx(b_name)}",
            )
        word = "" if d == "all" else f" ({_DIRECTION_WORD.get(d, d)})"
        ax.set_ylabel(label + word)
        ax.grid(True, alpha=0.25)
        ax.legend(fontsize=8, ncol=2)
    np.atleast_1d(axes)[-1].set_xlabel("speed [km/h]")
    fig.tight_layout()
    return fig


def psd_comparison(
    a: xr.Dataset,
    b: xr.Dataset,
    speed_kmh: float,
    location: str,
    direction: str,
    names: Sequence[str] = ("A", "B"),
):
    """The acceleration PSDs of both sweeps at one speed and location (log-log)."""
    fig, ax = _figure(figsize=(8.0, 4.2))
    for ds, name, style in ((a, names[0], "-"), (b, names[1], "--")):
        p = ds.psd.sel(location=location, direction=direction)
        p = p.isel(speed=int(np.argmin(np.abs(ds.speed_kmh.values - speed_kmh))))
        ok = np.asarray(p.values > 0)
        ax.loglog(ds.frequency.values[ok], p.values[ok], style, lw=1.2, label=_tx(name))
    peak = max(float(np.nanmax(x.psd.values)) for x in (a, b))
    if np.isfinite(peak) and peak > 0:
        ax.set_ylim(peak * 1e-8, peak * 3)  # 8 decades below the peak: no notch sets it
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD [(m/s²)²/Hz]")
    ax.set_title(
        f"{_tx(location)}, {_DIRECTION_WORD.get(direction, direction)}, {speed_kmh:g} km/h",
        fontsize=10,
    )
    ax.grid(True, which="both", alpha=0.2)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _focus(table: pd.DataFrame) -> tuple[float, str, str] | None:
    """(speed, location, direction) of the largest |relative change| of Wz."""
    t = table[(table["index"] == "wz") & table.certified]
    if t.empty or not np.isfinite(t.relative_change).any():
        return None
    r = t.iloc[int(np.nanargmax(np.abs(t.relative_change.values)))]
    return float(r.speed_kmh), str(r.location), str(r.direction)


def compare_report(a: xr.Dataset, b: xr.Dataset, table: pd.DataFrame, path=None) -> str:
    """The HTML page of a comparison; written to ``path`` if given. Returns the HTML."""
    a_name, b_name = table.attrs["names"]
    worst = largest_changes(table)
    summary = html_table(
        [
            "index",
            "location",
            "direction",
            f"worst A ({a_name})",
            f"worst B ({b_name})",
            "change of worst [%]",
            "largest change",
            "at speed [km/h]",
        ],
        [
            [
                r.index,
                r.location,
                r.direction,
                r.a_max,
                r.b_max,
                _pct(r.relative_change_of_max),
                r.largest_change,
                r.at_speed_kmh,
            ]
            for r in worst.itertuples(index=False)
        ],
    )

    def described(name: str, which: str, ds: xr.Dataset) -> str:
        changes = ds.attrs.get("vehicle_changes", "")
        return (
            f"<p><b>{escape(name)}</b> ({which}): vehicle {escape(ds.attrs.get('vehicle', '?'))}"
            + (f" with {escape(changes)}" if changes else "")
            + f", track {escape(ds.attrs.get('track', '?'))}, {ds.sizes['speed']} speeds "
            f"{float(ds.speed_kmh.min()):g}–{float(ds.speed_kmh.max()):g} km/h</p>"
        )

    what = described(a_name, "A", a) + described(b_name, "B", b)
    notes = "".join(f"<p class='warn'>{escape(n)}</p>" for n in table.attrs.get("notes", []))
    n_bad = int((~table.certified).sum())
    if n_bad:
        notes += (
            f"<p class='warn'>{n_bad} rows are not compared: the speed is not certified "
            "(unstable, inaccurate or not excited) in A or B.</p>"
        )
    figs = (
        f"<figure><img alt='indices vs speed' src='{figure_data_uri(comparison_vs_speed(table))}'>"
        "<figcaption>N_MV and Sperling Wz of A (solid) and B (dashed) over the common "
        "speeds, one colour per location.</figcaption></figure>"
    )
    focus = _focus(table)
    if focus is not None:
        fig = psd_comparison(a, b, *focus, names=(a_name, b_name))
        figs += (
            f"<figure><img alt='PSDs' src='{figure_data_uri(fig)}'><figcaption>PSDs of A and "
            f"B where Wz changes most ({focus[1]}, {focus[2]}, {focus[0]:g} km/h).</figcaption>"
            "</figure>"
        )
    html = html_page(
        f"rideq comparison: {a_name} vs {b_name}",
        [
            ("What is compared", what + notes),
            ("Worst values and changes", summary),
            ("Figures", figs),
        ],
        subtitle="Change = B − A; relative change = (B − A)/A; speeds common to both.",
    )
    if path is not None:
        from .._fileio import write_text_atomic

        write_text_atomic(path, html)
    return html
