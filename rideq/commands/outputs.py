"""Output formats of the commands: the format follows the file's extension.

Every output option of every command names the formats it writes
(:data:`FORMATS`); :func:`check_formats` refuses any other extension in one line
(exit 2) before anything is computed, so a ``.csv`` name never receives a
netCDF file.  The writers (:func:`write_dataset`, :func:`write_frame`) go
through the output layer (:func:`rideq._fileio.atomic_write`): a temporary in
the target folder, renamed when the whole command has succeeded.

Formats
-------
``.nc``       netCDF-4, the whole Dataset (what ``rideq report`` reads back)
``.csv``      a tidy table (:func:`index_table`): one row per speed × location,
              columns ``speed_kmh``, ``location``, the location's position and
              every per-speed / per-location index (one column per direction)
``.parquet``  the same table as Apache Parquet, when ``pyarrow`` is installed
``.md``, ``.html``  the critical-velocity table (Markdown, HTML)
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from ..errors import InputError

__all__ = [
    "FORMATS",
    "check_formats",
    "output_format",
    "has_parquet",
    "index_table",
    "table_rows",
    "write_dataset",
    "write_frame",
]


def has_parquet() -> bool:
    """True if ``pyarrow`` (the Parquet engine of pandas) can be imported."""
    return importlib.util.find_spec("pyarrow") is not None


#: extension → what is written there
NAMES = {
    ".nc": "netCDF",
    ".csv": "CSV table",
    ".parquet": "Parquet table",
    ".md": "Markdown table",
    ".markdown": "Markdown table",
    ".html": "HTML",
    ".htm": "HTML",
    ".json": "JSON",
}
_DATASET = (".nc", ".csv", ".parquet")
_TABLE = (".csv", ".parquet", ".md", ".markdown", ".html", ".htm")
_HTML = (".html", ".htm")

#: (command, argparse destination) → the extensions that output option writes.
FORMATS: dict[tuple[str, str], tuple[str, ...]] = {
    ("sweep", "out"): _DATASET,
    ("sweep", "report"): _HTML,
    ("report", "out"): _HTML,
    ("critical-speeds", "out"): _TABLE,
    ("critical-speeds", "scan_out"): (".csv", ".parquet"),
    ("comfort", "out"): _DATASET,
    ("comfort", "report"): _HTML,
    ("compare", "out"): (".csv", ".parquet"),
    ("compare", "report"): _HTML,
    ("calibrate", "report"): _HTML,
    ("calibrate", "json"): (".json",),
}


def output_format(path, allowed: tuple[str, ...], option: str = "--out") -> str:
    """The extension of ``path`` (lower case) if it is one of ``allowed``.

    Raises
    ------
    InputError
        Another extension, or ``.parquet`` without pyarrow (one line naming the
        option, the file and the formats that are possible here).
    """
    ext = Path(str(path)).suffix.lower()
    usable = [e for e in allowed if e != ".parquet" or has_parquet()]
    if ext == ".parquet" and ext in allowed and not has_parquet():
        others = ", ".join(usable)
        raise InputError(
            f"{option} {path}: .parquet needs the pyarrow package, which is not installed; "
            f"use {others} or install pyarrow"
        )
    if ext not in allowed:
        kinds = ", ".join(f"{e} ({NAMES.get(e, e)})" for e in usable)
        raise InputError(
            f"{option} {path}: cannot write {ext or 'a file without extension'} "
            f"here; the format follows the extension: {kinds}"
        )
    return ext


def check_formats(args) -> None:
    """Refuse every output of the parsed command whose extension it cannot write."""
    for (command, dest), allowed in FORMATS.items():
        value = getattr(args, dest, None) if args.command == command else None
        if value:
            output_format(value, allowed, "--" + dest.replace("_", "-"))


def _column_unit(units: str) -> str:
    """A column-name suffix for a CF unit string (``"m s-2"`` → ``"_m_s2"``, ``"Hz"`` →
    ``"_hz"``), in the style of the measurement columns (``az_m_s2``, ``frequency_hz``)."""
    text = str(units or "").strip()
    if text in ("", "1", "-"):
        return ""
    return "_" + text.replace(" ", "_").replace("-", "").replace("/", "_").lower()


def table_rows(ds) -> tuple[str, ...]:
    """The dimensions a Dataset's table has one row per: ``(speed, location)`` for a
    sweep, ``(zone,)`` for the comfort of a record (one row per N_MV zone), else none."""
    if "speed" in ds.dims:
        return tuple(d for d in ("speed", "location") if d in ds.dims)
    return ("zone",) if "zone" in ds.dims else ()


def _suffixed(name: str, units) -> str:
    unit = _column_unit(units)
    return name if not unit or name.lower().endswith(unit) else name + unit


def index_table(ds, rows: tuple[str, ...] | None = None):
    """The tidy table of a Dataset's indices: one row per speed × location (a sweep).

    Columns: ``speed_kmh``, ``location``, ``location_x_m`` (and ``_y_m``, ``_z_m``
    where the sweep stores them), then every variable whose dimensions are among
    the rows' and ``direction`` — for a sweep the per-speed flags (``stable``,
    ``accurate``, …) repeated on each location, the r.m.s. and weighted r.m.s.
    accelerations, Sperling Wz and N_MV — one column per direction, named
    ``NAME_DIRECTION`` and suffixed with the unit (``rms_z_m_s2``; none for
    dimensionless indices).  Spectra (frequency, band) and series (blocks) are left
    out: they are in the netCDF file.  Values are the Dataset's, unrounded (written so
    that they read back exactly), but for ``speed_kmh``, rounded to 1e-9 km/h
    (``3.6 × 33.33… m/s`` is ``120.00000000000001``).

    Parameters
    ----------
    ds : the Dataset
    rows : the dimensions of one row (default :func:`table_rows`: a comfort Dataset of
        ``rideq comfort`` gets one row per N_MV zone, ``zone_start_s`` first)

    Returns
    -------
    pandas.DataFrame
    """
    import numpy as np
    import pandas as pd

    rows = table_rows(ds) if rows is None else tuple(rows)
    shape = tuple(ds.sizes[d] for d in rows)
    grid = np.indices(shape).reshape(len(rows), -1) if rows else np.zeros((0, 1), int)
    n = grid.shape[1]

    def on_rows(var) -> np.ndarray:
        """``var`` (dims among the rows') repeated onto the row grid."""
        dims = [d for d in rows if d in var.dims]
        values = np.asarray(var.transpose(*dims).values)
        if not dims:
            return np.repeat(values.reshape(1), n)
        return values[tuple(grid[rows.index(d)] for d in dims)]

    cols: dict[str, np.ndarray] = {}
    for d in rows:  # what identifies a row
        if d == "speed":  # km/h = 3.6 m/s leaves 120.00000000000001: as the user gave it
            cols["speed_kmh"] = np.round(on_rows(ds.speed_kmh).astype(float), 9)
            continue
        if d in ds.coords:
            cols[d] = on_rows(ds[d]).astype(str).astype(object)
        for name, coord in ds.coords.items():
            if coord.dims == (d,) and name != d:
                cols[_suffixed(name, coord.attrs.get("units", ""))] = on_rows(coord)
    allowed = set(rows) | {"direction"}
    for name, var in ds.data_vars.items():
        if not set(var.dims) <= allowed:  # spectra, bands, blocks: the netCDF file has them
            continue
        if "direction" in var.dims:
            for d in (str(x) for x in ds.direction.values):
                cols[_suffixed(f"{name}_{d}", var.attrs.get("units", ""))] = on_rows(
                    var.sel(direction=d)
                )
        else:
            cols[_suffixed(name, var.attrs.get("units", ""))] = on_rows(var)
    return pd.DataFrame(cols)


def write_frame(
    df, path, option: str = "--out", allowed=_TABLE, title: str | None = None, float_format=None
):
    """Write a table by its extension (CSV, Parquet, Markdown, HTML), atomically.

    ``float_format`` (e.g. ``"%.6g"``) rounds the CSV; None writes every float so
    that it reads back exactly."""
    from .._fileio import atomic_write

    ext = output_format(path, allowed, option)
    if ext == ".parquet":
        return atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False))
    if ext == ".csv":
        return atomic_write(
            path, lambda tmp: df.to_csv(tmp, index=False, float_format=float_format)
        )
    from ..analysis.critical import write_table  # Markdown and HTML

    return write_table(df, path, title)


def write_dataset(ds, path, option: str = "--out") -> Path:
    """Write a sweep Dataset by extension: ``.nc`` whole, ``.csv`` / ``.parquet`` its
    :func:`index_table`; atomically (no partial file, committed with the command)."""
    from .._fileio import atomic_write

    ext = output_format(path, _DATASET, option)
    if ext == ".nc":
        return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, format="NETCDF4"))
    return write_frame(index_table(ds), path, option, allowed=_DATASET)
