"""Time-domain simulation of a :class:`~rideq.model.LinearSystem` over a track profile.

The vehicle runs at constant speed V over one realisation of each irregularity
type.  Every wheel reads the *same* profile at its own track coordinate

    ξ_j(t) = ξ_0 + V t − (x_1 − x_j),

so wheel j meets a track feature τ_j = (x_1 − x_j)/V after wheel 1 — the
convention of the frequency-domain engine.  The inputs of channel (j, kind) are
r = p_kind(ξ_j) and ṙ = V · dp_kind/dx(ξ_j).

The first-order system ẋ = A x + B u (x = [q, q̇], u = [r, ṙ]) is advanced with
its exact transition matrix e^{A h}; the input between two samples is the
cubic Hermite interpolant built from r and ṙ at both ends (see
:func:`discretize`).  Accelerations come from the state equation itself,
q̈ = M⁻¹(B_k r + B_c ṙ − C q̇ − K q), never from finite differences.

Accuracy.  x_{k+1} = e^{Ah} x_k + Σ_i G_i U_i (:func:`discretize`), with h = 1/fs and
U_i the coefficients of the input polynomial on the step.  With the cubic Hermite hold
the input is exact for profiles that are cubic in time over each step; for a smooth
profile its error is at most h⁴/384 · max|r⁽⁴⁾|, so the response error is O(h⁴): the
interpolant of a harmonic input at frequency f is attenuated by about (2πf h)⁴/720
(8e-3 at f = fs/4, 5e-4 at fs/8, 3e-5 at fs/16), and the error of the sampled response
is of that order or smaller (its images at fs ± f partly alias back).  The linear hold
is exact for piecewise-linear inputs and O(h²) otherwise (attenuation about
(2πf h)²/12: 0.2 at fs/4).  Accelerations of a body that follows its input
quasi-statically (below its resonance f_n) are a small difference of large terms, so
their relative error is larger by about (f_n/f)².
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from rideq.model import LinearSystem

from .spectral import band_rms, welch_psd

__all__ = [
    "ProfileLike",
    "Simulation",
    "QUANTITIES",
    "discretize",
    "simulate",
    "settling_time",
]

#: Output quantities and their units.
QUANTITIES: dict[str, str] = {
    "displacement": "m",
    "velocity": "m s-1",
    "acceleration": "m s-2",
}

_HOLD_ORDER = {"linear": 1, "cubic": 3}

# samples integrated per block: bounds the memory held for the state history
_BLOCK = 1 << 15


@runtime_checkable
class ProfileLike(Protocol):
    """What the simulator needs from a track profile.

    ``x`` are the abscissae the profile is defined on (increasing) [m];
    calling the profile gives its value at track coordinates [m] (or [rad]
    for angle types), ``derivative`` its slope d/dx [m/m] (or [rad/m]).  A
    profile may also have a ``period`` [m]: it is then taken to be defined
    everywhere (read modulo the period), otherwise the run must stay within
    ``x[0] … x[-1]``.  :class:`rideq.track.Profile` satisfies this.
    """

    x: NDArray[np.float64]

    def __call__(self, x: ArrayLike) -> NDArray[np.float64]: ...

    def derivative(self, x: ArrayLike) -> NDArray[np.float64]: ...


# --------------------------------------------------------------------------
# discretisation
# --------------------------------------------------------------------------
def discretize(
    A: ArrayLike, B: ArrayLike, h: float, order: int = 3
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact discretisation of ẋ = A x + B u for inputs polynomial in time.

    Over one step t ∈ [t_k, t_k + h] with σ = (t − t_k)/h and
    u(σ) = Σ_{i=0}^{order} σ^i U_i,

        x_{k+1} = Φ x_k + Σ_i G_i U_i,
        Φ = e^{A h},   G_i = ∫_0^h e^{A(h−s)} B (s/h)^i ds.

    Parameters
    ----------
    A : (N, N) state matrix [1/s]
    B : (N, m) input matrix
    h : time step [s]
    order : polynomial degree of the input over a step (1 = first-order hold,
        3 = cubic Hermite hold)

    Returns
    -------
    Phi : (N, N) transition matrix e^{A h}
    G : (order + 1, N, m) input matrices G_i

    Notes
    -----
    All matrices come from one matrix exponential of an augmented generator
    (Van Loan's method).  The augmented state carries the scaled Taylor
    coefficients y_i = hⁱ u⁽ⁱ⁾/i! of the input, for which
    ẏ_i = (i + 1)/h · y_{i+1}, y_order constant, and y_i(0) = U_i; the top
    block row of exp(E h) maps them onto x(h).  The result is exact (to
    rounding) whenever the input is such a polynomial on the step.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if not (h > 0 and math.isfinite(h)):
        raise ValueError(f"time step must be positive and finite, got {h!r} s")
    if order < 0:
        raise ValueError(f"hold order must be ≥ 0, got {order}")
    N, m = B.shape
    size = N + (order + 1) * m
    E = np.zeros((size, size))
    E[:N, :N] = A
    E[:N, N : N + m] = B
    for i in range(order):
        r0 = N + i * m
        E[r0 : r0 + m, r0 + m : r0 + 2 * m] = np.eye(m) * ((i + 1) / h)
    F = expm(E * h)
    Phi = F[:N, :N]
    G = np.stack([F[:N, N + i * m : N + (i + 1) * m] for i in range(order + 1)])
    return Phi, G


def _hold_coefficients(r: NDArray, rd: NDArray, h: float, order: int) -> NDArray:
    """Polynomial coefficients U_i of u = [r, ṙ] on every step.

    ``r`` and ``rd`` are (K, m) samples of the inputs and their time
    derivatives at K instants; returns (K − 1, order + 1, 2m).
    """
    r0, r1 = r[:-1], r[1:]
    d0, d1 = rd[:-1], rd[1:]
    if order == 1:
        # first-order hold on r and ṙ independently
        U0 = np.concatenate([r0, d0], axis=1)
        U1 = np.concatenate([r1 - r0, d1 - d0], axis=1)
        return np.stack([U0, U1], axis=1)
    # cubic Hermite: r(σ) = c0 + c1 σ + c2 σ² + c3 σ³, matching r and h·ṙ at both ends;
    # ṙ(σ) = (c1 + 2 c2 σ + 3 c3 σ²)/h is its exact derivative
    c0 = r0
    c1 = h * d0
    c2 = 3.0 * (r1 - r0) - h * (2.0 * d0 + d1)
    c3 = 2.0 * (r0 - r1) + h * (d0 + d1)
    zero = np.zeros_like(c3)
    return np.stack(
        [
            np.concatenate([c0, c1 / h], axis=1),
            np.concatenate([c1, 2.0 * c2 / h], axis=1),
            np.concatenate([c2, 3.0 * c3 / h], axis=1),
            np.concatenate([c3, zero], axis=1),
        ],
        axis=1,
    )


def settling_time(lin: LinearSystem, decay: float = 1e-6) -> float:
    """Time for the slowest free transient of ``lin`` to decay by ``decay`` [s].

    Parameters
    ----------
    lin : the system
    decay : amplitude ratio to decay to [-]

    Returns
    -------
    −ln(decay) / min |Re λ| over the state eigenvalues λ [s]

    Raises
    ------
    ValueError
        If the system is unstable or has an undamped (e.g. rigid-body) mode,
        whose transient never decays.
    """
    if not 0 < decay < 1:
        raise ValueError(f"decay must be in (0, 1), got {decay!r}")
    ev = np.linalg.eigvals(lin.state_matrix())
    scale = np.maximum(1.0, np.abs(ev))
    if np.any(ev.real > 1e-9 * scale):
        raise ValueError(
            f"the system is unstable at {lin.speed:.3g} m/s (an eigenvalue has Re λ > 0); "
            "a time-domain simulation would diverge"
        )
    slowest = float(np.min(-ev.real))
    if slowest <= 1e-9 * float(np.max(scale)):
        raise ValueError(
            "the system has an undamped mode (Re λ = 0), so its transient never decays; "
            "give settle= explicitly"
        )
    return -math.log(decay) / slowest


# --------------------------------------------------------------------------
# result
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Simulation:
    """Time series of the outputs of one simulated run.

    Attributes
    ----------
    time : (N,) sample times from the end of the settling period [s]
    values : (p, N) output time series, one row per name in ``output_names``
        [``units``]
    output_names : names of the p outputs (names of ``LinearSystem.outputs``)
    quantity : ``"displacement"``, ``"velocity"`` or ``"acceleration"``
    units : units of ``values`` (``"m s-2"`` for acceleration)
    speed : vehicle speed [m/s]
    fs : sample rate [Hz]
    meta : provenance: settling time [s], start coordinate [m], hold, seeds, …
    """

    time: NDArray[np.float64]
    values: NDArray[np.float64]
    output_names: tuple[str, ...]
    quantity: str
    units: str
    speed: float
    fs: float
    meta: dict[str, Any] = field(default_factory=dict, compare=False)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """Time series of one output [``units``]."""
        try:
            return self.values[self.output_names.index(name)]
        except ValueError:
            raise KeyError(
                f"unknown output {name!r}; outputs are {list(self.output_names)}"
            ) from None

    @property
    def duration(self) -> float:
        """Length of the record, N / fs [s]."""
        return self.time.size / self.fs

    def rms(self, name: str | None = None) -> float | dict[str, float]:
        """Root mean square of one output (or a dict over all outputs) [``units``]."""
        if name is not None:
            return float(np.sqrt(np.mean(self[name] ** 2)))
        return {
            n: float(np.sqrt(np.mean(v**2)))
            for n, v in zip(self.output_names, self.values, strict=True)
        }

    def band_rms(self, name: str, fmin: float, fmax: float) -> float:
        """R.m.s. of one output restricted to fmin ≤ f ≤ fmax [Hz] (see
        :func:`rideq.simulate.band_rms`) [``units``]."""
        return band_rms(self[name], self.fs, fmin, fmax)

    def welch(
        self, name: str, segment: float | None = None, nperseg: int | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Welch PSD of one output (see :func:`rideq.simulate.welch_psd`).

        Returns frequency [Hz] and one-sided PSD [``units``² Hz⁻¹].
        """
        return welch_psd(self[name], self.fs, segment=segment, nperseg=nperseg)

    def to_dataset(self):
        """The record as an :class:`xarray.Dataset` (variable named after ``quantity``,
        dims ``(output, time)``), its metadata from :data:`rideq.schema.SIMULATION`."""
        import xarray as xr

        from rideq.schema import CONVENTIONS, SIMULATION, variable

        return xr.Dataset(
            {self.quantity: variable(self.quantity, ("output", "time"), self.values, SIMULATION)},
            coords={
                "output": variable("output", "output", list(self.output_names), SIMULATION),
                "time": variable("time", "time", self.time, SIMULATION),
            },
            attrs={
                "Conventions": CONVENTIONS,
                "title": f"rideq time-domain simulation ({self.quantity})",
                "speed": self.speed,
                "speed_units": "m s-1",
                "sample_rate": self.fs,
                "sample_rate_units": "Hz",
                **{k: _attr(v) for k, v in self.meta.items()},
            },
        )

    def to_pandas(self):
        """The record as a :class:`pandas.DataFrame` indexed by time [s], one column per output."""
        import pandas as pd

        return pd.DataFrame(
            self.values.T, index=pd.Index(self.time, name="time_s"), columns=list(self.output_names)
        )


def _attr(v: Any) -> Any:
    """A value netCDF attributes can hold."""
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, int | float | str):
        return v
    return str(v)


# --------------------------------------------------------------------------
# the simulator
# --------------------------------------------------------------------------
def _is_spectrum(obj: Any) -> bool:
    return hasattr(obj, "spatial") and hasattr(obj, "wavelength_limits")


def simulate(
    lin: LinearSystem,
    profiles: Any,
    duration: float,
    fs: float,
    outputs: Sequence[str] | str | None = None,
    quantity: str = "acceleration",
    *,
    seed: int | None = None,
    settle: float | str = "auto",
    start: float | None = None,
    hold: str = "cubic",
    dx: float | None = None,
    wheel_inputs: Sequence = (),
) -> Simulation:
    """Simulate ``lin`` running at ``lin.speed`` over track profiles.

    Parameters
    ----------
    lin : the assembled system (its ``speed`` is the running speed) [m/s]
    profiles : the track input, either
        - a mapping irregularity type → profile (any :class:`ProfileLike`, such as
          :class:`rideq.track.Profile`) or → track spectrum; or
        - one track spectrum (``rideq.load_track(...)``) used for every type
          the system has.
        Profiles are synthesised from spectra with
        :func:`rideq.track.synthesize_profile`, long enough for the run, with
        independent seeds per type drawn from ``seed``.  Every type in
        ``lin.kinds`` needs an entry; map a type to ``None`` to hold it at zero.
    duration : length of the returned record, after settling [s]
    fs : sample rate [Hz]; resolve the highest frequency of interest with at
        least four samples per period
    outputs : names of ``lin.output_names`` to return (default: all)
    quantity : ``"acceleration"`` (default), ``"velocity"`` or ``"displacement"``
    seed : seed for profile synthesis (only used with spectra)
    settle : time simulated and discarded before the record starts [s], or
        ``"auto"`` for :func:`settling_time` (free transients decayed by 10⁻⁶)
    start : track coordinate of wheel 1 at the start of settling [m]; default:
        the first point where every wheel is on the profile
    hold : input model between samples, ``"cubic"`` (default, cubic Hermite
        from r and ṙ) or ``"linear"`` (first-order hold on r and ṙ)
    dx : grid step of synthesised profiles [m]; default λ_min/16, with λ_min the
        spectrum's shortest wavelength (the profile's own interpolation error is
        then below 1e-4 at λ_min)
    wheel_inputs : per-wheel periodic inputs (:class:`~rideq.track.WheelPolygon`,
        out-of-round wheels) added to the affected wheels' channels, each wheel
        with its own random phase drawn from ``seed``; default: the
        ``wheel_periodic`` components of ``profiles`` when it is one spectrum

    Returns
    -------
    Simulation
        The record: ``time`` [s] from the end of settling, ``values`` per
        output in ``units``.

    Notes
    -----
    Wheel j is at ξ_j(t) = ξ_0 + V t − (x_1 − x_j) and the run starts at rest; the
    transition of the state is exact and the input between samples is the only
    approximation (its accuracy: this module's docstring, "Accuracy").
    Accelerations are q̈ = M⁻¹(B_k r + B_c ṙ − C q̇ − K q) at each sample;
    velocities and displacements are rows of the state.
    """
    settle_time = _checked_settle(lin, duration, fs, quantity, hold, settle)
    names = _output_names(lin, outputs)
    rows = np.array([lin.output_index(n) for n in names], dtype=int)
    V = float(lin.speed)
    h = 1.0 / fs
    n_settle = int(math.ceil(settle_time * fs))
    n_keep = int(round(duration * fs))
    if n_keep < 1:
        raise ValueError(f"duration {duration} s at {fs} Hz gives no samples")
    t_end = (n_settle + n_keep - 1) * h

    track_inputs, xi0, seeds = _track_inputs(
        lin, profiles, fs, t_end, seed, dx, start, wheel_inputs
    )
    values = _integrate(lin, rows, quantity, hold, h, n_settle, n_keep, track_inputs)
    meta = {
        "settle": n_settle * h,
        "settle_units": "s",
        "start": xi0,
        "start_units": "m",
        "hold": hold,
        "scheme": f"exact transition e^(Ah), {hold} input hold",
        "system": str(lin.meta.get("model", "")),
    }
    if seed is not None:
        meta["seed"] = seed
    meta.update(seeds)
    return Simulation(
        time=np.arange(n_keep) * h,
        values=values,
        output_names=tuple(names),
        quantity=quantity,
        units=QUANTITIES[quantity],
        speed=V,
        fs=float(fs),
        meta=meta,
    )


def _track_inputs(lin, profiles, fs, t_end, seed, dx, start, wheel_inputs):
    """(inputs(kk) → (r, ṙ) at sample indices kk, ξ_0 [m], profile seeds): the profiles
    resolved (synthesised from spectra where needed) long enough for the run, and the
    per-wheel periodic inputs with their random phases."""
    V = float(lin.speed)
    h = 1.0 / fs
    offsets = np.array([lin.wheel_positions[0] - lin.wheel_positions[w - 1] for w, _ in lin.inputs])
    span = float(np.max(offsets, initial=0.0)) - float(np.min(offsets, initial=0.0))
    resolved, seeds = _resolve_profiles(lin, profiles, V * t_end + span, V, fs, seed, dx)
    xi0 = _start_coordinate(resolved, lin, offsets, V * t_end, start)
    from rideq.track import TrackSpectrum

    if not wheel_inputs and isinstance(profiles, TrackSpectrum):
        wheel_inputs = profiles.wheel_periodic
    wheel_phases = np.random.default_rng([0 if seed is None else seed, 7]).uniform(
        0.0, 2 * math.pi, (len(wheel_inputs), len(lin.inputs))
    )

    def track_inputs(kk):
        """r, ṙ of every input channel at samples kk."""
        xi = xi0 + V * kk * h
        r, rd = _inputs(resolved, lin, offsets, xi, V)
        _add_wheel_inputs(r, rd, wheel_inputs, wheel_phases, lin, offsets, xi, V)
        return r, rd

    return track_inputs, xi0, seeds


def _checked_settle(lin, duration, fs, quantity, hold, settle) -> float:
    """Check the arguments of :func:`simulate`; the settling time [s]."""
    if not isinstance(lin, LinearSystem):
        raise TypeError(f"lin must be a rideq.model.LinearSystem, got {type(lin).__name__}")
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity must be one of {list(QUANTITIES)}, got {quantity!r}")
    if hold not in _HOLD_ORDER:
        raise ValueError(f"hold must be one of {list(_HOLD_ORDER)}, got {hold!r}")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be positive and finite, got {duration!r} s")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"sample rate must be positive and finite, got {fs!r} Hz")
    if isinstance(settle, str):
        if settle != "auto":
            raise ValueError(f"settle must be a time [s] or 'auto', got {settle!r}")
        return settling_time(lin)
    settle_time = float(settle)
    if not (math.isfinite(settle_time) and settle_time >= 0):
        raise ValueError(f"settle must be ≥ 0 and finite, got {settle!r} s")
    if not lin.is_stable():
        raise ValueError(
            f"the system is unstable at {lin.speed:.3g} m/s; a time-domain simulation would diverge"
        )
    return settle_time


def _output_maps(lin: LinearSystem, rows, quantity: str, A, B):
    """(Cx, Du): output = Cx·x + Du·[r, ṙ] for the requested quantity."""
    n, m = lin.n, len(lin.inputs)
    D = lin.outputs[rows]  # (p, n)
    if quantity == "displacement":
        return np.hstack([D, np.zeros_like(D)]), np.zeros((len(rows), 2 * m))
    if quantity == "velocity":
        return np.hstack([np.zeros_like(D), D]), np.zeros((len(rows), 2 * m))
    return D @ A[n:], D @ B[n:]  # D·[−M⁻¹K, −M⁻¹C], D·M⁻¹[B_k, B_c]


def _integrate(lin, rows, quantity, hold, h, n_settle, n_keep, track_inputs) -> NDArray:
    """Integrate from rest over n_settle + n_keep samples in blocks; the kept outputs.

    ``track_inputs(kk) → (r, ṙ)`` gives the inputs at sample indices kk."""
    A, B = lin.state_space()
    order = _HOLD_ORDER[hold]
    Phi, G = discretize(A, B, h, order)
    Gcat = np.concatenate(list(G), axis=1)  # (2n, (order+1)·2m)
    Cx, Du = _output_maps(lin, rows, quantity, A, B)
    n_total = n_settle + n_keep
    values = np.empty((len(rows), n_keep))
    x = np.zeros(2 * lin.n)
    k0 = 0
    while k0 < n_total:
        k1 = min(n_total, k0 + _BLOCK)
        # samples k0 … k1 (one past the block, for the hold on the last step)
        kk = np.arange(k0, min(k1 + 1, n_total))
        r, rd = track_inputs(kk)
        X = np.empty((kk.size, 2 * lin.n))
        X[0] = x
        if kk.size > 1:
            U = _hold_coefficients(r, rd, h, order).reshape(kk.size - 1, -1)
            _recurse(Phi, U @ Gcat.T, X)
        # keep samples k0 … k1−1 (the last one starts the next block)
        nb = k1 - k0
        lo = max(0, n_settle - k0)
        if lo < nb:
            u = np.concatenate([r[lo:nb], rd[lo:nb]], axis=1)
            values[:, k0 + lo - n_settle : k1 - n_settle] = (X[lo:nb] @ Cx.T + u @ Du.T).T
        x = X[-1] if kk.size > nb else X[nb - 1]
        k0 = k1
    return values


def _recurse(Phi: NDArray, W: NDArray, X: NDArray) -> None:
    """X[k+1] = Φ X[k] + W[k] in place (X[0] given)."""
    PhiT = Phi.T
    for k in range(W.shape[0]):
        np.dot(X[k], PhiT, out=X[k + 1])
        X[k + 1] += W[k]


def _output_names(lin: LinearSystem, outputs) -> list[str]:
    if outputs is None:
        names = list(lin.output_names)
    elif isinstance(outputs, str):
        names = [outputs]
    else:
        names = list(outputs)
    if not names:
        raise ValueError("no outputs requested")
    for nm in names:
        lin.output_index(nm)  # raises with the list of names
    return names


class _ScaledProfile:
    """A profile multiplied by a constant factor (keeps x and period)."""

    def __init__(self, base, factor: float) -> None:
        self.base, self.factor = base, float(factor)
        self.x = base.x
        if hasattr(base, "period"):
            self.period = base.period

    def __call__(self, x: ArrayLike) -> NDArray[np.float64]:
        return self.factor * self.base(x)

    def derivative(self, x: ArrayLike) -> NDArray[np.float64]:
        return self.factor * self.base.derivative(x)


class ProfileWithPeriodic:
    """A random profile plus the periodic components of its spectrum (joints, welds).

    Each component is a :class:`~rideq.track.PeriodicComponent` with its own
    phase [rad] (the position of the first dip)."""

    def __init__(self, base, components, phases) -> None:
        self.base, self.components, self.phases = base, tuple(components), tuple(phases)
        self.x = base.x
        if hasattr(base, "period"):
            self.period = base.period

    def __call__(self, x: ArrayLike) -> NDArray[np.float64]:
        out = np.asarray(self.base(x), dtype=float)
        for c, ph in zip(self.components, self.phases, strict=True):
            out = out + c.profile(x, ph)
        return out

    def derivative(self, x: ArrayLike) -> NDArray[np.float64]:
        out = np.asarray(self.base.derivative(x), dtype=float)
        for c, ph in zip(self.components, self.phases, strict=True):
            out = out + c.profile(x, ph, derivative=True)
        return out


def _resolve_profiles(lin, profiles, needed, V, fs, seed, dx):
    """Map every kind of ``lin`` to a ProfileLike (or None = zero input)."""
    kinds = lin.kinds
    if _is_spectrum(profiles):
        profiles = dict.fromkeys(kinds, profiles)
    if not isinstance(profiles, Mapping):
        raise TypeError("profiles must be a track spectrum or a mapping type → profile or spectrum")
    missing = [k for k in kinds if k not in profiles]
    if missing:
        raise ValueError(
            f"no profile for irregularity type(s) {missing}; the system is driven by {list(kinds)} "
            "(map a type to None to hold it at zero)"
        )
    child = np.random.SeedSequence(seed).spawn(len(kinds))
    resolved: dict[str, ProfileLike | None] = {}
    seeds: dict[str, int] = {}
    for kind, ss in zip(kinds, child, strict=True):
        p = profiles[kind]
        if p is None:
            resolved[kind] = None
        elif _is_spectrum(p):
            from rideq.track import synthesize_profile

            lam_min = float(min(p.wavelength_limits))
            step = dx if dx is not None else lam_min / 16.0
            kseed = int(ss.generate_state(1)[0]) if seed is not None else None
            # a little extra length so rounding of the grid never cuts the run short
            prof = synthesize_profile(p, kind, needed + 4.0 * step + 1.0, step, seed=kseed)
            if p.quantity(kind) == "angle":
                # vehicle inputs are rail displacements: an angle spectrum (ORE
                # cross-level, over 2b) becomes the height difference 2b·φ, as in
                # rideq.excitation.input_psd
                prof = _ScaledProfile(prof, 2.0 * float(p.component(kind).parameters["b"]))
            periodic = [c for c in getattr(p, "periodic", ()) if c.kind == kind]
            if periodic:
                rng = np.random.default_rng(ss)
                phases = rng.uniform(0.0, 2 * math.pi, len(periodic))
                prof = ProfileWithPeriodic(prof, periodic, phases)
            resolved[kind] = prof
            if kseed is not None:
                seeds[f"seed_{kind}"] = kseed
        elif isinstance(p, ProfileLike):
            resolved[kind] = p
        else:
            raise TypeError(
                f"profile for {kind!r} must be a profile (x, __call__, derivative) or a spectrum, "
                f"got {type(p).__name__}"
            )
    return resolved, seeds


def _start_coordinate(resolved, lin, offsets, travel, start) -> float:
    """Track coordinate of wheel 1 at t = 0, checked against every profile's extent.

    A profile with a ``period`` attribute is read modulo its period (it is
    defined everywhere); a run longer than a period repeats it, with a warning.
    Other profiles must cover the whole run.
    """
    back = float(np.max(offsets, initial=0.0))  # how far the last wheel trails wheel 1
    ahead = float(-np.min(offsets, initial=0.0))
    bounded = [p for p in resolved.values() if p is not None and not _period(p)]
    periodic = [p for p in resolved.values() if p is not None and _period(p)]
    if bounded:
        lo = max(float(p.x[0]) for p in bounded)
        hi = min(float(p.x[-1]) for p in bounded)
    elif periodic:
        lo = max(float(p.x[0]) for p in periodic)
        hi = math.inf
    else:
        return 0.0 if start is None else float(start)
    xi0 = lo + back if start is None else float(start)
    first, last = xi0 - back, xi0 + travel + ahead
    if first < lo - 1e-9 or last > hi + 1e-9:
        raise ValueError(
            f"the run needs the profile on [{first:.2f}, {last:.2f}] m "
            f"({last - first:.1f} m at {lin.speed:.3g} m/s) but the profiles cover "
            f"[{lo:.2f}, {hi:.2f}] m; use a longer profile or a shorter run"
        )
    for p in periodic:
        if last - first > _period(p) * (1 + 1e-12):
            warnings.warn(
                f"the run covers {last - first:.1f} m of track, more than the {_period(p):.1f} m "
                "period of a profile: the profile repeats",
                stacklevel=3,
            )
            break
    return xi0


def _period(p) -> float:
    per = getattr(p, "period", None)
    try:
        per = float(per)
    except (TypeError, ValueError):
        return 0.0
    return per if math.isfinite(per) and per > 0 else 0.0


def _add_wheel_inputs(r, rd, components, phases, lin, offsets, xi1, V) -> None:
    """Add per-wheel periodic inputs (out-of-round wheels) to r and ṙ in place: the
    displacement a·sin(2n·ξ_j/D + φ_ij) of component i at wheel j's coordinate."""
    for i, c in enumerate(components):
        for j, (wheel, kind) in enumerate(lin.inputs):
            if kind == c.kind and c.acts_on(wheel):
                xi = xi1 - offsets[j]
                r[:, j] += c.displacement(xi, phases[i, j])
                rd[:, j] += V * c.displacement(xi, phases[i, j], derivative=True)


def _inputs(resolved, lin, offsets, xi1, V):
    """r and ṙ of every input channel at wheel-1 coordinates ``xi1`` → two (K, m) arrays."""
    K = xi1.size
    m = len(lin.inputs)
    r = np.zeros((K, m))
    rd = np.zeros((K, m))
    for j, (_, kind) in enumerate(lin.inputs):
        p = resolved[kind]
        if p is None:
            continue
        xi = xi1 - offsets[j]
        r[:, j] = p(xi)
        rd[:, j] = V * np.asarray(p.derivative(xi), dtype=float)
    return r, rd
