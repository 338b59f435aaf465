"""``rideq report SWEEP.nc``: netCDF round trip, figures, user errors (no partial file)."""

import argparse

import pytest

from rideq.commands import report as command
from rideq.errors import InputError
from rideq.report.command import write_sweep_report
from rideq.report.sweep import SECTIONS


def parse(argv):
    p = argparse.ArgumentParser(prog="rideq")
    sub = p.add_subparsers(dest="command")
    command.add_parser(sub)
    return p.parse_args(["report", *argv])


@pytest.fixture(scope="module")
def saved(default_sweep, tmp_path_factory):
    path = tmp_path_factory.mktemp("nc") / "sweep.nc"
    default_sweep.to_netcdf(path)
    return path


def test_report_of_a_saved_sweep(saved, tmp_path, capsys, html_parse):
    out = tmp_path / "r.html"
    args = parse(
        [
            str(saved),
            "--out",
            str(out),
            "--figures",
            str(tmp_path / "f"),
            "--format",
            "svg",
            "--psd-speeds",
            "200,300",
        ]
    )
    assert args.func is command.run
    assert args.func(args) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    doc = html_parse(out.read_text(encoding="utf-8"))
    assert doc.h2 == list(SECTIONS)
    assert len(list((tmp_path / "f").glob("*.svg"))) == 7  # six result figures and the modes figure
    assert not list(tmp_path.glob(".*.tmp"))


def test_default_output_name(saved, tmp_path, monkeypatch):
    nc = tmp_path / "run.nc"
    nc.write_bytes(saved.read_bytes())
    assert command.run(parse([str(nc)])) == 0
    assert (tmp_path / "run.html").is_file()


def test_write_sweep_report_for_rideq_sweep(default_sweep, tmp_path):
    p = write_sweep_report(default_sweep, "shinkansen100", tmp_path / "s.html")
    assert p.is_file() and "Critical velocities" in p.read_text(encoding="utf-8")


@pytest.mark.parametrize(
    "argv, match",
    [
        (["missing.nc"], "not found"),
        (["bad.nc"], "cannot read"),
        (["{nc}", "--out", "nope/r.html"], "does not exist"),
        (["{nc}", "--out", "r.pdf"], "HTML"),
        (["{nc}", "--psd-speeds", "fast"], "--psd-speeds"),
        (["{nc}", "--psd-speeds", "155"], "not in the sweep"),
    ],
)
def test_user_errors_leave_no_file(saved, tmp_path, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.nc").write_text("not netcdf")
    argv = [a.format(nc=saved) for a in argv]
    with pytest.raises(InputError, match=match):
        command.run(parse(argv))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.nc"]
