"""Time-series path: exact single-pass weighting, block statistics, agreement with PSD path."""

import numpy as np
import pytest

import rideq.comfort as rc
from rideq.errors import InputError

WEIGHTINGS = [
    ("Wb", "EN 12299"),
    ("Wb", "ISO 2631-4"),
    ("Wk", "ISO 2631-1"),
    ("Wd", "EN 12299"),
    ("Wc", "EN 12299"),
    ("Wp", "EN 12299"),
]


@pytest.mark.parametrize("fs", [200.0, 512.0])
@pytest.mark.parametrize("name,standard", WEIGHTINGS)
def test_sine_gain_and_phase_match_analytic_weighting_up_to_0_4_fs(name, standard, fs):
    """Measured steady-state gain of sines (frequencies off the FFT lines)."""
    n = int(40 * fs)
    t = np.arange(n) / fs
    f0 = np.geomspace(0.3, 0.4 * fs, 20)
    y = rc.weight_series(np.sin(2 * np.pi * f0[:, None] * t), fs, name, standard)
    mid = (t >= 15) & (t < 30)
    gains = []
    for i, f in enumerate(f0):
        basis = np.stack(
            [np.sin(2 * np.pi * f * t[mid]), np.cos(2 * np.pi * f * t[mid]), np.ones(mid.sum())],
            axis=1,
        )
        c, *_ = np.linalg.lstsq(basis, y[i, mid], rcond=None)
        gains.append(c[0] + 1j * c[1])  # y = |g| sin(ωt + φ)
    g = np.array(gains)
    w = rc.weighting(f0, name, standard)
    assert np.max(np.abs(np.abs(g) / np.abs(w) - 1)) < 0.02
    assert np.max(np.abs(np.angle(g / w))) < 0.02  # single pass: W's phase, not zero phase


@pytest.mark.parametrize("name,standard", WEIGHTINGS[:4])
def test_frequency_response_of_the_discrete_operation(name, standard):
    fs, n = 200.0, 8000
    x = np.zeros(n)
    k0 = n // 2
    x[k0] = 1.0
    h = rc.weight_series(x, fs, name, standard, remove_mean=False)
    f = np.geomspace(0.3, 0.4 * fs, 150)
    dtft = np.exp(-2j * np.pi * np.outer(f, np.arange(n) - k0) / fs) @ h
    w = rc.weighting(f, name, standard)
    np.testing.assert_allclose(np.abs(dtft), np.abs(w), rtol=1e-3)
    # nearly causal: W is cut at Nyquist, leaving a small fs/2 ringing before the impulse
    assert np.sum(h[:k0] ** 2) < 1e-3 * np.sum(h**2)


def _floor_psd(f):
    r1, r2 = f / 1.1, f / 8.0
    return (
        1e-3
        * (
            (1 + (0.4 * r1) ** 2) / ((1 - r1**2) ** 2 + (0.4 * r1) ** 2)
            + 0.3 * (1 + (0.1 * r2) ** 2) / ((1 - r2**2) ** 2 + (0.1 * r2) ** 2)
        )
        / (1 + (f / 20) ** 4)
    )


def _synthesise(fs, duration, psd_fn, seed):
    """Random-phase harmonic synthesis on the FFT lines: a_k = √(2 G Δf)."""
    n = int(fs * duration)
    df = fs / n
    f = np.arange(1, n // 2) * df
    rng = np.random.default_rng(seed)
    amp = np.sqrt(2 * psd_fn(f) * df)
    spec = np.zeros(n // 2 + 1, complex)
    spec[1 : n // 2] = 0.5 * n * amp * np.exp(1j * rng.uniform(0, 2 * np.pi, f.size))
    return np.fft.irfft(spec, n)


@pytest.mark.parametrize("direction,name", [("z", "Wb"), ("y", "Wd")])
def test_psd_path_and_time_series_path_agree_within_2_percent(direction, name):
    fs, duration = 200.0, 120.0
    x = _synthesise(fs, duration, _floor_psd, seed=4)
    acc = {"z": x} if direction == "z" else {"z": 0.1 * x, "y": x}
    res = rc.evaluate_series(acc, fs)
    f = np.arange(0.01, 100.0, 0.01)
    psd_path = float(rc.weighted_rms(f, _floor_psd(f), name))
    assert res.weighted_rms[direction] == pytest.approx(psd_path, rel=0.02)
    assert res.rms[direction] == pytest.approx(np.sqrt(np.trapezoid(_floor_psd(f), f)), rel=0.02)
    # Sperling Wz and one-third-octave bands through both paths
    key = "vertical" if direction == "z" else "lateral"
    wz_psd = float(rc.sperling_wz(f, _floor_psd(f), key))
    assert res.wz[key] == pytest.approx(wz_psd, rel=0.01)
    bands_psd = rc.third_octave_rms(f, _floor_psd(f)).values
    np.testing.assert_allclose(res.bands[direction].values[3:], bands_psd[3:], rtol=0.05)


def test_gravity_offset_is_removed():
    fs = 200.0
    x = _synthesise(fs, 30.0, _floor_psd, seed=1)
    a = rc.evaluate_series({"z": x}, fs)
    b = rc.evaluate_series({"z": x + 9.81}, fs)
    assert b.weighted_rms["z"] == pytest.approx(a.weighted_rms["z"], rel=1e-9)
    assert b.rms["z"] == pytest.approx(a.rms["z"], rel=1e-9)
    assert b.wz == pytest.approx(a.wz, rel=1e-9)


def test_block_and_running_rms_of_sines():
    fs = 100.0
    t = np.arange(int(23 * fs)) / fs
    x = 0.4 * np.sin(2 * np.pi * 2.0 * t)
    blocks = rc.block_rms(x, fs)
    assert blocks.shape == (4,)  # incomplete last block dropped
    np.testing.assert_allclose(blocks, 0.4 / np.sqrt(2), rtol=1e-12)
    tt, cc = rc.running_rms(x, fs, 5.0, 0.5)
    assert tt[0] == 5.0 and tt[1] == 5.5
    np.testing.assert_allclose(cc, 0.4 / np.sqrt(2), rtol=1e-12)


def test_n_mv_from_sines_matches_closed_form():
    fs, duration = 200.0, 310.0
    t = np.arange(int(fs * duration)) / fs
    az, ay = 0.2 * np.sin(2 * np.pi * 6.0 * t), 0.1 * np.sin(2 * np.pi * 1.0 * t)
    res = rc.evaluate_series({"z": az, "y": ay}, fs)
    a_z = abs(rc.weighting(6.0, "Wb")) * 0.2 / np.sqrt(2)
    a_y = abs(rc.weighting(1.0, "Wd")) * 0.1 / np.sqrt(2)
    assert res.attrs["zones_complete"] and len(res.zone_blocks) == 1
    assert res.n_mv[0] == pytest.approx(6 * np.hypot(a_z, a_y), rel=2e-3)
    assert res.n_mv_stationary == pytest.approx(6 * np.hypot(a_z, a_y), rel=2e-3)
    assert res.missing == ("x",)
    assert res.p95["z"] == pytest.approx(a_z, rel=2e-3)


def test_iso_standards_use_their_vertical_weighting_and_skip_n_mv():
    fs = 200.0
    x = _synthesise(fs, 20.0, _floor_psd, seed=2)
    iso4 = rc.evaluate_series({"z": x}, fs, standard="ISO 2631-4")
    iso1 = rc.evaluate_series({"z": x}, fs, standard="iso2631-1")
    assert iso4.weighting["z"] == "Wb" and iso4.attrs["parameter_set_z"] == "Wb:iso8041"
    assert iso1.weighting["z"] == "Wk" and iso1.n_mv is None
    en = rc.evaluate_series({"z": x}, fs, parameter_set="iso8041")
    assert en.weighted_rms["z"] == pytest.approx(iso4.weighted_rms["z"], rel=1e-12)


def test_dataset_variables_have_units():
    fs = 200.0
    x = _synthesise(fs, 12.0, _floor_psd, seed=3)
    ds = rc.evaluate_series({"z": x, "y": 0.5 * x}, fs).to_dataset()
    for name in ("weighted_rms", "wz", "n_mv", "third_octave_rms", "block_rms", "cc", "p95"):
        assert "units" in ds[name].attrs, name
    assert ds["n_mv"].attrs["n_mv_basis"].startswith("P95")
    assert ds.attrs["parameter_set_z"] == "Wb:en12299-analyzer-fit"
    assert list(ds["direction"].values) == ["z", "y"]


@pytest.mark.parametrize(
    "acc,fs,match",
    [
        ({"z": np.zeros(4 * 200)}, 200.0, "shorter than one 5-s block"),
        ({"z": np.zeros(100 * 100)}, 100.0, "too low for the weighting band"),
        ({"z": np.r_[np.zeros(2000), np.nan]}, 200.0, "not finite"),
        ({"z": np.zeros(2000), "y": np.zeros(1999)}, 200.0, "equal lengths"),
        ({}, 200.0, "no acceleration channel"),
        ({"z": None, "y": None}, 200.0, "no acceleration channel"),
        ({"z": np.zeros(2000), "w": np.zeros(2000)}, 200.0, "unknown direction"),
    ],
)
def test_bad_series(acc, fs, match):
    with pytest.raises(InputError, match=match):
        rc.evaluate_series(acc, fs)


def test_lower_fmax_allows_slow_sampling():
    fs = 100.0
    x = _synthesise(fs, 20.0, _floor_psd, seed=5)
    res = rc.evaluate_series({"z": x}, fs, fmax=40.0)
    assert res.bands["z"].nominal[-1] == 40.0


def _wd_closed_form(f):
    """|Wd(j2πf)| from ISO 2631-1:1997 Annex A (f1 0.4, f2 100, f3 = f4 = 2 Hz, Q4 0.63)."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w4 = 2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 2.0
    q = 1 / np.sqrt(2)
    h_h = s**2 / (s**2 + w1 * s / q + w1**2)
    h_l = w2**2 / (s**2 + w2 * s / q + w2**2)
    h_t = (1 + s / w4) / (1 + s / (0.63 * w4) + (s / w4) ** 2)
    return np.abs(h_h * h_l * h_t)


def _sperling_lateral_closed_form(f, amp):
    """Sperling Wz of sines: (Σ (1.25·B_v(f)·A[cm/s²])²)^0.15 (Sperling & Betzhold 1956)."""
    f = np.asarray(f, dtype=float)
    num = 1.911 * f**2 + (0.25 * f**2) ** 2
    den = (1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2
    b_v = 0.588 * np.sqrt(num / den)
    return float(np.sum((1.25 * b_v * 100 * np.asarray(amp)) ** 2) ** 0.15)


def test_lateral_only_record_gives_wd_rms_sperling_y_and_labelled_n_mv():
    """A y-only record (no z): Wd r.m.s., Sperling lateral and N_MV (y only) from closed forms."""
    fs, duration = 200.0, 300.0
    t = np.arange(int(fs * duration)) / fs
    freqs, amps = np.array([1.0, 4.0]), np.array([0.3, 0.1])  # whole periods in 5 s and 300 s
    ay = 0.02 + (amps[:, None] * np.sin(2 * np.pi * freqs[:, None] * t)).sum(axis=0)
    res = rc.evaluate_series({"y": ay}, fs)
    a_w = float(np.sqrt(np.sum((_wd_closed_form(freqs) * amps) ** 2 / 2)))
    # start-up transient of the 0.4-Hz high-pass (decay rate ζω1 = 1.78 1/s) holds about
    # A²/(4ζω1) ≈ 0.14·A² s of energy: < 0.1 % of the mean square over 300 s
    assert res.weighted_rms["y"] == pytest.approx(a_w, rel=1e-3)
    assert res.rms["y"] == pytest.approx(np.sqrt(np.sum(amps**2) / 2), rel=1e-9)
    assert res.missing == ("x", "z") and res.weighting == {"y": "Wd"}
    assert res.n_mv_label == "N_MV (y only)"
    assert res.n_mv[0] == pytest.approx(6 * a_w, rel=1e-3)
    assert res.n_mv_stationary == pytest.approx(6 * a_w, rel=1e-3)
    assert res.vibration_total == pytest.approx(a_w, rel=1e-3)
    assert set(res.wz) == {"lateral"}
    # periodogram lines fall on the sines (whole periods): the spectral Wz is exact
    assert res.wz["lateral"] == pytest.approx(_sperling_lateral_closed_form(freqs, amps), rel=1e-9)
    text = "\n".join(res.summary_lines())
    assert "N_MV (y only), P95 of 5-s r.m.s., zone 1" in text
    assert "N_MV (y only), stationary r.m.s." in text
    assert "Sperling Wz lateral" in text and "vertical" not in text
    assert "a_v (k = 1; y only)" in text
    ds = res.to_dataset()
    assert list(ds["direction"].values) == ["y"]
    assert ds["n_mv"].attrs["missing_directions"] == "x,z"
    assert "N_MV (y only)" in ds["n_mv"].attrs["long_name"]


def test_full_record_n_mv_label_has_no_axis_note():
    fs = 200.0
    x = _synthesise(fs, 12.0, _floor_psd, seed=6)
    res = rc.evaluate_series({"z": x, "y": 0.5 * x, "x": 0.2 * x}, fs)
    assert res.missing == () and res.n_mv_label == "N_MV"
    assert "N_MV, P95 of 5-s r.m.s., zone 1" in "\n".join(res.summary_lines())
    total = np.sqrt(sum(v**2 for v in res.weighted_rms.values()))
    assert res.vibration_total == pytest.approx(total)
