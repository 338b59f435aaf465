"""Write notebooks/02_seed001_passengers.ipynb (stored without outputs).

Run: python notebooks/_make_02.py
"""

from _nbtools import code, md, write

md(r"""
# Seed 001: flexible carbody and seated passengers (Shinkansen series 100)

Seed 001 asks where passengers should sit to damp the first bending mode of a Shinkansen series
100 carbody. It uses a vertical model with an Euler–Bernoulli carbody (Table A.1, after Tomioka
& Takigami 2010), the German low-interference track spectrum, 300 km/h, and the Tomioka–Takigami
passenger model. It reports the carbody-centre acceleration PSD at the bending peak for the
empty car and for three seating arrangements.

This notebook rebuilds each case with rideq and prints **the published value next to rideq's**:

1. the empty car: the bending peak at the carbody centre;
2. passengers in rows 8–11, in all rows and in rows 10–18: peak and reduction;
3. the main uncertainty of the reductions: the mass per row (seats per row × occupant mass);
4. Nagai's passenger model against Tomioka–Takigami at row 9 (seed Fig. 8), one reading (the
   floor under row 9) for both;
5. the ride-quality improvement at 298.8 km/h (seed Fig. 9), where the seed's index is not
   fully defined, with the EN 12299 Wb default set and the former one;
6. the same vehicle over speed, with and without passengers, as comfort indices against speed.

The seed contradicts itself twice: the full car's peak reduction is 94.2 % in sec. 4.2 and
"98.4 percent … canceled" two paragraphs later; the full car's ride-quality improvement is
31 % in the abstract and 36.6 % in sec. 4.3.  rideq compares with the values that come with
their data (94.2 %, 36.6 %).

Every number comes from the model. `tests/vehicles/test_seed001_passengers.py` checks them.
""")

code(r"""
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import rideq
from rideq.report.figures import comfort_vs_speed

pd.set_option("display.width", 140)
veh = rideq.load_vehicle("shinkansen100")
print(veh.title)
print("seating plan:", veh.seating)
veh.describe()[["value", "unit", "description"]]
""")

md(r"""
## 1. The empty car

The grid is 0.005 Hz up to 30 Hz, fine enough to resolve the lightly damped bending peak
(ζ = 0.012). The peak is searched between 7 and 13 Hz at the carbody centre.
""")

code(r"""
F = np.arange(0.005, 30.0, 0.005)
SPEED = 300.0  # km/h


def centre_psd(vehicle, kmh=SPEED):
    ds = rideq.sweep(vehicle, "german-low", speed_kmh=[kmh], frequency=F, locations=["centre"])
    return ds.psd.sel(location="centre", direction="z").isel(speed=0).values, ds


def bending_peak(psd):
    band = (F > 7.0) & (F < 13.0)
    i = int(np.argmax(np.where(band, psd, 0.0)))
    return float(psd[i]), float(F[i])


empty_psd, _ = centre_psd(veh)
empty_peak, f_peak = bending_peak(empty_psd)
print(f"empty car, carbody centre, {SPEED:g} km/h: rideq {empty_peak:.4f} (m/s²)²/Hz at "
      f"{f_peak:.2f} Hz; seed 001: 0.2179; ratio {empty_peak / 0.2179:.3f}")
""")

md(r"""
The model gives a peak 9 % below the published one. The paper prints neither its mode-shape
scaling nor its frequency grid. rideq uses the free–free beam shape with (1/L)∫Y² = 1 (modal
mass = carbody mass, as the seed's eq. (3) implies) and Table A.1's k_p = 1.97 MN/m per axle
(the README records the alternative 19.7 MN/m of the seed's Table 5, which would give 0.516).

## 2. Seating arrangements (Tomioka–Takigami model)

18 rows at 1.04 m pitch, 5 × 75 kg per row, centred on the car (the vehicle file's `[seating]`
table). The reduction is 1 − peak/peak(empty).
""")

code(r"""
PUBLISHED = {  # seed 001 sec. 4.2: peak (m/s²)²/Hz and reduction %
    "rows 8-11": (range(8, 12), 0.0285, 86.9),
    "all rows": ("all", 0.0125, 94.2),
    "rows 10-18": (range(10, 19), 0.0275, 87.3),
}
rows, spectra = [], {"empty": empty_psd}
for name, (seats, pub_peak, pub_red) in PUBLISHED.items():
    psd, _ = centre_psd(veh.with_passengers(seats, "tomioka-takigami"))
    spectra[name] = psd
    peak, fp = bending_peak(psd)
    rows.append({"arrangement": name, "seed peak": pub_peak, "rideq peak": peak,
                 "seed reduction %": pub_red, "rideq reduction %": 100 * (1 - peak / empty_peak),
                 "rideq peak at Hz": fp})
table = pd.DataFrame(rows).set_index("arrangement")
table["difference (points)"] = table["rideq reduction %"] - table["seed reduction %"]
for name, r in table.iterrows():
    pub, got = r["seed reduction %"], r["rideq reduction %"]
    print(f"{name}: reduction published {pub:.1f} % / rideq {got:.1f} % / ratio {got / pub:.3f}")
table.round(4)
""")

md(r"""
Published 86.9 / 94.2 / 87.3 %, rideq 82.5 / 93.5 / 84.1 %: every reduction is within 4.4
points, and the ordering is the seed's. The full car damps most. Four rows at the centre do
almost as well as nine rows over one half, because the bending mode has its antinode at the
centre.
""")

code(r"""
fig, ax = plt.subplots(figsize=(8, 4))
for name, psd in spectra.items():
    ax.loglog(F, psd, lw=1.0, label=name)
ticks = [5, 6, 7, 8, 9, 10, 12, 15]  # less than a decade: plain numbers on the log axis
ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
ax.tick_params(axis="x", which="minor", labelbottom=False)
ax.set(xlim=(5, 15), ylim=(1e-4, 0.5), xlabel="frequency [Hz]",
       ylabel="PSD [(m/s²)²/Hz]", title="carbody centre, 300 km/h, German low")
ax.legend();
""")

md(r"""
## 3. The mass per row: the main uncertainty

The seed prints m_p = 75 kg but neither the seats per row nor the pitch.  Only the mass per row
matters (each row is one lumped body): 90 kg per seat is the same as 6 seats of 75 kg.
""")

code(r"""
from dataclasses import replace

def reductions(v, **kw):
    return [100 * (1 - bending_peak(centre_psd(v.with_passengers(r, "tomioka-takigami",
                                                                 **kw))[0])[0] / empty_peak)
            for r in (range(8, 12), "all", range(10, 19))]

sens = {"5 x 75 kg (filed)": reductions(veh), "90 kg per seat": reductions(veh, mass=90.0),
        "60 kg per seat": reductions(veh, mass=60.0)}
for pitch in (0.98, 1.10):
    v = replace(veh, seating=replace(veh.seating, pitch=pitch, first_row_x=8.5 * pitch))
    sens[f"pitch {pitch} m"] = reductions(v)
sens["published"] = [86.9, 94.2, 87.3]
pd.DataFrame(sens, index=["rows 8-11 %", "all rows %", "rows 10-18 %"]).T.round(1)
""")

md(r"""
90 kg per seat gives 85.5 / 95.1 / 87.1 %, within 1.4 points of the published values; 60 kg gives
78.3 / 91.1 / 79.7 %; the pitch moves them by less than a point.

## 4. Nagai against Tomioka–Takigami at row 9 (seed Fig. 8)

The seed says Nagai's model gives the higher row-9 peak, 0.08 against 0.04 (m/s²)²/Hz, rows 8–11
occupied.  rideq uses **one reading for both models, the floor under row 9**; the passenger body
is shown as a labelled second output.
""")

code(r"""
F9 = F


def row9(vehicle):
    ds = rideq.sweep(vehicle, "german-low", speed_kmh=[SPEED], frequency=F9,
                     locations={"row9": float(vehicle.seating.places(9)[0][1])})
    floor = ds.psd.sel(location="row9", direction="z").isel(speed=0).values
    body = ds.attachment_psd.sel(point="passengers.row9.z").isel(speed=0).values
    return bending_peak(floor)[0], bending_peak(body)[0]


tt = row9(veh.with_passengers(range(8, 12), "tomioka-takigami"))
na = row9(veh.with_passengers(range(8, 12), "nagai"))
for model, val, pub in (("Tomioka-Takigami", tt[0], 0.04), ("Nagai", na[0], 0.08)):
    print(f"row 9 floor, {model}: published {pub} / rideq {val:.4f} / ratio {val / pub:.2f}")
pd.DataFrame({"floor under row 9": [tt[0], na[0], na[0] / tt[0]],
              "passenger body": [tt[1], na[1], na[1] / tt[1]]},
             index=["Tomioka-Takigami", "Nagai", "ratio Nagai / T-T"]).round(4)
""")

md(r"""
At the floor both models are below the published values (ratios 0.86 and 0.72) and Nagai's is
the higher, 1.7 times T–T (seed: 2).  The body reading would give T–T 0.041 (1.03) but Nagai
0.018: Nagai's 5.5 Hz model isolates the body at the 9.8 Hz peak, the opposite of the seed's
ordering, so the floor is the reading consistent with the seed for both models.

## 5. Ride quality at 298.8 km/h (seed Fig. 9)

The seed reports improvements over the empty car of 25.4 % (rows 8–11) and 36.6 % (all rows) in
a "ride quality index based on EN 12299". rideq uses the EN 12299 Wb-weighted r.m.s. of the
stationary PSD at the carbody centre (0.01–80 Hz), with the EN 12299 Wb default set
(`en12299-analyzer-fit`, Q4 = 0.55) and, for comparison, the former default (Q4 = 0.63).
""")

code(r"""
f_wide = np.arange(0.01, 80.0, 0.01)
seed_imp = {"rows 8-11": 25.4, "all rows": 36.6}
rows = []
for pset in (None, "en12299-public-codes"):
    wrms = {}
    for name, v in (("empty", veh),
                    ("rows 8-11", veh.with_passengers(range(8, 12), "tomioka-takigami")),
                    ("all rows", veh.with_passengers("all", "tomioka-takigami"))):
        ds = rideq.sweep(v, "german-low", speed_kmh=[298.8], frequency=f_wide,
                         locations=["centre"], parameter_set=pset)
        wrms[name] = float(ds.weighted_rms.sel(location="centre", direction="z").isel(speed=0))
    label = ds.weighted_rms.attrs.get("parameter_set_z", pset)
    for k in seed_imp:
        imp = 100 * (1 - wrms[k] / wrms["empty"])
        rows.append({"Wb set": label, "arrangement": k, "rideq Wb r.m.s. [m/s²]": wrms[k],
                     "empty [m/s²]": wrms["empty"], "seed improvement %": seed_imp[k],
                     "rideq improvement %": imp, "ratio": imp / seed_imp[k]})
        if pset is None:
            print(f"{k}: improvement published {seed_imp[k]} % / rideq {imp:.1f} % / ratio "
                  f"{imp / seed_imp[k]:.2f}")
pd.DataFrame(rows).set_index(["Wb set", "arrangement"]).round(3)
""")

md(r"""
rideq gives 32.3 % and 51.0 % (33.4 % and 52.2 % with the former Q4 = 0.63 set) against the
seed's 25.4 % and 36.6 %: the same ordering and sense, with larger improvements. The seed does
not define its index beyond "EN 12299". Its 0.558 m/s² for rows 8–11 is 1.7 times rideq's Wb
r.m.s., although the empty bending peaks agree to 9 %, so the two definitions probably differ.
rideq does not guess the seed's definition.

## 6. Over speed: comfort indices with and without passengers

The sweep report's figure (`rideq.report.figures.comfort_vs_speed`) shows N_MV, Sperling Wz and
the weighted r.m.s. over their comfort-scale bands.
""")

code(r"""
speeds = np.arange(150, 301, 25)
f_sweep = np.arange(0.05, 40.0, 0.05)
ds_empty = rideq.sweep(veh, "german-low", speed_kmh=speeds, frequency=f_sweep)
ds_full = rideq.sweep(veh.with_passengers("all", "tomioka-takigami"), "german-low",
                      speed_kmh=speeds, frequency=f_sweep)
fig = comfort_vs_speed(ds_full)
fig
""")

code(r"""
pd.DataFrame({"N_MV centre, empty": ds_empty.n_mv.sel(location="centre").values,
              "N_MV centre, all rows": ds_full.n_mv.sel(location="centre").values,
              "Wz centre, empty": ds_empty.wz.sel(location="centre", direction="z").values,
              "Wz centre, all rows": ds_full.wz.sel(location="centre", direction="z").values},
             index=pd.Index(speeds, name="km/h")).round(3)
""")

write("02_seed001_passengers.ipynb")
