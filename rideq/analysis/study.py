"""Parameter studies: vehicle parameters × speed as extra Dataset dimensions.

:func:`parameter_study` evaluates :func:`rideq.sweep` for many variants of one
vehicle — each variant is ``vehicle.with_changes(**row)`` — and stacks the
results along new dimensions:

* a **grid** (``parameters={"cp": [...], "cs": [...]}``): every combination,
  each parameter its own dimension, e.g. ``wz (cp, cs, speed, location,
  direction)``;
* a **table of variants** (a :class:`pandas.DataFrame` or a list of dicts, one
  row per variant): one ``variant`` dimension with the parameter values as
  coordinates along it, for 10⁴–10⁵ variants (Monte-Carlo, Latin hypercube,
  fleet data).

By default only the variables of the sweep Dataset without a ``frequency``
dimension are kept (``rms``, ``stable``, the comfort indices, …); PSDs are kept
on request.  Variants are evaluated in chunks: in this process (no extra
dependency), or as tasks on a :mod:`dask.distributed` cluster (extra
``rideq[dask]``), with the same numbers either way.  With ``store=`` the chunks
are written to a netCDF file or a zarr store as they arrive instead of being
held in memory; :func:`open_study` reopens such a store.

See ``docs/scale.md`` for the cluster set-up, the store layout and measured
throughput.
"""

from __future__ import annotations

import math
import os
import shutil
import time
import uuid
import warnings
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from .. import __version__
from .._cluster import resolve_client
from .._progress import report
from .._validate import default_speeds_kmh, frequency_grid, real_array, speeds
from ..errors import InputError
from ..schema import STUDY, index_speed_kmh
from ..schema import attrs as schema_attrs
from ..speedsweep import sweep
from ..track import TrackSpectrum, load_track
from ..vehicles import Vehicle, load_vehicle

__all__ = ["parameter_study", "open_study", "VARIANT_DIM"]

#: Name of the dimension of a table of variants (and of every study on disk).
VARIANT_DIM = "variant"

#: Largest automatic chunk (variants per task / per write).
_MAX_AUTO_CHUNK = 64
#: Target size of one storage chunk along the variant dimension. [bytes]
_STORAGE_CHUNK_BYTES = 8 * 2**20
#: The sweep dimension that distinguishes "scalar" variables from spectra.
_FREQUENCY_DIM = "frequency"
#: The sweep's per-call warning about unstable speeds (summarised once per study).
_UNSTABLE_WARNING = r".*linearly unstable"


# ---------------------------------------------------------------------------------------------
# the study design: parameters → rows
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Design:
    """Variants of a study, flattened in C order for a grid.

    ``rows[i]`` is the ``with_changes`` keyword set of variant i; ``values[name]``
    the flat array of that parameter over the variants; ``levels`` the axis
    values of a grid (None for a table of variants).
    """

    names: tuple[str, ...]
    rows: list[dict[str, float | int]]
    values: dict[str, np.ndarray]
    levels: dict[str, np.ndarray] | None

    @property
    def size(self) -> int:
        return len(self.rows)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.levels.values()) if self.levels else (self.size,)


def _numeric_column(name: str, raw: Any, what: str) -> np.ndarray:
    """Validate the values of one parameter: 1-D, non-empty, real numbers (no booleans,
    strings or complex values: :func:`rideq._validate.real_array`), finite."""
    arr = real_array(raw, f"parameter {name!r}")
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise InputError(
            f"parameter {name!r}: {what} must be a flat list of numbers (one value per "
            f"{'grid point' if what == 'grid values' else 'variant'}), got shape {arr.shape}"
        )
    if arr.size == 0:
        raise InputError(f"parameter {name!r}: empty list of values")
    return arr


def _design(parameters: Any, vehicle: Vehicle) -> _Design:
    """Turn the ``parameters`` argument into the flat list of variants (validated)."""
    known = vehicle.family.params
    if isinstance(parameters, pd.DataFrame):
        names = tuple(str(c) for c in parameters.columns)
        columns = {str(c): parameters[c].to_numpy() for c in parameters.columns}
        n = len(parameters)
        grid = False
    elif isinstance(parameters, Mapping):
        names = tuple(str(k) for k in parameters)
        columns = dict(zip(names, parameters.values(), strict=True))
        grid = True
    elif isinstance(parameters, Sequence) and not isinstance(parameters, str | bytes):
        rows_in = list(parameters)
        if rows_in and not all(isinstance(r, Mapping) for r in rows_in):
            raise InputError(
                "a list of variants must hold one dict of parameter values per variant"
            )
        names = tuple(str(k) for k in rows_in[0]) if rows_in else ()
        for i, r in enumerate(rows_in):
            if set(map(str, r)) != set(names):
                raise InputError(
                    f"variant {i} sets {sorted(map(str, r))} but variant 0 sets {sorted(names)}: "
                    "every variant must set the same parameters"
                )
        columns = {k: [r[k] for r in rows_in] for k in names}
        n = len(rows_in)
        grid = False
    else:
        raise InputError(
            "parameters must be a dict name -> values (a grid), a pandas DataFrame or a list "
            f"of dicts (a table of variants), got {type(parameters).__name__}"
        )
    if not names:
        raise InputError("no parameters to vary (give at least one parameter and its values)")
    unknown = [k for k in names if k not in known]
    if unknown:
        raise InputError(
            f"unknown parameter{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} "
            f"for vehicle {vehicle.name!r} (family {vehicle.family.name!r}); "
            f"parameters: {sorted(known)}"
        )
    if not grid and n == 0:
        raise InputError("empty table of variants (give at least one variant)")
    what = "grid values" if grid else "values"
    values = {k: _numeric_column(k, columns[k], what) for k in names}
    if grid:
        for k, v in values.items():
            if np.unique(v).size != v.size:
                raise InputError(f"parameter {k!r}: repeated grid values {v.tolist()}")
        levels = values
        mesh = np.meshgrid(*levels.values(), indexing="ij")
        values = {k: m.ravel() for k, m in zip(names, mesh, strict=True)}
        n = int(np.prod([v.size for v in levels.values()]))
    else:
        levels = None
    rows = [{k: values[k][i].item() for k in names} for i in range(n)]
    return _Design(names=names, rows=rows, values=values, levels=levels)


def _setting(row: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in row.items())


def _check_variants(vehicle: Vehicle, design: _Design, locations: Any) -> bool:
    """Build every variant (and its output points) once: bad values fail before any work.

    Returns whether the output points move between variants (a study of ``lb``
    moves the points over the bogie pivots), i.e. whether the location
    coordinates need the variant dimension.
    """
    points = None
    moving = False
    for i, row in enumerate(design.rows):
        try:
            here = vehicle.with_changes(**row).resolve_locations(locations)
        except InputError as exc:
            raise InputError(f"variant {i} ({_setting(row)}): {exc}") from None
        points = here if points is None else points
        moving = moving or here != points
    return moving


# ---------------------------------------------------------------------------------------------
# the chunk kernel (runs in this process or on a dask worker)
# ---------------------------------------------------------------------------------------------
def _track_state(track: TrackSpectrum) -> Any:
    """A picklable form of a track spectrum (its components live in a mappingproxy)."""
    state = dict(vars(track))
    if isinstance(state.get("_components"), MappingProxyType):
        state["_components"] = dict(state["_components"])
        return ("state", type(track), state)
    return ("object", track)


def _track_from_state(packed: Any) -> TrackSpectrum:
    if packed[0] == "object":
        return packed[1]
    _, cls, state = packed
    track = object.__new__(cls)
    track.__dict__.update(state)
    track._components = MappingProxyType(dict(state["_components"]))
    return track


@dataclass(frozen=True)
class _Plan:
    """Everything a chunk needs besides its rows; shipped once to each worker."""

    vehicle: Vehicle
    track: TrackSpectrum
    speed_kmh: np.ndarray
    frequency: np.ndarray | None
    locations: Any
    names: tuple[str, ...]
    parameters: tuple[str, ...]
    per_variant: tuple[str, ...] = ()

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["track"] = _track_state(self.track)
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        state["track"] = _track_from_state(state["track"])
        for k, v in state.items():
            object.__setattr__(self, k, v)


def _run_chunk(plan: _Plan, start: int, rows: list[dict]) -> xr.Dataset:
    """Sweep the variants ``rows`` (numbered from ``start``) and stack the kept variables.

    Returns a Dataset with a leading ``variant`` dimension (coordinate ``variant`` =
    start, start + 1, …, and one coordinate per varied parameter); the other
    coordinates are those of the sweep.
    """
    stacked = (*plan.names, *plan.per_variant)
    stacks: dict[str, list[np.ndarray]] = {k: [] for k in stacked}
    first: xr.Dataset | None = None
    for i, row in enumerate(rows, start=start):
        try:
            with warnings.catch_warnings():
                # one summary for the whole study instead of one warning per variant
                warnings.filterwarnings("ignore", _UNSTABLE_WARNING, RuntimeWarning)
                ds = sweep(
                    plan.vehicle.with_changes(**row),
                    plan.track,
                    plan.speed_kmh,
                    plan.frequency,
                    locations=plan.locations,
                )
            report(i - start + 1, len(rows))  # terminal progress when the CLI opened a task
        except InputError as exc:
            raise InputError(f"variant {i} ({_setting(row)}): {exc}") from None
        except Exception as exc:
            exc.add_note(f"rideq parameter study: while evaluating variant {i} ({_setting(row)})")
            raise
        if first is None:
            first = ds
        else:
            for c in first.coords:
                if c not in plan.per_variant and not np.array_equal(ds[c], first[c]):
                    raise RuntimeError(
                        f"sweep coordinate {c!r} differs between variants {start} and {i}"
                    )
        for k in stacked:
            stacks[k].append(ds[k].transpose(*first[k].dims).values)
    assert first is not None
    n = len(rows)

    def stack(k: str) -> tuple:
        return ((VARIANT_DIM, *first[k].dims), np.stack(stacks[k]), dict(first[k].attrs))

    data_vars = {k: stack(k) for k in plan.names}
    coords: dict[str, Any] = {
        c: stack(c) if c in plan.per_variant else first.coords[c].variable for c in first.coords
    }
    coords[VARIANT_DIM] = (
        VARIANT_DIM,
        np.arange(start, start + n, dtype=np.int64),
        schema_attrs(VARIANT_DIM, STUDY),
    )
    spec = plan.vehicle.family.params
    for k in plan.parameters:
        coords[k] = (
            VARIANT_DIM,
            np.array([row[k] for row in rows]),
            {"units": spec[k].unit, "long_name": spec[k].description},
        )
    return xr.Dataset(data_vars, coords=coords)


# ---------------------------------------------------------------------------------------------
# sinks: where the chunks go (memory, netCDF, zarr), always in variant order
# ---------------------------------------------------------------------------------------------
def _storage_chunk(chunk: xr.Dataset, name: str, chunk_size: int) -> tuple[int, ...]:
    """Storage chunk shape of a variant-dim variable: whole variants, ≤ ~8 MiB."""
    var = chunk[name].variable
    per_variant = max(1, var.dtype.itemsize * math.prod(var.shape[1:]))
    along = int(np.clip(_STORAGE_CHUNK_BYTES // per_variant, 1, chunk_size))
    return (along, *var.shape[1:])


class _MemorySink:
    """Preallocated arrays over all variants, filled chunk by chunk."""

    def __init__(self, n: int, attrs: dict) -> None:
        self.n, self.attrs = n, attrs
        self.template: xr.Dataset | None = None
        self.arrays: dict[str, np.ndarray] = {}

    def write(self, chunk: xr.Dataset) -> None:
        sl = slice(int(chunk[VARIANT_DIM][0]), int(chunk[VARIANT_DIM][-1]) + 1)
        if self.template is None:
            self.template = chunk.isel({VARIANT_DIM: slice(0, 0)})
            for k, var in chunk.variables.items():
                if VARIANT_DIM in var.dims:
                    self.arrays[k] = np.empty((self.n, *var.shape[1:]), dtype=var.dtype)
        for k, arr in self.arrays.items():
            arr[sl] = chunk[k].values

    def finish(self) -> xr.Dataset:
        t = self.template
        assert t is not None

        def full(k: str) -> xr.Variable:
            var = t.variables[k]
            if k not in self.arrays:
                return var
            return xr.Variable(var.dims, self.arrays[k], dict(var.attrs))

        return xr.Dataset(
            {k: full(k) for k in t.data_vars},
            coords={k: full(k) for k in t.coords},
            attrs=dict(self.attrs),
        )

    def abort(self) -> None:
        self.arrays.clear()


class _FileSink(ABC):
    """Chunks appended to a temporary store, renamed to ``path`` when complete."""

    def __init__(self, path: Path, attrs: dict, chunk_size: int) -> None:
        self.path, self.attrs, self.chunk_size = path, attrs, chunk_size
        self.tmp = _sibling(path, "partial")
        self.written = 0
        self.handle: Any = None  # an open file the subclass appends through

    def write(self, chunk: xr.Dataset) -> None:
        chunk = chunk.assign_attrs(self.attrs)
        try:
            if self.written == 0:
                self._create(chunk)
            else:
                self._append(chunk)
        except OSError as exc:  # named as the user's store, not its temporary name
            raise OSError(
                exc.errno, f"writing {self.path}: {exc.strerror}", str(self.path)
            ) from exc
        self.written += chunk.sizes[VARIANT_DIM]

    def _encoding(self, chunk: xr.Dataset, key: str) -> dict:
        return {
            k: {key: _storage_chunk(chunk, k, self.chunk_size)}
            for k, v in chunk.variables.items()
            if VARIANT_DIM in v.dims
        }

    def finish(self) -> xr.Dataset:
        self._close()
        _replace(self.tmp, self.path)
        return open_study(self.path)

    def abort(self) -> None:
        try:
            self._close()
        finally:
            _remove(self.tmp)

    @abstractmethod
    def _create(self, chunk: xr.Dataset) -> None:
        """Create the temporary store from the first chunk (layout, attributes, data)."""

    @abstractmethod
    def _append(self, chunk: xr.Dataset) -> None:
        """Append the next chunk along ``variant``."""

    def _close(self) -> None:
        """Release the open handle (if any) before the store is renamed or removed."""
        if self.handle is not None:
            self.handle.close()
            self.handle = None


class _NetCDFSink(_FileSink):
    """netCDF-4 file with an unlimited ``variant`` dimension, appended with netCDF4."""

    def _create(self, chunk: xr.Dataset) -> None:
        chunk.to_netcdf(
            self.tmp,
            engine="netcdf4",
            format="NETCDF4",
            unlimited_dims=[VARIANT_DIM],
            encoding=self._encoding(chunk, "chunksizes"),
        )

    def _append(self, chunk: xr.Dataset) -> None:
        import netCDF4

        if self.handle is None:
            self.handle = netCDF4.Dataset(self.tmp, mode="a")
            self.handle.set_auto_maskandscale(False)
        n0, n1 = self.written, self.written + chunk.sizes[VARIANT_DIM]
        for k, var in chunk.variables.items():
            if VARIANT_DIM not in var.dims:
                continue
            # the same CF encoding xarray applied to the first chunk (bool → int8, …)
            encoded = xr.conventions.encode_cf_variable(var, name=k)
            self.handle.variables[k][n0:n1, ...] = np.asarray(encoded.values)


class _ZarrSink(_FileSink):
    """zarr store, appended along ``variant`` with ``to_zarr(append_dim=...)``."""

    def _create(self, chunk: xr.Dataset) -> None:
        # fixed-width numpy strings have no zarr v3 data type: store them as str objects
        text = {k: c.astype(object) for k, c in chunk.coords.items() if c.dtype.kind == "U"}
        chunk.assign_coords(text).to_zarr(
            self.tmp, mode="w-", encoding=self._encoding(chunk, "chunks"), consolidated=False
        )

    def _append(self, chunk: xr.Dataset) -> None:
        fixed = [k for k, v in chunk.variables.items() if VARIANT_DIM not in v.dims]
        chunk.drop_vars(fixed).to_zarr(self.tmp, append_dim=VARIANT_DIM, consolidated=False)


class _UnstableTally:
    """Passes chunks on to a sink and counts the variants unstable at some speed."""

    def __init__(self, sink: Any) -> None:
        self.sink, self.unstable = sink, 0

    def write(self, chunk: xr.Dataset) -> None:
        if "stable" in chunk.data_vars:
            stable = chunk["stable"].values.reshape(chunk.sizes[VARIANT_DIM], -1)
            self.unstable += int((~stable.astype(bool)).any(axis=1).sum())
        self.sink.write(chunk)


def _sibling(path: Path, what: str) -> Path:
    """A hidden temporary name beside ``path`` (``.NAME.what-XXXXXXXX``), the name cut
    so that the whole stays within 255 bytes, a file name's limit: a store name the
    system accepts never fails on its temporary's length."""
    tag = f".{what}-{uuid.uuid4().hex[:8]}"
    head = path.name.encode()[: 255 - 1 - len(tag)].decode(errors="ignore")
    return path.with_name(f".{head}{tag}")


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink()


def _replace(tmp: Path, final: Path) -> None:
    """Move the finished store into place (a directory store replaces an old one)."""
    if final.is_dir() and not final.is_symlink():
        old = _sibling(final, "old")
        os.replace(final, old)
        os.replace(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, final)


def _store_format(store: str | os.PathLike[str]) -> tuple[Path, str]:
    path = Path(store)
    suffix = path.suffix.lower()
    if not path.parent.is_dir():
        raise InputError(f"store {str(path)!r}: directory {str(path.parent)!r} does not exist")
    if suffix == ".nc":
        if path.is_dir():
            raise InputError(f"store {str(path)!r} is a directory, not a netCDF file")
        return path, "netcdf"
    if suffix == ".zarr":
        try:
            import zarr  # noqa: F401
        except ImportError:
            raise ImportError(
                f"writing {str(path)!r} needs the zarr package: pip install 'rideq[zarr]'"
            ) from None
        if path.exists() and not path.is_dir():
            raise InputError(f"store {str(path)!r} exists and is not a zarr directory")
        return path, "zarr"
    raise InputError(
        f"store {str(path)!r}: give a netCDF file name ending in .nc or a zarr store ending "
        "in .zarr"
    )


def _have_dask() -> bool:
    try:
        import dask.array  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------------------------------------
# layouts
# ---------------------------------------------------------------------------------------------
def _as_grid(ds: xr.Dataset, names: Sequence[str], shape: Sequence[int]) -> xr.Dataset:
    """Reshape the ``variant`` dimension of a grid study into one dimension per parameter."""
    shape = tuple(int(s) for s in shape)
    flat = {k: ds[k].values.reshape(shape) for k in names}
    coords: dict[str, Any] = {}
    for axis, k in enumerate(names):
        index = tuple(slice(None) if a == axis else 0 for a in range(len(shape)))
        coords[k] = (k, flat[k][index], dict(ds[k].attrs))

    def regrid(var: xr.Variable) -> xr.Variable:
        if VARIANT_DIM not in var.dims:
            return var
        var = var.transpose(VARIANT_DIM, ...)
        data = var.data.reshape(shape + var.shape[1:])
        return xr.Variable((*names, *var.dims[1:]), data, dict(var.attrs), dict(var.encoding))

    for k, c in ds.coords.items():
        if k not in coords and k != VARIANT_DIM:
            coords[k] = regrid(c.variable)
    return xr.Dataset(
        {k: regrid(v.variable) for k, v in ds.data_vars.items()},
        coords=coords,
        attrs=dict(ds.attrs),
    )


def open_study(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a parameter study written with ``parameter_study(..., store=path)``.

    Parameters
    ----------
    path : str or path-like
        The netCDF file (``.nc``) or zarr store (``.zarr``).

    Returns
    -------
    xarray.Dataset
        The study in its own layout: a grid study gets back one dimension per
        parameter, a table of variants keeps the ``variant`` dimension.  The
        variables are read lazily (dask arrays when dask is installed); for a
        grid study without dask the variables are loaded to restore the grid.

    Notes
    -----
    On disk every study is a table of variants (dimension ``variant``, the
    parameter values as coordinates along it), so that chunks can be appended
    as they are computed; the attributes ``study_layout``, ``study_parameters``
    and ``study_grid_shape`` tell how to restore a grid.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"study store not found: {str(p)!r}")
    engine = "zarr" if p.suffix.lower() == ".zarr" else "netcdf4"
    chunks = {} if _have_dask() else None
    extra = {"consolidated": False} if engine == "zarr" else {}
    ds = xr.open_dataset(p, engine=engine, chunks=chunks, **extra)
    for k in ds.coords:  # coordinates are small: read them now, the variables stay lazy
        ds[k].variable.load()
    if "study_grid_shape" in ds.attrs:  # a one-element array comes back as a scalar
        ds.attrs["study_grid_shape"] = np.atleast_1d(ds.attrs["study_grid_shape"]).astype(np.int64)
    if ds.attrs.get("study_layout") == "grid" and VARIANT_DIM in ds.dims:
        names = str(ds.attrs["study_parameters"]).split()
        ds = _as_grid(ds, names, ds.attrs["study_grid_shape"].tolist())
    return index_speed_kmh(ds)


# ---------------------------------------------------------------------------------------------
# running the chunks
# ---------------------------------------------------------------------------------------------
def _run_local(plan, chunks, sink, progress, total) -> None:
    done = 0
    for start, rows in chunks:
        chunk = _run_chunk(plan, start, rows)
        sink.write(chunk)
        del chunk  # hold one chunk at a time
        done += len(rows)
        if progress is not None:
            progress(done, total)


def _run_distributed(client, plan, chunks, sink, progress, total) -> None:
    """Submit chunks as tasks, at most ``window`` in flight or waiting to be written."""
    from dask.distributed import as_completed

    window = max(2, 2 * sum(client.nthreads().values()))
    token = uuid.uuid4().hex[:8]
    [plan_future] = client.scatter([plan], broadcast=True, hash=False)
    queue = deque(chunks)
    order = deque(start for start, _ in chunks)
    inflight: dict[str, tuple[Any, int]] = {}  # task key -> (future, first variant)
    ready: dict[int, xr.Dataset] = {}  # computed, waiting for the chunks before them
    done = 0
    completed = as_completed()

    def top_up() -> None:
        while queue and len(inflight) + len(ready) < window:
            start, rows = queue.popleft()
            key = f"rideq-study-{token}-{start}"
            fut = client.submit(_run_chunk, plan_future, start, rows, key=key)
            inflight[key] = (fut, start)
            completed.add(fut)

    try:
        top_up()
        for fut in completed:
            chunk = fut.result()
            _, start = inflight.pop(fut.key)
            fut.release()
            ready[start] = chunk
            del chunk, fut
            while order and order[0] in ready:
                written = ready.pop(order.popleft())
                sink.write(written)
                done += written.sizes[VARIANT_DIM]
                del written
                if progress is not None:
                    progress(done, total)
            top_up()
    except BaseException:
        client.cancel([f for f, _ in inflight.values()])
        raise
    finally:
        ready.clear()
        plan_future.release()


def _auto_chunk(n: int, client: Any) -> int:
    workers = sum(client.nthreads().values()) if client is not None else 1
    return int(np.clip(math.ceil(n / (4 * max(workers, 1))), 1, _MAX_AUTO_CHUNK))


# ---------------------------------------------------------------------------------------------
# public entry point
# ---------------------------------------------------------------------------------------------
def _probe(veh, trk, design, kmh, frequency, locations, variables, keep_psd):
    """One sweep of the first variant at the first speed: it checks track, frequency grid
    and locations, and tells which variables the sweep has.  Returns (probe, names kept)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", _UNSTABLE_WARNING, RuntimeWarning)
        probe = sweep(
            veh.with_changes(**design.rows[0]), trk, kmh[:1], frequency, locations=locations
        )
    available = list(probe.data_vars)
    spectra = [k for k in available if _FREQUENCY_DIM in probe[k].dims]
    if variables is None:
        names = [k for k in available if k not in spectra]
    else:
        names = [str(v) for v in ([variables] if isinstance(variables, str) else variables)]
        unknown = [k for k in names if k not in available]
        if unknown or not names:
            raise InputError(
                f"unknown sweep variable(s) {unknown}; the sweep has {available}"
                if unknown
                else "variables is empty (give at least one sweep variable)"
            )
    if keep_psd:
        names += [k for k in spectra if k not in names]
    clash = set(design.names) & set(probe.variables)
    if clash:
        raise InputError(f"parameter names {sorted(clash)} clash with sweep variables")
    return probe, names


def _study_attrs(probe, veh, trk, design, t0: str) -> dict:
    """The study's attributes: the probe sweep's, less its history, plus the design
    (``t0`` the start time for the history)."""
    attrs = {k: v for k, v in probe.attrs.items() if k not in ("history", "vehicle_changes")}
    attrs.update(
        title=f"rideq parameter study: {veh.name} on {trk.name}",
        vehicle_base_changes=repr(veh.changes) if veh.changes else "",
        study_layout="grid" if design.levels else "variants",
        study_parameters=" ".join(design.names),
        study_variants=np.int64(design.size),
        history=f"rideq {__version__} parameter_study, {t0}",
    )
    if design.levels:
        attrs["study_grid_shape"] = np.array(design.shape, dtype=np.int64)
    return attrs


def _run_chunks(plan, design, chunk_size, client, target, attrs, progress):
    """Evaluate the design chunk by chunk (in this process or on ``client``) into the sink
    ``target`` names (memory, netCDF, zarr); returns (Dataset, the unstable tally)."""
    cl, close = resolve_client(client)
    try:
        size = int(chunk_size) if chunk_size is not None else _auto_chunk(design.size, cl)
        chunks = [(s, design.rows[s : s + size]) for s in range(0, design.size, size)]
        if target is None:
            sink: Any = _MemorySink(design.size, attrs)
        elif target[1] == "netcdf":
            sink = _NetCDFSink(target[0], attrs, size)
        else:
            sink = _ZarrSink(target[0], attrs, size)
        tally = _UnstableTally(sink)
        try:
            if cl is None:
                _run_local(plan, chunks, tally, progress, design.size)
            else:
                _run_distributed(cl, plan, chunks, tally, progress, design.size)
        except BaseException:
            sink.abort()
            raise
        ds = sink.finish()
    finally:
        close()
    return ds, tally


@dataclass(frozen=True)
class _Inputs:
    """The validated arguments of a study (:func:`_inputs`)."""

    vehicle: Vehicle
    track: TrackSpectrum
    design: _Design
    moving_points: bool
    target: tuple[Path, str] | None
    speed_kmh: np.ndarray
    frequency: np.ndarray | None


def _inputs(vehicle, track, parameters, speed_kmh, frequency, locations, store, chunk_size):
    """Every argument checked before any sweep: the cheap checks (speeds, grid, chunk
    size, store name) first, then the design and each variant (:func:`_check_variants`)."""
    veh = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    trk = track if isinstance(track, TrackSpectrum) else load_track(track)
    kmh = default_speeds_kmh() if speed_kmh is None else speeds(speed_kmh, "speeds")
    f = None if frequency is None else frequency_grid(frequency, bounded=True)
    if chunk_size is not None and (
        isinstance(chunk_size, bool)
        or not isinstance(chunk_size, int | np.integer)
        or chunk_size < 1
    ):
        raise InputError(f"chunk_size must be a whole number of variants >= 1, got {chunk_size!r}")
    target = _store_format(store) if store is not None else None
    design = _design(parameters, veh)
    clash = set(design.names) & {"speed", "speed_kmh", "location", "direction", _FREQUENCY_DIM}
    if clash:
        raise InputError(f"parameter names {sorted(clash)} clash with the sweep's dimensions")
    moving = _check_variants(veh, design, locations)
    return _Inputs(veh, trk, design, moving, target, kmh, f)


def _plan(run: _Inputs, probe: xr.Dataset, names, locations) -> _Plan:
    """What every chunk needs, with the location coordinates that move with the
    parameters (``lb``, ``L``, …) marked per variant."""
    return _Plan(
        vehicle=run.vehicle,
        track=run.track,
        speed_kmh=run.speed_kmh,
        frequency=run.frequency,
        locations=locations,
        names=tuple(names),
        parameters=run.design.names,
        per_variant=tuple(
            c
            for c, v in probe.coords.items()
            if run.moving_points and v.dims == ("location",) and c != "location"
        ),
    )


def _finish(ds: xr.Dataset, tally: _UnstableTally, run: _Inputs) -> xr.Dataset:
    """The study as returned: one warning counting the unstable variants, a grid's
    variants reshaped to its dimensions (in memory), ``speed_kmh`` indexed."""
    design = run.design
    if tally.unstable:
        warnings.warn(
            f"{run.vehicle.name}: {tally.unstable} of {design.size} variants are linearly "
            "unstable (hunting) at some of the speeds; those speeds are NaN with stable=False",
            RuntimeWarning,
            stacklevel=3,
        )
    if run.target is None and design.levels:
        ds = _as_grid(ds, design.names, design.shape)
    return index_speed_kmh(ds)


def parameter_study(
    vehicle: Vehicle | str | os.PathLike[str],
    track: TrackSpectrum | str | os.PathLike[str],
    parameters: Mapping[str, Sequence[float] | np.ndarray] | pd.DataFrame | Sequence[Mapping],
    speed_kmh: Sequence[float] | np.ndarray | float | None = None,
    frequency: Sequence[float] | np.ndarray | None = None,
    *,
    locations: Mapping[str, object] | Sequence[object] | None = None,
    keep_psd: bool = False,
    variables: Sequence[str] | None = None,
    client: Any = None,
    chunk_size: int | None = None,
    store: str | os.PathLike[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> xr.Dataset:
    """Speed sweeps of many variants of a vehicle, stacked along parameter dimensions.

    Parameters
    ----------
    vehicle, track : Vehicle / TrackSpectrum, or a shipped name or path for
        :func:`rideq.load_vehicle` / :func:`rideq.load_track`; variant i is
        ``vehicle.with_changes(**row_i)``.
    parameters : dict, pandas.DataFrame or list of dict
        A **grid**, parameter name → values in its SI unit (``{"cp": [20e3,
        40e3], "cs": [20e3, 45e3, 80e3]}`` [N s/m]): every combination, each
        parameter a dimension in the dict's order; or a **table of variants**, a
        DataFrame (one column per parameter) or a list of dicts with the same
        keys: one ``variant`` dimension, the values as coordinates along it.
        Values are finite real numbers (no booleans or strings); a list-valued
        parameter (``mode_frequencies``) takes one number, a one-element list.
    speed_kmh : speeds [km/h] (default 100:300:10, as :func:`rideq.sweep`)
    frequency : increasing frequency grid [Hz] (default 0.05:0.05:80)
    locations : carbody floor points, as for :func:`rideq.sweep`
    keep_psd : also keep the variables with a ``frequency`` dimension (``psd``
        [m2 s-4 Hz-1]); by default only those without one are kept
    variables : keep only these sweep variables (default: all without a
        frequency dimension, plus the spectra if ``keep_psd``)
    client : None (in this process, no dask needed), a dask.distributed.Client (one
        task per chunk on its cluster), ``"local"`` (a LocalCluster started and
        closed, one single-threaded worker process per core) or a scheduler
        address (``"tcp://host:8786"``); the numbers are the same in every case
    chunk_size : variants per task and per write (default about four chunks per
        worker thread, at most 64); it bounds the memory: one chunk (in process)
        or two per worker thread (on a cluster) are held before being written
    store : stream the results chunk by chunk to this netCDF file (``.nc``) or
        zarr store (``.zarr``, needs zarr), written under a temporary name and
        renamed when complete (replacing an existing one; nothing left on error)
    progress : ``progress(done, total)`` after each chunk is stored, in variants

    Returns
    -------
    xarray.Dataset
        For a grid, every kept variable gets the parameter dimensions in front
        of its sweep dimensions, e.g. ``rms (cp, cs, speed, location,
        direction)`` [m s-2], ``stable (cp, cs, speed)``, each parameter a
        coordinate with its ``units`` and ``long_name``; for a table of variants
        the leading dimension is ``variant`` (0 … n-1), the parameters
        coordinates along it.  The sweep's coordinates and attributes are kept;
        location coordinates (``location_x`` [m], …) get the parameter
        dimensions when the points move with them (``lb`` moves ``front`` and
        ``rear``).  Attributes ``study_layout`` (``"grid"``/``"variants"``),
        ``study_parameters``, ``study_variants`` and, for a grid,
        ``study_grid_shape``.  With ``store``: the opened store (lazy, see
        :func:`open_study`).

    Raises
    ------
    InputError
        Unknown parameter names (listing the vehicle's), empty, non-numeric or
        non-finite values, out-of-range values (naming the variant), unknown
        ``variables``, a bad ``store`` name, or any input :func:`rideq.sweep`
        refuses — all before any variant is evaluated.
    ImportError
        ``client`` or a zarr ``store`` without dask / zarr installed.

    Notes
    -----
    Each variant is one :func:`rideq.sweep`: the numbers are those of separate
    sweeps of ``vehicle.with_changes(**row)``, bit for bit, however the chunks
    run.  Unstable speeds carry ``stable = False`` and NaN, as in the sweep;
    one RuntimeWarning counts the variants unstable at some speed.  The
    frequency coordinate is kept without PSDs: the r.m.s. values integrate
    over it.

    Examples
    --------
    >>> ds = parameter_study("shinkansen100", "german-low",
    ...                      {"cp": [40e3, 78.4e3], "cs": [20e3, 45.1e3]},
    ...                      speed_kmh=[200, 300])                     # doctest: +SKIP
    >>> ds.rms.sel(location="centre", direction="z")                  # doctest: +SKIP
    """
    t0 = time.strftime("%Y-%m-%dT%H:%M:%S")
    run = _inputs(vehicle, track, parameters, speed_kmh, frequency, locations, store, chunk_size)
    veh, trk, design, kmh = run.vehicle, run.track, run.design, run.speed_kmh
    probe, names = _probe(veh, trk, design, kmh, run.frequency, locations, variables, keep_psd)
    attrs = _study_attrs(probe, veh, trk, design, t0)
    plan = _plan(run, probe, names, locations)
    ds, tally = _run_chunks(plan, design, chunk_size, client, run.target, attrs, progress)
    return _finish(ds, tally, run)
