"""rideq.analysis.stability: one stability module, flags as data, scans counted."""

import numpy as np
import pytest

import rideq
from rideq.analysis import eigen
from rideq.analysis import stability as st
from rideq.cli import main


@pytest.fixture
def counted_scans(monkeypatch):
    """Every hunting scan (critical_speed) of the process, counted; the memo emptied."""
    calls = []
    real = eigen.critical_speed

    def counted(veh, speeds=None):
        calls.append(veh.params.get("lateral_track"))
        return real(veh, speeds)

    monkeypatch.setattr(eigen, "critical_speed", counted)
    monkeypatch.setattr(st, "_HUNTING", type(st._HUNTING)())
    return calls


def test_critical_speeds_of_icf_gs_runs_two_hunting_scans(counted_scans, capsys):
    """Issue 20 §2: the scan printed, the note under both lateral-track readings and
    the table share the memoised scans: one per reading, two in all (it was three)."""
    assert main(["critical-speeds", "--vehicle", "icf_gs", "--speeds", "36:360:36"]) == 0
    out = capsys.readouterr().out
    assert "lateral track flexibility" in out  # both readings were reported
    assert sorted(counted_scans) == [0, 1]


def test_readings_are_declared_on_the_family_parameter():
    veh = rideq.load_vehicle("icf_gs")
    ((name, p),) = st.modelling_choices(veh)
    assert name == "lateral_track" and set(p.readings) == {0, 1}
    assert "Sharma (2014)" in p.reading_source  # the source of the ambiguity
    assert st.modelling_choices(rideq.load_vehicle("shinkansen100")) == []


def test_flags_are_data_and_the_report_words_them():
    from rideq.report.stability import flag_text

    veh = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)  # hunts from ~122 km/h
    ds = rideq.sweep(veh, "german-low", speed_kmh=[100.0, 160.0], frequency=[1.0, 2.0],
                     comfort=False)  # fmt: skip
    for fl in st.sweep_flags(ds, veh):
        assert isinstance(fl.data, dict) and fl.rows.shape == (2,)
        assert isinstance(flag_text(fl), str) and flag_text(fl)
    # an independent eigen-analysis (numpy on the state matrix) decides which speeds are unstable
    re_max = np.array(
        [np.linalg.eigvals(veh.assemble(v / 3.6).state_matrix()).real.max() for v in (100.0, 160.0)]
    )
    assert re_max[0] < 0 < re_max[1]  # it hunts between the two
    (unstable,) = [fl for fl in st.sweep_flags(ds, veh) if fl.kind == "unstable"]
    np.testing.assert_array_equal(unstable.rows, re_max > 0)
    assert unstable.data["modes"][0]["hunting"]
    assert unstable.data["modes"][0]["real"] == pytest.approx(re_max[1], rel=1e-6)
