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


def test_figure_classes_draw_the_pixels_of_plain_matplotlib(monkeypatch):
    """rideq's Figure/canvas subclasses (one tight box per Axes per layout, savefig without
    its dry-run draw) save work only: every report figure's PNG is byte for byte that of a
    plain Figure on a plain Agg canvas, and the tight savefig draws the figure once."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    import rideq
    from rideq.report import figures as F
    from rideq.report.html import figure_data_uri

    ds = rideq.sweep(
        "icf_gs", "german-low", speed_kmh=[40.0, 100.0, 160.0],
        frequency=np.linspace(0.2, 40.0, 300),
    )  # fmt: skip
    veh, _ = F.sweep_vehicle(ds)
    makers = {
        "psd_map": lambda: F.psd_map(ds, None, "z", vehicle=veh, fmax=30.0),
        "psd_at_speeds": lambda: F.psd_at_speeds(ds, None, None, vehicle=veh),  # tight rect
        "psd_with_iso2631": lambda: F.psd_with_iso2631(ds),
        "third_octave_at_speed": lambda: F.third_octave_at_speed(ds),
        "modes_figure": lambda: F.modes_figure(veh, ds.speed_kmh.values, fmax=20.0),
    }
    draws = []
    plain_draw = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, r: (draws.append(1), plain_draw(self, r)))
    fast = {}
    for name, make in makers.items():
        fig = make()
        assert type(fig) is not Figure  # the subclasses are in use
        draws.clear()
        fast[name] = figure_data_uri(fig)
        assert len(draws) == 1, name  # no dry-run draw
    import pickle

    assert pickle.loads(pickle.dumps(makers["psd_map"]())).axes  # a figure stays picklable
    monkeypatch.setattr(F, "_CLASSES", (Figure, FigureCanvasAgg))
    for name, make in makers.items():
        fig = make()
        assert type(fig) is Figure
        assert figure_data_uri(fig) == fast[name], name


def test_carbody_modes_one_analysis_per_definition_same_modes(monkeypatch):
    """The figures ask for the carbody modes below several fmax: one eigen-analysis per
    vehicle definition, and each answer equals a fresh analysis with that fmax."""
    from rideq.analysis import critical as cr

    veh = load_vehicle("icf_gs")
    fresh = {}
    for fmax in (1.2, 30.0):
        monkeypatch.setattr(cr, "_CARBODY_MODES", {})
        fresh[fmax] = cr.carbody_modes(veh, fmax=fmax)
    assert 0 < len(fresh[1.2]) < len(fresh[30.0])  # the filter matters on this vehicle
    calls = []
    real = cr.modal_analysis
    monkeypatch.setattr(cr, "modal_analysis", lambda *a, **k: (calls.append(1), real(*a, **k))[1])
    monkeypatch.setattr(cr, "_CARBODY_MODES", {})
    assert cr.carbody_modes(veh, fmax=30.0) == fresh[30.0]
    assert cr.carbody_modes(Vehicle.from_dict(veh.to_dict()), fmax=1.2) == fresh[1.2]
    assert len(calls) == 1
    other = veh.with_changes(lateral_track=1 - int(veh.params["lateral_track"]))
    cr.carbody_modes(other, fmax=30.0)
    assert len(calls) == 2  # another definition: another analysis
