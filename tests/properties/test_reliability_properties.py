"""Property-based tests of issue 14 (hypothesis): random vehicle parameters over
the full accepted range, random output-path collisions, random signals during
writes.  Reproducible (``derandomize=True``) and bounded; the counts are in
docs/reliability.md."""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_properties import bounded as _bounded  # the suite's reproducible settings

import rideq
from rideq._validate import MAGNITUDE
from rideq.analysis.stability import sweep_flags
from rideq.cli import _declare_outputs, build_parser, main
from rideq.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
COUNTS: Counter[str] = Counter()


def bounded(n: int):
    """The suite's settings; the fixtures here hold no per-example state."""
    base = _bounded(n)
    return settings(
        base,
        suppress_health_check=[*base.suppress_health_check, HealthCheck.function_scoped_fixture],
    )


# ------------------------------------------- 1. the full accepted parameter range
BEAM_PARAMS = ("mc", "Ic", "EI", "mb", "Ib", "mw", "kp", "cp", "ks", "cs", "kh")
VEH = rideq.load_vehicle("shinkansen100")
F = np.linspace(0.5, 25.0, 50)


@bounded(25)
@given(
    changes=st.dictionaries(
        st.sampled_from([k for k in BEAM_PARAMS if k in VEH.params]),
        st.floats(np.log10(MAGNITUDE[0]), np.log10(MAGNITUDE[1])).map(lambda e: 10.0**e),
        min_size=1,
        max_size=3,
    ),
    speed=st.floats(20.0, 350.0),
)
def test_any_accepted_vehicle_passes_its_check_or_is_flagged(changes, speed):
    try:
        veh = VEH.with_changes(**changes)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            ds = rideq.sweep(veh, "german-low", speed_kmh=[speed], frequency=F)
    except InputError:  # refused up front (e.g. a family check): fine, and counted
        COUNTS["full-range vehicles (refused)"] += 1
        return
    flagged = np.zeros(ds.sizes["speed"], dtype=bool)
    for fl in sweep_flags(ds, veh):
        flagged |= fl.rows
    psd = ds.psd.values
    for i in range(ds.sizes["speed"]):
        passes = bool(ds.stable.values[i]) and np.all(np.isfinite(psd[i])) and np.all(psd[i] >= 0)
        if "accurate" in ds.variables:
            passes = passes and bool(ds.accurate.values[i])
        assert passes or flagged[i], (changes, speed)
        if not passes:
            assert not np.any(np.isfinite(psd[i])) or flagged[i]
    COUNTS["full-range vehicles (flagged)" if flagged.any() else "full-range vehicles (pass)"] += 1


# ------------------------------------------------- 2. random output-path collisions
POOL = ["a.nc", "./a.nc", "sub/../a.nc", "a.html", "t.csv", "veh.toml", "alias.toml",
        "existing.csv", "folder", "fifo", "dangling", "deep/none/x.csv", "file/x.csv",
        ""]  # fmt: skip


def _oracle(folder: Path, outputs: dict[str, str], inputs: list[str], force: bool) -> bool:
    """True if this set of outputs must be refused (an independent statement of the rules)."""
    real = {}
    for opt, name in outputs.items():
        if not name:
            continue
        p = folder / name
        key = os.path.realpath(p.parent) + "/" + p.name
        if key in real.values():
            return True  # two outputs, one file
        real[opt] = key
        if not p.parent.is_dir():
            return True
        if any(os.path.realpath(p) == os.path.realpath(folder / i) for i in inputs):
            return True  # an input file
        if os.path.lexists(p):
            if not p.exists() or not p.is_file():
                return True  # dangling link, folder, FIFO
            if not force:
                return True
    return False


@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    d = tmp_path_factory.mktemp("arena")
    (d / "sub").mkdir()
    (d / "veh.toml").write_text(rideq.load_vehicle("aalrt").path.read_text())
    os.symlink("veh.toml", d / "alias.toml")
    (d / "existing.csv").write_text("keep\n")
    (d / "folder").mkdir()
    os.mkfifo(d / "fifo")
    os.symlink("nowhere", d / "dangling")
    (d / "file").write_text("a file")
    return d


def _snapshot(folder: Path):
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink():
            out[str(p)] = "link"
        elif p.is_file():
            out[str(p)] = p.read_bytes()
    return out


@bounded(150)
@given(
    command=st.sampled_from(["sweep", "critical-speeds"]),
    first=st.sampled_from(POOL),
    second=st.sampled_from(POOL),
    force=st.booleans(),
)
def test_random_output_collisions_refused_exactly_when_the_rules_say(
    arena, monkeypatch, capsys, command, first, second, force
):
    monkeypatch.chdir(arena)
    if command == "sweep":
        argv = ["sweep", "--vehicle", "veh.toml", "--speeds", "300", "--fmax", "5",
                "--out", first, "--report", second]  # fmt: skip
        outs = {"--out": first, "--report": second}
    else:
        argv = ["critical-speeds", "--vehicle", "veh.toml", "--out", first, "--scan-out", second]
        outs = {"--out": first, "--scan-out": second}
    if command == "sweep" and not first:
        outs["--out"] = argv[argv.index("--out") + 1] = "fresh.nc"
    argv += ["--force"] if force else []
    refuse = _oracle(arena, outs, ["veh.toml"], force)
    args = build_parser().parse_args(argv)
    outputs = _declare_outputs(args)
    try:
        with outputs:
            pass  # reserve and release: nothing is written
        refused = False
    except InputError:
        refused = True
    assert refused == refuse, (argv, refuse)
    bad_format = not refused and _format_refused(command, outs)
    if refused or bad_format:  # the whole command: exit 2, one line, the folder untouched
        before = _snapshot(arena)
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert _snapshot(arena) == before
    assert not [p for p in os.listdir(arena) if p.endswith((".tmp", ".rideq-lock"))]
    COUNTS["output collisions (refused)" if refused else "output collisions (accepted)"] += 1
    if bad_format:
        COUNTS["output formats (refused)"] += 1


#: the formats each output option writes, by extension (an independent statement of the
#: rule "the format follows the extension"; .parquet only with pyarrow)
_PARQUET = [".parquet"] if importlib.util.find_spec("pyarrow") else []
WRITES = {
    "sweep": {"--out": [".nc", ".csv", *_PARQUET], "--report": [".html", ".htm"]},
    "critical-speeds": {
        "--out": [".csv", ".md", ".markdown", ".html", ".htm", *_PARQUET],
        "--scan-out": [".csv", *_PARQUET],
    },
}


def _format_refused(command: str, outputs: dict[str, str]) -> bool:
    """True if an output names a format its option does not write (``sweep --out t.csv``
    writes a CSV table, ``--out a.html`` is refused, never HTML under a netCDF name)."""
    return any(
        name and Path(name).suffix.lower() not in WRITES[command][opt]
        for opt, name in outputs.items()
    )


# ------------------------------------------------- 3. random signals during writes
WRITER = textwrap.dedent(
    """
    import sys, time
    from rideq._fileio import OutputSet, atomic_write

    n = int(sys.argv[2])

    def slow(tmp):
        with open(tmp, "w") as fh:
            print("writing", flush=True)
            for i in range(n):
                fh.write("%06d\\n" % i); fh.flush(); time.sleep(0.005)

    outs = OutputSet(force=True)
    for name in sys.argv[1].split(","):
        outs.add("--out", name)
    try:
        with outs:
            for name in sys.argv[1].split(","):
                atomic_write(name, slow)
    except BaseException as exc:
        sys.exit(128 + getattr(exc, "signum", 2))
    """
)


@bounded(12)
@given(
    sig=st.sampled_from([signal.SIGTERM, signal.SIGHUP, signal.SIGINT]),
    delay=st.floats(0.0, 0.25),
    lines=st.integers(1, 40),
    two=st.booleans(),
)
def test_random_signals_during_writes_leave_all_or_nothing(
    tmp_path_factory, sig, delay, lines, two
):
    folder = tmp_path_factory.mktemp("sig")
    names = ["a.txt", "b.txt"] if two else ["a.txt"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen(
        [sys.executable, "-c", WRITER, ",".join(names), str(lines)],
        cwd=folder, env=env, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert p.stdout.readline().strip() == "writing"
        time.sleep(delay)
        p.send_signal(sig)
        p.wait(timeout=60)
    finally:
        p.kill()
    left = sorted(os.listdir(folder))
    if p.returncode in (0, -sig):  # finished (committed) before the signal: all complete
        assert left == names
        for n in names:
            assert (folder / n).read_text().count("\n") == lines
        COUNTS["signals (finished first)"] += 1
    else:
        assert p.returncode == 128 + sig, (p.returncode, left)
        assert left == []  # no file, no temporary, no lock
        COUNTS["signals (interrupted)"] += 1


# ------------------------------ 4. indirect inputs: outputs drawn from every file read
INDIRECT_POOL = ["trk.toml", "table.csv", "veh.toml", "alias.toml", "new.nc", "other.nc"]


@pytest.fixture(scope="module")
def indirect(tmp_path_factory):
    """A vehicle file, a track file and the spectrum table that track file names."""
    d = tmp_path_factory.mktemp("indirect")
    (d / "veh.toml").write_text(rideq.load_vehicle("shinkansen100").path.read_text())
    os.symlink("veh.toml", d / "alias.toml")
    text = (ROOT / "data" / "tracks" / "german-low-tabulated.toml").read_text()
    table = "german-low-tabulated-vertical.csv"
    assert table in text
    (d / "trk.toml").write_text(text.replace(table, "table.csv"))
    (d / "table.csv").write_text((ROOT / "data" / "tracks" / table).read_text())
    return d


@bounded(30)
@given(out=st.sampled_from(INDIRECT_POOL), force=st.booleans())
def test_random_outputs_never_replace_a_file_the_command_reads(
    indirect, monkeypatch, capsys, out, force
):
    """Issue 23: the track's own table was replaced under --force. Every file a sweep
    reads — named on the command line (vehicle, track) or inside one (the table) — is
    an input no output may name, --force or not; a new name is written."""
    monkeypatch.chdir(indirect)
    read = {os.path.realpath(indirect / n) for n in ("trk.toml", "table.csv", "veh.toml")}
    argv = ["sweep", "--vehicle", "veh.toml", "--track", "trk.toml", "--speeds", "300",
            "--fmax", "5", "--df", "0.5", "--out", out, "--quiet"]  # fmt: skip
    argv += ["--force"] if force else []
    exists = os.path.lexists(indirect / out)
    refuse = os.path.realpath(indirect / out) in read or (exists and not force)
    before = _snapshot(indirect)
    code = main(argv)
    err = capsys.readouterr().err
    if refuse:
        assert code == 2 and len(err.strip().splitlines()) == 1, (argv, err)
        assert _snapshot(indirect) == before
    else:
        assert code == 0, (argv, err)
        assert (indirect / out).stat().st_size > 0
        for n in ("trk.toml", "table.csv", "veh.toml"):
            assert _snapshot(indirect)[str(indirect / n)] == before[str(indirect / n)]
        (indirect / out).unlink()
    COUNTS["indirect inputs (refused)" if refuse else "indirect inputs (written)"] += 1


# ----------------------------------------------- 5. random hostile Dataset attributes
HOSTILE = st.one_of(
    st.integers(-(2**62), 2**62),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=40),
    st.sampled_from(["{", "[]", '{"name": 1}', '{"family": "coach37"}', "null", "1e999",
                     '{"name": "x", "file": "/etc/passwd", "text": "x"}', "[" * 3000,
                     "\x1b[2J", "$\\undefinedmacro{$", "/etc/passwd"]),  # fmt: skip
    st.lists(st.integers(0, 9), min_size=1, max_size=4),
)
KEYS = ["vehicle_definition", "track_definition", "vehicle", "track", "standard",
        "unresolved_modes_hz", "undamped_modes_hz", "title"]  # fmt: skip


@pytest.fixture(scope="module")
def small_sweep():
    return rideq.sweep(
        rideq.load_vehicle("aalrt"), "german-low", speed_kmh=[120.0], frequency=np.arange(1, 8, 1.0)
    )


@bounded(16)
@given(key=st.sampled_from(KEYS), value=HOSTILE)
def test_random_hostile_attributes_are_refused_or_reported_never_a_crash(
    small_sweep, tmp_path_factory, key, value
):
    """A tampered sweep file: open_sweep refuses it with one InputError naming the file,
    or the report is written — never another exception."""
    from rideq.report.command import open_sweep, write_sweep_report

    d = tmp_path_factory.mktemp("hostile")
    ds = small_sweep.copy()
    ds.attrs[key] = np.asarray(value) if isinstance(value, list) else value
    try:
        ds.to_netcdf(d / "h.nc")
    except (ValueError, TypeError, RuntimeError, OverflowError):
        COUNTS["hostile attributes (not storable)"] += 1
        return
    try:
        back = open_sweep(d / "h.nc")
    except InputError as exc:
        assert "h.nc" in str(exc) and "\n" not in str(exc).strip()
        COUNTS["hostile attributes (refused)"] += 1
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_sweep_report(back, path=d / "h.html")
    html = (d / "h.html").read_text()
    assert "\x1b" not in html and "root:" not in html  # nothing quoted from a local file
    COUNTS["hostile attributes (reported)"] += 1


def test_zz_report_counts(capsys):
    with capsys.disabled():
        for k, v in sorted(COUNTS.items()):
            print(f"\n  {k:<36} {v}", end="")
        print()
