"""False-claim rate of the measurement loop on records without a library effect.

Run:  PYTHONPATH=. python benchmarks/calibration_false_claims.py [--seeds 3] [--out FILE]

Records of the independent generator (tests/measure/independent.py: rideq's
matrices of the true vehicle only, its own Gaussian track, lsim) of
shinkansen100 at 300 km/h, 60, 100 and 300 s long, for four causes the effect
library does not hold or none at all:

* null — nothing undeclared (a correct model);
* end_forces — random vertical forces of 100 N r.m.s. at both carbody ends;
* sensor_sign — the sensor at −5 m while the sidecar says +5 m;
* speed_5pc — the sidecar declares 315 km/h for a 300 km/h run.

A false claim is the verdict ``effect`` (a confident library effect) on any of
them; ``explained`` on a null record is right, ``unexplained`` on an
out-of-library one is right.  Default options.  A study, not a test: it prints a
Markdown table (verdict counts per case and length) and the time per record.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "measure"))

from independent import record  # noqa: E402

import rideq  # noqa: E402
from rideq.measure.calibrate import calibrate  # noqa: E402
from rideq.measure.estimate import welch  # noqa: E402
from rideq.measure.residual import MeasuredSpectrum  # noqa: E402

CASES = {
    "null": ({}, 3.0, 3.0, 300.0),
    "end_forces": ({"forces": dict(points=[12.25, -12.25], rms=[100.0, 100.0])}, 3.0, 3.0, 300.0),
    "sensor_sign": ({}, -5.0, 5.0, 300.0),
    "speed_5pc": ({}, 3.0, 3.0, 315.0),
}
DURATIONS = (60.0, 100.0, 300.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=21)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    rows, times = [], []
    for name in a.cases.split(","):
        kw, x_true, x_decl, v_decl = CASES[name]
        for T in DURATIONS:
            verdicts = []
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                _, y, _ = record(veh, 300.0, x_true, fs=100.0, seed=seed, duration=T, **kw)
                m = MeasuredSpectrum(welch(y, 100.0, 8.0), v_decl / 3.6, (x_decl, 0.0, None))
                t0 = time.perf_counter()
                r = calibrate([m], veh, trk)
                times.append(time.perf_counter() - t0)
                best = r.candidates[0].name if r.candidates else "-"
                verdicts.append(r.verdict)
                print(
                    f"{name} {T:.0f}s seed {seed}: {r.verdict} (best {best}, "
                    f"p {r.gof['p_value']:.2g}) {times[-1]:.1f}s",
                    flush=True,
                )
            n_eff = sum(v == "effect" for v in verdicts)
            rows.append(
                (
                    name,
                    T,
                    len(verdicts),
                    verdicts.count("explained"),
                    n_eff,
                    verdicts.count("unexplained"),
                )
            )
    lines = [
        "| record | length [s] | records | explained | effect (false claim) | unexplained |",
        "|---|---|---|---|---|---|",
    ]
    lines += [f"| {n} | {T:.0f} | {k} | {e} | {f} | {u} |" for n, T, k, e, f, u in rows]
    total = sum(r[2] for r in rows)
    false = sum(r[4] for r in rows)
    lines.append(
        f"\nFalse claims: {false} of {total} records; "
        f"{sum(times) / len(times):.1f} s per record (mean)."
    )
    text = "\n".join(lines)
    print(text)
    if a.out:
        Path(a.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
