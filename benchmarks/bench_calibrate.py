"""Benchmark: one record's calibration against a one-speed sweep of its vehicle.

Run:  python benchmarks/bench_calibrate.py [--repeat 3] [--json FILE]

In one process, on the same machine in the same run: ``calibrate`` of the
shipped records ``none_shinkansen100_300`` and ``equipment_shinkansen100_300``
(default options: every applicable effect, forward selection) and
``rideq.sweep`` of shinkansen100 at their speed (300 km/h) on the default
frequency grid of ``rideq sweep``.  Reports best and median wall times and the
ratio calibration / sweep (issue 21 item 7 asks for ≤ 2).  A measurement, not a
test: nothing here fails on a slow machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import rideq
from rideq._validate import default_frequency
from rideq.measure.calibrate import calibrate
from rideq.measure.measurement import load_measurement

DATA = Path(__file__).resolve().parents[1] / "data" / "measured"


def timeit(fn, repeat: int) -> dict:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"best_s": min(times), "median_s": statistics.median(times)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    out = {}

    def sweep():
        rideq.sweep(veh, trk, speed_kmh=[300.0], frequency=default_frequency())

    out["sweep_one_speed"] = timeit(sweep, a.repeat)
    for name in ("none_shinkansen100_300", "equipment_shinkansen100_300"):
        m = load_measurement(DATA / f"{name}.csv")
        out[f"calibrate {name}"] = timeit(lambda m=m: calibrate([m.spectrum], veh, trk), a.repeat)
    base = out["sweep_one_speed"]["median_s"]
    for k, v in out.items():
        print(
            f"{k:<45} best {v['best_s']:7.2f} s   median {v['median_s']:7.2f} s   "
            f"x{v['median_s'] / base:6.1f} of the sweep"
        )
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
