"""Numerics never silently wrong: every solve checks its own accuracy.

Cases of issue 14: an undamped vehicle, vanishing and enormous stiffnesses, and
random parameters over the accepted range.  Each result is either verified
against a reference rideq did not make for it (a converged limit, the direct
solve) or NaN with ``accurate = False`` and a warning naming the cause.
"""

import warnings

import numpy as np
import pytest

import rideq
import rideq.excitation
from rideq._validate import default_frequency
from rideq.excitation import track_response
from rideq.response import FORWARD_ERROR_LIMIT, output_psd

TRACK = rideq.load_track("german-low")
V = 200 / 3.6


def quiet_sweep(veh, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = rideq.sweep(veh, TRACK, **kw)
    return ds, [str(w.message) for w in caught]


def front_rms(veh, method="auto", df=0.05):
    f = default_frequency(80.0, df)
    r = track_response(veh.assemble(V), TRACK, f, method=method)
    return np.sqrt(np.trapezoid(r.psd, f, axis=-1))[0], r


@pytest.mark.parametrize("df", [0.5, 0.05, 0.01])
def test_undamped_vehicle_is_nan_and_flagged_on_every_grid(df):
    """All dampers 0: N_MV was 20.8 / 667 / 304 at df 0.5 / 0.05 / 0.01 (grid-dependent)."""
    veh = rideq.load_vehicle("shinkansen100").with_changes(cp=0.0, cs=0.0, mode_damping=[0.0])
    ds, msgs = quiet_sweep(veh, speed_kmh=[200.0], frequency=default_frequency(30.0, df))
    assert not ds.accurate.values.any() and ds.stable.values.all()
    assert np.isnan(ds.psd.values).all() and np.isnan(ds.n_mv.values).all()
    assert np.isnan(ds.rms.values).all()
    assert ds.attrs["undamped_modes_hz"] != ""
    assert ds.min_damping_ratio.values[0] < 1e-6
    assert any("undamped mode" in m and "accurate=False" in m for m in msgs)


def test_vanishing_suspension_stiffness_converges_not_garbage():
    """kp = ks = 1e-30: the modal basis is inaccurate (residual check fails), the engine
    falls back to the direct solve and returns the converged value of kp = ks -> 0."""
    base = rideq.load_vehicle("shinkansen100")
    ref, _ = front_rms(base.with_changes(kp=1e-3, ks=1e-3), method="direct")
    tiny = base.with_changes(kp=1e-30, ks=1e-30)
    got, r = front_rms(tiny)
    assert r.accurate and r.method == "direct" and r.error_bound <= FORWARD_ERROR_LIMIT
    np.testing.assert_allclose(got, ref, rtol=1e-6)
    # the modal path alone is refused by its own residual, never a finite wrong number
    _, rm = front_rms(tiny, method="modal")
    assert not rm.accurate and rm.error_bound > FORWARD_ERROR_LIMIT and np.isnan(rm.psd).all()


@pytest.mark.parametrize("k", [1e25, 1e100])
def test_enormous_stiffness_converged_or_flagged(k):
    """All stiffnesses 1e25 or 1e100: converged to the rigid limit (1e14 already is), or NaN."""
    base = rideq.load_vehicle("shinkansen100")
    ref, _ = front_rms(base.with_changes(kp=1e14, ks=1e14, kh=1e14), method="direct")
    ds, msgs = quiet_sweep(
        base.with_changes(kp=k, ks=k, kh=k), speed_kmh=[200.0], frequency=default_frequency()
    )
    rms = float(ds.rms.sel(location="front", direction="z").values[0])
    if ds.accurate.values[0] and ds.stable.values[0]:
        np.testing.assert_allclose(rms, ref, rtol=1e-3)
    else:
        assert np.isnan(rms) and np.isnan(ds.n_mv.values).all()
        assert any("accurate=False" in m for m in msgs)
    # a passive model (no creep) is stable whatever the rounding of its eigenvalues
    assert ds.stable.values[0]


def test_random_parameters_pass_their_check_or_are_flagged():
    """Random scalings of every stiffness and damping over 1e-30..1e30: each accurate
    result agrees with the direct solve; the others are NaN."""
    rng = np.random.default_rng(14)
    base = rideq.load_vehicle("shinkansen100")
    f = default_frequency(40.0, 0.2)
    checked = flagged = 0
    for _ in range(24):
        ch = {p: base.params[p] * 10.0 ** rng.uniform(-30, 30) for p in ("kp", "ks", "cp", "cs")}
        lin = base.with_changes(**ch).assemble(V)
        S = {k: rideq.excitation.input_psd(TRACK, k, f, V) for k in lin.kinds}
        auto = output_psd(lin, S, f)
        assert auto.stable  # passive: no creep
        if not auto.accurate:
            assert np.isnan(auto.psd).all() and not auto.error_bound <= FORWARD_ERROR_LIMIT
            flagged += 1
            continue
        ref = output_psd(lin, S, f, method="direct")
        scale = np.abs(ref.psd).max(axis=1, keepdims=True)
        assert np.max(np.abs(auto.psd - ref.psd) / scale) < 1e-6
        checked += 1
    assert checked >= 3 and flagged >= 3  # the draw exercises both outcomes


def test_residual_check_sees_a_wrong_solve(monkeypatch):
    """The check is not decorative: a corrupted modal basis is caught and replaced."""
    import rideq.response as resp

    lin = rideq.load_vehicle("aalrt").assemble(V)
    f = default_frequency(20.0, 0.1)
    S = {k: rideq.excitation.input_psd(TRACK, k, f, V) for k in lin.kinds}
    good = output_psd(lin, S, f)
    real_eig = resp._eig

    def perturbed(M, C, K):
        lam, Vec, W, cond, norm = real_eig(M, C, K)
        return lam * (1 + 1e-4), Vec, W, cond, norm

    monkeypatch.setattr(resp, "_eig", perturbed)
    bad = output_psd(lin, S, f, method="modal")
    assert not bad.accurate and bad.error_bound > FORWARD_ERROR_LIMIT and np.isnan(bad.psd).all()
    auto = output_psd(lin, S, f)
    assert auto.accurate and auto.method == "direct"
    scale = good.psd.max(axis=1, keepdims=True)
    assert np.max(np.abs(auto.psd - good.psd) / scale) < 1e-8


def test_lightly_damped_mode_narrower_than_the_grid_is_reported():
    """A contact mode with zeta ~ 1e-4 on a 0.5 Hz grid: the r.m.s. depends on the grid."""
    veh = rideq.load_vehicle("shinkansen100").with_changes(kp=1e12, ks=1e12, kh=1e12)
    ds, msgs = quiet_sweep(veh, speed_kmh=[200.0], frequency=default_frequency(80.0, 0.5))
    assert ds.attrs["unresolved_modes_hz"] != ""
    assert any("smaller df" in m for m in msgs)
    ok, _ = quiet_sweep(
        rideq.load_vehicle("shinkansen100"), speed_kmh=[200.0], frequency=default_frequency()
    )
    assert ok.attrs["unresolved_modes_hz"] == "" and ok.accurate.values.all()
