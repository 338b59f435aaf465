"""Issue 20 §4: consumers read a vehicle's layout from its declared Geometry, never the
family's parameter names.  A family that names its half-distances differently (the
vertical beam with ``lb``, ``lw``, ``L`` renamed) runs every command, and gives the same
numbers as the original family (an invariance: a name is not physics)."""

import dataclasses

import numpy as np
import pytest

import rideq
from rideq.cli import main
from rideq.vehicles import families as fam
from rideq.vehicles import vertical_beam as vb

RENAME = {"lb": "half_pivot_distance", "lw": "half_wheel_spacing", "L": "body_length"}
BACK = {v: k for k, v in RENAME.items()}


def _orig(p: dict) -> dict:
    return {BACK.get(k, k): v for k, v in p.items()}


@pytest.fixture(scope="module")
def renamed_file(tmp_path_factory):
    family = dataclasses.replace(
        vb.VERTICAL_BEAM,
        name="renamed_beam",
        params={RENAME.get(k, k): p for k, p in vb.VERTICAL_BEAM.params.items()},
        build=lambda p: vb.build(_orig(p)),
        locations=lambda p: vb.locations(_orig(p)),
        check=lambda p: vb._check(_orig(p)),
        geometry=lambda p: vb.geometry(_orig(p)),
    )
    fam.register_family(family)
    text = rideq.load_vehicle("shinkansen100").path.read_text()
    text = text.replace('family = "vertical_beam"', 'family = "renamed_beam"')
    text = text.replace('name = "shinkansen100"', 'name = "renamed100"')
    for old, new in RENAME.items():
        assert f"\n{old} = " in text, old
        text = text.replace(f"\n{old} = ", f"\n{new} = ")
    path = tmp_path_factory.mktemp("veh") / "renamed100.toml"
    path.write_text(text)
    yield path
    fam.FAMILIES.pop("renamed_beam", None)


def test_renamed_family_has_no_lb(renamed_file):
    veh = rideq.load_vehicle(renamed_file)
    assert "lb" not in veh.params and "half_pivot_distance" in veh.params
    g, ref = veh.geometry(), rideq.load_vehicle("shinkansen100").geometry()
    assert g.bogie_distance == pytest.approx(2 * 8.75) and g.wheelbase == pytest.approx(2 * 1.25)
    assert g == ref


def test_critical_velocity_table_of_renamed_family_equals_the_original(renamed_file):
    from rideq.analysis.critical import critical_velocity_table

    a = critical_velocity_table(rideq.load_vehicle(renamed_file), orders=2)
    b = critical_velocity_table("shinkansen100", orders=2)
    np.testing.assert_allclose(a.speed_kmh, b.speed_kmh, rtol=1e-12)
    assert a.attrs["bogie_distance_m"] == pytest.approx(17.5)
    assert a.attrs["wheelbase_m"] == pytest.approx(2.5)


def test_every_command_runs_on_the_renamed_family(renamed_file, tmp_path, capsys):
    nc, html, html2 = tmp_path / "s.nc", tmp_path / "s.html", tmp_path / "r.html"
    args = ["--vehicle", str(renamed_file), "--speeds", "200,300", "--fmax", "20", "--df", "0.1"]
    assert main(["sweep", *args, "--out", str(nc), "--report", str(html)]) == 0
    assert main(["critical-speeds", "--vehicle", str(renamed_file)]) == 0
    assert main(["report", str(nc), "--out", str(html2)]) == 0
    out = capsys.readouterr().out
    assert "p = 17.500 m, w = 2.500 m" in out
    assert "renamed100" in html.read_text() and "renamed100" in html2.read_text()
    # the report's PSD map draws the filter fans (they need the bogie distance and
    # wheelbase): f = (n + 1/2) V / w and f = (n + 1/2) V / p with w = 2.5 m, p = 17.5 m
    from rideq.report import figures as F

    veh = rideq.load_vehicle(renamed_file)
    sw = rideq.sweep(veh, "german-low", [200.0, 300.0], np.arange(0.1, 20.0001, 0.1))
    ax = F.psd_map(sw, "front", "z", vehicle=veh).axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}
    x, y = lines["wheelbase filter zeros"].get_data()
    assert y[1] / (x[1] / 3.6) == pytest.approx(0.5 / 2.5)
    x, y = lines["bogie-base zeros, symmetric (first 5)"].get_data()
    assert y[1] / (x[1] / 3.6) == pytest.approx(0.5 / 17.5)
    # the same numbers as the original family
    ds = rideq.sweep(rideq.load_vehicle(renamed_file), "german-low", [200.0, 300.0],
                     np.arange(0.1, 20.0001, 0.1))  # fmt: skip
    ref = rideq.sweep("shinkansen100", "german-low", [200.0, 300.0], np.arange(0.1, 20.0001, 0.1))
    np.testing.assert_allclose(ds.rms.values, ref.rms.values, rtol=1e-12)
