"""Suspension optimisation: minimise a comfort index at the carbody's critical point.

Seed 002 (AALRT MSc thesis, sec. 5.2 "Parametric Optimization" and Table 8)
studies the Sperling index Wz at two carbody points, the centre and above the
bogie, against the primary and secondary vertical damping for 20, 40, 60 and
80 km/h (its Figs 15-18).  The curves of the two points have their minima at
different dampings, and the seed chooses between them with one rule: "the
idea is to minimize the Wz value at carbody critical point (where vibrations
level is higher) to obtain the best damping".  The critical point is the
carbody location where the index is highest, so the best damping is a minimax:

    J(p) = R_v [ max_x  W(p; v, x) ],

the worst location x at each speed v, reduced over the speeds by R (the
largest value, or the mean), minimised over the parameters p within bounds.
Table 8 lists the result: primary damping 17.0 -> 20.625 kN s/m and secondary
damping 21.0 -> 28.45 kN s/m per spring (41.25 and 56.9 kN s/m per axle and
per bogie in rideq's ``aalrt`` convention).

* :func:`critical_point` -- the location where an index is highest, per speed
  or over the speed range;
* :func:`critical_index` -- the objective J on a sweep or parameter-study
  Dataset (it keeps the parameter dimensions, so it maps J over a grid);
* :func:`minimise_bounded` -- the bounded minimiser used here, for any
  objective function: a coarse grid over the bounds, then a local polish;
* :func:`optimise` -- J minimised over vehicle parameters, returned as an
  :class:`Optimum` with the optimal values, J before and after, and the map of
  the index over the grid around the optimum.

The maximum over locations makes J continuous but not smooth: where the
curves of two locations cross, J has a kink, and that crossing is often the
optimum (the centre improves and the bogie end worsens with damping, or the
reverse).  The polish therefore uses derivative-free methods: bounded Brent
(:func:`scipy.optimize.minimize_scalar`) for one parameter and bounded
Nelder-Mead (:func:`scipy.optimize.minimize`) for several.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pandas as pd
import xarray as xr
from scipy.optimize import OptimizeResult, minimize, minimize_scalar

from .. import __version__
from ..errors import InputError
from ..speedsweep import sweep
from ..track import TrackSpectrum, load_track
from ..vehicles import Vehicle, load_vehicle
from .study import parameter_study

__all__ = ["Optimum", "critical_index", "critical_point", "minimise_bounded", "optimise"]

Reduce = Literal["max", "mean"]

#: The sweep's warning about linearly unstable speeds (such variants get J = NaN).
_UNSTABLE_WARNING = r".*linearly unstable"
#: Default grid points per parameter, by the number of parameters (3 beyond the table).
_DEFAULT_GRID = {1: 11, 2: 7, 3: 5}
#: Polish evaluations allowed per parameter (Nelder-Mead).
_MAX_POLISH_PER_PARAMETER = 200


# ---------------------------------------------------------------------------------------------
# the index on a Dataset: critical point and objective
# ---------------------------------------------------------------------------------------------
def _index(ds: xr.Dataset, variable: str, direction: str | None) -> xr.DataArray:
    """One index per (…, speed, location): the variable, with ``direction`` selected."""
    if variable not in ds.data_vars:
        raise InputError(
            f"the Dataset has no variable {variable!r}; its variables: {sorted(ds.data_vars)}"
        )
    da = ds[variable]
    spectral = {"frequency", "band"} & set(da.dims)
    if spectral:
        raise InputError(
            f"{variable!r} has the dimension(s) {sorted(spectral)}: the critical point needs "
            "one index per speed and location (wz, weighted_rms, n_mv, rms, …)"
        )
    if "location" not in da.dims:
        raise InputError(f"{variable!r} has no 'location' dimension (dims {da.dims})")
    if "direction" in da.dims:
        dirs = [str(d) for d in da.direction.values]
        if direction is None:
            if len(dirs) != 1:
                raise InputError(
                    f"{variable!r} has the directions {dirs}: choose one with direction="
                )
            da = da.isel(direction=0, drop=True)
        elif direction not in dirs:
            raise InputError(f"direction {direction!r} not in the Dataset (directions {dirs})")
        else:
            da = da.sel(direction=direction, drop=True)
    return da


def _check_reduce(reduce: Any, allow_none: bool) -> None:
    allowed = ("max", "mean", None) if allow_none else ("max", "mean")
    if reduce not in allowed:
        raise InputError(f"reduce must be one of {allowed}, got {reduce!r}")


def critical_point(
    ds: xr.Dataset,
    variable: str = "wz",
    *,
    reduce: Reduce | None = "max",
    direction: str | None = "z",
) -> xr.DataArray:
    """The carbody location where a comfort index is highest (seed 002's "critical point").

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep (:func:`rideq.sweep`) or a parameter study
        (:func:`~rideq.analysis.study.parameter_study`) with ``variable`` over
        ``location`` (and usually ``speed``).
    variable : str, default "wz"
        The index: any variable with a ``location`` dimension and no frequency
        dimension (``wz`` [-], ``weighted_rms`` [m s-2], ``n_mv`` [-], ``rms``
        [m s-2]).
    reduce : {"max", "mean", None}, default "max"
        ``None``: the critical point at each speed.  ``"max"``: the location
        of the highest value over all speeds; ``"mean"``: the location with the
        highest speed-mean of the index.  Speeds where the vehicle is unstable
        (NaN) are skipped.
    direction : str or None, default "z"
        Direction of a variable with a ``direction`` dimension; None takes the
        only one.

    Returns
    -------
    xarray.DataArray
        Location names (str), with the dimensions of ``variable`` other than
        ``location`` and ``direction`` (and ``speed`` unless ``reduce`` is
        None), e.g. ``(cs, speed)`` for a study of ``cs`` with
        ``reduce=None``.  Coordinate ``value`` is the index at the critical
        point (after the reduction) and ``location_x`` [m] its position along
        the carbody when the Dataset has it.  An empty name marks entries
        where every location is NaN.

    Notes
    -----
    Seed 002, sec. 5.2.2: the critical point is the carbody point "where
    vibrations level is higher"; the seed compares the carbody centre and the
    point above the bogie.  Ties go to the first location in the Dataset.
    """
    _check_reduce(reduce, allow_none=True)
    da = _index(ds, variable, direction)
    if reduce is not None and "speed" in da.dims:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices
            da = getattr(da, reduce)("speed", skipna=True, keep_attrs=True)
    per = da.transpose(..., "location")
    vals = per.values.astype(float)
    nan = np.isnan(vals)
    empty = nan.all(axis=-1)
    idx = np.argmax(np.where(nan, -np.inf, vals), axis=-1)
    labels = np.asarray([str(v) for v in per.location.values], dtype=object)
    names = np.where(empty, "", labels[idx]).astype(str)
    value = np.take_along_axis(vals, np.expand_dims(idx, -1), -1)[..., 0]
    value = np.where(empty, np.nan, value)
    dims = per.dims[:-1]
    coords = {
        k: c.variable for k, c in per.coords.items() if "location" not in c.dims and k != "location"
    }
    out = xr.DataArray(
        names,
        dims=dims,
        coords=coords,
        name="critical_point",
        attrs={
            "long_name": f"carbody location of the highest {variable}",
            "variable": variable,
            "reduce": "per speed" if reduce is None else f"{reduce} over speeds",
        },
    )
    out = out.assign_coords(
        value=(
            dims,
            value,
            {
                "units": ds[variable].attrs.get("units", ""),
                "long_name": f"{variable} at the critical point",
            },
        )
    )
    if "location_x" in per.coords:
        x = xr.broadcast(per.coords["location_x"], per)[0].transpose(*per.dims).values
        xc = np.take_along_axis(np.asarray(x, dtype=float), np.expand_dims(idx, -1), -1)[..., 0]
        out = out.assign_coords(
            location_x=(dims, np.where(empty, np.nan, xc), dict(per.coords["location_x"].attrs))
        )
    return out


def critical_index(
    ds: xr.Dataset,
    variable: str = "wz",
    *,
    location: str = "critical",
    reduce: Reduce | None = "max",
    direction: str | None = "z",
) -> xr.DataArray:
    """The optimisation objective: an index at the critical point, reduced over the speeds.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep or a parameter study (see :func:`critical_point`).
    variable : str, default "wz"
        The index (``wz`` [-], ``weighted_rms`` [m s-2], ``n_mv`` [-], …).
    location : str, default "critical"
        ``"critical"``: at each speed the highest value over the locations
        (the critical point of that speed); otherwise a location name.
    reduce : {"max", "mean", None}, default "max"
        Reduction over the speeds: the largest value, the mean, or none.
    direction : str or None, default "z"
        Direction of a variable with a ``direction`` dimension.

    Returns
    -------
    xarray.DataArray
        J, with the dimensions of ``variable`` other than ``location``,
        ``direction`` and (unless ``reduce`` is None) ``speed``: a scalar for
        a sweep, a map ``(cp, cs)`` for a grid study of cp and cs.  Units
        those of ``variable``.  NaN where the vehicle is unstable at any of
        the speeds (a variant that hunts is not a candidate).

    Notes
    -----
    J = R_v[max_x W(v, x)] (seed 002, sec. 5.2.2: minimise Wz "at carbody
    critical point (where vibrations level is higher)").  With ``reduce =
    "max"`` this is the highest value over speeds and locations, i.e. the
    index at the critical point of :func:`critical_point` (``reduce="max"``);
    with ``"mean"`` it is the speed-mean of the per-speed critical values.
    """
    _check_reduce(reduce, allow_none=True)
    if not isinstance(location, str):
        raise InputError(f"location must be 'critical' or a location name, got {location!r}")
    da = _index(ds, variable, direction)
    if location == "critical":
        per = da.max("location", skipna=False, keep_attrs=True)
        where = "at the critical point (max over " + ", ".join(map(str, da.location.values)) + ")"
    else:
        names = [str(v) for v in da.location.values]
        if location not in names:
            raise InputError(f"location {location!r} not in the Dataset (locations {names})")
        per = da.sel(location=location, drop=True)
        where = f"at {location}"
    per = per.drop_vars([c for c in per.coords if "location" in per.coords[c].dims])
    how = ""
    if reduce is not None and "speed" in per.dims:
        kmh = per["speed_kmh"].values if "speed_kmh" in per.coords else per["speed"].values * 3.6
        how = f", {reduce} over {', '.join(f'{v:g}' for v in kmh)} km/h"
        per = getattr(per, reduce)("speed", skipna=False, keep_attrs=True)
        per = per.drop_vars([c for c in ("speed_kmh",) if c in per.coords])
    per.name = f"{variable}_objective"
    per.attrs = {
        "units": ds[variable].attrs.get("units", ""),
        "long_name": f"{variable} {where}{how}",
    }
    return per


# ---------------------------------------------------------------------------------------------
# the bounded minimiser: coarse grid, then a derivative-free polish
# ---------------------------------------------------------------------------------------------
def _grid_points(n_par: int, grid_points: int | Sequence[int] | None) -> list[int]:
    if grid_points is None:
        return [_DEFAULT_GRID.get(n_par, 3)] * n_par
    pts = [grid_points] * n_par if isinstance(grid_points, int | np.integer) else list(grid_points)
    if len(pts) != n_par:
        raise InputError(f"grid_points: {len(pts)} values for {n_par} parameters")
    for p in pts:
        if isinstance(p, bool) or not isinstance(p, int | np.integer) or p < 2:
            raise InputError(f"grid_points must be whole numbers >= 2, got {grid_points!r}")
    return [int(p) for p in pts]


def _bounds(bounds: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
    try:
        b = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"bounds must be (lower, upper) pairs of numbers, got {bounds!r}"
        ) from None
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] == 0:
        raise InputError(f"bounds must be a list of (lower, upper) pairs, got {bounds!r}")
    if not np.all(np.isfinite(b)) or np.any(b[:, 1] <= b[:, 0]):
        raise InputError(f"bounds must be finite with lower < upper, got {b.tolist()}")
    return b[:, 0].copy(), b[:, 1].copy()


def _finite(v: float) -> float:
    return float(v) if math.isfinite(v) else math.inf


def _polish(
    fun: Callable[[np.ndarray], float],
    lo: np.ndarray,
    hi: np.ndarray,
    levels: list[np.ndarray],
    values: np.ndarray,
    xtol: float,
    ftol: float,
    polish: bool,
) -> OptimizeResult:
    """Start from the best grid point and refine; keep the best point seen."""
    grid = np.where(np.isfinite(values), values, np.inf)
    if not np.isfinite(grid).any():
        raise RuntimeError("the objective is not finite at any grid point (unstable everywhere?)")
    best = np.unravel_index(int(np.argmin(grid)), grid.shape)
    x_best = np.array([lev[i] for lev, i in zip(levels, best, strict=True)])
    f_best = float(grid[best])
    width = hi - lo
    detail: Any = None
    nfev = 0
    if polish:
        if lo.size == 1:
            lev = levels[0]
            i = best[0]
            a, b = lev[max(i - 1, 0)], lev[min(i + 1, lev.size - 1)]
            detail = minimize_scalar(
                lambda s: _finite(fun(np.array([s]))),
                bounds=(a, b),
                method="bounded",
                options={"xatol": xtol * width[0]},
            )
            x_new, f_new = np.array([float(detail.x)]), float(detail.fun)
        else:
            u0 = (x_best - lo) / width
            h = np.array([1.0 / (lev.size - 1) for lev in levels])
            step = np.where(u0 + h <= 1.0, h, -h)  # one grid spacing, towards the inside
            simplex = np.vstack([u0, u0 + np.diag(step)])
            detail = minimize(
                lambda u: _finite(fun(lo + np.clip(u, 0.0, 1.0) * width)),
                u0,
                method="Nelder-Mead",
                bounds=[(0.0, 1.0)] * lo.size,
                options={
                    "initial_simplex": simplex,
                    "xatol": xtol,
                    "fatol": ftol * max(abs(f_best), 1e-300),
                    "maxfev": _MAX_POLISH_PER_PARAMETER * lo.size,
                },
            )
            x_new, f_new = lo + np.clip(detail.x, 0.0, 1.0) * width, float(detail.fun)
        nfev = int(detail.nfev)
        if f_new < f_best:
            x_best, f_best = x_new, f_new
    at_bound = (np.abs(x_best - lo) <= xtol * width) | (np.abs(hi - x_best) <= xtol * width)
    if not polish:
        message = "best grid point (no polish)"
    elif lo.size == 1:
        message = "grid, then bounded Brent (scipy.optimize.minimize_scalar) in the best cell"
    else:
        message = "grid, then bounded Nelder-Mead (scipy.optimize.minimize)"
    return OptimizeResult(
        x=x_best,
        fun=f_best,
        nfev=int(values.size) + nfev,
        success=True if detail is None else bool(detail.success),
        message=message,
        at_bound=at_bound,
        grid_levels=levels,
        grid_values=values,
        polish=detail,
    )


def minimise_bounded(
    fun: Callable[[np.ndarray], float],
    bounds: Sequence[Sequence[float]],
    *,
    grid_points: int | Sequence[int] | None = None,
    xtol: float = 1e-3,
    ftol: float = 1e-6,
    polish: bool = True,
) -> OptimizeResult:
    """Minimise ``fun`` within bounds: a coarse grid, then a local derivative-free polish.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> float`` for a 1-D array ``x`` (one value per bound).  NaN
        and inf count as infeasible.
    bounds : sequence of (float, float)
        (lower, upper) of each variable, lower < upper.
    grid_points : int or sequence of int, optional
        Points per variable of the start grid (evenly spaced, bounds
        included); default 11 for one variable, 7 for two, 5 for three, 3
        beyond.
    xtol : float, default 1e-3
        Tolerance on the optimum as a fraction of each bound's width [-]; also
        the distance within which the optimum counts as on a bound.
    ftol : float, default 1e-6
        Relative tolerance on the objective of the Nelder-Mead polish [-].
    polish : bool, default True
        Refine the best grid point; False returns it.

    Returns
    -------
    scipy.optimize.OptimizeResult
        ``x`` (the best point found), ``fun``, ``nfev``, ``success``,
        ``message``; ``at_bound`` (bool per variable: the optimum is within
        ``xtol`` of a bound, i.e. no interior optimum there); ``grid_levels``
        and ``grid_values`` (the start grid); ``polish`` (scipy's result of the
        polish, or None).

    Notes
    -----
    The grid guards against the local minima a comfort index has when a
    parameter moves a geometric-filter zero (axle base, bogie distance); the
    polish starts at the best grid point.  One variable: bounded Brent
    (``minimize_scalar(method="bounded")``) between the grid neighbours of
    the best point.  Several: Nelder-Mead with bounds in coordinates scaled
    to [0, 1], initial simplex one grid spacing along each axis.  Both are
    derivative-free because a minimax objective (the critical point) has
    kinks.  The best point seen, grid or polish, is returned.
    """
    lo, hi = _bounds(bounds)
    pts = _grid_points(lo.size, grid_points)
    if not (0 < xtol < 0.5) or not (0 < ftol < 1):
        raise InputError(f"xtol must be in (0, 0.5) and ftol in (0, 1), got {xtol!r}, {ftol!r}")
    levels = [np.linspace(a, b, n) for a, b, n in zip(lo, hi, pts, strict=True)]
    mesh = np.meshgrid(*levels, indexing="ij")
    values = np.empty(mesh[0].shape)
    for idx in np.ndindex(values.shape):
        values[idx] = fun(np.array([m[idx] for m in mesh]))
    return _polish(fun, lo, hi, levels, values, xtol, ftol, polish)


# ---------------------------------------------------------------------------------------------
# optimisation of vehicle parameters
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Optimum:
    """The result of :func:`optimise`: optimal parameters, objective before/after, the map.

    Attributes
    ----------
    names : tuple of str
        The optimised parameters, in the order given.
    parameters : dict
        Optimal value of each parameter [its SI unit, see ``units``].
    initial : dict
        The base vehicle's value of each parameter (NaN if it has none).
    bounds : dict
        (lower, upper) of each parameter.
    units : dict
        Unit of each parameter.
    objective : str
        The sweep variable minimised (``"wz"``, …).
    location : str
        ``"critical"`` or the location name.
    reduce : str
        Reduction over the speeds (``"max"``/``"mean"``).
    direction : str or None
        Direction of the objective variable.
    speed_kmh : numpy.ndarray
        Speeds [km/h].
    objective_before, objective_after : float
        J at the initial values and at the optimum [units of the objective].
    critical_before, critical_after : xarray.DataArray
        Critical point at each speed (``speed`` dimension), before and after,
        with the index there as coordinate ``value``.
    at_bound : dict
        True where the optimum lies within ``xtol`` of a bound (no interior
        optimum of that parameter within the bounds).
    sensitivity : dict
        Range (max - min) of J along each parameter's grid line through the
        best grid point [units of the objective]: how much that parameter
        matters near the optimum.
    map : xarray.Dataset
        The grid study (:func:`~rideq.analysis.study.parameter_study`) over
        the bounds, every variable without a frequency dimension, plus
        ``objective`` (J over the parameter dimensions).
    baseline, sweep : xarray.Dataset
        Sweeps of the initial and the optimal vehicle.
    vehicle : Vehicle
        The optimal vehicle.
    evaluations : pandas.DataFrame
        Every point evaluated: ``stage`` (grid/polish), the parameters, ``objective``.
    result : scipy.optimize.OptimizeResult
        The minimiser's result (see :func:`minimise_bounded`).
    """

    names: tuple[str, ...]
    parameters: dict[str, float]
    initial: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    units: dict[str, str]
    objective: str
    location: str
    reduce: str
    direction: str | None
    speed_kmh: np.ndarray
    objective_before: float
    objective_after: float
    critical_before: xr.DataArray
    critical_after: xr.DataArray
    at_bound: dict[str, bool]
    sensitivity: dict[str, float]
    map: xr.Dataset
    baseline: xr.Dataset
    sweep: xr.Dataset
    vehicle: Vehicle
    evaluations: pd.DataFrame
    result: OptimizeResult = field(repr=False)

    @property
    def improvement(self) -> float:
        """Relative reduction of the objective, 1 - J_after/J_before [-]."""
        return 1.0 - self.objective_after / self.objective_before

    @property
    def interior(self) -> bool:
        """Whether every parameter's optimum lies inside its bounds."""
        return not any(self.at_bound.values())

    def to_pandas(self) -> pd.DataFrame:
        """One row per parameter: unit, bounds, initial, optimum, change [%], at_bound, sensitivity.

        Returns
        -------
        pandas.DataFrame
            Indexed by ``parameter``.
        """
        rows = []
        for k in self.names:
            x0, x1 = self.initial[k], self.parameters[k]
            rows.append(
                {
                    "parameter": k,
                    "unit": self.units[k],
                    "lower": self.bounds[k][0],
                    "upper": self.bounds[k][1],
                    "initial": x0,
                    "optimum": x1,
                    "change_pct": 100.0 * (x1 / x0 - 1.0) if x0 else math.nan,
                    "at_bound": self.at_bound[k],
                    "sensitivity": self.sensitivity[k],
                }
            )
        return pd.DataFrame(rows).set_index("parameter")

    def __str__(self) -> str:
        kmh = ", ".join(f"{v:g}" for v in self.speed_kmh)
        lines = [
            f"minimise {self.reduce} over {kmh} km/h of {self.objective}"
            + (" at the critical point" if self.location == "critical" else f" at {self.location}"),
            f"  objective {self.objective_before:.4g} -> {self.objective_after:.4g} "
            f"({100 * self.improvement:.2f} % lower)",
        ]
        for k in self.names:
            flag = " (on a bound)" if self.at_bound[k] else ""
            lines.append(
                f"  {k}: {self.initial[k]:.6g} -> {self.parameters[k]:.6g} {self.units[k]}{flag}"
            )
        crit = ", ".join(
            f"{v:g} km/h: {c}"
            for v, c in zip(self.speed_kmh, self.critical_after.values.tolist(), strict=True)
        )
        lines.append(f"  critical point at the optimum: {crit}")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Plot the map of the objective with the initial and the optimal point; returns the axes.

        One parameter: J against the parameter (the grid curve), the index at
        each location reduced over the speeds the same way (dashed), and the
        polish evaluations.  Two parameters: filled contours of J.
        """
        import matplotlib.pyplot as plt

        if len(self.names) > 2:
            raise InputError("plot() draws one or two parameters; plot Optimum.map yourself")
        if ax is None:
            _, ax = plt.subplots()
        obj = self.map["objective"]
        units = obj.attrs.get("units", "")
        label = f"{self.objective} [{'-' if units in ('', '1') else units}]"
        where = "critical point" if self.location == "critical" else self.location
        if len(self.names) == 1:
            (k,) = self.names
            x = self.map[k].values
            ax.plot(x, obj.values, "o-", color="k", label=f"J ({where})")
            if self.location == "critical":
                for loc in self.map.location.values:
                    at = critical_index(
                        self.map,
                        self.objective,
                        location=str(loc),
                        reduce=self.reduce,  # type: ignore[arg-type]
                        direction=self.direction,
                    )
                    ax.plot(x, at.values, "--", label=f"{loc}")
            pol = self.evaluations[self.evaluations.stage == "polish"]
            ax.plot(pol[k], pol["objective"], ".", color="0.5", label="polish evaluations")
            ax.plot(
                [self.parameters[k]],
                [self.objective_after],
                "*",
                ms=14,
                color="C3",
                label="optimum",
            )
            ax.plot([self.initial[k]], [self.objective_before], "s", color="C2", label="initial")
            ax.set_xlabel(f"{k} [{self.units[k]}]")
            ax.set_ylabel(f"{self.reduce} over speeds of {label}")
            ax.legend(fontsize="small", loc="upper center")
        else:
            a, b = self.names
            cs = ax.contourf(self.map[a].values, self.map[b].values, obj.transpose(b, a).values, 15)
            plt.colorbar(cs, ax=ax, label=f"J: {self.reduce} over speeds of {label}, {where}")
            ax.plot(self.parameters[a], self.parameters[b], "*", ms=14, color="C3", label="optimum")
            ax.plot(self.initial[a], self.initial[b], "s", color="C2", label="initial")
            ax.set_xlabel(f"{a} [{self.units[a]}]")
            ax.set_ylabel(f"{b} [{self.units[b]}]")
            ax.legend(fontsize="small")
        return ax


def _check_parameters(
    veh: Vehicle, parameters: Any
) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    if not isinstance(parameters, Mapping) or not parameters:
        raise InputError(
            f"parameters must be a non-empty dict name -> (lower, upper), got {parameters!r}"
        )
    names = tuple(str(k) for k in parameters)
    spec = veh.family.params
    for k in names:
        if k not in spec:
            raise InputError(
                f"unknown parameter {k!r} for vehicle {veh.name!r} (family "
                f"{veh.family.name!r}); parameters: {sorted(spec)}"
            )
        if spec[k].kind in ("list", "int"):
            raise InputError(
                f"parameter {k!r} is of kind {spec[k].kind!r}: only real parameters can be "
                "optimised"
            )
    try:
        lo, hi = _bounds([tuple(parameters[k]) for k in parameters])
    except TypeError:
        raise InputError(
            f"each parameter needs (lower, upper) bounds, got {parameters!r}"
        ) from None
    for k, a, b in zip(names, lo, hi, strict=True):
        for v in (a, b):
            try:
                veh.with_changes(**{k: float(v)})
            except InputError as exc:
                raise InputError(f"bound {float(v):g} of {k!r}: {exc}") from None
    return names, lo, hi


class _Evaluations:
    """The evaluations of :func:`optimise`: one sweep per distinct point (cached), and
    the table of every objective value (grid and polish stages)."""

    def __init__(self, veh, trk, names, kmh, freq, locations, objective, kw):
        self.veh, self.trk, self.names = veh, trk, names
        self.kmh, self.freq, self.locations = kmh, freq, locations
        self.objective, self.kw = objective, kw
        self.rows: list[dict[str, Any]] = []
        self.cache: dict[tuple[float, ...], tuple[float, xr.Dataset]] = {}

    def add_grid(self, levels, obj: xr.DataArray) -> None:
        points = zip(*(m.ravel() for m in np.meshgrid(*levels, indexing="ij")), strict=True)
        for idx, point in zip(np.ndindex(obj.shape), points, strict=True):
            self.rows.append(
                {
                    "stage": "grid",
                    **{k: float(m) for k, m in zip(self.names, point, strict=True)},
                    "objective": float(obj.values[idx]),
                }
            )

    def sweep(self, veh) -> xr.Dataset:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", _UNSTABLE_WARNING, RuntimeWarning)
            return sweep(veh, self.trk, self.kmh, self.freq, locations=self.locations)

    def run(self, x: np.ndarray) -> tuple[float, xr.Dataset]:
        """(J, sweep) at parameter values x."""
        key = tuple(float(v) for v in x)
        if key not in self.cache:
            ds = self.sweep(self.veh.with_changes(**dict(zip(self.names, key, strict=True))))
            self.cache[key] = (float(critical_index(ds, self.objective, **self.kw)), ds)
        return self.cache[key]

    def polish_point(self, x: np.ndarray) -> float:
        value = self.run(x)[0]
        point = dict(zip(self.names, map(float, x), strict=True))
        self.rows.append({"stage": "polish", **point, "objective": value})
        return value

    def optimum(self, res, grid: xr.Dataset, lo, hi, t0: str) -> Optimum:
        """The :class:`Optimum` of polish result ``res`` over the map ``grid``."""
        veh, names, objective, kw = self.veh, self.names, self.objective, self.kw
        location, direction = kw["location"], kw["direction"]
        obj = grid["objective"]
        best = {k: float(v) for k, v in zip(names, res.x, strict=True)}
        after, ds_after = self.run(res.x)
        ds_before = self.sweep(veh)
        before = float(critical_index(ds_before, objective, **kw))
        grid.attrs.update(
            optimum=" ".join(f"{k}={v:.6g}" for k, v in best.items()),
            history=grid.attrs.get("history", "") + f"; rideq {__version__} optimise, {t0}",
        )
        initial = {
            k: float(veh.params[k]) if veh.params.get(k) is not None else math.nan for k in names
        }

        def crit(ds: xr.Dataset) -> xr.DataArray:
            return _critical_points(ds, objective, location, direction)

        return Optimum(
            names=names,
            parameters=best,
            initial=initial,
            bounds={k: (float(a), float(b)) for k, a, b in zip(names, lo, hi, strict=True)},
            units={k: veh.family.params[k].unit for k in names},
            objective=objective,
            location=location,
            reduce=kw["reduce"],
            direction=direction,
            speed_kmh=self.kmh,
            objective_before=before,
            objective_after=after,
            critical_before=crit(ds_before),
            critical_after=crit(ds_after),
            at_bound={k: bool(b) for k, b in zip(names, res.at_bound, strict=True)},
            sensitivity=_sensitivity(obj, names),
            map=grid,
            baseline=ds_before,
            sweep=ds_after,
            vehicle=veh.with_changes(**best),
            evaluations=pd.DataFrame(self.rows),
            result=res,
        )


def _sensitivity(obj: xr.DataArray, names) -> dict[str, float]:
    """Range of J along each parameter's grid line through the best grid point."""
    vals = np.where(np.isfinite(obj.values), obj.values, np.nan)
    ib = np.unravel_index(int(np.nanargmin(vals)), vals.shape)
    out = {}
    for d, k in enumerate(names):
        line = vals[tuple(slice(None) if j == d else ib[j] for j in range(len(names)))]
        out[k] = float(np.nanmax(line) - np.nanmin(line))
    return out


def _critical_points(ds: xr.Dataset, objective, location, direction) -> xr.DataArray:
    """The location of the objective per speed (with its value as a coordinate)."""
    if location == "critical":
        return critical_point(ds, objective, reduce=None, direction=direction)
    at = _index(ds, objective, direction).sel(location=location)
    return xr.DataArray(
        np.full(at.sizes["speed"], location), dims=("speed",), coords={"speed": at.speed}
    ).assign_coords(value=("speed", at.values))


def optimise(
    vehicle: Vehicle | str,
    track: TrackSpectrum | str,
    parameters: Mapping[str, tuple[float, float]],
    speed_kmh: Sequence[float] | np.ndarray | float | None = None,
    frequency: Sequence[float] | np.ndarray | None = None,
    *,
    objective: str = "wz",
    location: str = "critical",
    reduce: Reduce = "max",
    direction: str | None = "z",
    locations: Mapping[str, object] | Sequence[object] | None = None,
    grid_points: int | Sequence[int] | None = None,
    xtol: float = 1e-3,
    ftol: float = 1e-6,
    polish: bool = True,
    client: Any = None,
) -> Optimum:
    """Parameters within bounds that minimise a comfort index at the carbody's critical point.

    Parameters
    ----------
    vehicle, track : the base vehicle (its values are the "before" point) and the track
        spectrum, or shipped names / paths
    parameters : parameter name → (lower, upper) bounds in the parameter's SI unit, e.g.
        ``{"cs": (20e3, 140e3)}`` [N s/m per bogie]; real parameters of the family only
    speed_kmh : speeds [km/h] (default 100:300:10, as :func:`rideq.sweep`)
    frequency : increasing frequency grid [Hz] (default 0.05:0.05:80)
    objective : the sweep variable to minimise: ``wz`` Sperling [-] (default),
        ``weighted_rms`` [m s-2], ``n_mv`` [-], ``rms`` [m s-2]
    location : ``"critical"`` (default): at each speed the worst of ``locations`` (seed
        002's critical point); otherwise one location name
    reduce : ``"max"`` (default, the worst speed) or ``"mean"`` over the speeds
    direction : direction of the objective (default ``"z"``)
    locations : carbody floor points among which the critical point is sought (default
        the vehicle's ``front``, ``centre``, ``rear``: above the pivots and at the centre)
    grid_points : points per parameter of the start grid, which is also the returned map
        (default 11 / 7 / 5 / 3 for 1 / 2 / 3 / more parameters)
    xtol : tolerance on the optimum as a fraction of each bound's width [-] (1e-3)
    ftol : relative tolerance on the objective with several parameters [-] (1e-6)
    polish : refine the best grid point (default True; False: the grid optimum)
    client : Dask client for the grid stage (see
        :func:`~rideq.analysis.study.parameter_study`); the polish runs here

    Returns
    -------
    Optimum : optimal values, J before and after, the critical points, the map.

    Raises
    ------
    InputError : unknown or non-real parameters, bad bounds (including values the family
        rejects), an unknown objective, location or direction.
    RuntimeError : the objective is NaN (unstable) at every grid point.

    Notes
    -----
    J(p) = R_v[max_x W(p; v, x)] (:func:`critical_index`), minimised by
    :func:`minimise_bounded`: the grid is one
    :func:`~rideq.analysis.study.parameter_study` over the bounds (kept as ``map``), the
    polish evaluates single sweeps.  A variant unstable at any speed has J = NaN and is
    never chosen.  This is seed 002's procedure (sec. 5.2.2, Table 8) as an explicit
    minimax: the seed reads the minima of its Wz-damping curves by eye, one speed at a time.

    Examples
    --------
    >>> opt = optimise("aalrt", "german-high", {"cs": (20e3, 140e3)}, [80])   # doctest: +SKIP
    >>> print(opt)                                                            # doctest: +SKIP
    """
    t0 = time.strftime("%Y-%m-%dT%H:%M:%S")
    veh = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    trk = track if isinstance(track, TrackSpectrum) else load_track(track)
    _check_reduce(reduce, allow_none=False)
    names, lo, hi = _check_parameters(veh, parameters)
    pts = _grid_points(len(names), grid_points)
    if not (0 < xtol < 0.5) or not (0 < ftol < 1):
        raise InputError(f"xtol must be in (0, 0.5) and ftol in (0, 1), got {xtol!r}, {ftol!r}")
    levels = [np.linspace(a, b, n) for a, b, n in zip(lo, hi, pts, strict=True)]

    grid = parameter_study(
        veh,
        trk,
        dict(zip(names, levels, strict=True)),
        speed_kmh,
        frequency,
        locations=locations,
        client=client,
    )
    kw = {"location": location, "reduce": reduce, "direction": direction}
    obj = critical_index(grid, objective, **kw).transpose(*names)
    kmh = np.asarray(grid.speed_kmh.values, dtype=float)
    ev = _Evaluations(veh, trk, names, kmh, grid.frequency.values, locations, objective, kw)
    ev.add_grid(levels, obj)
    res = _polish(ev.polish_point, lo, hi, levels, obj.values, xtol, ftol, polish)
    return ev.optimum(res, grid.assign(objective=obj), lo, hi, t0)
