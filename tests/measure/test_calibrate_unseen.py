"""Effect variants that cannot change a record's prediction are not fitted.

On a vertical record of the 37-DOF coach (vertical and lateral motions uncoupled
on the centre line) the lateral suspension elements are listed as not applicable
with the reason; the check against the model itself: the prediction with such a
variant at any parameters equals the declared model's to rounding, and on a
lateral record the same variants are fitted."""

import numpy as np
import pytest

import rideq
from rideq.effects import get_effect
from rideq.measure import calibrate as cal
from rideq.measure.measurement import load_measurement
from rideq.measure.synthetic import synthetic_measurement
from rideq.model.assembler import reuse_stamps

LATERAL = [
    ("suspension_damping", {"element": "secondary_lateral"}),
    ("suspension_stiffness", {"element": "primary_lateral"}),
    ("damper_series_stiffness", {"element": "secondary_lateral"}),
]


@pytest.fixture(scope="module")
def coach():
    return rideq.load_vehicle("icf_gs"), rideq.load_track("german-low")


def _problem(tmp_path, veh, trk, direction):
    rec = synthetic_measurement(veh, trk, 100.0, 3.0, duration=60.0, seed=4, direction=direction)
    rec.write(tmp_path / f"r_{direction}.csv")
    m = load_measurement(tmp_path / f"r_{direction}.csv").spectrum
    spectra, _, bands, _ = cal._validate([m], veh, trk, cal.DEFAULT_BAND, None, None, True)
    return cal._Problem(veh, trk, spectra, bands)


def _starts(name, fixed):
    return get_effect(name).fit_starts({}, fixed)


@pytest.mark.parametrize("name, fixed", LATERAL)
def test_lateral_elements_are_unseen_on_a_vertical_record(tmp_path, coach, name, fixed):
    veh, trk = coach
    with reuse_stamps():
        pb = _problem(tmp_path, veh, trk, "z")
        assert cal._unseen(pb, name, fixed, _starts(name, fixed)) is not None
        base = pb.model()[0]
        rng = np.random.default_rng(1)
        for _ in range(3):  # any parameters: the prediction is the declared one
            eff = get_effect(name)
            p = {
                k: float(np.exp(rng.uniform(np.log(s.lower), np.log(s.upper))))
                if s.log
                else float(rng.uniform(s.lower, s.upper))
                for k, s in eff.params.items()
            }
            got = pb.model(((name, {**fixed, **p}),))[0]
            np.testing.assert_allclose(got, base, rtol=1e-12, atol=0)
        vertical = dict(fixed, element=fixed["element"].replace("lateral", "vertical"))
        assert cal._unseen(pb, name, vertical, _starts(name, vertical)) is None


@pytest.mark.parametrize("name, fixed", LATERAL[:1])
def test_the_same_elements_are_fitted_on_a_lateral_record(tmp_path, coach, name, fixed):
    veh, trk = coach
    with reuse_stamps():
        pb = _problem(tmp_path, veh, trk, "y")
        assert cal._unseen(pb, name, fixed, _starts(name, fixed)) is None


def test_calibration_lists_them_as_not_applicable(tmp_path, coach):
    veh, trk = coach
    rec = synthetic_measurement(veh, trk, 100.0, 3.0, duration=60.0, seed=4)
    rec.write(tmp_path / "r.csv")
    res = cal.calibrate([load_measurement(tmp_path / "r.csv").spectrum], veh, trk).as_dict()
    listed = {(x["name"], x.get("variant", {}).get("element")) for x in res["not_applicable"]}
    for name, fixed in LATERAL:
        assert (name, fixed["element"]) in listed
    fitted = {(c["name"], str(c["parameters"].get("element"))) for c in res["candidates"]}
    assert not any(el and "lateral" in el for _, el in fitted)
