"""Analyses built on assembled vehicles: eigen-analysis against speed, the linear
hunting (critical) speed, parameter studies.

:mod:`~rideq.analysis.eigen` — complex eigenvalues, frequencies, damping ratios
and mode labels at each speed (:func:`modal_analysis`, :func:`modes_vs_speed`,
:func:`track_modes`) and the critical speed by root bracketing
(:func:`critical_speed`); :mod:`~rideq.analysis.stability` — stability
as data (unstable modes, sweep flags, the memoised hunting speed, stability by
reading); :mod:`~rideq.analysis.study` — parameter studies (on Dask);
:mod:`~rideq.analysis.optimise` — critical point and damping optimisation (seed 002);
:mod:`~rideq.analysis.critical` — critical-velocity tables;
:mod:`~rideq.analysis.passenger_load` — Carlbom's passenger-load tools.
"""

from rideq._lazy import attach

_EIGEN = (
    "CriticalSpeed",
    "ModalResult",
    "SpeedForm",
    "critical_speed",
    "min_damping_ratio",
    "modal_analysis",
    "mode_label",
    "modes_vs_speed",
    "track_modes",
    "undamped_modes",
    "damping_ratio",
    "least_damped",
    "undamped_in_band",
    "unresolved_modes",
)

__all__ = list(_EIGEN)

_LAZY = {
    **dict.fromkeys(_EIGEN, "rideq.analysis.eigen"),  # lazy too: eigen imports scipy.optimize
    "parameter_study": "rideq.analysis.study",
    "open_study": "rideq.analysis.study",
    "optimise": "rideq.analysis.optimise",
    "Optimum": "rideq.analysis.optimise",
    "critical_point": "rideq.analysis.optimise",
    "critical_index": "rideq.analysis.optimise",
    "minimise_bounded": "rideq.analysis.optimise",
    "critical_velocity_table": "rideq.analysis.critical",
}


__getattr__, __dir__ = attach(__name__, _LAZY, globals())
