"""Size of the calibration loop's goodness-of-fit test, and what sets it.

Run:  PYTHONPATH=. python benchmarks/gof_size.py [--seeds 100] [--out FILE]

The verdict's consistency test (rideq.measure.residual.goodness_of_fit) refers
the deviance D = Σ ν_k (x_k − 1 − ln x_k), x_k = Ŝ_k/μ_k, to a Gamma law with
mean Σ E d_k − (fitted parameters) and variance Σ Var d_k · (1 + 2Σ_j ρ_j²),
ρ_j the white-noise Hann line correlations.  Without its 0.5-dB model-form
allowance it rejected too many correct models.  This script measures, on null
records of the independent generator (tests/measure/independent.py:
shinkansen100, 300 km/h, sensor at 3 m, German low-level track, 60/100/300 s,
``--seeds`` records each; rideq takes no part in making them) and on Gaussian
noise made here with numpy, the test's size at 5 % for

* ``true``     — μ the exact expected estimate of the generator (model + its
  white sensor noise 8e-8 (m/s²)²/Hz), nothing fitted;
* ``dB-LS``    — μ the calibration's baseline: track level, slope and noise floor
  fitted by octave-weighted least squares on the dB residual (as shipped);
* ``dB-LS+0.5`` — the same with the 0.5-dB allowance (as shipped, default);
* ``ML``       — the same three nuisances re-fitted by minimising the deviance
  itself (the Gamma maximum-likelihood fit the "− 1 per parameter" assumes);
* ``ML, 2/par`` — ML, the expected deviance lowered by 1 + 2(ρ₁ + ρ₂) ≈ 2.0 per
  fitted parameter instead of 1: the lines are correlated, so a parameter that
  moves many adjacent lines together absorbs that much deviance (the score's
  variance is 1 + 2Σρ_j times its nominal information);
* ``ML exact`` — ML, with the per-line dof and line correlations of the fitted
  model PSD (rideq.measure.linestats) instead of the white-noise values;

and prints the mean generator-vs-model ratio per frequency (the systematic
residual) with its standard error.  A study, not a test: it prints Markdown.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy import special, stats

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "measure"))

from independent import record  # noqa: E402

import rideq  # noqa: E402
from rideq.excitation import track_response  # noqa: E402
from rideq.measure.calibrate import calibrate  # noqa: E402
from rideq.measure.estimate import welch  # noqa: E402
from rideq.measure.linestats import (  # noqa: E402
    deviance_nuisances,
    line_statistics,
    white_line_correlation,
)
from rideq.measure.residual import (  # noqa: E402
    LINE_CORRELATION,
    MeasuredSpectrum,
    octave_weights,
)

FS, SEG, V_KMH, X = 100.0, 8.0, 300.0, 3.0
NOISE_TRUE = 2 * 0.004**2 / (FS * 4)  # independent.record: 0.004 r.m.s. at 4·fs, one-sided
WHITE = LINE_CORRELATION["hann"]


def deviance_test(S, mu, nu, n_params=0, rho=None):
    """(D, mean, sd, p) of the deviance test; ``rho`` (n, 2) per-line correlations
    (default: the white-noise constants of residual.LINE_CORRELATION)."""
    x = S / mu
    d = nu * (x - 1 - np.log(x))
    a = nu / 2
    mean = float(np.sum(nu * (np.log(a) - special.digamma(a)))) - n_params
    v = nu**2 * (special.polygamma(1, a) - 1 / a)
    if rho is None:
        var = float(np.sum(v)) * (1 + 2 * sum(r * r for r in WHITE))
    else:
        var = float(np.sum(v))
        for j in (1, 2):
            var += 2 * float(np.sum(rho[:-j, j - 1] ** 2 * np.sqrt(v[:-j] * v[j:])))
    D = float(np.sum(d))
    return D, mean, math.sqrt(var), float(stats.gamma.sf(D, mean**2 / var, scale=var / mean))


def ml_nuisance(S, B, nu, x, u0, b_max):
    """Track level c, slope β and noise floor N minimising the deviance of
    μ = c·e^{βx}·B + N (linestats.deviance_nuisances).  Returns (μ, (ln c, β, ln N))."""
    mu, c, beta, n = deviance_nuisances(
        S, B, nu, x, start=(math.exp(u0[0]), u0[1], math.exp(u0[2])), slope_max=b_max
    )
    return mu, np.array([math.log(c), beta, math.log(n)])


def model_grid(veh, trk, f_top, q):
    """The declared model's PSD at the sensor on the grid 0, h, … (h = Δf/q) [(m/s²)²/Hz]."""
    lin = veh.assemble(V_KMH / 3.6, {"sensor": (X, 0.0, veh.floor_height())})
    row = lin.outputs[[lin.output_index(f"{veh.family.carbody}.sensor.z")]]
    h = 1 / SEG / q
    fg = np.arange(0.0, f_top + h / 2, h)
    G = np.zeros(fg.size)
    G[1:] = track_response(lin, trk.without_periodic(), fg[1:], rows=row).psd[0]
    return fg, G


def generator_filter(f):
    """Power gain of what independent.record does to the vehicle's response and the
    model does not [-]: lsim's first-order hold of the input sampled at 4·fs
    (sinc⁴(f/4fs)), the linear interpolation of the profile on its grid of
    V/(8fs) (sinc⁴(f/8fs)) and the 8th-order Butterworth at 0.4·fs."""
    fsim = 4 * FS
    return np.sinc(f / fsim) ** 4 * np.sinc(f / (2 * fsim)) ** 4 / (1 + (f / (0.4 * FS)) ** 16)


def null_records(veh, trk, T, seeds, grid):
    """Per record the variants' (D, mean, sd, p) and the ratio to the exact expectation."""
    fg, G = grid
    names = ("true", "dB-LS", "dB-LS+0.5", "ML", "ML, 2/par", "ML exact", "dB-LS exact")
    out = {k: [] for k in names}
    ratios, nuis = [], []
    for seed in seeds:
        _, y, _ = record(veh, V_KMH, X, fs=FS, seed=seed, duration=T)
        est = welch(y, FS, SEG)
        m = MeasuredSpectrum(est, V_KMH / 3.6, (X, 0.0, None))
        res = {}
        for allowance in (0.0, 0.5):
            r = calibrate([m], veh, trk, effects=[], model_db=allowance)
            res[allowance] = r
        r = res[0.0]
        sp = r.spectra[0]
        f, S, B, pred = sp["frequency"], sp["measured"], sp["before"], sp["baseline"]
        nu = est.dof[m.band(r.bands[0])]
        k = np.rint(f / est.resolution).astype(int)
        out["true"].append(deviance_test(S, B + NOISE_TRUE, nu))
        out["dB-LS"].append(deviance_test(S, pred, nu, 3))
        g = res[0.5].gof
        out["dB-LS+0.5"].append((g["deviance"], g["expected"], g["sd"], g["p_value"]))
        b = r.baseline
        lnO = np.log(2 * np.pi * f / m.speed)
        w = m.weights(m.band(r.bands[0]))
        x = lnO - float(np.sum(w * lnO) / np.sum(w))
        mu_ml, u = ml_nuisance(
            S, B, nu, x, np.array([math.log(b.level), b.slope, math.log(b.noise)]), 9 / 3.0103
        )
        out["ML"].append(deviance_test(S, mu_ml, nu, 3))
        per_par = 1 + 2 * sum(white_line_correlation(est.segments))
        out["ML, 2/par"].append(deviance_test(S, mu_ml, nu, 3 * per_par))
        # exact per-line statistics of the fitted model PSD c·e^{βx(f)}·G + N
        for name, (c, beta, n0) in (
            ("ML exact", (math.exp(u[0]), u[1], math.exp(u[2]))),
            ("dB-LS exact", (b.level, b.slope, b.noise)),
        ):
            with np.errstate(divide="ignore"):
                xg = np.log(2 * np.pi * np.maximum(fg, 1e-9) / m.speed) - (lnO - x)[0]
            Gf = c * np.exp(beta * xg) * G + n0
            Gf[0] = n0
            st = line_statistics(fg, Gf, FS, est.nperseg, est.segments, lines=k, max_lag=4)
            mu = mu_ml if name == "ML exact" else pred
            out[name].append(deviance_test(S, mu, st.dof, 3, st.rho))
        ratios.append(S / (B + NOISE_TRUE))
        nuis.append((b.noise / NOISE_TRUE, math.exp(u[2]) / NOISE_TRUE))
    res = {k: np.array(v) for k, v in out.items()}
    return f, B, res, np.array(ratios), np.array(nuis)


def gaussian_noise(kind, T, reps, grid, seed=7):
    """Size of the test with the exact expectation on numpy-synthesised Gaussian noise
    (white, or the model's PSD + noise: coloured), white vs exact line statistics."""
    fg, G = grid
    rng = np.random.default_rng(seed)
    n = int(T * FS)
    nper = int(SEG * FS)
    M = nper * 2 ** int(np.ceil(np.log2(4 * n / nper)))  # period: a whole number of segments
    fm = np.fft.rfftfreq(M, 1 / FS)
    Gm = np.full(fm.size, 1.0) if kind == "white" else np.interp(fm, fg, G, right=0.0) + NOISE_TRUE
    Gm[0] = Gm[-1] = 0.0
    amp = np.sqrt(Gm * FS * M) / 2
    st = None
    res = {"white ρ": [], "exact": []}
    for _ in range(reps):
        c = (rng.standard_normal(fm.size) + 1j * rng.standard_normal(fm.size)) * amp
        y = np.fft.irfft(c, M)[:n]
        est = welch(y, FS, SEG)
        sel = (est.frequency >= 1.07) & (est.frequency <= 20.0)
        k = np.flatnonzero(sel)
        if st is None:
            st = line_statistics(fm, Gm, FS, est.nperseg, est.segments, lines=k, max_lag=4)
        S = est.psd[sel]
        res["white ρ"].append(deviance_test(S, st.expected, est.dof[sel]))
        res["exact"].append(deviance_test(S, st.expected, st.dof, 0, st.rho))
    return {k: np.array(v) for k, v in res.items()}, st


#: Records of the round-3 suite (tests/measure/test_measure_independent_round3.py,
#: seed 3) whose verdict rests on the test: (label, record options, true x, declared
#: x, declared speed [km/h], duration [s]).
SUITE = (
    ("null", {}, 3.0, 3.0, 300.0, 60.0),
    ("null", {}, 3.0, 3.0, 300.0, 100.0),
    (
        "end_forces",
        {"forces": dict(points=[12.25, -12.25], rms=[100.0, 100.0])},
        3.0,
        3.0,
        300.0,
        100.0,
    ),
    (
        "end_forces",
        {"forces": dict(points=[12.25, -12.25], rms=[100.0, 100.0])},
        3.0,
        3.0,
        300.0,
        300.0,
    ),
    ("sensor_sign", {}, -5.0, 5.0, 300.0, 100.0),
    ("sensor_sign", {}, -5.0, 5.0, 300.0, 300.0),
    ("speed_5pc", {}, 3.0, 3.0, 315.0, 100.0),
)


def suite_records(veh, trk):
    """Full calibration (default options) of the SUITE records; the final model's
    p-value as shipped (dB-LS nuisances, 0.5 dB) and with the nuisances re-fitted by
    deviance minimisation, 2 per fitted parameter, no allowance."""
    from rideq.measure.artefacts import clean_estimate

    rows = [
        "| record | length [s] | verdict (shipped) | final model | p shipped | "
        "p dB-LS, no allowance | p ML, 2/par, no allowance |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, kw, x_true, x_decl, v_decl, T in SUITE:
        _, y, _ = record(veh, V_KMH, x_true, fs=FS, seed=3, duration=T, **kw)
        est, arts = clean_estimate(y, FS, SEG)
        m = MeasuredSpectrum(est, v_decl / 3.6, (x_decl, 0.0, None), meta={"artefacts": arts})
        r = calibrate([m], veh, trk)
        ch = r.chosen
        sp = r.spectra[0]
        f, S, after = sp["frequency"], sp["measured"], sp["after"]
        nu = np.interp(f, est.frequency, est.dof)  # the kept lines (artefacts out)
        lnO = np.log(2 * np.pi * f / m.speed)
        w = octave_weights(f, est.resolution)
        x = lnO - float(np.sum(w * lnO) / np.sum(w))
        M = (after - ch.noise) / (ch.level * np.exp(ch.slope * x))  # the chain's model
        p0 = deviance_test(S, after, nu, ch.n_params)[3]
        mu, _ = ml_nuisance(
            S, M, nu, x, np.array([math.log(ch.level), ch.slope, math.log(ch.noise)]), 9 / 3.0103
        )
        per_par = 1 + 2 * sum(white_line_correlation(est.segments))
        p1 = deviance_test(S, mu, nu, ch.n_params * per_par)[3]
        chain = "+".join(n for n, _ in ch.effects) or "none"
        rows.append(
            f"| {label} | {T:.0f} | {r.verdict} | {chain} | {r.gof['p_value']:.3g} | "
            f"{p0:.3g} | {p1:.3g} |"
        )
        print(rows[-1], flush=True)
    return rows


def summary(rows):
    """Markdown rows: size at 5 % (binomial SE), mean/sd of D against the formula."""
    lines = []
    for label, a in rows:
        p = a[:, 3]
        n = p.size
        size = float(np.mean(p < 0.05))
        lines.append(
            f"| {label} | {n} | {100 * size:.1f} ± {100 * math.sqrt(0.05 * 0.95 / n):.1f} | "
            f"{np.mean(a[:, 0]):.1f} / {np.mean(a[:, 1]):.1f} | "
            f"{np.std(a[:, 0]):.1f} / {np.mean(a[:, 2]):.1f} | "
            f"{stats.kstest(p, 'uniform').pvalue:.2g} |"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--durations", default="60,100,300")
    ap.add_argument("--noise-reps", type=int, default=300)
    ap.add_argument("--out", default=None)
    ap.add_argument("--suite", action="store_true", help="also the round-3 suite records")
    a = ap.parse_args()
    t0 = time.perf_counter()
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    grid = model_grid(veh, trk, 24.5, 8)
    head = [
        "| setting | records | size at 5 % [%] | mean D / formula | sd D / formula "
        "| KS p (uniform) |",
        "|---|---|---|---|---|---|",
    ]
    text = []
    if a.seeds > 0:
        text += ["## Null records (independent generator)", "", *head]
        sysres = []
        for T in (float(t) for t in a.durations.split(",")):
            seeds = range(a.first_seed, a.first_seed + a.seeds)
            f, B, res, ratios, nuis = null_records(veh, trk, T, seeds, grid)
            text += summary([(f"{T:.0f} s, {k}", v) for k, v in res.items()])
            sysres.append((T, ratios))
            text.append(
                f"| {T:.0f} s: fitted noise floor / true (median, 10-90 %) | "
                f"dB-LS {np.median(nuis[:, 0]):.2f} ({np.percentile(nuis[:, 0], 10):.2f}-"
                f"{np.percentile(nuis[:, 0], 90):.2f}) | ML {np.median(nuis[:, 1]):.2f} "
                f"({np.percentile(nuis[:, 1], 10):.2f}-{np.percentile(nuis[:, 1], 90):.2f}) | | | |"
            )
            print("\n".join(text[-len(res) - 1 :]), flush=True)
        # systematic generator-vs-model residual: records pooled, in octave bands
        R = np.concatenate([r for _, r in sysres])
        text += ["", "## Systematic residual, generator / (model + true noise)", ""]
        text += [
            "| band [Hz] | mean ratio [dB] | SE [dB] | predicted: input hold, profile "
            "interpolation, anti-alias filter [dB] |",
            "|---|---|---|---|",
        ]
        hold = generator_filter(f)
        pred = (B * hold + NOISE_TRUE) / (B + NOISE_TRUE)
        edges = [1.07, 2, 4, 8, 12, 16, 20.01]
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = (f >= lo) & (f < hi)
            per_rec = R[:, sel].mean(1)
            text.append(
                f"| {lo:g}-{min(hi, 20):g} | {10 * np.log10(per_rec.mean()):+.3f} | "
                f"{4.343 * per_rec.std() / per_rec.mean() / math.sqrt(per_rec.size):.3f} | "
                f"{10 * np.log10(np.mean(pred[sel])):+.3f} |"
            )
        z = (R.mean(0) - 1) / (R.std(0) / math.sqrt(R.shape[0]))
        text.append(
            f"\nPer line: χ²/n of the standardised mean ratios {np.mean(z**2):.2f} "
            f"({z.size} lines)."
        )
    if a.noise_reps > 0:
        # Gaussian noise with a known expectation
        text += ["", "## Gaussian noise (numpy synthesis), exact expectation", "", *head]
        for i, kind in enumerate(("white", "coloured")):
            res, st = gaussian_noise(kind, 60.0, a.noise_reps, grid, seed=7 + i)
            text += summary([(f"{kind} 60 s, {k}", v) for k, v in res.items()])
            text.append(
                f"| {kind}: exact dof {st.dof.min():.1f}-{st.dof.max():.1f}, ρ₁ "
                f"{np.nanmin(st.rho[:, 0]):.3f}-{np.nanmax(st.rho[:, 0]):.3f}, ρ₂ "
                f"{np.nanmin(st.rho[:, 1]):.3f}-{np.nanmax(st.rho[:, 1]):.3f} | | | | | |"
            )
    if a.suite:
        text += ["", "## Round-3 suite records (seed 3), final model", "", *suite_records(veh, trk)]
    text.append(f"\n{time.perf_counter() - t0:.0f} s in all.")
    out = "\n".join(text)
    print(out)
    if a.out:
        Path(a.out).write_text(out + "\n")


if __name__ == "__main__":
    main()
