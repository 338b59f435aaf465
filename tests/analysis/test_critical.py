"""Critical-velocity tables (seed 003 eq. 13; seed 002 eq. 16) and ``rideq critical-speeds``.

Seed 003 (Diana et al. 2002, sec. 6): for the first flexural mode "around 7 Hz"
(6.4 Hz in sec. 4) and the vehicle's pivot pitch the critical velocities are
440, 220 and 145 km/h.  With p = 2 l_b = 19.1 m (itself derived from those speeds,
so this is a CONSISTENCY check, not a verification) and f1 = 6.4 Hz, V = p f1/m
gives 440.06, 220.03 and 146.69 km/h: the published values are these rounded to
the nearest 5 km/h (146.69 -> 145), so the test rounds to 5 km/h (tolerance half a
unit of that rounding, 2.5 km/h).  The critical speeds found from the model's own
response are tested in tests/vehicles/test_diana.py.
"""

import argparse
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

import rideq
from rideq.analysis.critical import (
    TABLE_COLUMNS,
    CarbodyMode,
    bogie_base_speeds,
    carbody_modes,
    classify_shape,
    critical_velocity_table,
    table_to_html,
    table_to_markdown,
    wheelbase_zero_speeds,
    write_table,
)
from rideq.analysis.eigen import critical_speed
from rideq.commands import critical_speeds as command
from rideq.errors import InputError
from rideq.response import frequency_response

PUBLISHED_KMH = [440.0, 220.0, 145.0]  # seed 003 sec. 6, first flexural mode, m = 1, 2, 3


def nearest_5(v):
    return 5.0 * np.round(np.asarray(v) / 5.0)


@pytest.fixture(scope="module")
def diana_table():
    return critical_velocity_table(
        "diana_etr", extra_modes=[("seed 003 f1 (published)", 6.4, "symmetric")]
    )


def _maxima(df, mode):
    rows = df[(df["mode"] == mode) & (df.condition == "bogie_base_maximum")]
    return rows.sort_values("order")


def test_diana_published_frequency_gives_440_220_145(diana_table):
    rows = _maxima(diana_table, "seed 003 f1 (published)")
    v = rows.speed_kmh.to_numpy()[:3]
    assert list(rows.order[:3]) == [1, 2, 3]
    np.testing.assert_array_equal(nearest_5(v), PUBLISHED_KMH)
    np.testing.assert_allclose(v, [440.06, 220.03, 146.69], atol=0.01)  # p f1/m, p = 19.1 m
    np.testing.assert_allclose(rows.wavelength_m[:3], [19.1, 9.55, 19.1 / 3])  # lambda = p/m
    assert (rows.origin == "given").all()


def test_diana_own_coupled_flexural_mode(diana_table):
    """The vehicle's own first flexural mode (carbody + converters) is at 6.43 Hz, symmetric:
    441.8 / 220.9 / 147.3 km/h, also 440 / 220 / 145 to the nearest 5 km/h."""
    own = diana_table[diana_table.origin == "eigen-analysis"]
    flex = own[own.label.str.contains("bend1")].sort_values("frequency_hz").iloc[0]
    assert flex.frequency_hz == pytest.approx(6.43, abs=0.01)
    assert flex.symmetry == "symmetric" and flex.symmetric_share > 0.99
    v = _maxima(diana_table, flex["mode"]).speed_kmh.to_numpy()[:3]
    np.testing.assert_allclose(v, 19.1 * flex.frequency_hz / np.array([1, 2, 3]) * 3.6)
    np.testing.assert_array_equal(nearest_5(v), PUBLISHED_KMH)
    # 180 km/h (seed 003 Fig. 9a, "not a critical velocity") is near a bogie-base zero
    zeros = diana_table[
        (diana_table["mode"] == flex["mode"]) & (diana_table.condition == "bogie_base_zero")
    ]
    assert np.min(np.abs(zeros.speed_kmh - 180.0)) < 5.0


def test_rigid_modes_are_classified_by_shape():
    modes = {m.label.split(" ")[1]: m for m in carbody_modes("shinkansen100")}
    assert modes["bounce"].symmetry == "symmetric"
    assert modes["pitch"].symmetry == "antisymmetric"
    assert modes["bend1"].symmetry == "symmetric"
    assert modes["pitch"].pivot_ratio == pytest.approx(-1.0)
    assert modes["bend1"].pivot_ratio == pytest.approx(1.0)
    assert modes["bend1"].frequency == pytest.approx(10.2, abs=0.05)
    assert 0 < modes["bend1"].damping_ratio < 0.1
    aalrt = [m for m in carbody_modes("aalrt") if "bend2" in m.label]
    assert aalrt and aalrt[0].symmetry == "antisymmetric"  # second free-free bending mode
    gs = {m.label.split(" ")[1]: m for m in carbody_modes("icf_gs")}
    # the carbody yaw of the ICF coach is overdamped (a real root): no critical speed
    assert "yaw" not in gs and gs["pitch"].symmetry == "antisymmetric"
    assert gs["lateral"].symmetry == "symmetric" and gs["bounce"].direction == "z"


def test_classify_shape():
    x = np.linspace(-10, 10, 41)
    assert classify_shape(x, np.cos(x / 5))[0] == "symmetric"
    sym, share = classify_shape(x, x + 0.1)
    assert sym == "antisymmetric" and 0 < share < 0.01
    with pytest.raises(ValueError, match="symmetric about 0"):
        classify_shape(np.linspace(0, 1, 5), np.ones(5))


def test_formulas_symmetric_and_antisymmetric():
    s = bogie_base_speeds(2.0, 18.0, "symmetric", orders=3)
    np.testing.assert_allclose(s["maximum"], [36.0, 18.0, 12.0])
    np.testing.assert_allclose(s["zero"], [72.0, 24.0, 14.4])
    a = bogie_base_speeds(2.0, 18.0, "antisymmetric", orders=3)
    np.testing.assert_allclose(a["maximum"], s["zero"])
    np.testing.assert_allclose(a["zero"], s["maximum"])
    np.testing.assert_allclose(wheelbase_zero_speeds(10.0, 2.5, 2), [50.0, 50.0 / 3])
    with pytest.raises(InputError):
        bogie_base_speeds(2.0, 18.0, "diagonal")
    with pytest.raises(InputError):
        CarbodyMode("x", "x", -1.0, "symmetric")


@pytest.mark.parametrize("dof, which", [("carbody.bend1", "bend1"), ("carbody.pitch", "pitch")])
def test_table_gains_match_the_response_engine(dof, which):
    """At the mode frequency the modal response of a symmetric vehicle to the vertical
    profile is G(f)·cos(ω l_w/V)·cos(ω l_b/V) (sin for antisymmetric modes), G independent
    of speed: so |q(V1)|/|q(V2)| must equal the product of the table's two gains."""
    veh = rideq.load_vehicle("shinkansen100")
    table = critical_velocity_table(veh, speed_range_kmh=(40, 500))
    rows = table[table.label.str.contains(which)]
    f = float(rows.frequency_hz.iloc[0])
    lin0 = veh.assemble(50.0)
    sel = np.eye(lin0.n)[[lin0.dofs.index(dof)]]
    amp, gain = [], []
    for r in rows.itertuples(index=False):
        lin = veh.assemble(float(r.speed_m_s))
        amp.append(
            abs(frequency_response(lin, np.array([f]), "displacement", rows=sel)["vertical"][0, 0])
        )
        gain.append(r.bogie_base_gain * r.wheelbase_gain)
    amp, gain = np.array(amp), np.array(gain)
    ref = int(np.argmax(gain))
    np.testing.assert_allclose(amp / amp[ref], gain / gain[ref], atol=1e-6)
    zero = rows.condition.isin(["bogie_base_zero", "wheelbase_zero"]).to_numpy()
    assert zero.any() and np.all(amp[zero] < 1e-6 * amp.max())


def test_hunting_row_of_a_coupled_vehicle():
    grid = np.arange(10.0, 60.0 + 1e-9, 2.5)  # m/s
    series = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)
    cs = critical_speed(series, grid)
    df = critical_velocity_table(series, hunting=cs, orders=2)
    hunt = df[df.condition == "hunting"]
    assert len(hunt) == 1
    assert hunt.speed_kmh.iloc[0] == pytest.approx(cs.speed_kmh)
    assert 100 < cs.speed_kmh < 140 and "yaw" in hunt.label.iloc[0]
    literal = critical_velocity_table("icf_gs", hunting_speeds=grid, orders=1)
    row = literal[literal.condition == "hunting"].iloc[0]
    assert np.isnan(row.speed_kmh) and "no linear instability" in row.label
    vertical = critical_velocity_table("shinkansen100")
    assert "hunting" not in set(vertical.condition)


def test_speed_window_and_orders():
    df = critical_velocity_table("aalrt", orders=3, speed_range_kmh=(100, 300))
    assert df.speed_kmh.between(100, 300).all()
    assert df.order.max() <= 3
    assert list(df.columns) == list(TABLE_COLUMNS)
    with pytest.raises(InputError, match="speed_range_kmh"):
        critical_velocity_table("aalrt", speed_range_kmh=(300, 100))
    with pytest.raises(InputError, match="orders"):
        critical_velocity_table("aalrt", orders=0)


def test_csv_markdown_html_round_trip(tmp_path, diana_table):
    csv = write_table(diana_table, tmp_path / "t.csv")
    back = pd.read_csv(csv)
    assert list(back.columns) == list(TABLE_COLUMNS)
    assert len(back) == len(diana_table)
    np.testing.assert_allclose(back.speed_kmh, diana_table.speed_kmh, rtol=1e-5)
    assert list(back.condition) == list(diana_table.condition)

    md = write_table(diana_table, tmp_path / "t.md").read_text()
    lines = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert len(lines) == len(diana_table) + 2  # header, separator, rows
    assert {ln.count(" | ") for ln in lines[2:]} == {len(TABLE_COLUMNS) - 1}
    assert "440.1" in md and "p = 19.100 m" in md

    page = write_table(diana_table, tmp_path / "t.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert "http" not in page
    table = ET.fromstring(table_to_html(diana_table, full_page=False))  # well-formed XML
    header = [th.text for th in table.find("thead").iter("th")]
    assert header == list(TABLE_COLUMNS)
    body = table.find("tbody").findall("tr")
    assert len(body) == len(diana_table)
    assert all(len(tr.findall("td")) == len(header) for tr in body)
    assert page.count("<tr>") == len(diana_table) + 1
    assert table_to_markdown(diana_table).startswith("# Critical velocities: diana_etr")


def test_write_table_unknown_extension_leaves_no_file(tmp_path, diana_table):
    with pytest.raises(InputError, match="unknown table format"):
        write_table(diana_table, tmp_path / "t.xlsx")
    assert not list(tmp_path.iterdir())


# ------------------------------------------------------------------ the command
def parse(argv):
    p = argparse.ArgumentParser(prog="rideq")
    sub = p.add_subparsers(dest="command")
    command.add_parser(sub)
    return p.parse_args(["critical-speeds", *argv])


@pytest.mark.parametrize("ext", [".csv", ".md", ".html"])
def test_command_prints_and_writes_the_table(tmp_path, capsys, ext):
    out = tmp_path / f"diana{ext}"
    args = parse(["--vehicle", "diana_etr", "--speeds", "50:500:10", "--out", str(out)])
    assert args.func(args) == 0
    printed = capsys.readouterr().out
    assert "no lateral dynamics" in printed
    assert "bogie_base_maximum  m=2    220.9 km/h" in printed  # the vehicle's 6.43 Hz mode
    assert out.is_file() and f"wrote {out}" in printed
    if ext == ".csv":
        df = pd.read_csv(out)
        assert df.speed_kmh.between(50, 500).all()
        assert set(df.condition) == {"bogie_base_maximum", "bogie_base_zero", "wheelbase_zero"}


def test_command_scan_out_keeps_the_hunting_scan(tmp_path, capsys):
    scan = tmp_path / "scan.csv"
    args = parse(
        ["--vehicle", "icf_gs", "--speeds", "36:180:36", "--orders", "1", "--scan-out", str(scan)]
    )
    assert command.run(args) == 0
    printed = capsys.readouterr().out
    assert "no linear instability between 36.0 and 180.0 km/h" in printed
    assert "hunting: no linear instability" in printed
    df = pd.read_csv(scan)
    assert list(df.columns) == [
        "vehicle",
        "speed_kmh",
        "stable",
        "min_damping_ratio",
        "frequency_hz",
        "label",
        "critical",
    ]


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--vehicle", "diana_etr", "--out", "t.xls"], "the format follows the extension"),
        (["--vehicle", "diana_etr", "--orders", "0"], "--orders"),
        (["--vehicle", "diana_etr", "--scan-out", "s.csv"], "no lateral dynamics"),
    ],
)
def test_command_user_errors(tmp_path, argv, match, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=match):
        command.run(parse(argv))
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "speeds,band,match",
    [
        ([100.0, 200.0], (6.0, 7.0), "at least 3"),
        ([100.0, 90.0, 200.0], (6.0, 7.0), "increasing"),
        ([0.0, 100.0, 200.0], (6.0, 7.0), "> 0"),
        ([100.0, 150.0, 200.0], (7.0, 6.0), "f_lo < f_hi"),
        ([100.0, 150.0, 200.0], (0.0, 6.0), "f_lo < f_hi"),
    ],
)
def test_response_critical_speeds_rejects_bad_input(speeds, band, match):
    from rideq.analysis.critical import response_critical_speeds

    with pytest.raises(InputError, match=match):
        response_critical_speeds("diana_etr", "german-low", speeds, band)
