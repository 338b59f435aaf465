"""Stability in words: the sentences for the terminal and the report.

The numbers are :mod:`rideq.analysis.stability`'s (unstable modes, sweep flags as
data, the memoised hunting speed, stability under every documented reading); this
module only words them: :func:`flag_text` (one sentence per sweep flag),
:func:`describe_instability` (which modes are unstable, and *hunting* only for a
creep mode), :func:`choice_lines` and :func:`stability_note` (a result that
hinges on a documented modelling choice, shown both ways), :func:`reading_result_text`
and :func:`short_reading` (one reading's result, and the short name a table cell or a
figure label gives it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..analysis.stability import stability_by_choice, sweep_flags, unstable_modes

__all__ = [
    "describe_instability",
    "flag_text",
    "flag_lines",
    "choice_lines",
    "stability_note",
    "reading_result_text",
    "short_reading",
]


def _kmh(values) -> str:
    return ", ".join(f"{v:g}" for v in np.round(np.asarray(values, dtype=float), 3))


def _instability_words(speeds, modes, error, limit: int = 3) -> str:
    at = _kmh(speeds)
    if error is not None:
        return f"linearly unstable at {at} km/h (the unstable modes could not be analysed: {error})"
    if modes is None:
        return f"linearly unstable at {at} km/h"
    if not modes:
        return (
            f"unstable at {at} km/h by the solver's tolerance, though no eigenvalue has "
            "Re > 0 at the lowest of them (marginal stability: extreme parameters?)"
        )
    parts = [
        f"{m['frequency']:.3g} Hz {m['label']} (Re = {m['real']:+.3g} 1/s"
        + (", hunting)" if m["hunting"] else ")")
        for m in modes[:limit]
    ]
    more = f" and {len(modes) - limit} more" if len(modes) > limit else ""
    return (
        f"linearly unstable at {at} km/h; at {min(speeds):g} km/h the unstable mode"
        f"{'s are' if len(modes) > 1 else ' is'} " + "; ".join(parts) + more
    )


def describe_instability(vehicle, speeds_kmh, limit: int = 3) -> str:
    """One sentence on what is unstable at the lowest of ``speeds_kmh``: which modes
    (frequency, dominant DOFs, Re λ) and, only for creep modes, that it is hunting."""
    speeds = [float(v) for v in speeds_kmh]
    try:
        modes, error = unstable_modes(vehicle, min(speeds) / 3.6), None
    except Exception as exc:  # noqa: BLE001  (the description must not hide the flag)
        modes, error = None, exc
    return _instability_words(speeds, modes, error, limit)


def flag_text(flag) -> str:
    """The sentence of one :class:`rideq.analysis.stability.Flag`."""
    d = flag.data
    at = _kmh(d.get("speeds_kmh", ()))
    if flag.kind == "unstable":
        words = _instability_words(d["speeds_kmh"], d.get("modes"), d.get("error"))
        return words + "; those speeds are NaN (stable = False)"
    if flag.kind == "undecidable":
        return (
            f"stability undecidable at {at} km/h: eigenvalues with Re > 0 lie within their "
            "numerical error (extreme parameters?); NaN"
        )
    if flag.kind == "undamped":
        tail = (
            "; those speeds are NaN (accurate = False)"
            if d.get("accurate_checked", True)
            else "; the values marked D change with --df: do not use them"
        )
        return (
            f"undamped mode(s) at {d['modes_hz']} Hz: the PSD there is unbounded and its "
            "value depends on the frequency grid" + tail
        )
    if flag.kind == "inaccurate":
        return (
            f"the solve failed its accuracy check at {at} km/h (PSD error bound up to "
            f"{d['error_bound']:.1e} > {d['limit']:g}: extreme parameters?); NaN "
            "(accurate = False)"
        )
    if flag.kind == "unresolved":
        return (
            f"mode(s) at {d['modes_hz']} Hz are narrower than the frequency step: their "
            "peaks are under-resolved; refine --df"
        )
    if flag.kind == "unexcited":
        return (
            f"no track input on the frequency band at {at} km/h (the spectrum's wavelength "
            "range maps outside the grid there): no comfort result, NaN (excited = False)"
        )
    raise ValueError(f"unknown flag kind {flag.kind!r}")


def flag_lines(ds, vehicle=None) -> list[tuple[object, str]]:
    """(flag, sentence) for every flag of a sweep Dataset (:func:`sweep_flags`)."""
    return [(fl, flag_text(fl)) for fl in sweep_flags(ds, vehicle)]


def reading_result_text(r: dict) -> str:
    """The result of one reading in words: where it hunts, or that it does not in its scan."""
    if math.isfinite(r["speed_kmh"]):
        return f"hunts at {r['speed_kmh']:.1f} km/h ({r['frequency_hz']:.2f} Hz, {r['label']})"
    lo, hi = r["scan_kmh"]
    return f"no linear instability in {lo:.0f}–{hi:.0f} km/h"


def short_reading(reading: str, others: Sequence[str]) -> str:
    """``"series (rail node under each wheel)"`` → ``"series"`` when that stays unique."""
    short = str(reading).split(" (", 1)[0].strip()
    clash = [o for o in others if str(o).split(" (", 1)[0].strip() == short]
    return short if short and len(clash) == 1 else str(reading)


def choice_lines(results: list[dict]) -> list[str]:
    """One line per choice whose readings disagree on stability, naming both results.

    ``results`` as :func:`rideq.analysis.stability.stability_by_choice` returns them.
    Choices whose readings agree (both stable, or critical speeds within 1 %) give
    a line saying the result does not depend on them.
    """
    lines = []
    by: dict[str, list[dict]] = {}
    for r in results:
        by.setdefault(r["parameter"], []).append(r)
    for param, rs in by.items():
        title, source = rs[0]["title"], rs[0]["source"]
        speeds = [r["speed_kmh"] for r in rs]
        finite = [v for v in speeds if math.isfinite(v)]
        agree = (not finite) or (len(finite) == len(speeds) and max(finite) <= 1.01 * min(finite))
        parts = "; ".join(
            f"{r['reading']}{' [used]' if r['used'] else ''}: {reading_result_text(r)}" for r in rs
        )
        if agree:
            lines.append(f"Stability does not depend on the {title} ({param}): {parts}.")
        else:
            lines.append(
                f"Stability depends on a modelling choice, the {title} ({param}; "
                f"{source}): {parts}."
            )
    return lines


def stability_note(vehicle, speeds=None) -> list[str]:
    """Lines for the terminal: the stability result under every documented reading.

    Empty when the vehicle has no such choice (or no lateral dynamics); otherwise
    one line per choice (:func:`choice_lines`), prefixed ``"note: "``.
    """
    return [f"note: {ln}" for ln in choice_lines(stability_by_choice(vehicle, speeds))]
