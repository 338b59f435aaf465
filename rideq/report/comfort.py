"""The HTML report of a measured record's comfort (``rideq comfort MEAS.csv --report``).

Shows what :func:`rideq.comfort.timeseries.evaluate_series` computed — nothing is
recomputed here: the indices per direction, N_MV per evaluation zone, the running
5-s weighted r.m.s. Cc(t) with the P95 of the block values, and the one-third-octave
band r.m.s. of each axis.
"""

from __future__ import annotations

import numpy as np

from .figures import _DIRECTION_WORD, _figure
from .html import escape, figure_data_uri, html_page, html_table

__all__ = ["comfort_figure", "comfort_report"]


def comfort_figure(result):
    """Cc(t) per direction with its P95 (top) and the one-third-octave band r.m.s.
    per direction (bottom) of a :class:`~rideq.comfort.timeseries.SeriesComfort`."""
    fig, (top, bottom) = _figure(2, 1, figsize=(8.4, 7.2))
    for k, d in enumerate(result.directions):
        word = _DIRECTION_WORD.get(d, d)
        if d in result.cc and len(result.cc[d]):
            top.plot(
                result.cc_time,
                result.cc[d],
                color=f"C{k}",
                lw=1.0,
                label=f"{word} ({result.weighting[d]})",
            )
        top.axhline(
            result.p95[d],
            color=f"C{k}",
            ls="--",
            lw=0.9,
            label=f"P95 of the 5-s blocks, {word}: {result.p95[d]:.3f} m/s²",
        )
        b = result.bands.get(d)
        if b is not None:
            ok = np.asarray(b.values) > 0
            bottom.loglog(
                np.asarray(b.exact)[ok],
                np.asarray(b.values)[ok],
                "o-",
                ms=3,
                color=f"C{k}",
                label=word,
            )
    top.set_xlabel("time [s] (end of the 5-s window)")
    top.set_ylabel("running weighted r.m.s. Cc(t) [m/s²]")
    top.grid(True, alpha=0.25)
    top.legend(fontsize=8)
    bottom.set_xlabel("one-third-octave band centre [Hz]")
    bottom.set_ylabel("band r.m.s. (unweighted) [m/s²]")
    bottom.grid(True, which="both", alpha=0.2)
    bottom.legend(fontsize=8)
    fig.tight_layout()
    return fig


def comfort_report(result, name: str, path=None) -> str:
    """The HTML page of a record's comfort; written to ``path`` if given. Returns it."""
    a = result.attrs
    rows = [
        [
            d,
            _DIRECTION_WORD.get(d, d),
            result.weighting[d],
            str(a.get(f"parameter_set_{d}", "")),
            result.rms[d],
            result.weighted_rms[d],
            result.p50[d],
            result.p95[d],
        ]
        for d in result.directions
    ]
    per_dir = html_table(
        [
            "axis",
            "direction",
            "weighting",
            "parameter set",
            "r.m.s. [m/s²]",
            "weighted r.m.s. [m/s²]",
            "P50 [m/s²]",
            "P95 [m/s²]",
        ],
        rows,
    )
    indices = []
    if result.n_mv is not None:
        label = result.n_mv_label
        for i, ((b0, b1), v) in enumerate(zip(result.zone_blocks, result.n_mv, strict=True)):
            t0, t1 = b0 * a["block_s"], b1 * a["block_s"]
            indices.append([f"{label}, zone {i + 1} ({t0:g}–{t1:g} s), P95 of 5-s r.m.s.", v])
        indices.append([f"{label}, stationary r.m.s.", result.n_mv_stationary])
    indices.append(["vibration total value a_v [m/s²] (ISO 2631-1, k = 1)", result.vibration_total])
    for k, v in result.wz.items():
        indices.append([f"Sperling Wz {k}", v])
    notes = ""
    if result.missing:
        notes += (
            f"<p class='warn'>Axes missing from the record: {escape(', '.join(result.missing))}"
            f" — counted as 0 in {escape(result.n_mv_label)} and a_v.</p>"
        )
    if result.n_mv is not None and not a.get("zones_complete", True):
        notes += "<p class='warn'>The record is shorter than one 5-min evaluation zone.</p>"
    fig = figure_data_uri(comfort_figure(result))
    html = html_page(
        f"rideq comfort: {name}",
        [
            ("Indices", notes + html_table(["index", "value"], indices, fmt="{:.3f}")),
            ("Per direction", per_dir),
            (
                "Figures",
                f"<figure><img alt='comfort' src='{fig}'><figcaption>Running 5-s weighted "
                "r.m.s. with the P95 of the block values (dashed), and the unweighted "
                "one-third-octave band r.m.s. of each axis.</figcaption></figure>",
            ),
        ],
        subtitle=(
            f"{result.duration_s:g} s at {result.fs:g} Hz; {result.edition}; "
            f"directions {', '.join(result.directions)}"
        ),
    )
    if path is not None:
        from .._fileio import write_text_atomic

        write_text_atomic(path, html)
    return html
