"""Ride comfort: EN 12299, ISO 2631 and Sperling Wz, from PSDs and from time series.

Everything takes frequency on the last axis and broadcasts over leading axes
(e.g. speed, location, direction).  Results that depend on a standard record
the standard, edition and weighting parameter set in ``attrs``.

Modules: :mod:`~rideq.comfort.weighting` (W(f) and weighted r.m.s.),
:mod:`~rideq.comfort.en12299` (N_MV, N_VA, N_VD, percentile estimates, P_CT),
:mod:`~rideq.comfort.iso2631` (1978/1985 exposure boundaries, totals),
:mod:`~rideq.comfort.sperling` (Wz), :mod:`~rideq.comfort.octave`
(one-third-octave bands), :mod:`~rideq.comfort.timeseries` (measured series),
and, above every library layer, :mod:`~rideq.commands.comfort` (``rideq comfort``,
so that comfort stays a leaf).

Names are imported lazily (on first use), so that importing one submodule
(e.g. for the command line) does not import them all (scipy.stats, scipy.fft);
the weighting names are light and imported at once.
"""

from rideq._lazy import attach

# light (numpy only), and the name `weighting` is also a module: imported at once
from rideq.comfort._spectral import (
    RULES,
    ComfortArray,
)
from rideq.comfort.weighting import (
    DIRECTION_WEIGHTINGS,
    STANDARDS,
    WeightingParameters,
    floor_weighting,
    high_pass,
    list_weightings,
    load_weightings,
    low_pass,
    normalize_standard,
    transition,
    upward_step,
    weighted_psd,
    weighted_rms,
    weighting,
    weighting_parameters,
)

_LAZY = {
    "BLOCK_S": "rideq.comfort.en12299",
    "UNCHECKED": "rideq.comfort.en12299",
    "BlockStatistics": "rideq.comfort.en12299",
    "NMVResult": "rideq.comfort.en12299",
    "block_statistics": "rideq.comfort.en12299",
    "comfort_label": "rideq.comfort.en12299",
    "n_mv": "rideq.comfort.en12299",
    "n_mv_index": "rideq.comfort.en12299",
    "n_va": "rideq.comfort.en12299",
    "n_va_index": "rideq.comfort.en12299",
    "n_vd": "rideq.comfort.en12299",
    "n_vd_index": "rideq.comfort.en12299",
    "p_ct": "rideq.comfort.en12299",
    "weighted_statistics": "rideq.comfort.en12299",
    "BOUNDARIES": "rideq.comfort.iso2631",
    "ExposureComparison": "rideq.comfort.iso2631",
    "band_weighted_rms": "rideq.comfort.iso2631",
    "compare_exposure": "rideq.comfort.iso2631",
    "exposure_boundary": "rideq.comfort.iso2631",
    "exposure_times": "rideq.comfort.iso2631",
    "vibration_total_value": "rideq.comfort.iso2631",
    "ThirdOctaveBands": "rideq.comfort.octave",
    "ThirdOctaveResult": "rideq.comfort.octave",
    "nominal_centre": "rideq.comfort.octave",
    "third_octave_bands": "rideq.comfort.octave",
    "third_octave_rms": "rideq.comfort.octave",
    "WZ_SI_FACTOR": "rideq.comfort.sperling",
    "ride_index_limits": "rideq.comfort.sperling",
    "sperling_b": "rideq.comfort.sperling",
    "sperling_label": "rideq.comfort.sperling",
    "sperling_wz": "rideq.comfort.sperling",
    "sperling_wz_harmonic": "rideq.comfort.sperling",
    "wz_from_weighted_rms": "rideq.comfort.sperling",
    "ZONE_S": "rideq.comfort.timeseries",
    "SeriesComfort": "rideq.comfort.timeseries",
    "block_rms": "rideq.comfort.timeseries",
    "check_sample_rate": "rideq.comfort.timeseries",
    "evaluate_series": "rideq.comfort.timeseries",
    "periodogram": "rideq.comfort.timeseries",
    "running_rms": "rideq.comfort.timeseries",
    "weight_series": "rideq.comfort.timeseries",
}

__all__ = [
    "BLOCK_S",
    "BOUNDARIES",
    "DIRECTION_WEIGHTINGS",
    "RULES",
    "STANDARDS",
    "UNCHECKED",
    "WZ_SI_FACTOR",
    "ZONE_S",
    "BlockStatistics",
    "ComfortArray",
    "ExposureComparison",
    "NMVResult",
    "SeriesComfort",
    "ThirdOctaveBands",
    "ThirdOctaveResult",
    "WeightingParameters",
    "band_weighted_rms",
    "block_rms",
    "block_statistics",
    "check_sample_rate",
    "comfort_label",
    "compare_exposure",
    "evaluate_series",
    "exposure_boundary",
    "exposure_times",
    "floor_weighting",
    "high_pass",
    "list_weightings",
    "load_weightings",
    "low_pass",
    "n_mv",
    "n_mv_index",
    "n_va",
    "n_va_index",
    "n_vd",
    "n_vd_index",
    "nominal_centre",
    "normalize_standard",
    "p_ct",
    "periodogram",
    "ride_index_limits",
    "running_rms",
    "sperling_b",
    "sperling_label",
    "sperling_wz",
    "sperling_wz_harmonic",
    "third_octave_bands",
    "third_octave_rms",
    "transition",
    "upward_step",
    "vibration_total_value",
    "weight_series",
    "weighted_psd",
    "weighted_rms",
    "weighted_statistics",
    "weighting",
    "weighting_parameters",
    "wz_from_weighted_rms",
]


__getattr__, __dir__ = attach(__name__, _LAZY, globals())
