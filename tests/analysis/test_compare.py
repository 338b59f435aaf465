"""Comparing two sweeps (issue 25 item 10: ``rideq compare a.nc b.nc --report``).

Checks against what the comparison did not compute itself: a sweep compared with
itself changes nothing (limit case); swapping A and B flips every change; the values
are the sweeps' own variables; an uncertified speed is never compared; and the CLI
writes a CSV pandas reads, an HTML page naming both files, or refuses in one line."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import rideq
from rideq.analysis.compare import compare_sweeps, largest_changes
from rideq.errors import InputError

SPEEDS = [200.0, 250.0, 300.0]


@pytest.fixture(scope="module")
def pair():
    veh = rideq.load_vehicle("shinkansen100")
    a = rideq.sweep(veh, "german-low", speed_kmh=SPEEDS)
    soft = veh.with_changes(cs=0.5 * veh.params["cs"])
    b = rideq.sweep(soft, "german-low", speed_kmh=SPEEDS[1:] + [350.0])
    return a, b


def test_a_sweep_compared_with_itself_changes_nothing(pair):
    a, _ = pair
    t = compare_sweeps(a, a)
    assert (t.change == 0).all() and (t.relative_change == 0).all() and t.certified.all()


def test_swapping_flips_the_change_and_values_are_the_sweeps(pair):
    a, b = pair
    ab, ba = compare_sweeps(a, b), compare_sweeps(b, a)
    assert sorted(set(ab.speed_kmh)) == [250.0, 300.0]  # the common speeds only
    m = ab.merge(ba, on=["index", "speed_kmh", "location", "direction"])
    np.testing.assert_array_equal(m.change_x, -m.change_y)
    r = ab[(ab["index"] == "wz") & (ab.location == "centre") & (ab.speed_kmh == 300.0)].iloc[0]
    assert r.a == float(a.wz.sel(speed_kmh=300.0, location="centre", direction="z"))
    assert r.b == float(b.wz.sel(speed_kmh=300.0, location="centre", direction="z"))
    n = ab[(ab["index"] == "n_mv") & (ab.location == "front") & (ab.speed_kmh == 250.0)].iloc[0]
    assert n.direction == "all" and n.b == float(b.n_mv.sel(speed_kmh=250.0, location="front"))
    # halving the secondary damping of a beam car changes the carbody response
    assert np.all(np.abs(ab.change[ab["index"] == "wz"]) > 0)


def test_uncertified_speeds_are_not_compared(pair):
    a, b = pair
    b2 = b.copy()
    b2["stable"] = b2.stable.copy(data=np.array([False, True, True]))
    t = compare_sweeps(a, b2)
    bad = t[t.speed_kmh == 250.0]
    assert not bad.certified.any() and bad.a.isna().all() and bad.b.isna().all()
    worst = largest_changes(t)
    assert (worst.at_speed_kmh == 300.0).all()


def test_nothing_in_common_is_refused(pair):
    a, b = pair
    with pytest.raises(InputError, match="no speed in common"):
        compare_sweeps(a.sel(speed=a.speed[:1]), b)
    with pytest.raises(InputError, match="no location in common"):
        compare_sweeps(a.sel(location=["front"]), b.sel(location=["rear"]))
    other = b.copy()
    other.attrs["comfort_standard"] = "EN 12299:2024"
    with pytest.raises(InputError, match="do not compare"):
        compare_sweeps(a, other)


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "rideq", *args], cwd=cwd, capture_output=True, text=True
    )


def test_cli_writes_table_and_report(pair, tmp_path):
    a, b = pair
    a.to_netcdf(tmp_path / "base.nc")
    b.to_netcdf(tmp_path / "soft.nc")
    out = _cli(
        "compare", "base.nc", "soft.nc", "--out", "t.csv", "--report", "r.html", cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert "compare base.nc (A) with soft.nc (B)" in out.stdout
    t = pd.read_csv(tmp_path / "t.csv")
    assert {"index", "speed_kmh", "location", "direction", "a", "b", "change"} <= set(t.columns)
    html = (tmp_path / "r.html").read_text()
    assert "base.nc" in html and "soft.nc" in html and html.count("<img") == 2
    before = sorted(p.name for p in tmp_path.iterdir())
    bad = _cli("compare", "base.nc", "soft.nc", "--out", "t.txt", cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "Traceback" not in bad.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before
