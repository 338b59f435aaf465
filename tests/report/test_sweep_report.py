"""The speed-sweep HTML report of the default sweep: sections, figures, no network, tables."""

import base64
import io
import re

import numpy as np
import pytest

import rideq
from rideq.errors import InputError
from rideq.report.sweep import SECTIONS, sweep_report, sweep_warnings

FIGURES = (
    "psd_map_z", "psd_speeds", "psd_iso2631", "transmissibility", "comfort", "third_octave",
    "modes",
)


@pytest.fixture(scope="module")
def rendered(default_sweep, tmp_path_factory, html_parse):
    d = tmp_path_factory.mktemp("report")
    path = d / "sweep.html"
    text = sweep_report(default_sweep, path=path, figures_dir=d / "figs")
    return {"text": text, "path": path, "dir": d, "doc": html_parse(text)}


def test_file_is_written_and_equals_the_returned_text(rendered):
    assert rendered["path"].read_text(encoding="utf-8") == rendered["text"]
    assert rendered["text"].startswith("<!DOCTYPE html>")


def test_every_section_in_order(rendered):
    assert rendered["doc"].h2 == list(SECTIONS)


def test_every_figure_is_an_embedded_png(rendered):
    import matplotlib.image as mpimg

    doc = rendered["doc"]
    figs = {a["id"][4:] for t, a in doc.attrs if t == "figure"}
    assert figs == set(FIGURES)
    imgs = [a for t, a in doc.attrs if t == "img"]
    assert len(imgs) == len(FIGURES)
    for a in imgs:
        head, data = a["src"].split(",", 1)
        assert head == "data:image/png;base64"
        png = base64.b64decode(data)
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(io.BytesIO(png), format="png")
        assert img.shape[0] > 300 and img.shape[1] > 500


def test_needs_no_network(rendered):
    text = rendered["text"]
    assert not re.search(r"https?:", text, re.I)
    assert "<script" not in text.lower() and "<link" not in text.lower()
    for tag, a in rendered["doc"].attrs:
        for key in ("src", "href"):
            if key in a:
                assert a[key].startswith(("data:", "#")), (tag, a)
    assert "url(" not in text  # no external CSS resources


def test_tables_are_rectangular(rendered):
    tables = rendered["doc"].tables
    assert len(tables) >= 7
    for t in tables:
        assert len({len(r) for r in t}) == 1, t[:2]


def _section(text, heading):
    i = text.index(f"<h2>{heading}</h2>")
    j = text.find("<h2>", i + 1)
    return text[i : j if j > 0 else None]


def test_vehicle_and_track_summary(rendered, default_sweep):
    veh = rideq.load_vehicle("shinkansen100")
    v = _section(rendered["text"], "Vehicle")
    for name, row in veh.describe().iterrows():
        assert f"<td>{name}</td>" in v and f"<td>{row.unit}</td>" in v
    assert "seed 001 Table A.1" in v
    assert "Assumptions" in v and "1.504e9 N/m" in v  # the contact-stiffness assumption
    t = _section(rendered["text"], "Track")
    assert "german-low" in t and "<td>V2</td>" in t and "1–120 m" in t


def test_comfort_and_critical_and_eigen_tables(rendered, default_sweep):
    c = _section(rendered["text"], "Comfort indices per speed")
    assert c.count("<tr>") == default_sweep.sizes["speed"] + 1
    assert "<th>N_MV (z only) centre [-]</th>" in c
    crit = _section(rendered["text"], "Critical velocities")
    # first bending mode 10.20 Hz, symmetric: V = p f/m with p = 17.5 m
    for m in (2, 3, 4, 5):
        assert f"<td>{17.5 * 10.1964 / m * 3.6:.1f}</td>" in crit
    assert "bogie base maximum" in crit and "wheelbase zero" in crit
    assert "<th>speed [km/h]</th>" in crit and "<th>f_n [Hz]</th>" in crit
    assert "no lateral dynamics" in crit
    e = _section(rendered["text"], "Eigenvalues")
    assert "carbody bend1" in e and "300 km/h" in e


def test_worst_speed_and_iso_bands(rendered):
    s = _section(rendered["text"], "Results")
    assert "worst N_MV (z only)" in s and "300 km/h, centre" in s
    o = _section(rendered["text"], "One-third-octave r.m.s. at the worst speed")
    assert "At 300 km/h, centre" in o and "confidence U" in o
    b = _section(rendered["text"], "One-third-octave bands at the worst speed")
    assert b.count("<tr>") == 20 + 1  # bands 1-80 Hz


def test_warnings_of_the_default_sweep(rendered):
    w = _section(rendered["text"], "Warnings")
    assert "[U]" in w and "DISPUTED" in w
    assert "unstable" not in w.lower()


def test_figures_saved_as_png(rendered):
    files = sorted(p.name for p in (rendered["dir"] / "figs").iterdir())
    assert files == sorted(f"{n}.png" for n in FIGURES)


def test_warnings_unstable_and_provisional():
    """Hunting above ~122 km/h (series lateral-track reading) on the provisional Indian track."""
    veh = rideq.load_vehicle("icf_gs").with_changes(lateral_track=1)
    with pytest.warns(RuntimeWarning, match="unstable"):
        ds = rideq.sweep(
            veh, "indian", speed_kmh=[100.0, 140.0], frequency=np.arange(0.1, 20.0, 0.1)
        )
    w = sweep_warnings(ds, veh, rideq.load_track("indian"))
    text = "\n".join(w)
    assert "unstable at 140 km/h" in text and "(Re = +" in text and "hunting)" in text
    assert text.count("PROVISIONAL") == 2  # vertical and alignment
    assert "cross_level, gauge" in text  # types the Indian spectrum lacks


def test_svg_figures_and_errors(tmp_path):
    ds = rideq.sweep(
        "aalrt", "german-high", speed_kmh=[80.0, 120.0], frequency=np.arange(0.1, 30.0, 0.1)
    )
    sweep_report(ds, path=tmp_path / "a.html", figures_dir=tmp_path / "svg", figure_format="svg")
    svgs = sorted((tmp_path / "svg").glob("*.svg"))
    assert len(svgs) == len(FIGURES)
    assert svgs[0].read_text().lstrip().startswith("<?xml")
    with pytest.raises(InputError, match="figure format"):
        sweep_report(ds, figure_format="gif")
    with pytest.raises(InputError, match="not a rideq sweep"):
        sweep_report(ds.drop_vars("psd"))
    with pytest.raises(InputError, match="does not exist"):
        sweep_report(ds, path=tmp_path / "nope" / "r.html")


def test_results_first_then_figures_then_tables_then_collapsed_details(rendered):
    text, doc = rendered["text"], rendered["doc"]
    h2 = doc.h2
    assert h2[0] == "Results" and h2[-3:] == ["Vehicle", "Track", "Run"]
    pos = {h: text.index(f"<h2>{h}</h2>") for h in h2}
    first_img = text.index("<img")
    assert pos["Results"] < pos["Warnings"] < first_img  # results before any figure
    figures = [h for h in h2 if f"<h2>{h}</h2>" in text and "<img" in _section(text, h)]
    tables = ["Comfort indices per speed", "One-third-octave bands at the worst speed",
              "Critical velocities", "Eigenvalues"]
    assert max(pos[h] for h in figures) < min(pos[t] for t in tables)
    assert max(pos[t] for t in tables) < pos["Vehicle"]
    # parameters and sources are collapsed: inside <details>, after every result
    for h in ("Vehicle", "Track", "Run"):
        assert f"<details><summary><h2>{h}</h2></summary>" in text
    assert text.count("<details>") == 3


def test_every_table_has_a_full_header_row_with_units(rendered):
    tables = rendered["doc"].tables
    for t in tables:
        assert t and all(c.strip() for c in t[0]), t[0]  # no empty header cell or row
    numeric = re.compile(r"^-?\d+(\.\d+)?(e[-+]?\d+)?$")
    for t in tables:
        for k, head in enumerate(t[0]):
            col = [r[k] for r in t[1:] if k < len(r)]
            if col and all(numeric.match(c) for c in col if c) and any(col):
                # a numeric column names its unit, [-] for a ratio, or is an index
                assert "[" in head or head in ("mode", "order m", "value"), (head, col[:3])


def test_results_name_the_stability_choice_both_ways(tmp_path, html_parse):
    """ICF GS: literal lateral-track reading never hunts, the series reading does."""
    ds = rideq.sweep("icf_gs", "indian", speed_kmh=[60.0, 100.0, 140.0],
                     frequency=np.arange(0.2, 20.0, 0.2))
    text = sweep_report(ds)
    html_parse(text)
    r = _section(text, "Results")
    assert "worst N_MV (y, z only)" in r
    assert "Stability depends on a modelling choice" in r and "lateral_track" in r
    assert "literal (parallel to creep) [used]: no linear instability" in r
    m = re.search(r"series \(rail node under each wheel\): hunts at (\d+\.\d) km/h", r)
    assert m and 115.0 < float(m[1]) < 130.0  # 121.5 km/h with the shipped data
    assert "Stability depends" in _section(text, "Warnings")
    e = _section(text, "Eigenvalues")
    assert "<td>real root</td>" in e  # the overdamped roots, each with a time constant


def test_svg_psd_map_is_small(tmp_path, default_sweep):
    from rideq.report import figures as F

    path = F.save_figure(F.psd_map(default_sweep, "centre"), tmp_path / "map.svg")
    assert path.stat().st_size < 400_000  # the dense image is rasterised inside the SVG


@pytest.mark.parametrize("kind", ["csv", "toml"])
def test_report_names_the_users_track_file_never_a_temporary_folder(tmp_path, kind):
    """A user track file (bare CSV, or TOML naming a table beside it): the report, made from
    the sweep file as ``rideq report`` does, shows that file and no rideq-track-… folder."""
    import tempfile
    from html import unescape

    folder = tmp_path / "my data"
    (folder / "tables").mkdir(parents=True)
    table = "# mine\nwavenumber_rad_m,psd_m2_per_rad_m\n0.01,1e-4\n0.1,1e-6\n1,1e-8\n10,1e-10\n"
    if kind == "csv":
        user = folder / "my_track.csv"
        user.write_text(table, encoding="utf-8")
    else:
        (folder / "tables" / "v.csv").write_text(table, encoding="utf-8")
        user = folder / "my_track.toml"
        user.write_text(
            'name = "mine"\ntitle = "my track"\nmodel = "tabulated"\nsource = "own survey"\n'
            '[vertical]\nfile = "tables/v.csv"\nconfidence = "U"\nsource = "own survey"\n',
            encoding="utf-8",
        )
    ds = rideq.sweep(
        "shinkansen100", str(user), speed_kmh=[100.0, 200.0], frequency=np.linspace(0.1, 40, 200)
    )
    nc = tmp_path / "s.nc"
    ds.to_netcdf(nc)
    import xarray as xr

    with xr.open_dataset(nc) as back:
        text = unescape(sweep_report(back.load()))
    assert f"File: {user}" in text
    assert "rideq-track-" not in text
    # the only paths under the temporary folder are the test's own (the user's files)
    assert tempfile.gettempdir() not in text.replace(str(tmp_path), "")
