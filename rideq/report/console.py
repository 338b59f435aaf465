"""What a sweep prints on the terminal, and the labels shared with the HTML report.

:func:`n_mv_label` names the comfort index by the axes it was computed from
(EN 12299:2009 defines N_MV = 6·√[(a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²]
from the x, y and z floor accelerations; a vertical model has z only, so its
"N_MV" is a partial index and says so).  :func:`sweep_table_text` formats the per-speed table
``rideq sweep`` prints: one wide table when it fits ``width`` characters, else
one block per location; when the vehicle declares a documented modelling choice
(two readings of a source), one stability column per reading.
"""

from __future__ import annotations

import math

import xarray as xr

from ..comfort.labels import n_mv_axes, n_mv_label

__all__ = ["n_mv_axes", "n_mv_label", "sweep_table_text"]


def _num(value: float, spec: str) -> str:
    return spec.format(value) if math.isfinite(value) else "nan"


def _sweep_readings(ds: xr.Dataset) -> list[dict]:
    """:func:`rideq.analysis.stability.hunting_readings` of the vehicle stored in the
    sweep (memoised scans); empty if none is stored or it cannot be rebuilt."""
    from .._stored import stored_vehicle
    from ..analysis.stability import hunting_readings

    try:
        vehicle = stored_vehicle(ds.attrs)
    except Exception:  # noqa: BLE001  (the table is printed even if the definition is not)
        return []
    return [] if vehicle is None else hunting_readings(vehicle)


def _reading_columns(ds: xr.Dataset, readings) -> tuple[list[tuple[str, list]], list[str]]:
    """(header, per-speed True/False/None) of every reading other than the file's, and
    the footnote lines naming them (empty without a documented choice)."""
    from ..analysis.stability import stable_at
    from .stability import short_reading

    choice = [r for r in readings if r["parameter"]]
    if not choice:
        return [], []
    names = [r["reading"] for r in choice]
    kmh = ds.speed_kmh.values
    cols = []
    notes = []
    for r in choice:
        short = short_reading(r["reading"], names)
        if r["used"]:
            notes.append(
                f"column stable: the sweep's own check, with {r['parameter']} = {r['reading']} "
                "(the file's reading)"
            )
            continue
        cols.append((short, stable_at(r, kmh)))
        crit = float(r["speed_kmh"])
        tail = (
            f"linear hunting from {crit:.1f} km/h ({r['frequency_hz']:.2f} Hz, {r['label']})"
            if math.isfinite(crit)
            else f"no linear instability in {r['scan_kmh'][0]:.0f}-{r['scan_kmh'][1]:.0f} km/h"
        )
        notes.append(
            f"column {short}: stable or not with {r['parameter']} = {r['reading']}; "
            "its hunting scan: " + tail
        )
    return cols, notes


def sweep_table_text(ds: xr.Dataset, width: int = 100, flags=(), readings=None) -> str:
    """The per-speed r.m.s., Sperling Wz and N_MV table of a sweep as text.

    Parameters
    ----------
    ds : sweep Dataset
    width : widest line wanted [characters]; a table wider than that is split
        into one block per location
    flags : sequence of :class:`rideq.analysis.stability.Flag`; their one-letter
        marks are shown in a ``flags`` column on the rows they concern
    readings : :func:`rideq.analysis.stability.hunting_readings` of the sweep's
        vehicle (default: of the vehicle stored in ``ds``, memoised scans); with a
        documented modelling choice, the ``stable`` column (the sweep's own check,
        the file's reading) is followed by one column per other reading (True
        below its linear hunting speed, :func:`~rideq.analysis.stability.stable_at`)
        and a footnote naming the readings

    Returns
    -------
    str
        Lines without a trailing newline.  Column headers name the location,
        direction and quantity; the N_MV column is labelled with its axes
        (:func:`n_mv_label`).
    """
    locs = [str(x) for x in ds.location.values]
    dirs = [str(x) for x in ds.direction.values]
    comfort = "wz" in ds and "n_mv" in ds
    nlabel = n_mv_label(ds) if comfort else ""
    kmh = ds.speed_kmh.values
    stable = ds.stable.values.astype(bool)
    extra, notes = _reading_columns(ds, _sweep_readings(ds) if readings is None else readings)

    def columns(sub_locs, prefix: bool):
        cols, getters = [], []
        for loc in sub_locs:
            a = locs.index(loc)
            p = f"{loc} " if prefix else ""
            for b, d in enumerate(dirs):
                cols.append(f"{p}{d} rms")
                getters.append(lambda i, a=a, b=b: _num(float(ds.rms.values[i, a, b]), "{:.4f}"))
                if comfort:
                    cols.append(f"{p}{d} Wz")
                    getters.append(lambda i, a=a, b=b: _num(float(ds.wz.values[i, a, b]), "{:.2f}"))
            if comfort:
                cols.append(f"{p}{nlabel}")
                getters.append(lambda i, a=a: _num(float(ds.n_mv.values[i, a]), "{:.2f}"))
        return cols, getters

    def block(cols, getters) -> list[str]:
        w = [max(8, len(c)) for c in cols]
        lines = [
            f"{'km/h':>7} "
            + " ".join(f"{c:>{n}}" for c, n in zip(cols, w, strict=True))
            + "  stable"
            + "".join(f"  {h:<6}" for h, _ in extra)
            + ("  flags" if flags else "")
        ]
        for i, v in enumerate(kmh):
            cells = " ".join(f"{g(i):>{n}}" for g, n in zip(getters, w, strict=True))
            other = "".join(
                f"  {'n/a' if st[i] is None else str(st[i]):<{max(6, len(h))}}" for h, st in extra
            )
            marks = "".join(fl.mark for fl in flags if fl.rows[i])
            lines.append(f"{v:7.1f} {cells}  {bool(stable[i])!s:<6}{other}  {marks}".rstrip())
        return lines

    cols, getters = columns(locs, prefix=True)
    wide = block(cols, getters)
    if max(len(s) for s in wide) <= width or len(locs) == 1:
        return "\n".join(wide + notes)
    out: list[str] = []
    for loc in locs:
        out.append(f"location {loc}:")
        out.extend(block(*columns([loc], prefix=False)))
    return "\n".join(out + notes)
