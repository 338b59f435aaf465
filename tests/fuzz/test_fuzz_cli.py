"""Fuzzing the ``rideq`` command with random argument strings (issue 9, item 5).

Each case runs :func:`rideq.cli.main` in-process, in a fresh folder holding
inputs (a shipped or randomly corrupted vehicle TOML, a track TOML and CSV, a
10-s measurement CSV with its sidecar, a small valid sweep netCDF and a
garbage one, files that already exist under output names, a sub-folder),
with a sub-command and random option values — valid, invalid, absent paths,
folders, existing files, non-numbers, nan/inf, empty strings, unknown options.

The contract checked on every case:

* the exit code is 0 or 2 (``SystemExit`` from argparse only with 0 or 2);
  never an internal error (code 1, which prints a traceback);
* on code 2: exactly one line on stderr, no traceback, no warning, and the
  folder is byte-for-byte unchanged (no new, partial or altered file);
* on code 0: the only new or changed files are the outputs the command line
  names (or the default names: ``sweep[-N].nc``, ``SWEEP.html``, the
  ``--figures`` folder); a file that existed before changes only with
  ``--force``; no temporary file is left.

Runs are reproducible (``derandomize=True``) and bounded: option pools keep
every computation small (a few speeds, tens of frequency lines); the costly
valid runs (HTML reports, calibration) are a few percent of the cases.  Grid
*size* limits are not fuzzed (see docs/reliability.md).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import io
import itertools
import re
import shutil
import signal
import warnings
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rideq._data import data_dir
from rideq.cli import OUTPUT_OPTIONS, build_parser, main

_spec = importlib.util.spec_from_file_location(
    "_fuzz_corruptions", Path(__file__).with_name("test_fuzz_loaders.py")
)
_loaders = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_loaders)
corrupt_toml, corrupt_csv = _loaders.corrupt_toml, _loaders.corrupt_csv
TOML_OPS, CSV_OPS, edits = _loaders.TOML_OPS, _loaders.CSV_OPS, _loaders.edits

COUNTS: Counter[str] = Counter()
_SERIAL = itertools.count()


# ------------------------------------------------------------------ the folder
@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """The input files every case starts from (copied into a fresh folder per case)."""
    t = tmp_path_factory.mktemp("cli_template")
    record = data_dir("measured", "none_shinkansen100_300.csv")
    lines = record.read_text(encoding="utf-8").splitlines()
    (t / "meas.csv").write_text("\n".join(lines[:2001]) + "\n")  # 10 s at 200 Hz
    shutil.copy(record.with_suffix(".toml"), t / "meas.toml")
    (t / "floor.csv").write_text("\n".join(lines[:2001]) + "\n")
    shutil.copy(record.with_suffix(".toml"), t / "floor.toml")
    shutil.copy(data_dir("tracks", "german-low.toml"), t / "trk.toml")
    shutil.copy(data_dir("tracks", "german-low-tabulated-vertical.csv"), t / "trk.csv")
    with contextlib.chdir(t), contextlib.redirect_stdout(io.StringIO()):
        assert main(["sweep", "--speeds", "200,300", "--fmax", "4", "--df", "0.5",
                     "--out", "sweep.nc"]) == 0  # fmt: skip
    (t / "bad.nc").write_bytes(b"CDF\x01 not really a netCDF file")
    (t / "existing.csv").write_text("keep me\n")
    (t / "existing.html").write_text("<p>keep me</p>\n")
    (t / "sub").mkdir()
    (t / "sub" / "keep.txt").write_text("keep me\n")
    return t


VEHICLE_TEXT = _loaders.VEHICLE_TEXT


# ------------------------------------------------------------------ option pools
def pool(valid: str, invalid: str) -> tuple[list[str], list[str]]:
    """(valid values, invalid values), each given as a '|'-separated string."""
    return valid.split("|"), invalid.split("|")


VEHICLES = pool(
    "shinkansen100|aalrt|diana_etr|icf_gs|veh.toml",
    "missing.toml|tgv||sub|meas.csv|trk.toml|sub/keep.txt|veh.toml/x",
)
TRACKS = pool(
    "german-low|fra-4|chinese-hsr|indian|trk.toml|trk.csv",
    "missing.csv|cobbles||veh.toml|meas.csv|sub|German-Low",
)
SPEEDS = pool(
    "300|100,200|100:300:100|50:60:10|1e-5|1e9",
    "0|-5|fast||:|1:2|300:100:10|100:300:0|nan|inf|100,,200| |1e400|100:inf:10|-inf:10:1|0x10",
)
FMAX = pool("5|2|20|1e308", "0|-1|nan|inf|abc|1e-9|0.01||-inf")
DF = pool("0.5|1|0.25|100", "0|-1|nan|inf|abc||-0")
LOCATIONS = pool(
    "front|centre,rear|3.5|front,2|-12.25| centre ", "roof|,|1e9|nan|0,0,0|(1,2)|inf|front,roof"
)
NC_OUT = pool(  # the format follows the extension: o.csv is a table, o.txt is refused
    "o.nc|sub/o.nc|o.csv|",
    "missing/o.nc|existing.csv|sub|.|sweep.nc|meas.csv|veh.toml|/|sub/|o.txt",
)
HTML_OUT = pool("r.html", "missing/r.html|existing.html|sub||r.txt|meas.csv")
TABLE_OUT = pool("t.csv|t.md|t.html", "t.txt|missing/t.csv|existing.csv||sub|noext")
CSV_OUT = pool("t.csv", "t.txt|t.md|missing/t.csv|existing.csv||sub|noext|sweep.nc")
SCAN_OUT = pool("s.csv", "missing/s.csv|existing.csv|sub|")
JSON_OUT = pool("o.json", "missing/o.json|existing.csv|sub|")
SCAN = pool(
    "18:100:40|50:60:5|20:110:30",
    "0:100:10|100:50:10|a:b:c|1:2|nan:100:10|10:inf:10|10:20:0||10:10:1|10:20:30",
)
INTS = pool("1|3|1000", "0|-1|x||2.5|nan")
MEAS = pool("meas.csv|floor.csv", "bad.csv|missing.csv|meas.toml|veh.toml|sub||trk.csv|sweep.nc")
META = pool("meas.toml", "bad.toml|missing.toml|veh.toml|meas.csv|sub|")
STANDARDS = pool("EN 12299|ISO 2631-1|ISO 2631-4|en12299", "bogus|")
PARAM_SETS = pool("en12299-analyzer-fit|en12299-public-codes|iso8041", "bogus|")
BANDS = pool("0.5:20|1:10", "20:1|x|0:5|-1:5|nan:5|1:inf||1:2:3|5:5")
EFFECTS = pool("suspended_mass|passengers|seat,carbody_mode", "bogus|,|suspended_mass,bogus")
SEGMENT = pool("1|2|8", "0|-1|nan|inf|1e9|x||1e-9")
SWEEP_NC = pool("sweep.nc", "bad.nc|missing.nc|meas.csv|veh.toml|sub|")
PSD_SPEEDS = pool("200|200,300", "0|-1|x||nan|1e9")
FIGURES = pool("figs", "missing/figs|existing.csv|")
FORMATS = pool("png|svg", "pdf|")
JUNK = ["--bogus", "-x", "--", "", "ü", "-", "--force", "--help", "--version", "--out", "-h",
        "--fmax=1"]  # fmt: skip

COMMANDS = {
    "sweep": {
        "--vehicle": VEHICLES, "--track": TRACKS, "--locations": LOCATIONS,
        "--out": NC_OUT, "--report": HTML_OUT,
    },
    "critical-speeds": {
        "--modes": INTS, "--orders": INTS, "--out": TABLE_OUT,
        "--scan-out": SCAN_OUT,
    },
    "report": {
        "--out": HTML_OUT, "--vehicle": VEHICLES, "--psd-speeds": PSD_SPEEDS,
        "--figures": FIGURES, "--format": FORMATS,
    },
    "comfort": {
        "--meta": META, "--out": NC_OUT, "--standard": STANDARDS,
        "--parameter-set": PARAM_SETS, "--fmax": FMAX, "--report": HTML_OUT,
    },
    "calibrate": {
        "--meta": META, "--input": MEAS, "--json": JSON_OUT, "--report": HTML_OUT,
        "--band": BANDS, "--segment": SEGMENT,
    },
    "compare": {"--out": CSV_OUT, "--report": HTML_OUT},
    "list": {},
}  # fmt: skip
#: options always given (values drawn from pools of small valid and invalid values)
#: so that no case runs the costly defaults (21 speeds x 1600 lines, a 79-speed scan,
#: a calibration over every effect)
REQUIRED = {
    "sweep": {"--speeds": SPEEDS, "--fmax": FMAX, "--df": DF},
    "critical-speeds": {"--vehicle": VEHICLES, "--speeds": SCAN},
    "calibrate": {"--effects": EFFECTS},
}
#: positional arguments
POSITIONAL = {
    "report": [SWEEP_NC],
    "compare": [SWEEP_NC, SWEEP_NC],
    "comfort": [MEAS],
    "calibrate": [MEAS, MEAS],
}
#: the cheap cases (tens of milliseconds each) ...
CHEAP_COMMANDS = ["sweep"] * 5 + ["critical-speeds"] * 3 + ["comfort"] * 3 + ["list", "nonsense"]
#: ... and the costly ones, fuzzed separately with fewer cases: an HTML report (sweep
#: --report, report) or a calibration takes a second or two when the inputs are valid
COSTLY_COMMANDS = ["sweep", "report", "compare", "calibrate"]


def value(draw, choices: tuple[list[str], list[str]], odds: int = 3) -> str:
    """A valid value with probability odds/(odds + 1) (so that many runs get far), else an
    invalid one."""
    valid, invalid = choices
    # (hypothesis favours the first element of sampled_from: the valid side)
    pick_valid = draw(st.sampled_from([True] * odds + [False]))
    return draw(st.sampled_from(valid if pick_valid else invalid))


@st.composite
def command_lines(draw, costly: bool = False):
    """A command line: a cheap sub-command with random options, or (``costly``) one of
    the HTML-report and calibration runs."""
    cmd = draw(st.sampled_from(COSTLY_COMMANDS if costly else CHEAP_COMMANDS))
    argv = [cmd]
    for i, choices in enumerate(POSITIONAL.get(cmd, [])):
        if i == 0 or draw(st.integers(0, 3)) == 0:
            argv.append(value(draw, choices))
    for opt, choices in REQUIRED.get(cmd, {}).items():
        argv += [opt, value(draw, choices)]
    if costly and cmd == "sweep":
        argv += ["--report", value(draw, HTML_OUT)]
    options = {k: v for k, v in COMMANDS.get(cmd, {}).items() if k != "--report" or costly}
    chosen = (
        draw(st.lists(st.sampled_from(sorted(options)), max_size=4, unique=True)) if options else []
    )
    for opt in chosen:
        argv += [opt, value(draw, options[opt])]
    if draw(st.sampled_from([False] * 5 + [True])):  # a stray token somewhere
        pos = draw(st.integers(0, len(argv)))
        argv.insert(pos, draw(st.sampled_from(JUNK)))
    if cmd != "list" and draw(st.sampled_from([False, False, False, True])):
        argv.append("--force")
    return argv


# ------------------------------------------------------------------ running and checking
def _snapshot(folder: Path) -> dict[str, str]:
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        out[rel] = "<dir>" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


CASE_TIMEOUT_S = 60.0
"""A case running longer than this fails (instead of hanging CI)."""


class CaseTimeout(BaseException):
    """Raised by the alarm: a BaseException, so main()'s internal-error handler lets it by."""


@contextlib.contextmanager
def _time_limit(seconds: float, argv):
    if not hasattr(signal, "setitimer"):  # not on Windows
        yield
        return

    def alarm(signum, frame):
        raise CaseTimeout(f"{argv} ran longer than {seconds:g} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run_cli(argv: list[str], folder: Path):
    """main(argv) in ``folder``: (code, stdout, stderr, warnings)."""
    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.chdir(folder),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        warnings.catch_warnings(record=True) as caught,
        _time_limit(CASE_TIMEOUT_S, argv),
    ):
        warnings.simplefilter("always")
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse: --help, --version, usage errors
            code = exc.code
    return code, out.getvalue(), err.getvalue(), caught


def allowed_outputs(argv: list[str]) -> tuple[set[str], list[re.Pattern], bool]:
    """Paths a successful run may write, patterns of default names, and --force."""
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            args = build_parser().parse_args(argv)
    except SystemExit:  # --help / --version: nothing may be written
        return set(), [], False
    named = {str(Path(v)) for d in OUTPUT_OPTIONS if (v := getattr(args, d, None))}
    patterns = []
    if args.command == "sweep" and args.out is None:
        patterns.append(re.compile(r"sweep(-\d+)?\.nc"))
    if args.command == "report":
        if not args.out:
            named.add(str(Path(args.sweep).with_suffix(".html")))
        if args.figures:
            patterns.append(re.compile(re.escape(str(Path(args.figures))) + r"(/.*)?"))
    return named, patterns, bool(getattr(args, "force", False))


def check_case(argv: list[str], folder: Path) -> int:
    before = _snapshot(folder)
    code, out, err, caught = run_cli(argv, folder)
    after = _snapshot(folder)
    assert code in (0, 2), f"exit code {code!r} for {argv}\nstderr:\n{err}"
    assert "Traceback" not in err, f"traceback for {argv}:\n{err}"
    left = [p for p in after if p.endswith((".tmp", ".rideq-lock"))]
    assert not left, f"temporary or lock left: {after}"
    if code == 2:
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1, f"{argv}: stderr is not one line:\n{err}"
        assert not caught, f"{argv}: warnings besides the error: {[str(w.message) for w in caught]}"
        assert after == before, f"{argv}: exit 2 but files changed: {_diff(before, after)}"
        return code
    named, patterns, force = allowed_outputs(argv)
    for path, digest in after.items():
        if before.get(path) == digest:
            continue
        ok = path in named or any(p.fullmatch(path) for p in patterns)
        assert ok, f"{argv}: wrote {path!r}, which the command line does not name"
        if path in before and before[path] != "<dir>":
            assert force, f"{argv}: replaced the existing {path!r} without --force"
    assert set(before) <= set(after), f"{argv}: deleted {set(before) - set(after)}"
    return code


def _diff(before, after):
    return {
        p: (before.get(p), after.get(p))
        for p in set(before) | set(after)
        if before.get(p) != after.get(p)
    }


# ------------------------------------------------------------------ the fuzz test
def _fuzz_settings(n: int):
    return settings(
        max_examples=n,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def run_case(template, argv, vehicle, corruption, meas_corruption, label=""):
    """Make a fresh folder (inputs corrupted as drawn), run and check the command line."""
    folder = template.parent / f"cli_case_{next(_SERIAL)}"
    shutil.copytree(template, folder)
    text = VEHICLE_TEXT[vehicle]
    (folder / "veh.toml").write_bytes(
        text.encode() if corruption is None else corrupt_toml(text, corruption)
    )
    meas = (template / "meas.csv").read_text()
    (folder / "bad.csv").write_bytes(corrupt_csv(meas, meas_corruption or [("cell", 5, 2)]))
    side = (folder / "meas.toml").read_text()
    (folder / "bad.toml").write_bytes(corrupt_toml(side, corruption or [("value", 2, 4)]))
    code = check_case(argv, folder)
    cmd = next((a for a in argv if a in COMMANDS or a == "nonsense"), "(no command)")
    COUNTS[f"{cmd}{label}: exit {code}"] += 1
    shutil.rmtree(folder)


INPUTS = {
    "vehicle": st.sampled_from(sorted(VEHICLE_TEXT)),
    "corruption": st.none() | edits(TOML_OPS, 2),
    "meas_corruption": st.none() | st.none() | edits(CSV_OPS, 2),
}


@_fuzz_settings(400)
@given(argv=command_lines(), **INPUTS)
def test_fuzz_cli(template, argv, vehicle, corruption, meas_corruption):
    run_case(template, argv, vehicle, corruption, meas_corruption)


@_fuzz_settings(16)
@given(argv=command_lines(costly=True), **INPUTS)
def test_fuzz_cli_reports_and_calibration(template, argv, vehicle, corruption, meas_corruption):
    run_case(template, argv, vehicle, corruption, meas_corruption, " (costly)")


# ------------------------------------------------------------------ fixed regression cases
REGRESSIONS = [
    # found by the loader fuzz; each must be exit 2 with one line naming the file
    ["sweep", "--vehicle", "seating_array.toml", "--speeds", "300", "--fmax", "2", "--df", "1"],
    ["sweep", "--vehicle", "n_modes.toml", "--speeds", "300", "--fmax", "2", "--df", "1"],
    ["sweep", "--vehicle", "tiny_mass.toml", "--speeds", "300", "--fmax", "2", "--df", "1"],
    ["sweep", "--track", "latin1.toml", "--speeds", "300", "--fmax", "2", "--df", "1"],
    ["sweep", "--track", "latin1.csv", "--speeds", "300", "--fmax", "2", "--df", "1"],
    ["sweep", "--track", "overflow.toml", "--speeds", "300", "--fmax", "2", "--df", "1"],
    ["calibrate", "short.csv", "--effects", "seat"],
    ["comfort", "short.csv"],
]
#: found by the CLI fuzz and its stress runs; the regression is exit 2, one line, no new file
CLI_REGRESSIONS = [
    ["sweep", "--speeds", "300", "--fmax", "1e308", "--df", "0.5"],  # OverflowError, exit 1
    ["sweep", "--speeds", "300", "--fmax", "5", "--df", "1e-9"],  # 5e9 lines: memory
    ["critical-speeds", "--vehicle", "icf_gs", "--speeds", "1:1e7:1"],  # 1e7 eigen-analyses
    ["report", "sweep.nc", "--out", "r.html", "--psd-speeds", "1e9", "--figures", "figs"],
    ["comfort", "meas.csv", "--out", "sub", "--force"],  # the comfort command gets it right
]
#: found by the CLI stress run: these must succeed (exit 0), within the case time limit
CLI_REGRESSIONS_OK = [
    # one speed below 5 km/h: the PSD map's speed axis reached below 0 and the
    # wheelbase-zero lines f = kV were drawn without end (an endless loop)
    ["sweep", "--speeds", "3", "--fmax", "2", "--df", "1", "--out", "", "--report", "r.html"],
    ["sweep", "--speeds", "1e-5", "--fmax", "2", "--df", "1", "--out", "o.nc"],
]
#: an output path that is a folder, with --force, was an internal error (exit 1, a
#: traceback from os.replace), and sweep --report SUB left the finished sweep.nc behind;
#: fixed in rideq/cli.py (_protect_outputs) and rideq/_fileio.py (atomic_write)
FOLDER_AS_OUTPUT = [
    ["sweep", "--speeds", "300", "--fmax", "2", "--df", "1", "--out", "sub", "--force"],
    ["sweep", "--speeds", "300", "--fmax", "2", "--df", "1", "--out", ".", "--force"],
    ["sweep", "--speeds", "300", "--fmax", "2", "--df", "1", "--report", "sub", "--force"],
    [
        "critical-speeds",
        "--vehicle",
        "icf_gs",
        "--speeds",
        "18:100:40",
        "--scan-out",
        "sub",
        "--force",
    ],
    ["calibrate", "meas.csv", "--effects", "seat", "--json", "sub", "--force"],
]


@pytest.fixture
def regression_folder(template, tmp_path):
    folder = tmp_path / "case"
    shutil.copytree(template, folder)
    sk = VEHICLE_TEXT["shinkansen100"]
    (folder / "seating_array.toml").write_text(sk.replace("[seating]", "[[seating]]"))
    (folder / "n_modes.toml").write_text(
        VEHICLE_TEXT["aalrt"].replace("n_modes = 2 ", "n_modes = 5 ")
    )
    (folder / "tiny_mass.toml").write_text(sk.replace("mc = 16900.0", "mc = 1e-320"))
    low = data_dir("tracks", "german-low.toml").read_text()
    (folder / "latin1.toml").write_bytes(low.replace("German", "Allemand \xe9").encode("latin-1"))
    (folder / "latin1.csv").write_bytes((folder / "trk.csv").read_bytes() + b"# \xe9\n")
    fra = data_dir("tracks", "fra-4.toml").read_text()
    (folder / "overflow.toml").write_text(re.sub(r"Omega_c = [0-9.]+", "Omega_c = 1e300", fra))
    lines = (folder / "meas.csv").read_text().splitlines()
    (folder / "short.csv").write_text("\n".join(lines[:201]) + "\n")  # 1 s
    shutil.copy(folder / "meas.toml", folder / "short.toml")
    return folder


@pytest.mark.parametrize("argv", REGRESSIONS, ids=[" ".join(a[:3]) for a in REGRESSIONS])
def test_regressions_exit_2_one_line_naming_the_file(regression_folder, argv):
    code, out, err, _ = run_cli(argv, regression_folder)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    name = argv[1] if argv[0] != "sweep" else argv[2]
    assert name in lines[0], lines[0]


@pytest.mark.parametrize(
    "argv",
    CLI_REGRESSIONS + FOLDER_AS_OUTPUT,
    ids=lambda a: " ".join(a),
)
def test_cli_regressions(template, tmp_path, argv):
    folder = tmp_path / "case"
    shutil.copytree(template, folder)
    assert check_case(argv, folder) == 2


@pytest.mark.parametrize("argv", CLI_REGRESSIONS_OK, ids=lambda a: " ".join(a))
def test_cli_regressions_succeed(template, tmp_path, argv):
    folder = tmp_path / "case"
    shutil.copytree(template, folder)
    assert check_case(argv, folder) == 0


def test_every_command_is_fuzzed():
    """The pools cover every sub-command the parser knows."""
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) <= set(COMMANDS)


def test_zz_report_counts(capsys):
    if not COUNTS:
        pytest.skip("the CLI fuzz did not run in this session")
    width = max(len(k) for k in COUNTS)
    lines = [f"  {k:<{width}}  {v:5d}" for k, v in sorted(COUNTS.items())]
    with capsys.disabled():
        print("\nCLI fuzz cases:\n" + "\n".join(lines))
        print(f"  {'total':<{width}}  {sum(COUNTS.values()):5d}")
