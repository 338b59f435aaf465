"""Issue 25 §6: the hunting speed of each lateral-track reading on the plots over speed,
in the report's stability column and in the CLI table, for icf_gs over 20-160 km/h.

What the user sees is read back from the figures' axes, the report's HTML table and
the printed table, and checked against an independent eigen-analysis: numpy's
eigenvalues of the first-order state matrix built here from M, C and K.
"""

import math
import re

import numpy as np
import pytest

import rideq
from rideq.analysis.stability import hunting_readings, stable_at
from rideq.report import figures as F
from rideq.report.console import sweep_table_text
from rideq.report.sweep import psd_map_caption, sweep_report

SPEEDS = np.arange(20.0, 160.0 + 1e-9, 10.0)  # [km/h], a realistic ICF speed range
SERIES, LITERAL = "series (rail node under each wheel)", "literal (parallel to creep)"
#: a speed this far [km/h] either side of a critical speed is on a known side of it:
#: critical_speed refines the crossing to xtol = 1e-3 m/s = 0.0036 km/h
DELTA_KMH = 0.05


def _max_real(vehicle, kmh: float) -> float:
    """Largest Re λ of ẋ = A x, A = [[0, I], [−M⁻¹K, −M⁻¹C]], by numpy [1/s]."""
    lin = vehicle.assemble(kmh / 3.6)
    n = lin.M.shape[0]
    minv = np.linalg.inv(lin.M)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ lin.K, -minv @ lin.C]])
    return float(np.linalg.eigvals(a).real.max())


def _onset_is_at(vehicle, kmh: float) -> bool:
    """True if ``vehicle`` is stable just below ``kmh`` and unstable just above it."""
    return _max_real(vehicle, kmh - DELTA_KMH) < 0 < _max_real(vehicle, kmh + DELTA_KMH)


@pytest.fixture(scope="module")
def icf():
    veh = rideq.load_vehicle("icf_gs")
    ds = rideq.sweep(veh, "indian", speed_kmh=SPEEDS, frequency=np.arange(0.1, 30.0, 0.1))
    readings = hunting_readings(veh)
    by = {r["reading"]: r for r in readings}
    return {
        "veh": veh,
        "series_veh": veh.with_changes(lateral_track=1),
        "ds": ds,
        "readings": readings,
        "series": by[SERIES],
        "literal": by[LITERAL],
    }


def test_the_readings_against_an_independent_eigen_analysis(icf):
    assert [r["reading"] for r in icf["readings"]] == [LITERAL, SERIES]
    assert icf["literal"]["used"] and not icf["series"]["used"]
    v = icf["series"]["speed_kmh"]
    assert abs(v - 121.5) < 0.1  # the value the issue quotes
    assert _onset_is_at(icf["series_veh"], v)
    # the file's (literal) reading does not hunt anywhere in the sweep
    assert math.isnan(icf["literal"]["speed_kmh"])
    assert all(_max_real(icf["veh"], s) < 0 for s in SPEEDS)


def test_stable_at_reads_the_scan():
    r = {
        "speed_kmh": 100.0,
        "scan_speeds_kmh": (50.0, 90.0, 110.0, 130.0, 150.0),
        "scan_damping": (0.1, 0.02, -0.05, 0.05, 0.1),  # recovers between 110 and 130
    }
    # below the crossing; crossing to the next scan speed; interpolated ζ = 0 at 120 km/h
    got = stable_at(r, [60.0, 99.9, 100.0, 110.0, 115.0, 125.0, 150.0, 40.0, 151.0])
    assert got == [True, True, False, False, False, True, True, None, None]
    assert stable_at({**r, "speed_kmh": float("nan")}, [60.0, 140.0]) == [True, True]


def _hunting_lines(ax):
    return [ln for ln in ax.get_lines() if ln.get_gid() == "hunting"]


def test_comfort_vs_speed_draws_each_reading(icf):
    fig = F.comfort_vs_speed(icf["ds"], hunting=icf["readings"])
    fig.canvas.draw()
    v = icf["series"]["speed_kmh"]
    for ax in fig.axes[:3]:  # every panel over speed
        (line,) = _hunting_lines(ax)
        (x,) = set(np.asarray(line.get_xdata(), dtype=float))
        assert x == pytest.approx(v, abs=1e-9) and _onset_is_at(icf["series_veh"], x)
        assert line.get_linestyle() != "-"  # dashed: not the file's reading
    labels = [t.get_text() for t in fig.axes[0].texts if t.get_gid() == "hunting"]
    assert labels == [f"hunting {v:.1f} km/h, series"]
    legend = " | ".join(
        t.get_text() for lg in fig.legends for t in (lg.get_title(), *lg.get_texts())
    )
    assert f"hunting speed {v:.1f} km/h" in legend and SERIES in legend
    # the stable reading is named without a line, with the scan it was found stable in
    assert f"{LITERAL}, the file's reading: no linear instability in 18–720 km/h" in legend
    assert "lateral track flexibility (lateral_track)" in legend


@pytest.mark.parametrize("direction", ["z", "y"])
def test_psd_map_draws_each_reading(icf, direction):
    fig = F.psd_map(icf["ds"], None, direction, hunting=icf["readings"])
    ax = fig.axes[0]
    (line,) = _hunting_lines(ax)
    x = float(line.get_xdata()[0])
    assert x == pytest.approx(icf["series"]["speed_kmh"], abs=1e-9)
    assert _onset_is_at(icf["series_veh"], x)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("hunting speed 121.5 km/h") and SERIES in t for t in legend)
    assert any(t.startswith(LITERAL) and "no linear instability" in t for t in legend)
    caption = psd_map_caption(fig, direction)
    assert "one line per reading named in the legend (dashed: another reading)" in caption
    assert "without a line does not hunt on the map" in caption


@pytest.mark.filterwarnings("ignore:shinkansen100. lightly damped:RuntimeWarning")
def test_no_reading_no_line():
    veh = rideq.load_vehicle("shinkansen100")  # vertical: linear creep acts laterally only
    assert hunting_readings(veh) == []
    ds = rideq.sweep(veh, "german-low", speed_kmh=[200.0, 300.0], frequency=np.arange(0.5, 20, 0.5))
    fig = F.comfort_vs_speed(ds, hunting=hunting_readings(veh))
    assert not any(_hunting_lines(ax) for ax in fig.axes) and not fig.legends[1:]


def _cell_is_right(cell: str, kmh: float, series_unstable: bool, v: float) -> bool:
    own = "stable (literal, the file's reading)"
    other = (
        f"unstable above {v:.1f} km/h with series"
        if series_unstable
        else f"stable with series (unstable above {v:.1f} km/h)"
    )
    return cell == f"{own}; {other}"


def test_report_stability_column_names_both_readings(icf, html_parse, tmp_path):
    text = sweep_report(icf["ds"], icf["veh"], tmp_path / "r.html")
    doc = html_parse(text)
    (table,) = [t for t in doc.tables if t and t[0][:2] == ["speed [km/h]", "stability"]]
    v = icf["series"]["speed_kmh"]
    rows = table[1:]
    assert [float(r[0]) for r in rows] == list(SPEEDS)
    for r in rows:
        kmh = float(r[0])
        unstable = _max_real(icf["series_veh"], kmh) > 0  # independent of the scan
        assert _cell_is_right(r[1], kmh, unstable, v), r[1]
    assert sum(_max_real(icf["series_veh"], s) > 0 for s in SPEEDS) == 4  # 130-160 km/h
    # the note above the table names both readings in full; the captions the lines
    assert f"literal = {LITERAL}" in text and f"series = {SERIES}" in text
    assert "red: the linear hunting speed of each reading named under the figure" in text
    assert "one line per reading named in the legend" in text


def test_cli_sweep_table_has_a_column_per_reading(icf, capsys, monkeypatch, tmp_path):
    from rideq.cli import main

    monkeypatch.chdir(tmp_path)
    args = ["sweep", "--vehicle", "icf_gs", "--track", "indian", "--speeds", "20:160:10"]
    assert main([*args, "--fmax", "30", "--df", "0.1", "--out", ""]) == 0
    out = capsys.readouterr().out
    head = [ln for ln in out.splitlines() if ln.lstrip().startswith("km/h")]
    assert head and all(re.search(r"\bstable\s+series\b", h) for h in head)
    rows = [ln.split() for ln in out.splitlines() if re.match(r"\s+\d+\.\d\s", ln)]
    assert rows
    for cells in rows:
        kmh = float(cells[0])
        series_ok = _max_real(icf["series_veh"], kmh) < 0
        assert cells[-2:] == ["True", str(series_ok)], cells
    assert f"with lateral_track = {LITERAL} (the file's reading)" in out
    assert f"column series: stable or not with lateral_track = {SERIES}; its hunting scan" in out
    assert "linear hunting from 121.5 km/h" in out
    # the same table from the API, the readings given or found from the stored vehicle
    assert sweep_table_text(icf["ds"]) == sweep_table_text(icf["ds"], readings=icf["readings"])
    plain = sweep_table_text(icf["ds"], readings=[])
    assert "series" not in plain


def test_the_report_and_the_table_reuse_the_two_scans(icf, monkeypatch, tmp_path):
    """One hunting scan per reading for the whole report and the terminal table: the
    figures and tables read the memoised scans of rideq.analysis.stability."""
    from rideq.analysis import eigen
    from rideq.analysis import stability as st

    calls = []
    real = eigen.critical_speed

    def counted(veh, speeds=None):
        calls.append(veh.params["lateral_track"])
        return real(veh, speeds)

    monkeypatch.setattr(eigen, "critical_speed", counted)
    monkeypatch.setattr(st, "_HUNTING", type(st._HUNTING)())
    sweep_report(icf["ds"], None, tmp_path / "r.html")  # the vehicle stored in the sweep
    sweep_table_text(icf["ds"])
    assert sorted(calls) == [0, 1]


def test_a_vehicle_without_a_documented_choice_gets_one_solid_line(icf, monkeypatch):
    from rideq.analysis import stability as st

    monkeypatch.setattr(st, "modelling_choices", lambda vehicle: [])
    veh = icf["series_veh"]  # hunts at ~121.5 km/h, here as if it had no other reading
    (r,) = hunting_readings(veh)
    assert r["used"] and r["parameter"] == "" and r["speed_kmh"] == icf["series"]["speed_kmh"]
    fig = F.comfort_vs_speed(icf["ds"], hunting=[r])
    (line,) = _hunting_lines(fig.axes[0])
    assert line.get_linestyle() == "-" and _onset_is_at(veh, float(line.get_xdata()[0]))
    assert (
        line.get_label() == f"hunting speed {r['speed_kmh']:.1f} km/h ({r['frequency_hz']:.2f} Hz)"
    )
    # no choice: the report's stability column is the sweep's own check, in words
    from rideq.report.sweep import stability_cells

    cells, note = stability_cells(icf["ds"], [r])
    assert note == "" and set(cells) == {"stable"}  # the literal sweep is stable throughout
