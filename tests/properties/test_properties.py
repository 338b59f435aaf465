"""Property-based tests (hypothesis) of the physics and the numerics (issue 9, item 4).

Each property is checked on randomly drawn vehicles (the shipped ones with
parameters changed within physical ranges through ``Vehicle.with_changes``),
speeds, frequency grids, track spectra and amplitudes.  Runs are reproducible
(``derandomize=True``, no example database) and bounded (``max_examples`` per
property); the number of examples actually run is counted and printed by the
last test of this module (``pytest -s`` or the ``-rA`` summary shows it; the
counts are also in docs/reliability.md).

The exactness of the passenger reduction (N, L) → (L, L) is already a property
test in tests/analysis/test_passenger_load.py and is not repeated here.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import integrate

import rideq
from rideq.comfort import n_mv, sperling_wz, weighted_rms
from rideq.errors import InputError
from rideq.response import (
    MODAL_CONDITION_LIMIT,
    frequency_response,
    geometric_filter,
    modal_basis,
)
from rideq.track import spatial_to_temporal

#: examples run per property (filled as the tests run, printed at the end)
COUNTS: Counter[str] = Counter()


def bounded(n: int):
    """Reproducible, bounded hypothesis settings with ``n`` examples."""
    return settings(
        max_examples=n,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


# ---------------------------------------------------------------- vehicles
BEAMS = ("shinkansen100", "aalrt", "diana_etr")
COACHES = ("icf_gs", "rajdhani")
_VEHICLES = {name: rideq.load_vehicle(name) for name in BEAMS + COACHES}

#: parameters scaled by a random factor (masses, inertias, stiffnesses, dampings);
#: geometry is left alone so the drawn vehicles stay buildable
BEAM_SCALABLE = ("mc", "Ic", "EI", "mb", "Ib", "mw", "kp", "cp", "ks", "cs", "kh")
COACH_SCALABLE = (
    "mc", "Icx", "Icy", "Icz", "mB", "mBF", "IBFx", "IBFy", "IBFz", "mw",
    "kCBz", "kCBy", "cCBz", "cCBy", "kBBFz", "kBBFy", "cBBFz", "cBBFy",
    "kBFWAz", "kBFWAy", "cBFWAz", "cBFWAy", "kWz", "kSz", "cWz", "kWy",
    "f11", "f22", "f33",
)  # fmt: skip
#: speed range drawn per family [km/h] (the coaches: below the hunting speeds)
SPEED_KMH = {"vertical_beam": (20.0, 350.0), "coach37": (15.0, 110.0)}


@st.composite
def vehicles(draw, names=BEAMS + COACHES):
    """(name, changes): a shipped vehicle and 0-4 parameters × [0.5, 2] (see _vehicle)."""
    name = draw(st.sampled_from(names))
    veh = _VEHICLES[name]
    pool = BEAM_SCALABLE if veh.family.name == "vertical_beam" else COACH_SCALABLE
    pool = [k for k in pool if k in veh.params and veh.params[k] > 0]
    keys = draw(st.lists(st.sampled_from(pool), max_size=4, unique=True))
    changes = {k: veh.params[k] * draw(st.floats(0.5, 2.0)) for k in keys}
    if veh.family.name == "vertical_beam" and draw(st.booleans()):
        z = [draw(st.floats(0.005, 0.1)) for _ in veh.params["mode_damping"]]
        changes["mode_damping"] = z
    if veh.family.name == "coach37" and draw(st.booleans()):
        changes["flexible"] = 1.0  # the flexible carbody (3 more DOFs)
    return name, changes


def _vehicle(name, changes):
    return _VEHICLES[name].with_changes(**changes)


@st.composite
def speeds(draw, veh):
    lo, hi = SPEED_KMH[veh.family.name]
    return draw(st.floats(lo, hi)) / 3.6


@st.composite
def grids(draw, n_max=48):
    """A strictly increasing frequency grid in 0.05-80 Hz, 2-n_max lines, random spacing."""
    f0 = draw(st.floats(0.05, 5.0))
    f1 = draw(st.floats(f0 * 1.5, 80.0))
    n = draw(st.integers(2, n_max))
    if draw(st.booleans()):
        return np.geomspace(f0, f1, n)
    return np.linspace(f0, f1, n)


def _rel_err(a, b):
    ref = max(float(np.abs(b).max()), 1e-300)
    return float(np.abs(a - b).max()) / ref


# ---------------------------------------------------------------- 1. PSD >= 0, NaN flagged
@bounded(100)
@given(data=st.data())
def test_response_psd_is_nonnegative_and_nan_only_where_flagged(data):
    """Every PSD of a sweep is finite and >= 0 at evaluated speeds (stable, accurate, with
    track input on the band); NaN only where a flag says why.  A speed flagged without
    input (excited = False) has, independently, a track PSD of exactly 0 on the grid."""
    name, changes = data.draw(vehicles())
    veh = _vehicle(name, changes)
    track = data.draw(st.sampled_from(["german-low", "german-high", "fra-4", "chinese-hsr"]))
    v = [data.draw(speeds(veh)) * 3.6 for _ in range(data.draw(st.integers(1, 3)))]
    f = data.draw(grids())
    ds = rideq.sweep(veh, track, speed_kmh=sorted(set(v)), frequency=f)
    psd = ds.psd.values
    excited = ds.excited.values
    ok = ds.stable.values & ds.accurate.values & excited
    assert np.all(np.isfinite(psd[ok])) and np.all(psd[ok] >= 0.0)
    assert np.all(np.isnan(psd[~ok]))
    trk = rideq.load_track(track)
    for speed in ds.speed.values[~excited]:
        assert all(np.all(trk.temporal(k, f, float(speed)) == 0.0) for k in trk.types)
    for var in ("rms", "weighted_rms", "wz", "n_mv"):
        vals = ds[var].values
        assert np.all(np.isfinite(vals[ok])) and np.all(vals[ok] >= 0.0), var
    COUNTS["psd >= 0 (sweeps)"] += 1


@bounded(100)
@given(
    track=st.sampled_from(rideq.list_tracks()),
    Omega=arrays(float, st.integers(1, 50), elements=st.floats(0.0, 1e3)),
)
def test_track_spatial_psd_is_nonnegative(track, Omega):
    trk = rideq.load_track(track)
    for kind in trk.types:
        s = trk.spatial(kind, Omega)
        assert s.shape == Omega.shape
        assert np.all(np.isfinite(s)) and np.all(s >= 0.0)
    COUNTS["track spatial PSD >= 0"] += 1


# ---------------------------------------------------------------- 2. scaling laws
@bounded(60)
@given(data=st.data(), a=st.floats(1e-3, 1e3))
def test_response_psd_proportional_to_track_amplitude(data, a):
    """sweep(veh, trk.scaled(a)).psd == a · sweep(veh, trk).psd (linear system)."""
    name, changes = data.draw(vehicles())
    veh = _vehicle(name, changes)
    trk = rideq.load_track(data.draw(st.sampled_from(["german-low", "fra-5", "chinese-hsr"])))
    v = [data.draw(speeds(veh)) * 3.6]
    f = data.draw(grids(32))
    base = rideq.sweep(veh, trk, speed_kmh=v, frequency=f)
    scaled = rideq.sweep(veh, trk.scaled(a), speed_kmh=v, frequency=f)
    np.testing.assert_allclose(scaled.psd.values, a * base.psd.values, rtol=1e-10, atol=0)
    np.testing.assert_allclose(scaled.rms.values, math.sqrt(a) * base.rms.values, rtol=1e-10)
    np.testing.assert_allclose(
        scaled.weighted_rms.values, math.sqrt(a) * base.weighted_rms.values, rtol=1e-10
    )
    COUNTS["PSD ∝ track amplitude"] += 1


WEIGHTINGS = [
    ("Wb", "EN 12299"),
    ("Wc", "EN 12299"),
    ("Wd", "EN 12299"),
    ("Wp", "EN 12299"),
    ("Wk", "ISO 2631-1"),
    ("Wd", "ISO 2631-1"),
    ("Wb", "ISO 2631-4"),
]


@st.composite
def psds(draw):
    f = draw(grids(64))
    lead = draw(st.sampled_from([(), (2,), (2, 3)]))
    # zeros and PSD levels of 1e-12..10 (m/s²)²/Hz: subnormal levels would lose the
    # relative precision the scaling law is checked to
    level = st.just(0.0) | st.floats(1e-12, 10.0)
    g = draw(arrays(float, (*lead, f.size), elements=level))
    assume(np.any(g > 0))
    return f, g


@bounded(200)
@given(fg=psds(), w=st.sampled_from(WEIGHTINGS), c=st.floats(1e-4, 1e4))
def test_weighted_rms_linear_in_acceleration_amplitude(fg, w, c):
    """a → c·a (PSD × c²): weighted r.m.s. × c, N_MV × c, Sperling Wz × c^0.3."""
    f, g = fg
    name, standard = w
    base = np.asarray(weighted_rms(f, g, name, standard))
    scaled = np.asarray(weighted_rms(f, c**2 * g, name, standard))
    assert np.all(base >= 0)
    np.testing.assert_allclose(scaled, c * base, rtol=1e-12, atol=0)
    wz0, wz1 = (np.asarray(sperling_wz(f, s * g)) for s in (1.0, c**2))
    np.testing.assert_allclose(wz1, c**0.3 * wz0, rtol=1e-11, atol=0)
    COUNTS["weighted r.m.s. linear"] += 1


@bounded(60)
@given(fg=psds(), c=st.floats(1e-3, 1e3))
def test_n_mv_linear_in_acceleration_amplitude(fg, c):
    f, g = fg
    n0 = n_mv(f, psd_x=g, psd_y=0.5 * g, psd_z=2 * g)
    n1 = n_mv(f, psd_x=c**2 * g, psd_y=c**2 * 0.5 * g, psd_z=c**2 * 2 * g)
    np.testing.assert_allclose(np.asarray(n1.value), c * np.asarray(n0.value), rtol=1e-9)
    COUNTS["N_MV linear"] += 1


# ---------------------------------------------------------------- 3. variance conservation
def _ore_variance(kind: str, c: dict, O1: float, O2: float) -> float:
    """Closed-form ∫ S dΩ of the ORE B176 forms over [O1, O2] by partial fractions.

    vertical/alignment: A Ωc²/((Ω²+Ωr²)(Ω²+Ωc²)); gauge: the same × Ω²/(Ω²+Ωs²);
    cross-level (angle): gauge form with A_v/b².  With x = Ω², r_i = Ωi²,
    x^p / Π(x + r_i) = Σ_i (−r_i)^p / Π_{j≠i}(r_j − r_i) · 1/(x + r_i), and
    ∫ dΩ/(Ω² + a²) = atan(Ω/a)/a.
    """
    roots = [c["Omega_r"], c["Omega_c"]]
    p = 0
    A = c["A"]
    if kind in ("gauge", "cross_level"):
        roots.append(c["Omega_s"])
        p = 1
    if kind == "cross_level":
        A = c["A"] / c["b"] ** 2
    total = 0.0
    for i, a in enumerate(roots):
        coef = (-(a**2)) ** p / math.prod(b**2 - a**2 for j, b in enumerate(roots) if j != i)
        total += coef * (math.atan(O2 / a) - math.atan(O1 / a)) / a
    return A * c["Omega_c"] ** 2 * total


@bounded(200)
@given(
    track=st.sampled_from(["german-low", "german-high"]),
    kind=st.sampled_from(["vertical", "alignment", "cross_level", "gauge"]),
    speed=st.floats(1.0, 150.0),
    lam_min=st.floats(0.3, 10.0),
    ratio=st.floats(1.5, 300.0),
)
def test_spatial_to_temporal_conserves_variance(track, kind, speed, lam_min, ratio):
    """∫ S_f df over V/λmax..V/λmin = ∫ S_Ω dΩ over the band = the ORE closed form."""
    trk = rideq.load_track(track).with_limits(lam_min, lam_min * ratio)
    consts = trk.component(kind).psd.keywords  # SI constants of spectra.ore_b176
    lo, hi = trk.wavenumber_limits
    closed = _ore_variance(kind, consts, lo, hi)
    f1, f2 = trk.frequency_limits(speed)
    # quadrature in ln f, a little inside the band edges (the PSD is cut there)
    u1, u2 = math.log(f1) + 1e-12, math.log(f2) - 1e-12
    temporal, _ = integrate.quad(
        lambda u: float(trk.temporal(kind, [math.exp(u)], speed)[0]) * math.exp(u),
        u1, u2, epsabs=0.0, epsrel=1e-11, limit=200,
    )  # fmt: skip
    assert temporal == pytest.approx(closed, rel=1e-8)
    assert trk.variance(kind) == pytest.approx(closed, rel=1e-9)
    # the conversion itself: S_f(f) df = S_Ω(Ω) dΩ, point by point
    f = np.geomspace(f1, f2, 7)[1:-1]
    np.testing.assert_allclose(
        spatial_to_temporal(lambda O: trk.spatial(kind, O), f, speed),
        (2 * math.pi / speed) * trk.spatial(kind, 2 * math.pi * f / speed),
        rtol=1e-14,
    )
    COUNTS["variance conservation"] += 1


# ---------------------------------------------------------------- 4. FRF limit f → 0
@bounded(150)
@given(data=st.data())
def test_carbody_follows_the_track_at_low_frequency(data):
    """Displacement FRF of every carbody floor point to vertical input → 1 as f → 0.

    All vertical support goes through the wheel–rail contacts, so a quasi-static
    rail displacement lifts the whole vehicle: |H| − 1 = O(f²).  H is relative to
    the profile under wheel 1, so its phase lags by at most ω·τ_max (the delay of
    the last wheel): |H − 1| ≤ ω τ_max + O(f²).  For the coaches the lateral floor
    outputs likewise follow the alignment input, and vertical input moves them not.
    """
    name, changes = data.draw(vehicles())
    veh = _vehicle(name, changes)
    lin = veh.assemble(data.draw(speeds(veh)))
    f = np.array([1e-5, 1e-4])
    w = 2 * np.pi * f[:, None]
    tau = float(lin.delays().max())
    H = frequency_response(lin, f, "displacement", method="direct")
    zrows = [i for i, n in enumerate(lin.output_names) if n.startswith("carbody") and n[-1] == "z"]
    assert zrows
    Hz = H["vertical"][:, zrows]
    assert np.all(np.abs(np.abs(Hz) - 1.0) < 1e-4), (name, changes, Hz)
    assert np.all(np.abs(Hz - 1.0) <= 1.01 * w * tau + 1e-4), (name, changes, Hz)
    assert np.all(np.abs(np.abs(Hz[0]) - 1.0) <= np.abs(np.abs(Hz[1]) - 1.0) + 1e-9)
    if "alignment" in H:
        yrows = [i for i, n in enumerate(lin.output_names) if n[-1] == "y"]
        assert np.all(np.abs(np.abs(H["alignment"][:, yrows]) - 1.0) < 1e-3)
        assert np.all(np.abs(H["vertical"][:, yrows]) < 1e-6)  # no vertical → lateral
    COUNTS["FRF → 1 as f → 0"] += 1


# ---------------------------------------------------------------- 5. symmetry of M, C, K
@bounded(150)
@given(data=st.data())
def test_mass_matrix_spd_and_conservative_parts_symmetric(data):
    """M symmetric positive definite; K, C symmetric without creep; with creep
    (coach37), K is speed-independent and C = C₀ + C₁/V with C₀ symmetric."""
    name, changes = data.draw(vehicles())
    veh = _vehicle(name, changes)
    V = data.draw(speeds(veh))
    lin = veh.assemble(V)
    lin.validate()
    M, K, C = lin.M, lin.K, lin.C
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0
    if lin.symmetric:
        scale = np.abs(K).max()
        assert np.abs(K - K.T).max() <= 1e-12 * scale
        assert np.abs(C - C.T).max() <= 1e-12 * max(np.abs(C).max(), 1.0)
    else:
        lin2 = veh.assemble(2 * V)
        np.testing.assert_allclose(lin2.K, K, rtol=0, atol=1e-12 * np.abs(K).max())
        C1 = 2 * V * (C - lin2.C)  # C(V) − C(2V) = C₁/(2V)
        C0 = C - C1 / V
        assert np.abs(C0 - C0.T).max() <= 1e-9 * np.abs(C).max()
    COUNTS["M SPD, K/C symmetric"] += 1


# ---------------------------------------------------------------- 6. modal path = direct path
@bounded(200)
@given(data=st.data())
def test_modal_path_equals_direct_path(data):
    name, changes = data.draw(vehicles())
    veh = _vehicle(name, changes)
    lin = veh.assemble(data.draw(speeds(veh)))
    f = data.draw(grids(40))
    q = data.draw(st.sampled_from(["displacement", "acceleration"]))
    basis = modal_basis(lin)
    method = "modal" if basis[3] < MODAL_CONDITION_LIMIT else "auto"
    hm = frequency_response(lin, f, q, method=method, basis=basis)
    hd = frequency_response(lin, f, q, method="direct")
    ref = max(np.abs(h).max() for h in hd.values())
    for k in hd:
        assert float(np.abs(hm[k] - hd[k]).max()) <= 1e-8 * ref, (name, changes, k)
    COUNTS["modal = direct" + (" (modal basis)" if method == "modal" else " (fallback)")] += 1


# ---------------------------------------------------------------- 7. geometric filter
@bounded(200)
@given(
    f=arrays(float, st.integers(1, 40), elements=st.floats(0.0, 200.0)),
    V=st.floats(0.5, 150.0),
    ab=st.floats(0.5, 2.0),
    ac=st.floats(2.5, 15.0),
)
def test_geometric_filter_bounded_and_is_the_wheel_average(f, V, ab, ac):
    """|H⁺| ≤ 1, |H⁻| ≤ 1, |H⁺|² + |H⁻|² = cos²(a_b ω/V) ≤ 1; H± = (signed) mean of the
    four wheel phasors."""
    hp, hm = geometric_filter(f, V, ab, ac)
    assert np.all(np.abs(hp) <= 1 + 1e-15) and np.all(np.abs(hm) <= 1 + 1e-15)
    w = 2 * np.pi * f
    np.testing.assert_allclose(np.abs(hp) ** 2 + np.abs(hm) ** 2, np.cos(ab * w / V) ** 2,
                               atol=1e-12)  # fmt: skip
    x = np.array([ac + ab, ac - ab, -ac + ab, -ac - ab])
    ph = np.exp(1j * np.outer(w, x) / V)
    np.testing.assert_allclose(ph.mean(axis=1), hp, atol=1e-12)
    np.testing.assert_allclose((ph * np.sign(x)).mean(axis=1), hm, atol=1e-12)
    COUNTS["geometric filter"] += 1


# ---------------------------------------------------------------- 8. validation of with_changes
_NOT_NUMBERS = st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, "1e3", None, True])


@bounded(200)
@given(data=st.data())
def test_with_changes_rejects_unphysical_values_with_input_error(data):
    """A non-finite, negative, zero (where > 0 is required) or non-numeric value, or
    an unknown name, is an InputError naming the parameter; nothing else escapes."""
    name = data.draw(st.sampled_from(BEAMS + COACHES))
    veh = _VEHICLES[name]
    key = data.draw(st.sampled_from([*sorted(veh.family.params), "nonsense_key"]))
    value = data.draw(_NOT_NUMBERS | st.floats(allow_nan=True, allow_infinity=True))
    try:
        new = veh.with_changes(**{key: value})
    except InputError as exc:
        # the parameter is named, or the family's consistency check says what is wrong
        assert repr(key) in str(exc) or str(exc).startswith("with_changes(): "), str(exc)
        COUNTS["with_changes bad values (rejected)"] += 1
        return
    # accepted: the vehicle must then give a valid system and a finite response, or fail
    # with a ValueError (InputError, ModelError: one clear message), never another error
    try:
        lin = new.assemble(20.0)
        lin.validate()
        H = frequency_response(lin, np.array([0.5, 5.0, 50.0]))
        assert all(np.all(np.isfinite(h)) for h in H.values()), (name, key, value)
    except ValueError as exc:
        assert str(exc).strip()
    COUNTS["with_changes bad values (accepted)"] += 1


# ---------------------------------------------------------------- the counts
def test_zz_report_counts(capsys):
    """Print the number of examples run per property (bounded, reproducible)."""
    if not COUNTS:
        pytest.skip("no property test ran in this session")
    width = max(len(k) for k in COUNTS)
    lines = [f"  {k:<{width}}  {v:5d}" for k, v in sorted(COUNTS.items())]
    with capsys.disabled():
        print("\nproperty-based examples run:\n" + "\n".join(lines))
        print(f"  {'total':<{width}}  {sum(COUNTS.values()):5d}")
