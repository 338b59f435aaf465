"""Issue 19: the ISO 2631-1 sweep, one-line grids, and speeds with no track input."""

import warnings

import numpy as np
import pytest

import rideq
from rideq.cli import main
from rideq.comfort import floor_weighting, weighting
from rideq.errors import InputError

F = np.arange(0.5, 40.0001, 0.25)  # [Hz]


@pytest.mark.parametrize(
    "standard, z", [("ISO 2631-1", "Wk"), ("EN 12299", "Wb"), ("ISO 2631-4", "Wb")]
)
def test_floor_weighting_per_standard(standard, z):
    assert floor_weighting("z", standard) == z
    assert floor_weighting("y", standard) == floor_weighting("x", standard) == "Wd"
    with pytest.raises(InputError, match="direction"):
        floor_weighting("q", standard)


def test_iso_2631_1_sweep_weights_z_with_wk_and_y_with_wd():
    """The ISO 2631-1 sweep used to raise "no weighting 'Wb'"; its weighted r.m.s. is
    √(Σ |W(f)|² G(f) Δf) with W the comfort module's Wk (z) and Wd (y) values,
    integrated here independently by the trapezoidal rule over the sweep's own PSD."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ds = rideq.sweep("icf_gs", "german-low", [80.0], F, standard="ISO 2631-1")
    assert ds.weighted_rms.attrs["weighting"] == "z:Wk,y:Wd"
    for d, name in (("z", "Wk"), ("y", "Wd")):
        w2 = np.abs(weighting(F, name, standard="ISO 2631-1")) ** 2
        psd = ds.psd.sel(direction=d).values[0]  # (location, frequency)
        expected = np.sqrt(np.trapezoid(w2 * psd, F, axis=-1))
        got = ds.weighted_rms.sel(direction=d).values[0]
        # the comfort module's rule on a uniform grid is the trapezoid (to round-off)
        np.testing.assert_allclose(got, expected, rtol=1e-9)
    # and Wk differs from EN's Wb: the z values move, the Wd y values do not
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        en = rideq.sweep("icf_gs", "german-low", [80.0], F)
    assert not np.allclose(en.weighted_rms.sel(direction="z"), ds.weighted_rms.sel(direction="z"))
    np.testing.assert_allclose(
        en.weighted_rms.sel(direction="y"), ds.weighted_rms.sel(direction="y"), rtol=1e-12
    )


@pytest.mark.parametrize("comfort", [False, True])
def test_one_line_grid_is_refused_the_same_way(comfort):
    """One line has no width: its r.m.s. would be 0 whatever the PSD (the car's PSD at
    5 Hz is > 0).  Refused with the same words with and without comfort, and by the
    comfort functions themselves."""
    with pytest.raises(InputError) as sweep_err:
        rideq.sweep("aalrt", "german-low", [100.0], [5.0], comfort=comfort)
    with pytest.raises(InputError) as comfort_err:
        rideq.comfort.weighted_rms([5.0], [0.0116], "Wb")
    assert "need at least 2 frequencies (got 1)" in str(sweep_err.value)
    assert "need at least 2 frequencies (got 1)" in str(comfort_err.value)


def test_one_line_default_grid_is_refused_on_the_command_line(capsys):
    assert main(["sweep", "--fmax", "1", "--df", "1", "--out", ""]) == 2
    assert "need at least 2" in capsys.readouterr().err


def _track_band_limits(trk, speed):
    """Grid frequencies V/λ of the track's declared wavelength band [λmin, λmax] [Hz]."""
    lmin, lmax = trk.wavelength_limits
    return speed / lmax, speed / lmin


def test_speeds_without_track_input_are_flagged_not_zero(capsys):
    """At 0.001 km/h the declared band 1–120 m of german-low maps to 2.3e-6–2.8e-4 Hz,
    below the grid (closed form f = V/λ): no input, so no result — flagged in the
    Dataset (excited = False, NaN, attr), by a warning, on stderr and in the table."""
    trk = rideq.load_track("german-low")
    lo, hi = 0.001 / 3.6, 100.0 / 3.6
    assert _track_band_limits(trk, lo)[1] < F[0] < _track_band_limits(trk, hi)[1]
    with pytest.warns(RuntimeWarning, match=r"no track input on the frequency band at 0\.001"):
        ds = rideq.sweep("shinkansen100", trk, [0.001, 100.0], F)
    np.testing.assert_array_equal(ds.excited.values, [False, True])
    assert ds.stable.values.all()  # stability is the vehicle's, unchanged
    assert np.isnan(ds.rms.values[0]).all() and np.isnan(ds.n_mv.values[0]).all()
    assert np.isfinite(ds.rms.values[1]).all() and (ds.rms.values[1] > 0).all()
    assert ds.attrs["unexcited_speeds_kmh"] == "0.001"
    from rideq.analysis.stability import sweep_flags
    from rideq.report.sweep import sweep_warnings

    (flag,) = [fl for fl in sweep_flags(ds) if fl.kind == "unexcited"]
    assert flag.mark == "N" and flag.rows.tolist() == [True, False]
    assert any("no track input" in w.lower() for w in sweep_warnings(ds, None, None, None))
    assert main(["sweep", "--vehicle", "shinkansen100", "--speeds", "0.001,100", "--out", ""]) == 0
    out, err = capsys.readouterr()
    assert "no track input on the frequency band at 0.001 km/h" in err
    row = next(ln for ln in out.splitlines() if ln.strip().startswith("0.0 "))
    assert row.rstrip().endswith("N") and "nan" in row
