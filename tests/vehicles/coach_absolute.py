"""An independent absolute-coordinate model of the 37-DOF coach, for the tests.

Written from the vehicle data file (read here with ``tomllib``) and the model
description of seed 004 (Sharma 2014; rideq's ``docs/coach37.md``), without
rideq's assembler, bodies, elements or creep code.  Every displacement is
absolute, in track-fixed axes of the straight design track (x forward, y left,
z up); the track irregularities are the geometry of stationary rails:

* rail i of wheel j lies at e_i = alignment ± gauge/2 (left +, right −) and
  z_i = vertical ± Δh/2 (Δh the cross level as a height difference);
* the wheel's lateral creepage is its velocity relative to the rail material,
  ξy = (u̇ − ẇ)/V − ψ, with ẇ = 0 on a rigid rail and ẇ = ṅ − ė the elastic
  deflection rate of a series rail node n;
* the contact position d = u − e (or u − n) sets the rolling radii
  (ξx = ẋ/V − sλd/r₀) and the gravitational stiffness (W/2)(λ/a)·d per wheel;
* the gravitational yaw moment ½Wλa(ψ − e′) per wheel sees the yaw relative to
  the rail direction e′ = ė/V.

Linear Kalker forces Fx = −f33 ξx, Fy = −f11 ξy − f12 ψ̇/V, Mz = f12 ξy − f22 ψ̇/V
(Garg & Dukkipati, *Dynamics of Railway Vehicle Systems*, 1984, ch. 7).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

G = 9.80665  # m/s², standard gravity
KINDS = ("alignment", "cross_level", "gauge", "vertical")


def file_params(path: Path) -> dict[str, float]:
    """Every numeric parameter of a vehicle TOML file, flattened over its tables."""
    data = tomllib.loads(Path(path).read_text())
    out: dict[str, float] = {}
    for value in data.values():
        if isinstance(value, dict):
            for k, v in value.items():
                if isinstance(v, int | float) and not isinstance(v, bool):
                    out[k] = float(v)
    return out


def _series(*v: float) -> float:
    return 1.0 / sum(1.0 / x for x in v)


class AbsoluteCoach:
    """M, C, K, Bk, Bc of the coach in absolute coordinates (rigid carbody).

    Equations of motion M q̈ + C q̇ + K q = Bk r + Bc ṙ, r the rail inputs per
    (wheel, kind) channel; ``self.wheel_x`` the wheel positions [m].
    """

    def __init__(self, p: dict[str, float], lateral_track: int | None = None) -> None:
        self.p = p
        series_track = bool(round(p["lateral_track"] if lateral_track is None else lateral_track))
        zb = -p["z12"]
        zf = zb - p["z24"]
        zw = zf - p["z46"]
        zr = zw - p["r0"]
        lb, lw, a, r0 = p["lb"], p["lw"], p["a"], p["r0"]
        self.wheel_x = np.array([lb + lw, lb - lw, -lb + lw, -lb - lw])
        bodies = {"carbody": ((0.0, 0.0, 0.0), ("y", "z", "roll", "pitch", "yaw"))}
        inertia = {"carbody": (p["mc"], p["Icx"], p["Icy"], p["Icz"])}
        for i, x in ((1, lb), (2, -lb)):
            bodies[f"bolster{i}"] = ((x, 0.0, zb), ("y", "z", "roll"))
            inertia[f"bolster{i}"] = (p["mB"], p["IBx"], 0.0, 0.0)
            bodies[f"bogie{i}"] = ((x, 0.0, zf), ("y", "z", "roll", "pitch", "yaw"))
            inertia[f"bogie{i}"] = (p["mBF"], p["IBFx"], p["IBFy"], p["IBFz"])
        for j, x in enumerate(self.wheel_x, start=1):
            bodies[f"wheelset{j}"] = ((x, 0.0, zw), ("y", "z", "roll", "yaw"))
            inertia[f"wheelset{j}"] = (p["mw"], p["IWx"], 0.0, p["IWz"])
        if series_track:
            for j, x in enumerate(self.wheel_x, start=1):
                for side, s in (("left", 1.0), ("right", -1.0)):
                    bodies[f"rail{j}_{side}"] = ((x, s * a, zr), ("y",))
                    inertia[f"rail{j}_{side}"] = (p["m_rail"], 0.0, 0.0, 0.0)
        self.bodies = bodies
        self.dofs = [f"{b}.{d}" for b, (_, ds) in bodies.items() for d in ds]
        n = len(self.dofs)
        self.channels = [(j, k) for j in (1, 2, 3, 4) for k in KINDS]
        nch = len(self.channels)
        self.M = np.zeros((n, n))
        for b, (_, ds) in bodies.items():
            m, ix, iy, iz = inertia[b]
            for d in ds:
                i = self.dofs.index(f"{b}.{d}")
                self.M[i, i] = {"y": m, "z": m, "roll": ix, "pitch": iy, "yaw": iz}[d]
        self.K, self.C = np.zeros((n, n)), np.zeros((n, n))
        self.Bk, self.Bc = np.zeros((n, nch)), np.zeros((n, nch))
        # the creep damping terms ∝ 1/V are kept apart (see at())
        self.C1, self.Bc1 = np.zeros((n, n)), np.zeros((n, nch))

        def spring(pa, pb, k, c):
            dlt = pa - pb
            self.K += k * np.outer(dlt, dlt)
            self.C += c * np.outer(dlt, dlt)

        for i, x in ((1, lb), (2, -lb)):
            bol, bog = f"bolster{i}", f"bogie{i}"
            for s in (1.0, -1.0):
                pc = (x, s * p["tC"], zb)
                for ax, k, c in (("z", p["kCBz"], p["cCBz"]), ("y", p["kCBy"], p["cCBy"])):
                    spring(self.row("carbody", pc, ax), self.row(bol, pc, ax), k, c)
                ps = (x, s * p["tB"], zf)
                kz = p["n_secondary"] * p["kBBFz"]
                for ax, k, c in (("z", kz, p["cBBFz"]), ("y", p["kBBFy"], p["cBBFy"])):
                    spring(self.row(bol, ps, ax), self.row(bog, ps, ax), k, c)
        kz = _series(p["kWz"], p["kSLz"], p["kSz"], p["kSSz"])
        cz = _series(p["cWz"], p["cSLz"], p["cSz"], p["cSSz"])
        ky = _series(p["kWy"], p["kSLy"], p["kSy"], p["kSSy"])
        cy = _series(p["cWy"], p["cSLy"], p["cSy"], p["cSSy"])
        W = G * (p["mc"] + 2 * p["mB"] + 2 * p["mBF"] + 4 * p["mw"]) / 4.0
        if not round(p["gravity_stiffness"]):
            W = 0.0
        lam = p["conicity"]
        f11, f12, f22, f33 = p["f11"], p["f12"], p["f22"], p["f33"]
        npr = p["n_primary"]
        for j, x in enumerate(self.wheel_x, start=1):
            ws, bog = f"wheelset{j}", ("bogie1" if j <= 2 else "bogie2")
            for s in (1.0, -1.0):
                pp = (x, s * p["tW"], zw)
                for ax, k, c in (
                    ("z", npr * p["kBFWAz"], npr * p["cBFWAz"]),
                    ("y", p["kBFWAy"], p["cBFWAy"]),
                ):
                    spring(self.row(bog, pp, ax), self.row(ws, pp, ax), k, c)
                px = (x, s * p["tW"], zf)
                spring(self.row(bog, px, "x"), self.row(ws, px, "x"), p["kBFWAx"], p["cBFWAx"])
            psi = self.row(ws, (x, 0.0, zw), "yaw")
            for side, s in (("left", 1.0), ("right", -1.0)):
                pc = (x, s * a, zr)
                uz, u, ux = (self.row(ws, pc, ax) for ax in ("z", "y", "x"))
                # rail geometry of this rail, per unit of each channel
                zrail = self.chan(j, vertical=1.0, cross_level=0.5 * s)
                e = self.chan(j, alignment=1.0, gauge=0.5 * s)
                # vertical track: F = −kz(uz − z_rail) − cz(u̇z − ż_rail)
                self.K += kz * np.outer(uz, uz)
                self.C += cz * np.outer(uz, uz)
                self.Bk += kz * np.outer(uz, zrail)
                self.Bc += cz * np.outer(uz, zrail)
                if series_track:
                    nd = self.row(f"rail{j}_{side}", pc, "y")
                    # node on the track spring: F = −ky(n − e) − cy(ṅ − ė)
                    self.K += ky * np.outer(nd, nd)
                    self.C += cy * np.outer(nd, nd)
                    self.Bk += ky * np.outer(nd, e)
                    self.Bc += cy * np.outer(nd, e)
                    dq, de = u - nd, np.zeros_like(e)  # d = u − n
                    sq, se = u - nd, e  # slip velocity u̇ − ṅ + ė
                    P = u - nd  # Fy on the wheel, −Fy on the node
                else:
                    self.K += ky * np.outer(u, u)
                    self.C += cy * np.outer(u, u)
                    self.Bk += ky * np.outer(u, e)
                    self.Bc += cy * np.outer(u, e)
                    dq, de = u, e  # d = u − e
                    sq, se = u, np.zeros_like(e)  # rail at rest: slip velocity u̇
                    P = u
                # slip velocity = sq·q̇ + se·ṙ, contact position d = dq·q − de·r; a force
                # F = a·q + b·q̇ + c·r + g·ṙ on P adds −P a to K, −P b to C, P c to Bk, P g to Bc
                # Fx = −f33(ẋ/V − sλd/r0)
                self.C1 += f33 * np.outer(ux, ux)
                self.K -= f33 * s * lam / r0 * np.outer(ux, dq)
                self.Bk -= f33 * s * lam / r0 * np.outer(ux, de)
                # Fy = −f11(slip/V − ψ) − f12 ψ̇/V − (W/2)(λ/a) d
                self.C1 += f11 * np.outer(P, sq) + f12 * np.outer(P, psi)
                self.Bc1 += -f11 * np.outer(P, se)
                self.K -= f11 * np.outer(P, psi)
                self.K += 0.5 * W * lam / a * np.outer(P, dq)
                self.Bk += 0.5 * W * lam / a * np.outer(P, de)
                # Mz = f12(slip/V − ψ) − f22 ψ̇/V + ½Wλa(ψ − e′), e′ = ė/V
                self.C1 += -f12 * np.outer(psi, sq) + f22 * np.outer(psi, psi)
                self.Bc1 += f12 * np.outer(psi, se)
                self.K += f12 * np.outer(psi, psi) - 0.5 * W * lam * a * np.outer(psi, psi)
                self.Bc1 += -0.5 * W * lam * a * np.outer(psi, e)

    def chan(self, wheel: int, **gains: float) -> np.ndarray:
        """A row over the input channels: gain per unit of (wheel, kind)."""
        r = np.zeros(len(self.channels))
        for k, g in gains.items():
            r[self.channels.index((wheel, k))] = g
        return r

    def row(self, body: str, point: tuple[float, float, float], axis: str) -> np.ndarray:
        """Displacement (or rotation, axis 'yaw') of a point of ``body`` per DOF.

        Small rotations θ = (roll, pitch, yaw) about the body's reference point c:
        u = t + θ × (p − c).
        """
        (cx, cy, cz), ds = self.bodies[body]
        rx, ry, rz = point[0] - cx, point[1] - cy, point[2] - cz
        coef = {
            "x": {"pitch": rz, "yaw": -ry},
            "y": {"y": 1.0, "yaw": rx, "roll": -rz},
            "z": {"z": 1.0, "roll": ry, "pitch": -rx},
            "yaw": {"yaw": 1.0},
        }[axis]
        r = np.zeros(len(self.dofs))
        for d, v in coef.items():
            if d in ds:
                r[self.dofs.index(f"{body}.{d}")] += v
        return r

    def at(self, V: float):
        """(M, C, K, Bk, Bc) at speed V [m/s]."""
        return self.M, self.C + self.C1 / V, self.K, self.Bk, self.Bc + self.Bc1 / V

    def lateral_psd(self, track, f, V, points):
        """One-sided lateral acceleration PSDs [(m/s²)²/Hz] of carbody floor points.

        ``points``: {name: (x, z)} on the carbody centre line; the inputs of the
        four wheels are the leading wheel's delayed by (x₁ − x_j)/V, the four
        kinds uncorrelated; ``track(kind, f)`` gives each input's PSD [m²/Hz].
        """
        M, C, K, Bk, Bc = self.at(V)
        rows = np.array([self.row("carbody", (x, 0.0, z), "y") for x, z in points.values()])
        tau = (self.wheel_x[0] - self.wheel_x) / V
        w = 2 * np.pi * np.asarray(f, dtype=float)[:, None, None]
        H = np.linalg.solve(-(w**2) * M + 1j * w * C + K, Bk + 1j * w * Bc)  # (f, n, ch)
        A = -(w**2) * (rows @ H)  # accelerations (f, point, channel)
        delay = np.exp(-1j * w[:, :, 0] * tau)  # (f, wheel)
        out = np.zeros((len(points), w.shape[0]))
        for kind in KINDS:
            cols = [self.channels.index((j, kind)) for j in (1, 2, 3, 4)]
            h = np.einsum("fpw,fw->pf", A[:, :, cols], delay)
            out += np.abs(h) ** 2 * track(kind, np.asarray(f, dtype=float))
        return dict(zip(points, out, strict=True))
