"""Compare two speed sweeps: a design change, a before/after, two tracks.

:func:`compare_sweeps` puts the comfort indices of two sweeps (:func:`rideq.sweep`
Datasets, in memory or read back from netCDF) side by side on their common speeds,
locations and directions, as one tidy table: a row per (index, speed, location,
direction) with both values, the change B − A and the relative change.  An index
that is not certified at a speed in either sweep (unstable, failed accuracy check, not
excited) is NaN there and marked, never compared as a number.

Both sweeps must share at least one speed and one location; indices computed under
different comfort standards or editions are refused (the numbers would not mean the
same).  Differences of frequency grid are allowed and stated in ``attrs["notes"]``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import InputError

__all__ = ["COMPARED", "compare_sweeps", "largest_changes"]

#: Indices compared, with their unit and long name: per direction (``wz``,
#: ``weighted_rms``, ``rms``) or per location (``n_mv``, direction ``"all"``).
COMPARED = {
    "wz": ("1", "Sperling ride index Wz"),
    "weighted_rms": ("m s-2", "frequency-weighted r.m.s. acceleration (EN 12299)"),
    "rms": ("m s-2", "unweighted r.m.s. acceleration"),
    "n_mv": ("1", "EN 12299 mean comfort N_MV (standard method)"),
}

#: Speeds [km/h] closer than this are the same speed in both sweeps.
SPEED_TOL_KMH = 1e-6

#: Columns of the table, in order.
COLUMNS = (
    "index",
    "speed_kmh",
    "location",
    "direction",
    "a",
    "b",
    "change",
    "relative_change",
    "certified",
)


def _valid(ds: xr.Dataset) -> np.ndarray:
    """Speeds whose indices are certified numbers: stable, accurate and excited."""
    ok = np.ones(ds.sizes["speed"], dtype=bool)
    for flag in ("stable", "accurate", "excited"):
        if flag in ds:
            ok &= np.asarray(ds[flag].values, dtype=bool)
    return ok


def _common_speeds(a: xr.Dataset, b: xr.Dataset, names) -> tuple[np.ndarray, np.ndarray]:
    """Indices (into a, into b) of the speeds both sweeps computed."""
    va, vb = np.asarray(a.speed_kmh.values, float), np.asarray(b.speed_kmh.values, float)
    d = np.abs(va[:, None] - vb[None, :])
    ia, ib = np.nonzero(d <= SPEED_TOL_KMH)
    if ia.size == 0:
        raise InputError(
            f"{names[0]} ({va.min():g}-{va.max():g} km/h) and {names[1]} "
            f"({vb.min():g}-{vb.max():g} km/h) have no speed in common: nothing to compare"
        )
    return ia, ib


def _common(a: xr.Dataset, b: xr.Dataset, dim: str, names) -> list[str]:
    have_a = [str(x) for x in a[dim].values] if dim in a.dims else []
    have_b = {str(x) for x in b[dim].values} if dim in b.dims else set()
    both = [x for x in have_a if x in have_b]
    if not both:
        raise InputError(
            f"{names[0]} ({dim}s {have_a}) and {names[1]} ({dim}s {sorted(have_b)}) "
            f"have no {dim} in common: nothing to compare"
        )
    return both


def _notes(a: xr.Dataset, b: xr.Dataset, names) -> list[str]:
    sa, sb = a.attrs.get("comfort_standard", ""), b.attrs.get("comfort_standard", "")
    if sa != sb:
        raise InputError(
            f"{names[0]} was evaluated to {sa or 'an unnamed standard'} and {names[1]} to "
            f"{sb or 'an unnamed standard'}: their comfort indices do not compare"
        )
    notes = []
    fa, fb = a.frequency.values, b.frequency.values
    if fa.shape != fb.shape or not np.allclose(fa, fb, rtol=0, atol=1e-12):
        notes.append(
            f"frequency grids differ ({fa[0]:g}-{fa[-1]:g} Hz, {fa.size} lines vs "
            f"{fb[0]:g}-{fb[-1]:g} Hz, {fb.size} lines): indices integrate over each "
            "sweep's own grid"
        )
    for key in ("vehicle", "track"):
        if a.attrs.get(key) != b.attrs.get(key):
            notes.append(f"{key}: {a.attrs.get(key)} vs {b.attrs.get(key)}")
    return notes


def compare_sweeps(a: xr.Dataset, b: xr.Dataset, names: Sequence[str] = ("A", "B")) -> pd.DataFrame:
    """The comfort indices of sweeps ``a`` and ``b`` side by side (:data:`COLUMNS`).

    Parameters
    ----------
    a, b : sweep Datasets (``rideq.sweep`` or ``rideq report``'s netCDF input)
    names : what to call them in messages and ``attrs`` (file names on the CLI)

    Returns
    -------
    DataFrame with one row per (index, speed, location, direction): ``a``, ``b`` (the
    index values), ``change`` = b − a, ``relative_change`` = (b − a)/a [-] and
    ``certified`` (both values certified: stable, accurate and excited at that speed).
    ``attrs`` holds ``names``, ``units``, ``long_names`` and ``notes``.

    Raises
    ------
    InputError : no common speed, location or direction, or different comfort standards.
    """
    names = tuple(str(n) for n in names)
    notes = _notes(a, b, names)
    ia, ib = _common_speeds(a, b, names)
    locs = _common(a, b, "location", names)
    dirs = _common(a, b, "direction", names)
    ok = _valid(a)[ia] & _valid(b)[ib]
    kmh = np.asarray(a.speed_kmh.values, float)[ia]
    frames = []
    for index in COMPARED:
        if index not in a or index not in b:
            continue
        per_dir = "direction" in a[index].dims
        for loc in locs:
            for d in dirs if per_dir else ["all"]:
                sel = {"location": loc} | ({"direction": d} if per_dir else {})
                va = np.asarray(a[index].sel(sel).values, float)[ia]
                vb = np.asarray(b[index].sel(sel).values, float)[ib]
                va, vb = np.where(ok, va, np.nan), np.where(ok, vb, np.nan)
                with np.errstate(invalid="ignore", divide="ignore"):
                    rel = np.where(va != 0, (vb - va) / va, np.nan)
                frames.append(
                    pd.DataFrame(
                        {
                            "index": index,
                            "speed_kmh": kmh,
                            "location": loc,
                            "direction": d,
                            "a": va,
                            "b": vb,
                            "change": vb - va,
                            "relative_change": rel,
                            "certified": ok,
                        }
                    )
                )
    if not frames:
        raise InputError(f"{names[0]} and {names[1]} share no comfort index to compare")
    df = pd.concat(frames, ignore_index=True)[list(COLUMNS)]
    df.attrs.update(
        names=names,
        units={k: v[0] for k, v in COMPARED.items()},
        long_names={k: v[1] for k, v in COMPARED.items()},
        notes=notes,
    )
    return df


def largest_changes(table: pd.DataFrame) -> pd.DataFrame:
    """Per (index, location, direction): the worst value of each sweep over the common
    certified speeds (the maximum: every compared index grows with discomfort), its
    change, and the speed of the largest |change|."""
    rows = []
    certified = table[table.certified]
    for (index, loc, d), g in certified.groupby(["index", "location", "direction"], sort=False):
        if g.empty:
            continue
        k = int(np.nanargmax(np.abs(g.change.values)))
        a_max, b_max = float(np.nanmax(g.a)), float(np.nanmax(g.b))
        rows.append(
            {
                "index": index,
                "location": loc,
                "direction": d,
                "a_max": a_max,
                "b_max": b_max,
                "change_of_max": b_max - a_max,
                "relative_change_of_max": (b_max - a_max) / a_max if a_max else np.nan,
                "largest_change": float(g.change.values[k]),
                "at_speed_kmh": float(g.speed_kmh.values[k]),
            }
        )
    out = pd.DataFrame(rows)
    out.attrs.update(table.attrs)
    return out
