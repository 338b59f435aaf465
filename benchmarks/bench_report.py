"""Report benchmark (issue 13, build item 5): ``rideq sweep --report`` against ``rideq sweep``.

Run:  python benchmarks/bench_report.py [--repeat 3] [--vehicle NAME] [--cpu]
                                        [--baseline OLD_CHECKOUT] [--json FILE]

Times, in one run on one machine, each in a fresh interpreter (the CLI as a user
runs it, ``--quiet``, output discarded), best of ``--repeat``, the runs of all
cases interleaved so a change of machine load hits them alike:

a. ``rideq sweep --out a.nc`` (default vehicle unless ``--vehicle``);
b. ``rideq sweep --out b.nc --report b.html``;
c. ``rideq report a.nc --out c.html``;

and prints b / a (goal <= 3) and c / a.  With ``--baseline DIR`` (a checkout of
an older rideq, e.g. ``git worktree add /tmp/rideq-old 582c51a``) the same three
are timed from that tree in the same run, interleaved with the current tree,
and the figures of both reports are compared byte for byte (the PNG data URIs).
``--cpu`` times each run by the CPU time (user + system) of its process instead of the
wall clock: on a shared, loaded machine the wall time of a run grows with the other
jobs, its CPU time hardly.  A measurement, not a test; absolute times hold only for
this machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_engine import cpu_name

ROOT = Path(__file__).resolve().parents[1]
CASES = (
    ("sweep", "rideq sweep --out a.nc"),
    ("sweep_report", "rideq sweep --out b.nc --report b.html"),
    ("report", "rideq report a.nc --out c.html"),
)


def commands(vehicle: str | None) -> dict[str, list[str]]:
    veh = ["--vehicle", vehicle] if vehicle else []
    py = [sys.executable, "-m", "rideq"]
    return {
        "sweep": py + ["sweep", *veh, "--out", "a.nc", "--quiet"],
        "sweep_report": py + ["sweep", *veh, "--out", "b.nc", "--report", "b.html", "--quiet"],
        "report": py + ["report", "a.nc", "--out", "c.html", "--force", "--quiet"],
    }


def clean(work: Path) -> None:
    for name in ("b.nc", "b.html"):  # sweep refuses to overwrite: start each run afresh
        (work / name).unlink(missing_ok=True)


def child_cpu() -> float:
    """CPU time (user + system) of the finished child processes so far [s]."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def figures(html: Path) -> list[str]:
    return re.findall(r"src=['\"](data:image/png;base64,[^'\"]+)", html.read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--vehicle", default=None, help="vehicle name (default: rideq's default)")
    ap.add_argument("--baseline", default=None, help="checkout of an older rideq to compare")
    ap.add_argument("--json", default="benchmarks/results/report.json")
    ap.add_argument("--cpu", action="store_true", help="CPU time of each run, not wall time")
    a = ap.parse_args()
    clock = child_cpu if a.cpu else time.perf_counter

    trees = {"current": ROOT}
    if a.baseline:
        trees["baseline"] = Path(a.baseline).resolve()
    cmds = commands(a.vehicle)
    tmp = Path(tempfile.mkdtemp(prefix="rideq-bench-report-"))
    env0 = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    env0.pop("MPLBACKEND", None)  # the report must not depend on a backend chosen outside
    envs, works = {}, {}
    for tag, tree in trees.items():
        envs[tag] = {**env0, "PYTHONPATH": str(tree)}
        works[tag] = tmp / tag
        works[tag].mkdir()
        clean(works[tag])
        subprocess.run(
            cmds["sweep"], check=True, capture_output=True, env=envs[tag], cwd=works[tag]
        )  # a.nc for the report case; warms the file cache
    best = {(t, c): float("inf") for t in trees for c, _ in CASES}
    for _ in range(a.repeat):
        for case, _ in CASES:
            for tag in trees:
                if case == "sweep_report":
                    clean(works[tag])
                if case == "sweep":
                    (works[tag] / "a.nc").unlink(missing_ok=True)
                t0 = clock()
                subprocess.run(
                    cmds[case], check=True, capture_output=True, env=envs[tag], cwd=works[tag]
                )
                best[tag, case] = min(best[tag, case], clock() - t0)

    machine = f"{cpu_name()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {machine}; load average {load:.1f} during the run")
    kind = "process CPU time" if a.cpu else "wall time"
    print(f"vehicle: {a.vehicle or 'default'}; best of {a.repeat}, fresh interpreter each; {kind}")
    out = {
        "machine": machine,
        "load_average": load,
        "vehicle": a.vehicle,
        "clock": kind,
        "trees": {},
    }
    for tag, tree in trees.items():
        base = best[tag, "sweep"]
        print(f"[{tag}: {tree}]")
        for case, text in CASES:
            t = best[tag, case]
            print(f"  {text:45s} {t:7.2f} s   {t / base:5.2f}x the sweep")
        out["trees"][tag] = {
            "path": str(tree),
            "seconds": {c: best[tag, c] for c, _ in CASES},
            "ratio_to_sweep": {c: best[tag, c] / base for c, _ in CASES},
        }
    cur = out["trees"]["current"]["ratio_to_sweep"]["sweep_report"]
    verdict = "met" if cur <= 3.0 else "not met"
    if "baseline" in trees:
        old = out["trees"]["baseline"]["ratio_to_sweep"]["sweep_report"]
        same = figures(works["current"] / "b.html") == figures(works["baseline"] / "b.html")
        out["figures_identical"] = same
        print(f"sweep --report / sweep: {old:.2f}x -> {cur:.2f}x (goal <= 3x: {verdict})")
        print(f"figures of the two reports byte-identical: {same}")
    else:
        print(f"sweep --report / sweep: {cur:.2f}x (goal <= 3x: {verdict})")
    shutil.rmtree(tmp, ignore_errors=True)
    p = ROOT / a.json if not Path(a.json).is_absolute() else Path(a.json)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(out, indent=2))
    print(f"wrote {p}")


if __name__ == "__main__":
    main()
