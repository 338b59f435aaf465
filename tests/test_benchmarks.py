"""The benchmarks still import: a benchmark that names a function the package moved
fails here instead of on the day someone measures (bench_calibrate imported
``default_frequency`` from ``rideq.speedsweep`` after it moved to ``rideq._validate``).

Each script is loaded as a module (with the benchmarks folder on the path, as when run as a
script; its ``if __name__ == "__main__"`` block does not run, so nothing is measured)
and must define ``main``."""

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
SCRIPTS = sorted(BENCH.glob("*.py"))


def test_there_are_benchmarks():
    assert len(SCRIPTS) >= 5


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_benchmark_imports_and_has_main(path, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))  # as when run as a script: siblings import
    spec = importlib.util.spec_from_file_location(f"_bench_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert callable(getattr(mod, "main", None)), f"{path.name} has no main()"
