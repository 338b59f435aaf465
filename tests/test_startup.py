"""Start-up: the command line imports nothing heavy (module inspection, not timing)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("matplotlib", "scipy.optimize", "scipy.stats", "scipy.integrate", "dask", "netCDF4")


def modules_after(code: str) -> set[str]:
    """The modules a fresh interpreter holds after running ``code``."""
    probe = (
        f"{code}\nimport json, sys\nsys.__stdout__.write('\\n' + json.dumps(sorted(sys.modules)))"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=env, cwd=ROOT, check=True
    )
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def heavy(mods: set[str]) -> list[str]:
    return sorted(m for m in mods if any(m == h or m.startswith(h + ".") for h in HEAVY))


def test_importing_the_cli_pulls_nothing_heavy():
    mods = modules_after("import rideq.cli")
    assert heavy(mods) == []
    assert "xarray" not in mods and "pandas" not in mods


@pytest.mark.parametrize("argv", [["list"], ["--help"]])
def test_list_and_help_import_no_scipy_xarray_or_matplotlib(argv):
    code = (
        "import contextlib, io, rideq.cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        rideq.cli.main({argv!r})\n"
        "    except SystemExit:\n"
        "        pass"
    )
    mods = modules_after(code)
    assert heavy(mods) == []
    assert not {"scipy", "xarray", "pandas"} & mods, sorted({"scipy", "xarray", "pandas"} & mods)


def test_lazy_packages_still_export_their_names():
    import rideq.analysis as ra
    import rideq.comfort as rc
    import rideq.track as rt

    assert callable(rc.n_mv) and callable(rc.weighting) and callable(rc.third_octave_rms)
    assert callable(ra.critical_speed) and callable(rt.synthesize_profile)
    for pkg in (ra, rc, rt):
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, (pkg.__name__, name)


@pytest.mark.parametrize("preset", [None, "2"])
def test_the_cli_runs_blas_on_one_thread_unless_the_user_says(preset):
    """Importing the command sets OPENBLAS/OMP/MKL threads to 1 before numpy loads, and
    keeps a value the user set; numpy's OpenBLAS then reports that many threads."""
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    if preset:
        env["OPENBLAS_NUM_THREADS"] = preset
    code = (
        "import os, rideq.cli, numpy as np\n"
        "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])\n"
        "cfg = np.show_config(mode='dicts')\n"
        "print(cfg['Build Dependencies']['blas']['name'])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    assert out[0] == (preset or "1") and out[1] == "1"
    if out[2] == "scipy-openblas":  # the wheels' OpenBLAS: ask it how many threads it runs
        code = "import rideq.cli, numpy, ctypes, glob, os\n" + (
            "lib = glob.glob(os.path.join(os.path.dirname(numpy.__file__), os.pardir,"
            " 'numpy.libs', '*openblas*'))[0]\n"
            "print(getattr(ctypes.CDLL(lib), 'scipy_openblas_get_num_threads64_')())"
        )
        got = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        assert got.stdout.strip() == (preset or "1")
