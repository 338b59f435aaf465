"""Frequency-response and random-vibration engine.

For a :class:`~rideq.model.LinearSystem` at speed V the displacement response
of DOF vector q to input channel j (wheel w_j, irregularity type k_j) is

    H_j(f) = (K − ω²M + iωC)⁻¹ (B_k + iω B_c)_j ,   ω = 2πf.

Irregularity types are mutually uncorrelated; each is fully coherent between
wheels, wheel j seeing it a delay τ_j = (x_1 − x_j)/V after wheel 1.  Summing
the channels of one type with their delays is the pseudo-excitation of that
type (one right-hand side per type, not per wheel):

    H_k(f) = Σ_{j: k_j = k} H_j(f) e^{−iωτ_j},
    G_y(f) = Σ_k |(iω)^d D H_k(f)|² S_k(f; V)

with D the output rows and d = 0, 1, 2 for displacement, velocity,
acceleration.  The delays are exact: this is the wheelbase and bogie-base
filtering.  :func:`geometric_filter` gives the closed form of seed 002
eq. (16) for explanation and tests.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ._validate import frequency_grid
from .model import LinearSystem
from .model.system import ModelError, coupled_blocks

__all__ = [
    "validate_frequency",
    "modal_basis",
    "is_stable",
    "channel_response",
    "frequency_response",
    "output_psd",
    "PSDResult",
    "decoupled_blocks",
    "is_passive",
    "response_psd",
    "geometric_filter",
    "filter_frequencies",
]

_QUANTITY_ORDER = {"displacement": 0, "velocity": 1, "acceleration": 2}
_SINGULAR = (
    "the dynamic stiffness K - w^2 M + i w C is numerically singular at a frequency of the "
    "grid: check for an extremely light body or an extremely stiff element"
)


def validate_frequency(frequency: Sequence[float] | np.ndarray) -> np.ndarray:
    """Check a frequency grid: 1-D real numbers (no booleans, strings or complex values),
    at least one and at most :data:`rideq._validate.MAX_LINES` lines, finite, > 0,
    strictly increasing [Hz] — :func:`rideq._validate.frequency_grid`, the one grid
    check (an :class:`~rideq.errors.InputError`, a ValueError, naming ``frequency``)."""
    return frequency_grid(frequency, "frequency", min_lines=1, bounded=True)


def channel_response(
    lin: LinearSystem, frequency: np.ndarray, rows: np.ndarray | None = None
) -> np.ndarray:
    """Displacement FRF of outputs to each input channel, by batched direct solve.

    Parameters
    ----------
    lin : the assembled system
    frequency : frequencies [Hz]
    rows : (p, n) output rows; default ``lin.outputs``

    Returns
    -------
    ndarray, complex, shape (nf, p, m) [m per m of input]
    """
    f = validate_frequency(frequency)
    D = lin.outputs if rows is None else np.asarray(rows)
    w = 2 * np.pi * f
    Z = lin.K[None] - (w**2)[:, None, None] * lin.M[None] + 1j * w[:, None, None] * lin.C[None]
    F = lin.Bk[None] + 1j * w[:, None, None] * lin.Bc[None]
    try:
        X = np.linalg.solve(Z, F)  # (nf, n, m)
    except np.linalg.LinAlgError:
        raise ModelError(_SINGULAR) from None
    return np.einsum("pn,fnm->fpm", D, X)


MODAL_CONDITION_LIMIT = 1e6
"""Largest eigenvector-matrix condition number accepted by the modal path.

Modal superposition loses about cond(V)·ε of relative accuracy; above this
limit (near-defective systems, e.g. close to a hunting bifurcation) the engine
falls back to the direct solve."""

FORWARD_ERROR_LIMIT = 1e-6
"""The accuracy promised for every result flagged ``accurate`` [-].

A bound on the error of each output PSD, relative to that output's largest PSD on the
checked lines: |G_computed − G_exact| ≤ FORWARD_ERROR_LIMIT · max G on each sampled
line (up to 16 spread over the grid plus the line nearest each mode in the band, where
the response peaks).  The bound is a posteriori and rigorous to first order in the
rounding unit ε, whatever the BLAS kernel: the componentwise (Skeel) bound
|ΔX| ≤ |Z⁻¹|(|r| + γ(|K||X| + ω|C||X| + ω²|M||X| + |F|)) of the solution error from
the residual r = F − Z X (Higham, *Accuracy and Stability of Numerical Algorithms*,
2nd ed., 2002, §7.2 and §12.1), |Z⁻¹| formed from the row- and column-equilibrated Z
with its own inversion error added, carried to the outputs and to the PSD.  A result
whose bound exceeds the limit is NaN with ``accurate = False``."""

MODAL_ERROR_LIMIT = 1e-8
"""Largest bound (as :data:`FORWARD_ERROR_LIMIT`) accepted from the modal path before
the direct solve is used instead: 100× inside the promise, the margin for the lines
between the checked ones."""

_CERTIFY_LIMIT = 1e-3
"""Largest n·κ∞(Z_equilibrated)·ε for which the first-order bound is trusted; beyond it
the line cannot be certified and the bound is infinite."""

_BLOCK_LINES = 1024  # most lines per frequency block: the working arrays (≤ 2 MiB) stay in cache

_SERIAL_PRODUCT = 1 << 16
"""Largest size m·k·n of one complex matrix product in the modal kernel.  OpenBLAS 0.3
multiplies a complex product this small on one thread (measured: 51 200 on one, 102 400
on two).  The products are thin (inner dimension J wheels or the modes), so threads bring
nothing: on a shared 2-core machine a threaded 100 × 8 × 1024 zgemm took up to 6× the
single-thread time, and the idle threads spin after each call (up to ~0.1 s), doubling
the process CPU time.  The kernel stacks sub-blocks of lines sized to stay below it."""


def modal_basis(lin: LinearSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """State-space eigen-decomposition A = V Λ V⁻¹ of the system.

    Returns
    -------
    lam : (2n,) eigenvalues [rad/s]
    V : (2n, 2n) right eigenvectors (columns) for x = [q, q̇]
    W : (2n, n) the rows of V⁻¹ acting on the force half, times M⁻¹
        (modal participation of a generalised force)
    cond : 1-norm condition number ‖V‖₁‖V⁻¹‖₁ of the eigenvector matrix [-]
    """
    return _eig(lin.M, lin.C, lin.K)[:4]


def _eig(M: np.ndarray, C: np.ndarray, K: np.ndarray):
    """(λ, V, W, cond, ‖A‖₁) of the state matrix of M, C, K (see :func:`modal_basis`)."""
    n = M.shape[0]
    A, Minv = _state(M, C, K)
    lam, V = np.linalg.eig(A)
    norm = float(np.linalg.norm(A, 1))
    try:
        Vinv = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return lam, V, np.full((2 * n, n), np.nan), np.inf, norm
    cond = float(np.linalg.norm(V, 1) * np.linalg.norm(Vinv, 1))
    if not np.isfinite(cond):
        return lam, V, np.full((2 * n, n), np.nan), np.inf, norm
    return lam, V, Vinv[:, n:] @ Minv, cond, norm


def _state(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, M⁻¹): the state matrix [0 I; −M⁻¹K −M⁻¹C]; ModelError if M is singular."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ C
    if not np.isfinite(A).all():  # M numerically singular (a massless body): no modal basis
        raise ModelError(
            "the mass matrix is numerically singular (M^-1 K or M^-1 C is not finite): check "
            "for a body or attachment with a vanishing mass or inertia"
        )
    return A, Minv


def _eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The eigenvalues alone of the state matrix of M, C, K (LAPACK geev without
    vectors: they may differ from :func:`_eig`'s in the last bits)."""
    return np.linalg.eigvals(_state(M, C, K)[0])


def is_stable(eigenvalues: np.ndarray, tol: float = 1e-9) -> bool:
    """True if every eigenvalue has Re λ < tol·max(1, |λ|) (as LinearSystem.is_stable)."""
    ev = np.asarray(eigenvalues)
    return bool(np.all(ev.real < tol * np.maximum(1.0, np.abs(ev))))


def is_passive(lin: LinearSystem) -> bool:
    """True if C and K are symmetric positive semi-definite (no creep): then no mode grows.

    With M ≻ 0 and C, K ⪰ 0 the energy ½q̇ᵀMq̇ + ½qᵀKq never increases, so every
    eigenvalue has Re λ ≤ 0 (Re λ = 0 only for undamped modes).  This decides
    stability where the eigenvalues of an extreme model (stiffnesses spanning
    20 decades) are too inaccurate to show the sign of their real parts.
    """
    if not lin.symmetric:
        return False
    for X in (lin.C, lin.K):
        if not np.allclose(X, X.T, rtol=0, atol=1e-12 * max(np.abs(X).max(), 1e-300)):
            return False
        if np.linalg.eigvalsh(X).min() < -1e-12 * max(np.abs(X).max(), 1e-300) * X.shape[0]:
            return False
    return True


def decoupled_blocks(lin: LinearSystem) -> list[np.ndarray]:
    """DOF index sets of the mutually uncoupled subsystems (e.g. vertical and lateral).

    Two DOFs are coupled when M, C or K has a non-zero entry between them; the
    blocks are the connected components of that graph, in order of their first
    DOF (:func:`rideq.model.system.coupled_blocks`).  Each block has its own
    modes, so the engine solves them separately.
    """
    return coupled_blocks(lin.M, lin.C, lin.K)


class _Engine:
    """One assembled system prepared for the frequency kernels.

    Holds, per decoupled block, its modal basis, the output mode shapes
    O = D V and the modal participations W·(B_k + λB_c) of each irregularity type
    and wheel (B_c folded in by the identity of :meth:`modal_ready`); per frequency
    block the kernels then need one reciprocal per mode and line (shared by all
    types), the delays applied to the participations (not to (type × output × wheel
    × line) intermediates) and one product over the modes, in stacked sub-blocks of
    lines small enough for one BLAS thread (:data:`_SERIAL_PRODUCT`).
    """

    def __init__(
        self, lin: LinearSystem, rows: np.ndarray, kinds: Sequence[str], lean: bool = False
    ) -> None:
        """``lean``: a stable block that no output row reads gets its eigenvalues alone
        (its stability), no modal basis — for :func:`output_psd` without its accuracy
        check, whose outputs it cannot change (its Bauer–Fike bound is formed only if
        :attr:`eig_error` is read)."""
        self.lin = lin
        self.D = rows
        delays = lin.delays()
        wheels = sorted({w for w, _ in lin.inputs})
        self.tau = np.array([delays[[w for w, _ in lin.inputs].index(wh)] for wh in wheels])
        n = lin.n
        self.kinds = [k for k in lin.kinds if k in kinds]
        bk = np.zeros((len(self.kinds), n, len(wheels)))
        bc = np.zeros_like(bk)
        for j, (wh, k) in enumerate(lin.inputs):
            if k in self.kinds:
                bk[self.kinds.index(k), :, wheels.index(wh)] += lin.Bk[:, j]
                bc[self.kinds.index(k), :, wheels.index(wh)] += lin.Bc[:, j]
        self.bk, self.bc = bk, bc
        self.blocks = []
        self.eigenvalues = []
        self.cond = 0.0
        self._eig_error = 0.0  # Bauer–Fike bound cond(V)·ε·‖A‖ on the eigenvalue errors
        self._lean: list = []  # stable blocks given their eigenvalues alone (lean)
        for idx in decoupled_blocks(lin):
            sub = np.ix_(idx, idx)
            if lean and not np.any(rows[:, idx]):
                lam = _eigenvalues(lin.M[sub], lin.C[sub], lin.K[sub])
                if is_stable(lam):
                    self.eigenvalues.append(lam)
                    self._lean.append(sub)
                    continue
                # (an unstable block: its basis and error bound as for any other)
            lam, V, W, cond, norm = _eig(lin.M[sub], lin.C[sub], lin.K[sub])
            self.eigenvalues.append(lam)
            self.cond = max(self.cond, cond)
            self._eig_error = max(self._eig_error, cond * np.finfo(float).eps * norm)
            ks = [i for i in range(len(self.kinds)) if bk[i][idx].any() or bc[i][idx].any()]
            ps = np.flatnonzero(np.any(rows[:, idx] != 0, axis=1))
            self.blocks.append((idx, lam, V, W, ks, ps))
        self.eigenvalues = np.concatenate(self.eigenvalues) if self.eigenvalues else np.zeros(0)
        self._modal = None
        self._stacked: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def eig_error(self) -> float:
        """Bauer–Fike bound cond(V)·ε·‖A‖ on the eigenvalue errors [rad/s], over every
        block (those given their eigenvalues alone get their basis here, on demand)."""
        for sub in self._lean:
            *_, cond, norm = _eig(self.lin.M[sub], self.lin.C[sub], self.lin.K[sub])
            self._eig_error = max(self._eig_error, cond * np.finfo(float).eps * norm)
        self._lean = []
        return self._eig_error

    @property
    def stable(self) -> bool:
        """Stable by the eigenvalues, or passive (then Re λ ≤ 0 whatever their rounding)."""
        return is_stable(self.eigenvalues) or is_passive(self.lin)

    def modal_ready(self) -> bool:
        """Prepare the modal data; False if an eigenvector matrix is ill-conditioned."""
        if not self.cond < MODAL_CONDITION_LIMIT:
            return False
        if self._modal is None:
            self._modal = []
            for idx, lam, V, W, ks, ps in self.blocks:
                if not ks:
                    continue
                nb, m, J = idx.size, lam.size, self.tau.size
                # participations of B_k and B_c per type and wheel (m, K_b, 2J), folded into
                # one per wheel (m·K_b, J): (A + iωC)/(iω − λ) = (A + λC)/(iω − λ) + C and
                # Σ_m V_qm C_m = 0 (V[:n] W = 0, the upper-right block of V V⁻¹ = I)
                AB = np.einsum(
                    "mn,knj->mkj", W, np.concatenate([self.bk, self.bc], axis=2)[np.ix_(ks, idx)]
                )
                AC = (AB[:, :, :J] + lam[:, None, None] * AB[:, :, J:]).reshape(m * len(ks), J)
                O = self.D[np.ix_(ps, idx)] @ V[:nb]  # (p_b, m) output mode shapes
                rows = (O, ps, np.ix_(ks, ps))
                full = (V[:nb], idx, np.ix_(ks, idx))
                # the DOFs and the outputs in one product (the accuracy check needs both)
                both_at = np.concatenate([idx, self.lin.n + ps])
                both = (np.vstack([V[:nb], O]), both_at, np.ix_(ks, both_at))
                self._modal.append((lam, AC, ks, {False: rows, True: full, "both": both}))
        return True

    def responses(self, w: np.ndarray, method: str, dofs: bool | str = False) -> np.ndarray:
        """Displacement responses Y[k, p, f] of the outputs per unit irregularity.

        With ``dofs`` the outputs are all the DOFs (Y[k, n, f], for the residual); with
        ``dofs="both"`` the DOFs and then the outputs (Y[k, n + p, f]), the outputs formed
        as the PSD path forms them (through the output mode shapes D V, or D X).
        """
        p = self._rows(dofs)
        Y = np.empty((len(self.kinds), p, w.size), dtype=complex)
        for s0, s1, Yb in self.blocks_of(w, method, dofs):
            Y[:, :, s0:s1] = Yb
        return Y

    def blocks_of(self, w: np.ndarray, method: str, dofs: bool = False):
        """Yield (start, stop, Y[k, p, start:stop]) block by block of lines.

        Y is a reused work buffer, valid until the next block: the kernels work
        in place in per-thread buffers, because on some machines every fresh
        large array costs its page faults again.
        """
        p = self._rows(dofs)
        for s0 in range(0, w.size, _BLOCK_LINES):
            ww = w[s0 : s0 + _BLOCK_LINES]
            L = ww.size
            Y = _buf("Y", (len(self.kinds), p, L))
            Y.fill(0.0)
            P = self._phases(ww)
            if method == "modal":
                self._modal_block(ww, P, Y, dofs)
            else:
                self._direct_block(ww, P, Y, dofs)
            yield s0, s0 + L, Y

    def psd_into(self, w: np.ndarray, S: np.ndarray, g: np.ndarray) -> bool:
        """g[p] += Σ_k |Y_kp|² S_k on the modal path, block by block; False: not done.

        ``S`` (K, nf) holds the input PSDs of :attr:`kinds`, ``g`` (p, nf) the output rows
        (zero on entry).  When no two decoupled blocks share both an irregularity type
        and an output, every term |Y_kp|² S_k comes from one block alone, so each block's
        output rows get their sum at once from its own (p_b, K_b) response, without the
        full (K, p) array of :meth:`blocks_of` (mostly zeros: each block moves only its
        own outputs and types).  The terms and, for outputs of one block, the order of
        the sum over the types are those of the full array (a zero term adds nothing);
        an output of several blocks sums them block by block (rounding: a few ε of g).
        Returns False (nothing added) when blocks share a type and an output.
        """
        if not self.modal_ready() or not self._separable():
            return False
        parts = [(lam, AC, ks, variants[False][:2], S[ks]) for lam, AC, ks, variants in self._modal]
        for s0 in range(0, w.size, _BLOCK_LINES):
            ww = w[s0 : s0 + _BLOCK_LINES]
            P = self._phases(ww)
            for lam, AC, ks, (O, ps), Sb in parts:
                if not ps.size:
                    continue
                for t0, t1, Yb in self._modal_products(lam, AC, O, ww, P):
                    n_sub, _, KL = Yb.shape  # (n_sub, p_b, K_b·b): sub-blocks of b lines
                    b = KL // len(ks)
                    a = np.multiply(Yb.real, Yb.real, out=_buf("a", Yb.shape, float))
                    a += np.square(Yb.imag, out=_buf("b", Yb.shape, float))
                    a4 = a.reshape(n_sub, ps.size, len(ks), b)
                    Ss = Sb[:, s0 + t0 : s0 + t1].reshape(len(ks), n_sub, b).transpose(1, 0, 2)
                    a4 *= Ss[:, None]
                    gb = a4.sum(axis=2).transpose(1, 0, 2).reshape(ps.size, t1 - t0)
                    g[ps, s0 + t0 : s0 + t1] += gb
        return True

    def _separable(self) -> bool:
        """True if no two modal blocks share both an irregularity type and an output."""
        seen = []
        for _lam, _AC, ks, variants in self._modal:
            ps = set(variants[False][1].tolist())
            kk = set(ks)
            if any(kk & k2 and ps & p2 for k2, p2 in seen):
                return False
            seen.append((kk, ps))
        return True

    def _phases(self, ww: np.ndarray) -> np.ndarray:
        """P (J, L) in a work buffer, P_jf = exp(−iω_f τ_j) = cos − i sin."""
        J = self.tau.size
        P = _buf("P", (J, ww.size))
        phase = np.multiply.outer(self.tau, ww)
        np.cos(phase, out=P.real)
        np.sin(phase, out=P.imag)
        np.negative(P.imag, out=P.imag)
        return P

    def _rows(self, dofs: bool | str) -> int:
        n, p = self.lin.n, self.D.shape[0]
        return n + p if dofs == "both" else n if dofs else p

    def _modal_block(self, ww, P, Y, dofs) -> None:
        for lam, AC, ks, variants in self._modal:
            O, ps, where = variants[dofs]
            if not ps.size:
                continue
            K = len(ks)
            for t0, t1, Yb in self._modal_products(lam, AC, O, ww, P):
                n_sub = Yb.shape[0]
                Y4 = Yb.reshape(n_sub, ps.size, K, (t1 - t0) // n_sub).transpose(2, 1, 0, 3)
                Y[where + (slice(t0, t1),)] += Y4.reshape(K, ps.size, t1 - t0)

    def _modal_products(self, lam, AC, O, ww, P):
        """Yield (start, stop, Yb) over the lines ``ww``: Yb (n_sub, p_b, K_b·b) the outputs
        O·(R ∘ (AC·P)) of one block, R = 1/(iω − λ), in n_sub stacked sub-blocks of b lines
        (line t0 + i·b + l at [i, :, k·b + l]) so that every matrix product stays below
        :data:`_SERIAL_PRODUCT` while one call covers many lines.  Work buffers."""
        m, K, L = lam.size, AC.shape[0] // lam.size, ww.size
        b = _sub_lines(m * K * max(AC.shape[1], O.shape[0]))
        for t0, t1 in ((0, L - L % b), (L - L % b, L)):
            if t1 == t0:
                continue
            n_sub = (t1 - t0) // b if t1 - t0 >= b else 1
            bb = (t1 - t0) // n_sub
            P3 = P[:, t0:t1].reshape(P.shape[0], n_sub, bb).transpose(1, 0, 2)
            G = np.matmul(AC, P3, out=_buf("G", (n_sub, m * K, bb)))  # modal forces
            G4 = G.reshape(n_sub, m, K, bb)
            R = _resolvent(lam, ww[t0:t1]).reshape(m, n_sub, bb).transpose(1, 0, 2)
            np.multiply(G4, R[:, :, None, :], out=G4)  # shared by all types
            Yb = np.matmul(
                O, G.reshape(n_sub, m, K * bb), out=_buf("Yb", (n_sub, O.shape[0], K * bb))
            )
            yield t0, t1, Yb

    def _direct_block(self, ww, P, Y, dofs) -> None:
        lin, iw = self.lin, 1j * ww
        for idx, _lam, _V, _W, ks, ps in self.blocks:
            if not ks or not (ps.size or dofs):
                continue
            sub = np.ix_(idx, idx)
            Z = lin.K[sub][None] + iw[:, None, None] * lin.C[sub][None]
            Z -= (ww**2)[:, None, None] * lin.M[sub][None]
            F = (self.bk[np.ix_(ks, idx)] @ P) + iw * (self.bc[np.ix_(ks, idx)] @ P)  # (K_b, nb, f)
            try:
                X = np.linalg.solve(Z, F.transpose(2, 1, 0))  # (f, nb, K_b)
            except np.linalg.LinAlgError:
                X = np.full((ww.size, idx.size, len(ks)), np.nan + 0j)
            if dofs is True:
                Y[np.ix_(ks, idx)] += X.transpose(2, 1, 0)
                continue
            if dofs == "both":
                Y[np.ix_(ks, idx)] += X.transpose(2, 1, 0)
            Yb = self.D[np.ix_(ps, idx)] @ X  # (f, p_b, K_b)
            at = ps + self.lin.n if dofs == "both" else ps
            Y[np.ix_(ks, at)] += Yb.transpose(2, 1, 0)

    def sample_lines(self, w: np.ndarray) -> np.ndarray:
        """Indices of the checked lines: up to 16 spread over ``w`` plus the line nearest
        each mode in the band (where the response peaks)."""
        nf = w.size
        spread = np.linspace(0, nf - 1, min(nf, 16)).round().astype(int)
        wm = np.abs(self.eigenvalues.imag)
        wm = wm[(wm >= w[0]) & (wm <= w[-1])]
        return np.unique(np.concatenate([spread, np.clip(np.searchsorted(w, wm), 0, nf - 1)]))

    def check(
        self, w: np.ndarray, method: str, S: Sequence[np.ndarray] | None = None, order: int = 0
    ) -> tuple[float, float]:
        """(residual, error bound) of ``method`` on the checked lines of ``w``.

        residual : largest ‖Z X − F‖/‖F‖ over types and lines [-]
        error bound : largest first-order bound on |ΔG_p| / max G_p over outputs p and
            lines, G_p = Σ_k |(iω)^d Y_kp|² S_k the output PSD with the input PSDs ``S``
            (unit inputs without); see :data:`FORWARD_ERROR_LIMIT` [-]
        """
        ix = self.sample_lines(w)
        ws = w[ix]
        XY = self.responses(ws, method, dofs="both")  # (K, n + p, s) in one pass
        X = XY[:, : self.lin.n]  # the DOFs, for the residual
        Y = XY[:, self.lin.n :]  # the outputs as the PSD path computes them
        P = np.exp(-1j * np.outer(self.tau, ws))
        F = self.bk @ P + 1j * ws * (self.bc @ P)  # (K, n, s)
        if not (np.isfinite(X).all() and np.isfinite(Y).all()):
            return np.inf, np.inf
        with np.errstate(all="ignore"):  # overflow and 0·inf mean "no bound": inf below
            return self._bound(ix, X, Y, F, ws, S, order)

    def _bound(self, ix, X, Y, F, ws, S, order) -> tuple[float, float]:
        res, dX = self._solution_bound(X, F, ws)
        aD = np.abs(self.D)
        eps = np.finfo(float).eps
        n = self.lin.n
        # output error: the solution error carried by |D|, the rounding of D X, and the
        # difference between D X and the outputs as the PSD path forms them
        DX = self.D @ X
        dY = aD @ dX + (n + 2) * eps * (aD @ np.abs(X)) + np.abs(Y - DX)
        Sk = np.ones((len(self.kinds), ws.size)) if S is None else np.stack([s[ix] for s in S])
        wt = Sk * ws ** (2 * order)  # (K, s)
        aY = np.abs(Y)
        G = np.einsum("kps,ks->ps", aY**2, wt)
        dG = np.einsum("kps,ks->ps", 2 * aY * dY + dY**2, wt)
        dG[np.isnan(dG)] = np.inf  # an uncertified line (0 · inf): no bound
        worst, peak = dG.max(axis=1, initial=0.0), G.max(axis=1, initial=0.0)
        rel = np.where(worst > 0, worst / peak, 0.0)
        return res, (float(np.max(rel)) if rel.size and not np.isnan(rel).any() else np.inf)

    def _solution_bound(self, X, F, ws) -> tuple[float, np.ndarray]:
        """(relative residual, componentwise bound on |X − X_exact|) per decoupled block.

        Skeel's bound |ΔX| ≤ |Z⁻¹|(|r̂| + γ a), a = |K||X| + ω|C||X| + ω²|M||X| + |F|
        the magnitude of the terms of the computed residual r̂ (γ covers its rounding);
        |Z⁻¹| = D_c |Ẑ_s⁻¹| D_r from the equilibrated Ẑ_s = D_r Z D_c, plus the normwise
        error n κ∞ ε ‖Ẑ_s⁻¹‖ of that inverse on every element.  The scales are powers of
        two (every row, then every column, of Ẑ_s has its largest modulus in [½, 1)), so
        the equilibration itself is exact and |Ẑ_s| = D_r |Z| D_c.  A line whose
        n κ∞(Ẑ_s) ε exceeds :data:`_CERTIFY_LIMIT` gets an infinite bound.
        """
        eps = np.finfo(float).eps
        dX = np.zeros(X.shape)
        res = 0.0
        w2 = ws**2
        for idx, _lam, _V, _W, _ks, _ps in self.blocks:
            nb = idx.size
            KCM, aKCM = self._kcm(idx)  # [K; C; M] of the block and its modulus (3nb, nb)
            Xb, Fb = X[:, idx, :], F[:, idx, :]
            # (K, 3nb, s): the three products in one, real (on the interleaved real and
            # imaginary parts: half the work of a complex product, and a real product
            # small enough for one BLAS thread, see _SERIAL_PRODUCT)
            T = (KCM @ np.ascontiguousarray(Xb).view(float)).view(complex)
            r = T[:, :nb] + 1j * ws * T[:, nb : 2 * nb] - w2 * T[:, 2 * nb :] - Fb
            A = aKCM @ np.abs(Xb)
            a = A[:, :nb] + ws * A[:, nb : 2 * nb] + w2 * A[:, 2 * nb :] + np.abs(Fb)
            fn = np.linalg.norm(Fb, axis=1)
            rel = np.where(fn > 0, np.linalg.norm(r, axis=1) / fn, 0.0)
            res = max(res, float(np.max(rel)) if np.all(np.isfinite(rel)) else np.inf)
            Z = np.empty((ws.size, nb, nb), dtype=complex)  # K − ω²M + iωC, as in the solve
            np.subtract(KCM[None, :nb], w2[:, None, None] * KCM[None, 2 * nb :], out=Z.real)
            np.multiply(ws[:, None, None], KCM[None, nb : 2 * nb], out=Z.imag)
            aZ = np.abs(Z)
            rmax = aZ.max(axis=2)  # (s, nb)
            ok = (np.isfinite(rmax) & (rmax > 0)).all(axis=1)
            dr = np.ldexp(1.0, -np.frexp(rmax)[1])  # row scales, powers of two
            aZ *= dr[:, :, None]
            cmax = aZ.max(axis=1)
            ok &= (np.isfinite(cmax) & (cmax > 0)).all(axis=1)
            dc = np.ldexp(1.0, -np.frexp(cmax)[1])  # column scales
            aZ *= dc[:, None, :]  # |Ẑ_s|, exactly
            Z *= dr[:, :, None]
            Z *= dc[:, None, :]  # Ẑ_s, exactly (scaling by powers of two)
            if not ok.all():
                Z[~ok] = np.eye(nb)  # uncertified lines: any invertible stand-in, bound inf
            try:
                aZi = np.abs(np.linalg.inv(Z))
            except np.linalg.LinAlgError:
                aZi, ok = np.ones(Z.shape), np.zeros(ws.size, dtype=bool)
            ni = aZi.sum(axis=2).max(axis=1)  # ‖Ẑ_s⁻¹‖∞ (s,)
            kappa = aZ.sum(axis=2).max(axis=1) * ni
            certified = ok & np.isfinite(kappa) & (nb * kappa * eps <= _CERTIFY_LIMIT)
            gamma = 4 * (nb + 4) * eps
            u = (np.abs(r) + gamma * a).transpose(2, 1, 0) * dr[:, :, None]  # (s, nb, K)
            err = np.matmul(aZi, u) + (2 * nb * kappa * eps * ni)[:, None, None] * u.sum(
                axis=1, keepdims=True
            )
            err = err * dc[:, :, None]
            err[~certified] = np.inf
            err[~np.isfinite(err)] = np.inf
            dX[:, idx, :] = err.transpose(2, 1, 0)
        return res, dX

    def _kcm(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """[K; C; M] of one block stacked (3nb, nb) and its element-wise modulus, kept."""
        key = idx.tobytes()
        if key not in self._stacked:
            sub = np.ix_(idx, idx)
            KCM = np.concatenate([self.lin.K[sub], self.lin.C[sub], self.lin.M[sub]])
            self._stacked[key] = (KCM, np.abs(KCM))
        return self._stacked[key]


def _sub_lines(widest: int) -> int:
    """Lines b per stacked sub-block: a power of two, at most :data:`_BLOCK_LINES`, with
    ``widest`` · b (the largest product m·k of a kernel matrix product, times its columns)
    below :data:`_SERIAL_PRODUCT`; 8 at least."""
    lines = max(_SERIAL_PRODUCT // max(widest, 1), 8)
    return min(_BLOCK_LINES, 1 << (lines.bit_length() - 1))


def _resolvent(lam: np.ndarray, w: np.ndarray) -> np.ndarray:
    """R[m, f] = 1 / (iω_f − λ_m) in a work buffer, formed in real arithmetic. [s]"""
    shape = (lam.size, w.size)
    dr = -lam.real[:, None]
    # −(ω − Im λ) formed directly: R = (dr − i(ω − Im λ))/|.|², negation being exact
    ndi = np.subtract(lam.imag[:, None], w[None, :], out=_buf("di", shape, float))
    den = np.multiply(ndi, ndi, out=_buf("den", shape, float))
    den += dr * dr
    np.reciprocal(den, out=den)
    R = _buf("R", shape)
    np.multiply(dr, den, out=R.real)
    np.multiply(ndi, den, out=R.imag)
    return R


_POOL = threading.local()


def _buf(name: str, shape: tuple[int, ...], dtype=complex) -> np.ndarray:
    """A per-thread work buffer of ``shape`` (contents undefined), grown as needed."""
    size = math.prod(shape)
    pool = _POOL.__dict__
    arr = pool.get((name, dtype))
    if arr is None or arr.size < size:
        arr = pool[(name, dtype)] = np.empty(size, dtype=dtype)
    return arr[:size].reshape(shape)


def _method(method: str) -> str:
    if method not in ("auto", "modal", "direct"):
        raise ValueError(f"method must be 'auto', 'modal' or 'direct', got {method!r}")
    return method


def _refuse_modal():
    return ValueError(
        "modal path refused: the eigenvector matrix is ill-conditioned "
        f"(cond > {MODAL_CONDITION_LIMIT:g}); use method='direct' or 'auto'"
    )


def frequency_response(
    lin: LinearSystem,
    frequency: np.ndarray,
    quantity: str = "acceleration",
    rows: np.ndarray | None = None,
    method: str = "auto",
    basis=None,
) -> dict[str, np.ndarray]:
    """Response of each output to each irregularity type, wheel delays included.

    Parameters
    ----------
    lin : the assembled system (speed taken from it)
    frequency : frequencies [Hz]
    quantity : ``"displacement"``, ``"velocity"`` or ``"acceleration"``
    rows : optional (p, n) output rows (default ``lin.outputs``)
    method : ``"modal"`` (state-space modal superposition driven by one
        pseudo-excitation per type), ``"direct"`` (batched solve of the dynamic
        stiffness, the reference) or ``"auto"`` (modal, falling back to direct
        when the eigenvector matrix is ill-conditioned, see
        :data:`MODAL_CONDITION_LIMIT`)
    basis : ignored (kept for compatibility: the engine computes the modal
        basis of each decoupled block itself)

    Returns
    -------
    dict kind → complex ndarray (nf, p): output per unit irregularity of that
    type at wheel 1 [m/m, (m/s)/m or (m/s²)/m]

    Notes
    -----
    Modal path: with x = [q, q̇], ẋ = A x + [0; M⁻¹F], A = VΛV⁻¹,
    X(ω) = V (iω − Λ)⁻¹ V⁻¹ [0; M⁻¹F(ω)], so per type only the modal
    participations W·B (2n × m) and one (2n × nf) product are needed; the full
    response matrix is never formed.  Cost O(n³) per speed plus O(n·nf·(m + p)),
    against O(nf·n³) for the direct solve.  Uncoupled subsystems (vertical and
    lateral) are solved separately (:func:`decoupled_blocks`).
    """
    if quantity not in _QUANTITY_ORDER:
        raise ValueError(f"quantity must be one of {list(_QUANTITY_ORDER)}, got {quantity!r}")
    method = _method(method)
    f = validate_frequency(frequency)
    D = lin.outputs if rows is None else np.asarray(rows, dtype=float)
    w = 2 * np.pi * f
    eng = _Engine(lin, D, lin.kinds)
    path = "direct"
    if method in ("auto", "modal"):
        if eng.modal_ready():
            path = "modal"
        elif method == "modal":
            raise _refuse_modal()
    Y = eng.responses(w, path)
    factor = (1j * w) ** _QUANTITY_ORDER[quantity]
    return {k: (Y[i] * factor).T for i, k in enumerate(eng.kinds)} | {
        k: np.zeros((f.size, D.shape[0]), dtype=complex) for k in lin.kinds if k not in eng.kinds
    }


@dataclass(frozen=True)
class PSDResult:
    """Output PSDs of one assembled system and the checks made on them.

    Attributes
    ----------
    psd : (p, nf) one-sided output PSD, NaN if not ``stable`` or not ``accurate``
    eigenvalues : (2n,) eigenvalues of the system [rad/s]
    stable : all eigenvalues in the left half plane (see :func:`is_stable`)
    accurate : the bound on the error of every output PSD is within
        :data:`FORWARD_ERROR_LIMIT` of that output's peak; for an unstable system,
        False if the positive real parts lie within the eigenvalue error bound
        cond(V)·ε·‖A‖ (stability undecidable)
    residual : largest relative residual ‖Z X − F‖/‖F‖ on the sampled lines [-]
    method : ``"modal"`` or ``"direct"`` (the path that produced ``psd``)
    kinds : irregularity types that contributed
    error_bound : first-order bound on max |ΔG_p| / max G_p over outputs p on the
        sampled lines (see :data:`FORWARD_ERROR_LIMIT`) [-]
    """

    psd: np.ndarray
    eigenvalues: np.ndarray
    stable: bool
    accurate: bool
    residual: float
    method: str
    kinds: tuple[str, ...]
    error_bound: float = np.nan


def output_psd(
    lin: LinearSystem,
    input_psd: Mapping[str, np.ndarray],
    frequency: np.ndarray,
    quantity: str = "acceleration",
    rows: np.ndarray | None = None,
    method: str = "auto",
    out: np.ndarray | None = None,
    check: bool = True,
) -> PSDResult:
    """The sweep kernel: G_y = Σ_k |(iω)^d D H_k|² S_k with its own accuracy check.

    Parameters
    ----------
    lin : the assembled system
    input_psd : kind → (nf,) one-sided temporal input PSD [m²/Hz]; kinds the
        system has but this lacks contribute nothing
    frequency : strictly increasing grid [Hz]
    quantity : ``"displacement"``, ``"velocity"`` or ``"acceleration"``
    rows : (p, n) output rows (default ``lin.outputs``)
    method : ``"auto"`` (modal; direct when the modal basis is ill-conditioned
        or its error bound exceeds :data:`MODAL_ERROR_LIMIT`), ``"modal"`` or
        ``"direct"``
    out : optional (p, nf) float array to write the PSD into (returned as ``psd``)
    check : False skips the a-posteriori accuracy check (modal path unless the
        basis is ill-conditioned; ``error_bound`` and ``residual`` NaN): for the
        evaluations inside a calibration fit only, whose reported result is
        computed with the check — stability is decided either way

    Returns
    -------
    PSDResult
        ``psd`` is NaN where no stationary response exists (unstable) or the
        solve's error bound exceeds :data:`FORWARD_ERROR_LIMIT` (``accurate = False``):
        never a finite
        wrong number.
    """
    if quantity not in _QUANTITY_ORDER:
        raise ValueError(f"quantity must be one of {list(_QUANTITY_ORDER)}, got {quantity!r}")
    method = _method(method)
    f = validate_frequency(frequency)
    D = lin.outputs if rows is None else np.asarray(rows, dtype=float)
    w = 2 * np.pi * f
    eng = _Engine(lin, D, [k for k in lin.kinds if k in input_psd], lean=not check)
    kinds = tuple(eng.kinds)
    nan = np.full((D.shape[0], f.size), np.nan) if out is None else out
    nan.fill(np.nan)
    if not eng.stable:
        # an eigenvalue in the right half plane within its own error bound: undecidable
        decided = float(np.max(eng.eigenvalues.real)) > eng.eig_error
        return PSDResult(nan, eng.eigenvalues, False, decided, np.nan, "", kinds, np.nan)
    Sk = [np.asarray(input_psd[k], dtype=float) for k in kinds]
    order = _QUANTITY_ORDER[quantity]
    path, res, bound = "direct", np.inf, np.inf
    if method in ("auto", "modal"):
        if eng.modal_ready():
            path = "modal"
            if check:
                res, bound = eng.check(w, "modal", Sk, order)
        elif method == "modal":
            raise _refuse_modal()
    if not check:
        res, bound = np.nan, np.nan  # nothing certified
    else:
        if method == "direct" or (method == "auto" and not bound <= MODAL_ERROR_LIMIT):
            path = "direct"
            res, bound = eng.check(w, "direct", Sk, order)
        if not bound <= FORWARD_ERROR_LIMIT:
            return PSDResult(nan, eng.eigenvalues, True, False, res, path, kinds, bound)
    g = np.zeros((D.shape[0], f.size)) if out is None else out
    if out is not None:
        g.fill(0.0)
    S = np.stack(Sk) if Sk else np.zeros((0, f.size))
    if path == "modal" and eng.psd_into(w, S, g):  # block by block, no full (K, p) array
        if order:
            g *= w ** (2 * order)
        return PSDResult(g, eng.eigenvalues, True, True, res, path, kinds, bound)
    for s0, s1, Y in eng.blocks_of(w, path):
        a = np.multiply(Y.real, Y.real, out=_buf("a", Y.shape, float))  # |Y|² S per type
        a += np.square(Y.imag, out=_buf("b", Y.shape, float))
        a *= S[:, None, s0:s1]
        g[:, s0:s1] += a.sum(axis=0)
    if order:
        g *= w ** (2 * order)
    return PSDResult(g, eng.eigenvalues, True, True, res, path, kinds, bound)


def response_psd(
    responses: Mapping[str, np.ndarray], input_psd: Mapping[str, np.ndarray]
) -> np.ndarray:
    """One-sided output PSD  G_y = Σ_k |H_k|² S_k  (types uncorrelated).

    Parameters
    ----------
    responses : kind → (nf, p) complex FRFs from :func:`frequency_response`
    input_psd : kind → (nf,) one-sided temporal input PSD per Hz; a kind missing
        here contributes nothing

    Returns
    -------
    ndarray (nf, p), units of |H|² × input PSD
    """
    total = None
    for kind, H in responses.items():
        if kind not in input_psd:
            continue
        g = np.abs(H) ** 2 * np.asarray(input_psd[kind])[:, None]
        total = g if total is None else total + g
    if total is None:
        shape = next(iter(responses.values())).shape
        total = np.zeros(shape)
    return total


def geometric_filter(
    frequency: np.ndarray, speed: float, half_wheelbase: float, half_bogie_base: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form wheelbase × bogie-base filters of a four-axle vehicle.

    Seed 002 eq. (16): for wheel inputs of one profile with exact delays, the
    symmetric (bounce) and antisymmetric (pitch) excitations of the carbody are

        H⁺(ω) = cos(a_b ω/V)·cos(a_c ω/V),   H⁻(ω) = i·cos(a_b ω/V)·sin(a_c ω/V)

    relative to the profile at the vehicle centre, with a_b the half wheelbase
    and a_c the half bogie-centre distance.  Zeros: f = (2n+1)V/(4a_b)
    (wheelbase) and, for H⁺, f = (2n+1)V/(4a_c), for H⁻, f = nV/(2a_c).

    Parameters
    ----------
    frequency : [Hz]
    speed : [m/s]
    half_wheelbase : a_b [m]
    half_bogie_base : a_c [m]

    Returns
    -------
    (H_plus, H_minus) : complex ndarrays [-]
    """
    if not speed > 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed!r}")
    w = 2 * np.pi * np.asarray(frequency, dtype=float)
    cb = np.cos(half_wheelbase * w / speed)
    return cb * np.cos(half_bogie_base * w / speed) + 0j, 1j * cb * np.sin(
        half_bogie_base * w / speed
    )


def filter_frequencies(
    speed: float, half_wheelbase: float, half_bogie_base: float, fmax: float
) -> dict[str, np.ndarray]:
    """Zeros of the geometric filters up to ``fmax`` [Hz] (see :func:`geometric_filter`).

    Returns a dict with ``"wheelbase"``, ``"bogie_base_symmetric"`` and
    ``"bogie_base_antisymmetric"`` frequency arrays [Hz].
    """

    def odd(a):
        n = np.arange(0, int(fmax * 4 * a / speed) + 2)
        f = (2 * n + 1) * speed / (4 * a)
        return f[f <= fmax]

    n = np.arange(1, int(fmax * 2 * half_bogie_base / speed) + 2)
    anti = n * speed / (2 * half_bogie_base)
    return {
        "wheelbase": odd(half_wheelbase),
        "bogie_base_symmetric": odd(half_bogie_base),
        "bogie_base_antisymmetric": anti[anti <= fmax],
    }
