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

from dataclasses import dataclass, field, replace

import pytest
from independent import instrument, record

import rideq
from rideq.measure.artefacts import clean_estimate
from rideq.measure.calibrate import calibrate
from rideq.measure.residual import MeasuredSpectrum
from rideq.model import beam_mode
from rideq.vehicles.attachments import Attachment, SuspendedMass

BOX = dict(x=1.4, mass=3300.0, frequency=7.7, damping=0.1)
JOINT25 = dict(wavelength=25.0, depth=2e-3, dip_length=1.5)
JOINT18 = dict(wavelength=18.0, depth=2e-3, dip_length=1.0)


@dataclass(frozen=True)
class LateralBending(Attachment):
    """The true vehicle's first lateral bending mode of the carbody (free-free beam
    shape): made here, outside the effect library, whose carbody modes are vertical."""

    frequency: float
    damping: float
    length: float
    name: str = "lateral_bending"

    def apply(self, model, carbody="carbody"):
        body = model.bodies[carbody]
        mode = beam_mode(1, self.length, self.frequency, self.damping, body.mass, "y")
        model.bodies[carbody] = replace(body, modes=body.modes + (replace(mode, name="lat1"),))


def _beam():
    return rideq.load_vehicle("shinkansen100")


def _box(veh):
    return veh.with_attachment(
        SuspendedMass("box", BOX["x"], BOX["mass"], BOX["frequency"], BOX["damping"])
    )


def _lateral_mode():
    veh = rideq.load_vehicle("icf_gs")
    return veh.with_attachment(LateralBending(9.0, 0.02, veh.geometry().length))


@dataclass(frozen=True)
class Case:
    """A record of the true vehicle ``make()`` and what its sidecar declares."""

    make: object
    declared: str = "shinkansen100"
    speed_kmh: float = 300.0
    x: float = 3.0
    rec: dict = field(default_factory=dict)  # options of independent.record
    x_declared: float | None = None  # default: x
    speed_declared: float | None = None  # default: speed_kmh
    inst: dict = field(default_factory=dict)  # options of independent.instrument
    fs: float = 100.0
    direction: str = "z"


CASES = {
    "two_effects": Case(lambda: _box(_beam()), rec={"duration": 160.0, "joint": JOINT25}),
    # random vertical forces of 100 N r.m.s. at both carbody ends (couplings), 0.5-20 Hz
    "end_forces": Case(
        _beam,
        rec={"duration": 100.0, "forces": dict(points=[12.25, -12.25], rms=[100.0, 100.0])},
    ),
    "sensor_sign": Case(_beam, x=-5.0, rec={"duration": 100.0}, x_declared=5.0),
    "speed_5pc": Case(_beam, rec={"duration": 100.0}, speed_declared=315.0),
    # null record spoilt by the chain: 16.7 Hz line, DC, drift, 50 Hz mains (256 Hz)
    "artefact_lines": Case(
        _beam,
        rec={"duration": 100.0},
        inst={"line": [(50 / 3, 0.01), (50.0, 0.02)], "dc": 0.3, "drift": 0.05},
        fs=256.0,
    ),
    "clipped": Case(_beam, rec={"duration": 100.0}, inst={"clip": 2.0}),
    "joints18_aalrt": Case(
        lambda: rideq.load_vehicle("aalrt"),
        "aalrt",
        70.0,
        4.0,
        rec={"duration": 160.0, "joint": JOINT18},
    ),
    "joints18_icf_gs": Case(
        lambda: rideq.load_vehicle("icf_gs"),
        "icf_gs",
        99.0,
        4.0,
        rec={"duration": 160.0, "joint": JOINT18},
    ),
    # an undeclared lateral bending mode (9 Hz, 2 %) on a lateral record of the coach
    "lateral_mode": Case(
        _lateral_mode, "icf_gs", 100.0, 4.0, rec={"duration": 100.0}, direction="y"
    ),
    "null_60s": Case(_beam, rec={"duration": 60.0}),
    # 1000 Hz sampling (an analyzer's default): the same loop, 10x the samples
    "null_1000hz": Case(_beam, rec={"duration": 100.0}, fs=1000.0),
    "box_1000hz": Case(lambda: _box(_beam()), rec={"duration": 100.0}, fs=1000.0),
}

#: Record lengths [s] the cases of ``_lengths`` are also run at (short and long): the
#: verdict must not change with the record length, only the uncertainties.
LENGTHS = (60.0, 300.0)


def _case(name: str) -> Case:
    """``"two_effects"`` or ``"two_effects@60"`` (the same case, 60 s long)."""
    base, _, dur = name.partition("@")
    case = CASES[base]
    return replace(case, rec={**case.rec, "duration": float(dur)}) if dur else case


@pytest.fixture(scope="session")
def loop():
    cache = {}

    def get(name):
        if name not in cache:
            c = _case(name)
            _, y, _ = record(
                c.make(), c.speed_kmh, c.x, fs=c.fs, seed=3, direction=c.direction, **c.rec
            )
            if c.inst:
                y = instrument(y, c.fs, seed=3, **c.inst)
            est, arts = clean_estimate(y, c.fs, 8.0)
            v = c.speed_kmh if c.speed_declared is None else c.speed_declared
            x = c.x if c.x_declared is None else c.x_declared
            m = MeasuredSpectrum(
                est, v / 3.6, (x, 0.0, None), c.direction, name, {"artefacts": arts}
            )
            veh = rideq.load_vehicle(c.declared)
            cache[name] = calibrate([m], veh, rideq.load_track("german-low"))
        return cache[name]

    return get


def _rel(got, want):
    return abs(got / want - 1)


def _lengths(name):
    return [name] + [f"{name}@{d:g}" for d in LENGTHS]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["two_effects", "two_effects@300"])
def test_two_effects_at_once_forward_selection(loop, name):
    """A 3300-kg box and rail joints every 25 m: both kept, in that order, each with
    its parameters; effect = effects[0]; the error after each step decreases."""
    r = loop(name)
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
def test_two_effects_on_a_short_record_are_candidates_not_a_claim(loop):
    """60 s of the same record: the box is significant but does not explain the record
    alone, and the joints on top of it (the right wavelength; the model with both is
    consistent) do not pass the conservative selection criterion (ΔBIC -3.6 > -10) on
    so short a record.  The honest answer is `unexplained` with both as candidates, in
    order -- never an `effect` verdict with one of them, and never a wrong effect.
    (A deviance-based criterion would keep the joints, but it also stacks flexible
    effects on out-of-library records: ΔBIC -68 for a mass on top of a stiffness on the
    wrong-sign sensor record; measured while choosing, not adopted.)"""
    r = loop("two_effects@60")
    assert r.verdict == "unexplained" and r.effect is None
    first = r.candidates[0]
    assert first.name == "suspended_mass" and first.delta_ic < -10
    assert _rel(first.parameters["frequency_hz"], 7.7) < 0.10
    assert _rel(first.parameters["mass_kg"], 3300) < 0.35
    on_top = [c for c in r.candidates if [n for n, _ in c.chain] == ["suspended_mass"]]
    best = min(on_top, key=lambda c: c.delta_ic)
    assert best.name == "periodic_track" and _rel(best.parameters["wavelength_m"], 25.0) < 0.10
    assert best.gof["p_value"] >= 0.05  # the two together are consistent


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [*_lengths("end_forces"), *_lengths("sensor_sign"), "speed_5pc", "lateral_mode"],
)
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
@pytest.mark.parametrize("name", _lengths("artefact_lines"))
def test_instrument_lines_dc_and_drift_are_named_not_modelled(loop, name):
    r = loop(name)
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
@pytest.mark.parametrize("name", [*_lengths("joints18_aalrt"), "joints18_icf_gs"])
def test_rail_joints_every_18_m_at_low_speed(loop, name):
    """Lines every 1.08 Hz (aalrt, 70 km/h) or 1.53 Hz (the 37-DOF coach, 99 km/h): the
    comb scan finds the spacing, the fit refines it."""
    r = loop(name)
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


@pytest.mark.slow
def test_null_record_at_1000_hz_claims_nothing(loop):
    r = loop("null_1000hz")
    assert r.verdict == "explained" and r.effect is None
    assert r.baseline.gof["p_value"] > 1e-3


@pytest.mark.slow
def test_box_at_1000_hz_is_found(loop):
    """The same 3300-kg box sampled at 1000 Hz: the loop's answer does not depend on
    the sample rate (the analysis band is the same 0.5-20 Hz)."""
    r = loop("box_1000hz")
    assert r.verdict == "effect" and r.effect.name == "suspended_mass"
    box = r.effect.parameters
    assert _rel(box["frequency_hz"], 7.7) < 0.10 and _rel(box["mass_kg"], 3300) < 0.35
    assert _rel(box["damping_ratio"], 0.1) < 0.35
