"""Response engine: FRFs against closed forms, exact wheel delays, geometric filtering."""

import numpy as np
import pytest

from rideq.model import Body, Contact, Model
from rideq.response import (
    channel_response,
    filter_frequencies,
    frequency_response,
    geometric_filter,
    response_psd,
    validate_frequency,
)
from rideq.vehicles import load_vehicle


def oscillator(m=1000.0, k=4e5, c=3e3):
    mod = Model()
    mod.add_body(Body("mass", m, ("z",)))
    mod.add_wheel(1, 0.0)
    mod.add(Contact(mod.point("mass", 0.0), "z", k, c, 1, {"vertical": 1.0}))
    mod.add_output("z", mod.point("mass", 0.0), "z")
    return mod.assemble(20.0)


def test_base_excited_oscillator_closed_form():
    m, k, c = 1000.0, 4e5, 3e3
    lin = oscillator(m, k, c)
    f = np.linspace(0.1, 20, 50)
    w = 2 * np.pi * f
    expected = (k + 1j * w * c) / (k - w**2 * m + 1j * w * c)
    np.testing.assert_allclose(channel_response(lin, f)[:, 0, 0], expected, rtol=1e-12)
    acc = frequency_response(lin, f, "acceleration")["vertical"][:, 0]
    np.testing.assert_allclose(acc, -(w**2) * expected, rtol=1e-12)


def two_wheel_beam(separation=10.0):
    """Rigid beam on two contacts a distance apart: wheel 2 lags by separation / V."""
    mod = Model()
    mod.add_body(Body("beam", 2000.0, ("z", "pitch"), {"pitch": 2e4}))
    for j, x in enumerate((separation / 2, -separation / 2), start=1):
        mod.add_wheel(j, x)
        mod.add(Contact(mod.point("beam", x), "z", 1e6, 1e4, j, {"vertical": 1.0}))
    mod.add_output("centre", mod.point("beam", 0.0), "z")
    mod.add_output("front", mod.point("beam", separation / 2), "z")
    return mod


def test_delays_follow_wheel_positions():
    lin = two_wheel_beam(10.0).assemble(25.0)
    np.testing.assert_allclose(lin.delays(), [0.0, 10.0 / 25.0])


def test_pseudo_excitation_sums_channels_with_delays():
    lin = two_wheel_beam(10.0).assemble(25.0)
    f = np.linspace(0.2, 10, 40)
    w = 2 * np.pi * f
    H = channel_response(lin, f)
    expected = H[:, :, 0] + H[:, :, 1] * np.exp(-1j * w * 0.4)[:, None]
    got = frequency_response(lin, f, "displacement")["vertical"]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    # centre of a symmetric beam sees the bounce of the mean input: zero where cos(ω τ/2) = 0
    f0 = np.array([1 / 0.8, 3 / 0.8])  # ω·0.4/2 = π/2, 3π/2
    g = frequency_response(lin, f0, "displacement")["vertical"][:, 0]
    assert np.all(np.abs(g) < 1e-12)


def test_response_psd_sums_uncorrelated_types():
    H = {"a": np.array([[1 + 1j], [2.0]]), "b": np.array([[1.0], [0.5j]])}
    S = {"a": np.array([1.0, 2.0]), "b": np.array([3.0, 4.0])}
    np.testing.assert_allclose(response_psd(H, S)[:, 0], [2 * 1 + 3, 4 * 2 + 0.25 * 4])
    np.testing.assert_allclose(response_psd(H, {"a": S["a"]})[:, 0], [2.0, 8.0])


@pytest.mark.parametrize("bad", [[], [0.0, 1.0], [1.0, 1.0], [2.0, 1.0], [np.nan], [[1.0, 2.0]]])
def test_bad_frequency_grid(bad):
    with pytest.raises(ValueError):
        validate_frequency(bad)


def test_geometric_filter_closed_form_zeros():
    V, ab, ac = 30.0, 1.2, 9.0
    zeros = filter_frequencies(V, ab, ac, 40.0)
    hp, _ = geometric_filter(zeros["wheelbase"], V, ab, ac)
    assert np.all(np.abs(hp) < 1e-12)
    hp, _ = geometric_filter(zeros["bogie_base_symmetric"], V, ab, ac)
    assert np.all(np.abs(hp) < 1e-12)
    _, hm = geometric_filter(zeros["bogie_base_antisymmetric"], V, ab, ac)
    assert np.all(np.abs(hm) < 1e-12)
    np.testing.assert_allclose(zeros["wheelbase"][:2], [V / (4 * ab), 3 * V / (4 * ab)])


def test_geometric_filter_equals_mean_of_delayed_wheels():
    # H+ is the average of the four wheel phasors relative to the vehicle centre
    V, ab, ac = 40.0, 1.25, 8.75
    f = np.linspace(0.1, 30, 200)
    w = 2 * np.pi * f
    x = np.array([ac + ab, ac - ab, -ac + ab, -ac - ab])
    phasors = np.exp(1j * np.outer(w, x) / V)  # wheel j leads the centre by x_j / V
    hp, hm = geometric_filter(f, V, ab, ac)
    np.testing.assert_allclose(phasors.mean(axis=1), hp, atol=1e-12)
    np.testing.assert_allclose((phasors * np.sign(x)).mean(axis=1), hm, atol=1e-12)


@pytest.mark.parametrize("speed_kmh", [80.0, 160.0])
def test_vehicle_psd_notches_at_geometric_filter_zeros(speed_kmh):
    """Seed 002 eq. (16) zeros appear as exact notches of the AALRT carbody response.

    The carbody centre sees only symmetric excitation (H+): it vanishes at the
    wheelbase zeros (2n+1)V/(4a_b) and the bogie-base zeros (2n+1)V/(4a_c).
    Above a bogie (front) both H+ and H- act: only the wheelbase zeros remain.
    """
    veh = load_vehicle("aalrt")
    V = speed_kmh / 3.6
    lb, lw = veh.params["lb"], veh.params["lw"]
    z = filter_frequencies(V, lw, lb, 40.0)
    lin = veh.assemble(V)
    ic, ifr = lin.output_index("carbody.centre.z"), lin.output_index("carbody.front.z")
    probe = np.sort(np.concatenate([z["wheelbase"], z["bogie_base_symmetric"]]))
    probe = probe[probe > 0.5]
    near = np.sort(np.concatenate([probe * 0.97, probe * 1.03]))
    H0 = frequency_response(lin, probe)["vertical"]
    Hn = frequency_response(lin, near)["vertical"]
    ref = np.abs(Hn[:, ic]).min()
    assert np.all(np.abs(H0[:, ic]) < 1e-8 * ref)
    Hw = frequency_response(lin, z["wheelbase"])["vertical"]
    assert np.all(np.abs(Hw[:, ifr]) < 1e-8 * np.abs(Hn[:, ifr]).min())
    # and the front is NOT notched at the symmetric bogie-base zeros (H- is finite there)
    Hb = frequency_response(lin, z["bogie_base_symmetric"][:2])["vertical"]
    assert np.all(np.abs(Hb[:, ifr]) > 1e-3 * np.abs(Hn[:, ifr]).min())


def _max_rel_err(a, b, ref=None):
    """max_f |a − b| / max_f |b| per output (norm-wise relative error).

    Element-wise relative error is not meaningful deep in the isolation roll-off
    (carbody response 1e-6 of its peak and below): both the direct solve and the
    modal sum carry absolute errors of order ε·‖X‖ there, ‖X‖ being dominated by
    the wheelsets that follow the rail.  Outputs that an input does not drive
    (vertical floor vs alignment, every output vs gauge on the literal-track coach:
    zero up to round-off, below 1e-6 of ``ref``) are measured against ``ref``,
    the largest response of the system to any input.
    """
    peak = np.abs(b).max(axis=0)
    ref = peak.max() if ref is None else ref
    scale = np.where(peak >= 1e-6 * ref, peak, ref)
    return float(np.max(np.abs(a - b).max(axis=0) / scale))


@pytest.mark.parametrize("name", ["shinkansen100", "aalrt"])
@pytest.mark.parametrize("speed_kmh", [20.0, 120.0, 300.0])
def test_modal_and_direct_paths_agree(name, speed_kmh):
    from rideq.vehicles import list_vehicles

    assert name in list_vehicles()
    lin = load_vehicle(name).assemble(speed_kmh / 3.6)
    f = np.linspace(0.05, 80, 800)
    for q in ("displacement", "acceleration"):
        hm = frequency_response(lin, f, q, method="modal")
        hd = frequency_response(lin, f, q, method="direct")
        for k in hd:
            assert _max_rel_err(hm[k], hd[k]) < 1e-8
    # the quantity engineers use: r.m.s. from the PSD agrees far tighter
    hm, hd = (frequency_response(lin, f, method=m)["vertical"] for m in ("modal", "direct"))
    rms_m, rms_d = (np.sqrt(np.trapezoid(np.abs(h) ** 2, f, axis=0)) for h in (hm, hd))
    np.testing.assert_allclose(rms_m, rms_d, rtol=1e-10)


def test_modal_path_falls_back_on_defective_system():
    # critically damped oscillator: double eigenvalue with a single eigenvector
    m, k = 100.0, 4e4
    c = 2 * np.sqrt(k * m)
    lin = oscillator(m, k, c)
    f = np.linspace(0.1, 10, 30)
    with pytest.raises(ValueError, match="ill-conditioned"):
        frequency_response(lin, f, method="modal")
    auto = frequency_response(lin, f)["vertical"]
    direct = frequency_response(lin, f, method="direct")["vertical"]
    np.testing.assert_allclose(auto, direct, rtol=1e-12)


def _agree(lin, f):
    for q in ("displacement", "acceleration"):
        hm = frequency_response(lin, f, q, method="modal")
        hd = frequency_response(lin, f, q, method="direct")
        ref = max(np.abs(h).max() for h in hd.values())
        for k in hd:
            assert _max_rel_err(hm[k], hd[k], ref) < 1e-8, (lin.meta, q, k)


@pytest.mark.parametrize("name", ["diana_etr", "icf_gs", "rajdhani"])
def test_modal_and_direct_agree_on_every_other_shipped_vehicle(name):
    from rideq.vehicles import list_vehicles

    # together with test_modal_and_direct_paths_agree this covers every shipped vehicle
    assert set(list_vehicles()) == {"shinkansen100", "aalrt", "diana_etr", "icf_gs", "rajdhani"}
    f = np.linspace(0.05, 80, 600)
    veh = load_vehicle(name)
    for kmh in (30.0, 160.0):
        _agree(veh.assemble(kmh / 3.6), f)


@pytest.mark.parametrize("name", ["icf_gs", "rajdhani"])
def test_modal_and_direct_agree_just_below_the_hunting_speed(name):
    """Series lateral-track reading: the coaches hunt near 122 km/h; at 99 % of that
    speed the least-damped mode is nearly undamped and the two paths must still agree
    (the modal path falls back to the direct solve if its eigenbasis degrades)."""
    from rideq.analysis.eigen import critical_speed

    veh = load_vehicle(name).with_changes(lateral_track=1)
    vc = critical_speed(veh, speeds=np.arange(20.0, 60.0, 2.5)).speed
    assert np.isfinite(vc)
    lin = veh.assemble(0.99 * vc)
    assert lin.is_stable()
    _agree(lin, np.linspace(0.05, 80, 600))


@pytest.mark.parametrize("name", ["shinkansen100", "aalrt", "diana_etr", "icf_gs", "rajdhani"])
def test_kernel_takes_the_modal_path_and_matches_the_direct_solve(name):
    """The sweep kernel on every shipped vehicle: modal path (error bound well inside its
    limit), PSDs normwise within 1e-8 of the direct solve, decoupled blocks found."""
    from rideq.excitation import input_psd
    from rideq.response import MODAL_ERROR_LIMIT, decoupled_blocks, output_psd
    from rideq.track import load_track

    trk = load_track("german-low")
    f = np.linspace(0.05, 80, 900)
    veh = load_vehicle(name)
    for kmh in (40.0, 160.0):
        lin = veh.assemble(kmh / 3.6)
        S = {k: input_psd(trk, k, f, lin.speed) for k in lin.kinds if k in trk.types}
        fast = output_psd(lin, S, f)
        ref = output_psd(lin, S, f, method="direct")
        assert fast.method == "modal" and fast.error_bound < 0.1 * MODAL_ERROR_LIMIT
        assert fast.accurate and ref.accurate
        assert np.max(np.abs(fast.psd - ref.psd)) < 1e-8 * np.max(ref.psd)
        blocks = decoupled_blocks(lin)
        assert sorted(np.concatenate(blocks).tolist()) == list(range(lin.n))
        if name in ("icf_gs", "rajdhani"):  # vertical and lateral subsystems uncoupled
            assert len(blocks) == 2


@pytest.mark.parametrize("method", ["modal", "direct"])
def test_check_takes_dofs_and_outputs_from_one_pass(method):
    """The accuracy check's single pass (DOFs and outputs stacked) gives the DOF responses and
    the outputs of the two separate passes: the direct path by the same operations (equal),
    the modal path within the rounding of its product over the 2n modes: each pass errs by at
    most 2·(2n)·ε·Σ_m |O_pm||G_m| (Higham 2002, §3.1; G the modal forces × resolvents, their
    own rounding included), so the two differ by at most twice that."""
    from rideq.response import _Engine

    lin = load_vehicle("icf_gs").assemble(30.0)
    eng = _Engine(lin, lin.outputs, lin.kinds)
    assert eng.modal_ready()
    w = 2 * np.pi * np.linspace(0.05, 80.0, 700)
    ws = w[eng.sample_lines(w)]
    both = eng.responses(ws, method, dofs="both")
    X, Y = eng.responses(ws, method, dofs=True), eng.responses(ws, method)
    assert both.shape == (len(eng.kinds), lin.n + lin.outputs.shape[0], ws.size)
    if method == "direct":
        np.testing.assert_array_equal(both[:, : lin.n], X)
        np.testing.assert_array_equal(both[:, lin.n :], Y)
        return
    # |O||G| per type, output and line from the engine's modal data, independently of the kernel
    scale = np.zeros(Y.shape)
    xscale = np.zeros(X.shape)
    P = np.exp(-1j * np.outer(eng.tau, ws))  # the participations are folded: one per wheel
    for lam, AC, ks, variants in eng._modal:
        G = np.abs((AC @ P).reshape(lam.size, len(ks), ws.size) / (1j * ws - lam[:, None, None]))
        O, ps, _ = variants[False]
        scale[np.ix_(ks, ps)] += np.einsum("pm,mks->kps", np.abs(O), G)
        V, idx, _ = variants[True]
        xscale[np.ix_(ks, idx)] += np.einsum("pm,mks->kps", np.abs(V), G)
    eps = np.finfo(float).eps
    assert np.all(np.abs(both[:, lin.n :] - Y) <= 4 * (2 * lin.n) * eps * scale)
    assert np.all(np.abs(both[:, : lin.n] - X) <= 4 * (2 * lin.n) * eps * xscale)


def test_psd_block_by_block_equals_the_full_response_sum():
    """The kernel sums Σ_k |Y_kp|² S_k block by block (psd_into) when no two decoupled
    blocks share a type and an output: equal to the sum over the full (type × output)
    response array to the rounding of a K-term sum of non-negative terms, 2Kε·g (Higham
    2002, §4.2), here with an output that mixes the lateral and the vertical block; two
    blocks sharing a type and an output are refused (the full array is then needed)."""
    from rideq.response import _Engine

    lin = load_vehicle("icf_gs").assemble(30.0)
    y = [i for i, n in enumerate(lin.output_names) if n.endswith(".y")][0]
    z = [i for i, n in enumerate(lin.output_names) if n.endswith(".z")][0]
    rows = np.vstack([lin.outputs, lin.outputs[y] + lin.outputs[z]])
    eng = _Engine(lin, rows, lin.kinds)
    f = np.linspace(0.05, 80.0, 2500)
    w = 2 * np.pi * f
    rng = np.random.default_rng(1)
    S = rng.uniform(0.5, 2.0, (len(eng.kinds), f.size)) * 1e-7
    g = np.zeros((rows.shape[0], f.size))
    assert eng.psd_into(w, S, g)
    Y = eng.responses(w, "modal")
    ref = np.einsum("kpf,kf->pf", np.abs(Y) ** 2, S)
    K = len(eng.kinds)
    assert np.all(np.abs(g - ref) <= 2 * K * np.finfo(float).eps * ref)
    assert np.all(g[-1] > 0)  # the mixed row has both blocks' terms

    # two uncoupled masses on the same type, one output over both: not separable
    mod = Model()
    mod.add_body(Body("a", 1000.0, ("z",)))
    mod.add_body(Body("b", 600.0, ("z",)))
    mod.add_wheel(1, 0.0)
    mod.add_wheel(2, 4.0)
    mod.add(Contact(mod.point("a", 0.0), "z", 4e5, 3e3, 1, {"vertical": 1.0}))
    mod.add(Contact(mod.point("b", 0.0), "z", 3e5, 2e3, 2, {"vertical": 1.0}))
    mod.add_output("za", mod.point("a", 0.0), "z")
    two = mod.assemble(20.0)
    both = np.ones((1, two.n))  # z_a + z_b
    eng2 = _Engine(two, both, two.kinds)
    assert eng2.modal_ready() and len(eng2._modal) == 2
    assert not eng2.psd_into(w, np.ones((1, f.size)), np.zeros((1, f.size)))


@pytest.mark.parametrize("nf", [2500, 97])
def test_modal_kernel_equals_the_unfolded_reference(nf):
    """The modal kernel (participations folded to one per wheel, A + λC; products stacked
    in sub-blocks of lines, a ragged tail) against the textbook modal sum computed here
    from the engine's eigenvectors in one product over all lines:
    Y_ref = O·(R ∘ (W[B_k, B_c]·[P; iωP])).  The exact values differ only by the term
    the fold drops, Σ_j (Σ_m O_pm C_mkj) P_j with Σ_m O C = D V[:n] W B_c = 0 in exact
    arithmetic; each computed value errs by at most γ_N times the product of the moduli
    of its factors (Higham 2002, §3.5; N = 2J + m + 4 terms in a row, the resolvent and
    the fold λC included), and a PSD by 2|Y|δY + δY² per type; the bound is that sum."""
    from rideq.response import _Engine

    lin = load_vehicle("icf_gs").assemble(30.0)
    eng = _Engine(lin, lin.outputs, lin.kinds)
    assert eng.modal_ready()
    f = np.linspace(0.05, 80.0, nf)
    w = 2 * np.pi * f
    rng = np.random.default_rng(3)
    S = rng.uniform(0.5, 2.0, (len(eng.kinds), f.size)) * 1e-7
    g = np.zeros((lin.outputs.shape[0], f.size))
    assert eng.psd_into(w, S, g)

    eps = np.finfo(float).eps
    J = eng.tau.size
    P = np.exp(-1j * np.outer(eng.tau, w))
    P2 = np.concatenate([P, 1j * w * P])  # [P; iωP]
    ref = np.zeros_like(g)
    tol = np.zeros_like(g)
    for idx, lam, V, W, ks, ps in eng.blocks:
        if not ks:
            continue
        m = lam.size
        gamma = (2 * J + m + 4) * eps / (1 - (2 * J + m + 4) * eps)
        AB = np.einsum("mn,knj->mkj", W, np.concatenate([eng.bk, eng.bc], axis=2)[np.ix_(ks, idx)])
        O = lin.outputs[np.ix_(ps, idx)] @ V[: idx.size]
        R = 1 / (1j * w - lam[:, None])
        Y = np.einsum("pm,mkf->kpf", O, R[:, None] * np.einsum("mkj,jf->mkf", AB, P2))
        aR, aO = np.abs(R), np.abs(O)
        s_ref = np.einsum(
            "pm,mkf->kpf", aO, aR[:, None] * np.einsum("mkj,jf->mkf", np.abs(AB), np.abs(P2))
        )
        a_fold = np.abs(AB[:, :, :J]) + np.abs(lam)[:, None, None] * np.abs(AB[:, :, J:])
        s_fold = np.einsum(
            "pm,mkf->kpf", aO, aR[:, None] * np.einsum("mkj,jf->mkf", a_fold, np.abs(P))
        )
        OC = np.einsum("pm,mkj->kpj", O, AB[:, :, J:])  # the dropped Σ_m O C, computed
        OC_bound = np.abs(OC) + m * eps * np.einsum("pm,mkj->kpj", aO, np.abs(AB[:, :, J:]))
        dY = gamma * (s_ref + s_fold) + OC_bound.sum(axis=2)[:, :, None]  # |P_j| = 1
        Sb = S[ks][:, None, :]
        ref[ps] += np.sum(np.abs(Y) ** 2 * Sb, axis=0)
        tol[ps] += np.sum((2 * np.abs(Y) * dY + dY**2) * Sb, axis=0)
    tol += 4 * len(eng.kinds) * eps * ref  # the sums over the types, here and in the kernel
    assert np.all(np.abs(g - ref) <= tol)
    assert np.max(tol / ref.max(axis=1, keepdims=True)) < 1e-10  # a bound that can fail


def test_modal_kernel_products_stay_below_the_serial_size():
    """Every matrix product of the modal kernel (modal forces m·K_b × J × b, outputs
    p × m × K_b·b, also for the accuracy check's DOF-and-output rows) is below
    _SERIAL_PRODUCT, the size OpenBLAS multiplies on one thread (the thin products only
    lose by threads: idle threads spin and double the process CPU time)."""
    from rideq.response import _SERIAL_PRODUCT, _Engine, _sub_lines

    lin = load_vehicle("icf_gs").assemble(30.0)
    eng = _Engine(lin, lin.outputs, lin.kinds)
    assert eng.modal_ready()
    for lam, AC, ks, variants in eng._modal:
        for O, _ps, _at in variants.values():
            widest = lam.size * len(ks) * max(AC.shape[1], O.shape[0])
            b = _sub_lines(widest)
            assert widest * b <= _SERIAL_PRODUCT and b >= 8 and b & (b - 1) == 0


def test_unchecked_psd_is_the_checked_one_and_still_decides_stability():
    """``output_psd(check=False)`` (the calibration fits' evaluations) gives the checked
    PSD (the same modal path) without certifying it, and NaN for an unstable system."""
    import dataclasses

    import rideq
    from rideq.excitation import input_psds
    from rideq.response import output_psd

    veh, trk = rideq.load_vehicle("icf_gs"), rideq.load_track("german-low")
    lin = veh.assemble(30.0)
    f = np.linspace(0.2, 30.0, 700)
    S = input_psds(lin, trk, f)
    ref, got = output_psd(lin, S, f), output_psd(lin, S, f, check=False)
    assert ref.accurate and got.method == ref.method == "modal"
    assert np.isfinite(ref.error_bound) and np.isnan(got.error_bound)
    np.testing.assert_array_equal(got.psd, ref.psd)  # same path, same arithmetic
    j = lin.dofs.index("carbody.z")
    C = lin.C.copy()
    C[j, j] = -3 * abs(C[j, j])  # a growing bounce mode
    bad = output_psd(dataclasses.replace(lin, C=C), S, f, check=False)
    assert not bad.stable and np.isnan(bad.psd).all()


def test_unchecked_psd_of_vertical_outputs_still_decides_the_lateral_blocks_stability():
    """Without the check, a block that no output reads (the coach's lateral block under
    vertical outputs) gets its eigenvalues alone: the PSD is bitwise the checked one,
    and a growing lateral mode still makes it NaN."""
    import dataclasses

    import rideq
    from rideq.excitation import input_psds
    from rideq.response import _Engine, output_psd

    veh, trk = rideq.load_vehicle("icf_gs"), rideq.load_track("german-low")
    lin = veh.assemble(30.0)
    rows = lin.outputs[[i for i, n in enumerate(lin.output_names) if n.endswith(".z")]]
    f = np.linspace(0.2, 30.0, 700)
    S = input_psds(lin, trk, f)
    ref, got = output_psd(lin, S, f, rows=rows), output_psd(lin, S, f, rows=rows, check=False)
    np.testing.assert_array_equal(got.psd, ref.psd)
    assert len(_Engine(lin, rows, list(S), lean=True).blocks) == 1  # the vertical block only
    np.testing.assert_allclose(
        np.sort_complex(got.eigenvalues), np.sort_complex(ref.eigenvalues), rtol=1e-9
    )
    j = lin.dofs.index("carbody.y")
    C = lin.C.copy()
    C[j, j] = -3 * abs(C[j, j])  # a growing lateral mode: no vertical output shows it
    bad = output_psd(dataclasses.replace(lin, C=C), S, f, rows=rows, check=False)
    assert not bad.stable and np.isnan(bad.psd).all()
    # the growth is far outside the eigenvalue error bound: decided, as when checked
    ref = output_psd(dataclasses.replace(lin, C=C), S, f, rows=rows)
    assert bad.accurate and ref.accurate
