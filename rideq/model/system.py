"""The assembled linear system of a vehicle at one speed.

    M q̈ + C q̇ + K q = B_k r(t) + B_c ṙ(t)

with q the DOFs (names in ``dofs``) and r the track inputs, one channel per
(wheel, irregularity type).  Wheel j meets the track a delay τ_j = (x_1 − x_j)/V
after the leading wheel 1, where x_j is its position along the vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LinearSystem", "ModelError", "coupled_blocks"]


def coupled_blocks(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> list[np.ndarray]:
    """DOF index sets of the mutually uncoupled subsystems of M, C, K (e.g. the
    vertical and the lateral motions of a vehicle on its centre line).

    Two DOFs are coupled when M, C or K has a non-zero entry between them; the
    blocks are the connected components of that graph, in order of their first
    DOF (cached by coupling pattern; the caller gets copies)."""
    n = M.shape[0]
    linked = (M != 0) | (C != 0) | (K != 0)
    linked = linked | linked.T | np.eye(n, dtype=bool)
    key = (n, np.packbits(linked).tobytes())
    if key not in _BLOCKS:
        if len(_BLOCKS) > 64:
            _BLOCKS.clear()
        _BLOCKS[key] = _components(linked)
    return [b.copy() for b in _BLOCKS[key]]


_BLOCKS: dict[tuple[int, bytes], list[np.ndarray]] = {}  # coupling pattern → blocks


def _components(linked: np.ndarray) -> list[np.ndarray]:
    """Connected components of a symmetric boolean adjacency matrix (with its diagonal)."""
    n = linked.shape[0]
    reach = linked
    while True:  # transitive closure by repeated squaring (≤ log2 n products)
        r = reach.astype(float)  # (float: path counts never wrap round to zero)
        nxt = (r @ r) > 0
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    blocks, seen = [], np.zeros(n, dtype=bool)
    for i in range(n):
        if not seen[i]:
            idx = np.flatnonzero(reach[i])
            seen[idx] = True
            blocks.append(idx)
    return blocks


class ModelError(ValueError):
    """An assembled system that is not physically valid (names the DOFs)."""


@dataclass(frozen=True)
class LinearSystem:
    """Second-order linear model with track inputs and named outputs.

    Attributes
    ----------
    M, C, K : (n, n) mass [kg], damping [N s/m] and stiffness [N/m] matrices
        (rotational DOFs in kg m², N m s/rad, N m/rad)
    dofs : names of the n DOFs, ``"body.dof"``
    Bk, Bc : (n, m) input matrices: generalised force per unit input
        displacement [N/m] and per unit input velocity [N s/m]
    inputs : m channels ``(wheel, kind)``; wheel numbers start at 1 (leading)
    wheel_positions : position x_j of each wheel along the vehicle, indexed by
        wheel number − 1 [m] (positive forward)
    outputs : (p, n) displacement rows: output_i = outputs[i] · q [m]
    output_names : names of the p outputs
    speed : vehicle speed [m/s]
    symmetric : whether C and K must be symmetric (False with creep elements)
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    dofs: tuple[str, ...]
    Bk: np.ndarray
    Bc: np.ndarray
    inputs: tuple[tuple[int, str], ...]
    wheel_positions: np.ndarray
    outputs: np.ndarray
    output_names: tuple[str, ...]
    speed: float
    symmetric: bool = True
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return len(self.dofs)

    @property
    def kinds(self) -> tuple[str, ...]:
        """Irregularity types that drive the system, in first-seen order."""
        return tuple(dict.fromkeys(k for _, k in self.inputs))

    def delays(self) -> np.ndarray:
        """Delay τ of each input channel relative to wheel 1 [s]."""
        x1 = self.wheel_positions[0]
        return np.array([(x1 - self.wheel_positions[w - 1]) / self.speed for w, _ in self.inputs])

    def output_index(self, name: str) -> int:
        """Index of a named output (ValueError listing the names if unknown)."""
        try:
            return self.output_names.index(name)
        except ValueError:
            raise ValueError(
                f"unknown output {name!r}; outputs are {list(self.output_names)}"
            ) from None

    def state_matrix(self) -> np.ndarray:
        """First-order state matrix A for x = [q, q̇] (2n × 2n) [1/s]."""
        n = self.n
        Minv = np.linalg.inv(self.M)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ self.K
        A[n:, n:] = -Minv @ self.C
        return A

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) with ẋ = A x + B u, u = [r (m channels), ṙ (m channels)]."""
        n = self.n
        Minv = np.linalg.inv(self.M)
        B = np.zeros((2 * n, 2 * self.Bk.shape[1]))
        B[n:, : self.Bk.shape[1]] = Minv @ self.Bk
        B[n:, self.Bk.shape[1] :] = Minv @ self.Bc
        return self.state_matrix(), B

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the state matrix, sorted by imaginary part [rad/s]."""
        ev = np.linalg.eigvals(self.state_matrix())
        return ev[np.argsort(ev.imag)]

    def is_stable(self, tol: float = 1e-9) -> bool:
        """True if every eigenvalue has Re λ < tol·max(1, |λ|)."""
        ev = np.linalg.eigvals(self.state_matrix())
        return bool(np.all(ev.real < tol * np.maximum(1.0, np.abs(ev))))

    def natural_frequencies(self) -> np.ndarray:
        """Damped natural frequencies |Im λ|/2π of the oscillatory modes, ascending [Hz]."""
        ev = self.eigenvalues()
        f = ev[ev.imag > 1e-9].imag / (2 * np.pi)
        return np.sort(f)

    def validate(self) -> None:
        """Check M SPD, C and K symmetric (when required), all values finite."""
        for name, mat in (
            ("M", self.M),
            ("C", self.C),
            ("K", self.K),
            ("Bk", self.Bk),
            ("Bc", self.Bc),
        ):
            if not np.all(np.isfinite(mat)):
                bad = np.argwhere(~np.isfinite(mat))[0]
                raise ModelError(f"{name} has a non-finite entry at DOF {self.dofs[bad[0]]!r}")
        scale = max(1.0, float(np.max(np.abs(self.M))))
        if not np.allclose(self.M, self.M.T, rtol=1e-12, atol=1e-12 * scale):
            raise ModelError("mass matrix is not symmetric")
        try:
            np.linalg.cholesky(self.M)
        except np.linalg.LinAlgError:
            d = np.diag(self.M)
            i = int(np.argmin(d))
            raise ModelError(
                f"mass matrix is not positive definite (check DOF {self.dofs[i]!r})"
            ) from None
        if self.symmetric:
            for name, mat in (("C", self.C), ("K", self.K)):
                s = max(1.0, float(np.max(np.abs(mat))))
                asym = np.abs(mat - mat.T)
                if np.max(asym) > 1e-10 * s:
                    i, j = np.unravel_index(np.argmax(asym), mat.shape)
                    raise ModelError(
                        f"{name} is not symmetric between {self.dofs[i]!r} and {self.dofs[j]!r}"
                    )
