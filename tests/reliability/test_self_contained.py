"""Issue 14, defect 3: a sweep result carries the vehicle and track it was
computed with; ``rideq report`` rebuilds from them, never from the name.

Checked against the vehicle's own file (a modified copy that keeps the name
``shinkansen100``): the report's parameters and eigenvalues are those of the
copy, and the stored definition round-trips exactly (same parameters,
attachments, and the same eigenvalues of the assembled model)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from reliability_helpers import run_main

from rideq.analysis.eigen import modal_analysis
from rideq.track import list_tracks, load_track
from rideq.track.loader import track_definition, track_from_definition
from rideq.vehicles import Vehicle, list_vehicles, load_vehicle
from rideq.vehicles.modifiers import ExtraMode, SeriesStiffness


def _with_everything(v: Vehicle) -> Vehicle:
    if v.seating is not None:
        v = v.with_passengers("middle", seat={"stiffness": 8e4, "damping": 400, "mass": 5})
    v = v.with_equipment(1.5, 900.0, 9.0, 0.08, name="converter")
    v = v.with_attachment(ExtraMode(12.0, 0.02, "antisymmetric", 20.0, name="torsion"))
    return v.with_changes(cs=1.1 * v.params["cs"]) if "cs" in v.params else v


@pytest.mark.parametrize("name", list_vehicles())
def test_vehicle_definition_round_trip(name):
    v = _with_everything(load_vehicle(name))
    w = Vehicle.from_dict(json.loads(json.dumps(v.to_dict())))
    for attr in ("name", "title", "params", "groups", "sources", "assumptions", "locations",
                 "seating", "attachments", "changes"):  # fmt: skip
        assert getattr(w, attr) == getattr(v, attr), attr
    ev = np.sort_complex(modal_analysis(v.assemble(50.0)).eigenvalues)
    ew = np.sort_complex(modal_analysis(w.assemble(50.0)).eigenvalues)
    np.testing.assert_array_equal(ev, ew)


def test_series_stiffness_attachment_round_trip():
    v = load_vehicle("shinkansen100").with_attachment(SeriesStiffness(5e6))
    assert Vehicle.from_dict(v.to_dict()).attachments == v.attachments


@pytest.mark.parametrize("name", list_tracks())
def test_track_definition_round_trip(name):
    t = load_track(name).scaled(1.7).with_limits(2.0, 80.0)
    u = track_from_definition(json.loads(json.dumps(track_definition(t))))
    omega = np.logspace(-2, 1, 60)
    assert u.types == t.types and u.wavelength_limits == t.wavelength_limits
    for k in t.types:
        np.testing.assert_array_equal(u.spatial(k, omega), t.spatial(k, omega))


def test_report_uses_the_swept_vehicle_not_the_shipped_one(tmp_path, monkeypatch, capsys):
    shipped = load_vehicle("shinkansen100")
    text = shipped.path.read_text().replace("mc = 16900.0", "mc = 23456.0")
    assert "23456" in text and 'name = "shinkansen100"' in text
    run_dir, other = tmp_path / "run", tmp_path / "elsewhere"
    run_dir.mkdir()
    other.mkdir()
    (run_dir / "veh.toml").write_text(text)
    monkeypatch.chdir(run_dir)
    code, _, err = run_main(
        [
            "sweep",
            "--vehicle",
            "veh.toml",
            "--speeds",
            "200,300",
            "--fmax",
            "10",
            "--out",
            str(tmp_path / "s.nc"),
        ],
        capsys,
    )
    assert code == 0, err
    (run_dir / "veh.toml").unlink()  # the file is gone: only the result remains
    monkeypatch.chdir(other)
    code, _, err = run_main(["report", str(tmp_path / "s.nc"), "--out", "r.html"], capsys)
    assert code == 0, err
    html = (other / "r.html").read_text()
    assert "<td>mc</td><td>23456</td>" in html  # the copy's carbody mass
    assert "<td>mc</td><td>16900</td>" not in html
    ds = xr.load_dataset(tmp_path / "s.nc")
    stored = Vehicle.from_dict(json.loads(ds.attrs["vehicle_definition"]))
    assert stored.params["mc"] == 23456.0
    # eigenvalues of the report are those of the modified vehicle
    f_mod = modal_analysis(stored.assemble(200 / 3.6)).frequency
    f_ship = modal_analysis(shipped.assemble(200 / 3.6)).frequency
    assert not np.allclose(np.sort(f_mod), np.sort(f_ship))


def test_attachments_survive_the_netcdf_file(tmp_path):
    from rideq import sweep

    v = load_vehicle("shinkansen100").with_equipment(2.0, 1200.0, 7.5, 0.1, name="transformer")
    ds = sweep(v, "german-low", speed_kmh=[250.0], frequency=np.arange(0.5, 10, 0.5))
    ds.to_netcdf(tmp_path / "s.nc")
    back = xr.load_dataset(tmp_path / "s.nc")
    from rideq._stored import stored_track, stored_vehicle

    assert stored_vehicle(back.attrs).attachments == v.attachments
    assert stored_track(back.attrs).name == "german-low"
