"""rideq.model.assembler.reuse_stamps: trial vehicles re-use the declared vehicle's
bodies, elements and recorded stamps — and their matrices are bitwise those of a
fresh assembly, for every trial vehicle of a calibration over the whole effect
library, on the beam car and on the 37-DOF coach."""

import contextlib
from pathlib import Path

import numpy as np
import pytest

import rideq
import rideq.measure.calibrate as cal
from rideq.measure.synthetic import synthetic_measurement
from rideq.model import assembler
from rideq.model.assembler import reuse_stamps
from rideq.vehicles.attachments import SuspendedMass
from rideq.vehicles.vehicle import Vehicle

DATA = Path(__file__).resolve().parents[2] / "data" / "measured"
FIELDS = ("M", "C", "K", "Bk", "Bc", "outputs", "wheel_positions")


def _same(a, b) -> bool:
    return (
        all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)
        and a.dofs == b.dofs
        and a.inputs == b.inputs
        and a.output_names == b.output_names
    )


def test_an_attachment_re_stamps_only_its_own_elements():
    veh = rideq.load_vehicle("shinkansen100")
    box = veh.with_attachment(SuspendedMass("box", 1.4, 3300.0, 7.7, 0.1))
    fresh = box.assemble(80.0)
    with reuse_stamps() as memo:
        veh.assemble(80.0)
        n = len(veh.model().elements)
        assert memo["hits"] == 0
        got = box.assemble(80.0)
        assert memo["hits"] == n  # every element of the vehicle re-used, the mount new
        assert _same(got, fresh)
        assert veh.model().elements[0] is veh.model().elements[0]  # shared inside
    assert veh.model().elements[0] is not veh.model().elements[0]  # fresh outside


def _compare_every_trial(monkeypatch, spectrum, veh, trk):
    """Calibrate with every assembly inside the memo checked against a fresh one."""
    seen: dict[str, int] = {}
    current = ["declared"]
    orig_assemble, orig_fit = Vehicle.assemble, cal._fit

    def assemble(self, *a, **k):
        got = orig_assemble(self, *a, **k)
        token = assembler._REUSE.set(None)  # a fresh assembly, no memo
        try:
            fresh = orig_assemble(self, *a, **k)
        finally:
            assembler._REUSE.reset(token)
        assert _same(got, fresh), current[0]
        seen[current[0]] = seen.get(current[0], 0) + 1
        return got

    def fit(problem, name, *a, **k):
        current[0] = name
        try:
            return orig_fit(problem, name, *a, **k)
        finally:
            current[0] = "declared"

    memos = []
    orig_reuse = cal.reuse_stamps

    @contextlib.contextmanager
    def reuse():
        with orig_reuse() as memo:
            memos.append(memo)
            yield memo

    monkeypatch.setattr(Vehicle, "assemble", assemble)
    monkeypatch.setattr(cal, "_fit", fit)
    monkeypatch.setattr(cal, "reuse_stamps", reuse)
    res = cal.calibrate([spectrum], veh, trk)
    return res, seen, memos[0]["hits"]


@pytest.mark.slow
def test_every_trial_vehicle_of_a_calibration_is_bitwise_a_fresh_one(monkeypatch):
    from rideq.measure.measurement import load_measurement

    m = load_measurement(DATA / "equipment_shinkansen100_300.csv")
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    res, seen, hits = _compare_every_trial(monkeypatch, m.spectrum, veh, trk)
    vehicle_side = {
        "suspended_mass",
        "passengers",
        "seat",
        "carbody_mode",
        "modal_damping",
        "modal_frequency",
        "damper_series_stiffness",
        "track_stiffness",
        "suspension_stiffness",
        "suspension_damping",
    }
    assert vehicle_side <= set(seen), sorted(seen)
    assert sum(seen.values()) > 300 and hits > 1000
    assert res.effect.name == "suspended_mass"


@pytest.mark.slow
def test_the_coach_trials_are_bitwise_fresh_ones(monkeypatch):
    veh, trk = rideq.load_vehicle("icf_gs"), rideq.load_track("german-low")
    rec = synthetic_measurement(veh, trk, 100.0, 3.0, duration=60.0, seed=1)
    from rideq.measure.artefacts import clean_estimate
    from rideq.measure.residual import MeasuredSpectrum

    est, _ = clean_estimate(rec.values, rec.fs, 8.0)
    m = MeasuredSpectrum(est, 100 / 3.6, (3.0, 0.0, None), "z", "coach")
    _, seen, hits = _compare_every_trial(monkeypatch, m, veh, trk)
    assert {"suspended_mass", "suspension_stiffness", "suspension_damping"} <= set(seen)
    assert sum(seen.values()) > 100 and hits > 1000


def test_an_element_that_does_not_declare_rows_only_is_stamped_afresh():
    """A user element whose vector is not made of rows (here: ones on every DOF) is
    never re-used: a second model with one more body still gets its full vector."""
    from rideq.model import Body, Model
    from rideq.model.elements import Element

    class Everywhere(Element):
        speed_dependent = False

        def stamp(self, st):
            t = st.row(None, "z") + 1.0  # every DOF, whatever the model
            st.add_stiffness(t, t, 1e3)

    el = Everywhere()
    a = Model("a")
    a.add_body(Body("m1", 100.0))
    a.add(el)
    b = a.copy()
    b.add_body(Body("m2", 50.0))
    with reuse_stamps() as memo:
        a.assemble(1.0)
        kb = b.assemble(1.0).K
        assert memo["hits"] == 0
    np.testing.assert_array_equal(kb, np.full((2, 2), 1e3))


@pytest.mark.parametrize("budget", [None, 1])
def test_trials_start_from_the_declared_models_partial_sums(monkeypatch, budget):
    """A trial that appends a body (a box) or replaces elements in the middle (scaled
    secondary dampers) starts from the declared coach's partial sums after the
    elements they share: bitwise a fresh assembly, with the shared part counted as
    re-used.  ``budget`` 1 byte keeps one set of sums only (after the last element)."""
    from rideq.vehicles.modifiers import ScaleElements

    if budget is not None:
        monkeypatch.setattr(assembler, "PREFIX_BYTES", budget)
    veh = rideq.load_vehicle("icf_gs")
    n = len(veh.model().elements)
    box = veh.with_attachment(SuspendedMass("box", 2.0, 2000.0, 6.0, 0.1))
    worn = box.with_attachment(ScaleElements("secondary_vertical", damping_scale=0.4))
    first = [i for i, e in enumerate(worn.model().elements) if e.role == "secondary_vertical"][0]
    with reuse_stamps() as memo:
        veh.assemble(27.0)
        assert memo["prefixes"] and memo["hits"] == 0
        got = box.assemble(27.0)
        assert memo["hits"] == n  # the whole declared part from its sums
        assert _same(got, _fresh(box))
        before = memo["hits"]
        got = worn.assemble(27.0)
        assert _same(got, _fresh(worn))
        assert memo["hits"] - before >= (first if budget is None else 0)
        other = rideq.load_vehicle("shinkansen100")  # another model: no shared part
        assert _same(other.assemble(80.0), _fresh(other, 80.0))


def _fresh(veh, speed=27.0):
    token = assembler._REUSE.set(None)
    try:
        return veh.assemble(speed)
    finally:
        assembler._REUSE.reset(token)
