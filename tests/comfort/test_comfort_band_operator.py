"""Sparse band weights (``band_operator``) and the N_MV block variance against references.

The band integrals are checked against the running-sum path (:func:`cumulative`, the
implementation they replace, kept as the fallback for huge grids) and against closed
forms; the finite-block variance of :func:`block_statistics` against a dense O(n²)
evaluation of its defining double sum.  Tolerances are floating-point error bounds:

* running sums: each cumulative value is a sequential sum of N − 1 segment terms plus
  a local term, error ≤ (N + 8) ε ∫|p| over the grid; a band is the difference of two
  such values, and the sparse weights add at most (k + 3) ε ∫_band |p| — together
  ≤ 2 (N + 10) ε ∫|p|;
* block variance: the dense double sum of n² terms with |kernel| ≤ 1 errs by at most
  n² ε (Σ c)² / n ≤ n ε (Σ c)² (pairwise-free worst case per row, rows summed), the FFT
  path by at most 5 log₂(nfft) ε ‖H‖∞ ‖c‖² with ‖H‖∞ ≤ 1/(hT) + 2 the kernel's
  spectrum (Σ_k sinc²(k h T) ≤ 1/(hT) + 1) and ‖c‖² ≤ (Σ c)².
"""

import math

import numpy as np
import pytest

from rideq.comfort import _spectral, en12299
from rideq.comfort._spectral import band_integral, band_operator, cumulative

EPS = np.finfo(float).eps


def _reference(f, p, lo, up, rule):
    """Band integrals as differences of running sums (the pre-operator implementation)."""
    c = cumulative(f, p, np.concatenate([up, lo]), rule)
    return c[..., : up.size] - c[..., up.size :]


@pytest.mark.parametrize("rule", ["trapezoid", "bins"])
@pytest.mark.parametrize("n", [2, 7, 500, 4096])
def test_band_weights_equal_running_sums(rule, n):
    rng = np.random.default_rng(n)
    f = np.sort(rng.uniform(0.0, 100.0, n)) if n < 4096 else np.linspace(0.05, 80.0, n)
    p = rng.random((3, 2, n)) * rng.choice([1.0, 1e-8, 1e6], size=(3, 2, 1))
    lo = rng.uniform(-10.0, 110.0, 400)
    up = lo + rng.uniform(-5.0, 20.0, 400)  # some reversed, some beyond the grid
    lo[:4], up[:4] = [f[0], f[1], f[-1], 50.0], [f[-1], f[1], f[-1], 50.0]  # whole, empty
    got = band_integral(f, p, lo, up, rule)
    ref = _reference(f, p, lo, up, rule)
    lo_, hi_ = _spectral.extent(f, rule)
    total = _reference(f, p, np.array([lo_]), np.array([hi_]), rule)
    tol = 2 * (n + 10) * EPS * total
    assert got.shape == ref.shape == (3, 2, 400)
    assert np.all(np.abs(got - ref) <= tol), np.max(np.abs(got - ref) / tol)


@pytest.mark.parametrize("rule", ["trapezoid", "bins"])
def test_band_weights_closed_forms(rule):
    """Trapezoid: a linear PSD is integrated exactly; bins: a flat PSD over covered bins."""
    rng = np.random.default_rng(3)
    f = np.sort(rng.uniform(1.0, 60.0, 300))
    alpha, beta = 2.0e-3, 5.0e-5
    p = alpha + beta * f if rule == "trapezoid" else np.full(f.size, alpha)
    lo_, hi_ = _spectral.extent(f, rule)
    a = rng.uniform(lo_, hi_, 200)
    b = np.minimum(a + rng.uniform(0.0, 10.0, 200), hi_)
    got = band_integral(f, p, a, b, rule)
    exact = alpha * (b - a) + (beta * (b**2 - a**2) / 2 if rule == "trapezoid" else 0.0)
    # weights: (k + 3) ε per band on non-negative terms, plus the rounding of the exact form
    tol = (f.size + 10) * EPS * (alpha * (hi_ - lo_) + beta * hi_**2)
    np.testing.assert_allclose(got, exact, rtol=0, atol=tol)


def test_oversized_operator_falls_back_to_running_sums(monkeypatch):
    f = np.linspace(0.0, 10.0, 101)
    p = np.random.default_rng(0).random((2, 101))
    lo, up = np.array([0.5, 2.0]), np.array([7.25, 9.0])
    fast = band_integral(f, p, lo, up)
    monkeypatch.setattr(_spectral, "_OPERATOR_ENTRIES", 10)
    monkeypatch.setattr(_spectral, "_OPERATORS", {})
    assert band_operator(f, lo, up) is None
    slow = band_integral(f, p, lo, up)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=2 * 111 * EPS * np.trapezoid(p, f).max())


def test_cell_masses_equal_running_sum_differences():
    f = np.linspace(0.05, 80.0, 4096)
    g = np.random.default_rng(1).random((4, 4096)) * np.exp(-f / 10.0)
    masses, u0, h = en12299._cell_masses(f, g, 5.0, "trapezoid")
    edges = f[0] + h * np.arange(masses.shape[-1] + 1)
    ref = np.diff(cumulative(f, g, edges, "trapezoid"), axis=-1)
    total = np.trapezoid(g, f)[:, None]
    assert u0 == pytest.approx(f[0] + 0.5 * h, rel=1e-15)
    assert np.all(np.abs(masses - ref) <= 2 * (f.size + 10) * EPS * total)


def _dense_variance(c, u0, h, block_s):
    """Σ_jk c_j c_k [F_T((j − k)h) + F_T(2u0 + (j + k)h)], F_T(ν) = sinc²(νT), directly.

    As in the engine, the sum-frequency term keeps the cells below 20/T (beyond, its
    kernel is below 1/(20π)² of its peak: a documented truncation of the method).
    """
    n = c.shape[-1]
    j = np.arange(n)
    k = np.sinc((j[:, None] - j[None, :]) * h * block_s) ** 2
    mcut = int(min(n, max(2, math.ceil((20.0 / block_s - u0) / h) + 1)))
    low = j < mcut
    k_sum = np.sinc((2 * u0 + (j[:, None] + j[None, :]) * h) * block_s) ** 2
    k += np.where(low[:, None] & low[None, :], k_sum, 0.0)
    return np.einsum("rj,jk,rk->r", c, k, c)


@pytest.mark.parametrize("fmax", [3.0, 12.0])
def test_block_variance_equals_dense_double_sum(fmax):
    rng = np.random.default_rng(int(fmax))
    f = np.linspace(0.1, fmax, 257)
    # lightly damped modes and broadband content: small and large degrees of freedom
    fn = rng.uniform(0.5, fmax, (6, 1))
    g = 1.0 / ((1 - (f / fn) ** 2) ** 2 + (0.1 * f / fn) ** 2) + rng.random((6, 1))
    masses, u0, h = en12299._cell_masses(f, g, 5.0, "trapezoid")
    var = en12299._block_variance(masses, u0, h, 5.0)
    ref = _dense_variance(masses, u0, h, 5.0)
    n = masses.shape[-1]
    nfft = 1 << math.ceil(math.log2(2 * n))
    s = masses.sum(axis=-1)
    tol = (n + 5 * math.log2(nfft) * (1.0 / (h * 5.0) + 2.0)) * EPS * s**2
    assert np.all(np.abs(var - ref) <= tol), np.max(np.abs(var - ref) / tol)
    # and the percentile pipeline on top is the χ² formula of that variance: ν = 2 (∫G)²/Var
    # with ∫G from the band weights and np.trapezoid (each ≤ (N + 10) ε relative)
    st = en12299.block_statistics(f, g)
    nu = 2 * np.trapezoid(g, f) ** 2 / ref
    rtol = 4 * (f.size + 10) * EPS + tol / ref
    assert np.all(np.abs(st.nu - nu) <= rtol * nu)


@pytest.mark.parametrize("m", [1, 5, 213])
@pytest.mark.parametrize("bands", [1, 30])
def test_serial_product_is_the_matrix_product(m, bands):
    """band_integral's dense product in stacked row blocks (no BLAS threads) equals a @ b:
    both form each element as one dot product of k terms, so each errs by at most
    γ_k (|a||b|) (Higham 2002, §3.5) and they differ by at most twice that; the row
    blocks cover every row once (a ragged last block included)."""
    rng = np.random.default_rng(m + bands)
    k = 4096
    a = rng.standard_normal((m, k))
    b = rng.standard_normal((k, bands))
    got = _spectral._serial_product(a, b)
    gamma = k * EPS / (1 - k * EPS)
    assert got.shape == (m, bands)
    assert np.all(np.abs(got - a @ b) <= 2 * gamma * (np.abs(a) @ np.abs(b)))
    r = max(1, _spectral._SERIAL_PRODUCT // (k * bands))
    assert r * k * bands <= _spectral._SERIAL_PRODUCT or r == 1
