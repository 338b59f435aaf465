"""Everything a command reads is an input (issue 23): no output replaces it, a file that
appears during a run is kept, non-regular and pathological inputs are refused.

Contract per case: exit 2, one stderr line naming the file, no traceback, the folder
unchanged byte for byte (sha256), bounded time.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from reliability_helpers import ROOT, assert_user_error, cli_env, run_main, snapshot

from rideq._fileio import OutputSet, _Output, input_path
from rideq.errors import InputError

SWEEP = ["sweep", "--speeds", "200", "--fmax", "10", "--df", "0.5"]


def _tabulated_track(folder):
    for name in ("german-low-tabulated.toml", "german-low-tabulated-vertical.csv"):
        shutil.copy(ROOT / "data" / "tracks" / name, folder / name)
    return folder / "german-low-tabulated.toml"


def test_a_track_table_named_in_the_track_file_is_not_an_output(work, capsys):
    trk = _tabulated_track(work)
    before = snapshot(work)
    table = "german-low-tabulated-vertical.csv"
    code, _, err = run_main([*SWEEP, "--track", str(trk), "--out", table, "--force"], capsys)
    assert_user_error(code, err, table, "spectrum table")
    assert snapshot(work) == before


def test_a_vehicle_file_named_in_a_sidecar_is_not_an_output(work, capsys):
    shutil.copy(ROOT / "data" / "vehicles" / "shinkansen100.toml", work / "veh.toml")
    rows = "".join(f"{i / 100},{math.sin(1.7 * i) + math.sin(0.31 * i):.6f}\n" for i in range(6000))
    (work / "m.csv").write_text("time_s,az_m_s2\n" + rows)
    (work / "m.toml").write_text(
        'vehicle = "veh.toml"\ntrack = "german-low"\nspeed_kmh = 200\nposition_m = 0.0\n'
    )
    before = snapshot(work)
    code, _, err = run_main(["calibrate", "m.csv", "--json", "veh.toml", "--force"], capsys)
    assert_user_error(code, err, "veh.toml")
    assert snapshot(work) == before


def test_a_file_created_during_the_run_is_kept(work):
    """The final rename does not replace what it did not reserve (no --force)."""
    out = OutputSet(force=False)
    out.add("--out", "x.nc")
    with pytest.raises(InputError, match="created while rideq ran"):
        with out:
            out.write("x.nc", lambda tmp: open(tmp, "w").write("result"))
            (work / "x.nc").write_text("precious")  # another program, meanwhile
    assert (work / "x.nc").read_text() == "precious"
    assert sorted(p.name for p in work.iterdir()) == ["x.nc"]  # no lock, no temporary


def test_all_outputs_or_none_when_one_appeared(work):
    out = OutputSet(force=False)
    out.add("--out", "a.nc")
    out.add("--report", "b.html")
    with pytest.raises(InputError, match="b.html"):
        with out:
            out.write("a.nc", lambda tmp: open(tmp, "w").write("a"))
            out.write("b.html", lambda tmp: open(tmp, "w").write("b"))
            (work / "b.html").write_text("precious")
    assert sorted(p.name for p in work.iterdir()) == ["b.html"]
    assert (work / "b.html").read_text() == "precious"


def test_an_output_named_like_another_outputs_lock_is_refused(work, capsys):
    lock = _Output("--out", work / "s.nc").helper_name("rideq-lock", "").name
    before = snapshot(work)
    code, _, err = run_main([*SWEEP, "--out", "s.nc", "--report", lock], capsys)
    assert_user_error(code, err, lock)
    assert snapshot(work) == before


def test_long_names_with_one_prefix_get_their_own_locks(work):
    a = _Output("--out", work / ("x" * 250 + "a.nc")).helper_name("rideq-lock", "")
    b = _Output("--out", work / ("x" * 250 + "b.nc")).helper_name("rideq-lock", "")
    assert a != b and len(a.name) <= 255 and len(b.name) <= 255


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_non_regular_inputs_are_refused_before_opening(work, kind):
    """A FIFO used to hang forever and /dev/zero to read until MemoryError."""
    if kind == "fifo":
        os.mkfifo(work / "f.csv")
        target = "f.csv"
    elif kind == "device":
        target = "/dev/zero"
    else:
        (work / "d.csv").mkdir()
        target = "d.csv"
    before = snapshot(work)
    proc = subprocess.run(
        [sys.executable, "-m", "rideq", "comfort", target],
        cwd=work,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert_user_error(proc.returncode, proc.stderr, target)
    assert snapshot(work) == before


def test_input_path_refuses_what_the_command_writes(work):
    out = OutputSet(force=True)
    out.add("--out", "t.csv")
    (work / "t.csv").write_text("x")
    import rideq._fileio as fio

    fio.reset_inputs()
    try:
        with pytest.raises(InputError, match="never replaced"):
            with out:
                input_path(work / "t.csv", "spectrum table")
    finally:
        fio.reset_inputs(recording=False)
    assert (work / "t.csv").read_text() == "x"


@pytest.mark.parametrize("which", ["vehicle", "track", "sidecar"])
def test_deeply_nested_toml_is_one_line(work, capsys, which):
    deep = "x = " + "[" * 5000 + "]" * 5000 + "\n"
    (work / "deep.toml").write_text(deep)
    if which == "vehicle":
        argv = [*SWEEP, "--vehicle", "deep.toml"]
    elif which == "track":
        argv = [*SWEEP, "--track", "deep.toml"]
    else:
        (work / "deep.csv").write_text("time_s,az_m_s2\n0,0\n0.01,0\n")
        argv = ["comfort", "deep.csv", "--meta", "deep.toml"]
    before = snapshot(work)
    code, _, err = run_main(argv, capsys)
    assert_user_error(code, err, "deep.toml", "nested too deeply")
    assert snapshot(work) == before


@pytest.mark.parametrize("redirect", [">&-", "2>&-", "both"])
def test_closed_standard_streams_do_not_turn_success_into_failure(work, redirect):
    """`rideq list >&-` exited 1 with a traceback (Python has no sys.stdout then)."""
    close = {">&-": "exec 1>&-;", "2>&-": "exec 2>&-;", "both": "exec 1>&- 2>&-;"}[redirect]
    cmd = f"{close} exec {sys.executable} -m rideq list"
    proc = subprocess.run(["bash", "-c", cmd], cwd=work, env=cli_env(), timeout=60)
    assert proc.returncode == 0


def test_a_narrow_output_encoding_is_escaped_not_fatal(work):
    """`comfort --help` holds "²": it used to fail with UnicodeEncodeError under ASCII."""
    env = cli_env() | {"PYTHONIOENCODING": "ascii"}
    proc = subprocess.run(
        [sys.executable, "-m", "rideq", "comfort", "--help"],
        cwd=work,
        env=env,
        capture_output=True,
        timeout=60,
    )
    assert proc.returncode == 0 and b"Traceback" not in proc.stderr
    proc.stdout.decode("ascii")  # every byte shown is ASCII


def test_a_reader_that_leaves_does_not_cost_the_output_file(work):
    """`critical-speeds --out t.csv | head -c 10` exited 141 without writing t.csv."""
    cmd = (
        f"{sys.executable} -m rideq critical-speeds --vehicle icf_gs --out t.csv | head -c 10;"
        " exit ${PIPESTATUS[0]}"
    )
    proc = subprocess.run(["bash", "-c", cmd], cwd=work, env=cli_env(), timeout=300)
    assert proc.returncode == 0
    text = (work / "t.csv").read_text()
    assert text.count("\n") > 3  # the whole table, not cut by the pipe


def test_a_file_size_limit_is_one_line_exit_2(work):
    """`ulimit -f` made HDF5 fail with its own error and exit 1."""
    cmd = f"ulimit -f 200; exec {sys.executable} -m rideq sweep --out s.nc --speeds 100:300:10"
    proc = subprocess.run(
        ["bash", "-c", cmd], cwd=work, env=cli_env(), capture_output=True, text=True, timeout=300
    )
    assert_user_error(proc.returncode, proc.stderr, "s.nc", "EFBIG")
    assert sorted(p.name for p in work.iterdir()) == []


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "not an address", "tcp://[::1"])
def test_a_bad_or_unreachable_scheduler_is_one_line_and_fast(work, address):
    """An unreachable scheduler waited 30 s and printed a traceback; a malformed address
    raised ValueError from inside dask."""
    import time

    rec = ROOT / "data" / "measured" / "bushing_aalrt_120.csv"
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "rideq", "calibrate", str(rec), "--fleet", "--scheduler", address],
        cwd=work,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert_user_error(proc.returncode, proc.stderr, "scheduler")
    assert time.monotonic() - t0 < 60


def test_control_characters_in_user_names_do_not_reach_the_terminal(work, capsys):
    """An ESC sequence in a vehicle file name (or a name inside it) is shown as '?'."""
    bad = "evil\x1b[2J\x07.toml"
    code, out, err = run_main([*SWEEP, "--vehicle", bad], capsys)
    assert code == 2 and "\x1b" not in err and "\x07" not in err and "evil?[2J?" in err


def test_the_same_record_twice_is_refused(work, capsys):
    rec = str(ROOT / "data" / "measured" / "bushing_aalrt_120.csv")
    code, _, err = run_main(["calibrate", rec, rec], capsys)
    assert_user_error(code, err, "same record")


@pytest.mark.parametrize("value", ["nan", "inf", "-8", "0"])
def test_segment_must_be_a_positive_finite_time(work, capsys, value):
    rec = str(ROOT / "data" / "measured" / "bushing_aalrt_120.csv")
    code, _, err = run_main(["calibrate", rec, "--segment", value], capsys)
    assert_user_error(code, err, "--segment")


@pytest.mark.parametrize(
    "old,new,word",
    [
        ('name = "converter1"', 'name = "carbody"', "carbody"),
        ('name = "converter2"', 'name = "converter1"', "converter1"),
    ],
)
def test_vehicle_files_that_load_and_fail_later_are_one_line(work, capsys, old, new, word):
    """Equipment named like a body, or two equipment of one name: ValueError at assembly
    and exit 1 before; a ModelError is the user's vehicle, exit 2."""
    text = (ROOT / "data" / "vehicles" / "diana_etr.toml").read_text()
    assert old in text
    (work / "v.toml").write_text(text.replace(old, new))
    before = snapshot(work)
    code, _, err = run_main([*SWEEP, "--vehicle", "v.toml"], capsys)
    assert_user_error(code, err, word, "duplicate body name")
    assert snapshot(work) == before


def test_a_sidecar_path_never_falls_back_to_the_working_folder(work, capsys):
    """The sidecar names veh.toml; its folder lacks it, the working folder has one."""
    (work / "rec").mkdir()
    shutil.copy(ROOT / "data" / "vehicles" / "aalrt.toml", work / "veh.toml")
    rows = "".join(f"{i / 100},{math.sin(1.7 * i):.6f}\n" for i in range(3000))
    (work / "rec" / "m.csv").write_text("time_s,az_m_s2\n" + rows)
    (work / "rec" / "m.toml").write_text(
        'vehicle = "veh.toml"\ntrack = "german-low"\nspeed_kmh = 100\nposition_m = 0.0\n'
    )
    code, _, err = run_main(["calibrate", "rec/m.csv"], capsys)
    assert_user_error(code, err, str(Path("rec") / "veh.toml"))


def test_psd_speeds_must_be_finite(work, capsys):
    from rideq.report.command import parse_speed_list

    with pytest.raises(InputError, match="finite"):
        parse_speed_list("100,inf")


def test_overlapping_band_centres_are_not_one_third_octave_bands(work, capsys):
    (work / "b.csv").write_text("centre_hz,rms_m_s2\n1.0,0.01\n1.1,0.01\n1.25,0.01\n")
    (work / "b.toml").write_text(
        'vehicle = "aalrt"\ntrack = "german-low"\nspeed_kmh = 100\nposition_m = 0.0\n'
    )
    code, _, err = run_main(["calibrate", "b.csv"], capsys)
    assert_user_error(code, err, "b.csv", "one third of an octave")


def test_a_swinging_speed_is_not_quasi_stationary(work):
    """200 <-> 400 km/h every 4 s with 8-s segments: binned as if constant, no word."""
    import numpy as np

    from rideq.measure.measurement import load_measurement

    t = np.arange(0, 120, 0.01)
    v = 300 + 100 * np.sign(np.sin(2 * np.pi * t / 8))
    a = np.sin(2 * np.pi * 3 * t)
    rows = "".join(f"{ti:.2f},{ai:.6f},{vi:.1f}\n" for ti, ai, vi in zip(t, a, v, strict=True))
    (work / "s.csv").write_text("time_s,az_m_s2,speed_kmh\n" + rows)
    (work / "s.toml").write_text('vehicle = "aalrt"\ntrack = "german-low"\nposition_m = 0.0\n')
    with pytest.warns(RuntimeWarning, match="not quasi-stationary"):
        load_measurement(work / "s.csv")


def test_a_figures_folder_made_by_a_failed_run_is_removed(work):
    out = OutputSet(force=False)
    out.add_folder("--figures", "figs")
    with pytest.raises(RuntimeError):
        with out:
            (work / "figs").mkdir()
            raise RuntimeError("disk full, say")
    assert not (work / "figs").exists()
