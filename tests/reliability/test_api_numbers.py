"""Issue 14, "numbers the user gives are what they mean": every API misuse is an
InputError naming the argument — never a bare TypeError / ValueError, never a
silently different number (row 1.9 as row 1, True as 1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from reliability_helpers import ROOT, assert_user_error, run_main

import rideq
from rideq import _validate as V
from rideq.errors import InputError
from rideq.vehicles import load_vehicle

VEH = load_vehicle("shinkansen100")

MISUSE = {
    "rows=1.9": (lambda: VEH.with_passengers(rows=1.9), "row"),
    "rows=[8, 9.5]": (lambda: VEH.with_passengers(rows=[8, 9.5]), "row"),
    "rows=True": (lambda: VEH.with_passengers(rows=True), "row"),
    "mass='x'": (lambda: VEH.with_passengers(mass="x"), "mass"),
    "masses='x'": (lambda: VEH.with_passengers(positions=[1.0], masses="x"), "masses"),
    "masses too few": (
        lambda: VEH.with_passengers(positions=[1.0, 2.0, 3.0], masses=[70, 80]),
        "masses",
    ),  # fmt: skip
    "equipment mass='x'": (lambda: VEH.with_equipment(1.0, "x", 8.0, 0.1), "mass"),
    "equipment position='fast'": (lambda: VEH.with_equipment("fast", 100, 8.0, 0.1), "location"),
    "equipment lateral=50": (lambda: VEH.with_equipment(1.0, 100, 8.0, 0.1, lateral=50.0), "y ="),
    "equipment height=-40": (lambda: VEH.with_equipment(1.0, 100, 8.0, 0.1, height=-40.0), "z ="),
    "equipment name taken": (
        lambda: VEH.with_equipment(1.0, 100, 8.0, 0.1, name="carbody"),
        "name",
    ),  # fmt: skip
    "passenger y=50": (lambda: VEH.with_passengers(positions=[(1.0, 50.0)]), "outside"),
    "passenger x=99": (lambda: VEH.with_passengers(positions=[99.0]), "outside"),
    "model=3": (lambda: VEH.with_passengers(model=3), "passenger model"),
    "seat='soft'": (lambda: VEH.with_passengers(seat="soft"), "seat"),
    "seat stiffness='x'": (
        lambda: VEH.with_passengers(seat={"stiffness": "x", "damping": 1}),
        "seat stiffness",
    ),  # fmt: skip
    "seat k=": (lambda: VEH.with_passengers(seat={"k": 1}), "seat"),
    "frequency='x'": (lambda: VEH.with_passengers(frequency="x"), "frequency"),
    "alpha='x'": (lambda: VEH.with_passengers(alpha="x"), "alpha"),
    "with_changes mc='x'": (lambda: VEH.with_changes(mc="x"), "'mc'"),
    "with_changes mc=True": (lambda: VEH.with_changes(mc=True), "'mc'"),
    "with_changes mode_damping=[True]": (
        lambda: VEH.with_changes(mode_damping=[True]),
        "'mode_damping'",
    ),  # fmt: skip
    "assemble(True)": (lambda: VEH.assemble(True), "speed"),
    "assemble('fast')": (lambda: VEH.assemble("fast"), "speed"),
    "locations [True]": (lambda: VEH.resolve_locations([True]), "location"),
    "locations {'a': 'x'}": (lambda: VEH.resolve_locations({"a": "x"}), "location 'a'"),
    "locations twice": (lambda: VEH.resolve_locations([1.0, 1.0]), "both have the name"),
    "load_track(3)": (lambda: rideq.load_track(3), "track"),
}


@pytest.mark.parametrize("case", list(MISUSE), ids=list(MISUSE))
def test_api_misuse_is_an_input_error_naming_the_argument(case):
    call, word = MISUSE[case]
    with pytest.raises(InputError) as info:
        call()
    assert word in str(info.value)


def test_location_names_are_unique_at_the_printed_precision():
    names = list(VEH.resolve_locations([0.001, 0.004]))
    assert names == ["x=+0.001m", "x=+0.004m"]  # not one 'x=+0.00m' for both
    assert list(VEH.resolve_locations([1.0, -3.25])) == ["x=+1.00m", "x=-3.25m"]


def test_cli_locations_collide_no_more(work, capsys):
    code, out, err = run_main(
        ["sweep", "--speeds", "300", "--fmax", "5", "--locations", "0.001,0.004", "--out", ""],
        capsys,
    )
    assert code == 0, err
    # the table names each location once (one block per location when it is wide)
    assert "location x=+0.001m:" in out and "location x=+0.004m:" in out
    code, _, err = run_main(
        ["sweep", "--speeds", "300", "--fmax", "5", "--locations", "2,2.0", "--out", ""], capsys
    )
    assert_user_error(code, err, "locations", "both have the name")


def test_whole_rows_and_integral_floats():
    plan = VEH.seating
    assert plan.select(9) == plan.select(9.0) == plan.select(np.int64(9)) == [9]


@pytest.mark.parametrize(
    "value, ok",
    [(1, True), (2.5, True), (np.float32(3), True), (True, False), (np.bool_(True), False),
     ("1", False), (None, False), (float("nan"), False), (float("inf"), False)],
)  # fmt: skip
def test_shared_number_validator(value, ok):
    if ok:
        assert V.number(value, "x") == float(value)
    else:
        with pytest.raises(InputError, match="^x must be"):
            V.number(value, "x")


def test_shared_validator_bounds_and_integers():
    with pytest.raises(InputError, match="magnitude out of the supported range"):
        V.number(1e300, "k", magnitude=True)
    assert V.number(0.0, "c", kind="nonnegative", magnitude=True) == 0.0
    with pytest.raises(InputError, match="whole number"):
        V.integer(1.9, "row")
    assert V.integer(2.0, "row") == 2
    with pytest.raises(InputError, match="strictly increasing"):
        V.numbers([1, 1], "f", increasing=True)


# ------------------------------------------------------------------------------------------
# Issue 23, "Numbers and API": numbers at the API are numbers (not booleans, strings or
# complex), explicit grids and speed lists are bounded like the CLI's, stored attachments
# are checked when loaded, and messages name the user's files, never a temporary folder.
# Each case fails on the code before it (accepted, a bare ValueError, a traceback, or the
# work started before the refusal).
# ------------------------------------------------------------------------------------------
TRK = rideq.load_track("german-low")
FREQ = np.linspace(0.5, 4.0, 36)  # 0.1 Hz lines: the modes are resolved (no warning)


def _no_work(monkeypatch):
    """Make the sweep kernel fail loudly: a refusal must come before any work starts."""
    import rideq.speedsweep as sw

    def kernel(*args, **kw):
        raise AssertionError("the sweep started before the input was refused")

    monkeypatch.setattr(sw, "_run_speeds", kernel)


LIMITS = {
    "lambda_min=True": ((True, 50.0), "lambda_min must be a number"),
    "lambda_max=False": ((1.0, False), "lambda_max (> lambda_min) must be a number"),
    "lambda_min='2'": (("2", 50.0), "lambda_min must be a number"),
    "lambda_min complex": ((2.0 + 0j, 50.0), "lambda_min must be a number"),
    "lambda_max nan": ((1.0, float("nan")), "lambda_max (> lambda_min) must be finite"),
}


@pytest.mark.parametrize("case", list(LIMITS), ids=list(LIMITS))
def test_with_limits_takes_numbers_only(case):
    args, word = LIMITS[case]
    with pytest.raises(InputError) as info:
        TRK.with_limits(*args)
    assert word in str(info.value)
    assert TRK.with_limits(np.float64(2.0), np.int64(50)).wavelength_limits == (2.0, 50.0)


STUDY_VALUES = {
    "True among numbers": {"cs": [True, 2e4]},
    "True in a table": [{"cs": True}, {"cs": 2e4}],
    "numeric strings": {"cs": ["1e4", "2e4"]},
    "complex": {"cs": np.array([1e4 + 0j, 2e4 + 0j])},
}


@pytest.mark.parametrize("case", list(STUDY_VALUES), ids=list(STUDY_VALUES))
def test_parameter_study_values_are_numbers(case, monkeypatch):
    from rideq.analysis.study import parameter_study

    _no_work(monkeypatch)
    with pytest.raises(InputError, match="parameter 'cs' must be numbers"):
        parameter_study(VEH, TRK, STUDY_VALUES[case], [200.0], FREQ)


RECORD = np.random.default_rng(23).standard_normal(4000)  # 40 s at 100 Hz


@pytest.mark.parametrize(
    "kw, word",
    [({"segment_s": True}, "segment_s must be a number"),
     ({"segment_s": float("nan")}, "segment_s must be finite"),
     ({"segment_s": "8"}, "segment_s must be a number"),
     ({"segment_s": float("inf")}, "segment_s must be finite"),
     ({"segment_s": -1.0}, "segment_s must be > 0"),
     ({"fs": True}, "sample rate fs must be a number"),
     ({"fs": "100"}, "sample rate fs must be a number"),
     ({"overlap": True}, "overlap must be a number")],
)  # fmt: skip
def test_welch_segment_and_rate_are_numbers(kw, word):
    from rideq.simulate.spectral import welch

    args = {"fs": 100.0, "segment_s": 8.0} | kw
    with pytest.raises(InputError) as info:
        welch(RECORD, args.pop("fs"), **args)
    assert word in str(info.value)
    assert welch(RECORD, 100.0, 8.0).nperseg == 800  # 8 s x 100 Hz


def test_calibrate_segment_through_the_api_is_checked():
    """``load_measurement`` (the calibration's reader) hands segment_s to the one Welch
    estimator: NaN is refused naming it and the file (a ValueError before)."""
    from rideq.measure.measurement import load_measurement

    rec = ROOT / "data" / "measured" / "bushing_aalrt_120.csv"
    with pytest.raises(InputError) as info:
        load_measurement(rec, segment_s=float("nan"))
    assert "segment_s" in str(info.value) and str(rec) in str(info.value)


BAD_FREQUENCIES = {
    "numeric strings": ["1", "2", "3"],
    "True among numbers": [True, 2, 3],
    "complex array": np.array([1 + 0j, 2 + 0j, 3 + 0j]),
    "boolean array": np.array([True, True]),
    "objects": [1.0, None, 3.0],
}


@pytest.mark.parametrize("case", list(BAD_FREQUENCIES), ids=list(BAD_FREQUENCIES))
def test_sweep_frequencies_are_numbers(case, monkeypatch):
    _no_work(monkeypatch)
    with pytest.raises(InputError, match=r"^frequency must be numbers \[Hz\]"):
        rideq.sweep(VEH, TRK, [200.0], BAD_FREQUENCIES[case])


@pytest.mark.parametrize("case", list(BAD_FREQUENCIES), ids=list(BAD_FREQUENCIES))
def test_frequency_response_frequencies_are_numbers(case):
    from rideq.response import frequency_response

    lin = VEH.assemble(200 / 3.6)
    with pytest.raises(InputError, match=r"^frequency must be numbers \[Hz\]"):
        frequency_response(lin, BAD_FREQUENCIES[case])


def test_empty_locations_are_refused(monkeypatch):
    _no_work(monkeypatch)
    for empty in ([], (), {}):
        with pytest.raises(InputError, match="locations is empty"):
            rideq.sweep(VEH, TRK, [200.0], FREQ, locations=empty)


def test_speeds_as_a_dataarray_or_a_0d_array_are_their_values():
    """A DataArray (``ds.speed_kmh``) or a 0-d array is taken as its values: the same
    Dataset as the plain list, bit for bit."""
    import xarray as xr

    ref = rideq.sweep(VEH, TRK, [200.0, 300.0], FREQ)
    da = rideq.sweep(VEH, TRK, xr.DataArray([200.0, 300.0], dims="speed"), FREQ)
    np.testing.assert_array_equal(da.psd.values, ref.psd.values)
    one = rideq.sweep(VEH, TRK, np.array(300.0), FREQ)
    np.testing.assert_array_equal(one.psd.values, ref.psd.values[1:])
    assert V.speeds(ref.speed_kmh).tolist() == [200.0, 300.0]


def test_an_explicit_grid_is_bounded_like_the_cli_grid(monkeypatch):
    """3e7 lines (a zero-memory broadcast view) are refused before the work starts, the
    limit in the message; exactly MAX_LINES is the CLI's largest grid (fmax/df lines)."""
    import time

    from rideq.analysis.study import parameter_study
    from rideq.response import frequency_response

    assert V.default_frequency(100.0, 1e-5).size == V.MAX_LINES == 10_000_000
    _no_work(monkeypatch)
    huge = np.broadcast_to(np.float64(1.0), (30_000_000,))
    lin = VEH.assemble(200 / 3.6)
    for call in (
        lambda: rideq.sweep(VEH, TRK, [200.0], huge),
        lambda: frequency_response(lin, huge),
        lambda: parameter_study(VEH, TRK, {"cs": [2e4, 3e4]}, [200.0], huge),
    ):
        t0 = time.perf_counter()
        with pytest.raises(InputError) as info:
            call()
        assert "30,000,000" in str(info.value) and "10,000,000" in str(info.value)
        assert time.perf_counter() - t0 < 5.0


def test_an_explicit_speed_list_is_bounded_like_the_cli(monkeypatch):
    """10 001 speeds are refused before the work starts (the CLI's limit, 10 000)."""
    from rideq.analysis.study import parameter_study

    _no_work(monkeypatch)
    many = np.arange(1.0, 10_002.0)
    with pytest.raises(InputError, match="10,001 speeds; at most 10,000"):
        rideq.sweep(VEH, TRK, many, FREQ)
    with pytest.raises(InputError, match="at most 10,000"):
        parameter_study(VEH, TRK, {"cs": [2e4, 3e4]}, many, FREQ)
    assert V.speeds(many[:-1]).size == V.MAX_SPEEDS == 10_000  # the limit itself is accepted


def _stored_vehicle():
    v = VEH.with_equipment(1.5, 900.0, 9.0, 0.08, name="converter")
    return v.with_passengers("middle", seat={"stiffness": 8e4, "damping": 400, "mass": 5})


def _edit(doc, what, key, value):
    """Attachment ``what`` (0: the equipment, 1: the passengers) with ``key`` set,
    ``value`` None deleting it; ``"place"``/``"seat"`` edit a place or the seat."""
    att = doc["attachments"][what]
    if key.startswith("place"):
        att["places"][0][int(key[-1])] = value
    elif key.startswith("seat."):
        att["seat"][key[5:]] = value
    elif value is None:
        del att[key]
    else:
        att[key] = value


ATTACHMENTS = {
    "mass True": (0, "mass", True, "attachment 1 (SuspendedMass 'converter'): mass"),
    "mass text": (0, "mass", "900", "attachment 1 (SuspendedMass 'converter'): mass"),
    "mass 1e300": (0, "mass", 1e300, "attachment 1 (SuspendedMass 'converter'): mass"),
    "frequency nan": (0, "frequency", float("nan"), "'converter'): frequency"),
    "x outside": (0, "x", 1e6, "'converter'): point at x = 1000000.0 m"),
    "y nan": (0, "y", float("nan"), "'converter'): y"),
    "name of a body": (0, "name", "carbody", "'carbody'): duplicate body name 'carbody'"),
    "name empty": (0, "name", "", "name must be a non-empty string"),
    "mass missing": (0, "mass", None, "missing field 'mass'"),
    "unknown field": (0, "colour", "red", "unknown field 'colour'"),
    "place x text": (1, "place1", "x", "attachment 2 (Passengers 'passengers'), place 1: x"),
    "place mass 0": (1, "place4", 0.0, "place 1: mass must be > 0"),
    "seat stiffness True": (1, "seat.stiffness", True, "seat (Seat): stiffness"),
    "model a number": (1, "model", 5, "'passengers'): model"),
}


@pytest.mark.parametrize("case", list(ATTACHMENTS), ids=list(ATTACHMENTS))
def test_stored_attachments_are_checked_when_loaded(case):
    import copy

    from rideq.vehicles import Vehicle

    doc = _stored_vehicle().to_dict()
    Vehicle.from_dict(copy.deepcopy(doc))  # the unedited definition loads
    what, key, value, words = ATTACHMENTS[case]
    _edit(doc, what, key, value)
    with pytest.raises(InputError) as info:
        Vehicle.from_dict(doc)
    assert words in str(info.value), str(info.value)


@pytest.mark.parametrize(
    "extra, words",
    [({"type": "SuspendedMass", "name": "converter", "x": 0.0, "mass": 10.0, "frequency": 9.0,
       "damping": 0.1}, "attachment 3 (SuspendedMass 'converter'): duplicate body name"),
     ({"type": "ExtraMode", "frequency": 12.0, "damping": 0.02, "shape": "sideways",
       "length": 20.0}, "attachment 3 (ExtraMode): shape"),
     ({"type": "ModeUpdate", "mode": "no_such_mode", "frequency": 9.0},
      "attachment 3 (ModeUpdate 'mode_update'): carbody has no mode 'no_such_mode'"),
     ({"type": "ScaleElements", "role": "no_such_role"}, "attachment 3 (ScaleElements"),
     ({"type": "TrackStiffness", "stiffness": 0.0}, "attachment 3 (TrackStiffness): stiffness"),
     ({"type": "Seat", "stiffness": 1e4, "damping": 1.0}, "attachment 3 (Seat None): not an"),
     ({"type": "Nope"}, "attachment 3: 'Nope' is not a known attachment type")],
)  # fmt: skip
def test_added_stored_attachments_are_checked_when_loaded(extra, words):
    """Attachments that loaded and failed at assembly (a body's name, an unknown mode or
    role, a zero track stiffness), or were taken as something else (shape 'sideways' as
    antisymmetric), are refused at load time naming the attachment and the field."""
    from rideq.vehicles import Vehicle

    doc = _stored_vehicle().to_dict()
    doc["attachments"].append(extra)
    with pytest.raises(InputError) as info:
        Vehicle.from_dict(doc)
    assert words in str(info.value), str(info.value)


@pytest.mark.parametrize(
    "name, words",
    [("carbody", "[[equipment]] #1 (SuspendedMass 'carbody'): duplicate body name"),
     ("eq", "[[equipment]] #2 (SuspendedMass 'eq'): duplicate body name 'eq', taken by "
      "attachment 1")],
)  # fmt: skip
def test_vehicle_file_equipment_names_are_checked_when_loaded(tmp_path, name, words):
    from rideq.vehicles import load_vehicle

    one = (f'\n[[equipment]]\nname = "{name}"\nposition = 1.0\nmass = 500.0\n'
           'frequency = 9.0\ndamping = 0.1\n')  # fmt: skip
    path = tmp_path / "veh.toml"
    path.write_text(VEH.path.read_text() + one * (1 if name == "carbody" else 2))
    with pytest.raises(InputError) as info:
        load_vehicle(path)  # not at assembly: at load
    assert str(path) in str(info.value) and words in str(info.value)


def test_stored_track_errors_name_the_users_files_not_a_temporary_folder():
    """A stored track is rebuilt in a temporary folder; its errors name the user's files
    (the table beside the track file), and a stored name that cannot be written there is
    an InputError naming that name, not an OSError naming the temporary path."""
    from rideq.track.loader import track_definition, track_from_definition

    doc = track_definition(rideq.load_track("german-low-tabulated"))
    (table,) = doc["tables"]
    bad = dict(doc, tables={table: doc["tables"][table].replace("\n", "\nx,y\n", 1)})
    with pytest.raises(InputError) as info:
        track_from_definition(bad)
    msg = str(info.value)
    assert "rideq-track-" not in msg
    assert str(Path(doc["origin"]).parent / table) + ", line 2" in msg
    for tampered in (dict(doc, file=""), dict(doc, file="a" * 300 + ".toml")):
        with pytest.raises(InputError) as info:
            track_from_definition(tampered)
        assert "rideq-track-" not in str(info.value) and "file name" in str(info.value)


def test_study_store_errors_name_the_store_not_its_temporary(tmp_path):
    """A study streams into a hidden temporary beside the store: a store name the system
    accepts (240 characters) must not fail on the temporary's longer name, and a write
    that fails names the store the user gave."""
    from rideq.analysis.study import open_study, parameter_study

    grid = np.linspace(0.5, 4.0, 8)
    ok = tmp_path / ("a" * 240 + ".nc")
    parameter_study(VEH, TRK, {"cs": [2e4, 3e4]}, [200.0], grid, store=ok).close()
    assert open_study(ok).sizes["cs"] == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == [ok.name]  # no temporary left
    bad = tmp_path / ("c" * 260 + ".nc")  # too long for the system itself
    with pytest.raises(OSError) as info:
        parameter_study(VEH, TRK, {"cs": [2e4, 3e4]}, [200.0], grid, store=bad)
    assert ".partial-" not in str(info.value) and info.value.filename == str(bad)


def test_only_grids_to_compute_on_are_bounded(monkeypatch):
    """The line limit is for grids rideq computes responses on (sweep, studies, FRFs);
    a PSD the user holds, e.g. the periodogram of a long record, is not bounded: with
    the limit lowered to 100 lines, a 101-line sweep grid is refused and the same grid
    with a PSD is a weighted r.m.s. (the trapezoid of a flat PSD × |W|², independent)."""
    from scipy.integrate import trapezoid

    from rideq import comfort as rc

    monkeypatch.setattr(V, "MAX_LINES", 100)
    f = np.linspace(0.5, 20.0, 101)
    _no_work(monkeypatch)
    with pytest.raises(InputError, match="101 frequency lines; at most 100"):
        rideq.sweep(VEH, TRK, [200.0], f)
    w = float(rc.weighted_rms(f, np.ones_like(f), "Wd", rule="trapezoid"))
    ref = np.sqrt(trapezoid(np.abs(rc.weighting(f, "Wd")) ** 2, f))
    assert w == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), 0.0, -1.0, True, "8"])
def test_load_measurement_segment_is_checked_before_the_speed_pieces(tmp_path, bad):
    """A record with a speed column used to raise ValueError from int(round(nan·fs))."""
    from rideq.measure.measurement import load_measurement

    t = np.arange(0, 60, 0.01)
    rng = np.random.default_rng(0)
    csv = tmp_path / "run.csv"
    rows = "\n".join(
        f"{x:.2f},{a:.6f},200" for x, a in zip(t, rng.standard_normal(t.size), strict=True)
    )
    csv.write_text("time_s,az_m_s2,speed_kmh\n" + rows + "\n")
    (tmp_path / "run.toml").write_text(
        'vehicle = "shinkansen100"\ntrack = "german-low"\nposition_m = 0.0\n'
    )
    with pytest.raises(InputError, match="segment_s"):
        load_measurement(csv, segment_s=bad)
