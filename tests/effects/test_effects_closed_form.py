"""Effects against closed forms and independent small computations."""

import numpy as np
import pytest

import rideq
from rideq.effects import FitContext, applicable, apply_effect
from rideq.errors import InputError
from rideq.track import PeriodicComponent


def test_dip_train_harmonics_match_a_numerical_fourier_series():
    lam, h, d = 25.0, 2e-3, 1.5
    c = PeriodicComponent("vertical", lam, h, d)
    n = 4096
    x = np.arange(n) * lam / n
    z = c.profile(x)
    Z = np.fft.rfft(z) / n  # c_k of the numerically sampled dip train
    k = np.arange(1, 40)
    assert np.allclose(Z[k].real, c.coefficients(k), atol=1e-9 * h)
    # line powers: Parseval, the variance of the train is the sum over all harmonics
    lines = c.lines(30.0, 30.0 * 2000 / lam)
    assert sum(p for _, p in lines) == pytest.approx(np.var(z), rel=1e-4)
    assert lines[0][0] == pytest.approx(30.0 / lam)


def test_sinusoid_is_the_dip_as_long_as_the_wavelength():
    c = PeriodicComponent.sinusoid("vertical", 10.0, 1e-3)
    lines = c.lines(50.0, 100.0)
    assert lines[0][1] == pytest.approx(0.5e-6)  # a²/2
    assert all(p < 1e-20 for _, p in lines[1:])
    assert c.describe()["amplitude_m"] == pytest.approx(1e-3)


def test_periodic_component_checks_its_input():
    with pytest.raises(InputError):
        PeriodicComponent("vertical", 10.0, 1e-3, 20.0)
    with pytest.raises(InputError):
        PeriodicComponent("vertical", float("nan"), 1e-3, 1.0)


def test_suspension_damping_scales_only_the_role():
    veh = rideq.load_vehicle("icf_gs")
    new, _, _ = apply_effect(
        veh, None, "suspension_damping", {"element": "secondary_lateral", "scale": 0.2}
    )
    old = {e.name: e for e in veh.model().elements}
    for e in new.model().elements:
        o = old[e.name]
        want = 0.2 * o.c if e.role == "secondary_lateral" else getattr(o, "c", None)
        assert getattr(e, "c", None) == pytest.approx(want)


def test_conicity_enters_the_creep_stiffness_linearly():
    """Linear creep (Kalker): the conicity terms of K are proportional to λ, so
    K(0.40) − K(0.15) = 2.5·(K(0.25) − K(0.15))."""
    veh = rideq.load_vehicle("icf_gs")

    def K(lam):
        v, _, _ = apply_effect(veh, None, "conicity", {"conicity": lam})
        return v.assemble(30.0).K

    k15, k25, k40 = K(0.15), K(0.25), K(0.40)
    assert np.abs(k25 - k15).max() > 0
    assert np.allclose(k40 - k15, 2.5 * (k25 - k15), rtol=1e-9, atol=1e-6 * np.abs(k15).max())


def test_applicability_by_role_and_direction():
    beam = rideq.load_vehicle("shinkansen100")
    coach = rideq.load_vehicle("icf_gs")
    trk = rideq.load_track("german-low")
    ok, skipped = applicable(FitContext(beam, trk, directions=("z",)))
    assert "conicity" in [s["name"] for s in skipped] and "suspended_mass" in ok
    ok, skipped = applicable(FitContext(coach, trk, directions=("y",)))
    assert {"conicity", "suspension_damping", "damper_series_stiffness"} <= set(ok)
    assert "modal_damping" in [s["name"] for s in skipped]  # rigid carbody: no modes
    ok, _ = applicable(FitContext(beam, None, directions=("z",), transmissibility=True))
    assert ok == ["seat"]


def test_sweep_understands_the_periodic_component():
    """A sinusoid a·cos(2πx/λ) in the sweep's input: its line adds a²/2 of variance."""
    from rideq.excitation import input_psd

    trk = rideq.load_track("german-low")
    f = np.linspace(0.5, 20.0, 391)
    with_line = trk.with_periodic(PeriodicComponent.sinusoid("vertical", 25.0, 1e-3))
    extra = input_psd(with_line, "vertical", f, 50.0) - input_psd(trk, "vertical", f, 50.0)
    assert np.count_nonzero(extra) == 1 and f[np.argmax(extra)] == pytest.approx(2.0)
    assert np.sum(extra) * 0.05 == pytest.approx(0.5e-6)


# out-of-round wheels -------------------------------------------------------------------
MS, MU, KS, CS, KT = 400.0, 40.0, 2e4, 1.5e3, 2e5  # hand-written quarter car


def _two_quarter_cars(a=1.25):
    """Two independent quarter cars on wheels 1 (x = +a) and 2 (x = −a); sensor on
    the first sprung mass, whose closed-form FRF is written out below."""
    from rideq.model import Body, Contact, Model, SpringDamper

    m = Model("two quarter cars")
    for i, x in ((1, a), (2, -a)):
        m.add_body(Body(f"s{i}", MS, ("z",), position=(x, 0.0, 0.0)))
        m.add_body(Body(f"u{i}", MU, ("z",), position=(x, 0.0, 0.0)))
        m.add(SpringDamper(m.point(f"s{i}", x), m.point(f"u{i}", x), "z", KS, CS))
        m.add_wheel(i, x)
        m.add(Contact(m.point(f"u{i}", x), "z", KT, 0.0, i, {"vertical": 1.0}))
    m.add_output("s1.z", m.point("s1", a), "z")
    m.add_output("sum.z", m.point("s1", a), "z")
    return m


def _quarter_car_accel(f):
    """|ω² H|: sprung acceleration per unit road displacement of the 2-DOF quarter car,
    H = (k_s + iωc_s) k_t / det Z (Cramer's rule on the hand-written 2 × 2 Z) [s⁻²]."""
    w = 2 * np.pi * f
    ks = KS + 1j * w * CS
    det = (ks - w**2 * MS) * (ks + KT - w**2 * MU) - ks**2
    return abs(w**2 * ks * KT / det)


def test_wheel_polygon_line_frequency_is_n_v_over_pi_d():
    from rideq.track import WheelPolygon

    c = WheelPolygon("vertical", 10, 1e-4, 0.86, (1,))
    V = 300 / 3.6
    assert c.frequency(V) == pytest.approx(10 * V / (np.pi * 0.86), rel=1e-14)
    # the wheel turns 2V/D rad/s: the displacement repeats every πD/n of travel
    x = np.linspace(0, 3, 50)
    np.testing.assert_allclose(c.displacement(x + np.pi * 0.86 / 10), c.displacement(x), atol=1e-15)
    assert c.lines(V, 100.0) == [] and c.lines(V, 400.0)[0][1] == pytest.approx(0.5e-8)
    for bad in (dict(order=2.5), dict(order=0), dict(amplitude=-1e-4), dict(wheels=(0,))):
        kw = dict(kind="vertical", order=3, amplitude=1e-4, diameter=0.86) | bad
        with pytest.raises(InputError):
            WheelPolygon(**kw)


def test_wheel_line_power_is_the_per_wheel_frf_squared_times_a2_over_2():
    """One wheel: P = |ω²H|²a²/2 with the hand-written quarter car; all wheels: the
    incoherent sum over wheels (here the second car does not move the sensor)."""
    from rideq.excitation import track_response, wheel_line_powers
    from rideq.track import WheelPolygon

    V, a, D, n = 20.0, 1e-4, 0.9, 2
    lin = _two_quarter_cars().assemble(V)
    trk = rideq.load_track("german-low")
    f0 = n * V / (np.pi * D)
    one = trk.with_wheel_periodic(WheelPolygon("vertical", n, a, D, (1,)))
    ((f, p),) = wheel_line_powers(lin, one, 50.0, lin.outputs[:1])
    assert f == pytest.approx(f0, rel=1e-14)
    assert p[0] == pytest.approx(_quarter_car_accel(f0) ** 2 * a**2 / 2, rel=1e-9)
    other = trk.with_wheel_periodic(WheelPolygon("vertical", n, a, D, (2,)))
    assert wheel_line_powers(lin, other, 50.0, lin.outputs[:1])[0][1][0] < 1e-20
    every = trk.with_wheel_periodic(WheelPolygon("vertical", n, a, D))
    assert wheel_line_powers(lin, every, 50.0, lin.outputs[:1])[0][1][0] == pytest.approx(p[0])
    # the sweep kernel: the line adds exactly its power to Σ S·Δf
    fg = np.arange(1, 801) * 0.05
    extra = track_response(lin, one, fg).psd - track_response(lin, trk, fg).psd
    assert np.sum(extra[0]) * 0.05 == pytest.approx(p[0], rel=1e-9)
    assert abs(fg[np.argmax(extra[0])] - f0) <= 0.025


def test_wheel_lines_are_incoherent_between_wheels():
    """On a rigid body seen by two wheels, the line power is |H₁|² + |H₂|² — not the
    coherent |H₁ + H₂ e^{−iωτ}|² of a track feature met by both."""
    from rideq.excitation import wheel_line_powers
    from rideq.response import channel_response
    from rideq.track import WheelPolygon

    veh = rideq.load_vehicle("shinkansen100")
    V = 50 / 3.6
    lin = veh.assemble(V)
    trk = rideq.load_track("german-low").with_wheel_periodic(
        WheelPolygon("vertical", 3, 1e-4, 0.86)
    )
    ((f0, p),) = wheel_line_powers(lin, trk, 20.0, lin.outputs[:1])
    H = channel_response(lin, np.array([f0]), lin.outputs[:1])[0, 0]
    w4 = (2 * np.pi * f0) ** 4
    assert p[0] == pytest.approx(w4 * np.sum(np.abs(H) ** 2) * 0.5e-8, rel=1e-12)
    coherent = w4 * abs(np.sum(H * np.exp(-2j * np.pi * f0 * lin.delays()))) ** 2 * 0.5e-8
    assert abs(coherent / p[0] - 1) > 0.05


def test_simulator_drives_the_out_of_round_wheel():
    """Time domain: the steady sinusoid at the sensor has r.m.s. |ω²H|·a/√2."""
    from rideq.simulate import simulate
    from rideq.track import WheelPolygon

    V, a, D, n = 20.0, 1e-4, 0.9, 2
    lin = _two_quarter_cars().assemble(V)
    c = WheelPolygon("vertical", n, a, D, (1,))
    sim = simulate(lin, {"vertical": None}, 20.0, 400.0, ["s1.z"], wheel_inputs=[c], seed=1)
    rms = np.sqrt(np.mean(sim.values[0] ** 2))
    assert rms == pytest.approx(_quarter_car_accel(c.frequency(V)) * a / np.sqrt(2), rel=2e-3)


def test_wheel_out_of_round_effect_and_diameter_source():
    veh = rideq.load_vehicle("shinkansen100")
    trk = rideq.load_track("german-low")
    _, t2, _ = apply_effect(
        veh, trk, "wheel_out_of_round", {"order": 4, "amplitude_m": 1e-4, "wheelset": 2}
    )
    (c,) = t2.wheel_periodic
    assert (c.order, c.wheels, c.diameter) == (4, (2,), 0.86)
    from rideq.effects import get_effect

    rep = get_effect("wheel_out_of_round").reported(veh, {"order": 4, "amplitude_m": 1e-4})
    assert rep["diameter_source"].startswith("assumed")
    coach = rideq.load_vehicle("icf_gs")
    rep = get_effect("wheel_out_of_round").reported(coach, {"order": 4, "amplitude_m": 1e-4})
    assert rep["diameter_m"] == pytest.approx(2 * coach.geometry().wheel_radius)
    for bad in ({"wheelset": 9}, {"wheelset": "first"}, {"order": "2"}, {"order": 2.5}):
        with pytest.raises(InputError, match="wheel_out_of_round"):
            apply_effect(veh, trk, "wheel_out_of_round", {"order": 4, "amplitude_m": 1e-4} | bad)
