"""rideq.measure.peaks against scipy.signal.find_peaks (an independent implementation
of the same definitions), on random curves, curves with flat tops and edge cases."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from rideq.measure.peaks import find_peaks, local_maxima

levels = st.lists(st.integers(-4, 4), min_size=0, max_size=60)  # ties and plateaus likely


def _same(x, **kw):
    mine, pm = find_peaks(x, **kw)
    ref, pr = signal.find_peaks(x, **kw)
    np.testing.assert_array_equal(mine, ref)
    for key in pm:
        np.testing.assert_allclose(pm[key], pr[key], rtol=0, atol=1e-12, err_msg=key)
    return mine


@settings(max_examples=300, deadline=None)
@given(levels, st.sampled_from([None, 0.5, 1.0, 3.0]), st.sampled_from([None, 1, 2.5]))
def test_integer_curves_with_plateaus(values, prominence, width):
    x = np.asarray(values, dtype=float)
    _same(x, prominence=prominence, width=width)
    _same(x, height=1.0)


@pytest.mark.parametrize("seed", range(20))
def test_smoothed_random_residuals(seed):
    """The calibration's use: a 3-line smoothed dB residual, prominence and width 1."""
    rng = np.random.default_rng(seed)
    r = np.convolve(rng.normal(0, 2, 800), np.ones(3) / 3, mode="same")
    for sign in (1, -1):
        idx = _same(sign * r, prominence=2.0, width=1)
        assert idx.size > 0 or seed > 100  # the curves do have such peaks


def test_flat_tops_and_ends():
    x = np.array([0, 2, 2, 2, 2, 1, 3, 3, 0, 5, 5, 5])
    assert list(local_maxima(x)) == [2, 6]  # an even top: its left middle; no peak at the end
    assert local_maxima(np.array([1.0, 2.0])).size == 0
    assert find_peaks(np.array([3.0, 1.0, 3.0]))[0].size == 0
