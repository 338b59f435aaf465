"""An independent generator of measured records, for testing the calibration loop.

It shares none of rideq's frequency-domain engine, simulator, profile
synthesis or effect code.  From rideq it takes only the assembled matrices
M, C, K, Bk, Bc and the output rows of the *true* vehicle (made with
``with_changes`` or attachments), then:

* synthesises its own track: Gaussian random Fourier coefficients of a spatial
  PSD written out here (ORE B176 or FRA forms, no wavelength band: content from
  0.05 Hz up to the simulation's Nyquist frequency), the wheels' inputs as exact
  FFT delays of the leading wheel's;
* optionally adds rail joints: a raised-cosine dip of depth h and length d
  every λ, evaluated in the time domain;
* optionally adds an out-of-round wheel: a·sin(2n·s/D + φ) of the distance s
  rolled, in the vertical input of one wheel only;
* integrates the first-order system with ``scipy.signal.lsim`` (its own state
  space built here from M, C, K, Bk, Bc);
* optionally adds random forces at points of the carbody (couplings at its
  ends: a cause outside rideq's effect library), band-limited white noise;
* adds white sensor noise, an 8th-order Butterworth anti-alias filter at 0.4·fs
  and decimates;
* :func:`instrument` then spoils the record as a data-acquisition chain can:
  an electrical line (16.7, 50 Hz), a DC offset, a linear drift, clipping.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

# Track spectra written out from the published forms (one-sided, per rad/m).
ORE = {"Omega_c": 0.8246, "Omega_r": 0.0206, "Omega_s": 0.4380, "b": 0.75}


def ore_psd(O, A):
    """ORE B176 vertical / alignment: A Ωc² / ((Ω² + Ωr²)(Ω² + Ωc²)) [m²/(rad/m)]."""
    O2 = O**2
    return A * ORE["Omega_c"] ** 2 / ((O2 + ORE["Omega_r"] ** 2) * (O2 + ORE["Omega_c"] ** 2))


def ore_shaped(O, A):
    """ORE B176 gauge form A Ωc² Ω² / ((Ω² + Ωr²)(Ω² + Ωc²)(Ω² + Ωs²))."""
    return ore_psd(O, A) * O**2 / (O**2 + ORE["Omega_s"] ** 2)


def fra_psd(O, A, Omega_c=0.8245, k=0.25):
    """FRA vertical / alignment: k A Ωc² / (Ω² (Ω² + Ωc²)) [m²/(rad/m)]."""
    return k * A * Omega_c**2 / (O**2 * (O**2 + Omega_c**2))


#: True spatial PSDs per irregularity type, as rail-displacement inputs [m²/(rad/m)];
#: cross-level as the height difference (2b)²·angle PSD.
TRACKS = {
    "german-low": {
        "vertical": lambda O: ore_psd(O, 4.032e-7),
        "alignment": lambda O: ore_psd(O, 2.119e-7),
        "cross_level": lambda O: (2 * ORE["b"]) ** 2 * ore_shaped(O, 4.032e-7) / ORE["b"] ** 2,
        "gauge": lambda O: ore_shaped(O, 0.532e-7),
    },
    "german-high": {"vertical": lambda O: ore_psd(O, 1.080e-6)},
    "fra-5": {"vertical": lambda O: fra_psd(O, 0.2095e-4)},
}


def joints(x, wavelength, depth, dip_length, offset=0.0):
    """Raised-cosine dips z = −(h/2)(1 + cos 2πs/d), |s| ≤ d/2, every λ [m]; and dz/dx."""
    s = (x - offset + wavelength / 2) % wavelength - wavelength / 2
    inside = np.abs(s) <= dip_length / 2
    q = 2 * np.pi / dip_length
    z = np.where(inside, -0.5 * depth * (1 + np.cos(q * s)), 0.0)
    dz = np.where(inside, 0.5 * depth * q * np.sin(q * s), 0.0)
    return z, dz


def record(
    vehicle,
    speed_kmh,
    position_m,
    *,
    direction="z",
    track="german-low",
    duration=160.0,
    fs=100.0,
    oversample=4,
    noise_rms=0.004,
    f_min=0.05,
    joint=None,
    speed_profile=None,
    seed=0,
    output=None,
    oor=None,
    forces=None,
):
    """A (time [s], acceleration [m/s²]) record of the true ``vehicle``.

    ``joint`` = dict(wavelength, depth, dip_length) adds rail joints to the
    vertical profile.  ``speed_profile`` = (v0_kmh, v1_kmh) runs at a speed
    varying linearly over the record (then the third return value is the speed
    in km/h at each sample) — the matrices are taken at the mean speed (creep
    forces depend on speed; the beam families' do not).  ``output`` names
    further outputs recorded alongside (e.g. an attachment's ``"seat.z"``):
    the acceleration is then a (k, n) array, the sensor first.  ``oor`` =
    dict(wheel, order, amplitude, diameter) adds a polygonal wheel.  ``forces`` =
    dict(points=[x, …] [m], rms=[N], band=(f_lo, f_hi) [Hz]) adds independent
    vertical random forces at carbody points (generalised force = the point's
    displacement row transposed), white in the band (4th-order Butterworth).
    """
    rng = np.random.default_rng(seed)
    fsim = fs * oversample
    settle = 20.0
    n = int(round((duration + settle) * fsim))
    t = np.arange(n) / fsim
    if speed_profile is None:
        V = np.full(n, speed_kmh / 3.6)
    else:
        V = np.linspace(speed_profile[0], speed_profile[1], n) / 3.6
    Vm = float(np.mean(V))
    z = vehicle.floor_height()
    pts = {"sensor": (position_m, 0.0, z)}
    for i, xf in enumerate((forces or {}).get("points", ())):
        pts[f"force{i}"] = (float(xf), 0.0, z)
    lin = vehicle.assemble(Vm, pts)
    x_lead = np.concatenate([[0.0], np.cumsum(0.5 * (V[1:] + V[:-1]) / fsim)])
    span = float(lin.wheel_positions[0] - lin.wheel_positions.min())
    x_lead = x_lead + span + 5.0
    # spatial profiles on a fine grid, Gaussian Fourier coefficients
    dx = float(V.min()) / fsim / 2
    L = x_lead[-1] + 10.0
    m = int(2 ** np.ceil(np.log2(L / dx)))
    Ok = 2 * np.pi * np.fft.rfftfreq(m, dx)
    dO = Ok[1]
    u = np.zeros((n, 2 * lin.Bk.shape[1]))
    kinds = lin.kinds
    prof = {}
    for kind in kinds:
        psd = TRACKS[track].get(kind)
        if psd is None:
            prof[kind] = None
            continue
        G = np.zeros(Ok.size)
        ok = Ok >= 2 * np.pi * f_min / Vm
        G[ok] = psd(Ok[ok])
        c = (rng.standard_normal(Ok.size) + 1j * rng.standard_normal(Ok.size)) * np.sqrt(G * dO) / 2
        c *= m
        zz = np.fft.irfft(c, m)
        dz = np.fft.irfft(1j * Ok * c, m)
        grid = np.arange(m) * dx
        prof[kind] = (grid, zz, dz)
    m_in = lin.Bk.shape[1]
    for col, (wheel, kind) in enumerate(lin.inputs):
        if prof[kind] is None:
            continue
        grid, zz, dz = prof[kind]
        xw = x_lead - (lin.wheel_positions[0] - lin.wheel_positions[wheel - 1])
        r = np.interp(xw, grid, zz)
        rd = np.interp(xw, grid, dz) * V
        if joint is not None and kind == "vertical":
            jz, jd = joints(xw, joint["wavelength"], joint["depth"], joint["dip_length"], 3.0)
            r, rd = r + jz, rd + jd * V
        if oor is not None and kind == "vertical" and wheel == oor["wheel"]:
            q = 2 * oor["order"] / oor["diameter"]
            ph = rng.uniform(0, 2 * np.pi)
            r = r + oor["amplitude"] * np.sin(q * xw + ph)
            rd = rd + oor["amplitude"] * q * np.cos(q * xw + ph) * V
        u[:, col] = r
        u[:, m_in + col] = rd
    # state space x = [q, q̇]:  M q̈ + C q̇ + K q = Bk r + Bc ṙ (+ Bf F)
    Minv = np.linalg.inv(lin.M)
    N = lin.n
    Bin = np.hstack([lin.Bk, lin.Bc])
    if forces:
        cb = vehicle.family.carbody
        Bf = np.vstack(
            [
                lin.outputs[lin.output_names.index(f"{cb}.force{i}.z")]
                for i in range(len(forces["points"]))
            ]
        ).T
        sos_f = signal.butter(4, forces.get("band", (0.5, 20.0)), "bandpass", fs=fsim, output="sos")
        F = signal.sosfilt(sos_f, rng.standard_normal((Bf.shape[1], n)), axis=1)
        F *= np.atleast_1d(forces["rms"])[:, None] / np.std(F, axis=1, keepdims=True)
        Bin = np.hstack([Bin, Bf])
        u = np.hstack([u, F.T])
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-Minv @ lin.K, -Minv @ lin.C]])
    B = np.vstack([np.zeros((N, Bin.shape[1])), Minv @ Bin])
    names = [f"{vehicle.family.carbody}.sensor.{direction}"] + list(output or [])
    rows = lin.outputs[[lin.output_names.index(nm) for nm in names]]
    Cy = rows @ np.hstack([-Minv @ lin.K, -Minv @ lin.C])
    D = rows @ (Minv @ Bin)
    _, y, _ = signal.lsim((A, B, Cy, D), u, t)
    y = np.atleast_2d(y.T) + noise_rms * rng.standard_normal((len(names), n))
    sos = signal.butter(8, 0.4 * fs, fs=fsim, output="sos")
    y = signal.sosfilt(sos, y, axis=1)[:, ::oversample]
    keep = int(round(settle * fs))
    tt = np.arange(y.shape[1] - keep) / fs
    kmh = V[::oversample][keep:] * 3.6
    y = y[:, keep:]
    return tt, (y[0] if output is None else y), kmh


def instrument(y, fs, *, line=None, dc=0.0, drift=0.0, clip=None, seed=0):
    """The record as a data-acquisition chain may spoil it.

    ``line`` = [(frequency [Hz], amplitude [m/s²]), …] adds sinusoids of random
    phase (traction supply 16.7 Hz, mains 50 Hz); ``dc`` an offset [m/s²];
    ``drift`` a linear drift over the record [m/s² from start to end]; ``clip``
    saturates at ±clip·r.m.s. of the (offset-free) signal.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(y.size) / fs
    out = np.array(y, dtype=float)
    for f0, a in line or []:
        out = out + a * np.sin(2 * np.pi * f0 * t + rng.uniform(0, 2 * np.pi))
    out = out + dc + drift * t / t[-1]
    if clip is not None:
        lim = clip * float(np.std(y))
        out = np.clip(out, -lim + dc, lim + dc)
    return out


def third_octave_rms(y, fs, centres):
    """Band r.m.s. [m/s²] over exact base-10 one-third-octave bands (IEC 61260-1
    edges 10^(n/10 ± 1/20)), from a periodogram of the whole record."""
    f = np.fft.rfftfreq(y.size, 1 / fs)
    P = np.abs(np.fft.rfft(y - y.mean())) ** 2 * 2 / (fs * y.size)  # one-sided PSD
    df = f[1]
    out = []
    for c in centres:
        n = np.round(10 * np.log10(c))
        lo, hi = 10 ** ((n - 0.5) / 10), 10 ** ((n + 0.5) / 10)
        sel = (f >= lo) & (f < hi)
        out.append(np.sqrt(P[sel].sum() * df))
    return np.array(out)
