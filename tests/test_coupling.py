"""Receptance coupling (rideq.coupling) against the full re-assembled solve.

Every vehicle-side effect of the calibration is applied to the declared vehicle,
the trial vehicle is re-assembled, and its responses from the baseline's
receptances (``coupled_response``) are compared with the engine's direct solve
of the trial system (``frequency_response(method="direct")``), which knows
nothing of the baseline.

Tolerance from the conditioning: the baseline receptances G = Z₀⁻¹ carry a
relative error ≲ n·ε·κ₀ (κ₀ = largest ∞-norm condition number over the lines of
the equilibrated Z₀), and the coupled solve amplifies it by at most
κ(I + G_PP ΔZ') = κ(Z₀⁻¹Z₁) ≤ κ₀·κ₁; the reference solve adds n·ε·κ₁.  So

    max_f |y_coupled − y_direct| ≤ 4·n·ε·(κ₀κ₁ + κ₁) · max_f,k |y_direct|,

the factor 4 covering the constants of the LU error bounds (Higham, *Accuracy
and Stability of Numerical Algorithms*, 2nd ed., 2002, Thm 9.4 and §14.1).  For
shinkansen100 κ ≈ 10² (tolerance ≈ 10⁻¹⁰), for icf_gs κ ≈ 5·10³ (≈ 10⁻⁶); an error
in the coupling algebra shows as an O(1) difference.
"""

import dataclasses

import numpy as np
import pytest

import rideq
from rideq.coupling import MAX_RANK, coupled_response, receptance
from rideq.effects import apply_effect
from rideq.response import frequency_response

F = np.linspace(0.3, 21.0, 240)
W = 2 * np.pi * F
SPEED = 30.0
SENSOR = (3.0, 0.5)
CTX = {"position_m": SENSOR[0], "lateral_offset_m": SENSOR[1]}

EFFECTS = {
    "suspended_mass": dict(position_m=1.0, mass_kg=1200.0, frequency_hz=7.0, damping_ratio=0.1),
    "seat": dict(mass_kg=75.0, frequency_hz=6.0, damping_ratio=0.25),
    "carbody_mode_s": (
        "carbody_mode",
        dict(frequency_hz=9.0, damping_ratio=0.02, shape="symmetric"),
    ),
    "carbody_mode_a": (
        "carbody_mode",
        dict(frequency_hz=11.0, damping_ratio=0.03, shape="antisymmetric"),
    ),
    "stiffness_secondary": ("suspension_stiffness", dict(scale=0.5, element="secondary_vertical")),
    "damping_primary": ("suspension_damping", dict(scale=2.5, element="primary_vertical")),
    "series_bushing": (
        "damper_series_stiffness",
        dict(stiffness_n_m=1e6, element="secondary_vertical"),
    ),
    "passengers": dict(total_mass_kg=3000.0, frequency_hz=5.0, damping_ratio=0.4),
}
LATERAL = {
    "stiffness_primary_lateral": (
        "suspension_stiffness",
        dict(scale=0.4, element="primary_lateral"),
    ),
    "damping_secondary_lateral": (
        "suspension_damping",
        dict(scale=3.0, element="secondary_lateral"),
    ),
    "conicity": dict(conicity=0.25),
}


def _kappa(lin) -> float:
    """Largest ∞-norm condition number over the grid of the row- and
    column-equilibrated dynamic stiffness (powers of two)."""
    Z = lin.K[None] - (W**2)[:, None, None] * lin.M[None] + 1j * W[:, None, None] * lin.C[None]
    a = np.abs(Z)
    dr = np.ldexp(1.0, -np.frexp(a.max(axis=2))[1])
    a = a * dr[:, :, None]
    dc = np.ldexp(1.0, -np.frexp(a.max(axis=1))[1])
    return float(np.linalg.cond(Z * dr[:, :, None] * dc[:, None, :], p=np.inf).max())


def _setup(vehicle_name):
    veh = rideq.load_vehicle(vehicle_name)
    sensor = {"sensor": (SENSOR[0], SENSOR[1], veh.floor_height())}
    lin0 = veh.assemble(SPEED, sensor)
    return veh, sensor, lin0, receptance(lin0, F)


def _compare(base, lin0, lin1, output, visible=True):
    row = lin1.outputs[[lin1.output_index(output)]]
    # every rank through the general path (the default sends r > 3 to the engine)
    y = coupled_response(base, lin1, row, max_solve_rank=MAX_RANK)
    assert y is not None, "coupling fell back for a low-rank effect"
    ref = frequency_response(lin1, F, "displacement", rows=row, method="direct")
    scale = max(np.max(np.abs(ref[k])) for k in base.kinds)
    err = max(np.max(np.abs(y[i, 0] - ref[k][:, 0])) for i, k in enumerate(base.kinds))
    k0, k1 = _kappa(lin0), _kappa(lin1)
    tol = 4 * lin1.n * np.finfo(float).eps * (k0 * k1 + k1)
    assert err <= tol * scale, (err / scale, tol)
    if visible:  # the modification shows: not the baseline's response
        y0 = np.einsum("pn,nkf->kpf", row[:, [lin1.dofs.index(d) for d in base.dofs]], base.X)
        assert np.max(np.abs(y - y0)) > 1e3 * tol * scale


def _effect(key, table):
    spec = table[key]
    return spec if isinstance(spec, tuple) else (key, spec)


@pytest.mark.parametrize("vehicle_name", ["shinkansen100", "icf_gs"])
@pytest.mark.parametrize("key", list(EFFECTS))
def test_coupled_response_equals_the_reassembled_solve(vehicle_name, key):
    veh, sensor, lin0, base = _setup(vehicle_name)
    name, params = _effect(key, EFFECTS)
    v2, _, out = apply_effect(veh, None, name, params, CTX)
    lin1 = v2.assemble(SPEED, sensor)
    carbody = veh.family.carbody
    _compare(base, lin0, lin1, out or f"{carbody}.sensor.z")
    if out is None and f"{carbody}.sensor.y" in lin1.output_names:
        # coupled vertical–lateral (a vertical effect need not change the lateral output)
        _compare(base, lin0, lin1, f"{carbody}.sensor.y", visible=False)


@pytest.mark.parametrize("key", list(LATERAL))
def test_coupled_lateral_effects_on_the_coupled_family(key):
    veh, sensor, lin0, base = _setup("icf_gs")
    name, params = _effect(key, LATERAL)
    lin1 = apply_effect(veh, None, name, params, CTX)[0].assemble(SPEED, sensor)
    _compare(base, lin0, lin1, f"{veh.family.carbody}.sensor.y")
    _compare(base, lin0, lin1, f"{veh.family.carbody}.sensor.z", visible=False)


@pytest.mark.parametrize("vehicle_name", ["shinkansen100", "icf_gs"])
def test_limit_cases_give_the_baseline_exactly(vehicle_name):
    """No modification: the baseline's own responses (to the rounding of the output
    product); a unit scale and a new DOF attached by nothing (zero added stiffness
    and damping): exactly the unmodified result, bit for bit."""
    veh, sensor, lin0, base = _setup(vehicle_name)
    row = lin0.outputs[[lin0.output_index(f"{veh.family.carbody}.sensor.z")]]
    y_same = coupled_response(base, lin0, row)
    y0 = np.einsum("pn,nkf->kpf", row, base.X)
    bound = lin0.n * np.finfo(float).eps * np.einsum("pn,nkf->kpf", np.abs(row), np.abs(base.X))
    assert np.all(np.abs(y_same - y0) <= bound)
    role = "secondary_vertical"
    lin1 = apply_effect(veh, None, "suspension_stiffness", dict(scale=1.0, element=role), CTX)[
        0
    ].assemble(SPEED, sensor)
    np.testing.assert_array_equal(coupled_response(base, lin1, row), y_same)
    n = lin0.n
    pad = lambda X, d: np.block([[X, np.zeros((n, 1))], [np.zeros((1, n)), np.full((1, 1), d)]])  # noqa: E731
    free = dataclasses.replace(
        lin0,
        M=pad(lin0.M, 500.0),
        C=pad(lin0.C, 0.0),
        K=pad(lin0.K, 0.0),
        dofs=lin0.dofs + ("loose.z",),
        Bk=np.vstack([lin0.Bk, np.zeros((1, lin0.Bk.shape[1]))]),
        Bc=np.vstack([lin0.Bc, np.zeros((1, lin0.Bc.shape[1]))]),
        outputs=np.hstack([lin0.outputs, np.zeros((lin0.outputs.shape[0], 1))]),
    )
    np.testing.assert_array_equal(coupled_response(base, free, np.hstack([row, [[0.0]]])), y_same)


def test_falls_back_when_coupling_does_not_apply():
    """Different inputs, a rank above the limits or an unstable trial: None (the
    caller then solves the trial system in full)."""
    veh, sensor, lin0, base = _setup("shinkansen100")
    row = lin0.outputs[[0]]
    other = dataclasses.replace(lin0, inputs=lin0.inputs[::-1])
    assert coupled_response(base, other, row) is None
    scaled = dataclasses.replace(lin0, K=lin0.K * 1.5)  # every DOF touched
    assert coupled_response(base, scaled, row, max_rank=4) is None
    unstable = dataclasses.replace(lin0, K=lin0.K - 2 * np.diag(np.diag(lin0.K)))
    assert coupled_response(base, unstable, row) is None
    # four scaled primary dampers: a rank-4 change, above MAX_SOLVE_RANK
    role = dict(scale=2.0, element="primary_vertical")
    lin1 = apply_effect(veh, None, "suspension_damping", role, CTX)[0].assemble(SPEED, sensor)
    assert coupled_response(base, lin1, row) is None
    assert coupled_response(base, lin1, row, max_solve_rank=4) is not None


def _all_eigen_stable(lin) -> bool:
    """The whole trial's state matrix, eigenvalues as the engine decides (no blocks)."""
    n = lin.n
    Minv = np.linalg.inv(lin.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ lin.K, -Minv @ lin.C]])
    ev = np.linalg.eigvals(A)
    return bool(np.all(ev.real < 1e-9 * np.maximum(1.0, np.abs(ev))))


def _negative_damping(lin, dof):
    """``lin`` with the damping of DOF ``dof`` reversed (a mode of its block grows)."""
    j = lin.dofs.index(dof)
    C = lin.C.copy()
    C[j, j] = -3 * abs(C[j, j])
    return dataclasses.replace(lin, C=C)


@pytest.mark.parametrize("lateral_grows", [False, True])
@pytest.mark.parametrize("box_falls", [False, True])
def test_blockwise_stability_decides_as_the_whole_state_matrix(lateral_grows, box_falls):
    """Coupling decides the trial's stability per uncoupled block, the unchanged blocks
    from the baseline: a vertical box on the coach (vertical and lateral motions
    uncoupled) is refused exactly when the whole trial system has a growing mode —
    the box on a negative spring, or a lateral mode of the baseline that grows (its
    damping reversed), which the box does not touch."""
    from rideq.vehicles.attachments import SuspendedMass

    veh = rideq.load_vehicle("icf_gs")
    sensor = {"sensor": (SENSOR[0], 0.0, veh.floor_height())}
    lin0 = veh.assemble(SPEED, sensor)
    box = SuspendedMass("box", 2.0, 1500.0, 7.0, 0.1, 0.0, veh.floor_height())
    lin1 = veh.with_attachment(box).assemble(SPEED, sensor)
    lateral = next(d for d in lin0.dofs if d.endswith(".y"))
    if lateral_grows:
        lin0, lin1 = _negative_damping(lin0, lateral), _negative_damping(lin1, lateral)
    if box_falls:
        i = lin1.dofs.index(next(d for d in lin1.dofs if d.startswith("box")))
        K = lin1.K.copy()
        K[i, i] -= 3 * K[i, i]
        lin1 = dataclasses.replace(lin1, K=K)
    base = receptance(lin0, F)
    row = lin1.outputs[[lin1.output_index(f"{veh.family.carbody}.sensor.z")]]
    y = coupled_response(base, lin1, row)
    assert _all_eigen_stable(lin1) == (not lateral_grows and not box_falls)
    assert (y is not None) == _all_eigen_stable(lin1)
