"""The track as the engine's input, and the one-speed kernel.

Everything that turns a :class:`~rideq.track.TrackSpectrum` into right-hand sides
for :mod:`rideq.response` lives here, beside the engine: the temporal input PSD of
each irregularity type in the vehicle models' convention (:func:`input_psd`, the
single place inputs are formed), the binning of discrete lines onto the frequency
grid (:func:`bin_lines`, the one copy for rail joints and out-of-round wheels
alike), the per-wheel line powers (:func:`wheel_line_powers`) and the sweep
kernel at one speed (:func:`track_response`), used by :func:`rideq.sweep`, the
calibration prediction and the parameter studies.

Plain functions on arrays: no Dataset, no files (those are :mod:`rideq.speedsweep`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .errors import InputError
from .response import PSDResult, channel_response, output_psd
from .track import TrackSpectrum

__all__ = [
    "input_psd",
    "input_psds",
    "has_input",
    "bin_lines",
    "track_response",
    "wheel_line_powers",
]


def bin_lines(
    frequency: np.ndarray, lines: Iterable[tuple[float, np.ndarray | float]], g: np.ndarray
) -> np.ndarray:
    """Add discrete lines to a PSD on a grid: a line of mean square P at f₀ becomes
    P/Δf_k in the bin k nearest f₀ (Δf_k its width, mid-points between lines as
    edges), so that Σ S·Δf keeps its variance.

    Parameters
    ----------
    frequency : (nf,) strictly increasing grid [Hz]
    lines : (f₀ [Hz], P [unit²]) pairs; P a scalar or an array broadcasting against
        ``g[..., k]`` (one power per output row); lines outside the grid are dropped
    g : (..., nf) PSD [unit²/Hz], added to in place

    Returns
    -------
    numpy.ndarray
        ``g`` itself.  A one-line grid has no bin width: nothing is added.
    """
    f = np.asarray(frequency, dtype=float)
    if f.size < 2:
        return g
    edges = np.concatenate([[f[0]], 0.5 * (f[1:] + f[:-1]), [f[-1]]])
    width = np.diff(edges)
    for f0, power in lines:
        if f[0] <= f0 <= f[-1]:
            k = int(np.argmin(np.abs(f - f0)))
            if width[k] > 0:
                g[..., k] += np.asarray(power) / width[k]
    return g


def input_psd(track: TrackSpectrum, kind: str, frequency: np.ndarray, speed: float) -> np.ndarray:
    """Temporal input PSD of one irregularity type in the vehicle models' convention.

    Vehicle contacts take every input as a rail displacement [m]; cross-level is
    the rail height difference Δh, left minus right.  A spectrum whose
    cross-level is an angle φ (ORE B176: rad, defined over 2b between the rails,
    b from the spectrum's own constants) is converted with Δh = 2b·φ, i.e. the
    PSD is multiplied by (2b)².

    Periodic components of the track (:class:`~rideq.track.PeriodicComponent`)
    add their lines n·V/λ as narrow bins of the frequency grid (:func:`bin_lines`).

    Returns the one-sided PSD per Hz [m²/Hz].
    """
    g = track.temporal(kind, frequency, speed)
    if track.quantity(kind) == "angle":
        b = track.component(kind).parameters.get("b")
        if b is None:
            raise InputError(
                f"track {track.name!r}: {kind} is an angle but the spectrum gives no half "
                "distance b between the rails to convert it to a height difference"
            )
        g = g * (2.0 * float(b)) ** 2
    f = np.asarray(frequency, dtype=float)
    lines = track.lines(kind, speed, float(f.max())) if f.size > 1 else []
    if not lines:
        return g
    return bin_lines(f, lines, np.array(g, dtype=float, copy=True))


def input_psds(lin, track: TrackSpectrum, frequency: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`input_psd` at ``lin.speed`` of every irregularity type that both the
    system and the track have (kind → (nf,) [m²/Hz])."""
    return {k: input_psd(track, k, frequency, lin.speed) for k in lin.kinds if k in track.types}


def has_input(lin, track: TrackSpectrum, frequency: np.ndarray, inputs=None) -> bool:
    """True if the track excites the system somewhere on the grid at ``lin.speed``.

    False when every input PSD is zero on the band and no wheel line falls in it
    (e.g. at a speed so low or high that the declared wavelength range of the
    spectrum maps outside the grid): the response is then zero because there is
    no input, which is not a comfort result.
    """
    S = input_psds(lin, track, frequency) if inputs is None else inputs
    if any(np.any(np.asarray(s) > 0) for s in S.values()):
        return True
    f = np.asarray(frequency, dtype=float)
    if not track.wheel_periodic:
        return False
    for kind in lin.kinds:
        if kind in track.types:
            for f0, ms, _ in track.wheel_lines(kind, lin.speed, float(f[-1])):
                if f[0] <= f0 <= f[-1] and ms > 0:
                    return True
    return False


def track_response(
    lin,
    track: TrackSpectrum,
    frequency: np.ndarray,
    rows: np.ndarray | None = None,
    quantity: str = "acceleration",
    method: str = "auto",
    out: np.ndarray | None = None,
    inputs: dict[str, np.ndarray] | None = None,
    check: bool = True,
) -> PSDResult:
    """The sweep kernel at one speed: output PSDs of ``lin`` on ``track``.

    Forms the input PSD of every irregularity type the track has
    (:func:`input_psds`) and calls :func:`rideq.response.output_psd`; adds the
    per-wheel lines of out-of-round wheels (:func:`wheel_line_powers`).

    Parameters
    ----------
    lin : the assembled system (its speed is used)
    track : the track spectrum
    frequency : strictly increasing grid [Hz]
    rows : (p, n) output rows (default ``lin.outputs``)
    quantity, method, out, check : see :func:`rideq.response.output_psd`
    inputs : the input PSDs if already formed (:func:`input_psds`)

    Returns
    -------
    PSDResult
        ``psd`` (p, nf) [m² s⁻⁴ Hz⁻¹ for acceleration] with the stability and
        accuracy flags; ``kinds`` the types that contributed.
    """
    S = input_psds(lin, track, frequency) if inputs is None else inputs
    res = output_psd(
        lin, S, frequency, quantity=quantity, rows=rows, method=method, out=out, check=check
    )
    f = np.asarray(frequency, dtype=float)
    if track.wheel_periodic and f.size > 1:  # out-of-round wheels: per-wheel lines
        bin_lines(f, wheel_line_powers(lin, track, float(f[-1]), rows, quantity), res.psd)
    return res


def wheel_line_powers(
    lin, track: TrackSpectrum, f_max: float, rows=None, quantity="acceleration", speed=None
) -> list[tuple[float, np.ndarray]]:
    """Lines (f [Hz], power per output row [unit²]) of the track's per-wheel
    components (out-of-round wheels, :class:`~rideq.track.WheelPolygon`).

    The wheels' phases are independent, so the powers add wheel by wheel with
    the per-wheel FRF and no track delay: P = Σ_j |(iω)^d D H_j(f)|²·a²/2 over
    the affected input channels j (not the pseudo-excitation of the random
    part).  ``speed`` [m/s] sets the line frequencies (default ``lin.speed``).
    """
    D = lin.outputs if rows is None else np.asarray(rows, dtype=float)
    d = {"displacement": 0, "velocity": 1, "acceleration": 2}[quantity]
    out = []
    for kind in lin.kinds:
        if kind not in track.types:
            continue
        v = lin.speed if speed is None else speed
        for f0, ms, comp in track.wheel_lines(kind, v, f_max):
            cols = [j for j, (w, k) in enumerate(lin.inputs) if k == kind and comp.acts_on(w)]
            if cols:
                h = channel_response(lin, np.array([f0]), rows=D)[0][:, cols]
                gain = (2 * np.pi * f0) ** (2 * d)
                out.append((f0, ms * gain * np.sum(np.abs(h) ** 2, axis=1)))
    return out
