"""Frequency weightings: published table values, limits, form equivalence, inputs."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import integrate, signal

import rideq.comfort as rc
from rideq.comfort.weighting import WeightingParameters
from rideq.errors import InputError

DATA = Path(__file__).parent / "data" / "weighting_magnitudes.csv"
TABLE = pd.read_csv(DATA, comment="#")
COLUMNS = {
    "Wk": ("Wk", "ISO 2631-1", None),
    "Wd": ("Wd", "ISO 2631-1", None),
    "Wc": ("Wc", "ISO 2631-1", None),
    "Wb_ISO": ("Wb", "ISO 2631-4", None),
    "Wb_EN": ("Wb", "EN 12299", None),
    "Wb_EN_codes": ("Wb", "EN 12299", "en12299-public-codes"),
}
HALF_LAST_DIGIT = 0.0005  # table printed with 3 decimals


@pytest.mark.parametrize("column", list(COLUMNS))
def test_magnitude_matches_reference_table(column):
    name, standard, pset = COLUMNS[column]
    w = np.abs(rc.weighting(TABLE["f_hz"].to_numpy(), name, standard, parameter_set=pset))
    dev = np.abs(w - TABLE[column].to_numpy())
    assert dev.max() <= HALF_LAST_DIGIT, (column, TABLE["f_hz"].iloc[int(dev.argmax())], dev.max())


def _polynomial_weighting(f, q4, q5, q6, k=0.4):
    """|Wb| in the DC-normalised writing, multiplied out into polynomials in s
    and evaluated by scipy.signal.freqs (independent of rideq's factors)."""
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * x for x in (0.4, 100.0, 16.0, 16.0, 2.5, 4.0))
    q = 1 / np.sqrt(2)
    num = np.polymul([w2**2, 0, 0], np.polymul([1 / w3, 1], [1 / w5**2, 1 / (q5 * w5), 1]))
    den = np.polymul(
        np.polymul([1, w1 / q, w1**2], [1, w2 / q, w2**2]),
        np.polymul([1 / w4**2, 1 / (q4 * w4), 1], [1 / w6**2, 1 / (q6 * w6), 1]),
    )
    _, h = signal.freqs(k * num, den, worN=2 * np.pi * np.asarray(f))
    return np.abs(h)


def test_en_wb_default_is_the_analyzer_fit_set_at_band_centres():
    """EN 12299 Wb default: Q4 0.55, Q5 0.8, Q6 0.8 (f3 = f4 = 16, f5 = 2.5, f6 = 4 Hz).

    |W| at the one-third-octave centres 0.5-80 Hz computed from those parameters
    by an independent polynomial evaluation; the printed-codes set (Q4 0.63) and
    the ISO 8041 set stay selectable by name."""
    p = rc.weighting_parameters("Wb", "EN 12299")
    assert p.parameter_set == "en12299-analyzer-fit" and p.default and p.confidence == "V1"
    assert (p.f3, p.f4, p.q4, p.f5, p.q5, p.f6, p.q6) == (16, 16, 0.55, 2.5, 0.8, 4, 0.8)
    assert "DISPUTED" in p.assumption and "1.4 %" in p.source
    centres = 1000.0 * 10.0 ** (np.arange(-33, 20) / 10.0)  # exact base-10 centres 0.5-80 Hz
    got = np.abs(rc.weighting(centres, "Wb", "EN 12299"))
    np.testing.assert_allclose(got, _polynomial_weighting(centres, 0.55, 0.8, 0.8), rtol=1e-10)
    codes = rc.weighting_parameters("Wb", "EN 12299", "en12299-public-codes")
    assert codes.q4 == 0.63 and not codes.default and "DISPUTED" in codes.assumption
    np.testing.assert_allclose(
        np.abs(codes.response(centres)), _polynomial_weighting(centres, 0.63, 0.8, 0.8), rtol=1e-10
    )
    iso = rc.weighting_parameters("Wb", "EN 12299", "iso8041")
    np.testing.assert_allclose(
        np.abs(iso.response(centres)), np.abs(rc.weighting(centres, "Wb", "ISO 2631-4")), rtol=1e-14
    )
    # the fitted set lies below the ISO Wb around the 4-8 Hz peak (the analyzer's EN Wb
    # output is 2-4 % below its ISO Wb), the printed set above it at 8-31.5 Hz
    band = (centres >= 4) & (centres <= 8)
    assert np.all(got[band] < np.abs(rc.weighting(centres[band], "Wb", "ISO 2631-4")))


def test_wd_wc_same_in_en_and_iso():
    f = np.geomspace(0.1, 200, 50)
    for name in ("Wd", "Wc"):
        a = rc.weighting(f, name, "EN 12299")
        b = rc.weighting(f, name, "ISO 2631-1")
        c = rc.weighting(f, name, "ISO 2631-4")
        np.testing.assert_allclose(a, b, rtol=1e-14)
        np.testing.assert_allclose(a, c, rtol=1e-14)


def _asymptotes(p: WeightingParameters):
    """Closed-form low- and high-frequency limits of |W| for the table's forms."""
    dc_step = 1.0 if not p.has_step else ((p.f5 / p.f6) ** 2 if p.form == "iso" else 1.0)
    hf_step = 1.0 if not p.has_step else (1.0 if p.form == "iso" else (p.f6 / p.f5) ** 2)

    def low(f):
        hp = (f / p.f1) ** 2 if p.f1 > 0 else 1.0
        return p.k * dc_step * hp

    def high(f):
        return p.k * hf_step * (p.f2 / f) ** 2 * p.f4**2 / (p.f3 * f)

    return low, high


@pytest.mark.parametrize(
    "name,standard",
    [
        ("Wb", "EN 12299"),
        ("Wb", "ISO 2631-4"),
        ("Wk", "ISO 2631-1"),
        ("Wd", "EN 12299"),
        ("Wc", "EN 12299"),
        ("Wp", "EN 12299"),
    ],
)
def test_dc_and_high_frequency_limits(name, standard):
    p = rc.weighting_parameters(name, standard)
    low, high = _asymptotes(p)
    f_lo, f_hi = 1e-4, 1e5
    assert abs(rc.weighting(f_lo, name, standard)) == pytest.approx(low(f_lo), rel=1e-3)
    assert abs(rc.weighting(f_hi, name, standard)) == pytest.approx(high(f_hi), rel=1e-3)


def test_wp_has_unit_dc_gain_and_zero_phase_at_dc():
    h = rc.weighting(1e-6, "Wp", "EN 12299")
    assert h.real == pytest.approx(1.0, abs=1e-6) and abs(h.imag) < 1e-5


def test_dc_normalised_k04_equals_iso_form_k1024():
    f = np.geomspace(0.01, 1000, 400)
    for standard in ("EN 12299", "ISO 2631-4"):
        p = rc.weighting_parameters("Wb", standard)
        dc = p.in_form("dc-normalised")
        iso = p.in_form("iso")
        assert iso.k == pytest.approx(dc.k * (4.0 / 2.5) ** 2, rel=1e-12)
        np.testing.assert_allclose(dc.response(f), iso.response(f), rtol=1e-12)
    en = rc.weighting_parameters("Wb", "EN 12299")
    assert en.form == "dc-normalised" and en.k == 0.4
    assert en.in_form("iso").k == pytest.approx(1.024, rel=1e-12)
    # mixing the K of one writing with the other is wrong by (f6/f5)^2 = 2.56
    from dataclasses import replace

    wrong = replace(en, form="iso")
    ratio = np.abs(wrong.response(f)) / np.abs(en.response(f))
    np.testing.assert_allclose(ratio, 1 / 2.56, rtol=1e-12)


def test_en_and_iso_wb_differ_by_about_13_percent_at_10_to_20_hz():
    """The printed-codes EN set exceeds the ISO Wb by ~13 % at 10-20 Hz; the default
    (analyzer-fit) set lies 0.7-3 % below it there (same Q4 = 0.55)."""
    f = np.linspace(10, 20, 101)
    iso = np.abs(rc.weighting(f, "Wb", "ISO 2631-4"))
    codes = np.abs(rc.weighting(f, "Wb", "EN 12299", parameter_set="en12299-public-codes"))
    assert 1.10 < (codes / iso).max() < 1.16
    r = np.abs(rc.weighting(f, "Wb", "EN 12299")) / iso
    assert np.all((r < 1) & (r > 0.97))


def test_parameter_sets_and_attrs():
    en = rc.weighting_parameters("Wb", "EN 12299")
    assert en.parameter_set == "en12299-analyzer-fit" and en.confidence == "V1"
    assert "DISPUTED" in en.assumption
    alt = rc.weighting_parameters("Wb", "EN 12299", parameter_set="iso8041")
    f = np.geomspace(0.1, 100, 30)
    np.testing.assert_allclose(alt.response(f), rc.weighting(f, "Wb", "ISO 2631-4"), rtol=1e-14)
    r = rc.weighted_rms(f, np.ones_like(f), "Wb", parameter_set="iso8041")
    assert r.attrs["standard"] == "EN 12299"
    assert r.attrs["parameter_set"] == "iso8041"
    assert r.attrs["edition"] == "EN 12299:2009"
    custom = WeightingParameters(
        "Wx", "EN 12299", "none", "mine", f1=0.4, f2=100, f3=None, f4=2, q4=0.63
    )
    assert rc.weighting(1.0, "Wb", parameter_set=custom) == custom.response(1.0)
    for w in rc.list_weightings():
        assert w["source"] and w["confidence"] in {"V2", "V1", "D", "U"} and w["edition"]


@pytest.mark.parametrize("alias", ["EN12299", "en 12299", "EN 12299:2009", "en-12299"])
def test_standard_aliases(alias):
    np.testing.assert_array_equal(
        rc.weighting([1, 8], "wb", alias), rc.weighting([1, 8], "Wb", "EN 12299")
    )


def test_iso_aliases():
    assert rc.normalize_standard("iso2631-4") == ("ISO 2631-4", None)
    assert rc.normalize_standard("ISO 8041") == ("ISO 2631-4", None)
    assert rc.normalize_standard("ISO2631-1:1997") == ("ISO 2631-1", "1997")


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: rc.weighting(1.0, "Wb", "BS 6841"), "unknown standard"),
        (lambda: rc.weighting(1.0, "Wb", "ISO 2631-1"), "no weighting 'Wb'"),
        (lambda: rc.weighting(1.0, "Wb", "EN 12299:2024"), "edition 2024"),
        (lambda: rc.weighting(1.0, "Wb", parameter_set="nope"), "no parameter set 'nope'"),
    ],
)
def test_bad_selection(call, match):
    with pytest.raises(InputError, match=match):
        call()


def _psd(f):
    return 1e-3 / (1 + ((f - 1.2) / 0.3) ** 2) + 2e-4 / (1 + ((f - 9.0) / 1.0) ** 2)


@pytest.mark.parametrize(
    "name,standard", [("Wb", "EN 12299"), ("Wd", "EN 12299"), ("Wk", "ISO 2631-1")]
)
def test_weighted_rms_against_adaptive_quadrature(name, standard):
    f = np.arange(0.1, 80.0, 0.01)
    got = float(rc.weighted_rms(f, _psd(f), name, standard))

    def integrand(x):
        return float(abs(rc.weighting(x, name, standard)) ** 2 * _psd(x))

    ref, _ = integrate.quad(integrand, 0.1, f[-1], points=[1.2, 9.0], limit=400)
    assert got == pytest.approx(np.sqrt(ref), rel=1e-4)


def test_weighted_rms_broadcasts_over_leading_axes():
    f = np.arange(0.1, 80.0, 0.05)
    rng = np.random.default_rng(3)
    psd = rng.uniform(0.5, 2.0, (3, 2, 2, f.size)) * _psd(f)
    out = rc.weighted_rms(f, psd, "Wb")
    assert out.shape == (3, 2, 2)
    for idx in np.ndindex(3, 2, 2):
        assert out[idx] == pytest.approx(float(rc.weighted_rms(f, psd[idx], "Wb")), rel=1e-13)
    both = rc.weighted_rms(f, psd, "Wb", rule="bins")
    np.testing.assert_allclose(both, out, rtol=1e-3)


def test_weighted_rms_accepts_dataarray():
    xr = pytest.importorskip("xarray")
    f = np.arange(0.1, 80.0, 0.05)
    da = xr.DataArray(np.stack([_psd(f), 2 * _psd(f)]), dims=("speed", "frequency"))
    out = rc.weighted_rms(f, da, "Wd")
    np.testing.assert_allclose(out, rc.weighted_rms(f, da.values, "Wd"))
    assert float(out[1]) == pytest.approx(np.sqrt(2) * float(out[0]), rel=1e-12)


def test_weighted_rms_keeps_dataarray_labels_except_frequency():
    """Dims and coords survive (frequency dropped), whichever axis frequency is on."""
    xr = pytest.importorskip("xarray")
    f = np.arange(0.1, 80.0, 0.05)
    scale = np.array([[1.0, 4.0, 9.0], [16.0, 25.0, 36.0]])  # PSD scale → r.m.s. √scale
    da = xr.DataArray(
        scale[:, None, :] * _psd(f)[None, :, None],
        dims=("speed", "frequency", "location"),
        coords={
            "speed": [50.0, 60.0],
            "speed_kmh": ("speed", [180.0, 216.0]),
            "frequency": f,
            "location": ["front", "centre", "rear"],
            "f_line_index": ("frequency", np.arange(f.size)),
        },
    )
    ref = float(rc.weighted_rms(f, _psd(f), "Wd"))
    for grid in (da.frequency, f):
        out = rc.weighted_rms(grid, da, "Wd")
        assert isinstance(out, xr.DataArray)
        assert out.dims == ("speed", "location")
        assert list(out["location"].values) == ["front", "centre", "rear"]
        np.testing.assert_array_equal(out["speed_kmh"].values, [180.0, 216.0])
        assert "frequency" not in out.coords and "f_line_index" not in out.coords
        np.testing.assert_allclose(out.values, np.sqrt(scale) * ref, rtol=1e-12)
        assert out.attrs["units"] == "m s-2" and out.attrs["weighting"] == "Wd"
    # frequency dim found through f's own dimension name
    renamed = da.rename(frequency="freq")
    out = rc.weighted_rms(renamed.freq, renamed, "Wd")
    assert out.dims == ("speed", "location")
    np.testing.assert_allclose(out.values, np.sqrt(scale) * ref, rtol=1e-12)
    out = rc.weighted_rms(f, da.sel(speed=50.0, location="rear"), "Wd")
    assert out.dims == () and float(out["speed_kmh"]) == 180.0
    assert float(out) == pytest.approx(3.0 * ref, rel=1e-12)


def test_weighted_rms_band_limits():
    f = np.arange(0.0, 100.0, 0.01)
    g = np.ones_like(f)
    full = float(rc.weighted_rms(f, g, "Wd"))
    part = float(rc.weighted_rms(f, g, "Wd", fmin=0.5, fmax=2.0))
    ref, _ = integrate.quad(lambda x: abs(rc.weighting(x, "Wd")) ** 2, 0.5, 2.0)
    assert part == pytest.approx(np.sqrt(ref), rel=1e-5)
    assert part < full


@pytest.mark.parametrize(
    "f,psd,match",
    [
        (np.array([0.1, 0.2, 0.2, 0.3]), np.ones(4), "strictly increasing"),
        (np.array([0.3, 0.2, 0.1]), np.ones(3), "strictly increasing"),
        (np.array([0.1, 0.2, 0.3]), np.array([1.0, np.nan, 1.0]), "not finite"),
        (np.array([0.1, 0.2, 0.3]), np.array([1.0, -1e-3, 1.0]), "negative PSD"),
        (np.array([0.1, 0.2, 0.3]), np.ones(4), "last axis"),
        (np.array([-0.1, 0.2, 0.3]), np.ones(3), ">= 0"),
        (np.array([0.1, np.inf]), np.ones(2), "not finite"),
    ],
)
def test_bad_psd_input(f, psd, match):
    with pytest.raises(InputError, match=match):
        rc.weighted_rms(f, psd, "Wb")


def test_negative_value_error_names_frequency():
    f = np.array([0.5, 1.0, 2.0])
    with pytest.raises(InputError, match=r"f = 2 Hz"):
        rc.weighted_rms(f, [1.0, 1.0, -2.0], "Wb")
