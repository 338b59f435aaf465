"""The measurement loop on shipped synthetic measurements with undeclared effects.

Each record in data/measured/ was made by rideq's time-domain simulator with one
effect switched on (tests/measure/measured_cases.py holds the truth; the
sidecars declare only vehicle, track, speed, position and direction).  The loop
must select the effect, recover its key parameters (frequencies 10 %, masses
35 %, positions 2 m, wavelengths 5 %), halve the error and end near the
estimation noise floor — and select nothing on the record without an effect.
"""

import json

import numpy as np
import pytest
from measured_cases import CASES, DATA, SEAT_FLOOR_PAIR, TOLERANCE

import rideq
from rideq.cli import main
from rideq.measure.calibrate import calibrate
from rideq.measure.measurement import load_measurement

KEY_PARAMS = {
    "suspended_mass": ("position_m", "mass_kg", "frequency_hz"),
    "periodic_track": ("wavelength_m", "amplitude_m"),
    "modal_damping": ("damping_ratio",),
    "track_stiffness": ("stiffness_n_m",),
    "passengers": ("total_mass_kg", "frequency_hz"),
    "damper_series_stiffness": ("stiffness_n_m",),
    "carbody_mode": ("frequency_hz", "damping_ratio"),
    "seat": ("frequency_hz", "damping_ratio"),
}


def _run(name, **kw):
    m = load_measurement(DATA / f"{name}.csv")
    veh = rideq.load_vehicle(m.meta.vehicle)
    trk = rideq.load_track(m.meta.track)
    return calibrate([m.spectrum], veh, trk, **kw)


def _check_parameters(effect, truth):
    for key in KEY_PARAMS[effect.name]:
        kind, tol = TOLERANCE[key]
        got, want = effect.parameters[key], truth[key]
        err = abs(got - want) if kind == "abs" else abs(got / want - 1)
        assert err <= tol, (effect.name, key, got, want)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n, c in CASES.items() if c[4] is not None])
def test_loop_finds_the_undeclared_effect(name):
    veh, trk, v, x, effect, truth, seed = CASES[name]
    res = _run(name)
    assert res.significant and res.effect is not None
    assert res.effect.name == effect, [(c.name, round(c.delta_ic, 1)) for c in res.candidates[:3]]
    _check_parameters(res.effect, truth)
    before, after = res.before["log_spectral_db"], res.after["log_spectral_db"]
    assert after <= 0.5 * before
    assert after <= 2.0 * res.noise_floor_db  # close to the estimation noise floor
    assert res.after["weighted_rms_rel"] < 0.05


@pytest.mark.slow
def test_loop_claims_nothing_without_an_effect():
    res = _run("none_shinkansen100_300")
    assert not res.significant and res.effect is None
    assert res.as_dict()["effect"] is None
    assert res.after["log_spectral_db"] < 1.5 * res.noise_floor_db
    assert all(c.delta_ic > -10 for c in res.candidates)


@pytest.mark.slow
def test_two_speeds_combined_and_speed_scaling_family():
    ms = [load_measurement(DATA / f"joints_shinkansen100_{v}.csv") for v in (300, 220)]
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    res = calibrate([m.spectrum for m in ms], veh, trk)
    assert res.effect.name == "periodic_track"
    assert res.effect.parameters["wavelength_m"] == pytest.approx(25.0, rel=0.05)
    assert res.speeds_kmh == [300.0, 220.0]
    lams = [f["wavelength_m"] for f in res.families]
    assert any(abs(lam - 25.0) < 1.25 for lam in lams), res.families


@pytest.mark.slow
def test_transmissibility_mode_seat_against_floor(tmp_path):
    out = tmp_path / "t.json"
    code = main(["calibrate", str(DATA / f"{SEAT_FLOOR_PAIR}.csv"), "--input",
                 str(DATA / f"{SEAT_FLOOR_PAIR}_floor.csv"), "--json", str(out)])
    assert code == 0
    d = json.loads(out.read_text())
    assert d["effect"]["name"] == "seat"
    truth = CASES[SEAT_FLOOR_PAIR][5]
    assert d["effect"]["parameters"]["frequency_hz"] == pytest.approx(truth["frequency_hz"],
                                                                       rel=0.10)
    assert d["error_after"]["log_spectral_db"] <= 0.5 * d["error_before"]["log_spectral_db"]


@pytest.mark.slow
def test_cli_json_follows_design_schema_and_report(tmp_path):
    js, rep = tmp_path / "r.json", tmp_path / "r.html"
    assert main(["calibrate", str(DATA / "equipment_shinkansen100_300.csv"), "--json", str(js),
                 "--report", str(rep), "--effects", "suspended_mass,passengers"]) == 0
    d = json.loads(js.read_text())
    for key in ("measurement", "vehicle", "speed_kmh", "band_hz", "error_before", "error_after",
                "significant", "effect", "candidates", "track_level"):
        assert key in d
    assert d["measurement"] == "equipment_shinkansen100_300.csv"
    # german-low is defined from 120 m: at 300 km/h the band starts 3 lines above 0.69 Hz
    assert d["band_hz"] == pytest.approx([300 / 3.6 / 120 + 3 / 8, 20.0])
    assert "1-120 m" in d["band_reason"] and d["verdict"] == "effect"
    assert set(d["error_before"]) == {"log_spectral_db", "weighted_rms_rel"}
    assert set(d["effect"]["parameters"]) >= {"position_m", "mass_kg", "frequency_hz",
                                               "damping_ratio"}
    assert [c["name"] for c in d["candidates"]][0] == "suspended_mass"
    html = rep.read_text()
    for section in ("Result", "Measured vs model", "Residual features", "Candidates"):
        assert section in html
    assert html.count("data:image/png;base64,") >= 1
    assert "http://" not in html and "https://" not in html  # self-contained


def test_cli_bad_sidecar_exits_2_without_output(tmp_path, capsys):
    csv = tmp_path / "m.csv"
    csv.write_text("time_s,az_m_s2\n" + "".join(f"{i / 200:.3f},{np.sin(i):.4f}\n"
                                                 for i in range(4000)))
    (tmp_path / "m.toml").write_text('vehicle = "shinkansen100"\ntrack = "german-low"\n'
                                     "position_m = 0.0\n")
    out = tmp_path / "o.json"
    assert main(["calibrate", str(csv), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "speed_kmh" in err[0] and "m.toml" in err[0]
    assert not out.exists()


def test_load_measurement_forms_and_errors(tmp_path):
    side = 'vehicle = "aalrt"\ntrack = "german-low"\nspeed_kmh = 80\nposition_m = 0.0\ndof = 40\n'
    f = np.arange(0.5, 20.0, 0.25)
    (tmp_path / "p.csv").write_text("frequency_hz,psd_m2_s4_hz\n" + "".join(
        f"{a:g},{1e-3:g}\n" for a in f))
    (tmp_path / "p.toml").write_text(side)
    m = load_measurement(tmp_path / "p.csv")
    assert m.form == "psd" and m.spectrum.estimate.dof[0] == 40
    (tmp_path / "b.csv").write_text("centre_hz,rms_m_s2\n1,0.01\n1.25,0.012\n1.6,0.02\n")
    (tmp_path / "b.toml").write_text(side)
    b = load_measurement(tmp_path / "b.csv")
    assert b.form == "one-third-octave" and b.spectrum.estimate.is_bands
    np.testing.assert_allclose(b.spectrum.estimate.psd, [1e-4, 1.44e-4, 4e-4])
    (tmp_path / "x.csv").write_text("frequency_hz,psd_m2_s4_hz\n1,1e-3\n0.5,1e-3\n")
    (tmp_path / "x.toml").write_text(side)
    with pytest.raises(ValueError, match=r"x.csv, line 3, field frequency_hz"):
        load_measurement(tmp_path / "x.csv")
    (tmp_path / "y.csv").write_text("f,psd\n1,2\n")
    (tmp_path / "y.toml").write_text(side)
    with pytest.raises(ValueError, match="not a measurement form"):
        load_measurement(tmp_path / "y.csv")


def test_psd_and_band_forms_calibrate_against_the_model(tmp_path):
    """A PSD file and a band file that equal the model give no effect and ~0 error."""
    veh, trk = rideq.load_vehicle("aalrt"), rideq.load_track("german-low")
    f = np.arange(0.5, 20.01, 0.125)
    ds = rideq.sweep(veh, trk, speed_kmh=[80], frequency=f, locations=[0.0], comfort=False)
    g = ds.psd.isel(speed=0, location=0, direction=0).values
    (tmp_path / "p.csv").write_text("frequency_hz,psd_m2_s4_hz\n" + "".join(
        f"{a:.6g},{b:.8e}\n" for a, b in zip(f, g, strict=True)))
    side = 'vehicle = "aalrt"\ntrack = "german-low"\nspeed_kmh = 80\nposition_m = 0.0\n'
    (tmp_path / "p.toml").write_text(side)
    m = load_measurement(tmp_path / "p.csv")
    res = calibrate([m.spectrum], veh, trk, effects=["modal_damping", "suspended_mass"])
    assert not res.significant
    assert res.after["log_spectral_db"] < 0.05


@pytest.mark.slow
def test_transmissibility_needs_no_vehicle_nor_position(tmp_path, capsys):
    """Seat over floor with a sidecar that names neither vehicle, track nor position:
    the console and the JSON say "no vehicle (transmissibility)", not a default
    vehicle's name, and the seat is still found."""
    import shutil

    for stem in (SEAT_FLOOR_PAIR, f"{SEAT_FLOOR_PAIR}_floor"):
        shutil.copy(DATA / f"{stem}.csv", tmp_path / f"{stem}.csv")
        (tmp_path / f"{stem}.toml").write_text('speed_kmh = 300\ndirection = "z"\n')
    out = tmp_path / "t.json"
    code = main(["calibrate", str(tmp_path / f"{SEAT_FLOOR_PAIR}.csv"), "--input",
                 str(tmp_path / f"{SEAT_FLOOR_PAIR}_floor.csv"), "--json", str(out)])
    assert code == 0
    d = json.loads(out.read_text())
    assert d["vehicle"] == "no vehicle (transmissibility)"
    assert "no vehicle (transmissibility)" in capsys.readouterr().out
    assert d["verdict"] == "effect" and d["effect"]["name"] == "seat"
    truth = CASES[SEAT_FLOOR_PAIR][5]
    assert d["effect"]["parameters"]["frequency_hz"] == pytest.approx(truth["frequency_hz"],
                                                                       rel=0.10)


def test_json_contract_under_unexplained(tmp_path):
    """A PSD file the model cannot reach with the candidates offered (the declared
    response with a +6 dB bump at 3-4 Hz, only modal_damping allowed): unexplained,
    effect null and effects empty, the best candidate listed with why it fails; the
    console says "best candidate - does not explain the record", never "identified"."""
    from rideq.report.calibration import calibration_console

    veh, trk = rideq.load_vehicle("aalrt"), rideq.load_track("german-low")
    f = np.arange(0.5, 20.01, 0.125)
    ds = rideq.sweep(veh, trk, speed_kmh=[80], frequency=f, locations=[0.0], comfort=False)
    g = ds.psd.isel(speed=0, location=0, direction=0).values
    g = g * np.where((f > 3) & (f < 4), 4.0, 1.0)
    (tmp_path / "p.csv").write_text("frequency_hz,psd_m2_s4_hz\n" + "".join(
        f"{a:.6g},{b:.8e}\n" for a, b in zip(f, g, strict=True)))
    side = 'vehicle = "aalrt"\ntrack = "german-low"\nspeed_kmh = 80\nposition_m = 0.0\n'
    (tmp_path / "p.toml").write_text(side)
    m = load_measurement(tmp_path / "p.csv")
    res = calibrate([m.spectrum], veh, trk, effects=["modal_damping"])
    d = res.as_dict()
    assert d["verdict"] == "unexplained"
    assert d["effect"] is None and d["effects"] == [] and res.effect is None
    assert d["candidates"] and d["candidates"][0]["why_not"]
    assert d["goodness_of_fit"]["p_value"] < 0.05
    text = "\n".join(calibration_console(res))
    assert "best candidate - does not explain the record" in text
    assert "identified" not in text


@pytest.mark.slow
def test_leader_stop_changes_no_decision(monkeypatch):
    """Fits stopped once they cannot come within 2 of the step's best BIC: the kept
    effect, its parameters, the errors and the verdict are those of the fits run to
    the end; a stopped candidate's ΔBIC is an upper bound of its full fit's, and it
    is marked in the JSON."""
    import rideq.measure.calibrate as cal

    m = load_measurement(DATA / "equipment_shinkansen100_300.csv")
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    fast = cal.calibrate([m.spectrum], veh, trk).as_dict()
    monkeypatch.setattr(cal, "LEADER_STOP", False)
    full = cal.calibrate([m.spectrum], veh, trk).as_dict()
    assert fast["verdict"] == full["verdict"] == "effect"
    assert fast["effects"] == full["effects"] and fast["error_after"] == full["error_after"]
    assert fast["goodness_of_fit"] == full["goodness_of_fit"]
    led = [c for c in fast["candidates"] if c["fit_stopped"] == "leader"]
    assert led, "the equipment record has candidates that cannot beat the box"
    best = fast["candidates"][0]["delta_ic"]
    for c in led:
        assert c["delta_ic"] > best + 2.0 - 1e-9  # could not come within 2 of the box
        ref = [
            w["delta_ic"]
            for w in full["candidates"]
            if w["name"] == c["name"] and w["on_top_of"] == c["on_top_of"]
        ]
        assert min(ref) <= c["delta_ic"] + 1e-6  # an upper bound of the full fit
    assert {(c["name"], tuple(c["on_top_of"])) for c in fast["candidates"]} == {
        (c["name"], tuple(c["on_top_of"])) for c in full["candidates"]
    }


def test_polish_evaluates_no_point_twice():
    """The fit's residual is called once per distinct point: a start scanned and then
    polished (or tested before polishing) is not evaluated again, and ``nfev`` counts
    the calls.  On a 2-parameter quadratic with three starts the best start is found."""
    import rideq.measure.calibrate as cal

    calls = []
    t = np.linspace(0.0, 1.0, 40)

    def resid(u):
        calls.append(np.asarray(u, dtype=float).tobytes())
        return u[0] + u[1] * t - (0.3 + 0.7 * t)

    lo, hi = np.array([-5.0, -5.0]), np.array([5.0, 5.0])
    sol = cal._polish(resid, [[0.0, 0.0], [1.0, 1.0], [-1.0, 2.0]], lo, hi, 50, 40.0, 1e-12)
    assert len(calls) == len(set(calls)) == sol.nfev_total
    np.testing.assert_allclose(sol.x, [0.3, 0.7], atol=1e-6)
