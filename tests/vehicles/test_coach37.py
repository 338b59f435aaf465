"""The 37-DOF coupled vertical–lateral coach (family coach37): ICF GS and Rajdhani."""

import re

import numpy as np
import pytest
from rigid_motion import rigid_motion_residual

import rideq
from rideq.analysis import modal_analysis, undamped_modes
from rideq.errors import InputError
from rideq.model import KalkerCreep, without_creep
from rideq.response import frequency_response
from rideq.vehicles import load_vehicle
from rideq.vehicles.coach37 import axle_load, heights, series, track_values

DOFS = (
    ["carbody." + d for d in ("y", "z", "roll", "pitch", "yaw")]
    + [f"bolster{i}.{d}" for i in (1, 2) for d in ("y", "z", "roll")]
    + [f"bogie{i}.{d}" for i in (1, 2) for d in ("y", "z", "roll", "pitch", "yaw")]
    + [f"wheelset{j}.{d}" for j in (1, 2, 3, 4) for d in ("y", "z", "roll", "yaw")]
)


@pytest.fixture(scope="module")
def gs():
    return load_vehicle("icf_gs")


@pytest.fixture(scope="module")
def raj():
    return load_vehicle("rajdhani")


def test_shipped_and_37_named_dofs(gs, raj):
    assert {"icf_gs", "rajdhani"} <= set(rideq.list_vehicles())
    for veh in (gs, raj):
        lin = veh.assemble(80 / 3.6)
        assert lin.n == 37 and list(lin.dofs) == DOFS
        assert lin.inputs == tuple(
            (j, k) for j in (1, 2, 3, 4) for k in ("alignment", "cross_level", "gauge", "vertical")
        )
        np.testing.assert_allclose(lin.wheel_positions, [8.8395, 5.9435, -5.9435, -8.8395])
        np.linalg.cholesky(lin.M)
        np.testing.assert_allclose(lin.M, lin.M.T)
        assert all(veh.sources[g] for g in set(veh.groups.values()))


def test_table_values_and_conversions(gs, raj):
    p = gs.params
    assert (p["mc"], p["mBF"], p["mw"], p["kBBFz"], p["cBBFy"]) == (37960, 2346, 1487, 0.42375e6,
                                                                    1e6)
    assert (p["f11"], p["f12"], p["f22"], p["f33"]) == (7.5848e6, 1.5334e4, 61.56, 8.6605e6)
    assert p["lb"] * 2 == pytest.approx(14.783) and p["lw"] * 2 == pytest.approx(2.896)
    assert p["r0"] * 2 == pytest.approx(0.915)
    q = raj.params
    assert (q["mc"], q["mBF"], q["mw"], q["cCBz"], q["IBFz"]) == (33740, 2600, 1600, 31100, 4763)
    # eqs (3)-(6): series combinations per wheel, by hand from Table 2/3
    t = track_values(p)
    assert t["kz"] == pytest.approx(1 / (1 / 1000e6 + 1 / 65e6 + 1 / 20e6 + 1 / 35e6))
    assert t["ky"] == pytest.approx(1 / (1 / 250e6 + 1 / 50e6 + 1 / 30e6 + 1 / 50e6))
    assert t["cz"] == pytest.approx(12448.13, rel=1e-6)
    assert t["cy"] == pytest.approx(7432.97, rel=1e-6)
    assert series(2.0, 2.0) == 1.0
    assert heights(p)["rail"] == pytest.approx(-(1.3275 + 0.1435 + 0.194 + 0.4575))


def test_decisions_are_written_in_the_data_files(gs, raj):
    for veh in (gs, raj):
        text = " ".join(veh.assumptions.values())
        for c in "abcde":
            assert f"Decision ({c})" in text, f"decision ({c}) not documented in {veh.name}"
        # the numbers quoted in the files are the model's
        W = axle_load(veh.params)
        assert f"{W / 1e3:.1f} kN" in text
        assert f"{W * veh.params['conicity'] / veh.params['a'] / 1e3:.1f} kN/m" in text


def _damped_bounce(veh) -> float:
    r = modal_analysis(veh.assemble(20 / 3.6))
    return float(r.frequency[r.find("carbody.z")])


def test_bounce_frequency_both_readings_of_the_quarter_parts(gs):
    """Decision (a): ≈1.09 Hz 'per physical spring' (n_primary 2), ≈0.90 Hz '¼ of the bogie'."""
    p = gs.params
    sprung = p["mc"] + 2 * p["mB"]
    tv = track_values(p)
    for n_p, band in ((2, (1.0, 1.2)), (1, (0.85, 0.95))):
        veh = gs.with_changes(n_primary=n_p)
        f = _damped_bounce(veh)
        assert band[0] < f < band[1]
        # independent estimate: sprung mass on the series chain per bogie
        k_bogie = series(2 * p["kCBz"], 2 * p["n_secondary"] * p["kBBFz"],
                         4 * n_p * p["kBFWAz"], 4 * tv["kz"])
        f_est = np.sqrt(2 * k_bogie / sprung) / (2 * np.pi)
        assert f == pytest.approx(f_est, rel=0.03)


def test_natural_frequency_bands(gs, raj):
    """Low-speed modes in the bands of issue 4 (undamped suspension modes and damped ones)."""
    for veh in (gs, raj):
        und = undamped_modes(without_creep(veh.model()).assemble(20 / 3.6))
        lab = {k: und.frequency[und.find(k)] for k in ("carbody.z", "carbody.pitch",
                                                          "carbody.y", "carbody.roll",
                                                          "carbody.yaw", "bogie1.z",
                                                          "bogie1.pitch", "bogie1.roll")}
        assert 1.0 < lab["carbody.z"] < 1.25  # seed 004: Rajdhani discomfort at 1.1 Hz
        for k in ("carbody.y", "carbody.roll", "carbody.yaw", "carbody.pitch"):
            assert 0.4 < lab[k] < 2.0, k
        for k in ("bogie1.z", "bogie1.pitch", "bogie1.roll"):
            assert lab[k] > 3.0, k
        assert und.frequency[-1] > 40  # wheelsets on the track
        # damped, full model at 20 km/h: the carbody bounce is still near 1.1 Hz
        assert 1.0 < _damped_bounce(veh) < 1.25


def test_speed_independent_part_of_K_symmetric_and_creep_terms_present(gs):
    V1, V2 = 10.0, 40.0
    l1, l2 = gs.assemble(V1), gs.assemble(V2)
    s1 = without_creep(gs.model()).assemble(V1)
    np.testing.assert_allclose(l1.K, l2.K, rtol=0, atol=0)  # K does not depend on speed
    np.testing.assert_allclose(s1.K, s1.K.T, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(s1.C, s1.C.T, rtol=1e-12, atol=1e-9)
    Kc = l1.K - s1.K  # creep (and gravitational) stiffness
    p = gs.params
    iy, ip = DOFS.index("wheelset1.y"), DOFS.index("wheelset1.yaw")
    assert Kc[ip, iy] == pytest.approx(2 * p["f33"] * p["a"] * p["conicity"] / p["r0"], rel=1e-9)
    # lateral creep force acts at rail level: on y directly
    assert Kc[iy, ip] == pytest.approx(-2 * p["f11"], rel=1e-9)
    assert not np.allclose(Kc, Kc.T)
    # the speed-dependent damping is creep only, ∝ 1/V
    np.testing.assert_allclose((l1.C - s1.C) * V1, (l2.C - s1.C) * V2, rtol=1e-10, atol=1e-3)
    n_creep = sum(isinstance(e, KalkerCreep) for e in gs.model().elements)
    assert n_creep == 4


def test_static_track_inputs_move_the_vehicle_rigidly(gs):
    """f → 0: alignment/vertical translate everything by 1; cross-level (height difference
    Δh) rotates the vehicle rigidly about the track centre at rail level by Δh/2a."""
    for lt in (0, 1):
        lin = gs.with_changes(lateral_track=lt).assemble(80 / 3.6)
        H = frequency_response(lin, np.array([1e-4]), "displacement", rows=np.eye(lin.n))
        d = {name: i for i, name in enumerate(lin.dofs)}
        ys = [i for n, i in d.items() if n.endswith(".y")]
        zs = [i for n, i in d.items() if n.endswith(".z")]
        np.testing.assert_allclose(H["alignment"][0, ys].real, 1.0, atol=1e-6)
        np.testing.assert_allclose(H["vertical"][0, zs].real, 1.0, atol=1e-6)
        phi = 1 / (2 * gs.params["a"])
        rolls = [i for n, i in d.items() if n.endswith(".roll")]
        np.testing.assert_allclose(H["cross_level"][0, rolls].real, phi, rtol=1e-5)
        zr = heights(gs.params)["rail"]
        m = gs.model()
        for n, i in d.items():
            if n.endswith(".y") and not n.startswith("rail"):
                body = m.bodies[n.split(".")[0]]
                expected = -phi * (body.position[2] - zr)  # uy = −φ·(height above rail)
                assert H["cross_level"][0, i].real == pytest.approx(expected, rel=1e-5), n


def test_gauge_widening_has_no_effect_on_a_symmetric_coned_wheelset_vehicle(gs):
    """Mirror-symmetric input: lateral forces and yaw moments of the two wheels cancel."""
    for lt in (0, 1):
        lin = gs.with_changes(lateral_track=lt).assemble(30.0)
        g = [j for j, (_, k) in enumerate(lin.inputs) if k == "gauge"]
        veh_rows = [i for i, n in enumerate(lin.dofs) if not n.startswith("rail")]
        if g:
            assert np.max(np.abs(lin.Bk[np.ix_(veh_rows, g)])) < 1e-6
            assert np.max(np.abs(lin.Bc[np.ix_(veh_rows, g)])) < 1e-9
        if lt == 1:  # series: gauge moves the rail nodes only
            assert len(g) == 4


def test_floor_outputs_include_rotations(gs):
    h = gs.floor_height()
    assert h == gs.params["h_floor"] == -0.85
    lin = gs.assemble(30.0, ["front", "cg", (2.0, 1.2, 0.3)])
    d = {n: i for i, n in enumerate(lin.dofs)}
    row = lin.outputs[lin.output_index("carbody.front.y")]
    assert row[d["carbody.y"]] == 1.0
    assert row[d["carbody.yaw"]] == pytest.approx(gs.params["lb"])
    assert row[d["carbody.roll"]] == pytest.approx(-h)  # uy = y − roll·z
    row = lin.outputs[lin.output_index("carbody.front.z")]
    assert row[d["carbody.pitch"]] == pytest.approx(-gs.params["lb"])
    cg = lin.outputs[lin.output_index("carbody.cg.y")]
    assert cg[d["carbody.roll"]] == 0.0
    user = [n for n in lin.output_names if n.startswith("carbody.x=+2.00m")]
    zrow = lin.outputs[lin.output_index([n for n in user if n.endswith(".z")][0])]
    assert zrow[d["carbody.roll"]] == pytest.approx(1.2)
    assert zrow[d["carbody.pitch"]] == pytest.approx(-2.0)
    with pytest.raises(InputError, match="outside the carbody"):
        gs.assemble(30.0, [11.0])


def test_series_reading_adds_rail_nodes(gs):
    lin = gs.with_changes(lateral_track=1).assemble(30.0)
    assert lin.n == 45
    assert lin.dofs[37:] == tuple(f"rail{j}_{s}.y" for j in (1, 2, 3, 4)
                                  for s in ("left", "right"))


def test_flexible_carbody_option(gs):
    flex = gs.with_changes(flexible=1)
    lin = flex.assemble(80 / 3.6)
    assert lin.n == 40
    assert lin.dofs[5:8] == ("carbody.bend_z1", "carbody.torsion1", "carbody.bend_y1")
    f = np.array([0.5, 2.0, 9.0, 10.0, 12.0])
    H = frequency_response(lin, f, "displacement", rows=np.eye(lin.n))
    it, ib, il = 6, 5, 7
    # symmetric vertical profile cannot twist the body; cross-level does
    assert np.max(np.abs(H["vertical"][:, it])) < 1e-9 * np.max(np.abs(H["vertical"][:, ib]))
    assert np.max(np.abs(H["cross_level"][:, it])) > 1e-3
    assert np.max(np.abs(H["alignment"][:, il])) > 1e-3
    assert np.max(np.abs(H["vertical"][:, il])) < 1e-9
    und = undamped_modes(without_creep(flex.model()).assemble(20.0))
    for dof, f0 in (("carbody.bend_z1", 9.0), ("carbody.torsion1", 10.0),
                    ("carbody.bend_y1", 12.0)):
        assert und.frequency[und.find(dof)] == pytest.approx(f0, rel=0.15)
    with pytest.raises(InputError, match="mode_frequencies"):
        gs.with_changes(flexible=1, mode_frequencies=[9.0, 10.0])


def test_parameter_validation(gs):
    with pytest.raises(InputError, match="lateral_track must be 0 or 1"):
        gs.with_changes(lateral_track=2)
    with pytest.raises(InputError, match="'n_primary'.*whole number"):
        gs.with_changes(n_primary=1.5)
    with pytest.raises(InputError, match="'f11'.*> 0"):
        gs.with_changes(f11=-1.0)


def test_vehicle_file_error_names_parameter_and_line(tmp_path, gs):
    src = gs.path.read_text()
    bad, n = re.subn(r"^kBFWAx = .*$", "kBFWAx = -1.0", src, count=1, flags=re.M)
    assert n == 1
    p = tmp_path / "bad.toml"
    p.write_text(bad)
    with pytest.raises(InputError, match=r"bad\.toml, line \d+.*kBFWAx"):
        load_vehicle(p)


def test_eigenvalues_continuous_in_speed(gs):
    """The eigenvalue set moves continuously: its Hausdorff distance shrinks with the step."""
    from rideq.analysis import SpeedForm

    form = SpeedForm.from_builder(gs.assemble)

    def eig(v):
        return np.linalg.eigvals(form.state_matrix(v))

    def hausdorff(a, b):
        d = np.abs(a[:, None] - b[None, :])
        return max(d.min(axis=0).max(), d.min(axis=1).max())

    for v0 in (15.0, 30.0, 45.0):
        e0 = eig(v0)
        d1, d2 = hausdorff(e0, eig(v0 + 0.1)), hausdorff(e0, eig(v0 + 0.01))
        assert d2 < 0.5 * d1 + 1e-9
        assert d1 < 0.05 * np.max(np.abs(e0))


def test_time_domain_reproduces_psd_at_a_stable_speed(gs):
    """rideq.simulate vs the frequency domain at 80 km/h on German low, vertical and lateral:
    r.m.s. within 3 %, median Welch/PSD ratio within 0.9-1.1 over 0.5-20 Hz (issue 2)."""
    from rideq.excitation import input_psd
    from rideq.response import response_psd
    from rideq.simulate import simulate

    # both paths convert the ORE cross-level angle into the height difference Δh = 2b·φ
    trk = rideq.load_track("german-low")
    V = 80 / 3.6
    lin = gs.assemble(V, ["front"])
    assert lin.is_stable()
    outs = ["carbody.front.z", "carbody.front.y"]
    sim = simulate(lin, trk, duration=300.0, fs=200.0, outputs=outs, seed=20240501)
    fg = np.arange(0.01, 40.0, 0.005)
    for o in outs:
        rows = lin.outputs[[lin.output_index(o)]]

        def psd(f, rows=rows):
            H = frequency_response(lin, f, rows=rows)
            return response_psd(H, {k: input_psd(trk, k, f, V) for k in H})[:, 0]

        rms_fd = np.sqrt(np.trapezoid(psd(fg), fg))
        assert sim.rms(o) == pytest.approx(rms_fd, rel=0.03), o
        fw, pw = sim.welch(o)
        sel = (fw >= 0.5) & (fw <= 20.0)
        assert 0.9 < np.median(pw[sel] / psd(fw[sel])) < 1.1, o


@pytest.mark.parametrize("name", ["icf_gs", "rajdhani"])
@pytest.mark.parametrize("lateral_track", [0, 1])
def test_rigid_rotation_and_shift_of_track_and_coach_give_no_force(name, lateral_track):
    """Issue 19: the rail geometry is not motion.  Track + coach turned by 1 mrad (or
    shifted by 1 mm) together leave a zero generalised force, to round-off, for both
    lateral-track readings and every creep option (gravitational stiffness, roll spin,
    f12/f22, flexible carbody).  The old creepage ḋ/V − ψ left −2f11θ = −15 170 N on
    every wheelset's lateral DOF."""
    base = load_vehicle(name).with_changes(lateral_track=lateral_track)
    for changes in ({}, {"gravity_stiffness": 0}, {"roll_spin": 1}, {"f12": 0.0, "f22": 0.0},
                    {"flexible": 1, "mode_frequencies": [9.0, 10.0, 12.0], "mode_damping": [0.02]}):
        veh = base.with_changes(**changes) if changes else base
        model = veh.model()
        for kmh in (50.0, 110.0):
            lin = veh.assemble(kmh / 3.6)
            for theta, shift in ((1e-3, 0.0), (0.0, 1e-3)):
                R, tol = rigid_motion_residual(lin, model, theta, shift)
                bad = np.abs(R) > tol
                assert not bad.any(), (changes, kmh, theta, np.array(lin.dofs)[bad], R[bad])
    # teeth: the wheelsets alone yawed by 1 mrad feel 2 f11 θ laterally
    lin = base.assemble(80 / 3.6)
    q = np.zeros(lin.n)
    q[[lin.dofs.index(f"wheelset{j}.yaw") for j in (1, 2, 3, 4)]] = 1e-3
    f = lin.K @ q
    assert f[lin.dofs.index("wheelset1.y")] == pytest.approx(-2 * base.params["f11"] * 1e-3)


@pytest.mark.parametrize("name", ["icf_gs", "rajdhani"])
@pytest.mark.parametrize("lateral_track", [0, 1])
def test_lateral_psd_against_an_independent_absolute_coordinate_model(name, lateral_track):
    """Issue 19: rideq's lateral floor PSDs (c.g., centre, front; German low; 50/80/110 km/h)
    against tests/vehicles/coach_absolute.py, written from the data file without rideq's
    assembler: r.m.s. within 1 % (they agree to round-off; before the creepage fix rideq
    was 1.11-1.26x the independent model in the literal reading)."""
    from coach_absolute import AbsoluteCoach, file_params

    from rideq.excitation import input_psd

    veh = load_vehicle(name).with_changes(lateral_track=lateral_track)
    indep = AbsoluteCoach(file_params(veh.path), lateral_track)
    trk = rideq.load_track("german-low")
    f = np.arange(0.2, 25.0 + 1e-9, 0.02)
    h, lb = veh.params["h_floor"], veh.params["lb"]
    points = {"cg": (0.0, 0.0), "centre": (0.0, h), "front": (lb, h)}
    kmh = [50.0, 80.0, 110.0]
    ds = rideq.sweep(veh, trk, speed_kmh=kmh, frequency=f, locations=list(points))
    for k, v in enumerate(kmh):
        V = v / 3.6
        ref = indep.lateral_psd(lambda kind, ff, V=V: input_psd(trk, kind, ff, V), f, V, points)
        for loc, g in ref.items():
            rms_ref = np.sqrt(np.trapezoid(g, f))
            rms = float(ds.rms.isel(speed=k).sel(location=loc, direction="y"))
            assert rms == pytest.approx(rms_ref, rel=0.01), (v, loc)
