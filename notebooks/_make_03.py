"""Write notebooks/03_coach37.ipynb (stored without outputs).  Run: python notebooks/_make_03.py"""

from _nbtools import code, md, write

md(r"""
# The 37-DOF coupled vertical–lateral coach (seed 004)

Sharma (2014) models the Indian Railways ICF General Sleeper (GS) and Rajdhani coaches as nine
rigid bodies with 37 DOFs, linear Kalker creep and a flexible track.  rideq builds the same coach
with its generic assembler (family `coach37`, files `icf_gs.toml` and `rajdhani.toml`).  This
notebook shows

1. the 37 DOFs and the low-speed natural frequencies, compared with the seed where it speaks;
2. the decisions the seed leaves open — (a) the "¼ part" reading, (b) the lateral track
   flexibility, (c) the primary yaw stiffness, (d) the floor height, (e) the printed secondary
   lateral damping — and what each does;
3. eigenvalues against speed, the linear hunting speed under both lateral-track readings and
   its sensitivity to conicity;
4. carbody acceleration PSDs for the GS coach at 80 km/h and the Rajdhani at 130 km/h **at the
   c.g., where the seed computes** (the floor over the leading pivot as a labelled second
   output), their one-third-octave r.m.s. against the ISO 2631 (1985) reduced-comfort
   boundaries, the printed c_BBF^y read as a probable misprint, and what the track and the
   geometry can do for the GS 5–10.5 Hz vertical exceedance, compared with the seed's
   conclusions;
5. the time-domain cross-check of the frequency-domain PSDs at one stable speed;
6. the flexible-carbody option (a sensitivity);
7. the gravitational stiffness and Klingel's kinematic wavelength in closed form.

Every number below is computed here; `docs/coach37.md` discusses them.
""")

code(r"""
import numpy as np
import pandas as pd
import matplotlib.pyplot as plt
import rideq
from rideq.analysis import critical_speed, modal_analysis, modes_vs_speed, undamped_modes
from rideq.comfort import compare_exposure
from rideq.model import without_creep
from rideq.vehicles.coach37 import axle_load, track_values

pd.set_option("display.width", 160)
pd.set_option("display.max_colwidth", 80)
gs = rideq.load_vehicle("icf_gs")
raj = rideq.load_vehicle("rajdhani")
lin = gs.assemble(80 / 3.6)
print(lin.n, "DOFs:", ", ".join(lin.dofs))
print("series track per wheel:", {k: round(v, 1) for k, v in track_values(gs.params).items()})
print(f"axle load W = {axle_load(gs.params) / 1e3:.1f} kN (GS), "
      f"{axle_load(raj.params) / 1e3:.1f} kN (Rajdhani)")
""")

code(r"""
gs.describe()[["value", "unit", "group", "description"]]
""")

md(r"""
## 1. Natural frequencies at low speed

Two views.  *Undamped suspension modes*: K φ = ω² M φ of the model without creep and without
dampers — the classical natural frequencies of the suspension.  *Damped modes of the full model*
at 20 km/h: eigenvalues of the state matrix with creep, frequency |λ|/2π and damping ratio
ζ = −Re λ/|λ|.  Many damped modes are overdamped (ζ = 1, real eigenvalues): the printed primary
vertical damping and, above all, the secondary lateral damping (decision e) are heavy.
""")

code(r"""
def undamped_table(veh):
    r = undamped_modes(without_creep(veh.model()).assemble(20 / 3.6))
    df = r.to_pandas()[["frequency_hz", "label"]]
    return df[df.frequency_hz < 30].round(3)

und = {v.name: undamped_table(v) for v in (gs, raj)}
und["icf_gs"]
""")

code(r"""
def pick(veh):
    r = undamped_modes(without_creep(veh.model()).assemble(20 / 3.6))
    d = modal_analysis(veh.assemble(20 / 3.6))
    rows = []
    for dof, name in [("carbody.z", "carbody bounce"), ("carbody.pitch", "carbody pitch"),
                      ("carbody.y", "carbody lateral (lower sway)"),
                      ("carbody.roll", "carbody roll (upper sway)"), ("carbody.yaw", "carbody yaw"),
                      ("bogie1.z", "bogie bounce"), ("bogie1.pitch", "bogie pitch"),
                      ("bogie1.roll", "bogie roll"), ("bogie1.y", "bogie lateral"),
                      ("wheelset1.z", "wheelset bounce")]:
        i, j = r.find(dof), d.find(dof)  # j: the oscillatory damped mode where dof has most share
        k = d.dofs.index(dof)
        osc = d.shares[j, k] >= 0.3
        rows.append({"mode": name, "undamped_hz": r.frequency[i],
                     "damped_hz": d.damped_frequency[j] if osc else np.nan,
                     "zeta": d.damping_ratio[j] if osc else 1.0,
                     "share": d.shares[j, k]})
    return pd.DataFrame(rows).set_index("mode")

freq = pd.concat({"GS": pick(gs), "Rajdhani": pick(raj)}, axis=1).round(3)
seed = {"carbody bounce": "Rajdhani discomfort at 1.1 Hz (Fig. 13)",
        "carbody lateral (lower sway)": "lateral peaks ~4 Hz GS, ~2.5 Hz Rajdhani (Figs 12, 14)"}
freq[("seed 004", "")] = [seed.get(k, "") for k in freq.index]
freq
""")

md(r"""
`damped_hz` is the damped frequency of the oscillatory mode of the full model (20 km/h) in
which that DOF has the largest kinetic-energy share (`share`); NaN with ζ = 1 means the DOF
lives in overdamped (real) modes — the bogie modes under the heavy printed primary damping.
With the secondary lateral dampers nearly locked (decision e) the carbody lateral and yaw DOFs
also appear in very slow real modes (≈0.04 Hz: the carbody creeping on the dampers), and the
upper sway moves up to about 8 Hz, where the carbody rolls on the stiff primary and track.
""")

md(r"""
Bands of issue 4: carbody bounce near 1.1 Hz, carbody lateral and roll modes 0.5–2 Hz, bogie
modes above 3 Hz — the undamped suspension modes fall in them.  The seed's lateral PSD peaks
(≈4 Hz GS, ≈2.5 Hz Rajdhani) are not carbody suspension modes; section 4 shows where the model
puts the lateral response.

## 2. Decision (a): the "¼ part" reading

The nomenclature marks k_BBF^z, k_BFWA^z and c_BFWA^z as "¼ part".  Read as one of four
physical springs (two per side of the bolster, two per axle box: `n_secondary = n_primary = 2`,
the files' choice) the bounce is near 1.1 Hz; read as a quarter of the bogie total for the
primary (`n_primary = 1`) it is near 0.9 Hz.
""")

code(r"""
rows = []
for veh in (gs, raj):
    for n_p in (2, 1):
        r = modal_analysis(veh.with_changes(n_primary=n_p).assemble(20 / 3.6))
        i = r.find("carbody.z")
        rows.append({"vehicle": veh.name, "n_primary": n_p, "bounce_hz": r.frequency[i],
                     "zeta": r.damping_ratio[i]})
pd.DataFrame(rows).round(3)
""")

md(r"""
## 3. Eigenvalues against speed and the hunting speed

Decision (b).  *Literal* reading (`lateral_track = 0`, the seed's default): eqs (5)–(6) put a
lateral spring–damper from each wheel straight to the rail input, in parallel with creep.
*Series* reading (`lateral_track = 1`): the rail under each wheel is a node (effective mass
`m_rail`) tied to the input by that spring–damper, and creep acts on the node.  The critical
speed is the first zero of the least damping ratio ζ_min(V), bracketed on a grid and refined by
Brent's method.
""")

code(r"""
grid = np.arange(5.0, 200.0 + 1e-9, 2.5)  # m/s
fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
table = []
for veh in (gs, raj):
    for lt, reading in ((0, "literal"), (1, "series")):
        v = veh.with_changes(lateral_track=lt)
        cs = critical_speed(v, grid)
        ax[0].plot(cs.scan_speeds * 3.6, cs.scan_damping, label=f"{veh.name}, {reading}")
        table.append({"vehicle": veh.name, "lateral track": reading,
                      "critical speed km/h": round(cs.speed_kmh, 1) if cs.found else "none < 720",
                      "mode Hz": round(cs.frequency, 3) if cs.found else "",
                      "mode": cs.label if cs.found else f"least zeta {cs.scan_damping.min():.3f}"})
ax[0].axhline(0, color="k", lw=0.8)
ax[0].set(xlabel="speed [km/h]", ylabel="least damping ratio ζ_min", ylim=(-0.1, 0.3))
ax[0].legend(fontsize=8)
# root locus of the series GS coach
res = modes_vs_speed(gs.with_changes(lateral_track=1), np.arange(10.0, 60.0, 1.0))
for r in res:
    sel = (r.damped_frequency > 0.2) & (r.damped_frequency < 6)
    ax[1].scatter(r.eigenvalues.real[sel], r.damped_frequency[sel],
                  c=np.full(sel.sum(), r.speed * 3.6), cmap="viridis", vmin=36, vmax=216, s=6)
ax[1].axvline(0, color="k", lw=0.8)
ax[1].set(xlabel="Re λ [1/s]", ylabel="damped frequency [Hz]", title="GS, series: 36–212 km/h",
          xlim=(-8, 2))
pd.DataFrame(table)
""")

md(r"""
The literal reading centres every wheelset with 2 × 12.9 MN/m and no mode loses its damping in
the scanned range (18–720 km/h): the least-damped mode stays the carbody lower sway.  In the
series reading a carbody-yaw/wheelset mode near 2 Hz — body hunting, where the carbody yaw meets
the kinematic frequency of the bogies — crosses zero at about 120 km/h for both coaches.  The
effective rail mass is a numerical device (the massless series connection of creep and a spring is
a first-order system): quadrupling it moves the critical speed by less than 0.01 %.

### Sensitivity to conicity (0.05–0.4) and to the decisions (c), (e)
""")

code(r"""
rows = []
for lam in (0.05, 0.1, 0.15, 0.2, 0.3, 0.4):
    row = {"conicity": lam}
    for veh in (gs, raj):
        for lt, reading in ((0, "literal"), (1, "series")):
            cs = critical_speed(veh.with_changes(conicity=lam, lateral_track=lt), grid)
            row[f"{veh.name} {reading} km/h"] = round(cs.speed_kmh, 1) if cs.found else np.nan
    rows.append(row)
conicity = pd.DataFrame(rows).set_index("conicity")
conicity
""")

code(r"""
s = gs.with_changes(lateral_track=1)
rows = []
for label, ch in [("as filed", {}), ("k_x = 5 MN/m", {"kBFWAx": 5e6}),
                  ("k_x = 20 MN/m", {"kBFWAx": 20e6}), ("c_x = 0", {"cBFWAx": 0.0}),
                  ("c_BBF^y / 10", {"cBBFy": 1e5}), ("no gravitational stiffness",
                                                      {"gravity_stiffness": 0})]:
    cs = critical_speed(s.with_changes(**ch), grid)
    rows.append({"GS, series reading": label, "critical km/h": round(cs.speed_kmh, 1),
                 "mode Hz": round(cs.frequency, 3), "mode": cs.label})
pd.DataFrame(rows)
""")

md(r"""
## 4. Carbody PSDs at the c.g.: GS at 80 km/h, Rajdhani at 130 km/h

Seed 004 drives the model with Goel et al.'s Indian vertical and lateral spectra (constants not
available; rideq's `indian` spectrum is a **provisional** power law fitted to FRA class 4) and
computes "at c.g. of the carbody"; the measurements were taken on the floor near the bogie
pivot.  Here: the German low-interference spectrum (all four types) and the provisional Indian
one (vertical and alignment), **at the c.g. (`cg`), the comparison point**, and at the floor over
the leading pivot (`front`, decision d: floor 0.85 m below the c.g.) as a second, labelled
output; default (literal) lateral-track reading.
""")

code(r"""
f = np.arange(0.05, 30.0 + 1e-9, 0.025)
runs = {}
for veh, kmh in ((gs, 80.0), (raj, 130.0)):
    for trk in ("german-low", "indian"):
        runs[(veh.name, trk)] = rideq.sweep(veh, trk, speed_kmh=[kmh], frequency=f,
                                            locations=["cg", "front"])

def peaks(ds, loc, d, fmin=0.3):
    from scipy.signal import find_peaks
    g = ds.psd.isel(speed=0).sel(location=loc, direction=d).values
    sel = f >= fmin
    i, _ = find_peaks(g[sel], prominence=0.1 * g[sel].max())
    top = i[np.argsort(g[sel][i])[::-1][:3]]
    return ", ".join(f"{x:.2f}" for x in np.sort(f[sel][top]))

rows = []
for (name, trk), ds in runs.items():
    for loc in ("cg", "front"):
        rows.append({"vehicle": name, "track": trk, "location": loc,
                     "rms z": float(ds.rms.isel(speed=0).sel(location=loc, direction="z")),
                     "peaks z [Hz]": peaks(ds, loc, "z"),
                     "rms y": float(ds.rms.isel(speed=0).sel(location=loc, direction="y")),
                     "peaks y [Hz]": peaks(ds, loc, "y")})
pd.DataFrame(rows).round(3)
""")

code(r"""
fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
for col, (name, kmh) in enumerate((("icf_gs", 80), ("rajdhani", 130))):
    for row, d in enumerate(("z", "y")):
        ax = axes[row, col]
        for trk, ls in (("german-low", "-"), ("indian", "--")):
            ds = runs[(name, trk)]
            for loc, c in (("front", "C0"), ("cg", "C1")):
                p = ds.psd.isel(speed=0).sel(location=loc, direction=d)
                ax.loglog(f, p.where(p > 0), ls, color=c, lw=1,  # no line down to 0 outside
                          label=f"{loc}, {trk}")               # the track's band
        ax.set(title=f"{name} {kmh} km/h, {'vertical' if d == 'z' else 'lateral'}",
               ylabel="PSD [(m/s²)²/Hz]", xlim=(0.1, 30), ylim=(1e-6, 1))
        ax.legend(fontsize=7)
for ax in axes[1]:
    ax.set_xlabel("frequency [Hz]")
fig.tight_layout()
""")

md(r"""
### One-third-octave r.m.s. against ISO 2631 (1985) reduced comfort

Seed 004 Figs 11–14: GS against the 4 h, Rajdhani against the 8 h reduced-comfort boundary
(ISO 2631 (1985) boundaries, confidence [U]).
""")

code(r"""
rows = []
fig, axes = plt.subplots(2, 2, figsize=(11, 6.5))
for col, (name, exposure) in enumerate((("icf_gs", "4 h"), ("rajdhani", "8 h"))):
    for row, d in enumerate(("z", "y")):
        for trk in ("german-low", "indian"):
            ds = runs[(name, trk)]
            for loc in ("cg", "front"):
                band = ds.third_octave_rms.isel(speed=0).sel(location=loc, direction=d)
                keep = (ds.band >= 1.0) & (ds.band <= 20.0)
                cmp = compare_exposure(ds.band.values[keep], band.values[keep],
                                       direction="vertical" if d == "z" else "horizontal",
                                       boundary="reduced comfort", exposure=exposure)
                if trk == "indian" and loc == "cg":
                    cmp.plot(ax=axes[row, col])
                    axes[row, col].set_title(f"{name}, {d}, {loc}, {trk}", fontsize=9)
                rows.append({"vehicle": name, "direction": d, "track": trk, "location": loc,
                             "boundary": f"reduced comfort {exposure}",
                             "max ratio": float(np.nanmax(cmp.ratio)),
                             "bands exceeding [Hz]": ", ".join(f"{e['centre_hz']:g}"
                                                               for e in cmp.exceedances)})
fig.tight_layout()
exceed = pd.DataFrame(rows)
exceed.round(2)
""")

md(r"""
### Decision (e): the printed c_BBF^y = 1 MN s/m is probably a misprint

With k_BBF^y = 0.2324 MN/m the printed damping puts the secondary lateral corner at 0.037 Hz:
the secondary lateral suspension is locked, and the lateral c.g. spectra peak where the
wheelbase filter lets the track through, at about V/(2 l_w) — in proportion to speed, not at a
vehicle mode.
""")

code(r"""
from scipy.signal import find_peaks
lw = gs.params["lw"]
ds = rideq.sweep(gs, "german-low", speed_kmh=[80.0, 110.0, 130.0], frequency=f, locations=["cg"],
                 comfort=False)
for k, kmh in enumerate((80, 110, 130)):
    g = ds.psd.isel(speed=k).sel(location="cg", direction="y").values
    i, _ = find_peaks(g, prominence=0.1 * g.max())
    fw = kmh / 3.6 / (2 * lw)
    near = f[i][np.argmin(np.abs(f[i] - fw))]
    print(f"GS {kmh} km/h: c.g. lateral peak {near:.2f} Hz, V/(2 l_w) = {fw:.2f} Hz, "
          f"ratio {near / fw:.3f}")
""")

md(r"""
The readings 1, 0.1 and 0.01 MN s/m, each with the literal lateral track (the series reading is
unstable at 130 km/h with the printed value), at the c.g. on the provisional Indian track,
against the seed's statements: GS lateral discomfort near 4 Hz (80 km/h, 4 h boundary),
Rajdhani near 2.5 Hz (130 km/h, 8 h boundary).
""")

code(r"""
from rideq.vehicles.coach37 import CBBFY_MISPRINT_READING, misprint_reading
rows = []
for c in (1e6, 1e5, 1e4):
    for veh, kmh, exposure, seed_hz in ((gs, 80.0, "4 h", 4.0), (raj, 130.0, "8 h", 2.5)):
        ds = rideq.sweep(veh.with_changes(cBBFy=c), "indian", speed_kmh=[kmh], frequency=f,
                         locations=["cg"])
        rows.append({"c_BBF^y [MN s/m]": c / 1e6, "vehicle": veh.name,
                     "PSD peaks [Hz]": peaks(ds, "cg", "y")})
        keep = (ds.band >= 1.0) & (ds.band <= 20.0)
        cmp = compare_exposure(ds.band.values[keep],
                               ds.third_octave_rms.isel(speed=0).sel(location="cg",
                                                                     direction="y").values[keep],
                               direction="horizontal", boundary="reduced comfort",
                               exposure=exposure)
        r = np.asarray(cmp.ratio)
        worst = float(ds.band.values[keep][np.nanargmax(r)])
        rows[-1].update({"worst band [Hz]": worst, "ratio to boundary": float(np.nanmax(r)),
                         "seed [Hz]": seed_hz})
        print(f"{veh.name}, c_BBF^y {c / 1e6:g} MN s/m: lateral discomfort published "
              f"{seed_hz} Hz / rideq worst band {worst:g} Hz (PSD peaks "
              f"{rows[-1]['PSD peaks [Hz]']}) / ratio {worst / seed_hz:.2f}")
pd.DataFrame(rows).round(2)
""")

code(r"""
alt = misprint_reading(raj)
ds = rideq.sweep(alt, "indian", speed_kmh=[130.0], frequency=f, locations=["cg"], comfort=False)
print("shipped alternative c_BBF^y =", CBBFY_MISPRINT_READING / 1e6, "MN s/m:",
      "Rajdhani 130 km/h c.g. lateral peaks", peaks(ds, "cg", "y"), "Hz (seed: 2.5 Hz)")
print(raj.assumptions["secondary"][-700:])
""")

md(r"""
**Decision:** 0.1 MN s/m fits the Rajdhani statement (c.g. PSD peak 2.54 Hz, worst band
2.5 Hz); it ships as the documented alternative `misprint_reading(vehicle)`, the printed value
stays the default, and both are tested.  No reading fits the GS: at 80 km/h no reading puts a
lateral peak or the worst band near 4 Hz (8 Hz printed, 1.6 Hz otherwise).

### The GS 5–10.5 Hz vertical exceedance: track and geometry, not rigidity

The seed's model is rigid too, so rigidity cannot be why rideq misses the GS vertical exceedance.
What the seed does not print is its track (Goel et al.'s constants) and its bogie spacing and
wheelbase.  Worst 5–10.5 Hz band ratio to the 4 h boundary at the c.g. with each:
""")

code(r"""
def worst_5_10(veh, trk, kmh=80.0, exposure="4 h", loc="cg"):
    ds = rideq.sweep(veh, trk, speed_kmh=[kmh], frequency=f, locations=[loc])
    keep = (ds.band >= 5.0) & (ds.band <= 10.5)
    cmp = compare_exposure(ds.band.values[keep],
                           ds.third_octave_rms.isel(speed=0).sel(location=loc,
                                                                 direction="z").values[keep],
                           direction="vertical", boundary="reduced comfort", exposure=exposure)
    return float(np.nanmax(cmp.ratio))

rows = [{"case": "German low", "worst ratio": worst_5_10(gs, "german-low")},
        {"case": "provisional Indian", "worst ratio": worst_5_10(gs, "indian")}]
geo = [worst_5_10(gs.with_changes(lb=lb, lw=lw_), "indian")
       for lb in (6.5, 7.3915, 8.5) for lw_ in (1.1, 1.448, 1.6)]
rows.append({"case": "provisional Indian, bogie centres 13-17 m x wheelbase 2.2-3.2 m (max)",
             "worst ratio": max(geo)})
rows.append({"case": "provisional Indian, flexible carbody (SENSITIVITY, placeholder 9 Hz)",
             "worst ratio": worst_5_10(gs.with_changes(flexible=1), "indian")})
rows.append({"case": "provisional Indian, floor over the pivot (second output)",
             "worst ratio": worst_5_10(gs, "indian", loc="front")})
for r in rows[:2]:
    print(f"GS 5-10.5 Hz, {r['case']}: published > 1 (exceeds) / rideq {r['worst ratio']:.2f}")
pd.DataFrame(rows).round(3)
""")

md(r"""
**Compared with the seed's conclusions** (at the c.g.).  GS vertical, exceedance 5–10.5 Hz: not
reproduced — the provisional Indian spectrum raises the worst band ratio six-fold, to 0.46 of the
boundary, and the geometry cannot raise it further; only carbody flexibility, which the seed
does not model, would (kept as a labelled sensitivity, not as the explanation: the likelier
cause is more short-wavelength content in the real track spectrum).  GS lateral near 4 Hz: not
reproduced with any c_BBF^y reading.  Rajdhani vertical at 1.1 Hz: bounce 1.15 Hz, agrees in
kind.  Rajdhani lateral near 2.5 Hz: reproduced with c_BBF^y read as 0.1 MN s/m.
""")

md(r"""
## 5. Time-domain cross-check (GS, 80 km/h, German low)

`rideq.simulate` runs the same LinearSystem over profiles synthesised from the same spectrum
(both paths turn the ORE cross-level angle into the height difference Δh = 2b·φ); its Welch PSD
and r.m.s. are compared with the frequency domain (issue 2's tolerances: r.m.s. within 3 %,
median Welch/PSD ratio 0.9–1.1).
""")

code(r"""
from rideq.response import frequency_response, response_psd
from rideq.simulate import simulate
from rideq.excitation import input_psd

trk = rideq.load_track("german-low")
V = 80 / 3.6
lin = gs.assemble(V, ["front", "cg"])
outs = ["carbody.front.z", "carbody.front.y", "carbody.cg.y"]
sim = simulate(lin, trk, duration=300.0, fs=200.0, outputs=outs, seed=7)
fg = np.arange(0.01, 40, 0.005)
rows = []
fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
for ax, o in zip(axes, outs):
    r = lin.outputs[[lin.output_index(o)]]
    def G(ff):
        H = frequency_response(lin, ff, rows=r)
        return response_psd(H, {k: input_psd(trk, k, ff, V) for k in H})[:, 0]
    fw, pw = sim.welch(o)
    sel = (fw >= 0.5) & (fw <= 20)
    rms_fd = np.sqrt(np.trapezoid(G(fg), fg))
    rows.append({"output": o, "rms time domain": sim.rms(o), "rms frequency domain": rms_fd,
                 "ratio": sim.rms(o) / rms_fd,
                 "median Welch/PSD 0.5-20 Hz": np.median(pw[sel] / G(fw[sel]))})
    ax.loglog(fw, pw, lw=0.8, label="simulated (Welch)")
    g = G(fg)
    ax.loglog(fg, np.where(g > 0, g, np.nan), lw=0.8, label="frequency domain")
    ax.set(xlim=(0.1, 20), ylim=(1e-6, 1), title=o, xlabel="frequency [Hz]")
axes[0].set_ylabel("PSD [(m/s²)²/Hz]")
axes[0].legend(fontsize=8)
fig.tight_layout()
pd.DataFrame(rows).round(4)
""")

md(r"""
## 6. Flexible carbody option

Off by default (the seed's carbody is rigid).  `flexible = 1` adds first vertical bending,
first torsion and first lateral bending with placeholder frequencies (9, 10, 12 Hz, 2 %,
[U]).  Cross-level excites the torsion, the vertical profile does not; alignment excites the
lateral bending.
""")

code(r"""
flex = gs.with_changes(flexible=1)
lin_f = flex.assemble(80 / 3.6)
ff = np.arange(0.5, 20, 0.05)
H = frequency_response(lin_f, ff, "displacement", rows=np.eye(lin_f.n)[5:8])
fig, ax = plt.subplots(figsize=(7, 3.4))
for k in ("vertical", "cross_level", "alignment"):
    for i, mname in enumerate(("bend_z1", "torsion1", "bend_y1")):
        amp = np.abs(H[k][:, i])
        if amp.max() > 1e-12:
            ax.loglog(ff, amp, label=f"{mname} / {k}")
ax.set(xlabel="frequency [Hz]", ylabel="|modal coordinate| per unit input", ylim=(1e-5, 10))
ax.legend(fontsize=7)
ds_f = rideq.sweep(flex, "german-low", speed_kmh=[80], frequency=f, locations=["front"],
                   comfort=False)
print("front floor rms with flexible carbody [m/s2]:",
      ds_f.rms.isel(speed=0).sel(location="front").round(3).values)
""")

md(r"""
## 7. Gravitational stiffness and Klingel's wavelength (closed forms)

`gravity_stiffness = 1` adds, per wheelset, the lateral gravitational stiffness Wλ/a and the
(destabilising) yaw stiffness −Wλa of the static axle load W; `roll_spin = 1` the roll-induced
spin creepage (off in the files: it cancels for a cone on a knife-edge rail).
""")

code(r"""
from rideq.vehicles.coach37 import axle_load
p = gs.params
W, lam, a = axle_load(p), p["conicity"], p["a"]
on, off = gs.assemble(10.0), gs.with_changes(gravity_stiffness=0).assemble(10.0)
iy, ipsi = on.dofs.index("wheelset1.y"), on.dofs.index("wheelset1.yaw")
dK = on.K - off.K
print(f"lateral: closed form W lambda/a = {W * lam / a:.1f} N/m / rideq {dK[iy, iy]:.1f} / "
      f"ratio {dK[iy, iy] / (W * lam / a):.6f}")
print(f"yaw: closed form -W lambda a = {-W * lam * a:.1f} N m/rad / rideq {dK[ipsi, ipsi]:.1f} / "
      f"ratio {dK[ipsi, ipsi] / (-W * lam * a):.6f}")
print(f"Klingel's kinematic wavelength 2 pi sqrt(r0 a / lambda) = "
      f"{2 * np.pi * np.sqrt(p['r0'] * a / lam):.3f} m (tests/vehicles/test_seed004.py checks a "
      "free wheelset's eigenvalues against it)")
""")

write("03_coach37.ipynb")
