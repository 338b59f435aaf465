"""Close the loop: residual → candidate effects → fit → selection → verdict.

For a set of measured spectra of one vehicle (several speeds or positions may
be combined), every candidate effect of the library
(:mod:`rideq.effects`) is fitted by bounded least squares on the dB
residual of the lines in the analysis band, weighted by their width in octaves
(the weights of the log-spectral distance).  Every hypothesis, "no effect"
included, fits three nuisances, profiled out by a small Gauss–Newton fit at
every evaluation: a track level c and a slope β on the wavenumber (a real
track never follows the declared spectrum exactly) and a white sensor-noise
floor N, prediction = c·(Ω/Ω_ref)^β·M + N, Ω = 2πf/V (reported as
``track_level``, ``track_slope_db_per_octave`` = 10·log10(2)·β and
``noise_floor_psd``).

Model-validity band: the declared track spectrum is zero outside its
wavelength band [λ_min, λ_max], so at speed V lines below V/λ_max (plus three
lines of window leakage) are not comparable; they are dropped and the band
used and the reason are recorded (``band_hz``, ``band_reason``).  Lines of
instrument artefacts (:mod:`rideq.measure.artefacts`: 16.7/50/60 Hz and
harmonics) are excluded from the fit and listed in ``artefacts``.

Significance: BIC = n_eff·ln(RSS/Σw) + k·ln(n_eff) with RSS = Σ w r², n_eff
the number of independent lines (Σw)²/Σw² / 1.5 (Hann lines are correlated
over its 1.5-bin noise bandwidth) and k the number of fitted parameters
including the nuisances.  An effect is significant if it lowers the BIC of
the model it is added to by more than ``threshold`` (default 10: "very
strong" evidence, Kass & Raftery 1995).

Several effects: forward selection.  After the best significant effect every
applicable effect is fitted again *on top of it* (starting points from the
new residual), the best is kept if significant by the same test, and so on
(at most :data:`MAX_EFFECTS`).

Verdict: consistency is a goodness-of-fit test that knows the estimator's
statistics (:func:`rideq.measure.residual.goodness_of_fit`: the deviance of
the Welch lines against a Gamma(ν/2) law, Hann-line correlation included), at
the level ``alpha`` (default 5 %).  ``"explained"``: nothing significant and
the declared model (with its nuisances) consistent; ``"effect"``: at least one
effect significant *and* the final model consistent; ``"unexplained"``:
otherwise — then ``effect``/``effects`` are empty and the best candidates are
listed with why each fails.  The test's size does not depend on the record
length, so neither does the verdict (a threshold on the log-spectral distance
against the estimation floor F ∝ 1/√T did).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .._cluster import resolve_client
from .._progress import report
from ..coupling import touched_dofs
from ..effects import FitContext, applicable, apply_effect, get_effect
from ..errors import InputError
from ..model.assembler import reuse_stamps
from ..model.system import coupled_blocks
from .artefacts import exclusion_mask, spectrum_lines
from .residual import (
    ENBW_BINS,
    MODEL_FORM_DB,
    MeasuredSpectrum,
    comb_wavelengths,
    gamma_sf,
    goodness_of_fit,
    log_spectral_distance,
    predict,
    residual_features,
    speed_scaling_families,
    weighted_rms_error,
)

__all__ = [
    "Candidate",
    "CalibrationResult",
    "calibrate",
    "calibrate_fleet",
    "validity_band",
    "DEFAULT_BAND",
    "VERDICTS",
    "ALPHA",
    "MAX_EFFECTS",
]

DEFAULT_BAND = (0.5, 20.0)

#: Level of the goodness-of-fit test of the verdict (probability of calling a
#: correct model inconsistent).
ALPHA = 0.05
#: Most effects forward selection keeps.
MAX_EFFECTS = 3
#: Why a fit was stopped before convergence (its BIC is then an upper bound): it
#: could no longer become significant, or no longer come within
#: :data:`INDISTINGUISHABLE_IC` of the best candidate of its step (the one kept).
STOP_REASONS = {
    "significance": "could no longer become significant",
    "leader": "could no longer come within 2 of the best candidate's BIC",
}
#: Stop a fit once it cannot come within :data:`INDISTINGUISHABLE_IC` of the best
#: BIC of its step (False: only the significance stop; the kept effects, their
#: parameters and the verdict are the same either way, tested).
LEADER_STOP = True
#: Candidates listed with why each fails under ``"unexplained"``.
N_BEST = 5


@dataclass
class Candidate:
    """A fitted hypothesis (one effect, on top of ``chain`` already kept)."""

    name: str
    parameters: dict
    uncertainty: dict
    level: float
    rss: float
    bic: float
    delta_ic: float = 0.0
    log_spectral_db: float = float("nan")
    n_params: int = 0
    success: bool = True
    noise: float = 0.0
    slope: float = 0.0  # track-shape exponent β on the wavenumber [-]
    fixed_keys: tuple = ()  # parameters held fixed (reported, not fitted)
    raw: dict = field(default_factory=dict)  # parameters as apply_effect takes them
    chain: tuple = ()  # ((name, raw), …) of the effects it was fitted on top of
    gof: dict = field(default_factory=dict)  # goodness of fit (residual.goodness_of_fit)
    at_bound: tuple = ()  # fitted parameters that ended on a bound
    errors: dict = field(default_factory=dict)  # error after (LSD, weighted r.m.s.)
    #: the fit was stopped when it could no longer matter: the BIC is an upper bound
    #: and the parameters are where it stopped; ``stopped_by`` says why
    #: (:data:`STOP_REASONS`)
    stopped: bool = False
    stopped_by: str = ""
    #: the engine's (checked) expected estimates of this hypothesis, kept from its fit
    #: for its assessment, then dropped (:func:`calibrate`)
    models: list | None = field(default=None, repr=False, compare=False)

    @property
    def slope_db_per_octave(self) -> float:
        """Track-shape slope 10·log10(2)·β [dB/octave]."""
        return 10 * math.log10(2) * self.slope

    @property
    def effects(self) -> tuple:
        """((name, raw parameters), …) of the whole model: the chain and this effect."""
        return self.chain + (((self.name, self.raw),) if self.name != "none" else ())

    def why_not(self, threshold: float, alpha: float) -> str:
        """Why this candidate does not explain the record ("" if it does)."""
        why = []
        if self.delta_ic >= -threshold:
            why.append(f"not significant (dBIC {self.delta_ic:+.1f} > -{threshold:g})")
        p = self.gof.get("p_value")
        if p is not None and p < alpha:
            why.append(
                f"inconsistent with the measurement (deviance {self.gof['deviance']:.0f} "
                f"for {self.gof['expected']:.0f} +- {self.gof['sd']:.0f}, p = {p:.2g})"
            )
        if self.at_bound:
            why.append("ends on the bound of " + ", ".join(self.at_bound))
        if self.stopped:
            why.append("fit stopped once it " + STOP_REASONS[self.stopped_by or "significance"])
        return "; ".join(why)

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "parameters": _jsonable(self.parameters),
            "uncertainty": _jsonable(self.uncertainty),
            "delta_ic": self.delta_ic,
            "log_spectral_db": self.log_spectral_db,
            "track_level": self.level,
            "track_slope_db_per_octave": self.slope_db_per_octave,
            "p_value": self.gof.get("p_value"),
            "error_after": self.errors,
        }


@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate` (see docs/calibration.md §4 for the JSON form).

    ``effect``/``effects`` are set only under the verdict ``"effect"``; the
    best fit is ``best`` in every case (``chosen`` the model the "after"
    numbers are of: the kept effects, or "no effect")."""

    measurements: list[str]
    vehicle: str
    speeds_kmh: list[float]
    band: tuple[float, float]
    before: dict
    after: dict
    significant: bool
    effect: Candidate | None
    candidates: list[Candidate]
    baseline: Candidate
    features: list[dict]
    families: list[dict]
    noise_floor_db: float
    spectra: list[dict] = field(default_factory=list, repr=False)
    bands: list[tuple[float, float]] = field(default_factory=list)
    band_reason: str = ""
    verdict: str = "explained"
    not_applicable: list[dict] = field(default_factory=list)
    remaining: list[dict] = field(default_factory=list)
    #: other variants of the identified effect (another wheelset, element, …) that
    #: fit as well, ΔBIC within :data:`INDISTINGUISHABLE_IC`: the data cannot
    #: tell them from the reported one
    indistinguishable: list[Candidate] = field(default_factory=list)
    #: effects kept by forward selection, in the order they were added (largest
    #: contribution first); empty unless the verdict is "effect"
    effects: list[Candidate] = field(default_factory=list)
    #: significant effects kept, whatever the verdict (for the console/report)
    kept: list[Candidate] = field(default_factory=list)
    #: goodness of fit of the final model and of "no effect"
    gof: dict = field(default_factory=dict)
    artefacts: list[dict] = field(default_factory=list)
    threshold: float = 10.0
    alpha: float = ALPHA

    @property
    def chosen(self) -> Candidate:
        return self.kept[-1] if self.kept else self.baseline

    def as_dict(self) -> dict:
        """The JSON document of ``rideq calibrate --json``."""
        effs = [self._effect_dict(c, i == 0) for i, c in enumerate(self.effects)]
        ch = self.chosen
        return {
            "measurement": (
                self.measurements[0] if len(self.measurements) == 1 else self.measurements
            ),
            "vehicle": self.vehicle,
            "speed_kmh": self.speeds_kmh[0] if len(self.speeds_kmh) == 1 else self.speeds_kmh,
            "band_hz": list(self.bands[0])
            if len(self.bands) == 1
            else [list(b) for b in self.bands],
            "band_reason": self.band_reason,
            "verdict": self.verdict,
            "goodness_of_fit": {"alpha": self.alpha, **_jsonable(self.gof)},
            "error_before": self.before,
            "error_after": self.after,
            "significant": self.significant,
            "effect": effs[0] if effs else None,
            "effects": effs,
            "candidates": [self._candidate_dict(c) for c in self.candidates],
            "artefacts": self.artefacts,
            "track_level": ch.level,
            "track_slope_db_per_octave": ch.slope_db_per_octave,
            "not_applicable": self.not_applicable,
            "remaining_features": self.remaining,
            "noise_floor_psd": ch.noise,
            "noise_floor_db": self.noise_floor_db,
            "residual_features": self.features,
            "speed_scaling_families": self.families,
        }

    def _effect_dict(self, c: Candidate, first: bool) -> dict:
        d = {
            "name": c.name,
            "parameters": _jsonable(c.parameters),
            "uncertainty": _jsonable(c.uncertainty),
            "delta_ic": round(c.delta_ic, 3),
            "error_after": c.errors,
            "p_value": c.gof.get("p_value"),
        }
        if first:
            d["indistinguishable"] = [_jsonable(t.parameters) for t in self.indistinguishable]
        return d

    def _candidate_dict(self, c: Candidate) -> dict:
        d = {
            "name": c.name,
            "delta_ic": round(c.delta_ic, 3),
            "log_spectral_db": round(c.log_spectral_db, 4),
            "parameters": _jsonable(c.parameters),
            "on_top_of": [n for n, _ in c.chain],
            # a stopped fit's delta_ic is an upper bound (STOP_REASONS)
            "fit_stopped": (c.stopped_by or "significance") if c.stopped else None,
        }
        if c.gof:
            d["p_value"] = float(f"{c.gof['p_value']:.4g}")
        if self.verdict != "effect" and c.gof:
            d["why_not"] = c.why_not(self.threshold, self.alpha)
        return d


def _jsonable(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, float | np.floating):
            out[k] = float(f"{float(v):.6g}")
        elif isinstance(v, np.integer):
            out[k] = int(v)
        else:
            out[k] = v
    return out


#: Variants of the best effect whose BIC is within this of the best are reported
#: as indistinguishable (a BIC difference below 2 is "not worth more than a bare
#: mention": Kass & Raftery, J. Am. Stat. Assoc. 90 (1995), section 3.2).
INDISTINGUISHABLE_IC = 2.0

#: The verdicts in words (console and report say the same).
VERDICTS = {
    "explained": "no effect is significant and the declared model is consistent with the "
    "measurement (goodness of fit at 5 %)",
    "effect": "significant effect(s), and the model with them is consistent with the "
    "measurement (goodness of fit at 5 %)",
    "unexplained": "no model of the library is consistent with the measurement: the model "
    "misses something the effect library does not describe",
}

#: Lines of window leakage kept clear of the edge of the track's wavelength band.
EDGE_LINES = 3
#: Largest track-shape slope fitted [dB/octave].
MAX_SLOPE_DB = 9.0


def validity_band(meas: MeasuredSpectrum, track, band) -> tuple[tuple[float, float], str]:
    """The part of ``band`` [Hz] where the declared track spectrum is defined at the
    measurement's speed, and the reason when it is narrower (empty otherwise)."""
    if track is None:
        return tuple(band), ""
    f_lo, f_hi = track.frequency_limits(meas.speed)
    lam_lo, lam_hi = track.wavelength_limits
    if meas.estimate.is_bands:
        lo, hi = f_lo * 2 ** (1 / 6) * (1 + 1e-9), f_hi * 2 ** (-1 / 6)
    else:
        margin = EDGE_LINES * meas.estimate.resolution
        lo, hi = f_lo + margin, f_hi - margin
    new = (max(band[0], lo), min(band[1], hi))
    parts = []
    if new[0] > band[0]:
        parts.append(f"lines below {new[0]:.3g} Hz dropped")
    if new[1] < band[1]:
        parts.append(f"lines above {new[1]:.3g} Hz dropped")
    if not parts:
        return tuple(band), ""
    reason = (
        f"{track.name} is defined for wavelengths {lam_lo:g}-{lam_hi:g} m: at "
        f"{meas.speed * 3.6:g} km/h " + " and ".join(parts)
    )
    return new, reason


class _Problem:
    """Residuals of one hypothesis (a chain of effects) over all measurements."""

    def __init__(self, vehicle, track, spectra, bands, base_psd=None, exclude=None):
        self.vehicle, self.track, self.spectra, self.bands = vehicle, track, spectra, bands
        self.base_psd = base_psd
        exclude = exclude or [()] * len(spectra)
        self.sel = [
            m.band(b) & exclusion_mask(m.estimate, ex)
            for m, b, ex in zip(spectra, bands, exclude, strict=True)
        ]
        self.f = [m.estimate.frequency[s] for m, s in zip(spectra, self.sel, strict=True)]
        self.S = [m.estimate.psd[s] for m, s in zip(spectra, self.sel, strict=True)]
        self.w = [m.weights(s) for m, s in zip(spectra, self.sel, strict=True)]
        self.W = np.concatenate(self.w)
        # shape of a white noise floor in each measurement's units: PSD lines (1) or
        # one-third-octave band powers (bandwidth 0.2316·fc)
        self.noise_shape = [
            0.2316 * f if m.estimate.is_bands else np.ones_like(f)
            for m, f in zip(spectra, self.f, strict=True)
        ]
        self.B = np.concatenate(self.noise_shape)
        self.sqw = np.sqrt(self.W)
        # track-shape regressor: ln of the wavenumber 2πf/V about its weighted mean
        # (none in transmissibility mode, where the track is not modelled)
        if self.W.size:
            lnO = np.concatenate(
                [np.log(2 * np.pi * f / m.speed) for m, f in zip(spectra, self.f, strict=True)]
            )
            self.x = lnO - float(np.sum(self.W * lnO) / np.sum(self.W))
        else:
            self.x = np.zeros(0)
        self.fit_shape = base_psd is None
        n_eff = sum((np.sum(w) ** 2 / np.sum(w**2)) / ENBW_BINS for w in self.w if w.size)
        self.n_eff = float(n_eff)
        self.model_db = MODEL_FORM_DB
        self._cache: dict = {}  # random responses by vehicle-side chain (model())
        self._nuis = None  # (10 log10 Ŝ, bounds of ln N) of nuisance()
        # baseline receptances per measurement for model(fast=True), per baseline: the
        # declared vehicle, or it with the vehicle-side effects of a chain but the last
        self._coupling: dict[tuple, list[dict]] = {}
        self.context = {
            "position_m": spectra[0].position[0],
            "lateral_offset_m": spectra[0].position[1],
        }

    def model(self, chain: tuple = (), fast: bool = False) -> list[np.ndarray]:
        """Expected estimates of the declared model with the effects of ``chain``
        ((name, params), …) applied in order.

        Track-side effects (those that leave the vehicle object as it is: periodic
        track, out-of-round wheels) re-use the cached random response of the
        vehicle-side effects of the chain (``predict(cache=…)``): only their lines
        are computed.

        ``fast``: the last vehicle-side effect of the chain by receptance coupling
        on the model it extends — the declared vehicle with the chain's other
        vehicle-side effects, i.e. the effects kept so far in forward selection
        (``predict(coupling=…)``, :mod:`rideq.coupling`) — for the evaluations inside
        a fit; every reported number is computed with ``fast=False``, by the engine
        with its accuracy check."""
        veh, trk, out = self.vehicle, self.track, None
        vkey = []
        base, base_key = self.vehicle, ()  # the vehicle before the last vehicle-side effect
        for name, params in chain:
            v2, trk, o = apply_effect(veh, trk, name, params, self.context)
            if v2 is not veh:
                base, base_key = veh, tuple(vkey)
                vkey.append((name, tuple(sorted((k, repr(v)) for k, v in params.items()))))
            veh, out = v2, o or out
        fast = fast and veh is not self.vehicle  # the declared model itself: the engine
        key = (tuple(vkey), out, fast)
        slot = self._cache.pop(key, None)
        if slot is None:
            slot = [{} for _ in self.spectra]
        self._cache[key] = slot  # most recent last
        while len(self._cache) > 6:
            self._cache.pop(next(iter(self._cache)))
        coupling = [None] * len(self.spectra)
        if fast:  # a trial couples to the model it extends: the effects kept so far
            coupling = self._coupling.pop(base_key, None) or [{"vehicle": base} for _ in slot]
            self._coupling[base_key] = coupling  # most recent last
            while len(self._coupling) > 2:
                self._coupling.pop(next(iter(self._coupling)))
        return [
            predict(veh, trk, m, f, output=out, base_psd=self.base_psd, cache=c, coupling=cp)
            for m, f, c, cp in zip(self.spectra, self.f, slot, coupling, strict=True)
        ]

    def residual_db(self, models: list[np.ndarray]) -> np.ndarray:
        """Profiled residual 10·log10(Ŝ/(c·g·M + N)) [dB] with the nuisances fitted."""
        return self.nuisance(models)[0]

    def nuisance(self, models: list[np.ndarray]) -> tuple[np.ndarray, float, float, float]:
        """Fit the track level c, shape slope β and noise floor N by Gauss–Newton.

        Minimises Σ w (10 log10 Ŝ − 10 log10(c·e^{βx}·M + N))², x = ln(Ω/Ω_ref);
        N is bounded to [1e-9, 1]·min Ŝ so that it only fills what the model
        leaves empty, |β| to MAX_SLOPE_DB.  Returns (residual [dB], c, N, β).

        Gauss–Newton from the same start for every model (the solution must not
        depend on the evaluation history: on a record the model meets to
        rounding, the BIC compares residuals of 1e-6 dB), to steps below 1e-9.
        """
        if self._nuis is None:
            S = np.concatenate(self.S)
            D = 10 * np.log10(S)
            n_hi = math.log(float(np.min(S / self.B)))
            self._nuis = (D, n_hi, n_hi + math.log(1e-9))
        D, n_hi, n_lo = self._nuis
        M = np.maximum(np.concatenate(models), 1e-300)
        B, x, w = self.B, self.x, self.W
        k10 = 10 / np.log(10)
        u0 = float(np.sum(w * (D - 10 * np.log10(M))) / np.sum(w)) / k10
        u = np.array([u0, 0.0, n_hi + math.log(1e-3)])
        b_max = MAX_SLOPE_DB / (10 * math.log10(2)) if self.fit_shape else 0.0
        J = np.empty((3, x.size))
        for _ in range(40):
            cgM = np.exp(u[0] + u[1] * x) * M
            nB = math.exp(u[2]) * B
            P = cgM + nB
            r = D - k10 * np.log(P)
            np.divide(cgM, P, out=J[0])
            np.multiply(J[0], x, out=J[1])
            np.divide(nB, P, out=J[2])
            Jw = J * w
            A = (k10 * k10) * (Jw @ J.T) + 1e-9 * np.eye(3)
            g = -k10 * (Jw @ r)
            if not self.fit_shape:
                A[1, :] = A[:, 1] = 0.0
                A[1, 1] = 1.0
                g[1] = 0.0
            prev = u.copy()
            u -= np.linalg.solve(A, g)
            u[1] = min(max(u[1], -b_max), b_max)
            u[2] = min(max(u[2], n_lo), n_hi)
            if np.max(np.abs(u - prev)) < 1e-9:  # the step actually taken (bounds)
                break
        c, beta, n = math.exp(u[0]), float(u[1]), math.exp(u[2])
        return D - 10 * np.log10(c * np.exp(beta * x) * M + n * B), c, n, beta

    def predictions(self, models, level: float, noise: float, slope: float) -> list[np.ndarray]:
        """c·e^{βx}·M + N·B per measurement."""
        out, ofs = [], 0
        for mo, b in zip(models, self.noise_shape, strict=True):
            g = np.exp(slope * self.x[ofs : ofs + mo.size])
            ofs += mo.size
            out.append(mo * level * g + noise * b)
        return out

    def bic(self, rss: float, k: int) -> float:
        return self.n_eff * math.log(rss / np.sum(self.W)) + k * math.log(self.n_eff)

    @property
    def k_nuisance(self) -> int:
        return 3 if self.fit_shape else 2


def _transform(spec, value):
    return math.log(value) if spec.log else float(value)


def _untransform(spec, u):
    return math.exp(u) if spec.log else float(u)


def _fit(
    problem: _Problem,
    name: str,
    fixed: dict,
    starts: list[dict],
    bounds: dict,
    chain: tuple = (),
    k_chain: int = 0,
    max_nfev: int = 80,
    bic_stop: float = math.inf,
) -> Candidate:
    """Fit effect ``name`` (variant ``fixed``) on top of ``chain`` by bounded least
    squares from the best of ``starts`` (and the next two while they could change
    the result: :func:`_polish`).

    ``bic_stop``: a BIC the candidate must get below to matter (significant, or
    indistinguishable from a significant one); its fit stops once the
    Gauss–Newton model says it cannot (:func:`_polish`), and the candidate is
    marked ``stopped`` (its BIC is then an upper bound)."""
    eff = get_effect(name)
    keys = list(eff.params)
    lo = np.array([_transform(eff.params[k], bounds[k][0]) for k in keys])
    hi = np.array([_transform(eff.params[k], bounds[k][1]) for k in keys])
    if np.any(hi <= lo):
        raise InputError(f"{name}: empty parameter range {bounds}")

    def params_of(u):
        return {
            **fixed,
            **{k: _untransform(eff.params[k], ui) for k, ui in zip(keys, u, strict=True)},
        }

    def resid(u):
        try:
            r = problem.residual_db(problem.model(chain + ((name, params_of(u)),), fast=True))
        except (ValueError, np.linalg.LinAlgError):
            return np.full(problem.W.size, 1e3)
        return problem.sqw * r

    k_total = len(keys) + problem.k_nuisance + k_chain
    # cost ½·RSS at which the BIC equals bic_stop (BIC = n_eff ln(RSS/Σw) + k ln n_eff)
    with np.errstate(over="ignore"):
        x = (bic_stop - k_total * math.log(problem.n_eff)) / problem.n_eff
        cost_stop = 0.5 * float(np.sum(problem.W)) * math.exp(min(x, 700.0))
    best = _polish(
        resid,
        [[_transform(eff.params[k], s[k]) for k in keys] for s in starts],
        lo,
        hi,
        max_nfev,
        problem.n_eff,
        cost_stop if math.isfinite(bic_stop) else math.inf,
    )
    p = params_of(best.x)
    # the reported candidate by the engine with its accuracy check (the fit may have
    # used receptance coupling): a model the engine cannot certify ranks last
    models = problem.model(chain + ((name, p),))
    rp, level, noise, beta = problem.nuisance(models)
    rss = float(np.sum(problem.W * rp**2))
    rss = rss if math.isfinite(rss) else math.inf
    edge = 1e-3 * (hi - lo)
    return Candidate(
        name,
        eff.reported(problem.vehicle, p),
        _uncertainty(problem, eff, keys, best.jac, p, rss),
        level,
        rss,
        problem.bic(rss, k_total),
        noise=noise,
        n_params=k_total,
        success=bool(best.success),
        slope=beta,
        fixed_keys=tuple(eff.fixed_keys),
        raw=p,
        chain=tuple(chain),
        stopped=bool(best.stopped),
        models=models,
        at_bound=tuple(
            k
            for k, u, a, b, e in zip(keys, best.x, lo, hi, edge, strict=True)
            if u - a < e or b - u < e
        ),
    )


#: Relative step of the forward-difference Jacobian (transformed parameters).
DIFF_STEP = 1e-3
#: Safety factor on the Gauss–Newton model when a further start is abandoned: its
#: polish stops once the cost it could still reach by the quadratic model, with this
#: many times the predicted decrease, stays above the best solution found.
GN_MARGIN = 10.0
#: Resolution of the information criterion [-]: a further start that could lower
#: a candidate's BIC by less than this cannot change any decision (thresholds 10
#: and :data:`INDISTINGUISHABLE_IC`), so it is not polished.
IC_RESOLUTION = 0.05
#: Relative cost decrease at which least squares stops, as a fraction of the
#: relative cost change that moves the BIC by :data:`IC_RESOLUTION` (ΔBIC ≈
#: n_eff·Δcost/cost): ``ftol = FTOL_FRACTION·IC_RESOLUTION/n_eff``.
FTOL_FRACTION = 0.1


#: Jacobians between two forward-difference ones are Broyden updates (Broyden,
#: Math. Comp. 19 (1965) 577–593; as in MINPACK's hybrid method): one residual
#: evaluation per iteration instead of 1 + (number of parameters).  The reported
#: Jacobian (uncertainties) is always a forward-difference one at the solution.
BROYDEN_UPDATES = 2


class _Residual:
    """The weighted residual of one fit with the forward-difference Jacobian of
    ``least_squares(jac="2-point", diff_step=DIFF_STEP)`` (steps flipped at the
    bounds), refreshed every :data:`BROYDEN_UPDATES` + 1 iterations and
    Broyden-updated in between; the last Jacobian is kept for the test of
    :func:`_polish`; ``nfev`` counts the residual evaluations."""

    def __init__(self, resid, lo, hi):
        self.resid, self.lo, self.hi = resid, lo, hi
        self.nfev = 0
        # every point evaluated (the scan of the starts included): a start polished
        # or tested later costs no second evaluation of its residual
        self._seen: dict[bytes, np.ndarray] = {}
        self.J, self._jkey = None, None
        self._prev = None  # (u, f) where self.J was formed
        self._updates = 0  # Broyden updates since the last difference Jacobian
        self.exact = False  # self.J is a forward-difference Jacobian

    def __call__(self, u):
        key = np.asarray(u, dtype=float).tobytes()
        r = self._seen.get(key)
        if r is None:
            self.nfev += 1
            r = self._seen[key] = self.resid(np.asarray(u, dtype=float))
        return r

    def jac(self, u, exact: bool = False):
        u = np.asarray(u, dtype=float)
        if self._jkey == u.tobytes() and (self.exact or not exact):
            return self.J.copy()
        f0 = self(u)
        if not exact and self._prev is not None and self._updates < BROYDEN_UPDATES:
            s = u - self._prev[0]
            ss = float(s @ s)
            if ss > 0:
                J = self.J + np.outer(f0 - self._prev[1] - self.J @ s, s) / ss
                self._updates += 1
                self._keep(u, f0, J, False)
                return J.copy()
        J = np.empty((f0.size, u.size))
        for i in range(u.size):
            h = DIFF_STEP * max(1.0, abs(u[i])) * (1.0 if u[i] >= 0 else -1.0)
            if not self.lo[i] <= u[i] + h <= self.hi[i]:
                h = -h
            v = u.copy()
            v[i] += h
            self.nfev += 1
            J[:, i] = (self.resid(v) - f0) / (v[i] - u[i])
        self._updates = 0
        self._keep(u, f0, J, True)
        return J.copy()

    def _keep(self, u, f0, J, exact):
        self._seen[u.tobytes()] = f0
        self.J, self._jkey, self.exact = J, u.tobytes(), exact
        self._prev = (u.copy(), f0)

    def reachable(self, u) -> float:
        """Lowest cost ½‖r‖² the Gauss–Newton model at ``u`` (last Jacobian) promises
        inside the bounds, the decrease inflated by :data:`GN_MARGIN`.

        The Gauss–Newton step δ = −(JᵀJ)⁺Jᵀr is cut back to the box [lo, hi]
        (factor α ≤ 1); the model's decrease along it is α(1 − α/2)·(−gᵀδ)."""
        f = self(u)
        g = self.J.T @ f
        d = -(np.linalg.pinv(self.J.T @ self.J) @ g)
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(d > 0, (self.hi - u) / d, np.where(d < 0, (self.lo - u) / d, np.inf))
        alpha = float(min(1.0, np.min(room, initial=np.inf)))
        pred = max(alpha * (1 - alpha / 2) * float(-(g @ d)), 0.0)
        return 0.5 * float(f @ f) - GN_MARGIN * pred


def _abandon(fun: _Residual, c_stop: float):
    """least_squares callback: stop once the fit cannot get below ``c_stop``."""

    def callback(intermediate_result):
        if fun.reachable(intermediate_result.x) >= c_stop:
            raise StopIteration

    return callback


def _polish(resid, starts, lo, hi, max_nfev, n_eff: float = 1.0, cost_stop: float = np.inf):
    """Coarse scan of the starts (transformed parameters), then bounded least
    squares from the best one and, for the next two, only while they could change
    the answer; the best solution (``nfev_total``: residual evaluations spent,
    ``stopped``: the best was stopped because it could not reach ``cost_stop``).

    A further start is abandoned — before or while it is polished — as soon as the
    Gauss–Newton model at its iterate (with :data:`GN_MARGIN` on its predicted
    decrease) cannot bring it below the best cost found so far: it is then in a
    basin no better than the one already found, and polishing it to convergence
    (what the three full polishes did) cannot change the result by more than
    :data:`IC_RESOLUTION` in the BIC (``n_eff`` independent lines: ΔBIC ≈
    n_eff·Δcost/cost).  Every polish, the first included, also stops when the
    model says the cost cannot get below ``cost_stop`` (the candidate cannot
    become significant: nothing it could reach would change the selection)."""
    fun = _Residual(resid, lo, hi)
    scored = []
    for u in starts:
        u0 = np.clip(u, lo, hi)
        u0 = np.minimum(np.maximum(u0, lo + 1e-9 * (hi - lo)), hi - 1e-9 * (hi - lo))
        scored.append((float(np.sum(fun(u0) ** 2)), u0))
    scored.sort(key=lambda t: t[0])
    best = None
    for _, u0 in scored[:3]:
        # polish while it could get below both the best cost found (less the
        # resolution) and cost_stop: stop once the model says it cannot
        c_stop = cost_stop
        if best is not None:
            c_stop = min(c_stop, best.cost * (1 - IC_RESOLUTION / max(n_eff, 1.0)))
        fun._prev = None  # a new start: a difference Jacobian first
        if math.isfinite(c_stop) and best is not None:
            fun.jac(u0)
            if fun.reachable(u0) >= c_stop:
                continue
        sol = least_squares(
            fun,
            u0,
            jac=fun.jac,
            bounds=(lo, hi),
            x_scale="jac",
            ftol=min(FTOL_FRACTION * IC_RESOLUTION / max(n_eff, 1.0), 1e-4),
            max_nfev=max_nfev,
            callback=_abandon(fun, c_stop) if math.isfinite(c_stop) else None,
        )
        sol.stopped = sol.status == -2 and sol.cost >= cost_stop
        if best is None or sol.cost < best.cost:
            best = sol
    best.jac = fun.jac(best.x, exact=True)  # for the uncertainties
    best.nfev_total = fun.nfev
    return best


def _uncertainty(problem, eff, keys, J, p, rss) -> dict:
    """1σ of the fitted parameters: sandwich covariance of the octave-weighted fit.

    The dB residuals have a common variance σ² (estimated as RSS/Σw), so
    e_k = √w_k r_k has variance w_k σ²; adjacent Hann lines are correlated over
    1.5 bins."""
    try:
        sigma2 = rss / np.sum(problem.W)
        A = np.linalg.pinv(J.T @ J)
        cov = A @ (J.T * problem.W) @ J @ A * sigma2 * ENBW_BINS
    except (np.linalg.LinAlgError, ValueError):
        return {k: float("nan") for k in keys}
    unc = {}
    for i, k in enumerate(keys):
        sd = math.sqrt(max(cov[i, i], 0.0))
        unc[k] = p[k] * sd if eff.params[k].log else sd
    return unc


def calibrate(
    spectra: Sequence[MeasuredSpectrum],
    vehicle,
    track,
    band: tuple[float, float] = DEFAULT_BAND,
    effects: Sequence[str] | None = None,
    threshold: float = 10.0,
    base_psd=None,
    auto_band: bool = True,
    alpha: float = ALPHA,
    max_effects: int = MAX_EFFECTS,
    vehicle_label: str | None = None,
    model_db: float = MODEL_FORM_DB,
) -> CalibrationResult:
    """Find, fit and select the effects that explain the measured spectra.

    Parameters
    ----------
    spectra : measured spectra of one vehicle (speeds/positions may differ)
    vehicle, track : the declared model (``track`` None in transmissibility mode)
    band : analysis band [Hz]
    effects : candidate names (default: every registered effect that applies)
    threshold : BIC improvement required to keep an effect
    base_psd : callable f → floor PSD for transmissibility mode (seat sensor
        against a floor sensor; the declared model is then a rigid seat)
    auto_band : narrow the band per measurement to where the declared track
        spectrum is defined (:func:`validity_band`)
    alpha : level of the goodness-of-fit test of the verdict
    max_effects : most effects kept by forward selection
    vehicle_label : the vehicle as reported (default ``vehicle.name``; e.g.
        "no vehicle (transmissibility)" when the sidecar names none)
    model_db : model-form allowance of the goodness-of-fit test [dB r.m.s. per line]
    """
    # every trial vehicle of the fits re-uses the declared vehicle's bodies, elements
    # and stamps where they are the same (bitwise the same matrices)
    with reuse_stamps():
        spectra, names, bands, reasons = _validate(
            spectra, vehicle, track, band, effects, base_psd, auto_band
        )
        artefacts, exclude = _artefacts(spectra, bands)
        problem = _Problem(vehicle, track, spectra, bands, base_psd=base_psd, exclude=exclude)
        problem.model_db = float(model_db)
        if problem.W.size < 10:
            raise InputError(f"fewer than 10 measured lines in the band {bands[0]} Hz")
        base, models0, rp0 = _baseline(problem)
        feats = _features(problem, rp0)
        families = speed_scaling_families(
            [(m.speed, ft) for m, ft in zip(problem.spectra, feats, strict=True)]
        )
        ctx = _context(problem, rp0, feats, families)
        names, skipped = applicable(ctx, names)
        steps = _forward_selection(problem, names, ctx, base, skipped, threshold, max_effects)
        cands = [c for step in steps for c in step]
        kept = [step[0] for step in steps if step and step[0].delta_ic < -threshold]
        base.models = models0
        for c in [base, *cands]:
            _assess(problem, c)  # (from the models kept of its fit)
        chosen = kept[-1] if kept else base
        verdict = _verdict(kept, chosen, base, alpha)
        twins = _twins(steps[0] if steps else [], kept)
        result = _result(
            problem,
            vehicle_label or vehicle.name,
            bands,
            reasons,
            base,
            models0,
            rp0,
            feats,
            families,
            steps[0] if steps else [],
            cands,
            kept,
            verdict,
            skipped,
            twins,
            artefacts,
            threshold,
            alpha,
        )
        for c in [base, *cands]:
            c.models = None  # (the result travels light: fleets pickle it)
        return result


def _models(problem, cand) -> list[np.ndarray]:
    """The checked expected estimates of a candidate: kept from its fit, or computed."""
    return cand.models if cand.models is not None else problem.model(cand.effects)


def _validate(spectra, vehicle, track, band, effects, base_psd, auto_band):
    """Inputs checked; per-measurement validity bands and their reasons."""
    if not spectra:
        raise InputError("no measured spectra to calibrate against")
    if band[0] <= 0 or band[1] <= band[0]:
        raise InputError(f"analysis band must satisfy 0 < f_lo < f_hi, got {band}")
    spectra = list(spectra)
    names = list(effects) if effects is not None else None
    for n in names or []:
        get_effect(n)
    trans = base_psd is not None
    bands, reasons = [], []
    for m in spectra:
        b, why = validity_band(m, None if trans or not auto_band else track, band)
        if b[1] <= b[0]:
            raise InputError(
                f"{m.name}: no line of the band {band} Hz is inside the model's band: {why}"
            )
        bands.append(b)
        if why:
            reasons.append(why)
    return spectra, names, bands, reasons


def _artefacts(spectra, bands) -> tuple[list[dict], list[tuple]]:
    """Instrument artefacts of every measurement (time-series ones from the loader,
    in ``meta["artefacts"]``, and lines in the spectrum), and the line frequencies
    excluded from the fit per measurement."""
    found, exclude = [], []
    for m, b in zip(spectra, bands, strict=True):
        arts = [dict(a, measurement=m.name) for a in m.meta.get("artefacts", ())]
        arts += [dict(a, measurement=m.name) for a in spectrum_lines(m, b, spectra)]
        found += arts
        exclude.append(
            tuple(a["frequency_hz"] for a in arts if a["kind"] == "line" and a.get("excluded"))
        )
    return found, exclude


def _baseline(problem: _Problem):
    """ "No effect": the declared model with its nuisances fitted."""
    models0 = problem.model()
    M0 = np.concatenate(models0)
    if not np.all(np.isfinite(M0)) or not np.any(M0 > 0):
        b = problem.bands[0]
        raise InputError(
            f"the declared model predicts {'no' if np.all(np.isfinite(M0)) else 'a non-finite'} "
            f"response in the band {b[0]:g}-{b[1]:g} Hz: check vehicle, track, "
            "direction and position"
        )
    rp0, c0, n0, b0 = problem.nuisance(models0)
    rss0 = float(np.sum(problem.W * rp0**2))
    k0 = problem.k_nuisance
    base = Candidate(
        "none", {}, {}, c0, rss0, problem.bic(rss0, k0), n_params=k0, noise=n0, slope=b0
    )
    return base, models0, rp0


def _features(problem: _Problem, r) -> list:
    """Residual features (level, slope, peaks, dips) per measurement."""
    out, ofs = [], 0
    for m, f, s in zip(problem.spectra, problem.f, problem.sel, strict=True):
        n = f.size
        sigma = m.estimate.db_sigma()[s]
        out.append(residual_features(f, r[ofs : ofs + n], sigma, m.estimate.resolution))
        ofs += n
    return out


def _context(problem: _Problem, r, feats, families) -> FitContext:
    """What the effects may know: vehicle, directions, speeds and the residual's
    features (peaks, speed-scaling families, comb wavelengths, the residual)."""
    trans = problem.base_psd is not None
    spectra = problem.spectra
    freqs = [f for ft in feats for f in ft.frequencies(6)]
    lines, ofs = [], 0
    for m, f in zip(spectra, problem.f, strict=True):
        rr = r[ofs : ofs + f.size]
        ofs += f.size
        lines.append((m.speed, f, rr - float(np.median(rr)), m.estimate.db_sigma()[0]))
    bands = problem.bands
    lo_hi = (min(b[0] for b in bands), max(b[1] for b in bands))
    return FitContext(
        vehicle=problem.vehicle,
        track=None if trans else problem.track,
        position_m=problem.context["position_m"],
        lateral_offset_m=problem.context["lateral_offset_m"],
        directions=tuple(dict.fromkeys(m.direction for m in spectra)),
        speeds=tuple(m.speed for m in spectra),
        band=lo_hi,
        frequencies=tuple(freqs),
        transmissibility=trans,
        peaks=tuple(
            (m.speed, f) for m, ft in zip(spectra, feats, strict=True) for f in ft.frequencies(3)
        ),
        wavelengths=tuple(f["wavelength_m"] for f in families),
        comb_wavelengths=tuple(
            comb_wavelengths(lines, 0.9 * min(m.speed for m in spectra) / lo_hi[1], 80.0)
        ),
        residual_lines=tuple(lines),
    )


def _fit_all(
    problem, names, ctx, skipped, chain=(), k_chain=0, bic_stop=math.inf
) -> list[Candidate]:
    """Every variant of every effect in ``names`` fitted on top of ``chain`` (each
    fit stopped once its BIC cannot get below ``bic_stop``, nor within
    :data:`INDISTINGUISHABLE_IC` of the best BIC reached so far in this step: a fit
    that cannot come that close can be neither kept nor a twin of the kept one,
    :func:`_fit`)."""
    cands = []
    best = math.inf  # lowest BIC reached so far (achieved, so a valid bound)
    extended = None if problem.base_psd is not None else _extended(problem, chain)
    for k, name in enumerate(names):
        report(k, len(names))  # progress on the terminal when the CLI opened a task
        eff = get_effect(name)
        for fixed in eff.choices(ctx):
            unseen = _unseen(problem, name, fixed, eff.fit_starts(ctx, fixed), extended)
            if unseen:
                if chain == ():
                    skipped.append({"name": name, "variant": _jsonable(fixed), "reason": unseen})
                continue
            stop = min(bic_stop, best + INDISTINGUISHABLE_IC) if LEADER_STOP else bic_stop
            try:
                cand = _fit(
                    problem,
                    name,
                    fixed,
                    eff.fit_starts(ctx, fixed),
                    eff.fit_bounds(ctx, fixed),
                    chain,
                    k_chain,
                    bic_stop=stop,
                )
            except InputError as exc:  # the effect cannot act on this vehicle after all
                if chain == ():
                    skipped.append({"name": name, "reason": str(exc)})
                continue
            if cand.stopped:
                cand.stopped_by = "leader" if stop < bic_stop else "significance"
            if math.isfinite(cand.bic):
                best = min(best, cand.bic)
            cands.append(cand)
    report(len(names), len(names))
    return cands


def _unseen(problem, name: str, fixed: dict, starts: list[dict], base=None) -> str | None:
    """Why the variant ``fixed`` of effect ``name`` cannot change any prediction of
    ``problem`` (None when it can, or when that is not certain); ``base`` the model
    it extends (:func:`_extended`; default the declared one).

    Structural and exact: at every start, the DOFs the effect changes or adds
    (:func:`rideq.coupling.touched_dofs`) all lie in uncoupled blocks
    (:func:`rideq.model.system.coupled_blocks`) that hold no DOF the prediction's
    output reads — e.g. a lateral suspension element on a vertical record of a
    vehicle whose vertical and lateral motions are uncoupled.  A start that changes
    nothing (a scale of 1) decides nothing; track-side effects and effects that move
    the output are always seen."""
    if problem.base_psd is not None or not starts:
        return None
    veh, trk, read, lins = _extended(problem, ()) if base is None else base
    decided = False
    for start in starts:
        try:
            v2, _, out = apply_effect(veh, trk, name, {**fixed, **start}, problem.context)
        except (InputError, ValueError):
            return None
        if v2 is veh or out is not None:
            return None
        for m, a in zip(problem.spectra, lins, strict=True):
            seen = _seen_dofs(a, v2.assemble(m.speed, _sensor(v2, m)), v2, m, read)
            if seen:
                return None
            decided = decided or seen is False  # (None: this start changes nothing)
    if not decided:
        return None
    return "acts only on motions uncoupled from the measured direction (no line can change)"


def _sensor(vehicle, m) -> dict:
    x, y, z = m.position
    return {"sensor": (x, y, vehicle.floor_height() if z is None else z)}


def _extended(problem, chain) -> tuple:
    """The model a step's variants extend: (vehicle, track, output read, its assembled
    system per measurement) — once per step for :func:`_unseen`."""
    veh, trk, read = problem.vehicle, problem.track, None
    for n, params in chain:
        veh, trk, o = apply_effect(veh, trk, n, params, problem.context)
        read = o or read  # a kept seat: the prediction reads its output
    return veh, trk, read, [veh.assemble(m.speed, _sensor(veh, m)) for m in problem.spectra]


def _seen_dofs(a, b, vehicle, m, output: str | None = None) -> bool | None:
    """Whether the trial system ``b`` changes a DOF of ``a`` (or adds one) in a block
    the sensor of ``m`` (or the attachment ``output`` the prediction reads) reads
    (True), changes DOFs only elsewhere (False), or changes nothing (None)."""
    t = touched_dofs(a, b)
    if t is None:
        return True  # not a plain extension: do not decide
    P, old, new = t
    changed = np.zeros(len(b.dofs), dtype=bool)
    changed[old[P]] = True
    changed[new] = True
    if not changed.any():
        return None
    row = b.outputs[b.output_index(output or f"{vehicle.family.carbody}.sensor.{m.direction}")]
    read = row != 0
    return any(changed[blk].any() and read[blk].any() for blk in coupled_blocks(b.M, b.C, b.K))


def _forward_selection(problem, names, ctx, base, skipped, threshold, max_effects):
    """Steps of forward selection: each a list of candidates fitted on top of the
    effects kept so far, best first (ΔBIC against the model they extend); the
    first of a step is kept when it lowers the BIC by more than ``threshold``."""
    steps, current = [], base
    while len(steps) < max_effects:
        used = {n for n, _ in current.effects}
        todo = [n for n in names if n not in used]
        if steps:  # starts from the residual of the model with the effects kept so far
            r = problem.residual_db(_models(problem, current))
            ctx = _context(problem, r, _features(problem, r), [])
            todo, _ = applicable(ctx, todo)
        # a candidate matters if it can be significant or indistinguishable from a
        # significant variant of its effect (twins)
        bic_stop = current.bic - threshold + INDISTINGUISHABLE_IC
        k_chain = current.n_params - problem.k_nuisance
        cands = _fit_all(problem, todo, ctx, skipped, current.effects, k_chain, bic_stop)
        for c in cands:
            c.delta_ic = c.bic - current.bic
        cands.sort(key=lambda c: c.delta_ic)
        steps.append(cands)
        if not cands or cands[0].delta_ic >= -threshold:
            break
        current = cands[0]
    return steps


def _assess(problem: _Problem, cand: Candidate, models=None) -> None:
    """Error after (LSD, weighted r.m.s.) and goodness of fit of a candidate."""
    models = _models(problem, cand) if models is None else models
    preds = problem.predictions(models, cand.level, cand.noise, cand.slope)
    cand.errors = _errors(problem, preds)
    cand.log_spectral_db = cand.errors["log_spectral_db"]
    cand.gof = _gof(problem, preds, cand.n_params)


def _errors(problem: _Problem, preds) -> dict:
    lsd, rel = [], []
    for m, f, s, pred, sel in zip(
        problem.spectra, problem.f, problem.S, preds, problem.sel, strict=True
    ):
        lsd.append(log_spectral_distance(f, s, pred, weights=m.weights(sel)))
        rel.append(weighted_rms_error(f, s, pred, m.direction, bands=m.estimate.is_bands))
    return {
        "log_spectral_db": float(np.sqrt(np.mean(np.square(lsd)))),
        "weighted_rms_rel": float(np.mean(rel)),
    }


def _gof(problem: _Problem, preds, n_params: int) -> dict:
    """Deviance test of the predictions against every measurement's lines."""
    parts = [
        goodness_of_fit(s, p, m.estimate.dof[sel], m.estimate.window, model_db=problem.model_db)
        for m, s, p, sel in zip(problem.spectra, problem.S, preds, problem.sel, strict=True)
    ]
    D = sum(g["deviance"] for g in parts)
    mean = max(sum(g["expected"] for g in parts) - n_params, 1.0)
    var = sum(g["sd"] ** 2 for g in parts)
    p = gamma_sf(D, mean * mean / var, var / mean)
    return {"deviance": D, "expected": mean, "sd": math.sqrt(var), "p_value": p}


def _verdict(kept, chosen, base, alpha) -> str:
    consistent = chosen.gof["p_value"] >= alpha
    if not kept:
        return "explained" if consistent else "unexplained"
    return "effect" if consistent else "unexplained"


def _twins(first_step, kept) -> list[Candidate]:
    if not kept:
        return []
    best = kept[0]
    return [
        c
        for c in first_step[1:]
        if c.name == best.name and c.delta_ic - best.delta_ic < INDISTINGUISHABLE_IC
    ]


def _noise_floor_db(problem: _Problem) -> float:
    """Estimation floor F: the octave-weighted r.m.s. of the lines' dB scatter [dB]."""
    sig2 = np.concatenate(
        [m.estimate.db_sigma()[s] ** 2 for m, s in zip(problem.spectra, problem.sel, strict=True)]
    )
    return float(np.sqrt(np.sum(problem.W * sig2) / np.sum(problem.W)))


def _remaining(problem, chosen, families) -> list[dict]:
    """Residual peaks and dips left by the final model, and whether they scale with
    speed (across several records)."""
    r = problem.residual_db(_models(problem, chosen))
    lams = [f["wavelength_m"] for f in families]
    out = []
    for m, ft in zip(problem.spectra, _features(problem, r), strict=True):
        for pk in sorted(ft.peaks + ft.dips, key=lambda d: -abs(d["height_db"]))[:5]:
            lam = m.speed / pk["frequency_hz"]
            scales = (
                None if len(problem.spectra) < 2 else any(abs(lam / x - 1) < 0.03 for x in lams)
            )
            out.append(
                {
                    "measurement": m.name,
                    "frequency_hz": pk["frequency_hz"],
                    "height_db": pk["height_db"],
                    "scales_with_speed": scales,
                }
            )
    return out


def _spectra_out(problem, base, models0, chosen) -> list[dict]:
    """Measured, declared ("before"), baseline and final ("after") spectra per record."""
    final = _models(problem, chosen) if chosen is not base else models0
    pb = problem.predictions(models0, base.level, base.noise, base.slope)
    pa = problem.predictions(final, chosen.level, chosen.noise, chosen.slope)
    return [
        {
            "name": m.name,
            "frequency": f,
            "measured": s,
            "before": m0,
            # "no effect" with its nuisances (level, shape, noise floor): the
            # prediction the residual features are computed against
            "baseline": b0,
            "after": a1,
            "bands": m.estimate.is_bands,
            "sigma_db": m.estimate.db_sigma()[sel],
        }
        for m, f, s, m0, b0, a1, sel in zip(
            problem.spectra, problem.f, problem.S, models0, pb, pa, problem.sel, strict=True
        )
    ]


def _result(
    problem,
    label,
    bands,
    reasons,
    base,
    models0,
    rp0,
    feats,
    families,
    first,
    cands,
    kept,
    verdict,
    skipped,
    twins,
    artefacts,
    threshold,
    alpha,
):
    """The CalibrationResult: ``effect``/``effects`` only under the verdict "effect"."""
    chosen = kept[-1] if kept else base
    ok = verdict == "effect"
    ones = [problem.predictions(models0, 1.0, 0.0, 0.0)]
    return CalibrationResult(
        measurements=[m.name for m in problem.spectra],
        vehicle=label,
        speeds_kmh=[round(m.speed * 3.6, 6) for m in problem.spectra],
        band=tuple(bands[0]),
        before=_errors(problem, ones[0]),
        after=chosen.errors,
        significant=bool(kept),
        effect=kept[0] if ok else None,
        candidates=cands,
        baseline=base,
        features=[ft.as_dict() for ft in feats],
        families=families,
        noise_floor_db=_noise_floor_db(problem),
        spectra=_spectra_out(problem, base, models0, chosen),
        bands=bands,
        band_reason="; ".join(dict.fromkeys(reasons)),
        verdict=verdict,
        not_applicable=skipped,
        remaining=_remaining(problem, chosen, families) if verdict == "unexplained" else [],
        indistinguishable=twins if ok else [],
        effects=list(kept) if ok else [],
        kept=list(kept),
        gof={
            "p_value": chosen.gof["p_value"],
            "deviance": chosen.gof["deviance"],
            "expected": chosen.gof["expected"],
            "sd": chosen.gof["sd"],
            "p_value_no_effect": base.gof["p_value"],
        },
        artefacts=artefacts,
        threshold=threshold,
        alpha=alpha,
    )


def _calibrate_job(job: dict) -> CalibrationResult:
    return calibrate(**job)


def calibrate_fleet(jobs: Sequence[dict], client=None) -> list[CalibrationResult]:
    """Fit a fleet of records independently, in parallel on ``dask.distributed``.

    Parameters
    ----------
    jobs : one dict of :func:`calibrate` keyword arguments per record
        (``spectra``, ``vehicle``, ``track``, and optionally ``band``, ``effects``, …)
    client : None fits them one after the other in this process; a
        ``dask.distributed.Client``, ``"local"`` (a LocalCluster of single-threaded
        worker processes, one per core, started and closed here) or a scheduler
        address ``"tcp://host:8786"`` fits them in parallel
        (:func:`rideq._cluster.resolve_client`).  The results are the same either way
        (each fit is deterministic and independent of the others).

    Returns
    -------
    list of CalibrationResult, in the order of ``jobs``
    """
    jobs = [dict(j) for j in jobs]
    if client is None:
        return [_calibrate_job(j) for j in jobs]
    cl, close = resolve_client(client)
    try:
        return cl.gather(cl.map(_calibrate_job, jobs, pure=False))
    finally:
        close()
