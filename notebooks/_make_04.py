"""Write notebooks/04_critical_velocities.ipynb (stored without outputs).

Run: python notebooks/_make_04.py
"""

from _nbtools import code, md, write

md(r"""
# Critical velocities and geometric filtering (seeds 003 and 002)

Diana et al. (2002, seed 003, sec. 6) explain why their flexible carbody shakes much harder at
220 km/h than at 180 km/h. A carbody mode of frequency f is driven through the two bogie
pivots, a distance p apart. A track wavelength λ reaches the rear pivot p/V after the front one.
The mode resonates with λ = V/f, and its generalised force is largest when the pivots move in
phase (for a symmetric mode). The resulting **critical velocities** are (seed 003 eq. 13)

* symmetric modes: V = p·f/m (maxima) and V = p·f/(m − ½) (zeros), m = 1, 2, …;
* antisymmetric modes: the other way round.

The zeros are those of the **bogie-base filter** of seed 002 eq. (16). Each bogie's two axles
add the **wheelbase filter** |cos(π f w/V)|, whose zeros remove the excitation whatever the
mode's shape.

The paper quotes 440, 220 and 145 km/h for its first flexural mode. This notebook

1. recomputes those three numbers from f1 = 6.4 Hz — a **consistency** check only, because the
   pivot pitch was itself derived from them;
2. builds the critical-velocity table of rideq's `diana_etr` vehicle from its own eigen-analysis
   (carbody modes classified as symmetric or antisymmetric from their shapes) and compares;
3. reproduces the 180 / 220 km/h contrast of the seed's Fig. 9 in the frequency domain;
4. follows the flexural peak over speed, with the PSD map of the sweep report, and finds the
   critical speeds **from the model's response** (the real check);
4b. replaces the beam's flexural mode by a tabulated mode with the seed's local floor
   deformation and compares the centre 5–10 Hz content with and without the converters;
5. checks the geometric filters (seed 002 eq. 16) against the response engine;
6. writes the table as CSV, Markdown and HTML.
""")

code(r"""
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from scipy.signal import argrelextrema

import rideq
from rideq.analysis.critical import (
    bogie_base_speeds,
    carbody_modes,
    critical_velocity_table,
    format_table_text,
    write_table,
)
from rideq.report.figures import psd_map
from rideq.response import filter_frequencies, frequency_response, geometric_filter

pd.set_option("display.width", 160)
pd.set_option("display.max_colwidth", 70)
veh = rideq.load_vehicle("diana_etr")
p = 2 * veh.params["lb"]  # pivot distance [m]
w = 2 * veh.params["lw"]  # wheelbase [m]
print(veh.title)
print(f"pivot distance p = {p:.2f} m, wheelbase w = {w:.2f} m (assumed, see the vehicle file)")
print(veh.sources["geometry"])
""")

md(r"""
## 1. Consistency: the published numbers from f1 = 6.4 Hz

The seed gives the pivot pitch only implicitly: p = V·m/f = 19.1 m is derived from the published
critical speeds themselves, so recomputing V = p f/m is **circular** — it tests the formula and
the rounding, not the model.  Section 4 finds the critical speeds from the response instead.
""")

code(r"""
published = np.array([440.0, 220.0, 145.0])
v = bogie_base_speeds(6.4, p, "symmetric", orders=3)["maximum"] * 3.6
pd.DataFrame({"m": [1, 2, 3], "seed 003 [km/h]": published, "p f1/m [km/h]": v.round(2),
              "rounded to 5 km/h": 5 * np.round(v / 5),
              "critical wavelength p/m [m]": (p / np.arange(1, 4)).round(3)}).set_index("m")
""")

md(r"""
p·f1/m gives 440.1, 220.0 and 146.7 km/h. The paper's 145 is 146.7 rounded to the nearest
5 km/h. Its 440 and 220 are the same values rounded the same way.

## 2. The vehicle's own carbody modes and their critical velocities

`carbody_modes` takes the undamped modes of the vehicle in which the carbody holds at least 30 %
of the kinetic energy. It classifies each one from the carbody floor displacement along the car:
the symmetric share of Σu², and the ratio of the displacement over the rear pivot to that over
the front pivot. The two suspended converters (2000 kg at +2.0 m, 2900 kg at −2.5 m) couple with
the 7.0 Hz bare-beam bending mode. The mode with the largest bending share lands at 6.43 Hz. The
converters sit off-centre, so the shapes are only nearly symmetric.
""")

code(r"""
modes = carbody_modes(veh)
pd.DataFrame([{"mode": m.name, "frequency [Hz]": m.frequency, "damping ratio": m.damping_ratio,
               "symmetry": m.symmetry, "symmetric share": m.symmetric_share,
               "rear/front pivot": m.pivot_ratio, "carbody energy share": m.carbody_share,
               "label": m.label} for m in modes]).set_index("mode").round(4)
""")

code(r"""
table = critical_velocity_table(veh, extra_modes=[("seed 003 f1", 6.4, "symmetric")],
                                speed_range_kmh=(60, 500), orders=4)
print(format_table_text(table))
""")

code(r"""
flex = table[table.label.str.contains("bend1") & (table.origin == "eigen-analysis")]
flex = flex[flex.frequency_hz == flex.frequency_hz.min()]
own = flex[flex.condition == "bogie_base_maximum"].set_index("order").speed_kmh
seed_f = table[(table["mode"] == "seed 003 f1") & (table.condition == "bogie_base_maximum")]
cmp = pd.DataFrame({"seed 003 [km/h]": published,
                    "rideq, f1 = 6.4 Hz [km/h]": seed_f.set_index("order").speed_kmh[:3].values,
                    f"rideq, own mode {flex.frequency_hz.iloc[0]:.3f} Hz [km/h]": own[:3].values},
                   index=pd.Index([1, 2, 3], name="m"))
cmp.round(1)
""")

md(r"""
With its own coupled mode at 6.43 Hz the vehicle's critical velocities are 441.8, 220.9 and
147.3 km/h. To the nearest 5 km/h these are again 440 / 220 / 145.

The table also answers the question behind the paper's Fig. 9: 180 km/h lies close to the
bogie-base **zero** m = 3 (176.7 km/h) of the flexural mode. That is the opposite of a critical
velocity. The rows carry the bogie-base and wheelbase gains at each speed. The maximum m = 3
(147.3 km/h) has a wheelbase gain of only 0.24, so the wheelbase filter weakens that critical
velocity.

## 3. The seed's Fig. 9: 180 against 220 km/h at the floor centre
""")

code(r"""
f = np.arange(0.1, 20.0, 0.01)
ds2 = rideq.sweep(veh, "german-low", speed_kmh=[180.0, 220.0], frequency=f, locations=["centre"])
centre = ds2.psd.sel(location="centre", direction="z")
band = (f > 5.5) & (f < 7.5)
peaks = centre.values[:, band].max(axis=1)
print(f"flexural-mode peak at the centre: 180 km/h {peaks[0]:.4f}, 220 km/h {peaks[1]:.4f} "
      f"(m/s²)²/Hz, ratio {peaks[1] / peaks[0]:.1f}")
fig, ax = plt.subplots(figsize=(8, 3.6))
for i, kmh in enumerate((180, 220)):
    p = centre.values[i]
    ax.loglog(f, np.where(p > 0, p, np.nan), label=f"{kmh} km/h")  # none outside the band
ax.set(xlabel="frequency [Hz]", ylabel="PSD [(m/s²)²/Hz]", xlim=(0.3, 20), ylim=(1e-5, 1),
       title="diana_etr, carbody centre, German low")
ax.legend();
""")

md(r"""
The seed shows the same contrast as time histories and spectra: the component near 7 Hz is
strong at 220 km/h and much weaker at 180 km/h. Its spectra are from a time-domain model with an
FE carbody and measured local floor modes, so only the contrast is comparable, not the levels.

""")

md(r"""
## 4. The flexural mode over speed

The PSD at the floor centre at the flexural frequency (6.43 Hz), from 60 to 300 km/h in
2.5 km/h steps. Orange lines mark the critical velocities of that mode, grey lines its
bogie-base zeros and dashed lines its wheelbase zeros.
""")

code(r"""
f_flex = float(flex.frequency_hz.iloc[0])
speeds = np.arange(60.0, 300.0 + 1e-9, 2.5)
ds = rideq.sweep(veh, "german-low", speed_kmh=speeds, frequency=np.arange(0.1, 30.0, 0.05))
at_mode = ds.psd.sel(location="centre", direction="z").interp(frequency=f_flex).values
fig, ax = plt.subplots(figsize=(8, 3.6))
ax.semilogy(speeds, at_mode, "k.-", ms=3)
for r in flex.itertuples():
    if 60 <= r.speed_kmh <= 300:
        col = "#ff8c00" if r.condition == "bogie_base_maximum" else "0.6"
        ls = "--" if r.condition == "wheelbase_zero" else "-"
        ax.axvline(r.speed_kmh, color=col, ls=ls, lw=1)
ax.set(xlabel="speed [km/h]", ylabel=f"PSD at {f_flex:.2f} Hz [(m/s²)²/Hz]")
hi = argrelextrema(at_mode, np.greater)[0]
lo = argrelextrema(at_mode, np.less)[0]
print("local maxima of the sweep [km/h]:", speeds[hi])
print("local minima of the sweep [km/h]:", speeds[lo], " depth below the largest value:",
      np.round(np.log10(at_mode[lo] / at_mode.max()), 1), "decades")
print(format_table_text(flex[flex.speed_kmh.between(60, 300)]))
""")

md(r"""
The minima sit on the table's zeros. The wheelbase zero (124.9 km/h) and the bogie-base zero
m = 4 (126.2 km/h) nearly coincide and give the deepest dip, 6.4 decades below the largest value.
The zeros at 176.7 and 294.6 km/h give dips of about 3 decades. Their depth is limited by the
2.5 km/h grid and by the tails of the other modes. The maxima lie near the critical velocities:
107.5 km/h against V_c4 = 110.5, 155 km/h against V_c3 = 147.3 and 232.5 km/h against
V_c2 = 220.9 km/h. The two largest lie a few km/h above theirs. At a fixed frequency the track
input grows with V (the temporal PSD of a spectrum falling faster than Ω⁻¹), and so does the
wheelbase gain on its way to the next maximum. The bogie-base condition is the seed's, but the
response is its product with the wheelbase filter and the input.

The sweep report draws the whole picture as a map: the PSD over speed × frequency, the
geometric-filter zeros as lines through the origin, and the critical velocities as circles at
the mode frequencies.
""")

code(r"""
fig = psd_map(ds, "centre", "z", vehicle=veh, fmax=20.0)
fig
""")

md(r"""
### Critical speeds from the response (the real check)

`response_critical_speeds` sweeps 100–600 km/h and takes, at each speed, the centre content in
6.0–6.9 Hz (around the coupled flexural mode) divided by the track input content in the same
band, which removes the spectrum's own trend with speed; its local maxima are the critical
speeds.  The sweep knows only the exact wheel delays and the modes, not the formula.
""")

code(r"""
from rideq.analysis.critical import response_critical_speeds
rcs = response_critical_speeds(veh, "german-low", np.arange(100.0, 600.0, 2.5), (6.0, 6.9))
for pub, got in zip((145.0, 220.0, 440.0), rcs.speed_kmh):
    print(f"critical speed: published {pub:g} km/h / rideq (response) {got:.1f} km/h / "
          f"ratio {got / pub:.3f}")
fig, ax = plt.subplots(figsize=(8, 3.2))
ax.semilogy(rcs.scan_kmh, rcs.scan_gain, "k-", lw=1)
for x in rcs.speed_kmh:
    ax.axvline(x, color="#ff8c00", lw=1)
ax.set(xlabel="speed [km/h]", ylabel="centre / input content, 6.0-6.9 Hz [-]");
""")

md(r"""
The response puts the second- and first-order maxima at 221.6 and 442.6 km/h (ratios 1.007 and
1.006 to the published 220 and 440); the third order at 150.1 km/h (1.035), pushed up by the
wheelbase zero at 125 km/h.

## 4b. The local floor deformation and the converters

The seed: the converters "cause local deformation at the centre of the vehicle floor" and their
coupling with the carbody increases the acceleration levels there.  A free–free beam has its
centre amplitude at 0.61 of its end amplitude, and the converters on their mounts act as
absorbers.  `data/carbodies/diana_etr.toml` tabulates the first flexural mode with an
**assumed** local floor deformation (floor-centre amplitude 1.5 times the end amplitude);
`on_vehicle` puts it on the same vehicle.
""")

code(r"""
from dataclasses import replace
from rideq.vehicles.modal_carbody import load_modal_carbody
cb = load_modal_carbody("diana_etr")
print(dict(zip(cb.labels, cb.shapes[:, 0].round(3))))
bare = replace(veh, attachments=())
f510 = np.arange(5.0, 10.0 + 1e-9, 0.01)

def centre_5_10(v):
    d = rideq.sweep(v, "german-low", speed_kmh=[220.0], frequency=f510, locations=["centre"],
                    comfort=False)
    return float(d.rms.sel(location="centre", direction="z").isel(speed=0))

rows = []
for label, with_c, without_c in (("tabulated mode, local deformation",
                                  cb.on_vehicle(veh), cb.on_vehicle(bare)),
                                 ("free-free beam", veh, bare)):
    a, b = centre_5_10(with_c), centre_5_10(without_c)
    rows.append({"carbody": label, "with converters [m/s2]": a, "without [m/s2]": b,
                 "ratio": a / b})
    print(f"{label}: seed 'converters raise the centre content' / rideq with {a:.3f}, without "
          f"{b:.3f} m/s2 / ratio {a / b:.2f}")
pd.DataFrame(rows).set_index("carbody").round(3)
""")

md(r"""
Only with the local deformation do the converters raise the centre's 5–10 Hz content (×1.23),
as the seed states; on the beam they lower it (×0.76).  The size depends on the assumed shape
and mount frequency (8 Hz, assumed).
""")

md(r"""
## 5. The geometric filters against the response engine (seed 002 eq. 16)

For wheel inputs of one profile with exact delays, the symmetric and antisymmetric excitations
of the carbody are H⁺ = cos(ω l_w/V)·cos(ω l_b/V) and H⁻ = i·cos(ω l_w/V)·sin(ω l_b/V). In a
symmetric vehicle (`shinkansen100`: no converters) the bending-mode coordinate responds to the
vertical profile as G(f)·H⁺(f, V), with G independent of speed. At the bending frequency the
ratio of its amplitudes at two speeds must then equal the ratio of |H⁺|, which is the product of
the table's two gains.
""")

code(r"""
s100 = rideq.load_vehicle("shinkansen100")
t100 = critical_velocity_table(s100, speed_range_kmh=(60, 400))
bend = t100[t100.label.str.contains("bend1")]
f_b = float(bend.frequency_hz.iloc[0])
lin0 = s100.assemble(50.0)
row = np.eye(lin0.n)[[lin0.dofs.index("carbody.bend1")]]
rows = []
for r in bend.itertuples():
    lin = s100.assemble(float(r.speed_m_s))
    q = abs(frequency_response(lin, np.array([f_b]), "displacement", rows=row)["vertical"][0, 0])
    hp, _ = geometric_filter(np.array([f_b]), r.speed_m_s, s100.params["lw"], s100.params["lb"])
    rows.append({"condition": r.condition, "m": r.order, "speed km/h": r.speed_kmh,
                 "|H+| closed form": abs(hp[0]),
                 "table gains": r.bogie_base_gain * r.wheelbase_gain, "|q_bend| engine": q})
geo = pd.DataFrame(rows)
ref = geo["|H+| closed form"].idxmax()
geo["engine / engine at max"] = geo["|q_bend| engine"] / geo.loc[ref, "|q_bend| engine"]
geo["|H+| / |H+| at max"] = geo["|H+| closed form"] / geo.loc[ref, "|H+| closed form"]
print("largest deviation engine vs closed form:",
      f"{np.max(np.abs(geo['engine / engine at max'] - geo['|H+| / |H+| at max'])):.1e}")
geo.round(4)
""")

md(r"""
The engine (full 11-DOF model, exact wheel delays) and the closed form agree to rounding. The
zeros of the table are exact notches of the modal response. The notches in the PSD itself are
the zeros of `filter_frequencies` at each speed (the quick-start notebook plots them at
300 km/h):
""")

code(r"""
for kmh in (160.0, 220.0):
    z = filter_frequencies(kmh / 3.6, veh.params["lw"], veh.params["lb"], 12.0)
    print(f"{kmh:g} km/h: wheelbase zeros {np.round(z['wheelbase'], 2)} Hz; "
          f"bogie-base symmetric zeros {np.round(z['bogie_base_symmetric'], 2)} Hz")
""")

md(r"""
## 6. The table as CSV, Markdown and HTML

`rideq critical-speeds --vehicle diana_etr --out table.csv` prints and writes the same table.
The extension chooses the format: `.csv`, `.md` or `.html`.
""")

code(r"""
tmp = Path(tempfile.mkdtemp())
for ext in ("csv", "md", "html"):
    path = write_table(table, tmp / f"diana.{ext}")
    print(path.name, path.stat().st_size, "bytes")
print((tmp / "diana.md").read_text().splitlines()[2])
pd.read_csv(tmp / "diana.csv").head()
""")

write("04_critical_velocities.ipynb")
