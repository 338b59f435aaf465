"""Issue 25 item 7, what a user sees: every ``--help`` shows the defaults and an example
that parses; ``rideq list`` shows each section under its heading, read against the
shipped files themselves; ``--parameter-set`` where the report's warning points."""

from __future__ import annotations

import argparse
import re
import shlex
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from rideq.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


COMMANDS = sorted(_subparsers())


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


def _option_text(text: str, option: str) -> str:
    """The help paragraph of ``option`` (its line up to the next option's)."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.strip().startswith(option + " ")
                 or ln.strip() == option or ln.strip().startswith(option + ","))  # fmt: skip
    out = [lines[start]]
    for ln in lines[start + 1 :]:
        if re.match(r"^\s{2}-", ln) or not ln.strip():
            break
        out.append(ln)
    return " ".join(x.strip() for x in out)


def test_the_commands_are_there():
    assert set(COMMANDS) >= {"list", "sweep", "critical-speeds", "report", "calibrate", "comfort"}


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_every_default(command, capsys):
    text = _help([command], capsys)
    sub = _subparsers()[command]
    checked = 0
    for action in sub._actions:
        if not action.option_strings or action.default in (None, False, argparse.SUPPRESS):
            continue
        if action.dest == "help":
            continue
        para = _option_text(text, action.option_strings[-1])
        shown = {str(action.default)}
        if isinstance(action.default, float):
            shown.add(f"{action.default:g}")
        assert "default" in para and any(s in para for s in shown), (command, para)
        checked += 1
    if command in ("sweep", "critical-speeds", "calibrate", "comfort"):
        assert checked >= 2  # these have real defaults: the loop checked something


@pytest.mark.parametrize("command", ["sweep", "report", "calibrate", "list", "critical-speeds"])
def test_options_without_a_value_say_what_happens_by_default(command, capsys):
    """An option whose default is None says what rideq does without it (none, the
    sweep's, the vehicle's), unless it is required."""
    text = _help([command], capsys)
    for action in _subparsers()[command]._actions:
        if action.option_strings and action.default is None and not action.required:
            assert "default" in _option_text(text, action.option_strings[-1]).lower(), (
                command,
                action.option_strings,
            )


@pytest.mark.parametrize("command", COMMANDS)
def test_help_ends_with_an_example_that_parses(command, capsys):
    text = _help([command], capsys)
    assert "\nexample:" in text, text
    tail = text.split("\nexample:", 1)[1]  # "example: rideq ..." or a block of lines
    examples = [ln.strip() for ln in tail.splitlines() if ln.strip().startswith("rideq ")]
    assert examples, text
    for line in examples:
        argv = shlex.split(line)[1:]
        args = build_parser().parse_args(argv)  # a typo in an example fails here
        assert args.command == command, line


def test_top_level_help_points_to_the_commands(capsys):
    text = _help([], capsys)
    for command in COMMANDS:
        assert command in text
    assert "example:" in text and "--quiet" in text


@pytest.mark.parametrize(
    "argv, quiet",
    [
        (["sweep"], False),
        (["--quiet", "sweep"], True),  # global
        (["sweep", "--quiet"], True),  # after the command, as before
        (["--quiet", "list"], True),
    ],
)
def test_quiet_is_global_and_per_command(argv, quiet):
    assert getattr(build_parser().parse_args(argv), "quiet", False) is quiet


# ------------------------------------------------------------------ rideq list
SECTIONS = ["vehicles", "tracks", "effects", "parameter-sets", "records"]


def _list(capsys, *argv) -> str:
    assert main(["list", *argv]) == 0
    return capsys.readouterr().out


def _sections(text: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    current = None
    for ln in text.splitlines():
        if ln and not ln.startswith(" ") and ln.endswith(":"):
            current = ln[:-1]
            out[current] = []
        elif ln.strip() and current is not None:
            out[current].append(ln)
    return out


def _first_words(lines: list[str]) -> list[str]:
    return [ln.split()[0] for ln in lines if ln.startswith("  ") and not ln.startswith("   ")]


def test_list_without_argument_prints_every_section_under_its_heading(capsys):
    sections = _sections(_list(capsys))
    assert list(sections) == SECTIONS
    assert set(_first_words(sections["vehicles"])) == {p.stem for p in DATA.glob("vehicles/*.toml")}
    tracks = {p.stem for p in DATA.glob("tracks/*.toml")}
    assert set(_first_words(sections["tracks"])) == tracks


def test_list_effects_names_every_effect_of_the_library(capsys):
    sections = _sections(_list(capsys, "effects"))
    assert list(sections) == ["effects"]
    from rideq.commands.listing import _effect_registry  # the one import of the effect module

    EFFECTS = _effect_registry()

    assert _first_words(sections["effects"]) == list(EFFECTS)
    text = "\n".join(sections["effects"])
    for eff in EFFECTS.values():
        assert eff.description[:40] in text  # one line each, in the user's words
        for key in eff.params:
            assert key in text  # the fitted parameters


def test_list_parameter_sets_are_those_of_the_weighting_table(capsys):
    table = tomllib.loads((DATA / "comfort" / "weightings.toml").read_text(encoding="utf-8"))
    entries = next(v for v in table.values() if isinstance(v, list))
    wb = [e for e in entries if e["standard"] == "EN 12299" and e["name"] == "Wb"]
    assert len(wb) >= 2
    sections = _sections(_list(capsys, "parameter-sets"))
    lines = [ln for ln in sections["parameter-sets"] if not ln.strip().startswith("(")]
    assert _first_words(lines) == sorted(
        (e["parameter_set"] for e in wb), key=lambda n: not next(
            e for e in wb if e["parameter_set"] == n).get("default", False)
    )  # fmt: skip
    default = next(e["parameter_set"] for e in wb if e.get("default"))
    assert "default" in next(ln for ln in lines if ln.split()[0] == default)
    assert "--parameter-set" in "\n".join(sections["parameter-sets"])


def test_list_records_shows_every_shipped_record_with_its_sidecar(capsys):
    lines = _sections(_list(capsys, "records"))["records"]
    shown = [w for w in _first_words(lines) if w.endswith(".csv")]
    assert shown == sorted(p.name for p in DATA.glob("measured/*.csv"))
    side = tomllib.loads((DATA / "measured" / "floor_mode_aalrt_100.toml").read_text())
    row = next(ln for ln in lines if ln.split()[0] == "floor_mode_aalrt_100.csv")
    assert side["vehicle"] in row and f"{side['speed_kmh']:g} km/h" in row


def test_list_vehicle_locations(capsys):
    text = _list(capsys, "--vehicle", "icf_gs")
    assert text.startswith("locations of icf_gs")
    from rideq import load_vehicle

    locs = load_vehicle("icf_gs").resolve_locations(None)
    for name, (x, _y, _z) in locs.items():
        row = next(ln for ln in text.splitlines() if ln.split()[:1] == [name])
        assert f"x = {x:8.3f}" in row
    # every name listed is one `sweep --locations` accepts
    names = ",".join(locs)
    assert build_parser().parse_args(["sweep", "--locations", names]).locations == names
    assert _sections(_list(capsys, "vehicles", "--vehicle", "icf_gs")).keys() >= {"vehicles"}


def test_list_unknown_section_is_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["list", "cars"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cars" in err[0]


# -------------------------------------------------------- --parameter-set
@pytest.mark.parametrize("command", ["sweep", "report"])
def test_parameter_set_is_offered_where_the_report_warning_points(command, capsys):
    text = _help([command], capsys)
    assert "--parameter-set" in text
    table = tomllib.loads((DATA / "comfort" / "weightings.toml").read_text(encoding="utf-8"))
    entries = next(v for v in table.values() if isinstance(v, list))
    # the warning names the alternatives in the default set's assumption text ...
    default = next(e for e in entries if e["standard"] == "EN 12299" and e["name"] == "Wb"
                   and e.get("default"))  # fmt: skip
    named = re.findall(r"'([a-z0-9-]+)'", default["assumption"])
    assert named
    # ... and each is accepted by the option
    for name in named:
        args = build_parser().parse_args(
            ([command, "x.nc"] if command == "report" else [command]) + ["--parameter-set", name]
        )
        assert args.parameter_set == name


@pytest.mark.parametrize(
    "argv", [["sweep", "--speeds", "300", "--fmax", "5"], ["report", "none.nc"]]
)
def test_unknown_parameter_set_is_one_line_naming_the_known_ones(argv, capsys, tmp_path,
                                                                 monkeypatch):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    code = main([*argv, "--parameter-set", "bogus"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "bogus" in err[0] and "iso8041" in err[0] and "en12299-public-codes" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_report_parameter_set_recomputes_the_comfort_of_the_saved_sweep(
    tmp_path, monkeypatch, capsys
):
    """`report --parameter-set` gives the numbers `sweep --parameter-set` gives (the same
    library computation), and they differ from the default set's."""
    import rideq
    import rideq.commands.report as report_command

    monkeypatch.chdir(tmp_path)
    argv = ["--speeds", "200,300", "--fmax", "20", "--df", "0.1", "--quiet"]
    assert main(["sweep", *argv, "--out", "a.nc"]) == 0
    seen = {}
    monkeypatch.setattr(report_command, "write_sweep_report",
                        lambda ds, *a, **k: seen.setdefault("ds", ds))  # fmt: skip
    assert main(["report", "a.nc", "--parameter-set", "iso8041", "--quiet"]) == 0
    got = seen["ds"]
    saved = xr.open_dataset(tmp_path / "a.nc")
    want = rideq.sweep("shinkansen100", "german-low", speed_kmh=[200, 300],
                       frequency=saved.frequency.values, parameter_set="iso8041")  # fmt: skip
    np.testing.assert_allclose(got.weighted_rms, want.weighted_rms, rtol=1e-12)
    np.testing.assert_allclose(got.n_mv, want.n_mv, rtol=1e-12)
    assert got.weighted_rms.attrs["parameter_set_z"] == "iso8041"
    assert saved.weighted_rms.attrs["parameter_set_z"] != "iso8041"
    # Wb of ISO 8041 vs the EN analyzer-fit set: K 1.024 (ISO form) vs 0.4 (dc-normalised),
    # Q5, Q6 differ: the vertical weighted r.m.s. is not the same number
    z = {"direction": "z"}
    assert not np.allclose(got.weighted_rms.sel(z), saved.weighted_rms.sel(z), rtol=1e-3)
    np.testing.assert_array_equal(got.psd, saved.psd)  # the spectra are the saved ones
