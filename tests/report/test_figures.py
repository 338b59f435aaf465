"""Figures of a sweep: what each draws, and saving as PNG / SVG."""

import numpy as np
import pytest

import rideq
from rideq.analysis.critical import critical_velocity_table
from rideq.errors import InputError
from rideq.report import figures as F


def test_worst_case_and_default_speeds(default_sweep):
    w = F.worst_case(default_sweep)
    n = default_sweep.n_mv.values
    assert w["value"] == pytest.approx(np.nanmax(n))
    assert (w["speed_kmh"], w["location"]) == (300.0, "centre")
    # the worst speed is the highest: the middle speed takes its place (three distinct curves)
    assert F.default_psd_speeds(default_sweep) == [100.0, 200.0, 300.0]


def test_psd_map_lines_are_the_filter_zeros_and_critical_velocities(default_sweep):
    veh = rideq.load_vehicle("shinkansen100")
    table = critical_velocity_table(veh, speed_range_kmh=(100, 300), hunting=False)
    fig = F.psd_map(default_sweep, "front", "z", vehicle=veh, table=table, fmax=30.0)
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}
    wb = lines["wheelbase filter zeros"]
    x, y = wb.get_data()
    assert y[1] / (x[1] / 3.6) == pytest.approx(0.5 / 2.5)  # f = (n + 1/2) V / w, n = 0
    sym = lines["bogie-base zeros, symmetric (first 5)"]
    x, y = sym.get_data()
    assert y[1] / (x[1] / 3.6) == pytest.approx(0.5 / 17.5)
    assert "bogie-base zeros, antisymmetric (first 5)" in lines  # off the centre only
    circles = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    got = sorted(
        (round(float(c.get_xdata()[0]), 3), round(float(c.get_ydata()[0]), 3)) for c in circles
    )
    mx = table[table.condition == "bogie_base_maximum"]
    want = sorted(
        (round(v, 3), round(f, 3)) for v, f in zip(mx.speed_kmh, mx.frequency_hz, strict=True)
    )
    assert got == want and len(got) == 5  # 212.1 pitch, 132.3 bounce, 214.1/160.6/128.5 bend1
    centre = F.psd_map(default_sweep, "centre", vehicle=veh, table=table)
    labels = [ln.get_label() for ln in centre.axes[0].get_lines()]
    assert not any("antisymmetric" in lab for lab in labels)


def test_psd_at_speeds_panels_and_lines(default_sweep):
    fig = F.psd_at_speeds(default_sweep, [150.0, 250.0], locations=["front", "centre"])
    axes = fig.axes
    assert len(axes) == 2
    for ax in axes:
        labels = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
        assert labels == ["150 km/h", "250 km/h"]
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        assert ax.get_legend() is None  # one legend for the whole figure
    assert len(fig.legends) == 1
    line = [ln for ln in axes[1].get_lines() if ln.get_label() == "250 km/h"][0]
    x, y = line.get_data()
    ref = default_sweep.psd.sel(location="centre", direction="z").isel(speed=15)
    keep = np.isin(default_sweep.frequency.values, x)
    assert keep.sum() == x.size > 1000
    want = ref.values[keep]
    # the PSD as computed; no input (PSD 0, outside the track band) is not drawn at all
    np.testing.assert_allclose(y, np.where(want > 0, want, np.nan))
    assert np.isfinite(y).sum() > 1000
    with pytest.raises(InputError, match="not in the sweep"):
        F.psd_at_speeds(default_sweep, [155.0])


def test_comfort_vs_speed_has_three_indices_and_scale_bands(default_sweep):
    fig = F.comfort_vs_speed(default_sweep)
    axes = [a for a in fig.axes if a.get_ylabel()]
    assert [a.get_ylabel().split(" ")[0] for a in axes] == ["N_MV", "Sperling", "weighted"]
    texts = {t.get_text() for t in axes[0].texts}
    assert {"comfortable", "medium"} <= texts  # EN 12299 bands reached by the default sweep
    np.testing.assert_allclose(
        axes[0].get_lines()[1].get_ydata(), default_sweep.n_mv.sel(location="centre").values
    )
    assert any("noticeable" in t.get_text() for t in axes[1].texts)


def test_third_octave_against_boundaries(default_sweep):
    df = F.third_octave_table(default_sweep)
    assert df.attrs["speed_kmh"] == 300.0 and df.attrs["confidence"] == "U"
    assert df.centre_hz.min() == 1.0 and df.centre_hz.max() == 80.0
    limit = rideq.comfort.exposure_boundary(
        df.centre_hz.values, "vertical", "reduced comfort", "8 h"
    )
    np.testing.assert_allclose(df["limit_8 h"], limit)
    np.testing.assert_allclose(df["ratio_8 h"], df.rms_m_s2 / limit)
    fig = F.third_octave_at_speed(default_sweep)
    ax = fig.axes[0]
    assert any("8 h" in ln.get_label() for ln in ax.get_lines())


def test_save_png_and_svg(default_sweep, tmp_path):
    fig = F.comfort_vs_speed(default_sweep)
    png = F.save_figure(fig, tmp_path / "c.png")
    svg = F.save_figure(fig, tmp_path / "c.svg")
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "<svg" in svg.read_text()
    with pytest.raises(InputError, match="figure format"):
        F.save_figure(fig, tmp_path / "c.jpg")


def test_unstable_speeds_are_left_out():
    veh = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)
    with pytest.warns(RuntimeWarning):
        ds = rideq.sweep(
            veh,
            "german-low",
            speed_kmh=[80.0, 100.0, 140.0],
            frequency=np.arange(0.1, 20.0, 0.1),
            locations=["front"],
        )
    assert F.worst_case(ds)["speed_kmh"] in (80.0, 100.0)
    fig = F.psd_at_speeds(ds, [80.0, 140.0])
    assert "unstable, not shown: 140 km/h" in fig.texts[0].get_text()
    assert all(
        len([ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]) == 1
        for ax in fig.axes
    )


def test_psd_figures_use_the_response_band_and_mark_modes_and_filters(default_sweep):
    lo, hi = F.response_band(default_sweep)
    assert 0.1 <= lo < 1.0 and hi <= float(default_sweep.frequency[-1])
    fig = F.psd_at_speeds(default_sweep, [300.0], locations=["centre"])
    ax = fig.axes[0]
    assert ax.get_xlim() == pytest.approx((lo, hi))
    modes = [ln for ln in ax.get_lines() if ln.get_label() == "_mode"]
    # shinkansen100: pitch 1.68, bounce 2.10, first bending 10.2 Hz
    got = sorted(round(float(ln.get_xdata()[0]), 1) for ln in modes)
    assert got == [1.7, 2.1, 10.2]
    tri = [ln for ln in ax.get_lines() if ln.get_label() == "_wheelbase"][0]
    # wheelbase zeros f = (n + 1/2) V / (2 l_w), l_w = 1.25 m, V = 300 km/h
    v = 300 / 3.6
    want = (np.arange(50) + 0.5) * v / 2.5
    np.testing.assert_allclose(tri.get_xdata(), want[(want >= lo) & (want <= hi)])


def test_psd_map_has_a_log_frequency_axis_and_separated_labels(default_sweep):
    fig = F.psd_map(default_sweep, "centre")
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and ax.get_ylim()[0] < 1.0
    ys = sorted(t.xy[1] for t in ax.texts if "Hz" in t.get_text())
    assert len(ys) >= 2
    # pitch 1.68 and bounce 2.10 Hz labels pushed apart by at least 12 % on the log axis
    assert all(b / a >= 1.119 for a, b in zip(ys[:-1], ys[1:], strict=True))
    assert any(c.get_rasterized() for c in ax.collections)


def test_psd_with_iso2631_levels_are_boundary_squared_over_bandwidth(default_sweep):
    fig = F.psd_with_iso2631(default_sweep, exposures=("8 h",))
    ax = fig.axes[0]
    line = [ln for ln in ax.get_lines() if "8 h" in ln.get_label()][0]
    x, y = line.get_data()
    lim = rideq.comfort.exposure_boundary([4.0], "vertical", "reduced comfort", "8 h")[0]
    fc = 10 ** (6 / 10)  # exact base-10 centre of the nominal 4 Hz band, edges fc 10^(±1/20)
    k = 2 * int(np.argmin(np.abs(x[::2] - fc * 10**-0.05)))  # lower band edges: even points
    assert x[k] == pytest.approx(fc * 10**-0.05) and x[k + 1] == pytest.approx(fc * 10**0.05)
    assert y[k] == pytest.approx(lim**2 / (fc * (10**0.05 - 10**-0.05)), rel=1e-9)
    assert len(fig.legends) == 1


def test_transmissibility_tends_to_rigid_body_at_low_frequency():
    fig = F.transmissibility("shinkansen100", 200.0, frequency=np.array([0.02, 0.03, 5.0]))
    line = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "vertical → centre vertical"]
    y = line[0].get_ydata()
    # a unit vertical irregularity far longer than the car lifts it whole: |H| -> (2 pi f)^2
    np.testing.assert_allclose(y[:2], (2 * np.pi * np.array([0.02, 0.03])) ** 2, rtol=0.02)


@pytest.mark.parametrize("name", ["icf_gs", "shinkansen100"])
def test_transmissibility_draws_every_non_zero_path_and_only_those(name):
    """Counted against the engine's FRFs: the roll-coupled cross-level -> lateral path of
    the coach (720 (m/s²)/m at the centre) was missing and two legend entries were zero."""
    from rideq.response import frequency_response

    veh = rideq.load_vehicle(name)
    f = np.geomspace(0.1, 80.0, 300)
    resp = frequency_response(veh.assemble(100 / 3.6), f)
    lin = veh.assemble(100 / 3.6)
    cols = [j for j, n in enumerate(lin.output_names) if n.split(".")[-2:-1] == ["centre"]]
    expected = sum(np.abs(h[:, j]).max() > 0 for h in resp.values() for j in cols)
    fig = F.transmissibility(veh, 100.0, frequency=f)
    drawn = [ln for ln in fig.axes[0].get_lines() if not ln.get_label().startswith("_")]
    assert len(drawn) == expected
    assert all(np.max(ln.get_ydata()) > 0 for ln in drawn)
    assert fig.axes[0].get_xlim()[1] >= 80.0
    if name == "icf_gs":
        assert any(ln.get_label() == "cross_level → centre lateral" for ln in drawn)


def test_displacement_transmissibility_is_one_for_long_waves():
    f = np.array([0.02, 0.03, 5.0])
    fig = F.transmissibility("shinkansen100", 200.0, frequency=f, quantity="displacement")
    (ln,) = [x for x in fig.axes[0].get_lines() if x.get_label() == "vertical → centre vertical"]
    np.testing.assert_allclose(ln.get_ydata()[:2], 1.0, rtol=0.02)


def test_psd_against_iso_boundaries_spans_at_most_eight_decades(default_sweep):
    fig = F.psd_with_iso2631(default_sweep)
    for ax in fig.axes:
        lo, hi = ax.get_ylim()
        assert hi / lo <= 10**8.5


def test_comfort_figure_has_one_n_mv_line_per_location(default_sweep):
    fig = F.comfort_vs_speed(default_sweep)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [str(x) for x in default_sweep.location.values]
    assert not any(", " in lab for lab in labels)  # N_MV is not per direction


def test_every_figure_has_one_legend(default_sweep):
    figs = [
        F.psd_map(default_sweep, "centre"),
        F.psd_at_speeds(default_sweep),
        F.psd_with_iso2631(default_sweep),
        F.comfort_vs_speed(default_sweep),
        F.third_octave_at_speed(default_sweep),
    ]
    for k, fig in enumerate(figs):
        n = len(fig.legends) + sum(ax.get_legend() is not None for ax in fig.axes)
        # the comfort figure: N_MV's own (locations) and the per-axis panels' one
        assert n == (2 if k == 3 else 1), fig


# ------------------------------------------------------------- what the user sees (issue 25)
REPORT_PAGE_PX, REPORT_DPI = 1100, 110  # rideq.report.html: body max-width, embedding dpi


def _relative_luminance(color):
    """WCAG 2.1 relative luminance of an sRGB colour."""
    from matplotlib.colors import to_rgb

    c = np.array(to_rgb(color))
    c = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return float(c @ [0.2126, 0.7152, 0.0722])


def _contrast_on_white(color):
    """WCAG contrast ratio of a colour against white (4.5 is the minimum for body text)."""
    return 1.05 / (_relative_luminance(color) + 0.05)


def _texts_shown(fig):
    """Every visible, non-empty text of a drawn figure (tick labels, legends, titles...)."""
    from matplotlib.text import Text

    fig.canvas.draw()
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


@pytest.fixture(scope="module")
def two_direction_sweep():
    """ICF GS on the Indian spectrum: vertical and lateral, four locations, 60-140 km/h."""
    return rideq.sweep(
        "icf_gs", "indian", speed_kmh=[60.0, 100.0, 140.0], frequency=np.arange(0.1, 30.0, 0.05)
    )


def test_psd_panels_are_readable_at_100_percent(two_direction_sweep):
    ds = two_direction_sweep
    fig = F.psd_at_speeds(ds)
    locs, dirs = list(ds.location.values), list(ds.direction.values)
    assert len(locs) == 4 and dirs == ["z", "y"]
    # shown unscaled on the report page: at most 1100 px wide at the embedding dpi
    assert fig.get_figwidth() * REPORT_DPI <= REPORT_PAGE_PX
    texts = _texts_shown(fig)
    assert len(texts) > 40
    small = [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < 8.0]
    assert small == []
    axes = np.array(fig.axes).reshape(len(dirs), len(locs))
    speeds = F.default_psd_speeds(ds)
    lo, hi = F.response_band(ds)
    f = ds.frequency.values
    band = (f >= lo) & (f <= hi)
    for a, d in enumerate(dirs):
        limits = {ax.get_ylim() for ax in axes[a]}
        assert len(limits) == 1  # one PSD scale per direction (row)
        (y0, y1) = limits.pop()
        assert np.log10(y1 / y0) <= 8.0
        # the row's largest PSD value (read from the sweep) is inside the scale
        top = float(ds.psd.sel(direction=d, speed_kmh=speeds).values[..., band].max())
        assert top < y1 <= 10 * top
    # no line drawn down to the axis where there is no input: every drawn value is > 0
    for ax in fig.axes:
        for ln in ax.get_lines():
            if ln.get_label().endswith("km/h"):
                y = np.asarray(ln.get_ydata(), dtype=float)
                assert np.all(y[np.isfinite(y)] > 0)
            if ln.get_label() == "_wheelbase":  # marks on the top frame, not data points
                assert not ln.get_clip_on() and set(ln.get_ydata()) == {1.0}
    modes = [t for t in texts if t.get_rotation() == 90 and t.get_text().strip()]
    assert {t.get_text().strip() for t in modes} >= {"bounce", "lateral"}
    assert all(_contrast_on_white(t.get_color()) >= 4.5 for t in modes)


def test_psd_map_labels_are_readable_and_caption_names_what_is_drawn(two_direction_sweep):
    from matplotlib.colors import to_rgb

    from rideq.report.sweep import psd_map_caption

    ds = two_direction_sweep
    veh = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)  # hunts at ~121.5 km/h
    for d, vehicle in (("z", None), ("y", None), ("y", veh)):
        fig = F.psd_map(ds, None, d, vehicle=vehicle)
        if vehicle is not None:
            table = critical_velocity_table(vehicle, speed_range_kmh=(60, 140), hunting=True)
            fig = F.psd_map(ds, None, d, vehicle=vehicle, table=table)
        ax = fig.axes[0]
        texts = _texts_shown(fig)
        assert [t.get_text() for t in texts if t.get_fontsize() < 8.0] == []
        for t in ax.texts:  # mode and order labels: dark text on a white box
            assert _contrast_on_white(t.get_color()) >= 4.5
            assert to_rgb(t.get_bbox_patch().get_facecolor()) == (1.0, 1.0, 1.0)
        caption = psd_map_caption(fig, d)
        lines = ax.get_lines()
        circles = [ln for ln in lines if ln.get_marker() == "o"]
        red = [ln for ln in lines if to_rgb(ln.get_color()) == (1.0, 0.0, 0.0)]
        anti = [ln for ln in lines if "antisymmetric" in ln.get_label()]
        assert ("orange circles" in caption) == bool(circles)
        assert ("no carbody mode" in caption) == (not circles)
        assert ("hunting speed" in caption) == bool(red)
        assert ("antisymmetric" in caption) == bool(anti)
        assert ("wheelbase-filter zeros" in caption) and caption.startswith(
            {"z": "Vertical", "y": "Lateral"}[d]
        )
        if vehicle is not None:
            assert red and 115 < red[0].get_xdata()[0] < 130
    # no vehicle to draw marks from: the caption promises none
    bare = ds.copy()
    bare.attrs.update(vehicle_definition="", vehicle="not-a-shipped-vehicle")
    fig = F.psd_map(bare, None, "z")
    assert fig.axes[0].get_legend() is None
    caption = psd_map_caption(fig, "z")
    assert "no filter or mode marks" in caption
    assert not any(w in caption for w in ("white dashed", "orange", "hunting"))


def test_many_decade_psd_axes_tick_at_the_decades_only(default_sweep):
    """Six to eight decades of PSD on a small panel: no minor ticks or minor grid (a grey
    wash of 8 lines per decade); the frequency axes keep theirs (reading 2 or 5 Hz)."""
    from matplotlib.ticker import NullLocator

    for fig in (F.psd_at_speeds(default_sweep), F.psd_with_iso2631(default_sweep)):
        for ax in fig.axes:
            lo, hi = ax.get_ylim()
            assert np.log10(hi / lo) > F.MINOR_TICK_DECADES
            assert isinstance(ax.yaxis.get_minor_locator(), NullLocator)
            assert not isinstance(ax.xaxis.get_minor_locator(), NullLocator)
            assert len(ax.yaxis.get_majorticklocs()) >= 3
