"""Benchmark: the default sweep (21 speeds × 1600 lines) and its pieces.

Run:  python benchmarks/bench_sweep.py [--repeat 7] [--json benchmarks/results/sweep.json]

Prints a table (best and median wall time of several repeats) and writes JSON.
This is a measurement, not a test: nothing here fails on a slow machine.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import rideq
from rideq._validate import default_frequency, default_speeds_kmh
from rideq.response import frequency_response


def timeit(fn, repeat: int) -> dict:
    fn()  # warm-up (imports, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"best_s": min(times), "median_s": statistics.median(times), "repeat": repeat}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default="benchmarks/results/sweep.json")
    a = ap.parse_args()
    veh = rideq.load_vehicle("shinkansen100")
    trk = rideq.load_track("german-low")
    f = default_frequency()
    speeds = default_speeds_kmh()
    lin = veh.assemble(300 / 3.6)

    def naive():
        # per-frequency numpy.linalg.solve loop (reference for the batched path)
        w = 2 * np.pi * f
        F = lin.Bk + 0j
        for wi in w:
            np.linalg.solve(lin.K - wi**2 * lin.M + 1j * wi * lin.C, F + 1j * wi * lin.Bc)

    cases = {
        "default sweep (shinkansen100, 21 speeds x 1600 lines)": lambda: rideq.sweep(veh, trk),
        "assemble one speed": lambda: veh.assemble(300 / 3.6),
        "FRF one speed, modal fast path (1600 lines)": lambda: frequency_response(
            lin, f, method="modal"
        ),
        "FRF one speed, batched direct solve": lambda: frequency_response(lin, f, method="direct"),
        "FRF one speed, naive per-frequency loop": naive,
        "default sweep, aalrt": lambda: rideq.sweep("aalrt", trk, speed_kmh=speeds),
    }
    results = {}
    print(f"{'case':<58} {'best [s]':>10} {'median [s]':>11}")
    for name, fn in cases.items():
        r = timeit(fn, a.repeat)
        results[name] = r
        print(f"{name:<58} {r['best_s']:10.4f} {r['median_s']:11.4f}")
    out = {
        "rideq_version": rideq.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "processor": platform.processor(),
        "results": results,
    }
    p = Path(a.json)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(out, indent=2))
    print(f"wrote {p}")


if __name__ == "__main__":
    main()
