"""Numbers the user gives mean what they mean: one validator for every loader.

The vehicle, attachment, track, measurement and comfort loaders, and the API
functions that take numbers, check them here, so that every one refuses the
same things with the same words, as :class:`rideq.errors.InputError` naming
the argument (and, for a file, the file and line via ``where``):

* a boolean is not a number (``True`` is not 1 km/h, nor row 1);
* a string is not a number (``mass='x'``, ``position='fast'``);
* NaN and ±inf are refused; magnitudes outside :data:`MAGNITUDE` are refused
  where they would overflow or underflow the matrices (``magnitude=True``);
* an integer is integral: ``1.9`` is not row 1 (``2.0`` is row 2);
* an array of numbers (:func:`real_array`: frequencies, speeds, study values)
  holds real numbers only — no booleans, strings or complex values, which
  numpy would otherwise turn into 1.0, parse, or cut to their real part — and
  at most a stated number of them (checked before anything is converted).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from .errors import InputError

__all__ = [
    "MAGNITUDE",
    "is_number",
    "number",
    "integer",
    "numbers",
    "real_array",
    "choice",
    "unique_names",
    "memory_limit",
    "speeds",
    "frequency_grid",
    "MAX_LINES",
    "MAX_SPEEDS",
]

#: magnitudes accepted for a physical parameter where ``magnitude=True``: beyond
#: them the assembled matrices overflow, or a mass / stiffness underflows to 0
MAGNITUDE = (1e-100, 1e100)

_KINDS = {
    "any": ("", lambda v: True),
    "positive": ("> 0", lambda v: v > 0),
    "nonnegative": (">= 0", lambda v: v >= 0),
}


def is_number(value) -> bool:
    """True for an int / float / numpy real scalar that is not a boolean."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def _fail(name: str, where: str, message: str) -> InputError:
    return InputError(f"{where}: {name} {message}" if where else f"{name} {message}")


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def number(
    value,
    name: str,
    *,
    kind: str = "any",
    unit: str = "",
    where: str = "",
    magnitude: bool = False,
    minimum: float | None = None,
    maximum: float | None = None,
) -> float:
    """``value`` as a finite float, or InputError naming ``name``.

    Parameters
    ----------
    value : the number given
    name : what it is, as the user wrote it (``"mass"``, ``"parameter 'kp'"``)
    kind : ``"any"``, ``"positive"`` (> 0) or ``"nonnegative"`` (>= 0)
    unit : unit for the message, e.g. ``"kg"``
    where : file (and line) or function the value came from
    magnitude : also refuse a non-zero magnitude outside :data:`MAGNITUDE`
    minimum, maximum : inclusive bounds
    """
    if not is_number(value):
        raise _fail(name, where, f"must be a number{_unit(unit)}, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise _fail(name, where, f"must be finite{_unit(unit)}, got {value!r}")
    text, ok = _KINDS[kind]
    if not ok(v):
        raise _fail(name, where, f"must be {text}{_unit(unit)}, got {value!r}")
    if magnitude and v != 0.0 and not MAGNITUDE[0] <= abs(v) <= MAGNITUDE[1]:
        raise _fail(
            name,
            where,
            f"magnitude out of the supported range {MAGNITUDE[0]:g} to {MAGNITUDE[1]:g}"
            f"{_unit(unit)}, got {value!r}",
        )
    _bounds(v, value, name, where, minimum, maximum, "", _unit(unit))
    return v


def _bounds(v, value, name, where, minimum, maximum, what: str, unit: str) -> None:
    for ok, op, bound in ((minimum is None or v >= minimum, ">=", minimum),
                          (maximum is None or v <= maximum, "<=", maximum)):  # fmt: skip
        if not ok:
            raise _fail(name, where, f"must be {what}{op} {bound:g}{unit}, got {value!r}")


def integer(
    value,
    name: str,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
    where: str = "",
) -> int:
    """``value`` as an int: integral numbers only (``1.9`` and ``True`` are refused)."""
    if not is_number(value):
        raise _fail(name, where, f"must be a whole number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v != math.floor(v):
        raise _fail(name, where, f"must be a whole number, got {value!r}")
    out = int(v)
    _bounds(out, value, name, where, minimum, maximum, "a whole number ", "")
    return out


def numbers(
    values,
    name: str,
    *,
    kind: str = "any",
    unit: str = "",
    where: str = "",
    magnitude: bool = False,
    increasing: bool = False,
    allow_scalar: bool = False,
) -> list[float]:
    """A non-empty 1-D list of :func:`number` values (``increasing``: strictly)."""
    if allow_scalar and (is_number(values) or isinstance(values, bool | np.bool_)):
        values = [values]
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray | Iterable):
        raise _fail(name, where, f"must be a list of numbers{_unit(unit)}, got {values!r}")
    items = (
        list(np.asarray(values, dtype=object).ravel())
        if isinstance(values, np.ndarray)
        else list(values)
    )
    if not items:
        raise _fail(name, where, "must be a non-empty list of numbers")
    out = [number(v, name, kind=kind, unit=unit, where=where, magnitude=magnitude) for v in items]
    if increasing and any(b <= a for a, b in zip(out[:-1], out[1:], strict=True)):
        raise _fail(name, where, f"must be strictly increasing, got {out!r}")
    return out


def _size(values) -> int | None:
    """Number of items of an array or a sequence without converting it (None if unknown)."""
    size = getattr(values, "size", None)
    if isinstance(size, int | np.integer):
        return int(size)
    try:
        return len(values)
    except TypeError:
        return None


def real_array(
    values,
    name: str,
    *,
    unit: str = "",
    where: str = "",
    finite: bool = True,
    max_size: int | None = None,
    items: str = "values",
) -> np.ndarray:
    """``values`` as a numpy array of real numbers (integer or float dtype, any shape).

    The one check of an array the user gives (frequencies, speeds, parameter
    values): a numeric array, or anything array-like (a list, an
    :class:`xarray.DataArray`, a :class:`pandas.Series`, a 0-d array) whose
    items are all numbers in the sense of :func:`is_number` — a boolean, a
    string, a complex number or any other object is refused naming its
    position, since numpy would silently make ``True`` 1, parse ``"2"`` or drop
    an imaginary part.  ``finite``: NaN and ±inf are refused too.  ``max_size``:
    more than that many ``items`` (e.g. "frequency lines") are refused before
    anything is converted or allocated, the limit in the message.
    """
    if isinstance(values, str | bytes):
        raise _fail(name, where, f"must be numbers{_unit(unit)}, got {values!r} (a string)")
    n = _size(values)
    if max_size is not None and n is not None and n > max_size:
        raise _too_many(name, where, n, max_size, items)
    if isinstance(values, np.ndarray):
        arr = values
    elif hasattr(values, "__array__") or hasattr(values, "dtype"):  # DataArray, Series, …
        arr = np.asarray(values)
    else:  # a list: its items as given (numpy would turn [True, 2] into [1, 2])
        arr = _flat_numbers(values)
        if arr is None:
            try:
                arr = np.asarray(values, dtype=object)
            except (TypeError, ValueError):
                raise _fail(name, where, f"must be numbers{_unit(unit)}, got {values!r}") from None
    kind = arr.dtype.kind
    if kind == "O":
        flat = arr.ravel()
        for i, x in enumerate(flat):
            if not is_number(x):
                at = f" at position {i}" if arr.ndim else ""
                raise _fail(name, where, f"must be numbers{_unit(unit)}, got {x!r}{at}")
        arr = np.asarray(flat.tolist()).reshape(arr.shape) if flat.size else arr.astype(float)
        kind = arr.dtype.kind
    if kind not in "iuf":
        what = {"b": "booleans", "c": "complex values", "U": "strings", "S": "strings"}
        shown = arr.ravel()[0].item() if arr.size else arr
        raise _fail(
            name,
            where,
            f"must be numbers{_unit(unit)} (real: not {what.get(kind, arr.dtype.name)}), "
            f"got {shown!r}" + (f" in an array of {arr.size}" if arr.ndim else ""),
        )
    if finite and kind == "f":
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad.ravel()))
            raise _fail(
                f"{name}:",
                where,
                f"non-finite value {arr.ravel()[i].item()!r} at position {i} (values must be "
                "finite: NaN and inf are not finite)",
            )
    if max_size is not None and arr.size > max_size:  # a nested list counted by its length
        raise _too_many(name, where, arr.size, max_size, items)
    return arr


def _flat_numbers(values) -> np.ndarray | None:
    """The fast path of a flat list of numbers: numpy's own array of it if that is
    numeric, 1-D and no item is a boolean (which numpy would have made a number), else
    None (the items are then checked one by one)."""
    try:
        arr = np.asarray(values)
    except (TypeError, ValueError):
        return None
    if arr.dtype.kind not in "iuf" or arr.ndim != 1:
        return None
    bools = (bool, np.bool_)
    return None if any(isinstance(x, bools) for x in values) else arr


def _too_many(name: str, where: str, n: int, limit: int, items: str) -> InputError:
    return _fail(f"{name}:", where, f"{n:,} {items}; at most {limit:,} are accepted (give fewer)")


def choice(value, name: str, options: Iterable[str], *, where: str = "") -> str:
    """``value`` if it is a string among ``options`` (compared as given)."""
    opts = list(options)
    if not isinstance(value, str) or value not in opts:
        raise _fail(name, where, f"must be one of {', '.join(map(repr, opts))}; got {value!r}")
    return value


def unique_names(names: Sequence[str], what: str, given: Sequence[object]) -> None:
    """Refuse repeated names (e.g. two locations printing the same), naming both inputs."""
    seen: dict[str, object] = {}
    for n, g in zip(names, given, strict=True):
        if n in seen:
            raise InputError(
                f"{what} {seen[n]!r} and {g!r} both have the name {n!r}: give them "
                "different values or names"
            )
        seen[n] = g


# ------------------------------------------------------------------ speeds and frequency grids
#: default sweep speeds (start, stop, step) [km/h]
DEFAULT_SPEEDS_KMH = (100.0, 300.0, 10.0)
#: default frequency grid: highest line and line spacing [Hz]
DEFAULT_FMAX = 80.0
DEFAULT_DF = 0.05
MAX_LINES = 10_000_000
"""Largest frequency grid accepted for a computation (fmax/df lines, or an explicit
grid for a sweep, a study or a frequency response): beyond it the arrays overflow memory."""
MAX_SPEEDS = 10_000
"""Most speeds one sweep accepts (the command line's and the API's limit; a parameter
study repeats the sweep per variant)."""


def default_speeds_kmh() -> np.ndarray:
    """Default speeds 100, 110, …, 300 km/h."""
    a, b, step = DEFAULT_SPEEDS_KMH
    return np.arange(a, b + step / 2, step)


def speeds(
    values,
    name: str = "speed_kmh",
    *,
    unit: str = "km/h",
    increasing: bool = True,
    max_count: int | None = None,
) -> np.ndarray:
    """Vehicle speeds as a 1-D float array in the unit given: numbers (not booleans,
    not strings), finite, > 0, and (``increasing``) strictly increasing, no repeats;
    at most ``max_count`` of them (default :data:`MAX_SPEEDS`, the command line's limit).

    The one speed check of rideq: the sweep, the studies, the command line and the
    analyses call it, so that every one refuses the same speeds with the same words.
    A single number (or a 0-d array) is a list of one; an :class:`xarray.DataArray`
    or a :class:`pandas.Series` counts as its values.  [``unit``]
    """
    limit = MAX_SPEEDS if max_count is None else max_count
    empty = f"{name} must be a non-empty list of numbers > 0 {unit} (a number or a 1-D sequence)"
    if values is None:
        raise InputError(f"{empty}, got None")
    arr = real_array(values, name, finite=False, max_size=limit, items="speeds")
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise InputError(f"{empty}: give a 1-D sequence, got shape {arr.shape}")
    if arr.size == 0:
        raise InputError(f"{empty}, got {values!r}")
    v = arr.astype(float)
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        shown = np.round(v, 3).tolist()
        raise InputError(f"{name} must be positive (> 0) and finite (got {shown} {unit})")
    bad = np.flatnonzero(np.diff(v) <= 0)
    if increasing and bad.size:
        i = int(bad[0])
        raise InputError(
            f"{name} must be strictly increasing (no repeats): item {i + 2} is "
            f"{arr[i + 1].item()!r} after {arr[i].item()!r}"
        )
    return v


def frequency_grid(
    frequency,
    name: str = "frequency",
    *,
    allow_zero: bool = False,
    min_lines: int = 2,
    bounded: bool = False,
) -> np.ndarray:
    """A frequency grid [Hz]: 1-D real numbers (:func:`real_array`), at least
    ``min_lines`` lines, finite, > 0 (``allow_zero``: ≥ 0, for a periodogram's 0-Hz
    line), strictly increasing; ``bounded`` (a grid rideq is to compute responses on:
    the sweep, the studies, :func:`rideq.response.frequency_response`): at most
    :data:`MAX_LINES` lines, the command line's limit, checked on the length before
    anything is converted.  (A PSD the user already holds, e.g. the periodogram of a
    long record for the comfort indices, is not bounded.)

    The one grid check of rideq.  Two lines at least: an r.m.s., a band power and a
    line's bin width are integrals over the grid, and one line has no width (the
    r.m.s. of one line would be 0 whatever its PSD).
    """
    limit = MAX_LINES if bounded else None
    f = real_array(frequency, name, unit="Hz", max_size=limit, items="frequency lines")
    f = f.astype(float, copy=False)
    if f.ndim != 1:
        raise InputError(f"{name}: frequencies must be a 1-D array of Hz (got shape {f.shape})")
    if f.size < min_lines:
        raise InputError(
            f"{name}: need at least {min_lines} frequencies (got {f.size}): an r.m.s. "
            "integrates over the grid"
        )
    if (f[0] < 0) if allow_zero else (f[0] <= 0):
        op = ">= 0" if allow_zero else "> 0"
        raise InputError(f"{name}: frequencies must be {op} Hz ({name}[0] = {f[0]:g})")
    steps = np.diff(f)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0))
        raise InputError(
            f"{name}: frequencies must be strictly increasing "
            f"({name}[{i + 1}] = {f[i + 1]} Hz follows {name}[{i}] = {f[i]} Hz)"
        )
    return f


def default_frequency(fmax: float = DEFAULT_FMAX, df: float = DEFAULT_DF) -> np.ndarray:
    """The default line grid df, 2df, …, fmax [Hz] (1600 lines for 80 Hz, 0.05 Hz)."""
    if not (np.isfinite(fmax) and np.isfinite(df) and fmax > 0 and df > 0):
        raise InputError(
            f"fmax and df must be positive numbers of Hz, got fmax={fmax!r}, df={df!r}"
        )
    lines = np.floor(fmax / df + 1e-9)
    if not lines <= MAX_LINES:  # also fmax/df = inf (fmax = 1e308, df = 0.5)
        raise InputError(
            f"fmax = {fmax:g} Hz and df = {df:g} Hz give {lines:g} frequency lines, more "
            f"than {MAX_LINES:,}: use a larger df or a smaller fmax"
        )
    n = int(lines)
    if n < 1:
        raise InputError(f"df = {df} Hz is larger than fmax = {fmax} Hz: empty frequency grid")
    if n < 2:
        raise InputError(
            f"df = {df:g} Hz and fmax = {fmax:g} Hz give {n} frequency line(s): need at "
            "least 2 (an r.m.s. integrates over the grid)"
        )
    return df * np.arange(1, n + 1)


def memory_limit() -> float:
    """Bytes a computation may allocate: half of ``MemAvailable`` (4 GiB if unknown)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return 0.5 * 1024 * float(line.split()[1])
    except OSError:
        pass
    return 4.0 * 2**30
