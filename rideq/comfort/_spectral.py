"""Validation and integration of one-sided PSDs on arbitrary frequency grids.

Two integration rules are offered and used consistently everywhere in
:mod:`rideq.comfort`:

``"trapezoid"`` (default)
    The PSD is the piecewise-linear interpolant of its lines, integrated exactly
    over ``[f[0], f[-1]]``.  For a band ``[a, b]`` the interpolant is integrated
    from ``a`` to ``b`` -- the band edges fall between lines and are honoured
    exactly, so consecutive bands add up to the full trapezoid integral and a
    flat PSD gives exact band power.
``"bins"``
    Every line stands for a bin reaching half-way to its neighbours (half a
    spacing beyond the end lines); the PSD is constant across a bin.  The total
    is "line PSD × bin width"; a band takes the overlapping fraction of every
    bin it cuts.  This is the rule for periodogram/Welch lines (docs/design.md §7).
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rideq._validate import frequency_grid
from rideq.errors import InputError

__all__ = [
    "RULES",
    "as_frequency_grid",
    "as_psd",
    "check_rule",
    "cumulative",
    "extent",
    "band_integral",
    "band_operator",
    "integrate",
    "ComfortArray",
]

RULES = ("trapezoid", "bins")


class ComfortArray(np.ndarray):
    """An ndarray carrying ``attrs``: how the value was computed.

    Behaves as a plain :class:`numpy.ndarray`; ``attrs`` records the standard,
    edition, parameter set, weighting, units and method.  Arithmetic keeps the
    attrs of the first operand, which may then no longer describe the value.
    """

    attrs: dict[str, Any]

    def __new__(cls, value: ArrayLike, attrs: dict[str, Any] | None = None) -> ComfortArray:
        obj = np.asarray(value, dtype=float).view(cls)
        obj.attrs = dict(attrs or {})
        return obj

    def __array_finalize__(self, obj: Any) -> None:
        self.attrs = dict(getattr(obj, "attrs", None) or {})

    def __reduce__(self):  # keep attrs through pickling
        base = super().__reduce__()
        return (base[0], base[1], (*base[2], self.attrs))

    def __setstate__(self, state):
        self.attrs = state[-1]
        super().__setstate__(state[:-1])


def check_rule(rule: str) -> str:
    """Return ``rule`` if it is one of :data:`RULES`, else raise InputError."""
    if rule not in RULES:
        raise InputError(f"rule: unknown integration rule {rule!r} (expected one of {RULES})")
    return rule


def as_frequency_grid(f: ArrayLike, name: str = "f") -> NDArray[np.float64]:
    """Validate a frequency grid: 1-D, at least two lines, finite, non-negative,
    strictly increasing (:func:`rideq._validate.frequency_grid`, the one grid check).

    Parameters
    ----------
    f
        Frequencies. [Hz]
    name
        Argument name used in error messages.
    """
    return frequency_grid(f, name, allow_zero=True)


def as_psd(f: NDArray[np.float64], psd: ArrayLike, name: str = "psd") -> NDArray[np.float64]:
    """Validate a one-sided PSD whose last axis matches the grid ``f``.

    Raises InputError for a shape mismatch, non-finite or negative values,
    naming the first offending line and its frequency.
    """
    arr = np.asarray(psd)
    if np.iscomplexobj(arr):
        raise InputError(f"{name}: a PSD must be real (got complex values)")
    arr = arr.astype(float, copy=False)
    if arr.ndim == 0 or arr.shape[-1] != f.size:
        raise InputError(
            f"{name}: the last axis must be frequency with {f.size} lines (got shape {arr.shape})"
        )
    if np.isfinite(arr).all() and not (arr < 0).any():  # one pass each, the common case
        return arr
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.unravel_index(int(np.argmax(bad)), arr.shape)
        raise InputError(
            f"{name}: value {arr[idx]} at index {tuple(int(i) for i in idx)} "
            f"(f = {f[idx[-1]]:g} Hz) is not finite"
        )
    neg = arr < 0
    if neg.any():
        idx = np.unravel_index(int(np.argmax(neg)), arr.shape)
        raise InputError(
            f"{name}: negative PSD value {arr[idx]:g} at index {tuple(int(i) for i in idx)} "
            f"(f = {f[idx[-1]]:g} Hz); a PSD is non-negative"
        )
    return arr


_BLOCK_ELEMENTS = 1 << 17
"""Elements per block of rows in :func:`cumulative` (about 1 MiB per temporary)."""


def _bin_edges(f: NDArray[np.float64]) -> NDArray[np.float64]:
    mid = 0.5 * (f[1:] + f[:-1])
    return np.concatenate(([f[0] - 0.5 * (f[1] - f[0])], mid, [f[-1] + 0.5 * (f[-1] - f[-2])]))


def extent(f: NDArray[np.float64], rule: str) -> tuple[float, float]:
    """Frequency range [Hz] a grid covers under ``rule``."""
    if rule == "bins":
        e = _bin_edges(f)
        return float(e[0]), float(e[-1])
    return float(f[0]), float(f[-1])


def cumulative(
    f: NDArray[np.float64], p: NDArray[np.float64], x: ArrayLike, rule: str = "trapezoid"
) -> NDArray[np.float64]:
    """Integral of ``p`` from the start of the grid to each ``x`` (clipped to the grid).

    Parameters
    ----------
    f
        Validated grid, shape (n,). [Hz]
    p
        Density on the grid, shape (..., n).
    x
        Upper limits, shape (m,). [Hz]
    rule
        ``"trapezoid"`` or ``"bins"`` (module docstring).

    Returns
    -------
    ndarray
        Shape (..., m).
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    rows = int(np.prod(p.shape[:-1], dtype=np.int64))
    step = max(1, _BLOCK_ELEMENTS // max(x.size, f.size))
    if rows > step:  # rows in blocks: the temporaries stay small (same numbers)
        flat = p.reshape(rows, f.size)
        out = np.empty((rows, x.size))
        for s0 in range(0, rows, step):
            out[s0 : s0 + step] = cumulative(f, flat[s0 : s0 + step], x, rule)
        return out.reshape(p.shape[:-1] + (x.size,))
    if rule == "bins":
        e = _bin_edges(f)
        w = np.diff(e)
        c = np.concatenate((np.zeros(p.shape[:-1] + (1,)), np.cumsum(p * w, axis=-1)), axis=-1)
        xc = np.clip(x, e[0], e[-1])
        j = np.clip(np.searchsorted(e, xc, side="right") - 1, 0, f.size - 1)
        return c[..., j] + p[..., j] * (xc - e[j])
    h = np.diff(f)
    seg = 0.5 * h * (p[..., 1:] + p[..., :-1])
    c = np.concatenate((np.zeros(p.shape[:-1] + (1,)), np.cumsum(seg, axis=-1)), axis=-1)
    xc = np.clip(x, f[0], f[-1])
    i = np.clip(np.searchsorted(f, xc, side="right") - 1, 0, f.size - 2)
    u = xc - f[i]
    p0 = p[..., i]
    p1 = p[..., i + 1]
    return c[..., i] + p0 * u + (p1 - p0) * u * u / (2.0 * h[i])


_OPERATOR_ENTRIES = 1 << 21
"""Largest number of stored weights of a band operator (:func:`band_operator`), about
25 MiB; bands needing more (grids of millions of lines) are integrated by
:func:`cumulative` instead."""

_OPERATORS: dict[bytes, Any] = {}  # digest of (rule, grid, bands) → band operator


def _overlaps(edges: NDArray[np.float64], a: NDArray, b: NDArray) -> tuple[NDArray, NDArray]:
    """First and last interval [edges_i, edges_i+1] overlapping each band [a, b] (a ≤ b, both
    clipped to the grid) and the number of intervals, 0 for an empty band."""
    last = edges.size - 2
    first = np.clip(np.searchsorted(edges, a, side="right") - 1, 0, last)
    stop = np.clip(np.searchsorted(edges, b, side="left") - 1, 0, last)
    count = np.where(b > a, stop - first + 1, 0)
    return first, count


def band_operator(
    f: NDArray[np.float64], lower: ArrayLike, upper: ArrayLike, rule: str = "trapezoid"
):
    """Sparse (n_band, n) weights W with ∫_{lower_b}^{upper_b} p df = Σ_i W[b, i] p_i.

    The exact integral of the rule's interpolant (module docstring) over each band,
    band limits clipped to the grid as in :func:`cumulative`; a band with
    lower > upper gives minus the integral over [upper, lower].  Each weight is formed
    from the band's own lines (no difference of two running sums), so the band
    integrals are accurate to a few ε relative to ∫_band |p|.  Returns None when the
    operator would hold more than :data:`_OPERATOR_ENTRIES` weights.  Kept (up to 16
    operators, 2·:data:`_OPERATOR_ENTRIES` weights in all, about 50 MiB) for the next
    call with the same grid and bands.
    """
    lo = np.atleast_1d(np.asarray(lower, dtype=float))
    up = np.atleast_1d(np.asarray(upper, dtype=float))
    key = hashlib.blake2b(
        b"".join((rule.encode(), f.tobytes(), lo.tobytes(), up.tobytes())), digest_size=16
    ).digest()
    if key in _OPERATORS:
        return _OPERATORS[key]
    import scipy.sparse  # noqa: PLC0415 (import only when integrating)

    sign = np.where(up >= lo, 1.0, -1.0)
    edges = _bin_edges(f) if rule == "bins" else f
    a = np.clip(np.minimum(lo, up), edges[0], edges[-1])
    b = np.clip(np.maximum(lo, up), edges[0], edges[-1])
    first, count = _overlaps(edges, a, b)
    # trapezoid: a band over k segments touches k + 1 lines; bins: k bins, k lines
    per = np.where(count > 0, count + 1, 0) if rule == "trapezoid" else count
    total = int(per.sum())
    if total > _OPERATOR_ENTRIES:
        return None
    band = np.repeat(np.arange(lo.size), count)  # one entry per (band, interval) overlap
    start = np.cumsum(count) - count
    seg = first[band] + (np.arange(band.size) - start[band])
    s = np.maximum(a[band], edges[seg])  # overlap [s, t] of the band and the interval
    t = np.minimum(b[band], edges[seg + 1])
    width = np.clip(t - s, 0.0, None)
    indptr = np.concatenate(([0], np.cumsum(per)))
    if rule == "bins":
        data, indices = width * sign[band], seg
    else:
        # ∫_s^t of p_i (1 − u/h) + p_{i+1} u/h, u from f_i: weights width·(1 − m/h), width·m/h
        # with m the midpoint of [s, t] measured from f_i
        h = edges[seg + 1] - edges[seg]
        right = width * (0.5 * ((s - edges[seg]) + (t - edges[seg])) / h)
        # band b's entries start at indptr[b] = start[b] + (non-empty bands before b)
        busy = (count > 0).astype(np.int64)
        pos = np.arange(band.size) + (np.cumsum(busy) - busy)[band]
        data = np.zeros(total)
        indices = np.zeros(total, dtype=np.int64)
        data[pos] += (width - right) * sign[band]
        data[pos + 1] += right * sign[band]
        indices[pos] = seg
        indices[pos + 1] = seg + 1
    op = scipy.sparse.csr_matrix((data, indices, indptr), shape=(lo.size, f.size))
    # keep at most 16 operators and 2·_OPERATOR_ENTRIES weights in all (oldest out first)
    while _OPERATORS and (
        len(_OPERATORS) >= 16
        or sum(o.nnz for o in _OPERATORS.values()) + op.nnz > 2 * _OPERATOR_ENTRIES
    ):
        _OPERATORS.pop(next(iter(_OPERATORS)))
    _OPERATORS[key] = op
    return op


def band_integral(
    f: NDArray[np.float64],
    p: NDArray[np.float64],
    lower: ArrayLike,
    upper: ArrayLike,
    rule: str = "trapezoid",
) -> NDArray[np.float64]:
    """Integral of ``p`` over each band ``[lower_b, upper_b]``, shape (..., n_band).

    By the sparse band weights of :func:`band_operator` (one product for all rows and
    bands); for bands needing too many weights, from one cumulative pass over the grid
    serving both band edges.
    """
    op = band_operator(f, lower, upper, rule)
    if op is None:
        up = np.atleast_1d(np.asarray(upper, dtype=float))
        lo = np.atleast_1d(np.asarray(lower, dtype=float))
        c = cumulative(f, p, np.concatenate([up, lo]), rule)
        return c[..., : up.size] - c[..., up.size :]
    rows = p.reshape(-1, f.size)
    if op.shape[0] <= _DENSE_BANDS and np.isfinite(rows).all():
        # a few bands (a total, the one-third-octave bands): their weights as dense rows,
        # one product over the lines as the PSD lies in memory, no transposed copy.  The
        # weights are the sparse ones with zeros added, and a zero term adds nothing to a
        # sum, so the result differs by the summation order only (a few ε of ∫|p|); a
        # non-finite line outside a band would turn 0·inf into NaN: the sparse path then
        return _serial_product(rows, _dense_weights(op).T).reshape(p.shape[:-1] + (op.shape[0],))
    flat = np.ascontiguousarray(rows.T)  # (n, rows)
    return np.asarray(op @ flat).T.reshape(p.shape[:-1] + (op.shape[0],))


_DENSE_BANDS = 64  # band_integral: at most this many bands use dense weights

_SERIAL_PRODUCT = 1 << 17
"""Largest m·k·n of one real matrix product in :func:`_serial_product` (OpenBLAS multiplies
a product this small on one thread)."""


def _serial_product(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """a @ b (2-D, real) as stacked products of a few rows of ``a`` each below
    :data:`_SERIAL_PRODUCT`: one call still, but no BLAS threads, which here cost more than
    they bring (idle threads spin; measured on a shared 2-core machine, a threaded
    213 × 4096 × 30 product used 1.9× its wall time in CPU).  Each element is the same dot
    product of a row of ``a`` and a column of ``b``."""
    m, k = a.shape
    r = max(1, _SERIAL_PRODUCT // max(k * b.shape[1], 1))
    out = np.empty((m, b.shape[1]))
    full = m - m % r
    if full:
        np.matmul(a[:full].reshape(-1, r, k), b, out=out[:full].reshape(-1, r, b.shape[1]))
    if full < m:
        np.matmul(a[full:], b, out=out[full:])
    return out


def _dense_weights(op) -> NDArray[np.float64]:
    """The dense (n_band, n) weights of a band operator, kept with it."""
    dense = getattr(op, "_rideq_dense", None)
    if dense is None:
        dense = op._rideq_dense = op.toarray()
    return dense


def integrate(
    f: NDArray[np.float64],
    p: NDArray[np.float64],
    rule: str = "trapezoid",
    fmin: float | None = None,
    fmax: float | None = None,
) -> NDArray[np.float64]:
    """Integral of ``p`` over the grid, or over ``[fmin, fmax]`` [Hz] when given."""
    lo, hi = extent(f, rule)
    a = lo if fmin is None else float(fmin)
    b = hi if fmax is None else float(fmax)
    if b < a:
        raise InputError(f"fmin = {a:g} Hz is above fmax = {b:g} Hz")
    return band_integral(f, p, [a], [b], rule)[..., 0]
