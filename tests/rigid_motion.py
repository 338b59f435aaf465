"""The generalised force of a rigid motion of track and vehicle together (shared by the
creep and the coach invariance tests): a rigid rotation or shift must cost no force."""

import numpy as np


def rigid_motion_residual(lin, model, theta=0.0, shift=0.0):
    """Generalised force K q + C q̇ − Bk r − Bc ṙ of a rigid rotation θ / shift of all.

    Track and vehicle turned together about z by θ and shifted by ``shift``:
    alignment e = θx + shift, every body's (and rail node's) y = θx_body + shift,
    yaw = θ, nothing deformed; at speed V, ẏ = ė = θV and q̈ = 0.  Returns the
    residual and, per row, the round-off bound γ_n Σ|terms| (Higham, *Accuracy
    and Stability of Numerical Algorithms*, 2002, §3.1: a sum of n terms has
    error ≤ n·eps·Σ|terms|; 2n: as many roundings again in the assembled entries).
    """
    V = lin.speed
    q, qd = np.zeros(lin.n), np.zeros(lin.n)
    for i, name in enumerate(lin.dofs):
        body, dof = name.split(".")
        if dof == "y":
            q[i], qd[i] = theta * model.bodies[body].position[0] + shift, theta * V
        elif dof == "yaw":
            q[i] = theta
    r, rd = np.zeros(len(lin.inputs)), np.zeros(len(lin.inputs))
    for j, (w, kind) in enumerate(lin.inputs):
        if kind == "alignment":
            r[j], rd[j] = theta * lin.wheel_positions[w - 1] + shift, theta * V
    terms = np.hstack([lin.K * q, lin.C * qd, -lin.Bk * r, -lin.Bc * rd])
    n = np.count_nonzero(terms, axis=1)
    return terms.sum(axis=1), 2 * n * np.finfo(float).eps * np.abs(terms).sum(axis=1)
