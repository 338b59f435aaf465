"""Write notebooks/06_measurement_loop.ipynb (stored without outputs).

Run: python notebooks/_make_06.py
"""

from _nbtools import code, md, write

md(r"""
# The measurement loop: what does the model lack?

rideq can compare a prediction with a measurement, find what the declared model lacks, add it,
and report how much better the model became (`rideq.measure.calibrate`, `rideq calibrate`).

The measurements here are synthetic. They are the records in `data/measured/`, made by rideq's
time-domain simulator (300 s at 200 Hz, sensor noise 0.005 m/s²) with **one effect switched on
that the sidecar does not declare**. The sidecar says only which vehicle, track, speed and
position it is. The loop has to find the effect, estimate its parameters, and stop at the noise
of the spectral estimate. It must also claim nothing when the record has no effect.

The truth lives in the tests (`tests/measure/measured_cases.py`), never in the sidecars. Below
it is stated as *what the simulator used*, next to what the loop finds.
""")

code(r"""
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import rideq
from rideq._data import data_dir
from rideq.measure.calibrate import calibrate
from rideq.measure.measurement import load_measurement
from rideq.report.calibration import calibration_report

pd.set_option("display.width", 160)
pd.set_option("display.max_colwidth", 90)
MEASURED = data_dir("measured")
print(sorted(p.name for p in MEASURED.glob("*.csv")))
""")

code(r"""
# What the simulator used (copied from tests/measure/measured_cases.py; not in the sidecars)
SIMULATED = {
    "none_shinkansen100_300": (None, {}),
    "equipment_shinkansen100_300": ("suspended_mass", {"position_m": 1.4, "mass_kg": 3300.0,
                                                       "frequency_hz": 7.7, "damping_ratio": 0.1}),
    "passengers_shinkansen100_300": ("passengers", {"total_mass_kg": 4000.0, "frequency_hz": 5.0,
                                                    "damping_ratio": 0.5}),
    "floor_mode_aalrt_100": ("carbody_mode", {"frequency_hz": 12.0, "damping_ratio": 0.02,
                                              "shape": "antisymmetric"}),
}
""")

md(r"""
## 1. One record: under-floor equipment on the Shinkansen 100

The sidecar declares the vehicle, track, speed and sensor position. The CSV is a time series of
floor acceleration, and `load_measurement` turns it into a Welch PSD with its χ² confidence.
""")

code(r"""
m = load_measurement(MEASURED / "equipment_shinkansen100_300.csv")
print(m.form, "|", m.meta)
veh = rideq.load_vehicle(m.meta.vehicle)
trk = rideq.load_track(m.meta.track)
res = calibrate([m.spectrum], veh, trk)
d = res.as_dict()
print(f"error before: log-spectral {d['error_before']['log_spectral_db']:.2f} dB, "
      f"weighted r.m.s. {100 * d['error_before']['weighted_rms_rel']:.1f} %")
print(f"error after:  log-spectral {d['error_after']['log_spectral_db']:.2f} dB, "
      f"weighted r.m.s. {100 * d['error_after']['weighted_rms_rel']:.1f} %  "
      f"(estimation noise {d['noise_floor_db']:.2f} dB)")
print(f"band used {d['band_hz']} Hz: {d['band_reason']}")
print(f"track level x{d['track_level']:.3f}, shape {d['track_slope_db_per_octave']:+.2f} dB/octave;"
      f" verdict: {d['verdict']}")
pd.DataFrame([{"candidate": c.name, "delta BIC vs no effect": c.delta_ic,
               "LSD after [dB]": c.log_spectral_db} for c in res.candidates[:6]]).round(2)
""")

code(r"""
truth = SIMULATED["equipment_shinkansen100_300"][1]
found = res.effect.parameters
unc = res.effect.uncertainty
pd.DataFrame({"what the simulator used": truth,
              "identified": {k: found[k] for k in truth},
              "1-sigma": {k: unc.get(k, np.nan) for k in truth}}).round(3)
""")

md(r"""
The loop picks `suspended_mass` by a wide BIC margin. It places the mass within 0.2 m, its mass
within 10 % and its frequency within 1 %, and it brings the log-spectral distance down to about
the noise of the Welch estimate. Below are the measured spectrum with its 90 % confidence band,
the declared model (level fitted) and the model with the identified effect.
""")

code(r"""
sp = res.spectra[0]
f, S, sig = sp["frequency"], sp["measured"], sp["sigma_db"]
fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.5, 6), sharex=True,
                             gridspec_kw={"height_ratios": [2, 1]})
a1.fill_between(f, S * 10 ** (-1.645 * sig / 10), S * 10 ** (1.645 * sig / 10), color="0.85",
                label="measured, 90 % confidence")
a1.loglog(f, S, "k-", lw=0.8, label="measured")
a1.loglog(f, sp["baseline"], "C0--", label="declared model (nuisances fitted)")
a1.loglog(f, sp["after"], "C3-", label="with the identified effect")
a1.set_ylabel("PSD [(m/s²)²/Hz]")
a1.legend(fontsize=8)
a2.semilogx(f, 10 * np.log10(S / sp["baseline"]), "C0-", lw=0.8,
            label="before")
a2.semilogx(f, 10 * np.log10(S / sp["after"]), "C3-", lw=0.8, label="after")
a2.axhline(0, color="k", lw=0.5)
a2.set(xlabel="frequency [Hz]", ylabel="residual [dB]")
a2.legend(fontsize=8);
""")

md(r"""
## 2. Four records, four answers

The same loop on the record without an effect, on passengers, and on an antisymmetric floor
mode of the light-rail car (AALRT, 100 km/h). Each record takes about 1.5-6 s here on a 2-core machine (the shipped null and equipment
records 1.5–2.8× and 2.4–3.8× a one-speed `rideq sweep` of their vehicle end to end, start-up included:
benchmarks/bench_calibrate.py).
""")

code(r"""
results = {"equipment_shinkansen100_300": res}
for name in ("none_shinkansen100_300", "passengers_shinkansen100_300", "floor_mode_aalrt_100"):
    mm = load_measurement(MEASURED / f"{name}.csv")
    results[name] = calibrate([mm.spectrum], rideq.load_vehicle(mm.meta.vehicle),
                              rideq.load_track(mm.meta.track))
rows = []
for name, r in results.items():
    eff, truth = SIMULATED[name]
    got = r.effect.name if r.effect is not None else None
    pars = r.effect.parameters if r.effect is not None else {}
    rows.append({
        "record": name,
        "simulator used": eff or "no effect",
        "identified": got or "no effect",
        "correct": got == eff,
        "key parameters (used -> identified)": "; ".join(
            f"{k} {truth[k]:g} -> {pars[k]:.4g}" if isinstance(truth[k], float)
            else f"{k} {truth[k]} -> {pars.get(k)}" for k in truth),
        "LSD before [dB]": r.before["log_spectral_db"],
        "LSD after [dB]": r.after["log_spectral_db"],
        "noise floor [dB]": r.noise_floor_db,
        "w.r.m.s. error after [%]": 100 * r.after["weighted_rms_rel"],
    })
summary = pd.DataFrame(rows).set_index("record")
summary.round(3)
""")

md(r"""
The loop names the right effect on all four records and claims nothing on the record without
one. The acceptance of the calibration issue is: frequencies within 10 %, masses within 35 %,
positions within 2 m, the error at least halved and close to the estimation noise.
`tests/measure/test_measure_calibrate.py` checks these on all ten shipped records. The table
above shows the values for these four.

## 3. The calibration report

`rideq calibrate MEAS.csv --report out.html` writes a self-contained HTML page: the result, the
spectra before and after, the residual features and all candidates. The same function is
available from Python:
""")

code(r"""
out = Path(tempfile.mkdtemp()) / "equipment.html"
calibration_report(res, out)
text = out.read_text()
print(out.name, f"{len(text) / 1e3:.0f} kB,", text.count("<img"), "embedded figure(s),",
      "external references:", text.count("http"))
""")

write("06_measurement_loop.ipynb")
