"""The accuracy promise holds on every BLAS kernel: checked against 40-digit arithmetic.

Issue 24: a modal result with a relative residual of 3.6e-11 was flagged accurate while
its PSD was 6.6e-5 of the peak away from the truth on one OpenBLAS kernel (SkylakeX,
Prescott) and not on another (Haswell, Zen).  Now ``accurate`` means the a posteriori
bound on every output PSD's error, relative to that output's peak, is within
:data:`rideq.response.FORWARD_ERROR_LIMIT`.  These tests build ill-conditioned systems on
purpose (stiffnesses and dampings over many decades, the issue's random draw, a
stiffness ladder up to where the bound crosses the limit) and check each result flagged
accurate against a reference solved in 40-digit arithmetic (mpmath, no BLAS): the
error is within the promise on every line and within the reported bound on the checked
lines.  CI runs them under several ``OPENBLAS_CORETYPE`` kernels (``.ci/run``).
"""

import mpmath
import numpy as np
import pytest

import rideq
from rideq.excitation import input_psd
from rideq.response import FORWARD_ERROR_LIMIT, _Engine, output_psd

TRACK = rideq.load_track("german-low")
V = 200 / 3.6
F = np.arange(0.2, 40.0 + 1e-9, 0.4)  # 100 lines: every one is checked against mpmath
BASE = rideq.load_vehicle("shinkansen100")


def reference_psd(lin, S, f, dps=40):
    """G_p(f) = Σ_k |ω² D X_k|² S_k with Z X_k = Σ_j (B_k + iω B_c)_j e^{-iωτ_j}, j of type k,
    solved per line by mpmath's LU in ``dps`` digits (no BLAS, no rideq kernel)."""
    mpmath.mp.dps = dps
    tau = lin.delays()
    n, p = lin.n, lin.outputs.shape[0]
    M, C, K = (mpmath.matrix(A.tolist()) for A in (lin.M, lin.C, lin.K))
    D = mpmath.matrix(lin.outputs.tolist())
    G = np.zeros((p, f.size))
    for i, fi in enumerate(f):
        w = 2 * mpmath.pi * mpmath.mpf(float(fi))
        Z = K + 1j * w * C - w**2 * M
        for kind in lin.kinds:
            rhs = mpmath.matrix(n, 1)
            for j, (_wheel, k) in enumerate(lin.inputs):
                if k != kind:
                    continue
                e = mpmath.exp(-1j * w * mpmath.mpf(float(tau[j])))
                for r in range(n):
                    rhs[r] += (float(lin.Bk[r, j]) + 1j * w * float(lin.Bc[r, j])) * e
            X = mpmath.lu_solve(Z, rhs)
            Y = D * X
            for q in range(p):
                G[q, i] += float(abs(w**2 * Y[q]) ** 2 * S[kind][i])
    return G


def ill_conditioned_cases():
    """Parameter sets spanning many decades: the issue's draw and deliberate extremes."""
    rng = np.random.default_rng(14)  # the draw of test_numerics (the failure)
    cases = []
    for _ in range(24):
        ch = {q: BASE.params[q] * 10.0 ** rng.uniform(-30, 30) for q in ("kp", "ks", "cp", "cs")}
        cases.append(ch)
    rng = np.random.default_rng(2024)
    for _ in range(8):
        ch = {q: BASE.params[q] * 10.0 ** rng.uniform(-8, 8) for q in ("kp", "ks", "cp", "cs")}
        cases.append(ch)
    for k in (1e11, 1e12, 1e13, 1e14):  # the bound grows as k·ε and crosses the limit
        cases.append({"kp": k, "ks": k, "kh": k})
    cases.append({"kp": 1e-30, "ks": 1e-30})  # vanishing suspension: modal basis fails
    cases.append({"cp": 1e-6, "cs": 1e-6})  # nearly undamped
    return cases


def _accepted():
    out = []
    for ch in ill_conditioned_cases():
        lin = BASE.with_changes(**ch).assemble(V)
        S = {k: input_psd(TRACK, k, F, V) for k in lin.kinds}
        r = output_psd(lin, S, F)
        out.append((ch, lin, S, r))
    return out


@pytest.mark.slow
def test_every_result_flagged_accurate_is_within_the_promise_of_a_40_digit_solve():
    results = _accepted()
    accepted = [x for x in results if x[3].accurate]
    flagged = [x for x in results if not x[3].accurate]
    # the cases exercise both outcomes, and both paths among the accepted ones
    assert len(accepted) >= 8 and len(flagged) >= 8
    assert {r.method for *_, r in accepted} == {"modal", "direct"}
    for _ch, _lin, _S, r in flagged:
        assert np.isnan(r.psd).all() and not r.error_bound <= FORWARD_ERROR_LIMIT
    for ch, lin, S, r in accepted:
        ref = reference_psd(lin, S, F)
        peak = ref.max(axis=1, keepdims=True)
        live = peak[:, 0] > 0
        err = np.abs(r.psd - ref)[live] / peak[live]
        assert np.all(r.psd[~live] == 0), ch
        assert err.max() <= FORWARD_ERROR_LIMIT, (ch, r.method, err.max(), r.error_bound)
        # on the checked lines the reported bound is a bound (the reference's own error
        # is ~1e-35: no allowance needed)
        ix = _Engine(lin, lin.outputs, lin.kinds).sample_lines(2 * np.pi * F)
        assert err[:, ix].max() <= r.error_bound, (ch, r.method, err[:, ix].max(), r.error_bound)


def test_the_bound_is_not_decorative():
    """A stiffness ladder: accepted with a bound that grows as k·ε, flagged once the bound
    exceeds the promise — never a finite value past it."""
    bounds = []
    for k in (1e8, 1e10, 1e12, 1e14, 1e16):
        lin = BASE.with_changes(kp=k, ks=k, kh=k).assemble(V)
        S = {q: input_psd(TRACK, q, F, V) for q in lin.kinds}
        r = output_psd(lin, S, F)
        bounds.append(r.error_bound)
        assert r.accurate == (r.error_bound <= FORWARD_ERROR_LIMIT)
        assert np.isfinite(r.psd).all() if r.accurate else np.isnan(r.psd).all()
    assert np.all(np.diff(bounds) > 0)  # monotone in the conditioning
    assert bounds[0] < 1e-9 < FORWARD_ERROR_LIMIT < bounds[-1]


@pytest.mark.slow
def test_a_tiny_residual_is_no_proof_the_bound_catches_wrong_direct_solves():
    """Draws 10 and 13 of the issue's random test: the direct solve leaves a relative
    residual of 2e-16 and was accepted before — yet its PSD is 100 % (draw 10) and 187 %
    (draw 13) of the peak away from a 40-digit solve.  The bound flags both."""
    cases = ill_conditioned_cases()
    for k in (10, 13):
        lin = BASE.with_changes(**cases[k]).assemble(V)
        S = {q: input_psd(TRACK, q, F, V) for q in lin.kinds}
        eng = _Engine(lin, lin.outputs, lin.kinds)
        w = 2 * np.pi * F
        res, bound = eng.check(w, "direct", [S[q] for q in eng.kinds], 2)
        Y = eng.responses(w, "direct")
        G = sum(np.abs(Y[i]) ** 2 * S[q] for i, q in enumerate(eng.kinds)) * w**4
        ref = reference_psd(lin, S, F)
        wrong = np.max(np.abs(G - ref) / ref.max(axis=1, keepdims=True))
        assert res < 1e-14 and wrong > 0.5  # a residual at round-off, a result far off
        assert not bound <= FORWARD_ERROR_LIMIT
        assert not output_psd(lin, S, F).accurate
