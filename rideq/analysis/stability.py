"""What is unstable or doubtful in a result, in words the user reads.

An unstable speed is described by what is unstable — which modes, at what
frequency, with what real part Re λ — and called *hunting* only for a creep
mode of a model with wheel–rail creep (linear creep acts in the lateral plane
only, so a vertical model is never hunting).  :func:`sweep_flags` lists every
flag of a sweep Dataset (unstable, undecidable, undamped, inaccurate,
unresolved) with a one-letter mark for the table rows; the CLI prints them on
stderr and under the table, the HTML report in its warnings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "has_creep",
    "is_creep_mode",
    "unstable_modes",
    "describe_instability",
    "Flag",
    "sweep_flags",
]


#: DOF kinds of the lateral plane, the only one linear wheel-rail creep acts in
_LATERAL_DOFS = ("y", "yaw", "roll")


def has_creep(vehicle) -> bool:
    """True if the vehicle's model has linear wheel-rail creep elements."""
    from ..model.creep import KalkerCreep

    return any(isinstance(e, KalkerCreep) for e in vehicle.model().elements)


def is_creep_mode(modes, index: int, creep: bool) -> bool:
    """True for a mode of a creep model whose kinetic energy is mostly lateral-plane
    (y, yaw, roll): the kind of mode linear creep can destabilise (hunting)."""
    if not creep:
        return False
    share = sum(
        float(modes.shares[index, j])
        for j, d in enumerate(modes.dofs)
        if d.rsplit(".", 1)[-1] in _LATERAL_DOFS
    )
    return share > 0.5


def unstable_modes(vehicle, speed: float) -> list[dict]:
    """The modes of ``vehicle`` with Re λ ≥ 0 at ``speed`` [m/s], most unstable first.

    Returns
    -------
    list of dict
        ``frequency`` (damped, [Hz]), ``real`` (Re λ [1/s]), ``label`` (dominant
        DOFs), ``hunting`` (a creep mode of a model with creep, see
        :func:`is_creep_mode`).  Empty if no eigenvalue has Re λ ≥ 0 (a speed
        flagged unstable within the numerical tolerance of the check).
    """
    from .eigen import modal_analysis

    res = modal_analysis(vehicle.assemble(float(speed)))
    creep = has_creep(vehicle)
    order = np.argsort(-res.eigenvalues.real)
    return [
        {
            "frequency": float(res.damped_frequency[i]),
            "real": float(res.eigenvalues[i].real),
            "label": res.labels[i],
            "hunting": is_creep_mode(res, int(i), creep),
        }
        for i in order
        if res.eigenvalues[i].real >= 0
    ]


def describe_instability(vehicle, speeds_kmh, limit: int = 3) -> str:
    """One sentence on what is unstable at the lowest of ``speeds_kmh``: which modes
    (frequency, dominant DOFs, Re λ) and, only for creep modes, that it is hunting."""
    speeds = [float(v) for v in speeds_kmh]
    at = ", ".join(f"{v:g}" for v in speeds)
    try:
        modes = unstable_modes(vehicle, min(speeds) / 3.6)
    except Exception as exc:  # noqa: BLE001  (the description must not hide the flag)
        return f"linearly unstable at {at} km/h (the unstable modes could not be analysed: {exc})"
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


@dataclass(frozen=True)
class Flag:
    """A flag of a sweep: ``mark`` (one letter for table rows), ``rows`` (bool per
    speed, which rows it marks) and ``text`` (one sentence)."""

    mark: str
    rows: np.ndarray
    text: str


def _kmh(values) -> str:
    return ", ".join(f"{v:g}" for v in np.round(np.asarray(values, dtype=float), 3))


def sweep_flags(ds, vehicle=None) -> list[Flag]:
    """Every flag of a sweep Dataset, most serious first.

    Parameters
    ----------
    ds : sweep Dataset (``stable``; ``accurate``, ``residual`` and the attrs
        ``undamped_modes_hz``, ``unresolved_modes_hz`` where the engine writes them)
    vehicle : the sweep's Vehicle, to say which modes are unstable (None: not said)

    Returns
    -------
    list of Flag
        ``U`` linearly unstable, ``?`` stability undecidable, ``D`` undamped mode
        (PSD peak unbounded, grid-dependent), ``A`` failed accuracy check, ``R``
        modes narrower than the frequency step.
    """
    kmh = np.asarray(ds.speed_kmh.values, dtype=float)
    stable = np.asarray(ds.stable.values, dtype=bool)
    has_acc = "accurate" in ds.variables
    acc = np.asarray(ds["accurate"].values, dtype=bool) if has_acc else np.ones_like(stable)
    out: list[Flag] = []
    unstable = ~stable & acc
    if unstable.any():
        text = (
            describe_instability(vehicle, kmh[unstable])
            if vehicle is not None
            else f"linearly unstable at {_kmh(kmh[unstable])} km/h"
        )
        out.append(Flag("U", unstable, text + "; those speeds are NaN (stable = False)"))
    undecided = ~stable & ~acc
    if undecided.any():
        out.append(
            Flag(
                "?",
                undecided,
                f"stability undecidable at {_kmh(kmh[undecided])} km/h: eigenvalues with "
                "Re > 0 lie within their numerical error (extreme parameters?); NaN",
            )
        )
    # the error bound (files written before it carry the residual and its limit)
    key = "error_bound" if "error_bound" in ds.variables else "residual"
    attrs = ds["accurate"].attrs if has_acc else {}
    limit = float(attrs.get("error_bound_limit", attrs.get("residual_limit", np.inf)))
    residual = (
        np.asarray(ds[key].values, dtype=float) if key in ds.variables else np.zeros(kmh.size)
    )
    failed = stable & ~acc
    undamped = str(ds.attrs.get("undamped_modes_hz", "")).strip()
    if undamped:
        rows = failed & ~(residual > limit) if has_acc else stable
        out.append(
            Flag(
                "D",
                rows,
                f"undamped mode(s) at {undamped} Hz: the PSD there is unbounded and its "
                "value depends on the frequency grid"
                + (
                    "; those speeds are NaN (accurate = False)"
                    if has_acc
                    else "; the values marked D change with --df: do not use them"
                ),
            )  # fmt: skip
        )
    bad = failed & (residual > limit)
    if bad.any():
        out.append(
            Flag(
                "A",
                bad,
                f"the solve failed its accuracy check at {_kmh(kmh[bad])} km/h (error bound "
                f"up to {np.nanmax(residual[bad]):.1e} > {limit:g}: extreme "
                "parameters?); NaN (accurate = False)",
            )
        )
    unresolved = str(ds.attrs.get("unresolved_modes_hz", "")).strip()
    if unresolved:
        out.append(
            Flag(
                "R",
                np.zeros(kmh.size, dtype=bool),
                f"mode(s) at {unresolved} Hz are narrower than the frequency step: their "
                "peaks are under-resolved; refine --df",
            )
        )
    return out
