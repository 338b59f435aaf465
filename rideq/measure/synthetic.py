"""Synthetic measurements: time-domain simulation of a vehicle with an effect.

:func:`synthetic_measurement` runs rideq's time-domain simulator on a vehicle
that has one effect of the library switched on (or none), adds sensor noise,
anti-alias filters and decimates to the output rate, like a data-acquisition
chain: simulate at ``oversample × fs``, add white noise, a single-pass
linear-phase FIR low-pass (``scipy.signal.decimate``, ``zero_phase=False``)
and keep every ``oversample``-th sample.  The track input — profile synthesis,
the cross-level angle → rail-height conversion, periodic and per-wheel
components — is :func:`rideq.simulate.simulate`'s, given the effect-modified
track.  :meth:`SyntheticRecord.write` stores the docs/design.md §5 time-series
CSV and a sidecar through :func:`rideq.measure.io.write_measurement`, declaring
only what a user would know (vehicle, track, speed, position, direction) —
never the effect.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import signal

from ..effects import apply_effect
from ..errors import InputError
from ..simulate import simulate

__all__ = ["SyntheticRecord", "synthetic_measurement"]


@dataclass
class SyntheticRecord:
    """A synthetic acceleration record [m/s²] at ``fs`` [Hz] and what made it."""

    time: np.ndarray
    values: np.ndarray
    fs: float
    speed_kmh: float
    position_m: float
    direction: str
    vehicle: str
    track: str
    truth: dict
    floor: np.ndarray | None = None

    def sidecar(self, notes: str = "") -> dict:
        """The sidecar keys a user would know (vehicle, track, speed, position,
        direction, notes) — never the effect."""
        return {
            "vehicle": self.vehicle,
            "track": self.track,
            "speed_kmh": float(self.speed_kmh),
            "position_m": float(self.position_m),
            "direction": self.direction,
            "notes": notes or "synthetic record made by rideq",
        }

    def write(self, path: str | Path, notes: str = "", values: np.ndarray | None = None) -> Path:
        """Write the record as a measurement CSV and sidecar with the one writer,
        :func:`rideq.measure.io.write_measurement` (atomic).

        ``values`` replaces the record's samples (e.g. ``record.floor``)."""
        from .io import write_measurement

        vals = self.values if values is None else values
        return write_measurement(
            path, self.time, {self.direction: vals}, self.sidecar(notes), fmt="%.5e"
        )


def synthetic_measurement(
    vehicle,
    track,
    speed_kmh: float,
    position_m: float,
    *,
    effect: str | None = None,
    params: dict | None = None,
    duration: float = 300.0,
    fs: float = 200.0,
    oversample: int = 4,
    noise_rms: float = 0.005,
    seed: int = 0,
    direction: str = "z",
    lateral_offset_m: float = 0.0,
    record_floor: bool = False,
) -> SyntheticRecord:
    """Simulate a floor (or seat) accelerometer record of ``vehicle`` with an effect.

    Parameters
    ----------
    vehicle, track : the true vehicle and track (before the effect)
    speed_kmh : [km/h]
    position_m : sensor x on the carbody [m]
    effect, params : effect of :data:`rideq.effects.EFFECTS` switched on
    duration : record length after settling [s]
    fs : output sample rate [Hz]
    oversample : simulation rate / output rate
    noise_rms : white sensor noise r.m.s. at the simulation rate, before the
        anti-alias filter [m/s²]
    seed : seed for profiles, phases and noise
    record_floor : also record the floor under the sensor (``floor``), e.g. a seat
        sensor and a floor sensor recorded together (transmissibility mode)
    """
    if speed_kmh <= 0 or duration <= 0 or fs <= 0 or oversample < 1:
        raise InputError("speed, duration, fs must be positive and oversample >= 1")
    V = speed_kmh / 3.6
    rng = np.random.default_rng(seed)
    veh, trk, out = vehicle, track, None
    if effect is not None:
        veh, trk, out = apply_effect(
            vehicle,
            track,
            effect,
            dict(params or {}),
            {"position_m": position_m, "lateral_offset_m": lateral_offset_m},
        )
    z = veh.floor_height()
    lin = veh.assemble(V, {"sensor": (position_m, lateral_offset_m, z)})
    name = out or f"{veh.family.carbody}.sensor.{direction}"
    floor_name = f"{veh.family.carbody}.sensor.{direction}"
    names = [name] + ([floor_name] if record_floor and floor_name != name else [])
    # the simulator owns the profile assembly: synthesis per type, the angle →
    # rail-height conversion (2b·φ), periodic and per-wheel components
    sim = simulate(lin, trk, duration + 1.0, fs * oversample, outputs=names, seed=seed)
    n = int(round(duration * fs))

    def acquire(raw):
        x = raw + noise_rms * rng.standard_normal(raw.size)
        if oversample > 1:
            x = signal.decimate(x, oversample, ftype="fir", zero_phase=False)
        return x[-n:]

    x = acquire(sim[name])
    floor = acquire(sim[names[-1]]) if record_floor else None
    t = np.arange(n) / fs
    truth = {
        "effect": effect,
        "parameters": dict(params or {}),
        "noise_rms": noise_rms,
        "seed": seed,
    }
    return SyntheticRecord(
        t,
        x,
        float(fs),
        float(speed_kmh),
        float(position_m),
        direction,
        vehicle.name,
        getattr(trk, "name", str(trk)),
        truth,
        floor,
    )
