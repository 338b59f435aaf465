"""The synthetic measurements shipped in data/measured/ and the truth behind them.

The truth (which effect, its parameters) lives here, in the tests, never in
the sidecars.  Regenerate the files with

    python tests/measure/measured_cases.py

(deterministic for a given seed on a given platform; every record is 300 s at
200 Hz, sensor noise 0.005 m/s² r.m.s. before the anti-alias filter).
"""

from __future__ import annotations

import sys
from pathlib import Path

DATA = Path(__file__).resolve().parents[2] / "data" / "measured"

# name: (vehicle, track, speed km/h, sensor x [m], effect, parameters, seed)
CASES = {
    "none_shinkansen100_300": ("shinkansen100", "german-low", 300.0, 3.0, None, {}, 11),
    "equipment_shinkansen100_300": (
        "shinkansen100", "german-low", 300.0, 3.0, "suspended_mass",
        {"position_m": 1.4, "mass_kg": 3300.0, "frequency_hz": 7.7, "damping_ratio": 0.1}, 12),
    "joints_shinkansen100_300": (
        "shinkansen100", "german-low", 300.0, 3.0, "periodic_track",
        {"wavelength_m": 25.0, "amplitude_m": 1.5e-3}, 13),
    "joints_shinkansen100_220": (
        "shinkansen100", "german-low", 220.0, 3.0, "periodic_track",
        {"wavelength_m": 25.0, "amplitude_m": 1.5e-3}, 14),
    "bending_damping_shinkansen100_300": (
        "shinkansen100", "german-low", 300.0, 0.0, "modal_damping",
        {"mode": "bend1", "damping_ratio": 0.04}, 15),
    "soft_track_shinkansen100_300": (
        "shinkansen100", "german-low", 300.0, 3.0, "track_stiffness",
        {"stiffness_n_m": 6.0e7}, 16),
    "passengers_shinkansen100_300": (
        "shinkansen100", "german-low", 300.0, 3.0, "passengers",
        {"total_mass_kg": 4000.0, "frequency_hz": 5.0, "damping_ratio": 0.5}, 17),
    "bushing_aalrt_120": (
        "aalrt", "german-high", 120.0, 4.0, "damper_series_stiffness",
        {"stiffness_n_m": 1.5e5}, 18),
    "floor_mode_aalrt_100": (
        "aalrt", "german-high", 100.0, 6.0, "carbody_mode",
        {"frequency_hz": 12.0, "damping_ratio": 0.02, "shape": "antisymmetric"}, 19),
    "seat_shinkansen100_300": (
        "shinkansen100", "german-low", 300.0, 3.0, "seat",
        {"frequency_hz": 6.0, "damping_ratio": 0.25, "mass_kg": 80.0}, 20),
}
SEAT_FLOOR_PAIR = "seat_shinkansen100_300"  # its floor record is stored as *_floor.csv

# acceptance of the issue: frequencies 10 %, masses 35 %, positions 2 m, wavelengths 5 %
TOLERANCE = {"frequency_hz": ("rel", 0.10), "mass_kg": ("rel", 0.35),
             "total_mass_kg": ("rel", 0.35), "position_m": ("abs", 2.0),
             "wavelength_m": ("rel", 0.05), "damping_ratio": ("rel", 0.35),
             "stiffness_n_m": ("rel", 0.35), "amplitude_m": ("rel", 0.35)}


def make(names=None) -> None:
    import rideq
    from rideq.measure.synthetic import synthetic_measurement

    DATA.mkdir(parents=True, exist_ok=True)
    for name, (veh, trk, v, x, eff, params, seed) in CASES.items():
        if names and name not in names:
            continue
        rec = synthetic_measurement(rideq.load_vehicle(veh), rideq.load_track(trk), v, x,
                                    effect=eff, params=params, duration=300.0, seed=seed,
                                    record_floor=name == SEAT_FLOOR_PAIR)
        rec.write(DATA / f"{name}.csv")
        if rec.floor is not None:
            rec.write(DATA / f"{name}_floor.csv", values=rec.floor,
                      notes="floor sensor under the seat sensor of the paired record")
        print("wrote", name)


if __name__ == "__main__":
    make(sys.argv[1:] or None)
