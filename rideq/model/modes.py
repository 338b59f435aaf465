"""Mode diagnostics on the eigenvalues λ of an assembled system (arrays in, numbers out).

One definition of the damping ratio, ζ = −Re λ / |λ| (:func:`damping_ratio`), used by
the sweep's per-speed diagnostics (:func:`least_damped`, :func:`undamped_in_band`,
:func:`unresolved_modes`) and by :func:`rideq.analysis.modal_analysis` alike.  They
live in ``model`` (the lowest layer) so that the engine and the analyses above it can
both use them; :mod:`rideq.analysis.eigen` re-exports them.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "UNDAMPED_ZETA",
    "damping_ratio",
    "oscillatory",
    "least_damped",
    "undamped_in_band",
    "unresolved_modes",
]

UNDAMPED_ZETA = 1e-6
"""Modes with a damping ratio below this are reported as undamped (unbounded PSD peaks)."""


def damping_ratio(eigenvalues: np.ndarray) -> np.ndarray:
    """ζ = −Re λ / |λ| of each eigenvalue [-] (1 for λ = 0: no motion, nothing to damp).

    A pair λ = −ζω_n ± iω_n√(1 − ζ²) of a second-order mode gives back its ζ exactly.
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    mag = np.abs(lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 1.0)


def oscillatory(eigenvalues: np.ndarray) -> np.ndarray:
    """True for eigenvalues with a non-zero imaginary part (relative tolerance 1e-9)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    return np.abs(lam.imag) > 1e-9 * np.maximum(1.0, np.abs(lam))


def _oscillating(eigenvalues) -> tuple[np.ndarray, np.ndarray]:
    """(damped natural frequency [Hz], ζ [-]) of the oscillatory eigenvalues."""
    lam = np.asarray(eigenvalues, dtype=complex)
    lam = lam[oscillatory(lam)]
    return np.abs(lam.imag) / (2 * np.pi), damping_ratio(lam)


def least_damped(eigenvalues: np.ndarray) -> tuple[float, float]:
    """(damping ratio [-], damped natural frequency [Hz]) of the least-damped oscillatory mode.

    (1.0, NaN) if no mode oscillates.
    """
    fd, zeta = _oscillating(eigenvalues)
    if zeta.size == 0:
        return 1.0, float("nan")
    i = int(np.argmin(zeta))
    return float(zeta[i]), float(fd[i])


def undamped_in_band(eigenvalues: np.ndarray, fmin: float, fmax: float) -> list[float]:
    """Damped natural frequencies [Hz] in [fmin, fmax] of modes with ζ < :data:`UNDAMPED_ZETA`.

    Such a mode has an unbounded PSD peak: the response on a grid depends on how
    close a line falls to it.  Modes outside the band are harmless to it.  (Not
    :func:`rideq.analysis.undamped_modes`, the modes of the system without damping.)
    """
    fd, zeta = _oscillating(eigenvalues)
    sel = (zeta < UNDAMPED_ZETA) & (fd >= fmin) & (fd <= fmax)
    return sorted(set(np.round(fd[sel], 6).tolist()))


def unresolved_modes(eigenvalues: np.ndarray, frequency: np.ndarray) -> list[float]:
    """In-band damped natural frequencies [Hz] whose resonance the grid cannot resolve.

    A mode with damping ratio ζ at f_d has a half-power bandwidth 2ζf_d; below
    the local line spacing the PSD peak falls between lines and the r.m.s.
    depends on the grid (refine ``df``).  Undamped modes are not included (see
    :func:`undamped_in_band`).
    """
    f = np.asarray(frequency)
    fd, zeta = _oscillating(eigenvalues)
    inside = (fd >= f[0]) & (fd <= f[-1]) & (zeta >= UNDAMPED_ZETA)
    if f.size < 2 or not inside.any():
        return []
    spacing = np.interp(fd[inside], f[1:], np.diff(f))
    sel = 2 * zeta[inside] * fd[inside] < spacing
    return sorted(set(np.round(fd[inside][sel], 6).tolist()))
