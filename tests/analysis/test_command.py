"""``rideq critical-speeds`` (the sub-command module, registered by rideq.cli)."""

import argparse

import pandas as pd
import pytest

from rideq.commands import critical_speeds as command
from rideq.errors import InputError


def parse(argv):
    p = argparse.ArgumentParser(prog="rideq")
    sub = p.add_subparsers(dest="command")
    command.add_parser(sub)
    return p.parse_args(["critical-speeds", *argv])


def test_series_vehicle_reports_hunting_and_writes_csv(tmp_path, capsys):
    import rideq

    src = rideq.load_vehicle("icf_gs").path  # works from a checkout and an installed wheel
    text = open(src).read().replace("lateral_track = 0 ", "lateral_track = 1 ")
    veh = tmp_path / "series.toml"
    veh.write_text(text)
    out = tmp_path / "table.csv"
    args = parse(["--vehicle", str(veh), "--scan-out", str(out), "--speeds", "36:360:18"])
    assert args.func is command.run
    assert args.func(args) == 0
    printed = capsys.readouterr().out
    assert "linear critical (hunting) speed" in printed and "unstable" in printed
    df = pd.read_csv(out)
    assert list(df.columns) == ["vehicle", "speed_kmh", "stable", "min_damping_ratio",
                                "frequency_hz", "label", "critical"]
    crit = df[df.critical]
    assert len(crit) == 1
    v = float(crit.speed_kmh.iloc[0])
    assert f"{v:.1f} km/h" in printed
    assert df[df.speed_kmh > v].stable.eq(False).all()
    assert not list(tmp_path.glob(".*.tmp"))


def test_default_vehicle_is_stable_over_the_scan(capsys):
    args = parse(["--vehicle", "icf_gs", "--speeds", "36:360:36", "--modes", "3"])
    assert command.run(args) == 0
    out = capsys.readouterr().out
    assert "no linear instability between 36.0 and 360.0 km/h" in out
    assert out.count("%") >= 3  # three labelled modes


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--vehicle", "nonesuch"], "unknown vehicle"),
        (["--vehicle", "icf_gs", "--speeds", "100:50:10"], "start < stop"),
        (["--vehicle", "icf_gs", "--speeds", "fast"], "start:stop:step"),
        (["--vehicle", "icf_gs", "--modes", "0"], "--modes"),
        (["--vehicle", "shinkansen100", "--scan-out", "s.csv"], "no lateral dynamics"),
    ],
)
def test_user_errors(argv, match):
    with pytest.raises(InputError, match=match):
        command.run(parse(argv))


def test_missing_output_folder_leaves_no_file(tmp_path):
    out = tmp_path / "nope" / "t.csv"
    with pytest.raises(InputError, match="does not exist"):
        command.run(parse(["--vehicle", "icf_gs", "--speeds", "36:72:36", "--out", str(out)]))
    assert not out.exists()
