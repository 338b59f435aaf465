"""Parameter studies: grids and variant tables against separate sweeps, streaming, Dask."""

import gc
import pickle
import sys
import warnings
import weakref

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import rideq
from rideq.analysis import study
from rideq.analysis.study import VARIANT_DIM, open_study, parameter_study
from rideq.errors import InputError

# A coarse grid keeps each sweep at a few milliseconds; the machinery does not depend on it.
FREQ = np.arange(0.2, 30.0, 0.2)  # Hz
SPEEDS = [200.0, 300.0]  # km/h
CP = [40e3, 78.4e3]  # N s/m, primary damping per axle
CS = [20e3, 45.1e3]  # N s/m, secondary damping per bogie


@pytest.fixture(scope="module")
def veh():
    return rideq.load_vehicle("shinkansen100")


@pytest.fixture(scope="module")
def trk():
    return rideq.load_track("german-low")


@pytest.fixture(scope="module")
def grid(veh, trk):
    return parameter_study(veh, trk, {"cp": CP, "cs": CS}, SPEEDS, FREQ, keep_psd=True)


def _table(n, seed=3):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"cs": rng.uniform(15e3, 90e3, n), "kp": rng.uniform(1e6, 3e6, n)})


def _no_history(ds):
    ds = ds.copy()
    ds.attrs.pop("history")
    return ds


def _count_sweeps(monkeypatch):
    calls = []
    real = study.sweep

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(study, "sweep", counting)
    return calls


# ------------------------------------------------------------------------------ grid layout
def test_grid_equals_four_separate_sweeps(grid, veh, trk):
    ref0 = rideq.sweep(veh, trk, SPEEDS, FREQ)
    assert dict(grid.sizes) == {"cp": 2, "cs": 2, **ref0.sizes}
    assert (grid.sizes["speed"], grid.sizes["location"], grid.sizes["frequency"]) == (2, 3, 149)
    assert grid.rms.dims == ("cp", "cs", "speed", "location", "direction")
    assert grid.stable.dims == ("cp", "cs", "speed")
    assert grid.psd.dims == ("cp", "cs", "speed", "location", "direction", "frequency")
    np.testing.assert_array_equal(grid.cp, CP)
    np.testing.assert_array_equal(grid.cs, CS)
    for cp in CP:
        for cs in CS:
            ref = rideq.sweep(veh.with_changes(cp=cp, cs=cs), trk, SPEEDS, FREQ)
            got = grid.sel(cp=cp, cs=cs, drop=True)
            for name in ref.data_vars:
                # identical: values bit for bit, dims, coordinates and attributes
                xr.testing.assert_identical(got[name], ref[name])
    # the four variants really differ (secondary damping changes the carbody response)
    assert np.all(grid.rms.std(["cp", "cs"]) > 0)


def test_grid_metadata(grid, veh, trk):
    ref = rideq.sweep(veh, trk, SPEEDS, FREQ)
    assert grid.cp.attrs == {"units": "N s/m", "long_name": "primary vertical damping per axle"}
    assert grid.cs.attrs["units"] == "N s/m"
    assert grid.rms.attrs == ref.rms.attrs and grid.rms.attrs["units"] == "m s-2"
    assert grid.psd.attrs["psd_convention"] == "one-sided"
    assert grid.speed.attrs["units"] == "m s-1"
    np.testing.assert_array_equal(grid.speed_kmh, ref.speed_kmh)
    np.testing.assert_array_equal(grid.frequency, FREQ)
    a = grid.attrs
    assert a["study_layout"] == "grid"
    assert a["study_parameters"] == "cp cs"
    np.testing.assert_array_equal(a["study_grid_shape"], [2, 2])
    assert a["study_variants"] == 4
    for key in ("vehicle", "track", "irregularities", "conventions", "rideq_version"):
        assert a[key] == ref.attrs[key]
    assert "parameter_study" in a["history"]
    with_table = parameter_study(veh, trk, _table(1), [300.0], FREQ)
    assert with_table.attrs["study_layout"] == "variants"
    assert "study_grid_shape" not in with_table.attrs
    assert VARIANT_DIM not in grid.dims


def test_scalars_only_by_default_and_variable_selection(veh, trk):
    ref = rideq.sweep(veh, trk, SPEEDS, FREQ)
    scalar = {k for k, v in ref.data_vars.items() if "frequency" not in v.dims}
    ds = parameter_study(veh, trk, {"cs": CS}, SPEEDS, FREQ)
    assert set(ds.data_vars) == scalar  # every frequency-free sweep variable is carried
    assert "frequency" in ds.coords  # the grid the r.m.s. integrates over
    only = parameter_study(veh, trk, {"cs": CS}, SPEEDS, FREQ, variables=["rms"])
    assert set(only.data_vars) == {"rms"}
    xr.testing.assert_identical(only.rms, ds.rms)
    with pytest.raises(InputError, match=r"unknown sweep variable.*'wz_typo'.*'rms'"):
        parameter_study(veh, trk, {"cs": CS}, SPEEDS, FREQ, variables=["wz_typo"])


def test_list_valued_parameter_takes_one_number(veh, trk):
    ds = parameter_study(veh, trk, {"mode_frequencies": [8.0, 9.84]}, [300], FREQ)
    assert ds.mode_frequencies.attrs["units"] == "Hz"
    ref = rideq.sweep(veh.with_changes(mode_frequencies=[8.0]), trk, [300], FREQ)
    xr.testing.assert_identical(ds.rms.sel(mode_frequencies=8.0, drop=True), ref.rms)


def test_output_points_that_move_with_the_parameters(veh, trk, tmp_path):
    # the bogie-pivot points 'front'/'rear' sit at x = ±lb: their coordinates follow lb
    ds = parameter_study(veh, trk, {"lb": [8.0, 8.75], "cs": CS}, [300.0], FREQ)
    assert ds.location_x.dims == ("lb", "cs", "location")
    np.testing.assert_array_equal(ds.location_x.sel(cs=CS[0]), [[8.0, 0, -8.0], [8.75, 0, -8.75]])
    assert ds.location_x.attrs["units"] == "m"
    ref = rideq.sweep(veh.with_changes(lb=8.0, cs=CS[1]), trk, [300.0], FREQ)
    xr.testing.assert_identical(ds.wz.sel(lb=8.0, cs=CS[1], drop=True), ref.wz)
    streamed = parameter_study(
        veh,
        trk,
        {"lb": [8.0, 8.75], "cs": CS},
        [300.0],
        FREQ,
        store=tmp_path / "lb.nc",
        chunk_size=1,
    )
    xr.testing.assert_identical(_no_history(streamed.load()), _no_history(ds))
    # a study that leaves the geometry alone keeps one shared set of positions
    assert parameter_study(veh, trk, {"cs": CS}, [300.0], FREQ).location_x.dims == ("location",)


# ------------------------------------------------------------------------------ variant table
def test_variant_table_dataframe_and_dicts(veh, trk):
    df = _table(5)
    ds = parameter_study(veh, trk, df, SPEEDS, FREQ, chunk_size=2)
    assert ds.rms.dims == (VARIANT_DIM, "speed", "location", "direction")
    np.testing.assert_array_equal(ds[VARIANT_DIM], np.arange(5))
    np.testing.assert_array_equal(ds.cs, df.cs)
    np.testing.assert_array_equal(ds.kp, df.kp)
    assert ds.cs.dims == (VARIANT_DIM,) and ds.kp.attrs["units"] == "N/m"
    assert ds.attrs["study_layout"] == "variants"
    for i in (0, 3, 4):
        ref = rideq.sweep(veh.with_changes(**df.iloc[i].to_dict()), trk, SPEEDS, FREQ)
        got = ds.isel({VARIANT_DIM: i}, drop=True)  # drops the scalar coordinates too
        xr.testing.assert_identical(got.rms, ref.rms)
        xr.testing.assert_identical(got.stable, ref.stable)
    rows = parameter_study(veh, trk, df.to_dict("records"), SPEEDS, FREQ, chunk_size=3)
    xr.testing.assert_identical(_no_history(rows), _no_history(ds))


def test_progress_and_chunking(veh, trk):
    seen = []
    parameter_study(
        veh, trk, _table(5), SPEEDS, FREQ, chunk_size=2, progress=lambda *a: seen.append(a)
    )
    assert seen == [(2, 5), (4, 5), (5, 5)]


def test_unstable_variants_are_summarised_in_one_warning(veh, trk, monkeypatch):
    real = study.sweep

    def hunting_above_250(vehicle, *args, **kwargs):
        ds = real(vehicle, *args, **kwargs)
        if vehicle.params["cs"] < 30e3:  # pretend soft secondary dampers hunt at 300 km/h
            ds["stable"] = ds.stable & (ds.speed_kmh < 250)
            warnings.warn(
                f"{vehicle.name}: linearly unstable (hunting) at 300 km/h",
                RuntimeWarning,
                stacklevel=2,
            )
        return ds

    monkeypatch.setattr(study, "sweep", hunting_above_250)
    with pytest.warns(RuntimeWarning) as record:
        ds = parameter_study(veh, trk, {"cs": [20e3, 25e3, 45e3]}, SPEEDS, FREQ, chunk_size=1)
    messages = [str(w.message) for w in record]
    assert messages == [
        "shinkansen100: 2 of 3 variants are linearly unstable (hunting) at some of the speeds; "
        "those speeds are NaN with stable=False"
    ]
    np.testing.assert_array_equal(ds.stable, [[True, False], [True, False], [True, True]])


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("parameters", "message"),
    [
        ({"cq": [1.0, 2.0]}, r"unknown parameter 'cq'.*parameters: \[.*'cp'.*'cs'"),
        ({"cp": [1e4], "bogus": [1.0], "zz": [2.0]}, r"unknown parameters 'bogus', 'zz'"),
        ({"cp": []}, r"parameter 'cp': empty list"),
        ({}, r"no parameters"),
        ({"cs": [1e4, np.nan]}, r"parameter 'cs': non-finite value nan at position 1"),
        ({"cs": [np.inf]}, r"non-finite value inf"),
        ({"cs": [1e4, 1e4]}, r"repeated grid values"),
        ({"cs": [[1e4, 2e4]]}, r"flat list of numbers"),
        ({"cs": ["soft"]}, r"must be numbers"),
        ({"cs": [True]}, r"must be numbers"),
        ({"cs": [2e4, -5.0]}, r"variant 1 \(cs=-5.0\): parameter 'cs'.*>= 0"),
        ({"lw": [1.0, 9.0]}, r"variant 1 \(lw=9.0\).*lw .*smaller than lb"),
        (pd.DataFrame({"cs": []}), r"empty table of variants"),
        (pd.DataFrame({"cs": [1e4, np.nan]}), r"non-finite value nan at position 1"),
        ([{"cs": 1e4}, {"cp": 2e4}], r"every variant must set the same parameters"),
        ([{"cs": 1e4}, 5.0], r"one dict of parameter values per variant"),
        ([], r"no parameters"),
        ("cs", r"parameters must be a dict"),
    ],
)
def test_bad_parameters_fail_before_any_sweep(veh, trk, monkeypatch, parameters, message):
    calls = _count_sweeps(monkeypatch)

    class Unusable:
        """A client that must never be touched: validation comes first."""

        def __getattr__(self, name):
            raise AssertionError(f"client used before validation ({name})")

    with pytest.raises(InputError, match=message):
        parameter_study(veh, trk, parameters, SPEEDS, FREQ, client=Unusable())
    assert calls == []


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"speed_kmh": []}, r"speeds must be a non-empty list"),
        ({"speed_kmh": [200, -1]}, r"speeds must be"),
        ({"store": "study.csv"}, r"ending in .nc .*\.zarr"),
        ({"store": "no/such/dir/study.nc"}, r"does not exist"),
        ({"chunk_size": 0}, r"chunk_size must be a whole number"),
        ({"chunk_size": 2.5}, r"chunk_size must be a whole number"),
    ],
)
def test_bad_options(veh, trk, monkeypatch, tmp_path, kwargs, message):
    monkeypatch.chdir(tmp_path)
    calls = _count_sweeps(monkeypatch)
    kwargs = {"speed_kmh": SPEEDS, **kwargs}
    with pytest.raises(InputError, match=message):
        parameter_study(veh, trk, {"cs": CS}, frequency=FREQ, **kwargs)
    assert calls == []
    assert list(tmp_path.iterdir()) == []


def test_locations_are_checked_on_every_variant(veh, trk, monkeypatch):
    calls = _count_sweeps(monkeypatch)
    # x = 12 m is on the 24.5 m carbody but not on a 20 m one
    with pytest.raises(InputError, match=r"variant 1 \(L=20.0\).*outside the carbody"):
        parameter_study(veh, trk, {"L": [24.5, 20.0]}, SPEEDS, FREQ, locations=[12.0])
    assert calls == []


def test_sweep_input_errors_surface_from_the_probe(veh, trk, monkeypatch):
    calls = _count_sweeps(monkeypatch)
    with pytest.raises(InputError, match="strictly increasing"):
        parameter_study(veh, trk, {"cs": CS}, SPEEDS, [1.0, 0.5])
    assert calls == []  # the grid is checked before any sweep, the probe's too (issue 23)
    with pytest.raises(InputError, match=r"variant 0 \(cs=20000.0\): unknown location 'roof'"):
        parameter_study(veh, trk, {"cs": CS}, SPEEDS, FREQ, locations=["roof"])
    assert calls == []  # locations are checked on every variant, before the probe


# ------------------------------------------------------------------------------ streaming
@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_streamed_store_equals_in_memory_result(grid, veh, trk, tmp_path, suffix):
    if suffix == ".zarr":
        pytest.importorskip("zarr")
    path = tmp_path / f"study{suffix}"
    ds = parameter_study(
        veh, trk, {"cp": CP, "cs": CS}, SPEEDS, FREQ, keep_psd=True, store=path, chunk_size=3
    )
    assert not ds.psd.variable._in_memory  # read lazily from the store
    xr.testing.assert_identical(_no_history(ds.load()), _no_history(grid))
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no partial store left over
    reopened = open_study(path)
    assert reopened.rms.dims == grid.rms.dims
    # on disk the study is a table of variants that open_study turns back into the grid
    engine = "zarr" if suffix == ".zarr" else "netcdf4"
    extra = {"consolidated": False} if suffix == ".zarr" else {}
    with xr.open_dataset(path, engine=engine, **extra) as raw:
        assert raw.rms.dims == (VARIANT_DIM, "speed", "location", "direction")
        assert raw.sizes[VARIANT_DIM] == 4


def test_streaming_holds_one_chunk_at_a_time(veh, trk, tmp_path, monkeypatch):
    """Structural memory bound: when a chunk is computed, every earlier one is gone."""
    alive: list[weakref.ref] = []
    sizes: list[int] = []
    real = study._run_chunk

    def watched(plan, start, rows):
        gc.collect()
        assert all(ref() is None for ref in alive), "an earlier chunk is still referenced"
        chunk = real(plan, start, rows)
        alive.append(weakref.ref(chunk["psd"].data))
        sizes.append(chunk.sizes[VARIANT_DIM])
        return chunk

    monkeypatch.setattr(study, "_run_chunk", watched)
    df = _table(7)
    path = tmp_path / "big.nc"
    ds = parameter_study(veh, trk, df, SPEEDS, FREQ, keep_psd=True, store=path, chunk_size=2)
    assert sizes == [2, 2, 2, 1]
    gc.collect()
    assert all(ref() is None for ref in alive)  # nothing of the PSD chunks kept in memory
    assert not ds.psd.variable._in_memory
    assert ds.sizes[VARIANT_DIM] == 7
    monkeypatch.setattr(study, "_run_chunk", real)
    mem = parameter_study(veh, trk, df, SPEEDS, FREQ, keep_psd=True, chunk_size=5)
    xr.testing.assert_identical(_no_history(ds.load()), _no_history(mem))


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_failure_leaves_no_partial_store(veh, trk, tmp_path, monkeypatch, suffix):
    if suffix == ".zarr":
        pytest.importorskip("zarr")
    path = tmp_path / f"study{suffix}"
    if suffix == ".nc":
        path.write_text("previous result")
    real = study.sweep
    calls = []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 5:  # the probe, then four variants: two chunks are already written
            raise RuntimeError("solver exploded")
        return real(*args, **kwargs)

    monkeypatch.setattr(study, "sweep", failing)
    with pytest.raises(RuntimeError, match="solver exploded"):
        parameter_study(veh, trk, _table(6), SPEEDS, FREQ, store=path, chunk_size=2)
    names = sorted(p.name for p in tmp_path.iterdir())
    if suffix == ".nc":
        assert names == ["study.nc"] and path.read_text() == "previous result"
    else:
        assert names == []


def test_works_without_dask(veh, trk, tmp_path, monkeypatch, grid):
    for mod in ("dask", "dask.array", "dask.distributed", "distributed"):
        monkeypatch.setitem(sys.modules, mod, None)  # import dask → ImportError
    ds = parameter_study(veh, trk, {"cp": CP, "cs": CS}, SPEEDS, FREQ, keep_psd=True)
    xr.testing.assert_identical(_no_history(ds), _no_history(grid))
    streamed = parameter_study(
        veh, trk, {"cp": CP, "cs": CS}, SPEEDS, FREQ, keep_psd=True, store=tmp_path / "s.nc"
    )
    xr.testing.assert_identical(_no_history(streamed.load()), _no_history(grid))
    with pytest.raises(ImportError, match=r"rideq\[dask\]"):
        parameter_study(veh, trk, {"cs": CS}, SPEEDS, FREQ, client="local")


def test_plan_pickles_with_its_track(veh, trk):
    plan = study._Plan(veh, trk, np.array(SPEEDS), FREQ, None, ("rms",), ("cs",))
    back = pickle.loads(pickle.dumps(plan))
    np.testing.assert_array_equal(
        back.track.temporal("vertical", FREQ, 80.0), trk.temporal("vertical", FREQ, 80.0)
    )
    a = study._run_chunk(plan, 0, [{"cs": 3e4}])
    b = study._run_chunk(back, 0, [{"cs": 3e4}])
    xr.testing.assert_identical(a, b)


# ------------------------------------------------------------------------------ dask.distributed
@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_local_cluster_matches_in_process(client, veh, trk, grid, tmp_path):
    assert len(client.nthreads()) == 2
    df = _table(6)
    local = parameter_study(veh, trk, df, SPEEDS, FREQ, chunk_size=2)
    seen = []
    remote = parameter_study(
        veh, trk, df, SPEEDS, FREQ, client=client, chunk_size=2, progress=lambda *a: seen.append(a)
    )
    xr.testing.assert_identical(_no_history(remote), _no_history(local))  # bit for bit
    assert seen[-1] == (6, 6) and len(seen) == 3
    on_grid = parameter_study(
        veh, trk, {"cp": CP, "cs": CS}, SPEEDS, FREQ, keep_psd=True, client=client, chunk_size=1
    )
    xr.testing.assert_identical(_no_history(on_grid), _no_history(grid))
    # streaming from the cluster: chunks may finish in any order, the file is in order
    streamed = parameter_study(
        veh, trk, df, SPEEDS, FREQ, client=client, chunk_size=1, store=tmp_path / "c.nc"
    )
    xr.testing.assert_identical(_no_history(streamed.load()), _no_history(local))
    assert [p.name for p in tmp_path.iterdir()] == ["c.nc"]
    # a scheduler address works like a Client (connects, runs, disconnects)
    by_address = parameter_study(veh, trk, df, SPEEDS, FREQ, client=client.scheduler.address)
    xr.testing.assert_identical(_no_history(by_address), _no_history(local))


def test_variant_the_family_rejects_fails_before_any_work(client, veh, trk, tmp_path):
    # n_modes = 3 with one mode frequency given: the family check rejects it in
    # with_changes, so the study fails before any chunk is computed or written
    df = pd.DataFrame({"n_modes": [1, 1, 1, 3, 1]})
    path = tmp_path / "c.nc"
    with pytest.raises(ValueError, match="n_modes = 3") as info:
        parameter_study(veh, trk, df, SPEEDS, FREQ, client=client, chunk_size=1, store=path)
    text = str(info.value) + " ".join(getattr(info.value, "__notes__", []))
    assert "variant 3 (n_modes=3)" in text
    assert list(tmp_path.iterdir()) == []


def test_client_local_string_starts_and_stops_a_cluster(veh, trk):
    pytest.importorskip("dask.distributed")
    df = _table(2)
    remote = parameter_study(veh, trk, df, [300.0], FREQ, client="local")
    local = parameter_study(veh, trk, df, [300.0], FREQ)
    xr.testing.assert_identical(_no_history(remote), _no_history(local))
