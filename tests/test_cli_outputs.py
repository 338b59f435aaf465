"""Issue 25 items 8 and 9, what a user sees: the output format follows the extension
(a CSV table of the indices over speed × location that pandas reads, equal to the
netCDF values; an extension a command cannot write refused in one line with nothing
written), and one line per long stage on a stderr that is not a terminal (none with
``--quiet``), with progress labels that name what is counted."""

from __future__ import annotations

import hashlib
import io
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from rideq import _progress as P
from rideq.cli import main

ROOT = Path(__file__).resolve().parents[1]
#: a two-direction vehicle, two speeds, a coarse grid: a second or two
LATERAL = ["--vehicle", "icf_gs", "--speeds", "80,120", "--fmax", "10", "--df", "0.1"]
FAST = ["--speeds", "300", "--fmax", "5"]


@pytest.fixture(autouse=True)
def _progress_state():
    P.set_quiet(False)
    yield
    P.set_quiet(False)


def _snapshot(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """The same sweep written as netCDF and as CSV."""
    d = tmp_path_factory.mktemp("tables")
    for name in ("t.nc", "t.csv"):
        assert main(["sweep", *LATERAL, "--out", str(d / name), "--quiet"]) == 0
    return xr.open_dataset(d / "t.nc"), pd.read_csv(d / "t.csv")


def test_csv_is_a_tidy_table_over_speed_and_location(tables):
    ds, df = tables
    assert list(df.columns[:2]) == ["speed_kmh", "location"]
    assert len(df) == ds.sizes["speed"] * ds.sizes["location"]
    assert sorted(set(df.speed_kmh)) == [80.0, 120.0]
    assert list(df.location[df.speed_kmh == 80.0]) == [str(x) for x in ds.location.values]
    for d in ("y", "z"):
        for col in (f"rms_{d}_m_s2", f"weighted_rms_{d}_m_s2", f"wz_{d}"):
            assert col in df.columns
    assert {"n_mv", "n_mv_stationary", "stable"} <= set(df.columns)
    assert not any("frequency" == c or c.startswith("psd") for c in df.columns)  # no spectra


def test_csv_values_equal_the_netcdf_values(tables):
    ds, df = tables
    n_loc = ds.sizes["location"]
    for i, loc in enumerate(df.location):
        row = df.iloc[i]
        sel = ds.isel(speed=i // n_loc).sel(location=loc)  # rows: speed-major
        assert row.speed_kmh == pytest.approx(float(sel.speed_kmh), rel=1e-12)
        for d in ("y", "z"):
            assert row[f"rms_{d}_m_s2"] == float(sel.rms.sel(direction=d))  # exact: repr
            assert row[f"weighted_rms_{d}_m_s2"] == float(sel.weighted_rms.sel(direction=d))
        assert row.n_mv == float(sel.n_mv)
        assert bool(row.stable) == bool(sel.stable)


def test_csv_indices_obey_the_en12299_definition(tables):
    """N_MV from the stationary r.m.s. is 6·√(a_Wd,y² + a_Wb,z²) (EN 12299:2009, no x
    axis in the model): the table's columns satisfy it to rounding."""
    _, df = tables
    expect = 6.0 * np.sqrt(df.weighted_rms_y_m_s2**2 + df.weighted_rms_z_m_s2**2)
    np.testing.assert_allclose(df.n_mv_stationary, expect, rtol=1e-12)


def _refused(argv, folder: Path, capsys, *words):
    before = _snapshot(folder)
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and "Traceback" not in err[0], err
    for w in words:
        assert w in err[0], (w, err[0])
    assert _snapshot(folder) == before  # nothing written, no lock or temporary left
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["sweep", *FAST, "--out", "t.txt"], ["--out t.txt", ".nc", ".csv"]),
        (["sweep", *FAST, "--out", "t.html"], ["--out t.html", ".nc"]),
        (["sweep", *FAST, "--out", "noext"], ["--out noext", "without extension"]),
        (["sweep", *FAST, "--out", "t.nc", "--report", "r.pdf"], ["--report r.pdf", ".html"]),
        (["critical-speeds", "--vehicle", "aalrt", "--scan-out", "s.nc"], ["--scan-out s.nc"]),
        (["critical-speeds", "--vehicle", "aalrt", "--out", "t.xlsx"], ["--out t.xlsx", ".md"]),
        (["calibrate", "m.csv", "--json", "r.txt"], ["--json r.txt", ".json"]),
        (["comfort", "m.csv", "--out", "c.txt"], ["--out c.txt", ".nc"]),
    ],
)
def test_an_extension_the_command_cannot_write_is_refused_before_computing(
    argv, words, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.csv").write_text("time_s,az_m_s2\n0,0\n")
    import rideq.speedsweep

    def no_sweep(*a, **k):  # the refusal comes before any computation
        raise AssertionError("computed before refusing the output name")

    monkeypatch.setattr(rideq.speedsweep, "sweep", no_sweep)
    _refused(argv, tmp_path, capsys, *words)


@pytest.mark.skipif(
    __import__("importlib").util.find_spec("pyarrow") is not None, reason="pyarrow installed"
)
def test_parquet_without_pyarrow_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _refused(["sweep", *FAST, "--out", "t.parquet"], tmp_path, capsys, "pyarrow", ".csv")
    _refused(["critical-speeds", "--vehicle", "aalrt", "--out", "t.parquet"], tmp_path, capsys,
             "pyarrow")  # fmt: skip


def test_parquet_with_pyarrow_is_the_csv_table(tmp_path, monkeypatch, capsys):
    pytest.importorskip("pyarrow")
    monkeypatch.chdir(tmp_path)
    for name in ("t.parquet", "t.csv"):
        assert main(["sweep", *LATERAL, "--out", name, "--quiet"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet("t.parquet"), pd.read_csv("t.csv"))


def test_critical_speeds_tables_follow_the_extension(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["critical-speeds", "--vehicle", "icf_gs", "--speeds", "18:180:18", "--quiet"]
    assert main([*argv, "--out", "t.md", "--scan-out", "s.csv"]) == 0
    assert Path("t.md").read_text().startswith("#")  # Markdown, not CSV
    scan = pd.read_csv("s.csv")
    assert list(scan.speed_kmh) == pytest.approx(np.arange(18, 181, 18))


# --------------------------------------------------------------- stage lines
STAGE = re.compile(r"^rideq: sweep 2 speeds … \d+\.\d s$")


def test_one_line_per_stage_on_a_non_terminal_stderr(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(P, "_LINE_AFTER", 0.0)  # every stage counts as long here
    assert main(["sweep", *LATERAL, "--out", ""]) == 0
    err = capsys.readouterr().err.splitlines()
    stages = [ln for ln in err if ln.startswith("rideq: ") and "…" in ln]
    assert len(stages) == 1 and STAGE.match(stages[0]), err


@pytest.mark.parametrize("where", ["global", "command"])
def test_quiet_silences_the_stage_lines(where, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(P, "_LINE_AFTER", 0.0)
    argv = ["sweep", *LATERAL, "--out", ""]
    argv = ["--quiet", *argv] if where == "global" else [*argv, "--quiet"]
    assert main(argv) == 0
    assert "…" not in capsys.readouterr().err


def test_short_stages_print_no_line(monkeypatch):
    monkeypatch.setattr(P, "_LINE_AFTER", 60.0)
    pipe = io.StringIO()
    with P.task("sweep", "speeds", stream=pipe) as bar:
        bar(2, 2)
    assert pipe.getvalue() == ""


def test_a_failed_stage_prints_no_line(monkeypatch):
    monkeypatch.setattr(P, "_LINE_AFTER", 0.0)
    pipe = io.StringIO()
    with pytest.raises(ValueError), P.task("sweep", "speeds", stream=pipe):
        raise ValueError("the error line tells")
    assert pipe.getvalue() == ""


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_the_hunting_scan_inside_the_report_is_not_counted_as_figures(monkeypatch):
    """The scan of the eigen-analysis (rideq.analysis.critical_speed) inside the report's
    figures stage: its bar says speeds under its own label, never 'N/N figures'."""
    from rideq import load_vehicle
    from rideq.analysis import critical_speed

    monkeypatch.setattr(P, "_DELAY", 0.0)
    tty = _Tty()
    grid = np.arange(5.0, 30.0, 5.0)
    with P.task("report", "figures", stream=tty):
        P.report(1, 7)  # a figure drawn
        critical_speed(load_vehicle("icf_gs"), grid)
        P.report(2, 7)
    text = tty.getvalue()
    assert f"report: hunting scan [{'#' * 30}] {grid.size}/{grid.size} speeds" in text
    assert not re.search(r"\b(\d+)/\1 figures", text.replace("7/7", "")), text
    assert "2/7 figures" in text


def test_the_scan_of_critical_speeds_is_its_own_stage(monkeypatch):
    """In `critical-speeds` the scan is the stage itself: one bar, no nested label."""
    from rideq import load_vehicle
    from rideq.analysis import critical_speed

    monkeypatch.setattr(P, "_DELAY", 0.0)
    tty = _Tty()
    grid = np.arange(5.0, 30.0, 5.0)
    with P.task("hunting scan", "speeds", stream=tty):
        critical_speed(load_vehicle("icf_gs"), grid)
    text = tty.getvalue()
    assert f"{grid.size}/{grid.size} speeds" in text and ": hunting scan" not in text


def test_the_comfort_table_of_a_record(tmp_path, monkeypatch, capsys):
    """The table for `rideq comfort --out x.csv` (refused above until the comfort
    command writes through rideq.commands.outputs.write_dataset): one row per N_MV zone,
    and for a vertical-only record N_MV = 6·a_ZP95^Wb (EN 12299:2009, the x and y terms
    absent)."""
    from rideq.commands.outputs import index_table

    monkeypatch.chdir(tmp_path)
    record = ROOT / "data" / "measured" / "floor_mode_aalrt_100.csv"
    assert main(["comfort", str(record), "--out", "c.nc", "--quiet"]) == 0
    ds = xr.open_dataset("c.nc")
    df = index_table(ds)
    assert len(df) == ds.sizes["zone"] and df.columns[0] == "zone_start_s"
    assert {"rms_z_m_s2", "weighted_rms_z_m_s2", "p95_z_m_s2", "wz_z", "n_mv"} <= set(df.columns)
    np.testing.assert_allclose(df.n_mv, 6.0 * df.p95_z_m_s2, rtol=1e-12)
    np.testing.assert_allclose(df.n_mv_stationary, 6.0 * df.weighted_rms_z_m_s2, rtol=1e-12)
    assert float(df.weighted_rms_z_m_s2[0]) == float(ds.weighted_rms.sel(direction="z"))
