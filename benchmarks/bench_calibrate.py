"""Benchmark: one record's calibration against a one-speed sweep of its vehicle.

Run:  python benchmarks/bench_calibrate.py [--repeat 3] [--json FILE]

In one run, on the same machine:

* **end to end on the CLI** (each a fresh ``python -m rideq`` subprocess, Python
  start-up and imports included): ``rideq sweep --vehicle shinkansen100 --speeds
  300 --out x.nc`` against ``rideq calibrate`` of the shipped records
  ``none_shinkansen100_300`` and ``equipment_shinkansen100_300`` (default
  options: every applicable effect, forward selection; ``--json`` written);
* **in process**: ``rideq.sweep`` of shinkansen100 at 300 km/h on the default
  grid (warm) against ``calibrate`` of the same records, with the number of
  residual evaluations (model predictions) each calibration made.

Reports best and median wall times and the ratio calibration / sweep (issue 21
item 7 and issue 22 item 1 ask for ≤ 2, end to end).  A measurement, not a
test: nothing here fails on a slow machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rideq
from rideq._validate import default_frequency
from rideq.measure import calibrate as cal
from rideq.measure.measurement import load_measurement

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "measured"
RECORDS = ("none_shinkansen100_300", "equipment_shinkansen100_300")


def timeit(fn, repeat: int) -> dict:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"best_s": min(times), "median_s": statistics.median(times)}


def cli(args: list[str]) -> None:
    """``python -m rideq ARGS`` in a fresh process, this checkout's rideq first."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    subprocess.run(
        [sys.executable, "-m", "rideq", *args, "--quiet", "--force"],
        check=True,
        env=env,
        stdout=subprocess.DEVNULL,
    )


def counted_calibrate(spectrum, veh, trk) -> int:
    """``calibrate`` of one spectrum; returns the number of model predictions made."""
    calls = [0]
    model = cal._Problem.model

    def counting(self, *a, **k):
        calls[0] += 1
        return model(self, *a, **k)

    cal._Problem.model = counting
    try:
        cal.calibrate([spectrum], veh, trk)
    finally:
        cal._Problem.model = model
    return calls[0]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    out: dict = {"cli": {}, "in_process": {}}
    with tempfile.TemporaryDirectory() as tmp:
        nc, js = str(Path(tmp) / "x.nc"), str(Path(tmp) / "o.json")
        sweep_args = ["sweep", "--vehicle", "shinkansen100", "--speeds", "300", "--out", nc]
        out["cli"]["rideq sweep (one speed)"] = timeit(lambda: cli(sweep_args), a.repeat)
        for name in RECORDS:
            args = ["calibrate", str(DATA / f"{name}.csv"), "--json", js]
            out["cli"][f"rideq calibrate {name}"] = timeit(lambda args=args: cli(args), a.repeat)

    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")

    def sweep():
        rideq.sweep(veh, trk, speed_kmh=[300.0], frequency=default_frequency())

    sweep()  # warm: the first call pays imports and caches
    out["in_process"]["sweep (one speed)"] = timeit(sweep, max(a.repeat, 5))
    for name in RECORDS:
        m = load_measurement(DATA / f"{name}.csv")
        n = counted_calibrate(m.spectrum, veh, trk)
        t = timeit(lambda m=m: cal.calibrate([m.spectrum], veh, trk), a.repeat)
        out["in_process"][f"calibrate {name}"] = t | {"residual_evaluations": n}
    for part, rows in out.items():
        base = next(iter(rows.values()))["median_s"]
        print(f"-- {part} (ratios to the first row)")
        for k, v in rows.items():
            extra = (
                f"  {v['residual_evaluations']} evaluations" if "residual_evaluations" in v else ""
            )
            print(
                f"{k:<48} best {v['best_s']:8.3f} s   median {v['median_s']:8.3f} s   "
                f"x{v['median_s'] / base:7.2f}{extra}"
            )
    out["load_average"] = os.getloadavg()
    print(f"load average {out['load_average']}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
