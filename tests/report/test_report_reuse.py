"""The report computes each hunting scan once and draws without pyplot."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from rideq.analysis import critical_speed
from rideq.analysis import stability as st
from rideq.report.stability import stability_note
from rideq.vehicles import Vehicle, load_vehicle

GRID = np.linspace(20.0, 80.0, 7)  # [m/s], coarse: the test is about reuse, not accuracy
ROOT = Path(__file__).resolve().parents[2]


def test_hunting_speed_is_critical_speed_computed_once_per_definition(monkeypatch):
    calls = []

    def counted(veh, speeds=None):
        calls.append(veh)
        return critical_speed(veh, speeds)

    monkeypatch.setattr("rideq.analysis.eigen.critical_speed", counted)
    monkeypatch.setattr(st, "_HUNTING", type(st._HUNTING)())
    veh = load_vehicle("icf_gs")
    first = st.hunting_speed(veh, GRID)
    direct = critical_speed(veh, GRID)  # the memo changes nothing in the result
    np.testing.assert_array_equal(first.scan_damping, direct.scan_damping)
    assert first.speed == direct.speed or (np.isnan(first.speed) and np.isnan(direct.speed))
    rebuilt = Vehicle.from_dict(veh.to_dict())  # as the report rebuilds it from a sweep file
    assert rebuilt is not veh and st.hunting_speed(rebuilt, GRID) is first
    assert len(calls) == 1
    # another definition or another grid is another scan
    other = veh.with_changes(lateral_track=1 - int(veh.params["lateral_track"]))
    assert st.hunting_speed(other, GRID) is not first
    assert st.hunting_speed(veh, GRID[:-1]) is not first
    assert len(calls) == 3
    # every reading of the choice, then the terminal note: no scan repeated
    st.stability_by_choice(veh, GRID)
    stability_note(rebuilt, GRID)
    assert len(calls) == 3


def test_report_path_never_imports_pyplot(tmp_path):
    code = (
        "import sys, rideq\n"
        "from rideq.report.sweep import sweep_report\n"
        "ds = rideq.sweep('shinkansen100', 'german-low', speed_kmh=[100.0, 200.0],\n"
        "                 frequency=__import__('numpy').linspace(0.1, 40, 200))\n"
        "sweep_report(ds, path=sys.argv[1])\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'\n"
    )
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "r.html")],
        capture_output=True, text=True, env=env, check=False,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "r.html").read_text().count("data:image/png;base64,") >= 5
