"""HTML report of a calibration (``rideq calibrate --report``).

:func:`uncertainty_text` and :func:`effect_rows` are the display rules of a fitted
parameter's uncertainty: a 1-sigma in the parameter's own unit, or "not
identifiable" when the data do not constrain it.
"""

from __future__ import annotations

import math

import numpy as np

from .html import escape, figure_data_uri, html_page, html_table

__all__ = [
    "calibration_report",
    "calibration_console",
    "effect_rows",
    "parameter_unit",
    "uncertainty_text",
]

NOT_IDENTIFIABLE = "not identifiable"

#: Units of reported parameters that are not fitted themselves, by name ending.
_SUFFIX_UNITS = (
    ("_n_s_m", "N s/m"),
    ("_n_m", "N/m"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_m", "m"),
    ("_s", "s"),
    ("_ratio", "-"),
    ("_fraction", "-"),
)


def parameter_unit(effect: str, key: str) -> str:
    """Unit of a parameter of ``effect``: its fit unit, else read from its name's ending.

    Returns ``"-"`` for a dimensionless parameter, ``""`` when unknown.
    """
    spec = _fit_spec(effect, key)
    if spec is not None:
        return spec.unit
    if key in ("scale", "conicity"):
        return "-"
    return next((u for end, u in _SUFFIX_UNITS if key.endswith(end)), "")


def _fit_spec(effect: str, key: str):
    from ..effects import get_effect
    from ..errors import InputError

    try:
        return get_effect(effect).params.get(key)
    except InputError:
        return None


def uncertainty_text(value, sigma, unit: str = "", spec=None) -> str:
    """A parameter's 1-sigma as shown: ``"± 0.05 m"``, or ``"not identifiable (…)"``.

    Parameters
    ----------
    value : the parameter's value (in ``unit``)
    sigma : its linearised 1-sigma, in the same unit (None or NaN: not computed)
    unit : the unit (``"-"`` or ``""``: none shown)
    spec : the :class:`~rideq.effects.FitParam` it was fitted with, if any

    Notes
    -----
    A parameter fitted in log space (a positive magnitude, ``spec.log``; also
    every parameter without a spec) is not identifiable when σ (rounded as
    shown) > |value|: the
    1-sigma interval then reaches zero, so the data do not bound it away from
    "absent".  A parameter fitted linearly (a position) is not identifiable
    when σ exceeds a quarter of its admissible range (the ±σ interval covers
    half of it).  The sigma of a log-space fit is shown linearised, σ = value·σ_ln.
    """
    if sigma is None or not isinstance(sigma, int | float) or not math.isfinite(sigma):
        return "—"
    if not isinstance(value, int | float) or not math.isfinite(value):
        return "—"
    log = True if spec is None else bool(spec.log)
    # judged on the sigma as shown (2 significant digits), so a shown "± σ" never exceeds
    # the value shown beside it (4 significant digits)
    if log and float(f"{sigma:.2g}") > abs(value):
        return f"{NOT_IDENTIFIABLE} (σ {sigma:.2g} > value)"
    if not log and sigma > (spec.upper - spec.lower) / 4:
        return f"{NOT_IDENTIFIABLE} (σ {sigma:.2g} > ¼ of the range)"
    shown = "" if unit in ("", "-") else f" {unit}"
    return f"± {sigma:.2g}{shown}"


def effect_rows(
    effect: str,
    parameters: dict,
    uncertainty: dict,
    fixed=(),
    fitted: dict | None = None,
) -> list[list[str]]:
    """Rows ``[parameter, value, unit, 1-sigma]`` of an identified effect.

    Parameters
    ----------
    effect : the effect's name (for the units and fit specs)
    parameters : the reported parameters
    uncertainty : 1-sigma per fitted parameter, in its own unit
    fixed : parameters held fixed (shown as "fixed")
    fitted : the fitted parameters as the fit used them; a fitted parameter that
        is not among the reported ones (e.g. ``dip_fraction`` reported as
        ``dip_length_m``) gets its own row, marked "(fitted)", so every sigma is
        shown next to the value it belongs to
    """
    fixed = set(fixed)
    rows = []

    def row(key, value, label):
        unit = parameter_unit(effect, key)
        if not isinstance(value, float | int) or isinstance(value, bool):
            return [label, str(value), "", ""]
        if key in fixed:
            sig = "fixed"
        else:
            sig = uncertainty_text(value, uncertainty.get(key), unit, _fit_spec(effect, key))
        return [label, f"{value:.4g}", unit, sig]

    for k, v in parameters.items():
        rows.append(row(k, v, k))
    for k, v in (fitted or {}).items():
        if k not in parameters and k in uncertainty:
            rows.append(row(k, v, f"{k} (fitted)"))
    return rows


def _spectrum_figure(sp: dict, result) -> str:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    f, S = sp["frequency"], sp["measured"]
    sig = sp["sigma_db"]
    lo, hi = S * 10 ** (-1.645 * sig / 10), S * 10 ** (1.645 * sig / 10)
    fig, (a1, a2) = plt.subplots(
        2, 1, figsize=(8.5, 6.2), sharex=True, gridspec_kw={"height_ratios": [2.2, 1]}
    )
    a1.fill_between(f, lo, hi, color="0.85", label="measured, 90 % confidence")
    a1.loglog(f, S, "k-", lw=0.9, label="measured")
    a1.loglog(f, sp["baseline"], "C0--", lw=1.0, label="model before (nuisances fitted)")
    a1.loglog(f, sp["after"], "C3-", lw=1.1, label="model after")
    a1.set_ylabel("PSD [(m/s²)²/Hz]" if not sp.get("bands") else "band power [(m/s²)²]")
    a1.legend(fontsize=8)
    a1.set_title(sp["name"])
    rb = 10 * np.log10(S / sp["baseline"])
    ra = 10 * np.log10(S / sp["after"])
    a2.semilogx(f, rb, "C0-", lw=0.8, label="before")
    a2.semilogx(f, ra, "C3-", lw=0.9, label="after")
    a2.fill_between(f, -1.645 * sig, 1.645 * sig, color="0.85", label="90 % estimation band")
    a2.axhline(0, color="k", lw=0.5)
    a2.set_ylabel("residual [dB]")
    a2.set_xlabel("frequency [Hz]")
    a2.legend(fontsize=8)
    return figure_data_uri(fig)


def calibration_report(result, path=None) -> str:
    """Render the report; write it to ``path`` if given. Returns the HTML text."""
    d = result.as_dict()
    summary = html_table(
        ["model", "log-spectral distance [dB]", "weighted r.m.s. error [-]"],
        [
            [
                "before (declared model)",
                d["error_before"]["log_spectral_db"],
                d["error_before"]["weighted_rms_rel"],
            ],
            ["after", d["error_after"]["log_spectral_db"], d["error_after"]["weighted_rms_rel"]],
            ["estimation noise floor", d["noise_floor_db"], ""],
        ],
    )
    figs = "".join(
        f"<figure><img alt='spectra' src='{_spectrum_figure(sp, result)}'>"
        "<figcaption>Measured PSD with its χ² 90 % band, model before and after, and the "
        "dB residual.</figcaption></figure>"
        for sp in result.spectra
    )
    html = html_page(
        f"rideq calibration: {d['vehicle']}",
        [
            (
                "Result",
                _result_html(d, result)
                + summary
                + f"<p>Track level factor {d['track_level']:.3g}, track-shape slope "
                f"{d['track_slope_db_per_octave']:+.2f} dB/octave; band "
                + ", ".join(f"{b[0]:.3g}–{b[1]:.3g} Hz" for b in result.bands)
                + (f" ({escape(d['band_reason'])})" if d["band_reason"] else "")
                + f"; speeds {result.speeds_kmh} km/h.</p>",
            ),
            ("Measured vs model", figs),
            ("Residual features (declared model)", _features_html(d, result)),
            ("Candidates", _candidates_html(d)),
        ],
        subtitle="Measurements: " + ", ".join(result.measurements),
    )
    if path is not None:
        from .._fileio import write_text_atomic

        write_text_atomic(path, html)
    return html


def _identified_html(d: dict, result) -> str:
    """The identified effects, each with its parameter table (verdict ``effect``)."""
    out = ""
    # documents written before the effects list (one effect) render the same way
    eff = d["effect"]
    effs = d.get("effects", [eff] if eff else [])
    objs = getattr(result, "effects", [result.effect] if eff else [])
    for i, (e, c) in enumerate(zip(effs, objs, strict=True)):
        head = (
            f" — ΔBIC {e['delta_ic']:.1f}, log-spectral distance after this step "
            f"{e['error_after']['log_spectral_db']:.2f} dB"
            if "error_after" in e
            else ""
        )
        out += (
            f"<p>Identified effect{'' if i == 0 else ' (on top of the above)'}: "
            f"<b>{escape(e['name'])}</b>{head}</p>"
            + html_table(
                ["parameter", "value", "unit", "1-sigma (own unit)"],
                effect_rows(e["name"], e["parameters"], e["uncertainty"], c.fixed_keys, c.raw),
            )
        )
    return out


def _result_html(d: dict, result) -> str:
    """Verdict, identified effects or best candidate, artefacts, what remains."""
    from ..measure.calibrate import VERDICTS

    verdict = f"<p>Verdict: <b>{escape(d['verdict'])}</b> — {escape(VERDICTS[d['verdict']])}.</p>"
    chosen = _identified_html(d, result)
    if d["effect"]:
        chosen += (
            "<p class='note'>1-sigma linearised from the fit's Jacobian (octave-weighted, "
            "correlated lines accounted for); “not identifiable”: the data do not constrain "
            "the parameter (σ larger than its value).</p>"
        )
    elif d["candidates"] and d["verdict"] == "unexplained":
        c = d["candidates"][0]
        chosen += (
            f"<p>Best candidate — does not explain the record: <b>{escape(c['name'])}</b> "
            f"({escape(c.get('why_not', ''))})</p>"
        )
    else:
        chosen += "<p><b>No effect is significant.</b></p>"
    if d.get("artefacts"):
        chosen += (
            "<p>Instrument artefacts (excluded from the fit where stated): "
            + "; ".join(escape(_artefact_text(a)) for a in d["artefacts"])
            + "</p>"
        )
    if d["remaining_features"]:
        chosen += (
            "<p>Residual features that remain: "
            + "; ".join(
                f"{r['frequency_hz']:.2f} Hz {r['height_db']:+.1f} dB"
                + {None: "", True: " (scales with speed)", False: " (fixed in frequency)"}[
                    r["scales_with_speed"]
                ]
                for r in d["remaining_features"]
            )
            + "</p>"
        )
    chosen = verdict + chosen
    if d["not_applicable"]:
        chosen += (
            "<p class='note'>Not applicable to this vehicle/record: "
            + "; ".join(
                f"{escape(_variant(x))} ({escape(x['reason'])})" for x in d["not_applicable"]
            )
            + "</p>"
        )
    return chosen


def _features_html(d: dict, result) -> str:
    """The declared model's residual features per measurement, and speed-scaling families."""
    feats = "".join(
        f"<p>{escape(m)}: level {ft['level_db']:+.2f} dB, slope {ft['slope_db_per_octave']:+.2f} "
        f"dB/octave, peaks {[round(p['frequency_hz'], 2) for p in ft['peaks']]}, dips "
        f"{[round(p['frequency_hz'], 2) for p in ft['dips']]} Hz</p>"
        for m, ft in zip(result.measurements, d["residual_features"], strict=True)
    )
    fam = d["speed_scaling_families"]
    if fam:
        feats += (
            "<p>Peaks scaling with speed (periodic track?): "
            + ", ".join(f"λ = {x['wavelength_m']:.2f} m" for x in fam)
            + "</p>"
        )
    return feats


def _candidates_html(d: dict) -> str:
    """The table of every candidate fitted, with how a candidate is kept."""
    cands = html_table(
        ["candidate", "ΔBIC vs no effect", "LSD after [dB]", "parameters"],
        [
            [
                c["name"],
                f"≤ {c['delta_ic']:.4g}" if c.get("fit_stopped") else c["delta_ic"],
                c["log_spectral_db"],
                ", ".join(
                    f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in c["parameters"].items()
                ),
            ]
            for c in d["candidates"]
        ],
    )
    return (
        cands + "<p class='note'>BIC with the track level, a track-shape slope and a "
        "white sensor-noise floor fitted in every hypothesis; an effect is kept "
        "when it lowers the BIC by more than 10, and reported when the model with it "
        "is consistent with the measurement (deviance goodness-of-fit test"
        + _gof_text(d.get("goodness_of_fit"))
        + "). ≤: a fit stopped once it could no longer become significant or come "
        "within 2 of the best candidate's BIC — its ΔBIC is an upper bound.</p>"
    )


def _gof_text(g) -> str:
    return f", p = {g['p_value']:.3g} against {g['alpha']:g}" if g else ""


def _par_text(k, v, unc: dict, fixed: set, effect: str = "") -> str:
    """``"mass_kg = 3336 ± 66 kg"`` on the console, by the report's rules
    (:func:`uncertainty_text`: the parameter's own unit, "not identifiable" when the
    data do not constrain it)."""
    if not isinstance(v, float):
        return f"{k} = {v}"
    if k in fixed:
        return f"{k} = {v:.4g} (fixed)"
    u = unc.get(k)
    if u is None or not np.isfinite(u):
        return f"{k} = {v:.4g}"
    unit = parameter_unit(effect, k) if effect else ""
    return f"{k} = {v:.4g} {uncertainty_text(v, u, unit, _fit_spec(effect, k) if effect else None)}"


def calibration_console(result) -> list[str]:
    """The console lines of ``rideq calibrate``.

    Under ``effect`` the kept effects are "identified", each with parameters,
    1σ and the error after that step; otherwise the best candidate is printed
    as "best candidate — does not explain the record" with why it fails."""
    from ..measure.calibrate import VERDICTS

    d = result.as_dict()
    b, a = d["error_before"], d["error_after"]
    used = result.bands[0]
    out = [
        f"{', '.join(result.measurements)}: {result.vehicle} at {result.speeds_kmh} km/h, band "
        f"{used[0]:g}-{used[1]:g} Hz"
    ]
    if result.band_reason:
        out.append(f"  band narrowed: {result.band_reason}")
    for art in d["artefacts"]:
        out.append("  artefact: " + _artefact_text(art))
    out.append(
        f"  error before: log-spectral {b['log_spectral_db']:.2f} dB, weighted r.m.s. "
        f"{100 * b['weighted_rms_rel']:.1f} %"
    )
    out.append(
        f"  error after:  log-spectral {a['log_spectral_db']:.2f} dB, weighted r.m.s. "
        f"{100 * a['weighted_rms_rel']:.1f} %   (estimation noise {d['noise_floor_db']:.2f} dB)"
    )
    for i, (e, c) in enumerate(zip(d["effects"], result.effects, strict=True)):
        pars = ", ".join(
            _par_text(k, v, e["uncertainty"], set(c.fixed_keys), e["name"])
            for k, v in e["parameters"].items()
        )
        step = e["error_after"]["log_spectral_db"]
        out.append(
            f"  identified{'' if i == 0 else ' on top'}: {e['name']} ({pars}); "
            f"dBIC {e['delta_ic']:.1f}, LSD after {step:.2f} dB"
        )
        for alt in e.get("indistinguishable", []):  # only what differs from the reported one
            alt_text = ", ".join(
                f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                for k, v in alt.items()
                if v != e["parameters"].get(k)
            )
            out.append(f"    as good (not told apart by the data): {alt_text}")
    if d["verdict"] != "effect" and d["candidates"]:
        c = d["candidates"][0]
        pars = ", ".join(
            f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
            for k, v in c["parameters"].items()
        )
        out.append(f"  best candidate - does not explain the record: {c['name']} ({pars})")
        if c.get("why_not"):
            out.append(f"    why: {c['why_not']}")
    out.append(
        f"  track shape: level x{d['track_level']:.3g}, slope "
        f"{d['track_slope_db_per_octave']:+.2f} dB/octave"
    )
    g = d["goodness_of_fit"]
    out.append(
        f"  goodness of fit: p = {g['p_value']:.3g} (no effect: {g['p_value_no_effect']:.3g}; "
        f"consistent when p >= {g['alpha']:g})"
    )
    out.append(f"  verdict: {d['verdict']} - {VERDICTS[d['verdict']]}")
    for ft in d["remaining_features"]:
        sc = {None: "", True: ", scales with speed", False: ", fixed in frequency"}
        out.append(
            f"    remaining: {ft['frequency_hz']:.2f} Hz {ft['height_db']:+.1f} dB"
            f"{sc[ft['scales_with_speed']]}"
        )
    if d["not_applicable"]:
        out.append("  not applicable: " + ", ".join(_variant(x) for x in d["not_applicable"]))
    for c in d["candidates"][:4]:
        top = f" (on top of {'+'.join(c['on_top_of'])})" if c["on_top_of"] else ""
        out.append(
            f"    {c['name']:<24} dBIC {_bound(c)}{c['delta_ic']:7.1f}   "
            f"LSD {c['log_spectral_db']:.2f} dB{top}"
        )
    return out


def _bound(c: dict) -> str:
    """The mark before a stopped fit's ΔBIC (an upper bound): "<=", else blanks."""
    return "<=" if c.get("fit_stopped") else "  "


def _artefact_text(a: dict) -> str:
    """One line naming an instrument artefact."""
    where = f" [{a['measurement']}]" if a.get("measurement") else ""
    if a["kind"] == "line":
        txt = f"line at {a['frequency_hz']:.4g} Hz ({a['source']})"
        if a.get("readings"):
            txt += "; readings: " + " or ".join(a["readings"])
        return txt + (", excluded from the fit" if a.get("excluded") else "") + where
    if a["kind"] == "clipping":
        ex = ", clipped segments left out" if a.get("excluded") else ""
        return f"clipping: {100 * a['fraction']:.2g} % of samples on the extreme values{ex}{where}"
    if a["kind"] == "dc_offset":
        return f"DC offset {a['value_m_s2']:.3g} m/s² (removed per segment){where}"
    if a["kind"] == "drift":
        return f"drift {a['change_m_s2']:+.3g} m/s² over the record (detrended per segment){where}"
    return f"{a['kind']}{where}"


def _variant(entry: dict) -> str:
    """An effect of the not-applicable list with its variant, e.g.
    ``suspension_damping[element=secondary_lateral]``."""
    v = entry.get("variant") or {}
    return entry["name"] + ("[" + ", ".join(f"{k}={x}" for k, x in v.items()) + "]" if v else "")
