"""Shipped spectra against docs/design.md §1: values, closed-form variances, metadata.

Expected point values were computed by hand (plain arithmetic, 7 significant
digits) from the constants printed in docs/design.md §1; tolerance 1e-6 relative
(half a unit in the 7th digit).
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from rideq._data import data_dir
from rideq.track import TYPES, list_tracks, load_track

TWO_PI = 2 * math.pi

# ---------------------------------------------------------------- closed forms


def atan_term(O: float, p: float) -> float:
    """∫ dΩ / (Ω² + p²) = atan(Ω/p) / p."""
    return math.atan(O / p) / p


def ore_two_pole_variance(A, Oc, Or, O1, O2):
    """Variance of A Ωc² / ((Ω²+Ωr²)(Ω²+Ωc²)).

    Partial fractions: 1/((Ω²+a²)(Ω²+b²)) = [1/(Ω²+a²) − 1/(Ω²+b²)] / (b² − a²), so
    ∫ = A Ωc²/(Ωc² − Ωr²) · [atan(Ω/Ωr)/Ωr − atan(Ω/Ωc)/Ωc] from Ω1 to Ω2.
    """
    F = lambda O: atan_term(O, Or) - atan_term(O, Oc)  # noqa: E731
    return A * Oc**2 / (Oc**2 - Or**2) * (F(O2) - F(O1))


def three_pole_variance(scale, poles, O1, O2):
    """Variance of scale · Ω² / Π(Ω² + p_i²).

    With s = Ω²: s/Π(s + p_i²) = Σ α_i/(s + p_i²), α_i = −p_i² / Π_{j≠i}(p_j² − p_i²).
    """
    total = 0.0
    for i, p in enumerate(poles):
        alpha = -(p**2) / math.prod(q**2 - p**2 for j, q in enumerate(poles) if j != i)
        total += alpha * (atan_term(O2, p) - atan_term(O1, p))
    return scale * total


def fra_vertical_variance(kA, Oc, O1, O2):
    """Variance of kA Ωc² / (Ω²(Ω²+Ωc²)) = kA [1/Ω² − 1/(Ω²+Ωc²)] → kA[−1/Ω − atan(Ω/Ωc)/Ωc]."""
    F = lambda O: -1.0 / O - atan_term(O, Oc)  # noqa: E731
    return kA * (F(O2) - F(O1))


def band(trk):
    lo, hi = trk.wavelength_limits
    return TWO_PI / hi, TWO_PI / lo


# ORE B176 constants, ORE B176 (1989)
OC, OR, OS, B = 0.8246, 0.0206, 0.4380, 0.75
ORE = {"german-low": (4.032e-7, 2.119e-7, 5.32e-8), "german-high": (1.080e-6, 6.125e-7, 1.032e-7)}


@pytest.mark.parametrize("name", ["german-low", "german-high"])
def test_ore_variances_closed_form(name):
    trk = load_track(name)
    Av, Aa, Ag = ORE[name]
    O1, O2 = band(trk)
    assert trk.variance("vertical") == pytest.approx(
        ore_two_pole_variance(Av, OC, OR, O1, O2), rel=1e-9
    )
    assert trk.variance("alignment") == pytest.approx(
        ore_two_pole_variance(Aa, OC, OR, O1, O2), rel=1e-9
    )
    assert trk.variance("gauge") == pytest.approx(
        three_pole_variance(Ag * OC**2, (OR, OC, OS), O1, O2), rel=1e-9
    )
    assert trk.variance("cross_level") == pytest.approx(
        three_pole_variance(Av / B**2 * OC**2, (OR, OC, OS), O1, O2), rel=1e-9
    )
    # a sub-band
    v = trk.variance("vertical", 2.0, 50.0)
    assert v == pytest.approx(ore_two_pole_variance(Av, OC, OR, TWO_PI / 50, TWO_PI / 2), rel=1e-9)


def test_ore_closed_form_is_not_trivially_satisfied():
    """The closed form distinguishes neighbouring constants (the check can fail)."""
    trk = load_track("german-low")
    O1, O2 = band(trk)
    wrong = ore_two_pole_variance(4.032e-7, 0.8246, 0.0306, O1, O2)
    assert abs(trk.variance("vertical") / wrong - 1) > 0.05


def test_german_low_hand_values():
    trk = load_track("german-low")
    O = np.array([0.1, 1.0])
    np.testing.assert_allclose(trk.spatial("vertical", O), [3.811805e-05, 1.631258e-07], rtol=1e-6)
    np.testing.assert_allclose(
        trk.spatial("cross_level", O), [3.357316e-06, 2.433216e-07], rtol=1e-6
    )
    np.testing.assert_allclose(trk.spatial("gauge", O), [2.491758e-07, 1.805903e-08], rtol=1e-6)
    # high/low ratio is the ratio of the A constants
    hi = load_track("german-high")
    assert hi.spatial("vertical", 0.5) / trk.spatial("vertical", 0.5) == pytest.approx(
        1.080e-6 / 4.032e-7
    )


def test_fra4_hand_values_and_units():
    trk = load_track("fra-4")
    assert trk.spatial("vertical", 0.5) == pytest.approx(3.930528e-05, rel=1e-6)
    assert trk.spatial("cross_level", 0.5) == pytest.approx(2.569622e-05, rel=1e-6)
    O1, O2 = band(trk)
    assert trk.variance("vertical") == pytest.approx(
        fra_vertical_variance(0.25 * 0.5376e-4, 0.8245, O1, O2), rel=1e-9
    )


FRA_AV = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339]
FRA_AA = [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339]
FRA_OS = [0.6046, 0.9308, 0.8520, 1.1312, 0.8209, 0.4380]


def test_fra_class_ordering_class1_worst_class6_best():
    O = np.geomspace(TWO_PI / 300, TWO_PI / 1.5, 50)
    for kind in ("vertical", "alignment"):
        levels = [load_track(f"fra-{c}").spatial(kind, O) for c in range(1, 7)]
        for worse, better in zip(levels[:-1], levels[1:], strict=True):
            assert np.all(worse >= better)
        assert np.all(levels[0] > levels[-1])
        var = [load_track(f"fra-{c}").variance(kind) for c in range(1, 7)]
        assert var == sorted(var, reverse=True)
    for c in range(1, 7):
        trk = load_track(f"fra-{c}")
        assert trk.component("vertical").parameters["A"] == FRA_AV[c - 1]
        assert trk.component("alignment").parameters["A"] == FRA_AA[c - 1]
        assert trk.component("cross_level").parameters["Omega_s"] == FRA_OS[c - 1]
        assert "6 best" in trk.title and "1 worst" in trk.title


# ---------------------------------------------------------------- Chinese

CHINESE = {
    "vertical": (
        [0.0187, 0.0474, 0.1533],
        [1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4],
        [3.3891, 1.9271, 1.3643, 3.4516],
    ),
    "alignment": ([0.045, 0.1234], [3.9513e-3, 1.1047e-2, 7.5633e-4], [1.867, 1.5354, 2.8171]),
    "cross_level": ([0.0258, 0.1163], [3.6148e-3, 4.3685e-2, 4.5867e-3], [1.7278, 1.0461, 2.0939]),
    "gauge": ([0.1090, 0.2938], [5.4978e-2, 5.0701e-3, 1.8778e-4], [0.8282, 1.9037, 4.5948]),
}


def test_chinese_unit_conversion_point():
    """n = 0.1 cycle/m, vertical segment 3.

    S_n = 1.9784e-2 · 0.1^−1.3643 = 0.4577350 mm²/(cycle/m).
    """
    trk = load_track("chinese-hsr")
    S_Omega = trk.spatial("vertical", TWO_PI * 0.1)
    assert S_Omega == pytest.approx(0.4577350e-6 / TWO_PI, rel=1e-6)
    assert S_Omega == pytest.approx(7.285078e-08, rel=1e-6)


@pytest.mark.parametrize("kind", list(CHINESE))
def test_chinese_variance_in_cycle_units(kind):
    """∫ S_n dn [mm²] over the band equals ∫ S_Ω dΩ [m²] × 1e6 (power-law integrals)."""
    trk = load_track("chinese-hsr")
    breaks, A, k = CHINESE[kind]
    lo, hi = trk.wavelength_limits
    edges = [1 / hi, *breaks, 1 / lo]
    var_mm2 = 0.0
    for (a, b), Ai, ki in zip(zip(edges[:-1], edges[1:], strict=True), A, k, strict=True):
        var_mm2 += Ai * (b ** (1 - ki) - a ** (1 - ki)) / (1 - ki)
    assert trk.variance(kind) == pytest.approx(var_mm2 * 1e-6, rel=1e-9)


def test_chinese_continuity_at_breaks():
    """The published constants are continuous at the breaks only to rounding: report the jumps."""
    trk = load_track("chinese-hsr")
    jumps = {}
    for kind, (breaks, A, k) in CHINESE.items():
        for i, n in enumerate(breaks):
            below = trk.spatial(kind, TWO_PI * n * (1 - 1e-9))
            above = trk.spatial(kind, TWO_PI * n * (1 + 1e-9))
            # the shipped function really switches segment at the break
            assert below == pytest.approx(A[i] * n ** -k[i] * 1e-6 / TWO_PI, rel=1e-7)
            assert above == pytest.approx(A[i + 1] * n ** -k[i + 1] * 1e-6 / TWO_PI, rel=1e-7)
            jumps[f"{kind}@{n}"] = above / below - 1
    print("relative jumps at the breaks:", {k: f"{v:+.2%}" for k, v in jumps.items()})
    assert max(abs(v) for v in jumps.values()) < 5e-3
    assert abs(jumps["vertical@0.0187"]) == pytest.approx(0.0040, abs=2e-4)  # the largest


# ---------------------------------------------------------------- Indian (provisional)


def test_indian_constants_recomputed_from_fra4():
    """Recompute the provisional fit from the FRA class 4 form (Garg & Dukkipati (1984)),
    independently."""
    fit = tomllib.loads(data_dir("tracks", "indian.toml").read_text(encoding="utf-8"))["fit"]
    assert (fit["reference_track"], fit["lambda_min"], fit["lambda_max"], fit["points"]) == (
        "fra-4",
        2.0,
        50.0,
        201,
    )
    O = np.geomspace(TWO_PI / 50.0, TWO_PI / 2.0, 201)
    trk = load_track("indian")
    for kind, A_cm2 in (("vertical", 0.5376), ("alignment", 0.3027)):
        S = 0.25 * A_cm2 * 1e-4 * 0.8245**2 / (O**2 * (O**2 + 0.8245**2))
        slope, intercept = np.polyfit(np.log(O), np.log(S), 1)
        p = trk.component(kind).parameters
        assert p["C"] == pytest.approx(math.exp(intercept), rel=5e-6)
        assert p["N"] == pytest.approx(-slope, abs=5e-6)
        assert trk.confidence(kind) == "provisional"
    from rideq.track.fit import fit_power_law

    C, N = fit_power_law(load_track("fra-4"), "vertical", 2.0, 50.0)
    assert C == pytest.approx(trk.component("vertical").parameters["C"], rel=5e-6)
    assert trk.wavelength_limits == (2.0, 50.0)


def test_indian_power_law_values():
    trk = load_track("indian")
    C, N = (trk.component("vertical").parameters[k] for k in ("C", "N"))
    assert trk.spatial("vertical", 1.0) == pytest.approx(C)
    assert trk.spatial("vertical", 2.0) == pytest.approx(C * 2.0**-N)
    assert trk.spatial("vertical", 0.1) == 0.0  # λ = 62.8 m, outside the 2-50 m band


# ---------------------------------------------------------------- metadata

EXPECTED_CONFIDENCE = {
    "german-low": {"vertical": "V2", "alignment": "V1", "cross_level": "V1", "gauge": "V1"},
    "german-high": {"vertical": "V2", "alignment": "U", "cross_level": "V1", "gauge": "U"},
    "chinese-hsr": dict.fromkeys(TYPES, "V1"),
    "indian": {"vertical": "provisional", "alignment": "provisional"},
    **{f"fra-{c}": {"vertical": "V2", "alignment": "U", "cross_level": "U"} for c in range(1, 7)},
}


def test_shipped_names():
    names = list_tracks()
    assert names == sorted(names)
    for expected in EXPECTED_CONFIDENCE:
        assert expected in names
    for name in names:
        assert load_track(name).name == name


@pytest.mark.parametrize("name", list(EXPECTED_CONFIDENCE))
def test_metadata(name):
    trk = load_track(name)
    assert trk.types == tuple(EXPECTED_CONFIDENCE[name])
    assert trk.title and trk.source
    for kind in trk.types:
        assert trk.confidence(kind) == EXPECTED_CONFIDENCE[name][kind]
        assert trk.component(kind).source
        angle = name.startswith("german") and kind == "cross_level"
        assert trk.quantity(kind) == ("angle" if angle else "displacement")
        assert trk.units(kind) == ("rad2 (rad/m)-1" if angle else "m2 (rad/m)-1")
        assert trk.temporal_units(kind) == ("rad2 Hz-1" if angle else "m2 Hz-1")
    assert "Band" in trk.assumption  # every band choice is documented


def test_band_limits_zero_outside_and_with_limits():
    trk = load_track("german-low")
    lo, hi = band(trk)
    O = np.array([0.0, lo * 0.999, lo, hi, hi * 1.001, 100.0])
    S = trk.spatial("vertical", O)
    assert S[0] == S[1] == S[4] == S[5] == 0.0 and S[2] > 0 and S[3] > 0
    narrow = trk.with_limits(2.0, 50.0)
    assert narrow.wavelength_limits == (2.0, 50.0) and trk.wavelength_limits == (1.0, 120.0)
    assert narrow.spatial("vertical", TWO_PI / 60) == 0.0
    assert narrow.variance("vertical") == pytest.approx(trk.variance("vertical", 2.0, 50.0))
    assert trk.with_limits(lambda_max=80.0).wavelength_limits == (1.0, 80.0)
    for bad in [(0.0, 10.0), (10.0, 5.0), (-1.0, 5.0), (1.0, np.inf)]:
        with pytest.raises(ValueError, match="lambda_min"):
            trk.with_limits(*bad)


def test_scaled():
    trk = load_track("german-low")
    s = trk.scaled(2.5)
    assert s.factor == 2.5 and trk.factor == 1.0
    assert s.variance("gauge") == pytest.approx(2.5 * trk.variance("gauge"))
    np.testing.assert_allclose(
        s.temporal("vertical", [1.0, 5.0], 50.0), 2.5 * trk.temporal("vertical", [1.0, 5.0], 50.0)
    )
    assert s.scaled(2.0).factor == 5.0
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="factor"):
            trk.scaled(bad)


def test_unknown_type_and_bad_wavenumber():
    trk = load_track("fra-3")
    with pytest.raises(ValueError, match="no irregularity type 'gauge'.*vertical, alignment"):
        trk.spatial("gauge", [1.0])
    with pytest.raises(ValueError, match=">= 0"):
        trk.spatial("vertical", [-1.0])
    with pytest.raises(ValueError, match="non-finite"):
        trk.spatial("vertical", [np.nan])


def test_factors_that_lose_precision_are_refused_and_the_accepted_range_is_exact():
    """Issue 19: scaled(1e-316) gave an r.m.s. 45 % low and scaled(1e-320) gave 0, unflagged
    (subnormal PSDs).  Factors outside 1e-100 … 1e100 — the vehicle loader's range — are
    refused naming the field; at the ends of the range the response is still exactly
    linear: r.m.s. = √a × r.m.s. (a linear system, closed form) to round-off."""
    import rideq
    from rideq.errors import InputError
    from rideq.track.spectrum import TrackSpectrum

    trk = load_track("german-low")
    for bad in (1e-316, 1e-320, 5e-324, 1e-101, 1e101, 1e308):
        with pytest.raises(InputError, match=r"scale factor magnitude out of the supported range"):
            trk.scaled(bad)
    with pytest.raises(InputError, match=r"track factor 1e-60 × scale factor magnitude"):
        trk.scaled(1e-60).scaled(1e-60)  # the compounded factor too
    with pytest.raises(InputError, match=r"^track factor magnitude"):
        TrackSpectrum("t", "", "", dict(trk._components), trk.wavelength_limits, factor=1e-316)
    veh = rideq.load_vehicle("shinkansen100")
    f = np.arange(0.5, 20.0, 0.01)
    base = rideq.sweep(veh, trk, speed_kmh=[200.0], frequency=f, comfort=False)
    for a in (1e-100, 1e100):
        s = rideq.sweep(veh, trk.scaled(a), speed_kmh=[200.0], frequency=f, comfort=False)
        np.testing.assert_allclose(s.rms.values, np.sqrt(a) * base.rms.values, rtol=1e-13)
        assert trk.scaled(a).variance("vertical") == pytest.approx(a * trk.variance("vertical"),
                                                                   rel=1e-14)
