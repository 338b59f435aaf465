"""Coupled vertical–lateral 37-DOF coach (family ``coach37``), after seed 004.

Sharma (2014) models an Indian Railways ICF coach as nine rigid bodies with
37 DOFs.  rideq assembles it with the generic assembler (bodies, points,
spring–dampers, contacts and :class:`~rideq.model.KalkerCreep`), never a
hand-written 37×37 matrix.

DOFs (names ``body.dof``)
-------------------------
* ``carbody``: y, z, roll, pitch, yaw                          (5)
* ``bolster1``, ``bolster2`` (front, rear): y, z, roll         (2 × 3)
* ``bogie1``, ``bogie2`` (frames): y, z, roll, pitch, yaw      (2 × 5)
* ``wheelset1`` … ``wheelset4`` (1 leads): y, z, roll, yaw     (4 × 4)

With the series lateral-track option each wheel adds a lateral rail node
(``rail<j>_left.y``, ``rail<j>_right.y``): 45 DOFs.  With the flexible
carbody option the carbody adds ``bend_z1``, ``torsion1``, ``bend_y1``.

Geometry (vehicle coordinates: x forward from the carbody centre, y left, z up
from the carbody centre of gravity)
-------------------------------------------------------------------------
Bogie pivots at x = ±l_b, wheelsets at ±l_b ± l_w.  Heights follow the seed's
vertical offsets: bolster c.g. at −z12, bogie-frame c.g. at −(z12 + z24),
wheelset axle at −(z12 + z24 + z46), rail level r₀ lower.

Elements (per side, s = ±1)
---------------------------
* carbody–bolster at y = ±t_C: vertical k_CB^z, c_CB^z and lateral k_CB^y,
  c_CB^y, lateral ones at the bolster c.g. height;
* bolster–bogie frame at ±t_B: vertical n_s·k_BBF^z, c_BBF^z; lateral
  k_BBF^y, c_BBF^y at the frame c.g. height;
* bogie frame–wheelset at ±t_W: vertical n_p·k_BFWA^z, n_p·c_BFWA^z; lateral
  k_BFWA^y, c_BFWA^y at the axle height; longitudinal k_BFWA^x, c_BFWA^x (not
  printed, decision (c)) at the frame c.g. height, so that they act on yaw
  only (the wheelsets have no longitudinal DOF);
* wheel–rail, at each wheel (x_j, ±a, rail level): vertical track spring and
  damper, eqs (3)–(4) of the seed, 1/k = 1/k_W + 1/k_SL + 1/k_S + 1/k_SS (and
  likewise c), to the rail height z_v ± Δh/2 (inputs ``vertical`` and
  ``cross_level`` as a height difference, left minus right);
* lateral: linear Kalker creep (:mod:`rideq.model.creep`) with, when
  ``gravity_stiffness = 1``, the gravitational stiffnesses Wλ/a (lateral) and
  −Wλa (yaw) of the static axle load W on coned wheels, and, when
  ``roll_spin = 1``, the roll-induced spin creepage (off by default: for a
  cone on a knife-edge rail it cancels), plus the lateral
  track flexibility of eqs (5)–(6), 1/k = Σ 1/k_i^y, in one of two readings
  (decision (b), parameter ``lateral_track``):

  - ``0`` literal (the seed's default): a lateral spring–damper from the
    contact point straight to the rail input, in parallel with creep, the
    rail in the creep law being the input itself;
  - ``1`` series: the rail under each wheel is a node of effective lateral
    mass ``m_rail`` tied to the input by that spring–damper; creep acts
    between the wheel and the node.

Decision (a), the "½ part / ¼ part" of the seed's nomenclature: a ½-part
value is one side's connection (the bogie or bolster has one on each side).
A ¼-part value (k_BBF^z, k_BFWA^z, c_BFWA^z) is one of four equal parts;
``n_secondary`` and ``n_primary`` give how many of them act at one modelled
side connection of the secondary and of one wheelset's primary.  The
vehicle files record which reading they use.

Outputs: floor points at height ``h_floor`` above the carbody c.g. (decision
(d)): ``front`` (over the leading pivot, seed 004's sensor), ``centre``,
``rear``, and ``cg`` (the c.g. itself, where the seed computes).  Lateral
outputs include the roll (−roll·z) and yaw (yaw·x) contributions, vertical
ones pitch and roll.

Flexible carbody (``flexible = 1``): first vertical bending (free–free beam,
modal mass m_c), first torsion (twist θ(s) = √2·sin(πs/L), vertical
displacement θ·y, modal mass I_Cx) and first lateral bending (free–free beam
in y), frequencies ``mode_frequencies`` [Hz], damping ``mode_damping``.  The
torsion shape moves points vertically only (the assembler's modes have one
direction); its lateral component −θ·z is not modelled.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..model import (
    LATERAL_GAINS,
    Body,
    Contact,
    KalkerCreep,
    Mode,
    Model,
    SpringDamper,
    add_rail_node,
    beam_mode,
)
from .families import Family, Geometry, Param, register_family

__all__ = [
    "COACH37",
    "GRAVITY",
    "build",
    "series",
    "track_values",
    "axle_load",
    "heights",
    "wheel_positions",
    "carbody_modes",
    "CBBFY_PRINTED",
    "CBBFY_MISPRINT_READING",
    "misprint_reading",
]

GRAVITY = 9.80665  # m/s², standard gravity

#: Secondary lateral damping per side as printed in seed 004 Table 3 [N s/m].
CBBFY_PRINTED = 1.0e6
#: The reading of that value as a misprint that fits the seed's lateral statements
#: best (decision (e), recorded in ``icf_gs.toml`` / ``rajdhani.toml``) [N s/m].
CBBFY_MISPRINT_READING = 1.0e5

_FLAG = "nonnegative"

PARAMS = {
    # masses and inertias
    "mc": Param("kg", "carbody mass"),
    "Icx": Param("kg m2", "carbody roll inertia"),
    "Icy": Param("kg m2", "carbody pitch inertia"),
    "Icz": Param("kg m2", "carbody yaw inertia"),
    "mB": Param("kg", "bolster mass"),
    "IBx": Param("kg m2", "bolster roll inertia"),
    "IBy": Param("kg m2", "bolster pitch inertia (no pitch DOF; recorded only)", False, _FLAG),
    "IBz": Param("kg m2", "bolster yaw inertia (no yaw DOF; recorded only)", False, _FLAG),
    "mBF": Param("kg", "bogie frame mass"),
    "IBFx": Param("kg m2", "bogie frame roll inertia"),
    "IBFy": Param("kg m2", "bogie frame pitch inertia"),
    "IBFz": Param("kg m2", "bogie frame yaw inertia"),
    "mw": Param("kg", "wheelset mass"),
    "IWx": Param("kg m2", "wheelset roll inertia"),
    "IWy": Param("kg m2", "wheelset spin inertia (no DOF; recorded only)", False, _FLAG),
    "IWz": Param("kg m2", "wheelset yaw inertia"),
    # carbody–bolster (side bearers), per side
    "kCBz": Param("N/m", "carbody–bolster vertical stiffness per side (½ part)"),
    "kCBy": Param("N/m", "carbody–bolster lateral stiffness per side (½ part)"),
    "cCBz": Param("N s/m", "carbody–bolster vertical damping per side (½ part)", kind=_FLAG),
    "cCBy": Param("N s/m", "carbody–bolster lateral damping per side (½ part)", kind=_FLAG),
    # secondary (bolster–bogie frame)
    "kBBFz": Param("N/m", "bolster–frame vertical stiffness, ¼ part"),
    "kBBFy": Param("N/m", "bolster–frame lateral stiffness per side (½ part)"),
    "cBBFz": Param("N s/m", "bolster–frame vertical damping per side (½ part)", kind=_FLAG),
    "cBBFy": Param("N s/m", "bolster–frame lateral damping per side (½ part)", kind=_FLAG),
    "n_secondary": Param("-", "¼ parts of k_BBF^z acting at one side connection", kind="int"),
    # primary (bogie frame–wheelset)
    "kBFWAz": Param("N/m", "frame–wheelset vertical stiffness, ¼ part"),
    "kBFWAy": Param("N/m", "frame–wheelset lateral stiffness per side of a wheelset (½ part)"),
    "cBFWAz": Param("N s/m", "frame–wheelset vertical damping, ¼ part", kind=_FLAG),
    "cBFWAy": Param("N s/m", "frame–wheelset lateral damping per side (½ part)", kind=_FLAG),
    "n_primary": Param("-", "¼ parts of k_BFWA^z, c_BFWA^z at one side of a wheelset", kind="int"),
    "kBFWAx": Param("N/m", "frame–wheelset longitudinal stiffness per side (not in the seed)"),
    "cBFWAx": Param("N s/m", "frame–wheelset longitudinal damping per side", kind=_FLAG),
    # track, per wheel, eqs (3)-(6) of seed 004
    "kWz": Param("N/m", "wheel (contact) vertical stiffness"),
    "kSLz": Param("N/m", "sleeper vertical stiffness"),
    "kSz": Param("N/m", "soil (ballast) vertical stiffness"),
    "kSSz": Param("N/m", "subsoil vertical stiffness"),
    "cWz": Param("N s/m", "wheel vertical damping"),
    "cSLz": Param("N s/m", "sleeper vertical damping"),
    "cSz": Param("N s/m", "soil vertical damping"),
    "cSSz": Param("N s/m", "subsoil vertical damping"),
    "kWy": Param("N/m", "wheel (contact) lateral stiffness"),
    "kSLy": Param("N/m", "sleeper lateral stiffness"),
    "kSy": Param("N/m", "soil lateral stiffness"),
    "kSSy": Param("N/m", "subsoil lateral stiffness"),
    "cWy": Param("N s/m", "wheel lateral damping"),
    "cSLy": Param("N s/m", "sleeper lateral damping"),
    "cSy": Param("N s/m", "soil lateral damping"),
    "cSSy": Param("N s/m", "subsoil lateral damping"),
    "lateral_track": Param(
        "-",
        "lateral track flexibility: 0 literal (parallel), 1 series",
        kind=_FLAG,
        readings={0: "literal (parallel to creep)", 1: "series (rail node under each wheel)"},
        reading_title="lateral track flexibility",
        reading_source="Sharma (2014) eqs (5)-(6): the lateral track stiffness and damping "
        "can be read as acting in parallel with creep or in series with it",
    ),
    "m_rail": Param("kg", "effective lateral track mass under one wheel (series reading)"),
    # wheel-rail contact
    "f11": Param("N", "lateral creep coefficient per wheel"),
    "f12": Param("N m", "lateral/spin creep coefficient per wheel", kind=_FLAG),
    "f22": Param("N m2", "spin creep coefficient per wheel (printed 'f23')", kind=_FLAG),
    "f33": Param("N", "longitudinal creep coefficient per wheel"),
    "conicity": Param("-", "effective conicity λ (Table 3: '0.15 rad')"),
    "a": Param("m", "half gauge: half the distance between the contact points"),
    "r0": Param("m", "nominal rolling radius"),
    "gravity_stiffness": Param(
        "-", "1 includes the gravitational stiffnesses Wλ/a (lateral), −Wλa (yaw)", kind=_FLAG
    ),
    "roll_spin": Param(
        "-",
        "1 includes the roll-induced spin creepage (track-fixed contact plane)",
        False,
        _FLAG,
        0.0,
    ),
    # geometry
    "lb": Param("m", "half bogie-centre distance"),
    "lw": Param("m", "half wheelbase"),
    "tC": Param("m", "lateral distance carbody c.g. to side bearers"),
    "tB": Param("m", "lateral distance bolster c.g. to secondary springs"),
    "tW": Param("m", "lateral distance bogie frame c.g. to primary springs"),
    "z12": Param("m", "height of carbody c.g. above bolster c.g."),
    "z24": Param("m", "height of bolster c.g. above bogie frame c.g."),
    "z46": Param("m", "height of bogie frame c.g. above the axle"),
    "L": Param("m", "carbody length (flexible modes, location bounds)"),
    "h_floor": Param("m", "floor height above the carbody c.g. (negative: below)", kind="any"),
    # flexible carbody
    "flexible": Param("-", "1 adds carbody bending, torsion, lateral bending modes", kind=_FLAG),
    "mode_frequencies": Param("Hz", "vertical bending, torsion, lateral bending", False, "list"),
    "mode_damping": Param("-", "modal damping ratios (one value or three)", False, "list"),
}


def series(*values: float) -> float:
    """Series combination 1/(Σ 1/v) of stiffnesses or dampings (seed 004 eqs 3–6)."""
    if any(v <= 0 for v in values):
        raise ValueError("series elements must be > 0")
    return 1.0 / sum(1.0 / v for v in values)


def track_values(p: dict) -> dict[str, float]:
    """Series track stiffness and damping under one wheel, vertical and lateral.

    Returns ``kz`` [N/m], ``cz`` [N s/m], ``ky`` [N/m], ``cy`` [N s/m].
    """
    return {
        "kz": series(p["kWz"], p["kSLz"], p["kSz"], p["kSSz"]),
        "cz": series(p["cWz"], p["cSLz"], p["cSz"], p["cSSz"]),
        "ky": series(p["kWy"], p["kSLy"], p["kSy"], p["kSSy"]),
        "cy": series(p["cWy"], p["cSLy"], p["cSy"], p["cSSy"]),
    }


def axle_load(p: dict) -> float:
    """Static vertical load of one wheelset on the rails, g·(total mass)/4 [N]."""
    total = p["mc"] + 2 * p["mB"] + 2 * p["mBF"] + 4 * p["mw"]
    return GRAVITY * total / 4.0


def heights(p: dict) -> dict[str, float]:
    """Heights z of the bodies and the rail above the carbody c.g. [m]."""
    zb = -p["z12"]
    zf = zb - p["z24"]
    zw = zf - p["z46"]
    return {"carbody": 0.0, "bolster": zb, "bogie": zf, "wheelset": zw, "rail": zw - p["r0"]}


def _flag(p: dict, key: str) -> bool:
    return bool(round(float(p.get(key, 0.0))))


def _check(p: dict) -> None:
    for key in ("lateral_track", "gravity_stiffness", "roll_spin", "flexible"):
        if float(p.get(key, 0.0)) not in (0.0, 1.0):
            raise ValueError(f"{key} must be 0 or 1, got {p[key]!r}")
    if p["lw"] >= p["lb"]:
        raise ValueError("lw (half wheelbase) must be smaller than lb (half bogie-centre distance)")
    if p["lb"] + p["lw"] > p["L"] / 2 + 1e-9:
        raise ValueError("the outer axles (lb + lw) must lie within the carbody length L/2")
    if not math.isfinite(float(p["h_floor"])):
        raise ValueError("h_floor must be finite")
    if _flag(p, "flexible"):
        f = p.get("mode_frequencies")
        if f is None or len(f) != 3 or min(f) <= 0:
            raise ValueError(
                "flexible = 1 needs mode_frequencies = [vertical bending, torsion, "
                "lateral bending] in Hz, all > 0"
            )
        z = p.get("mode_damping")
        if z is None or len(z) not in (1, 3):
            raise ValueError("flexible = 1 needs mode_damping: one ratio or three")


def _torsion_mode(length: float, frequency: float, damping: float, inertia: float) -> Mode:
    """First free–free torsion mode: twist θ(s) = √2 sin(πs/L), (1/L)∫θ² = 1.

    Vertical displacement of a point at (rx, ry, rz) is θ(rx)·ry per unit
    modal coordinate [rad]; the generalised mass is the roll inertia [kg m²].
    """

    def shape(rx: float, ry: float = 0.0, rz: float = 0.0, _L=length) -> float:
        return math.sqrt(2.0) * math.sin(math.pi * rx / _L) * ry

    kind = "free-free torsion"
    return Mode("torsion1", frequency, damping, inertia, "z", shape, kind=kind, role="torsion_1")


def carbody_modes(p: dict) -> tuple[Mode, ...]:
    """Flexible carbody modes of a parameter set (empty unless ``flexible = 1``)."""
    if not _flag(p, "flexible"):
        return ()
    fz, ft, fy = (float(v) for v in p["mode_frequencies"])
    z = [float(v) for v in p["mode_damping"]]
    zz, zt, zy = z * 3 if len(z) == 1 else z
    L, mc = p["L"], p["mc"]
    return (
        replace(beam_mode(1, L, fz, zz, mc, "z"), name="bend_z1"),
        _torsion_mode(L, ft, zt, p["Icx"]),
        replace(beam_mode(1, L, fy, zy, mc, "y"), name="bend_y1"),
    )


def misprint_reading(vehicle):
    """The vehicle with c_BBF^y read as 0.1 MN s/m instead of the printed 1 MN s/m.

    Seed 004's printed value locks the secondary lateral suspension (corner
    k/(2πc) ≈ 0.04 Hz).  Read as 0.1 MN s/m, the Rajdhani's lateral c.g.
    spectrum at 130 km/h peaks near 2.5 Hz as the seed states; no reading
    gives the GS's 4 Hz at 80 km/h (``docs/coach37.md``, decision (e)).
    """
    return vehicle.with_changes(cBBFy=CBBFY_MISPRINT_READING)


def wheel_positions(p: dict) -> list[float]:
    """x of wheelsets 1..4 (1 leads) [m]."""
    lb, lw = p["lb"], p["lw"]
    return [lb + lw, lb - lw, -lb + lw, -lb - lw]


def _add_bodies(m: Model, p: dict, h: dict) -> tuple[tuple[float, ...], list[float]]:
    """Carbody, bolsters, bogie frames and wheelsets (with their wheels); returns the
    pivot and wheelset positions x [m]."""
    m.add_body(
        Body(
            "carbody",
            p["mc"],
            ("y", "z", "roll", "pitch", "yaw"),
            {"roll": p["Icx"], "pitch": p["Icy"], "yaw": p["Icz"]},
            (0.0, 0.0, 0.0),
            carbody_modes(p),
        )
    )
    xb = (p["lb"], -p["lb"])
    for i, x in enumerate(xb, start=1):
        m.add_body(
            Body(
                f"bolster{i}",
                p["mB"],
                ("y", "z", "roll"),
                {"roll": p["IBx"]},
                (x, 0.0, h["bolster"]),
            )
        )
    for i, x in enumerate(xb, start=1):
        m.add_body(
            Body(
                f"bogie{i}",
                p["mBF"],
                ("y", "z", "roll", "pitch", "yaw"),
                {"roll": p["IBFx"], "pitch": p["IBFy"], "yaw": p["IBFz"]},
                (x, 0.0, h["bogie"]),
            )
        )
    xw = wheel_positions(p)
    for j, x in enumerate(xw, start=1):
        m.add_body(
            Body(
                f"wheelset{j}",
                p["mw"],
                ("y", "z", "roll", "yaw"),
                {"roll": p["IWx"], "yaw": p["IWz"]},
                (x, 0.0, h["wheelset"]),
            )
        )
        m.add_wheel(j, x)
    return xb, xw


def _add_wheel_rail(m: Model, p: dict, h: dict, trk: dict, j: int, x: float, series_track,
                    W: float) -> None:  # fmt: skip
    """Track contacts (vertical; lateral in parallel or through a rail node in series) and
    the Kalker creep of wheelset ``j`` at ``x`` [m]."""
    ws = f"wheelset{j}"
    sides = ((+1.0, "left"), (-1.0, "right"))
    rails = {}
    for s, side in sides:
        c = m.point(ws, x, s * p["a"], h["rail"])
        m.add(
            Contact(
                c,
                "z",
                trk["kz"],
                trk["cz"],
                j,
                {"vertical": 1.0, "cross_level": 0.5 * s},
                name=f"{ws}.{side}.track_z",
            )
        )
        if series_track:
            rails[side] = add_rail_node(
                m,
                f"rail{j}_{side}",
                x,
                s * p["a"],
                h["rail"],
                p["m_rail"],
                trk["ky"],
                trk["cy"],
                j,
                LATERAL_GAINS[side],
            )
        else:
            m.add(
                Contact(
                    c,
                    "y",
                    trk["ky"],
                    trk["cy"],
                    j,
                    dict(LATERAL_GAINS[side]),
                    name=f"{ws}.{side}.track_y",
                )
            )
    m.add(
        KalkerCreep(
            m.point(ws, x, p["a"], h["rail"]),
            m.point(ws, x, -p["a"], h["rail"]),
            wheel=j,
            r0=p["r0"],
            conicity=p["conicity"],
            f11=p["f11"],
            f12=p["f12"],
            f22=p["f22"],
            f33=p["f33"],
            axle_load=W,
            roll_spin=_flag(p, "roll_spin"),
            rail_left=rails.get("left"),
            rail_right=rails.get("right"),
            name=f"{ws}.creep",
        )
    )


def build(p: dict) -> Model:
    """Assemble the coach from its parameters (see the module docstring)."""
    h = heights(p)
    trk = track_values(p)
    series_track = _flag(p, "lateral_track")
    W = axle_load(p) if _flag(p, "gravity_stiffness") else 0.0
    m = Model("coach37")
    xb, xw = _add_bodies(m, p, h)
    sides = ((+1.0, "left"), (-1.0, "right"))
    for i, x in enumerate(xb, start=1):
        bol, bog = f"bolster{i}", f"bogie{i}"
        for s, side in sides:
            # carbody–bolster side bearer, lateral element at the bolster c.g. height
            yc = s * p["tC"]
            a, b = m.point("carbody", x, yc, h["bolster"]), m.point(bol, x, yc, h["bolster"])
            m.add(SpringDamper(a, b, "z", p["kCBz"], p["cCBz"], name=f"{bol}.{side}.cb_z"))
            m.add(SpringDamper(a, b, "y", p["kCBy"], p["cCBy"], name=f"{bol}.{side}.cb_y"))
            # secondary, lateral element at the frame c.g. height
            yb = s * p["tB"]
            a, b = m.point(bol, x, yb, h["bogie"]), m.point(bog, x, yb, h["bogie"])
            kz = p["n_secondary"] * p["kBBFz"]
            m.add(SpringDamper(a, b, "z", kz, p["cBBFz"], name=f"{bog}.{side}.secondary_z"))
            m.add(SpringDamper(a, b, "y", p["kBBFy"], p["cBBFy"], name=f"{bog}.{side}.secondary_y"))

    for j, x in enumerate(xw, start=1):
        bog, ws = ("bogie1" if j <= 2 else "bogie2"), f"wheelset{j}"
        for s, side in sides:
            yw = s * p["tW"]
            # primary: vertical and lateral at axle height
            a, b = m.point(bog, x, yw, h["wheelset"]), m.point(ws, x, yw, h["wheelset"])
            n = p["n_primary"]
            m.add(
                SpringDamper(
                    a, b, "z", n * p["kBFWAz"], n * p["cBFWAz"], name=f"{ws}.{side}.primary_z"
                )
            )
            m.add(SpringDamper(a, b, "y", p["kBFWAy"], p["cBFWAy"], name=f"{ws}.{side}.primary_y"))
            # primary longitudinal at the frame c.g. height: yaw coupling only
            a, b = m.point(bog, x, yw, h["bogie"]), m.point(ws, x, yw, h["bogie"])
            m.add(SpringDamper(a, b, "x", p["kBFWAx"], p["cBFWAx"], name=f"{ws}.{side}.primary_x"))
        _add_wheel_rail(m, p, h, trk, j, x, series_track, W)
    for i, e in enumerate(m.elements):
        role = ROLES.get(e.name.rsplit(".", 1)[-1])
        if role:
            m.elements[i] = replace(e, role=role)
    return m


#: Declared role of each element, by the last part of its name in this family.
ROLES = {
    "cb_z": "carbody_bolster",
    "cb_y": "carbody_bolster",
    "secondary_z": "secondary_vertical",
    "secondary_y": "secondary_lateral",
    "primary_z": "primary_vertical",
    "primary_y": "primary_lateral",
    "primary_x": "primary_longitudinal",
    "track_z": "wheel_rail_contact",
    "track_y": "wheel_rail_contact",
}


def locations(p: dict) -> dict[str, object]:
    """Default outputs: floor over the leading pivot, centre, rear pivot; the c.g. [m]."""
    return {
        "front": float(p["lb"]),
        "centre": 0.0,
        "rear": -float(p["lb"]),
        "cg": (0.0, 0.0, 0.0),
    }


def floor_height(p: dict) -> float:
    """Floor height above the carbody centre of gravity [m] (decision (d))."""
    return float(p["h_floor"])


def geometry(p: dict) -> Geometry:
    """Carbody length, pivots at ±l_b, wheelsets, floor height and rolling radius r₀."""
    lb = float(p["lb"])
    return Geometry(
        float(p["L"]), (lb, -lb), tuple(wheel_positions(p)), floor_height(p), float(p["r0"])
    )


COACH37 = register_family(
    Family(
        name="coach37",
        description=(
            "coupled vertical-lateral coach, 37 DOFs: carbody, 2 bolsters, 2 bogie frames, "
            "4 wheelsets; Kalker creep; flexible track (seed 004)"
        ),
        params=PARAMS,
        build=build,
        locations=locations,
        directions=("z", "y"),
        check=_check,
        floor_height=floor_height,
        geometry=geometry,
    )
)
