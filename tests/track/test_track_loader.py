"""Loading spectra: names, user TOML and CSV files, and the error messages."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from rideq._data import data_dir
from rideq.errors import InputError
from rideq.track import load_track, read_psd_csv

TWO_PI = 2 * math.pi
GERMAN_LOW = data_dir("tracks", "german-low.toml")


def line_of(path: Path, pattern: str) -> int:
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if re.match(pattern, line):
            return i
    raise AssertionError(f"{pattern!r} not in {path}")


# ---------------------------------------------------------------- names


def test_unknown_name_lists_available():
    with pytest.raises(InputError) as exc:
        load_track("german-medium")
    msg = str(exc.value)
    assert "german-medium" in msg
    for name in ("german-low", "german-high", "fra-1", "fra-6", "chinese-hsr", "indian"):
        assert name in msg


def test_missing_file():
    with pytest.raises(InputError, match="not found"):
        load_track("no/such/track.toml")


def test_path_and_spectrum_passthrough():
    trk = load_track(GERMAN_LOW)
    assert trk.name == "german-low"
    assert load_track(str(GERMAN_LOW)).variance("vertical") == trk.variance("vertical")
    assert load_track(trk) is trk


# ---------------------------------------------------------------- TOML errors


def edited_copy(tmp_path: Path, old: str, new: str, name: str = "bad.toml") -> Path:
    text = GERMAN_LOW.read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "old,new,param,fragment",
    [
        ("A = 4.032e-7       #", "A = -4.032e-7       #", "vertical.A", "> 0"),
        ("A = 2.119e-7       #", "A = 0.0       #", "alignment.A", "> 0"),
        ("Omega_c = 0.8246", "Omega_c = 0", "constants.Omega_c", "> 0"),
        ("Omega_r = 0.0206", "Omega_r = nan", "constants.Omega_r", "finite"),
        ("b = 0.75 ", "b = inf ", "constants.b", "finite"),
        ("A = 5.32e-8        #", 'A = "small"        #', "gauge.A", "number"),
        ("lambda_max = 120.0", "lambda_max = 0.5", "band.lambda_max", "lambda_min"),
        ('A_units = "m2 rad/m"', 'A_units = "m rad"', "constants.A_units", "m2 rad/m"),
        ('confidence = "V2"', 'confidence = "sure"', "vertical.confidence", "V1"),
    ],
)
def test_bad_parameter_names_parameter_file_and_line(tmp_path, old, new, param, fragment):
    path = edited_copy(tmp_path, old, new)
    key = param.split(".")[1]
    table = param.split(".")[0]
    # the line of the offending key inside its table
    lines = path.read_text(encoding="utf-8").splitlines()
    start = lines.index(f"[{table}]")
    lineno = next(i for i in range(start, len(lines)) if lines[i].startswith(f"{key} =")) + 1
    with pytest.raises(InputError) as exc:
        load_track(path)
    msg = str(exc.value)
    assert f"'{param}'" in msg
    assert str(path) in msg
    assert f"line {lineno}" in msg
    assert fragment in msg


def test_missing_parameter_points_at_table(tmp_path):
    path = edited_copy(tmp_path, "A = 4.032e-7       # m2 rad/m  [V2]\n", "")
    with pytest.raises(InputError) as exc:
        load_track(path)
    msg = str(exc.value)
    assert "missing parameter 'A'" in msg and "[vertical]" in msg
    header = line_of(path, r"\[vertical\]")
    assert f"{path}, line {header}" in msg


def test_missing_band_table(tmp_path):
    path = edited_copy(tmp_path, "[band]", "[bandx]")
    with pytest.raises(InputError, match=r"unknown table \[bandx\]"):
        load_track(path)


def test_unknown_key_is_an_error(tmp_path):
    path = edited_copy(tmp_path, "Omega_s = 0.4380", "Omega_S = 0.4380")
    with pytest.raises(InputError) as exc:
        load_track(path)
    assert "Omega_S" in str(exc.value) and f"line {line_of(path, 'Omega_S')}" in str(exc.value)


def test_invalid_toml(tmp_path):
    path = edited_copy(tmp_path, "Omega_c = 0.8246", "Omega_c = = 0.8246")
    with pytest.raises(InputError, match=r"bad\.toml: invalid TOML.*line"):
        load_track(path)


def test_unknown_model(tmp_path):
    path = edited_copy(tmp_path, 'model = "ore_b176"', 'model = "ore"')
    with pytest.raises(InputError, match=r"line 5: unknown model 'ore'"):
        load_track(path)


# ---------------------------------------------------------------- CSV


def write_csv(path: Path, header: str, rows, comment: str = "# test table") -> Path:
    lines = [comment, header, *(f"{a},{b}" for a, b in rows)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_csv_round_trip_rad_and_cycle(tmp_path):
    ref = load_track("german-low")
    O = np.geomspace(0.05, 6.5, 40)
    S = ref.with_limits(0.9, 130).spatial("vertical", O)
    rad = write_csv(
        tmp_path / "rad.csv",
        "wavenumber_rad_m,psd_m2_per_rad_m",
        [(repr(float(a)), repr(float(b))) for a, b in zip(O, S, strict=True)],
    )
    n, S_n = O / TWO_PI, S * TWO_PI  # S_n(n) = 2π S_Ω(2πn)
    cyc = write_csv(
        tmp_path / "cyc.csv",
        "spatial_frequency_cycle_m,psd_m2_per_cycle_m",
        [(repr(float(a)), repr(float(b))) for a, b in zip(n, S_n, strict=True)],
    )
    for path in (rad, cyc):
        trk = load_track(path)
        assert trk.types == ("vertical",) and trk.confidence("vertical") == "U"
        assert trk.wavelength_limits == pytest.approx((TWO_PI / 6.5, TWO_PI / 0.05))
        np.testing.assert_allclose(trk.spatial("vertical", O), S, rtol=1e-12)
        # between nodes: log-log interpolation of a smooth spectrum, 40 points
        mid = np.sqrt(O[:-1] * O[1:])
        np.testing.assert_allclose(
            trk.spatial("vertical", mid), ref.spatial("vertical", mid), rtol=5e-3
        )
        assert trk.with_limits(1, 120).variance("vertical") == pytest.approx(
            ref.variance("vertical"), rel=2e-3
        )
        assert trk.spatial("vertical", 0.04) == 0.0 and trk.spatial("vertical", 7.0) == 0.0


def test_csv_log_log_interpolation_exact_for_power_law(tmp_path):
    path = write_csv(
        tmp_path / "p.csv", "wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), (1.0, 1e-7)]
    )  # slope −3 on log-log
    trk = load_track(path)
    assert trk.spatial("vertical", math.sqrt(0.1)) == pytest.approx(
        1e-4 * (math.sqrt(0.1) / 0.1) ** -3
    )
    assert trk.variance("vertical") == pytest.approx(1e-7 * (0.1**-2 - 1.0) / 2, rel=1e-9)


def test_shipped_tabulated_example():
    tab = load_track("german-low-tabulated")
    ref = load_track("german-low")
    assert tab.types == ("vertical",) and tab.wavelength_limits == (1.0, 120.0)
    O, S, quantity = read_psd_csv(data_dir("tracks", "german-low-tabulated-vertical.csv"))
    assert quantity == "displacement" and O.size == 25
    # samples are german-low rounded to 6 significant digits; the wavenumbers are rounded
    # too (relative 5e-6), which moves a PSD falling as Ω^-4 by up to 2e-5
    np.testing.assert_allclose(S, ref.with_limits(0.9, 130).spatial("vertical", O), rtol=3e-5)
    OO = np.geomspace(TWO_PI / 120, TWO_PI / 1, 500)
    np.testing.assert_allclose(tab.spatial("vertical", OO), ref.spatial("vertical", OO), rtol=1e-2)
    assert tab.variance("vertical") == pytest.approx(ref.variance("vertical"), rel=2e-3)


def test_tabulated_toml_with_relative_paths_and_angle(tmp_path):
    sub = tmp_path / "tables"
    sub.mkdir()
    write_csv(
        sub / "v.csv", "spatial_frequency_cycle_m,psd_m2_per_cycle_m", [(0.01, 1e-3), (0.5, 1e-7)]
    )
    write_csv(sub / "c.csv", "wavenumber_rad_m,psd_rad2_per_rad_m", [(0.1, 1e-6), (3.0, 1e-9)])
    toml = tmp_path / "mine.toml"
    toml.write_text(
        'title = "mine"\nmodel = "tabulated"\nsource = "test"\n'
        '[vertical]\nfile = "tables/v.csv"\nconfidence = "U"\n'
        '[cross_level]\nfile = "tables/c.csv"\nconfidence = "U"\n',
        encoding="utf-8",
    )
    trk = load_track(toml)
    assert trk.types == ("vertical", "cross_level")
    assert trk.quantity("cross_level") == "angle" and trk.units("cross_level") == "rad2 (rad/m)-1"
    # band default: envelope of the tables
    assert trk.wavelength_limits == pytest.approx((1 / 0.5, 1 / 0.01))
    assert trk.spatial("vertical", TWO_PI * 0.01) == pytest.approx(1e-3 / TWO_PI)


def _strings(trk):
    """Provenance words of a track; table files as the file they name from the working folder."""
    out = [trk.source, trk.title, str(trk.path)]
    for kind in trk.types:
        c = trk.component(kind)
        out += [c.source, str(Path(c.parameters["file"]).resolve()), c.parameters["points"]]
    return out


@pytest.mark.parametrize("relative", [False, True])
def test_rebuilt_track_names_the_users_files_not_its_temporary_folder(
    tmp_path, monkeypatch, relative
):
    """Stored and rebuilt (as a report does), a track names the files the user gave."""
    import json

    from rideq.track.loader import track_definition, track_from_definition

    sub = tmp_path / "tables"
    sub.mkdir()
    write_csv(sub / "v.csv", "wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), (1.0, 1e-7)])
    toml = tmp_path / "mine.toml"
    toml.write_text(
        'title = "mine"\nmodel = "tabulated"\nsource = "test"\n'
        '[vertical]\nfile = "tables/v.csv"\nconfidence = "U"\n',
        encoding="utf-8",
    )
    bare = write_csv(
        tmp_path / "bare.csv", "wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), (2.0, 1e-8)]
    )
    if relative:  # the user typed a path relative to the working folder
        monkeypatch.chdir(tmp_path)
        toml, bare = Path("mine.toml"), Path("bare.csv")
    for given in (toml, bare):
        trk = load_track(given)
        back = track_from_definition(json.loads(json.dumps(track_definition(trk))))
        assert _strings(back) == _strings(trk)  # the same words as the track loaded directly
        assert not any("rideq-track-" in str(t) for t in _strings(back))
        O = [0.3]
        np.testing.assert_array_equal(back.spatial("vertical", O), trk.spatial("vertical", O))
    assert str(bare) in back.source


def test_tabulated_toml_missing_csv(tmp_path):
    toml = tmp_path / "mine.toml"
    toml.write_text(
        'title = "t"\nmodel = "tabulated"\nsource = "s"\n'
        '[vertical]\nfile = "nope.csv"\nconfidence = "U"\n',
        encoding="utf-8",
    )
    with pytest.raises(InputError, match=r"mine\.toml, line 5: spectrum table not found"):
        load_track(toml)


@pytest.mark.parametrize(
    "header,rows,lineno,fragment",
    [
        ("frequency,psd", [(1, 1), (2, 1)], 2, "expected wavenumber_rad_m,psd_m2_per_rad_m"),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), ("abc", 1e-5)], 4, "not a number"),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), (0.2, "nan")], 4, "not finite"),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), ("inf", 1e-5)], 4, "not finite"),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(0.0, 1e-4), (0.2, 1e-5)], 3, "must be > 0"),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(-0.1, 1e-4), (0.2, 1e-5)], 3, "must be > 0"),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, 1e-4), (0.2, 0.0)], 4, "must be > 0"),
        (
            "wavenumber_rad_m,psd_m2_per_rad_m",
            [(0.1, 1e-4), (0.3, 1e-5), (0.2, 1e-6)],
            5,
            "strictly increasing",
        ),
        (
            "spatial_frequency_cycle_m,psd_m2_per_cycle_m",
            [(0.1, 1e-4), (0.1, 1e-5)],
            4,
            "strictly increasing",
        ),
        ("wavenumber_rad_m,psd_m2_per_rad_m", [(0.1, "1e-4,3")], 3, "2 columns"),
    ],
)
def test_csv_errors_name_file_and_line(tmp_path, header, rows, lineno, fragment):
    path = write_csv(tmp_path / "bad.csv", header, rows)
    with pytest.raises(InputError) as exc:
        load_track(path)
    msg = str(exc.value)
    assert f"{path}, line {lineno}" in msg
    assert fragment in msg


def test_csv_too_short_and_empty(tmp_path):
    with pytest.raises(InputError, match="at least 2 data rows"):
        load_track(write_csv(tmp_path / "one.csv", "wavenumber_rad_m,psd_m2_per_rad_m", [(1, 1)]))
    empty = tmp_path / "empty.csv"
    empty.write_text("# nothing\n", encoding="utf-8")
    with pytest.raises(InputError, match="expected header wavenumber_rad_m"):
        load_track(empty)


def test_angle_table_only_for_cross_level(tmp_path):
    path = write_csv(tmp_path / "a.csv", "wavenumber_rad_m,psd_rad2_per_rad_m", [(0.1, 1), (1, 2)])
    with pytest.raises(InputError, match="only meaningful for cross_level"):
        load_track(path)
