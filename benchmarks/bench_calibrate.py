"""Benchmark: one record's calibration against a one-speed sweep of its vehicle.

Run:  python benchmarks/bench_calibrate.py [--repeat 3] [--json FILE]

In one run, on the same machine:

* **end to end on the CLI** (each a fresh ``python -m rideq`` subprocess, Python
  start-up and imports included): ``rideq sweep --vehicle shinkansen100 --speeds
  300 --out x.nc`` against ``rideq calibrate`` of the shipped records
  ``none_shinkansen100_300`` and ``equipment_shinkansen100_300`` (default
  options: every applicable effect, forward selection; ``--json`` written);
* the same for the **37-DOF coach**: ``rideq sweep --vehicle icf_gs --track german-low
  --speeds 100`` against ``rideq calibrate`` of two 300-s icf_gs records at
  100 km/h made here by rideq's simulator (``rideq.measure.synthetic``, seed 0): no
  effect, and a 2000-kg under-floor box at 6 Hz (``suspended_mass``);
* **in process**: ``rideq.sweep`` of each vehicle at its speed on the default
  grid (warm) against ``calibrate`` of the same records, with the number of
  residual evaluations (model predictions) each calibration made.

Reports best and median wall times and the ratio calibration / sweep (issue 21
item 7 and issue 22 item 1 ask for ≤ 2, end to end), and whether dask is installed:
with it, xarray's netCDF writer imports ``dask.distributed`` in every sweep (about
0.35 s of the yardstick), so the ratios are lower than in the default install.  A measurement, not a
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
#: vehicle, track, speed [km/h], records (shipped, or made by :func:`coach_records`)
CASES = {
    "beam car": (
        "shinkansen100",
        "german-low",
        300.0,
        ("none_shinkansen100_300", "equipment_shinkansen100_300"),
    ),
    "coach": ("icf_gs", "german-low", 100.0, ("none_icf_gs_100", "equipment_icf_gs_100")),
}
#: the coach's box: the shipped equipment record's effect on the 37-DOF coach
COACH_BOX = dict(position_m=2.0, mass_kg=2000.0, frequency_hz=6.0, damping_ratio=0.1)


def coach_records(folder: Path) -> None:
    """The two coach records of :data:`CASES` (csv + sidecar) in ``folder``."""
    from rideq.measure.synthetic import synthetic_measurement

    veh, trk = rideq.load_vehicle("icf_gs"), rideq.load_track("german-low")
    for name, eff in (("none_icf_gs_100", None), ("equipment_icf_gs_100", "suspended_mass")):
        rec = synthetic_measurement(
            veh, trk, 100.0, 3.0, effect=eff, params=COACH_BOX if eff else None, seed=0
        )
        rec.write(folder / f"{name}.csv")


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
        folder = Path(tmp)
        coach_records(folder)
        nc, js = str(folder / "x.nc"), str(folder / "o.json")
        for case, (vname, tname, kmh, records) in CASES.items():
            sweep_args = [
                "sweep",
                "--vehicle",
                vname,
                "--track",
                tname,
                "--speeds",
                f"{kmh:g}",
                "--out",
                nc,
            ]
            out["cli"][f"{case}: rideq sweep (one speed)"] = timeit(
                lambda sweep_args=sweep_args: cli(sweep_args), a.repeat
            )
            for name in records:
                csv = (
                    DATA / f"{name}.csv"
                    if (DATA / f"{name}.csv").exists()
                    else folder / f"{name}.csv"
                )
                args = ["calibrate", str(csv), "--json", js]
                out["cli"][f"{case}: rideq calibrate {name}"] = timeit(
                    lambda args=args: cli(args), a.repeat
                )
            veh, trk = rideq.load_vehicle(vname), rideq.load_track(tname)

            def sweep(veh=veh, trk=trk, kmh=kmh):
                rideq.sweep(veh, trk, speed_kmh=[kmh], frequency=default_frequency())

            sweep()  # warm: the first call pays imports and caches
            out["in_process"][f"{case}: sweep (one speed)"] = timeit(sweep, max(a.repeat, 5))
            for name in records:
                csv = (
                    DATA / f"{name}.csv"
                    if (DATA / f"{name}.csv").exists()
                    else folder / f"{name}.csv"
                )
                m = load_measurement(csv)
                n = counted_calibrate(m.spectrum, veh, trk)
                t = timeit(
                    lambda m=m, veh=veh, trk=trk: cal.calibrate([m.spectrum], veh, trk), a.repeat
                )
                out["in_process"][f"{case}: calibrate {name}"] = t | {"residual_evaluations": n}
    for part, rows in out.items():
        print(f"-- {part} (ratios to the one-speed sweep of the same vehicle)")
        base = None
        for k, v in rows.items():
            if "sweep (one speed)" in k:
                base = v["median_s"]
            extra = (
                f"  {v['residual_evaluations']} evaluations" if "residual_evaluations" in v else ""
            )
            print(
                f"{k:<56} best {v['best_s']:8.3f} s   median {v['median_s']:8.3f} s   "
                f"x{v['median_s'] / base:7.2f}{extra}"
            )
    out["load_average"] = os.getloadavg()
    print(f"load average {out['load_average']}")
    import importlib.util

    # with dask installed, xarray's netCDF writer imports dask.distributed in every sweep
    # (about 0.35 s of the yardstick): the ratios depend on the environment
    out["dask_installed"] = importlib.util.find_spec("dask") is not None
    print(f"dask installed: {out['dask_installed']} (the sweep then pays its import)")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
