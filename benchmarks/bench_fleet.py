"""Benchmark: a fleet of records calibrated in-process and on a dask LocalCluster.

Run:  python benchmarks/bench_fleet.py [--records 8] [--workers 1,2] [--json FILE]

The shipped records of ``data/measured`` (every one with a declared vehicle, the
seat/floor pair excluded) are repeated until ``--records`` jobs, then fitted with
:func:`rideq.measure.calibrate.calibrate_fleet` three ways in one run: one after the
other in this process, and on a ``LocalCluster`` of 1 and 2 single-threaded worker
processes.  Reports the wall time, records per hour, the speed-up over in-process and
whether every result is identical to the in-process one (the fits are deterministic;
every process runs BLAS on one thread — rideq's command does, and so do dask's workers:
a product's rounding may depend on the thread count).
The per-record times also give what 1000 and 10⁵ records take (``docs/scale.md``).
A measurement, not a test: nothing here fails on a slow machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import rideq
import rideq.cli  # noqa: F401  one BLAS thread before numpy loads, as the command and the workers
from rideq.measure.calibrate import calibrate_fleet
from rideq.measure.measurement import load_measurement

DATA = Path(__file__).resolve().parents[1] / "data" / "measured"


def jobs(n: int) -> list[dict]:
    """``n`` calibration jobs cycling over the shipped records with a declared vehicle."""
    recs = []
    for csv in sorted(DATA.glob("*.csv")):
        if csv.stem.endswith("_floor") or csv.stem.startswith("seat_"):
            continue  # the seat/floor pair is a transmissibility case, not a fleet record
        m = load_measurement(csv)
        if m.meta.vehicle:
            recs.append(m)
    out = []
    for i in range(n):
        m = recs[i % len(recs)]
        out.append(
            dict(
                spectra=m.spectra,
                vehicle=rideq.load_vehicle(m.meta.vehicle),
                track=rideq.load_track(m.meta.track),
            )
        )
    return out


def _key(results) -> list[str]:
    return [json.dumps(r.as_dict(), sort_keys=True, default=str) for r in results]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--records", type=int, default=8)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    work = jobs(a.records)
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "records": a.records,
    }
    t0 = time.perf_counter()
    ref = calibrate_fleet(work, None)
    t_in = time.perf_counter() - t0
    out["in_process"] = {"wall_s": t_in, "records_per_hour": 3600 * a.records / t_in}
    ref_key = _key(ref)
    import dask
    from dask.distributed import Client, LocalCluster

    from rideq._cluster import TRIM_KEY

    for n in [int(x) for x in a.workers.split(",") if x]:
        with (
            # as client="local" starts them: glibc's default malloc trimming (rideq._cluster)
            dask.config.set({TRIM_KEY: None}),
            LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            calibrate_fleet(work[:n], client)  # warm the workers (imports, caches)
            t0 = time.perf_counter()
            res = calibrate_fleet(work, client)
            dt = time.perf_counter() - t0
        out[f"local_cluster_{n}"] = {
            "wall_s": dt,
            "records_per_hour": 3600 * a.records / dt,
            "speedup_vs_in_process": t_in / dt,
            "identical_to_in_process": _key(res) == ref_key,
        }
    per = t_in / a.records
    out["per_record_s"] = per
    out["1000_records_h_on_1_core"] = 1000 * per / 3600
    for k, v in out.items():
        print(f"{k:<28} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
