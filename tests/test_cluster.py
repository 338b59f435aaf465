"""rideq._cluster: the clients of parameter studies and calibration fleets."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rideq._cluster import resolve_client
from rideq.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def test_none_and_a_client_pass_through():
    sentinel = object()
    for c in (None, sentinel):
        got, close = resolve_client(c)
        assert got is c
        close()  # a no-op: the caller's client stays open


def test_a_malformed_address_is_an_input_error_naming_it():
    pytest.importorskip("dask.distributed")
    with pytest.raises(InputError, match="'tcp:/nowhere'"):
        resolve_client("tcp:/nowhere")


@pytest.mark.slow
def test_local_workers_keep_glibc_malloc_trimming():
    """Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536, which fixed glibc's mmap
    threshold and made a record's calibration 1.5x slower in a worker: the workers
    rideq starts do not have it (they inherit this process's value, if any)."""
    pytest.importorskip("dask.distributed")
    client, close = resolve_client("local")
    try:
        env = client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
    finally:
        close()
    assert env and set(env.values()) == {os.environ.get("MALLOC_TRIM_THRESHOLD_")}


@pytest.mark.slow
def test_cli_fleet_on_a_local_cluster_equals_one_after_the_other(tmp_path):
    """`rideq calibrate A B --fleet --scheduler local`: the same JSON as without it."""
    pytest.importorskip("dask.distributed")
    recs = [
        str(ROOT / "data" / "measured" / f"{n}.csv")
        for n in ("none_shinkansen100_300", "bushing_aalrt_120")
    ]
    out = {}
    for name, extra in (("here", []), ("local", ["--scheduler", "local"])):
        js = tmp_path / f"{name}.json"
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "rideq",
                "calibrate",
                *recs,
                "--fleet",
                "--json",
                str(js),
                "--quiet",
                *extra,
            ],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=600,
            env=dict(os.environ, PYTHONPATH=str(ROOT)),
        )
        assert proc.returncode == 0, proc.stderr
        out[name] = json.loads(js.read_text())
    assert out["here"] == out["local"]
    assert [d["verdict"] for d in out["here"]] == ["explained", "effect"]
