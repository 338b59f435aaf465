"""Issue 25 item 6: `rideq sweep` without --speeds sweeps the vehicle's own speed range,
read from its data file (with the source of the numbers), not 100-300 km/h for every
vehicle; a file without a range keeps 100:300:10, a bad range is one line."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from rideq.cli import main

ROOT = Path(__file__).resolve().parents[1]
VEHICLES = sorted((ROOT / "data" / "vehicles").glob("*.toml"))
COARSE = ["--fmax", "2", "--df", "1", "--quiet"]


@pytest.mark.parametrize("path", VEHICLES, ids=[p.stem for p in VEHICLES])
def test_every_shipped_vehicle_declares_its_range_with_a_source(path):
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    lo, hi = doc["speed_range_kmh"]
    assert 0 < lo < hi <= 400 and doc["speed_step_kmh"] > 0
    assert len(doc["speed_range_source"]) > 20 and "seed" in doc["speed_range_source"]


def test_the_icf_coach_is_swept_over_its_service_range_not_100_300(tmp_path, monkeypatch):
    """The issue's case: an ICF coach at 20-160 km/h (the range of the file), which holds
    the 121.5 km/h hunting speed of the series lateral-track reading."""
    monkeypatch.chdir(tmp_path)
    doc = tomllib.loads((ROOT / "data" / "vehicles" / "icf_gs.toml").read_text())
    lo, hi = doc["speed_range_kmh"]
    assert (lo, hi) == (20.0, 160.0) and lo < 121.5 < hi
    assert main(["sweep", "--vehicle", "icf_gs", "--out", "s.nc", *COARSE]) == 0
    kmh = xr.open_dataset("s.nc").speed_kmh.values
    np.testing.assert_allclose(kmh, np.arange(lo, hi + 1e-9, doc["speed_step_kmh"]), rtol=1e-12)


def test_given_speeds_win_over_the_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--vehicle", "aalrt", "--speeds", "300", "--out", "s.nc", *COARSE]) == 0
    np.testing.assert_allclose(xr.open_dataset("s.nc").speed_kmh.values, [300.0])


def _without_range(text: str) -> str:
    keep = [ln for ln in text.splitlines() if not ln.startswith(("speed_range", "speed_step"))]
    return "\n".join(keep) + "\n"


def test_a_vehicle_file_without_a_range_keeps_100_300(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = (ROOT / "data" / "vehicles" / "aalrt.toml").read_text()
    Path("mine.toml").write_text(_without_range(text))
    assert main(["sweep", "--vehicle", "mine.toml", "--out", "s.nc", *COARSE]) == 0
    np.testing.assert_allclose(xr.open_dataset("s.nc").speed_kmh.values, np.arange(100, 301, 10))


@pytest.mark.parametrize("bad", ["[160.0, 20.0]", "[0.0, 100.0]", '"fast"', "[20.0]"])
def test_a_bad_range_is_one_line_naming_the_file(bad, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    text = _without_range((ROOT / "data" / "vehicles" / "aalrt.toml").read_text())
    text = text.replace('family = "vertical_beam"\n', f'family = "vertical_beam"\n'
                        f"speed_range_kmh = {bad}\n", 1)  # fmt: skip
    Path("mine.toml").write_text(text)
    assert main(["sweep", "--vehicle", "mine.toml", "--out", "s.nc", *COARSE]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mine.toml" in err[0] and "speed_range_kmh" in err[0]
    assert not Path("s.nc").exists()


def test_list_shows_each_vehicles_range(capsys):
    assert main(["list", "vehicles"]) == 0
    out = capsys.readouterr().out
    for path in VEHICLES:
        lo, hi = tomllib.loads(path.read_text())["speed_range_kmh"]
        row = next(ln for ln in out.splitlines() if ln.split()[:1] == [path.stem])
        assert f"{lo:g}-{hi:g} km/h" in row
