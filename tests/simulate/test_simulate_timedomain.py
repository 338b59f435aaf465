"""The time-domain simulator against closed-form and independently computed FRFs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad_vec, trapezoid
from scipy.linalg import expm

from rideq.simulate import discretize, settling_time, simulate

# ---------------------------------------------------------------------------
# 1. a base-excited single-DOF oscillator under harmonic input
# ---------------------------------------------------------------------------
M, K, C = 1000.0, 4e5, 2e3  # f_n = 3.18 Hz, ζ = 0.05


def closed_form(f: float, quantity: str = "acceleration") -> complex:
    """Base-excited oscillator: X/R = (k + iωc)/(k − ω²m + iωc)."""
    w = 2 * np.pi * f
    X = (K + 1j * w * C) / (K - w**2 * M + 1j * w * C)
    return {"displacement": X, "velocity": 1j * w * X, "acceleration": -(w**2) * X}[quantity]


def harmonic_response(helpers, lin, f0, fs, hold="cubic", quantity="acceleration", name=None):
    """Simulate a 1-mm harmonic profile seen at f0 [Hz]; return (Y/(A·H), residual/|Y|)."""
    V = lin.speed
    prof = helpers.HarmonicProfile(1e-3, V / f0, length=V * 200.0, phase=0.3)
    sim = simulate(lin, {"vertical": prof}, 20.0, fs, outputs=name, quantity=quantity, hold=hold)
    name = name or sim.output_names[0]
    Y, resid = helpers.fit_harmonic(sim.time, sim[name], f0)
    # wheel 1 is at ξ0 + V (settle + t): its input is Re[A(ξ0) e^{iω settle} e^{iωt}]
    A = prof.complex_amplitude(sim.meta["start"]) * np.exp(2j * np.pi * f0 * sim.meta["settle"])
    return Y / A, resid / abs(Y)


@pytest.mark.parametrize("f0", [0.8, 3.1831, 12.0])
@pytest.mark.parametrize("quantity", ["acceleration", "displacement"])
def test_sdof_harmonic_matches_closed_form_frf(helpers, f0, quantity):
    lin = helpers.sdof(M, K, C)
    H_sim, rel_resid = harmonic_response(helpers, lin, f0, fs=100.0, quantity=quantity)
    H = closed_form(f0, quantity)
    assert abs(abs(H_sim) / abs(H) - 1) < 0.005
    assert abs(np.angle(H_sim / H)) < 0.005  # [rad]
    # steady state from the first returned sample: nothing left of the transient
    assert rel_resid < 1e-3


@pytest.mark.parametrize(("hold", "order"), [("cubic", 4), ("linear", 2)])
def test_error_order_of_the_input_hold(helpers, hold, order):
    """Halving the step divides the error by 2^order: O(h⁴) cubic Hermite, O(h²) linear."""
    lin = helpers.sdof(M, K, C)
    f0 = 5.0
    errs = []
    for fs in (20.0, 40.0):
        H_sim, _ = harmonic_response(helpers, lin, f0, fs, hold=hold)
        errs.append(abs(H_sim / closed_form(f0) - 1))
    ratio = errs[0] / errs[1]
    assert 0.8 * 2**order < ratio < 1.25 * 2**order
    if hold == "cubic":
        # no worse than the documented input attenuation (2πf h)⁴/720 at fs = 4 f0
        assert errs[0] < (2 * np.pi * f0 / 20.0) ** 4 / 720


def test_discretize_is_the_exact_integral():
    rng = np.random.default_rng(4)
    A = rng.standard_normal((4, 4)) - 3 * np.eye(4)
    B = rng.standard_normal((4, 2))
    h = 0.07
    Phi, G = discretize(A, B, h, order=3)
    assert np.allclose(Phi, expm(A * h), rtol=1e-12, atol=1e-14)
    # zero-order term in closed form: A⁻¹(Φ − I)B
    assert np.allclose(G[0], np.linalg.solve(A, (Phi - np.eye(4)) @ B), rtol=1e-10, atol=1e-13)
    for i in range(4):
        Gi, _ = quad_vec(lambda s, i=i: expm(A * (h - s)) @ B * (s / h) ** i, 0.0, h, epsabs=1e-14)
        assert np.allclose(G[i], Gi, rtol=1e-9, atol=1e-13)


# ---------------------------------------------------------------------------
# 2. the delay convention: the trailing wheel lags by (x_1 − x_2)/V
# ---------------------------------------------------------------------------
def test_trailing_wheel_lags_on_a_two_wheel_beam(helpers):
    lin = helpers.beam(speed=30.0)
    assert lin.wheel_positions[0] > lin.wheel_positions[1]  # wheel 1 leads
    f0 = 3.7
    V = lin.speed
    prof = helpers.HarmonicProfile(1e-3, V / f0, length=V * 100.0)
    sim = simulate(lin, {"vertical": prof}, 20.0, 200.0)
    A = prof.complex_amplitude(sim.meta["start"]) * np.exp(2j * np.pi * f0 * sim.meta["settle"])
    H = helpers.frf(lin, [f0], "vertical")[:, 0]
    # the same FRF with the delay sign reversed (wheel 2 leading)
    flipped = dataclasses.replace(lin, wheel_positions=-lin.wheel_positions)
    H_wrong = helpers.frf(flipped, [f0], "vertical")[:, 0]
    for i, name in enumerate(lin.output_names):
        Y, _ = helpers.fit_harmonic(sim.time, sim[name], f0)
        assert abs(Y / (A * H[i]) - 1) < 0.005, name
        assert abs(Y / (A * H_wrong[i]) - 1) > 0.05, name  # the check discriminates


def test_each_wheel_reads_the_same_profile_delayed(helpers):
    """Two identical uncoupled masses: the rear one repeats the front one τ later."""
    V, fs, spacing = 25.0, 100.0, 2.5  # τ = 0.1 s = 10 samples
    lin = helpers.two_masses(V, spacing)
    rng = np.random.default_rng(7)
    prof = helpers.GaussianProfile(lambda O: 1e-6 * ((O > 0.2) & (O < 6.0)), 4000.0, 0.025, rng)
    sim = simulate(lin, {"vertical": prof}, 30.0, fs)
    lag = round(spacing / V * fs)
    y1, y2 = sim["m1.z"], sim["m2.z"]
    assert np.max(np.abs(y2[lag:] - y1[:-lag])) < 1e-5 * np.max(np.abs(y1))
    # …and it does not lead: the opposite shift is far off
    assert np.max(np.abs(y1[lag:] - y2[:-lag])) > 0.1 * np.max(np.abs(y1))


# ---------------------------------------------------------------------------
# 3. random input: r.m.s. against √∫|H|²S df
# ---------------------------------------------------------------------------
def _spectrum(Omega):
    """An ORE-like vertical spectrum [m² (rad/m)⁻¹], band 2–60 m."""
    Oc, Or, A = 0.82, 0.02, 4e-7
    S = A * Oc**2 / ((Omega**2 + Or**2) * (Omega**2 + Oc**2))
    return np.where((Omega >= 2 * np.pi / 60) & (Omega <= 2 * np.pi / 2), S, 0.0)


def test_random_rms_matches_frequency_domain_integral(helpers):
    V, fs, duration = 30.0, 128.0, 200.0
    lin = helpers.beam(speed=V)
    name = "beam.front.z"
    row = lin.output_names.index(name)
    # one profile period = the record, so its mean square is exactly Σ|H_k A_k|²/2
    prof = helpers.GaussianProfile(_spectrum, V * duration, V / fs / 4, np.random.default_rng(11))
    with pytest.warns(UserWarning, match="repeats"):
        sim = simulate(lin, {"vertical": prof}, duration, fs, outputs=name)
    ms_sim = np.mean(sim[name] ** 2)

    on = np.abs(prof.A) > 0
    fk = V * prof.Omega[on] / (2 * np.pi)
    Hk = helpers.frf(lin, fk, "vertical")[row]
    # this realisation: exact up to the discretisation
    ms_real = np.sum(np.abs(Hk * prof.A[on]) ** 2) / 2
    assert ms_sim == pytest.approx(ms_real, rel=1e-3)

    # the ensemble: ∫|H|² S_f df, S_f(f) = (2π/V) S_Ω(2πf/V)
    f = np.linspace(V / 60, V / 2, 20001)
    S_f = 2 * np.pi / V * _spectrum(2 * np.pi * f / V * (1 - 1e-12))
    ms_fd = trapezoid(np.abs(helpers.frf(lin, f, "vertical")[row]) ** 2 * S_f, f)
    # statistical spread of the mean square: Σ w_k |ε_k|² with |ε_k|² ~ Exp(1)
    w = np.abs(Hk) ** 2 * (2 * _spectrum(prof.Omega[on]) * (prof.Omega[1] - prof.Omega[0])) / 2
    sigma_rms = 0.5 * np.sqrt(np.sum(w**2)) / np.sum(w)
    assert abs(math.sqrt(ms_sim / ms_fd) - 1) < 4 * sigma_rms
    assert sigma_rms < 0.05  # the tolerance is a real constraint


# ---------------------------------------------------------------------------
# the state-equation acceleration, settling, inputs, errors
# ---------------------------------------------------------------------------
def test_acceleration_is_the_derivative_of_velocity(helpers):
    lin = helpers.beam(speed=30.0)
    prof = helpers.GaussianProfile(_spectrum, 3000.0, 0.05, np.random.default_rng(3))
    fs = 1024.0
    kw = {"outputs": "beam.rear.z", "settle": 5.0}
    acc = simulate(lin, {"vertical": prof}, 10.0, fs, quantity="acceleration", **kw)
    vel = simulate(lin, {"vertical": prof}, 10.0, fs, quantity="velocity", **kw)
    dis = simulate(lin, {"vertical": prof}, 10.0, fs, quantity="displacement", **kw)
    assert acc.units == "m s-2" and vel.units == "m s-1" and dis.units == "m"
    a, v, d = (s["beam.rear.z"] for s in (acc, vel, dis))
    dv = np.gradient(v, 1 / fs)[1:-1]
    dd = np.gradient(d, 1 / fs)[1:-1]
    assert np.sqrt(np.mean((dv - a[1:-1]) ** 2)) < 5e-3 * np.sqrt(np.mean(a**2))
    assert np.sqrt(np.mean((dd - v[1:-1]) ** 2)) < 5e-3 * np.sqrt(np.mean(v**2))


def test_settling_time_from_the_slowest_mode(helpers):
    lin = helpers.sdof(M, K, C)
    # slowest decay rate c/(2m) = 1 /s
    assert settling_time(lin, decay=1e-6) == pytest.approx(-math.log(1e-6) * 2 * M / C, rel=1e-9)


def test_zero_input_type_and_speed_scaling(helpers):
    """A type mapped to None gives no response; ṙ = V dr/dx (through the damper)."""
    lin = helpers.sdof(M, K, C)
    sim = simulate(lin, {"vertical": None}, 5.0, 50.0, settle=1.0)
    assert np.all(sim.values == 0.0)
    # at a fixed time frequency ṙ = V dr/dx = iω r whatever the speed, so the response
    # must not depend on V: a wrongly scaled ṙ would change the damper force
    f0 = 2.0
    out = []
    for V in (10.0, 40.0):
        lv = helpers.sdof(M, K, C, speed=V)
        H_sim, _ = harmonic_response(helpers, lv, f0, fs=100.0)
        out.append(H_sim)
    assert out[0] == pytest.approx(out[1], rel=1e-4)
    assert out[0] == pytest.approx(closed_form(f0), rel=5e-3)


def test_bad_input_is_refused(helpers):
    lin = helpers.sdof(M, K, C)
    prof = helpers.HarmonicProfile(1e-3, 10.0, 500.0)
    good = {"vertical": prof}
    with pytest.raises(ValueError, match="no profile for irregularity type"):
        simulate(lin, {"alignment": prof}, 5.0, 50.0)
    with pytest.raises(ValueError, match="longer profile"):
        simulate(lin, good, 60.0, 50.0)  # 20 m/s × (60 s + settle) > 500 m
    with pytest.raises(ValueError, match="quantity"):
        simulate(lin, good, 5.0, 50.0, quantity="jerk")
    with pytest.raises(ValueError, match="unknown output"):
        simulate(lin, good, 5.0, 50.0, outputs=["mass.y"])
    with pytest.raises(ValueError, match="duration"):
        simulate(lin, good, -1.0, 50.0)
    with pytest.raises(ValueError, match="sample rate"):
        simulate(lin, good, 5.0, 0.0)
    with pytest.raises(ValueError, match="hold"):
        simulate(lin, good, 5.0, 50.0, hold="zero")
    with pytest.raises(TypeError, match="profile"):
        simulate(lin, {"vertical": np.zeros(10)}, 5.0, 50.0)
    unstable = dataclasses.replace(lin, C=-lin.C)
    with pytest.raises(ValueError, match="unstable"):
        simulate(unstable, good, 5.0, 50.0)
    with pytest.raises(ValueError, match="unstable"):
        simulate(unstable, good, 5.0, 50.0, settle=1.0)
    undamped = dataclasses.replace(lin, C=0 * lin.C, Bc=0 * lin.Bc)
    with pytest.raises(ValueError, match="settle="):
        simulate(undamped, good, 5.0, 50.0)


# ---------------------------------------------------------------------------
# synthesis from a track spectrum, result containers and files
# ---------------------------------------------------------------------------
def test_spectrum_input_is_synthesised_reproducibly(helpers):
    from rideq.track import load_track

    trk = load_track("german-low")
    lin = helpers.beam(speed=30.0)
    a = simulate(lin, trk, 10.0, 64.0, outputs="beam.centre.z", seed=5)
    b = simulate(lin, {"vertical": trk}, 10.0, 64.0, outputs="beam.centre.z", seed=5)
    c = simulate(lin, trk, 10.0, 64.0, outputs="beam.centre.z", seed=6)
    assert np.array_equal(a.values, b.values)
    assert not np.allclose(a.values, c.values)
    assert a.meta["seed"] == 5 and "seed_vertical" in a.meta
    assert np.all(np.isfinite(a.values)) and a.rms("beam.centre.z") > 0


def test_dataset_and_frame_carry_units(helpers):
    lin = helpers.beam(speed=30.0)
    prof = helpers.HarmonicProfile(1e-3, 8.0, 3000.0)
    sim = simulate(lin, {"vertical": prof}, 4.0, 64.0, settle=2.0)
    ds = sim.to_dataset()
    assert ds["acceleration"].dims == ("output", "time")
    assert ds["acceleration"].attrs["units"] == "m s-2"
    assert ds["time"].attrs["units"] == "s"
    assert ds.attrs["speed"] == 30.0 and ds.attrs["sample_rate"] == 64.0
    assert list(ds["output"].values) == list(lin.output_names)
    assert ds.sizes["time"] == 256 and sim.duration == pytest.approx(4.0)
    np.testing.assert_array_equal(ds["acceleration"].sel(output="beam.rear.z"), sim["beam.rear.z"])
    df = sim.to_pandas()
    assert df.index.name == "time_s" and list(df.columns) == list(lin.output_names)
    with pytest.raises(KeyError, match="unknown output"):
        sim["nope"]


@pytest.mark.parametrize("quantity", ["displacement", "velocity", "acceleration"])
def test_dataset_units_agree_with_the_record_and_the_schema(helpers, quantity):
    """Issue 20 §1: a simulated record's Dataset takes its metadata from rideq.schema,
    and the schema's unit is the one the simulator computes in (Simulation.units)."""
    from rideq.schema import CONVENTIONS, SIMULATION

    lin = helpers.beam(speed=30.0)
    prof = helpers.HarmonicProfile(1e-3, 8.0, 3000.0)
    sim = simulate(lin, {"vertical": prof}, 1.0, 64.0, settle=0.5, quantity=quantity)
    ds = sim.to_dataset()
    assert ds[quantity].attrs["units"] == sim.units == SIMULATION[quantity]["units"]
    assert ds.attrs["Conventions"] == CONVENTIONS
    assert ds["time"].attrs == SIMULATION["time"]


def test_simulate_writes_no_files_and_imports_no_measurement_code():
    """Issue 20 item 3: rideq.measure.io owns the measurement format; the simulator is
    below it (a Simulation is written with rideq.measure.io.write_measurement)."""
    import subprocess
    import sys

    from rideq.simulate import Simulation

    assert not hasattr(Simulation, "to_csv")
    code = (
        "import sys, rideq.simulate; "
        "print(sorted(m for m in sys.modules if m.startswith('rideq.measure')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_result_does_not_depend_on_the_integration_block(helpers, monkeypatch):
    import rideq.simulate.timedomain as td

    lin = helpers.beam(speed=30.0)
    prof = helpers.GaussianProfile(_spectrum, 3000.0, 0.05, np.random.default_rng(5))
    ref = simulate(lin, {"vertical": prof}, 20.0, 64.0, settle=3.3)
    monkeypatch.setattr(td, "_BLOCK", 97)  # blocks that straddle the end of settling
    small = simulate(lin, {"vertical": prof}, 20.0, 64.0, settle=3.3)
    np.testing.assert_allclose(small.values, ref.values, rtol=1e-10, atol=1e-14)
