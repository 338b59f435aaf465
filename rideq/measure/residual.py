"""Model prediction on the measured lines, residuals, error metrics and features.

Definitions (used everywhere in rideq's calibration):

* **Residual** at line k: r_k = 10·log10(Ŝ_k / M_k) [dB], Ŝ the measured Welch
  estimate, M the model's *expected* Welch estimate (the model PSD through the
  same window kernel, :func:`rideq.measure.estimate.expected_welch`); its
  standard deviation from the estimate alone is σ_k = 4.343·√(2/ν_k) dB.
* **Log-spectral distance** over a band [f_lo, f_hi] (default 0.5–20 Hz), equal
  weight per fraction of an octave:

      LSD = √( Σ_k w_k r_k² / Σ_k w_k ),   w_k = log2((f_k + Δf/2)/(f_k − Δf/2)),

  the sum over the lines in the band, w_k the width of line k in octaves.
* **Weighted r.m.s. error**: |a_w,model − a_w,meas| / a_w,meas with a_w the
  r.m.s. of the measured / expected spectra over the band, weighted with Wb (z)
  or Wd (y) of EN 12299.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import special

from ..coupling import coupled_response, receptance
from ..excitation import input_psds, track_response, wheel_line_powers
from ..response import frequency_response
from .estimate import (
    WelchEstimate,
    band_edges,
    expected_bands,
    expected_welch,
    welch_grid,
    welch_smear,
)
from .peaks import find_peaks

__all__ = [
    "MeasuredSpectrum",
    "octave_weights",
    "log_spectral_distance",
    "weighted_rms_error",
    "predict",
    "Features",
    "residual_features",
    "speed_scaling_families",
    "floor_density",
    "goodness_of_fit",
    "effective_dof",
    "gamma_sf",
    "MODEL_FORM_DB",
    "comb_wavelengths",
    "LINE_CORRELATION",
]

ENBW_BINS = 1.5
"""Equivalent noise bandwidth of the Hann window in bins: adjacent Welch lines
are correlated, about one independent value per 1.5 lines."""


@dataclass
class MeasuredSpectrum:
    """One measured spectrum and what the model needs to predict it.

    Attributes
    ----------
    estimate : the Welch estimate of the record
    speed : vehicle speed [m/s]
    position : sensor point (x, y, z) on the carbody [m]; z None = the vehicle's floor
    direction : ``"z"`` or ``"y"``
    name : label (file name)
    """

    estimate: WelchEstimate
    speed: float
    position: tuple[float, float, float]
    direction: str = "z"
    name: str = ""
    meta: dict = field(default_factory=dict)

    def band(self, band: tuple[float, float]) -> np.ndarray:
        """Boolean mask of the lines inside the band [Hz]."""
        f = self.estimate.frequency
        return (f >= band[0]) & (f <= band[1]) & (f > 0)

    def weights(self, mask: np.ndarray) -> np.ndarray:
        """Width in octaves of each selected line (1/3 per one-third-octave band)."""
        f = self.estimate.frequency[mask]
        if self.estimate.is_bands:
            return np.full(f.shape, 1.0 / 3.0)
        return octave_weights(f, self.estimate.resolution)


def octave_weights(f: np.ndarray, df: float) -> np.ndarray:
    """Width of each line in octaves, log2((f + Δf/2)/(f − Δf/2)) [-]."""
    f = np.asarray(f, dtype=float)
    return np.log2((f + df / 2) / np.maximum(f - df / 2, df / 4))


def log_spectral_distance(
    f: np.ndarray,
    measured: np.ndarray,
    model: np.ndarray,
    df: float | None = None,
    offset_db: float = 0.0,
    weights: np.ndarray | None = None,
) -> float:
    """LSD [dB] of the module definition (lines already restricted to the band).

    ``weights`` overrides the line widths in octaves (e.g. 1/3 per band)."""
    r = 10 * np.log10(measured / model) - offset_db
    w = octave_weights(f, df) if weights is None else np.asarray(weights, dtype=float)
    return float(np.sqrt(np.sum(w * r**2) / np.sum(w)))


def weighted_rms_error(
    f: np.ndarray,
    measured: np.ndarray,
    model: np.ndarray,
    direction: str = "z",
    bands: bool = False,
) -> float:
    """|a_w,model − a_w,meas| / a_w,meas with Wb (z) / Wd (y), EN 12299 [-].

    With ``bands`` the inputs are one-third-octave band powers and the weighting
    is applied at the band centres (ISO 2631-1 band method)."""
    from ..comfort import weighted_rms, weighting

    name = "Wb" if direction == "z" else "Wd"
    if bands:
        w2 = np.abs(weighting(f, name, standard="EN 12299")) ** 2
        a_meas, a_model = np.sqrt(np.sum(w2 * measured)), np.sqrt(np.sum(w2 * model))
        return float(abs(a_model - a_meas) / a_meas)
    a_meas = float(weighted_rms(f, measured, name, standard="EN 12299"))
    a_model = float(weighted_rms(f, model, name, standard="EN 12299"))
    return abs(a_model - a_meas) / a_meas


def predict(
    vehicle,
    track,
    meas: MeasuredSpectrum,
    lines: np.ndarray,
    output: str | None = None,
    base_psd=None,
    cache: dict | None = None,
    coupling: dict | None = None,
) -> np.ndarray:
    """The model's expected Welch estimate at ``lines`` for a measurement.

    ``output`` names an attachment output to use instead of the carbody floor
    point (a seat-mounted sensor).  ``base_psd`` (callable f → PSD) switches to
    transmissibility mode: the prediction is |T|²·S_base with T the response of
    the output to a unit floor motion — the track is then ignored.

    ``cache``: a dict owned by the caller for one (vehicle, random track part,
    measurement, lines): the assembled system and the expected estimate of the
    random part are kept there, so a track-side effect (periodic components,
    out-of-round wheels: the vehicle and the random spectrum unchanged) only adds
    its lines through the response at their own frequencies.

    ``coupling``: a dict owned by the caller for one (baseline vehicle,
    measurement, lines), ``{"vehicle": baseline}``: the random part of a vehicle
    that differs from the baseline by a few elements or DOFs is then computed by
    receptance coupling from the baseline's receptances (:mod:`rideq.coupling`,
    kept in the dict) instead of the engine — without the engine's accuracy
    check, for the evaluations inside a fit; the engine is used whenever
    coupling does not apply.
    """
    if cache is not None and "random" in cache:
        lin, row, random_part = cache["lin"], cache["row"], cache["random"]
        return random_part + _line_part(lin, track, row, meas, lines)
    x, y, z = meas.position
    z = vehicle.floor_height() if z is None else z
    lin = vehicle.assemble(meas.speed, {"sensor": (x, y, z)})
    name = output or f"{vehicle.family.carbody}.sensor.{meas.direction}"
    row = lin.outputs[[lin.output_index(name)]]

    if base_psd is not None:
        floor = lin.outputs[[lin.output_index(f"{vehicle.family.carbody}.sensor.{meas.direction}")]]

        def model_psd(fg):
            resp = frequency_response(lin, fg, "acceleration", rows=np.vstack([row, floor]))
            h = sum(resp.values())  # the ratio is independent of the track's type mix
            t = h[:, 0] / np.where(np.abs(h[:, 1]) > 0, h[:, 1], 1.0)
            return np.abs(t) ** 2 * base_psd(fg)

        if meas.estimate.is_bands:  # seat band powers: ∫|T|²·G_floor over each band
            return expected_bands(model_psd, np.asarray(lines, dtype=float))
        # the floor estimate is already smeared by the same window: T is smooth, so
        # |T|²·Ŝ_floor line by line is the like-with-like prediction
        return model_psd(np.asarray(lines, dtype=float))

    random_part = None
    if coupling is not None:
        random_part = _coupled_part(coupling, lin, row, track, meas, lines)
    if random_part is None:
        random = track.without_periodic()  # the lines go through the kernel (_line_part)
        random_part = _engine_part(lin, row, random, meas, lines, checked=coupling is None)
    if cache is not None:
        cache.update(lin=lin, row=row, random=random_part)
    return random_part + _line_part(lin, track, row, meas, lines)


def _engine_part(lin, row, random, meas: MeasuredSpectrum, lines, checked=True) -> np.ndarray:
    """Expected estimate of the random part through the sweep kernel; with
    ``checked=False`` (the evaluations inside a fit, where receptance coupling does
    not apply) without its a-posteriori accuracy check, as coupling itself — the
    trial's stability still decided (NaN without); every reported number is
    computed ``checked``."""

    def model_psd(fg):
        # the sweep kernel itself (NaN, never a finite wrong number, if the model is
        # unstable or, checked, its solve fails the accuracy check)
        fg = np.asarray(fg, dtype=float)
        return track_response(lin, random, fg, rows=row, check=checked).psd[0]

    return expected_welch(model_psd, lines, meas.estimate)


def _coupled_part(coupling: dict, lin, row, track, meas: MeasuredSpectrum, lines):
    """Expected estimate of the random part of ``track`` by receptance coupling on the
    baseline of ``coupling`` (None when it does not apply: one-third-octave bands, a
    modification that is not low-rank, an unstable trial …).

    The output PSD is formed as the engine forms it: G = Σ_k |ω² Y_k|² S_k over
    the irregularity types (wheel delays in Y_k), S_k the input PSDs of
    :func:`rideq.excitation.input_psds` of the random part (kept in ``coupling`` for
    the same track object, speed and types: the trials of a fit share them)."""
    grid = welch_grid(lines, meas.estimate)
    if grid is None:
        return None
    if "base" not in coupling:
        v0 = coupling["vehicle"]
        x, y, z = meas.position
        z = v0.floor_height() if z is None else z
        coupling["base"] = receptance(v0.assemble(meas.speed, {"sensor": (x, y, z)}), grid)
    base = coupling["base"]
    if base is None or base.w.size != grid.size:
        return None
    Y = coupled_response(base, lin, row)
    if Y is None:
        return None
    kept = coupling.get("psds")
    if kept is None or kept[0] is not track or kept[1] != (lin.speed, lin.kinds, grid.size):
        kept = coupling["psds"] = (
            track,  # (held: its id cannot be re-used while kept)
            (lin.speed, lin.kinds, grid.size),
            input_psds(lin, track.without_periodic(), grid),
        )
    S = kept[2]
    g = np.zeros(grid.size)
    for i, k in enumerate(base.kinds):
        if k in S:
            g += (Y[i, 0].real ** 2 + Y[i, 0].imag ** 2) * S[k]
    return welch_smear(g * base.w**4, lines, meas.estimate)


def _line_part(lin, track, row, meas: MeasuredSpectrum, lines) -> np.ndarray:
    """Expected estimate of the deterministic lines alone: the track's periodic
    components (joints, welds), each through the response at its own frequency,
    and the per-wheel lines."""
    lines_comp: list[tuple[float, float]] = []
    f_top = float(np.max(lines)) + 8 * meas.estimate.resolution
    # a piece of a run at varying speed: its lines are spread over the speeds it spans
    vlo, vhi = meas.meta.get("speed_range_m_s", (meas.speed, meas.speed))
    speeds = np.linspace(vlo, vhi, 5) if vhi > vlo else [meas.speed]
    for kind in lin.kinds:
        comp = (
            [(f, p / len(speeds)) for v in speeds for f, p in track.lines(kind, v, f_top)]
            if kind in track.types
            else []
        )
        if comp:
            f0, inv = np.unique([c[0] for c in comp], return_inverse=True)
            h = frequency_response(lin, f0, "acceleration", rows=row)[kind][inv, 0]
            lines_comp += [(f, p * abs(hk) ** 2) for (f, p), hk in zip(comp, h, strict=True)]
    lines_comp += _wheel_lines(lin, track, row, speeds, f_top)
    if not lines_comp:
        return np.zeros(np.shape(lines))
    return expected_welch(
        lambda fg: np.zeros(np.shape(fg)), lines, meas.estimate, line_components=lines_comp
    )


def _wheel_lines(lin, track, row, speeds, f_max: float) -> list[tuple[float, float]]:
    """Per-wheel lines (out-of-round wheels) at the sensor, spread over ``speeds``
    (a run at varying speed spends equal time at each)."""
    if track is None or not track.wheel_periodic:
        return []
    return [
        (f0, float(p[0]) / len(speeds))
        for v in speeds
        for f0, p in wheel_line_powers(lin, track, f_max, row, speed=v)
    ]


def floor_density(est: WelchEstimate):
    """The floor record of transmissibility mode as a PSD callable f [Hz] → [unit²/Hz]:
    Welch or PSD lines interpolated, one-third-octave band powers spread evenly
    over their exact bands (IEC 61260-1 edges)."""
    if not est.is_bands:
        return lambda f, _f=est.frequency, _g=est.psd: np.interp(f, _f, _g)
    lo, hi = band_edges(est.frequency)
    dens = est.psd / (hi - lo)

    def psd(f):
        f = np.asarray(f, dtype=float)
        i = np.clip(np.searchsorted(hi, f), 0, lo.size - 1)
        return np.where((f >= lo[i]) & (f <= hi[i]), dens[i], 0.0)

    return psd


#: Correlation of the PSD estimates of lines j bins apart, |Σw²e^{-i2πjn/N}|²/(Σw²)², for
#: the Hann window: 4/9 at one bin, 1/36 at two, 0 beyond (Welch 1967; Harris 1978).
LINE_CORRELATION = {"hann": (4 / 9, 1 / 36)}


#: Model-form allowance of the goodness-of-fit test [dB r.m.s. per line]: a linear
#: frequency-domain model of a vehicle is not expected to match a record more
#: closely than this, however long the record (a stated allowance, not fitted).
MODEL_FORM_DB = 0.5


def gamma_sf(x: float, shape: float, scale: float) -> float:
    """P(X ≥ x) for X Gamma-distributed with ``shape`` and ``scale``: Q(shape, x/scale),
    the regularised upper incomplete gamma function (``scipy.stats.gamma.sf``)."""
    return float(special.gammaincc(shape, x / scale))


def effective_dof(dof, model_db: float = MODEL_FORM_DB) -> np.ndarray:
    """ν_eff with Var ln(χ²_ν_eff/ν_eff) = Var ln(χ²_ν/ν) + (model_db·ln10/10)²:
    ψ'(ν_eff/2) = ψ'(ν/2) + s² solved by Newton on ln a (ψ' decreasing, convex).

    A record's lines share a few distinct ν (the Welch ν, half of it at the mean
    and Nyquist lines): the equation is solved once per distinct value."""
    nu = np.asarray(dof, dtype=float)
    s2 = (model_db * math.log(10) / 10) ** 2
    if s2 == 0:
        return nu
    values, inverse = np.unique(nu, return_inverse=True)
    target = special.polygamma(1, values / 2) + s2
    a = np.maximum(1 / target, 0.05)  # ψ'(a) ≈ 1/a for large a
    for _ in range(60):
        f = special.polygamma(1, a) - target
        a = np.clip(a - f / special.polygamma(2, a), 1e-3, None)
    return (2 * a)[inverse].reshape(nu.shape)


def goodness_of_fit(
    measured, expected, dof, window: str = "hann", n_params: int = 0, model_db: float = 0.0
) -> dict:
    """Deviance test of a predicted spectrum against a Welch (or band) estimate.

    Every line of an estimate with ν degrees of freedom is Ŝ = μ·χ²_ν/ν, i.e.
    Gamma with shape a = ν/2 and mean μ.  The deviance (twice the log-likelihood
    ratio against the saturated model) of line k is d_k = ν_k (x_k − 1 − ln x_k),
    x_k = Ŝ_k/μ_k; under the model E[d] = ν (ln a − ψ(a)) and
    Var[d] = ν² (ψ'(a) − 1/a) exactly.  Adjacent Hann lines are correlated (PSD
    correlation ρ_j, :data:`LINE_CORRELATION`), and d is quadratic in x − 1, so
    Var[Σd] = Σ Var[d] · (1 + 2 Σ_j ρ_j²).  The sum D = Σ d_k is referred to a
    Gamma distribution with that mean (less one per fitted parameter) and
    variance: p = P(D' ≥ D).  Bands and PSD files are taken as independent lines.

    Unlike a threshold on the log-spectral distance, the test's size does not
    depend on the record length: a longer record has more degrees of freedom
    per line, and the statistic's null distribution scales with them.
    ``model_db`` adds a model-form allowance [dB r.m.s. per line] to the lines'
    own log scatter (ν replaced by :func:`effective_dof`).

    Returns dict(deviance, expected, sd, p_value, lines) [-].
    """
    S = np.asarray(measured, dtype=float)
    mu = np.maximum(np.asarray(expected, dtype=float), 1e-300)
    nu = np.broadcast_to(np.asarray(dof, dtype=float), S.shape)
    if model_db:
        nu = effective_dof(nu, model_db)
    x = S / mu
    d = nu * (x - 1 - np.log(x))
    a = nu / 2
    mean = nu * (np.log(a) - special.digamma(a))
    var = nu**2 * (special.polygamma(1, a) - 1 / a)
    rho = LINE_CORRELATION.get(window, ())
    infl = 1 + 2 * sum(r**2 for r in rho)
    m = max(float(np.sum(mean)) - n_params, 1.0)
    v = float(np.sum(var)) * infl
    D = float(np.sum(d))
    # Gamma with mean m and variance v: shape m²/v, scale v/m
    p = gamma_sf(D, m * m / v, v / m)
    return {"deviance": D, "expected": m, "sd": math.sqrt(v), "p_value": p, "lines": int(S.size)}


@dataclass
class Features:
    """Significant features of a residual (dB) spectrum.

    ``level_db`` weighted mean residual; ``slope_db_per_octave`` weighted
    regression slope on log2 f; ``peaks`` and ``dips``: lists of
    dict(frequency_hz, height_db, width_hz) of excursions above ``threshold_db``.
    """

    level_db: float
    level_sigma_db: float
    slope_db_per_octave: float
    peaks: list[dict]
    dips: list[dict]
    threshold_db: float

    def frequencies(self, n: int = 3) -> list[float]:
        """Frequencies of the n largest peaks and dips, largest first [Hz]."""
        items = sorted(self.peaks + self.dips, key=lambda d: -abs(d["height_db"]))
        return [d["frequency_hz"] for d in items[:n]]

    def as_dict(self) -> dict:
        return {
            "level_db": self.level_db,
            "level_sigma_db": self.level_sigma_db,
            "slope_db_per_octave": self.slope_db_per_octave,
            "peaks": self.peaks,
            "dips": self.dips,
            "threshold_db": self.threshold_db,
        }


def residual_features(
    f: np.ndarray, r_db: np.ndarray, sigma_db: np.ndarray, df: float, min_db: float = 2.0
) -> Features:
    """Level, slope, peaks and dips of a residual spectrum.

    A peak (dip) is significant when its prominence exceeds max(min_db, 4σ),
    σ the per-line residual standard deviation smoothed over three lines.
    """
    w = octave_weights(f, df)
    level = float(np.sum(w * r_db) / np.sum(w))
    n_eff = max(1.0, (np.sum(w) ** 2 / np.sum(w**2)) / ENBW_BINS)
    level_sigma = float(np.sqrt(np.sum(w * sigma_db**2) / np.sum(w) / n_eff))
    lf = np.log2(f)
    A = np.vstack([np.ones_like(lf), lf]).T * np.sqrt(w)[:, None]
    coef = np.linalg.lstsq(A, r_db * np.sqrt(w), rcond=None)[0]
    smooth = np.convolve(r_db - level, np.ones(3) / 3, mode="same")
    thr = float(max(min_db, 4 * np.median(sigma_db) / np.sqrt(3)))
    out = {}
    for sign, key in ((1, "peaks"), (-1, "dips")):
        idx, props = find_peaks(sign * smooth, prominence=thr, width=1)
        out[key] = [
            {
                "frequency_hz": float(f[i]),
                "height_db": float(sign * props["prominences"][j]),
                "width_hz": float(props["widths"][j] * df),
            }
            for j, i in enumerate(idx)
        ]
    return Features(level, level_sigma, float(coef[1]), out["peaks"], out["dips"], thr)


def speed_scaling_families(
    features: list[tuple[float, Features]], rtol: float = 0.03
) -> list[dict]:
    """Peaks whose frequency scales with speed across measurements (f/V constant).

    ``features``: (speed [m/s], Features) per measurement.  Returns families
    dict(wavelength_m, members=[(speed, frequency)]) with ≥ 2 speeds, the
    signature of a periodic track irregularity (λ = V/f), as opposed to
    structural peaks whose frequency stays put.
    """
    pts = [(v, p["frequency_hz"]) for v, feat in features for p in feat.peaks]
    fams: list[dict] = []
    used = set()
    for i, (v, f) in enumerate(pts):
        if i in used:
            continue
        lam = v / f
        members = [(v, f)]
        for j, (v2, f2) in enumerate(pts):
            if j != i and j not in used and abs(v2 - v) > 1e-6 and abs(v2 / f2 - lam) < rtol * lam:
                members.append((v2, f2))
                used.add(j)
        if len({round(m[0], 6) for m in members}) >= 2:
            used.add(i)
            fams.append(
                {"wavelength_m": float(np.mean([a / b for a, b in members])), "members": members}
            )
    return fams


def comb_scan(lines, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Harmonic-sum (comb) scan of residual spectra over the wavelength λ [m].

    ``lines``: (speed V [m/s], frequencies [Hz], residual [dB], σ [dB]) per
    measurement.  For every λ of a logarithmic grid fine enough that the highest
    harmonic in the band moves by less than half a line between grid points,
    the matched-filter score Z(λ) = Σ r(n·V/λ) / (σ √N) sums the residual at the
    N harmonics n·V/λ inside the band (r taken as the larger of the two nearest
    lines: a line between two bins leaks into both).  A line train of period λ
    scores √N·h/σ; its sub-harmonic 2λ (half its teeth on lines) √(N/2)·h/σ, its
    super-harmonic λ/2 as much unless the odd harmonics are missing — so the
    scan compares λ, 2λ, λ/2 by their odd harmonics.  Returns (λ, Z).
    """
    if hi <= lo or not lines:
        return np.zeros(0), np.zeros(0)
    rel = min(
        0.5 * float(np.median(np.diff(f))) / float(f.max()) for _, f, _, _ in lines if f.size > 2
    )
    lam = np.exp(np.arange(math.log(lo), math.log(hi), max(rel, 1e-4)))
    num = np.zeros(lam.size)
    cnt = np.zeros(lam.size)
    for V, f, r, sigma in lines:
        if f.size < 3:
            continue
        n_max = int(f.max() * hi / V) + 1
        n = np.arange(1, n_max + 1)
        fn = n[None, :] * V / lam[:, None]
        ok = (fn >= f.min()) & (fn <= f.max())
        i = np.clip(np.searchsorted(f, fn), 1, f.size - 1)
        val = np.maximum(r[i - 1], r[i]) - _max2_bias(sigma)
        num += np.sum(np.where(ok, val / sigma, 0.0), axis=1)
        cnt += ok.sum(axis=1)
    Z = np.where(cnt > 0, num / np.sqrt(np.maximum(cnt, 1)), 0.0)
    return lam, Z


def _max2_bias(sigma: float) -> float:
    """Mean of the larger of two adjacent Hann lines' dB scatter (correlation 4/9 of
    the PSDs, ≈ 2/3 of the dB values): E max = σ·√((1 − ρ)/π) [dB]."""
    return sigma * math.sqrt((1 - 2 / 3) / math.pi)


def comb_wavelengths(lines, lo: float, hi: float, n: int = 3, z_min: float = 4.0) -> list[float]:
    """Wavelengths of the strongest line trains in the residual [m]: the ``n``
    largest local maxima of the comb scan (:func:`comb_scan`) with Z > ``z_min``,
    3 % apart, each with its sub- and super-harmonic 2λ and λ/2 (the fit decides
    between them); empty when nothing stands out."""
    lam, Z = comb_scan(lines, lo, hi)
    if lam.size < 3:
        return []
    idx, _ = find_peaks(Z, height=z_min)
    picks: list[float] = []
    for i in idx[np.argsort(-Z[idx])]:
        if all(abs(lam[i] / p - 1) > 0.03 for p in picks):
            picks.append(float(lam[i]))
        if len(picks) == n:
            break
    out: list[float] = []
    for p in picks:
        for q in (p, 2 * p, p / 2):
            if lo <= q <= hi and all(abs(q / o - 1) > 0.01 for o in out):
                out.append(round(q, 4))
    return out
