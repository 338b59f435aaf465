"""Sweep Dataset: schema, metadata, seed 001 reproduction, input errors."""

import numpy as np
import pytest
import xarray as xr

import rideq
import rideq._validate
from rideq.errors import InputError

SEED001_PEAK = (
    0.2179  # (m/s²)²/Hz, seed 001 sec. 4.2: empty car, carbody centre, 300 km/h, German low
)


@pytest.fixture(scope="module")
def default_ds():
    return rideq.sweep("shinkansen100", "german-low")


def test_default_grid_and_schema(default_ds):
    ds = default_ds
    assert ds.sizes == {"speed": 21, "location": 3, "direction": 1, "frequency": 1600, "band": 23}
    np.testing.assert_allclose(ds.speed_kmh, np.arange(100, 301, 10))
    np.testing.assert_allclose(ds.speed * 3.6, ds.speed_kmh)
    np.testing.assert_allclose(ds.frequency[[0, -1]], [0.05, 80.0])
    assert list(ds.location.values) == ["front", "centre", "rear"]
    assert ds.psd.dims == ("speed", "location", "direction", "frequency")
    assert ds.psd.attrs["units"] == "m2 s-4 Hz-1"
    assert ds.psd.attrs["psd_convention"] == "one-sided"
    assert ds.rms.attrs["units"] == "m s-2"
    assert ds.speed.attrs["units"] == "m s-1"
    for v in ds.data_vars.values():
        assert "long_name" in v.attrs
    assert ds.attrs["vehicle"] == "shinkansen100" and ds.attrs["track"] == "german-low"
    assert ds.attrs["rideq_version"] == rideq.__version__
    assert bool(ds.stable.all())


def test_rms_is_integral_of_psd(default_ds):
    ds = default_ds
    manual = np.sqrt(np.trapezoid(ds.psd.values, ds.frequency.values, axis=-1))
    np.testing.assert_allclose(ds.rms.values, manual)
    assert np.all(ds.rms.values > 0)


def test_netcdf_round_trip(default_ds, tmp_path):
    p = tmp_path / "s.nc"
    default_ds.to_netcdf(p)
    back = xr.load_dataset(p)
    np.testing.assert_allclose(back.psd.values, default_ds.psd.values)
    assert back.psd.attrs["units"] == "m2 s-4 Hz-1"
    assert back.stable.dtype == bool


def test_seed001_first_bending_peak():
    """Seed 001 (Table A.1 vehicle, German low, 300 km/h): 0.2179 (m/s²)²/Hz at the
    carbody centre near 9.8 Hz.  rideq gives 0.1987 (ratio 0.912) on a 0.005 Hz grid.

    The 9 % gap: seed 001 does not print its mode-shape scaling, frequency grid or
    whether wheel/rail contact and bogie pitch inertia enter exactly as here; the
    peak is sensitive to the primary stiffness (Table 5's 19.7 MN/m would give 0.516,
    ratio 2.37, so Table A.1's 1.97 MN/m is clearly the one the paper used).
    """
    f = np.arange(0.005, 30.0, 0.005)
    ds = rideq.sweep("shinkansen100", "german-low", speed_kmh=[300.0], frequency=f)
    p = ds.psd.sel(location="centre", direction="z").isel(speed=0)
    band = p.where((ds.frequency > 8) & (ds.frequency < 12), 0.0)
    i = int(np.argmax(band.values))
    peak, fpeak = float(band.values[i]), float(ds.frequency.values[i])
    assert 9.6 < fpeak < 10.1
    ratio = peak / SEED001_PEAK
    assert ratio == pytest.approx(0.912, abs=0.01)
    assert 0.85 < ratio < 1.15


def test_user_locations_and_speed_in_ms():
    ds = rideq.sweep(
        "aalrt",
        "german-high",
        speed=[10.0, 20.0],
        frequency=[1.0, 2.0, 5.0],
        locations=["centre", 4.0],
    )
    assert list(ds.location.values) == ["centre", "x=+4.00m"]
    np.testing.assert_allclose(ds.speed_kmh, [36.0, 72.0])
    np.testing.assert_allclose(ds.location_x, [0.0, 4.0])


@pytest.mark.parametrize(
    "kw",
    [
        {"speed_kmh": [0.0]},
        {"speed_kmh": [-10]},
        {"speed_kmh": []},
        {"frequency": []},
        {"frequency": [2.0, 1.0]},
        {"frequency": [0.0, 1.0]},
    ],
)
def test_bad_sweep_input(kw):
    with pytest.raises(InputError, match=next(iter(kw))):
        rideq.sweep("shinkansen100", "german-low", **kw)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"speed_kmh": [200, 100]}, "strictly increasing"),
        ({"speed_kmh": [100, 100]}, "strictly increasing"),
        ({"speed_kmh": True}, "speed_kmh must be numbers, got True"),
        ({"speed_kmh": [100, False]}, "got False"),
        ({"speed_kmh": "fast"}, "got 'fast'"),
        ({"speed": [30.0, np.bool_(True)]}, "speed must be numbers"),
        ({"speed_kmh": [[100, 200]]}, "1-D"),
        ({"speed_kmh": 100, "speed": 30}, "not both"),
    ],
)
def test_speeds_are_what_they_mean(kw, match):
    """Issue 14 §5: sorted, unique, no booleans; InputError naming the argument."""
    with pytest.raises(InputError, match=match):
        rideq.sweep("aalrt", "german-low", frequency=[1.0, 2.0], **kw)


def test_cf_metadata_from_one_table(default_ds):
    from rideq.schema import SWEEP as VARIABLES

    ds = default_ds
    assert ds.attrs["Conventions"].startswith("CF-")
    assert ds.speed.attrs["standard_name"] == "platform_speed_wrt_ground"
    for name, var in {**ds.data_vars, **ds.coords}.items():
        table = dict(VARIABLES[name])
        if name == "n_mv":  # the long name says which axes were used: "N_MV (z only)"
            assert var.attrs["long_name"] == "EN 12299 N_MV (z only) (floor), P95 basis"
            table.pop("long_name")
        assert var.attrs.items() >= table.items(), name  # every variable from the table
    assert "floor" not in ds.location.attrs["long_name"].split("(")[0]
    cg = rideq.sweep(
        "icf_gs", "german-low", speed_kmh=[100], frequency=[1.0, 2.0], locations=["cg"]
    )
    assert cg.location.values.tolist() == ["cg"]


def test_select_by_kmh(default_ds, tmp_path):
    ds = default_ds
    one = ds.sel(speed_kmh=300)
    np.testing.assert_allclose(one.speed, 300 / 3.6)
    np.testing.assert_array_equal(one.psd.values, ds.psd.isel(speed=-1).values)
    # the index is not stored in netCDF: set it again after reading
    ds.drop_vars(["band"]).to_netcdf(tmp_path / "s.nc")
    back = xr.open_dataset(tmp_path / "s.nc").set_xindex("speed_kmh")
    np.testing.assert_allclose(back.sel(speed_kmh=200).speed, 200 / 3.6)


def test_unknown_names_list_available():
    with pytest.raises(InputError, match="aalrt"):
        rideq.sweep("nope", "german-low")
    with pytest.raises(InputError, match="german-low"):
        rideq.sweep("aalrt", "nope")


def test_psd_scales_with_track_level():
    f = np.linspace(0.5, 30, 60)
    a = rideq.sweep("aalrt", "german-low", speed_kmh=[100], frequency=f)
    b = rideq.sweep(
        "aalrt", rideq.load_track("german-low").scaled(2.0), speed_kmh=[100], frequency=f
    )
    np.testing.assert_allclose(b.psd.values, 2 * a.psd.values, rtol=1e-12)


def test_unstable_speeds_are_flagged_not_evaluated():
    # series lateral-track reading: the coach hunts from about 122 km/h
    veh = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)
    with pytest.warns(RuntimeWarning, match="linearly unstable at 160 km/h"):
        ds = rideq.sweep(veh, "german-low", speed_kmh=[60, 100, 160], frequency=[1.0, 2.0])
    np.testing.assert_array_equal(ds.stable.values, [True, True, False])
    assert ds.accurate.values.all()  # the instability is decided, not numerical noise
    assert np.all(np.isnan(ds.psd.values[2])) and np.all(np.isfinite(ds.psd.values[:2]))
    assert np.isnan(ds.rms.values[2]).all()
    assert np.isnan(ds.n_mv.values[2]).all() and np.isfinite(ds.n_mv.values[:2]).all()


def test_cross_level_angle_converted_to_height_difference():
    from rideq.excitation import input_psd

    trk = rideq.load_track("german-low")
    f = np.array([0.5, 2.0, 8.0])
    V = 50.0
    angle = trk.temporal("cross_level", f, V)
    np.testing.assert_allclose(input_psd(trk, "cross_level", f, V), angle * 1.5**2)
    np.testing.assert_allclose(input_psd(trk, "vertical", f, V), trk.temporal("vertical", f, V))
    fra = rideq.load_track("fra-4")  # FRA cross-level is already a height difference
    np.testing.assert_allclose(
        input_psd(fra, "cross_level", f, V), fra.temporal("cross_level", f, V)
    )


def test_comfort_variables_match_comfort_module(default_ds):
    import rideq.comfort as rc

    ds = default_ds
    f, p = ds.frequency.values, ds.psd.sel(direction="z").values
    np.testing.assert_allclose(
        ds.weighted_rms.sel(direction="z").values, rc.weighted_rms(f, p, "Wb", standard="EN 12299")
    )
    np.testing.assert_allclose(ds.wz.sel(direction="z").values, rc.sperling_wz(f, p, "vertical"))
    r = rc.n_mv(f, psd_z=p)
    np.testing.assert_allclose(ds.n_mv.values, r.value)
    assert np.all(ds.n_mv.values > ds.n_mv_stationary.values)  # P95 above the mean level
    assert ds.n_mv.attrs["missing_directions"] == "x,y"
    assert ds.weighted_rms.attrs["edition"] == "EN 12299:2009"
    assert ds.third_octave_rms.attrs["units"] == "m s-2"
    # band powers add up to the total over the covered range (Parseval over bands)
    covered = (f >= ds.band_exact.values[0] / 2 ** (1 / 6)) & (f <= 80.0)
    total = np.trapezoid(p[..., covered], f[covered], axis=-1)
    np.testing.assert_allclose(
        (ds.third_octave_rms.sel(direction="z") ** 2).sum("band"), total, rtol=0.02
    )


def test_undamped_modes_are_reported_not_silent():
    veh = rideq.load_vehicle("shinkansen100").with_changes(cp=0.0, cs=0.0)
    with pytest.warns(RuntimeWarning, match="undamped mode"):
        ds = rideq.sweep(veh, "german-low", speed_kmh=[200], frequency=np.linspace(0.1, 30, 300))
    assert ds.attrs["undamped_modes_hz"] != ""
    ok = rideq.sweep("shinkansen100", "german-low", speed_kmh=[200], frequency=[1.0, 2.0])
    assert ok.attrs["undamped_modes_hz"] == ""


def test_memory_guard_refuses_before_allocating(monkeypatch):
    """Issue 13: a grid that cannot fit is refused with its size and the options to change."""
    import rideq.speedsweep as sw

    f = rideq._validate.default_frequency(100.0, 1e-5)  # 10^7 lines: accepted as a grid
    assert f.size == 10_000_000
    with pytest.raises(InputError, match=r"GiB \(10000 speeds x 3 outputs x 10,000,000 lines\)"):
        rideq.sweep("shinkansen100", "german-low", speed_kmh=np.arange(1, 10001), frequency=f)
    # the limit is what the machine has: a small budget refuses a modest sweep, with --df named
    monkeypatch.setattr(sw, "memory_limit", lambda: 1e5)
    with pytest.raises(InputError, match="--df"):
        rideq.sweep("shinkansen100", "german-low", speed_kmh=[100, 200], frequency=f[:4000])


def test_memory_guard_on_the_command_line(capsys, tmp_path, monkeypatch):
    from rideq.cli import main

    monkeypatch.chdir(tmp_path)
    code = main(["sweep", "--fmax", "100", "--df", "1e-5", "--speeds", "1:10000:1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "GiB" in err[0] and "Traceback" not in err[0]
    assert list(tmp_path.iterdir()) == []  # nothing written
