"""Engine benchmark (issue 13): the 71 × 4096 icf_gs sweep against plain numpy, in one run.

Run:  python benchmarks/bench_engine.py [--json benchmarks/results/engine.json] [--repeat 3]

Every case is timed in the same run on the same machine; speed figures are
ratios to the baseline timed here (absolute times hold only for this machine):

a. ``rideq.sweep(icf_gs, german-low)``: 71 speeds (20–160 km/h) × 4096 lines
   (0.05–80 Hz), default locations (front, centre, rear) × (z, y), with comfort;
b. lean batched solve: the same PSDs by a plain ``numpy.linalg.solve`` over the
   stacked dynamic stiffness (4096 × 37 × 37, one right-hand side per irregularity
   type), no rideq code in the timed loop (matrices assembled beforehand);
c. naive loop: one ``numpy.linalg.solve`` per line and type (timed on 6 speeds,
   scaled linearly to 71 — its cost is exactly linear in the speeds);
d. time split of (a): assembly, modal basis (eigen-decomposition per decoupled
   block), accuracy check, kernel, comfort; per-speed assembly against a fresh
   ``Vehicle.assemble``; the floor: ``numpy.linalg.eig`` alone on the state matrices
   of every block and speed (built beforehand), the best ratio to (b) reachable while
   the modal basis is computed per speed;
e. start-up: ``rideq list`` and ``rideq --help`` against
   ``python -c "import numpy, xarray"``; ``rideq sweep`` (default) end to end;
f. memory: peak of (a) (tracemalloc, numpy allocations included) and the
   process's maximum resident set in a fresh interpreter running only (a).

Prints a table and writes JSON.  A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

import rideq
from rideq.excitation import input_psd
from rideq.response import _Engine, decoupled_blocks, output_psd
from rideq.speedsweep import add_comfort

SPEEDS = np.linspace(20.0, 160.0, 71)
FREQ = np.linspace(0.05, 80.0, 4096)
ROOT = Path(__file__).resolve().parents[1]


CLOCK = time.perf_counter  # --cpu: time.process_time (robust to other jobs on a shared machine)


def best_of(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = CLOCK()
        out = fn()
        times.append(CLOCK() - t0)
    return min(times), out


def systems(veh):
    model = veh.output_model(None)
    return [model.assemble(float(v)) for v in SPEEDS / 3.6]


def inputs(trk, lin):
    return {k: input_psd(trk, k, FREQ, lin.speed) for k in lin.kinds if k in trk.types}


def state_matrices(lins):
    """The state matrix [0 I; −M⁻¹K −M⁻¹C] of every decoupled block of every system."""
    out = []
    for lin in lins:
        for idx in decoupled_blocks(lin):
            sub = np.ix_(idx, idx)
            n = idx.size
            Minv = np.linalg.inv(lin.M[sub])
            A = np.zeros((2 * n, 2 * n))
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -Minv @ lin.K[sub]
            A[n:, n:] = -Minv @ lin.C[sub]
            out.append(A)
    return out


def lean(lins, S_all):
    """Plain numpy: stacked dynamic stiffness, one solve per speed, Σ_k |ω² D X_k|² S_k."""
    w = 2 * np.pi * FREQ
    out = []
    for lin, S in zip(lins, S_all, strict=True):
        kinds = list(S)
        tau = lin.delays()
        F = np.zeros((w.size, lin.n, len(kinds)), dtype=complex)
        for j, (_, k) in enumerate(lin.inputs):
            if k in S:
                e = np.exp(-1j * w * tau[j])
                F[:, :, kinds.index(k)] += (lin.Bk[:, j] + 1j * w[:, None] * lin.Bc[:, j]) * e[
                    :, None
                ]
        Z = lin.K - (w**2)[:, None, None] * lin.M + 1j * w[:, None, None] * lin.C
        X = np.linalg.solve(Z, F)
        Y = lin.outputs @ X  # (nf, p, K)
        g = sum(np.abs(Y[:, :, i]) ** 2 * S[k][:, None] for i, k in enumerate(kinds))
        out.append((g * (w**4)[:, None]).T)
    return np.array(out)


def naive(lins, S_all):
    w = 2 * np.pi * FREQ
    out = []
    for lin, S in zip(lins, S_all, strict=True):
        tau = lin.delays()
        g = np.zeros((lin.outputs.shape[0], w.size))
        sels = {k: np.array([kk == k for _, kk in lin.inputs]) for k in S}
        for i, wi in enumerate(w):
            Z = lin.K - wi**2 * lin.M + 1j * wi * lin.C
            for k, sel in sels.items():
                F = (lin.Bk[:, sel] + 1j * wi * lin.Bc[:, sel]) @ np.exp(-1j * wi * tau[sel])
                x = np.linalg.solve(Z, F)
                g[:, i] += np.abs(wi**2 * (lin.outputs @ x)) ** 2 * S[k][i]
        out.append(g)
    return np.array(out)


def run(cmd, repeat, env):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
    return best


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default="benchmarks/results/engine.json")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rss-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument(
        "--big", action="store_true", help="also a 10^7-line single-speed sweep (time, max RSS)"
    )
    ap.add_argument("--big-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument(
        "--cpu",
        action="store_true",
        help="time (a)-(d) in process CPU time instead of wall time (a loaded, shared machine)",
    )
    a = ap.parse_args()
    if a.cpu:
        global CLOCK
        CLOCK = time.process_time
    warnings.simplefilter("ignore", RuntimeWarning)
    veh = rideq.load_vehicle("icf_gs")
    trk = rideq.load_track("german-low")

    def fast():
        return rideq.sweep(veh, trk, speed_kmh=SPEEDS, frequency=FREQ)

    if a.big_only:  # child process: 10^7 lines, 1e-5 Hz apart up to 100 Hz, one speed
        import resource

        from rideq._validate import default_frequency

        t0 = time.perf_counter()
        big = rideq.sweep(
            "shinkansen100", trk, speed_kmh=[200.0], frequency=default_frequency(100.0, 1e-5)
        )
        dt = time.perf_counter() - t0
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(dt, rss, big.sizes["frequency"], float(big.n_mv.sel(location="centre")[0]))
        return

    if a.rss_only:  # child process: (a) alone, then report the peak resident set
        import resource

        fast()
        print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
        return

    fast()  # warm-up (imports, tables, work buffers)
    t_a, ds = best_of(fast, a.repeat)

    # b, c: plain numpy on the same systems (assembled outside the timed region)
    lins = systems(veh)
    S_all = [inputs(trk, lin) for lin in lins]
    t_b, g_lean = best_of(lambda: lean(lins, S_all), 1)
    n_naive = 6
    pick = np.linspace(0, SPEEDS.size - 1, n_naive).round().astype(int)
    t_c6, g_naive = best_of(lambda: naive([lins[i] for i in pick], [S_all[i] for i in pick]), 1)
    t_c = t_c6 * SPEEDS.size / n_naive

    psd = ds.psd.values.reshape(SPEEDS.size, -1, FREQ.size)
    agree_b = float(np.max(np.abs(psd - g_lean)) / np.max(g_lean))
    agree_c = float(np.max(np.abs(psd[pick] - g_naive)) / np.max(g_naive))

    # d: time split of (a)
    model = veh.output_model(None)
    t_asm, lins2 = best_of(lambda: [model.assemble(float(v)) for v in SPEEDS / 3.6], a.repeat)
    t_fresh, _ = best_of(lambda: veh.assemble(float(SPEEDS[0] / 3.6)), a.repeat)
    t_basis, engines = best_of(
        lambda: [_Engine(lin, lin.outputs, list(S)) for lin, S in zip(lins2, S_all, strict=True)],
        a.repeat,
    )
    mats = state_matrices(lins2)
    t_eig, _ = best_of(lambda: [np.linalg.eig(A) for A in mats], a.repeat)
    w = 2 * np.pi * FREQ
    t_check, _ = best_of(
        lambda: [e.modal_ready() and e.check(w, "modal") for e in engines], a.repeat
    )
    t_kernel_total, _ = best_of(
        lambda: [output_psd(lin, S, FREQ) for lin, S in zip(lins2, S_all, strict=True)], a.repeat
    )
    t_kernel = t_kernel_total - t_basis - t_check
    bare = ds.drop_vars([v for v in ds.data_vars if v not in ("psd", "stable", "accurate")])
    bare = bare.drop_dims("band", errors="ignore")
    t_comfort, _ = best_of(lambda: add_comfort(bare), a.repeat)

    # e: start-up and the default sweep end to end (fresh interpreters)
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    py = sys.executable
    t_np = run([py, "-c", "import numpy, xarray"], 5, env)
    t_list = run([py, "-m", "rideq", "list"], 5, env)
    t_help = run([py, "-m", "rideq", "--help"], 5, env)
    t_cli = run([py, "-m", "rideq", "sweep"], 3, env)

    # f: memory
    tracemalloc.start()
    fast()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    rss = subprocess.run(
        [py, __file__, "--rss-only"], check=True, capture_output=True, text=True, env=env
    )
    rss_mib = int(rss.stdout.split()[-1]) / 1024

    big = None
    if a.big:
        res = subprocess.run(
            [py, __file__, "--big-only"], check=True, capture_output=True, text=True, env=env
        )
        t_big, rss_big, n_big, nmv_big = res.stdout.split()[-4:]
        big = {
            "seconds": float(t_big),
            "max_rss_mib": int(rss_big) / 1024,
            "lines": int(n_big),
            "n_mv_centre": float(nmv_big),
        }

    machine = f"{cpu_name()}, {os.cpu_count()} cores, numpy {np.__version__}"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = [
        ("a", "rideq.sweep icf_gs 71 x 4096, default locations, comfort", t_a, 1.0),
        ("b", "lean batched numpy.linalg.solve, same PSDs", t_b, t_b / t_a),
        ("c", "naive per-line solve loop (6 speeds, x 71/6)", t_c, t_c / t_a),
        ("d1", "  assembly, 71 speeds (stamps split X0 + X1/V)", t_asm, t_asm / t_a),
        ("d2", "  modal basis (eigen-decomposition per block)", t_basis, t_basis / t_a),
        ("d2e", "    of which numpy.linalg.eig alone (the floor)", t_eig, t_eig / t_a),
        ("d3", "  accuracy check (error bound on sampled lines)", t_check, t_check / t_a),
        ("d4", "  kernel (resolvent, products, |H|^2 S)", t_kernel, t_kernel / t_a),
        ("d5", "  comfort (weightings, Wz, bands, N_MV)", t_comfort, t_comfort / t_a),
        ("e0", "python -c 'import numpy, xarray'", t_np, 1.0),
        ("e1", "rideq list", t_list, t_list / t_np),
        ("e2", "rideq --help", t_help, t_help / t_np),
        ("e3", "rideq sweep (default vehicle, end to end)", t_cli, t_cli / t_np),
    ]
    clock = "process CPU time" if a.cpu else "wall time"
    print(f"machine: {machine}; load average at start of the report {load:.2f}; (a)-(d) in {clock}")
    print(f"{'':3} {'case':<58} {'time [s]':>9} {'ratio':>9}")
    for k, name, t, r in rows:
        print(f"{k:3} {name:<58} {t:9.3f} {r:9.3g}")
    print(
        f"speed-up of (a): {t_b / t_a:.1f}x the lean batched solve (goal 100x), "
        f"{t_c / t_a:.0f}x the naive loop"
    )
    print(
        f"floor: the lean solve takes {t_b / t_eig:.0f}x the eigen-decompositions alone "
        "(the best ratio of (a) with a modal basis per speed)"
    )
    per = t_asm / SPEEDS.size
    print(
        f"assembly per speed: {per * 1e3:.2f} ms "
        f"(a fresh Vehicle.assemble: {t_fresh * 1e3:.1f} ms, {t_fresh / per:.0f}x)"
    )
    print(
        f"start-up: rideq list {t_list / t_np:.2f}x, rideq --help {t_help / t_np:.2f}x "
        "the numpy + xarray import (goal <= 0.5x)"
    )
    print(f"memory of (a): tracemalloc peak {peak / 2**20:.0f} MiB, max RSS {rss_mib:.0f} MiB")
    if big:
        print(
            f"10^7-line single-speed sweep (shinkansen100, df = 1e-5 Hz to 100 Hz, comfort): "
            f"{big['seconds']:.1f} s, max RSS {big['max_rss_mib']:.0f} MiB, "
            f"N_MV centre {big['n_mv_centre']:.3f}"
        )
    print(f"agreement with (a): lean {agree_b:.1e}, naive {agree_c:.1e} (max |dPSD| / max PSD)")
    out = {
        "rideq_version": rideq.__version__,
        "python": platform.python_version(),
        "machine": machine,
        "load_average": load,
        "clock": "process CPU time" if a.cpu else "wall time",
        "cases": {k: {"name": n.strip(), "seconds": t, "ratio": r} for k, n, t, r in rows},
        "floor_ratio_lean_to_eig": t_b / t_eig,
        "assembly_per_speed_s": t_asm / SPEEDS.size,
        "fresh_vehicle_assemble_s": t_fresh,
        "peak_memory_tracemalloc_mib": peak / 2**20,
        "max_rss_mib": rss_mib,
        "agreement": {"lean": agree_b, "naive": agree_c},
        "ten_million_lines": big,
    }
    p = Path(a.json)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(out, indent=2))
    print(f"wrote {p}")


if __name__ == "__main__":
    main()
