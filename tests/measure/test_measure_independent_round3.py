"""The loop on harder records rideq did not make (tests/measure/independent.py).

Two effects at once; causes outside the library (random forces at the carbody
ends, a sensor mounted at −5 m while the sidecar says +5 m, a declared speed
5 % off); instrument artefacts (a 16.7 Hz traction-supply line, DC offset, drift
and a 50 Hz mains line at 256 Hz sampling, clipping at 2× r.m.s.); rail joints
every 18 m at low speed; short records.  With default options each must give the
right answer: true effects within 10 % (frequency, wavelength) / 35 % (mass,
damping, depth), the right verdict, artefacts named, and no `effect` verdict for
a cause the library does not hold (the goodness-of-fit test rejects the best
candidate).  Records are made once per session and shared.
"""

import pytest
from independent import instrument, record

import rideq
from rideq.measure.artefacts import clean_estimate
from rideq.measure.calibrate import calibrate
from rideq.measure.residual import MeasuredSpectrum
from rideq.vehicles.attachments import SuspendedMass

BOX = dict(x=1.4, mass=3300.0, frequency=7.7, damping=0.1)
JOINT25 = dict(wavelength=25.0, depth=2e-3, dip_length=1.5)


def _beam():
    return rideq.load_vehicle("shinkansen100")


def _box(veh):
    return veh.with_attachment(
        SuspendedMass("box", BOX["x"], BOX["mass"], BOX["frequency"], BOX["damping"])
    )


# name: (true vehicle, declared vehicle, speed km/h, true x, record options,
#        declared x, declared speed km/h, instrument options, fs)
CASES = {
    "two_effects": (lambda: _box(_beam()), "shinkansen100", 300.0, 3.0,
                    {"duration": 160.0, "joint": JOINT25}, 3.0, 300.0, {}, 100.0),
    # random vertical forces of 100 N r.m.s. at both carbody ends (couplings), 0.5-20 Hz
    "end_forces": (_beam, "shinkansen100", 300.0, 3.0,
                   {"duration": 100.0,
                    "forces": dict(points=[12.25, -12.25], rms=[100.0, 100.0])},
                   3.0, 300.0, {}, 100.0),
    "sensor_sign": (_beam, "shinkansen100", 300.0, -5.0, {"duration": 100.0}, 5.0, 300.0,
                    {}, 100.0),
    "speed_5pc": (_beam, "shinkansen100", 300.0, 3.0, {"duration": 100.0}, 3.0, 315.0, {},
                  100.0),
    # null record spoilt by the chain: 16.7 Hz line, DC, drift, 50 Hz mains (256 Hz)
    "artefact_lines": (_beam, "shinkansen100", 300.0, 3.0, {"duration": 100.0}, 3.0, 300.0,
                       {"line": [(50 / 3, 0.01), (50.0, 0.02)], "dc": 0.3, "drift": 0.05},
                       256.0),
    "clipped": (_beam, "shinkansen100", 300.0, 3.0, {"duration": 100.0}, 3.0, 300.0,
                {"clip": 2.0}, 100.0),
    "joints18_aalrt": (lambda: rideq.load_vehicle("aalrt"), "aalrt", 70.0, 4.0,
                       {"duration": 160.0, "joint": dict(wavelength=18.0, depth=2e-3,
                                                         dip_length=1.0)},
                       4.0, 70.0, {}, 100.0),
    "null_60s": (_beam, "shinkansen100", 300.0, 3.0, {"duration": 60.0}, 3.0, 300.0, {},
                 100.0),
}


@pytest.fixture(scope="session")
def loop():
    cache = {}

    def get(name):
        if name not in cache:
            make, decl, v, x, kw, x_decl, v_decl, inst, fs = CASES[name]
            _, y, _ = record(make(), v, x, fs=fs, seed=3, **kw)
            if inst:
                y = instrument(y, fs, seed=3, **inst)
            est, arts = clean_estimate(y, fs, 8.0)
            m = MeasuredSpectrum(est, v_decl / 3.6, (x_decl, 0.0, None), "z", name,
                                 {"artefacts": arts})
            cache[name] = calibrate([m], rideq.load_vehicle(decl), rideq.load_track("german-low"))
        return cache[name]

    return get


def _rel(got, want):
    return abs(got / want - 1)


@pytest.mark.slow
def test_two_effects_at_once_forward_selection(loop):
    """A 3300-kg box and rail joints every 25 m: both kept, in that order, each with
    its parameters; effect = effects[0]; the error after each step decreases."""
    r = loop("two_effects")
    assert r.verdict == "effect"
    assert [e.name for e in r.effects] == ["suspended_mass", "periodic_track"]
    box, joint = (e.parameters for e in r.effects)
    assert _rel(box["frequency_hz"], 7.7) < 0.10 and _rel(box["mass_kg"], 3300) < 0.35
    assert _rel(box["damping_ratio"], 0.1) < 0.35
    assert _rel(joint["wavelength_m"], 25.0) < 0.10 and _rel(joint["depth_m"], 2e-3) < 0.35
    d = r.as_dict()
    assert d["effect"] == d["effects"][0] and len(d["effects"]) == 2
    steps = [e["error_after"]["log_spectral_db"] for e in d["effects"]]
    assert d["error_before"]["log_spectral_db"] > steps[0] > steps[1]
    assert d["goodness_of_fit"]["p_value"] >= 0.05


@pytest.mark.slow
@pytest.mark.parametrize("name", ["end_forces", "sensor_sign", "speed_5pc"])
def test_no_confident_claim_for_a_cause_outside_the_library(loop, name):
    """The best candidate may be significant, but the model with it is inconsistent
    with the measurement: unexplained, effect null, the candidates say why."""
    r = loop(name)
    assert r.verdict == "unexplained"
    d = r.as_dict()
    assert d["effect"] is None and d["effects"] == []
    assert d["goodness_of_fit"]["p_value"] < 0.05
    assert "inconsistent with the measurement" in d["candidates"][0]["why_not"]


@pytest.mark.slow
def test_instrument_lines_dc_and_drift_are_named_not_modelled(loop):
    r = loop("artefact_lines")
    kinds = {(a["kind"], a.get("frequency_hz")) for a in r.artefacts}
    assert {("dc_offset", None), ("drift", None)} <= kinds
    assert ("line", 16.6667) in kinds and ("line", 50.0) in kinds
    (l167,) = [a for a in r.artefacts if a.get("frequency_hz") == 16.6667]
    assert l167["excluded"] and l167["ambiguous"] and len(l167["readings"]) == 2
    assert r.verdict == "explained" and r.effect is None


@pytest.mark.slow
def test_clipping_is_named_and_claims_nothing(loop):
    r = loop("clipped")
    (clip,) = [a for a in r.artefacts if a["kind"] == "clipping"]
    assert 0.02 < clip["fraction"] < 0.08  # P(|N| > 2) = 4.6 %
    assert r.verdict != "effect" and r.effect is None


@pytest.mark.slow
def test_rail_joints_every_18_m_at_70_kmh_on_aalrt(loop):
    """Lines every 1.08 Hz: the comb scan finds the spacing, the fit refines it."""
    r = loop("joints18_aalrt")
    assert r.verdict == "effect" and r.effect.name == "periodic_track"
    assert _rel(r.effect.parameters["wavelength_m"], 18.0) < 0.10
    assert _rel(r.effect.parameters["depth_m"], 2e-3) < 0.35


@pytest.mark.slow
def test_short_null_record_claims_nothing(loop):
    """60 s of a correct model: no effect claimed.  Whether it is `explained` is a 5 %
    test by construction (this seed's p is 0.086 with the 0.5-dB model-form
    allowance, 0.005 without; the rate over seeds is measured by
    benchmarks/calibration_false_claims.py), so the test asks for no claim and for a
    p-value a correct model reaches in all but 0.1 % of records."""
    r = loop("null_60s")
    assert r.verdict != "effect" and r.effect is None and r.effects == []
    assert r.kept == [] and r.baseline.gof["p_value"] > 1e-3
