"""Linear Kalker creep element and lateral rail nodes, against closed forms."""

import numpy as np
import pytest
from rigid_motion import rigid_motion_residual

from rideq.model import (
    LATERAL_GAINS,
    Body,
    Contact,
    KalkerCreep,
    Model,
    SpringDamper,
    add_rail_node,
    without_creep,
)

A, R0, LAM = 0.871, 0.4575, 0.15
F11, F12, F22, F33 = 7.5848e6, 1.5334e4, 61.56, 8.6605e6


def wheelset(speed, dofs=("y", "yaw"), axle_load=0.0, f12=0.0, f22=0.0, lam=LAM, springs=None,
             rail_mass=None, track_k=1.2e7, track_c=0.0):
    """One wheelset on two rails; optional springs (ky, kpsi) to ground; optional rail nodes."""
    m = Model("wheelset")
    inertia = {"yaw": 1181.0, "roll": 1181.0}
    m.add_body(Body("ws", 1487.0, dofs, {d: inertia[d] for d in dofs if d in inertia}))
    m.add_wheel(1, 0.0)
    rails = {}
    if rail_mass is not None:
        for side, y in (("left", A), ("right", -A)):
            g = {"alignment": 1.0, "gauge": 0.5 if side == "left" else -0.5}
            rails[side] = add_rail_node(m, f"rail_{side}", 0.0, y, -R0, rail_mass, track_k,
                                        track_c, 1, g)
    m.add(KalkerCreep(m.point("ws", 0, A, -R0), m.point("ws", 0, -A, -R0), 1, R0, lam, F11, f12,
                      f22, F33, axle_load=axle_load, rail_left=rails.get("left"),
                      rail_right=rails.get("right")))
    if springs is not None:
        ky, kpsi = springs
        m.add(SpringDamper(m.point("ws", 0.0), None, "y", ky))
        # two longitudinal springs at ±1 m give a yaw stiffness kx·2·1² = kpsi
        for y in (1.0, -1.0):
            m.add(SpringDamper(m.point("ws", 0.0, y), None, "x", kpsi / 2.0))
    return m


def test_klingel_wavelength_from_eigenvalues():
    """At low speed the free wheelset's oscillation has Klingel's wavelength 2π√(r0 a/λ)."""
    klingel = 2 * np.pi * np.sqrt(R0 * A / LAM)
    for V in (1.0, 2.0):
        ev = wheelset(V).assemble(V).eigenvalues()
        osc = ev[ev.imag > 1e-9]
        assert osc.size == 1
        wavelength = 2 * np.pi * V / osc[0].imag
        assert wavelength == pytest.approx(klingel, rel=2e-4)
        # with inertia the free wheelset is (weakly) unstable: the kinematic oscillation grows
        assert 0 < osc[0].real < 1e-3 * osc[0].imag
    # other conicities: wavelength ∝ λ^-1/2 (fails if λ entered anywhere else)
    ev = wheelset(1.0, lam=0.05).assemble(1.0).eigenvalues()
    w = 2 * np.pi / ev[ev.imag > 0][0].imag
    assert w == pytest.approx(2 * np.pi * np.sqrt(R0 * A / 0.05), rel=2e-4)


def test_matrices_match_classical_wheelset_equations():
    V = 25.0
    W = 1.2e5
    lin = wheelset(V, axle_load=W, f12=F12, f22=F22).assemble(V)
    iy, ip = lin.dofs.index("ws.y"), lin.dofs.index("ws.yaw")
    # m ÿ + 2f11(ẏ/V − ψ) + 2f12 ψ̇/V + (Wλ/a) y = 0
    assert lin.C[iy, iy] == pytest.approx(2 * F11 / V)
    assert lin.C[iy, ip] == pytest.approx(2 * F12 / V)
    assert lin.K[iy, ip] == pytest.approx(-2 * F11)
    assert lin.K[iy, iy] == pytest.approx(W * LAM / A)
    # I ψ̈ + 2f33(a² ψ̇/V + aλ y/r0) − 2f12(ẏ/V − ψ) + 2f22 ψ̇/V − Wλa ψ = 0
    assert lin.C[ip, ip] == pytest.approx(2 * F33 * A**2 / V + 2 * F22 / V)
    assert lin.K[ip, iy] == pytest.approx(2 * F33 * A * LAM / R0)
    assert lin.C[ip, iy] == pytest.approx(-2 * F12 / V)
    assert lin.K[ip, ip] == pytest.approx(2 * F12 - W * LAM * A)  # gravitational yaw −Wλa
    assert not lin.symmetric


def free_wheelset(x0, axle_load, f12, f22, roll_spin, rail_mass):
    """A free wheelset (y, z, roll, yaw) at x0 on vertical contacts, optional rail nodes."""
    m = Model("free wheelset")
    m.add_body(Body("ws", 1487.0, ("y", "z", "roll", "yaw"), {"roll": 1181.0, "yaw": 1181.0},
                    (x0, 0.0, 0.0)))
    m.add_wheel(1, x0)
    rails = {}
    for side, s in (("left", 1.0), ("right", -1.0)):
        m.add(Contact(m.point("ws", x0, s * A, -R0), "z", 1e7, 1e4, 1,
                      {"vertical": 1.0, "cross_level": 0.5 * s}))
        if rail_mass is not None:
            rails[side] = add_rail_node(m, f"rail_{side}", x0, s * A, -R0, rail_mass, 1.3e7,
                                        7e3, 1, LATERAL_GAINS[side])
    m.add(KalkerCreep(m.point("ws", x0, A, -R0), m.point("ws", x0, -A, -R0), 1, R0, LAM, F11,
                      f12, F22 if f22 else 0.0, F33, axle_load=axle_load, roll_spin=roll_spin,
                      rail_left=rails.get("left"), rail_right=rails.get("right")))
    return m


@pytest.mark.parametrize("rail_mass", [None, 100.0])
@pytest.mark.parametrize("axle_load", [0.0, 1.2e5])
@pytest.mark.parametrize("spin", [False, True])
def test_rigid_rotation_and_shift_of_track_and_wheelset_give_no_force(rail_mass, axle_load,
                                                                       spin):
    """The rail's geometry is not motion: turning track and wheelset together leaves no force.

    The old creepage ḋ/V − ψ (rail geometry rate with the absolute yaw) left −2f11θ on y.
    """
    m = free_wheelset(2.5, axle_load, F12 if spin else 0.0, spin, spin, rail_mass)
    for V in (5.0, 30.0):
        lin = m.assemble(V)
        for theta, shift in ((1e-3, 0.0), (0.0, 1e-3), (1e-3, -2e-3)):
            R, tol = rigid_motion_residual(lin, m, theta, shift)
            assert np.all(np.abs(R) <= tol), (lin.dofs, R, tol)
        # the check has teeth: a relative yaw of the wheelset alone is resisted
        q = np.zeros(lin.n)
        q[lin.dofs.index("ws.yaw")] = 1e-3
        assert abs((lin.K @ q)[lin.dofs.index("ws.y")]) == pytest.approx(2 * F11 * 1e-3)


def test_alignment_input_in_closed_form():
    """Rigid rail, absolute coordinates: ξy = ẏ/V − ψ carries no input; alignment enters
    through the contact position d = y − e (rolling radius, gravitational stiffness) and
    the rail direction e′ = ė/V of the gravitational yaw moment Wλa(ψ − e′)."""
    V, W = 30.0, 1.2e5
    lin = wheelset(V, axle_load=W, f12=F12, f22=F22).assemble(V)
    iy, ip = lin.dofs.index("ws.y"), lin.dofs.index("ws.yaw")
    j = lin.inputs.index((1, "alignment"))
    np.testing.assert_allclose(lin.Bk[:, j], lin.K[:, iy], rtol=1e-12, atol=1e-6)  # rigid shift
    assert lin.Bk[iy, j] == pytest.approx(W * LAM / A, rel=1e-12)
    assert lin.Bk[ip, j] == pytest.approx(2 * F33 * A * LAM / R0, rel=1e-12)
    assert lin.Bc[iy, j] == 0.0
    assert lin.Bc[ip, j] == pytest.approx(-W * LAM * A / V, rel=1e-12)
    # gauge widening is mirror-symmetric: no net force or yaw moment on the wheelset
    if (1, "gauge") in lin.inputs:
        g = lin.inputs.index((1, "gauge"))
        assert np.max(np.abs(lin.Bk[:, g])) < 1e-6 and np.max(np.abs(lin.Bc[:, g])) < 1e-9


def test_stiff_series_track_tends_to_the_rigid_rail():
    """Rail node with k → ∞: the node follows the geometry, ẇ → 0, and the wheelset's
    response to alignment tends to that on a rigid rail (as O(k_creep/k_track))."""
    from rideq.response import frequency_response

    V = 30.0
    f = np.array([0.5, 2.0, 5.0])
    rigid = wheelset(V, axle_load=1.2e5, f12=F12, f22=F22, springs=(2e6, 4e6)).assemble(V)
    Hr = frequency_response(rigid, f, "displacement", rows=np.eye(rigid.n))["alignment"]
    err = []
    for kt in (1e10, 1e11):
        m = wheelset(V, axle_load=1.2e5, f12=F12, f22=F22, springs=(2e6, 4e6), rail_mass=1.0,
                     track_k=kt, track_c=0.0)
        lin = m.assemble(V)
        Hs = frequency_response(lin, f, "displacement", rows=np.eye(lin.n)[:2])["alignment"]
        err.append(np.max(np.abs(Hs - Hr)) / np.max(np.abs(Hr)))
    assert err[1] < 0.2 * err[0] and err[1] < 1e-3


def test_creep_damping_scales_with_inverse_speed_and_stiffness_does_not():
    mats = {V: wheelset(V, axle_load=1e5, f12=F12, f22=F22).assemble(V) for V in (5.0, 20.0, 80.0)}
    C = {V: lin.C for V, lin in mats.items()}
    np.testing.assert_allclose(C[5.0] * 5.0, C[80.0] * 80.0, rtol=1e-12)
    np.testing.assert_allclose(mats[5.0].K, mats[80.0].K, rtol=0, atol=0)
    for V, lin in mats.items():
        np.testing.assert_allclose(lin.Bc * V, mats[5.0].Bc * 5.0, rtol=1e-12)
        np.testing.assert_allclose(lin.Bk, mats[5.0].Bk, rtol=0, atol=0)


def test_closed_form_critical_speed_of_a_restrained_wheelset():
    """Wheelset with lateral and yaw springs to ground: det(iω) = 0 in closed form."""
    ky, kpsi = 2.0e6, 4.0e6
    m_, I_ = 1487.0, 1181.0
    F1, F3 = 2 * F11, 2 * F33
    w2 = (ky * F3 * A**2 + kpsi * F1) / (m_ * F3 * A**2 + I_ * F1)
    Ay, Bpsi = ky - m_ * w2, kpsi - I_ * w2
    Vc = np.sqrt(w2 * F1 * F3 * A**2 / (Ay * Bpsi + F1 * F3 * A * LAM / R0))

    def max_real(V):
        return wheelset(V, springs=(ky, kpsi)).assemble(V).eigenvalues().real.max()

    assert max_real(0.98 * Vc) < 0 < max_real(1.02 * Vc)
    from rideq.analysis import critical_speed

    cs = critical_speed(lambda V: wheelset(V, springs=(ky, kpsi)).assemble(V),
                        np.linspace(0.2 * Vc, 3 * Vc, 15), xtol=1e-6)
    assert cs.speed == pytest.approx(Vc, rel=1e-5)
    assert cs.frequency == pytest.approx(np.sqrt(w2) / (2 * np.pi), rel=1e-4)


def test_series_rail_node_static_stiffness_is_the_series_combination():
    """Gravitational stiffness (per wheel Wλ/2a) in series with the track spring."""
    W, kt = 1.2e5, 1.2e7
    lin = wheelset(10.0, dofs=("y",), axle_load=W, rail_mass=100.0, track_k=kt).assemble(10.0)
    iy = lin.dofs.index("ws.y")
    rest = [i for i in range(lin.n) if i != iy]
    K = lin.K
    Keff = K[iy, iy] - K[iy, rest] @ np.linalg.solve(K[np.ix_(rest, rest)], K[rest, iy])
    kg = W * LAM / (2 * A)
    assert Keff == pytest.approx(2 * kg * kt / (kg + kt), rel=1e-10)
    # the node reactions: force on the rail node is minus the force on the wheel
    assert lin.dofs == ("ws.y", "rail_left.y", "rail_right.y")


def test_series_rail_node_massless_limit():
    """Eigenvalues below the node frequency do not depend on the effective node mass."""
    ky, kpsi = 2.0e6, 4.0e6

    def slow_eigs(mass):
        m = wheelset(30.0, springs=(ky, kpsi), rail_mass=mass, track_k=1.3e7, track_c=7e3)
        ev = m.assemble(30.0).eigenvalues()
        ev = ev[(np.abs(ev) < 2 * np.pi * 15) & (ev.imag >= 0)]
        return np.sort_complex(ev)

    a, b = slow_eigs(25.0), slow_eigs(100.0)
    assert a.size == b.size and a.size >= 1
    osc = a.imag > 0
    assert osc.any()
    # the oscillatory (kinematic) mode at ~3 Hz: the node inertia is (ω/ω_node)² ≈ 3e-3 of k
    np.testing.assert_allclose(a[osc], b[osc], rtol=1e-4)
    # an overdamped creep-node relaxation at ~8 Hz moves by about m ω²/k ≈ 2 %
    np.testing.assert_allclose(a[~osc], b[~osc], rtol=3e-2)


def test_without_creep_removes_only_creep():
    m = wheelset(10.0, springs=(1e6, 1e6))
    stripped = without_creep(m)
    assert len(stripped.elements) == len(m.elements) - 1
    assert len(m.elements) == 4  # the original is untouched
    lin = stripped.assemble(10.0)
    np.testing.assert_allclose(lin.K, lin.K.T)


def test_creep_input_validation():
    m = Model()
    m.add_body(Body("ws", 1.0, ("y",)))
    with pytest.raises(ValueError, match="left contact"):
        KalkerCreep(m.point("ws", 0, -A), m.point("ws", 0, A), 1, R0, LAM, F11, 0, 0, F33)
    with pytest.raises(ValueError, match="f11"):
        KalkerCreep(m.point("ws", 0, A), m.point("ws", 0, -A), 1, R0, LAM, -1.0, 0, 0, F33)
