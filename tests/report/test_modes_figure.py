"""The modes figure (issue 25 item 10): carbody mode shapes along the car and the
damping ratio of every mode against speed, checked against independent computations."""

import numpy as np
import pytest
from scipy import linalg

import rideq
from rideq.analysis.critical import carbody_modes
from rideq.report.figures import modes_figure


@pytest.fixture(scope="module")
def beam():
    return rideq.load_vehicle("shinkansen100")


def test_shapes_are_normalised_and_rigid_ones_are_rigid(beam):
    """Pitch is linear in x, bounce symmetric without a node, the first bending
    symmetric; every shape has max |u| = 1 at a positive excursion."""
    modes = {m.label.split()[1]: m for m in carbody_modes(beam, fmax=20.0)}
    for m in modes.values():
        u = np.asarray(m.shape)
        assert np.max(np.abs(u)) == pytest.approx(1.0) and np.max(u) == pytest.approx(1.0)
    x = np.asarray(modes["pitch"].shape_x)
    assert abs(np.corrcoef(x, modes["pitch"].shape)[0, 1]) > 0.999
    b = np.asarray(modes["bounce"].shape)  # bounce (with a little bending): one sign,
    assert np.min(b) > 0  # symmetric about the centre
    np.testing.assert_allclose(b, b[::-1], atol=1e-9)
    u = np.asarray(modes["bend1"].shape)
    np.testing.assert_allclose(u, u[::-1], atol=1e-9)  # symmetric about the centre


def test_figure_draws_every_shape_and_damping_matches_eig(beam):
    kmh = [150.0, 300.0]
    fig = modes_figure(beam, kmh, fmax=20.0)
    top, bottom = fig.axes[0], fig.axes[1]
    n_modes = len([m for m in carbody_modes(beam, fmax=20.0) if m.shape])
    assert len(top.get_lines()) - len(beam.geometry().pivots) - n_modes == n_modes  # + baselines
    curves = [ln for ln in bottom.get_lines() if list(ln.get_xdata()) == kmh]
    drawn = np.sort([ln.get_ydata()[1] for ln in curves if np.isfinite(ln.get_ydata()[1])])
    lin = beam.assemble(300 / 3.6)
    n = lin.n
    A = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-linalg.solve(lin.M, lin.K), -linalg.solve(lin.M, lin.C)],
        ]
    )
    lam = linalg.eigvals(A)
    # oscillatory ones: a double real (overdamped) root comes out of LAPACK as a pair
    # with |Im| ~ 1e-13|λ| whose sign is the kernel's rounding
    lam = lam[(lam.imag > 1e-9 * np.abs(lam)) & (np.abs(lam) / (2 * np.pi) <= 20.0)]
    want = np.sort(-lam.real / np.abs(lam))
    np.testing.assert_allclose(drawn, want, rtol=1e-8, atol=1e-10)


def test_the_sweep_report_shows_the_modes_figure(beam):
    from rideq.report.sweep import sweep_report

    ds = rideq.sweep(beam, "german-low", speed_kmh=[200.0, 300.0])
    html = sweep_report(ds)
    assert "alt='modes'" in html or 'alt="modes"' in html
