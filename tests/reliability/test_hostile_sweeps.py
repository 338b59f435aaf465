"""A sweep file given to ``rideq report`` may be foreign or tampered with (issue 23).

Each case used to end in a traceback with exit 1 (or a report quoting a local file):
now exit 2, one stderr line naming the variable or attribute, nothing written, bounded
time and memory.
"""

from __future__ import annotations

import json

import netCDF4
import numpy as np
import pytest
import xarray as xr
from reliability_helpers import assert_user_error, run_main, snapshot

import rideq


@pytest.fixture(scope="module")
def good_sweep():
    veh = rideq.load_vehicle("shinkansen100")
    return rideq.sweep(
        veh, "german-low", speed_kmh=[150.0, 250.0], frequency=np.arange(0.5, 10, 0.5)
    )


def _tamper(ds: xr.Dataset, case: str) -> xr.Dataset:
    ds = ds.copy()
    if case == "vehicle-json":
        ds.attrs["vehicle_definition"] = json.dumps({"name": 5, "family": [1, 2]})
    elif case == "vehicle-type":
        ds.attrs["vehicle_definition"] = np.int64(42)
    elif case == "track-json":
        ds.attrs["track_definition"] = "{not json"
    elif case == "nul":
        ds.attrs["vehicle"] = "shin\x00kansen"
    elif case == "psd-1d":
        ds = ds.drop_vars("psd").assign(psd=("frequency", np.ones(ds.frequency.size)))
    elif case == "zero-speed":
        ds = ds.assign_coords(speed_kmh=("speed", np.zeros(ds.speed.size)))
    elif case == "stable-text":
        ds["stable"] = ("speed", np.array(["False"] * ds.speed.size, dtype=object))
    elif case == "frequency-down":
        ds = ds.assign_coords(frequency=ds.frequency.values[::-1].copy())
    return ds


CASES = [
    ("vehicle-json", "vehicle_definition"),
    ("vehicle-type", "vehicle_definition"),
    ("track-json", "track_definition"),
    ("nul", "NUL"),
    ("psd-1d", "psd"),
    ("zero-speed", "speed_kmh"),
    ("stable-text", "stable"),
    ("frequency-down", "frequency"),
]


@pytest.mark.parametrize("case,word", CASES)
def test_tampered_sweep_is_one_line(work, capsys, good_sweep, case, word):
    try:
        _tamper(good_sweep, case).to_netcdf(work / "bad.nc")
    except (ValueError, TypeError, RuntimeError):
        pytest.skip(f"netCDF cannot store the {case} tampering")
    if case == "nul":
        with xr.open_dataset(work / "bad.nc") as back:
            if "\x00" not in back.attrs["vehicle"]:
                pytest.skip("the netCDF library cuts text attributes at a NUL byte")
    before = snapshot(work)
    code, _, err = run_main(["report", "bad.nc", "--out", "r.html"], capsys)
    assert_user_error(code, err, "bad.nc", word)
    assert snapshot(work) == before


def test_a_small_file_declaring_a_huge_array_is_refused_before_reading(work, capsys):
    """9 KB on disk, 8 GiB declared: refused from the header, nothing allocated."""
    with netCDF4.Dataset(work / "huge.nc", "w") as nc:
        nc.createDimension("speed", 1)
        nc.createDimension("location", 1)
        nc.createDimension("direction", 1)
        nc.createDimension("frequency", 2**30)
        v = nc.createVariable(
            "psd", "f8", ("speed", "location", "direction", "frequency"), zlib=True
        )
        v[0, 0, 0, :4] = 1.0
        nc.createVariable("stable", "i1", ("speed",))[:] = 1
        nc.createVariable("speed_kmh", "f8", ("speed",))[:] = 100.0
    assert (work / "huge.nc").stat().st_size < 1 << 22  # a few MB, declaring 8 GiB
    before = snapshot(work)
    code, _, err = run_main(["report", "huge.nc", "--out", "r.html"], capsys)
    assert_user_error(code, err, "huge.nc", "GiB")
    assert snapshot(work) == before


def test_a_local_file_named_in_an_old_sweep_is_never_read(work, capsys, good_sweep):
    """An old-style sweep (no stored definitions) whose `track` attribute names a local
    file: the report used to read it and quote its first line into the HTML."""
    (work / "secret.toml").write_text("password = 'hunter2'\n")
    ds = good_sweep.copy()
    ds.attrs.pop("track_definition", None)
    ds.attrs["track"] = str(work / "secret.toml")
    ds.to_netcdf(work / "old.nc")
    code, _, err = run_main(["report", "old.nc", "--out", "r.html"], capsys)
    assert code == 0, err
    html = (work / "r.html").read_text()
    assert "hunter2" not in html and "password" not in html
    assert "never reads files named inside a sweep" in html


def test_user_names_with_mathtext_are_drawn_as_text(good_sweep):
    """`$\\undefinedmacro{$` in a location name used to crash the figure."""
    from rideq.report import figures

    ds = good_sweep.assign_coords(location=["$\\undefinedmacro{$", "centre", "rear"])
    for fig in (
        figures.comfort_vs_speed(ds),
        figures.psd_at_speeds(ds),
        figures.psd_with_iso2631(ds, location="$\\undefinedmacro{$"),
        figures.third_octave_at_speed(ds, location="$\\undefinedmacro{$"),
    ):
        fig.canvas.draw()  # laying out a label used to parse the name as mathtext
        texts = [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]
        assert any("undefinedmacro" in t for t in texts)
