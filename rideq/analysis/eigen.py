"""Eigen-analysis against speed and the linear hunting (critical) speed.

For the assembled system M q̈ + C(V) q̇ + K q = … at speed V the state matrix

    A = [[0, I], [−M⁻¹K, −M⁻¹C]]

has eigenvalues λ = σ ± iω_d.  Each is reported with its undamped natural
frequency |λ|/2π [Hz], damped frequency |Im λ|/2π [Hz] and damping ratio
ζ = −Re λ/|λ| [-] (ζ < 0: the mode grows), and a label from the mode's
dominant DOFs: the share of DOF i is M_ii|q_i|² / Σ_j M_jj|q_j|² with q the
displacement part of the eigenvector (its kinetic-energy distribution).

Creep makes C depend on speed as C(V) = C₀ + C₁/V, with K independent of V;
:class:`SpeedForm` extracts C₀, C₁ and K from two assemblies (and checks the
form at a third speed), so a scan over speed costs one eigenvalue problem per
speed and no re-assembly.

The **linear critical speed** is the lowest speed at which the least-damped
mode's damping ratio crosses zero, ζ_min(V) = 0.  ζ_min is a continuous
function of V; it is scanned on a grid, and the first sign change is refined
by Brent's method (:func:`scipy.optimize.brentq`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from .._progress import report, stage
from ..model import LinearSystem
from ..model.modes import (
    UNDAMPED_ZETA,
    damping_ratio,
    least_damped,
    undamped_in_band,
    unresolved_modes,
)

__all__ = [
    "SpeedForm",
    "ModalResult",
    "CriticalSpeed",
    "modal_analysis",
    "undamped_modes",
    "modes_vs_speed",
    "track_modes",
    "min_damping_ratio",
    "critical_speed",
    "mode_label",
    # eigenvalue-array diagnostics (defined in rideq.model.modes, used by the sweep too)
    "UNDAMPED_ZETA",
    "damping_ratio",
    "least_damped",
    "undamped_in_band",
    "unresolved_modes",
]

_DOF_WORDS = {
    "y": "lateral",
    "z": "bounce",
    "roll": "roll",
    "pitch": "pitch",
    "yaw": "yaw",
    "x": "longitudinal",
}


# --------------------------------------------------------------------------- speed form
@dataclass(frozen=True)
class SpeedForm:
    """M, C(V) = C₀ + C₁/V and K of a system whose speed enters only through 1/V damping.

    Attributes
    ----------
    M, K : mass and stiffness matrices [kg, N/m, …]
    C0 : speed-independent damping [N s/m, …]
    C1 : damping per unit 1/V (creep) [N, …], so that C(V) = C0 + C1/V
    dofs : DOF names
    """

    M: np.ndarray
    K: np.ndarray
    C0: np.ndarray
    C1: np.ndarray
    dofs: tuple[str, ...]

    @classmethod
    def from_builder(
        cls, assemble: Callable[[float], LinearSystem], speeds: Sequence[float] = (10.0, 40.0, 90.0)
    ) -> SpeedForm:
        """Identify the form from assemblies at two speeds, check it at a third [m/s].

        Raises
        ------
        ValueError
            If M or K change with speed or C is not affine in 1/V (then use
            :func:`modal_analysis` on each assembled system instead).
        """
        v1, v2, v3 = (float(v) for v in speeds)
        l1, l2, l3 = assemble(v1), assemble(v2), assemble(v3)
        C1 = (l1.C - l2.C) / (1.0 / v1 - 1.0 / v2)
        C0 = l1.C - C1 / v1
        form = cls(l1.M, l1.K, C0, C1, l1.dofs)
        for name, a, b in (("M", l1.M, l3.M), ("K", l1.K, l3.K), ("C", form.C(v3), l3.C)):
            scale = max(1.0, float(np.max(np.abs(b))))
            if np.max(np.abs(a - b)) > 1e-9 * scale:
                raise ValueError(f"{name} is not of the form C0 + C1/V with M, K constant")
        return form

    def C(self, speed: float) -> np.ndarray:
        """Damping matrix at ``speed`` [m/s]."""
        return self.C0 + self.C1 / float(speed)

    def state_matrix(self, speed: float) -> np.ndarray:
        """State matrix A(V) for x = [q, q̇] [1/s]."""
        n = self.M.shape[0]
        Minv = np.linalg.inv(self.M)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ self.K
        A[n:, n:] = -Minv @ self.C(speed)
        return A


def _as_form(system) -> Callable[[float], tuple[np.ndarray, np.ndarray, tuple[str, ...]]]:
    """speed → (state matrix, mass diagonal, dofs) for a Vehicle, a SpeedForm or a builder."""
    if isinstance(system, SpeedForm):
        form = system
    else:
        assemble = system.assemble if hasattr(system, "assemble") else system
        try:
            form = SpeedForm.from_builder(assemble)
        except ValueError:

            def direct(v: float):
                lin = assemble(float(v))
                return lin.state_matrix(), np.diag(lin.M), lin.dofs

            return direct
    mdiag = np.diag(form.M).copy()
    return lambda v: (form.state_matrix(float(v)), mdiag, form.dofs)


# --------------------------------------------------------------------------- one speed
@dataclass(frozen=True)
class ModalResult:
    """Eigenvalues, frequencies, damping ratios and labels at one speed.

    One entry per eigenvalue with Im λ ≥ 0 (a complex pair is reported once;
    real eigenvalues, overdamped modes, each once), ordered by undamped frequency.

    A real eigenvalue λ = −1/τ is not a vibration: it has no frequency, only a
    time constant τ [s] (:attr:`time_constant`, :attr:`overdamped`), and
    :meth:`to_pandas` lists it as a real root with ``frequency_hz`` NaN.
    ``frequency`` keeps |λ|/2π for every entry only as the sort key.

    Attributes
    ----------
    speed : [m/s]
    eigenvalues : complex eigenvalues λ [rad/s]
    frequency : undamped natural frequency |λ|/2π [Hz]
    damped_frequency : Im λ/2π [Hz] (0 for real eigenvalues)
    damping_ratio : ζ = −Re λ/|λ| [-]
    shares : (modes, dofs) kinetic-energy share of each DOF [-]
    dofs : DOF names
    labels : dominant DOFs of each mode, e.g. ``"carbody bounce 93%"``
    vectors : (dofs, modes) complex displacement parts of the eigenvectors
    """

    speed: float
    eigenvalues: np.ndarray
    frequency: np.ndarray
    damped_frequency: np.ndarray
    damping_ratio: np.ndarray
    shares: np.ndarray
    dofs: tuple[str, ...]
    labels: tuple[str, ...]
    vectors: np.ndarray = field(repr=False)

    def __len__(self) -> int:
        return int(self.eigenvalues.size)

    @property
    def overdamped(self) -> np.ndarray:
        """True for real eigenvalues (overdamped roots: no oscillation, no frequency)."""
        return self.eigenvalues.imag == 0

    @property
    def time_constant(self) -> np.ndarray:
        """τ = −1/Re λ of the real roots [s]; NaN for oscillatory modes.

        A root with Re λ > 0 (a divergence) has a negative τ: the amplitude grows as
        e^{t/|τ|}.
        """
        with np.errstate(divide="ignore"):
            tau = -1.0 / self.eigenvalues.real
        return np.where(self.overdamped, tau, np.nan)

    def least_damped(self, count: int = 5, oscillatory: bool = True) -> list[int]:
        """Indices of the ``count`` modes with the smallest damping ratio.

        ``oscillatory`` keeps only complex modes (Im λ > 0).
        """
        idx = np.arange(len(self))
        if oscillatory:
            idx = idx[self.damped_frequency > 0]
        return [int(i) for i in idx[np.argsort(self.damping_ratio[idx], kind="stable")][:count]]

    def find(self, dof: str, oscillatory: bool = True) -> int:
        """Index of the mode in which DOF ``dof`` has the largest share."""
        j = self.dofs.index(dof)
        sel = self.damped_frequency > 0 if oscillatory else np.ones(len(self), bool)
        s = np.where(sel, self.shares[:, j], -1.0)
        return int(np.argmax(s))

    def to_pandas(self, indices: Sequence[int] | None = None):
        """The modes as a :class:`pandas.DataFrame`.

        Columns: ``kind`` (``"oscillatory"`` or ``"real root"``), ``frequency_hz``
        and ``damped_frequency_hz`` [Hz] and ``damping_ratio`` [-] (NaN for a real
        root: it does not vibrate), ``time_constant_s`` [s] (real roots only),
        ``real_part`` Re λ [1/s] and ``label``.
        """
        import pandas as pd

        idx = range(len(self)) if indices is None else indices
        nan = float("nan")
        real = self.overdamped
        tau = self.time_constant
        rows = [
            {
                "mode": int(i),
                "kind": "real root" if real[i] else "oscillatory",
                "frequency_hz": nan if real[i] else float(self.frequency[i]),
                "damped_frequency_hz": nan if real[i] else float(self.damped_frequency[i]),
                "damping_ratio": nan if real[i] else float(self.damping_ratio[i]),
                "time_constant_s": float(tau[i]),
                "real_part": float(self.eigenvalues[i].real),
                "label": self.labels[i],
            }
            for i in idx
        ]
        return pd.DataFrame(rows).set_index("mode")


def _body_type(dof: str) -> tuple[str, str]:
    body, _, d = dof.rpartition(".")
    return re.sub(r"\d+", "", body), d


@lru_cache(maxsize=64)
def _label_groups(dofs: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[tuple[int, ...], ...]]:
    """The label groups of a DOF list (``"bogie yaw"``…) and the DOF indices of each."""
    groups: dict[str, list[int]] = {}
    for i, d in enumerate(dofs):
        body, dof = _body_type(d)
        groups.setdefault(f"{body} {_DOF_WORDS.get(dof, dof)}", []).append(i)
    return tuple(groups), tuple(tuple(v) for v in groups.values())


def _mode_labels(shares: np.ndarray, dofs: Sequence[str], threshold: float = 0.15) -> tuple:
    """:func:`mode_label` of every row of ``shares`` (modes × DOFs), grouped once per DOF list."""
    names, members = _label_groups(tuple(dofs))
    sums = np.zeros((shares.shape[0], len(names)))
    for g, idx in enumerate(members):  # summed in DOF order, as one mode at a time would
        for i in idx:
            sums[:, g] += shares[:, i]
    out = []
    for row in sums.tolist():
        items = sorted(zip(names, row, strict=True), key=lambda kv: -kv[1])
        keep = [kv for kv in items if kv[1] >= threshold] or items[:1]
        out.append(" + ".join(f"{k} {100 * v:.0f}%" for k, v in keep[:3]))
    return tuple(out)


def mode_label(shares: np.ndarray, dofs: Sequence[str], threshold: float = 0.15) -> str:
    """Label a mode by its dominant DOFs, grouped by body type and DOF.

    Shares of like DOFs of numbered bodies (``bogie1.yaw`` and ``bogie2.yaw``)
    are summed as ``bogie yaw``; groups above ``threshold`` (at least the
    largest) are listed with their share, e.g. ``"carbody roll 55% + carbody
    lateral 40%"``.
    """
    shares = np.asarray(shares, dtype=float)
    if shares.shape != (len(dofs),):
        raise ValueError(f"{shares.size} shares for {len(dofs)} DOFs")
    return _mode_labels(shares[None, :], dofs, threshold)[0]


def _modal(A: np.ndarray, mdiag: np.ndarray, dofs: tuple[str, ...], speed: float) -> ModalResult:
    n = mdiag.size
    lam, vec = np.linalg.eig(A)
    scale = max(1.0, float(np.max(np.abs(lam))))
    keep = lam.imag >= -1e-9 * scale
    # one of each conjugate pair: drop the Im < 0 partner (real ones are kept once)
    lam, vec = lam[keep], vec[:, keep]
    lam = np.where(np.abs(lam.imag) <= 1e-9 * scale, lam.real + 0j, lam)
    q = vec[:n]
    e = mdiag[:, None] * np.abs(q) ** 2
    tot = e.sum(axis=0)
    tot[tot == 0] = 1.0
    shares = (e / tot).T
    mag = np.abs(lam)
    order = np.lexsort((lam.imag, mag))
    lam, q, shares, mag = lam[order], q[:, order], shares[order], mag[order]
    zeta = damping_ratio(lam)
    labels = _mode_labels(shares, dofs)
    return ModalResult(
        speed=float(speed),
        eigenvalues=lam,
        frequency=mag / (2 * np.pi),
        damped_frequency=np.abs(lam.imag) / (2 * np.pi),
        damping_ratio=zeta,
        shares=shares,
        dofs=tuple(dofs),
        labels=labels,
        vectors=q,
    )


def modal_analysis(lin: LinearSystem) -> ModalResult:
    """Eigenvalues, frequencies, damping ratios and labels of an assembled system."""
    return _modal(lin.state_matrix(), np.diag(lin.M).copy(), lin.dofs, lin.speed)


def undamped_modes(lin: LinearSystem) -> ModalResult:
    """Undamped natural modes K φ = ω² M φ of a system with symmetric K.

    Damping (and creep) is ignored: this gives the classical natural
    frequencies of a suspension even where the damped modes are overdamped.
    ``damping_ratio`` is 0 and ``eigenvalues`` are iω.

    Raises
    ------
    ValueError
        If K is not symmetric (e.g. the model still has creep elements, whose
        stiffness couples lateral motion and yaw non-symmetrically).
    """
    from scipy.linalg import eigh

    K, M = lin.K, lin.M
    s = max(1.0, float(np.max(np.abs(K))))
    if np.max(np.abs(K - K.T)) > 1e-10 * s:
        raise ValueError("K is not symmetric: undamped modes need a model without creep elements")
    w2, phi = eigh(K, M)
    w = np.sqrt(np.clip(w2, 0.0, None))
    e = np.diag(M)[:, None] * np.abs(phi) ** 2
    shares = (e / e.sum(axis=0)).T
    return ModalResult(
        speed=float(lin.speed),
        eigenvalues=1j * w,
        frequency=w / (2 * np.pi),
        damped_frequency=w / (2 * np.pi),
        damping_ratio=np.zeros_like(w),
        shares=shares,
        dofs=tuple(lin.dofs),
        labels=_mode_labels(np.asarray(shares), lin.dofs),
        vectors=phi.astype(complex),
    )


def modes_vs_speed(system, speeds: Sequence[float]) -> list[ModalResult]:
    """:class:`ModalResult` at each speed [m/s].

    Parameters
    ----------
    system : a Vehicle (anything with ``assemble(speed)``), a callable
        ``speed → LinearSystem`` or a :class:`SpeedForm`
    speeds : speeds [m/s]
    """
    form = _as_form(system)
    out = []
    for v in speeds:
        A, mdiag, dofs = form(float(v))
        out.append(_modal(A, mdiag, dofs, float(v)))
    return out


def track_modes(results: Sequence[ModalResult]) -> np.ndarray:
    """Follow modes from speed to speed; returns (speeds, modes) eigenvalues [rad/s].

    Row k holds the eigenvalues of ``results[k]`` permuted so that column m
    continues the branch of column m at the previous speed.  Matching is a
    linear assignment on the distance between eigenvalues (relative to their
    size) plus one minus the modal assurance criterion of the eigenvectors.
    Branches whose eigenvalue count changes (a real pair merging into a
    complex one) end in NaN.
    """
    m = max(len(r) for r in results)
    out = np.full((len(results), m), np.nan + 0j)
    prev = results[0]
    out[0, : len(prev)] = prev.eigenvalues
    cols = np.arange(len(prev))
    for k in range(1, len(results)):
        cur = results[k]
        a, b = prev.eigenvalues, cur.eigenvalues
        d = np.abs(a[:, None] - b[None, :]) / (np.abs(a)[:, None] + np.abs(b)[None, :] + 1e-12)
        va = prev.vectors / np.linalg.norm(prev.vectors, axis=0, keepdims=True)
        vb = cur.vectors / np.linalg.norm(cur.vectors, axis=0, keepdims=True)
        mac = np.abs(va.conj().T @ vb) ** 2
        rows, cidx = linear_sum_assignment(d + (1.0 - mac))
        new_cols = np.full(len(cur), -1)
        new_cols[cidx] = cols[rows]
        free = [c for c in range(m) if c not in set(new_cols[new_cols >= 0])]
        for i in np.where(new_cols < 0)[0]:
            new_cols[i] = free.pop(0)
        out[k, new_cols] = b
        prev, cols = cur, new_cols
    return out


# --------------------------------------------------------------------------- hunting
def min_damping_ratio(system, speed: float) -> tuple[float, ModalResult]:
    """Smallest damping ratio ζ_min over all modes at ``speed`` [m/s], and the modes."""
    res = modes_vs_speed(system, [speed])[0]
    return float(np.min(res.damping_ratio)), res


@dataclass(frozen=True)
class CriticalSpeed:
    """The linear critical (hunting) speed and the scan that found it.

    Attributes
    ----------
    speed : critical speed [m/s], NaN if no crossing in the scanned range
    speed_kmh : the same [km/h]
    modes : :class:`ModalResult` at the critical speed (at the top of the scan
        if none)
    mode : index (in ``modes``) of the mode whose damping crosses zero
    scan_speeds : scanned speeds [m/s]
    scan_damping : ζ_min at each scanned speed [-]
    scan_frequency : frequency of the least-damped mode at each speed [Hz]
    scan_labels : label of the least-damped mode at each speed
    """

    speed: float
    modes: ModalResult
    mode: int
    scan_speeds: np.ndarray
    scan_damping: np.ndarray
    scan_frequency: np.ndarray
    scan_labels: tuple[str, ...]

    @property
    def speed_kmh(self) -> float:
        """Critical speed [km/h]."""
        return self.speed * 3.6

    @property
    def found(self) -> bool:
        """Whether a crossing was found in the scanned range."""
        return bool(np.isfinite(self.speed))

    @property
    def frequency(self) -> float:
        """Frequency of the critical mode at the critical speed [Hz]."""
        return float(self.modes.damped_frequency[self.mode])

    @property
    def label(self) -> str:
        """Label of the critical mode."""
        return self.modes.labels[self.mode]

    def to_pandas(self):
        """The scan as a DataFrame (speed_kmh, stable, ζ_min, frequency, label), with the
        exact crossing as an extra row flagged ``critical``."""
        import pandas as pd

        rows = [
            {
                "speed_kmh": float(v * 3.6),
                "stable": bool(z > 0),
                "min_damping_ratio": float(z),
                "frequency_hz": float(f),
                "label": lab,
                "critical": False,
            }
            for v, z, f, lab in zip(
                self.scan_speeds,
                self.scan_damping,
                self.scan_frequency,
                self.scan_labels,
                strict=True,
            )
        ]
        if self.found:
            rows.append(
                {
                    "speed_kmh": self.speed_kmh,
                    "stable": False,
                    "min_damping_ratio": 0.0,
                    "frequency_hz": self.frequency,
                    "label": self.label,
                    "critical": True,
                }
            )
        df = pd.DataFrame(rows).sort_values("speed_kmh", kind="stable")
        return df.reset_index(drop=True)


def critical_speed(
    system,
    speeds: Sequence[float] | None = None,
    *,
    xtol: float = 1e-3,
) -> CriticalSpeed:
    """Linear critical (hunting) speed: the first zero of ζ_min(V).

    Parameters
    ----------
    system : a Vehicle, a callable ``speed → LinearSystem`` or a :class:`SpeedForm`
    speeds : increasing scan grid [m/s] (default 5–200 m/s, i.e. 18–720 km/h, in
        2.5 m/s steps); the first sign change of ζ_min on it is refined
    xtol : absolute tolerance on the critical speed [m/s]

    Returns
    -------
    CriticalSpeed
        ``speed`` is NaN if ζ_min stays positive over the grid.  If the system
        is already unstable at the first grid speed, that speed is returned
        (``scan_damping[0] < 0`` tells).

    Notes
    -----
    ζ_min(V) = min over eigenvalues of −Re λ/|λ| is continuous in V (the
    eigenvalues are), so a sign change between two grid speeds brackets a
    root, which :func:`scipy.optimize.brentq` refines.  A mode that goes
    unstable and recovers between two grid speeds is missed: refine the grid.
    """
    grid = np.arange(5.0, 200.0 + 1e-9, 2.5) if speeds is None else np.asarray(speeds, float)
    if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0) or np.any(grid <= 0):
        raise ValueError("scan speeds must be an increasing grid of at least two speeds > 0 m/s")
    form = _as_form(system)

    def evaluate(v: float) -> ModalResult:
        A, mdiag, dofs = form(v)
        return _modal(A, mdiag, dofs, v)

    results = []
    with stage("hunting scan", "speeds"):  # progress when the CLI opened a task
        for k, v in enumerate(grid):
            results.append(evaluate(float(v)))
            report(k + 1, grid.size)
    zmin = np.array([float(np.min(r.damping_ratio)) for r in results])
    least = [int(np.argmin(r.damping_ratio)) for r in results]
    freqs = np.array([float(r.damped_frequency[i]) for r, i in zip(results, least, strict=True)])
    labels = tuple(r.labels[i] for r, i in zip(results, least, strict=True))
    crit = np.nan
    at = results[-1]
    if zmin[0] <= 0:
        crit, at = float(grid[0]), results[0]
    else:
        bad = np.nonzero(zmin <= 0)[0]
        if bad.size:
            k = int(bad[0])
            crit = float(
                brentq(
                    lambda v: float(np.min(evaluate(v).damping_ratio)),
                    grid[k - 1],
                    grid[k],
                    xtol=xtol,
                )
            )
            # the modes just above the crossing, where the critical mode has ζ ≤ 0
            at = evaluate(crit + xtol)
    mode = int(np.argmin(at.damping_ratio))
    return CriticalSpeed(crit, at, mode, grid, zmin, freqs, labels)
