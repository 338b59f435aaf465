"""Uncertainties in the calibration report: own unit, "not identifiable" when unconstrained."""

import re
from types import SimpleNamespace

import numpy as np

from rideq.effects import EFFECTS, FitParam
from rideq.report.calibration import (
    calibration_report,
    effect_rows,
    parameter_unit,
    uncertainty_text,
)

# issue 25: "depth_m = 0.002909 ± 0.11" -- a 0.11 m sigma on a 2.9 mm dip
DEPTH, DEPTH_SIGMA = 0.002909, 0.11


def _sigma_shown(text):
    m = re.fullmatch(r"± (\S+)(?: (.+))?", text)
    return (float(m[1]), m[2] or "") if m else None


def test_a_sigma_larger_than_its_value_is_not_identifiable():
    spec = FitParam("m", 1e-5, 3e-2)  # log-fitted magnitude
    assert uncertainty_text(DEPTH, DEPTH_SIGMA, "m", spec).startswith("not identifiable")
    assert uncertainty_text(DEPTH, 0.0004, "m", spec) == "± 0.0004 m"
    # at sigma = value the interval just reaches zero: still shown; above it is not
    assert uncertainty_text(2.0, 2.0, "Hz", None) == "± 2 Hz"
    assert uncertainty_text(2.0, 2.0001, "Hz", None) == "± 2 Hz"  # shown 2 digits: σ = value
    assert uncertainty_text(2.0, 2.1, "Hz", None).startswith("not identifiable")
    assert uncertainty_text(0.1, 0.02, "-", None) == "± 0.02"  # dimensionless: no unit
    assert uncertainty_text(1.0, float("nan"), "m", None) == "—"
    assert uncertainty_text(1.0, None, "m", None) == "—"


def test_a_signed_position_is_judged_against_its_range():
    spec = FitParam("m", -15.0, 15.0, log=False)
    assert uncertainty_text(0.2, 0.9, "m", spec) == "± 0.9 m"  # 0.2 ± 0.9 m on a 30-m car
    assert uncertainty_text(0.2, 8.0, "m", spec).startswith("not identifiable")


def test_units_read_from_names_agree_with_every_declared_fit_unit():
    """The name-ending rule (used for reported-only parameters) gives the declared unit."""
    import rideq.report.calibration as cal

    for eff in EFFECTS.values():
        for key, spec in eff.params.items():
            from_name = next((u for end, u in cal._SUFFIX_UNITS if key.endswith(end)), None)
            if key in ("scale", "conicity"):
                from_name = "-"
            assert from_name == spec.unit, (eff.name, key)
            assert parameter_unit(eff.name, key) == spec.unit
    assert parameter_unit("periodic_track", "dip_length_m") == "m"
    assert parameter_unit("suspension_damping", "damping_n_s_m") == "N s/m"


def test_effect_rows_never_show_a_sigma_above_its_value_and_show_every_sigma():
    rng = np.random.default_rng(7)
    for eff in EFFECTS.values():
        for _ in range(20):
            params = {k: float(rng.uniform(s.lower, s.upper)) for k, s in eff.params.items()}
            unc = {k: abs(v) * float(10 ** rng.uniform(-2, 1)) for k, v in params.items()}
            rows = effect_rows(eff.name, params, unc)
            assert [r[0] for r in rows] == list(params)
            for (_key, value, unit, sig), spec in zip(rows, eff.params.values(), strict=True):
                shown = _sigma_shown(sig)
                if shown is None:
                    assert sig.startswith("not identifiable"), sig
                    continue
                assert shown[1] == ("" if unit == "-" else unit)  # the parameter's own unit
                if spec.log:
                    assert shown[0] <= abs(float(value))  # as shown: never σ > value
    # a fitted parameter that is not reported gets its own row, with its value
    rows = effect_rows(
        "periodic_track",
        {"kind": "vertical", "wavelength_m": 25.0, "depth_m": DEPTH, "dip_length_m": 1.2},
        {"wavelength_m": 0.04, "depth_m": DEPTH_SIGMA, "dip_fraction": 0.01},
        fitted={"wavelength_m": 25.0, "depth_m": DEPTH, "dip_fraction": 0.048},
    )
    by = {r[0]: r[1:] for r in rows}
    assert by["depth_m"][2].startswith("not identifiable")
    assert by["wavelength_m"] == ["25", "m", "± 0.04 m"]
    assert by["dip_fraction (fitted)"] == ["0.048", "-", "± 0.01"]
    assert by["dip_length_m"][2] == "—"  # derived: no sigma computed for it


def test_calibration_report_shows_not_identifiable_for_the_issue_example():
    eff = {
        "name": "periodic_track",
        "parameters": {"kind": "vertical", "wavelength_m": 25.0, "depth_m": DEPTH},
        "uncertainty": {"wavelength_m": 0.04, "depth_m": DEPTH_SIGMA, "dip_fraction": 0.01},
        "indistinguishable": [],
    }
    err = {"log_spectral_db": 1.0, "weighted_rms_rel": 0.05}
    doc = {
        "effect": eff,
        "error_before": err,
        "error_after": err,
        "noise_floor_db": 0.5,
        "verdict": "explained",
        "remaining_features": [],
        "not_applicable": [],
        "candidates": [],
        "residual_features": [],
        "speed_scaling_families": [],
        "vehicle": "icf_gs",
        "track_level": 1.0,
        "track_slope_db_per_octave": 0.0,
        "band_reason": "",
    }
    result = SimpleNamespace(
        as_dict=lambda: doc,
        effect=SimpleNamespace(
            fixed_keys=(), raw={"wavelength_m": 25.0, "depth_m": DEPTH, "dip_fraction": 0.048}
        ),
        spectra=[],
        measurements=[],
        bands=[(0.5, 20.0)],
        speeds_kmh=[100.0],
    )
    html = calibration_report(result)
    assert "not identifiable" in html and "± 0.11" not in html
    assert "<td>depth_m</td><td>0.002909</td><td>m</td><td>not identifiable" in html
    assert "<td>dip_fraction (fitted)</td><td>0.048</td><td>-</td><td>± 0.01</td>" in html
