"""Issue 14, defects 1, 2 and the "hunting" wording: a doubtful number is
flagged where the user reads it — stderr, a mark on the table row and a
footnote, the HTML report — and instability is described by its modes.

The engine's own accuracy check (variables ``accurate`` / ``residual``) comes
from the sweep kernel; where a Dataset has no such variable the tests that need
it are expected failures naming that reason."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from reliability_helpers import run_main

import rideq
from rideq.analysis.stability import sweep_flags, unstable_modes
from rideq.report.stability import describe_instability
from rideq.vehicles import load_vehicle


def _vehicle_file(folder, name, *replacements):
    text = load_vehicle("shinkansen100").path.read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    (folder / name).write_text(text)
    return name


UNDAMPED = (("cs = 45.1e3", "cs = 0.0"), ("cp = 78.4e3", "cp = 0.0"),
            ("mode_damping = [0.012]", "mode_damping = [0.0]"))  # fmt: skip


def _rows(out: str) -> list[list[str]]:
    lines = out.splitlines()
    i = next(k for k, line in enumerate(lines) if line.lstrip().startswith("km/h"))
    rows = []
    for line in lines[i + 1 :]:
        if not line[:8].strip().replace(".", "").isdigit():
            break
        rows.append(line.split())
    return rows


def test_undamped_vehicle_is_flagged_on_stderr_table_and_report(work, capsys):
    veh = _vehicle_file(work, "undamped.toml", *UNDAMPED)
    code, out, err = run_main(
        ["sweep", "--vehicle", veh, "--speeds", "100,300", "--fmax", "20", "--out", "u.nc",
         "--report", "u.html"], capsys,
    )  # fmt: skip
    assert code == 0, err
    assert "rideq: warning: undamped mode(s) at" in err and "Traceback" not in err
    assert "  D: undamped mode(s) at" in out  # the footnote under the table
    for row in _rows(out):  # every row: NaN, or marked D
        values = [float(x) for x in row[1:-2]]
        assert all(np.isnan(values)) or row[-1].endswith("D") or "D" in row[-1], row
    html = (work / "u.html").read_text()
    assert "Undamped mode(s) at" in html


def test_undamped_result_depends_on_the_grid_so_it_is_not_shown_unflagged(work, capsys):
    # the defect: centre N_MV 20.8 / 667 / 304 at --df 0.5 / 0.05 / 0.01, unflagged
    veh = _vehicle_file(work, "undamped.toml", *UNDAMPED)
    seen = []
    for df in ("0.5", "0.05"):
        code, out, err = run_main(
            ["sweep", "--vehicle", veh, "--speeds", "300", "--fmax", "20", "--df", df,
             "--out", ""], capsys,
        )  # fmt: skip
        assert code == 0 and "undamped" in err
        seen.append(_rows(out)[0])
    for row in seen:
        assert "D" in row[-1] or all(np.isnan([float(x) for x in row[1:-2]]))


def test_vertical_model_with_extreme_stiffness_is_not_called_hunting(work, capsys):
    veh = _vehicle_file(work, "stiff.toml", ("kp = 1.97e6", "kp = 1e30"))
    code, out, err = run_main(
        ["sweep", "--vehicle", veh, "--speeds", "200", "--fmax", "10", "--out", ""], capsys
    )
    assert code == 0, err
    assert "hunting" not in err + out
    assert any(w in err for w in ("unstable", "undecidable", "accuracy check"))  # flagged
    assert all(np.isnan([float(x) for x in _rows(out)[0][1:-2]]))


def test_hunting_only_for_a_creep_mode():
    # icf_gs with the series lateral-track reading hunts at about 122 km/h (carbody yaw)
    veh = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)
    modes = unstable_modes(veh, 140 / 3.6)
    assert modes and modes[0]["real"] > 0 and modes[0]["hunting"]
    assert "hunting" in describe_instability(veh, [140.0])
    stiff = rideq.load_vehicle("shinkansen100").with_changes(kp=1e30)
    assert not any(m["hunting"] for m in unstable_modes(stiff, 200 / 3.6))


def _has_accuracy_check(ds) -> bool:
    return "accurate" in ds.variables


@pytest.mark.parametrize(
    "changes",
    [dict(kp=1e-30, ks=1e-30), dict(kp=1e25, ks=1e25), dict(kp=1e100, ks=1e100)],
    ids=["1e-30", "1e25", "1e100"],
)
def test_extreme_accepted_values_pass_their_check_or_are_flagged(changes):
    veh = rideq.load_vehicle("shinkansen100").with_changes(**changes)
    f = np.arange(0.1, 30.0, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the flags are checked below
        ds = rideq.sweep(veh, "german-low", speed_kmh=[200.0, 300.0], frequency=f)
    flags = sweep_flags(ds, veh)
    flagged = np.zeros(ds.sizes["speed"], dtype=bool)
    for fl in flags:
        flagged |= fl.rows
    psd = ds.psd.values
    if not _has_accuracy_check(ds):
        pytest.xfail("this engine has no accuracy check (variable 'accurate') yet")
    ok = ds.accurate.values.astype(bool) & ds.stable.values.astype(bool)
    assert np.all(np.isnan(psd[~ok]))  # a result that fails its check is NaN...
    assert np.all(flagged[~ok])  # ...and flagged where the user reads it
    assert np.all(np.isfinite(psd[ok]))
