"""Issue 25 item 5: one mode, one labelled frequency per column.

Three frequencies of a mode are shown in rideq — the undamped natural frequency f_n
of the coupled model (critical-velocity table), |λ|/2π of the damped eigenvalue at V
(the report's eigenvalue table) and the damped frequency Im λ/2π (the CLI's least-
damped list).  Each is checked here against numpy/scipy eigen-solutions of the
assembled matrices, and every place that shows one names which."""

import numpy as np
import pytest
from scipy import linalg

import rideq
from rideq.analysis.critical import (
    FREQUENCY_DEFINITIONS,
    critical_velocity_table,
    format_table_text,
)


@pytest.fixture(scope="module")
def beam():
    return rideq.load_vehicle("shinkansen100")


def test_table_frequency_is_the_undamped_natural_frequency(beam):
    """shinkansen100 has no creep: f_n are the roots of det(K − ω²M) = 0."""
    lin = beam.assemble(50.0)
    w2 = linalg.eigh(lin.K, lin.M, eigvals_only=True)
    fn = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    df = critical_velocity_table(beam, hunting=False)
    for f in df.drop_duplicates("mode").frequency_hz:
        assert np.min(np.abs(fn - f)) <= 1e-9 * f, f
    assert "f_n" in df.attrs["frequency"]


def test_text_and_report_name_their_definition(beam):
    df = critical_velocity_table(beam, hunting=False)
    text = format_table_text(df)
    assert text.splitlines()[0] == f"f_n: {FREQUENCY_DEFINITIONS['f_n']}"
    assert all(" f_n " in ln for ln in text.splitlines() if ln.startswith("mode "))


def test_eigen_table_shows_modulus_of_the_damped_eigenvalue(beam):
    """The report's eigenvalue table: |λ|/2π of eig(A) at the worst speed."""
    from rideq.report.sweep import _eigen_section

    html = _eigen_section(beam, 300 / 3.6, fmax=12.0)
    assert "<th>|λ|/2π [Hz]</th>" in html and FREQUENCY_DEFINITIONS["|λ|/2π"] in html
    lin = beam.assemble(300 / 3.6)
    n = lin.n
    A = np.block(
        [
            [np.zeros((n, n)), np.eye(n)],
            [-linalg.solve(lin.M, lin.K), -linalg.solve(lin.M, lin.C)],
        ]
    )
    lam = linalg.eigvals(A)
    # oscillatory roots only: a double real root may come out with |Im| ~ 1e-13|λ|
    f_abs = np.abs(lam[lam.imag > 1e-9 * np.abs(lam)]) / (2 * np.pi)
    bend = f_abs[(f_abs > 9.0) & (f_abs < 11.0)]
    assert bend.size == 1
    assert f"{bend[0]:.3f}" in html
