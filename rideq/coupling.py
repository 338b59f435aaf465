"""Low-rank modifications of an assembled system: receptance coupling.

A vehicle-side effect (a suspended mass, a seat, an extra mode, scaled
elements, a series bushing, …) changes a baseline system

    Z₀(ω) x₀ = F₀(ω),   Z₀ = K − ω²M + iωC,   F₀ = Σ_j (B_k + iωB_c)_j e^{−iωτ_j}

in a few rows and columns P of the old DOFs and may add new DOFs a.  The
trial system is

    [Z₀ + ΔZ_PP   Z_Pa] [x ]   [F₀ + ΔF_P]
    [Z_aP         Z_aa] [x_a] = [F_a     ] .

Eliminating the new DOFs (Schur complement) gives effective changes on P,
ΔZ' = ΔZ_PP − Z_Pa Z_aa⁻¹ Z_aP and ΔF' = ΔF_P − Z_Pa Z_aa⁻¹ F_a, and with the
baseline's receptances G = Z₀⁻¹ (only the columns P are needed) and responses
x₀ = G F₀, the receptance-coupling (Sherman–Morrison–Woodbury) form

    (I + G_PP ΔZ') x_P = x₀_P + G_PP ΔF',
    x = x₀ + G_·P (ΔF' − ΔZ' x_P),   x_a = Z_aa⁻¹ (F_a − Z_aP x_P),

one k×k solve per line and type (k = |P|) instead of an assembly-sized solve:
Jetmundsen, Bielawa & Flannelly, *J. Am. Helicopter Soc.* 33 (1988) 55–64
(generalised receptance coupling); de Klerk, Rixen & Voormeeren, *AIAA J.* 46
(2008) 1169–1181 (the framework of frequency-based substructuring); Hager,
*SIAM Rev.* 31 (1989) 221–239 (updating the inverse of a matrix).  ΔZ, ΔF, Z_Pa,
Z_aa come from the difference of the trial's assembled matrices and the
baseline's (by DOF name): nothing here knows what an effect is.

Accuracy: the baseline receptances are the columns of the inverse of the row-
and column-equilibrated Z₀ (powers of two, exact), relative error ≈ κ(Z₀)·ε per
line; the coupled solve adds ≈ κ(I + G_PP ΔZ')·ε.  :func:`coupled_response`
returns None (the caller falls back to a full solve) when the modification is
not low-rank (``max_rank``), the inputs differ, or the trial system is not
stable (no stationary response).  It does no a-posteriori check of its own: the
calibration uses it inside the fit and re-evaluates the reported candidate with
the engine (:mod:`rideq.response`) and its accuracy check.

Plain functions on arrays and duck-typed assembled systems (attributes M, C,
K, Bk, Bc, dofs, inputs, wheel_positions, speed, symmetric of
:class:`~rideq.model.LinearSystem`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model.system import coupled_blocks

__all__ = [
    "Receptance",
    "receptance",
    "coupled_response",
    "touched_dofs",
    "stable",
    "MAX_RANK",
    "MAX_SOLVE_RANK",
]

#: Largest |P| + number of new DOFs handled by coupling (beyond it a full solve
#: of the trial system is as cheap).
MAX_RANK = 24

#: Largest rank r of the factored change solved by coupling: up to 2 the per-line
#: r×r solve is in closed form; beyond 3 one LAPACK call per line costs more than
#: the engine's modal solve of a whole vehicle of 11–37 DOFs (measured on
#: shinkansen100 and icf_gs: scaled primary dampers r = 4, conicity r = 8).
MAX_SOLVE_RANK = 3

#: Largest nf·n² of a stored baseline inverse (64 MiB of complex numbers).
MAX_STORED = 4_000_000


@dataclass(frozen=True)
class Receptance:
    """A baseline system's receptances and responses on a frequency grid.

    Attributes
    ----------
    w : (nf,) circular frequencies [rad/s]
    dofs : names of the n baseline DOFs
    G : (n, n, nf) receptance Z₀⁻¹ [m/N] (lines last: the per-line products
        below are then broadcasts, not one small BLAS call per line)
    X : (n, K, nf) displacement response per unit irregularity of each type
        (wheel delays applied) [m/m]
    kinds : the irregularity types of ``X``
    M, C, K, Bk, Bc : the baseline's matrices
    inputs, delays : input channels (wheel, kind) and their delays [s]
    speed : [m/s]
    F : (n, K, nf) the baseline's generalised forces per unit irregularity
    phase : (m, nf) e^{−iωτ_j} of every input channel
    """

    w: np.ndarray
    dofs: tuple[str, ...]
    G: np.ndarray
    X: np.ndarray
    kinds: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    Bk: np.ndarray
    Bc: np.ndarray
    inputs: tuple
    delays: np.ndarray
    speed: float
    F: np.ndarray
    phase: np.ndarray
    #: stability of the baseline's uncoupled blocks, filled on demand (:func:`stable`)
    stability: dict = field(default_factory=dict, compare=False, repr=False)


def _dynamic(K, C, M, w):
    """Z(ω) = K − ω²M + iωC for every ω: (nf, r, c) complex."""
    Z = np.empty((w.size,) + K.shape, dtype=complex)
    np.subtract(K[None], (w**2)[:, None, None] * M[None], out=Z.real)
    np.multiply(w[:, None, None], C[None], out=Z.imag)
    return Z


def _forces(Bk, Bc, inputs, delays, kinds, w, E=None):
    """F_k(ω) = Σ_{j: kind j = k} (B_k + iωB_c)_j e^{−iωτ_j}: (K, nf, rows) complex
    (``E`` the phases e^{−iωτ_j} if already formed)."""
    E = np.exp(-1j * np.outer(delays, w)) if E is None else E  # (m, nf)
    out = np.zeros((len(kinds), w.size, Bk.shape[0]), dtype=complex)
    for i, k in enumerate(kinds):
        ch = [j for j, (_, kj) in enumerate(inputs) if kj == k]
        Ek = E[ch]  # (m_k, nf)
        out[i] = (Bk[:, ch] @ Ek).T + (1j * w)[:, None] * (Bc[:, ch] @ Ek).T
    return out


def _inverse(Z):
    """Z⁻¹ per line from the equilibrated Ẑ = D_r Z D_c (powers of two): D_c Ẑ⁻¹ D_r."""
    a = np.abs(Z)
    dr = np.ldexp(1.0, -np.frexp(np.maximum(a.max(axis=2), 1e-300))[1])
    a *= dr[:, :, None]
    dc = np.ldexp(1.0, -np.frexp(np.maximum(a.max(axis=1), 1e-300))[1])
    Zs = Z * dr[:, :, None] * dc[:, None, :]
    return np.linalg.inv(Zs) * dc[:, :, None] * dr[:, None, :]


def receptance(lin, frequency) -> Receptance | None:
    """The receptances and track responses of a baseline system on a grid [Hz];
    None when they would not fit in :data:`MAX_STORED` or the baseline is singular."""
    w = 2 * np.pi * np.asarray(frequency, dtype=float)
    n = len(lin.dofs)
    if w.size * n * n > MAX_STORED:
        return None
    kinds = tuple(dict.fromkeys(k for _, k in lin.inputs))
    delays = np.asarray(lin.delays(), dtype=float)
    try:
        G = _inverse(_dynamic(lin.K, lin.C, lin.M, w))
    except np.linalg.LinAlgError:
        return None
    F = _forces(lin.Bk, lin.Bc, lin.inputs, delays, kinds, w)  # (K, nf, n)
    X = np.einsum("fnm,kfm->nkf", G, F)
    if not (np.isfinite(G).all() and np.isfinite(X).all()):
        return None
    return Receptance(
        w=w,
        dofs=tuple(lin.dofs),
        G=np.ascontiguousarray(G.transpose(1, 2, 0)),
        X=X,
        kinds=kinds,
        M=lin.M,
        C=lin.C,
        K=lin.K,
        Bk=lin.Bk,
        Bc=lin.Bc,
        inputs=tuple(lin.inputs),
        delays=delays,
        speed=float(lin.speed),
        F=np.ascontiguousarray(F.transpose(2, 0, 1)),
        phase=np.exp(-1j * np.outer(delays, w)),
    )


def touched_dofs(base, lin) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(P, old, new): the baseline DOFs P the trial ``lin`` changes (its matrices,
    input matrices or coupling to new DOFs), the position in ``lin`` of every
    baseline DOF, and the positions of the new DOFs; None if a baseline DOF is
    missing from the trial, the inputs, the speed or the delays differ.  ``base`` a
    :class:`Receptance` or an assembled system."""
    pos = {d: i for i, d in enumerate(lin.dofs)}
    if any(d not in pos for d in base.dofs) or tuple(lin.inputs) != tuple(base.inputs):
        return None
    if float(lin.speed) != base.speed:
        return None
    old = np.array([pos[d] for d in base.dofs], dtype=int)
    new = np.setdiff1d(np.arange(len(lin.dofs)), old)
    n = old.size
    perm = np.concatenate([old, new])
    T = np.stack([lin.M, lin.C, lin.K])[:, perm][:, :, perm]  # baseline DOFs first
    d = T[:, :n, :n] != np.stack([base.M, base.C, base.K])
    hit = d.any(axis=(0, 1)) | d.any(axis=(0, 2))
    if new.size:
        hit |= (T[:, :n, n:] != 0).any(axis=(0, 2)) | (T[:, n:, :n] != 0).any(axis=(0, 1))
    hit |= (lin.Bk[old] != base.Bk).any(axis=1) | (lin.Bc[old] != base.Bc).any(axis=1)
    delays = base.delays() if callable(base.delays) else base.delays
    if not np.array_equal(np.asarray(lin.delays(), dtype=float), delays):
        return None
    return np.flatnonzero(hit), old, new


def stable(lin, changed: np.ndarray | None = None, base: Receptance | None = None) -> bool:
    """Whether the trial ``lin`` has a stationary response, decided per uncoupled
    block of its DOFs (:func:`rideq.model.system.coupled_blocks`), as the engine
    decides: a block is stable when passive (M, C, K symmetric, C and K positive
    semi-definite: no mode grows) or when every eigenvalue of it has
    Re λ < 1e-9·max(1, |λ|).

    ``changed`` (trial DOF positions the modification touches or adds) with its
    baseline ``base``: a block without a changed DOF has the baseline's rows and
    columns unchanged — it is a union of the baseline's blocks — and is as stable
    as those (decided once per baseline)."""
    M, C, K = lin.M, lin.C, lin.K
    blocks = coupled_blocks(M, C, K)
    if changed is not None and base is not None:
        hit = np.zeros(M.shape[0], dtype=bool)
        hit[changed] = True
        if not all(_baseline_stable(base, lin, b) for b in blocks if not hit[b].any()):
            return False
        blocks = [b for b in blocks if hit[b].any()]
    return all(_block_stable(M[np.ix_(b, b)], C[np.ix_(b, b)], K[np.ix_(b, b)]) for b in blocks)


def _baseline_stable(base: Receptance, lin, block: np.ndarray) -> bool:
    """Stability of the baseline blocks that make up an unchanged trial block."""
    memo = base.stability
    if "blocks" not in memo:  # (once per baseline)
        memo["blocks"] = coupled_blocks(base.M, base.C, base.K)
        memo["pos"] = {d: i for i, d in enumerate(base.dofs)}
    idx = np.array([memo["pos"][lin.dofs[i]] for i in block], dtype=int)
    ok = True
    for b in memo["blocks"]:
        if np.isin(b, idx).any():
            key = b.tobytes()
            if key not in memo:
                memo[key] = _block_stable(
                    base.M[np.ix_(b, b)], base.C[np.ix_(b, b)], base.K[np.ix_(b, b)]
                )
            ok = ok and memo[key]
    return ok


def _block_stable(M, C, K) -> bool:
    n = M.shape[0]
    if np.array_equal(M, M.T) and np.array_equal(C, C.T) and np.array_equal(K, K.T):
        tol = 1e-12 * n
        if all(np.linalg.eigvalsh(X).min() >= -tol * max(np.abs(X).max(), 1e-300) for X in (C, K)):
            return True
    try:
        Minv = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        return False
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ C
    if not np.isfinite(A).all():
        return False
    ev = np.linalg.eigvals(A)
    return bool(np.all(ev.real < 1e-9 * np.maximum(1.0, np.abs(ev))))


def _basis(blocks, axis: int) -> np.ndarray:
    """Orthonormal basis (k, r) of the column (``axis=1``) or row (``axis=0``) space
    of real blocks of k rows (columns), each scaled to unit largest modulus, the
    directions below 1e-13 of the largest dropped."""
    parts = [b / np.abs(b).max() for b in blocks if b.size and np.abs(b).max() > 0]
    if not parts:
        return np.zeros((blocks[0].shape[1 - axis] if axis == 0 else blocks[0].shape[0], 0))
    A = np.concatenate(parts, axis=1) if axis == 1 else np.concatenate(parts, axis=0).T
    Q, sv, _ = np.linalg.svd(A, full_matrices=False)
    return Q[:, sv > 1e-13 * sv[0]]


def _mkc(w, K, C, M):
    """K + iωC − ω²M for every ω on small blocks, lines last: (r, c, nf) complex."""
    Z = np.empty(K.shape + (w.size,), dtype=complex)
    np.subtract(K[..., None], M[..., None] * (w**2), out=Z.real)
    np.multiply(C[..., None], w, out=Z.imag)
    return Z


def _mm(A, B):
    """Per-line product of (i, j, nf) and (j, l, nf) stacks: (i, l, nf)."""
    return (A[:, :, None, :] * B[None]).sum(axis=1)


def _rm(B, R):
    """A (i, j, nf) stack times a constant (j, l) matrix: (i, l, nf)."""
    return (B.transpose(0, 2, 1) @ R).transpose(0, 2, 1)


def _lm(R, B):
    """A constant (i, j) matrix times a (j, l, nf) stack: (i, l, nf)."""
    return (R @ B.reshape(B.shape[0], -1)).reshape((R.shape[0],) + B.shape[1:])


def _eliminate(lin, new, iP, Fa, w):
    """Z_aa⁻¹ [Z_aP, F_a] per line, (a, k + K, nf), for the new DOFs ``new`` coupled to
    the trial positions ``iP`` (elementwise when Z_aa is diagonal, as for attachments
    that hang on the body alone); None if Z_aa is singular on a line."""
    aa, ap = np.ix_(new, new), np.ix_(new, iP)
    Kaa, Caa, Maa = lin.K[aa], lin.C[aa], lin.M[aa]
    RHS = np.concatenate([_mkc(w, lin.K[ap], lin.C[ap], lin.M[ap]), Fa], axis=1)
    if all(np.count_nonzero(X - np.diag(np.diag(X))) == 0 for X in (Kaa, Caa, Maa)):
        zaa = _mkc(w, np.diag(Kaa), np.diag(Caa), np.diag(Maa))  # (a, nf)
        return RHS / zaa[:, None, :] if np.all(zaa != 0) else None
    try:
        Zaa = _mkc(w, Kaa, Caa, Maa).transpose(2, 0, 1)
        return np.linalg.solve(Zaa, RHS.transpose(2, 0, 1)).transpose(1, 2, 0)
    except np.linalg.LinAlgError:
        return None


def _solve_small(A, b):
    """z with (I + A) z = b per line, A (r, r, nf), b (r, K, nf); a division for r = 1;
    None if singular on a line."""
    r = A.shape[0]
    if r == 0:
        return np.zeros((0,) + b.shape[1:], dtype=complex)
    if r == 1:
        den = 1.0 + A[0, 0]
        return b / den if np.all(den != 0) else None
    if r == 2:  # Cramer's rule, line by line
        a11, a12, a21, a22 = 1.0 + A[0, 0], A[0, 1], A[1, 0], 1.0 + A[1, 1]
        det = a11 * a22 - a12 * a21
        if not np.all(det != 0):
            return None
        return np.stack([a22 * b[0] - a12 * b[1], a11 * b[1] - a21 * b[0]]) / det
    try:
        Ai = (A + np.eye(r)[:, :, None]).transpose(2, 0, 1)
        return np.linalg.solve(Ai, b.transpose(2, 0, 1)).transpose(1, 2, 0)
    except np.linalg.LinAlgError:
        return None


def coupled_response(
    base: Receptance,
    lin,
    rows: np.ndarray,
    max_rank: int = MAX_RANK,
    max_solve_rank: int = MAX_SOLVE_RANK,
) -> np.ndarray | None:
    """Displacement responses of the trial system ``lin`` at the output ``rows`` on
    the baseline's grid, by receptance coupling (module docstring).

    The modification is factored once, ΔZ'(ω) = U S(ω) Vᵀ with U, V orthonormal
    bases of its column and row spaces (r = rank ≤ |P|, e.g. 1 for one added
    spring-damper), so the per-line system is r×r (Woodbury):
    (I + Vᵀ G_PP U S) z = Vᵀ b, b = x₀_P + G_PP ΔF', x_P = b − G_PP U S z.

    Parameters
    ----------
    base : the baseline (:func:`receptance`)
    lin : the trial assembled system (its DOFs include the baseline's, by name)
    rows : (p, n_trial) displacement output rows of the trial system
    max_rank : largest |P| + number of new DOFs handled
    max_solve_rank : largest rank r of the factored change handled

    Returns
    -------
    (K, p, nf) complex [m/m] per irregularity type of ``base.kinds``, or None when
    the modification is not low-rank, the inputs differ, or the trial is unstable.
    """
    t = touched_dofs(base, lin)
    if t is None:
        return None
    P, old, new = t
    k, a = P.size, new.size
    if k + a > max_rank:
        return None
    iP = old[P]
    ap = np.ix_(new, iP)
    if k:  # the factored change first: refuse a rank above the limit before any work
        PP = np.ix_(P, P)
        blk = (lin.K[np.ix_(iP, iP)] - base.K[PP], lin.C[np.ix_(iP, iP)] - base.C[PP])
        blk += (lin.M[np.ix_(iP, iP)] - base.M[PP],)
        cols, rws = list(blk), list(blk)
        if a:
            pa = np.ix_(iP, new)
            cols += [lin.K[pa], lin.C[pa], lin.M[pa]]
            rws += [lin.K[ap], lin.C[ap], lin.M[ap]]
        U, V = _basis(cols, 1), _basis(rws, 0)  # (k, r_u), (k, r_v)
        if max(U.shape[1], V.shape[1]) > max_solve_rank:
            return None
    w = base.w
    rows = np.asarray(rows, dtype=float)
    Do, Da = rows[:, old], rows[:, new]
    sel = np.concatenate([iP, new])
    F1 = _forces(lin.Bk[sel], lin.Bc[sel], lin.inputs, base.delays, base.kinds, w, base.phase)
    F1 = F1.transpose(2, 0, 1)  # (k + a, K, nf)
    y0 = _lm(Do, base.X)  # (p, K, nf): the baseline's DOFs through the trial's rows
    if a:
        T = _eliminate(lin, new, iP, F1[k:], w)
        if T is None:
            return None
        Tz, Tf = T[:, :k], T[:, k:]  # Z_aa⁻¹ Z_aP, Z_aa⁻¹ F_a
    if k == 0:  # nothing couples to the baseline: the new DOFs move on their own
        if not stable(lin, new, base):
            return None
        y = y0 + _lm(Da, Tf) if a else y0
        return y.transpose(1, 0, 2)
    dF = F1[:k] - base.F[P]  # (k, K, nf)
    if not stable(lin, np.concatenate([old[P], new]), base):  # (after the cheap refusals)
        return None
    S = _mkc(w, U.T @ blk[0] @ V, U.T @ blk[1] @ V, U.T @ blk[2] @ V)  # Uᵀ ΔZ_PP V
    if a:
        UZpa = _mkc(w, U.T @ lin.K[pa], U.T @ lin.C[pa], U.T @ lin.M[pa])  # (r_u, a, nf)
        S = S - _mm(UZpa, _lm(V.T, Tz.transpose(1, 0, 2)).transpose(1, 0, 2))
        dF = dF - _mm(_mkc(w, lin.K[pa], lin.C[pa], lin.M[pa]), Tf)
    # everything per line in the rank space: Vᵀ G_PP U, Vᵀ b, D G_·P U
    forced = bool(np.any(dF))  # the change moves input forces (not for attachments)
    Gpp = base.G[np.ix_(P, P)]  # (k, k, nf)
    VG = _lm(V.T, Gpp)  # (r_v, k, nf)
    Vb = _lm(V.T, base.X[P])  # (r_v, K, nf)
    if forced:
        Vb = Vb + _mm(VG, dF)
    z = _solve_small(_mm(_rm(VG, U), S), Vb)
    if z is None:
        return None
    Sz = _mm(S, z)  # (r_u, K, nf): ΔZ' x_P = U Sz
    DG = _lm(Do, base.G[:, P])  # (p, k, nf)
    y = y0 - _mm(_rm(DG, U), Sz)  # + D G_·P (ΔF' − ΔZ' x_P)
    if forced:
        y = y + _mm(DG, dF)
    if a and np.any(Da):  # the output sees the new DOFs: x_a = T_F − T_Z x_P
        xP = base.X[P] - _mm(_rm(Gpp, U), Sz)
        if forced:
            xP = xP + _mm(Gpp, dF)
        y = y + _lm(Da, Tf - _mm(Tz, xP))
    if not np.isfinite(y).all():
        return None
    return y.transpose(1, 0, 2)
