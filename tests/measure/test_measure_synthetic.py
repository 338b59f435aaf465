"""Synthetic measurements (rideq.measure.synthetic) against the frequency-domain engine."""

import numpy as np
import pytest
from scipy import signal

import rideq
from rideq.excitation import input_psd
from rideq.measure.io import read_time_series
from rideq.measure.synthetic import synthetic_measurement
from rideq.response import frequency_response, response_psd
from rideq.simulate import band_rms

F1, F2 = 0.5, 20.0  # band compared [Hz]


@pytest.mark.parametrize("direction", ["y", "z"])
def test_coach_synthetic_record_rms_equals_the_frequency_domain(direction, tmp_path):
    """Issue 19: a lateral synthetic record of the coach (icf_gs, German low, 80 km/h, floor
    over the leading pivot) was 0.79x the frequency-domain r.m.s.: synthetic.py rebuilt the
    profile assembly and dropped the cross-level angle -> rail-height conversion 2b.

    Tolerance from the estimator's statistics: the band mean square of a record of length T
    is Σ_k P_k over its DFT lines, each P_k of a Gaussian process with mean G_k/T and
    standard deviation G_k/T, so its relative standard deviation is s = √(Σ G_k²)/Σ G_k and
    the r.m.s.'s is s/2; allowed: 4 standard deviations, plus the anti-alias filter's
    largest gain error in the band (computed below), the hold error being < 1e-6 here.
    """
    veh, trk = rideq.load_vehicle("icf_gs"), rideq.load_track("german-low")
    kmh, x, fs, T, q = 80.0, veh.params["lb"], 200.0, 300.0, 4
    rec = synthetic_measurement(veh, trk, kmh, x, duration=T, fs=fs, oversample=q,
                                noise_rms=0.0, seed=3, direction=direction)
    V = kmh / 3.6
    lin = veh.assemble(V, {"sensor": (x, 0.0, veh.floor_height())})
    rows = lin.outputs[[lin.output_index(f"carbody.sensor.{direction}")]]
    n = rec.values.size
    f = np.fft.rfftfreq(n, 1 / fs)
    f = f[(f >= F1) & (f <= F2)]  # the record's DFT lines in the band

    H = frequency_response(lin, f, rows=rows)
    G = response_psd(H, {k: input_psd(trk, k, f, V) for k in H})[:, 0]
    rms_fd = np.sqrt(np.sum(G) / T)  # Σ G_k Δf, Δf = 1/T
    s = np.sqrt(np.sum(G**2)) / np.sum(G)
    # scipy.signal.decimate's FIR (order 20q, Hamming, cutoff at the new Nyquist)
    _, h = signal.freqz(signal.firwin(20 * q + 1, 1.0 / q, window="hamming"), worN=f,
                        fs=fs * q)
    fir = np.max(np.abs(np.abs(h) - 1))
    tol = 4 * s / 2 + fir
    assert tol < 0.2  # sharp enough to see the old lateral 0.79
    ratio = band_rms(rec.values, fs, F1, F2) / rms_fd
    assert ratio == pytest.approx(1.0, abs=tol), (ratio, tol)
    # the record goes through the one measurement writer and reads back
    ts = read_time_series(rec.write(tmp_path / "rec.csv"))
    assert ts.meta.vehicle == "icf_gs" and ts.meta.track == "german-low"
    assert ts.meta.direction == direction and ts.meta.speed_kmh == kmh
    np.testing.assert_allclose(ts.channels[direction], rec.values, rtol=1e-5, atol=1e-12)
    assert "effect" not in (tmp_path / "rec.toml").read_text()
