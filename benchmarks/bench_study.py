"""Parameter-study scaling (issue 13 item 7): variants per second per worker on the 37-DOF coach.

Run:  python benchmarks/bench_study.py [--variants 16] [--json benchmarks/results/study.json]

icf_gs (37 DOF, Kalker creep) on german-low, 15 speeds (20–160 km/h) × 1600 lines
(0.05–80 Hz), default locations, scalar variables only; a table of variants of the
secondary vertical and lateral damping.  In the same run: a plain loop of
``rideq.sweep`` (the reference), ``parameter_study`` in process, and on a
``LocalCluster`` with 1 and with 2 single-threaded worker processes (started
without Dask's ``MALLOC_TRIM_THRESHOLD_=65536``, as ``client="local"`` does).  Prints
variants per second (and per worker) and the ratios to the plain loop, and the
time a 10⁴-variant study would take at the measured rates.  Not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

import rideq
from rideq.analysis.study import parameter_study

SPEEDS = np.arange(20.0, 161.0, 10.0)


def design(n: int) -> pd.DataFrame:
    rng = np.random.default_rng(13)
    veh = rideq.load_vehicle("icf_gs")
    names = ["cCBz", "cCBy"]  # carbody–bolster (secondary) vertical and lateral damping
    return pd.DataFrame({p: veh.params[p] * rng.uniform(0.5, 2.0, n) for p in names})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--variants", type=int, default=16)
    ap.add_argument("--json", default="benchmarks/results/study.json")
    a = ap.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    veh = rideq.load_vehicle("icf_gs")
    trk = rideq.load_track("german-low")
    tab = design(a.variants)
    rideq.sweep(veh, trk, speed_kmh=SPEEDS[:2])  # warm-up

    rows = []
    t0 = time.perf_counter()
    for row in tab.to_dict("records"):
        rideq.sweep(veh.with_changes(**row), trk, speed_kmh=SPEEDS)
    rows.append(("plain loop of rideq.sweep", 1, a.variants, time.perf_counter() - t0))

    t0 = time.perf_counter()
    parameter_study(veh, trk, tab, SPEEDS)
    rows.append(("parameter_study, in process", 1, a.variants, time.perf_counter() - t0))

    import dask
    from dask.distributed import Client, LocalCluster

    from rideq._cluster import TRIM_KEY

    for workers in (1, 2):
        n = a.variants * workers
        big = design(n)
        with (
            dask.config.set({TRIM_KEY: None}),  # as client="local" does (docs/scale.md)
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True) as cluster,
            Client(cluster) as client,
        ):
            parameter_study(veh, trk, big.iloc[:workers], SPEEDS, client=client)  # warm workers
            t0 = time.perf_counter()
            parameter_study(veh, trk, big, SPEEDS, client=client)
            rows.append((f"parameter_study, LocalCluster {workers} worker(s)", workers, n, 0.0))
            rows[-1] = (*rows[-1][:3], time.perf_counter() - t0)

    ref = rows[0][2] / rows[0][3]
    print(
        f"icf_gs, {SPEEDS.size} speeds x 1600 lines; {os.cpu_count()} cores; "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    print(f"{'run':<48} {'variants':>8} {'time [s]':>9} {'var/s':>7} {'/worker':>8} {'ratio':>6}")
    out = []
    for name, workers, n, t in rows:
        rate = n / t
        print(f"{name:<48} {n:8d} {t:9.2f} {rate:7.2f} {rate / workers:8.2f} {rate / ref:6.2f}")
        out.append({"run": name, "workers": workers, "variants": n, "seconds": t, "rate": rate})
    best = max(r["rate"] for r in out)
    print(f"10^4 variants at {best:.2f} variants/s: {1e4 / best / 3600:.1f} h on this machine")
    p = Path(a.json)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps({"speeds": SPEEDS.size, "lines": 1600, "runs": out}, indent=2))
    print(f"wrote {p}")


if __name__ == "__main__":
    main()
