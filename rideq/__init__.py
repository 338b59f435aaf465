"""rideq — frequency-domain railway ride comfort.

Assemble linear vehicle models with one generic multibody assembler, drive them
with track-irregularity spectra and evaluate the carbody response with the
comfort standards.  Public API::

    import rideq
    veh = rideq.load_vehicle("shinkansen100")
    trk = rideq.load_track("german-low")
    ds = rideq.sweep(veh, trk, speed_kmh=[200, 300])

Submodules are imported lazily so that ``import rideq`` stays fast.
"""

__version__ = "0.1.0"

from rideq._lazy import attach  # noqa: E402

_LAZY = {
    "load_vehicle": "rideq.vehicles",
    "list_vehicles": "rideq.vehicles",
    "Vehicle": "rideq.vehicles",
    "load_track": "rideq.track",
    "list_tracks": "rideq.track",
    "sweep": "rideq.speedsweep",
    "frequency_response": "rideq.response",
    "geometric_filter": "rideq.response",
}
_SUBMODULES = {
    "model",
    "vehicles",
    "track",
    "comfort",
    "response",
    "simulate",
    "effects",
    "measure",
    "analysis",
}

__all__ = ["__version__", *_LAZY]


__getattr__, __dir__ = attach(__name__, _LAZY, globals(), _SUBMODULES)
