"""Time-series CSV + TOML sidecar reader (docs/design.md §5): validation with file/line/field."""

import numpy as np
import pytest

from rideq.errors import InputError
from rideq.measure import MeasurementMeta, read_csv_columns, read_sidecar, read_time_series


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def _series_csv(tmp_path, n=6, fs=100.0, cols=("az_m_s2", "ay_m_s2", "ax_m_s2"), name="run"):
    t = np.arange(n) / fs
    lines = [",".join(("time_s",) + cols)]
    for i, ti in enumerate(t):
        vals = [f"{ti:.6f}"] + [f"{0.1 * (i + j):.4f}" for j in range(len(cols))]
        lines.append(",".join(vals))
    return _write(tmp_path / f"{name}.csv", "\n".join(lines) + "\n")


def test_reads_three_channels_and_sample_rate(tmp_path):
    ts = read_time_series(_series_csv(tmp_path))
    assert ts.sample_rate == pytest.approx(100.0)
    assert set(ts.channels) == {"z", "y", "x"}
    np.testing.assert_allclose(ts.az, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_allclose(ts.ay, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert ts.duration == pytest.approx(0.06)
    assert ts.meta == MeasurementMeta()


def test_vertical_only_and_sidecar_found_by_stem(tmp_path):
    csv = _series_csv(tmp_path, cols=("az_m_s2",))
    _write(
        tmp_path / "run.toml",
        'vehicle = "shinkansen100"\nspeed_kmh = 300\n'
        'position_m = -8.75\ndirection = "z"\nnotes = "synthetic"\n',
    )
    ts = read_time_series(csv)
    assert ts.ay is None and ts.ax is None
    assert ts.meta.vehicle == "shinkansen100" and ts.meta.speed_kmh == 300.0
    assert ts.meta.position_m == -8.75 and ts.meta.path == tmp_path / "run.toml"
    assert ts.meta.as_attrs()["direction"] == "z"


def test_no_time_column_uses_sample_rate_from_sidecar(tmp_path):
    csv = _write(tmp_path / "m.csv", "az_m_s2,ay_m_s2\n0.1,0.2\n0.3,0.4\n0.5,0.6\n")
    side = _write(tmp_path / "other.toml", "sample_rate_hz = 50.0\n")
    ts = read_time_series(csv, side)
    assert ts.sample_rate == 50.0
    np.testing.assert_allclose(ts.time, [0.0, 0.02, 0.04])
    with pytest.raises(InputError, match="sample_rate_hz"):
        read_time_series(csv)


def test_bom_blank_lines_and_rounded_timestamps(tmp_path):
    fs = 1024.0
    rows = "\n".join(f"{i / fs:.6f},{i}" for i in range(50))
    csv = _write(tmp_path / "b.csv", "\ufefftime_s,az_m_s2\n" + rows + "\n\n")
    ts = read_time_series(csv)
    assert ts.sample_rate == pytest.approx(fs, rel=1e-5) and ts.az.size == 50


@pytest.mark.parametrize(
    "text,match",
    [
        ("time,az\n0,1\n", r"line 1: header 'time,az' is not an accepted form"),
        ("time_s,az_m_s2,az_m_s2\n0,1,1\n", "not an accepted form"),
        ("time_s,az_m_s2\n0,1\n0.01,abc\n", r"line 3, field az_m_s2: 'abc' is not a number"),
        ("time_s,az_m_s2\n0,1\n0.01,nan\n", r"line 3, field az_m_s2: value 'nan' is not finite"),
        ("time_s,az_m_s2\n0,1\n0.01,inf\n", "not finite"),
        ("time_s,az_m_s2\n0,1\n0.01\n", r"line 3: expected 2 values"),
        ("time_s,az_m_s2\n0,1\n0.01,1\n0.01,1\n", r"line 4, field time_s: time 0.01 s does not"),
        ("time_s,az_m_s2\n0,1\n0.02,1\n0.01,1\n", r"line 4, field time_s"),
        (
            "time_s,az_m_s2\n0,1\n0.01,1\n0.02,1\n0.05,1\n0.06,1\n",
            r"line 5, field time_s: "
            "non-uniform",
        ),
        ("time_s,az_m_s2\n0,1\n", "at least two samples"),
        ("time_s,az_m_s2\n", "no data rows"),
        ("", "empty file"),
        ("time_s,az_m_s2\n0,1\n#comment\n0.02,1\n", r"line 3: expected 2 values"),
        ("time_s,az_m_s2\n0,1\n#c,1\n0.02,1\n", r"line 3, field time_s: '#c'"),
    ],
)
def test_bad_csv_names_file_line_and_field(tmp_path, text, match):
    csv = _write(tmp_path / "bad.csv", text)
    with pytest.raises(InputError, match=match) as exc:
        read_time_series(csv)
    assert "bad.csv" in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_time_series(tmp_path / "nope.csv")


@pytest.mark.parametrize(
    "text,match",
    [
        ('vehicle = "a"\nspeed = 3\n', r"line 2: unknown key 'speed'"),
        ('speed_kmh = "fast"\n', r"line 1: speed_kmh must be a number"),
        ("speed_kmh = -5\n", "must be >= 0"),
        ('direction = "x"\n', r"line 1: direction must be 'z' or 'y'"),
        ("sample_rate_hz = 0\n", "must be > 0"),
        ("position_m = nan\n", "must be finite"),
        ("vehicle = 3\n", "vehicle must be non-empty text"),
        ("vehicle = \n", "invalid TOML"),
        ("[vehicle]\nname = 'a'\n", "must be a value, not a table"),
    ],
)
def test_bad_sidecar(tmp_path, text, match):
    side = _write(tmp_path / "s.toml", text)
    with pytest.raises(InputError, match=match) as exc:
        read_sidecar(side)
    assert "s.toml" in str(exc.value)


def test_sidecar_sample_rate_must_agree_with_time_column(tmp_path):
    csv = _series_csv(tmp_path, n=20, fs=100.0)
    _write(tmp_path / "run.toml", "sample_rate_hz = 200\n")
    with pytest.raises(InputError, match=r"run.toml, line 1: sample_rate_hz = 200 Hz disagrees"):
        read_time_series(csv)


def test_large_file_fast_path(tmp_path):
    n = 200_000
    t = np.arange(n) / 200.0
    data = np.column_stack([t, np.sin(t), np.cos(t)])
    csv = tmp_path / "big.csv"
    np.savetxt(csv, data, delimiter=",", header="time_s,az_m_s2,ay_m_s2", comments="", fmt="%.6f")
    ts = read_time_series(csv)
    assert ts.az.size == n and ts.sample_rate == pytest.approx(200.0)


def test_rows_keep_their_file_lines_across_blank_lines(tmp_path):
    # blank lines between rows: the streamed fast path must still name the right line
    text = "time_s,az_m_s2\n\n0,1\n0.01,1\n\n\n0.02,1\n0.05,1\n"
    csv = _write(tmp_path / "gaps.csv", text)
    with pytest.raises(InputError, match=r"gaps.csv, line 8, field time_s: non-uniform"):
        read_time_series(csv)
    header, values, lines = read_csv_columns(
        _write(tmp_path / "ok.csv", "\n\ntime_s,az_m_s2\n0,1\n\n0.01,2\n0.02,3"),
        (("time_s", "az_m_s2"),),
    )
    assert header == ("time_s", "az_m_s2") and lines.tolist() == [4, 6, 7]
    assert values[:, 1].tolist() == [1.0, 2.0, 3.0]


def test_a_simulated_record_written_with_the_one_writer_reads_back(tmp_path):
    """rideq.measure.io.write_measurement is the one writer of the format (issue 20 item 3):
    a Simulation's outputs and a sidecar go through it and read back exactly."""
    import rideq
    from rideq.measure.io import write_measurement
    from rideq.simulate import simulate

    veh = rideq.load_vehicle("shinkansen100")
    lin = veh.assemble(200 / 3.6, ["front", "centre"])
    sim = simulate(lin, rideq.load_track("german-low"), 2.0, 64.0, seed=1,
                   outputs=["carbody.front.z", "carbody.centre.z"])
    chans = {"z": sim["carbody.front.z"], "y": sim["carbody.centre.z"]}
    side = {"vehicle": veh.name, "speed_kmh": 200.0, "position_m": 8.75, "direction": "z"}
    path = write_measurement(tmp_path / "run.csv", sim.time, chans, side)
    assert path.read_text().splitlines()[0] == "time_s,az_m_s2,ay_m_s2"
    ts = read_time_series(path)
    np.testing.assert_allclose(ts.time, sim.time, atol=1e-12)
    for d, v in chans.items():
        np.testing.assert_allclose(ts.channels[d], v, rtol=1e-8, atol=1e-15)
    assert ts.meta.vehicle == veh.name and ts.meta.speed_kmh == 200.0
    with pytest.raises(InputError, match="channels"):
        write_measurement(tmp_path / "bad.csv", sim.time, {"q": chans["z"]})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.toml"]
