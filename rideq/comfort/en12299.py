"""EN 12299 ride-comfort indices from PSDs and from 5-s r.m.s. statistics.

EN 12299 rates comfort from the 95th (N_MV, N_VA) and 50th (N_VD) percentiles
of r.m.s. values over consecutive 5-s blocks.  A stationary frequency-domain
result has a weighted r.m.s. but no distribution of 5-s values;
:func:`block_statistics` estimates the percentiles from the weighted PSD with an
equivalent-degrees-of-freedom χ² model (method below).

Notes
-----
Formulas and constants: Bendat & Piersol (2010) ch. 8.  N_MV is [V2]; N_VA, N_VD, the comfort
scale and P_CT are [U] -- implemented from docs/design.md, **not yet checked
against the standard text**, and labelled so in every result.

Percentile estimate.  For a stationary Gaussian process x with one-sided PSD G,
the mean square over a block of length T, m = (1/T)∫₀ᵀx²dt, has mean σ² = ∫G df
and variance

    Var m = (2/T) ∫_{-T}^{T} (1 - |τ|/T) R(τ)² dτ
          = ∫∫ G(f) G(g) [F_T(f - g) + F_T(f + g)] df dg,   F_T(ν) = sinc²(νT),

(R the autocorrelation).  Matching the first two moments with a scaled χ²
(Satterthwaite) gives ν = 2σ⁴/Var m degrees of freedom, and the q-th percentile
of the block r.m.s. is σ·√(χ²_{ν,q}/ν).  ``method="asymptotic"`` uses the
long-block limit ν = 2T(∫G df)²/∫G² df of Bendat & Piersol (2010) ch. 8 (Bendat & Piersol);
``method="finite-block"`` (default) evaluates Var m for the actual T, which
matters when the weighted spectrum has content below ~1/T (lateral Wd spectra
with a lightly damped body mode near 0.6-1 Hz): for a Wd-weighted 0.6 Hz
mode with 5 % damping (ν ≈ 3) the asymptotic ν overstates the P95 by 12 %
against Monte Carlo, while the finite-block ν stays within 1 % (P95) and 2 %
(P50) (tests/comfort/test_comfort_en12299.py).  The χ² shape itself is an
approximation; it is least accurate for the P50 at very small ν.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import fft as _fft
from scipy import special

from rideq.comfort._spectral import (
    ComfortArray,
    as_frequency_grid,
    as_psd,
    band_integral,
    check_rule,
    extent,
)
from rideq.comfort._tables import load_table
from rideq.comfort.weighting import (
    DIRECTION_WEIGHTINGS,
    WeightingParameters,
    weighted_psd,
    weighting_parameters,
)
from rideq.errors import InputError

__all__ = [
    "BLOCK_S",
    "UNCHECKED",
    "BlockStatistics",
    "NMVResult",
    "block_statistics",
    "weighted_statistics",
    "n_mv",
    "n_mv_index",
    "n_va",
    "n_va_index",
    "n_vd",
    "n_vd_index",
    "comfort_label",
    "p_ct",
]

BLOCK_S = 5.0
"""EN 12299 block length for r.m.s. values. [s]"""

UNCHECKED = "[U] not yet checked against the standard text"
_METHODS = ("finite-block", "asymptotic")
_MAX_FFT_ELEMENTS = 1 << 18  # FFT chunks of 16 rows of 16384: their spectra stay in cache


@dataclass(frozen=True)
class BlockStatistics:
    """Stationary r.m.s. and estimated percentiles of block r.m.s. values.

    Attributes
    ----------
    rms
        Stationary r.m.s. √∫G df. [m/s²]
    p50, p95
        Estimated 50th and 95th percentiles of the block r.m.s. [m/s²]
    nu
        Equivalent degrees of freedom of the block mean square. [-]
    block_s
        Block length T. [s]
    method
        ``"finite-block"`` or ``"asymptotic"`` (module Notes).
    attrs
        Weighting, standard, edition, parameter set, method.
    """

    rms: NDArray[np.float64]
    p50: NDArray[np.float64]
    p95: NDArray[np.float64]
    nu: NDArray[np.float64]
    block_s: float
    method: str
    attrs: dict[str, Any] = field(default_factory=dict)

    def percentile(self, q: float) -> NDArray[np.float64]:
        """Estimated q-th percentile (0 < q < 100) of the block r.m.s. [m/s²]."""
        if not 0 < q < 100:
            raise InputError(f"q: percentile must be between 0 and 100 (got {q})")
        return _chi2_percentile(self.rms, self.nu, q / 100.0)


def _chi2_percentile(rms: NDArray, nu: NDArray, p: float) -> NDArray[np.float64]:
    rms = np.asarray(rms, dtype=float)
    nu = np.asarray(nu, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.sqrt(2 * special.gammaincinv(nu / 2, p) / nu)  # χ²_ν quantile / ν
    return np.where(rms > 0, rms * np.nan_to_num(factor, nan=1.0), 0.0)


def _cell_masses(
    f: NDArray[np.float64], g: NDArray[np.float64], block_s: float, rule: str
) -> tuple[NDArray[np.float64], float, float]:
    """∫G over the cells of a uniform grid fine enough for the block kernel."""
    lo, hi = extent(f, rule)
    lo = max(lo, 0.0)
    span = hi - lo
    h = min(0.05 / block_s, float(np.min(np.diff(f))))
    n = int(math.ceil(span / h))
    n = max(min(n, 1 << 18), 2)
    h = span / n
    edges = lo + h * np.arange(n + 1)
    # each cell integrated from its own lines (sparse band weights, shared by every row
    # and kept for the next call on the same grid), not as a difference of running sums
    return band_integral(f, g, edges[:-1], edges[1:], rule), lo + 0.5 * h, h


def _block_variance(masses: NDArray, u0: float, h: float, block_s: float) -> NDArray:
    """Var of the T-block mean square from cell masses (module Notes), FFT-based."""
    n = masses.shape[-1]
    nfft = 1 << int(math.ceil(math.log2(2 * n)))
    k = np.arange(n)
    f_diff = np.sinc(k * h * block_s) ** 2  # F_T(k h), k >= 0
    m = np.arange(2 * n - 1)
    f_sum = np.sinc((2 * u0 + m * h) * block_s) ** 2
    flat = masses.reshape(-1, n)
    out = np.empty(flat.shape[0])
    step = max(1, _MAX_FFT_ELEMENTS // nfft)
    # the sum-frequency term F_T(f_j + f_k) only matters where f_j + f_k is within a
    # few 1/T of zero: beyond 20/T its kernel is below 1/(20π)² = 2.5e-4 of the peak,
    # so the autoconvolution needs only the cells below 20/T
    mcut = int(min(n, max(2, math.ceil((20.0 / block_s - u0) / h) + 1)))
    nfft_cut = 1 << int(math.ceil(math.log2(2 * mcut)))
    f_sum_cut = f_sum[: 2 * mcut - 1]
    # Both sums are evaluated in the frequency domain (Parseval), one forward FFT each:
    # Σ_k F(|k|)·r_k over the autocorrelation r = Σ_ω H(ω)|C(ω)|²/N with H the spectrum
    # of the even kernel F(|k|), and Σ_m f_sum[m]·(c*c)_m = Re Σ_ω C_low(ω)² conj(G(ω))/N
    kern = np.zeros(nfft)
    kern[:n] = f_diff
    kern[nfft - n + 1 :] = f_diff[1:][::-1]
    h_diff = _fft.rfft(kern).real * _half_spectrum_weights(nfft) / nfft
    g_sum = np.conj(_fft.rfft(f_sum_cut, nfft_cut)) * _half_spectrum_weights(nfft_cut) / nfft_cut
    for s in range(0, flat.shape[0], step):
        c = flat[s : s + step]
        spec = _fft.rfft(c, nfft, axis=-1)
        term1 = (spec.real**2 + spec.imag**2) @ h_diff
        low = _fft.rfft(c[:, :mcut], nfft_cut, axis=-1)
        low *= low  # Re(C_low² · conj G) by real products: a complex one would run threaded
        out[s : s + step] = term1 + (low.real @ g_sum.real - low.imag @ g_sum.imag)
    return np.clip(out, 0.0, None).reshape(masses.shape[:-1])


def _half_spectrum_weights(nfft: int) -> NDArray[np.float64]:
    """Weights of an rfft half spectrum in a full-spectrum sum (1, 2, …, 2, 1; nfft even)."""
    w = np.full(nfft // 2 + 1, 2.0)
    w[0] = w[-1] = 1.0
    return w


def block_statistics(
    f: ArrayLike,
    psd_weighted: ArrayLike,
    *,
    block_s: float = BLOCK_S,
    method: str = "finite-block",
    rule: str = "trapezoid",
) -> BlockStatistics:
    """Stationary r.m.s. and χ² estimates of the P50/P95 of block r.m.s. values.

    Parameters
    ----------
    f
        Frequency grid, strictly increasing. [Hz]
    psd_weighted
        One-sided (already weighted) acceleration PSD, frequency on the last
        axis, leading axes broadcast. [m² s⁻⁴ Hz⁻¹]
    block_s
        Block length T. [s]
    method
        ``"finite-block"`` (default, exact variance for the block length) or
        ``"asymptotic"`` (ν = 2T(∫G)²/∫G², Bendat & Piersol (2010) ch. 8).
    rule
        Integration rule, ``"trapezoid"`` or ``"bins"``.

    Returns
    -------
    BlockStatistics

    Notes
    -----
    Equivalent-degrees-of-freedom χ² model of the block mean square of a
    stationary Gaussian process (module Notes; Bendat & Piersol (2010) ch. 8).  Checked
    against Monte-Carlo 5-s blocks in tests/comfort/test_comfort_en12299.py.
    """
    fa = as_frequency_grid(f)
    g = as_psd(fa, psd_weighted, "psd_weighted")
    check_rule(rule)
    if method not in _METHODS:
        raise InputError(f"method: unknown method {method!r} (expected one of {_METHODS})")
    if not (isinstance(block_s, Real) and math.isfinite(block_s) and block_s > 0):
        raise InputError(
            f"block_s: block length must be a positive number of seconds ({block_s!r})"
        )
    lo, hi = extent(fa, rule)
    lo = max(lo, 0.0)  # a "bins" grid starting at 0 Hz reaches half a bin below 0
    total = band_integral(fa, g, [lo], [hi], rule)[..., 0]
    if method == "asymptotic":
        sq = band_integral(fa, g * g, [lo], [hi], rule)[..., 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            nu = 2.0 * block_s * total**2 / sq
    else:
        masses, u0, h = _cell_masses(fa, g, block_s, rule)
        var = _block_variance(masses, u0, h, block_s)
        with np.errstate(invalid="ignore", divide="ignore"):
            nu = 2.0 * total**2 / var
    nu = np.where(total > 0, nu, np.inf)
    rms = np.sqrt(total)
    attrs = dict(getattr(psd_weighted, "attrs", None) or {})
    attrs.update(
        {
            "block_s": block_s,
            "percentile_method": f"chi2 equivalent DoF ({method})",
            "units": "m s-2",
            "integration": rule,
        }
    )
    return BlockStatistics(
        rms=rms,
        p50=_chi2_percentile(rms, nu, 0.50),
        p95=_chi2_percentile(rms, nu, 0.95),
        nu=np.asarray(nu, dtype=float),
        block_s=float(block_s),
        method=method,
        attrs=attrs,
    )


def weighted_statistics(
    f: ArrayLike,
    psd: ArrayLike,
    name: str,
    standard: str = "EN 12299",
    *,
    parameter_set: str | WeightingParameters | None = None,
    block_s: float = BLOCK_S,
    method: str = "finite-block",
    rule: str = "trapezoid",
) -> BlockStatistics:
    """Weight a PSD and return :func:`block_statistics` of the weighted PSD.

    Parameters
    ----------
    f
        Frequency grid. [Hz]
    psd
        One-sided acceleration PSD, frequency last. [m² s⁻⁴ Hz⁻¹]
    name, standard, parameter_set
        Weighting selection as for :func:`rideq.comfort.weighting`.
    block_s, method, rule
        As for :func:`block_statistics`.
    """
    wp = weighted_psd(f, psd, name, standard, parameter_set=parameter_set)
    return block_statistics(f, wp, block_s=block_s, method=method, rule=rule)


def _zero_if_none(a: ArrayLike | None) -> NDArray[np.float64]:
    return np.zeros(()) if a is None else np.asarray(a, dtype=float)


def n_mv_index(
    a_xp95: ArrayLike | None, a_yp95: ArrayLike | None, a_zp95: ArrayLike | None
) -> NDArray[np.float64]:
    """N_MV = 6·√(a_XP95² + a_YP95² + a_ZP95²) from floor percentiles.

    Parameters
    ----------
    a_xp95, a_yp95
        95th percentiles of 5-s Wd-weighted r.m.s., x and y, floor; None counts as 0. [m/s²]
    a_zp95
        95th percentile of 5-s Wb-weighted r.m.s., z, floor; None counts as 0. [m/s²]

    Notes
    -----
    EN 12299 mean comfort, standard method, floor (P) [V2] (EN 12299:2009).
    """
    ax, ay, az = (_zero_if_none(a) for a in (a_xp95, a_yp95, a_zp95))
    return 6.0 * np.sqrt(ax**2 + ay**2 + az**2)


def n_va_index(
    a_zp95: ArrayLike | None,
    a_ya95: ArrayLike | None,
    a_za95: ArrayLike | None,
    a_xd95: ArrayLike | None,
) -> NDArray[np.float64]:
    """N_VA = 4·a_ZP95 + 2·√(a_YA95² + a_ZA95²) + 4·a_XD95 (seated, complete method).

    Parameters
    ----------
    a_zp95
        Floor z, Wb, P95. [m/s²]
    a_ya95, a_za95
        Seat pan y (Wd) and z (Wb), P95. [m/s²]
    a_xd95
        Seat back x, Wc, P95. [m/s²]

    Notes
    -----
    [U] EN 12299:2009, not yet checked against the EN 12299 text.
    """
    zp, ya, za, xd = (_zero_if_none(a) for a in (a_zp95, a_ya95, a_za95, a_xd95))
    return 4.0 * zp + 2.0 * np.sqrt(ya**2 + za**2) + 4.0 * xd


def n_vd_index(
    a_xp50: ArrayLike | None,
    a_yp50: ArrayLike | None,
    a_zp50: ArrayLike | None,
    a_yp95: ArrayLike | None,
) -> NDArray[np.float64]:
    """N_VD = 3·√(16 a_XP50² + 4 a_YP50² + a_ZP50²) + 5·a_YP95 (standing, complete method).

    Parameters
    ----------
    a_xp50, a_yp50
        Floor x, y, Wd, P50. [m/s²]
    a_zp50
        Floor z, Wb, P50. [m/s²]
    a_yp95
        Floor y, Wd, P95. [m/s²]

    Notes
    -----
    [U] EN 12299:2009, not yet checked against the EN 12299 text.
    """
    x50, y50, z50, y95 = (_zero_if_none(a) for a in (a_xp50, a_yp50, a_zp50, a_yp95))
    return 3.0 * np.sqrt(16.0 * x50**2 + 4.0 * y50**2 + z50**2) + 5.0 * y95


@dataclass(frozen=True)
class NMVResult:
    """EN 12299 N_MV from floor PSDs.

    Attributes
    ----------
    value
        N_MV on the requested ``basis``. [-]
    p95
        N_MV from the estimated 95th percentiles (the EN definition). [-]
    stationary
        N_MV from the stationary weighted r.m.s. (no percentile). [-]
    basis
        ``"P95"`` or ``"stationary"``.
    statistics
        Per direction (``"x"``, ``"y"``, ``"z"``) the :class:`BlockStatistics`
        of the weighted PSD; missing directions are absent.
    missing
        Directions given as None, counted as 0 (the index is then a lower bound).
    attrs
        Standard, edition, parameter sets, percentile method, flags.
    """

    value: NDArray[np.float64]
    p95: NDArray[np.float64]
    stationary: NDArray[np.float64]
    basis: str
    statistics: dict[str, BlockStatistics]
    missing: tuple[str, ...]
    attrs: dict[str, Any]

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.value, dtype=dtype)

    @property
    def label(self) -> NDArray[np.str_] | str:
        """Comfort-scale label of :attr:`value` ([U], see :func:`comfort_label`)."""
        return comfort_label(self.value)


_DIR_WEIGHTING = DIRECTION_WEIGHTINGS["EN 12299"]


def _directional_stats(
    f: ArrayLike,
    psds: dict[str, ArrayLike | None],
    weightings: dict[str, str],
    parameter_set: str | WeightingParameters | None,
    block_s: float,
    method: str,
    rule: str,
) -> tuple[dict[str, BlockStatistics], tuple[str, ...], dict[str, str]]:
    given = {d: p for d, p in psds.items() if p is not None}
    if not given:
        raise InputError("no PSD given: pass at least one direction")
    out: dict[str, BlockStatistics] = {}
    sets: dict[str, str] = {}
    for d, p in given.items():
        name = weightings[d]
        pset = parameter_set if name == "Wb" else None
        params = weighting_parameters(name, "EN 12299", pset)
        out[d] = weighted_statistics(
            f, p, name, "EN 12299", parameter_set=params, block_s=block_s, method=method, rule=rule
        )
        sets[f"parameter_set_{d}"] = f"{params.name}:{params.parameter_set}"
    try:
        np.broadcast_shapes(*(s.rms.shape for s in out.values()))
    except ValueError:
        shapes = {d: s.rms.shape for d, s in out.items()}
        raise InputError(f"PSDs of the directions do not broadcast: {shapes}") from None
    missing = tuple(d for d, p in psds.items() if p is None)
    return out, missing, sets


def _common_attrs(
    sets: dict[str, str], missing: tuple[str, ...], method: str, block_s: float
) -> dict[str, Any]:
    en = weighting_parameters("Wd", "EN 12299")
    return {
        "standard": "EN 12299",
        "edition": en.edition,
        **sets,
        "block_s": block_s,
        "percentile_method": f"chi2 equivalent DoF ({method})",
        "missing_directions": ",".join(missing),
        "missing_counted_as_zero": int(bool(missing)),
    }


def n_mv(
    f: ArrayLike,
    psd_x: ArrayLike | None = None,
    psd_y: ArrayLike | None = None,
    psd_z: ArrayLike | None = None,
    *,
    basis: str = "P95",
    parameter_set: str | WeightingParameters | None = None,
    block_s: float = BLOCK_S,
    method: str = "finite-block",
    rule: str = "trapezoid",
) -> NMVResult:
    """EN 12299 mean comfort N_MV (standard method, floor) from floor PSDs.

    Parameters
    ----------
    f
        Frequency grid. [Hz]
    psd_x, psd_y, psd_z
        One-sided floor acceleration PSDs (unweighted), frequency last,
        leading axes broadcast; None for a direction the model lacks (counted
        as 0 and listed in ``missing``). [m² s⁻⁴ Hz⁻¹]
    basis
        ``"P95"`` (default, EN definition with χ²-estimated percentiles) or
        ``"stationary"`` for :attr:`NMVResult.value`; both are always returned.
    parameter_set
        EN 12299 Wb parameter set for z (default ``"en12299-analyzer-fit"``, V1;
        ``"en12299-public-codes"`` for Q4 = 0.63, ``"iso8041"`` for the ISO 2631-4 Wb).
    block_s, method, rule
        As for :func:`block_statistics`.

    Returns
    -------
    NMVResult

    Notes
    -----
    N_MV = 6·√((a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²) [V2], EN 12299:2009.
    """
    if basis not in ("P95", "stationary"):
        raise InputError(f"basis: expected 'P95' or 'stationary' (got {basis!r})")
    st, missing, sets = _directional_stats(
        f,
        {"x": psd_x, "y": psd_y, "z": psd_z},
        _DIR_WEIGHTING,
        parameter_set,
        block_s,
        method,
        rule,
    )

    def pick(attr: str) -> list[NDArray | None]:
        return [getattr(st[d], attr) if d in st else None for d in ("x", "y", "z")]

    p95 = n_mv_index(*pick("p95"))
    stationary = n_mv_index(*pick("rms"))
    attrs = _common_attrs(sets, missing, method, block_s)
    attrs.update(
        {
            "long_name": "EN 12299 mean comfort index N_MV (floor)",
            "units": "1",
            "n_mv_basis": "P95 of 5-s r.m.s. (chi2 estimate)"
            if basis == "P95"
            else "stationary r.m.s.",
        }
    )
    return NMVResult(
        value=p95 if basis == "P95" else stationary,
        p95=p95,
        stationary=stationary,
        basis=basis,
        statistics=st,
        missing=missing,
        attrs=attrs,
    )


def n_vd(
    f: ArrayLike,
    psd_x: ArrayLike | None = None,
    psd_y: ArrayLike | None = None,
    psd_z: ArrayLike | None = None,
    *,
    parameter_set: str | WeightingParameters | None = None,
    block_s: float = BLOCK_S,
    method: str = "finite-block",
    rule: str = "trapezoid",
) -> ComfortArray:
    """EN 12299 comfort index standing, complete method, N_VD, from floor PSDs.

    Parameters
    ----------
    f
        Frequency grid. [Hz]
    psd_x, psd_y, psd_z
        One-sided floor acceleration PSDs; None counts as 0 (flagged in
        attrs). [m² s⁻⁴ Hz⁻¹]
    parameter_set, block_s, method, rule
        As for :func:`n_mv`.

    Returns
    -------
    ComfortArray
        N_VD [-]; attrs carry ``confidence = "[U] not yet checked against the standard text"``.

    Notes
    -----
    [U] N_VD = 3·√(16 a_XP50² + 4 a_YP50² + a_ZP50²) + 5·a_YP95, EN 12299:2009.
    """
    st, missing, sets = _directional_stats(
        f,
        {"x": psd_x, "y": psd_y, "z": psd_z},
        _DIR_WEIGHTING,
        parameter_set,
        block_s,
        method,
        rule,
    )

    def get(d: str, attr: str) -> NDArray | None:
        return getattr(st[d], attr) if d in st else None

    value = n_vd_index(get("x", "p50"), get("y", "p50"), get("z", "p50"), get("y", "p95"))
    attrs = _common_attrs(sets, missing, method, block_s)
    attrs.update(
        {"long_name": "EN 12299 comfort index standing N_VD", "units": "1", "confidence": UNCHECKED}
    )
    return ComfortArray(value, attrs)


def n_va(
    f: ArrayLike,
    psd_floor_z: ArrayLike | None = None,
    psd_seat_y: ArrayLike | None = None,
    psd_seat_z: ArrayLike | None = None,
    psd_back_x: ArrayLike | None = None,
    *,
    parameter_set: str | WeightingParameters | None = None,
    block_s: float = BLOCK_S,
    method: str = "finite-block",
    rule: str = "trapezoid",
) -> ComfortArray:
    """EN 12299 comfort index seated, complete method, N_VA, from PSDs.

    Parameters
    ----------
    f
        Frequency grid. [Hz]
    psd_floor_z
        Floor vertical PSD (Wb). [m² s⁻⁴ Hz⁻¹]
    psd_seat_y, psd_seat_z
        Seat-pan lateral (Wd) and vertical (Wb) PSDs. [m² s⁻⁴ Hz⁻¹]
    psd_back_x
        Seat-back longitudinal PSD (Wc). [m² s⁻⁴ Hz⁻¹]
    parameter_set, block_s, method, rule
        As for :func:`n_mv`.

    Returns
    -------
    ComfortArray
        N_VA [-]; attrs flag missing inputs (counted as 0) and the [U] status.

    Notes
    -----
    [U] N_VA = 4·a_ZP95 + 2·√(a_YA95² + a_ZA95²) + 4·a_XD95, EN 12299:2009.
    """
    psds = {"zp": psd_floor_z, "ya": psd_seat_y, "za": psd_seat_z, "xd": psd_back_x}
    wmap = {"zp": "Wb", "ya": "Wd", "za": "Wb", "xd": "Wc"}
    st, missing, sets = _directional_stats(f, psds, wmap, parameter_set, block_s, method, rule)
    vals = [st[k].p95 if k in st else None for k in ("zp", "ya", "za", "xd")]
    attrs = _common_attrs(sets, missing, method, block_s)
    attrs.update(
        {"long_name": "EN 12299 comfort index seated N_VA", "units": "1", "confidence": UNCHECKED}
    )
    return ComfortArray(n_va_index(*vals), attrs)


def comfort_label(n: ArrayLike) -> NDArray[np.str_] | str:
    """Comfort-scale label for N_MV / N_VA / N_VD values.

    Parameters
    ----------
    n
        Comfort index values. [-]

    Returns
    -------
    str or ndarray of str
        ``"very comfortable"`` (N < 1), ``"comfortable"`` (1-2), ``"medium"``
        (2-4), ``"uncomfortable"`` (4-5), ``"very uncomfortable"`` (≥ 5).

    Notes
    -----
    [U] scale from EN 12299:2009 (``data/comfort/en12299.toml``), not yet
    checked against the standard text.
    """
    scale = load_table("en12299.toml")["scale"]
    lower = np.asarray(scale["lower"], dtype=float)
    labels = np.asarray(scale["label"])
    arr = np.asarray(n, dtype=float)
    if np.isnan(arr).any():
        raise InputError("n: comfort index is NaN")
    idx = np.clip(np.searchsorted(lower, arr, side="right") - 1, 0, len(labels) - 1)
    out = labels[idx]
    return str(out) if out.ndim == 0 else out


def p_ct(
    lateral_acceleration: ArrayLike,
    lateral_jerk: ArrayLike,
    roll_velocity_deg_s: ArrayLike,
    posture: str = "standing",
) -> ComfortArray:
    """EN 12299 comfort on curve transitions, P_CT (percentage of dissatisfied).

    Parameters
    ----------
    lateral_acceleration
        Carbody lateral acceleration ÿ in the transition. [m/s²]
    lateral_jerk
        Lateral jerk y⃛. [m/s³]
    roll_velocity_deg_s
        Carbody roll velocity φ̇. [deg/s]
    posture
        ``"standing"`` or ``"seated"``.

    Returns
    -------
    ComfortArray
        P_CT [%].

    Notes
    -----
    [U] P_CT = max[A·ÿ + B·y⃛ − C, 0] + D·φ̇^E [%], constants from
    EN 12299:2009 (``data/comfort/en12299.toml``).  docs/design.md writes a
    leading factor 100, which would give thousands of percent for ordinary
    transitions; the data file's ``factor`` (1) is used instead and the
    choice is recorded there.  Only the formula is
    implemented: how the standard derives ÿ, y⃛ and φ̇ from the signals
    (windows, filters) is not.
    """
    table = load_table("en12299.toml")["p_ct"]
    if posture not in ("standing", "seated"):
        raise InputError(f"posture: expected 'standing' or 'seated' (got {posture!r})")
    c = table[posture]
    acc = np.abs(np.asarray(lateral_acceleration, dtype=float))
    jerk = np.abs(np.asarray(lateral_jerk, dtype=float))
    roll = np.abs(np.asarray(roll_velocity_deg_s, dtype=float))
    core = np.maximum(c["a"] * acc + c["b"] * jerk - c["c"], 0.0) + c["d"] * roll ** c["e"]
    value = float(table["factor"]) * core
    return ComfortArray(
        value,
        {
            "standard": "EN 12299",
            "units": "%",
            "posture": posture,
            "long_name": "EN 12299 P_CT",
            "confidence": UNCHECKED,
        },
    )
