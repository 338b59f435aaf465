"""Issue 14, the output layer and the operating system: every command reserves
all its outputs up front, refuses collisions, inputs, folders, devices and
dangling links, turns OS errors into one-line user errors (exit 2), and leaves
the folder exactly as it was (sha256 of every file) when it fails.

Each test names the defect of issue 14 it guards."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from reliability_helpers import assert_user_error, cli_env, run_main, snapshot, spawn

from rideq.vehicles import load_vehicle

FAST = ["--speeds", "300", "--fmax", "5"]


# ----------------------------------------------------------------- collisions
@pytest.mark.parametrize(
    "argv, words",
    [
        (["sweep", *FAST, "--out", "x.html", "--report", "x.html"], ["--out", "--report"]),
        (["sweep", *FAST, "--out", "x.html", "--report", "./sub/../x.html"], ["same file"]),
        (
            ["critical-speeds", "--vehicle", "aalrt", "--out", "t.csv", "--scan-out", "t.csv"],
            ["--out", "--scan-out"],
        ),
    ],
    ids=["out=report", "out=report-other-spelling", "out=scan-out"],
)
def test_two_outputs_naming_one_file_are_refused(work, capsys, argv, words):
    (work / "sub").mkdir()
    before = snapshot(work)
    code, _, err = run_main(argv, capsys)
    assert_user_error(code, err, *words)
    assert snapshot(work) == before


def test_output_naming_an_input_is_refused_even_with_force(work, capsys):
    veh = work / "veh.toml"
    veh.write_text(load_vehicle("aalrt").path.read_text())
    os.symlink("veh.toml", work / "alias.toml")
    before = snapshot(work)
    for out in ("veh.toml", "alias.toml"):
        code, _, err = run_main(
            ["sweep", "--vehicle", "veh.toml", *FAST, "--out", out, "--force"], capsys
        )
        assert_user_error(code, err, out, "input file")
    code, _, err = run_main(["report", "s.nc", "--out", "s.nc"], capsys)
    assert code == 2  # s.nc does not exist: refused as missing, not overwritten
    assert snapshot(work) == before


def test_device_fifo_dangling_link_and_folder_are_refused(work, capsys):
    os.mkfifo(work / "fifo.nc")
    os.symlink("/dev/full", work / "full.nc")  # a device behind a link
    os.symlink("nowhere/x.nc", work / "dangling.nc")
    (work / "folder.nc").mkdir()
    (work / "file").write_text("a file, not a folder")
    before = snapshot(work)
    cases = {
        "fifo.nc": "not a regular file",
        "full.nc": "not a regular file",
        "dangling.nc": "dangling symbolic link",
        "folder.nc": "is a folder",
        "file/x.nc": "not a folder",
        "missing/x.nc": "does not exist",
    }
    for out, why in cases.items():
        code, _, err = run_main(["sweep", *FAST, "--out", out, "--force"], capsys)
        assert_user_error(code, err, out, why)
    assert snapshot(work) == before
    assert Path("/dev/full").is_char_device()


def test_name_too_long_is_a_user_error(work, capsys):
    name = "n" * 300 + ".nc"
    code, _, err = run_main(["sweep", *FAST, "--out", name], capsys)
    assert_user_error(code, err, "too long", "ENAMETOOLONG")
    assert snapshot(work) == {}
    code, _, err = run_main(
        ["critical-speeds", "--vehicle", "aalrt", "--out", name + ".csv"], capsys
    )
    assert code == 2


@pytest.mark.skipif(not Path("/sys").is_dir(), reason="no /sys on this machine")
def test_permission_denied_folder_is_a_user_error(capsys):
    # /sys refuses new files even to root (EACCES); /proc has no such entry (ENOENT)
    if os.access("/sys", os.W_OK) and _can_create("/sys"):
        pytest.skip("/sys is writable here")
    for target in ("/sys/rideq-test.nc", "/proc/rideq-test.nc"):
        code, _, err = run_main(["sweep", *FAST, "--out", target], capsys)
        assert_user_error(code, err, target)
        assert not os.path.lexists(target)


def _can_create(folder: str) -> bool:
    try:
        fd = os.open(os.path.join(folder, ".rideq-probe"), os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except OSError:
        return False
    os.close(fd)
    os.unlink(os.path.join(folder, ".rideq-probe"))
    return True


# ---------------------------------------------- read-only and full file systems
def _unshare_available() -> bool:
    if shutil.which("unshare") is None or sys.platform != "linux":
        return False
    r = subprocess.run(
        ["unshare", "-rm", "sh", "-c", "d=$(mktemp -d) && mount -t tmpfs tmpfs $d && umount $d"],
        capture_output=True,
    )
    return r.returncode == 0


needs_mount = pytest.mark.skipif(
    not _unshare_available(), reason="unshare -rm / tmpfs mounts are not allowed here"
)


def _in_mount_namespace(tmp: Path, mount_opts: str, argv: list[str]) -> subprocess.CompletedProcess:
    """Mount a tmpfs with ``mount_opts`` at ``tmp/mnt`` in a private mount namespace, run
    ``rideq ARGV`` in ``tmp``, then print the mount's listing after ``@@``."""
    (tmp / "mnt").mkdir()
    rideq = " ".join([sys.executable, "-m", "rideq", *map(_q, argv)])
    script = (
        f"mount -t tmpfs -o {mount_opts} tmpfs mnt || exit 99; {rideq}; rc=$?; "
        "echo @@; ls -A mnt; exit $rc"
    )
    return subprocess.run(
        ["unshare", "-rm", "sh", "-c", script],
        cwd=tmp,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )


def _q(s: str) -> str:
    return "'" + s.replace("'", "'\\''") + "'"


@needs_mount
def test_read_only_file_system_exit_2_nothing_left(tmp_path):
    r = _in_mount_namespace(
        tmp_path, "ro", ["sweep", *FAST, "--out", "ok.nc", "--report", "mnt/r.html", "--quiet"]
    )  # --quiet: the error is the one line, with no stage line of the finished sweep
    assert r.returncode == 2, r.stderr
    assert_user_error(r.returncode, r.stderr, "mnt/r.html", "Read-only file system")
    assert r.stdout.split("@@")[1].split() == []
    assert not (tmp_path / "ok.nc").exists()  # the finished .nc is not left behind


@needs_mount
@pytest.mark.parametrize("where", ["out", "report"])
def test_full_file_system_exit_2_nothing_left(tmp_path, where):
    # 64 KiB: the locks fit; the netCDF (about 400 kB) or the HTML report (figures) does not
    if where == "out":
        argv = ["sweep", "--speeds", "100:300:10", "--fmax", "20", "--out", "mnt/x.nc",
                "--report", "r.html", "--quiet"]  # fmt: skip
    else:
        argv = ["sweep", *FAST, "--out", "x.nc", "--report", "mnt/r.html", "--quiet"]
    r = _in_mount_namespace(tmp_path, "size=64k", argv)
    assert_user_error(r.returncode, r.stderr, "mnt/", "No space left on device")
    assert r.stdout.split("@@")[1].split() == []  # no temporary, no lock
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mnt"]  # nor the finished .nc


# ------------------------------------------------------------------ concurrency
def _wait_for(pred, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.02)
    return False


HELD_RUN = textwrap.dedent(
    """
    import pathlib, sys, time
    import rideq.speedsweep as s
    from rideq.cli import main

    go, orig = pathlib.Path(sys.argv[1]), s.sweep

    def held(*a, **k):  # the first run waits, its output reserved, until told to go on
        while not go.exists():
            time.sleep(0.01)
        return orig(*a, **k)

    s.sweep = held
    sys.exit(main(sys.argv[2:]))
    """
)


def test_two_runs_on_one_out_one_is_refused(tmp_path):
    argv = ["sweep", *FAST, "--out", "same.nc"]
    folder, go = tmp_path / "run", tmp_path / "go"
    folder.mkdir()
    a = subprocess.Popen(
        [sys.executable, "-c", HELD_RUN, str(go), *argv],
        cwd=folder,
        env=cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert _wait_for(lambda: (folder / ".same.nc.rideq-lock").exists())
        b = spawn(argv, folder)  # started while the first run is under way
        b_out, b_err = b.communicate(timeout=120)
        go.touch()
        a_out, a_err = a.communicate(timeout=120)
    finally:
        a.kill()
    assert a.returncode == 0, a_err
    assert "wrote same.nc" in a_out
    assert_user_error(b.returncode, b_err, "same.nc", "another rideq run")
    assert "wrote" not in b_out
    assert sorted(p.name for p in folder.iterdir()) == ["same.nc"]
    import xarray as xr

    assert xr.load_dataset(folder / "same.nc").sizes["speed"] == 1


def test_two_runs_with_the_default_name_both_succeed(tmp_path):
    folder, go = tmp_path / "run", tmp_path / "go"
    folder.mkdir()
    (folder / "sweep-1.nc").mkdir()  # an entry of that name, not a file: skipped
    a = subprocess.Popen(
        [sys.executable, "-c", HELD_RUN, str(go), "sweep", *FAST],
        cwd=folder, env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert _wait_for(lambda: (folder / ".sweep.nc.rideq-lock").exists())
        b_out, b_err = spawn(["sweep", *FAST], folder).communicate(timeout=120)
        go.touch()
        a_out, a_err = a.communicate(timeout=120)
    finally:
        a.kill()
    assert a.returncode == 0 and "wrote sweep.nc" in a_out, a_err
    assert "wrote sweep-2.nc" in b_out, b_err  # the next free default name
    assert sorted(p.name for p in folder.iterdir()) == ["sweep-1.nc", "sweep-2.nc", "sweep.nc"]


# ---------------------------------------------------------------------- signals
def test_sigterm_during_a_sweep_leaves_nothing(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    p = subprocess.Popen(  # held inside the sweep, both outputs reserved
        [
            sys.executable,
            "-c",
            HELD_RUN,
            str(tmp_path / "never"),
            "sweep",
            *FAST,
            "--out",
            "s.nc",
            "--report",
            "s.html",
        ],
        cwd=folder,
        env=cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert _wait_for(lambda: (folder / ".s.html.rideq-lock").exists())
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 128 + signal.SIGTERM
    assert err.strip().splitlines() == ["rideq: terminated by SIGTERM (no output file was written)"]
    assert list(folder.iterdir()) == []


SLOW_WRITER = textwrap.dedent(
    """
    import sys, time
    from rideq._fileio import OutputSet, atomic_write

    def slow(tmp):
        with open(tmp, "w") as fh:
            for i in range(int(sys.argv[2])):
                fh.write("x" * 1000 + "\\n"); fh.flush(); time.sleep(0.01)
                if i == 0:
                    print("writing", flush=True)

    outs = OutputSet()
    outs.add("--out", sys.argv[1])
    try:
        with outs:
            atomic_write(sys.argv[1], slow)
    except BaseException as exc:
        sys.exit(128 + getattr(exc, "signum", 2))
    """
)


def run_slow_writer(folder: Path, sig: int | None, delay: float, lines: int = 200):
    """Write ``out.txt`` slowly through the output layer; send ``sig`` after ``delay`` s."""
    p = subprocess.Popen(
        [sys.executable, "-c", SLOW_WRITER, "out.txt", str(lines)],
        cwd=folder,
        env=cli_env(),
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout.readline().strip() == "writing"
        if sig is not None:
            time.sleep(delay)
            p.send_signal(sig)
        p.wait(timeout=60)
    finally:
        p.kill()
    return p.returncode


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_signal_during_a_long_write_leaves_no_temporary(tmp_path, sig):
    code = run_slow_writer(tmp_path, sig, 0.2)
    assert code == 128 + sig
    assert list(tmp_path.iterdir()) == []


def test_sigkill_leftovers_are_removed_by_the_next_run(tmp_path, capsys, monkeypatch):
    code = run_slow_writer(tmp_path, signal.SIGKILL, 0.2)
    assert code == -signal.SIGKILL
    left = sorted(p.name for p in tmp_path.iterdir())
    assert len(left) == 2 and ".out.txt.rideq-lock" in left  # the lock and the temporary
    from rideq._fileio import write_text_atomic

    write_text_atomic(tmp_path / "out.txt", "done\n")  # the dead run's lock is stale
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


# --------------------------------------------------------------- stdout, faults
def test_closed_stdout_is_a_quiet_exit(tmp_path):
    r, w = os.pipe()
    os.close(r)  # `rideq list | head -1` after head has gone
    p = subprocess.run(
        [sys.executable, "-m", "rideq", "list"],
        stdout=w,
        stderr=subprocess.PIPE,
        env=cli_env(),
        cwd=tmp_path,
        text=True,
        timeout=60,
    )
    os.close(w)
    assert p.returncode == 0
    assert p.stderr == ""


def test_internal_faults_are_reported_as_bugs(work, capsys, monkeypatch):
    import rideq.speedsweep

    def broken(*a, **k):
        raise ValueError("an internal fault")

    monkeypatch.setattr(rideq.speedsweep, "sweep", broken)
    code, _, err = run_main(["sweep", *FAST, "--out", "x.nc"], capsys)
    assert code == 1 and "internal error" in err and "Traceback" in err

    def bad_fd(*a, **k):
        raise OSError(errno.EBADF, "Bad file descriptor")

    monkeypatch.setattr(rideq.speedsweep, "sweep", bad_fd)
    code, _, err = run_main(["sweep", *FAST, "--out", "x.nc"], capsys)
    assert code == 1 and "internal error" in err
    assert snapshot(work) == {}


# --------------------------------------------------------------- --figures DIR
def test_report_figures_are_outputs_of_the_command(work, capsys):
    code, _, err = run_main(["sweep", *FAST, "--out", "s.nc"], capsys)
    assert code == 0, err
    code, _, err = run_main(["report", "s.nc", "--out", "r.html", "--figures", "figs"], capsys)
    assert code == 0, err
    figs = sorted(p.name for p in (work / "figs").iterdir())
    assert "comfort.png" in figs and not [f for f in figs if f.startswith(".")]
    before = snapshot(work)
    code, _, err = run_main(["report", "s.nc", "--out", "r2.html", "--figures", "figs"], capsys)
    assert_user_error(code, err, "--figures", "the file exists")  # figures are not replaced
    assert snapshot(work) == before  # nor the report written, nor a temporary left
    code, _, err = run_main(
        ["report", "s.nc", "--out", "r2.html", "--figures", "figs", "--force"], capsys
    )
    assert code == 0, err
    assert sorted(p.name for p in (work / "figs").iterdir()) == figs
