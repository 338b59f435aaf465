"""Write notebooks/01_quickstart.ipynb (stored without outputs).

Run: python notebooks/_make_01.py
"""

from _nbtools import code, md, write

md("""# rideq quick start

A vertical vehicle with an Euler–Bernoulli beam carbody (Shinkansen series 100, seed 001
Table A.1) on the German (ORE B176) low-interference vertical spectrum: carbody
acceleration PSDs over speed, wheelbase and bogie-base filtering, r.m.s. vs speed.""")
code("""import numpy as np
import matplotlib.pyplot as plt
import rideq
from rideq.response import filter_frequencies

print(rideq.list_vehicles())
print(rideq.list_tracks())""")
code("""veh = rideq.load_vehicle("shinkansen100")
trk = rideq.load_track("german-low")
veh.describe()[["value", "unit", "description"]]""")
md("""## A speed sweep
`rideq.sweep` returns an `xarray.Dataset` over speed × location × direction × frequency.""")
code("""f = np.arange(0.05, 30, 0.01)
ds = rideq.sweep(veh, trk, speed_kmh=np.arange(100, 301, 10), frequency=f)
ds""")
md("""## The PSD at 300 km/h and the geometric filter

Seed 001 reports 0.2179 (m/s²)²/Hz at the first bending mode (≈ 9.8 Hz) at the carbody
centre. rideq's empty car gives a peak about 9 % lower (the paper prints neither its mode-shape
normalisation nor its frequency resolution; notebook 02 discusses the difference), so the
stated tolerance of this check is a ratio of 0.85–1.15.
The notches are the wheelbase and bogie-base filter frequencies (seed 002 eq. 16).""")
code("""p = ds.psd.isel(speed=-1).sel(location="centre", direction="z")  # 300 km/h
V = float(ds.speed[-1])
zeros = filter_frequencies(V, veh.params["lw"], veh.params["lb"], 30.0)
fig, ax = plt.subplots(figsize=(8, 4))
# log frequency (body modes and bending both get room); PSD 0 (no track input) not drawn
ax.loglog(ds.frequency, p.where(p > 0), label="carbody centre, 300 km/h")
for f0 in zeros["wheelbase"]:
    ax.axvline(f0, color="r", lw=0.8, ls="--")
for f0 in zeros["bogie_base_symmetric"]:
    ax.axvline(f0, color="g", lw=0.5, ls=":")
ax.set(xlabel="frequency [Hz]", ylabel="PSD [(m/s²)²/Hz]", xlim=(0.3, 30), ylim=(1e-5, 1))
ax.legend()
band = (ds.frequency > 8) & (ds.frequency < 12)
peak = float(p.where(band).max())
print(f"bending peak: rideq {peak:.4f}, seed 001 0.2179, ratio {peak / 0.2179:.3f} "
      "(tolerance 0.85–1.15)")""")
md("## r.m.s. vs speed")
code("""fig, ax = plt.subplots(figsize=(6, 3.5))
for loc in ds.location.values:
    ax.plot(ds.speed_kmh, ds.rms.sel(location=loc, direction="z"), label=str(loc))
ax.set(xlabel="speed [km/h]", ylabel="r.m.s. acceleration [m/s²]")
ax.legend();""")
md("""## Changing a parameter
`with_changes` returns a new vehicle; here twice the secondary vertical damping `cs`
(`veh.describe()` lists every parameter with its unit: `ks` is the secondary stiffness).""")
code("""damped = veh.with_changes(cs=2 * veh.params["cs"])
d2 = rideq.sweep(damped, trk, speed_kmh=[300], frequency=ds.frequency.values)
print(float(ds.rms.isel(speed=-1).sel(location="centre", direction="z")),
      float(d2.rms.isel(speed=0).sel(location="centre", direction="z")))""")

write("01_quickstart.ipynb")
