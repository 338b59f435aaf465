"""The assembler's shortcut for elements that declare ``speed_dependent = False``.

Such an element is stamped once and its values taken as constant in V; every other
element's law K₀ + K₁/V is found from stamps at three speeds.  The shortcut must be
exact: forcing the detection on every element gives bit-identical matrices at any
speed (the detection splits a constant as a = v, b = 0 in binary arithmetic)."""

import numpy as np
import pytest

import rideq
from rideq.model import elements
from rideq.model.creep import KalkerCreep

DECLARED = [elements.SpringDamper, elements.Contact, elements.PointMass]


@pytest.mark.parametrize("name", ["shinkansen100", "icf_gs", "aalrt"])
def test_declared_speed_independence_is_exact(name, monkeypatch):
    veh = rideq.load_vehicle(name)
    speeds = (3.7, 27.8, 61.1, 97.2)
    fast = [veh.model().assemble(v) for v in speeds]
    for cls in DECLARED:
        monkeypatch.setattr(cls, "speed_dependent", True)
    slow = [veh.with_changes().model().assemble(v) for v in speeds]
    for a, b in zip(fast, slow, strict=True):
        for attr in ("M", "K", "C", "Bk", "Bc", "outputs"):
            np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr), err_msg=attr)
        assert a.inputs == b.inputs


def test_a_speed_dependent_element_still_follows_its_law():
    """The creep element (∝ 1/V) declares itself speed-dependent and is detected: the
    assembled creep damping scales exactly as 1/V between two speeds."""
    assert KalkerCreep.speed_dependent
    veh = rideq.load_vehicle("icf_gs")
    m = veh.model()
    lo, hi = m.assemble(10.0), m.assemble(40.0)
    m0 = veh.model()
    m0.elements = [e for e in m0.elements if not isinstance(e, KalkerCreep)]
    b_lo, b_hi = m0.assemble(10.0), m0.assemble(40.0)
    creep_lo, creep_hi = lo.C - b_lo.C, hi.C - b_hi.C
    assert np.max(np.abs(creep_lo)) > 0
    np.testing.assert_allclose(
        creep_hi * 4.0, creep_lo, rtol=1e-12, atol=1e-9 * np.max(np.abs(creep_lo))
    )
