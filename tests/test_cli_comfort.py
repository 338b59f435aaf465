"""``rideq comfort`` through add_parser/run, on tiny synthetic files."""

import argparse
import datetime
import io
import re
import shlex

import numpy as np
import pytest

import rideq
import rideq.comfort as rc
from rideq.commands import comfort as command
from rideq.errors import InputError


def _parser():
    p = argparse.ArgumentParser(prog="rideq")
    sub = p.add_subparsers(dest="command")
    command.add_parser(sub)
    return p


def _measurement(tmp_path, fs=200.0, duration=12.0, sidecar=True):
    n = int(fs * duration)
    t = np.arange(n) / fs
    az = 9.81 + 0.2 * np.sin(2 * np.pi * 6.0 * t)
    ay = 0.1 * np.sin(2 * np.pi * 1.0 * t)
    csv = tmp_path / "run.csv"
    np.savetxt(
        csv,
        np.column_stack([t, az, ay]),
        delimiter=",",
        comments="",
        header="time_s,az_m_s2,ay_m_s2",
        fmt="%.6f",
    )
    if sidecar:
        (tmp_path / "run.toml").write_text(
            'vehicle = "shinkansen100"\nspeed_kmh = 300\nposition_m = 0.0\n', encoding="utf-8"
        )
    return csv


def test_prints_indices_and_writes_dataset(tmp_path):
    xr = pytest.importorskip("xarray")
    csv = _measurement(tmp_path)
    out = tmp_path / "result.nc"
    args = _parser().parse_args(["comfort", str(csv), "--out", str(out)])
    buf = io.StringIO()
    assert args.func(args, stream=buf) == 0
    text = buf.getvalue()
    for key in (
        "N_MV (y, z only), P95 of 5-s r.m.s.",
        "N_MV (y, z only), stationary r.m.s.",
        "Sperling Wz vertical",
        "Sperling Wz lateral",
        "weighted_rms",
        "en12299-analyzer-fit",
        "missing x",
    ):
        assert key in text, key
    a_z = abs(rc.weighting(6.0, "Wb")) * 0.2 / np.sqrt(2)
    a_y = abs(rc.weighting(1.0, "Wd")) * 0.1 / np.sqrt(2)
    with xr.open_dataset(out) as ds:
        assert float(ds["n_mv"][0]) == pytest.approx(6 * np.hypot(a_z, a_y), rel=5e-3)
        assert float(ds["weighted_rms"].sel(direction="z")) == pytest.approx(a_z, rel=5e-3)
        assert ds.attrs["meta_vehicle"] == "shinkansen100"
        assert ds.attrs["standard"] == "EN 12299"
        assert ds["n_mv"].attrs["n_mv_basis"].startswith("P95")
        # CF global attributes: the convention, a title naming the file, a history line
        assert ds.attrs["Conventions"] == "CF-1.10"
        assert "run.csv" in ds.attrs["title"]
        stamp, _, rest = ds.attrs["history"].partition(" ")
        when = datetime.datetime.strptime(stamp, "%Y-%m-%dT%H:%M:%SZ")
        now = datetime.datetime.now(datetime.UTC).replace(tzinfo=None)
        assert abs((now - when).total_seconds()) < 600
        assert rest.startswith(f"rideq {rideq.__version__}: rideq comfort ")
        replay = _parser().parse_args(shlex.split(rest.partition(": ")[2])[1:])
        assert replay.measurement == str(csv) and replay.out == str(out)
        assert replay.standard == "EN 12299" and replay.fmax == 80.0
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_csv_output_is_a_table_of_the_same_numbers(tmp_path):
    """Issue 25 item 9: ``comfort --out x.csv`` writes a tidy table (one row per N_MV
    zone) with the numbers of the netCDF output, read back by pandas."""
    import pandas as pd
    import xarray as xr

    csv = _measurement(tmp_path)
    for name in ("c.nc", "c.csv"):
        args = _parser().parse_args(["comfort", str(csv), "--out", str(tmp_path / name)])
        assert args.func(args, stream=io.StringIO()) == 0
    table = pd.read_csv(tmp_path / "c.csv")
    with xr.open_dataset(tmp_path / "c.nc") as ds:
        assert len(table) == ds.sizes.get("zone", 1)
        assert table["n_mv"].iloc[0] == pytest.approx(float(ds["n_mv"][0]), rel=1e-12)


def test_lateral_only_record_gives_wd_sperling_and_n_mv_y_only(tmp_path):
    """A CSV with ay only: indices of y, N_MV labelled (y only), values from closed forms."""
    xr = pytest.importorskip("xarray")
    fs, duration, amp = 200.0, 60.0, 0.25
    t = np.arange(int(fs * duration)) / fs
    csv = tmp_path / "lat.csv"
    np.savetxt(
        csv,
        np.column_stack([t, amp * np.sin(2 * np.pi * 1.0 * t)]),
        delimiter=",",
        comments="",
        header="time_s,ay_m_s2",
        fmt="%.9f",
    )
    out = tmp_path / "lat.nc"
    args = _parser().parse_args(["comfort", str(csv), "--out", str(out)])
    buf = io.StringIO()
    assert command.run(args, stream=buf) == 0
    text = buf.getvalue()
    assert "required" not in text
    assert "N_MV (y only), P95 of 5-s r.m.s." in text and "Sperling Wz lateral" in text
    assert "Sperling Wz vertical" not in text and "missing x, z" in text
    # |Wd(1 Hz)| = 1.011 (ISO 2631-1:1997 Table 3, w_d = 1011/1000); 1-s start-up transient
    # of the 0.4-Hz high-pass in a 60-s record: < 0.5 % on the r.m.s.
    a_w = 1.011 * amp / np.sqrt(2)
    b_h = 1.25 * 0.588 * np.sqrt((1.911 + 0.0625) / ((1 - 0.277) ** 2 + (1.563 - 0.0368) ** 2))
    wz = (b_h * 100 * amp) ** 0.3  # Sperling, one sine of amplitude amp [cm/s²] at 1 Hz
    with xr.open_dataset(out) as ds:
        assert list(ds["direction"].values) == ["y"]
        assert float(ds["weighted_rms"].sel(direction="y")) == pytest.approx(a_w, rel=5e-3)
        assert float(ds["n_mv"][0]) == pytest.approx(6 * a_w, rel=5e-3)
        assert "N_MV (y only)" in ds["n_mv"].attrs["long_name"]
        assert float(ds["wz"].sel(direction="y")) == pytest.approx(wz, rel=1e-6)


def test_iso_standard_and_parameter_set(tmp_path):
    csv = _measurement(tmp_path, sidecar=False)
    args = _parser().parse_args(["comfort", str(csv), "--standard", "ISO 2631-1"])
    buf = io.StringIO()
    command.run(args, stream=buf)
    assert "Wk" in buf.getvalue() and "N_MV" not in buf.getvalue()
    args = _parser().parse_args(["comfort", str(csv), "--parameter-set", "iso8041"])
    buf = io.StringIO()
    command.run(args, stream=buf)
    assert "Wb:iso8041" in buf.getvalue()


@pytest.mark.parametrize(
    "setup,extra,match",
    [
        ("badcell", [], r"run.csv, line 3, field az_m_s2"),
        ("short", [], "shorter than one 5-s block"),
        ("slow", [], "too low for the weighting band"),
        ("ok", ["--standard", "BS 6841"], "unknown standard"),
        ("ok", ["--out", "missing_dir/x.nc"], "output folder does not exist"),
        ("ok", ["--meta", "nothere.toml"], "sidecar file not found"),
    ],
)
def test_bad_input_raises_input_error_and_leaves_no_file(tmp_path, setup, extra, match):
    if setup == "badcell":
        csv = tmp_path / "run.csv"
        csv.write_text("time_s,az_m_s2\n0,1\n0.005,x\n", encoding="utf-8")
    elif setup == "short":
        csv = _measurement(tmp_path, duration=3.0, sidecar=False)
    elif setup == "slow":
        csv = _measurement(tmp_path, fs=100.0, sidecar=False)
    else:
        csv = _measurement(tmp_path, sidecar=False)
    extra = [str(tmp_path / e) if e.endswith((".nc", ".toml")) else e for e in extra]
    out = tmp_path / "result.nc"
    argv = ["comfort", str(csv), *extra]
    if "--out" not in extra:
        argv += ["--out", str(out)]
    args = _parser().parse_args(argv)
    with pytest.raises(InputError, match=match):
        command.run(args, stream=io.StringIO())
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.suffix == ".tmp"] == []


def test_report_shows_the_indices_of_a_lateral_only_record(tmp_path):
    """Issue 25 item 10: ``comfort --report`` -- the indices the command prints, with N_MV
    labelled by its axes, from a closed form (|Wd(1 Hz)| = 1.011, ISO 2631-1 Table 3)."""
    from rideq.cli import main

    fs, amp = 200.0, 0.25
    t = np.arange(int(fs * 60.0)) / fs
    csv = tmp_path / "lat.csv"
    np.savetxt(csv, np.column_stack([t, amp * np.sin(2 * np.pi * t)]), delimiter=",",
               comments="", header="time_s,ay_m_s2", fmt="%.9f")  # fmt: skip
    assert main(["comfort", str(csv), "--report", str(tmp_path / "c.html"), "--quiet"]) == 0
    html = (tmp_path / "c.html").read_text(encoding="utf-8")
    assert "N_MV (y only), zone 1" in html and "missing" in html and "<img" in html
    a_w = 1.011 * amp / np.sqrt(2)
    shown = re.search(r"stationary r\.m\.s\.</td><td>([0-9.]+)</td>", html)
    assert shown and float(shown.group(1)) == pytest.approx(6 * a_w, rel=5e-3)
    bad = tmp_path / "c.txt"
    assert main(["comfort", str(csv), "--report", str(bad), "--quiet"]) == 2
    assert not bad.exists()
