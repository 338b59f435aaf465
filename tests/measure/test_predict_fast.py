"""The prediction inside a fit (``predict(coupling=…)``: receptance coupling, or the
engine's responses without its a-posteriori accuracy check where coupling does not
apply) against the checked engine, for effects of both kinds on both families."""

import numpy as np
import pytest

import rideq
from rideq.effects import apply_effect
from rideq.measure.measurement import load_measurement
from rideq.measure.residual import predict
from rideq.measure.synthetic import synthetic_measurement
from rideq.response import FORWARD_ERROR_LIMIT

CASES = [  # (vehicle, effect, params): rank ≤ 3 (coupled) and above (engine, unchecked)
    (
        "shinkansen100",
        "suspended_mass",
        dict(position_m=1.0, mass_kg=2500.0, frequency_hz=7.0, damping_ratio=0.1),
    ),
    ("shinkansen100", "suspension_damping", dict(scale=2.0, element="primary_vertical")),
    ("icf_gs", "damper_series_stiffness", dict(stiffness_n_m=2e6, element="secondary_vertical")),
    ("icf_gs", "passengers", dict(total_mass_kg=4000.0, frequency_hz=5.0, damping_ratio=0.4)),
]


@pytest.mark.parametrize("vname, name, params", CASES)
def test_fit_prediction_equals_the_checked_engine(tmp_path, vname, name, params):
    veh, trk = rideq.load_vehicle(vname), rideq.load_track("german-low")
    rec = synthetic_measurement(veh, trk, 120.0, 3.0, duration=40.0, seed=2)
    rec.write(tmp_path / "r.csv")
    m = load_measurement(tmp_path / "r.csv").spectrum
    lines = m.estimate.frequency[(m.estimate.frequency > 1.5) & (m.estimate.frequency < 20)]
    ctx = {"position_m": 3.0, "lateral_offset_m": 0.0}
    v2, t2, out = apply_effect(veh, trk, name, params, ctx)
    checked = predict(v2, t2, m, lines, output=out)
    fast = predict(v2, t2, m, lines, output=out, coupling={"vehicle": veh})
    # both solve the same system; the checked one's responses are certified to a relative
    # error of FORWARD_ERROR_LIMIT, so the PSDs (squares) agree to twice that at least
    np.testing.assert_allclose(fast, checked, rtol=2 * FORWARD_ERROR_LIMIT, atol=0)
    base = predict(veh, trk, m, lines)
    assert np.max(np.abs(fast / base - 1)) > 1e-3  # the effect shows


def test_a_kept_coupling_follows_the_track_it_is_given(tmp_path):
    """The coupling dict keeps the input PSDs of the track it last saw: the same dict
    with another track (four times the level) gives that track's prediction."""
    veh, trk = rideq.load_vehicle("shinkansen100"), rideq.load_track("german-low")
    rec = synthetic_measurement(veh, trk, 120.0, 3.0, duration=40.0, seed=2)
    rec.write(tmp_path / "r.csv")
    m = load_measurement(tmp_path / "r.csv").spectrum
    lines = m.estimate.frequency[(m.estimate.frequency > 1.5) & (m.estimate.frequency < 20)]
    params = dict(position_m=1.0, mass_kg=2500.0, frequency_hz=7.0, damping_ratio=0.1)
    v2 = apply_effect(veh, trk, "suspended_mass", params, {"position_m": 3.0})[0]
    loud = trk.scaled(4.0)
    kept = {"vehicle": veh}
    first = predict(v2, trk, m, lines, coupling=kept)
    assert "psds" in kept  # the coupled path was taken and kept its inputs
    again = predict(v2, loud, m, lines, coupling=kept)
    np.testing.assert_allclose(
        again, predict(v2, loud, m, lines, coupling={"vehicle": veh}), rtol=1e-12
    )
    np.testing.assert_allclose(again, 4.0 * first, rtol=1e-9)
